//! Identity, expression and pose-corrective displacement fields of the procedural head, and its
//! eyelid blendshapes. Every field is a smooth function of the rest position (Gaussian bumps,
//! smooth steps, scalings); the eye structures (eyeball, pocket, lids) move rigidly with the eye
//! centre under identity changes, and the inner lip roll follows its lip-line vertex.

use super::build::{layout, Built, Side, Tag};
use super::ear::ear_centre;
use super::eyes::eye_centre;
use super::surface::{smoothstep, V3};
use meshcore::vector::dot;
use std::f64::consts::TAU;

/// Names of the identity components, in basis order.
pub const SHAPE_NAMES: [&str; 24] = [
    "scale",
    "cranium_size",
    "head_width",
    "head_depth",
    "face_length",
    "jaw_width",
    "chin_protrusion",
    "nose_length",
    "nose_width",
    "nose_bridge",
    "eye_spacing",
    "brow_ridge",
    "cheekbones",
    "forehead_slope",
    "lip_thickness",
    "mouth_width",
    "ear_size",
    "neck_thickness",
    "occiput",
    "chin_height",
    "crown_height",
    "asymmetry",
    "eye_height",
    "cheek_fullness",
];

/// Names of the expression components, in basis order.
pub const EXPRESSION_NAMES: [&str; 15] = [
    "smile",
    "frown",
    "brow_raise",
    "brow_furrow",
    "blink",
    "pucker",
    "mouth_stretch",
    "cheek_puff",
    "nose_wrinkle",
    "upper_lip_raise",
    "lower_lip_depress",
    "squint",
    "smile_left",
    "smile_right",
    "lip_press",
];

fn gauss(p: &V3, c: [f64; 3], s: [f64; 3]) -> f64 {
    let d = [
        (p.x - c[0]) / s[0],
        (p.y - c[1]) / s[1],
        (p.z - c[2]) / s[2],
    ];
    (-dot(d, d)).exp()
}

/// A flat-topped bump (`exp(-d^4)`): near its centre it moves everything alike, so the mouth
/// corners, where the closed lips nearly touch, translate instead of folding.
fn flat_bump(p: &V3, c: [f64; 3], s: [f64; 3]) -> f64 {
    let d2 = ((p.x - c[0]) / s[0]).powi(2)
        + ((p.y - c[1]) / s[1]).powi(2)
        + ((p.z - c[2]) / s[2]).powi(2);
    (-d2 * d2).exp()
}

/// Sum of a mirrored pair of bumps at `(+-x, y, z)`, each times its side's sign if `odd`.
fn pair(p: &V3, c: [f64; 3], s: [f64; 3], odd: bool) -> f64 {
    let l = gauss(p, c, s);
    let r = gauss(p, [-c[0], c[1], c[2]], s);
    if odd {
        l - r
    } else {
        l + r
    }
}

fn front(p: &V3) -> f64 {
    smoothstep(-0.04, 0.02, p.z)
}

fn v(x: f64, y: f64, z: f64) -> V3 {
    V3::new(x, y, z)
}

/// An identity field at a rest position.
fn shape_field(i: usize, p: &V3, ear_c: &[V3; 2]) -> V3 {
    let (mx, my) = (layout::MOUTH_C[0], layout::MOUTH_C[1]);
    match i {
        0 => (p - v(0.0, 0.0, -0.02)) * 0.04,
        1 => (p - v(0.0, 0.045, -0.035)) * (0.05 * smoothstep(0.0, 0.06, p.y)),
        2 => v(0.04 * p.x, 0.0, 0.0),
        3 => v(0.0, 0.0, 0.04 * (p.z + 0.02)),
        4 => v(
            0.0,
            0.06 * (p.y - 0.02).min(0.0) * front(p) * smoothstep(-0.16, -0.11, p.y),
            0.0,
        ),
        5 => v(
            0.08 * p.x * smoothstep(-0.01, -0.05, p.y) * smoothstep(-0.14, -0.1, p.y),
            0.0,
            0.0,
        ),
        6 => v(
            0.0,
            0.0,
            0.005 * gauss(p, [0.0, -0.085, 0.06], [0.025, 0.02, 0.03]),
        ),
        7 => v(0.0, -0.001, 0.005) * gauss(p, [0.0, -0.012, 0.08], [0.012, 0.015, 0.02]),
        8 => v(0.25 * p.x, 0.0, 0.0) * gauss(p, [0.0, -0.015, 0.065], [0.02, 0.015, 0.02]),
        9 => v(
            0.0,
            0.0,
            0.003 * gauss(p, [0.0, 0.015, 0.06], [0.01, 0.02, 0.02]),
        ),
        10 => {
            let s = [0.025, 0.025, 0.03];
            let c = layout::EYE_C;
            v(0.003 * pair(p, c, s, true), 0.0, 0.0)
        }
        11 => v(
            0.0,
            0.0,
            0.004 * gauss(p, [0.0, 0.047, 0.06], [0.045, 0.01, 0.02]),
        ),
        12 => {
            let s = [0.02, 0.015, 0.03];
            v(
                0.003 * pair(p, [0.05, 0.0, 0.04], s, true),
                0.0,
                0.003 * pair(p, [0.05, 0.0, 0.04], s, false),
            )
        }
        13 => v(0.0, 0.0, 0.006 * smoothstep(0.05, 0.11, p.y) * front(p)),
        14 => v(
            0.0,
            0.0,
            0.002 * gauss(p, [mx, my, 0.08], [0.022, 0.009, 0.015]),
        ),
        15 => v(0.12 * p.x, 0.0, 0.0) * gauss(p, [mx, my, 0.075], [0.035, 0.015, 0.03]),
        16 => {
            let s = [0.02, 0.035, 0.025];
            let e = ear_c[usize::from(p.x < 0.0)];
            (p - e) * (0.15 * gauss(p, [e.x, e.y, e.z], s))
        }
        17 => v(0.06 * p.x, 0.0, 0.06 * (p.z + 0.02)) * smoothstep(-0.08, -0.13, p.y),
        18 => v(
            0.0,
            0.0,
            -0.006 * gauss(p, [0.0, 0.0, -0.12], [0.05, 0.04, 0.03]),
        ),
        19 => v(
            0.0,
            -0.005 * smoothstep(-0.06, -0.09, p.y) * front(p) * smoothstep(-0.16, -0.12, p.y),
            0.0,
        ),
        20 => v(0.0, 0.006 * smoothstep(0.06, 0.12, p.y), 0.0),
        21 => v(
            0.002 * gauss(p, [0.03, 0.0, 0.05], [0.04, 0.05, 0.05]),
            0.0,
            0.0,
        ),
        22 => v(
            0.0,
            0.003 * pair(p, layout::EYE_C, [0.025, 0.025, 0.03], false),
            0.0,
        ),
        _ => {
            let s = [0.02, 0.02, 0.03];
            let c = [0.045, -0.045, 0.04];
            v(
                0.003 * pair(p, c, s, true),
                0.0,
                0.002 * pair(p, c, s, false),
            )
        }
    }
}

/// A mouth-region expression field at a rest position (the lids' fields are built apart).
fn expression_field(i: usize, p: &V3) -> V3 {
    let (mx, my) = (layout::MOUTH_C[0], layout::MOUTH_C[1]);
    let corner = [0.024, my, 0.07];
    let cs = [0.012, 0.012, 0.02];
    // Flat across the lip line so both lips move alike.
    let flat = |y: f64, s: f64| (-((y - my) / s).powi(4)).exp();
    match i {
        0 => {
            let l = flat_bump(p, corner, cs);
            let r = flat_bump(p, [-corner[0], corner[1], corner[2]], cs);
            let cheek = pair(p, [0.04, -0.02, 0.05], [0.015, 0.015, 0.02], false);
            v(
                0.0025 * (l - r),
                0.004 * (l + r) + 0.002 * cheek,
                -0.002 * (l + r) + 0.001 * cheek,
            )
        }
        1 => {
            let l = flat_bump(p, corner, cs);
            let r = flat_bump(p, [-corner[0], corner[1], corner[2]], cs);
            v(0.0, -0.003 * (l + r), 0.0)
        }
        2 => {
            let b = pair(p, [0.03, 0.045, 0.05], [0.025, 0.015, 0.03], false);
            v(
                0.0,
                0.004 * b + 0.002 * smoothstep(0.04, 0.08, p.y) * front(p),
                0.0,
            )
        }
        3 => {
            let s = [0.012, 0.01, 0.03];
            let c = [0.014, 0.042, 0.055];
            v(
                -0.002 * pair(p, c, s, true),
                -0.002 * pair(p, c, s, false),
                0.0,
            )
        }
        5 => {
            let z = gauss(p, [mx, my, 0.075], [0.03, 0.02, 0.03]) * flat(p.y, 0.02);
            v(-0.25 * p.x * z, 0.0, 0.004 * z)
        }
        6 => v(
            0.004 * pair(p, corner, [0.015, 0.02, 0.03], true) * flat(p.y, 0.02),
            0.0,
            0.0,
        ),
        7 => {
            let s = [0.015, 0.015, 0.025];
            let c = [0.045, -0.04, 0.04];
            v(
                0.004 * pair(p, c, s, true),
                0.0,
                0.002 * pair(p, c, s, false),
            )
        }
        8 => v(
            0.0,
            0.002 * pair(p, [0.012, -0.01, 0.065], [0.008, 0.01, 0.02], false),
            0.0,
        ),
        9 => v(
            0.0,
            0.003 * gauss(p, [mx, my + 0.008, 0.075], [0.02, 0.006, 0.03]),
            0.0,
        ),
        10 => v(
            0.0,
            -0.003 * gauss(p, [mx, my - 0.009, 0.075], [0.02, 0.006, 0.03]),
            0.0,
        ),
        12 | 13 => {
            let s = if i == 12 { 1.0 } else { -1.0 };
            let c = [s * corner[0], corner[1], corner[2]];
            let g = flat_bump(p, c, cs);
            let cheek = gauss(p, [s * 0.04, -0.02, 0.05], [0.015, 0.015, 0.02]);
            v(
                0.0025 * s * g,
                0.004 * g + 0.002 * cheek,
                -0.002 * g + 0.001 * cheek,
            )
        }
        14 => v(
            0.0,
            0.0,
            -0.0015 * gauss(p, [mx, my, 0.08], [0.022, 0.009, 0.015]) * flat(p.y, 0.006),
        ),
        _ => V3::zeros(),
    }
}

/// Rotation of `q` downwards (towards -y in front) about the x axis by `psi`.
fn rot_down(q: &V3, psi: f64) -> V3 {
    let (s, c) = psi.sin_cos();
    V3::new(q.x, q.y * c - q.z * s, q.y * s + q.z * c)
}

/// Smallest distance from the origin to the segment `[a, b]`.
fn segment_distance(a: &V3, b: &V3) -> f64 {
    let d = b - a;
    let t = if d.norm_squared() > 0.0 {
        (-a.dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t).norm()
}

/// Lid motion of one eye: the upper lid (`upper`) closes a `fraction` of the way to the lower
/// margin, or the lower lid rises. Each moving vertex turns about the eye centre; its target is
/// pushed outwards just enough that the straight path (what a linear blendshape does) stays
/// clear of the eyeball.
fn lid_motion(b: &Built, side: Side, upper: bool, fraction: f64) -> Vec<V3> {
    let c = eye_centre(side);
    let m = layout::EYE_M;
    let mut margin = vec![V3::zeros(); m];
    for (p, t) in b.pos.iter().zip(&b.tag) {
        if let Tag::Lid {
            side: s,
            ring: 0,
            j,
        } = *t
            && s == side
        {
            margin[j] = p - c;
        }
    }
    let elev: Vec<f64> = margin.iter().map(|q| q.y.atan2(q.z)).collect();
    let clear = layout::EYE_R + 0.0005;
    b.pos
        .iter()
        .zip(&b.tag)
        .map(|(p, t)| {
            let (j, w) = match *t {
                Tag::Lid { side: s, ring, j } if s == side => {
                    (j, 1.0 - ring as f64 / (layout::EYE_K - 1) as f64)
                }
                Tag::Pocket { side: s, ring, j } if s == side && ring != usize::MAX => {
                    (j, 1.0 - ring as f64 / (layout::POCKET_RINGS + 1) as f64)
                }
                _ => return V3::zeros(),
            };
            let bt = TAU * (j as f64 + 0.5) / m as f64;
            if (bt.sin() > 0.0) != upper {
                return V3::zeros();
            }
            let mirror = m - 1 - j;
            // The lids meet at the corners, so the motion fades there (sin^2 of the angle).
            let mut psi = fraction * (elev[j] - elev[mirror]) * w * bt.sin().powi(2);
            if !upper {
                psi = -psi.abs();
            }
            let q = p - c;
            let target = rot_down(&q, psi);
            let mut lambda = 1.0;
            while segment_distance(&q, &(target * lambda)) < clear && lambda < 1.3 {
                lambda += 0.002;
            }
            target * lambda - q
        })
        .collect()
}

/// The per-vertex fields, with the eye structures kept rigid and the lip roll following the lips.
fn apply_rigidity(b: &Built, f: impl Fn(&V3) -> V3) -> Vec<V3> {
    let centres = [eye_centre(Side::Left), eye_centre(Side::Right)];
    let at_centre = [f(&centres[0]), f(&centres[1])];
    let mut lip0 = vec![0usize; layout::MOUTH_M];
    for (i, t) in b.tag.iter().enumerate() {
        if let Tag::MouthPatch { ring: 0, j } = *t {
            lip0[j] = i;
        }
    }
    let mut out: Vec<V3> = b
        .pos
        .iter()
        .zip(&b.tag)
        .map(|(p, t)| {
            let side_rigid = match *t {
                Tag::Eyeball { side } | Tag::Pocket { side, .. } | Tag::Lid { side, .. } => {
                    Some((side, 1.0))
                }
                _ => {
                    let (k, d) = if (p - centres[0]).norm() < (p - centres[1]).norm() {
                        (Side::Left, (p - centres[0]).norm())
                    } else {
                        (Side::Right, (p - centres[1]).norm())
                    };
                    let rho = smoothstep(0.03, 0.02, d);
                    (rho > 0.0).then_some((k, rho))
                }
            };
            match side_rigid {
                Some((side, rho)) => {
                    let k = if side == Side::Left { 0 } else { 1 };
                    at_centre[k] * rho + f(p) * (1.0 - rho)
                }
                None => f(p),
            }
        })
        .collect();
    for (i, t) in b.tag.iter().enumerate() {
        if let Tag::Roll { j, .. } = *t {
            out[i] = out[lip0[j]];
        }
    }
    out
}

/// The identity basis, one field per component.
pub(super) fn shape_basis(b: &Built) -> Vec<Vec<V3>> {
    let ear_c = [ear_centre(&b.surface, 1.0), ear_centre(&b.surface, -1.0)];
    (0..SHAPE_NAMES.len())
        .map(|i| apply_rigidity(b, |p| shape_field(i, p, &ear_c)))
        .collect()
}

/// The eyelid blendshapes `[left, right]` (full close of the upper lid).
pub(super) fn eyelids(b: &Built) -> [Vec<V3>; 2] {
    [
        lid_motion(b, Side::Left, true, 0.92),
        lid_motion(b, Side::Right, true, 0.92),
    ]
}

/// The expression basis, one field per component.
pub(super) fn expression_basis(b: &Built, lids: &[Vec<V3>; 2]) -> Vec<Vec<V3>> {
    let squint: Vec<V3> = {
        let l = lid_motion(b, Side::Left, false, 0.25);
        let r = lid_motion(b, Side::Right, false, 0.25);
        l.iter().zip(&r).map(|(a, b)| a + b).collect()
    };
    (0..EXPRESSION_NAMES.len())
        .map(|i| match i {
            4 => lids[0].iter().zip(&lids[1]).map(|(a, b)| a + b).collect(),
            11 => squint.clone(),
            _ => {
                let mut f: Vec<V3> = b
                    .pos
                    .iter()
                    .zip(&b.tag)
                    .map(|(p, t)| match t {
                        Tag::Eyeball { .. } | Tag::Pocket { .. } => V3::zeros(),
                        _ => expression_field(i, p),
                    })
                    .collect();
                let mut lip0 = vec![0usize; layout::MOUTH_M];
                for (k, t) in b.tag.iter().enumerate() {
                    if let Tag::MouthPatch { ring: 0, j } = *t {
                        lip0[j] = k;
                    }
                }
                for (k, t) in b.tag.iter().enumerate() {
                    if let Tag::Roll { j, .. } = *t {
                        f[k] = f[lip0[j]];
                    }
                }
                f
            }
        })
        .collect()
}

/// The pose correctives, 36 columns: column `9 (j - 1) + 3 r + c` multiplies `(R_j - I)[r, c]`.
pub(super) fn pose_basis(b: &Built, lids: &[Vec<V3>; 2]) -> Vec<Vec<V3>> {
    let mut cols = vec![vec![V3::zeros(); b.pos.len()]; 36];
    for (k, (p, t)) in b.pos.iter().zip(&b.tag).enumerate() {
        if matches!(t, Tag::Eyeball { .. }) {
            continue;
        }
        // Neck nod (R_1[2, 1] = sin a for a rotation about x): the throat bulges.
        cols[7][k] = v(0.0, 0.0, 0.01) * gauss(p, [0.0, -0.105, 0.03], [0.03, 0.025, 0.03]);
        // Neck turn (R_1[0, 2] = sin a about y): the neck's skin twists a little.
        cols[2][k] = v(0.0, 0.0, 0.004 * (p.x / 0.05).tanh()) * smoothstep(-0.08, -0.12, p.y);
        // Jaw opening (R_2[2, 1]): the cheeks pull in, the chin skin tightens.
        let cheek = pair(p, [0.045, -0.05, 0.04], [0.015, 0.015, 0.02], true);
        cols[9 + 7][k] = v(-0.006 * cheek, 0.0, 0.0);
        // Eye pitch (R_3[2, 1], R_4[2, 1]): the upper lid follows the gaze.
        cols[18 + 7][k] = lids[0][k] * 0.6;
        cols[27 + 7][k] = lids[1][k] * 0.6;
    }
    cols
}
