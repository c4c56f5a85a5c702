//! Halfedge collapse with the full link condition.

use super::{EditError, NotAllowed};
use crate::handles::{FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;

impl Mesh {
    /// Whether `collapse_edge(h)` would succeed, and if not, why.
    ///
    /// The test is the full link condition (Dey et al.): the common neighbours of the two ends
    /// are exactly the opposite vertices of the edge's faces, no triangle is doubled (a
    /// tetrahedron's edges are all refused, stricter than OpenMesh), an interior edge between two
    /// boundary vertices is refused, and so is a collapse that would leave an edge without faces.
    pub fn check_collapse(&self, h: HalfedgeId) -> Result<(), EditError> {
        if !self.is_valid_halfedge(h) {
            return Err(EditError::InvalidHalfedge(h));
        }
        let o = h.twin();
        let v0 = self.from_vertex(h);
        let v1 = self.to_vertex(h);
        let h_boundary = self.is_boundary_halfedge(h);
        let o_boundary = self.is_boundary_halfedge(o);
        if !h_boundary && !o_boundary && self.is_boundary_vertex(v0) && self.is_boundary_vertex(v1)
        {
            return Err(NotAllowed::BoundaryBridge.into());
        }
        let c = (!h_boundary).then(|| self.to_vertex(self.next(h)));
        let d = (!o_boundary).then(|| self.to_vertex(self.next(o)));
        if c.is_some() && c == d {
            return Err(NotAllowed::DegenerateNeighborhood.into());
        }
        for (side, boundary) in [(h, h_boundary), (o, o_boundary)] {
            if !boundary {
                let n = self.next(side);
                let p = self.prev(side);
                if self.is_boundary_halfedge(n.twin()) && self.is_boundary_halfedge(p.twin()) {
                    return Err(NotAllowed::DanglingEdge.into());
                }
            }
        }
        let ring0: Vec<VertexId> = self.vertex_neighbors(v0).collect();
        for w in self.vertex_neighbors(v1) {
            if w != v0 && Some(w) != c && Some(w) != d && ring0.contains(&w) {
                return Err(NotAllowed::LinkCondition.into());
            }
        }
        if let (Some(c), Some(d)) = (c, d) {
            // The only possible common link edge is (c, d): refuse if both (v0, c, d) and
            // (v1, c, d) are faces.
            if let Some(cd) = self.find_halfedge(c, d) {
                let has_face_with = |x: VertexId| {
                    [cd, cd.twin()]
                        .into_iter()
                        .any(|k| !self.is_boundary_halfedge(k) && self.to_vertex(self.next(k)) == x)
                };
                if has_face_with(v0) && has_face_with(v1) {
                    return Err(NotAllowed::LinkCondition.into());
                }
            }
        }
        Ok(())
    }

    /// Collapses halfedge `h`: its start vertex is removed and its end vertex kept in place.
    /// Returns the kept vertex. See [`Mesh::collapse_edge_at`].
    ///
    /// ```
    /// use meshcore::{EditError, Mesh, NotAllowed, VertexId};
    /// // A tetrahedron: every collapse would double a triangle.
    /// let tet = Mesh::from_triangles(
    ///     vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    ///     &[[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
    /// )
    /// .unwrap();
    /// let h = tet.find_halfedge(VertexId(0), VertexId(1)).unwrap();
    /// let mut m = tet.clone();
    /// assert_eq!(m.collapse_edge(h), Err(EditError::NotAllowed(NotAllowed::LinkCondition)));
    /// ```
    pub fn collapse_edge(&mut self, h: HalfedgeId) -> Result<VertexId, EditError> {
        self.collapse_edge_at(h, 1.0)
    }

    /// Collapses halfedge `h` from `v0 = from_vertex(h)` into `v1 = to_vertex(h)`, placing `v1`
    /// at `(1 - t) p0 + t p1` and combining the vertex attributes with the same weights. The two
    /// faces of the edge disappear; corners keep their values (a corner that was at `v0` keeps
    /// `v0`'s corner value). Returns `v1`.
    pub fn collapse_edge_at(&mut self, h: HalfedgeId, t: f64) -> Result<VertexId, EditError> {
        self.check_collapse(h)?;
        if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
            return Err(EditError::InvalidParameter(format!(
                "collapse parameter t = {t} is not in [0, 1]"
            )));
        }
        let o = h.twin();
        let v0 = self.from_vertex(h);
        let v1 = self.to_vertex(h);
        let (p0, p1) = (self.position(v0), self.position(v1));
        self.positions[v1.index()] = [0, 1, 2].map(|k| (1.0 - t) * p0[k] + t * p1[k]);
        self.vertex_attrs
            .assign(v1.index(), &[(v0.index(), 1.0 - t), (v1.index(), t)]);

        let incoming: Vec<HalfedgeId> = self.outgoing_halfedges(v0).map(HalfedgeId::twin).collect();
        for k in incoming {
            self.he_to[k.index()] = v1;
        }

        let mut touched = [VertexId::INVALID; 2];
        let mut v1_out = HalfedgeId::INVALID;
        // The face of h: (v0, v1, c). Edge (c, v0) is removed; hn = (v1 -> c) takes the place of
        // twin(hp) = (v0 -> c) in the neighbouring face.
        let f = self.he_face[h.index()];
        if f.is_valid() {
            let hn = self.next(h);
            let hp = self.prev(h);
            let c = self.to_vertex(hn);
            self.absorb(hp, hn);
            if self.v_out[c.index()] == hp {
                self.v_out[c.index()] = hn.twin();
            }
            self.delete_face_raw(f);
            touched[0] = c;
            v1_out = hn;
        } else {
            let (p, n) = (self.prev(h), self.next(h));
            self.link(p, n);
        }
        // The face of o: (v1, v0, d). Edge (v0, d) is removed; op = (d -> v1) takes the place of
        // twin(on) = (d -> v0).
        let g = self.he_face[o.index()];
        if g.is_valid() {
            let on = self.next(o);
            let op = self.prev(o);
            let d = self.to_vertex(on);
            self.absorb(on, op);
            if self.v_out[d.index()] == on.twin() {
                self.v_out[d.index()] = op;
            }
            self.delete_face_raw(g);
            touched[1] = d;
            if !v1_out.is_valid() {
                v1_out = op.twin();
            }
        } else {
            let (p, n) = (self.prev(o), self.next(o));
            self.link(p, n);
        }
        self.delete_edge_raw(h.edge());
        self.delete_vertex_raw(v0);
        self.v_out[v1.index()] = v1_out;
        self.adjust_outgoing(v1);
        for v in touched {
            if v.is_valid() {
                self.adjust_outgoing(v);
            }
        }
        Ok(v1)
    }

    /// Removes the edge of `gone` (a halfedge of a face being collapsed) and puts `keep` (the
    /// other halfedge of that face at the same far vertex) where `twin(gone)` was.
    fn absorb(&mut self, gone: HalfedgeId, keep: HalfedgeId) {
        let t = gone.twin();
        let (tp, tn) = (self.prev(t), self.next(t));
        let face = self.he_face[t.index()];
        self.link(tp, keep);
        self.link(keep, tn);
        self.he_face[keep.index()] = face;
        if face.is_valid() && self.f_halfedge[face.index()] == t {
            self.f_halfedge[face.index()] = keep;
        }
        // `keep` now holds the corner `t` held in `face` (both point to the same vertex).
        self.corner_attrs.assign(keep.index(), &[(t.index(), 1.0)]);
        self.delete_edge_raw(gone.edge());
    }

    pub(crate) fn delete_edge_raw(&mut self, e: crate::handles::EdgeId) {
        if !self.e_deleted[e.index()] {
            self.e_deleted[e.index()] = true;
            self.live_edges -= 1;
            for k in [e.halfedge(0), e.halfedge(1)] {
                self.he_face[k.index()] = FaceId::INVALID;
            }
        }
    }

    pub(crate) fn delete_face_raw(&mut self, f: FaceId) {
        if !self.f_deleted[f.index()] {
            self.f_deleted[f.index()] = true;
            self.live_faces -= 1;
        }
    }

    pub(crate) fn delete_vertex_raw(&mut self, v: VertexId) {
        if !self.v_deleted[v.index()] {
            self.v_deleted[v.index()] = true;
            self.live_vertices -= 1;
            self.v_out[v.index()] = HalfedgeId::INVALID;
        }
    }
}
