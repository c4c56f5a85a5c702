//! `meshlam avatar MODEL --offsets D.npy|D.npz|D.safetensors [--iterations N] [--max-edge EPS] [--limits FILE]
//! [--texture T.png] [--anim A.npz] --out AVATAR.glb|AVATAR.gltf [--rig RIG.npz] [--json]`: the
//! main job: network offsets in, an animatable avatar out. The refinement loop of
//! `meshlam rerig` (clip per part, deform, correct, carry, refit; 2 iterations by default), then
//! the glTF export of [`crate::avatar`] with the optional texture (PNG or JPEG, stored as it is)
//! and animation (an npz with per-frame `pose`, `expression`, `translation`, `eyelids` and a
//! scalar `fps`, see [`crate::avatar::Clip::read_npz`]). `--rig` also writes the carried rig as
//! `meshlam rerig` does. The offsets file is read as `meshlam rerig` reads it.

use super::rerig::{read_limits, read_offsets, rerig_npz, run_loop, RerigOptions};
use super::shared::ProgressLine;
use super::CliError;
use crate::avatar::{build_avatar, AvatarOptions, AvatarReport, Clip, Texture};
use crate::model_io::{load_model, npz_compression_for};
use crate::tensor::write_npz;
use rig::model::HeadModel;
use rig::rerig::RerigParams;
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `meshlam avatar`.
#[derive(Debug, clap::Args)]
pub struct AvatarArgs {
    /// The model: `builtin`, a FLAME `.pkl` or an open-layout `.npz` / `.safetensors`.
    model: String,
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

/// The pieces of one avatar run.
pub struct AvatarJob<'a> {
    /// The model.
    pub model: &'a HeadModel,
    /// Its name in the summary.
    pub model_name: &'a str,
    /// The offset fields.
    pub fields: Vec<Vec<[f64; 3]>>,
    /// Loop options.
    pub rerig: RerigOptions,
    /// The texture, given or to paint (`Err(size)`: paint one of that size).
    pub texture: Option<Result<Texture, usize>>,
    /// The animation, read or built.
    pub clip: Option<ClipSource>,
    /// The avatar file.
    pub out: &'a Path,
    /// The rig file.
    pub rig: Option<&'a Path>,
    /// Where to write the texture as well (the encoded PNG or JPEG).
    pub texture_out: Option<&'a Path>,
}

/// Where the animation comes from.
pub enum ClipSource {
    /// An npz sequence.
    File(PathBuf),
    /// The built-in demo clip of [`Clip::demo`].
    Demo,
}

fn read_file(path: &Path) -> Result<Vec<u8>, CliError> {
    std::fs::read(path).map_err(|source| CliError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Runs a job with a progress line on standard error when it is a terminal; returns the JSON
/// summary.
pub fn run_job(job: AvatarJob<'_>) -> Result<Value, CliError> {
    let mut progress = ProgressLine::new(std::io::stderr().is_terminal());
    let start = Instant::now();
    let iterations = job.rerig.iterations.unwrap_or(job.fields.len());
    progress.show(&format!(
        "meshlam: {} iteration(s) of clip, correct, carry, refit on {} vertices ...",
        iterations,
        job.model.n_vertices()
    ));
    let result = run_loop(job.model, &job.fields, &job.rerig)?;
    let rerig_seconds = start.elapsed().as_secs_f64();
    let t = Instant::now();
    let texture = match job.texture {
        None => None,
        Some(Ok(t)) => Some(t),
        Some(Err(size)) => {
            progress.show("meshlam: painting the texture ...");
            let png = crate::avatar::paint::paint_png(&result.model, size)
                .map_err(|e| CliError::Invalid(e.to_string()))?;
            Some(Texture::from_bytes(png).map_err(|e| CliError::Invalid(e.to_string()))?)
        }
    };
    if let (Some(path), Some(t)) = (job.texture_out, &texture) {
        std::fs::write(path, &t.bytes).map_err(|source| CliError::Io {
            path: path.display().to_string(),
            source,
        })?;
    }
    let paint_seconds = t.elapsed().as_secs_f64();
    let clip = match job.clip {
        None => None,
        Some(ClipSource::Demo) => Some(Clip::demo(&result.model)),
        Some(ClipSource::File(p)) => {
            Some(Clip::read_npz(&p, &result.model).map_err(|e| CliError::Invalid(e.to_string()))?)
        }
    };
    progress.show("meshlam: writing the glTF ...");
    let t = Instant::now();
    let options = AvatarOptions {
        texture,
        clip,
        ..AvatarOptions::default()
    };
    let avatar =
        build_avatar(&result.model, &options).map_err(|e| CliError::Invalid(e.to_string()))?;
    avatar
        .write(job.out)
        .map_err(|e| CliError::Invalid(e.to_string()))?;
    let export_seconds = t.elapsed().as_secs_f64();
    if let Some(r) = job.rig {
        let name = r.display().to_string();
        write_npz(
            r,
            &rerig_npz(&result, &name),
            npz_compression_for(&result.model),
        )
        .map_err(|e| CliError::Invalid(format!("{name}: {e}")))?;
    }
    progress.finish();
    // A .gltf keeps its buffer in the .bin beside it: both count.
    let size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let is_gltf = job
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    let file_bytes = size(job.out)
        + if is_gltf {
            size(&job.out.with_extension("bin"))
        } else {
            0
        };
    let report: &AvatarReport = &avatar.report;
    Ok(json!({
        "model": job.model_name,
        "out": job.out.display().to_string(),
        "file_bytes": file_bytes,
        "iterations": result.steps.iter().map(|s| json!({
            "iteration": s.iteration,
            "vertices_in": s.vertices_in,
            "faces_in": s.faces_in,
            "vertices_out": s.vertices_out,
            "faces_out": s.faces_out,
            "clipped": s.clip.groups.iter().map(|g| json!({
                "part": g.name, "limit": g.limit, "vertices": g.vertices, "clipped": g.clipped,
                "max_clipped_input": g.max_clipped_input,
            })).collect::<Vec<_>>(),
            "splits": s.correction.splits,
            "folds_fixed": s.correction.folds_fixed_by_flip + s.correction.folds_fixed_by_collapse,
            "folds_remaining": s.correction.folds_remaining,
            "removed_faces": s.correction.removed_faces,
            "max_edge_out": s.correction.max_edge_out,
            "regressor_residual_m": s.regressor.max_residual,
            "regressor_exact": s.regressor.exact,
            "seconds": s.seconds.total,
        })).collect::<Vec<_>>(),
        "gltf": report,
        "seconds": {
            "rerig": rerig_seconds,
            "texture": paint_seconds,
            "export": export_seconds,
            "total": start.elapsed().as_secs_f64(),
        },
    }))
}

/// Prints a job's summary: JSON, or one line.
pub fn print_summary(json: bool, v: &Value) -> Result<(), CliError> {
    if json {
        crate::cli::out!("{}", serde_json::to_string(v).map_err(CliError::other)?)?;
        return Ok(());
    }
    let its = v["iterations"].as_array().map(Vec::len).unwrap_or(0);
    let last = &v["iterations"][its.saturating_sub(1)];
    crate::cli::out!(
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
    let model = load_model(&args.model).map_err(|e| CliError::Invalid(e.to_string()))?;
    let mut params = RerigParams {
        max_edge: args.max_edge,
        ..RerigParams::default()
    };
    if let Some(l) = &args.limits {
        params.limits = read_limits(l)?;
    }
    let texture = match &args.texture {
        Some(p) => Some(Ok(Texture::from_bytes(read_file(p)?)
            .map_err(|e| CliError::Invalid(format!("{}: {e}", p.display())))?)),
        None => None,
    };
    let job = AvatarJob {
        model: &model,
        model_name: &args.model,
        fields: read_offsets(&args.offsets)?,
        rerig: RerigOptions {
            iterations: Some(args.iterations),
            params,
        },
        texture,
        clip: args.anim.clone().map(ClipSource::File),
        out: &args.out,
        rig: args.rig.as_deref(),
        texture_out: None,
    };
    let v = run_job(job)?;
    print_summary(args.json, &v)
}
