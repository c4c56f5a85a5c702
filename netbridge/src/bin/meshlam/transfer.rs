//! `meshlam transfer SOURCE TARGET.obj --out RIG.npz [--smoothing-passes N] [--json]`: carries
//! the rig of `SOURCE` onto a mesh of any topology ([`netbridge::pipeline::transfer_files`]).

use crate::model_args::SideArgs;
use crate::output::{print_json, CliError};
use netbridge::pipeline;
use rig::transfer::TransferParams;
use std::path::PathBuf;

/// Arguments of `meshlam transfer`.
#[derive(Debug, clap::Args)]
pub struct TransferArgs {
    /// The rig to carry: `builtin`, a FLAME `.pkl` or an open-layout `.npz` / `.safetensors`.
    source: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// The target mesh (OBJ); its vertex order is kept.
    target: PathBuf,
    /// The rig on the target (open npz layout).
    #[arg(long)]
    out: PathBuf,
    /// Smoothing passes over the inpainted vertices and their neighbours (alpha 0.2).
    #[arg(long, default_value_t = 0)]
    smoothing_passes: usize,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `meshlam transfer`.
pub fn run(args: TransferArgs) -> Result<(), CliError> {
    let params = TransferParams {
        smoothing_passes: args.smoothing_passes,
        ..TransferParams::default()
    };
    let v = serde_json::to_value(pipeline::transfer_files(
        &args.source,
        &args.side.files()?,
        &args.target,
        &args.out,
        &params,
    )?)?;
    if args.json {
        print_json(&v)?;
    } else {
        out!(
            "{} -> {}: {} vertices, {} matched, {} inpainted, {} nearest-filled, regressor \
             residual {:.3e} m ({:.3} s)",
            args.target.display(),
            args.out.display(),
            v["vertices"],
            v["matched"],
            v["inpainted"],
            v["nearest_filled"],
            v["regressor_max_residual"].as_f64().unwrap_or(f64::NAN),
            v["seconds"].as_f64().unwrap_or(f64::NAN),
        )?;
    }
    Ok(())
}
