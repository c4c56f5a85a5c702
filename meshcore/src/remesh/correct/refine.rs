//! The split phase: every edge longer than `max_edge` is split at its midpoint, longest first,
//! from a binary heap fed by the edges each split creates (no rescans). Before an edge is split,
//! it is flipped instead when both its faces were cut from the same input face, the flip
//! shortens it and both new faces keep their orientation: inside one planar input face that
//! changes neither the surface nor any provenance, and it turns chains of longest-edge bisections
//! into regular 1-to-4 splits, so fewer vertices are needed.

use super::state::{area_vector, dist, State};
use crate::handles::{EdgeId, HalfedgeId};
use crate::ops::geometry::dot;
use std::collections::BinaryHeap;

/// Heap entry: longest first, ties by the lower edge index.
#[derive(PartialEq, Eq, PartialOrd, Ord)]
struct Entry(u64, std::cmp::Reverse<u32>);

fn entry(len: f64, e: EdgeId) -> Entry {
    // Lengths are non-negative, so their bit patterns order like the values.
    Entry(len.to_bits(), std::cmp::Reverse(e.0))
}

impl State {
    /// Marks the pinned edges: those whose ends are both locked, and, transitively, the other
    /// edges of every face that has a pinned edge longer than `max_edge` (such a face can never
    /// have all its edges short, so splitting its other edges would never end). Returns the
    /// number of locked edges longer than `max_edge`.
    pub fn mark_pinned(&mut self, max_edge: f64) -> usize {
        self.pinned.clear();
        self.pinned.resize(self.mesh.edge_capacity(), false);
        if !self.any_locked {
            return 0;
        }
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
        locked_long
    }

    /// Flips `e` when both faces come from the same input face, nearly coplanar, no vertex is
    /// locked, the new diagonal is shorter and both new faces keep the old orientation (and the
    /// reference orientation) with an area of at least `min_area`.
    fn try_refine_flip(&mut self, e: EdgeId, len: f64, min_area: f64) -> bool {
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
        if dist(p(c), p(d)) >= len {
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
        for t in new {
            let n = area_vector(t.map(p));
            if 0.5 * dot(n, n).sqrt() < min_area || dot(n, nf) <= 0.0 || dot(n, ng) <= 0.0 {
                return false;
            }
            if let Some(r) = &self.reference {
                let nr = area_vector(t.map(|v| r[v.index()]));
                let fr = area_vector([a, b, c].map(|v| r[v.index()]));
                if dot(nr, fr) <= 0.0 {
                    return false;
                }
            }
        }
        if m.check_flip(e).is_err() {
            return false;
        }
        self.flip(e)
    }

    /// Splits (or flips, see the module docs) every unpinned edge longer than `max_edge` until
    /// none is left. Returns `(splits, flips)`.
    pub fn refine(&mut self, max_edge: f64, min_area: f64) -> (usize, usize) {
        let mut long = Vec::new();
        for e in self.mesh.edges() {
            if !self.pinned[e.index()] {
                let l = self.edge_length(e);
                // An overflowing length (coordinates beyond 1e154) never shrinks below max_edge
                // by halving within reach: such edges are left alone.
                if l > max_edge && l.is_finite() {
                    long.push(entry(l, e));
                }
            }
        }
        // Entries are distinct or equal, so the pop order does not depend on how the heap was
        // built; heapifying at once is linear.
        let mut heap = BinaryHeap::from(long);
        let (mut splits, mut flips) = (0, 0);
        // A flip only ever shortens an edge; the guard bounds flips per split anyway.
        let mut flip_budget = 4 * heap.len() + 16;
        while let Some(Entry(bits, std::cmp::Reverse(e))) = heap.pop() {
            let e = EdgeId(e);
            if !self.mesh.is_valid_edge(e) || self.pinned[e.index()] {
                continue;
            }
            let l = self.edge_length(e);
            if l <= max_edge {
                continue;
            }
            if l.to_bits() != bits {
                heap.push(entry(l, e));
                continue;
            }
            if flip_budget > 0 && self.try_refine_flip(e, l, min_area) {
                flips += 1;
                flip_budget -= 1;
                let l = self.edge_length(e);
                if l > max_edge {
                    heap.push(entry(l, e));
                }
                continue;
            }
            let Some(v) = self.split(e) else { continue };
            splits += 1;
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
                    let l = self.edge_length(k.edge());
                    if l > max_edge {
                        heap.push(entry(l, k.edge()));
                    }
                }
            }
        }
        (splits, flips)
    }
}
