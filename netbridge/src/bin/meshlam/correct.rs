//! `meshlam correct IN OUT --max-edge EPS [--reference REF] [--lock FILE] [--provenance P.npz]
//! [--json]`: the paper's topology correction on a mesh file ([`netbridge::pipeline::correct_file`]),
//! and `meshlam bench correct`.

use crate::bench::{time_op, BenchReport};
use crate::output::{print_report, CliError};
use meshcore::remesh::correct_topology;
use netbridge::pipeline;
use std::path::PathBuf;

/// Arguments of `meshlam correct`.
#[derive(Debug, clap::Args)]
pub struct CorrectArgs {
    /// The deformed mesh (OBJ).
    input: PathBuf,
    /// The corrected mesh to write (OBJ, with UVs when the input has them).
    output: PathBuf,
    /// The longest edge allowed in the output (the paper's eps).
    #[arg(long)]
    max_edge: f64,
    /// Positions before the deformation (OBJ, or N x 3 in a tensor file: .npy, or `positions`
    /// of an .npz / .safetensors), one per vertex of the input.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Vertex indices of the input to lock (integer tensor file: .npy, or `locked` of an .npz /
    /// .safetensors; or whitespace-separated text).
    #[arg(long)]
    lock: Option<PathBuf>,
    /// Where to write the provenance matrix P (scipy CSR .npz).
    #[arg(long)]
    provenance: Option<PathBuf>,
    /// The most output faces accepted, checked on an estimate before any work (about 500 bytes
    /// of memory each).
    #[arg(long, default_value_t = meshcore::remesh::DEFAULT_MAX_FACES)]
    max_faces: usize,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Arguments of `meshlam bench correct`.
#[derive(Debug, clap::Args)]
pub struct BenchCorrectArgs {
    /// The deformed mesh (OBJ).
    mesh: PathBuf,
    /// The longest edge allowed.
    #[arg(long)]
    max_edge: f64,
    /// Positions before the deformation (OBJ or N x 3 .npy).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Timed repetitions.
    #[arg(long, default_value_t = 10)]
    repeat: usize,
}

/// Runs `meshlam correct`.
pub fn run(args: CorrectArgs) -> Result<(), CliError> {
    let v = pipeline::correct_file(
        &args.input,
        &args.output,
        args.max_edge,
        args.reference.as_deref(),
        args.lock.as_deref(),
        args.provenance.as_deref(),
        args.max_faces,
    )?;
    let v = serde_json::to_value(v)?;
    let summary = format!(
        "{} -> {} vertices, {} splits, {} folds fixed ({} remaining), {} tiny faces removed, max edge {:.6}",
        v["vertices_in"],
        v["vertices_out"],
        v["splits"],
        v["folds_fixed"],
        v["folds_remaining"],
        v["removed_faces"],
        v["max_edge_out"].as_f64().unwrap_or(f64::NAN),
    );
    print_report(args.json, &v, &args.input, &args.output, &summary)
}

/// Runs `meshlam bench correct`: times `correct_topology` on the imported mesh; reading and
/// importing the files happens once, before the timed repetitions.
pub fn bench_correct(args: BenchCorrectArgs) -> Result<BenchReport, CliError> {
    let (repaired, params, _) =
        pipeline::prepare_correction(&args.mesh, args.max_edge, args.reference.as_deref(), None)?;
    time_op("correct", args.repeat, || {
        correct_topology(&repaired.mesh, &params).map_err(pipeline::Error::from)
    })
}
