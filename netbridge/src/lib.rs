//! # netbridge
//!
//! The bridge between the engine (meshcore, rig) and the files and front ends around it:
//! tensors in and out ([`tensor`]: npy, npz in scipy's sparse layout too, safetensors), model
//! files ([`model_io`]), camera files ([`camera`]), PNG / JPEG images ([`image_io`]), glTF
//! export of an animatable avatar ([`avatar`]), and [`pipeline`], the array- and file-level
//! operations the `meshlam` binary and the `meshlam` Python package share.
#![deny(unsafe_code)]

pub mod avatar;
pub mod camera;
pub mod image_io;
pub mod model_io;
pub mod pipeline;
pub mod tensor;
