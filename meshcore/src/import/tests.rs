//! Tests of the import module: every defect class on hand-built inputs whose answer is known by
//! construction, repair results, a property test on random face soups, and OBJ round trips.

use super::*;
use crate::handles::FaceId;
use crate::mesh::Mesh;
use proptest::prelude::*;

fn opts() -> ImportOptions {
    ImportOptions::default()
}

/// The dropped faces of a repair, with why.
fn drop_reasons(r: &RepairReport) -> Vec<(u32, DropReason)> {
    r.dropped_faces.iter().map(|d| (d.face, d.reason)).collect()
}

/// A regular-ish tetrahedron wound outward.
fn tetrahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    (p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
}

fn signed_volume(p: &[[f64; 3]], f: &[[u32; 3]]) -> f64 {
    f.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0])
        })
        .sum::<f64>()
        / 6.0
}

/// A triangulated Moebius band with `cols` quads around and `rows` vertex rows across.
fn moebius(cols: usize, rows: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for i in 0..cols {
        let th = std::f64::consts::TAU * i as f64 / cols as f64;
        for j in 0..rows {
            let s = -1.0 + 2.0 * j as f64 / (rows - 1) as f64;
            let r = 1.0 + 0.5 * s * (th / 2.0).cos();
            p.push([r * th.cos(), r * th.sin(), 0.5 * s * (th / 2.0).sin()]);
        }
    }
    let id = |i: usize, j: usize| -> u32 {
        if i == cols {
            (rows - 1 - j) as u32 // the half twist: row j meets row rows-1-j
        } else {
            (i * rows + j) as u32
        }
    };
    let mut f = Vec::new();
    for i in 0..cols {
        for j in 0..rows - 1 {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (p, f)
}

/// Checks everything a repair promises about its output.
fn check_repaired(p: &[[f64; 3]], f: &[[i64; 3]], r: &Repaired) {
    r.mesh.validate().unwrap();
    assert!(r.report.after.is_clean(), "after: {}", r.report.after);
    let (op, of) = r.mesh.to_triangles();
    assert_eq!(op.len(), r.vertex_map.len());
    assert_eq!(of.len(), r.face_map.len());
    for (v, &src) in r.vertex_map.iter().enumerate() {
        assert_eq!(op[v].map(f64::to_bits), p[src as usize].map(f64::to_bits));
    }
    for (i, t) in of.iter().enumerate() {
        let input = f[r.face_map[i] as usize];
        for k in 0..3 {
            assert_eq!(
                i64::from(r.vertex_map[t[k] as usize]),
                input[r.corner_map[i][k] as usize]
            );
        }
    }
    assert!(r.face_map.windows(2).all(|w| w[0] < w[1]));
}

fn widen(f: &[[u32; 3]]) -> Vec<[i64; 3]> {
    f.iter().map(|t| t.map(i64::from)).collect()
}

// ----- inspect: one test per defect class -----

#[test]
fn clean_tetrahedron_has_no_defects_and_euler_two() {
    let (p, f) = tetrahedron();
    let r = inspect(&p, &f, &opts()).unwrap();
    assert!(r.is_clean(), "{r}");
    assert_eq!(
        (r.vertices, r.faces, r.edges, r.components, r.boundary_loops),
        (4, 4, 6, 1, 0)
    );
    assert_eq!(r.euler_characteristic, 2);
}

#[test]
fn out_of_range_indices_are_listed_with_face_corner_and_value() {
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let r = inspect(&p, &[[0i64, 1, 5], [-1, 1, 2], [0, 1, 2]], &opts()).unwrap();
    assert_eq!(
        r.out_of_range_indices,
        vec![
            OutOfRangeIndex {
                face: 0,
                corner: 2,
                value: 5
            },
            OutOfRangeIndex {
                face: 1,
                corner: 0,
                value: -1
            }
        ]
    );
    assert_eq!(r.valid_faces, 1);
    // V 3, E 3, F 1 (the one valid face).
    assert_eq!(r.euler_characteristic, 1);
}

#[test]
fn u32_indices_past_the_vertex_count_are_out_of_range() {
    let p = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let r = inspect(&p, &[[0u32, 1, u32::MAX]], &opts()).unwrap();
    assert_eq!(r.out_of_range_indices[0].value, i64::from(u32::MAX));
}

#[test]
fn nonfinite_vertices_are_listed_and_their_faces_not_degenerate() {
    let p = [
        [0.0, 0.0, 0.0],
        [f64::NAN, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, f64::INFINITY, 0.0],
    ];
    let r = inspect(&p, &[[0u32, 1, 2], [0, 2, 3]], &opts()).unwrap();
    assert_eq!(r.nonfinite_vertices, vec![1, 3]);
    assert!(r.degenerate_faces.is_empty());
}

#[test]
fn coordinates_past_the_range_are_reported_and_refused_by_both_modes() {
    use crate::range::CoordinateError;
    let p = [
        [0.0, 0.0, 0.0],
        [1e154, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -1e30],
    ];
    let f = [[0u32, 1, 2], [0, 2, 3]];
    let r = inspect(&p, &f, &opts()).unwrap();
    assert_eq!(r.out_of_range_vertices, vec![1]);
    assert!(r.nonfinite_vertices.is_empty());
    assert!(
        r.to_string()
            .contains("outside the supported coordinate range"),
        "{r}"
    );
    assert!(matches!(
        import_strict(&p, &f, &opts()).unwrap_err(),
        ImportError::Defects(r) if r.out_of_range_vertices == vec![1]
    ));
    assert!(matches!(
        import_repair(&p, &f, &opts()).unwrap_err(),
        ImportError::Array(crate::arrays::ArrayError::Coordinate(CoordinateError::OutOfRange { vertex: 1, value })) if value == 1e154
    ));
    // Just inside the range both import (with an absolute tolerance: by the default, relative
    // one, a triangle 2^100 long and 1 wide is flat).
    let mut q = p;
    q[1][0] = crate::range::MAX_COORDINATE;
    let exact = ImportOptions {
        area_tolerance: crate::degeneracy::AreaTolerance::Absolute(0.0),
    };
    assert!(import_strict(&q, &f, &exact).is_ok());
    assert!(import_repair(&q, &f, &exact).is_ok());
    assert!(import_strict(&q, &f, &opts()).is_err());
}

#[test]
fn faces_repeating_a_vertex_are_listed() {
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let r = inspect(&p, &[[0u32, 0, 1], [1, 2, 2], [2, 0, 2]], &opts()).unwrap();
    assert_eq!(
        r.repeated_vertex_faces,
        vec![
            RepeatedVertexFace { face: 0, vertex: 0 },
            RepeatedVertexFace { face: 1, vertex: 2 },
            RepeatedVertexFace { face: 2, vertex: 2 }
        ]
    );
    assert_eq!((r.valid_faces, r.edges), (0, 0));
}

#[test]
fn zero_area_faces_are_degenerate_and_tolerance_is_inclusive() {
    use crate::degeneracy::AreaTolerance;
    // Collinear points and two coincident points: both exactly zero area.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let r = inspect(&p, &[[0u32, 1, 2], [0, 3, 4], [0, 1, 3]], &opts()).unwrap();
    let faces: Vec<u32> = r.degenerate_faces.iter().map(|d| d.face).collect();
    assert_eq!(faces, vec![0, 1]);
    assert!(r.degenerate_faces.iter().all(|d| d.area == 0.0));
    // Face 2 has area exactly 0.5 and longest edge squared 2: degenerate at an absolute 0.5
    // and at a relative 0.25, not below either.
    let face2 = |t| inspect(&p, &[[0u32, 1, 3]], &ImportOptions { area_tolerance: t }).unwrap();
    assert_eq!(
        face2(AreaTolerance::Absolute(0.5)).degenerate_faces,
        vec![DegenerateFace {
            face: 0,
            area: 0.5,
            ratio: 0.25
        }]
    );
    assert_eq!(
        face2(AreaTolerance::Relative(0.25)).degenerate_faces.len(),
        1
    );
    assert!(face2(AreaTolerance::Absolute(0.4999))
        .degenerate_faces
        .is_empty());
    assert!(face2(AreaTolerance::Relative(0.2499))
        .degenerate_faces
        .is_empty());
}

#[test]
fn the_default_test_is_scale_aware() {
    use crate::degeneracy::AreaTolerance;
    // A vertex at the midpoint of edge 0-1 as written with 9 decimals: area about 1e-17 at unit
    // edge length, degenerate by default, not with an absolute 0.
    let flat = [[0.1, 0.2, 0.3], [0.3, 0.5, 0.7], [0.2, 0.35, 0.5]];
    let r = inspect(&flat, &[[0u32, 1, 2]], &opts()).unwrap();
    assert_eq!(r.degenerate_faces.len(), 1);
    assert!(r.degenerate_faces[0].area < 1e-15 && r.degenerate_faces[0].area > 0.0);
    let exact = ImportOptions {
        area_tolerance: AreaTolerance::Absolute(0.0),
    };
    assert!(inspect(&flat, &[[0u32, 1, 2]], &exact)
        .unwrap()
        .degenerate_faces
        .is_empty());
    // A valid triangle at 1e-160 (area 5e-321) is not degenerate, and repair keeps it.
    let tiny = [[0.0, 0.0, 0.0], [1e-160, 0.0, 0.0], [0.0, 1e-160, 0.0]];
    assert!(inspect(&tiny, &[[0u32, 1, 2]], &opts())
        .unwrap()
        .degenerate_faces
        .is_empty());
    let fixed = import_repair(&tiny, &[[0u32, 1, 2]], &opts()).unwrap();
    assert_eq!(fixed.mesh.n_faces(), 1);
    assert!(fixed.report.dropped_faces.is_empty());
}

#[test]
fn invalid_tolerance_is_an_error() {
    use crate::degeneracy::AreaTolerance;
    let p = [[0.0, 0.0, 0.0]];
    let f: [[u32; 3]; 0] = [];
    for t in [-1.0, f64::NAN, f64::INFINITY] {
        for tol in [AreaTolerance::Absolute(t), AreaTolerance::Relative(t)] {
            assert!(matches!(
                inspect(
                    &p,
                    &f,
                    &ImportOptions {
                        area_tolerance: tol
                    }
                ),
                Err(ImportError::InvalidOptions(_))
            ));
        }
    }
}

#[test]
fn duplicate_faces_are_grouped_in_either_winding() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let r = inspect(
        &p,
        &[[0u32, 1, 2], [2, 1, 0], [0, 1, 3], [1, 2, 0], [3, 0, 1]],
        &opts(),
    )
    .unwrap();
    assert_eq!(r.duplicate_faces, vec![vec![0, 1, 3], vec![2, 4]]);
}

#[test]
fn three_faces_on_an_edge_are_a_non_manifold_edge() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let r = inspect(&p, &[[0u32, 1, 2], [1, 0, 3], [0, 1, 4]], &opts()).unwrap();
    assert_eq!(
        r.non_manifold_edges,
        vec![NonManifoldEdge {
            vertices: [0, 1],
            faces: vec![0, 1, 2]
        }]
    );
    // Like libigl's is_vertex_manifold: the faces are linked through the edge, one fan each.
    assert!(r.non_manifold_vertices.is_empty());
    assert_eq!(r.edges, 7);
}

#[test]
fn bowties_count_their_fans() {
    // Three triangles meeting only at vertex 0.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [-1.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
    ];
    let r = inspect(&p, &[[0u32, 1, 2], [0, 4, 3], [0, 5, 6]], &opts()).unwrap();
    assert_eq!(
        r.non_manifold_vertices,
        vec![NonManifoldVertex { vertex: 0, fans: 3 }]
    );
    // One component and one boundary-edge graph component, both through the shared vertex.
    assert_eq!((r.components, r.boundary_loops), (1, 1));
    // Closing two of the fans into one (a face sharing edges 0-2 and 0-4) leaves 2 fans.
    let r = inspect(
        &p,
        &[[0u32, 1, 2], [0, 4, 3], [0, 5, 6], [0, 2, 4]],
        &opts(),
    )
    .unwrap();
    assert_eq!(
        r.non_manifold_vertices,
        vec![NonManifoldVertex { vertex: 0, fans: 2 }]
    );
}

#[test]
fn orientation_conflicts_name_the_shared_directed_edge() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let r = inspect(&p, &[[0u32, 1, 2], [1, 2, 3]], &opts()).unwrap();
    assert_eq!(
        r.orientation_conflicts,
        vec![OrientationConflict {
            vertices: [1, 2],
            faces: [0, 1]
        }]
    );
    let r = inspect(&p, &[[0u32, 1, 2], [2, 1, 3]], &opts()).unwrap();
    assert!(r.is_clean());
}

#[test]
fn unreferenced_vertices_are_listed_and_not_components() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [5.0, 5.0, 5.0],
        [6.0, 5.0, 5.0],
    ];
    let r = inspect(&p, &[[0u32, 1, 2]], &opts()).unwrap();
    assert_eq!(r.unreferenced_vertices, vec![3, 4]);
    assert_eq!(r.components, 1);
    assert_eq!(r.euler_characteristic, 5 - 3 + 1);
}

#[test]
fn separate_pieces_count_components_and_boundary_loops() {
    // A 2x2 quad grid (one boundary loop) plus a separate triangle.
    let mut p = Vec::new();
    for y in 0..3 {
        for x in 0..3 {
            p.push([f64::from(x), f64::from(y), 0.0]);
        }
    }
    p.extend([[9.0, 0.0, 0.0], [10.0, 0.0, 0.0], [9.0, 1.0, 0.0]]);
    let mut f = Vec::new();
    for y in 0..2u32 {
        for x in 0..2u32 {
            let a = y * 3 + x;
            f.push([a, a + 1, a + 4]);
            f.push([a, a + 4, a + 3]);
        }
    }
    f.push([9, 10, 11]);
    let r = inspect(&p, &f, &opts()).unwrap();
    assert!(r.is_clean(), "{r}");
    assert_eq!(
        (r.components, r.boundary_loops, r.boundary_edges),
        (2, 2, 8 + 3)
    );
    // Grid: V 9, E 16, F 8 (disk, chi 1); triangle chi 1.
    assert_eq!((r.edges, r.euler_characteristic), (16 + 3, 2));
}

#[test]
fn moebius_band_has_an_orientation_conflict() {
    let (p, f) = moebius(6, 2);
    let r = inspect(&p, &f, &opts()).unwrap();
    assert!(!r.orientation_conflicts.is_empty());
    assert!(r.non_manifold_edges.is_empty() && r.non_manifold_vertices.is_empty());
    // A Moebius band has Euler characteristic 0 and one boundary loop.
    assert_eq!((r.euler_characteristic, r.boundary_loops), (0, 1));
}

#[test]
fn the_display_summary_names_the_first_defect() {
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let r = inspect(&p, &[[0u32, 1, 9]], &opts()).unwrap();
    assert!(r.to_string().contains("face 0 corner 2 = 9"), "{r}");
}

// ----- strict -----

#[test]
fn strict_accepts_clean_input_keeping_numbering() {
    let (p, f) = tetrahedron();
    let m = import_strict(&p, &f, &opts()).unwrap();
    for (i, t) in f.iter().enumerate() {
        assert_eq!(
            m.face_vertices(FaceId(i as u32)).map(|v| v.index() as u32),
            *t
        );
    }
}

#[test]
fn strict_refuses_each_defect_class() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let cases: [&[[i64; 3]]; 5] = [
        &[[0, 1, 2], [2, 1, 3], [0, 1, 4]],
        &[[0, 1, 2], [1, 2, 3]],
        &[[0, 1, 2]],
        &[[0, 1, 2], [2, 1, 0], [2, 1, 3]],
        &[[0, 1, 1], [2, 1, 3]],
    ];
    for f in cases {
        assert!(
            matches!(import_strict(&p, f, &opts()), Err(ImportError::Defects(_))),
            "{f:?}"
        );
    }
}

// ----- repair -----

#[test]
fn repair_of_clean_input_is_a_noop_with_identity_maps() {
    let (p, f) = tetrahedron();
    let r = import_repair(&p, &f, &opts()).unwrap();
    assert!(r.report.is_noop(), "{:?}", r.report);
    assert_eq!(r.vertex_map, vec![0, 1, 2, 3]);
    assert_eq!(r.face_map, vec![0, 1, 2, 3]);
    check_repaired(&p, &widen(&f), &r);
}

#[test]
fn repair_drops_bad_faces_with_reasons() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [2.0, 0.0, 0.0],
        [f64::NAN, 0.0, 0.0],
    ];
    let f: Vec<[i64; 3]> = vec![
        [0, 1, 2],
        [0, 1, 7],
        [1, 1, 2],
        [0, 1, 3],
        [1, 2, 4],
        [2, 1, 0],
    ];
    let r = import_repair(&p, &f, &opts()).unwrap();
    assert_eq!(
        drop_reasons(&r.report),
        vec![
            (
                1,
                DropReason::OutOfRange {
                    corner: 2,
                    value: 7
                }
            ),
            (2, DropReason::RepeatedVertex { vertex: 1 }),
            (3, DropReason::Degenerate { area: 0.0 }),
            (4, DropReason::NonFiniteVertex { vertex: 4 }),
            (5, DropReason::Duplicate { of: 0 }),
        ]
    );
    assert_eq!(r.face_map, vec![0]);
    assert_eq!(r.report.dropped_vertices, vec![3, 4]);
    check_repaired(&p, &f, &r);
}

#[test]
fn repair_splits_a_bowtie() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.5, 1.0, 0.0],
        [0.0, 2.0, 0.0],
        [1.0, 2.0, 0.0],
    ];
    let f = [[0u32, 1, 2], [2, 4, 3]];
    let r = import_repair(&p, &f, &opts()).unwrap();
    assert_eq!(
        r.report.split_vertices,
        vec![SplitVertex {
            vertex: 2,
            copies: vec![2, 3]
        }]
    );
    assert_eq!(r.report.after.components, 2);
    check_repaired(&p, &widen(&f), &r);
}

#[test]
fn repair_separates_the_pages_of_a_non_manifold_edge() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let f = [[0u32, 1, 2], [1, 0, 3], [0, 1, 4]];
    let r = import_repair(&p, &f, &opts()).unwrap();
    assert_eq!(r.mesh.n_vertices(), 9);
    assert_eq!(r.report.after.components, 3);
    assert!(r.report.detached_faces.is_empty());
    check_repaired(&p, &widen(&f), &r);
}

#[test]
fn two_tetrahedra_on_one_edge_stay_closed_after_repair() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, -1.0],
    ];
    // Tetrahedron A = (0, 1, 2, 3) and B = (0, 1, 4, 5) (A turned half around the x axis),
    // both outward.
    let f = [
        [0u32, 2, 1],
        [0, 1, 3],
        [1, 2, 3],
        [0, 3, 2],
        [0, 4, 1],
        [0, 1, 5],
        [1, 4, 5],
        [0, 5, 4],
    ];
    let before = inspect(&p, &f, &opts()).unwrap();
    assert_eq!(before.non_manifold_edges.len(), 1);
    let r = import_repair(&p, &f, &opts()).unwrap();
    let a = &r.report.after;
    assert_eq!(
        (
            a.vertices,
            a.components,
            a.boundary_loops,
            a.euler_characteristic
        ),
        (8, 2, 0, 4)
    );
    assert!(r.report.flipped_faces.is_empty());
    check_repaired(&p, &widen(&f), &r);
}

#[test]
fn repair_makes_orientation_consistent_from_the_smallest_face() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let f = [[0u32, 1, 2], [1, 2, 3]];
    let r = import_repair(&p, &f, &opts()).unwrap();
    assert_eq!(r.report.flipped_faces, vec![1]);
    assert_eq!(r.corner_map, vec![[0, 1, 2], [0, 2, 1]]);
    assert_eq!(
        r.mesh.face_vertices(FaceId(1)).map(|v| v.index()),
        [1, 3, 2]
    );
    check_repaired(&p, &widen(&f), &r);
}

#[test]
fn repair_turns_closed_components_outward() {
    let (p, f) = tetrahedron();
    let inward: Vec<[u32; 3]> = f.iter().map(|t| [t[0], t[2], t[1]]).collect();
    assert!(signed_volume(&p, &inward) < 0.0);
    let r = import_repair(&p, &inward, &opts()).unwrap();
    assert_eq!(r.report.outward_flipped_components, vec![0]);
    let (op, of) = r.mesh.to_triangles();
    assert!((signed_volume(&op, &of) - 1.0 / 6.0).abs() < 1e-15);
    check_repaired(&p, &widen(&inward), &r);
}

#[test]
fn moebius_bands_are_cut_until_orientable() {
    for rows in [2, 3, 4] {
        let (p, f) = moebius(7, rows);
        let r = import_repair(&p, &f, &opts()).unwrap();
        assert!(!r.report.cut_edges.is_empty(), "rows {rows}");
        assert!(r.report.dropped_faces.is_empty());
        assert_eq!(r.mesh.n_faces(), f.len());
        check_repaired(&p, &widen(&f), &r);
    }
}

#[test]
fn repair_keeps_the_first_of_a_duplicated_pair() {
    // A "pillow": the same triangle twice in opposite windings.
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let f = [[0u32, 1, 2], [0, 2, 1]];
    let r = import_repair(&p, &f, &opts()).unwrap();
    assert_eq!(r.face_map, vec![0]);
    check_repaired(&p, &widen(&f), &r);
}

#[test]
fn repair_of_nothing_is_an_empty_valid_mesh() {
    let p: [[f32; 3]; 0] = [];
    let f: [[i32; 3]; 0] = [];
    let r = import_repair(&p, &f, &opts()).unwrap();
    assert_eq!((r.mesh.n_vertices(), r.mesh.n_faces()), (0, 0));
    r.mesh.validate().unwrap();
}

fn soup() -> impl Strategy<Value = (Vec<[f64; 3]>, Vec<[i64; 3]>)> {
    (0usize..9).prop_flat_map(|n| {
        let coord = prop_oneof![8 => (-2i32..3).prop_map(f64::from), 1 => Just(f64::NAN)];
        let idx = -1i64..(n as i64 + 1);
        (
            proptest::collection::vec([coord.clone(), coord.clone(), coord], n),
            proptest::collection::vec([idx.clone(), idx.clone(), idx], 0..24),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]
    #[test]
    fn random_soups_never_panic_and_repair_always_validates((p, f) in soup()) {
        let report = inspect(&p, &f, &opts()).unwrap();
        let strict = import_strict(&p, &f, &opts());
        prop_assert_eq!(strict.is_ok(), report.is_clean());
        let r = import_repair(&p, &f, &opts()).unwrap();
        check_repaired(&p, &f, &r);
        // The safety net never fires: the repair steps alone give a valid mesh.
        prop_assert!(r.report.detached_faces.is_empty());
        prop_assert_eq!(&r.report.before, &report);
        // Repairing a repaired mesh changes nothing.
        let (op, of) = r.mesh.to_triangles();
        let again = import_repair(&op, &of, &opts()).unwrap();
        prop_assert!(again.report.is_noop(), "{:?}", again.report);
    }

    #[test]
    fn dense_soups_on_few_vertices_repair_to_validated_meshes(
        p in proptest::collection::vec([-3i32..4, -3i32..4, -3i32..4], 4..7),
        f in proptest::collection::vec([0u32..6, 0u32..6, 0u32..6], 0..48),
    ) {
        let p: Vec<[f64; 3]> = p.iter().map(|q| q.map(f64::from)).collect();
        let f: Vec<[u32; 3]> = f.iter().map(|t| t.map(|i| i % p.len() as u32)).collect();
        let r = import_repair(&p, &f, &opts()).unwrap();
        check_repaired(&p, &widen(&f), &r);
        prop_assert!(r.report.detached_faces.is_empty());
    }

    #[test]
    fn random_moebius_and_grids_repair_to_validated_meshes(cols in 3usize..9, rows in 2usize..5) {
        let (p, f) = moebius(cols, rows);
        let r = import_repair(&p, &f, &opts()).unwrap();
        check_repaired(&p, &widen(&f), &r);
    }
}

// ----- OBJ -----

#[test]
fn obj_polygons_fan_triangulate_and_relative_indices_resolve() {
    let d = parse_obj(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nf 1 2 3 4 5\nf -1 -2 -3\n")
        .unwrap();
    assert_eq!(d.faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [4, 3, 2]]);
    assert_eq!(d.face_lines, vec![6, 6, 6, 7]);
}

#[test]
fn obj_bad_indices_reach_the_defect_report() {
    let d = parse_obj(b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 0 1 2\nf 1 2 9\nf 1 2 3\n").unwrap();
    assert_eq!(d.faces, vec![[-1, 0, 1], [0, 1, 8], [0, 1, 2]]);
    let r = inspect(&d.positions, &d.faces, &opts()).unwrap();
    assert_eq!(r.out_of_range_indices.len(), 2);
    assert_eq!(r.nonfinite_vertices, vec![2]);
}

#[test]
fn obj_parse_errors_name_the_line() {
    for (text, line) in [
        (&b"v 0 0 0\nv 1 x 0\n"[..], 2),
        (b"v 0 0\n", 1),
        (b"v 0 0 0\nv 1 0 0\nf 1 2\n", 3),
        (b"v 0 0 0\nf 1/2/3/4 1 1\n", 2),
        (b"\xff\n", 1),
        (b"v 0 0 0\nvt 0 0\nf 1/1 1/1 1/1\nf 1 1 1\n", 4),
        (b"v 0 0 0\nf 1/a 1 1\n", 2),
    ] {
        let e = parse_obj(text).unwrap_err();
        let l = match e {
            ObjError::Parse { line, .. } | ObjError::MixedTexcoords { line } => line,
            ObjError::Io { .. } => unreachable!(),
        };
        assert_eq!(l, line, "{}", String::from_utf8_lossy(text));
    }
}

#[test]
fn obj_texcoord_indices_out_of_range_are_an_error() {
    let d = parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/2\n").unwrap();
    let e = obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap_err();
    assert!(matches!(
        e,
        ImportError::TexcoordOutOfRange {
            face: 0,
            corner: 2,
            value: 1,
            n_texcoords: 1
        }
    ));
}

fn corner_uvs(m: &Mesh) -> Vec<[[u64; 2]; 3]> {
    let uv = m.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    m.faces()
        .map(|f| m.face_corners(f).map(|h| uv[h.index()].map(f64::to_bits)))
        .collect()
}

#[test]
fn obj_round_trip_is_lossless_with_seams_and_awkward_floats() {
    // A quad whose diagonal is a UV seam: 4 vertices, 6 texture coordinates.
    let text =
        b"v 0.1 -0.0 1e-310\nv 1.2345678901234567e29 0.30000000000000004 -2.5\nv 3.141592653589793 1 0\nv 0 1 7\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0.25 0.5\nvt 0.75 0.5\nvt 0.1 0.9\nf 1/1 2/2 3/3\nf 1/4 3/5 4/6\n";
    let d = parse_obj(text).unwrap();
    // Face 0 is 1e29 long and about 3 wide: flat by the default test, kept by an absolute one.
    let exact = ImportOptions {
        area_tolerance: crate::degeneracy::AreaTolerance::Absolute(0.0),
    };
    let m = obj_to_mesh(&d, ImportMode::Strict, &exact).unwrap().mesh;
    let mut out = Vec::new();
    write_obj(&m, &mut out).unwrap();
    let d2 = parse_obj(&out).unwrap();
    assert_eq!(
        d2.positions
            .iter()
            .map(|p| p.map(f64::to_bits))
            .collect::<Vec<_>>(),
        d.positions
            .iter()
            .map(|p| p.map(f64::to_bits))
            .collect::<Vec<_>>()
    );
    assert_eq!(d2.faces, d.faces);
    assert_eq!(d2.texcoords.len(), 6);
    let m2 = obj_to_mesh(&d2, ImportMode::Strict, &exact).unwrap().mesh;
    assert_eq!(corner_uvs(&m2), corner_uvs(&m));
    // Writing again gives the same bytes.
    let mut out2 = Vec::new();
    write_obj(&m2, &mut out2).unwrap();
    assert_eq!(out, out2);
}

#[test]
fn obj_repair_carries_uvs_through_flips() {
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nf 1/1 2/2 3/3\nf 2/2 3/3 4/4\n";
    let d = parse_obj(text).unwrap();
    let r = obj_to_mesh(&d, ImportMode::Repair, &opts()).unwrap();
    assert_eq!(r.report.flipped_faces, vec![1]);
    let uv = r.mesh.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    // Every corner's UV equals the texture coordinate of its vertex (this file has no seams).
    for f in r.mesh.faces() {
        for (h, v) in r
            .mesh
            .face_corners(f)
            .into_iter()
            .zip(r.mesh.face_vertices(f))
        {
            assert_eq!(uv[h.index()], d.texcoords[v.index()]);
        }
    }
}

/// The FLAME template, read only when `FLAME_TEMPLATE_OBJ` names it (licensed data, never copied).
#[test]
fn flame_template_keeps_every_seam_and_round_trips() {
    let Ok(path) = std::env::var("FLAME_TEMPLATE_OBJ") else {
        eprintln!("FLAME_TEMPLATE_OBJ not set: skipped");
        return;
    };
    let d = read_obj(&path).unwrap();
    let tf = d.texcoord_faces.clone().unwrap();
    assert_eq!(
        (d.positions.len(), d.texcoords.len(), d.faces.len()),
        (5023, 5118, 9976)
    );
    // Counts from libigl / pymeshlab (see the oracle notes): 14995 edges, 3 components,
    // 2 boundary loops, Euler characteristic 4.
    let r = inspect(&d.positions, &d.faces, &opts()).unwrap();
    assert!(r.is_clean(), "{r}");
    assert_eq!(
        (
            r.edges,
            r.components,
            r.boundary_loops,
            r.euler_characteristic
        ),
        (14995, 3, 2, 4)
    );
    let m = obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap().mesh;
    let mut file_pairs: Vec<(i64, i64)> = d
        .faces
        .iter()
        .zip(&tf)
        .flat_map(|(v, t)| (0..3).map(move |k| (v[k], t[k])))
        .collect();
    file_pairs.sort_unstable();
    file_pairs.dedup();
    let uv = m.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    let mut mesh_pairs: Vec<(usize, [u64; 2])> = m
        .faces()
        .flat_map(|f| {
            m.face_corners(f)
                .into_iter()
                .zip(m.face_vertices(f))
                .collect::<Vec<_>>()
        })
        .map(|(h, v)| (v.index(), uv[h.index()].map(f64::to_bits)))
        .collect();
    mesh_pairs.sort_unstable();
    mesh_pairs.dedup();
    assert_eq!(mesh_pairs.len(), file_pairs.len());
    let mut out = Vec::new();
    write_obj(&m, &mut out).unwrap();
    let d2 = parse_obj(&out).unwrap();
    assert_eq!(d2.faces, d.faces);
    assert!(d2
        .positions
        .iter()
        .zip(&d.positions)
        .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    let m2 = obj_to_mesh(&d2, ImportMode::Strict, &opts()).unwrap().mesh;
    assert_eq!(corner_uvs(&m2), corner_uvs(&m));
}

#[test]
fn obj_writer_skips_deleted_elements_and_keeps_edited_uvs() {
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 0.5 0.5\n\
f 1/1 2/2 3/3\nf 3/3 2/2 4/4\nf 2/5 5/5 4/5\n";
    let d = parse_obj(text).unwrap();
    let mut m = obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap().mesh;
    let e = m
        .find_halfedge(crate::VertexId(1), crate::VertexId(2))
        .unwrap()
        .edge();
    m.split_edge(e, 0.25).unwrap();
    m.delete_face(FaceId(2)).unwrap();
    m.validate().unwrap();
    let mut out = Vec::new();
    write_obj(&m, &mut out).unwrap();
    let d2 = parse_obj(&out).unwrap();
    assert_eq!(
        (d2.positions.len(), d2.faces.len()),
        (m.n_vertices(), m.n_faces())
    );
    // Vertex 4 lost its only face but is still live: written, and unreferenced on re-import.
    let r2 = obj_to_mesh(&d2, ImportMode::Repair, &opts()).unwrap();
    assert_eq!(r2.report.dropped_vertices, vec![4]);
    assert!(r2.report.flipped_faces.is_empty() && r2.report.dropped_faces.is_empty());
    assert_eq!(corner_uvs(&r2.mesh), corner_uvs(&m));
}

#[test]
fn obj_lines_may_end_in_lf_crlf_or_a_lone_cr_and_errors_count_them_alike() {
    let body = [
        "v 0 0 0",
        "v 1 0 0",
        "v 0 1 0",
        "vt 0 0",
        "vt 1 0",
        "vt 0 1",
        "f 1/1 2/2 3/3",
    ];
    for end in ["\n", "\r\n", "\r"] {
        let text = body.join(end) + end;
        let d = parse_obj(text.as_bytes()).unwrap();
        assert_eq!(d.positions.len(), 3, "{end:?}");
        assert_eq!(d.faces, vec![[0, 1, 2]]);
        assert_eq!(d.texcoord_faces, Some(vec![[0, 1, 2]]));
        assert_eq!(d.face_lines, vec![7]);
        // A bad line is reported by the same number whatever the line ends.
        let bad = format!("{}{end}v 1 x 0{end}", body[..3].join(end));
        let e = parse_obj(bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 4"), "{end:?}: {e}");
    }
}

#[test]
fn faces_on_a_non_finite_texture_coordinate_are_dropped_or_refused() {
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt nan 0\nvt 1 0\nvt 0 1\nvt 1 inf\n\
f 1/3 2/2 3/3\nf 2/2 4/4 3/3\nf 1/1 3/3 2/2\n";
    let d = parse_obj(text).unwrap();
    // Face 2 repeats face 0's vertices reversed: a conflict either way; its NaN corner drops it.
    let r = obj_to_mesh(&d, ImportMode::Repair, &opts()).unwrap();
    assert_eq!(
        drop_reasons(&r.report),
        vec![
            (
                1,
                DropReason::NonFiniteTexcoord {
                    corner: 1,
                    texcoord: 3
                }
            ),
            (
                2,
                DropReason::NonFiniteTexcoord {
                    corner: 0,
                    texcoord: 0
                }
            ),
        ]
    );
    assert_eq!(r.mesh.n_faces(), 1);
    let uv = r.mesh.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    assert!(uv.iter().flatten().all(|x| x.is_finite()));
    assert!(matches!(
        obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap_err(),
        ImportError::TexcoordNonFinite {
            face: 1,
            corner: 1,
            texcoord: 3
        }
    ));
}
