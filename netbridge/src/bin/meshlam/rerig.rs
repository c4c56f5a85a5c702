//! `meshlam rerig MODEL [--masks M.pkl] [--uvs T.npz] [--eyelids L.npy R.npy] --offsets
//! D.npy|D.npz|D.safetensors [--iterations N] [--max-edge EPS] [--limits FILE | --uniform-limit
//! METRES] [--prune-weights K] --out RIG.npz [--mesh OUT.obj] [--json]`: the paper's refinement loop on a
//! rig ([`netbridge::pipeline::rerig_files`] documents the offsets, the limits file and the
//! output), and `meshlam bench rerig`.

use crate::bench::{time_op, BenchReport};
use crate::model_args::SideArgs;
use crate::output::{print_json, CliError};
use netbridge::model_io::load_model_with;
use netbridge::pipeline::{self, read_limits, read_offsets, rerig_files, RerigOptions};
use rig::regressor::RegressorCache;
use rig::rerig::RerigParams;
use std::path::PathBuf;

/// Arguments of `meshlam rerig`.
#[derive(Debug, clap::Args)]
pub struct RerigArgs {
    /// The model: `builtin`, a FLAME `.pkl` or an open-layout `.npz` / `.safetensors`.
    model: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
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
    /// One limit for every vertex, model units (no parts, nothing locked): for a model without
    /// part regions when no masks are at hand.
    #[arg(long, value_name = "METRES", conflicts_with = "limits")]
    uniform_limit: Option<f64>,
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
    /// [`rig::synthetic::flame_size_head`]) or `flame-like` (the same with a 12-vertex
    /// regressor per joint, [`rig::synthetic::flame_like_head`]).
    model: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// Per-vertex offsets (as for `meshlam rerig`); default: a hair-like field of 5 cm over the
    /// scalp ([`rig::synthetic::hair_offsets`]).
    #[arg(long)]
    offsets: Option<PathBuf>,
    /// Without `--offsets`: a network-like field instead, 6 cm of hair plus noise uniform in
    /// `+-NOISE` on every coordinate ([`rig::synthetic::network_offsets`]).
    #[arg(long, value_name = "NOISE", conflicts_with = "offsets")]
    noise: Option<f64>,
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
    if let Some(u) = args.uniform_limit {
        params.limits = crate::avatar::uniform_limits(u)?;
    }
    let opts = RerigOptions {
        iterations: args.iterations,
        params,
    };
    let v = rerig_files(
        &args.model,
        &args.side.files()?,
        &args.offsets,
        &args.out,
        args.mesh.as_deref(),
        &opts,
    )?;
    let v = serde_json::to_value(v)?;
    if args.json {
        print_json(&v)?;
    } else {
        crate::avatar::print_warnings(&v);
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
    let model = match args.model.as_str() {
        "flame-size" => rig::synthetic::flame_size_head(1, rig::synthetic::ExtraBases::Noise),
        "flame-like" => rig::synthetic::flame_like_head(1),
        _ => load_model_with(&args.model, &args.side.files()?).map_err(pipeline::Error::from)?,
    };
    let fields = match (&args.offsets, args.noise) {
        (Some(p), _) => read_offsets(p)?,
        (None, Some(noise)) => vec![rig::synthetic::network_offsets(&model, 0.06, noise, 7)],
        (None, None) => vec![rig::synthetic::hair_offsets(&model, 0.05)],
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
