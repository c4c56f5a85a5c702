//! The checks every entry point runs on raw position and face arrays, and their one error.
//!
//! An entry point that takes `positions: &[[f64; 3]]` and `faces: &[[u32; 3]]` (the half-edge
//! build, the BVH, the differential operators, the rasterizer; the imports for the counts)
//! accepts them when
//! - there are at most [`MAX_VERTICES`] vertices and [`MAX_FACES`] faces, so every vertex,
//!   face and halfedge has a `u32` handle below `u32::MAX` (which means "none");
//! - every coordinate is in the [supported range](crate::range);
//! - every face index names a vertex.
//!
//! [`check_arrays`] runs the three in this order and reports the first failure as an
//! [`ArrayError`], which each entry point's error enum wraps in its `Array` variant.
//!
//! ```
//! use meshcore::arrays::{check_arrays, ArrayError};
//! let p = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
//! assert!(check_arrays(&p, &[[0, 1, 2]]).is_ok());
//! assert_eq!(
//!     check_arrays(&p, &[[0, 1, 2], [2, 1, 7]]),
//!     Err(ArrayError::IndexOutOfRange { face: 1, corner: 2, vertex: 7, n_vertices: 3 })
//! );
//! ```

use crate::range::CoordinateError;

/// The most vertices an entry point accepts: handles are `u32`, and `u32::MAX` means "none".
pub const MAX_VERTICES: usize = u32::MAX as usize - 1;

/// The most faces an entry point accepts: their 3 halfedges each plus up to as many boundary
/// halfedges must have `u32` handles below `u32::MAX`.
pub const MAX_FACES: usize = (u32::MAX as usize - 1) / 6;

/// The kind of element an array holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    /// Vertices (positions).
    Vertices,
    /// Faces (triangles).
    Faces,
}

impl std::fmt::Display for Element {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Element::Vertices => "vertices",
            Element::Faces => "faces",
        })
    }
}

/// Raw arrays no entry point accepts; each variant names the offending element.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArrayError {
    /// More elements than `u32` handles can name.
    #[error("too many {what}: {count} (at most {limit} are supported)")]
    TooMany {
        /// Which element kind.
        what: Element,
        /// How many were given.
        count: usize,
        /// The most supported ([`MAX_VERTICES`] or [`MAX_FACES`]).
        limit: usize,
    },
    /// A vertex coordinate is NaN, infinite or outside the [supported range](crate::range).
    #[error(transparent)]
    Coordinate(#[from] CoordinateError),
    /// A face index does not name a vertex.
    #[error(
        "face {face} corner {corner} refers to vertex {vertex}, but there are {n_vertices} vertices"
    )]
    IndexOutOfRange {
        /// The face.
        face: usize,
        /// The corner (0, 1, 2).
        corner: u8,
        /// The index it holds.
        vertex: u32,
        /// The number of vertices.
        n_vertices: usize,
    },
}

/// Checks the element counts against [`MAX_VERTICES`] and [`MAX_FACES`].
///
/// ```
/// use meshcore::arrays::{check_counts, ArrayError, Element, MAX_FACES};
/// assert!(check_counts(3, 1).is_ok());
/// assert_eq!(
///     check_counts(3, MAX_FACES + 1),
///     Err(ArrayError::TooMany { what: Element::Faces, count: MAX_FACES + 1, limit: MAX_FACES })
/// );
/// ```
pub fn check_counts(n_vertices: usize, n_faces: usize) -> Result<(), ArrayError> {
    for (what, count, limit) in [
        (Element::Vertices, n_vertices, MAX_VERTICES),
        (Element::Faces, n_faces, MAX_FACES),
    ] {
        if count > limit {
            return Err(ArrayError::TooMany { what, count, limit });
        }
    }
    Ok(())
}

/// Checks the counts and that every face index is below `n_vertices`; the error names the
/// first offending face corner.
///
/// ```
/// use meshcore::arrays::check_faces;
/// assert!(check_faces(3, &[[0, 1, 2]]).is_ok());
/// assert!(check_faces(2, &[[0, 1, 2]]).is_err());
/// ```
pub fn check_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Result<(), ArrayError> {
    check_counts(n_vertices, faces.len())?;
    check_indices(n_vertices, faces)
}

/// The first face corner whose index is not below `n_vertices`.
fn check_indices(n_vertices: usize, faces: &[[u32; 3]]) -> Result<(), ArrayError> {
    for (face, t) in faces.iter().enumerate() {
        for (corner, &vertex) in t.iter().enumerate() {
            if vertex as usize >= n_vertices {
                return Err(ArrayError::IndexOutOfRange {
                    face,
                    corner: corner as u8,
                    vertex,
                    n_vertices,
                });
            }
        }
    }
    Ok(())
}

/// Checks the counts, every coordinate and every face index, in this order.
///
/// ```
/// use meshcore::arrays::{check_arrays, ArrayError};
/// use meshcore::range::CoordinateError;
/// assert_eq!(
///     check_arrays(&[[0.0; 3], [f64::NAN; 3]], &[[0, 1, 5]]),
///     Err(ArrayError::Coordinate(CoordinateError::NonFinite { vertex: 1 }))
/// );
/// ```
pub fn check_arrays(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<(), ArrayError> {
    check_counts(positions.len(), faces.len())?;
    crate::range::check_coordinates(positions)?;
    check_indices(positions.len(), faces)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limits_leave_u32_max_free_for_every_handle() {
        assert!(MAX_VERTICES < u32::MAX as usize);
        // 3 interior plus at most 3 boundary halfedges per face.
        assert!(6 * MAX_FACES < u32::MAX as usize);
        assert_eq!(
            check_counts(MAX_VERTICES + 1, 0),
            Err(ArrayError::TooMany {
                what: Element::Vertices,
                count: MAX_VERTICES + 1,
                limit: MAX_VERTICES
            })
        );
        assert!(check_counts(MAX_VERTICES, MAX_FACES).is_ok());
    }

    #[test]
    fn the_first_bad_corner_is_named() {
        let err = check_faces(4, &[[0, 1, 2], [3, 9, 8]]).unwrap_err();
        assert_eq!(
            err,
            ArrayError::IndexOutOfRange {
                face: 1,
                corner: 1,
                vertex: 9,
                n_vertices: 4
            }
        );
        assert_eq!(
            err.to_string(),
            "face 1 corner 1 refers to vertex 9, but there are 4 vertices"
        );
    }

    #[test]
    fn coordinates_are_checked_before_indices() {
        let e = check_arrays(&[[0.0, 2e30, 0.0]], &[[0, 0, 4]]).unwrap_err();
        assert_eq!(
            e,
            ArrayError::Coordinate(CoordinateError::OutOfRange {
                vertex: 0,
                value: 2e30
            })
        );
    }
}
