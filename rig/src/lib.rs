//! # rig
//!
//! A FLAME-compatible head rig: the head model type, safe loading of FLAME files without Python,
//! a built-in procedural head for everyone without a FLAME licence, batched linear blend skinning,
//! part-aware clipping of offsets ([`clip`]), carrying a rig through a remeshing's provenance
//! ([`carry`]), a joint regressor refitted so the skeleton stays put ([`regressor`]) and the
//! refinement loop that ties them to the topology correction ([`rerig`]); for meshes without a
//! provenance, robust skin-weight transfer of every channel ([`transfer`]).
//!
//! The feature `test-support` adds `synthetic`: head models of any size with pseudo-random
//! bases and smooth offset fields, for tests, benchmarks, fuzzing and demo data.
#![forbid(unsafe_code)]
// Index loops over x/y/z and small fixed matrices read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

pub mod carry;
pub mod clip;
pub mod dtype;
pub mod flame;
pub mod lbs;
pub mod model;
pub mod pickle;
pub mod procedural;
pub mod regressor;
pub mod rerig;
#[cfg(feature = "test-support")]
pub mod synthetic;
pub mod transfer;
