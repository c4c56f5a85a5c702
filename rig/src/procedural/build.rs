//! Builds the procedural head's mesh: a ring-structured head surface (denser on the face) with an
//! eye patch and pocket per eye, a mouth patch with an inner lip roll and an ear stitched into
//! each side, plus two UV-sphere eyeballs.

use super::ear::{self, EAR_K, EAR_M};
use super::surface::{angles, direction, Prim, Surface, V3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// Which side a paired part is on: left is +x (the subject's left; the face looks along +z).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Side {
    Left,
    Right,
}

impl Side {
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// What part of the construction a vertex belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Tag {
    /// Head surface ring grid.
    Grid,
    /// Eye patch skin ring `ring` (0 = lid margin), around-index `j`.
    Lid { side: Side, ring: usize, j: usize },
    /// Eye pocket ring (1.. behind the margin; `usize::MAX` for the pocket's centre).
    Pocket { side: Side, ring: usize, j: usize },
    /// Mouth patch ring `ring` (0 = lip line), around-index `j`.
    MouthPatch { ring: usize, j: usize },
    /// Inner lip roll ring (1..), around-index `j`.
    Roll { ring: usize, j: usize },
    /// An eyeball vertex.
    Eyeball { side: Side },
    /// Ear ring `ring` (0 on the skull, [`EAR_K`] the canal), around-index `j`.
    Ear { side: Side, ring: usize, j: usize },
}

/// Which UV chart a face belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Chart {
    Head,
    Pocket(Side),
    Roll,
    Eyeball(Side),
    Ear(Side),
}

/// Fixed layout numbers of the head, metres.
pub(crate) mod layout {
    /// Eyeball radius.
    pub const EYE_R: f64 = 0.012;
    /// Pocket radius (behind the lids).
    pub const POCKET_R: f64 = 0.0129;
    /// Lid sphere radius (the skin over the eyeball).
    pub const LID_R: f64 = 0.0145;
    /// Left eye centre (x mirrored for the right eye).
    pub const EYE_C: [f64; 3] = [0.031, 0.025, 0.034];
    /// Mouth centre (x, y).
    pub const MOUTH_C: [f64; 2] = [0.0, -0.046];
    /// Vertices around the eye patch rings.
    pub const EYE_M: usize = 32;
    /// Eye patch skin rings (margin included).
    pub const EYE_K: usize = 4;
    /// Pocket rings behind the margin.
    pub const POCKET_RINGS: usize = 7;
    /// Vertices around the mouth rings.
    pub const MOUTH_M: usize = 48;
    /// Mouth patch rings (lip line included).
    pub const MOUTH_K: usize = 5;
    /// Inner lip roll rings.
    pub const ROLL_RINGS: usize = 3;
    /// Neck cut height.
    pub const NECK_Y: f64 = -0.19;
    /// Jaw hinge (midline).
    pub const JAW: [f64; 3] = [0.0, -0.022, -0.006];
}

/// The built mesh with per-vertex tags and per-face charts.
#[derive(Debug, Clone)]
pub(crate) struct Built {
    pub surface: Surface,
    pub pos: Vec<V3>,
    /// Where each vertex takes its skin weights from (its position, except on the lips, whose
    /// weights are those of a slightly open mouth so the jaw parts them cleanly).
    pub wpos: Vec<V3>,
    pub tag: Vec<Tag>,
    pub faces: Vec<[u32; 3]>,
    pub chart: Vec<Chart>,
    /// Neck boundary ring (vertex ids, in order).
    pub neck_ring: Vec<u32>,
    /// A ring of the neck just below the head (for the neck joint regressor).
    pub neck_top_ring: Vec<u32>,
    /// Eyeball vertex ranges `[left, right]`.
    pub eyeballs: [std::ops::Range<u32>; 2],
    /// Head-surface vertices: `0..head_count`.
    pub head_count: usize,
}

pub(crate) fn eye_centre(side: Side) -> V3 {
    V3::new(
        side.sign() * layout::EYE_C[0],
        layout::EYE_C[1],
        layout::EYE_C[2],
    )
}

fn ell(c: [f64; 3], r: [f64; 3], k: f64) -> Prim {
    Prim::Ellipsoid {
        c: V3::from(c),
        r: V3::from(r),
        k,
    }
}

/// The head's outer surface.
pub(crate) fn head_surface() -> Surface {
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

/// Triangles between two cyclic rings `a` and `b`, each given as (vertex, angle) with angles
/// increasing from near 0 to below `2 pi`; the band is closed.
fn zip(a: &[(u32, f64)], b: &[(u32, f64)], out: &mut Vec<[u32; 3]>) {
    let (na, nb) = (a.len(), b.len());
    if na == 1 {
        for j in 0..nb {
            out.push([a[0].0, b[j].0, b[(j + 1) % nb].0]);
        }
        return;
    }
    if nb == 1 {
        for i in 0..na {
            out.push([a[i].0, b[0].0, a[(i + 1) % na].0]);
        }
        return;
    }
    let ang = |r: &[(u32, f64)], k: usize| r[k % r.len()].1 + TAU * (k / r.len()) as f64;
    let (mut i, mut j) = (0, 0);
    while i < na || j < nb {
        let advance_a = j >= nb || (i < na && ang(a, i + 1) < ang(b, j + 1));
        if advance_a {
            out.push([a[i % na].0, b[j % nb].0, a[(i + 1) % na].0]);
            i += 1;
        } else {
            out.push([a[i % na].0, b[j % nb].0, b[(j + 1) % nb].0]);
            j += 1;
        }
    }
}

/// Triangles between two closed rings of equal length, vertex `j` of one facing vertex `j` of
/// the other.
fn band(a: &[u32], b: &[u32], out: &mut Vec<[u32; 3]>) {
    let m = a.len();
    for j in 0..m {
        let (a0, a1, b0, b1) = (a[j], a[(j + 1) % m], b[j], b[(j + 1) % m]);
        out.push([a0, b0, a1]);
        out.push([a1, b0, b1]);
    }
}

struct Mesh {
    pos: Vec<V3>,
    wpos: Vec<V3>,
    tag: Vec<Tag>,
    faces: Vec<[u32; 3]>,
    chart: Vec<Chart>,
    alive: Vec<bool>,
}

impl Mesh {
    fn add(&mut self, p: V3, t: Tag) -> u32 {
        self.add_weighted(p, p, t)
    }

    /// Adds a vertex at `p` that takes its skin weights from `w`.
    fn add_weighted(&mut self, p: V3, w: V3, t: Tag) -> u32 {
        self.pos.push(p);
        self.wpos.push(w);
        self.tag.push(t);
        (self.pos.len() - 1) as u32
    }

    fn add_faces(&mut self, f: Vec<[u32; 3]>, c: Chart) {
        for t in f {
            self.faces.push(t);
            self.chart.push(c);
            self.alive.push(true);
        }
    }

    /// Directed boundary edges of the alive faces: `u -> v` for a face edge whose twin is absent.
    fn boundary_edges(&self) -> HashMap<u32, Vec<u32>> {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for (f, t) in self.faces.iter().enumerate() {
            if self.alive[f] {
                for k in 0..3 {
                    *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
                }
            }
        }
        let mut out: HashMap<u32, Vec<u32>> = HashMap::new();
        let mut keys: Vec<_> = directed.keys().copied().collect();
        keys.sort_unstable();
        for (u, v) in keys {
            if !directed.contains_key(&(v, u)) {
                out.entry(u).or_default().push(v);
            }
        }
        out
    }

    /// Removes every face touching a vertex for which `inside` holds (growing the set until the
    /// new boundary is one simple loop) and returns that loop, ordered with increasing angle
    /// `beta(p)` around the hole.
    fn cut_hole(
        &mut self,
        inside: impl Fn(&V3) -> bool,
        beta: impl Fn(&V3) -> f64,
    ) -> Vec<(u32, f64)> {
        let before: std::collections::BTreeSet<(u32, u32)> = self
            .boundary_edges()
            .into_iter()
            .flat_map(|(u, vs)| vs.into_iter().map(move |v| (u, v)))
            .collect();
        let mut removed: Vec<bool> = self
            .pos
            .iter()
            .zip(&self.tag)
            .map(|(p, t)| *t == Tag::Grid && inside(p))
            .collect();
        loop {
            for (f, t) in self.faces.iter().enumerate() {
                if t.iter().any(|&v| removed[v as usize]) {
                    self.alive[f] = false;
                }
            }
            let b = self.boundary_edges();
            let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
            for (u, vs) in &b {
                for v in vs {
                    if !before.contains(&(*u, *v)) {
                        next.entry(*u).or_default().push(*v);
                    }
                }
            }
            let bad: Vec<u32> = next
                .iter()
                .filter(|(_, vs)| vs.len() > 1)
                .map(|(u, _)| *u)
                .collect();
            if !bad.is_empty() {
                for u in bad {
                    removed[u as usize] = true;
                }
                continue;
            }
            let mut starts: Vec<u32> = next.keys().copied().collect();
            starts.sort_unstable();
            let start = starts[0];
            let mut lp = vec![start];
            let mut cur = next[&start][0];
            while cur != start && lp.len() <= next.len() {
                lp.push(cur);
                cur = next[&cur][0];
            }
            if lp.len() != next.len() {
                // More than one loop: remove the vertices of the shorter loops' region too.
                let on: std::collections::HashSet<u32> = lp.iter().copied().collect();
                for u in next.keys() {
                    if !on.contains(u) {
                        removed[*u as usize] = true;
                    }
                }
                continue;
            }
            let mut with: Vec<(u32, f64)> = lp
                .iter()
                .map(|&v| (v, beta(&self.pos[v as usize])))
                .collect();
            // Orient by increasing angle (signed area in the angle sense).
            let mut turn = 0.0;
            for k in 0..with.len() {
                let d = with[(k + 1) % with.len()].1 - with[k].1;
                turn += (d + PI).rem_euclid(TAU) - PI;
            }
            if turn < 0.0 {
                with.reverse();
            }
            let first = (0..with.len())
                .min_by(|&a, &b| with[a].1.total_cmp(&with[b].1))
                .unwrap_or(0);
            with.rotate_left(first);
            let mut last = with[0].1;
            for e in with.iter_mut() {
                if e.1 < last {
                    e.1 = last;
                }
                last = e.1;
            }
            return with;
        }
    }
}

/// Around each ring of the head grid, vertices are denser on the face than at the back: the
/// angle from the back `phi = warp(u)` for evenly spaced `u` (monotone, `warp(0) = 0`,
/// `warp(2 pi) = 2 pi`, slope `1 - FACE_DENSITY` at the front).
fn warp(u: f64) -> f64 {
    const FACE_DENSITY: f64 = 0.3;
    u + FACE_DENSITY * u.sin()
}

/// Builds the whole mesh.
pub(crate) fn build() -> Built {
    let surface = head_surface();
    let mer = Meridians::new(&surface);
    let mut m = Mesh {
        pos: Vec::new(),
        wpos: Vec::new(),
        tag: Vec::new(),
        faces: Vec::new(),
        chart: Vec::new(),
        alive: Vec::new(),
    };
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

    for side in [Side::Left, Side::Right] {
        eye(&mut m, &surface, side);
    }
    mouth(&mut m, &surface);
    for side in [Side::Left, Side::Right] {
        ear_patch(&mut m, &surface, side);
    }

    // Orient the head surface consistently and outward, then drop unreferenced vertices.
    orient(&mut m, &surface.origin);
    let mut used = vec![false; m.pos.len()];
    for (f, t) in m.faces.iter().enumerate() {
        if m.alive[f] {
            for &v in t {
                used[v as usize] = true;
            }
        }
    }
    let mut remap = vec![u32::MAX; m.pos.len()];
    let mut pos = Vec::new();
    let mut wpos = Vec::new();
    let mut tag = Vec::new();
    for v in 0..m.pos.len() {
        if used[v] {
            remap[v] = pos.len() as u32;
            pos.push(m.pos[v]);
            wpos.push(m.wpos[v]);
            tag.push(m.tag[v]);
        }
    }
    let mut faces = Vec::new();
    let mut chart = Vec::new();
    for (f, t) in m.faces.iter().enumerate() {
        if m.alive[f] {
            faces.push([
                remap[t[0] as usize],
                remap[t[1] as usize],
                remap[t[2] as usize],
            ]);
            chart.push(m.chart[f]);
        }
    }
    let neck_ring = neck_ring.iter().map(|&v| remap[v as usize]).collect();
    let neck_top_ring = neck_top_ring
        .iter()
        .map(|&v| remap[v as usize])
        .filter(|&v| v != u32::MAX)
        .collect();
    let head_count = pos.len();
    let mut out = Mesh {
        pos,
        wpos,
        tag,
        faces,
        chart,
        alive: Vec::new(),
    };
    let mut ranges = Vec::new();
    for side in [Side::Left, Side::Right] {
        let start = out.pos.len() as u32;
        eyeball(&mut out, side);
        ranges.push(start..out.pos.len() as u32);
    }
    Built {
        surface,
        pos: out.pos,
        wpos: out.wpos,
        tag: out.tag,
        faces: out.faces,
        chart: out.chart,
        neck_ring,
        neck_top_ring,
        eyeballs: [ranges[0].clone(), ranges[1].clone()],
        head_count,
    }
}

/// Elliptical radius of `(x, y)` in an ellipse with semi-axes `(a, b)`.
fn erad(x: f64, y: f64, a: f64, b: f64) -> f64 {
    ((x / a).powi(2) + (y / b).powi(2)).sqrt()
}

fn eye(m: &mut Mesh, s: &Surface, side: Side) {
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
    for k in 0..EYE_K - 1 {
        let mut f = Vec::new();
        band(&skin[k], &skin[k + 1], &mut f);
        m.add_faces(f, Chart::Head);
    }
    let outer: Vec<(u32, f64)> = skin[EYE_K - 1]
        .iter()
        .map(|&v| (v, beta(&m.pos[v as usize])))
        .collect();
    let mut f = Vec::new();
    zip(&outer, &hole, &mut f);
    m.add_faces(f, Chart::Head);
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

/// The parametric angle of mouth ring vertex `j` on a ring at fraction `f` (0 = lip line): on
/// the lip line the vertices are spaced evenly in x along each lip (corners at `j = 0` and
/// `j = M / 2`), moving to even angles on the outer ring.
pub(crate) fn mouth_angle(j: usize, f: f64) -> f64 {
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

fn mouth(m: &mut Mesh, s: &Surface) {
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
    for k in 0..MOUTH_K - 1 {
        let mut f = Vec::new();
        band(&rings[k], &rings[k + 1], &mut f);
        m.add_faces(f, Chart::Head);
    }
    let outer: Vec<(u32, f64)> = rings[MOUTH_K - 1]
        .iter()
        .map(|&v| (v, beta(&m.pos[v as usize])))
        .collect();
    let mut f = Vec::new();
    zip(&outer, &hole, &mut f);
    m.add_faces(f, Chart::Head);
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

/// The ear: a hole cut where the auricle attaches, the auricle's rings (see [`ear`]) stitched to
/// the hole's rim, and a fan closing the rings at the canal.
fn ear_patch(m: &mut Mesh, s: &Surface, side: Side) {
    let sg = side.sign();
    let hole = m.cut_hole(|p| ear::in_attachment(p, sg), ear::beta_of);
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for k in 0..EAR_K {
        let ring = (0..EAR_M)
            .map(|j| {
                let p = ear::ear_point(s, sg, k, j);
                m.add(p, Tag::Ear { side, ring: k, j })
            })
            .collect();
        rings.push(ring);
    }
    let outer: Vec<(u32, f64)> = rings[0]
        .iter()
        .map(|&v| (v, ear::beta_of(&m.pos[v as usize])))
        .collect();
    let mut f = Vec::new();
    zip(&outer, &hole, &mut f);
    m.add_faces(f, Chart::Head);
    for k in 0..EAR_K - 1 {
        let mut f = Vec::new();
        band(&rings[k], &rings[k + 1], &mut f);
        m.add_faces(f, Chart::Ear(side));
    }
    let canal = m.add(
        ear::ear_point(s, sg, EAR_K, 0),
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

/// Flood-fills a consistent orientation over each connected piece of alive faces, then flips
/// pieces whose normals point towards `origin` on average.
fn orient(m: &mut Mesh, origin: &V3) {
    let nf = m.faces.len();
    let mut edge_faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for f in 0..nf {
        if !m.alive[f] {
            continue;
        }
        let t = m.faces[f];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edge_faces.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    let mut done = vec![false; nf];
    for seed in 0..nf {
        if done[seed] || !m.alive[seed] {
            continue;
        }
        let mut piece = vec![seed];
        done[seed] = true;
        let mut stack = vec![seed];
        while let Some(f) = stack.pop() {
            let t = m.faces[f];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                for &g in &edge_faces[&(a.min(b), a.max(b))] {
                    if g == f || done[g] {
                        continue;
                    }
                    let u = m.faces[g];
                    let same_dir = (0..3).any(|i| u[i] == a && u[(i + 1) % 3] == b);
                    if same_dir {
                        m.faces[g] = [u[0], u[2], u[1]];
                    }
                    done[g] = true;
                    piece.push(g);
                    stack.push(g);
                }
            }
        }
        let mut score = 0.0;
        for &f in &piece {
            let t = m.faces[f];
            let (p0, p1, p2) = (
                m.pos[t[0] as usize],
                m.pos[t[1] as usize],
                m.pos[t[2] as usize],
            );
            let n = (p1 - p0).cross(&(p2 - p0));
            score += n.dot(&((p0 + p1 + p2) / 3.0 - origin));
        }
        if score < 0.0 {
            for &f in &piece {
                let u = m.faces[f];
                m.faces[f] = [u[0], u[2], u[1]];
            }
        }
    }
}

/// A UV-sphere eyeball with poles on the eye's axis (front pole = pupil), outward oriented.
fn eyeball(m: &mut Mesh, side: Side) {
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

/// Spherical UV of a head-surface point in the lat-long chart, its angle around the vertical
/// taken on the branch nearest `centre_phi` (the face's), so faces across the back seam stay
/// whole; the seam runs down the back of the head.
pub(crate) fn head_uv(p: &V3, origin: &V3, centre_phi: f64) -> [f64; 2] {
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
