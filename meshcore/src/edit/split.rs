//! Edge split.

use super::EditError;
use crate::handles::{EdgeId, VertexId};
use crate::mesh::Mesh;

impl Mesh {
    /// Splits edge `e` at parameter `t` in `[0, 1]` (the new vertex is `(1 - t) a + t b` for
    /// `[a, b] = edge_vertices(e)`), splitting each adjacent face in two. Returns the new vertex.
    ///
    /// Vertex attributes of the new vertex combine `a` and `b` with weights `1 - t` and `t`;
    /// new faces take the attributes of the face they were cut from; the corners at the new vertex
    /// interpolate the corners of the same face at `a` and `b`, so per-corner UVs stay exact
    /// sub-triangles across seams.
    ///
    /// ```
    /// use meshcore::{EdgeId, Mesh};
    /// let mut m = Mesh::from_triangles(vec![[0.0; 3], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]], &[[0, 1, 2]]).unwrap();
    /// let e = m.find_halfedge(meshcore::VertexId(0), meshcore::VertexId(1)).unwrap().edge();
    /// let v = m.split_edge(e, 0.5).unwrap();
    /// assert_eq!(m.position(v), [1.0, 0.0, 0.0]);
    /// assert_eq!((m.n_vertices(), m.n_edges(), m.n_faces()), (4, 5, 2));
    /// m.validate().unwrap();
    /// ```
    pub fn split_edge(&mut self, e: EdgeId, t: f64) -> Result<VertexId, EditError> {
        if !self.is_valid_edge(e) {
            return Err(EditError::InvalidEdge(e));
        }
        if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
            return Err(EditError::InvalidParameter(format!(
                "split parameter t = {t} is not in [0, 1]"
            )));
        }
        let h = e.halfedge(0);
        let o = h.twin();
        let a = self.from_vertex(h);
        let b = self.to_vertex(h);
        let (pa, pb) = (self.position(a), self.position(b));
        let p = [0, 1, 2].map(|k| (1.0 - t) * pa[k] + t * pb[k]);
        let m = self.new_vertex_raw(p);
        self.vertex_attrs
            .push_from(&[(a.index(), 1.0 - t), (b.index(), t)]);

        let (h_next, h_prev) = (self.next(h), self.prev(h));
        let (o_next, o_prev) = (self.next(o), self.prev(o));
        let f = self.he_face[h.index()];
        let g = self.he_face[o.index()];

        // h: a -> m, h2: m -> b, o2: b -> m, o: m -> a.
        let h2 = self.new_edge_raw(m, b);
        let o2 = h2.twin();
        self.he_to[h.index()] = m;
        if self.v_out[b.index()] == o {
            self.v_out[b.index()] = o2;
        }
        // m's outgoing halfedge is a boundary one when it has one: `o` (m -> a) when the edge
        // had no face on its `o` side, `h2` (m -> b) when it had none on the `h` side.
        self.v_out[m.index()] = if !g.is_valid() || f.is_valid() { o } else { h2 };

        if f.is_valid() {
            // Face (a, b, c) becomes F1 = (h: a->m, x: m->c, h_prev: c->a) and
            // F2 = (h2: m->b, h_next: b->c, y: c->m).
            let c = self.to_vertex(h_next);
            let x = self.new_edge_raw(m, c);
            let y = x.twin();
            let f2 = self.new_face_raw(h2);
            self.face_attrs.push_from(&[(f.index(), 1.0)]);
            self.link(h, x);
            self.link(x, h_prev);
            self.link(h_prev, h);
            self.he_face[x.index()] = f;
            self.link(h2, h_next);
            self.link(h_next, y);
            self.link(y, h2);
            for k in [h2, h_next, y] {
                self.he_face[k.index()] = f2;
            }
            if self.f_halfedge[f.index()] == h_next {
                self.f_halfedge[f.index()] = x;
            }
            self.corner_attrs.assign(h2.index(), &[(h.index(), 1.0)]);
            self.corner_attrs
                .assign(x.index(), &[(h_next.index(), 1.0)]);
            self.corner_attrs
                .assign(h.index(), &[(h_prev.index(), 1.0 - t), (h2.index(), t)]);
            self.corner_attrs.assign(y.index(), &[(h.index(), 1.0)]);
        } else {
            self.link(h, h2);
            self.link(h2, h_next);
        }

        if g.is_valid() {
            // Face (b, a, d) becomes G1 = (o: m->a, o_next: a->d, q: d->m) and
            // G2 = (o2: b->m, p: m->d, o_prev: d->b).
            let d = self.to_vertex(o_next);
            let pq = self.new_edge_raw(m, d);
            let q = pq.twin();
            let g2 = self.new_face_raw(o2);
            self.face_attrs.push_from(&[(g.index(), 1.0)]);
            self.link(o, o_next);
            self.link(o_next, q);
            self.link(q, o);
            self.he_face[q.index()] = g;
            self.link(o2, pq);
            self.link(pq, o_prev);
            self.link(o_prev, o2);
            for k in [o2, pq, o_prev] {
                self.he_face[k.index()] = g2;
            }
            if self.f_halfedge[g.index()] == o_prev {
                self.f_halfedge[g.index()] = o;
            }
            self.corner_attrs
                .assign(q.index(), &[(o.index(), 1.0 - t), (o_prev.index(), t)]);
            self.corner_attrs.assign(o2.index(), &[(q.index(), 1.0)]);
            self.corner_attrs
                .assign(pq.index(), &[(o_next.index(), 1.0)]);
        } else {
            self.link(o_prev, o2);
            self.link(o2, o);
        }
        Ok(m)
    }
}
