//! The forward pass against a direct dense transcription of the FLAME formulas (smplx's
//! `lbs`), written independently here: `v_shaped = T + S beta + E psi`,
//! `J = J_regressor v_shaped`, Rodrigues with `theta = |r + 1e-8|`, the `lrotmin` feature,
//! `G_k = G_parent [R_k | J_k - J_parent]`, `A_k = G_k - [0 | G_k J_k]`, `v' = sum_k w_vk A_k v`,
//! translation, eyelids.
#![allow(clippy::needless_range_loop)]

use rig::lbs::{forward, forward_batch, Frame, Params, PreparedIdentity};
use rig::model::HeadModel;
use rig::procedural::builtin_head;
use rig::synthetic::{synthetic_model, SplitMix64, SyntheticSize};

type M3 = [[f64; 3]; 3];

fn rodrigues(r: [f64; 3]) -> M3 {
    let t = ((r[0] + 1e-8).powi(2) + (r[1] + 1e-8).powi(2) + (r[2] + 1e-8).powi(2)).sqrt();
    let k = [r[0] / t, r[1] / t, r[2] / t];
    let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let kk: f64 = (0..3).map(|m| kx[i][m] * kx[m][j]).sum();
            out[i][j] = if i == j { 1.0 } else { 0.0 } + t.sin() * kx[i][j] + (1.0 - t.cos()) * kk;
        }
    }
    out
}

/// 4x4 matrices as row-major arrays.
fn mul4(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn reference(m: &HeadModel, p: &Params) -> Vec<[f64; 3]> {
    let n = m.n_vertices();
    let k = m.n_joints();
    let mut vs: Vec<[f64; 3]> = m.template().to_vec();
    for v in 0..n {
        for a in 0..3 {
            for (l, b) in p.shape.iter().enumerate() {
                vs[v][a] += m.shape_basis().get(v, a, l) * b;
            }
            for (l, e) in p.frame.expression.iter().enumerate() {
                vs[v][a] += m.expression_basis().get(v, a, l) * e;
            }
        }
    }
    let reg = m.joint_regressor().to_dense();
    let joints: Vec<[f64; 3]> = (0..k)
        .map(|j| {
            let mut c = [0.0; 3];
            for v in 0..n {
                for a in 0..3 {
                    c[a] += reg[[j, v]] * vs[v][a];
                }
            }
            c
        })
        .collect();
    let pose = if p.frame.pose.is_empty() {
        vec![0.0; 3 * k]
    } else {
        p.frame.pose.clone()
    };
    let rots: Vec<M3> = (0..k)
        .map(|j| rodrigues([pose[3 * j], pose[3 * j + 1], pose[3 * j + 2]]))
        .collect();
    let mut feat = Vec::new();
    for r in &rots[1..] {
        for i in 0..3 {
            for j in 0..3 {
                feat.push(r[i][j] - if i == j { 1.0 } else { 0.0 });
            }
        }
    }
    let mut vp = vs.clone();
    if m.has_pose_correctives() {
        for v in 0..n {
            for a in 0..3 {
                for (c, f) in feat.iter().enumerate() {
                    vp[v][a] += m.pose_basis().get(v, a, c) * f;
                }
            }
        }
    }
    let mut g: Vec<[[f64; 4]; 4]> = Vec::new();
    for j in 0..k {
        let rel = match m.parents()[j] {
            Some(q) => [
                joints[j][0] - joints[q][0],
                joints[j][1] - joints[q][1],
                joints[j][2] - joints[q][2],
            ],
            None => joints[j],
        };
        let mut local = [[0.0; 4]; 4];
        for i in 0..3 {
            for c in 0..3 {
                local[i][c] = rots[j][i][c];
            }
            local[i][3] = rel[i];
        }
        local[3][3] = 1.0;
        g.push(match m.parents()[j] {
            Some(q) => mul4(&g[q], &local),
            None => local,
        });
    }
    let a: Vec<[[f64; 4]; 4]> = g
        .iter()
        .zip(&joints)
        .map(|(gk, jk)| {
            let mut ak = *gk;
            for i in 0..3 {
                ak[i][3] -= (0..3).map(|c| gk[i][c] * jk[c]).sum::<f64>();
            }
            ak
        })
        .collect();
    let w = m.skin_weights().to_dense();
    (0..n)
        .map(|v| {
            let mut t = [[0.0; 4]; 3];
            for j in 0..k {
                for i in 0..3 {
                    for c in 0..4 {
                        t[i][c] += w[[v, j]] * a[j][i][c];
                    }
                }
            }
            let mut out = [0.0; 3];
            for i in 0..3 {
                out[i] = t[i][0] * vp[v][0]
                    + t[i][1] * vp[v][1]
                    + t[i][2] * vp[v][2]
                    + t[i][3]
                    + p.frame.translation[i];
                if let Some(e) = m.eyelids() {
                    out[i] +=
                        e.right[v][i] * p.frame.eyelids[1] + e.left[v][i] * p.frame.eyelids[0];
                }
            }
            out
        })
        .collect()
}

fn random_params(m: &HeadModel, rng: &mut SplitMix64, eyelids: bool) -> Params {
    Params {
        shape: (0..m.n_shape()).map(|_| rng.symmetric(2.0)).collect(),
        frame: Frame {
            expression: (0..m.n_expression()).map(|_| rng.symmetric(2.0)).collect(),
            pose: (0..m.n_pose()).map(|_| rng.symmetric(0.5)).collect(),
            translation: [rng.symmetric(0.1), rng.symmetric(0.1), rng.symmetric(0.1)],
            eyelids: if eyelids {
                [rng.uniform(), rng.uniform()]
            } else {
                [0.0; 2]
            },
        },
    }
}

fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |i| (p[i] - q[i]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn matches_the_dense_reference_on_a_synthetic_flame_layout_model() {
    let size = SyntheticSize {
        vertices: 300,
        shape: 12,
        expression: 7,
        joints: 5,
    };
    for f32_bases in [false, true] {
        let m = synthetic_model(size, 3, f32_bases);
        let mut rng = SplitMix64::new(11);
        for _ in 0..4 {
            let p = random_params(&m, &mut rng, false);
            let ours = forward::<f64>(&m, &p).unwrap().vertices;
            let d = max_diff(&ours, &reference(&m, &p));
            assert!(d < 1e-14, "f32 bases {f32_bases}: max difference {d}");
        }
    }
}

#[test]
fn matches_the_dense_reference_on_the_builtin_head_with_eyelids() {
    let m = builtin_head();
    let mut rng = SplitMix64::new(5);
    let p = random_params(m, &mut rng, true);
    let ours = forward::<f64>(m, &p).unwrap().vertices;
    let d = max_diff(&ours, &reference(m, &p));
    assert!(d < 1e-13, "max difference {d}");
}

#[test]
fn the_batched_product_matches_single_frames() {
    let m = synthetic_model(
        SyntheticSize {
            vertices: 500,
            shape: 10,
            expression: 20,
            joints: 5,
        },
        9,
        false,
    );
    let mut rng = SplitMix64::new(2);
    let shape: Vec<f64> = (0..10).map(|_| rng.symmetric(1.0)).collect();
    let frames: Vec<Frame> = (0..37)
        .map(|_| random_params(&m, &mut rng, false).frame)
        .collect();
    let id = PreparedIdentity::new(&m, &shape).unwrap();
    let batch = id.frames::<f64>(&frames).unwrap();
    for (f, b) in frames.iter().zip(&batch) {
        let single = id.frame::<f64>(f).unwrap();
        assert!(max_diff(&single.vertices, &b.vertices) < 1e-15);
        assert_eq!(single.joints, b.joints);
    }
    let params: Vec<Params> = frames
        .iter()
        .map(|f| Params {
            shape: shape.clone(),
            frame: f.clone(),
        })
        .collect();
    let batch2 = forward_batch::<f64>(&m, &params).unwrap();
    for (p, b) in params.iter().zip(&batch2) {
        assert_eq!(
            &forward::<f64>(&m, p).unwrap(),
            b,
            "forward_batch equals forward exactly"
        );
    }
}

#[test]
fn errors_name_the_offending_parameter() {
    let m = builtin_head();
    let too_many = Params {
        shape: vec![0.0; m.n_shape() + 1],
        ..Default::default()
    };
    assert!(matches!(
        forward::<f64>(m, &too_many),
        Err(rig::lbs::LbsError::TooManyCoefficients { part: "shape", .. })
    ));
    let bad_pose = Params {
        frame: Frame {
            pose: vec![0.0; 7],
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(matches!(
        forward::<f64>(m, &bad_pose),
        Err(rig::lbs::LbsError::PoseLength {
            expected: 15,
            found: 7
        })
    ));
    let nan = Params {
        frame: Frame {
            expression: vec![0.0, f64::NAN],
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(matches!(
        forward::<f64>(m, &nan),
        Err(rig::lbs::LbsError::NonFinite {
            part: "expression",
            index: 1
        })
    ));
    let synth = synthetic_model(
        SyntheticSize {
            vertices: 10,
            shape: 1,
            expression: 1,
            joints: 2,
        },
        1,
        false,
    );
    let lids = Params {
        frame: Frame {
            eyelids: [1.0, 0.0],
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(matches!(
        forward::<f64>(&synth, &lids),
        Err(rig::lbs::LbsError::NoEyelids)
    ));
    let id = PreparedIdentity::new(m, &[]).unwrap();
    let mut short = vec![[0.0f64; 3]; 3];
    assert!(matches!(
        id.frame_into(&Frame::default(), &mut short),
        Err(rig::lbs::LbsError::OutputLength { .. })
    ));
}
