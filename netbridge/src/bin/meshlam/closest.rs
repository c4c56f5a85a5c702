//! `meshlam closest MESH --points P.npy --out RESULT.npz`: closest points of the mesh (OBJ) to
//! each query point ([`netbridge::pipeline::closest_file`] documents the output); a one-line JSON
//! summary is printed. Also home of `meshlam bench closest`.

use crate::bench::{time_op, BenchReport};
use crate::output::{print_json, CliError};
use meshcore::spatial::FaceBvh;
use netbridge::pipeline::{self, bench_points, load_triangles, read_points};
use std::path::PathBuf;

/// Arguments of `meshlam closest`.
#[derive(Debug, clap::Args)]
pub struct ClosestArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// Query points, `Q x 3` (`.npy`, or `points` of an `.npz` / `.safetensors`).
    #[arg(long)]
    points: PathBuf,
    /// Output `.npz`.
    #[arg(long)]
    out: PathBuf,
}

/// Runs `meshlam closest`.
pub fn run(args: ClosestArgs) -> Result<(), CliError> {
    print_json(&pipeline::closest_file(
        &args.mesh,
        &args.points,
        &args.out,
    )?)
}

/// Arguments of `meshlam bench closest`.
#[derive(Debug, clap::Args)]
pub struct BenchClosestArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// Number of query points (deterministic pseudo-random, in the padded bounding box).
    #[arg(long, default_value_t = 100_000)]
    points: usize,
    /// Read the query points from this `Q x 3` `.npy` instead (then `--points` is ignored).
    #[arg(long)]
    queries: Option<PathBuf>,
    /// Timed repetitions.
    #[arg(long, default_value_t = 5)]
    repeat: usize,
}

/// `meshlam bench closest MESH --points N`: tree build plus N closest-point queries.
pub fn bench_closest(args: BenchClosestArgs) -> Result<BenchReport, CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    let q = match &args.queries {
        Some(path) => read_points(path)?,
        None => bench_points(&v, args.points),
    };
    time_op("closest", args.repeat, || {
        let bvh = FaceBvh::new(&v, &f).map_err(pipeline::Error::from)?;
        bvh.closest_points(&q).map_err(pipeline::Error::from)
    })
}
