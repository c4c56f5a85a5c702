//! Building the half-edge mesh from arrays at 10K, 100K and 1M faces.
//!
//! Run with `cargo bench -p meshlam-benches --bench build`. The same-run comparison against
//! OpenMesh is `benches/compare/build_vs_openmesh.py`.

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use meshcore::{generate, Mesh};
use std::hint::black_box;

/// As in the `meshlam` binary; `benches/README.md` ("The allocator in loops") says why.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn build(c: &mut Criterion) {
    let mut group = c.benchmark_group("build_from_triangles");
    group.sample_size(10);
    // Grids of n x n quads: 2 n^2 faces.
    for (label, n) in [("10K", 71usize), ("100K", 224), ("1M", 707)] {
        let (v, f) = generate::grid(n, n);
        group.throughput(Throughput::Elements(f.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(label), &(v, f), |b, (v, f)| {
            b.iter_batched(
                || v.clone(),
                |v| Mesh::from_triangles(v, black_box(f)).unwrap(),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, build);
criterion_main!(benches);
