//! `meshlam bench OP ...`: times one operation in-process and prints
//! `{"op", "repeat", "median_seconds", "min_seconds"}` as JSON.

use crate::output::CliError;
use std::time::Instant;

/// The timing result printed by every `meshlam bench` op.
#[derive(Debug, Clone, serde::Serialize)]
pub(crate) struct BenchReport {
    /// The op's name, e.g. `build`.
    pub(crate) op: String,
    /// How many timed repetitions were run.
    pub(crate) repeat: usize,
    /// Median wall time of one repetition.
    pub(crate) median_seconds: f64,
    /// Fastest repetition.
    pub(crate) min_seconds: f64,
}

/// Runs `f` once to warm up, then `repeat` times, and returns the timing report.
pub(crate) fn time_op<T, E: Into<CliError>>(
    op: &str,
    repeat: usize,
    mut f: impl FnMut() -> Result<T, E>,
) -> Result<BenchReport, CliError> {
    /// More repetitions than anyone waits for: refused instead of allocated.
    const MAX_REPEAT: usize = 1_000_000;
    if repeat > MAX_REPEAT {
        return Err(CliError::Invalid(format!(
            "--repeat {repeat} exceeds {MAX_REPEAT}"
        )));
    }
    if repeat == 0 {
        return Err(CliError::Invalid("--repeat must be at least 1".into()));
    }
    std::hint::black_box(f().map_err(Into::into)?);
    let mut times = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let start = Instant::now();
        let out = f().map_err(Into::into)?;
        times.push(start.elapsed().as_secs_f64());
        std::hint::black_box(out);
    }
    let (median, min) = median_and_min(times);
    Ok(BenchReport {
        op: op.to_string(),
        repeat,
        median_seconds: median,
        min_seconds: min,
    })
}

/// The median (the mean of the middle two for an even count) and the minimum of `times`, which
/// must not be empty.
pub(crate) fn median_and_min(mut times: Vec<f64>) -> (f64, f64) {
    times.sort_by(f64::total_cmp);
    let n = times.len();
    let median = if n % 2 == 1 {
        times[n / 2]
    } else {
        0.5 * (times[n / 2 - 1] + times[n / 2])
    };
    (median, times[0])
}

/// Arguments of `meshlam bench`.
#[derive(Debug, clap::Args)]
pub(crate) struct BenchArgs {
    #[command(subcommand)]
    op: BenchOp,
}

#[derive(Debug, clap::Subcommand)]
enum BenchOp {
    // Ops: one line each, in alphabetical order.
    /// Building the half-edge mesh from already parsed arrays.
    Build(BuildArgs),
    /// Tree build plus closest-point queries.
    Closest(super::closest::BenchClosestArgs),
    /// The topology correction (import not timed).
    Correct(super::correct::BenchCorrectArgs),
    /// The cotangent Laplacian.
    Cotan(super::operator::BenchMeshArgs),
    /// The Laplacian loss and its gradient on a batch.
    LapLoss(super::operator::BenchLapLossArgs),
    /// One LBS frame with the identity prepared (or a batch with `--batch B`).
    Lbs(super::pose::LbsBenchArgs),
    /// The Voronoi mass matrix.
    Mass(super::operator::BenchMeshArgs),
    /// Rasterization of a mesh or posed model through a camera (loading not timed).
    Rasterize(super::rasterize::BenchRasterizeArgs),
    /// Isotropic remeshing (import not timed).
    Remesh(super::remesh::BenchRemeshArgs),
    /// The refinement loop on a rig: clip, correct, carry, refit the regressor.
    Rerig(super::rerig::BenchRerigArgs),
    /// The unwrap of a photo into a UV atlas (loading, raster and texel map not timed).
    Unwrap(super::unwrap::BenchUnwrapArgs),
}

/// Arguments of `meshlam bench build`.
#[derive(Debug, clap::Args)]
pub(crate) struct BuildArgs {
    /// The mesh file (OBJ).
    mesh: std::path::PathBuf,
    /// Timed repetitions.
    #[arg(long, default_value_t = 10)]
    repeat: usize,
}

/// Runs `meshlam bench`.
pub(crate) fn run(args: BenchArgs) -> Result<(), CliError> {
    let report = match args.op {
        // Dispatch: one line each.
        BenchOp::Build(a) => bench_build(a)?,
        BenchOp::Closest(a) => super::closest::bench_closest(a)?,
        BenchOp::Correct(a) => super::correct::bench_correct(a)?,
        BenchOp::Cotan(a) => super::operator::bench_cotan(a)?,
        BenchOp::LapLoss(a) => super::operator::bench_lap_loss(a)?,
        BenchOp::Lbs(a) => super::pose::bench_lbs(a)?,
        BenchOp::Mass(a) => super::operator::bench_mass(a)?,
        BenchOp::Rasterize(a) => super::rasterize::bench_rasterize(a)?,
        BenchOp::Remesh(a) => super::remesh::bench_remesh(a)?,
        BenchOp::Rerig(a) => super::rerig::bench_rerig(a)?,
        BenchOp::Unwrap(a) => super::unwrap::bench(a)?,
    };
    crate::output::print_json(&report)
}

fn bench_build(args: BuildArgs) -> Result<BenchReport, CliError> {
    // Parsing and index conversion are not timed; only `Mesh::from_triangles` is.
    let path = args.mesh.display().to_string();
    let data = meshcore::import::read_obj(&args.mesh)
        .map_err(|e| CliError::Invalid(format!("{path}: {e}")))?;
    let faces: Vec<[u32; 3]> = data
        .faces
        .iter()
        .map(|t| t.map(|i| u32::try_from(i).unwrap_or(u32::MAX)))
        .collect();
    time_op("build", args.repeat, || {
        meshcore::Mesh::from_triangles(data.positions.clone(), &faces)
            .map_err(|e| CliError::Invalid(format!("{path}: {e}")))
    })
}
