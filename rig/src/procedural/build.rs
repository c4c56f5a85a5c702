//! Builds the procedural head's mesh: the construction tags, UV charts and layout numbers, the
//! growing mesh with the helpers that cut holes into it and stitch rings of vertices together,
//! and [`build`], which assembles the head surface's ring grid ([`super::head`]), cuts an eye
//! patch and pocket per eye ([`super::eyes`]), the mouth patch with its inner lip roll
//! ([`super::mouth`]) and an ear per side ([`super::ear`]) into it, orients it
//! ([`super::orient`]), drops unreferenced vertices and adds the two eyeballs.

use super::surface::{Surface, V3};
use super::{ear, eyes, head, mouth, orient};
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// Which side a paired part is on: left is +x (the subject's left; the face looks along +z).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Side {
    Left,
    Right,
}

impl Side {
    pub(super) fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// What part of the construction a vertex belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Tag {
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
    /// Ear ring `ring` (0 on the skull, [`EAR_K`](ear::EAR_K) the canal), around-index `j`.
    Ear { side: Side, ring: usize, j: usize },
}

/// Which UV chart a face belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Chart {
    Head,
    Pocket(Side),
    Roll,
    Eyeball(Side),
    Ear(Side),
}

/// Fixed layout numbers of the head, metres.
pub(super) mod layout {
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
pub(super) struct Built {
    pub(super) surface: Surface,
    pub(super) pos: Vec<V3>,
    /// Where each vertex takes its skin weights from (its position, except on the lips, whose
    /// weights are those of a slightly open mouth so the jaw parts them cleanly).
    pub(super) wpos: Vec<V3>,
    pub(super) tag: Vec<Tag>,
    pub(super) faces: Vec<[u32; 3]>,
    pub(super) chart: Vec<Chart>,
    /// Neck boundary ring (vertex ids, in order).
    pub(super) neck_ring: Vec<u32>,
    /// A ring of the neck just below the head (for the neck joint regressor).
    pub(super) neck_top_ring: Vec<u32>,
    /// Eyeball vertex ranges `[left, right]`.
    pub(super) eyeballs: [std::ops::Range<u32>; 2],
    /// Head-surface vertices: `0..head_count`.
    pub(super) head_count: usize,
}

/// Triangles between two cyclic rings `a` and `b`, each given as (vertex, angle) with angles
/// increasing from near 0 to below `2 pi`; the band is closed.
pub(super) fn zip(a: &[(u32, f64)], b: &[(u32, f64)], out: &mut Vec<[u32; 3]>) {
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
pub(super) fn band(a: &[u32], b: &[u32], out: &mut Vec<[u32; 3]>) {
    let m = a.len();
    for j in 0..m {
        let (a0, a1, b0, b1) = (a[j], a[(j + 1) % m], b[j], b[(j + 1) % m]);
        out.push([a0, b0, a1]);
        out.push([a1, b0, b1]);
    }
}

/// The mesh under construction: per-vertex positions, weight positions and tags, per-face
/// charts and whether the face is still part of the mesh (a hole cut removes faces).
pub(super) struct Mesh {
    pub(super) pos: Vec<V3>,
    pub(super) wpos: Vec<V3>,
    pub(super) tag: Vec<Tag>,
    pub(super) faces: Vec<[u32; 3]>,
    pub(super) chart: Vec<Chart>,
    pub(super) alive: Vec<bool>,
}

impl Mesh {
    /// Adds a vertex at `p` that takes its skin weights from its own position.
    pub(super) fn add(&mut self, p: V3, t: Tag) -> u32 {
        self.add_weighted(p, p, t)
    }

    /// Adds a vertex at `p` that takes its skin weights from `w`.
    pub(super) fn add_weighted(&mut self, p: V3, w: V3, t: Tag) -> u32 {
        self.pos.push(p);
        self.wpos.push(w);
        self.tag.push(t);
        (self.pos.len() - 1) as u32
    }

    /// Adds faces of chart `c`.
    pub(super) fn add_faces(&mut self, f: Vec<[u32; 3]>, c: Chart) {
        for t in f {
            self.faces.push(t);
            self.chart.push(c);
            self.alive.push(true);
        }
    }

    /// Bands of faces of chart `c` between consecutive rings of equal length.
    pub(super) fn add_bands(&mut self, rings: &[Vec<u32>], c: Chart) {
        for pair in rings.windows(2) {
            let mut f = Vec::new();
            band(&pair[0], &pair[1], &mut f);
            self.add_faces(f, c);
        }
    }

    /// Head-chart faces closing the gap between `ring` and the `hole` cut for it, the ring's
    /// vertices ordered around the hole by the angle `beta` of their positions.
    pub(super) fn zip_into_hole(
        &mut self,
        ring: &[u32],
        hole: &[(u32, f64)],
        beta: impl Fn(&V3) -> f64,
    ) {
        let outer: Vec<(u32, f64)> = ring
            .iter()
            .map(|&v| (v, beta(&self.pos[v as usize])))
            .collect();
        let mut f = Vec::new();
        zip(&outer, hole, &mut f);
        self.add_faces(f, Chart::Head);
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
    pub(super) fn cut_hole(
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

/// Builds the whole mesh.
pub(super) fn build() -> Built {
    let surface = head::head_surface();
    let mut m = Mesh {
        pos: Vec::new(),
        wpos: Vec::new(),
        tag: Vec::new(),
        faces: Vec::new(),
        chart: Vec::new(),
        alive: Vec::new(),
    };
    let grid = head::grid(&mut m, &surface);
    for side in [Side::Left, Side::Right] {
        eyes::eye(&mut m, &surface, side);
    }
    mouth::mouth(&mut m, &surface);
    for side in [Side::Left, Side::Right] {
        ear::ear_patch(&mut m, &surface, side);
    }

    // Orient the head surface consistently and outward, then drop unreferenced vertices.
    orient::orient(&mut m, &surface.origin);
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
    let neck_ring = grid.neck.iter().map(|&v| remap[v as usize]).collect();
    let neck_top_ring = grid
        .neck_top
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
        eyes::eyeball(&mut out, side);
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
pub(super) fn erad(x: f64, y: f64, a: f64, b: f64) -> f64 {
    ((x / a).powi(2) + (y / b).powi(2)).sqrt()
}
