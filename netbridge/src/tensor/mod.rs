//! Reading and writing tensors: `.npy`, `.npz` (including scipy's `save_npz` CSR layout) and
//! `.safetensors`; [`read_tensors`] reads any of them as named arrays ([`Tensors`]).
//!
//! An [`Array`] is a dtype, a shape and the little-endian bytes of its elements in C (row-major)
//! order, stored 8-byte aligned, so [`Array::as_slice`] borrows them as a typed slice; the
//! arrays of one `.npy` or `.safetensors` file share the buffer the file was read into. Element
//! types: bool, the integers, f16, bf16 (safetensors only: numpy has no bfloat16), f32, f64 and
//! numpy strings; widening any float type to `f64` is exact. Files in Fortran order are
//! transposed to C order on reading, big-endian files are byte-swapped; every size a file
//! declares is checked against the bytes actually present before anything of that size is
//! allocated.
//!
//! ```
//! use netbridge::tensor::{read_npy_bytes, write_npy_bytes, Array};
//! let a = Array::from_vec(&[2, 2], vec![1.0f64, 2.0, 3.0, 4.0]).unwrap();
//! let bytes = write_npy_bytes(&a, "a.npy").unwrap();
//! let b = read_npy_bytes(&bytes, "a.npy").unwrap();
//! assert_eq!(b.to_vec::<f64>().unwrap(), vec![1.0, 2.0, 3.0, 4.0]);
//! ```

mod array;
mod bytes;
mod file;
mod npy;
mod npz;
mod safetensors;
mod sparse;
mod tensors;

/// The sparse-matrix crate of [`read_csr_npz`] / [`write_csr_npz`], re-exported.
pub use sprs;

pub use array::{bf16, f16, Array, DType, Element};
pub use file::{read_tensors, write_tensors, TensorFormat};
pub use npy::{
    npy_header, read_npy, read_npy_bytes, read_npy_from, write_npy, write_npy_bytes, write_npy_to,
};
pub use npz::{
    read_npz, read_npz_bytes, read_npz_from, write_npz, write_npz_bytes, write_npz_to, Compression,
};
pub use safetensors::{
    read_safetensors, read_safetensors_bytes, write_safetensors, write_safetensors_bytes,
};
pub use sparse::{csr_to_npz, npz_to_csr, read_csr_npz, write_csr_npz, write_csr_npz_to};
pub use tensors::Tensors;

/// An error reading, writing or converting a tensor. `name` is the file, or `file:key` for an
/// entry of an archive.
#[derive(Debug, thiserror::Error)]
pub enum TensorError {
    /// The file could not be read or written.
    #[error("{name}: {source}")]
    Io {
        /// The file or entry.
        name: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The bytes are not a valid file of the expected format; `reason` says what is wrong.
    #[error("{name}: {reason}")]
    Format {
        /// The file or entry.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The dtype descriptor is not one this reader supports (structured, object, ...).
    #[error("{name}: unsupported dtype {descr:?}")]
    UnsupportedDtype {
        /// The file or entry.
        name: String,
        /// The numpy dtype descriptor as written in the file.
        descr: String,
    },
    /// The data has fewer (or more) bytes than the header declares.
    #[error("{name}: header declares {expected} data bytes but {actual} are present")]
    SizeMismatch {
        /// The file or entry.
        name: String,
        /// Bytes the header declares.
        expected: u64,
        /// Bytes actually present.
        actual: u64,
    },
    /// A key an archive must contain is missing.
    #[error("{name}: missing key {key:?}")]
    MissingKey {
        /// The archive.
        name: String,
        /// The missing key.
        key: String,
    },
    /// None of the wanted keys is present and the file has more than one entry to choose from.
    #[error("{name}: no entry {wanted}, and the entries ({keys}) leave the choice open")]
    NoEntry {
        /// The file.
        name: String,
        /// The keys looked for.
        wanted: String,
        /// The keys present, comma-separated.
        keys: String,
    },
    /// An array has a dtype or shape other than the one asked for.
    #[error("{name}: expected {expected}, found {found}")]
    WrongType {
        /// The file, entry or array.
        name: String,
        /// What was expected.
        expected: String,
        /// What was found.
        found: String,
    },
    /// An element's value cannot be converted (negative index, out of range, ...).
    #[error("{name}: element {index}: {reason}")]
    BadValue {
        /// The file, entry or array.
        name: String,
        /// Flat index of the offending element.
        index: usize,
        /// What is wrong.
        reason: String,
    },
}

impl TensorError {
    pub(crate) fn format(name: &str, reason: impl Into<String>) -> Self {
        TensorError::Format {
            name: name.to_string(),
            reason: reason.into(),
        }
    }

    /// Opens `path` for reading (`name` in errors); a directory is refused by name instead of
    /// failing later with the operating system's "invalid argument".
    pub(crate) fn open(path: &std::path::Path, name: &str) -> Result<std::fs::File, Self> {
        if path.is_dir() {
            return Err(TensorError::format(
                name,
                "is a directory, not a tensor file",
            ));
        }
        std::fs::File::open(path).map_err(|e| TensorError::io(name, e))
    }

    pub(crate) fn io(name: &str, source: std::io::Error) -> Self {
        TensorError::Io {
            name: name.to_string(),
            source,
        }
    }

    /// The same error with its name replaced (used to give an archive entry its `file:key` name).
    pub fn renamed(self, new_name: &str) -> Self {
        let n = new_name.to_string();
        match self {
            TensorError::Io { source, .. } => TensorError::Io { name: n, source },
            TensorError::Format { reason, .. } => TensorError::Format { name: n, reason },
            TensorError::UnsupportedDtype { descr, .. } => {
                TensorError::UnsupportedDtype { name: n, descr }
            }
            TensorError::SizeMismatch {
                expected, actual, ..
            } => TensorError::SizeMismatch {
                name: n,
                expected,
                actual,
            },
            TensorError::MissingKey { key, .. } => TensorError::MissingKey { name: n, key },
            TensorError::NoEntry { wanted, keys, .. } => TensorError::NoEntry {
                name: n,
                wanted,
                keys,
            },
            TensorError::WrongType {
                expected, found, ..
            } => TensorError::WrongType {
                name: n,
                expected,
                found,
            },
            TensorError::BadValue { index, reason, .. } => TensorError::BadValue {
                name: n,
                index,
                reason,
            },
        }
    }
}
