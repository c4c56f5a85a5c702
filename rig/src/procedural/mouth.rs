//! The mouth: a patch of rings cut into the head surface around the lips, its innermost ring the
//! lip line where the closed lips meet, and the inner lip roll turning from the lip line back
//! into the mouth. Lip vertices take their skin weights from a slightly open mouth, so the jaw
//! parts the lips cleanly.

use super::build::{band, erad, layout, Chart, Mesh, Tag};
use super::surface::{Surface, V3};
use std::f64::consts::{PI, TAU};

/// The parametric angle of mouth ring vertex `j` on a ring at fraction `f` (0 = lip line): on
/// the lip line the vertices are spaced evenly in x along each lip (corners at `j = 0` and
/// `j = M / 2`), moving to even angles on the outer ring.
fn mouth_angle(j: usize, f: f64) -> f64 {
    let half = (layout::MOUTH_M / 2) as f64;
    let jf = j as f64;
    let even = PI * jf / half;
    let by_x = if jf <= half {
        (1.0 - 2.0 * jf / half).acos()
    } else {
        TAU - (-1.0 + 2.0 * (jf - half) / half).acos()
    };
    by_x + f * (even - by_x)
}

/// The mouth patch and the inner lip roll.
pub(super) fn mouth(m: &mut Mesh, s: &Surface) {
    use layout::*;
    let (mx, my) = (MOUTH_C[0], MOUTH_C[1]);
    // The lips meet at rest (a slit of 2 * h0, a little more open towards the corners so that
    // expressions, which pull the corners most, never fold one lip over the other); skin
    // weights come from a 2.4 mm opening.
    let (w0, h0, h0_open) = (0.024, 0.00013, 0.0012);
    let (w1, h1) = (0.035, 0.0145);
    let (ra, rb) = (0.0405, 0.0195);
    let beta = move |p: &V3| (p.y - my).atan2(p.x - mx).rem_euclid(TAU);
    let hole = m.cut_hole(
        |p| p.z > 0.03 && erad(p.x - mx, p.y - my, ra, rb) < 1.0,
        beta,
    );
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for k in 0..MOUTH_K {
        let f = k as f64 / (MOUTH_K - 1) as f64;
        let w = w0 + f * (w1 - w0);
        let hh = h0 + f * (h1 - h0);
        let hh_open = h0_open + f * (h1 - h0_open);
        let ring = (0..MOUTH_M)
            .map(|j| {
                let bt = mouth_angle(j, f);
                // Lens-like: pointed corners on the lip line, rounder outside.
                let sy = bt.sin() * (1.0 - (1.0 - f) * 0.35 * (1.0 - bt.sin().abs()));
                let sy_lip = if k == 0 {
                    bt.sin().signum() * bt.sin().abs().sqrt()
                } else {
                    sy
                };
                let p = s.project_front(mx + w * bt.cos(), my + hh * sy_lip);
                let wp = s.project_front(mx + w * bt.cos(), my + hh_open * sy);
                m.add_weighted(p, wp, Tag::MouthPatch { ring: k, j })
            })
            .collect();
        rings.push(ring);
    }
    m.add_bands(&rings, Chart::Head);
    m.zip_into_hole(&rings[MOUTH_K - 1], &hole, beta);
    // The inner lip roll: back into the mouth, the upper lip's roll rising, the lower's falling.
    let lip: Vec<V3> = rings[0].iter().map(|&v| m.pos[v as usize]).collect();
    let mut prev = rings[0].clone();
    for r in 1..=ROLL_RINGS {
        let t = r as f64;
        let ring: Vec<u32> = lip
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let sn = mouth_angle(j, 0.0).sin();
                let q = V3::new(
                    p.x * (1.0 - 0.1 * t),
                    p.y + sn.signum() * sn.abs().sqrt() * 0.0013 * t,
                    p.z - 0.0026 * t,
                );
                m.add(q, Tag::Roll { ring: r, j })
            })
            .collect();
        let mut f = Vec::new();
        band(&prev, &ring, &mut f);
        m.add_faces(f, Chart::Roll);
        prev = ring;
    }
}
