//! # netbridge
//!
//! Tensors in and out (npy, npz in scipy's sparse layout too), model files, glTF export of an
//! animatable avatar ([`avatar`]), and the `meshlam` command line. Each subcommand lives in its
//! own module under [`cli`].
#![deny(unsafe_code)]

pub mod avatar;
pub mod cli;
pub mod model_io;
pub mod tensor;
