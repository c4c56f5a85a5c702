//! `meshlam avatar MODEL [--masks M.pkl] [--uvs T.npz] [--eyelids L.npy R.npy] --offsets
//! D.npy|D.npz|D.safetensors [--iterations N] [--max-edge EPS] [--limits FILE | --uniform-limit
//! METRES] [--texture T.png] [--anim A.npz] --out AVATAR.glb|AVATAR.gltf [--rig RIG.npz] [--json]`: the
//! main job, network offsets in, an animatable avatar out ([`netbridge::pipeline::run_job`]).
//! The offsets file is read as `meshlam rerig` reads it.

use crate::model_args::SideArgs;
use crate::output::{print_json, CliError};
use crate::progress::ProgressLine;
use netbridge::model_io::load_model_with;
use netbridge::pipeline::{self, AnimationSource, AvatarJob, RerigOptions};
use rig::rerig::RerigParams;
use serde_json::Value;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `meshlam avatar`.
#[derive(Debug, clap::Args)]
pub struct AvatarArgs {
    /// The model: `builtin`, a FLAME `.pkl` or an open-layout `.npz` / `.safetensors`.
    model: String,
    /// FLAME side files for a model.
    #[command(flatten)]
    side: SideArgs,
    /// Per-vertex offsets (`.npy`, `.npz` or `.safetensors`, as for `meshlam rerig`).
    #[arg(long)]
    offsets: PathBuf,
    /// Refinement iterations (a single offset field is applied in equal steps).
    #[arg(long, default_value_t = 2)]
    iterations: usize,
    /// The longest edge allowed after each correction (the paper's eps), model units.
    #[arg(long, default_value_t = 0.01)]
    max_edge: f64,
    /// Per-part offset limits (JSON, as for `meshlam rerig`); default: the paper's.
    #[arg(long)]
    limits: Option<PathBuf>,
    /// One limit for every vertex, model units (no parts, nothing locked): for a model without
    /// part regions when no masks are at hand.
    #[arg(long, value_name = "METRES", conflicts_with = "limits")]
    uniform_limit: Option<f64>,
    /// Base-colour texture (PNG or JPEG), stored in the file as it is.
    #[arg(long)]
    texture: Option<PathBuf>,
    /// Animation: an npz or safetensors file with per-frame pose, expression, translation,
    /// eyelids and fps.
    #[arg(long)]
    anim: Option<PathBuf>,
    /// The avatar: `.glb`, or `.gltf` with a `.bin` beside it.
    #[arg(long)]
    out: PathBuf,
    /// Also write the carried rig (open npz layout, as `meshlam rerig` writes it).
    #[arg(long)]
    rig: Option<PathBuf>,
    /// Print one JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs a job with a progress line on standard error when it is a terminal; returns the JSON
/// summary.
pub fn run_job(job: AvatarJob<'_>) -> Result<Value, CliError> {
    let mut progress = ProgressLine::new(std::io::stderr().is_terminal());
    let v = pipeline::run_job(job, &mut |text| progress.show(text))?;
    progress.finish();
    Ok(serde_json::to_value(v)?)
}

/// The limits of `--uniform-limit`.
pub fn uniform_limits(limit: f64) -> Result<rig::clip::OffsetLimits, CliError> {
    let l = rig::clip::OffsetLimits::uniform(limit);
    l.check()
        .map_err(|e| CliError::Invalid(format!("--uniform-limit: {e}")))?;
    Ok(l)
}

/// Writes the summary's clipping warnings to standard error, one `warning:` line each.
pub fn print_warnings(v: &Value) {
    for w in v["warnings"].as_array().into_iter().flatten() {
        if let Some(w) = w.as_str() {
            eprintln!("warning: {w}");
        }
    }
}

/// Prints a job's summary: JSON, or one line (and the clipping warnings on standard error).
pub fn print_summary(json: bool, v: &Value) -> Result<(), CliError> {
    if json {
        print_json(v)?;
        return Ok(());
    }
    print_warnings(v);
    let its = v["iterations"].as_array().map(Vec::len).unwrap_or(0);
    let last = &v["iterations"][its.saturating_sub(1)];
    out!(
        "{}: {} vertices, {} faces after {its} iteration(s), {} morph targets, {} frames, {:.2} MB \
         ({:.3} s); open it in any glTF viewer",
        v["out"].as_str().unwrap_or("?"),
        last["vertices_out"],
        last["faces_out"],
        v["gltf"]["morph_targets"],
        v["gltf"]["frames"],
        v["file_bytes"].as_f64().unwrap_or(0.0) / 1e6,
        v["seconds"]["total"].as_f64().unwrap_or(f64::NAN),
    )?;
    Ok(())
}

/// Runs `meshlam avatar`.
pub fn run(args: AvatarArgs) -> Result<(), CliError> {
    let model = load_model_with(&args.model, &args.side.files()?).map_err(pipeline::Error::from)?;
    let mut params = RerigParams {
        max_edge: args.max_edge,
        ..RerigParams::default()
    };
    if let Some(l) = &args.limits {
        params.limits = pipeline::read_limits(l)?;
    }
    if let Some(u) = args.uniform_limit {
        params.limits = uniform_limits(u)?;
    }
    let texture = match &args.texture {
        Some(p) => Some(Ok(pipeline::read_texture(p)?)),
        None => None,
    };
    let job = AvatarJob {
        model: &model,
        model_name: &args.model,
        fields: pipeline::read_offsets(&args.offsets)?,
        rerig: RerigOptions {
            iterations: Some(args.iterations),
            params,
        },
        texture,
        clip: args.anim.clone().map(AnimationSource::File),
        out: &args.out,
        rig: args.rig.as_deref(),
        texture_out: None,
    };
    let v = run_job(job)?;
    print_summary(args.json, &v)
}
