//! The topology correction on the built-in head (`rig::procedural::builtin_head()`, 5539 v,
//! 10978 f):
//! - `hair_eps_0.01`: the hair-like deformation (scalp vertices pushed along their area-weighted
//!   normals by up to 0.05 with a smoothstep over the lowest 30 % of the scalp's height), the
//!   rest positions as reference, `max_edge` 0.01. This is the input of the comparison
//!   with pymeshlab's midpoint subdivision (`benches/compare/correct_vs_pymeshlab.py`).
//! - `hair_noise_eps_0.01`: the same plus noise of up to one mean rest edge on every
//!   coordinate of every vertex (uniform, a fixed seed), as a network predicts early in
//!   training: about a quarter of the faces fold (repaired before the splits).
//! - `rest_eps_0.004`: the undeformed head with `max_edge` 0.004 (about 23K splits before the
//!   in-face flips), no reference.
//!
//! Only `correct_topology` is timed (mesh building happens once, outside the loop).
//! Run with `cargo bench -p meshlam-benches --bench correct`.

use criterion::{criterion_group, criterion_main, Criterion};
use meshcore::remesh::{correct_topology, CorrectionParams};
use meshcore::Mesh;
use std::hint::black_box;

/// As in the `meshlam` binary; `benches/README.md` ("The allocator in loops") says why.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn correct(c: &mut Criterion) {
    let head = rig::procedural::builtin_head();
    let rest = head.template().to_vec();
    let faces = head.faces().to_vec();
    let scalp = head
        .region("scalp")
        .expect("the built-in head has a scalp region");
    let deformed = meshlam_tests::hair_like_deformation(&rest, &faces, scalp);
    let hair_mesh = Mesh::from_triangles(deformed.clone(), &faces).unwrap();
    let mean_edge = {
        let mesh = Mesh::from_triangles(rest.clone(), &faces).unwrap();
        mesh.edges().map(|e| mesh.edge_length(e)).sum::<f64>() / mesh.n_edges() as f64
    };
    let mut uniform = meshlam_tests::uniform_noise(0x9e37_79b9_7f4a_7c15);
    let noisy: Vec<[f64; 3]> = deformed
        .iter()
        .map(|p| p.map(|x| x + mean_edge * uniform()))
        .collect();
    let noisy_mesh = Mesh::from_triangles(noisy, &faces).unwrap();
    let mut hair_params = CorrectionParams::new(0.01);
    hair_params.reference = Some(rest.clone());
    let rest_mesh = Mesh::from_triangles(rest, &faces).unwrap();
    let rest_params = CorrectionParams::new(0.004);

    let mut group = c.benchmark_group("correct_topology");
    group.sample_size(20);
    group.bench_function("hair_eps_0.01", |b| {
        b.iter(|| correct_topology(black_box(&hair_mesh), &hair_params).unwrap())
    });
    group.bench_function("hair_noise_eps_0.01", |b| {
        b.iter(|| correct_topology(black_box(&noisy_mesh), &hair_params).unwrap())
    });
    group.bench_function("rest_eps_0.004", |b| {
        b.iter(|| correct_topology(black_box(&rest_mesh), &rest_params).unwrap())
    });
    group.finish();
}

criterion_group!(benches, correct);
criterion_main!(benches);
