//! `meshlam render MESH|MODEL --camera CAM.json [--texture T.png|T.jpg] [--params P.npz]
//! --out IMG.png [--json]`: a mesh (OBJ with `vt`) or a posed model (`builtin`, a FLAME `.pkl`,
//! the open layout, e.g. the rig `meshlam demo --rig` writes) seen by a camera, textured through
//! its UVs or flat-shaded without `--texture` ([`netbridge::pipeline::render_file`]). RGBA, alpha
//! 0 where no face.

use crate::model_args::SideArgs;
use crate::output::{print_json, CliError};
use netbridge::pipeline;
use std::path::PathBuf;

/// Arguments of `meshlam render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// A mesh (OBJ, with `vt` for a texture), or a model: `builtin`, a FLAME `.pkl`, an
    /// open-layout `.npz` / `.safetensors`.
    input: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// The camera (JSON, or an npz / safetensors with the same keys).
    #[arg(long)]
    camera: PathBuf,
    /// The texture atlas (PNG or JPEG); flat shading without.
    #[arg(long)]
    texture: Option<PathBuf>,
    /// Model parameters (as for `meshlam pose`; the first set is used).
    #[arg(long)]
    params: Option<PathBuf>,
    /// The image to write: .png (RGBA, transparent where no face) or .jpg (RGB).
    #[arg(long)]
    out: PathBuf,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `meshlam render`.
pub fn run(args: RenderArgs) -> Result<(), CliError> {
    let report = pipeline::render_file(
        &args.input,
        &args.side.files()?,
        &args.camera,
        args.texture.as_deref(),
        args.params.as_deref(),
        &args.out,
    )?;
    if args.json {
        print_json(&report)?;
    } else {
        out!(
            "{} -> {}: {} x {}, {} pixels covered ({:.4} s)",
            args.input,
            args.out.display(),
            report.width,
            report.height,
            report.covered_pixels,
            report.seconds
        )?;
    }
    Ok(())
}
