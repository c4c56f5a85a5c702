//! The 3-vector kernel every module shares: differences, products, norms, the area vector of a
//! triangle and interpolation, on plain `[f64; 3]`.
//!
//! Each function is the textbook formula evaluated in a fixed order, so results are
//! bit-for-bit the same wherever they are used (no fused multiply-adds, no reordering).
//!
//! ```
//! use meshcore::vector::{area_vector, cross, dot, norm, sub};
//! let p = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]];
//! let n = area_vector(p);
//! assert_eq!(n, cross(sub(p[1], p[0]), sub(p[2], p[0])));
//! assert_eq!(0.5 * norm(n), 3.0); // the triangle's area
//! assert_eq!(dot(n, sub(p[1], p[2])), 0.0);
//! ```

/// `a - b`.
///
/// ```
/// assert_eq!(meshcore::vector::sub([3.0, 2.0, 1.0], [1.0, 1.0, 1.0]), [2.0, 1.0, 0.0]);
/// ```
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The dot product, `a[0] b[0] + a[1] b[1] + a[2] b[2]` summed in that order.
///
/// ```
/// assert_eq!(meshcore::vector::dot([1.0, 2.0, 3.0], [4.0, -5.0, 6.0]), 12.0);
/// ```
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product `a x b`.
///
/// ```
/// use meshcore::vector::cross;
/// assert_eq!(cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
/// ```
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The squared distance between two points.
///
/// ```
/// assert_eq!(meshcore::vector::dist2([1.0, 2.0, 3.0], [1.0, 0.0, 0.0]), 13.0);
/// ```
#[inline]
pub fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}

/// The Euclidean norm, `sqrt(dot(a, a))`.
///
/// ```
/// assert_eq!(meshcore::vector::norm([3.0, 0.0, 4.0]), 5.0);
/// ```
#[inline]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// `a` scaled to unit length; the zero vector when its norm is zero or not finite.
///
/// ```
/// use meshcore::vector::unit;
/// assert_eq!(unit([0.0, 3.0, 4.0]), [0.0, 0.6, 0.8]);
/// assert_eq!(unit([0.0; 3]), [0.0; 3]);
/// assert_eq!(unit([f64::MAX, f64::MAX, 0.0]), [0.0; 3]); // the norm overflows
/// ```
#[inline]
pub fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 && n.is_finite() {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [0.0; 3]
    }
}

/// The area vector of triangle `p`: `(p1 - p0) x (p2 - p0)`, normal to it by the right-hand
/// rule on the corner order, of length twice its area.
///
/// ```
/// let n = meshcore::vector::area_vector([[0.0; 3], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]]);
/// assert_eq!(n, [0.0, 0.0, 6.0]);
/// ```
#[inline]
pub fn area_vector(p: [[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(p[1], p[0]), sub(p[2], p[0]))
}

/// The midpoint `0.5 (a + b)`.
///
/// ```
/// assert_eq!(meshcore::vector::midpoint([0.0; 3], [2.0, 4.0, 8.0]), [1.0, 2.0, 4.0]);
/// ```
#[inline]
pub fn midpoint(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]))
}

/// `(1 - t) a + t b`.
///
/// ```
/// assert_eq!(meshcore::vector::lerp([0.0; 3], [2.0, 4.0, 8.0], 0.25), [0.5, 1.0, 2.0]);
/// ```
#[inline]
pub fn lerp(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [0, 1, 2].map(|k| (1.0 - t) * a[k] + t * b[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_area_vector_is_normal_with_twice_the_area() {
        let n = area_vector([[0.0; 3], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]]);
        assert_eq!(n, [0.0, 0.0, 6.0]);
        assert_eq!(unit(n), [0.0, 0.0, 1.0]);
        assert_eq!(unit([0.0; 3]), [0.0; 3]);
        assert_eq!(unit([f64::MAX, f64::MAX, 0.0]), [0.0; 3]);
        assert_eq!(dist2([1.0, 2.0, 3.0], [1.0, 0.0, 0.0]), 13.0);
        assert_eq!(lerp([0.0; 3], [2.0, 4.0, 8.0], 0.25), [0.5, 1.0, 2.0]);
    }
}
