//! Remeshing with exact provenance: the paper's topology correction ([`correct_topology`]) and
//! the provenance rows that record where every new vertex came from ([`provenance`]).

// Modules: one line each, in alphabetical order.
pub mod budget;
pub mod continuous;
pub mod correct;
mod hole_fill;
pub mod isotropic;
mod orient;
pub mod provenance;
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
