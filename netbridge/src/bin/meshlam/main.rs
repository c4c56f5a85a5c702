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

/// Tells mimalloc to keep freed memory for the life of the process instead of handing it back
/// to the kernel a second after it was freed (its default). A run of `bench remesh` on a
/// million faces frees and reallocates arrays of tens of megabytes every iteration; each
/// hand-back made the next allocation fault in and zero fresh (huge) pages, about a fifth of
/// the run. The cost is that the process keeps its peak memory until it exits.
fn keep_freed_memory() {
    /// `mi_option_purge_delay` in mimalloc's `mi_option_e` (the same in its v2 and v3; the
    /// Rust bindings do not name it).
    const PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;
    // SAFETY: `mi_option_set` only stores an integer in mimalloc's option table (an atomic
    // store); the option and the value are valid by mimalloc's documentation (`purge_delay`,
    // milliseconds, -1 = never purge). No pointer crosses the boundary.
    #[allow(unsafe_code)]
    unsafe {
        libmimalloc_sys::mi_option_set(PURGE_DELAY, -1);
    }
}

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
    /// Offsets in, animatable glTF avatar out: clip, correct, carry the rig, export.
    Avatar(cli::avatar::AvatarArgs),
    /// Times one operation in-process and prints JSON.
    Bench(cli::bench::BenchArgs),
    /// Closest points of a mesh to query points (.npy) into an .npz.
    Closest(cli::closest::ClosestArgs),
    /// Writes a model (builtin, FLAME .pkl or .npz) in the open npz layout numpy/FLAME code reads.
    ConvertModel(cli::convert_model::ConvertModelArgs),
    /// The paper's topology correction: splits long edges, resolves folds and tiny faces.
    Correct(cli::correct::CorrectArgs),
    /// The main job on the built-in head: a hair-like field, 2 iterations, a painted, animated glTF.
    Demo(cli::demo::DemoArgs),
    /// Prints the defect report of a mesh file (OBJ), computed on the raw face list.
    Inspect(cli::inspect::InspectArgs),
    /// Writes a differential operator (Laplacian or mass matrix) as a scipy CSR .npz.
    Operator(cli::operator::OperatorArgs),
    /// Poses a head model (builtin, FLAME .pkl or .npz) and writes an OBJ with UVs or an .npy.
    Pose(cli::pose::PoseArgs),
    /// Face id, barycentrics and depth per pixel of a mesh or posed model seen by a camera.
    Rasterize(cli::rasterize::RasterizeArgs),
    /// Isotropic remeshing (Botsch & Kobbelt) with the provenance of every output vertex.
    Remesh(cli::remesh::RemeshArgs),
    /// Repairs a mesh file (OBJ) into a valid mesh and reports every repair.
    Repair(cli::repair::RepairArgs),
    /// Offsets in, rig out: clip, deform, correct the topology, carry the rig, refit the joints.
    Rerig(cli::rerig::RerigArgs),
    /// Renders a mesh or posed model through a camera to a PNG: textured, or flat-shaded.
    Render(cli::texture::RenderArgs),
    /// Carries a rig onto a mesh of any topology (robust skin-weight transfer of every channel).
    Transfer(cli::transfer::TransferArgs),
    /// Bakes a photo into the UV atlas of a mesh or posed model seen by the photo's camera.
    Unwrap(cli::texture::UnwrapArgs),
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        // Dispatch: one line each, in the same order as above.
        Command::Avatar(args) => cli::avatar::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Closest(args) => cli::closest::run(args),
        Command::ConvertModel(args) => cli::convert_model::run(args),
        Command::Correct(args) => cli::correct::run(args),
        Command::Demo(args) => cli::demo::run(args),
        Command::Inspect(args) => cli::inspect::run(args),
        Command::Operator(args) => cli::operator::run(args),
        Command::Pose(args) => cli::pose::run(args),
        Command::Remesh(args) => cli::remesh::run(args),
        Command::Repair(args) => cli::repair::run(args),
        Command::Rasterize(args) => cli::rasterize::run(args),
        Command::Rerig(args) => cli::rerig::run(args),
        Command::Render(args) => cli::texture::run_render(args),
        Command::Transfer(args) => cli::transfer::run(args),
        Command::Unwrap(args) => cli::texture::run_unwrap(args),
    }
}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader went away (`meshlam inspect --json big.obj | head -c 10`): nothing to say.
        Err(CliError::ClosedOutput) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("meshlam: error: {e}");
            ExitCode::FAILURE
        }
    }
}
