//! `meshlam rerig MODEL --offsets D.npy|D.npz|D.safetensors [--iterations N] [--max-edge EPS] [--limits FILE]
//! [--prune-weights K] --out RIG.npz [--mesh OUT.obj] [--json]`: the paper's refinement loop on a
//! rig ([`netbridge::pipeline::rerig_files`] documents the offsets, the limits file and the
//! output), and `meshlam bench rerig`.

use crate::bench::{time_op, BenchReport};
use crate::output::{print_json, CliError};
use netbridge::model_io::load_model;
use netbridge::pipeline::{self, read_limits, read_offsets, rerig_files, RerigOptions};
use rig::regressor::RegressorCache;
use rig::rerig::RerigParams;
use std::path::PathBuf;

/// Arguments of `meshlam rerig`.
#[derive(Debug, clap::Args)]
pub struct RerigArgs {
    /// The model: `builtin`, a FLAME `.pkl` or an open-layout `.npz` / `.safetensors`.
    model: String,
    /// Per-vertex offsets (`.npy` or `.npz`, see the module docs).
    #[arg(long)]
    offsets: PathBuf,
    /// Refinement iterations (default: the number of offset fields in the file).
    #[arg(long)]
    iterations: Option<usize>,
    /// The longest edge allowed after each correction (the paper's eps), model units.
    #[arg(long, default_value_t = 0.01)]
    max_edge: f64,
    /// Per-part offset limits (JSON, see the module docs); default: the paper's.
    #[arg(long)]
    limits: Option<PathBuf>,
    /// Keep only the K largest skin weights per vertex (default: all of P W).
    #[arg(long, value_name = "K")]
    prune_weights: Option<usize>,
    /// The carried rig (open npz layout plus the provenance and the clipped offsets).
    #[arg(long)]
    out: PathBuf,
    /// Also write the final template mesh with UVs (OBJ).
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Arguments of `meshlam bench rerig`.
#[derive(Debug, clap::Args)]
pub struct BenchRerigArgs {
    /// The model: `builtin`, a FLAME `.pkl`, an open-layout `.npz` / `.safetensors`, or
    /// `flame-size` (the built-in head with FLAME's 300 + 100 components and 36 correctives,
    /// [`rig::synthetic::flame_size_head`]).
    model: String,
    /// Per-vertex offsets (as for `meshlam rerig`); default: a hair-like field of 5 cm over the
    /// scalp ([`rig::synthetic::hair_offsets`]).
    #[arg(long)]
    offsets: Option<PathBuf>,
    /// Refinement iterations.
    #[arg(long, default_value_t = 1)]
    iterations: usize,
    /// The longest edge allowed after each correction.
    #[arg(long, default_value_t = 0.01)]
    max_edge: f64,
    /// Timed repetitions.
    #[arg(long, default_value_t = 10)]
    repeat: usize,
}

/// Runs `meshlam rerig`.
pub fn run(args: RerigArgs) -> Result<(), CliError> {
    let mut params = RerigParams {
        max_edge: args.max_edge,
        prune_weights: args.prune_weights,
        ..RerigParams::default()
    };
    if let Some(l) = &args.limits {
        params.limits = read_limits(l)?;
    }
    let opts = RerigOptions {
        iterations: args.iterations,
        params,
    };
    let v = rerig_files(
        &args.model,
        &args.offsets,
        &args.out,
        args.mesh.as_deref(),
        &opts,
    )?;
    let v = serde_json::to_value(v)?;
    if args.json {
        print_json(&v)?;
    } else {
        out!(
            "{} -> {}: {} -> {} vertices in {} iteration(s), {} offsets clipped, regressor {} \
             (residual {:.3e} m) ({:.3} s)",
            args.model,
            args.out.display(),
            v["vertices_in"],
            v["vertices_out"],
            v["iterations"],
            v["clipped"],
            if v["regressor_exact"].as_bool() == Some(true) {
                "exact"
            } else {
                "least squares"
            },
            v["regressor_max_residual"].as_f64().unwrap_or(f64::NAN),
            v["seconds"].as_f64().unwrap_or(f64::NAN),
        )?;
    }
    Ok(())
}

/// Runs `meshlam bench rerig`: times the whole loop (clip, correct, carry, regressor per
/// iteration); loading the model and the offsets happens once, before, and the regressor
/// factorisations of the model are built in the untimed warm-up call and kept, as a training
/// loop that keeps its [`RegressorCache`] would.
pub fn bench_rerig(args: BenchRerigArgs) -> Result<BenchReport, CliError> {
    let model = if args.model == "flame-size" {
        rig::synthetic::flame_size_head(1, rig::synthetic::ExtraBases::Noise)
    } else {
        load_model(&args.model).map_err(pipeline::Error::from)?
    };
    let fields = match &args.offsets {
        Some(p) => read_offsets(p)?,
        None => vec![rig::synthetic::hair_offsets(&model, 0.05)],
    };
    let opts = RerigOptions {
        iterations: Some(args.iterations),
        params: RerigParams {
            max_edge: args.max_edge,
            ..RerigParams::default()
        },
    };
    let mut cache = RegressorCache::new();
    time_op("rerig", args.repeat, || {
        pipeline::run_loop_cached(&model, &fields, &opts, &mut cache)
    })
}
