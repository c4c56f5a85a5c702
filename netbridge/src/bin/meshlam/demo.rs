//! `meshlam demo --out AVATAR.glb [--texture-size PX] [--json]`: the main job on the built-in
//! head, with nothing to bring ([`netbridge::pipeline::demo_job`]): a hair-like offset field made by code
//! ([`rig::synthetic::hair_offsets`] at the hair limit, 8 cm: smooth, outward over the scalp,
//! longer at the back, stretching its edges far past eps), 2 iterations of clip, correct, carry
//! and refit at eps 0.01, a procedurally painted texture
//! (netbridge paints it) and the built-in 4-second animation ([`netbridge::avatar::Animation::demo`]:
//! talking jaw, blinks, a brow raise, a smile, a neck turn, eye gaze), written as a glTF avatar.

use crate::avatar::{print_summary, run_job};
use crate::output::CliError;
use netbridge::pipeline::demo_job;
use std::path::PathBuf;

/// Arguments of `meshlam demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// The avatar: `.glb`, or `.gltf` with a `.bin` beside it.
    #[arg(long)]
    out: PathBuf,
    /// Width and height of the painted texture, pixels.
    #[arg(long, default_value_t = 1024)]
    texture_size: usize,
    /// Also write the carried rig (open npz layout, as `meshlam rerig` writes it).
    #[arg(long)]
    rig: Option<PathBuf>,
    /// Also write the painted texture (PNG), e.g. for `meshlam render RIG.npz --texture`.
    #[arg(long)]
    texture_out: Option<PathBuf>,
    /// Print one JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `meshlam demo`.
pub fn run(args: DemoArgs) -> Result<(), CliError> {
    let job = demo_job(
        &args.out,
        args.texture_size,
        args.rig.as_deref(),
        args.texture_out.as_deref(),
    );
    let v = run_job(job)?;
    print_summary(args.json, &v)
}
