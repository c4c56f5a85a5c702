//! The 3-vector kernel every module shares: differences, products, norms, the area vector of a
//! triangle and interpolation, on plain `[f64; 3]`.
//!
//! Each function is the textbook formula evaluated in a fixed order, so results are
//! bit-for-bit the same wherever they are used.

/// `a - b`.
#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The dot product.
#[inline]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product `a x b`.
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The squared distance between two points.
#[inline]
pub(crate) fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}

/// The Euclidean norm.
#[inline]
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// `a` scaled to unit length; the zero vector when its norm is zero or not finite.
#[inline]
pub(crate) fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 && n.is_finite() {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [0.0; 3]
    }
}

/// The area vector of triangle `p`: `(p1 - p0) x (p2 - p0)`, normal to it by the right-hand
/// rule on the corner order, of length twice its area.
#[inline]
pub(crate) fn area_vector(p: [[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(p[1], p[0]), sub(p[2], p[0]))
}

/// The midpoint `0.5 (a + b)`.
#[inline]
pub(crate) fn midpoint(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]))
}

/// `(1 - t) a + t b`.
#[inline]
pub(crate) fn lerp(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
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
