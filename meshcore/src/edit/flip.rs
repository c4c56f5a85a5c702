//! Edge flip.

use super::{EditError, NotAllowed};
use crate::handles::EdgeId;
use crate::mesh::Mesh;

impl Mesh {
    /// Whether `flip_edge(e)` would succeed, and if not, why.
    pub fn check_flip(&self, e: EdgeId) -> Result<(), EditError> {
        if !self.is_valid_edge(e) {
            return Err(EditError::InvalidEdge(e));
        }
        let h = e.halfedge(0);
        let o = h.twin();
        if self.is_boundary_halfedge(h) || self.is_boundary_halfedge(o) {
            return Err(NotAllowed::BoundaryEdge.into());
        }
        let c = self.to_vertex(self.next(h));
        let d = self.to_vertex(self.next(o));
        if c == d {
            return Err(NotAllowed::DegenerateNeighborhood.into());
        }
        if self.find_halfedge(c, d).is_some() {
            return Err(NotAllowed::EdgeExists(c.min(d), c.max(d)).into());
        }
        Ok(())
    }

    /// Flips interior edge `e` = (a, b) between faces (a, b, c) and (b, a, d) into the edge
    /// (c, d). Refused on boundary edges and when (c, d) exists already. Face attributes stay with
    /// their face slots; each new corner copies the corner of the old face at the same vertex.
    ///
    /// ```
    /// use meshcore::{Mesh, VertexId};
    /// let mut m = Mesh::from_triangles(
    ///     vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
    ///     &[[0, 1, 2], [2, 1, 3]],
    /// )
    /// .unwrap();
    /// let e = m.find_halfedge(VertexId(1), VertexId(2)).unwrap().edge();
    /// m.flip_edge(e).unwrap();
    /// assert!(m.find_halfedge(VertexId(0), VertexId(3)).is_some());
    /// m.validate().unwrap();
    /// ```
    pub fn flip_edge(&mut self, e: EdgeId) -> Result<(), EditError> {
        self.check_flip(e)?;
        let h = e.halfedge(0);
        let o = h.twin();
        let (hn, hp) = (self.next(h), self.prev(h));
        let (on, op) = (self.next(o), self.prev(o));
        let a = self.to_vertex(o);
        let b = self.to_vertex(h);
        let c = self.to_vertex(hn);
        let d = self.to_vertex(on);
        let f = self.he_face[h.index()];
        let g = self.he_face[o.index()];
        // h: d -> c in face f = (on, h, hp); o: c -> d in face g = (hn, o, op).
        self.he_to[h.index()] = c;
        self.he_to[o.index()] = d;
        self.link(on, h);
        self.link(h, hp);
        self.link(hp, on);
        self.link(hn, o);
        self.link(o, op);
        self.link(op, hn);
        self.he_face[on.index()] = f;
        self.he_face[hn.index()] = g;
        self.f_halfedge[f.index()] = h;
        self.f_halfedge[g.index()] = o;
        if self.v_out[a.index()] == h {
            self.v_out[a.index()] = on;
        }
        if self.v_out[b.index()] == o {
            self.v_out[b.index()] = hn;
        }
        self.corner_attrs.assign(h.index(), &[(hn.index(), 1.0)]);
        self.corner_attrs.assign(o.index(), &[(on.index(), 1.0)]);
        Ok(())
    }
}
