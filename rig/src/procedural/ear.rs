//! The ear's shape: an auricle built as rings around the ear canal, each ring a closed loop in
//! the side view. Ring 0 lies on the skull (where the ear is stitched into the head surface);
//! the next rings rise off the skull as the back of the auricle, curl over the rim (helix), come
//! back down the front through the scapha groove and over the antihelix ridge, and sink into the
//! concha bowl towards the canal.
//!
//! A ring vertex is the skull point seen from the side at `(y, z) = canal + rho (cos b, sin b)`
//! (in `(z, y)` order: `b = 0` points forward, `b = pi / 2` up) lifted by a standoff `h` along
//! the side axis. Along one direction `b` the profile `(rho, h)` is a simple curve, and different
//! directions lie in disjoint half-planes, so the ear never crosses itself; every lifted point
//! (`h > 0`) lies outside the skull, so the ear never crosses the head either.
//!
//! [`ear_patch`] stitches the ear into the head mesh: a hole cut where the auricle attaches, the
//! rings zipped to the hole's rim, and a fan closing the innermost ring at the canal.

use super::build::{Chart, Mesh, Side, Tag};
use super::surface::{smoothstep, Surface, V3};
use std::f64::consts::TAU;

/// Vertices around each ear ring.
pub(super) const EAR_M: usize = 32;
/// Ear rings (ring 0 on the skull), the canal vertex not counted.
pub(super) const EAR_K: usize = 15;
/// The ear canal's `(y, z)` (the ear's centre of construction).
const CANAL: [f64; 2] = [0.004, -0.017];
/// Backward tilt of the ear's long axis, radians.
const TILT: f64 = 0.26;
/// Outline centre relative to the canal in the tilted frame (forward, up), and semi-axes.
const OUT_C: [f64; 2] = [-0.0085, 0.0055];
const OUT_A: f64 = 0.0165;
const OUT_B: f64 = 0.031;

/// Whether a tilted-frame point `(a, b)` (forward, up, relative to the canal) is inside the ear's
/// outline: an egg, narrower towards the lobe.
fn outline_inside(a: f64, b: f64) -> bool {
    let bb = (b - OUT_C[1]) / OUT_B;
    let wa = OUT_A * (1.0 - 0.25 * smoothstep(0.0, -1.0, bb));
    let aa = (a - OUT_C[0]) / wa;
    aa * aa + bb * bb < 1.0
}

/// Distance from the canal to the outline in direction `beta` (side-view angle).
fn outline_radius(beta: f64) -> f64 {
    // Direction in (forward, up); to the tilted frame: the long axis leans back by TILT.
    let (f, u) = (beta.cos(), beta.sin());
    let (st, ct) = TILT.sin_cos();
    let a = f * ct + u * st;
    let b = -f * st + u * ct;
    let (mut lo, mut hi) = (0.0, 0.08);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if outline_inside(mid * a, mid * b) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Side-view angle of a point around the canal.
pub(super) fn beta_of(p: &V3) -> f64 {
    (p.y - CANAL[0]).atan2(p.z - CANAL[1]).rem_euclid(TAU)
}

/// Side-view distance of a point from the canal.
fn rho_of(p: &V3) -> f64 {
    ((p.y - CANAL[0]).powi(2) + (p.z - CANAL[1]).powi(2)).sqrt()
}

/// Fraction of the outline radius where the auricle leaves the skull.
fn attach(beta: f64) -> f64 {
    0.45 + 0.22 * beta.cos()
}

/// Standoff of the rim from the skull: large at the back, small at the top and the lobe,
/// smallest in front (the tragus).
fn standoff(beta: f64) -> f64 {
    0.0085 - 0.0062 * beta.cos()
}

/// 1 towards the face (where the tragus replaces the rim), 0 from the top round to the lobe.
fn front(beta: f64) -> f64 {
    smoothstep(0.55, 0.95, beta.cos())
}

/// Whether a head-surface vertex of side `s` lies where the ear is attached (the hole cut).
pub(super) fn in_attachment(p: &V3, s: f64) -> bool {
    if s * p.x < 0.04 {
        return false;
    }
    let b = beta_of(p);
    rho_of(p) < attach(b) * outline_radius(b) + 0.004
}

/// The profile `(rho, h)` of ring `k` in direction `beta`, with outline radius `r_out`.
fn profile(k: usize, beta: f64, r_out: f64) -> (f64, f64) {
    let a = attach(beta) * r_out;
    let hh = standoff(beta);
    // Rim tube radius: fatter at the lobe, never more than a fifth of the outline radius.
    let lobe = smoothstep(-0.3, -1.0, beta.sin());
    let r = ((0.0027 + 0.0013 * lobe) * (1.0 - 0.55 * front(beta))).min(0.2 * r_out);
    let rim = |deg: f64| {
        let t = deg.to_radians();
        (r_out - r + r * t.cos(), hh + r * t.sin())
    };
    let back = |f: f64| (a + f * (r_out - r - a), f * (hh - r));
    let scapha = r_out - 2.5 * r;
    match k {
        0 => (a, 0.0),
        1 => back(0.3),
        2 => back(0.65),
        3 => rim(-90.0),
        4 => rim(-40.0),
        5 => rim(10.0),
        6 => rim(60.0),
        7 => rim(110.0),
        8 => rim(155.0),
        9 => (scapha, hh - 0.55 * r),
        10 => (0.8 * scapha, hh + 0.1 * r),
        11 => (0.62 * scapha, 0.72 * hh),
        12 => (0.42 * scapha, 0.42 * hh),
        13 => (0.22 * scapha, 0.18 * hh),
        _ => (0.08 * scapha, 0.02 * hh),
    }
}

/// Ear ring vertex `(k, j)` of the ear on side `s` (`k == EAR_K` is the canal).
pub(super) fn ear_point(surface: &Surface, s: f64, k: usize, j: usize) -> V3 {
    let beta = TAU * (j as f64 + 0.5) / EAR_M as f64;
    let (rho, h) = if k >= EAR_K {
        (0.0, -0.002)
    } else {
        profile(k, beta, outline_radius(beta))
    };
    let y = CANAL[0] + rho * beta.sin();
    let z = CANAL[1] + rho * beta.cos();
    let base = surface.project_side(s, y, z);
    base + V3::new(s * h, 0.0, 0.0)
}

/// The ear's centre (for the ear-size identity component and the ear regions).
pub(super) fn ear_centre(surface: &Surface, s: f64) -> V3 {
    let (st, ct) = TILT.sin_cos();
    let (a, b) = (OUT_C[0], OUT_C[1]);
    let f = a * ct - b * st;
    let u = a * st + b * ct;
    let base = surface.project_side(s, CANAL[0] + u, CANAL[1] + f);
    base + V3::new(s * 0.006, 0.0, 0.0)
}

/// The ear: a hole cut where the auricle attaches, the auricle's rings stitched to the
/// hole's rim, and a fan closing the rings at the canal.
pub(super) fn ear_patch(m: &mut Mesh, s: &Surface, side: Side) {
    let sg = side.sign();
    let hole = m.cut_hole(|p| in_attachment(p, sg), beta_of);
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for k in 0..EAR_K {
        let ring = (0..EAR_M)
            .map(|j| {
                let p = ear_point(s, sg, k, j);
                m.add(p, Tag::Ear { side, ring: k, j })
            })
            .collect();
        rings.push(ring);
    }
    m.zip_into_hole(&rings[0], &hole, beta_of);
    m.add_bands(&rings, Chart::Ear(side));
    let canal = m.add(
        ear_point(s, sg, EAR_K, 0),
        Tag::Ear {
            side,
            ring: EAR_K,
            j: 0,
        },
    );
    let last = &rings[EAR_K - 1];
    let f = (0..EAR_M)
        .map(|j| [last[j], canal, last[(j + 1) % EAR_M]])
        .collect();
    m.add_faces(f, Chart::Ear(side));
}
