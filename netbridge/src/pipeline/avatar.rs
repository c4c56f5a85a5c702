//! What `meshlam avatar` and `meshlam demo` run: network offsets in, an animatable avatar out.
//! The refinement loop of [`super::rerig`] (clip per part, deform, correct, carry, refit), then
//! the glTF export of [`crate::avatar`] with the optional texture (PNG or JPEG, stored as it is,
//! or painted by code) and animation (an npz with per-frame `pose`,
//! `expression`, `translation`, `eyelids` and a scalar `fps`, see
//! [`crate::avatar::Animation::read_npz`], or the built-in clip), and optionally the carried rig as
//! `meshlam rerig` writes it.
//!
//! The demo: the built-in head with a hair-like offset field made by code
//! ([`rig::synthetic::hair_offsets`] at the hair limit, 8 cm: smooth, outward over the scalp,
//! longer at the back, stretching its edges far past eps), 2 iterations at eps 0.01, a painted
//! texture and the built-in 4-second animation ([`crate::avatar::Animation::demo`]: talking jaw,
//! blinks, a brow raise, a smile, a neck turn, eye gaze).

use super::rerig::{rerig_npz, run_loop, RerigOptions};
use super::Error;
use crate::avatar::{build_avatar, Animation, AvatarOptions, AvatarReport, Texture};
use crate::model_io::npz_compression_for;
use crate::tensor::write_npz;
use rig::model::HeadModel;
use rig::rerig::RerigParams;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    pub clip: Option<AnimationSource>,
    /// The avatar file.
    pub out: &'a Path,
    /// The rig file.
    pub rig: Option<&'a Path>,
    /// Where to write the texture as well (the encoded PNG or JPEG).
    pub texture_out: Option<&'a Path>,
}

/// Where the animation comes from.
pub enum AnimationSource {
    /// An npz sequence.
    File(PathBuf),
    /// The built-in demo clip of [`Animation::demo`].
    Demo,
}

/// Reads a texture file (PNG or JPEG, kept as it is).
pub fn read_texture(path: &Path) -> Result<Texture, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::io(path.display(), source))?;
    Texture::from_bytes(bytes).map_err(super::within(path.display()))
}

/// Runs a job, telling `progress` what it is doing at each stage; returns its summary.
pub fn run_job(job: AvatarJob<'_>, progress: &mut dyn FnMut(&str)) -> Result<AvatarSummary, Error> {
    let start = Instant::now();
    let iterations = job.rerig.iterations.unwrap_or(job.fields.len());
    progress(&format!(
        "meshlam: {} iteration(s) of clip, correct, carry, refit on {} vertices ...",
        iterations,
        job.model.n_vertices()
    ));
    super::rerig::check_limits_for(job.model_name, job.model, &job.rerig.params.limits)?;
    let result = run_loop(job.model, &job.fields, &job.rerig)?;
    let rerig_seconds = start.elapsed().as_secs_f64();
    let t = Instant::now();
    let texture = match job.texture {
        None => None,
        Some(Ok(t)) => Some(t),
        Some(Err(size)) => {
            progress("meshlam: painting the texture ...");
            let png = crate::avatar::paint::paint_png(&result.model, size)?;
            Some(Texture::from_bytes(png)?)
        }
    };
    if let (Some(path), Some(t)) = (job.texture_out, &texture) {
        std::fs::write(path, &t.bytes).map_err(|source| Error::io(path.display(), source))?;
    }
    let paint_seconds = t.elapsed().as_secs_f64();
    let clip = match job.clip {
        None => None,
        Some(AnimationSource::Demo) => Some(Animation::demo(&result.model)),
        Some(AnimationSource::File(p)) => Some(Animation::read_npz(&p, &result.model)?),
    };
    progress("meshlam: writing the glTF ...");
    let t = Instant::now();
    let options = AvatarOptions {
        texture,
        clip,
        ..AvatarOptions::default()
    };
    let avatar = build_avatar(&result.model, &options)?;
    avatar.write(job.out)?;
    let export_seconds = t.elapsed().as_secs_f64();
    if let Some(r) = job.rig {
        let name = r.display().to_string();
        write_npz(
            r,
            &rerig_npz(&result, &name),
            npz_compression_for(&result.model),
        )
        .map_err(super::within(&name))?;
    }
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
    Ok(AvatarSummary {
        model: job.model_name.to_string(),
        out: job.out.display().to_string(),
        file_bytes,
        iterations: result.steps.iter().map(iteration_summary).collect(),
        warnings: super::rerig::clip_warnings(&result.steps),
        gltf: report.clone(),
        seconds: AvatarSeconds {
            rerig: rerig_seconds,
            texture: paint_seconds,
            export: export_seconds,
            total: start.elapsed().as_secs_f64(),
        },
    })
}

/// What `meshlam avatar --json` and `meshlam demo --json` print.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AvatarSummary {
    /// The model as given.
    pub model: String,
    /// The avatar file.
    pub out: String,
    /// Bytes written (a `.gltf` with its `.bin`).
    pub file_bytes: u64,
    /// One entry per refinement iteration.
    pub iterations: Vec<IterationSummary>,
    /// Parts of an iteration where clipping changed more than 1 % of the vertices
    /// ([`super::clip_warnings`]).
    pub warnings: Vec<String>,
    /// The export's report.
    pub gltf: AvatarReport,
    /// Where the time went.
    pub seconds: AvatarSeconds,
}

/// One refinement iteration of an [`AvatarSummary`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct IterationSummary {
    /// The iteration, from 1.
    pub iteration: usize,
    /// Vertices before the iteration.
    pub vertices_in: usize,
    /// Faces before the iteration.
    pub faces_in: usize,
    /// Vertices after the iteration.
    pub vertices_out: usize,
    /// Faces after the iteration.
    pub faces_out: usize,
    /// Clipping, per part.
    pub clipped: Vec<PartClip>,
    /// Edge splits of the correction.
    pub splits: usize,
    /// Folds fixed by a flip or a collapse.
    pub folds_fixed: usize,
    /// Folds left.
    pub folds_remaining: usize,
    /// Invalid faces removed.
    pub removed_faces: usize,
    /// The longest edge after the correction.
    pub max_edge_out: f64,
    /// The largest residual of the regressor fit, metres.
    pub regressor_residual_m: f64,
    /// Whether every joint was fitted within the tolerance.
    pub regressor_exact: bool,
    /// Seconds of the iteration.
    pub seconds: f64,
}

/// What clipping did to one part, in an [`IterationSummary`] (see
/// [`rig::clip::GroupClipReport`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct PartClip {
    /// The part's name.
    pub part: String,
    /// Its limit.
    pub limit: f64,
    /// Vertices in the part.
    pub vertices: usize,
    /// Vertices clipped.
    pub clipped: usize,
    /// The longest offset given to a clipped vertex, before clipping.
    pub max_clipped_input: f64,
}

/// The seconds of an avatar run: the loop, the texture, the export, in all.
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct AvatarSeconds {
    pub rerig: f64,
    pub texture: f64,
    pub export: f64,
    pub total: f64,
}

fn iteration_summary(s: &rig::rerig::StepReport) -> IterationSummary {
    let c = &s.correction;
    IterationSummary {
        iteration: s.iteration,
        vertices_in: s.vertices_in,
        faces_in: s.faces_in,
        vertices_out: s.vertices_out,
        faces_out: s.faces_out,
        clipped: s
            .clip
            .groups
            .iter()
            .map(|g| PartClip {
                part: g.name.clone(),
                limit: g.limit,
                vertices: g.vertices,
                clipped: g.clipped,
                max_clipped_input: g.max_clipped_input,
            })
            .collect(),
        splits: c.splits,
        folds_fixed: c.folds_fixed_by_flip + c.folds_fixed_by_collapse,
        folds_remaining: c.folds_remaining,
        removed_faces: c.removed_faces,
        max_edge_out: c.max_edge_out,
        regressor_residual_m: s.regressor.max_residual,
        regressor_exact: s.regressor.exact,
        seconds: s.seconds.total,
    }
}

/// The demo's offset amplitude: the paper's hair limit.
pub(crate) const DEMO_HAIR: f64 = 0.08;

/// The demo's job: the built-in head, the hair-like field, 2 iterations, a painted texture of
/// `texture_size` pixels and the built-in clip.
pub fn demo_job<'a>(
    out: &'a Path,
    texture_size: usize,
    rig: Option<&'a Path>,
    texture_out: Option<&'a Path>,
) -> AvatarJob<'a> {
    let head = rig::procedural::builtin_head();
    AvatarJob {
        model: head,
        model_name: "builtin",
        fields: vec![rig::synthetic::hair_offsets(head, DEMO_HAIR)],
        rerig: RerigOptions {
            iterations: Some(2),
            params: RerigParams::default(),
        },
        texture: Some(Err(texture_size)),
        clip: Some(AnimationSource::Demo),
        out,
        rig,
        texture_out,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avatar::eval::play_frame;

    #[test]
    fn the_demo_writes_a_textured_animated_avatar_that_plays() {
        let dir = super::super::test_support::test_dir("demo");
        let out = dir.join("demo.glb");
        let head = rig::procedural::builtin_head();
        let v = run_job(demo_job(&out, 64, None, None), &mut |_| {}).unwrap();
        assert_eq!(v.iterations.len(), 2);
        assert_eq!(v.gltf.frames, 120);
        assert!(v.iterations[1].vertices_out > head.n_vertices());
        let glb = std::fs::read(&out).unwrap();
        let doc = gltf::Gltf::from_slice(&glb).unwrap();
        assert_eq!(doc.images().count(), 1);
        assert_eq!(doc.animations().count(), 1);
        let rest = play_frame(&glb, 0).unwrap();
        let talking = play_frame(&glb, 60).unwrap();
        assert_eq!(rest.len(), talking.len());
        assert!(rest
            .iter()
            .zip(&talking)
            .any(|(a, b)| (a[1] - b[1]).abs() > 1e-3));
        // The .gltf form writes its buffer beside it.
        let gltf_out = dir.join("demo.gltf");
        let job = AvatarJob {
            model: head,
            model_name: "builtin",
            fields: vec![vec![[0.0; 3]; head.n_vertices()]],
            rerig: RerigOptions::default(),
            texture: None,
            clip: None,
            out: &gltf_out,
            rig: Some(&dir.join("rig.npz")),
            texture_out: None,
        };
        let v = run_job(job, &mut |_| {}).unwrap();
        assert!(dir.join("demo.bin").is_file() && dir.join("rig.npz").is_file());
        let json_len = std::fs::metadata(&gltf_out).unwrap().len();
        let bin_len = std::fs::metadata(dir.join("demo.bin")).unwrap().len();
        assert_eq!(v.file_bytes, json_len + bin_len);
    }
}
