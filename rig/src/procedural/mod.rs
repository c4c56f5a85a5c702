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
mod surface;
#[cfg(test)]
mod tests;

pub use bases::{EXPRESSION_NAMES, SHAPE_NAMES};

use crate::model::{Basis, Eyelids, HeadModel, HeadModelParts, UvLayout};
use build::{head_uv, layout, Built, Chart, Side, Tag};
use sprs::TriMat;
use std::collections::{BTreeMap, HashMap};
use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;
use surface::{angles, smoothstep, V3};

/// Head faces whose corners all lie within this angle of the top form the crown's UV chart.
const CAP_THETA: f64 = 0.55;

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
        uvs: Some(uvs(&b)),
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

/// Per-corner UVs: the head chart (spherical angles around the head's origin, seam at the back),
/// a polar chart per eye pocket, a strip for the lip roll, a lat-long chart per eyeball.
fn uvs(b: &Built) -> UvLayout {
    let mut coords: Vec<[f64; 2]> = Vec::new();
    let mut index: HashMap<(u32, u8, bool, Option<usize>), u32> = HashMap::new();
    let mut faces = Vec::with_capacity(b.faces.len());
    let origin = b.surface.origin;
    let eye_local = |v: usize, side: Side| {
        let q = b.pos[v] - build::eye_centre(side);
        let a = (q.z / q.norm()).clamp(-1.0, 1.0).acos();
        let az = q.y.atan2(q.x).rem_euclid(TAU);
        (a, az)
    };
    for (f, t) in b.faces.iter().enumerate() {
        let chart = b.chart[f];
        let theta_of = |v: u32| angles(&(b.pos[v as usize] - origin)).0;
        let cap = chart == Chart::Head && t.iter().all(|&v| theta_of(v) < CAP_THETA);
        let centre_phi = angles(
            &((b.pos[t[0] as usize] + b.pos[t[1] as usize] + b.pos[t[2] as usize]) / 3.0 - origin),
        )
        .1;
        let mut uv: Vec<[f64; 2]> = t
            .iter()
            .map(|&v| {
                let v = v as usize;
                match chart {
                    Chart::Head if cap => {
                        let d = b.pos[v] - origin;
                        [0.5 + 1.6 * d.x, 0.885 - 1.6 * d.z]
                    }
                    Chart::Head => head_uv(&b.pos[v], &origin, centre_phi),
                    Chart::Pocket(side) => {
                        let (ring, j) = match b.tag[v] {
                            Tag::Lid { ring, j, .. } => (ring as f64, j),
                            Tag::Pocket { ring, j, .. } if ring != usize::MAX => (ring as f64, j),
                            _ => ((layout::POCKET_RINGS + 1) as f64, 0),
                        };
                        let rho = 1.0 - ring / (layout::POCKET_RINGS + 1) as f64;
                        let ang = TAU * (j as f64 + 0.5) / layout::EYE_M as f64;
                        let cx = if side == Side::Left { 0.52 } else { 0.70 };
                        [
                            cx + 0.075 * rho * ang.cos(),
                            0.125 + 0.075 * rho * ang.sin(),
                        ]
                    }
                    Chart::Roll => {
                        let (ring, j) = match b.tag[v] {
                            Tag::MouthPatch { ring, j } | Tag::Roll { ring, j } => (ring, j),
                            _ => (0, 0),
                        };
                        [
                            0.8 + 0.19 * j as f64 / layout::MOUTH_M as f64,
                            0.03 + 0.03 * ring as f64,
                        ]
                    }
                    Chart::Ear(side) => {
                        let (ring, j) = match b.tag[v] {
                            Tag::Ear { ring, j, .. } => (ring, j),
                            _ => (0, 0),
                        };
                        let rho = 1.0 - ring as f64 / ear::EAR_K as f64;
                        let ang = TAU * (j as f64 + 0.5) / ear::EAR_M as f64;
                        let cx = if side == Side::Left { 0.15 } else { 0.85 };
                        [
                            cx + 0.095 * rho * ang.cos(),
                            0.875 + 0.095 * rho * ang.sin(),
                        ]
                    }
                    Chart::Eyeball(side) => {
                        let (a, az) = eye_local(v, side);
                        let x0 = if side == Side::Left { 0.01 } else { 0.21 };
                        [x0 + 0.18 * az / TAU, 0.01 + 0.2 * (1.0 - a / PI)]
                    }
                }
            })
            .collect();
        // Seams: a face straddling a chart's wrap gets shifted copies of its low corners.
        let (lo, span) = match chart {
            Chart::Head => (0.0, 0.0),
            Chart::Roll => (0.8, 0.19),
            Chart::Eyeball(Side::Left) => (0.01, 0.18),
            Chart::Eyeball(Side::Right) => (0.21, 0.18),
            Chart::Pocket(_) | Chart::Ear(_) => (0.0, 0.0),
        };
        let mut shifted = [false; 3];
        if span > 0.0 {
            let us: Vec<f64> = uv.iter().map(|c| c[0]).collect();
            let (mn, mxu) = us
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &u| (a.min(u), b.max(u)));
            if mxu - mn > 0.5 * span {
                for k in 0..3 {
                    if uv[k][0] < lo + 0.5 * span {
                        uv[k][0] += span;
                        shifted[k] = true;
                    }
                }
            }
        }
        // Poles (head top, eyeball pupils and backs): the corner takes the mean u of the others.
        let mut pole = [false; 3];
        for k in 0..3 {
            let v = t[k] as usize;
            let is_pole = match chart {
                Chart::Head => false,
                Chart::Eyeball(side) => {
                    let (a, _) = eye_local(v, side);
                    !(1e-9..=PI - 1e-9).contains(&a)
                }
                _ => false,
            };
            if is_pole {
                pole[k] = true;
                let others: Vec<usize> = (0..3).filter(|&i| i != k).collect();
                uv[k][0] = 0.5 * (uv[others[0]][0] + uv[others[1]][0]);
            }
        }
        let chart_id = match chart {
            Chart::Head if cap => 6,
            Chart::Head => 0,
            Chart::Pocket(Side::Left) => 1,
            Chart::Pocket(Side::Right) => 2,
            Chart::Roll => 3,
            Chart::Eyeball(Side::Left) => 4,
            Chart::Eyeball(Side::Right) => 5,
            Chart::Ear(Side::Left) => 7,
            Chart::Ear(Side::Right) => 8,
        };
        let mut ft = [0u32; 3];
        for k in 0..3 {
            let wrapped = chart_id == 0 && !(0.04..=0.96).contains(&uv[k][0]);
            let key = (t[k], chart_id, shifted[k] || wrapped, pole[k].then_some(f));
            let next = coords.len() as u32;
            let id = *index.entry(key).or_insert_with(|| {
                coords.push(uv[k]);
                next
            });
            ft[k] = id;
        }
        faces.push(ft);
    }
    UvLayout { coords, faces }
}

/// FLAME's region names (plus `eyelids`), from the construction tags and the rest positions.
fn regions(b: &Built) -> BTreeMap<String, Vec<u32>> {
    let mut r: BTreeMap<String, Vec<u32>> = BTreeMap::new();
    let mut put = |name: &str, v: usize| r.entry(name.to_string()).or_default().push(v as u32);
    let eyes = [
        build::eye_centre(Side::Left),
        build::eye_centre(Side::Right),
    ];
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
