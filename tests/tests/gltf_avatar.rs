//! The exported glTF avatar played at its keyframes (`netbridge::avatar::eval`, the `gltf`
//! crate's reader, none of the exporter's code) against `rig::lbs::forward` on the same rig:
//! within 1e-5 m on every frame whose eyelid coefficients are negligible, for the built-in head
//! and for a re-rigged head (skin weights pruned to 4 influences: the comparison uses the same
//! pruned weights, and the pruning itself is measured and bounded against the full weights).
//! Eyelid frames are bounded separately (glTF morphs apply before skinning, FLAME's eyelids
//! after). Also: the file size of the built-in head's avatar, sparse targets, texture passing.

use netbridge::avatar::{build_avatar, eval::play_frame, Animation, AvatarOptions, Texture};
use rig::lbs::{forward, Params};
use rig::model::{HeadModel, HeadModelParts};
use sprs::TriMat;

/// The rig with every vertex's skin weights cut to its `k` largest, renormalised (as the
/// exporter does, in f64).
fn pruned(model: &HeadModel, k: usize) -> HeadModel {
    let mut t = TriMat::new((model.n_vertices(), model.n_joints()));
    for (v, row) in model.skin_weights().outer_iterator().enumerate() {
        let mut e: Vec<(usize, f64)> = row.iter().map(|(j, &x)| (j, x)).collect();
        e.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        e.truncate(k);
        let s: f64 = e.iter().map(|x| x.1).sum();
        for (j, x) in e {
            t.add_triplet(v, j, x / s);
        }
    }
    let mut parts: HeadModelParts = model.parts().clone();
    parts.skin_weights = t.to_csr();
    HeadModel::new(parts).unwrap()
}

fn max_gap(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Plays every frame and compares; returns (largest gap on eyelid-free frames, largest on
/// the others, largest pruning deviation).
fn compare(model: &HeadModel, options: &AvatarOptions) -> (f64, f64, f64) {
    let avatar = build_avatar(model, options).unwrap();
    let glb = avatar.to_glb().unwrap();
    let clip = options.clip.as_ref().unwrap();
    let cut = pruned(model, options.max_influences);
    let (mut plain, mut lids, mut prune) = (0.0f64, 0.0f64, 0.0f64);
    for (f, frame) in clip.frames.iter().enumerate() {
        let params = Params {
            shape: options.identity.clone(),
            frame: frame.clone(),
        };
        let want = forward::<f64>(&cut, &params).unwrap().vertices;
        let full = forward::<f64>(model, &params).unwrap().vertices;
        prune = prune.max(max_gap(&want, &full));
        let got = play_frame(&glb, f).unwrap();
        let mapped: Vec<[f64; 3]> = avatar
            .vertex_map
            .iter()
            .map(|&v| want[v as usize])
            .collect();
        let gap = max_gap(&got, &mapped);
        if frame.eyelids.iter().all(|e| e.abs() < 1e-9) {
            plain = plain.max(gap);
        } else {
            lids = lids.max(gap);
        }
    }
    (plain, lids, prune)
}

#[test]
fn the_builtin_avatar_plays_like_the_rig() {
    let head = rig::procedural::builtin_head();
    let options = AvatarOptions {
        clip: Some(Animation::demo(head)),
        identity: vec![0.5, -0.3, 0.2],
        ..AvatarOptions::default()
    };
    let (plain, lids, prune) = compare(head, &options);
    eprintln!(
        "builtin: plain frames {plain:.2e} m, eyelid frames {lids:.2e} m, pruning {prune:.2e} m"
    );
    assert!(plain <= 1e-5, "{plain}");
    assert!(lids <= 2e-3, "{lids}");
    // At most 3 influences per vertex: nothing pruned, the weights only renormalised.
    assert!(prune <= 1e-12, "{prune}");
    let avatar = build_avatar(head, &options).unwrap();
    let r = &avatar.report;
    assert_eq!(r.morph_targets, 15 + 36 + 2);
    assert!(r.sparse_targets > 0);
    assert_eq!(r.frames, 120);
    let bytes = avatar.to_glb().unwrap().len();
    eprintln!(
        "builtin avatar: {bytes} bytes, {} of {} targets sparse",
        r.sparse_targets, r.morph_targets
    );
    assert!(bytes < 5 << 20, "{bytes} bytes");
}

#[test]
fn a_rerigged_avatar_plays_like_its_pruned_rig_and_pruning_stays_small() {
    let head = rig::procedural::builtin_head();
    let d = rig::synthetic::hair_offsets(head, 0.05);
    let out = rig::rerig::rerig_loop(head, 2, &Default::default(), |_| {
        Ok::<_, String>(rig::rerig::IterationOffsets::Original(
            d.iter().map(|v| v.map(|x| 0.5 * x)).collect(),
        ))
    })
    .unwrap();
    let model = out.model;
    // Two influences (the rig has up to three): pruning happens and is measured.
    let options = AvatarOptions {
        clip: Some(Animation::demo(&model)),
        max_influences: 2,
        ..AvatarOptions::default()
    };
    let (plain, lids, prune) = compare(&model, &options);
    let avatar = build_avatar(&model, &options).unwrap();
    eprintln!(
        "rerigged ({} vertices): plain frames {plain:.2e} m, eyelid frames {lids:.2e} m, pruning {prune:.2e} m ({} vertices pruned, weight change {:.3})",
        model.n_vertices(),
        avatar.report.pruned_vertices,
        avatar.report.max_weight_change
    );
    assert!(plain <= 1e-5, "{plain}");
    assert!(lids <= 2e-3, "{lids}");
    assert!(avatar.report.pruned_vertices > 0);
    assert!(prune > 0.0 && prune <= 5e-3, "{prune}");
}

#[test]
fn textures_pass_through_and_bad_options_are_errors() {
    let head = rig::procedural::builtin_head();
    let png = [0x89, b'P', b'N', b'G', 13, 10, 26, 10, 0, 0];
    let t = Texture::from_bytes(png.to_vec()).unwrap();
    assert_eq!(t.mime_type, "image/png");
    assert!(Texture::from_bytes(b"GIF89a".to_vec()).is_err());
    let a = build_avatar(
        head,
        &AvatarOptions {
            texture: Some(t),
            ..AvatarOptions::default()
        },
    )
    .unwrap();
    assert_eq!(a.root.images.len(), 1);
    assert_eq!(a.root.materials.len(), 1);
    let bad = AvatarOptions {
        max_influences: 5,
        ..AvatarOptions::default()
    };
    assert!(build_avatar(head, &bad).is_err());
    let bad = AvatarOptions {
        identity: vec![0.0; 1000],
        ..AvatarOptions::default()
    };
    assert!(build_avatar(head, &bad).is_err());
}
