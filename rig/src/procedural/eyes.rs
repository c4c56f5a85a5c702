//! The eyes: per side, a patch of lid skin rings cut into the head surface around the eye, a
//! pocket behind the lid margin hugging a sphere around the eye centre and closed at its back,
//! and a closed UV-sphere eyeball inside the pocket.

use super::build::{band, erad, layout, Chart, Mesh, Side, Tag};
use super::surface::{Surface, V3};
use std::f64::consts::{PI, TAU};

/// The centre of the eye on `side` (its eyeball's centre).
pub(super) fn eye_centre(side: Side) -> V3 {
    V3::new(
        side.sign() * layout::EYE_C[0],
        layout::EYE_C[1],
        layout::EYE_C[2],
    )
}

/// The eye patch and pocket on `side`: a hole cut where the lids sit, the lid skin rings
/// stitched to its rim, and the pocket rings behind the margin.
pub(super) fn eye(m: &mut Mesh, s: &Surface, side: Side) {
    use layout::*;
    let c = eye_centre(side);
    // Lateral semi-axes of the skin rings, margin first, and of the removed region.
    let (a0, b0) = (0.0105, 0.0055);
    let (a1, b1) = (0.0165, 0.0135);
    let (ra, rb) = (0.0195, 0.0165);
    let beta = move |p: &V3| {
        let b = (p.y - c.y).atan2(side.sign() * (p.x - c.x));
        b.rem_euclid(TAU)
    };
    let hole = m.cut_hole(
        |p| p.z > c.z - 0.004 && erad(p.x - c.x, p.y - c.y, ra, rb) < 1.0,
        beta,
    );
    let mut skin: Vec<Vec<u32>> = Vec::new();
    for k in 0..EYE_K {
        let f = k as f64 / (EYE_K - 1) as f64;
        let (a, b) = (a0 + f * (a1 - a0), b0 + f * (b1 - b0));
        let ring = (0..EYE_M)
            .map(|j| {
                let bt = TAU * (j as f64 + 0.5) / EYE_M as f64;
                let p = s.project_front(c.x + side.sign() * a * bt.cos(), c.y + b * bt.sin());
                m.add(p, Tag::Lid { side, ring: k, j })
            })
            .collect();
        skin.push(ring);
    }
    m.add_bands(&skin, Chart::Head);
    m.zip_into_hole(&skin[EYE_K - 1], &hole, beta);
    // The pocket behind the margin, hugging a sphere of POCKET_R around the eye centre.
    let margin: Vec<V3> = skin[0].iter().map(|&v| m.pos[v as usize] - c).collect();
    let mut prev = skin[0].clone();
    for r in 1..=POCKET_RINGS {
        let ring: Vec<u32> = margin
            .iter()
            .enumerate()
            .map(|(j, q)| {
                let alpha0 = (q.z / q.norm()).acos();
                let az = q.y.atan2(q.x);
                let alpha = if r == 1 {
                    alpha0 + 3f64.to_radians()
                } else {
                    let t = (r - 1) as f64 / (POCKET_RINGS - 1) as f64;
                    alpha0
                        + 3f64.to_radians()
                        + t * (170f64.to_radians() - alpha0 - 3f64.to_radians())
                };
                let u = V3::new(alpha.sin() * az.cos(), alpha.sin() * az.sin(), alpha.cos());
                m.add(c + u * POCKET_R, Tag::Pocket { side, ring: r, j })
            })
            .collect();
        let mut f = Vec::new();
        band(&prev, &ring, &mut f);
        m.add_faces(f, Chart::Pocket(side));
        prev = ring;
    }
    let centre = m.add(
        c + V3::new(0.0, 0.0, -POCKET_R),
        Tag::Pocket {
            side,
            ring: usize::MAX,
            j: 0,
        },
    );
    let mut f = Vec::new();
    for j in 0..EYE_M {
        f.push([prev[j], centre, prev[(j + 1) % EYE_M]]);
    }
    m.add_faces(f, Chart::Pocket(side));
}

/// A UV-sphere eyeball with poles on the eye's axis (front pole = pupil), outward oriented.
pub(super) fn eyeball(m: &mut Mesh, side: Side) {
    let c = eye_centre(side);
    let (rings, segs) = (12, 20);
    let r = layout::EYE_R;
    let front = m.add(c + V3::new(0.0, 0.0, r), Tag::Eyeball { side });
    let mut grid = Vec::new();
    for i in 1..=rings {
        let a = PI * i as f64 / (rings + 1) as f64;
        let row: Vec<u32> = (0..segs)
            .map(|j| {
                let b = TAU * j as f64 / segs as f64;
                m.add(
                    c + V3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos()) * r,
                    Tag::Eyeball { side },
                )
            })
            .collect();
        grid.push(row);
    }
    let back = m.add(c + V3::new(0.0, 0.0, -r), Tag::Eyeball { side });
    let mut f = Vec::new();
    for j in 0..segs {
        let j1 = (j + 1) % segs;
        f.push([front, grid[0][j], grid[0][j1]]);
        for i in 0..rings - 1 {
            f.push([grid[i][j], grid[i + 1][j], grid[i + 1][j1]]);
            f.push([grid[i][j], grid[i + 1][j1], grid[i][j1]]);
        }
        f.push([grid[rings - 1][j], back, grid[rings - 1][j1]]);
    }
    // Check orientation on the first face: the normal must point away from the centre.
    let t = f[0];
    let (p0, p1, p2) = (
        m.pos[t[0] as usize],
        m.pos[t[1] as usize],
        m.pos[t[2] as usize],
    );
    let outward = (p1 - p0).cross(&(p2 - p0)).dot(&(p0 - c)) > 0.0;
    let f = if outward {
        f
    } else {
        f.into_iter().map(|t| [t[0], t[2], t[1]]).collect()
    };
    for t in f {
        m.faces.push(t);
        m.chart.push(Chart::Eyeball(side));
    }
}
