//! The typed error of the operators.

/// An error of an operator; each variant names the offending element.
///
/// ```
/// use meshcore::arrays::ArrayError;
/// use meshcore::ops::{uniform_laplacian, OpsError};
/// let err = uniform_laplacian(2, &[[0, 1, 5]]).unwrap_err();
/// assert_eq!(
///     err,
///     OpsError::Array(ArrayError::IndexOutOfRange { face: 0, corner: 2, vertex: 5, n_vertices: 2 })
/// );
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OpsError {
    /// The arrays fail the [raw-array checks](crate::arrays): too many elements, a
    /// coordinate outside the supported range, or a face index that names no vertex.
    #[error(transparent)]
    Array(#[from] crate::arrays::ArrayError),
    /// An array does not have the length the operator needs.
    #[error("{what}: expected length {expected}, got {got}")]
    Shape {
        /// Which array.
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A parameter is out of its domain (e.g. a negative step or a NaN tolerance).
    #[error("invalid parameter {name}: {reason}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// A linear system has a non-positive diagonal entry at this row, so it is not SPD.
    #[error("system matrix is not positive definite: diagonal entry of row {row} is {value}")]
    NotPositiveDefinite {
        /// The row.
        row: usize,
        /// The diagonal value found.
        value: f64,
    },
}

impl From<crate::range::CoordinateError> for OpsError {
    fn from(e: crate::range::CoordinateError) -> Self {
        OpsError::Array(e.into())
    }
}
