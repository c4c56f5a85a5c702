//! Isotropic remeshing of closed tori of about 10K, 100K and 1M faces, 5 iterations, target
//! length = the mean input edge length.
//!
//! Run with `cargo bench -p meshlam-benches --bench remesh`. The same-run comparison against
//! pymeshlab is `benches/compare/remesh_vs_pymeshlab.py`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use meshcore::remesh::{isotropic_remesh, IsotropicParams};
use meshcore::{generate, Mesh};
use std::hint::black_box;

/// As in the `meshlam` binary; `benches/README.md` ("The allocator in loops") says why.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn remesh(c: &mut Criterion) {
    let mut group = c.benchmark_group("isotropic_remesh_5_iterations");
    group.sample_size(10);
    // Tori of n x m quads: 2 n m faces.
    for (label, n, m) in [
        ("10K", 100usize, 50usize),
        ("100K", 316, 158),
        ("1M", 1000, 500),
    ] {
        let (v, f) = generate::torus(n, m);
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        let mean = mesh.edges().map(|e| mesh.edge_length(e)).sum::<f64>() / mesh.n_edges() as f64;
        let mut params = IsotropicParams::new(mean);
        params.iterations = 5;
        group.throughput(Throughput::Elements(f.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(label), &mesh, |b, mesh| {
            b.iter(|| isotropic_remesh(black_box(mesh), &params).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, remesh);
criterion_main!(benches);
