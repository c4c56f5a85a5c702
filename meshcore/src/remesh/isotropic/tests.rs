//! Unit tests of the isotropic remesher; expected values come from the geometry of the inputs.

use super::*;
use crate::generate;
use crate::handles::VertexId;
use crate::range::CoordinateError;
use crate::test_support::{mean_edge, mesh, shifted_unit_triangle};

#[test]
fn sphere_is_remeshed_into_the_band_and_stays_on_the_sphere() {
    let m = mesh(generate::icosphere(4));
    let l = 1.5 * mean_edge(&m);
    let mut p = IsotropicParams::new(l);
    p.iterations = 5;
    let out = isotropic_remesh(&m, &p).unwrap();
    out.mesh.validate().unwrap();
    assert_eq!(out.mesh.euler_characteristic(), 2);
    assert!(out.report.collapses > 0);
    assert!(out.report.band_fraction > 0.95, "{:?}", out.report);
    assert!(out.report.min_angle_deg > 25.0, "{:?}", out.report);
    // Every output vertex lies on a flat input face, so inside the unit sphere by at most the
    // input's chord error, never outside it.
    for v in out.mesh.vertices() {
        let q = out.mesh.position(v);
        let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        assert!(r <= 1.0 + 1e-12 && r > 0.99, "radius {r}");
    }
    assert!(out.mesh.signed_volume() > 0.0);
}

#[test]
fn refinement_terminates_and_fills_the_band() {
    // A coarse icosahedron refined to a tenth of its edge length.
    let m = mesh(generate::icosphere(0));
    let l = 0.1 * mean_edge(&m);
    let mut p = IsotropicParams::new(l);
    p.iterations = 3;
    let out = isotropic_remesh(&m, &p).unwrap();
    out.mesh.validate().unwrap();
    assert!(out.report.splits > 1000);
    assert!(out.report.band_fraction > 0.9, "{:?}", out.report);
    // The area is that of the icosahedron (every vertex is on it; faces are chords of it).
    assert!(out.mesh.total_area() <= mesh(generate::icosphere(0)).total_area() + 1e-9);
}

#[test]
fn grid_boundary_and_corners_are_kept() {
    let (n, k) = (8usize, 6usize);
    let m = mesh(generate::grid(n, k));
    let mut p = IsotropicParams::new(0.7);
    p.iterations = 5;
    let out = isotropic_remesh(&m, &p).unwrap();
    let o = &out.mesh;
    o.validate().unwrap();
    assert_eq!(o.euler_characteristic(), 1);
    assert_eq!(o.boundary_loops().len(), 1);
    let on_side = |x: f64, side: f64| (x - side).abs() < 1e-12;
    for v in o.vertices().filter(|&v| o.is_boundary_vertex(v)) {
        let q = o.position(v);
        assert!(
            on_side(q[0], 0.0)
                || on_side(q[0], n as f64)
                || on_side(q[1], 0.0)
                || on_side(q[1], k as f64),
            "boundary vertex at {q:?}"
        );
    }
    for c in [
        [0.0, 0.0],
        [n as f64, 0.0],
        [0.0, k as f64],
        [n as f64, k as f64],
    ] {
        assert!(o.vertices().any(|v| {
            let q = o.position(v);
            q[0] == c[0] && q[1] == c[1]
        }));
    }
    // A flat input: the output is flat and covers the same area.
    assert!(o.vertices().all(|v| o.position(v)[2] == 0.0));
    assert!((o.total_area() - (n * k) as f64).abs() < 1e-9);
}

#[test]
fn locked_vertices_do_not_move() {
    let m = mesh(generate::icosphere(3));
    let mut p = IsotropicParams::new(1.4 * mean_edge(&m));
    p.iterations = 3;
    p.locked = (0..m.vertex_capacity()).map(|i| i % 7 == 0).collect();
    let out = isotropic_remesh(&m, &p).unwrap();
    out.mesh.validate().unwrap();
    let mut kept = 0;
    for (r, row) in out.provenance.outer_iterator().enumerate() {
        if let [(c, &w)] = row.iter().collect::<Vec<_>>()[..]
            && c % 7 == 0
        {
            assert_eq!(w, 1.0);
            assert_eq!(
                out.mesh.position(VertexId(r as u32)),
                m.position(VertexId(c as u32))
            );
            kept += 1;
        }
    }
    assert_eq!(kept, p.locked.iter().filter(|&&l| l).count());
}

#[test]
fn a_locked_block_with_long_edges_leaves_no_fan_of_slivers() {
    // A 20 x 20 grid whose middle block of vertices is locked, remeshed with a target of 0.3
    // of its edges: the block's edges (frozen, 3.3 targets long) cannot be split. Splitting
    // the other edges of the faces next to them made fans of slivers, round after round:
    // twice the faces of the unlocked remesh, a minimum angle of 0 and 80 % in the band.
    let m = mesh(generate::grid(20, 20));
    let mut p = IsotropicParams::new(0.3 * mean_edge(&m));
    p.iterations = 5;
    let free = isotropic_remesh(&m, &p).unwrap();
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for v in m.vertices() {
        let q = m.position(v);
        for c in 0..2 {
            lo[c] = lo[c].min(q[c]);
            hi[c] = hi[c].max(q[c]);
        }
    }
    p.locked = (0..m.vertex_capacity())
        .map(|i| {
            let q = m.position(VertexId(i as u32));
            (0..2).all(|c| (0.4..=0.6).contains(&((q[c] - lo[c]) / (hi[c] - lo[c]))))
        })
        .collect();
    let locked = isotropic_remesh(&m, &p).unwrap();
    locked.mesh.validate().unwrap();
    let (r, f) = (&locked.report, &free.report);
    assert!(
        r.faces_out < f.faces_out + f.faces_out / 10,
        "{r:?} vs {f:?}"
    );
    assert!(r.min_angle_deg > 5.0, "{r:?}");
    assert!(r.band_fraction > 0.9, "{r:?}");
}

#[test]
fn provenance_reproduces_positions_and_carries_attributes() {
    use crate::AttributeRule;
    let mut m = mesh(generate::torus(12, 8));
    let xs: Vec<f64> = m.positions().iter().map(|p| p[0]).collect();
    m.vertex_attributes_mut()
        .insert_values("x", xs, 0.0, AttributeRule::Interpolate)
        .unwrap();
    let mut p = IsotropicParams::new(0.8 * mean_edge(&m));
    p.iterations = 3;
    let out = isotropic_remesh(&m, &p).unwrap();
    let x = out.mesh.vertex_attributes().get::<f64>("x").unwrap();
    let vin = m.positions();
    for (r, row) in out.provenance.outer_iterator().enumerate() {
        let sum: f64 = row.iter().map(|(_, w)| *w).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        let q = out.mesh.position(VertexId(r as u32));
        let mut pv = [0.0; 3];
        for (c, w) in row.iter() {
            assert!(*w >= 0.0);
            for k in 0..3 {
                pv[k] += w * vin[c][k];
            }
        }
        for k in 0..3 {
            assert!((pv[k] - q[k]).abs() < 1e-12);
        }
        // The interpolated attribute is the x coordinate, because P is linear.
        assert!((x[r] - q[0]).abs() < 1e-12);
    }
}

#[test]
fn result_does_not_depend_on_the_thread_count() {
    let m = mesh(generate::torus(30, 12));
    let mut p = IsotropicParams::new(0.9 * mean_edge(&m));
    p.iterations = 3;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| isotropic_remesh(&m, &p).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.mesh.to_triangles(), b.mesh.to_triangles());
    assert_eq!(a.provenance, b.provenance);
    assert_eq!(a.face_provenance, b.face_provenance);
}

/// An axis-aligned box from the origin to `size`, two triangles per side, wound outward.
fn box_mesh(size: [f64; 3]) -> Mesh {
    let [x, y, z] = size;
    let v = vec![
        [0.0, 0.0, 0.0],
        [x, 0.0, 0.0],
        [x, y, 0.0],
        [0.0, y, 0.0],
        [0.0, 0.0, z],
        [x, 0.0, z],
        [x, y, z],
        [0.0, y, z],
    ];
    let f = [
        [0, 2, 1],
        [0, 3, 2],
        [4, 5, 6],
        [4, 6, 7],
        [0, 1, 5],
        [0, 5, 4],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 0, 4],
        [3, 4, 7],
    ];
    Mesh::from_triangles(v, &f).unwrap()
}

/// The box of `size` remeshed at target 0.2 for 4 iterations, features above 45 degrees.
fn remeshed_box(size: [f64; 3]) -> IsotropicRemesh {
    let mut p = IsotropicParams::new(0.2);
    p.iterations = 4;
    p.feature_angle_deg = Some(45.0);
    let out = isotropic_remesh(&box_mesh(size), &p).unwrap();
    out.mesh.validate().unwrap();
    out
}

/// How many vertices of `o` sit exactly on a corner of the box of `size`.
fn box_corners(o: &Mesh, size: [f64; 3]) -> usize {
    o.vertices()
        .filter(|&v| {
            let q = o.position(v);
            (0..3).all(|k| q[k] == 0.0 || q[k] == size[k])
        })
        .count()
}

#[test]
fn feature_edges_of_a_cube_are_kept() {
    // A unit cube, two triangles per side: every side edge has a 90 degree dihedral angle.
    let out = remeshed_box([1.0; 3]);
    let o = &out.mesh;
    assert_eq!(out.report.feature_edges, 12);
    // Every vertex stays on the cube's surface; the 8 corners stay.
    for v in o.vertices() {
        let q = o.position(v);
        assert!(
            q.iter()
                .any(|&c| c.abs() < 1e-12 || (c - 1.0).abs() < 1e-12),
            "{q:?}"
        );
    }
    assert_eq!(box_corners(o, [1.0; 3]), 8);
    assert!((o.total_area() - 6.0).abs() < 1e-9);
    assert!((o.signed_volume() - 1.0).abs() < 1e-9);
}

#[test]
fn adaptive_sizing_makes_shorter_edges_where_curvature_is_high() {
    // An ellipsoid with semi-axes (2, 1, 1): the largest principal curvature is a / b^2 = 2 at
    // the tips on the x axis and 1 / b = 1 around the middle, so edges get shorter at the tips.
    let (v, f) = generate::icosphere(4);
    let v: Vec<[f64; 3]> = v.iter().map(|p| [2.0 * p[0], p[1], p[2]]).collect();
    let m = Mesh::from_triangles(v, &f).unwrap();
    let l = mean_edge(&m);
    let mut p = IsotropicParams::new(l);
    p.iterations = 4;
    p.adaptive = Some(AdaptiveSizing::new(0.2 * l, 5.0 * l, 0.01));
    let out = isotropic_remesh(&m, &p).unwrap();
    let o = &out.mesh;
    o.validate().unwrap();
    let (mut tips, mut middle) = ((0.0, 0), (0.0, 0));
    for e in o.edges() {
        let [a, b] = o.edge_vertices(e);
        let x = 0.5 * (o.position(a)[0] + o.position(b)[0]).abs();
        let len = o.edge_length(e);
        if x > 1.8 {
            tips = (tips.0 + len, tips.1 + 1);
        } else if x < 0.3 {
            middle = (middle.0 + len, middle.1 + 1);
        }
    }
    let (tips, middle) = (tips.0 / tips.1 as f64, middle.0 / middle.1 as f64);
    assert!(tips < 0.85 * middle, "tips {tips}, middle {middle}");
}

#[test]
fn errors_name_the_offending_value() {
    let m = mesh(generate::icosphere(1));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = isotropic_remesh(&m, &IsotropicParams::new(bad)).unwrap_err();
        assert!(matches!(e, IsotropicError::InvalidTargetEdge(x) if x.to_bits() == bad.to_bits()));
    }
    let mut p = IsotropicParams::new(0.3);
    p.locked = vec![false; 5];
    assert_eq!(
        isotropic_remesh(&m, &p).unwrap_err(),
        IsotropicError::LockedLength {
            expected: 42,
            got: 5
        }
    );
    let mut p = IsotropicParams::new(0.3);
    p.feature_angle_deg = Some(200.0);
    assert_eq!(
        isotropic_remesh(&m, &p).unwrap_err(),
        IsotropicError::InvalidFeatureAngle(200.0)
    );
    let mut p = IsotropicParams::new(0.3);
    p.adaptive = Some(AdaptiveSizing::new(0.5, 0.1, 0.01));
    assert!(matches!(
        isotropic_remesh(&m, &p).unwrap_err(),
        IsotropicError::InvalidSizing { .. }
    ));
    for bad in [-0.1, f64::NAN] {
        let mut p = IsotropicParams::new(0.3);
        p.adaptive = Some(AdaptiveSizing::new(0.1, 0.5, 0.01).with_gradation(bad));
        assert!(matches!(
            isotropic_remesh(&m, &p).unwrap_err(),
            IsotropicError::InvalidGradation(x) if x.to_bits() == bad.to_bits()
        ));
    }
    let mut nan = m.clone();
    nan.set_position(VertexId(3), [f64::NAN, 0.0, 0.0]);
    assert_eq!(
        isotropic_remesh(&nan, &IsotropicParams::new(0.3)).unwrap_err(),
        IsotropicError::Coordinate(CoordinateError::NonFinite { vertex: 3 })
    );
    let mut far = m.clone();
    far.set_position(VertexId(2), [0.0, 1e154, 0.0]);
    assert_eq!(
        isotropic_remesh(&far, &IsotropicParams::new(0.3)).unwrap_err(),
        IsotropicError::Coordinate(CoordinateError::OutOfRange {
            vertex: 2,
            value: 1e154
        })
    );
    assert!(matches!(
        isotropic_remesh(&m, &IsotropicParams::new(1e-9)).unwrap_err(),
        IsotropicError::TooManyFaces { .. }
    ));
}

/// A 6 x 5 grid cut by a UV seam along its diagonal edges from (0, 0) to (5, 5): the corners of
/// faces below the line y = x have UV (x + 10, y), above it (x, y).
fn grid_with_seam() -> Mesh {
    use crate::AttributeRule;
    let mut m = mesh(generate::grid(6, 5));
    let mut uv = vec![[0.0; 2]; m.halfedge_capacity()];
    for f in m.faces().collect::<Vec<_>>() {
        let below = m
            .face_vertices(f)
            .iter()
            .all(|&v| below_diagonal(m.position(v), 0.0));
        for h in m.face_corners(f) {
            let p = m.position(m.to_vertex(h));
            uv[h.index()] = [p[0] + if below { 10.0 } else { 0.0 }, p[1]];
        }
    }
    m.corner_attributes_mut()
        .insert_values("uv", uv, [0.0; 2], AttributeRule::Interpolate)
        .unwrap();
    m
}

/// Whether `p` is on or below the line y = x, within `tol`.
fn below_diagonal(p: [f64; 3], tol: f64) -> bool {
    p[1] <= p[0] + tol
}

/// The faces of `o` with vertices on both sides of the line y = x.
fn faces_across_diagonal(o: &Mesh) -> usize {
    o.faces()
        .filter(|&f| {
            let ps = o.face_vertices(f).map(|v| o.position(v));
            ps.iter().any(|p| p[1] < p[0] - 1e-9) && ps.iter().any(|p| p[1] > p[0] + 1e-9)
        })
        .count()
}

#[test]
fn uv_seams_are_kept_and_every_corner_is_exact() {
    let m = grid_with_seam();
    let mut p = IsotropicParams::new(0.6);
    p.iterations = 3;
    let out = isotropic_remesh(&m, &p).unwrap();
    let o = &out.mesh;
    assert_eq!(out.report.seam_edges, 5);
    assert_eq!(faces_across_diagonal(o), 0);
    assert!(o.validate().is_ok());
    // The seam is still a line of edges from (0, 0) to (5, 5).
    let on_seam: f64 = o
        .edges()
        .map(|e| o.edge_vertices(e).map(|v| o.position(v)))
        .filter(|[a, b]| (a[1] - a[0]).abs() < 1e-12 && (b[1] - b[0]).abs() < 1e-12)
        .map(|[a, b]| (a[0] - b[0]).abs() * 2f64.sqrt())
        .sum();
    assert!((on_seam - 5.0 * 2f64.sqrt()).abs() < 1e-9, "{on_seam}");
    // Each face reads its own chart: UV = position (+ 10 in u below the seam), exactly.
    let uv = o.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    for f in o.faces() {
        let below = o
            .face_vertices(f)
            .iter()
            .all(|&v| below_diagonal(o.position(v), 1e-12));
        for h in o.face_corners(f) {
            let q = o.position(o.to_vertex(h));
            let want = [q[0] + if below { 10.0 } else { 0.0 }, q[1]];
            let got = uv[h.index()];
            assert!(
                (got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9,
                "face {f:?}: {got:?} vs {want:?}"
            );
        }
    }
    // Without the seam kept, faces cross it (so the test above is not met by chance).
    p.keep_seams = false;
    let free = isotropic_remesh(&m, &p).unwrap();
    assert_eq!(free.report.seam_edges, 0);
    assert!(faces_across_diagonal(&free.mesh) > 0);
}

#[test]
fn the_two_sides_of_a_slit_seam_are_told_apart() {
    use crate::AttributeRule;
    // A seam that ends inside the surface (as at the back of a head): the grid is cut from
    // (3, 0) up to (3, 3), and u is the angle around the cut's end, 0 on the cut's right side
    // and 2 pi on its left. Both sides are one chart (joined around the end), so only the
    // local side tells them apart: a face reading the other side's corners would span almost
    // 2 pi in u.
    let mut m = mesh(generate::grid(6, 5));
    let tip = [3.0, 3.0];
    let mut uv = vec![[0.0; 2]; m.halfedge_capacity()];
    for f in m.faces().collect::<Vec<_>>() {
        let ps = m.face_vertices(f).map(|v| m.position(v));
        let right = (ps[0][0] + ps[1][0] + ps[2][0]) / 3.0 > tip[0];
        for h in m.face_corners(f) {
            let p = m.position(m.to_vertex(h));
            let d = [p[0] - tip[0], p[1] - tip[1]];
            let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
            let u = if r == 0.0 {
                std::f64::consts::PI
            } else if d[0] == 0.0 && d[1] < 0.0 {
                if right {
                    0.0
                } else {
                    std::f64::consts::TAU
                }
            } else {
                d[0].atan2(-d[1]).rem_euclid(std::f64::consts::TAU)
            };
            uv[h.index()] = [u, r];
        }
    }
    m.corner_attributes_mut()
        .insert_values("uv", uv, [0.0; 2], AttributeRule::Interpolate)
        .unwrap();
    for keep_seams in [true, false] {
        let mut p = IsotropicParams::new(0.6);
        p.iterations = 3;
        p.keep_seams = keep_seams;
        let out = isotropic_remesh(&m, &p).unwrap();
        let o = &out.mesh;
        assert_eq!(out.report.seam_edges, if keep_seams { 3 } else { 0 });
        let uv = o.corner_attributes().get::<[f64; 2]>("uv").unwrap();
        for f in o.faces() {
            // A face across the cut near its end spans a large angle when the cut is not kept.
            let near_end = o.face_vertices(f).iter().any(|&v| {
                let p = o.position(v);
                (p[0] - tip[0]).hypot(p[1] - tip[1]) < 1.5
            });
            if !keep_seams && near_end {
                continue;
            }
            let us = o.face_corners(f).map(|h| uv[h.index()][0]);
            let spread = us.iter().fold(f64::MIN, |a, &b| a.max(b))
                - us.iter().fold(f64::MAX, |a, &b| a.min(b));
            assert!(
                spread < std::f64::consts::PI,
                "keep_seams {keep_seams}, face {f:?}: u {us:?}"
            );
        }
    }
}

#[test]
fn corner_uvs_follow_the_surface_inside_a_chart() {
    use crate::AttributeRule;
    // A flat grid whose UV is its (x, y) position: one chart, so every output corner's UV must
    // be its vertex's (x, y), and the face attribute is copied from the source face.
    let mut m = mesh(generate::grid(6, 5));
    let uv: Vec<[f64; 2]> = (0..m.halfedge_capacity())
        .map(|h| {
            let p = m.position(m.to_vertex(crate::HalfedgeId(h as u32)));
            [p[0], p[1]]
        })
        .collect();
    m.corner_attributes_mut()
        .insert_values("uv", uv, [0.0; 2], AttributeRule::Interpolate)
        .unwrap();
    let ids: Vec<u32> = (0..m.face_capacity() as u32).collect();
    m.face_attributes_mut()
        .insert_values("id", ids, u32::MAX, AttributeRule::Copy)
        .unwrap();
    let mut p = IsotropicParams::new(0.6);
    p.iterations = 3;
    let out = isotropic_remesh(&m, &p).unwrap();
    let o = &out.mesh;
    let uv = o.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    for f in o.faces() {
        for h in o.face_corners(f) {
            let q = o.position(o.to_vertex(h));
            assert!(
                (uv[h.index()][0] - q[0]).abs() < 1e-12 && (uv[h.index()][1] - q[1]).abs() < 1e-12
            );
        }
    }
    let id = o.face_attributes().get::<u32>("id").unwrap();
    for (i, f) in o.faces().enumerate() {
        assert_eq!(id[f.index()], out.face_provenance[i]);
    }
}

/// An icosphere with deterministic per-vertex noise of `amp` mean edge lengths (a scan-like
/// surface where single edges exceed a 30 degree dihedral angle).
fn noisy_sphere(subdiv: u32, amp: f64) -> Mesh {
    let m = mesh(generate::icosphere(subdiv));
    let h = amp * mean_edge(&m);
    let (mut v, f) = m.to_triangles();
    for (i, p) in v.iter_mut().enumerate() {
        for (k, x) in p.iter_mut().enumerate() {
            // A fixed pseudo-random value in [-1, 1] per coordinate.
            let s = ((i * 3 + k) as f64 * 12.9898).sin() * 43758.5453;
            *x += h * 2.0 * (s - s.floor() - 0.5);
        }
    }
    Mesh::from_triangles(v, &f).unwrap()
}

#[test]
fn features_on_a_noisy_surface_leave_no_slivers() {
    let m = noisy_sphere(4, 0.15);
    let l = 1.5 * mean_edge(&m);
    let mut p = IsotropicParams::new(l);
    p.iterations = 5;
    p.feature_angle_deg = Some(30.0);
    let out = isotropic_remesh(&m, &p).unwrap();
    out.mesh.validate().unwrap();
    assert_eq!(out.mesh.euler_characteristic(), 2);
    // Isolated noise edges are dropped as feature lines and slivers are removed: without
    // either, this input ends with a smallest angle of about 11 degrees, 93 % in the band and
    // 80 feature edges (measured), with them about 28 degrees, 99 % and 12 feature edges.
    assert!(out.report.min_angle_deg > 20.0, "{:?}", out.report);
    assert!(out.report.band_fraction > 0.97, "{:?}", out.report);
    assert!(out.report.feature_edges < 40, "{:?}", out.report);
    let mut none = p.clone();
    none.feature_angle_deg = None;
    let plain = isotropic_remesh(&m, &none).unwrap();
    assert!(plain.report.min_angle_deg > 15.0, "{:?}", plain.report);
}

#[test]
fn a_line_ending_next_to_another_line_is_joined_to_it() {
    // A 8 x 6 grid of unit cells: a feature line along row 3, and a second one up column 4
    // from row 0 to row 2, ending one cell below the first line. The join marks the edge from
    // the end (4, 2) to its nearest neighbour on the first line, (4, 3), when the gap allowed is
    // above one cell, and nothing when it is below.
    let (v, f) = generate::grid(8, 6);
    let mesh = Mesh::from_triangles(v, &f).unwrap();
    let id = |i: u32, j: u32| VertexId(j * 9 + i);
    let edge = |a: VertexId, b: VertexId| mesh.find_halfedge(a, b).unwrap().edge();
    let mut lines = vec![false; mesh.edge_capacity()];
    for i in 0..8 {
        lines[edge(id(i, 3), id(i + 1, 3)).index()] = true;
    }
    for j in 0..2 {
        lines[edge(id(4, j), id(4, j + 1)).index()] = true;
    }
    let mut narrow = lines.clone();
    assert_eq!(setup::join_line_ends(&mesh, &mut narrow, 0.9), 0);
    assert_eq!(narrow, lines);
    let mut wide = lines.clone();
    // (4, 0) is on the boundary and (0, 3), (8, 3) too: only (4, 2) is a line end to join.
    assert_eq!(setup::join_line_ends(&mesh, &mut wide, 1.1), 1);
    let joined = edge(id(4, 2), id(4, 3));
    assert!(wide[joined.index()] && !lines[joined.index()]);
    assert_eq!(wide.iter().filter(|&&x| x).count(), 11);
}

#[test]
fn a_thin_plate_keeps_its_corners() {
    // Boxes 1 x 1 x h with target 0.2, h from L/13 down to L/400: the 4 vertical edges are
    // shorter than a tenth of the target and join corners, but each corner is a junction of
    // three feature lines, so none is merged away (merging only removes corners where a single
    // line turns): every plate keeps its 8 corners, its thickness and its volume. No two
    // vertices meet. (They once did from h = L/20 down: a new rim vertex whose projection came
    // within L/20 of the vertex across the rim kept its previous location, which was still its
    // parent's, so it landed on the parent.)
    for h in [0.015, 0.01, 0.005, 0.002, 0.0005] {
        let out = remeshed_box([1.0, 1.0, h]);
        let o = &out.mesh;
        assert_eq!(box_corners(o, [1.0, 1.0, h]), 8, "h = {h}");
        assert!(
            (o.signed_volume() - h).abs() < 1e-9 * h.max(1.0),
            "h = {h}: volume {}",
            o.signed_volume()
        );
        let vs: Vec<VertexId> = o.vertices().collect();
        for (i, &v) in vs.iter().enumerate() {
            for &w in &vs[i + 1..] {
                let d = crate::vector::sub(o.position(v), o.position(w));
                let d = crate::vector::dot(d, d).sqrt();
                assert!(
                    d >= h * (1.0 - 1e-9),
                    "h = {h}: {v:?} and {w:?} are {d} apart"
                );
            }
        }
    }
}

#[test]
fn grading_gives_the_largest_field_that_grows_at_most_g_per_unit_length() {
    // A 12 x 12 grid of unit cells with a rough field: a few small values among large ones.
    let (v, f) = generate::grid(12, 12);
    let m = Mesh::from_triangles(v.clone(), &f).unwrap();
    let raw: Vec<f64> = (0..v.len())
        .map(|i| {
            if i % 37 == 5 {
                0.1
            } else {
                2.0 + 0.1 * (i % 7) as f64
            }
        })
        .collect();
    let g = 0.3;
    let mut h = raw.clone();
    super::setup::grade(&m, &v, &mut h, g);
    let dist = |a: usize, b: usize| {
        let d = crate::vector::sub(v[a], v[b]);
        crate::vector::dot(d, d).sqrt()
    };
    let mut lowered = 0;
    for w in m.vertices() {
        let i = w.index();
        assert!(h[i] <= raw[i]);
        // Graded along every edge ...
        for u in m.vertex_neighbors(w) {
            assert!(h[i] <= h[u.index()] + g * dist(i, u.index()) + 1e-15);
        }
        // ... and no lower than it must be: a value below the raw one is pinned by a
        // neighbour exactly `g d` below it.
        if h[i] < raw[i] {
            lowered += 1;
            assert!(m
                .vertex_neighbors(w)
                .any(|u| h[i] == h[u.index()] + g * dist(i, u.index())));
        }
    }
    assert!(lowered > 10, "{lowered}");
    // A field graded already is left alone.
    let mut again = h.clone();
    super::setup::grade(&m, &v, &mut again, g);
    assert_eq!(again, h);
}

#[test]
fn graded_adaptive_sizing_makes_better_triangles_on_a_rough_surface() {
    // A sphere with every vertex pushed in or out by up to 4 %: the curvature, and with it
    // the raw target, jumps from vertex to vertex. Graded, the smallest angle and the share of
    // edges within their band both improve (14.4 -> 19.7 degrees when this was written).
    let (v, f) = generate::icosphere(4);
    let v: Vec<[f64; 3]> = v
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let s = 1.0 + 0.08 * (((i * 7919) % 13) as f64 / 13.0 - 0.5);
            p.map(|x| s * x)
        })
        .collect();
    let m = Mesh::from_triangles(v, &f).unwrap();
    let l = mean_edge(&m);
    let run = |g: f64| {
        let mut p = IsotropicParams::new(l);
        p.iterations = 5;
        p.adaptive = Some(AdaptiveSizing::new(0.2 * l, 5.0 * l, 0.01).with_gradation(g));
        let out = isotropic_remesh(&m, &p).unwrap();
        out.mesh.validate().unwrap();
        out.report
    };
    let (raw, graded) = (run(f64::INFINITY), run(AdaptiveSizing::DEFAULT_GRADATION));
    assert!(
        graded.min_angle_deg > raw.min_angle_deg + 2.0,
        "{} vs {}",
        graded.min_angle_deg,
        raw.min_angle_deg
    );
    assert!(graded.band_fraction >= raw.band_fraction);
}

#[test]
fn progress_is_reported_after_every_iteration_and_changes_nothing() {
    let m = mesh(generate::icosphere(3));
    let mut p = IsotropicParams::new(0.6 * mean_edge(&m));
    p.iterations = 4;
    let mut seen = Vec::new();
    let with = isotropic_remesh_with_progress(&m, &p, &mut |at| seen.push(at)).unwrap();
    let without = isotropic_remesh(&m, &p).unwrap();
    assert_eq!(
        seen.iter()
            .map(|s| (s.iteration, s.iterations))
            .collect::<Vec<_>>(),
        vec![(1, 4), (2, 4), (3, 4), (4, 4)]
    );
    // A finer target: the first iteration's splits already multiply the faces.
    assert!(seen[0].faces > 2 * m.n_faces(), "{seen:?}");
    assert_eq!(with.mesh.positions(), without.mesh.positions());
    assert_eq!(with.report.faces_out, without.report.faces_out);
    // A failing run reports nothing.
    let mut calls = 0;
    let bad = isotropic_remesh_with_progress(&m, &IsotropicParams::new(0.0), &mut |_| calls += 1);
    assert!(bad.is_err());
    assert_eq!(calls, 0);
}

#[test]
fn degenerate_or_unresolvable_inputs_are_refused_instead_of_running_away() {
    // A needle of aspect ratio 1e8: splits and collapses fed each other until memory ran out.
    let needle = Mesh::from_triangles(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1e-8, 0.0]],
        &[[0, 1, 2]],
    )
    .unwrap();
    let e = isotropic_remesh(&needle, &IsotropicParams::new(6.7e-4)).unwrap_err();
    let IsotropicError::Runaway {
        faces,
        estimated_faces,
    } = e
    else {
        panic!("{e}");
    };
    assert!(
        faces as f64 >= 8.0 * estimated_faces && faces < 100_000,
        "{faces}"
    );
    // A unit triangle at 1e15, where coordinates are 0.125 apart.
    let far = shifted_unit_triangle(1e15);
    assert!(matches!(
        isotropic_remesh(&far, &IsotropicParams::new(0.01)).unwrap_err(),
        IsotropicError::BelowResolution { floor: 128.0, .. }
    ));
    // The face limit is a parameter.
    let m = mesh(generate::icosphere(2));
    let mut p = IsotropicParams::new(0.05);
    assert!(isotropic_remesh(&m, &p).is_ok());
    p.max_faces = 1000;
    assert!(matches!(
        isotropic_remesh(&m, &p).unwrap_err(),
        IsotropicError::TooManyFaces { limit: 1000, .. }
    ));
}

#[test]
fn a_sliding_vertex_never_passes_a_corner() {
    // A lone triangle whose boundary turns by 44.5 degrees at its first vertex (so it slides)
    // and by more than 45 at the other two (fixed corners). Relaxation pulls the sliding
    // vertex towards the splits of the long edge; walking its chain past a corner onto that
    // edge would flatten every output face.
    let v = vec![
        [0.5300789975015889, 0.43596539982472504, 0.16703498914055104],
        [0.4041421690502257, 0.6054203689753291, 0.4549379074702896],
        [0.8843245635397898, 0.06596019314557644, 0.08141465400346082],
    ];
    let m = Mesh::from_triangles(v.clone(), &[[0, 1, 2]]).unwrap();
    let out = isotropic_remesh(&m, &IsotropicParams::new(0.3)).unwrap();
    let o = &out.mesh;
    o.validate().unwrap();
    assert!(out.report.splits > 0);
    let flat = crate::degeneracy::AreaTolerance::default();
    for f in o.faces() {
        let [a, b, c] = o.face_vertices(f).map(|x| o.position(x));
        assert!(!flat.is_degenerate(a, b, c), "face {f:?} is flat");
    }
    // The corners stay where they are.
    for corner in [v[1], v[2]] {
        assert!(o.vertices().any(|x| o.position(x) == corner));
    }
    assert!(out.report.min_angle_deg > 10.0, "{:?}", out.report);
}

/// The faces of `m` that are flat by the default degeneracy test.
fn flat_faces(m: &Mesh) -> usize {
    let flat = crate::degeneracy::AreaTolerance::default();
    m.faces()
        .filter(|&f| {
            let [a, b, c] = m.face_vertices(f).map(|x| m.position(x));
            flat.is_degenerate(a, b, c)
        })
        .count()
}

/// Remeshing with no iterations and no cap removal: only the flat-face pass runs.
fn flat_pass_only(m: &Mesh) -> IsotropicRemesh {
    let mut p = IsotropicParams::new(1.0);
    p.iterations = 0;
    p.remove_caps = false;
    isotropic_remesh(m, &p).unwrap()
}

#[test]
fn a_flat_face_with_a_vertex_on_its_long_edge_is_flipped_away() {
    // Vertex 2 lies on edge 0-1: face (0, 1, 2) has no area. The flip of 0-1 makes two
    // proper triangles and moves nothing.
    let v = vec![
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, -1.0, 0.0],
    ];
    let m = Mesh::from_triangles(v.clone(), &[[0, 1, 2], [1, 0, 3]]).unwrap();
    assert_eq!(flat_faces(&m), 1);
    let out = flat_pass_only(&m);
    let o = &out.mesh;
    o.validate().unwrap();
    assert_eq!((flat_faces(o), o.n_faces()), (0, 2));
    assert_eq!((out.report.flat_removals, out.report.flat_faces), (1, 0));
    assert!(o.find_halfedge(VertexId(2), VertexId(3)).is_some());
    assert_eq!(o.positions(), &v[..]);
}

/// A unit square around two interior vertices (4 and 5) at its centre, and the centre: the
/// faces (1, 5, 4) and (3, 4, 5) between them have no area.
fn square_around_two_centres() -> (Mesh, [f64; 3]) {
    let c = [0.5, 0.5, 0.0];
    let v = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        c,
        c,
    ];
    let f = [
        [0, 1, 4],
        [1, 2, 5],
        [1, 5, 4],
        [2, 3, 5],
        [3, 0, 4],
        [3, 4, 5],
    ];
    (Mesh::from_triangles(v, &f).unwrap(), c)
}

#[test]
fn two_coincident_vertices_are_collapsed_into_one() {
    // A unit square around two interior vertices at its centre: the faces (1, 5, 4) and
    // (3, 4, 5) between them have no area. Collapsing 4 into 5 leaves a fan of four faces.
    let (m, c) = square_around_two_centres();
    assert_eq!(flat_faces(&m), 2);
    let out = flat_pass_only(&m);
    let o = &out.mesh;
    o.validate().unwrap();
    assert_eq!((flat_faces(o), o.n_faces(), o.n_vertices()), (0, 4, 5));
    assert_eq!((out.report.flat_removals, out.report.flat_faces), (1, 0));
    assert!(o.vertices().any(|x| o.position(x) == c));
    // The kept vertex is located at an input vertex (at the centre).
    let row = out.provenance.outer_view(4).unwrap();
    assert_eq!(row.nnz(), 1);
    assert_eq!(m.position(VertexId(row.indices()[0] as u32)), c);
}

#[test]
fn a_flat_face_between_locked_vertices_is_counted() {
    // The square of the test above with both centre vertices locked: no edit may remove them.
    let (m, _) = square_around_two_centres();
    let mut p = IsotropicParams::new(1.0);
    p.iterations = 0;
    p.remove_caps = false;
    p.locked = vec![false, false, false, false, true, true];
    let out = isotropic_remesh(&m, &p).unwrap();
    assert_eq!((out.report.flat_removals, out.report.flat_faces), (0, 2));
    assert_eq!(flat_faces(&out.mesh), 2);
}
