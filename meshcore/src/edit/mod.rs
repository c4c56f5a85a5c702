//! Local edits: [`Mesh::split_edge`](crate::Mesh::split_edge),
//! [`Mesh::flip_edge`](crate::Mesh::flip_edge), [`Mesh::collapse_edge`](crate::Mesh::collapse_edge),
//! [`Mesh::delete_face`](crate::Mesh::delete_face), and [`Mesh::compact`](crate::Mesh::compact)
//! (or [`Mesh::compact_by_moving`](crate::Mesh::compact_by_moving)).
//!
//! Every edit checks its preconditions first and returns an [`EditError`] without touching the
//! mesh when they fail, so a mesh that passed `validate()` still passes it after any sequence of
//! edits. Attributes follow each edit by their column's [`AttributeRule`](crate::AttributeRule).

mod collapse;
mod compact;
mod delete;
mod flip;
mod split;

pub use compact::{CompactionMaps, SlotMoves};

use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};

/// Why an edit was not carried out. The mesh is unchanged.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EditError {
    /// The edge handle is out of range or deleted.
    #[error("{0} is not a live edge")]
    InvalidEdge(EdgeId),
    /// The halfedge handle is out of range or deleted.
    #[error("{0} is not a live halfedge")]
    InvalidHalfedge(HalfedgeId),
    /// The face handle is out of range or deleted.
    #[error("{0} is not a live face")]
    InvalidFace(FaceId),
    /// A parameter is outside its range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// The edit would break an invariant of the mesh.
    #[error("not allowed: {0}")]
    NotAllowed(NotAllowed),
}

/// The invariant an edit would have broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum NotAllowed {
    /// Flipping a boundary edge.
    #[error("a boundary edge cannot be flipped")]
    BoundaryEdge,
    /// The flipped edge would join two vertices that are already joined.
    #[error("the flipped edge {0}-{1} exists already")]
    EdgeExists(VertexId, VertexId),
    /// The two faces of the edge have the same opposite vertex.
    #[error("the faces of the edge share their opposite vertex")]
    DegenerateNeighborhood,
    /// A collapse that violates the link condition (it would pinch the surface or double a
    /// triangle, as on a tetrahedron).
    #[error("the link condition fails: the collapse would make the surface non-manifold")]
    LinkCondition,
    /// A collapse joining two boundary vertices through an interior edge.
    #[error("the edge joins two boundary vertices but is not itself on the boundary")]
    BoundaryBridge,
    /// A collapse that would leave an edge without faces.
    #[error("the collapse would leave an edge without faces")]
    DanglingEdge,
    /// Deleting the face would give a vertex two boundary gaps.
    #[error("deleting the face would make {0} a non-manifold (bowtie) vertex")]
    BowtieVertex(VertexId),
}

impl From<NotAllowed> for EditError {
    fn from(n: NotAllowed) -> Self {
        EditError::NotAllowed(n)
    }
}
