//! Defect detection (`inspect`): one test per defect class on hand-built inputs whose answer is
//! known by construction.

use super::*;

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
