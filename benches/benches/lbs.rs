//! Linear blend skinning on a FLAME-size synthetic model (5023 vertices, 300 + 100 components,
//! 5 joints, random bases generated in code): one frame with the identity prepared,
//! single-threaded, into a reused workspace and output buffer, next to a memcpy of the bytes
//! that frame reads (the blocked expression and pose bases, the per-block skin weights and the
//! shaped template, [`PreparedIdentity::frame_bytes`]) in the same group; and batch-64
//! throughput (the bases read once per batch).
//!
//! Run with `cargo bench -p meshlam-benches --bench lbs`. `meshlam bench lbs synthetic` times
//! the same frame from the command line, and `benches/compare/lbs_vs_numpy.py` compares it with
//! numpy in the same run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rig::lbs::{Frame, FrameWorkspace, PreparedIdentity};
use rig::synthetic::{synthetic_model, SplitMix64, SyntheticSize};
use std::hint::black_box;

/// As in the `meshlam` binary; `benches/README.md` ("The allocator in loops") says why.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn frames(n: usize, e: usize, k: usize, seed: u64) -> Vec<Frame> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| Frame {
            expression: (0..e).map(|_| rng.symmetric(1.0)).collect(),
            pose: (0..3 * k).map(|_| rng.symmetric(0.2)).collect(),
            ..Default::default()
        })
        .collect()
}

fn lbs(c: &mut Criterion) {
    for (label, f32_bases) in [("f64", false), ("f32", true)] {
        let model = synthetic_model(SyntheticSize::FLAME, 1, f32_bases);
        let shape: Vec<f64> = {
            let mut rng = SplitMix64::new(3);
            (0..model.n_shape()).map(|_| rng.symmetric(1.0)).collect()
        };
        let id = PreparedIdentity::new(&model, &shape).expect("valid shape");
        let frame = frames(1, model.n_expression(), model.n_joints(), 5).remove(0);
        let read = id.frame_bytes();
        let mut group = c.benchmark_group(format!("lbs_frame_{label}"));
        group.throughput(Throughput::Bytes(read as u64));
        let mut ws = FrameWorkspace::new();
        let mut out = vec![[0.0f64; 3]; model.n_vertices()];
        // `frame_with` runs on the calling thread only and allocates nothing.
        group.bench_function("prepared_identity_one_thread", |b| {
            b.iter(|| {
                id.frame_with(black_box(&frame), &mut ws, &mut out)
                    .expect("valid frame")
            })
        });
        let src = vec![1u8; read];
        let mut dst = vec![0u8; read];
        group.bench_function("memcpy_of_the_bytes_read", |b| {
            b.iter(|| {
                dst.copy_from_slice(black_box(&src));
                black_box(&mut dst);
            })
        });
        group.finish();

        let batch = frames(64, model.n_expression(), model.n_joints(), 9);
        let mut outs = vec![vec![[0.0f64; 3]; model.n_vertices()]; batch.len()];
        let mut group = c.benchmark_group(format!("lbs_batch64_{label}"));
        group.sample_size(10);
        group.throughput(Throughput::Elements(64));
        group.bench_function("frames_into", |b| {
            b.iter(|| {
                id.frames_into(black_box(&batch), &mut outs)
                    .expect("valid frames")
            })
        });
        group.finish();
    }
}

criterion_group!(benches, lbs);
criterion_main!(benches);
