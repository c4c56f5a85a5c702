//! The import's degeneracy test and the remeshers agree: a flat face (a vertex on an edge, up to
//! rounding) that `inspect` reports is gone from the output of `correct`, isotropic remeshing
//! and repeated continuous remeshing steps, and none of them makes a new one.

use meshcore::degeneracy::AreaTolerance;
use meshcore::import::{inspect, ImportOptions};
use meshcore::remesh::continuous::{continuous_remesh_step, ContinuousParams, EdgeLength};
use meshcore::remesh::isotropic::{isotropic_remesh, IsotropicParams};
use meshcore::remesh::{correct_topology, CorrectionParams};
use meshcore::Mesh;

/// A disk of four faces: face 1 is flat, its vertex 2 sits on edge 0-1 up to the rounding of
/// 0.2, 0.35 and 0.5 (area about 1e-17 at unit edge length).
fn disk_with_flat_face() -> Mesh {
    let p = vec![
        [0.1, 0.2, 0.3],
        [0.3, 0.5, 0.7],
        [0.2, 0.35, 0.5],
        [0.6, -0.1, 0.3],
        [-0.2, 0.8, 0.6],
    ];
    let f = [[0u32, 1, 3], [0, 2, 1], [0, 4, 2], [2, 4, 1]];
    Mesh::from_triangles(p, &f).expect("a valid disk")
}

/// The faces of `m` the import's default test calls degenerate.
fn flat_faces(m: &Mesh) -> Vec<u32> {
    let p = &m.positions()[..m.n_vertices()];
    let f: Vec<[u32; 3]> = m
        .faces()
        .map(|f| m.face_vertices(f).map(|v| v.index() as u32))
        .collect();
    inspect(p, &f, &ImportOptions::default())
        .expect("inspect")
        .degenerate_faces
        .iter()
        .map(|d| d.face)
        .collect()
}

#[test]
fn the_input_has_one_flat_face_by_the_default_test_and_none_by_an_absolute_zero() {
    let m = disk_with_flat_face();
    assert_eq!(flat_faces(&m), vec![1]);
    let [a, b, c] = m.face_vertices(meshcore::FaceId(1)).map(|v| m.position(v));
    assert!(!AreaTolerance::Absolute(0.0).is_degenerate(a, b, c));
}

#[test]
fn correct_leaves_no_flat_face_even_with_a_zero_area_tolerance() {
    for tolerance in [0.0, 1e-6] {
        let mut params = CorrectionParams::new(0.25);
        params.area_tolerance = tolerance;
        let out = correct_topology(&disk_with_flat_face(), &params).expect("correct");
        assert!(out.mesh.validate().is_ok());
        assert_eq!(flat_faces(&out.mesh), Vec::<u32>::new(), "{:?}", out.report);
    }
}

#[test]
fn isotropic_remeshing_leaves_no_flat_face() {
    for target in [0.3, 0.1, 0.05] {
        let out = isotropic_remesh(&disk_with_flat_face(), &IsotropicParams::new(target))
            .expect("isotropic");
        assert!(out.mesh.validate().is_ok());
        assert_eq!(flat_faces(&out.mesh), Vec::<u32>::new(), "target {target}");
    }
}

#[test]
fn continuous_remeshing_steps_leave_no_flat_face() {
    let mut m = disk_with_flat_face();
    for _ in 0..5 {
        m = continuous_remesh_step(&m, &ContinuousParams::new(EdgeLength::Uniform(0.2)))
            .expect("continuous")
            .mesh;
        assert!(m.validate().is_ok());
    }
    assert_eq!(flat_faces(&m), Vec::<u32>::new());
}
