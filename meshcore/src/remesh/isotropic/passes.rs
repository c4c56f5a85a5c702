//! The working state of the remesher and its topological passes: split, collapse, flip and cap
//! removal. Every pass runs over the edge (or face) slots in index order, so it is deterministic.

use super::surface::{Location, Surface};
use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use crate::vector::{area_vector, cross, dist2, dot, midpoint, sub, unit};

/// What a vertex may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// An interior vertex: relaxed in its tangent plane, projected onto the input faces.
    Free,
    /// A vertex on a boundary or feature line, sliding along the input line; the segment is
    /// where the last search along the line ended.
    Slide(u32),
    /// Never moved or removed: locked, a line corner or end, or isolated.
    Fixed,
}

/// The mesh being remeshed with its per-vertex and per-edge state.
pub(crate) struct Remesher<'s> {
    pub(crate) mesh: Mesh,
    pub(crate) surf: &'s Surface,
    /// Per vertex slot.
    pub(crate) kind: Vec<Kind>,
    /// Per vertex slot: the location on the input after the last projection.
    pub(crate) loc: Vec<Location>,
    /// Per vertex slot: the target edge length there.
    pub(crate) size: Vec<f64>,
    /// Per vertex slot: locked by the caller.
    pub(crate) locked: Vec<bool>,
    /// Per edge slot: a feature edge.
    pub(crate) feature: Vec<bool>,
    /// The uniform target length (also the fallback of the sizing field).
    pub(crate) target: f64,
    /// Search radius along constraint lines.
    pub(crate) radius: f64,
    /// Surface tolerance as a fraction of the local target (`INFINITY`: none).
    pub(crate) tolerance: f64,
    pub(crate) splits: usize,
    pub(crate) collapses: usize,
    pub(crate) flips: usize,
    pub(crate) cap_flips: usize,
    /// The splits stop when the mesh reaches this many faces (the caller reports a runaway).
    pub(crate) face_cap: usize,
}

/// An edge longer than this factor times its target is long: split, and never made by a
/// collapse.
const LONG: f64 = 4.0 / 3.0;

/// Squared distance from `p` to triangle `(a, b, c)`.
#[inline]
pub(crate) fn tri_dist2(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let (_, q) = crate::spatial::closest_point_on_triangle(p, &[a, b, c]);
    dist2(p, q)
}

/// The three angles of a triangle in radians (0 for a degenerate corner).
pub(crate) fn angles(p: [[f64; 3]; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| {
        let u = sub(p[(k + 1) % 3], p[k]);
        let v = sub(p[(k + 2) % 3], p[k]);
        let c = cross(u, v);
        dot(c, c).sqrt().atan2(dot(u, v))
    })
}

impl Remesher<'_> {
    /// The corners of face `f` (halfedges into its vertices) and the angles at them, or `None`
    /// for a deleted slot.
    fn face_angles(&self, f: FaceId) -> Option<([HalfedgeId; 3], [f64; 3])> {
        if !self.mesh.is_valid_face(f) {
            return None;
        }
        let corners = self.mesh.face_corners(f);
        Some((
            corners,
            angles(corners.map(|h| self.pos(self.mesh.to_vertex(h)))),
        ))
    }

    #[inline]
    pub(crate) fn pos(&self, v: VertexId) -> [f64; 3] {
        self.mesh.positions[v.index()]
    }

    /// The target length of an edge between `a` and `b`.
    #[inline]
    pub(crate) fn edge_target(&self, a: VertexId, b: VertexId) -> f64 {
        0.5 * (self.size[a.index()] + self.size[b.index()])
    }

    /// Whether `e` is a boundary or feature edge.
    #[inline]
    pub(crate) fn is_constrained(&self, e: EdgeId) -> bool {
        self.feature[e.index()] || self.mesh.is_boundary_edge(e)
    }

    #[inline]
    fn frozen(&self, a: VertexId, b: VertexId) -> bool {
        self.locked[a.index()] && self.locked[b.index()]
    }

    /// The segment a new vertex on constraint edge `(a, b)` starts its line search from.
    fn line_segment(&self, a: VertexId, b: VertexId) -> Option<u32> {
        for v in [a, b] {
            if let Kind::Slide(s) = self.kind[v.index()] {
                return Some(s);
            }
        }
        // Both ends fixed: they are input vertices (their location says which, their slot need
        // not); pick the segment at `a` pointing to `b`.
        let Location::Vertex(input_a) = self.loc[a.index()] else {
            return None;
        };
        let chains = &self.surf.chains;
        let pa = self.pos(a);
        let dir = unit(sub(self.pos(b), pa));
        let mut best: Option<(f64, u32)> = None;
        for &s in chains.incident(input_a) {
            let [x, y] = chains.seg[s as usize];
            let other = if x == input_a { y } else { x };
            let d = dot(unit(sub(self.surf.positions[other as usize], pa)), dir);
            if best.is_none_or(|(bd, _)| d > bd) {
                best = Some((d, s));
            }
        }
        best.map(|(_, s)| s)
    }

    /// The vertices around interior halfedge `h` for a flip: its tail `a`, head `b`, the third
    /// vertex `c` of its face and `d` of its twin's; `None` when the edge is frozen.
    fn flip_quad(&self, h: HalfedgeId) -> Option<[VertexId; 4]> {
        let m = &self.mesh;
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        if self.frozen(a, b) {
            return None;
        }
        Some([a, b, m.to_vertex(m.next(h)), m.to_vertex(m.next(h.twin()))])
    }

    /// Whether `e` is longer than 4/3 of its target (and may be split); returns its squared
    /// length.
    fn split_candidate(&self, e: EdgeId) -> Option<f64> {
        let [a, b] = self.mesh.edge_vertices(e);
        if self.frozen(a, b) {
            return None;
        }
        let hi = LONG * self.edge_target(a, b);
        let l2 = dist2(self.pos(a), self.pos(b));
        (l2 > hi * hi).then_some(l2)
    }

    /// Splits every edge longer than 4/3 of its target at the midpoint, in rounds: each round
    /// splits the long edges longest first (an approximation of longest-edge bisection, which
    /// keeps the triangles' shapes and terminates), the next round looks at what is still long.
    ///
    /// Longest first is by length level (a factor 2^(1/4) of squared length, the exponent and
    /// two top mantissa bits), in edge order within a level. A strict sort by length handed
    /// out the splits in random places, so the new vertices and edges were appended in random
    /// order and every later pass missed the cache on them: on a 1M-face torus that made the
    /// iterations twice as slow per face as on 10K faces. In edge order they follow the old
    /// elements' layout.
    pub(crate) fn split_long(&mut self) {
        let mut long: Vec<(f64, EdgeId)> = Vec::new();
        for _round in 0..64 {
            long.clear();
            long.extend(
                self.mesh
                    .edges()
                    .filter_map(|e| self.split_candidate(e).map(|l| (l, e))),
            );
            if long.is_empty() {
                return;
            }
            // Positive floats order like their bits.
            let level = |l2: f64| l2.to_bits() >> 50;
            long.sort_unstable_by(|x, y| level(y.0).cmp(&level(x.0)).then(x.1.cmp(&y.1)));
            for &(_, e) in &long {
                if self.mesh.n_faces() >= self.face_cap {
                    return;
                }
                if let Some(l2) = self.split_candidate(e)
                    && self.split_shortens(e, l2)
                {
                    self.split(e);
                }
            }
        }
    }

    /// Whether splitting `e` (squared length `l2`) makes no edge that is long (above 4/3 of
    /// its target) and at least as long as `e`: the edge from the midpoint to the opposite
    /// vertex of each face. Splitting longest first, that edge is shorter than `e` (a median to
    /// a face's longest side is at most sqrt(3)/2 of it). It is not when a longer edge of the
    /// face cannot be split: an edge between two locked vertices longer than 4/3 of the
    /// target. Each split of the face's other edges would then make another long edge to the
    /// locked edge's ends, a fan of ever thinner triangles that the collapses undo, round
    /// after round (on a grid with a locked block and a target a third of its edges: twice the
    /// faces and slivers of 0 degrees). Refused, the edges around the locked edge stay longer
    /// than the target, shorter with every ring away from it.
    fn split_shortens(&self, e: EdgeId, l2: f64) -> bool {
        let m = &self.mesh;
        let [a, b] = m.edge_vertices(e);
        let midpoint = midpoint(self.pos(a), self.pos(b));
        // The new vertex's size, as `split` sets it.
        let mid_size = self.edge_target(a, b);
        [e.halfedge(0), e.halfedge(1)].into_iter().all(|h| {
            if m.is_boundary_halfedge(h) {
                return true;
            }
            let c = m.to_vertex(m.next(h));
            let cross2 = dist2(midpoint, self.pos(c));
            let hi = LONG * 0.5 * (mid_size + self.size[c.index()]);
            cross2 <= hi * hi || cross2 < l2
        })
    }

    /// Splits `e` at its midpoint and sets up the new vertex's state.
    fn split(&mut self, e: EdgeId) {
        let [a, b] = self.mesh.edge_vertices(e);
        let constrained = self.is_constrained(e);
        let kind = if constrained {
            match self.line_segment(a, b) {
                Some(s) => Kind::Slide(s),
                None => Kind::Free,
            }
        } else {
            Kind::Free
        };
        let continuation = self.mesh.edge_capacity();
        let Ok(m) = self.mesh.split_edge(e, 0.5) else {
            return;
        };
        debug_assert_eq!(m.index(), self.kind.len());
        debug_assert!(self
            .mesh
            .edge_vertices(EdgeId(continuation as u32))
            .contains(&m));
        self.kind.push(kind);
        // Until the next projection, a line vertex is located at the point of its line nearest
        // the midpoint: the projection falls back to this location when the projected point
        // would meet a line neighbour. (A free vertex's location is only a walk start.)
        let loc = match kind {
            Kind::Slide(s) => {
                let (s, t, _, _) = self.surf.chains.closest_along(
                    &self.surf.positions,
                    s,
                    self.pos(m),
                    self.radius,
                );
                Location::Segment(s, t)
            }
            _ => self.loc[a.index()],
        };
        self.loc.push(loc);
        self.size
            .push(0.5 * (self.size[a.index()] + self.size[b.index()]));
        self.locked.push(false);
        let f = self.feature[e.index()];
        self.feature.resize(self.mesh.edge_capacity(), false);
        self.feature[continuation] = f;
        self.splits += 1;
    }

    /// Whether vertex `v` may be removed by collapsing an edge that is (or not) a constraint.
    #[inline]
    fn removable(&self, v: VertexId, constrained_edge: bool) -> bool {
        match self.kind[v.index()] {
            Kind::Free => !self.locked[v.index()],
            Kind::Slide(_) => constrained_edge && !self.locked[v.index()],
            Kind::Fixed => false,
        }
    }

    /// Geometric admissibility of collapsing `h` with the kept vertex placed at `p`: no new
    /// edge longer than 4/3 of its target, no face around either end turned over.
    fn collapse_geometry_ok(&self, h: HalfedgeId, p: [f64; 3]) -> bool {
        let m = &self.mesh;
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        let check = self.tolerance.is_finite();
        // Squared distances of the old positions of a and b to the new fan.
        let mut near = [f64::INFINITY; 2];
        if self.pos(b) == p {
            near[1] = 0.0;
        }
        for (r, k) in [(a, b), (b, a)] {
            let pr = self.pos(r);
            let moved = pr != p;
            if r == b && !moved {
                // The kept vertex does not move: its own faces keep their shape.
                break;
            }
            for g in m.outgoing_halfedges(r) {
                let w = m.to_vertex(g);
                if w == k {
                    continue;
                }
                let pw = self.pos(w);
                let hi = LONG * self.edge_target(k, w).max(self.edge_target(r, w));
                if dist2(p, pw) > hi * hi {
                    return false;
                }
                if m.is_boundary_halfedge(g) {
                    continue;
                }
                let y = m.to_vertex(m.next(g));
                if y == k {
                    continue;
                }
                let py = self.pos(y);
                let before = area_vector([pr, pw, py]);
                let after = area_vector([p, pw, py]);
                if dot(before, after) <= 0.0 {
                    return false;
                }
                if check {
                    for (n, old) in near.iter_mut().zip([self.pos(a), self.pos(b)]) {
                        if *n > 0.0 {
                            *n = n.min(tri_dist2(old, p, pw, py));
                        }
                    }
                }
            }
        }
        if check {
            let tol = self.tolerance * self.edge_target(a, b);
            // A collapse with no face left around (impossible on a valid mesh) passes.
            if near.iter().any(|&n| n.is_finite() && n > tol * tol) {
                return false;
            }
        }
        true
    }

    /// Collapses `h` (its start into its end, placed at parameter `t` along the edge) if the
    /// geometry and the link condition allow it; keeps feature flags of the merged edges.
    fn try_collapse(&mut self, h: HalfedgeId, t: f64) -> bool {
        let (pa, pb) = (
            self.pos(self.mesh.from_vertex(h)),
            self.pos(self.mesh.to_vertex(h)),
        );
        let p = if t == 1.0 {
            pb
        } else {
            [0, 1, 2].map(|k| (1.0 - t) * pa[k] + t * pb[k])
        };
        let collapsed = self.collapse_geometry_ok(h, p) && self.collapse_at(h, t);
        self.collapses += usize::from(collapsed);
        collapsed
    }

    /// Collapses `h` at parameter `t` without the geometric checks (the link condition still
    /// applies), keeping the feature flags of the merged edges and the sizing; returns whether
    /// it collapsed.
    pub(crate) fn collapse_at(&mut self, h: HalfedgeId, t: f64) -> bool {
        let m = &self.mesh;
        let o = h.twin();
        let mut merges = [(EdgeId::INVALID, EdgeId::INVALID); 2];
        if !m.is_boundary_halfedge(h) {
            merges[0] = (m.next(h).edge(), m.prev(h).edge());
        }
        if !m.is_boundary_halfedge(o) {
            merges[1] = (m.prev(o).edge(), m.next(o).edge());
        }
        let kept = self.mesh.to_vertex(h);
        let gone = self.mesh.from_vertex(h);
        if self.mesh.collapse_edge_at(h, t).is_err() {
            return false;
        }
        if t != 1.0 {
            self.size[kept.index()] =
                (1.0 - t) * self.size[gone.index()] + t * self.size[kept.index()];
        }
        for (keep, gone) in merges {
            if keep.is_valid() && self.feature[gone.index()] {
                self.feature[keep.index()] = true;
            }
        }
        true
    }

    /// Collapses edges shorter than 4/5 of their target.
    pub(crate) fn collapse_short(&mut self) {
        for i in 0..self.mesh.edge_capacity() {
            let e = EdgeId(i as u32);
            if !self.mesh.is_valid_edge(e) {
                continue;
            }
            let h = e.halfedge(0);
            let (v0, v1) = (self.mesh.from_vertex(h), self.mesh.to_vertex(h));
            let lo = 0.8 * self.edge_target(v0, v1);
            if dist2(self.pos(v0), self.pos(v1)) >= lo * lo {
                continue;
            }
            self.collapse_edge_rules(e);
        }
    }

    /// Collapses edge `e` by the rules of [`collapse_short`](Self::collapse_short) (without its
    /// length test); returns whether it collapsed.
    fn collapse_edge_rules(&mut self, e: EdgeId) -> bool {
        {
            if !self.mesh.is_valid_edge(e) {
                return false;
            }
            let h = e.halfedge(0);
            let (v0, v1) = (self.mesh.from_vertex(h), self.mesh.to_vertex(h));
            let constrained = self.is_constrained(e);
            let r0 = self.removable(v0, constrained);
            let r1 = self.removable(v1, constrained);
            let order: [Option<(HalfedgeId, f64)>; 2] = match (r0, r1) {
                // Two free vertices meet at the midpoint; otherwise the vertex that must stay
                // keeps its place.
                (true, true)
                    if self.kind[v0.index()] == Kind::Free
                        && self.kind[v1.index()] == Kind::Free =>
                {
                    [Some((h, 0.5)), None]
                }
                (true, true) => {
                    // Keep the higher-valence vertex.
                    if self.mesh.valence(v0) <= self.mesh.valence(v1) {
                        [Some((h, 1.0)), Some((h.twin(), 1.0))]
                    } else {
                        [Some((h.twin(), 1.0)), Some((h, 1.0))]
                    }
                }
                (true, false) => [Some((h, 1.0)), None],
                (false, true) => [Some((h.twin(), 1.0)), None],
                (false, false) => [None, None],
            };
            for (c, t) in order.into_iter().flatten() {
                if self.try_collapse(c, t) {
                    return true;
                }
            }
            false
        }
    }

    #[inline]
    fn valence_target(&self, v: VertexId) -> i32 {
        if self.mesh.is_boundary_vertex(v) {
            4
        } else {
            6
        }
    }

    /// Whether flipping interior edge `e` (between faces `(a, b, c)` and `(b, a, d)`) keeps both
    /// new faces `(a, d, c)`, `(b, c, d)` oriented like the old pair.
    fn flip_geometry_ok(&self, a: VertexId, b: VertexId, c: VertexId, d: VertexId) -> bool {
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.pos(v));
        let old = {
            let x = area_vector([pa, pb, pc]);
            let y = area_vector([pb, pa, pd]);
            [x[0] + y[0], x[1] + y[1], x[2] + y[2]]
        };
        let n1 = area_vector([pa, pd, pc]);
        let n2 = area_vector([pb, pc, pd]);
        if !(dot(n1, old) > 0.0 && dot(n2, old) > 0.0 && dot(n1, n2) > 0.0) {
            return false;
        }
        if self.tolerance.is_finite() {
            let tol = self.tolerance * 0.5 * (self.edge_target(a, b) + self.edge_target(c, d));
            let t2 = tol * tol;
            let (mab, mcd) = (midpoint(pa, pb), midpoint(pc, pd));
            let gone = tri_dist2(mab, pa, pd, pc).min(tri_dist2(mab, pb, pc, pd));
            let new = tri_dist2(mcd, pa, pb, pc).min(tri_dist2(mcd, pb, pa, pd));
            if gone > t2 || new > t2 {
                return false;
            }
        }
        true
    }

    /// Flips interior edges when that lowers the squared valence deviation.
    pub(crate) fn flip_valence(&mut self) {
        let mut val = vec![0i32; self.mesh.vertex_capacity()];
        for e in self.mesh.edges() {
            let [a, b] = self.mesh.edge_vertices(e);
            val[a.index()] += 1;
            val[b.index()] += 1;
        }
        let tv: Vec<i32> = (0..self.mesh.vertex_capacity())
            .map(|i| {
                if self.mesh.v_deleted[i] {
                    0
                } else {
                    self.valence_target(VertexId(i as u32))
                }
            })
            .collect();
        for i in 0..self.mesh.edge_capacity() {
            let e = EdgeId(i as u32);
            if !self.mesh.is_valid_edge(e) || self.is_constrained(e) {
                continue;
            }
            let Some([a, b, c, d]) = self.flip_quad(e.halfedge(0)) else {
                continue;
            };
            let dev = |v: VertexId, delta: i32| {
                let x = val[v.index()] + delta - tv[v.index()];
                x * x
            };
            let before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0);
            let after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1);
            if after >= before || val[a.index()] <= 3 || val[b.index()] <= 3 {
                continue;
            }
            if !self.flip_geometry_ok(a, b, c, d) {
                continue;
            }
            if self.mesh.flip_edge(e).is_ok() {
                val[a.index()] -= 1;
                val[b.index()] -= 1;
                val[c.index()] += 1;
                val[d.index()] += 1;
                self.flips += 1;
            }
        }
    }

    /// Removes the slots of deleted elements from the mesh and every per-element column, in
    /// order (so the output does not change), and the next passes walk dense arrays: collapses
    /// leave holes all over them.
    pub(crate) fn compact(&mut self) {
        if !self.mesh.has_garbage() {
            return;
        }
        let maps = self.mesh.compact();
        fn keep<T: Copy, H: Copy>(x: &[T], map: &[H], live: impl Fn(H) -> bool) -> Vec<T> {
            x.iter()
                .zip(map)
                .filter(|&(_, &m)| live(m))
                .map(|(&v, _)| v)
                .collect()
        }
        let live_v = |v: VertexId| v.is_valid();
        self.kind = keep(&self.kind, &maps.vertices, live_v);
        self.loc = keep(&self.loc, &maps.vertices, live_v);
        self.size = keep(&self.size, &maps.vertices, live_v);
        self.locked = keep(&self.locked, &maps.vertices, live_v);
        self.feature = keep(&self.feature, &maps.edges, |e: EdgeId| e.is_valid());
    }

    /// Flips the edge opposite every angle above 170 degrees when the flip is allowed and raises
    /// the smallest angle of the two faces.
    pub(crate) fn remove_caps(&mut self) {
        let limit = 170f64.to_radians();
        for i in 0..self.mesh.face_capacity() {
            let f = FaceId(i as u32);
            let Some((corners, ang)) = self.face_angles(f) else {
                continue;
            };
            let Some(k) = (0..3).find(|&k| ang[k] > limit) else {
                continue;
            };
            // Corner k is at to(corners[k]); its opposite edge is the face's edge leaving
            // to(corners[k + 1]).
            let h = corners[(k + 2) % 3];
            let e = h.edge();
            if self.is_constrained(e) {
                continue;
            }
            let h = if self.mesh.face(e.halfedge(0)) == Some(f) {
                e.halfedge(0)
            } else {
                e.halfedge(1)
            };
            let Some([a, b, c, d]) = self.flip_quad(h) else {
                continue;
            };
            if !self.flip_raises_min_angle(a, b, c, d) {
                continue;
            }
            if self.mesh.flip_edge(e).is_ok() {
                self.cap_flips += 1;
            }
        }
    }

    /// Two corners joined by a feature edge shorter than a tenth of the target length (where
    /// input lines nearly meet) make needles that no other edit removes: a corner where a line
    /// only turns (two feature edges) is merged into the other, which does not move; the line
    /// then turns there. Two junctions, locked vertices and boundary edges are left alone.
    /// Returns whether the edge collapsed.
    fn merge_close_corners(&mut self, e: EdgeId) -> bool {
        if !self.mesh.is_valid_edge(e) || !self.feature[e.index()] || self.mesh.is_boundary_edge(e)
        {
            return false;
        }
        let h = e.halfedge(0);
        let (a, b) = (self.mesh.from_vertex(h), self.mesh.to_vertex(h));
        if self.kind[a.index()] != Kind::Fixed
            || self.kind[b.index()] != Kind::Fixed
            || self.locked[a.index()]
            || self.locked[b.index()]
            || self.mesh.is_boundary_vertex(a)
            || self.mesh.is_boundary_vertex(b)
        {
            return false;
        }
        let lo = 0.1 * self.edge_target(a, b);
        if dist2(self.pos(a), self.pos(b)) >= lo * lo {
            return false;
        }
        let lines = |v: VertexId| {
            self.mesh
                .outgoing_halfedges(v)
                .filter(|g| self.feature[g.edge().index()])
                .count()
        };
        // Only a corner where one line turns sharply (two feature edges) goes, into its
        // neighbour: two junctions stay (on a thin plate they are the plate's thickness).
        // Collapse the start of the halfedge into its end: the end is the corner kept.
        let h = match (lines(a), lines(b)) {
            (2, n) if n != 2 || a > b => h,
            (_, 2) => h.twin(),
            _ => return false,
        };
        self.try_collapse(h, 1.0)
    }

    /// Whether flipping edge `a b` (faces `a b c` and `b a d`) into `c d` raises the smallest angle
    /// of the two faces and is geometrically valid.
    fn flip_raises_min_angle(&self, a: VertexId, b: VertexId, c: VertexId, d: VertexId) -> bool {
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.pos(v));
        let min_before = angles([pa, pb, pc])
            .into_iter()
            .chain(angles([pb, pa, pd]))
            .fold(f64::INFINITY, f64::min);
        let min_after = angles([pa, pd, pc])
            .into_iter()
            .chain(angles([pb, pc, pd]))
            .fold(f64::INFINITY, f64::min);
        // Written as the refusal so that NaN angles behave as before (not a refusal by themselves).
        if min_after <= min_before {
            return false;
        }
        self.flip_geometry_ok(a, b, c, d)
    }

    /// Flips edge `e` when it is unconstrained, not frozen, the flip is geometrically valid and
    /// it raises the smallest angle of the two faces; returns whether it flipped.
    fn flip_if_better(&mut self, e: EdgeId) -> bool {
        if self.is_constrained(e) || !self.mesh.is_valid_edge(e) {
            return false;
        }
        let m = &self.mesh;
        let h = e.halfedge(0);
        let o = h.twin();
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        if self.frozen(a, b) || m.valence(a) <= 3 || m.valence(b) <= 3 {
            return false;
        }
        let c = m.to_vertex(m.next(h));
        let d = m.to_vertex(m.next(o));
        if !self.flip_raises_min_angle(a, b, c, d) {
            return false;
        }
        self.mesh.flip_edge(e).is_ok()
    }

    /// Removes slivers: for every face whose smallest angle is below 30 degrees (half the
    /// equilateral angle), first flips one of its edges when that raises the smallest angle of
    /// the two faces (longest edge first), else collapses one of its edges (shortest first) under
    /// the rules of
    /// [`collapse_short`](Self::collapse_short) (a line vertex only along its line, corners and
    /// locked vertices stay; two free vertices meet at the midpoint, so the caller projects
    /// again afterwards) with the usual geometric checks. Returns the number of collapses. Runs a
    /// few rounds, face slots in
    /// index order.
    pub(crate) fn remove_slivers(&mut self) -> usize {
        let limit = 30f64.to_radians();
        let mut collapsed = 0;
        for _round in 0..3 {
            let mut changed = false;
            for i in 0..self.mesh.face_capacity() {
                let Some((corners, ang)) = self.face_angles(FaceId(i as u32)) else {
                    continue;
                };
                if ang.iter().all(|&a| a >= limit) {
                    continue;
                }
                // The edge opposite corner k is the edge of corners[k + 2] (see remove_caps).
                let mut order = [0usize, 1, 2];
                order.sort_by(|&x, &y| ang[y].total_cmp(&ang[x]));
                let mut done = false;
                for k in order {
                    if self.flip_if_better(corners[(k + 2) % 3].edge()) {
                        self.cap_flips += 1;
                        done = true;
                        break;
                    }
                }
                if !done {
                    // Shortest edge (opposite the smallest angle) first.
                    let mut by_angle = [0usize, 1, 2];
                    by_angle.sort_by(|&x, &y| ang[x].total_cmp(&ang[y]));
                    for k in by_angle {
                        if self.collapse_edge_rules(corners[(k + 2) % 3].edge()) {
                            collapsed += 1;
                            done = true;
                            break;
                        }
                    }
                }
                if !done {
                    let shortest = (0..3)
                        .min_by(|&x, &y| ang[x].total_cmp(&ang[y]))
                        .unwrap_or(0);
                    if self.merge_close_corners(corners[(shortest + 2) % 3].edge()) {
                        collapsed += 1;
                        done = true;
                    }
                }
                changed |= done;
            }
            if !changed {
                break;
            }
        }
        collapsed
    }
}
