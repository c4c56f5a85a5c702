//! Folded and tiny faces: a fold (normal opposite to the reference face normal, or to the sum of
//! the neighbouring faces' normals without a reference) is resolved by an edge flip that removes
//! it, else by collapsing the face's shortest edge to its midpoint; a tiny face (area below the
//! tolerance) by collapsing its shortest edge (a needle) or flipping its longest edge (a cap).
//! Only candidate faces are examined: all faces once, then the faces the edits touched.
//!
//! No repair makes a face below the tolerance, and without a reference none makes an edge
//! longer than `max_edge` (unless the edge it replaces was longer): the split of that edge
//! could fold a face next to it again (folds are judged against the neighbours), and the two
//! would take turns, halving an edge each time, until the rounds ran out.

use super::state::State;
use super::PARALLEL_ELEMENTS;
use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::vector::{area_vector, dist2, dot, lerp};
use rayon::prelude::*;

impl State {
    fn face_points(&self, f: FaceId) -> [[f64; 3]; 3] {
        self.mesh.face_vertices(f).map(|v| self.position(v))
    }

    pub fn face_area_vector(&self, f: FaceId) -> [f64; 3] {
        area_vector(self.face_points(f))
    }

    /// The direction a face's normal should have: the reference face normal, or the sum of the
    /// neighbouring faces' area vectors.
    fn expected_normal(&self, f: FaceId) -> [f64; 3] {
        if let Some(r) = &self.reference {
            area_vector(self.mesh.face_vertices(f).map(|v| r[v.index()]))
        } else {
            let mut n = [0.0; 3];
            for h in self.mesh.face_corners(f) {
                if let Some(g) = self.mesh.face(h.twin()) {
                    let a = self.face_area_vector(g);
                    n = [n[0] + a[0], n[1] + a[1], n[2] + a[2]];
                }
            }
            n
        }
    }

    pub fn is_folded(&self, f: FaceId) -> bool {
        if let Some(r) = &self.reference {
            // The face's vertices read once for both normals (the same values as below).
            let vs = self.mesh.face_vertices(f);
            let n = area_vector(vs.map(|v| self.position(v)));
            return dot(n, area_vector(vs.map(|v| r[v.index()]))) < 0.0;
        }
        dot(self.face_area_vector(f), self.expected_normal(f)) < 0.0
    }

    pub fn is_tiny(&self, f: FaceId, min_area: f64) -> bool {
        let n = self.face_area_vector(f);
        0.5 * dot(n, n).sqrt() < min_area
    }

    /// `is_tiny(f, min_area) || is_folded(f)`, reading the face's vertices and area once.
    pub fn is_invalid(&self, f: FaceId, min_area: f64) -> bool {
        let vs = self.mesh.face_vertices(f);
        let n = area_vector(vs.map(|v| self.position(v)));
        // 0.5 |n| < min_area without the square root.
        if dot(n, n) < 4.0 * min_area * min_area {
            return true;
        }
        let expected = match &self.reference {
            Some(r) => area_vector(vs.map(|v| r[v.index()])),
            None => self.expected_normal(f),
        };
        dot(n, expected) < 0.0
    }

    fn can_touch(&self, vs: &[VertexId]) -> bool {
        vs.iter().all(|&v| !self.is_locked(v))
    }

    /// Flips `e` if allowed, no locked vertex is involved, neither new face would be folded
    /// or tiny, and the new edge's squared length is at most `max(max2, the old edge's)`. The
    /// new faces are judged before the flip, so a refused flip changes nothing.
    fn try_fix_flip(&mut self, e: EdgeId, min_area: f64, max2: f64) -> bool {
        if self.mesh.check_flip(e).is_err() {
            return false;
        }
        let m = &self.mesh;
        let h = e.halfedge(0);
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        let (c, d) = (m.to_vertex(m.next(h)), m.to_vertex(m.next(h.twin())));
        if !self.can_touch(&[a, b, c, d]) || !self.flip_keeps_faces_valid(e, min_area) {
            return false;
        }
        let (pc, pd) = (self.position(c), self.position(d));
        if dist2(pc, pd) > max2.max(self.edge_length2(e)) {
            return false;
        }
        self.flip(e)
    }

    /// Whether both faces a flip of interior edge `e` would make are at least `min_area` and
    /// not folded (against the reference, or against their neighbours after the flip).
    pub fn flip_keeps_faces_valid(&self, e: EdgeId, min_area: f64) -> bool {
        let m = &self.mesh;
        let h = e.halfedge(0);
        let o = h.twin();
        let (hn, hp, on, op) = (m.next(h), m.prev(h), m.next(o), m.prev(o));
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        let (c, d) = (m.to_vertex(hn), m.to_vertex(on));
        // After the flip: faces (a, d, c) and (b, c, d).
        let new = [[a, d, c], [b, c, d]];
        let areas = new.map(|t| area_vector(t.map(|v| self.position(v))));
        let across = |k: HalfedgeId| {
            m.face(k.twin())
                .map(|g| self.face_area_vector(g))
                .unwrap_or([0.0; 3])
        };
        let expected = if let Some(r) = &self.reference {
            new.map(|t| area_vector(t.map(|v| r[v.index()])))
        } else {
            let add = |x: [f64; 3], y: [f64; 3], z: [f64; 3]| {
                [x[0] + y[0] + z[0], x[1] + y[1] + z[1], x[2] + y[2] + z[2]]
            };
            [
                add(across(on), areas[1], across(hp)),
                add(across(hn), areas[0], across(op)),
            ]
        };
        for k in 0..2 {
            let a2 = dot(areas[k], areas[k]).sqrt();
            if 0.5 * a2 < min_area || dot(areas[k], expected[k]) < 0.0 {
                return false;
            }
        }
        true
    }

    /// Whether collapsing `h` to its midpoint leaves every remaining face around it at least
    /// `min_area` and, with `max2`, makes no edge longer than `max(max2, its old length^2)`
    /// (a repair that made a long edge would be split again next to the same fold, and the
    /// two would take turns, halving an edge each time, until a tiny face is left).
    fn collapse_keeps_faces_valid(&self, h: HalfedgeId, min_area: f64, max2: Option<f64>) -> bool {
        let m = &self.mesh;
        let (v0, v1) = (m.from_vertex(h), m.to_vertex(h));
        let mid = lerp(self.position(v0), self.position(v1), 0.5);
        let gone = [m.face(h), m.face(h.twin())];
        let at = |v: VertexId| {
            if v == v0 || v == v1 {
                mid
            } else {
                self.position(v)
            }
        };
        for v in [v0, v1] {
            for g in m.vertex_faces(v) {
                if gone.contains(&Some(g)) {
                    continue;
                }
                let a = area_vector(m.face_vertices(g).map(at));
                if 0.5 * dot(a, a).sqrt() < min_area {
                    return false;
                }
            }
            if let Some(max2) = max2 {
                for k in m.outgoing_halfedges(v) {
                    let x = m.to_vertex(k);
                    if x == v0 || x == v1 {
                        continue;
                    }
                    let px = self.position(x);
                    if dist2(mid, px) > max2.max(dist2(self.position(v), px)) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// The longest (squared) edge a repair may make: `max_edge` without a reference, where a
    /// split next to a repaired fold can fold a face again (its neighbours changed); no bound
    /// with one (a midpoint split keeps every sub-face's orientation against the reference, so
    /// the split pass that follows undoes no repair).
    fn repair_length_bound(&self, max_edge: f64) -> f64 {
        if self.reference.is_some() {
            f64::INFINITY
        } else {
            max_edge * max_edge
        }
    }

    /// Collapses the shortest collapsible edge of `f` to its midpoint when that leaves no
    /// face below `min_area` (and, with `max2`, no new long edge).
    fn try_collapse_shortest(&mut self, f: FaceId, min_area: f64, max2: Option<f64>) -> bool {
        let mut edges: [(f64, HalfedgeId); 3] = self
            .mesh
            .face_corners(f)
            .map(|h| (self.edge_length(h.edge()), h));
        edges.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, h) in edges {
            let ends = [self.mesh.from_vertex(h), self.mesh.to_vertex(h)];
            if self.can_touch(&ends)
                && self.mesh.check_collapse(h).is_ok()
                && self.collapse_keeps_faces_valid(h, min_area, max2)
                && self.collapse(h, 0.5)
            {
                return true;
            }
        }
        false
    }

    /// Resolves the folded faces among `candidates`; returns `(by flip, by collapse)`. A
    /// repair may make no face below `min_area` and, without a reference, no new edge longer
    /// than `max_edge`.
    /// With `defer`, a face that a repair of this call has touched is left for the caller's
    /// next pass unless its source face is flagged in `defer`.
    pub fn fix_folds(
        &mut self,
        candidates: &[FaceId],
        min_area: f64,
        max_edge: f64,
        defer: Option<&Vec<bool>>,
    ) -> (usize, usize) {
        let (mut by_flip, mut by_collapse) = (0, 0);
        for &f in candidates {
            if !self.mesh.is_valid_face(f) {
                continue;
            }
            if let Some(flagged) = defer
                && self.is_touched(f)
                && !flagged
                    .get(self.src_face[f.index()] as usize)
                    .copied()
                    .unwrap_or(true)
            {
                continue;
            }
            if !self.is_folded(f) {
                continue;
            }
            let edges = self.mesh.face_corners(f).map(|h| h.edge());
            let max2 = self.repair_length_bound(max_edge);
            if edges
                .into_iter()
                .any(|e| self.try_fix_flip(e, min_area, max2))
            {
                by_flip += 1;
            } else if self.try_collapse_shortest(f, min_area, Some(max2)) {
                by_collapse += 1;
            } else {
                self.unresolved.push(f);
            }
        }
        (by_flip, by_collapse)
    }

    /// Removes the tiny faces among `candidates` by a collapse or a flip; returns how many.
    pub fn remove_tiny(&mut self, candidates: &[FaceId], min_area: f64, max_edge: f64) -> usize {
        let mut removed = 0;
        for &f in candidates {
            if !self.mesh.is_valid_face(f) || !self.is_tiny(f, min_area) {
                continue;
            }
            let mut by_length = self
                .mesh
                .face_corners(f)
                .map(|h| (self.edge_length(h.edge()), h.edge()));
            by_length.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
            // A needle has one short edge: collapse it. A cap has one long edge opposite an
            // angle near 180 degrees: flip it.
            let longest = by_length[0].1;
            if self.try_collapse_shortest(f, min_area, None)
                || self.try_fix_flip(longest, min_area, self.repair_length_bound(max_edge))
            {
                removed += 1;
            } else {
                self.unresolved.push(f);
            }
        }
        removed
    }

    /// The faces that are folded or tiny, in slot order (checked in parallel on large meshes:
    /// on small ones waking the other threads costs more than the check).
    pub(super) fn invalid_faces(&self, min_area: f64) -> Vec<FaceId> {
        let n = self.mesh.face_capacity() as u32;
        let bad = |&f: &FaceId| self.mesh.is_valid_face(f) && self.is_invalid(f, min_area);
        if (n as usize) < PARALLEL_ELEMENTS {
            (0..n).map(FaceId).filter(bad).collect()
        } else {
            (0..n).into_par_iter().map(FaceId).filter(bad).collect()
        }
    }
}
