//! `meshlam rasterize MESH|MODEL --camera CAM.json [--params P.npz] [--cull-back-faces]
//! --out RAST.npz [--json]`: the raw raster buffers of a mesh (OBJ) or of a posed model
//! (`builtin`, a FLAME `.pkl`, the open layout; posed with the first parameter set of
//! `--params`, the rest pose without) seen by a camera ([`netbridge::camera`]); see [`netbridge::pipeline::rasterize_file`].
//!
//! RAST.npz holds `face_id` (H x W int32, -1 where no face), `barycentric` (H x W x 3 float64,
//! the weights of the face's three corners in the order of `faces`), `depth` (H x W float64,
//! camera z, inf where no face) and `faces` (F x 3 int64); pixel `(row, col)` has its centre at
//! `(col + 0.5, row + 0.5)`. See [`meshcore::raster`] for the fill rule and clipping.

use crate::bench::{time_op, BenchReport};
use crate::model_args::SideArgs;
use crate::output::{print_json, CliError};
use meshcore::raster::{rasterize, rasterize_into, Raster, RasterOptions};
use netbridge::pipeline::{self, input_triangles, read_camera};
use std::path::PathBuf;

/// Arguments of `meshlam rasterize`.
#[derive(Debug, clap::Args)]
pub struct RasterizeArgs {
    /// A mesh (OBJ), or a model: `builtin`, a FLAME `.pkl`, an open-layout `.npz` / `.safetensors`.
    input: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// The camera (JSON, or an npz / safetensors with the same keys).
    #[arg(long)]
    camera: PathBuf,
    /// Model parameters (as for `meshlam pose`; the first set is used).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Skip faces seen from behind.
    #[arg(long)]
    cull_back_faces: bool,
    /// The buffers to write (.npz).
    #[arg(long)]
    out: PathBuf,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `meshlam rasterize`.
pub fn run(args: RasterizeArgs) -> Result<(), CliError> {
    let options = RasterOptions {
        cull_back_faces: args.cull_back_faces,
    };
    let report = pipeline::rasterize_file(
        &args.input,
        &args.side.files()?,
        &args.camera,
        args.params.as_deref(),
        &options,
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

/// Arguments of `meshlam bench rasterize`.
#[derive(Debug, clap::Args)]
pub struct BenchRasterizeArgs {
    /// A mesh (OBJ) or a model, as for `meshlam rasterize`.
    input: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// The camera file.
    #[arg(long)]
    camera: PathBuf,
    /// Timed repetitions.
    #[arg(long, default_value_t = 20)]
    repeat: usize,
    /// Rasterize into the same buffers each time (`rasterize_into`, as a loop over frames
    /// does) instead of allocating new ones.
    #[arg(long)]
    reuse: bool,
}

/// Runs `meshlam bench rasterize`: times [`rasterize`] (or `rasterize_into` with `--reuse`);
/// loading happens once, before.
pub fn bench_rasterize(args: BenchRasterizeArgs) -> Result<BenchReport, CliError> {
    let cam = read_camera(&args.camera)?;
    let (v, f) = input_triangles(&args.input, &args.side.files()?, None)?;
    let options = RasterOptions::default();
    let invalid = pipeline::Error::from;
    if args.reuse {
        let mut raster = Raster::default();
        time_op("rasterize_into", args.repeat, || {
            rasterize_into(&v, &f, &cam, &options, &mut raster).map_err(invalid)
        })
    } else {
        time_op("rasterize", args.repeat, || {
            rasterize(&v, &f, &cam, &options).map_err(invalid)
        })
    }
}
