//! The typed error of the operators and the input checks every entry point runs first.

/// An error of an operator; each variant names the offending element.
///
/// ```
/// use meshcore::ops::{uniform_laplacian, OpsError};
/// let err = uniform_laplacian(2, &[[0, 1, 5]]).unwrap_err();
/// assert_eq!(err, OpsError::IndexOutOfRange { face: 0, vertex: 5, n_vertices: 2 });
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OpsError {
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {vertex}, but there are only {n_vertices} vertices")]
    IndexOutOfRange {
        /// The face.
        face: usize,
        /// The vertex index it holds.
        vertex: u32,
        /// The number of vertices.
        n_vertices: usize,
    },
    /// A vertex coordinate is NaN, infinite or outside the [supported range](crate::range).
    #[error(transparent)]
    Coordinate(#[from] crate::range::CoordinateError),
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
    /// More than `u32::MAX` vertices or faces, which the indices cannot address.
    #[error("too many elements: {0}")]
    TooLarge(usize),
}

/// Checks that every face index is below `n_vertices`.
///
/// ```
/// use meshcore::ops::error::check_faces;
/// assert!(check_faces(3, &[[0, 1, 2]]).is_ok());
/// assert!(check_faces(2, &[[0, 1, 2]]).is_err());
/// ```
pub fn check_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Result<(), OpsError> {
    if n_vertices > u32::MAX as usize {
        return Err(OpsError::TooLarge(n_vertices));
    }
    if faces.len() > u32::MAX as usize {
        return Err(OpsError::TooLarge(faces.len()));
    }
    for (fi, f) in faces.iter().enumerate() {
        for &v in f {
            if v as usize >= n_vertices {
                return Err(OpsError::IndexOutOfRange {
                    face: fi,
                    vertex: v,
                    n_vertices,
                });
            }
        }
    }
    Ok(())
}

/// Checks that every coordinate is in the [supported range](crate::range) and every face index
/// is in range.
///
/// ```
/// use meshcore::ops::error::check_mesh;
/// assert!(check_mesh(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).is_ok());
/// assert!(check_mesh(&[[f64::NAN; 3]], &[]).is_err());
/// ```
pub fn check_mesh(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<(), OpsError> {
    crate::range::check_coordinates(positions)?;
    check_faces(positions.len(), faces)
}
