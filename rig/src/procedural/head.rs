//! The head surface: the primitives of the head's outer surface, and the ring grid laid over it
//! from the top pole down to the neck cut, each ring's vertices denser on the face than at the
//! back. The grid is the mesh's first part; the eyes, mouth and ears are cut into it.

use super::build::{layout, zip, Chart, Mesh, Tag};
use super::surface::{direction, Prim, Surface, V3};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// An ellipsoid primitive: centre `c`, radii `r`, blend width `k`.
fn ell(c: [f64; 3], r: [f64; 3], k: f64) -> Prim {
    Prim::Ellipsoid {
        c: V3::from(c),
        r: V3::from(r),
        k,
    }
}

/// The head's outer surface.
pub(super) fn head_surface() -> Surface {
    let lid = layout::LID_R;
    let e = layout::EYE_C;
    let mut prims = vec![
        ell([0.0, 0.045, -0.035], [0.077, 0.085, 0.088], 0.0),
        ell([0.0, -0.027, -0.004], [0.068, 0.078, 0.082], 0.03),
        Prim::Cylinder {
            cx: 0.0,
            cz: -0.028,
            rx: 0.058,
            rz: 0.053,
            y_max: -0.01,
            k: 0.02,
        },
        ell([0.0, 0.047, 0.03], [0.052, 0.013, 0.024], 0.03),
        ell([0.0, 0.012, 0.055], [0.010, 0.028, 0.022], 0.008),
        ell([0.0, -0.012, 0.074], [0.015, 0.012, 0.016], 0.01),
        ell([0.0, -0.039, 0.071], [0.026, 0.008, 0.012], 0.006),
        ell([0.0, -0.053, 0.069], [0.024, 0.0085, 0.012], 0.006),
        // The mandible (a broad, flat-bottomed jaw) and the chin's small protuberance.
        ell([0.0, -0.077, 0.008], [0.05, 0.028, 0.06], 0.03),
        ell([0.0, -0.088, 0.05], [0.016, 0.013, 0.016], 0.016),
    ];
    for s in [1.0, -1.0] {
        prims.push(ell([s * 0.041, -0.004, 0.017], [0.027, 0.024, 0.03], 0.02));
        prims.push(ell(
            [s * 0.013, -0.018, 0.063],
            [0.009, 0.008, 0.011],
            0.006,
        ));
        prims.push(ell([s * e[0], e[1], e[2]], [lid, lid, lid], 0.004));
    }
    Surface {
        origin: V3::new(0.0, 0.0, -0.02),
        prims,
    }
}

/// Per-meridian arc-length tables: for `NPHI` meridians, `theta` at `NS + 1` equal arc-length
/// fractions from the top pole to the neck cut.
struct Meridians {
    theta: Vec<Vec<f64>>,
}

const NPHI: usize = 256;
const NS: usize = 256;

impl Meridians {
    fn new(s: &Surface) -> Self {
        // Meridians are independent: computed in parallel, collected in order.
        let theta = (0..NPHI)
            .into_par_iter()
            .map(|j| {
                let phi = TAU * j as f64 / NPHI as f64;
                // The neck cut: y(theta) decreases through NECK_Y on [pi/2, pi).
                let (mut lo, mut hi) = (PI / 2.0, PI - 1e-3);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if s.point(&direction(mid, phi)).y > layout::NECK_Y {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let t_end = 0.5 * (lo + hi);
                let fine = 1024;
                let th: Vec<f64> = (0..=fine).map(|i| t_end * i as f64 / fine as f64).collect();
                let pts: Vec<V3> = th.iter().map(|&t| s.point(&direction(t, phi))).collect();
                let mut cum = vec![0.0; fine + 1];
                for i in 1..=fine {
                    cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
                }
                let total = cum[fine];
                let mut out = Vec::with_capacity(NS + 1);
                let mut k = 0;
                for i in 0..=NS {
                    let target = total * i as f64 / NS as f64;
                    while k + 1 < fine && cum[k + 1] < target {
                        k += 1;
                    }
                    let span = (cum[k + 1] - cum[k]).max(1e-15);
                    let f = ((target - cum[k]) / span).clamp(0.0, 1.0);
                    out.push(th[k] + f * (th[k + 1] - th[k]));
                }
                out
            })
            .collect();
        Meridians { theta }
    }

    /// `theta` at arc-length fraction `s` on meridian `phi` (interpolated both ways).
    fn theta(&self, s: f64, phi: f64) -> f64 {
        let x = phi.rem_euclid(TAU) / TAU * NPHI as f64;
        let j0 = (x.floor() as usize) % NPHI;
        let j1 = (j0 + 1) % NPHI;
        let fx = x - x.floor();
        let y = s.clamp(0.0, 1.0) * NS as f64;
        let i0 = (y.floor() as usize).min(NS - 1);
        let fy = y - i0 as f64;
        let at = |j: usize| self.theta[j][i0] + fy * (self.theta[j][i0 + 1] - self.theta[j][i0]);
        at(j0) + fx * (at(j1) - at(j0))
    }
}

/// Around each ring of the head grid, vertices are denser on the face than at the back: the
/// angle from the back `phi = warp(u)` for evenly spaced `u` (monotone, `warp(0) = 0`,
/// `warp(2 pi) = 2 pi`, slope `1 - FACE_DENSITY` at the front).
fn warp(u: f64) -> f64 {
    const FACE_DENSITY: f64 = 0.3;
    u + FACE_DENSITY * u.sin()
}

/// The boundary rings of the head grid, vertex ids in order.
pub(super) struct GridRings {
    /// The neck cut.
    pub(super) neck: Vec<u32>,
    /// The ring of the neck just below the head.
    pub(super) neck_top: Vec<u32>,
}

/// Adds the ring grid over `surface` to `m` (rings of equal arc-length fraction from the top
/// pole to the neck cut, consecutive rings zipped into bands of the head chart).
pub(super) fn grid(m: &mut Mesh, surface: &Surface) -> GridRings {
    let mer = Meridians::new(surface);
    // The ring grid.
    let rows = 62;
    let h = 0.0080;
    let mut rings: Vec<Vec<(u32, f64)>> = Vec::new();
    for i in 0..=rows {
        let s = i as f64 / rows as f64;
        let n = if i == 0 {
            1
        } else {
            let samples = 96;
            let pts: Vec<V3> = (0..samples)
                .map(|k| {
                    let phi = TAU * k as f64 / samples as f64;
                    surface.point(&direction(mer.theta(s, phi), phi))
                })
                .collect();
            let circ: f64 = (0..samples)
                .map(|k| (pts[(k + 1) % samples] - pts[k]).norm())
                .sum();
            ((circ / h).round() as usize).max(6)
        };
        let ring = (0..n)
            .map(|j| {
                let phi = warp(TAU * (j as f64 + 0.5 * (i % 2) as f64) / n as f64);
                let p = surface.point(&direction(mer.theta(s, phi), phi));
                (m.add(p, Tag::Grid), phi)
            })
            .collect();
        rings.push(ring);
    }
    for i in 0..rows {
        let mut f = Vec::new();
        zip(&rings[i], &rings[i + 1], &mut f);
        m.add_faces(f, Chart::Head);
    }
    let neck_ring: Vec<u32> = rings[rows].iter().map(|x| x.0).collect();
    let neck_top_ring: Vec<u32> = {
        let target = -0.12;
        let best = (0..=rows)
            .min_by(|&a, &b| {
                let ya: f64 = rings[a].iter().map(|x| m.pos[x.0 as usize].y).sum::<f64>()
                    / rings[a].len() as f64;
                let yb: f64 = rings[b].iter().map(|x| m.pos[x.0 as usize].y).sum::<f64>()
                    / rings[b].len() as f64;
                (ya - target).abs().total_cmp(&(yb - target).abs())
            })
            .unwrap_or(rows);
        rings[best].iter().map(|x| x.0).collect()
    };

    GridRings {
        neck: neck_ring,
        neck_top: neck_top_ring,
    }
}
