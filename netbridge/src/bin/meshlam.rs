//! The `meshlam` command line. Each subcommand's arguments and logic live in
//! `netbridge::cli::<name>`; this file only dispatches and turns errors into exit codes.

use clap::{Parser, Subcommand};
use netbridge::cli::{self, CliError};
use std::process::ExitCode;

/// Every subcommand allocates and frees arrays of megabytes per call (a corrected mesh, its
/// provenance matrices, a batch of posed frames). With the system allocator those pages go
/// back to the kernel on free and fault in again, zeroed, on the next call, which cost more
/// than the geometry in `bench correct`; mimalloc keeps them for reuse.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Geometry engine for feed-forward animatable mesh head avatars.
#[derive(Parser)]
#[command(name = "meshlam", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    // Subcommands: one line each, in alphabetical order.
    /// Times one operation in-process and prints JSON.
    Bench(cli::bench::BenchArgs),
    /// Closest points of a mesh to query points (.npy) into an .npz.
    Closest(cli::closest::ClosestArgs),
    /// Writes a model (builtin, FLAME .pkl or .npz) in the open npz layout numpy/FLAME code reads.
    ConvertModel(cli::convert_model::ConvertModelArgs),
    /// The paper's topology correction: splits long edges, resolves folds and tiny faces.
    Correct(cli::correct::CorrectArgs),
    /// Prints the defect report of a mesh file (OBJ), computed on the raw face list.
    Inspect(cli::inspect::InspectArgs),
    /// Writes a differential operator (Laplacian or mass matrix) as a scipy CSR .npz.
    Operator(cli::operator::OperatorArgs),
    /// Poses a head model (builtin, FLAME .pkl or .npz) and writes an OBJ with UVs or an .npy.
    Pose(cli::pose::PoseArgs),
    /// Isotropic remeshing (Botsch & Kobbelt) with the provenance of every output vertex.
    Remesh(cli::remesh::RemeshArgs),
    /// Repairs a mesh file (OBJ) into a valid mesh and reports every repair.
    Repair(cli::repair::RepairArgs),
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        // Dispatch: one line each, in the same order as above.
        Command::Bench(args) => cli::bench::run(args),
        Command::Closest(args) => cli::closest::run(args),
        Command::ConvertModel(args) => cli::convert_model::run(args),
        Command::Correct(args) => cli::correct::run(args),
        Command::Inspect(args) => cli::inspect::run(args),
        Command::Operator(args) => cli::operator::run(args),
        Command::Pose(args) => cli::pose::run(args),
        Command::Remesh(args) => cli::remesh::run(args),
        Command::Repair(args) => cli::repair::run(args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("meshlam: error: {e}");
            ExitCode::FAILURE
        }
    }
}
