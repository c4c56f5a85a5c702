//! The defining property of carrying a rig through a topology correction (`rig::rerig`): for
//! random identity, expression, pose, translation and eyelid parameters, in f64,
//! - the new rig's unposed mesh is `P` times the old rig's with the clipped offsets, and its skin
//!   weights are `P W`;
//! - its joints are the original model's (no offsets) for every parameter draw;
//! - its posed mesh is skinning with `P W` and the original joints applied to `P` times the old
//!   unposed mesh (skinning is bilinear: this is what "carried exactly" means), and every
//!   surviving vertex poses where the old rig with the offsets (and the new skeleton) poses it;
//! - eyes never move, clipping never exceeds a limit, two iterations compose.
//!
//! On the built-in head and on FLAME-size heads (400 components) with full-rank and with smooth
//! extra components; corrections with collapses are measured and bounded.

// Index loops over x/y/z read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

use meshlam_tests::uniform_noise;
use proptest::prelude::*;
use rig::carry::carry_points;
use rig::clip::OffsetLimits;
use rig::lbs::{forward, rodrigues, Frame, Params, PosedJoints};
use rig::model::{HeadModel, HeadModelParts};
use rig::regressor::JointTargets;
use rig::rerig::{rerig_loop, rerig_step, IterationOffsets, RerigParams, RerigStep};
use rig::synthetic::{flame_size_head, hair_offsets, ExtraBases, SplitMix64};
use sprs::CsMat;
use std::sync::OnceLock;

/// Random parameters: identity and expression uniform in `+-scale`, pose in `+-0.3` rad,
/// translation in `+-0.1`, eyelids in `[0, 1)` when the model has them.
fn random_params(model: &HeadModel, seed: u64, scale: f64) -> Params {
    let mut r = SplitMix64::new(seed);
    Params {
        shape: (0..model.n_shape()).map(|_| r.symmetric(scale)).collect(),
        frame: Frame {
            expression: (0..model.n_expression())
                .map(|_| r.symmetric(scale))
                .collect(),
            pose: (0..model.n_pose()).map(|_| r.symmetric(0.3)).collect(),
            translation: [r.symmetric(0.1), r.symmetric(0.1), r.symmetric(0.1)],
            eyelids: match model.eyelids() {
                Some(_) => [r.uniform(), r.uniform()],
                None => [0.0; 2],
            },
        },
    }
}

/// The old rig's unposed mesh, computed by hand: `T + D + S beta + E psi + posedirs f(theta)`.
fn unposed(model: &HeadModel, offsets: &[[f64; 3]], p: &Params) -> Vec<[f64; 3]> {
    let mut feature = Vec::new();
    if model.has_pose_correctives() {
        for j in 1..model.n_joints() {
            let r = rodrigues([
                p.frame.pose[3 * j],
                p.frame.pose[3 * j + 1],
                p.frame.pose[3 * j + 2],
            ]);
            for a in 0..3 {
                for b in 0..3 {
                    feature.push(r[(a, b)] - if a == b { 1.0 } else { 0.0 });
                }
            }
        }
    }
    let (s, e, q) = (
        model.shape_basis(),
        model.expression_basis(),
        model.pose_basis(),
    );
    (0..model.n_vertices())
        .map(|v| {
            let mut x = [0.0; 3];
            for a in 0..3 {
                x[a] = model.template()[v][a] + offsets[v][a];
                for (l, c) in p.shape.iter().enumerate() {
                    x[a] += s.get(v, a, l) * c;
                }
                for (l, c) in p.frame.expression.iter().enumerate() {
                    x[a] += e.get(v, a, l) * c;
                }
                for (l, c) in feature.iter().enumerate() {
                    x[a] += q.get(v, a, l) * c;
                }
            }
            x
        })
        .collect()
}

/// Skinning by hand: `sum_k w_vk A_k (x, 1) + translation`, then eyelids (given per vertex).
fn skin(
    x: &[[f64; 3]],
    w: &CsMat<f64>,
    joints: &PosedJoints,
    p: &Params,
    eyelids: Option<&rig::model::Eyelids>,
) -> Vec<[f64; 3]> {
    let w = w.to_csr();
    x.iter()
        .enumerate()
        .map(|(v, q)| {
            let mut out = p.frame.translation;
            for (k, &wk) in w.outer_view(v).unwrap().iter() {
                let a = &joints.transforms[k];
                for r in 0..3 {
                    out[r] +=
                        wk * (a[(r, 0)] * q[0] + a[(r, 1)] * q[1] + a[(r, 2)] * q[2] + a[(r, 3)]);
                }
            }
            if let Some(lids) = eyelids {
                let e = p.frame.eyelids;
                for r in 0..3 {
                    out[r] += lids.right[v][r] * e[1] + lids.left[v][r] * e[0];
                }
            }
            out
        })
        .collect()
}

fn max_dist(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

fn dense(m: &CsMat<f64>) -> Vec<f64> {
    m.to_csr().to_dense().iter().copied().collect()
}

/// For every input vertex with a survivor (an output row of `P` that is exactly that vertex),
/// the survivor.
fn survivors(p: &CsMat<f64>) -> Vec<Option<usize>> {
    let mut s = vec![None; p.cols()];
    for (i, row) in p.to_csr().outer_iterator().enumerate() {
        if row.nnz() == 1 && row.data()[0] == 1.0 {
            s[row.indices()[0]] = Some(i);
        }
    }
    s
}

/// What one step must reproduce, measured: the returned numbers are the largest deviations.
struct Measured {
    /// New joints vs the original model's joints (no offsets), metres.
    joints: f64,
    /// New posed mesh vs skinning with `P W` and the original joints of `P` times the old unposed.
    carried: f64,
    /// Surviving vertices: new posed vs the old rig with offsets and the new skeleton.
    survivors: f64,
    /// Every vertex: new posed vs `P` times the old rig's posed mesh with offsets (the
    /// second-order gap of bilinear skinning).
    pose_gap: f64,
}

/// Checks the exact identities (template, weights, eyes, clipping) and measures the others.
fn measure(original: &HeadModel, old: &HeadModel, step: &RerigStep, seeds: &[u64]) -> Measured {
    let new = &step.model;
    let p = &step.provenance;
    let d = &step.clipped_offsets;
    // Template = P (T + D), exactly up to rounding.
    let deformed: Vec<[f64; 3]> = old
        .template()
        .iter()
        .zip(d)
        .map(|(t, o)| [t[0] + o[0], t[1] + o[1], t[2] + o[2]])
        .collect();
    let carried_template = carry_points(p, &deformed).unwrap();
    assert!(max_dist(new.template(), &carried_template) <= 1e-12);
    // Weights = P W (no pruning).
    let pw = (&p.to_csr() * &old.skin_weights().to_csr()).to_csr();
    let diff = dense(new.skin_weights())
        .iter()
        .zip(dense(&pw))
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff <= 1e-12, "weights differ from P W by {diff}");
    // Clipping never exceeds a limit; eyes never move.
    let limits = OffsetLimits::meshlam().assign(old);
    for (v, o) in d.iter().enumerate() {
        assert!(o.iter().all(|x| x.abs() <= limits.limit[v]), "vertex {v}");
    }
    let surv = survivors(p);
    for name in ["left_eyeball", "right_eyeball"] {
        for &v in old.region(name).unwrap_or(&[]) {
            let i = surv[v as usize].expect("eyes are locked, so they survive");
            assert_eq!(new.template()[i], old.template()[v as usize]);
        }
    }
    // The old rig with the offsets and the new skeleton: template T + D, regressor J' P.
    let j_eq = (&new.joint_regressor().to_csr() * &p.to_csr()).to_csr();
    let mut parts: HeadModelParts = old.parts().clone();
    parts.template = deformed.clone();
    parts.joint_regressor = j_eq;
    let old_eq = HeadModel::new(parts).unwrap();
    let eyelids = new.eyelids();
    let mut m = Measured {
        joints: 0.0,
        carried: 0.0,
        survivors: 0.0,
        pose_gap: 0.0,
    };
    for &seed in seeds {
        let params = random_params(original, seed, 1.0);
        let want = forward::<f64>(original, &params).unwrap();
        let got = forward::<f64>(new, &params).unwrap();
        m.joints = m
            .joints
            .max(max_dist(&got.joints.positions, &want.joints.positions));
        let x = carry_points(p, &unposed(old, d, &params)).unwrap();
        let by_hand = skin(&x, &pw, &want.joints, &params, eyelids);
        m.carried = m.carried.max(max_dist(&got.vertices, &by_hand));
        let old_posed = forward::<f64>(&old_eq, &params).unwrap();
        for (v, s) in surv.iter().enumerate() {
            if let Some(i) = *s {
                m.survivors = m
                    .survivors
                    .max(max_dist(&[got.vertices[i]], &[old_posed.vertices[v]]));
            }
        }
        let carried_posed = carry_points(p, &old_posed.vertices).unwrap();
        m.pose_gap = m.pose_gap.max(max_dist(&got.vertices, &carried_posed));
    }
    m
}

fn flame_noise() -> &'static HeadModel {
    static M: OnceLock<HeadModel> = OnceLock::new();
    M.get_or_init(|| flame_size_head(3, ExtraBases::Noise))
}

fn flame_smooth() -> &'static HeadModel {
    static M: OnceLock<HeadModel> = OnceLock::new();
    M.get_or_init(|| flame_size_head(4, ExtraBases::Smooth))
}

fn is_split_only(step: &RerigStep) -> bool {
    survivors(&step.provenance).iter().all(Option::is_some)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn a_split_only_step_carries_the_builtin_rig_exactly(
        amplitude in 0.02f64..0.08,
        max_edge in 0.006f64..0.012,
        seed in any::<u64>(),
    ) {
        let head = rig::procedural::builtin_head();
        let offsets = hair_offsets(head, amplitude);
        let params = RerigParams { max_edge, ..RerigParams::default() };
        let step = rerig_step(head, &offsets, &JointTargets::of(head), &params).unwrap();
        prop_assert!(is_split_only(&step));
        prop_assert!(step.report.correction.splits > 0);
        prop_assert!(step.report.regressor.exact, "{:?}", step.report.regressor);
        let m = measure(head, head, &step, &[seed, seed ^ 1, seed ^ 2]);
        prop_assert!(m.joints <= 1e-9, "joints moved by {}", m.joints);
        prop_assert!(m.carried <= 1e-9, "carried skinning differs by {}", m.carried);
        prop_assert!(m.survivors <= 1e-9, "survivors moved by {}", m.survivors);
        // New vertices sit off the old posed surface by the bilinear gap only: small, not zero.
        prop_assert!(m.pose_gap <= 1e-3, "pose gap {}", m.pose_gap);
    }
}

#[test]
fn a_flame_size_rig_with_full_rank_components_is_carried_exactly() {
    let model = flame_noise();
    let step = rerig_step(
        model,
        &hair_offsets(model, 0.05),
        &JointTargets::of(model),
        &RerigParams::default(),
    )
    .unwrap();
    assert!(is_split_only(&step));
    let r = &step.report.regressor;
    assert!(r.exact, "{r:?}");
    // A joint whose vertices moved needs more than m = 1204 support vertices.
    assert!(r.joints.iter().any(|j| j.support > 1204));
    let m = measure(model, model, &step, &[11, 12]);
    assert!(m.joints <= 1e-9, "joints moved by {}", m.joints);
    assert!(
        m.carried <= 1e-9,
        "carried skinning differs by {}",
        m.carried
    );
    assert!(m.survivors <= 1e-9, "survivors moved by {}", m.survivors);
}

#[test]
fn smooth_components_leave_a_reported_joint_residual_that_bounds_the_joints() {
    let model = flame_smooth();
    let step = rerig_step(
        model,
        &hair_offsets(model, 0.05),
        &JointTargets::of(model),
        &RerigParams::default(),
    )
    .unwrap();
    let r = &step.report.regressor;
    // Numerically dependent constraints on every support: least squares, residual reported.
    assert!(r.joints.iter().any(|j| j.dependent_constraints > 0));
    assert!(r.max_residual <= 1e-9, "{r:?}");
    let m = measure(model, model, &step, &[21]);
    // Each constraint's residual times its coefficient (|c| <= 1), over 1204 constraints.
    let bound = 1204.0 * r.max_residual + 1e-12;
    assert!(m.joints <= bound, "joints moved by {} > {bound}", m.joints);
    assert!(
        m.carried <= bound + 1e-9,
        "carried skinning differs by {}",
        m.carried
    );
}

#[test]
fn two_iterations_compose_and_keep_the_skeleton() {
    let head = rig::procedural::builtin_head();
    // Under every limit in both iterations (a new vertex between the scalp and the face may
    // take the face's 3 mm limit in iteration 2).
    let d1 = hair_offsets(head, 0.015);
    let d2 = hair_offsets(head, 0.005);
    let given = [d1.clone(), d2.clone()];
    let out = rerig_loop(head, 2, &RerigParams::default(), |input| {
        Ok::<_, String>(IterationOffsets::Original(
            given[input.iteration - 1].clone(),
        ))
    })
    .unwrap();
    assert_eq!(out.steps.len(), 2);
    let p = &out.provenance;
    assert_eq!(
        (p.rows(), p.cols()),
        (out.model.n_vertices(), head.n_vertices())
    );
    for row in p.to_csr().outer_iterator() {
        let s: f64 = row.data().iter().sum();
        assert!((s - 1.0).abs() < 1e-12);
        assert!(row.data().iter().all(|&w| w >= 0.0));
    }
    // Nothing was clipped, so V_out = P_total (T + D1 + D2).
    assert!(out.steps.iter().all(|s| s.clip.clipped == 0));
    let total: Vec<[f64; 3]> = head
        .template()
        .iter()
        .zip(d1.iter().zip(&d2))
        .map(|(t, (a, b))| [t[0] + a[0] + b[0], t[1] + a[1] + b[1], t[2] + a[2] + b[2]])
        .collect();
    let want = carry_points(p, &total).unwrap();
    assert!(max_dist(out.model.template(), &want) <= 1e-12);
    assert!(out.steps[1].vertices_in == out.steps[0].vertices_out);
    for seed in [31, 32] {
        let params = random_params(head, seed, 1.0);
        let a = forward::<f64>(head, &params).unwrap();
        let b = forward::<f64>(&out.model, &params).unwrap();
        assert!(max_dist(&a.joints.positions, &b.joints.positions) <= 1e-9);
    }
    // Offsets given on the current mesh are taken as they are; a wrong row count is an error.
    let err = rerig_loop(head, 1, &RerigParams::default(), |_| {
        Ok::<_, String>(IterationOffsets::Current(vec![[0.0; 3]; 3]))
    })
    .unwrap_err();
    assert!(err.to_string().contains("3 rows"), "{err}");
}

#[test]
fn corrections_with_collapses_are_measured_and_bounded() {
    let head = rig::procedural::builtin_head();
    // Noise of the face limit at every vertex folds faces: the correction collapses some.
    let mut noise = uniform_noise(99);
    let offsets: Vec<[f64; 3]> = (0..head.n_vertices())
        .map(|_| [noise() * 0.003, noise() * 0.003, noise() * 0.003])
        .collect();
    let step = rerig_step(
        head,
        &offsets,
        &JointTargets::of(head),
        &RerigParams::default(),
    )
    .unwrap();
    let c = &step.report.correction;
    assert!(c.folds_fixed_by_collapse + c.removed_faces > 0, "{c:?}");
    assert!(!is_split_only(&step));
    let r = &step.report.regressor;
    assert!(r.max_residual <= 1e-9, "{r:?}");
    let m = measure(head, head, &step, &[41, 42]);
    let bound = 121.0 * r.max_residual + 1e-12;
    assert!(m.joints <= bound, "joints moved by {} > {bound}", m.joints);
    assert!(
        m.carried <= bound + 1e-9,
        "carried skinning differs by {}",
        m.carried
    );
    assert!(
        m.survivors <= bound + 1e-9,
        "survivors moved by {}",
        m.survivors
    );
    assert!(m.pose_gap <= 1e-3, "pose gap {}", m.pose_gap);
    eprintln!(
        "collapses: {} fold collapses, {} removed faces, joint residual {:.3e}, joints {:.3e}, pose gap {:.3e}",
        c.folds_fixed_by_collapse, c.removed_faces, r.max_residual, m.joints, m.pose_gap
    );
}

#[test]
fn the_cached_fit_of_a_later_call_meets_the_same_constraints() {
    use rig::regressor::RegressorCache;
    use rig::rerig::{rerig_step_in, Lineage};
    let model = flame_noise();
    let identity = rig::carry::identity(model.n_vertices());
    let mut cache = RegressorCache::new();
    let targets = JointTargets::of(model);
    for (call, amplitude) in [0.05, 0.03].into_iter().enumerate() {
        let lineage = Lineage {
            original: model,
            provenance: &identity,
            cache: &mut cache,
        };
        let d = hair_offsets(model, amplitude);
        let step = rerig_step_in(model, &d, &targets, &RerigParams::default(), lineage).unwrap();
        let r = &step.report.regressor;
        assert!(r.exact, "call {call}: {r:?}");
        // Every moved joint went through the cached factorisation (the others keep their base).
        for j in &r.joints {
            assert!(
                j.cached || j.solves == 0,
                "call {call}: joint {} took the general path",
                j.joint
            );
        }
        assert!(r.joints.iter().any(|j| j.cached && j.base_residual > 1e-6));
        assert_eq!(
            step.composed_provenance.as_ref().map(|p| p.shape()),
            Some(step.provenance.shape())
        );
        let m = measure(model, model, &step, &[51 + call as u64]);
        assert!(
            m.joints <= 1e-9,
            "call {call}: joints moved by {}",
            m.joints
        );
        assert!(
            m.carried <= 1e-9,
            "call {call}: carried skinning differs by {}",
            m.carried
        );
        assert!(
            m.survivors <= 1e-9,
            "call {call}: survivors moved by {}",
            m.survivors
        );
    }
    assert!(cache.factored_joints() >= 1 && cache.bytes() > 0);
}

#[test]
fn the_cached_fit_survives_fold_collapses() {
    use rig::regressor::RegressorCache;
    use rig::rerig::{rerig_step_in, Lineage};
    use rig::synthetic::SplitMix64;
    let model = flame_noise();
    let identity = rig::carry::identity(model.n_vertices());
    let mut cache = RegressorCache::new();
    let targets = JointTargets::of(model);
    for (call, noise) in [0.004, 0.002].into_iter().enumerate() {
        // A hair field with per-vertex noise of a few millimetres folds faces everywhere, so
        // the correction collapses hundreds of them and the joints' supports lose vertices.
        let mut d = hair_offsets(model, 0.06);
        let mut rng = SplitMix64::new(7 + call as u64);
        for v in &mut d {
            for x in v.iter_mut() {
                *x += rng.symmetric(noise);
            }
        }
        let lineage = Lineage {
            original: model,
            provenance: &identity,
            cache: &mut cache,
        };
        let step = rerig_step_in(model, &d, &targets, &RerigParams::default(), lineage).unwrap();
        let c = &step.report.correction;
        assert!(c.folds_fixed_by_collapse > 100, "call {call}: {c:?}");
        let lost = survivors(&step.provenance)
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_none())
            .count();
        assert!(lost > 100, "call {call}: {lost} original vertices lost");
        let r = &step.report.regressor;
        assert!(r.exact, "call {call}: {r:?}");
        for j in &r.joints {
            assert!(
                j.cached || j.solves == 0,
                "call {call}: joint {} took the general path",
                j.joint
            );
        }
        assert!(r.joints.iter().filter(|j| j.cached).count() >= 2);
        let m = measure(model, model, &step, &[61 + call as u64]);
        assert!(
            m.joints <= 1e-9,
            "call {call}: joints moved by {}",
            m.joints
        );
        assert!(
            m.carried <= 1e-9,
            "call {call}: carried skinning differs by {}",
            m.carried
        );
    }
}
