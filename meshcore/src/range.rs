//! The coordinate range the engine supports.
//!
//! Every geometric entry point (the half-edge build, the imports, the BVH, the differential
//! operators, the topology correction, the remeshers and the rasterizer) accepts positions
//! whose coordinates are finite and at most [`MAX_COORDINATE`] = 2^100 (about 1.27e30) in
//! magnitude, and names the first vertex outside with a [`CoordinateError`]. Inside the range,
//! differences of coordinates and their products of up to eight factors (squared lengths,
//! squared areas, volumes) stay inside `f64`, and bounding boxes inside `f32`. A mesh beyond it
//! is in the wrong unit: scale it before use.
//!
//! Small coordinates need no bound: zero and subnormal values are exact. Only edges shorter
//! than about 1.5e-154 lose precision, because their squared lengths are subnormal.
//!
//! ```
//! use meshcore::range::{check_coordinates, CoordinateError, MAX_COORDINATE};
//! assert!(check_coordinates(&[[0.0, 1e-300, -1e30]]).is_ok());
//! assert_eq!(
//!     check_coordinates(&[[0.0; 3], [0.0, 1e154, 0.0]]),
//!     Err(CoordinateError::OutOfRange { vertex: 1, value: 1e154 })
//! );
//! assert_eq!(check_coordinates(&[[f64::NAN; 3]]), Err(CoordinateError::NonFinite { vertex: 0 }));
//! assert_eq!(MAX_COORDINATE, 2f64.powi(100));
//! ```

/// The largest coordinate magnitude accepted: 2^100, about 1.27e30.
pub const MAX_COORDINATE: f64 = 1_267_650_600_228_229_401_496_703_205_376.0;

/// A vertex whose coordinates are outside the supported range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CoordinateError {
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinite {
        /// The vertex index.
        vertex: usize,
    },
    /// A coordinate is finite but larger in magnitude than [`MAX_COORDINATE`].
    #[error(
        "vertex {vertex} has the coordinate {value:e}, outside the supported range \
         (magnitude at most 2^100, about 1.27e30): scale the mesh"
    )]
    OutOfRange {
        /// The vertex index.
        vertex: usize,
        /// The offending coordinate.
        value: f64,
    },
}

impl CoordinateError {
    /// The vertex the error names.
    ///
    /// ```
    /// use meshcore::range::CoordinateError;
    /// assert_eq!(CoordinateError::NonFinite { vertex: 4 }.vertex(), 4);
    /// ```
    pub fn vertex(&self) -> usize {
        match *self {
            CoordinateError::NonFinite { vertex } | CoordinateError::OutOfRange { vertex, .. } => {
                vertex
            }
        }
    }
}

/// The first coordinate of `p` outside the range, as the error for vertex `vertex`.
///
/// ```
/// use meshcore::range::{check_point, CoordinateError};
/// assert!(check_point(7, [1.0, 2.0, 3.0]).is_ok());
/// assert_eq!(check_point(7, [1.0, -2e31, 3.0]), Err(CoordinateError::OutOfRange { vertex: 7, value: -2e31 }));
/// ```
#[inline]
pub fn check_point(vertex: usize, p: [f64; 3]) -> Result<(), CoordinateError> {
    if p.iter().all(|c| c.abs() <= MAX_COORDINATE) {
        return Ok(());
    }
    if !p.iter().all(|c| c.is_finite()) {
        return Err(CoordinateError::NonFinite { vertex });
    }
    let value = p
        .into_iter()
        .find(|c| c.abs() > MAX_COORDINATE)
        .unwrap_or(f64::INFINITY);
    Err(CoordinateError::OutOfRange { vertex, value })
}

/// Checks every position; the error names the first vertex outside the range.
pub fn check_coordinates(positions: &[[f64; 3]]) -> Result<(), CoordinateError> {
    positions
        .iter()
        .enumerate()
        .try_for_each(|(v, &p)| check_point(v, p))
}

/// [`check_coordinates`] over the positions of a mesh's live vertices.
///
/// ```
/// use meshcore::{range::check_mesh_coordinates, Mesh};
/// let m = Mesh::from_triangles(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).unwrap();
/// assert!(check_mesh_coordinates(&m).is_ok());
/// ```
pub fn check_mesh_coordinates(mesh: &crate::Mesh) -> Result<(), CoordinateError> {
    mesh.vertices()
        .try_for_each(|v| check_point(v.index(), mesh.position(v)))
}
