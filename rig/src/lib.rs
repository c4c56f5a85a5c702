//! # rig
//!
//! A FLAME-compatible head rig: the head model type, safe loading of FLAME files without Python,
//! a built-in procedural head for everyone without a FLAME licence, batched linear blend skinning.
#![forbid(unsafe_code)]
// Index loops over x/y/z and small fixed matrices read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

pub mod dtype;
pub mod flame;
pub mod lbs;
pub mod model;
pub mod pickle;
pub mod procedural;
pub mod synthetic;
