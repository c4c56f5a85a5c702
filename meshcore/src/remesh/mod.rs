//! Remeshing with exact provenance. Every remesher takes a `&Mesh` and returns a new mesh with
//! the sparse matrix `P` (`V_out = P V_in`) and a face provenance:
//! - [`correct`]: the paper's topology correction ([`correct_topology`]): split edges longer
//!   than eps, fix orientation, repair or remove folded and tiny faces.
//! - [`isotropic`]: isotropic remeshing to a target edge length, uniform or adaptive.
//! - [`continuous`]: one step of continuous remeshing, for use inside an optimisation loop.
//! - [`seams`]: UV seams and charts, kept by every remesher through corner provenance.
//! - [`budget`]: the output estimate and the resolution floor checked before any work.

// Modules: one line each, in alphabetical order.
pub mod budget;
pub mod continuous;
pub mod correct;
mod hole_fill;
pub mod isotropic;
mod orient;
pub(crate) mod provenance;
mod rebuild;
pub mod seams;

// Re-exports: one line each.
pub use budget::DEFAULT_MAX_FACES;
pub(crate) use budget::{estimated_faces, memory_text};
pub use correct::{
    correct_topology, Correction, CorrectionError, CorrectionParams, CorrectionReport,
};
pub use isotropic::{
    isotropic_remesh, isotropic_remesh_with_progress, IsotropicError, IsotropicParams,
    IsotropicProgress, IsotropicRemesh,
};
