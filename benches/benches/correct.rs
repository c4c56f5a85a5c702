//! The topology correction on the built-in head (`rig::procedural::builtin_head()`, 5539 v,
//! 10978 f):
//! - `hair_eps_0.01`: the hair-like deformation (scalp vertices pushed along their area-weighted
//!   normals by up to 0.05 with a smoothstep over the lowest 30 % of the scalp's height), the
//!   rest positions as reference, `max_edge` 0.01. This is the input of the comparison
//!   with pymeshlab's midpoint subdivision.
//! - `rest_eps_0.004`: the undeformed head with `max_edge` 0.004 (about 23K splits before the
//!   in-face flips), no reference.
//!
//! Only `correct_topology` is timed (mesh building happens once, outside the loop).
//! Run with `cargo bench -p meshlam-benches --bench correct`.

use criterion::{criterion_group, criterion_main, Criterion};
use meshcore::remesh::{correct_topology, CorrectionParams};
use meshcore::Mesh;
use std::hint::black_box;

/// The hair-like deformation of the shared benchmark definition.
fn hair(rest: &[[f64; 3]], faces: &[[u32; 3]], scalp: &[u32]) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0f64; 3]; rest.len()];
    for t in faces {
        let [a, b, c] = t.map(|i| rest[i as usize]);
        let (u, v) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let x = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        for &i in t {
            for k in 0..3 {
                n[i as usize][k] += x[k];
            }
        }
    }
    let ys = scalp.iter().map(|&i| rest[i as usize][1]);
    let y_min = ys.clone().fold(f64::INFINITY, f64::min);
    let y_max = ys.fold(f64::NEG_INFINITY, f64::max);
    let mut out = rest.to_vec();
    for &i in scalp {
        let i = i as usize;
        let l = (n[i][0] * n[i][0] + n[i][1] * n[i][1] + n[i][2] * n[i][2]).sqrt();
        let t = ((rest[i][1] - y_min) / (0.3 * (y_max - y_min))).clamp(0.0, 1.0);
        let w = t * t * (3.0 - 2.0 * t);
        for k in 0..3 {
            out[i][k] += 0.05 * w * n[i][k] / l;
        }
    }
    out
}

fn correct(c: &mut Criterion) {
    let head = rig::procedural::builtin_head();
    let rest = head.template().to_vec();
    let faces = head.faces().to_vec();
    let scalp = head
        .region("scalp")
        .expect("the built-in head has a scalp region");
    let deformed = hair(&rest, &faces, scalp);
    let hair_mesh = Mesh::from_triangles(deformed, &faces).unwrap();
    let mut hair_params = CorrectionParams::new(0.01);
    hair_params.reference = Some(rest.clone());
    let rest_mesh = Mesh::from_triangles(rest, &faces).unwrap();
    let rest_params = CorrectionParams::new(0.004);

    let mut group = c.benchmark_group("correct_topology");
    group.sample_size(20);
    group.bench_function("hair_eps_0.01", |b| {
        b.iter(|| correct_topology(black_box(&hair_mesh), &hair_params).unwrap())
    });
    group.bench_function("rest_eps_0.004", |b| {
        b.iter(|| correct_topology(black_box(&rest_mesh), &rest_params).unwrap())
    });
    group.finish();
}

criterion_group!(benches, correct);
criterion_main!(benches);
