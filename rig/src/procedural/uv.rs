//! The procedural head's UV atlas: one chart per part (the head's lat-long chart with its seam
//! down the back, a planar crown cap, a polar chart per eye pocket and per ear, a strip for the
//! inner lip roll, a lat-long chart per eyeball), per-corner coordinates that split a vertex
//! wherever a face straddles a seam or a pole.

use super::build::{layout, Built, Chart, Side, Tag};
use super::ear;
use super::eyes::eye_centre;
use super::surface::{angles, V3};
use crate::model::UvLayout;
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// Head faces whose corners all lie within this angle of the top form the crown's UV chart.
const CAP_THETA: f64 = 0.55;

/// Per-corner UVs: the head chart (spherical angles around the head's origin, seam at the back)
/// with a planar cap for the crown, a polar chart per eye pocket and per ear, a strip for the lip
/// roll, a lat-long chart per eyeball.
pub(super) fn uvs(b: &Built) -> UvLayout {
    let mut coords: Vec<[f64; 2]> = Vec::new();
    let mut index: HashMap<(u32, u8, bool, Option<usize>), u32> = HashMap::new();
    let mut faces = Vec::with_capacity(b.faces.len());
    let origin = b.surface.origin;
    let eye_local = |v: usize, side: Side| {
        let q = b.pos[v] - eye_centre(side);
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

/// Spherical UV of a head-surface point in the lat-long chart, its angle around the vertical
/// taken on the branch nearest `centre_phi` (the face's), so faces across the back seam stay
/// whole; the seam runs down the back of the head.
fn head_uv(p: &V3, origin: &V3, centre_phi: f64) -> [f64; 2] {
    let (theta, mut phi) = angles(&(p - origin));
    if phi - centre_phi > PI {
        phi -= TAU;
    } else if centre_phi - phi > PI {
        phi += TAU;
    }
    [
        0.04 + 0.92 * phi / TAU,
        0.25 + 0.5 * (1.0 - (theta - 0.4) / (PI - 0.4)),
    ]
}
