//! meshcore::ops and meshcore::spatial: cotangent Laplacian and Voronoi mass on 1M faces,
//! 100K closest-point queries on a 1M-face mesh including the tree build, and the Laplacian
//! loss + gradient on a batch of 16 FLAME-size meshes (5K vertices) next to a memcpy of the
//! same bytes (the loss reads the batch and writes the gradient: 2 x B x N x 3 scalars).
//!
//! Run with `cargo bench -p meshlam-benches --bench operators` (`RAYON_NUM_THREADS=1` for the
//! single-threaded numbers). The same-run comparison against libigl is
//! `benches/compare/operators_vs_libigl.py`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use meshcore::generate;
use meshcore::ops::{self, LaplacianLoss, MassKind};
use meshcore::spatial::FaceBvh;
use std::hint::black_box;

/// As in the `meshlam` binary; `benches/README.md` ("The allocator in loops") says why.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn operators(c: &mut Criterion) {
    // Torus of 1000 x 500 quads: 1M faces.
    let (v, f) = generate::torus(1000, 500);
    let mut g = c.benchmark_group("operators_1M_faces");
    g.sample_size(10);
    g.throughput(Throughput::Elements(f.len() as u64));
    g.bench_function("cotan_laplacian", |b| {
        b.iter(|| ops::cotan_laplacian(black_box(&v), &f).unwrap())
    });
    g.bench_function("mass_voronoi", |b| {
        b.iter(|| ops::mass_matrix(black_box(&v), &f, MassKind::Voronoi).unwrap())
    });
    g.bench_function("cotan_plus_mass", |b| {
        b.iter(|| {
            let l = ops::cotan_laplacian(black_box(&v), &f).unwrap();
            let m = ops::mass_matrix(&v, &f, MassKind::Voronoi).unwrap();
            (l, m)
        })
    });
    // The query points `meshlam bench closest` draws by default.
    let q = netbridge::pipeline::bench_points(&v, 100_000);
    g.bench_function("closest_100K_with_build", |b| {
        b.iter(|| {
            FaceBvh::new(black_box(&v), &f)
                .unwrap()
                .closest_points(&q)
                .unwrap()
        })
    });
    g.finish();
}

fn lap_loss(c: &mut Criterion) {
    // FLAME-size topology: 71 x 71 torus, 5041 vertices, 10082 faces; batch of 16.
    let (v, f) = generate::torus(71, 71);
    let batch = 16;
    let loss = LaplacianLoss::uniform(v.len(), &f).unwrap();
    let b64: Vec<[f64; 3]> = (0..batch)
        .flat_map(|k| {
            v.iter()
                .map(move |p| p.map(|x| x * (1.0 + 1e-3 * k as f64)))
        })
        .collect();
    let b32: Vec<[f32; 3]> = b64.iter().map(|p| p.map(|x| x as f32)).collect();
    let mut g = c.benchmark_group("lap_loss_batch16_5K");
    for (name, bytes) in [("f64", 8usize), ("f32", 4)] {
        // Bytes the loss must move at least: read the batch, write the gradient.
        g.throughput(Throughput::Bytes((2 * b64.len() * 3 * bytes) as u64));
        if bytes == 8 {
            let mut grad = vec![[0.0f64; 3]; b64.len()];
            g.bench_function(BenchmarkId::new("value_and_grad", name), |b| {
                b.iter(|| {
                    loss.batch_value_and_grad(black_box(&b64), &mut grad)
                        .unwrap()
                })
            });
            let mut dst = vec![[0.0f64; 3]; b64.len()];
            g.bench_function(BenchmarkId::new("memcpy_same_bytes", name), |b| {
                b.iter(|| dst.copy_from_slice(black_box(&b64)))
            });
        } else {
            let mut grad = vec![[0.0f32; 3]; b32.len()];
            g.bench_function(BenchmarkId::new("value_and_grad", name), |b| {
                b.iter(|| {
                    loss.batch_value_and_grad(black_box(&b32), &mut grad)
                        .unwrap()
                })
            });
            let mut dst = vec![[0.0f32; 3]; b32.len()];
            g.bench_function(BenchmarkId::new("memcpy_same_bytes", name), |b| {
                b.iter(|| dst.copy_from_slice(black_box(&b32)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, operators, lap_loss);
criterion_main!(benches);
