//! One refinement step on a rig (`rig::rerig`): clip a 5 cm hair-like offset field, correct the
//! topology at eps 0.01, carry every channel through P, refit the regressor.
//!
//! - `rerig_step/builtin`: the built-in head (24 + 15 components), a fresh fit every call;
//! - `rerig_step_cached/builtin` and `/flame_size`: the regressor factorisations kept across
//!   calls (a training loop's steady state), on the built-in head and on the same head with
//!   FLAME's 300 + 100 components (`rig::synthetic::flame_size_head`, noise components);
//! - `rerig_step/flame_size`: the first call's cost at FLAME size (the factorisation included);
//! - `rerig_step_cached/flame_like_noisy`: FLAME's counts with a 12-vertex regressor per joint
//!   (`rig::synthetic::flame_like_head`) and a network-like field (6 cm of hair plus 4 mm of
//!   per-vertex noise, `rig::synthetic::network_offsets`), whose correction collapses hundreds
//!   of folds, so the cached fit works around lost vertices;
//! - `rerig_step_cached/flame_template`: when `FLAME_TEMPLATE_OBJ` names the FLAME template OBJ,
//!   a synthetic rig on its 5023 vertices (400 noise components, 36 correctives, joints at
//!   eight template vertices each, no regions: one limit of 0.08 everywhere); skipped without it.
//!
//! Run with `cargo bench -p meshlam-benches --bench rerig`; `benches/compare/rerig_vs_numpy.py`
//! compares the same step with the LAM / SOAP way in numpy.

use criterion::{criterion_group, criterion_main, Criterion};
use rig::clip::OffsetLimits;
use rig::model::{Basis, HeadModel, HeadModelParts};
use rig::regressor::{JointTargets, RegressorCache};
use rig::rerig::{rerig_step, rerig_step_in, Lineage, RerigParams};
use rig::synthetic::{
    flame_like_head, flame_size_head, hair_offsets, network_offsets, ExtraBases, SplitMix64,
};
use sprs::TriMat;
use std::hint::black_box;

/// As in the `meshlam` binary: the system allocator hands freed megabytes back to the kernel.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A synthetic rig on the FLAME template's positions and faces.
fn flame_template_rig(path: &str) -> Option<HeadModel> {
    let data = meshcore::import::read_obj(path).ok()?;
    let template = data.positions;
    let faces: Vec<[u32; 3]> = data.faces.iter().map(|t| t.map(|i| i as u32)).collect();
    let n = template.len();
    let mut rng = SplitMix64::new(9);
    let mut basis = |l: usize, a: f64| {
        Basis::from_f64(n, l, (0..3 * n * l).map(|_| rng.symmetric(a)).collect()).ok()
    };
    let (shape, expression, pose) = (basis(300, 1e-3)?, basis(100, 1e-3)?, basis(36, 1e-4)?);
    let k = 5;
    let mut reg = TriMat::new((k, n));
    let mut w = TriMat::new((n, k));
    for j in 0..k {
        for i in 0..8 {
            reg.add_triplet(j, (j * 997 + i * 131) % n, 1.0 / 8.0);
        }
    }
    for v in 0..n {
        w.add_triplet(v, v % k, 1.0);
    }
    HeadModel::new(HeadModelParts {
        template,
        shape_basis: shape,
        expression_basis: expression,
        pose_basis: pose,
        joint_regressor: reg.to_csr(),
        parents: vec![None, Some(0), Some(1), Some(1), Some(1)],
        skin_weights: w.to_csr(),
        faces,
        uvs: None,
        regions: Default::default(),
        eyelids: None,
    })
    .ok()
}

fn cached(c: &mut Criterion, name: &str, model: &HeadModel, params: &RerigParams) {
    cached_with(c, name, model, &hair_offsets(model, 0.05), params);
}

fn cached_with(
    c: &mut Criterion,
    name: &str,
    model: &HeadModel,
    d: &[[f64; 3]],
    params: &RerigParams,
) {
    let targets = JointTargets::of(model);
    let identity = rig::carry::identity(model.n_vertices());
    let mut cache = RegressorCache::new();
    let mut group = c.benchmark_group("rerig_step_cached");
    group.sample_size(20);
    group.bench_function(name, |b| {
        b.iter(|| {
            let lineage = Lineage {
                original: model,
                provenance: &identity,
                cache: &mut cache,
            };
            black_box(rerig_step_in(model, d, &targets, params, lineage).expect("step"))
        })
    });
    group.finish();
}

fn rerig(c: &mut Criterion) {
    let params = RerigParams::default();
    let head = rig::procedural::builtin_head();
    let d = hair_offsets(head, 0.05);
    let targets = JointTargets::of(head);
    let mut group = c.benchmark_group("rerig_step");
    group.sample_size(20);
    group.bench_function("builtin", |b| {
        b.iter(|| black_box(rerig_step(head, &d, &targets, &params).expect("step")))
    });
    let big = flame_size_head(1, ExtraBases::Noise);
    let big_d = hair_offsets(&big, 0.05);
    let big_targets = JointTargets::of(&big);
    group.sample_size(10);
    group.bench_function("flame_size", |b| {
        b.iter(|| black_box(rerig_step(&big, &big_d, &big_targets, &params).expect("step")))
    });
    group.finish();
    cached(c, "builtin", head, &params);
    cached(c, "flame_size", &big, &params);
    let like = flame_like_head(1);
    let noisy = network_offsets(&like, 0.06, 0.004, 7);
    cached_with(c, "flame_like_noisy", &like, &noisy, &params);
    match std::env::var("FLAME_TEMPLATE_OBJ") {
        Ok(path) => match flame_template_rig(&path) {
            Some(m) => {
                let mut p = params.clone();
                p.limits = OffsetLimits {
                    groups: Vec::new(),
                    default_limit: 0.08,
                    ..OffsetLimits::meshlam()
                };
                cached(c, "flame_template", &m, &p);
            }
            None => eprintln!("rerig bench: {path} is not a usable FLAME template OBJ; skipped"),
        },
        Err(_) => eprintln!("rerig bench: FLAME_TEMPLATE_OBJ not set; flame_template skipped"),
    }
}

criterion_group!(benches, rerig);
criterion_main!(benches);
