//! The element types accepted by the raw-array entry points: coordinates as `f32` or `f64`,
//! face indices as `u32`, `i32` or `i64`.
//!
//! Every index is widened to `i64`, so a negative or too large index is reported as a defect
//! instead of wrapping.
//!
//! ```
//! use meshcore::import::{Coordinate, FaceIndex};
//! assert_eq!((-1i32).to_i64(), -1);
//! assert_eq!(u32::MAX.to_i64(), 4_294_967_295);
//! assert_eq!(0.5f32.to_f64(), 0.5);
//! ```

/// A coordinate type that converts to `f64` exactly.
///
/// ```
/// use meshcore::import::Coordinate;
/// assert_eq!(1.25f32.to_f64(), 1.25f64);
/// ```
pub trait Coordinate: Copy {
    /// The value as `f64` (exact for `f32` and `f64`).
    fn to_f64(self) -> f64;
}

impl Coordinate for f64 {
    fn to_f64(self) -> f64 {
        self
    }
}

impl Coordinate for f32 {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

/// A face index type; negative values are defects, never wrapped.
///
/// ```
/// use meshcore::import::FaceIndex;
/// assert_eq!((-3i64).to_i64(), -3);
/// ```
pub trait FaceIndex: Copy {
    /// The index widened to `i64`.
    fn to_i64(self) -> i64;
}

impl FaceIndex for u32 {
    fn to_i64(self) -> i64 {
        i64::from(self)
    }
}

impl FaceIndex for i32 {
    fn to_i64(self) -> i64 {
        i64::from(self)
    }
}

impl FaceIndex for i64 {
    fn to_i64(self) -> i64 {
        self
    }
}

/// Widens positions to `f64`.
pub(crate) fn widen_positions<C: Coordinate>(positions: &[[C; 3]]) -> Vec<[f64; 3]> {
    positions
        .iter()
        .map(|p| p.map(Coordinate::to_f64))
        .collect()
}

/// Widens faces to `i64` indices.
pub(crate) fn widen_faces<I: FaceIndex>(faces: &[[I; 3]]) -> Vec<[i64; 3]> {
    faces.iter().map(|t| t.map(FaceIndex::to_i64)).collect()
}
