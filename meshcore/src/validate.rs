//! The complete invariant check of a [`Mesh`].
//!
//! `validate()` checks, for every live element: array lengths and live counts; twin / next /
//! prev consistency; that consecutive halfedges share their vertex and face; faces are cycles of
//! exactly three halfedges over three distinct vertices; every vertex's outgoing halfedge starts
//! at it, is a boundary halfedge when the vertex is on the boundary, and reaches the whole
//! one-ring; every vertex is manifold (at most one boundary gap); no edge without a face; no
//! doubled edge; no dangling handle into a deleted or missing element; attribute columns as long
//! as their element arrays. It returns the first violation, naming the element.
//!
//! ```
//! use meshcore::Mesh;
//! let m = Mesh::from_triangles(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).unwrap();
//! m.validate().unwrap();
//! ```

use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;

/// The first invariant violation `validate()` found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValidationError {
    /// Two per-element arrays disagree in length.
    #[error("array {what} has length {got}, expected {expected}")]
    LengthMismatch {
        /// The array.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A stored live count differs from the counted one.
    #[error("live {what} count is {stored} but {counted} are live")]
    CountMismatch {
        /// The element kind.
        what: &'static str,
        /// Stored count.
        stored: usize,
        /// Counted.
        counted: usize,
    },
    /// A live element refers to a missing or deleted element.
    #[error("{element}: {field} refers to a missing or deleted element")]
    DanglingHandle {
        /// The referring element, e.g. `h12`.
        element: String,
        /// The field, e.g. `next`.
        field: &'static str,
    },
    /// `prev(next(h)) != h` or `next(prev(h)) != h`.
    #[error("{0}: next and prev are not inverse")]
    NextPrevMismatch(HalfedgeId),
    /// `next(h)` does not start where `h` ends.
    #[error("{0}: next does not start at this halfedge's target")]
    Discontinuous(HalfedgeId),
    /// `h` and `next(h)` have different faces.
    #[error("{0}: next lies in another face")]
    FaceMismatch(HalfedgeId),
    /// A halfedge starts and ends at the same vertex.
    #[error("{0}: starts and ends at the same vertex")]
    SelfLoop(HalfedgeId),
    /// An edge has no face on either side.
    #[error("{0}: has no face on either side")]
    EdgeWithoutFace(EdgeId),
    /// A face's halfedge does not belong to it.
    #[error("{0}: its halfedge belongs to another face")]
    FaceHalfedgeMismatch(FaceId),
    /// A face cycle is not a triangle.
    #[error("{face}: cycle has {len} halfedges, expected 3")]
    NotTriangle {
        /// The face.
        face: FaceId,
        /// The cycle length found (capped).
        len: usize,
    },
    /// A face uses a vertex twice.
    #[error("{0}: repeats a vertex")]
    FaceRepeatsVertex(FaceId),
    /// A vertex's outgoing halfedge does not start at it.
    #[error("{0}: outgoing halfedge does not start at it")]
    OutgoingMismatch(VertexId),
    /// A vertex has edges but is marked isolated, or the reverse.
    #[error("{0}: isolated flag disagrees with its incident edges")]
    IsolationMismatch(VertexId),
    /// A boundary vertex's outgoing halfedge is not a boundary halfedge.
    #[error("{0}: on the boundary but its outgoing halfedge is interior")]
    BoundaryHalfedgeNotChosen(VertexId),
    /// Circulating around a vertex does not reach all its outgoing halfedges.
    #[error("{vertex}: circulation reaches {reached} of {total} outgoing halfedges")]
    OneRingUnreachable {
        /// The vertex.
        vertex: VertexId,
        /// Reached by circulation.
        reached: usize,
        /// Outgoing halfedges in total.
        total: usize,
    },
    /// A vertex has more than one boundary gap.
    #[error("{0}: more than one boundary gap (non-manifold vertex)")]
    NonManifoldVertex(VertexId),
    /// Two edges join the same pair of vertices.
    #[error("two edges join {0} and {1}")]
    DoubledEdge(VertexId, VertexId),
    /// An attribute column has the wrong length.
    #[error("{kind} attribute {name:?} has {got} values, expected {expected}")]
    AttributeLength {
        /// The element kind.
        kind: &'static str,
        /// The column.
        name: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
}

impl Mesh {
    /// Checks every structural invariant; see the [module docs](crate::validate).
    pub fn validate(&self) -> Result<(), ValidationError> {
        self.check_lengths()?;
        self.check_counts()?;
        self.check_halfedges()?;
        self.check_faces()?;
        self.check_vertices()?;
        Ok(())
    }

    fn check_lengths(&self) -> Result<(), ValidationError> {
        let len = |what, expected, got| {
            if expected == got {
                Ok(())
            } else {
                Err(ValidationError::LengthMismatch {
                    what,
                    expected,
                    got,
                })
            }
        };
        let nh = self.he_to.len();
        len("halfedge.to", 2 * self.e_deleted.len(), nh)?;
        len("halfedge.next", nh, self.he_next.len())?;
        len("halfedge.prev", nh, self.he_prev.len())?;
        len("halfedge.face", nh, self.he_face.len())?;
        let nv = self.positions.len();
        len("vertex.outgoing", nv, self.v_out.len())?;
        len("vertex.deleted", nv, self.v_deleted.len())?;
        len("face.deleted", self.f_halfedge.len(), self.f_deleted.len())?;
        for (kind, attrs, expected) in [
            ("vertex", &self.vertex_attrs, nv),
            ("face", &self.face_attrs, self.f_halfedge.len()),
            ("corner", &self.corner_attrs, nh),
        ] {
            if attrs.len() != expected {
                return Err(ValidationError::AttributeLength {
                    kind,
                    name: "<registry>".into(),
                    expected,
                    got: attrs.len(),
                });
            }
            if let Err((name, got)) = attrs.check_lengths() {
                return Err(ValidationError::AttributeLength {
                    kind,
                    name,
                    expected,
                    got,
                });
            }
        }
        Ok(())
    }

    fn check_counts(&self) -> Result<(), ValidationError> {
        let count = |what, stored: usize, deleted: &[bool]| {
            let counted = deleted.iter().filter(|d| !**d).count();
            if counted == stored {
                Ok(())
            } else {
                Err(ValidationError::CountMismatch {
                    what,
                    stored,
                    counted,
                })
            }
        };
        count("vertex", self.live_vertices, &self.v_deleted)?;
        count("edge", self.live_edges, &self.e_deleted)?;
        count("face", self.live_faces, &self.f_deleted)
    }

    fn check_halfedges(&self) -> Result<(), ValidationError> {
        let dangling = |h: HalfedgeId, field| ValidationError::DanglingHandle {
            element: h.to_string(),
            field,
        };
        for e in self.edges() {
            let h0 = e.halfedge(0);
            if self.is_boundary_halfedge(h0) && self.is_boundary_halfedge(h0.twin()) {
                return Err(ValidationError::EdgeWithoutFace(e));
            }
        }
        for h in self.halfedges() {
            let n = self.he_next[h.index()];
            let p = self.he_prev[h.index()];
            if !self.is_valid_halfedge(n) {
                return Err(dangling(h, "next"));
            }
            if !self.is_valid_halfedge(p) {
                return Err(dangling(h, "prev"));
            }
            if !self.is_valid_vertex(self.he_to[h.index()]) {
                return Err(dangling(h, "to"));
            }
            let f = self.he_face[h.index()];
            if f.is_valid() && !self.is_valid_face(f) {
                return Err(dangling(h, "face"));
            }
            if self.he_prev[n.index()] != h || self.he_next[p.index()] != h {
                return Err(ValidationError::NextPrevMismatch(h));
            }
            if self.from_vertex(n) != self.to_vertex(h) {
                return Err(ValidationError::Discontinuous(h));
            }
            if self.he_face[n.index()] != f {
                return Err(ValidationError::FaceMismatch(h));
            }
            if self.from_vertex(h) == self.to_vertex(h) {
                return Err(ValidationError::SelfLoop(h));
            }
        }
        Ok(())
    }

    fn check_faces(&self) -> Result<(), ValidationError> {
        for f in self.faces() {
            let h = self.f_halfedge[f.index()];
            if !self.is_valid_halfedge(h) {
                return Err(ValidationError::DanglingHandle {
                    element: f.to_string(),
                    field: "halfedge",
                });
            }
            if self.he_face[h.index()] != f {
                return Err(ValidationError::FaceHalfedgeMismatch(f));
            }
            let len = self.loop_halfedges(h).take(4).count();
            if len != 3 {
                return Err(ValidationError::NotTriangle { face: f, len });
            }
            let [a, b, c] = self.face_vertices(f);
            if a == b || b == c || a == c {
                return Err(ValidationError::FaceRepeatsVertex(f));
            }
        }
        Ok(())
    }

    fn check_vertices(&self) -> Result<(), ValidationError> {
        // Outgoing halfedges and boundary gaps per vertex, counted from the halfedges.
        let nv = self.vertex_capacity();
        let mut total = vec![0u32; nv];
        let mut gaps = vec![0u32; nv];
        for h in self.halfedges() {
            let v = self.from_vertex(h).index();
            total[v] += 1;
            if self.is_boundary_halfedge(h) {
                gaps[v] += 1;
            }
        }
        let mut seen: Vec<VertexId> = Vec::new();
        for v in self.vertices() {
            let out = self.v_out[v.index()];
            let t = total[v.index()] as usize;
            if !out.is_valid() {
                if t != 0 {
                    return Err(ValidationError::IsolationMismatch(v));
                }
                continue;
            }
            if !self.is_valid_halfedge(out) {
                return Err(ValidationError::DanglingHandle {
                    element: v.to_string(),
                    field: "outgoing",
                });
            }
            if self.from_vertex(out) != v {
                return Err(ValidationError::OutgoingMismatch(v));
            }
            if gaps[v.index()] > 1 {
                return Err(ValidationError::NonManifoldVertex(v));
            }
            if gaps[v.index()] == 1 && !self.is_boundary_halfedge(out) {
                return Err(ValidationError::BoundaryHalfedgeNotChosen(v));
            }
            seen.clear();
            let mut reached = 0;
            for h in self.outgoing_halfedges(v).take(t + 1) {
                if self.from_vertex(h) != v {
                    return Err(ValidationError::OutgoingMismatch(v));
                }
                reached += 1;
                let w = self.to_vertex(h);
                if seen.contains(&w) {
                    return Err(ValidationError::DoubledEdge(v.min(w), v.max(w)));
                }
                seen.push(w);
            }
            if reached != t {
                return Err(ValidationError::OneRingUnreachable {
                    vertex: v,
                    reached,
                    total: t,
                });
            }
        }
        Ok(())
    }
}
