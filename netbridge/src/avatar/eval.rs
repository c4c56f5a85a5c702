//! A reader that plays a `.glb` the way a glTF viewer does, at the keyframes of its first
//! animation: node transforms from the animation channels, morph targets (sparse or dense)
//! weighted, then linear blend skinning with `JOINTS_0` / `WEIGHTS_0` and the inverse bind
//! matrices. It uses the `gltf` crate's reader only, none of the exporter's code, so tests can
//! check an exported file against `rig::lbs`.
//!
//! ```
//! use netbridge::avatar::{build_avatar, eval::play_frame, AvatarOptions, Animation};
//! let head = rig::procedural::builtin_head();
//! let options = AvatarOptions { clip: Some(Animation::demo(head)), ..AvatarOptions::default() };
//! let glb = build_avatar(head, &options).unwrap().to_glb().unwrap();
//! let v = play_frame(&glb, 10).unwrap();
//! assert!(!v.is_empty());
//! ```

// Index loops over joints, axes and matrix entries read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix4, Quaternion, Translation3, UnitQuaternion, Vector3};

/// Why a file could not be played.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The file is not a readable glTF.
    #[error("gltf: {0}")]
    Gltf(#[from] gltf::Error),
    /// Something the player needs is missing or unsupported.
    #[error("{0}")]
    Unsupported(String),
}

fn missing(what: &str) -> EvalError {
    EvalError::Unsupported(format!("the file has no {what}"))
}

/// The posed positions of the first mesh's first primitive at keyframe `frame` of the first
/// animation (the rest pose when the file has no animation), one per glTF vertex.
pub fn play_frame(glb: &[u8], frame: usize) -> Result<Vec<[f64; 3]>, EvalError> {
    let g = gltf::Gltf::from_slice(glb)?;
    let blob = g.blob.as_deref().ok_or_else(|| missing("binary chunk"))?;
    let get = |_: gltf::Buffer<'_>| Some(blob);
    let doc = &g.document;
    // Node locals (T, R, S), then the animation's values at the keyframe.
    let mut trs: Vec<([f64; 3], [f64; 4], [f64; 3])> = doc
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            (t.map(f64::from), r.map(f64::from), s.map(f64::from))
        })
        .collect();
    let mesh_node = doc
        .nodes()
        .find(|n| n.mesh().is_some() && n.skin().is_some())
        .ok_or_else(|| missing("skinned mesh node"))?;
    let mesh = mesh_node.mesh().ok_or_else(|| missing("mesh"))?;
    let mut morph: Vec<f64> = mesh
        .weights()
        .map(|w| w.iter().map(|&x| f64::from(x)).collect())
        .unwrap_or_default();
    if let Some(anim) = doc.animations().next() {
        for ch in anim.channels() {
            let r = ch.reader(get);
            let node = ch.target().node().index();
            use gltf::animation::util::ReadOutputs;
            match r.read_outputs().ok_or_else(|| missing("sampler output"))? {
                ReadOutputs::Translations(it) => {
                    let v = it.clone().nth(frame).ok_or_else(|| missing("keyframe"))?;
                    trs[node].0 = v.map(f64::from);
                }
                ReadOutputs::Rotations(it) => {
                    let v = it
                        .into_f32()
                        .nth(frame)
                        .ok_or_else(|| missing("keyframe"))?;
                    trs[node].1 = v.map(f64::from);
                }
                ReadOutputs::Scales(it) => {
                    let v = it.clone().nth(frame).ok_or_else(|| missing("keyframe"))?;
                    trs[node].2 = v.map(f64::from);
                }
                ReadOutputs::MorphTargetWeights(it) => {
                    let all: Vec<f32> = it.into_f32().collect();
                    let n = morph.len().max(1);
                    let row = all
                        .get(frame * n..(frame + 1) * n)
                        .ok_or_else(|| missing("keyframe"))?;
                    morph = row.iter().map(|&x| f64::from(x)).collect();
                }
            }
        }
    }
    let local = |i: usize| -> Matrix4<f64> {
        let (t, r, s) = trs[i];
        let q = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
        Translation3::new(t[0], t[1], t[2]).to_homogeneous()
            * q.to_homogeneous()
            * Matrix4::new_nonuniform_scaling(&Vector3::new(s[0], s[1], s[2]))
    };
    let mut parent = vec![None; trs.len()];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    let global = |mut i: usize| -> Matrix4<f64> {
        let mut m = local(i);
        while let Some(p) = parent[i] {
            m = local(p) * m;
            i = p;
        }
        m
    };
    let skin = mesh_node.skin().ok_or_else(|| missing("skin"))?;
    let ibms: Vec<Matrix4<f64>> = skin
        .reader(get)
        .read_inverse_bind_matrices()
        .ok_or_else(|| missing("inverse bind matrices"))?
        .map(|m| {
            let mut out = Matrix4::zeros();
            for c in 0..4 {
                for r in 0..4 {
                    out[(r, c)] = f64::from(m[c][r]);
                }
            }
            out
        })
        .collect();
    let joint_mats: Vec<Matrix4<f64>> = skin
        .joints()
        .zip(&ibms)
        .map(|(j, ibm)| global(j.index()) * ibm)
        .collect();
    let prim = mesh
        .primitives()
        .next()
        .ok_or_else(|| missing("primitive"))?;
    let r = prim.reader(get);
    let mut pos: Vec<[f64; 3]> = r
        .read_positions()
        .ok_or_else(|| missing("POSITION"))?
        .map(|p| p.map(f64::from))
        .collect();
    for (t, (positions, _, _)) in r.read_morph_targets().enumerate() {
        let w = morph.get(t).copied().unwrap_or(0.0);
        if w == 0.0 {
            continue;
        }
        let Some(d) = positions else { continue };
        for (p, x) in pos.iter_mut().zip(d) {
            for a in 0..3 {
                p[a] += w * f64::from(x[a]);
            }
        }
    }
    let joints: Vec<[u16; 4]> = r
        .read_joints(0)
        .ok_or_else(|| missing("JOINTS_0"))?
        .into_u16()
        .collect();
    let weights: Vec<[f32; 4]> = r
        .read_weights(0)
        .ok_or_else(|| missing("WEIGHTS_0"))?
        .into_f32()
        .collect();
    Ok(pos
        .iter()
        .zip(joints.iter().zip(&weights))
        .map(|(p, (j, w))| {
            let mut out = [0.0; 3];
            let h = nalgebra::Vector4::new(p[0], p[1], p[2], 1.0);
            for s in 0..4 {
                if w[s] == 0.0 {
                    continue;
                }
                let m = joint_mats[j[s] as usize] * h;
                for a in 0..3 {
                    out[a] += f64::from(w[s]) * m[a];
                }
            }
            out
        })
        .collect())
}
