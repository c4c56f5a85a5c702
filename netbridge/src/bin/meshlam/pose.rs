//! `meshlam pose MODEL [--params P.npz] [--expression NAME[=W]]... --out POSED.obj|POSED.npy`:
//! poses a head model and writes the mesh (OBJ with UVs) or the vertices (`.npy`, float64).
//!
//! `P.npz` holds `shape`, `expression`, `pose` (3 axis-angle values per joint, 15 for FLAME),
//! `translation` (3) and `eyelids` (2); a missing key means zeros, a leading batch dimension poses
//! a batch (written as a `(B, N, 3)` `.npy`). `--expression` adds named motions on top:
//! the built-in head's expression components ([`rig::procedural::EXPRESSION_NAMES`]), and for
//! any model `jaw_open` (0.3 rad per unit), `look_left`, `look_right`, `look_up`, `look_down`
//! (0.3 rad), `nod`, `turn_left`, `turn_right` (0.3 rad of the neck) and `blink` through the
//! eyelid blendshapes when the model has them.

use crate::bench::{median_and_min, BenchReport};
use crate::model_args::SideArgs;
use crate::output::CliError;
use netbridge::pipeline;
use rig::lbs::{Frame, PreparedIdentity};
use std::path::PathBuf;

/// Arguments of `meshlam pose`.
#[derive(Debug, clap::Args)]
pub struct PoseArgs {
    /// The model: `builtin`, a FLAME `.pkl` or an open-layout `.npz` / `.safetensors`.
    model: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// Parameters: an `.npz` or `.safetensors` with `shape`, `expression`, `pose`, `translation`,
    /// `eyelids`.
    #[arg(long)]
    params: Option<PathBuf>,
    /// A named motion, optionally weighted (`smile`, `smile=0.5`, `jaw_open`, `blink` ...); repeatable.
    #[arg(long = "expression", value_name = "NAME[=WEIGHT]")]
    expression: Vec<String>,
    /// Output: `.obj` (mesh with UVs, one frame) or `.npy` (vertices, float64).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `meshlam pose`.
pub fn run(args: PoseArgs) -> Result<(), CliError> {
    pipeline::pose_file(
        &args.model,
        &args.side.files()?,
        args.params.as_deref(),
        &args.expression,
        &args.out,
    )?;
    Ok(())
}

/// Arguments of `meshlam bench lbs`.
#[derive(Debug, clap::Args)]
pub struct LbsBenchArgs {
    /// The model: `builtin`, a FLAME `.pkl`, an open-layout `.npz` / `.safetensors`, or
    /// `synthetic` (FLAME-size random bases: 5023 vertices, 300 + 100 components, 5 joints).
    model: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// Frames posed per repetition: 1 times one frame single-threaded, more times the batched
    /// product (the bases read once per batch, vertex ranges in parallel).
    #[arg(long, default_value_t = 1)]
    batch: usize,
    /// Timed repetitions.
    #[arg(long, default_value_t = 20)]
    repeat: usize,
    /// Store the bases in single precision (f64 accumulation either way).
    #[arg(long)]
    f32: bool,
}

/// Runs `meshlam bench lbs`: the identity is prepared once (not timed); each repetition poses
/// `batch` frames with random expression and pose (fixed seed) into reused buffers, then copies
/// the bytes one frame must read (blocked bases, skin weights, shaped template) with a memcpy,
/// so both are timed in the same process, interleaved. The memcpy figure is printed first as its
/// own JSON line (`op` `lbs_memcpy`, with `bytes` and the ratios frame / memcpy); the last line
/// is the usual report.
pub fn bench_lbs(args: LbsBenchArgs) -> Result<BenchReport, CliError> {
    use rig::synthetic::{synthetic_model, SplitMix64, SyntheticSize};
    use std::hint::black_box;
    use std::time::Instant;
    if args.batch == 0 {
        return Err(CliError::Invalid("--batch must be at least 1".into()));
    }
    if args.repeat == 0 {
        return Err(CliError::Invalid("--repeat must be at least 1".into()));
    }
    let model = if args.model == "synthetic" {
        synthetic_model(SyntheticSize::FLAME, 1, args.f32)
    } else {
        let m = netbridge::model_io::load_model_with(&args.model, &args.side.files()?)
            .map_err(pipeline::Error::from)?;
        if args.f32 {
            m.with_f32_bases()
        } else {
            m
        }
    };
    let invalid =
        |e: rig::lbs::LbsError| CliError::from(pipeline::Error::from(e).in_context("pose"));
    let mut rng = SplitMix64::new(7);
    let shape: Vec<f64> = (0..model.n_shape()).map(|_| rng.symmetric(1.0)).collect();
    let id = PreparedIdentity::new(&model, &shape).map_err(invalid)?;
    let frames: Vec<Frame> = (0..args.batch)
        .map(|_| Frame {
            expression: (0..model.n_expression())
                .map(|_| rng.symmetric(1.0))
                .collect(),
            pose: (0..model.n_pose()).map(|_| rng.symmetric(0.2)).collect(),
            ..Default::default()
        })
        .collect();
    let n = model.n_vertices();
    let mut ws = rig::lbs::FrameWorkspace::new();
    let mut out = vec![[0.0f64; 3]; n];
    let mut outs = vec![vec![[0.0f64; 3]; n]; if args.batch > 1 { args.batch } else { 0 }];
    let mut pose_all = || -> Result<(), CliError> {
        if args.batch == 1 {
            id.frame_with(&frames[0], &mut ws, &mut out)
                .map_err(invalid)
        } else {
            id.frames_into(&frames, &mut outs)
                .map(|_| ())
                .map_err(invalid)
        }
    };
    let bytes = id.frame_bytes();
    let src = vec![1u8; bytes];
    let mut dst = vec![0u8; bytes];
    // Warm-up: builds the blocked layout, faults the pages in.
    pose_all()?;
    dst.copy_from_slice(&src);
    let mut t_pose = Vec::with_capacity(args.repeat);
    let mut t_copy = Vec::with_capacity(args.repeat);
    for _ in 0..args.repeat {
        let start = Instant::now();
        pose_all()?;
        t_pose.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        dst.copy_from_slice(black_box(&src));
        black_box(&mut dst);
        t_copy.push(start.elapsed().as_secs_f64());
    }
    let (median, min) = median_and_min(t_pose);
    let (copy_median, copy_min) = median_and_min(t_copy);
    let memcpy = serde_json::json!({
        "op": "lbs_memcpy",
        "bytes": bytes,
        "repeat": args.repeat,
        "median_seconds": copy_median,
        "min_seconds": copy_min,
        "frame_over_memcpy_median": median / copy_median,
        "frame_over_memcpy_min": min / copy_min,
    });
    out!("{memcpy}")?;
    Ok(BenchReport {
        op: "lbs".into(),
        repeat: args.repeat,
        median_seconds: median,
        min_seconds: min,
    })
}
