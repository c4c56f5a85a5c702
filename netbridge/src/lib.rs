//! # netbridge
//!
//! Tensors in and out ([`tensor`]: npy, npz in scipy's sparse layout too, safetensors), model
//! files ([`model_io`]), camera files ([`camera`]), PNG / JPEG images ([`image_io`]), glTF
//! export of an animatable avatar ([`avatar`]), and the `meshlam` command line. Each subcommand
//! lives in its own module under [`cli`].
#![deny(unsafe_code)]

pub mod avatar;
pub mod camera;
pub mod cli;
pub mod image_io;
pub mod model_io;
pub mod tensor;
