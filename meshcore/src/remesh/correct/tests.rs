//! Unit tests of the topology correction; expected values come from the geometry of the inputs.

use super::state::{Room, State};
use super::*;
use crate::generate;
use crate::handles::VertexId;
use crate::test_support;
use crate::vector::{area_vector, dist2, dot};

/// Two faces on the same three vertices.
fn doubled_triangles(m: &Mesh) -> usize {
    let mut sets: Vec<[u32; 3]> = m
        .faces()
        .map(|f| {
            let mut t = m.face_vertices(f).map(|v| v.0);
            t.sort_unstable();
            t
        })
        .collect();
    let n = sets.len();
    sets.sort_unstable();
    sets.dedup();
    n - sets.len()
}

#[test]
fn a_closed_surface_never_shrinks_below_a_tetrahedron() {
    // An inward-wound tetrahedron with one vertex moved to the middle of an edge's span:
    // at `max_edge` 1 a repair could leave two coincident faces on three vertices.
    let v = vec![
        [0.5, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let f = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
    let mesh = Mesh::from_triangles(v.clone(), &f).unwrap();
    for max_edge in [1.0, 0.8, 0.5, 0.3] {
        let out = correct_topology(&mesh, &CorrectionParams::new(max_edge)).unwrap();
        let m = &out.mesh;
        m.validate().unwrap();
        assert!(
            m.n_vertices() >= 4 && m.n_faces() >= 4,
            "{max_edge}: {:?}",
            out.report
        );
        assert_eq!(doubled_triangles(m), 0, "{max_edge}: {:?}", out.report);
        assert_eq!(m.euler_characteristic(), 2, "{max_edge}");
        // Every output position is what the provenance says.
        for (r, row) in out.provenance.outer_iterator().enumerate() {
            let mut p = [0.0; 3];
            for (c, &w) in row.iter() {
                (0..3).for_each(|d| p[d] += w * v[c][d]);
            }
            let q = m.position(VertexId(r as u32));
            assert!(
                (0..3).all(|d| (p[d] - q[d]).abs() < 1e-12),
                "{max_edge}: {r}"
            );
        }
    }
}

#[test]
fn a_fold_no_edit_can_fix_is_removed_and_filled() {
    // A flat 6 x 6 grid whose middle vertex is dragged across its ring: against the flat
    // reference its faces are folded. The removal takes the disk around one folded face and
    // fills it without new vertices.
    let (v, f) = generate::grid(6, 6);
    let mut moved = v.clone();
    moved[24][0] += 1.6;
    let mesh = Mesh::from_triangles(moved, &f).unwrap();
    let n_corners = 3 * mesh.n_faces();
    let mut s = State::new(&mesh, Some(v), Vec::new(), n_corners, Room::default());
    let bad = s.invalid_faces(1e-9);
    assert!(!bad.is_empty());
    let (filled, deleted, unfilled) = s.remove_invalid(&bad, 1e-9);
    assert_eq!((filled, unfilled), (1, 0));
    assert!(deleted >= 6);
    s.mesh.validate().unwrap();
    assert!(s.invalid_faces(1e-9).is_empty());
    // Every corner of every face has a corner provenance row, every face a source face.
    for g in s.mesh.faces() {
        assert!(s.src_face[g.index()] < f.len() as u32);
        for h in s.mesh.face_corners(g) {
            let (cols, w) = s.crow.row(h.index());
            assert_eq!(cols.len(), 1);
            assert_eq!(w, &[1.0]);
            // The named input corner is at the same vertex.
            let c = cols[0] as usize;
            assert_eq!(f[c / 3][c % 3], s.mesh.to_vertex(h).0);
        }
    }
    assert_eq!(s.mesh.boundary_loops().len(), 1);
    s.compact();
    s.mesh.validate().unwrap();
    assert_eq!(s.mesh.euler_characteristic(), 1);
}

#[test]
fn a_long_edge_released_from_its_pin_is_split_not_surrounded() {
    // Found by the fuzzer (it ran out of memory): after a fold fix took away the face that
    // pinned a long edge to a locked pair, the next refinement treated that edge as short
    // and kept splitting its neighbours, each split adding another long edge next to it.
    let rest: Vec<[f64; 3]> = vec![
        [0.0, 0.0, 0.0],
        [922746880.0, 0.0, 0.0],
        [0.0, 922746880.0, 0.0],
        [922746880.0, 922746880.0, 0.0],
        [0.0, 1845493760.0, 0.0],
        [922746880.0, 1845493760.0, 0.0],
        [4128617656.573139, 784935379.3763229, 0.0],
        [5098851143.426861, 784935379.3763229, 0.0],
        [4128617656.573139, -784935379.3763229, 0.0],
        [5098851143.426861, -784935379.3763229, 0.0],
        [4613734400.0, -485116743.4268607, 784935379.3763229],
        [4613734400.0, 485116743.4268607, 784935379.3763229],
        [4613734400.0, -485116743.4268607, -784935379.3763229],
        [4613734400.0, 485116743.4268607, -784935379.3763229],
        [5398669779.376323, 0.0, -485116743.4268607],
        [5398669779.376323, 0.0, 485116743.4268607],
        [3828799020.623677, 0.0, -485116743.4268607],
        [3828799020.623677, 0.0, 485116743.4268607],
    ];
    // The deformed positions: the rest ones with four vertices moved.
    let mut positions = rest.clone();
    positions[7] = [18238686058.810646, 13924770294.76011, 13139834915.383787];
    positions[9] = [11443762039.445107, 3758334151.10588, 6109914196.16572];
    positions[12] = [10147921048.044613, 5595656240.2270975, 4749251268.668291];
    positions[15] = [5773479767.0919075, -29984799017.246796, 9105746460.885315];
    let faces: Vec<[u32; 3]> = vec![
        [0, 1, 3],
        [0, 3, 2],
        [2, 3, 5],
        [2, 5, 4],
        [6, 17, 11],
        [6, 11, 7],
        [6, 7, 13],
        [6, 13, 16],
        [6, 16, 17],
        [7, 11, 15],
        [11, 17, 10],
        [17, 16, 8],
        [16, 13, 12],
        [13, 7, 14],
        [9, 15, 10],
        [9, 10, 8],
        [9, 8, 12],
        [9, 12, 14],
        [9, 14, 15],
        [10, 15, 11],
        [8, 10, 17],
        [12, 8, 16],
        [14, 12, 13],
        [15, 14, 7],
    ];
    let mesh = Mesh::from_triangles(positions, &faces).unwrap();
    let mut params = CorrectionParams::new(1828973331.8147147);
    params.area_tolerance = 7.84313725490196e-06;
    params.max_rounds = 15;
    params.reference = Some(rest);
    params.locked = vec![false; mesh.vertex_capacity()];
    for v in [3, 8, 9] {
        params.locked[v] = true;
    }
    let out = correct_topology(&mesh, &params).unwrap();
    out.mesh.validate().unwrap();
    assert!(out.report.splits < 1000, "{} splits", out.report.splits);
    assert!(out.report.max_unlocked_edge_out <= params.max_edge);
}

#[test]
fn the_split_bound_stops_the_refinement() {
    // A grid stretched 40 times needs hundreds of splits; with a bound of 7 the
    // refinement stops at 7 and says so.
    let (v, f) = generate::grid(4, 4);
    let v: Vec<[f64; 3]> = v.iter().map(|p| [40.0 * p[0], 40.0 * p[1], 0.0]).collect();
    let mesh = Mesh::from_triangles(v, &f).unwrap();
    let room = Room {
        split_cap: 7,
        ..Room::for_splits(&mesh, 1.0, usize::MAX)
    };
    assert!(Room::for_splits(&mesh, 1.0, usize::MAX).split_cap > 100_000);
    let mut s = State::new(&mesh, None, Vec::new(), 3 * mesh.n_faces(), room);
    s.mark_pinned(1.0);
    let (splits, _) = s.refine(1.0, 0.0, None);
    assert_eq!(splits, 7);
    assert!(s.split_limit_reached());
    s.mesh.validate().unwrap();
}

#[test]
fn a_max_edge_too_small_for_memory_is_refused_up_front() {
    let mesh = test_support::mesh(generate::grid(2, 2));
    let e = correct_topology(&mesh, &CorrectionParams::new(1e-5)).unwrap_err();
    let CorrectionError::TooManyFaces {
        estimated_faces,
        limit,
        ..
    } = e
    else {
        panic!("{e}");
    };
    // 4 units of area in faces of side 1e-5, twice over: 1.85e11.
    assert!(
        (estimated_faces / 1.85e11 - 1.0).abs() < 0.01,
        "{estimated_faces}"
    );
    assert_eq!(limit, crate::remesh::DEFAULT_MAX_FACES);
    assert!(e.to_string().contains("GB of memory"), "{e}");
    // A max_edge that needs a few thousand splits runs, and a lower limit refuses it.
    let out = correct_topology(&mesh, &CorrectionParams::new(0.05)).unwrap();
    let estimate = crate::remesh::estimated_faces(&mesh, 0.05);
    let faces = out.report.faces_out as f64;
    assert!(
        estimate >= 0.5 * faces && estimate < 3.0 * faces,
        "{estimate} {faces}"
    );
    let mut low = CorrectionParams::new(0.05);
    low.max_faces = 1000;
    assert!(matches!(
        correct_topology(&mesh, &low).unwrap_err(),
        CorrectionError::TooManyFaces { limit: 1000, .. }
    ));
}

#[test]
fn a_max_edge_below_the_coordinate_resolution_is_refused_up_front() {
    // A unit triangle shifted to 1e15, where f64 values are 0.125 apart: midpoint splits
    // cannot shorten an edge below 0.01, so a refinement would never end.
    let mesh = test_support::shifted_unit_triangle(1e15);
    let e = correct_topology(&mesh, &CorrectionParams::new(0.01)).unwrap_err();
    assert_eq!(
        e,
        CorrectionError::BelowResolution {
            max_edge: 0.01,
            magnitude: 1e15 + 1.0,
            floor: 128.0
        }
    );
    // Edges of 128 are fine there (and need no split).
    assert!(correct_topology(&mesh, &CorrectionParams::new(128.0)).is_ok());
}

#[test]
fn a_vertex_dragged_to_1e30_leaves_needles_reported_without_hole_plans() {
    // An icosphere with one vertex at 1e30: the splits (at 3.75e27, a few per needle fan
    // edge) make about 1e5 needles about 1 wide, all below the tiny-face area 1.4e49. No
    // hole in that component can be filled (its triangles are bounded far below), so every
    // invalid face is reported unfilled at once, without a hole plan per face.
    let (mut v, f) = generate::icosphere(2);
    v[0] = v[0].map(|x| x * 1e30);
    let mesh = Mesh::from_triangles(v, &f).unwrap();
    let out = correct_topology(&mesh, &CorrectionParams::new(3.75e27)).unwrap();
    out.mesh.validate().unwrap();
    let r = &out.report;
    assert!(r.splits > 10_000, "{r:?}");
    assert_eq!(r.tiny_faces_remaining, out.mesh.n_faces(), "{r:?}");
    assert_eq!(r.holes_unfilled, out.mesh.n_faces(), "{r:?}");
    assert_eq!((r.holes_filled, r.removed_faces), (0, 0));
    assert!(r.max_unlocked_edge_out <= 3.75e27);
}

#[test]
fn sub_faces_over_collinear_reference_points_are_checked_for_folds() {
    // Found by the fuzzer: a 4 x 3 grid, scaled by 2^18.5 and stretched, one vertex
    // pushed 6.5 mean edges away. A repair before the splits made a face over three
    // collinear reference points (the grid's diagonal), whose reference normal is rounding
    // noise, and so is that of every face cut from it: the first round must check those
    // sub-faces too (taking a sub-face of a face that is not folded for not folded left 16
    // of them folded where no later check looked).
    let (v, f) = generate::grid(4, 3);
    let scale = 2f64.powf(74.0 / 4.0);
    let stretch = [3.0, 2.0, 1.0 + 241.0 / 32.0];
    let rest: Vec<[f64; 3]> = v
        .iter()
        .map(|p| [0, 1, 2].map(|k| p[k] * scale * stretch[k]))
        .collect();
    let mut mesh = Mesh::from_triangles(rest.clone(), &f).unwrap();
    let h = test_support::mean_edge(&mesh);
    let dir = [0.0, 2.0 / 5f64.sqrt(), 1.0 / 5f64.sqrt()];
    let p = &mut mesh.positions_mut()[8];
    *p = [0, 1, 2].map(|k| p[k] + dir[k] * h * 6.5);
    let mut params = CorrectionParams::new(74.0 / 64.0 * h);
    params.area_tolerance = 74.0 / 255.0 * 1e-3;
    params.max_rounds = 10;
    params.reference = Some(rest.clone());
    let out = correct_topology(&mesh, &params).unwrap();
    let m = &out.mesh;
    m.validate().unwrap();
    // The reference positions of the output vertices, through P.
    let reference: Vec<[f64; 3]> = out
        .provenance
        .outer_iterator()
        .map(|row| {
            let mut p = [0.0; 3];
            for (c, &w) in row.iter() {
                for k in 0..3 {
                    p[k] += w * rest[c][k];
                }
            }
            p
        })
        .collect();
    // In debug builds `correct_topology` itself compares its last restricted check with a
    // scan of every face (that comparison failed here). Over the faces whose reference
    // triangle is not degenerate, whose orientation rounding cannot flip, the report counts
    // every fold left.
    let folded = m
        .faces()
        .filter(|&g| {
            let vs = m.face_vertices(g);
            let n = area_vector(vs.map(|v| m.position(v)));
            let nr = area_vector(vs.map(|v| reference[v.index()]));
            let [a, b, c] = vs.map(|v| reference[v.index()]);
            let scale = dist2(a, b) + dist2(b, c) + dist2(c, a);
            dot(nr, nr).sqrt() > 1e-9 * scale && dot(n, nr) < 0.0
        })
        .count();
    assert!(out.report.folds_fixed_by_flip + out.report.folds_fixed_by_collapse > 0);
    assert!(folded <= out.report.folds_remaining);
}
