//! `meshlam demo --out AVATAR.glb [--texture-size PX] [--json]`: the main job on the built-in
//! head, with nothing to bring: a hair-like offset field made by code
//! ([`rig::synthetic::hair_offsets`] at the hair limit, 8 cm: smooth, outward over the scalp,
//! longer at the back, stretching its edges far past eps), 2 iterations of clip, correct, carry
//! and refit at eps 0.01, a procedurally painted texture
//! ([`crate::avatar::paint`]) and the built-in 4-second animation ([`crate::avatar::Clip::demo`]:
//! talking jaw, blinks, a brow raise, a smile, a neck turn, eye gaze), written as a glTF avatar.

use super::avatar::{print_summary, run_job, AvatarJob, ClipSource};
use super::rerig::RerigOptions;
use super::CliError;
use rig::rerig::RerigParams;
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

/// The demo's offset amplitude: the paper's hair limit.
pub const DEMO_HAIR: f64 = 0.08;

/// Runs `meshlam demo`.
pub fn run(args: DemoArgs) -> Result<(), CliError> {
    let head = rig::procedural::builtin_head();
    let job = AvatarJob {
        model: head,
        model_name: "builtin",
        fields: vec![rig::synthetic::hair_offsets(head, DEMO_HAIR)],
        rerig: RerigOptions {
            iterations: Some(2),
            params: RerigParams::default(),
        },
        texture: Some(Err(args.texture_size)),
        clip: Some(ClipSource::Demo),
        out: &args.out,
        rig: args.rig.as_deref(),
        texture_out: args.texture_out.as_deref(),
    };
    let v = run_job(job)?;
    print_summary(args.json, &v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avatar::eval::play_frame;

    #[test]
    fn the_demo_writes_a_textured_animated_avatar_that_plays() {
        let dir = crate::cli::test_support::test_dir("demo");
        let out = dir.join("demo.glb");
        let head = rig::procedural::builtin_head();
        let job = AvatarJob {
            model: head,
            model_name: "builtin",
            fields: vec![rig::synthetic::hair_offsets(head, DEMO_HAIR)],
            rerig: RerigOptions {
                iterations: Some(2),
                params: RerigParams::default(),
            },
            texture: Some(Err(64)),
            clip: Some(ClipSource::Demo),
            out: &out,
            rig: None,
            texture_out: None,
        };
        let v = run_job(job).unwrap();
        assert_eq!(v["iterations"].as_array().unwrap().len(), 2);
        assert_eq!(v["gltf"]["frames"], 120);
        assert!(v["iterations"][1]["vertices_out"].as_u64().unwrap() > head.n_vertices() as u64);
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
        let v = run_job(job).unwrap();
        assert!(dir.join("demo.bin").is_file() && dir.join("rig.npz").is_file());
        let json_len = std::fs::metadata(&gltf_out).unwrap().len();
        let bin_len = std::fs::metadata(dir.join("demo.bin")).unwrap().len();
        assert_eq!(v["file_bytes"].as_u64().unwrap(), json_len + bin_len);
    }
}
