//! The split phase: every edge longer than `max_edge` is split at its midpoint, longest first
//! (by length level, see [`LengthQueue`]), from a queue fed by the edges each split creates (no
//! rescans). Before an edge is split,
//! it is flipped instead when both its faces were cut from the same input face, the flip
//! shortens it and both new faces keep their orientation: inside one planar input face that
//! changes neither the surface nor any provenance, and it turns chains of longest-edge bisections
//! into regular 1-to-4 splits, so fewer vertices are needed.

use super::state::State;
use crate::handles::{EdgeId, FaceId, HalfedgeId};
use crate::vector::dot;
use crate::vector::{area_vector, dist2};

/// Long edges by length level, longest level first; within a level, in ascending edge order.
/// A level spans a factor sqrt(2) of length (one binary exponent of the squared length). A
/// midpoint split halves its edge (two levels down) and its new cross edges are shorter than the
/// split edge, so the levels are swept top down once. Compared with a strict longest-first heap,
/// the sweep in edge order stays local in memory (edges made by the same part of the mesh sit
/// together), and on the hair-like head it ends with fewer vertices (the in-face flips get to
/// turn more bisection chains into 1-to-4 splits) and the same triangle angles.
struct LengthQueue {
    /// The key of `max_edge^2`: levels are keys above it.
    base: u64,
    levels: Vec<Vec<u32>>,
    /// The level being swept, its edges sorted, and the next one to hand out.
    current: usize,
    sweep: Vec<u32>,
    at: usize,
    len: usize,
}

impl LengthQueue {
    fn key(l2: f64) -> u64 {
        // Positive floats order like their bits: the exponent is the level.
        l2.to_bits() >> 52
    }

    fn new(max2: f64) -> Self {
        LengthQueue {
            base: Self::key(max2),
            levels: Vec::new(),
            current: usize::MAX,
            sweep: Vec::new(),
            at: 0,
            len: 0,
        }
    }

    fn len(&self) -> usize {
        self.len
    }

    /// The level of a squared length above `max_edge^2`.
    fn level(&self, l2: f64) -> usize {
        (Self::key(l2).saturating_sub(self.base)) as usize
    }

    fn current(&self) -> usize {
        self.current
    }

    fn push(&mut self, l2: f64, e: EdgeId) {
        let level = self.level(l2);
        if level >= self.levels.len() {
            self.levels.resize_with(level + 1, Vec::new);
        }
        self.levels[level].push(e.0);
        self.len += 1;
    }

    fn pop(&mut self) -> Option<EdgeId> {
        loop {
            if let Some(&e) = self.sweep.get(self.at) {
                self.at += 1;
                self.len -= 1;
                return Some(EdgeId(e));
            }
            // Splits refill the swept level or the ones below: the highest non-empty is next.
            let next = (0..self.levels.len())
                .rev()
                .find(|&l| !self.levels[l].is_empty())?;
            self.current = next;
            self.sweep.clear();
            self.at = 0;
            std::mem::swap(&mut self.sweep, &mut self.levels[next]);
            self.sweep.sort_unstable();
        }
    }
}

impl State {
    /// Marks the pinned edges: those whose ends are both locked, and, transitively, the other
    /// edges of every face that has a pinned edge longer than `max_edge` (such a face can never
    /// have all its edges short, so splitting its other edges would never end). Returns the
    /// number of locked edges longer than `max_edge`. Long edges that were pinned before and
    /// are not any more are kept in `released` for the next seeded [`State::refine`], which
    /// would otherwise take them for short (a long edge left unsplit next to faces that are
    /// split makes every split of those faces add another long edge, without end).
    pub fn mark_pinned(&mut self, max_edge: f64) -> usize {
        if !self.any_locked {
            // Nothing is ever pinned: keep the buffer, only cover new edges.
            self.pinned.clear();
            self.pinned.resize(self.mesh.edge_capacity(), false);
            return 0;
        }
        let before = std::mem::replace(&mut self.pinned, vec![false; self.mesh.edge_capacity()]);
        let mut queue = Vec::new();
        for e in self.mesh.edges() {
            let [a, b] = self.mesh.edge_vertices(e);
            if self.is_locked(a) && self.is_locked(b) {
                self.pinned[e.index()] = true;
                if self.edge_length(e) > max_edge {
                    queue.push(e);
                }
            }
        }
        let locked_long = queue.len();
        while let Some(e) = queue.pop() {
            for h in [e.halfedge(0), e.halfedge(1)] {
                if let Some(f) = self.mesh.face(h) {
                    for k in self.mesh.face_corners(f) {
                        let k = k.edge();
                        if !self.pinned[k.index()] {
                            self.pinned[k.index()] = true;
                            if self.edge_length(k) > max_edge {
                                queue.push(k);
                            }
                        }
                    }
                }
            }
        }
        let max2 = max_edge * max_edge;
        let released: Vec<EdgeId> = before
            .iter()
            .enumerate()
            .filter(|&(i, &was)| was && !self.pinned.get(i).copied().unwrap_or(true))
            .map(|(i, _)| EdgeId(i as u32))
            .filter(|&e| self.mesh.is_valid_edge(e) && self.edge_length2(e) > max2)
            .collect();
        self.released.extend(released);
        locked_long
    }

    /// Flips `e` when both faces come from the same input face, nearly coplanar, no vertex is
    /// locked, the new diagonal is shorter and both new faces keep the old orientation (and the
    /// reference orientation, and are not folded against their own reference normals) with an
    /// area of at least `min_area`; without a reference, neither new face may be folded against
    /// its neighbours.
    fn try_refine_flip(&mut self, e: EdgeId, len2: f64, min_area: f64) -> bool {
        let m = &self.mesh;
        let h = e.halfedge(0);
        let o = h.twin();
        let (Some(f), Some(g)) = (m.face(h), m.face(o)) else {
            return false;
        };
        if self.src_face[f.index()] != self.src_face[g.index()] {
            return false;
        }
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        let (c, d) = (m.to_vertex(m.next(h)), m.to_vertex(m.next(o)));
        let p = |v: crate::handles::VertexId| self.position(v);
        if dist2(p(c), p(d)) >= len2 {
            return false;
        }
        if [a, b, c, d].iter().any(|&v| self.is_locked(v)) {
            return false;
        }
        let nf = area_vector([p(a), p(b), p(c)]);
        let ng = area_vector([p(b), p(a), p(d)]);
        let (lf, lg) = (dot(nf, nf).sqrt(), dot(ng, ng).sqrt());
        if dot(nf, ng) < 0.999 * lf * lg {
            return false;
        }
        // After the flip: (a, d, c) and (b, c, d).
        let new = [[a, d, c], [b, c, d]];
        let fr = self
            .reference
            .as_ref()
            .map(|r| area_vector([a, b, c].map(|v| r[v.index()])));
        for t in new {
            let n = area_vector(t.map(p));
            if 0.5 * dot(n, n).sqrt() < min_area || dot(n, nf) <= 0.0 || dot(n, ng) <= 0.0 {
                return false;
            }
            if let (Some(r), Some(fr)) = (&self.reference, fr) {
                // Nor folded against its own reference normal: after fold repairs the faces of
                // one source face are no longer planar, and a flip back of a repair's long edge
                // would make the fold again (the two took turns until the rounds ran out).
                let nr = area_vector(t.map(|v| r[v.index()]));
                if dot(nr, fr) <= 0.0 || dot(n, nr) <= 0.0 {
                    return false;
                }
            }
        }
        if m.check_flip(e).is_err() {
            return false;
        }
        // Without a reference, folds are judged against the neighbours: a flip that would make
        // one would be undone by the fold repair, and the two would take turns without end.
        if self.reference.is_none() && !self.flip_keeps_faces_valid(e, min_area) {
            return false;
        }
        self.flip(e)
    }

    /// Splits (or flips, see the module docs) every unpinned edge longer than `max_edge` until
    /// none is left. With a `seed`, only the edges of those faces (and what their splits create)
    /// are examined: every other edge is known to be short. Returns `(splits, flips)`.
    pub fn refine(
        &mut self,
        max_edge: f64,
        min_area: f64,
        seed: Option<&[FaceId]>,
    ) -> (usize, usize) {
        let max2 = max_edge * max_edge;
        let mut long = Vec::new();
        let consider = |s: &Self, e: EdgeId, long: &mut Vec<(f64, EdgeId)>| {
            if !s.pinned[e.index()] {
                let l2 = s.edge_length2(e);
                // An overflowing length (coordinates beyond 1e154) never shrinks below max_edge
                // by halving within reach: such edges are left alone.
                if l2 > max2 && l2.is_finite() {
                    long.push((l2, e));
                }
            }
        };
        match seed {
            None => {
                self.released.clear();
                for e in self.mesh.edges() {
                    consider(self, e, &mut long);
                }
            }
            Some(faces) => {
                let mut edges: Vec<EdgeId> = faces
                    .iter()
                    .filter(|&&f| self.mesh.is_valid_face(f))
                    .flat_map(|&f| self.mesh.face_corners(f).map(|h| h.edge()))
                    .collect();
                edges.extend(
                    std::mem::take(&mut self.released)
                        .into_iter()
                        .filter(|&e| self.mesh.is_valid_edge(e)),
                );
                edges.sort_unstable();
                edges.dedup();
                for e in edges {
                    consider(self, e, &mut long);
                }
            }
        }
        let mut queue = LengthQueue::new(max2);
        for (l2, e) in long {
            queue.push(l2, e);
        }
        let (mut splits, mut flips) = (0, 0);
        // A flip only ever shortens an edge; the guard bounds flips per split anyway.
        let mut flip_budget = 4 * queue.len() + 16;
        while let Some(e) = queue.pop() {
            if !self.mesh.is_valid_edge(e) || self.pinned[e.index()] {
                continue;
            }
            let l2 = self.edge_length2(e);
            if l2 <= max2 {
                continue;
            }
            if queue.level(l2) != queue.current() {
                queue.push(l2, e);
                continue;
            }
            if flip_budget > 0 && self.try_refine_flip(e, l2, min_area) {
                flips += 1;
                flip_budget -= 1;
                let l2 = self.edge_length2(e);
                if l2 > max2 {
                    queue.push(l2, e);
                }
                continue;
            }
            if self.split_limit_reached() {
                break;
            }
            let Some(v) = self.split(e) else { continue };
            splits += 1;
            self.splits_done += 1;
            flip_budget += 4;
            let hs: [HalfedgeId; 4] = {
                let m = &self.mesh;
                let mut out = [HalfedgeId::INVALID; 4];
                for (slot, k) in out.iter_mut().zip(m.outgoing_halfedges(v)) {
                    *slot = k;
                }
                out
            };
            for k in hs {
                if k.is_valid() {
                    let l2 = self.edge_length2(k.edge());
                    if l2 > max2 {
                        queue.push(l2, k.edge());
                    }
                }
            }
        }
        (splits, flips)
    }
}
