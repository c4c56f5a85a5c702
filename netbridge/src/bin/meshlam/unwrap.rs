//! `meshlam unwrap MESH|MODEL --image I.png|I.jpg --camera CAM.json [--params P.npz]
//! [--size 1024] [--dilation 2] [--depth-tolerance 1e-3] --out TEX.png [--mask MASK.png]
//! [--json]`: the photo unwrapped into a `size x size` atlas of the mesh's or posed model's UVs
//! ([`netbridge::pipeline::unwrap_file`]); `--mask` writes 255 on the texels seen, 0 elsewhere.
//! The JSON gives the texels on faces and seen and the time of each step. Also home of
//! `meshlam bench unwrap`.

use crate::bench::{time_op, BenchReport};
use crate::model_args::SideArgs;
use crate::output::{print_json, CliError};
use meshcore::raster::UnwrapOptions;
use netbridge::pipeline;
use std::path::PathBuf;

/// Arguments of `meshlam unwrap`.
#[derive(Debug, clap::Args)]
pub struct UnwrapArgs {
    /// A mesh (OBJ with `vt`), or a model with UVs: `builtin`, a FLAME `.pkl`, an open-layout
    /// `.npz` / `.safetensors`.
    input: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// The photo (PNG or JPEG), taken by `--camera`.
    #[arg(long)]
    image: PathBuf,
    /// The camera (JSON, or an npz / safetensors with the same keys); its size must be the
    /// photo's.
    #[arg(long)]
    camera: PathBuf,
    /// Model parameters (as for `meshlam pose`; the first set is used).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Width and height of the atlas, texels.
    #[arg(long, default_value_t = 1024)]
    size: usize,
    /// Passes of dilation around the texels seen.
    #[arg(long, default_value_t = 2)]
    dilation: usize,
    /// Visibility tolerance, a fraction of the depth (see `meshcore::raster::UnwrapOptions`).
    #[arg(long, default_value_t = 1e-3)]
    depth_tolerance: f64,
    /// The atlas to write: .png (the photo's channels) or .jpg.
    #[arg(long)]
    out: PathBuf,
    /// Also write the mask of the texels seen (.png, 255 seen, 0 elsewhere).
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `meshlam unwrap`.
pub fn run(args: UnwrapArgs) -> Result<(), CliError> {
    let options = UnwrapOptions {
        depth_tolerance: args.depth_tolerance,
        dilation: args.dilation,
        ..UnwrapOptions::default()
    };
    let report = pipeline::unwrap_file(
        &args.input,
        &args.side.files()?,
        &args.image,
        &args.camera,
        args.params.as_deref(),
        args.size,
        options,
        &args.out,
        args.mask.as_deref(),
    )?;
    if args.json {
        print_json(&report)?;
    } else {
        out!(
            "{} -> {}: {} of {} texels on faces seen ({:.4} s)",
            args.input,
            args.out.display(),
            report.texels_seen,
            report.texels_on_faces,
            report.seconds.unwrap
        )?;
    }
    Ok(())
}

/// Arguments of `meshlam bench unwrap`.
#[derive(Debug, clap::Args)]
pub struct BenchUnwrapArgs {
    /// A mesh (OBJ with `vt`) or a model, as for `meshlam unwrap`.
    input: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// The photo.
    #[arg(long)]
    image: PathBuf,
    /// The camera file.
    #[arg(long)]
    camera: PathBuf,
    /// Width and height of the atlas.
    #[arg(long, default_value_t = 1024)]
    size: usize,
    /// Timed repetitions.
    #[arg(long, default_value_t = 20)]
    repeat: usize,
}

/// Runs `meshlam bench unwrap`: times [`meshcore::raster::unwrap`]; loading, the raster and the texel map happen
/// once, before (a training loop keeps the texel map of its UV layout).
pub fn bench(args: BenchUnwrapArgs) -> Result<BenchReport, CliError> {
    let p = pipeline::prepare_unwrap(
        &args.input,
        &args.side.files()?,
        None,
        &args.camera,
        &args.image,
        args.size,
        UnwrapOptions::default(),
    )?;
    time_op("unwrap", args.repeat, || p.unwrap())
}
