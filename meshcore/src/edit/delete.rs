//! Face deletion.

use super::{EditError, NotAllowed};
use crate::handles::{FaceId, HalfedgeId};
use crate::mesh::Mesh;

impl Mesh {
    /// Whether `delete_face(f)` would succeed, and if not, why.
    pub fn check_delete_face(&self, f: FaceId) -> Result<(), EditError> {
        if !self.is_valid_face(f) {
            return Err(EditError::InvalidFace(f));
        }
        for h in self.face_corners(f) {
            // At v = to(h) the face's edges are h (incoming) and next(h) (outgoing).
            let v = self.to_vertex(h);
            let merges = self.is_boundary_halfedge(h.twin())
                || self.is_boundary_halfedge(self.next(h).twin());
            if !merges && self.is_boundary_vertex(v) {
                return Err(NotAllowed::BowtieVertex(v).into());
            }
        }
        Ok(())
    }

    /// Deletes face `f`, turning its edges into boundary edges and removing the edges left
    /// without a face. Vertices left without edges stay as isolated vertices (see
    /// [`Mesh::delete_isolated_vertices`]). Refused when a vertex would get a second boundary gap
    /// (a bowtie). Slots stay as tombstones until [`Mesh::compact`].
    ///
    /// ```
    /// use meshcore::{FaceId, Mesh};
    /// let mut m = Mesh::from_triangles(
    ///     vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
    ///     &[[0, 1, 2], [2, 1, 3]],
    /// )
    /// .unwrap();
    /// m.delete_face(FaceId(1)).unwrap();
    /// assert_eq!((m.n_faces(), m.n_edges()), (1, 3));
    /// m.validate().unwrap();
    /// ```
    pub fn delete_face(&mut self, f: FaceId) -> Result<(), EditError> {
        self.check_delete_face(f)?;
        let corners = self.face_corners(f);
        let vertices = corners.map(|h| self.to_vertex(h));
        // Outgoing candidates per corner vertex: the face's halfedge leaving it and the twin of
        // the one entering it.
        let candidates: [[HalfedgeId; 2]; 3] =
            [0, 1, 2].map(|k| [self.next(corners[k]), corners[k].twin()]);
        for h in corners {
            self.he_face[h.index()] = FaceId::INVALID;
        }
        self.delete_face_raw(f);
        for h in corners {
            if self.is_boundary_halfedge(h.twin()) {
                self.remove_faceless_edge(h);
            }
        }
        for k in 0..3 {
            let v = vertices[k];
            if !self.is_valid_halfedge(self.v_out[v.index()]) {
                self.v_out[v.index()] = candidates[k]
                    .into_iter()
                    .find(|&c| self.is_valid_halfedge(c))
                    .unwrap_or(HalfedgeId::INVALID);
            }
            self.adjust_outgoing(v);
        }
        Ok(())
    }

    /// Removes an edge both of whose halfedges are boundary, relinking the boundary loops.
    fn remove_faceless_edge(&mut self, a: HalfedgeId) {
        let b = a.twin();
        let (ap, an) = (self.prev(a), self.next(a));
        let (bp, bn) = (self.prev(b), self.next(b));
        if bn != a {
            self.link(ap, bn);
        }
        if an != b {
            self.link(bp, an);
        }
        self.delete_edge_raw(a.edge());
    }

    /// Deletes every live vertex without edges; returns how many were deleted.
    pub fn delete_isolated_vertices(&mut self) -> usize {
        let isolated: Vec<_> = self.vertices().filter(|&v| self.is_isolated(v)).collect();
        for &v in &isolated {
            self.delete_vertex_raw(v);
        }
        isolated.len()
    }
}
