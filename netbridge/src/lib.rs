//! # netbridge
//!
//! Tensors in and out (npy, npz in scipy's sparse layout too), model files, and the `meshlam`
//! command line. Each subcommand lives in its own module under [`cli`].
#![deny(unsafe_code)]

pub mod cli;
pub mod model_io;
pub mod tensor;
