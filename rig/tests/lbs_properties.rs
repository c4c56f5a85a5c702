//! Properties of the forward pass and of the model checks.
#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use rig::lbs::{forward, forward_batch, rodrigues, Frame, Params, PreparedIdentity};
use rig::model::{Basis, HeadModel, HeadModelParts, ModelError};
use rig::synthetic::{synthetic_model, SyntheticSize};
use std::sync::OnceLock;

fn small() -> &'static HeadModel {
    static M: OnceLock<HeadModel> = OnceLock::new();
    M.get_or_init(|| {
        synthetic_model(
            SyntheticSize {
                vertices: 200,
                shape: 6,
                expression: 5,
                joints: 5,
            },
            4,
            false,
        )
    })
}

fn coeffs(n: usize, a: f64) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-a..a, n)
}

fn max_diff<T: Copy + Into<f64>>(a: &[[T; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |i| (p[i].into() - q[i]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn zero_pose_and_zero_coefficients_give_the_template() {
    for m in [small(), rig::procedural::builtin_head()] {
        let p = forward::<f64>(m, &Params::default()).unwrap();
        // Rodrigues' 1e-8 offset leaves the identity up to ~1e-16.
        assert!(max_diff(&p.vertices, m.template()) < 1e-15);
        for (j, r) in p.joints.positions.iter().zip(m.rest_joints()) {
            assert!((0..3).all(|a| (j[a] - r[a]).abs() < 1e-15));
        }
    }
}

#[test]
fn weights_stay_a_partition_of_unity() {
    for m in [small(), rig::procedural::builtin_head()] {
        let w = m.skin_weights();
        for (v, row) in w.outer_iterator().enumerate() {
            let s: f64 = row.data().iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "vertex {v}: {s}");
            assert!(row.data().iter().all(|&x| x >= 0.0));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn a_global_rotation_rotates_everything_rigidly(
        shape in coeffs(6, 2.0), expr in coeffs(5, 2.0), rest in coeffs(12, 0.5), r in coeffs(3, 2.0)
    ) {
        let m = small();
        let mut pose = r.clone();
        pose.extend(&rest);
        let base = forward::<f64>(m, &Params { shape: shape.clone(), frame: Frame { expression: expr.clone(), pose: { let mut p = vec![0.0; 3]; p.extend(&rest); p }, ..Default::default() } }).unwrap();
        let rot = forward::<f64>(m, &Params { shape, frame: Frame { expression: expr, pose, ..Default::default() } }).unwrap();
        // With the root rotated by R (about the root joint J0): v' = R (v - J0) + J0, where the
        // unrotated root's own Rodrigues matrix is the identity up to 1e-16.
        let rm = rodrigues([r[0], r[1], r[2]]);
        let root = base.joints.positions[0];
        for (a, b) in base.vertices.iter().zip(&rot.vertices) {
            let d = nalgebra::Vector3::new(a[0] - root[0], a[1] - root[1], a[2] - root[2]);
            let e = rm * d;
            for i in 0..3 {
                prop_assert!((e[i] + root[i] - b[i]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn joints_are_linear_in_the_coefficients(
        s1 in coeffs(6, 2.0), s2 in coeffs(6, 2.0), e1 in coeffs(5, 2.0), e2 in coeffs(5, 2.0), a in -2.0..2.0f64
    ) {
        let m = small();
        let j = |s: &[f64], e: &[f64]| forward::<f64>(m, &Params { shape: s.to_vec(), frame: Frame { expression: e.to_vec(), ..Default::default() } }).unwrap().joints.positions;
        let mix = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p + a * q).collect::<Vec<_>>();
        let j0 = j(&[], &[]);
        let j1 = j(&s1, &e1);
        let j2 = j(&s2, &e2);
        let jm = j(&mix(&s1, &s2), &mix(&e1, &e2));
        for k in 0..m.n_joints() {
            for i in 0..3 {
                // J(x + a y) - J(0) = (J(x) - J(0)) + a (J(y) - J(0))
                let expect = j1[k][i] + a * (j2[k][i] - j0[k][i]);
                prop_assert!((jm[k][i] - expect).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn f32_output_is_the_f64_output_rounded(
        shape in coeffs(6, 2.0), expr in coeffs(5, 2.0), pose in coeffs(15, 0.5)
    ) {
        let m = small();
        let p = Params { shape, frame: Frame { expression: expr, pose, ..Default::default() } };
        let a = forward::<f64>(m, &p).unwrap();
        let b = forward::<f32>(m, &p).unwrap();
        for (x, y) in a.vertices.iter().zip(&b.vertices) {
            for i in 0..3 {
                prop_assert_eq!(x[i] as f32, y[i]);
            }
        }
    }

    #[test]
    fn f32_bases_stay_close_to_f64_bases(
        shape in coeffs(6, 2.0), expr in coeffs(5, 2.0), pose in coeffs(15, 0.5)
    ) {
        let m = small();
        let m32 = m.with_f32_bases();
        let p = Params { shape, frame: Frame { expression: expr, pose, ..Default::default() } };
        let a = forward::<f64>(m, &p).unwrap();
        let b = forward::<f64>(&m32, &p).unwrap();
        // Basis entries are at most 1e-3 (rounding error 6e-11 each), coefficients at most 2,
        // 11 components: the offsets differ by less than 2e-9.
        prop_assert!(max_diff(&b.vertices, &a.vertices) < 2e-9);
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let m = rig::procedural::builtin_head();
    let frames: Vec<Frame> = (0..40)
        .map(|i| Frame {
            expression: vec![0.05 * i as f64; 5],
            pose: vec![0.01 * i as f64; 15],
            ..Default::default()
        })
        .collect();
    let params: Vec<Params> = frames
        .iter()
        .map(|f| Params {
            shape: vec![0.3; 4],
            frame: f.clone(),
        })
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let id = PreparedIdentity::new(m, &[0.3; 4]).unwrap();
            // A single frame of a model this size runs its vertex ranges in parallel.
            let single: Vec<_> = frames[..4]
                .iter()
                .map(|f| id.frame::<f64>(f).unwrap())
                .collect();
            (
                id.frames::<f64>(&frames).unwrap(),
                forward_batch::<f32>(m, &params).unwrap(),
                single,
            )
        })
    };
    let one = run(1);
    for t in [2, 3] {
        assert_eq!(run(t), one, "{t} threads");
    }
}

fn tiny_parts() -> HeadModelParts {
    let mut reg = sprs::TriMat::new((2, 3));
    let mut w = sprs::TriMat::new((3, 2));
    for v in 0..3 {
        reg.add_triplet(0, v, 1.0 / 3.0);
        reg.add_triplet(1, v, 1.0 / 3.0);
        w.add_triplet(v, 0, 0.5);
        w.add_triplet(v, 1, 0.5);
    }
    HeadModelParts {
        template: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        shape_basis: Basis::empty(3),
        expression_basis: Basis::empty(3),
        pose_basis: Basis::from_f64(3, 9, vec![0.0; 81]).unwrap(),
        joint_regressor: reg.to_csr(),
        parents: vec![None, Some(0)],
        skin_weights: w.to_csr(),
        faces: vec![[0, 1, 2]],
        uvs: None,
        regions: Default::default(),
        eyelids: None,
    }
}

#[test]
fn model_checks_name_the_offending_element() {
    assert!(HeadModel::new(tiny_parts()).is_ok());
    let mut p = tiny_parts();
    p.parents = vec![Some(1), None];
    assert_eq!(
        HeadModel::new(p).unwrap_err(),
        ModelError::ParentOrder {
            joint: 0,
            parent: 1
        }
    );
    let mut p = tiny_parts();
    let mut w = sprs::TriMat::new((3, 2));
    w.add_triplet(0, 0, 1.0);
    w.add_triplet(1, 0, 1.0);
    w.add_triplet(2, 0, 0.7);
    p.skin_weights = w.to_csr();
    assert!(matches!(
        HeadModel::new(p).unwrap_err(),
        ModelError::WeightSum { vertex: 2, .. }
    ));
    // A vertex with no weights at all: its sum reads 0, not the "-0" an empty float sum gives.
    let mut p = tiny_parts();
    let mut w = sprs::TriMat::new((3, 2));
    w.add_triplet(0, 0, 1.0);
    w.add_triplet(2, 1, 1.0);
    p.skin_weights = w.to_csr();
    let e = HeadModel::new(p).unwrap_err();
    assert!(matches!(e, ModelError::WeightSum { vertex: 1, sum } if sum.to_bits() == 0));
    assert!(e.to_string().contains("sum to 0,"), "{e}");
    let mut p = tiny_parts();
    p.faces = vec![[0, 1, 3]];
    assert!(matches!(
        HeadModel::new(p).unwrap_err(),
        ModelError::IndexOutOfRange {
            element: 0,
            index: 3,
            bound: 3,
            ..
        }
    ));
    let mut p = tiny_parts();
    p.template[1][2] = f64::INFINITY;
    assert_eq!(
        HeadModel::new(p).unwrap_err(),
        ModelError::NonFinite {
            part: "template",
            element: 1
        }
    );
    let mut p = tiny_parts();
    p.shape_basis = Basis::from_f64(2, 1, vec![0.0; 6]).unwrap();
    assert!(matches!(
        HeadModel::new(p).unwrap_err(),
        ModelError::ShapeMismatch {
            part: "shape_basis",
            ..
        }
    ));
    let mut p = tiny_parts();
    p.pose_basis = Basis::from_f64(3, 4, vec![0.0; 36]).unwrap();
    assert!(matches!(
        HeadModel::new(p).unwrap_err(),
        ModelError::ShapeMismatch {
            part: "pose_basis",
            expected: 9,
            found: 4,
            ..
        }
    ));
    let mut p = tiny_parts();
    p.regions.insert("lips".into(), vec![0, 9]);
    assert!(matches!(
        HeadModel::new(p).unwrap_err(),
        ModelError::IndexOutOfRange {
            element: 1,
            index: 9,
            ..
        }
    ));
    assert!(matches!(
        Basis::from_f64(2, 2, vec![0.0; 5]),
        Err(ModelError::BasisLength { .. })
    ));
}
