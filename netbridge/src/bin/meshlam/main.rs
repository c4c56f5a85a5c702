//! The `meshlam` command line. Each subcommand has a module here with its arguments, what it
//! prints and its `bench` op; the work itself is [`netbridge::pipeline`]'s. This file only
//! dispatches and turns errors into exit codes.

#[macro_use]
mod output;

mod avatar;
mod bench;
mod closest;
mod convert_model;
mod correct;
mod demo;
mod inspect;
mod model_args;
mod operator;
mod pose;
mod progress;
mod rasterize;
mod remesh;
mod render;
mod repair;
mod rerig;
mod transfer;
mod unwrap;

use clap::{Parser, Subcommand};
use output::CliError;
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
    Avatar(avatar::AvatarArgs),
    /// Times one operation in-process and prints JSON.
    Bench(bench::BenchArgs),
    /// Closest points of a mesh to query points (.npy) into an .npz.
    Closest(closest::ClosestArgs),
    /// Writes a model (builtin, FLAME .pkl or .npz) in the open npz layout numpy/FLAME code reads.
    ConvertModel(convert_model::ConvertModelArgs),
    /// The paper's topology correction: splits long edges, resolves folds and tiny faces.
    Correct(correct::CorrectArgs),
    /// The main job on the built-in head: a hair-like field, 2 iterations, a painted, animated glTF.
    Demo(demo::DemoArgs),
    /// Prints the defect report of a mesh file (OBJ), computed on the raw face list.
    Inspect(inspect::InspectArgs),
    /// Writes a differential operator (Laplacian or mass matrix) as a scipy CSR .npz.
    Operator(operator::OperatorArgs),
    /// Poses a head model (builtin, FLAME .pkl or .npz) and writes an OBJ with UVs or an .npy.
    Pose(pose::PoseArgs),
    /// Face id, barycentrics and depth per pixel of a mesh or posed model seen by a camera.
    Rasterize(rasterize::RasterizeArgs),
    /// Isotropic remeshing (Botsch & Kobbelt) with the provenance of every output vertex.
    Remesh(remesh::RemeshArgs),
    /// Renders a mesh or posed model through a camera to a PNG: textured, or flat-shaded.
    Render(render::RenderArgs),
    /// Repairs a mesh file (OBJ) into a valid mesh and reports every repair.
    Repair(repair::RepairArgs),
    /// Offsets in, rig out: clip, deform, correct the topology, carry the rig, refit the joints.
    Rerig(rerig::RerigArgs),
    /// Carries a rig onto a mesh of any topology (robust skin-weight transfer of every channel).
    Transfer(transfer::TransferArgs),
    /// Bakes a photo into the UV atlas of a mesh or posed model seen by the photo's camera.
    Unwrap(unwrap::UnwrapArgs),
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        // Dispatch: one line each, in the same order as above.
        Command::Avatar(args) => avatar::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Closest(args) => closest::run(args),
        Command::ConvertModel(args) => convert_model::run(args),
        Command::Correct(args) => correct::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Operator(args) => operator::run(args),
        Command::Pose(args) => pose::run(args),
        Command::Rasterize(args) => rasterize::run(args),
        Command::Remesh(args) => remesh::run(args),
        Command::Render(args) => render::run(args),
        Command::Repair(args) => repair::run(args),
        Command::Rerig(args) => rerig::run(args),
        Command::Transfer(args) => transfer::run(args),
        Command::Unwrap(args) => unwrap::run(args),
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
