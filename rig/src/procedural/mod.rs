//! The built-in procedural head, generated deterministically by our own code.
//!
//! A FLAME-like head at FLAME's scale and axes (metres, y up, z out of the face): a head surface
//! with a neck boundary and a mouth opening (behind an inner lip roll; the lips meet at rest,
//! leaving a slit under half a millimetre), ears with a rim, a concha and a lobe that are part
//! of the same surface, two closed eyeballs in pockets behind the lids, a UV atlas with seams,
//! FLAME's region names, FLAME's five joints (global, neck, jaw, left eye, right eye),
//! [`SHAPE_NAMES`] identity and [`EXPRESSION_NAMES`] expression components, pose correctives for
//! the four non-root joints and eyelid blendshapes. Left means the subject's left, +x.
//!
//! ```
//! let head = rig::procedural::builtin_head();
//! assert!((4000..=6000).contains(&head.n_vertices()));
//! assert_eq!(head.n_joints(), 5);
//! assert!(head.region("lips").is_some());
//! ```

mod bases;
mod build;
mod ear;
mod eyes;
mod head;
mod mouth;
mod orient;
mod surface;
#[cfg(test)]
mod tests;
mod uv;

pub use bases::{EXPRESSION_NAMES, SHAPE_NAMES};

use crate::model::{Basis, Eyelids, HeadModel, HeadModelParts};
use build::{layout, Built, Side, Tag};
use eyes::eye_centre;
use sprs::TriMat;
use std::collections::BTreeMap;
use std::sync::OnceLock;
use surface::{smoothstep, V3};

/// Joint names, in FLAME's order.
pub const JOINT_NAMES: [&str; 5] = ["global", "neck", "jaw", "left_eye", "right_eye"];

/// The built-in head, generated once and cached.
///
/// ```
/// let a = rig::procedural::builtin_head();
/// let b = rig::procedural::builtin_head();
/// assert!(std::ptr::eq(a, b));
/// ```
pub fn builtin_head() -> &'static HeadModel {
    static HEAD: OnceLock<HeadModel> = OnceLock::new();
    HEAD.get_or_init(generate)
}

/// Index of an expression component by name (see [`EXPRESSION_NAMES`]).
///
/// ```
/// assert_eq!(rig::procedural::expression_index("smile"), Some(0));
/// assert_eq!(rig::procedural::expression_index("nope"), None);
/// ```
pub fn expression_index(name: &str) -> Option<usize> {
    EXPRESSION_NAMES.iter().position(|n| *n == name)
}

/// Index of an identity component by name (see [`SHAPE_NAMES`]).
///
/// ```
/// assert_eq!(rig::procedural::shape_index("jaw_width"), Some(5));
/// ```
pub fn shape_index(name: &str) -> Option<usize> {
    SHAPE_NAMES.iter().position(|n| *n == name)
}

fn flatten(fields: &[Vec<V3>], n: usize) -> Vec<f64> {
    let l = fields.len();
    let mut d = vec![0.0; 3 * n * l];
    for (c, f) in fields.iter().enumerate() {
        for (v, x) in f.iter().enumerate() {
            for a in 0..3 {
                d[(3 * v + a) * l + c] = x[a];
            }
        }
    }
    d
}

/// Generates the head from scratch (what [`builtin_head`] caches).
///
/// ```
/// let m = rig::procedural::generate();
/// assert_eq!(m.n_vertices(), rig::procedural::builtin_head().n_vertices());
/// ```
pub fn generate() -> HeadModel {
    let b = build::build();
    let n = b.pos.len();
    let shape = bases::shape_basis(&b);
    let lids = bases::eyelids(&b);
    let expr = bases::expression_basis(&b, &lids);
    let pose = bases::pose_basis(&b, &lids);
    let (reg, weights) = rig_weights(&b);
    let parts = HeadModelParts {
        template: b.pos.iter().map(|p| [p.x, p.y, p.z]).collect(),
        shape_basis: Basis::from_f64(n, shape.len(), flatten(&shape, n))
            .expect("sized by construction"),
        expression_basis: Basis::from_f64(n, expr.len(), flatten(&expr, n))
            .expect("sized by construction"),
        pose_basis: Basis::from_f64(n, pose.len(), flatten(&pose, n))
            .expect("sized by construction"),
        joint_regressor: reg,
        parents: vec![None, Some(0), Some(1), Some(1), Some(1)],
        skin_weights: weights,
        faces: b.faces.clone(),
        uvs: Some(uv::uvs(&b)),
        regions: regions(&b),
        eyelids: Some(Eyelids {
            left: lids[0].iter().map(|p| [p.x, p.y, p.z]).collect(),
            right: lids[1].iter().map(|p| [p.x, p.y, p.z]).collect(),
        }),
    };
    HeadModel::new(parts).expect("the procedural head satisfies every model check")
}

/// Joint regressor and skin weights.
fn rig_weights(b: &Built) -> (sprs::CsMat<f64>, sprs::CsMat<f64>) {
    let n = b.pos.len();
    let mut reg = TriMat::new((5, n));
    for &v in &b.neck_ring {
        reg.add_triplet(0, v as usize, 1.0 / b.neck_ring.len() as f64);
    }
    for &v in &b.neck_top_ring {
        reg.add_triplet(1, v as usize, 1.0 / b.neck_top_ring.len() as f64);
    }
    // Jaw: the four head vertices nearest each temporomandibular point.
    let j = V3::from(layout::JAW);
    let mut picks = Vec::new();
    for s in [1.0, -1.0] {
        let target = V3::new(s * 0.064, j.y, j.z);
        let mut near: Vec<(f64, usize)> = (0..b.head_count)
            .filter(|&v| b.tag[v] == Tag::Grid)
            .map(|v| ((b.pos[v] - target).norm(), v))
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        picks.extend(near.iter().take(4).map(|x| x.1));
    }
    for &v in &picks {
        reg.add_triplet(2, v, 1.0 / picks.len() as f64);
    }
    for (k, r) in b.eyeballs.iter().enumerate() {
        let len = (r.end - r.start) as f64;
        for v in r.clone() {
            reg.add_triplet(3 + k, v as usize, 1.0 / len);
        }
    }
    let (mx, my) = (layout::MOUTH_C[0], layout::MOUTH_C[1]);
    let mut lip0 = vec![0usize; layout::MOUTH_M];
    for (i, t) in b.tag.iter().enumerate() {
        if let Tag::MouthPatch { ring: 0, j } = *t {
            lip0[j] = i;
        }
    }
    let mut w = TriMat::new((n, 5));
    for (v, (p, t)) in b.pos.iter().zip(&b.tag).enumerate() {
        if let Tag::Eyeball { side } = t {
            w.add_triplet(v, if *side == Side::Left { 3 } else { 4 }, 1.0);
            continue;
        }
        // The lip roll follows its lip-line vertex.
        let q = match *t {
            Tag::Roll { j, .. } => &b.wpos[lip0[j]],
            _ => &b.wpos[v],
        };
        let sigma = 0.0008 + 0.8 * ((q.x - mx).abs() - 0.021).max(0.0);
        let jaw_mouth = smoothstep(sigma, -sigma, q.y - my);
        let jaw = jaw_mouth * smoothstep(-0.03, 0.01, p.z) * smoothstep(-0.125, -0.095, p.y);
        let root = smoothstep(-0.10, -0.175, p.y);
        let w_jaw = jaw * (1.0 - root);
        let w_neck = (1.0 - w_jaw - root).max(0.0);
        for (k, x) in [(0, root), (1, w_neck), (2, w_jaw)] {
            if x > 0.0 {
                w.add_triplet(v, k, x);
            }
        }
    }
    (reg.to_csr(), w.to_csr())
}

/// FLAME's region names (plus `eyelids`), from the construction tags and the rest positions.
fn regions(b: &Built) -> BTreeMap<String, Vec<u32>> {
    let mut r: BTreeMap<String, Vec<u32>> = BTreeMap::new();
    let mut put = |name: &str, v: usize| r.entry(name.to_string()).or_default().push(v as u32);
    let eyes = [eye_centre(Side::Left), eye_centre(Side::Right)];
    let (mx, my) = (layout::MOUTH_C[0], layout::MOUTH_C[1]);
    let ear_c = [
        ear::ear_centre(&b.surface, 1.0),
        ear::ear_centre(&b.surface, -1.0),
    ];
    for (v, (p, t)) in b.pos.iter().zip(&b.tag).enumerate() {
        let side_name = |s: Side| if s == Side::Left { "left" } else { "right" };
        match *t {
            Tag::Eyeball { side } => {
                put(&format!("{}_eyeball", side_name(side)), v);
                continue;
            }
            Tag::Lid { side, .. } | Tag::Pocket { side, .. } => {
                if matches!(t, Tag::Lid { .. }) {
                    put("eyelids", v);
                }
                put(&format!("{}_eye_region", side_name(side)), v);
                put("eye_region", v);
                put("face", v);
                continue;
            }
            Tag::Roll { .. } => {
                put("lips", v);
                put("face", v);
                continue;
            }
            Tag::Ear { side, .. } => {
                put(&format!("{}_ear", side_name(side)), v);
                continue;
            }
            Tag::MouthPatch { ring, .. } => {
                if ring <= 2 {
                    put("lips", v);
                }
                put("face", v);
                continue;
            }
            Tag::Grid => {}
        }
        let mut in_eye = false;
        for (k, c) in eyes.iter().enumerate() {
            if (p - c).norm() < 0.028 && p.z > c.z - 0.01 {
                in_eye = true;
                put(
                    if k == 0 {
                        "left_eye_region"
                    } else {
                        "right_eye_region"
                    },
                    v,
                );
                put("eye_region", v);
            }
        }
        // The skin just around each ear belongs to the ear too.
        let ear = |s: f64| {
            let c = if s > 0.0 { &ear_c[0] } else { &ear_c[1] };
            s * p.x > 0.04 && (p - c).norm() < 0.036
        };
        let is_ear = ear(1.0) || ear(-1.0);
        if ear(1.0) {
            put("left_ear", v);
        }
        if ear(-1.0) {
            put("right_ear", v);
        }
        let neck = p.y < -0.105 || (p.y < -0.06 && p.z < -0.045);
        if neck {
            put("neck", v);
        }
        let is_face = !is_ear && !neck && p.z > 0.005 && p.y < 0.1 && p.x.abs() < 0.068;
        if is_face {
            put("face", v);
            if !in_eye && p.x.abs() < 0.02 && p.y > -0.03 && p.y < 0.035 && p.z > 0.045 {
                put("nose", v);
            }
            if p.y > 0.045 && p.x.abs() < 0.06 {
                put("forehead", v);
            }
            if (p.x - mx).abs() < 0.03 && (p.y - my).abs() < 0.012 && p.z > 0.06 {
                put("lips", v);
            }
        }
        if !is_face && !neck && !is_ear {
            put("scalp", v);
        }
    }
    for &v in &b.neck_ring {
        put("boundary", v as usize);
    }
    for list in r.values_mut() {
        list.sort_unstable();
        list.dedup();
    }
    r
}
