//! Per-face geometry: edge lengths, double areas, face areas and internal angles.
//!
//! Per-face triples are ordered by the edge opposite each corner: entry `k` of face `[a, b, c]`
//! belongs to the edge opposite corner `k`, i.e. `[b, c]`, `[c, a]`, `[a, b]` (libigl's order).

use super::error::OpsError;
use crate::arrays::check_arrays;
use crate::vector::{area_vector, norm, sub};
use rayon::prelude::*;

#[inline]
pub(crate) fn corners(positions: &[[f64; 3]], f: [u32; 3]) -> [[f64; 3]; 3] {
    [
        positions[f[0] as usize],
        positions[f[1] as usize],
        positions[f[2] as usize],
    ]
}

/// Squared edge lengths of one triangle, opposite each corner.
#[inline]
pub(crate) fn squared_lengths(p: [[f64; 3]; 3]) -> [f64; 3] {
    let sq = |a: [f64; 3], b: [f64; 3]| {
        let d = sub(a, b);
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    };
    [sq(p[1], p[2]), sq(p[2], p[0]), sq(p[0], p[1])]
}

/// Twice the area of a triangle from its three edge lengths, by Kahan's stable form of Heron's
/// formula; lengths that violate the triangle inequality (or NaN) give 0.
///
/// ```
/// use meshcore::ops::geometry::double_area_from_lengths;
/// assert!((double_area_from_lengths([3.0, 4.0, 5.0]) - 12.0).abs() < 1e-12);
/// assert_eq!(double_area_from_lengths([1.0, 1.0, 3.0]), 0.0);
/// ```
#[inline]
pub fn double_area_from_lengths(l: [f64; 3]) -> f64 {
    let mut s = l;
    // Sort descending: s[0] >= s[1] >= s[2].
    if s[0] < s[1] {
        s.swap(0, 1);
    }
    if s[1] < s[2] {
        s.swap(1, 2);
    }
    if s[0] < s[1] {
        s.swap(0, 1);
    }
    let arg = (s[0] + (s[1] + s[2]))
        * (s[2] - (s[0] - s[1]))
        * (s[2] + (s[0] - s[1]))
        * (s[0] + (s[1] - s[2]));
    let d = 0.5 * arg.sqrt();
    if d.is_nan() {
        0.0
    } else {
        d
    }
}

/// Edge lengths per face, opposite each corner (libigl `edge_lengths`).
///
/// ```
/// let l = meshcore::ops::edge_lengths(&[[0.0; 3], [3.0, 0.0, 0.0], [0.0, 4.0, 0.0]], &[[0, 1, 2]]).unwrap();
/// assert_eq!(l[0], [5.0, 4.0, 3.0]);
/// ```
pub fn edge_lengths(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Vec<[f64; 3]>, OpsError> {
    check_arrays(positions, faces)?;
    Ok(faces
        .par_iter()
        .map(|&f| squared_lengths(corners(positions, f)).map(f64::sqrt))
        .collect())
}

/// Twice the area of every face, as the norm of the cross product (libigl `doublearea`).
///
/// ```
/// let a = meshcore::ops::double_areas(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).unwrap();
/// assert_eq!(a, vec![1.0]);
/// ```
pub fn double_areas(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Vec<f64>, OpsError> {
    check_arrays(positions, faces)?;
    Ok(faces
        .par_iter()
        .map(|&f| {
            let p = corners(positions, f);
            norm(area_vector(p))
        })
        .collect())
}

/// The area of every face.
///
/// ```
/// let a = meshcore::ops::face_areas(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).unwrap();
/// assert_eq!(a, vec![0.5]);
/// ```
pub fn face_areas(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Vec<f64>, OpsError> {
    Ok(double_areas(positions, faces)?
        .into_iter()
        .map(|a| 0.5 * a)
        .collect())
}

/// The internal angle at each corner from squared edge lengths (law of cosines, the cosine
/// clamped to `[-1, 1]`); a corner with a zero-length adjacent edge gets angle 0, never NaN.
#[inline]
pub(crate) fn angles_from_squared(l2: [f64; 3]) -> [f64; 3] {
    let corner = |x2: f64, y2: f64, z2: f64| {
        let denom = 2.0 * (x2 * y2).sqrt();
        let c = (x2 + y2 - z2) / denom;
        if c.is_nan() {
            // Zero-length adjacent edge: the angle is undefined; report it as 0.
            0.0
        } else {
            c.clamp(-1.0, 1.0).acos()
        }
    };
    [
        corner(l2[1], l2[2], l2[0]),
        corner(l2[2], l2[0], l2[1]),
        corner(l2[0], l2[1], l2[2]),
    ]
}

/// The internal angle (radians) at each corner of every face (libigl `internal_angles`).
///
/// Corners whose adjacent edges have zero length get angle 0, never NaN.
///
/// ```
/// let a = meshcore::ops::internal_angles(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).unwrap();
/// assert!((a[0][0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// assert!((a[0][1] - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
/// ```
pub fn internal_angles(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
) -> Result<Vec<[f64; 3]>, OpsError> {
    check_arrays(positions, faces)?;
    Ok(faces
        .par_iter()
        .map(|&f| angles_from_squared(squared_lengths(corners(positions, f))))
        .collect())
}
