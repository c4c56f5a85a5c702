//! The frame paths against each other: dispatched vs baseline instruction set, batch vs single
//! frame, reused vs fresh workspaces, and the buffer checks.

use super::*;
use crate::synthetic::{synthetic_model, SplitMix64, SyntheticSize};

fn random_frame(m: &HeadModel, rng: &mut SplitMix64, eyelids: bool) -> Frame {
    Frame {
        expression: (0..m.n_expression()).map(|_| rng.symmetric(2.0)).collect(),
        pose: (0..m.n_pose()).map(|_| rng.symmetric(0.5)).collect(),
        translation: [rng.symmetric(0.1), rng.symmetric(0.1), rng.symmetric(0.1)],
        eyelids: if eyelids {
            [rng.uniform(), rng.uniform()]
        } else {
            [0.0; 2]
        },
    }
}

fn bits<T: Copy + Into<f64>>(v: &[[T; 3]]) -> Vec<u64> {
    v.iter().flatten().map(|&x| x.into().to_bits()).collect()
}

/// 203 vertices: 25 full blocks and a partial one.
fn models() -> Vec<HeadModel> {
    let size = SyntheticSize {
        vertices: 203,
        shape: 4,
        expression: 9,
        joints: 5,
    };
    vec![
        synthetic_model(size, 8, false),
        synthetic_model(size, 8, true),
        crate::procedural::builtin_head().clone(),
    ]
}

#[test]
fn every_instruction_set_gives_the_same_bits() {
    for m in models() {
        let eyelids = m.eyelids().is_some();
        let mut rng = SplitMix64::new(21);
        let shape: Vec<f64> = (0..m.n_shape()).map(|_| rng.symmetric(1.0)).collect();
        let id = PreparedIdentity::new(&m, &shape).unwrap();
        for _ in 0..3 {
            let f = random_frame(&m, &mut rng, eyelids);
            let mut ws = FrameWorkspace::new();
            let mut best = vec![[0.0f64; 3]; m.n_vertices()];
            let mut base = best.clone();
            id.frame_with_arch(pulp::Arch::new(), &f, &mut ws, &mut best)
                .unwrap();
            id.frame_with_arch(pulp::Arch::Scalar, &f, &mut ws, &mut base)
                .unwrap();
            assert_eq!(bits(&best), bits(&base));
        }
    }
}

#[test]
fn a_batch_gives_the_bits_of_single_frames() {
    for m in models() {
        let eyelids = m.eyelids().is_some();
        let mut rng = SplitMix64::new(4);
        let id = PreparedIdentity::new(&m, &[0.4, -0.3]).unwrap();
        // More frames than fit one group, some without pose.
        let mut frames: Vec<Frame> = (0..19)
            .map(|_| random_frame(&m, &mut rng, eyelids))
            .collect();
        frames[3].pose.clear();
        frames[7].expression.truncate(2);
        let batch64 = id.frames::<f64>(&frames).unwrap();
        let batch32 = id.frames::<f32>(&frames).unwrap();
        for ((f, b64), b32) in frames.iter().zip(&batch64).zip(&batch32) {
            let s64 = id.frame::<f64>(f).unwrap();
            assert_eq!(bits(&s64.vertices), bits(&b64.vertices));
            assert_eq!(s64.joints, b64.joints);
            let s32 = id.frame::<f32>(f).unwrap();
            assert_eq!(bits(&s32.vertices), bits(&b32.vertices));
            // f32 output is the f64 output rounded once.
            for (a, b) in s32
                .vertices
                .iter()
                .flatten()
                .zip(s64.vertices.iter().flatten())
            {
                assert_eq!(*a, *b as f32);
            }
        }
    }
}

#[test]
fn a_reused_workspace_leaves_nothing_behind() {
    let m = &models()[0];
    let mut rng = SplitMix64::new(9);
    let id = PreparedIdentity::new(m, &[]).unwrap();
    let posed = random_frame(m, &mut rng, false);
    let rest = Frame {
        expression: vec![0.5],
        ..Default::default()
    };
    let mut ws = FrameWorkspace::new();
    let mut out = vec![[0.0f64; 3]; m.n_vertices()];
    id.frame_with(&posed, &mut ws, &mut out).unwrap();
    id.frame_with(&rest, &mut ws, &mut out).unwrap();
    let fresh = id.frame::<f64>(&rest).unwrap();
    assert_eq!(bits(&out), bits(&fresh.vertices));
    assert_eq!(ws.joints(), &fresh.joints);
}

#[test]
fn buffers_of_the_wrong_size_are_refused() {
    let m = &models()[0];
    let id = PreparedIdentity::new(m, &[]).unwrap();
    let mut short = vec![[0.0f64; 3]; m.n_vertices() - 1];
    assert_eq!(
        id.frame_into(&Frame::default(), &mut short),
        Err(LbsError::OutputLength {
            expected: m.n_vertices(),
            found: m.n_vertices() - 1
        })
    );
    let frames = vec![Frame::default(); 3];
    let mut outs = vec![vec![[0.0f64; 3]; m.n_vertices()]; 2];
    assert_eq!(
        id.frames_into(&frames, &mut outs),
        Err(LbsError::BatchLength {
            expected: 3,
            found: 2
        })
    );
    outs.push(short);
    assert!(matches!(
        id.frames_into(&frames, &mut outs),
        Err(LbsError::OutputLength { .. })
    ));
}

#[test]
fn a_model_without_correctives_or_expressions_is_still_skinned() {
    // One joint, no pose correctives (K = 1), no expressions: a rigid motion of the shape.
    let m = synthetic_model(
        SyntheticSize {
            vertices: 13,
            shape: 2,
            expression: 0,
            joints: 1,
        },
        3,
        true,
    );
    let id = PreparedIdentity::new(&m, &[1.0]).unwrap();
    let f = Frame {
        pose: vec![0.0, 0.0, std::f64::consts::FRAC_PI_2],
        translation: [1.0, 2.0, 3.0],
        ..Default::default()
    };
    let posed = id.frame::<f64>(&f).unwrap();
    let j = id.shaped_joints();
    for (v, p) in id.shaped().chunks_exact(3).zip(&posed.vertices) {
        // A quarter turn about z around the joint: (x, y) -> (-y, x).
        let expected = [
            j[0] - (v[1] - j[1]) + 1.0,
            j[1] + (v[0] - j[0]) + 2.0,
            v[2] + 3.0,
        ];
        for a in 0..3 {
            assert!((p[a] - expected[a]).abs() < 1e-7, "{p:?} vs {expected:?}");
        }
    }
    assert_eq!(posed, id.frames::<f64>(&[f]).unwrap().remove(0));
}

#[test]
fn finite_parameters_that_overflow_the_output_are_an_error_naming_the_frame() {
    let m = &models()[0];
    let id = PreparedIdentity::new(m, &[]).unwrap();
    // 1e39 is a finite f64 but past the range of f32.
    let far = Frame {
        translation: [1e39, 0.0, 0.0],
        ..Default::default()
    };
    assert!(id.frame::<f64>(&far).is_ok());
    assert_eq!(
        id.frame::<f32>(&far),
        Err(LbsError::NonFiniteResult {
            frame: 0,
            vertex: 0
        })
    );
    let frames = vec![Frame::default(), far.clone()];
    assert_eq!(
        id.frames::<f32>(&frames),
        Err(LbsError::NonFiniteResult {
            frame: 1,
            vertex: 0
        })
    );
    let batch: Vec<Params> = frames
        .iter()
        .map(|f| Params {
            frame: f.clone(),
            ..Default::default()
        })
        .collect();
    assert!(matches!(
        forward_batch::<f32>(m, &batch),
        Err(LbsError::NonFiniteResult { frame: 1, .. })
    ));
    // Huge but finite parameters of every kind either pose finitely or say so.
    for scale in [1e150, 1e300, 1.7e308] {
        let f = Frame {
            pose: vec![scale; 3 * m.n_joints()],
            expression: vec![scale; 2],
            translation: [scale; 3],
            ..Default::default()
        };
        match id.frame::<f64>(&f) {
            Ok(p) => assert!(p.vertices.iter().flatten().all(|x| x.is_finite())),
            Err(e) => assert!(matches!(e, LbsError::NonFiniteResult { .. }), "{e}"),
        }
    }
}
