//! Animation clips: a parameter sequence (per frame: pose, expression, translation, eyelids)
//! at a frame rate, read from an npz or made by code ([`Animation::demo`]), and its glTF channels.

// Index loops over joints, axes and matrix entries read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

use super::buffer::{Builder, ViewTarget};
use super::{frame_weights, AvatarError};
use gltf::json;
use json::accessor::Type;
use json::validation::Checked;
use nalgebra::{Rotation3, UnitQuaternion};
use rig::lbs::{rodrigues, Frame};
use rig::model::HeadModel;
use std::f64::consts::PI;
use std::path::Path;

/// A parameter sequence at a frame rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    /// Frames per second.
    pub fps: f64,
    /// One parameter set per frame (identity excluded: the avatar is one person).
    pub frames: Vec<Frame>,
}

impl Animation {
    /// A clip from a tensor file (`.npz` or `.safetensors`) with per-frame `pose` (F x 3K), `expression` (F x E), `translation`
    /// (F x 3), `eyelids` (F x 2) and a scalar `fps` (every key but `fps` optional; at least one
    /// must give the frame count).
    pub fn read_npz(path: &Path, model: &HeadModel) -> Result<Self, AvatarError> {
        let name = path.display().to_string();
        let bad = |m: String| AvatarError::Animation(format!("{name}: {m}"));
        let z =
            crate::tensor::read_tensors(path).map_err(|e| AvatarError::Animation(e.to_string()))?;
        let fps = match z.get("fps") {
            Some(a) => {
                let v = a.to_f64_vec().map_err(|e| bad(e.to_string()))?;
                match v.as_slice() {
                    [x] if x.is_finite() && *x > 0.0 => *x,
                    _ => return Err(bad("fps must be one positive number".into())),
                }
            }
            None => return Err(bad("missing key \"fps\"".into())),
        };
        let widths = [
            ("pose", model.n_pose()),
            ("expression", model.n_expression()),
            ("translation", 3),
            ("eyelids", 2),
        ];
        let mut count: Option<usize> = None;
        let mut tables = Vec::new();
        for (key, max) in widths {
            let Some(a) = z.get(key) else {
                tables.push(None);
                continue;
            };
            let s = a.shape().to_vec();
            let (f, w) = match s.as_slice() {
                [f, w] => (*f, *w),
                _ => {
                    return Err(bad(format!(
                        "key {key:?}: expected (frames, values), got {s:?}"
                    )))
                }
            };
            if w > max || (key != "expression" && w != max) {
                return Err(bad(format!(
                    "key {key:?}: {w} values per frame, expected {max}"
                )));
            }
            if let Some(c) = count
                && c != f
            {
                return Err(bad(format!("key {key:?}: {f} frames, other keys have {c}")));
            }
            count = Some(f);
            let v = a.to_f64_vec().map_err(|e| bad(e.to_string()))?;
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(bad(format!(
                    "key {key:?}: frame {} holds a non-finite value",
                    i / w.max(1)
                )));
            }
            tables.push(Some((v, w)));
        }
        let count = count.ok_or_else(|| {
            bad("no per-frame key (pose, expression, translation, eyelids)".into())
        })?;
        if count == 0 {
            return Err(bad("the clip has no frames".into()));
        }
        let row = |t: &Option<(Vec<f64>, usize)>, f: usize| -> Vec<f64> {
            match t {
                Some((v, w)) => v[f * w..(f + 1) * w].to_vec(),
                None => Vec::new(),
            }
        };
        let frames = (0..count)
            .map(|f| {
                let tr = row(&tables[2], f);
                let lids = row(&tables[3], f);
                Frame {
                    pose: row(&tables[0], f),
                    expression: row(&tables[1], f),
                    translation: if tr.is_empty() {
                        [0.0; 3]
                    } else {
                        [tr[0], tr[1], tr[2]]
                    },
                    eyelids: if lids.is_empty() {
                        [0.0; 2]
                    } else {
                        [lids[0], lids[1]]
                    },
                }
            })
            .collect();
        Ok(Animation { fps, frames })
    }

    /// The built-in 4-second clip at 30 fps for a five-joint FLAME-style rig: talking (the jaw
    /// opening and closing at about 4 Hz with a varying depth), two blinks (when the rig has
    /// eyelids), a brow raise and a smile (when the rig is the built-in head, by its expression
    /// names), a neck turn to each side and back, and the eyes following a slow gaze path.
    pub fn demo(model: &HeadModel) -> Self {
        let fps = 30.0;
        let n = 120;
        let smile = rig::procedural::expression_index("smile");
        let brow = rig::procedural::expression_index("brow_raise");
        let builtin = model.n_expression() == rig::procedural::EXPRESSION_NAMES.len();
        let frames = (0..n)
            .map(|i| {
                let t = i as f64 / fps;
                let bump = |c: f64, w: f64| (-((t - c) / w).powi(2)).exp();
                let mut pose = vec![0.0; model.n_pose()];
                if model.n_joints() == 5 {
                    // Neck turn (yaw) and a small nod.
                    pose[3 + 1] = 0.35 * (2.0 * PI * t / 4.0).sin();
                    pose[3] = 0.08 * (2.0 * PI * t / 2.0).sin();
                    // Jaw: talking, louder in the middle.
                    let talk = 0.5 + 0.5 * (2.0 * PI * t / 4.0 - PI / 2.0).sin().abs();
                    pose[6] = 0.18 * talk * (0.5 + 0.5 * (2.0 * PI * 4.0 * t).sin()).powf(1.5);
                    // Eyes: a slow gaze path.
                    let (yaw, pitch) = (
                        0.25 * (2.0 * PI * t / 2.0).sin(),
                        0.1 * (2.0 * PI * t / 3.0).cos(),
                    );
                    for e in [3, 4] {
                        pose[3 * e] = pitch;
                        pose[3 * e + 1] = yaw;
                    }
                }
                let mut expression = vec![0.0; model.n_expression()];
                if builtin {
                    if let Some(s) = smile {
                        expression[s] = 0.9 * bump(2.6, 0.45);
                    }
                    if let Some(b) = brow {
                        expression[b] = 0.8 * bump(1.4, 0.3);
                    }
                }
                let blink = bump(0.9, 0.06).max(bump(3.2, 0.06));
                Frame {
                    pose,
                    expression,
                    translation: [0.0; 3],
                    eyelids: if model.eyelids().is_some() {
                        [blink, blink]
                    } else {
                        [0.0; 2]
                    },
                }
            })
            .collect();
        Animation { fps, frames }
    }
}

/// The rotation of one axis-angle joint value as a glTF quaternion `[x, y, z, w]`.
fn quaternion(r: &[f64]) -> [f64; 4] {
    let m = rodrigues([r[0], r[1], r[2]]);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    [q.i, q.j, q.k, q.w]
}

/// Writes the clip's channels (see the module docs of [`super`]).
pub(crate) fn write_animation(
    b: &mut Builder,
    model: &HeadModel,
    clip: &Animation,
    rest_joints: &[[f64; 3]],
    first_node: u32,
    mesh_node: json::Index<json::Node>,
    n_targets: usize,
) -> Result<(), AvatarError> {
    if !(clip.fps.is_finite() && clip.fps > 0.0) {
        return Err(AvatarError::Animation(format!(
            "fps {} is not positive",
            clip.fps
        )));
    }
    if clip.frames.is_empty() {
        return Err(AvatarError::Animation("the clip has no frames".into()));
    }
    let k = model.n_joints();
    for (f, fr) in clip.frames.iter().enumerate() {
        if !fr.pose.is_empty() && fr.pose.len() != 3 * k {
            return Err(AvatarError::Animation(format!(
                "frame {f}: {} pose values, expected {}",
                fr.pose.len(),
                3 * k
            )));
        }
        if fr.expression.len() > model.n_expression() {
            return Err(AvatarError::Animation(format!(
                "frame {f}: {} expression values, the rig has {}",
                fr.expression.len(),
                model.n_expression()
            )));
        }
    }
    let times: Vec<f32> = (0..clip.frames.len())
        .map(|i| (i as f64 / clip.fps) as f32)
        .collect();
    let input = b.accessor(&times, Type::Scalar, ViewTarget::None, Some(&times));
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut add = |b: &mut Builder,
                   values: Vec<f32>,
                   type_: Type,
                   node: json::Index<json::Node>,
                   path: json::animation::Property| {
        let output = b.accessor(&values, type_, ViewTarget::None, None);
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: Default::default(),
            input,
            interpolation: Checked::Valid(json::animation::Interpolation::Linear),
            output,
        });
        channels.push(json::animation::Channel {
            sampler: json::Index::new(samplers.len() as u32 - 1),
            target: json::animation::Target {
                extensions: None,
                extras: Default::default(),
                node,
                path: Checked::Valid(path),
            },
            extensions: None,
            extras: Default::default(),
        });
    };
    for j in 0..k {
        let mut prev: Option<[f64; 4]> = None;
        let mut q = Vec::with_capacity(4 * clip.frames.len());
        for fr in &clip.frames {
            let r = fr.pose.get(3 * j..3 * j + 3).unwrap_or(&[0.0; 3]);
            let mut x = quaternion(r);
            // Keep consecutive quaternions in one hemisphere, so interpolation takes the short way.
            if let Some(p) = prev
                && p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[3] * x[3] < 0.0
            {
                x = x.map(|c| -c);
            }
            prev = Some(x);
            q.extend(x.map(|c| c as f32));
        }
        let node = json::Index::new(first_node + j as u32);
        add(b, q, Type::Vec4, node, json::animation::Property::Rotation);
        if model.parents()[j].is_none() {
            let t: Vec<f32> = clip
                .frames
                .iter()
                .flat_map(|fr| [0, 1, 2].map(|a| (rest_joints[j][a] + fr.translation[a]) as f32))
                .collect();
            add(
                b,
                t,
                Type::Vec3,
                node,
                json::animation::Property::Translation,
            );
        }
    }
    if n_targets > 0 {
        let w: Vec<f32> = clip
            .frames
            .iter()
            .flat_map(|fr| frame_weights(model, fr))
            .collect();
        add(
            b,
            w,
            Type::Scalar,
            mesh_node,
            json::animation::Property::MorphTargetWeights,
        );
    }
    b.root.push(json::Animation {
        extensions: None,
        extras: Default::default(),
        channels,
        name: Some("clip".into()),
        samplers,
    });
    Ok(())
}
