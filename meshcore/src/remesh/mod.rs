//! Remeshing with exact provenance: the paper's topology correction ([`correct_topology`]) and
//! the provenance rows that record where every new vertex came from ([`provenance`]).

pub mod correct;
pub mod provenance;

pub use correct::{
    correct_topology, Correction, CorrectionError, CorrectionParams, CorrectionReport,
};
