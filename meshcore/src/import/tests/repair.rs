//! Repair: every repair on hand-built inputs, and property tests on random face soups.

use super::*;
use crate::handles::FaceId;
use proptest::prelude::*;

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
