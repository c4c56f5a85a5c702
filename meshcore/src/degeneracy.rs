//! When a triangle is degenerate (flat): the one test that import, repair, `correct` and the
//! remeshers share.
//!
//! The default, [`AreaTolerance::Relative`] with [`DEFAULT_RELATIVE_AREA`], is scale-free: a
//! triangle is degenerate when its area is at most `1e-12` times its longest edge squared, that
//! is when its height over the longest edge is at most `2e-12` of that edge's length. The same
//! triangle gets the same verdict at any scale inside the [coordinate range](crate::range),
//! because the edge vectors are rescaled by a power of two (exactly) before the cross product,
//! so neither the products of a triangle at 1e-160 underflow nor those at 1e100 overflow. A
//! vertex at the midpoint of an edge, up to the rounding of its coordinates, is degenerate; the
//! thinnest faces of real scans and heads (heights of 1e-6 of their edge and more) are not.
//!
//! [`AreaTolerance::Absolute`] compares the area itself with a value in squared units, for
//! callers that know their unit; `Absolute(0.0)` means exactly zero area.
//!
//! ```
//! use meshcore::degeneracy::AreaTolerance;
//! let tol = AreaTolerance::default();
//! // A vertex at the midpoint of an edge, as a file with 9 decimals writes it.
//! let (a, b, c) = ([0.1, 0.2, 0.3], [0.3, 0.5, 0.7], [0.2, 0.35, 0.5]);
//! assert!(tol.is_degenerate(a, b, c));
//! // The unit right triangle, at unit scale and at 1e-160: not degenerate.
//! assert!(!tol.is_degenerate([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]));
//! assert!(!tol.is_degenerate([0.0; 3], [1e-160, 0.0, 0.0], [0.0, 1e-160, 0.0]));
//! // In absolute terms the tiny one has an area of 5e-321, below a tolerance of 1e-300.
//! assert!(AreaTolerance::Absolute(1e-300).is_degenerate([0.0; 3], [1e-160, 0.0, 0.0], [0.0, 1e-160, 0.0]));
//! ```

use crate::vector::{cross, dot, norm, sub};

/// The default relative tolerance: a face is degenerate when its area is at most this times
/// its longest edge squared.
pub const DEFAULT_RELATIVE_AREA: f64 = 1e-12;

/// When a triangle counts as degenerate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AreaTolerance {
    /// Degenerate when `area <= ratio * longest_edge^2` (dimensionless; the default is
    /// [`DEFAULT_RELATIVE_AREA`]).
    Relative(f64),
    /// Degenerate when `area <= value`, in squared coordinate units.
    Absolute(f64),
}

impl Default for AreaTolerance {
    fn default() -> Self {
        AreaTolerance::Relative(DEFAULT_RELATIVE_AREA)
    }
}

/// A tolerance that is negative, NaN or infinite.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the {kind} area tolerance must be finite and >= 0, got {value}")]
pub struct InvalidTolerance {
    /// `"relative"` or `"absolute"`.
    pub kind: &'static str,
    /// The value given.
    pub value: f64,
}

/// The measures the test reads, for reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleMeasure {
    /// The area (may underflow to a subnormal or zero for triangles below about 1e-154).
    pub area: f64,
    /// `area / longest_edge^2`, computed at unit scale (0 when all corners coincide).
    pub ratio: f64,
}

impl AreaTolerance {
    /// The tolerance itself, when it is finite and non-negative.
    ///
    /// ```
    /// use meshcore::degeneracy::AreaTolerance;
    /// assert!(AreaTolerance::Absolute(-1.0).check().is_err());
    /// assert!(AreaTolerance::Relative(f64::NAN).check().is_err());
    /// assert!(AreaTolerance::default().check().is_ok());
    /// ```
    pub fn check(self) -> Result<Self, InvalidTolerance> {
        let (kind, value) = match self {
            AreaTolerance::Relative(r) => ("relative", r),
            AreaTolerance::Absolute(a) => ("absolute", a),
        };
        if value >= 0.0 && value.is_finite() {
            Ok(self)
        } else {
            Err(InvalidTolerance { kind, value })
        }
    }

    /// Whether the triangle `(a, b, c)` (finite corners) is degenerate under this tolerance.
    pub fn is_degenerate(self, a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
        let s = Scaled::new(a, b, c);
        match self {
            AreaTolerance::Relative(r) => s.half_cross_norm() <= r * s.longest_squared(),
            AreaTolerance::Absolute(t) => s.area() <= t,
        }
    }

    /// Whether a triangle with these measures is degenerate (what [`is_degenerate`] decides).
    ///
    /// [`is_degenerate`]: AreaTolerance::is_degenerate
    pub fn is_degenerate_measure(self, m: TriangleMeasure) -> bool {
        match self {
            AreaTolerance::Relative(r) => m.ratio <= r,
            AreaTolerance::Absolute(t) => m.area <= t,
        }
    }
}

/// The area and the area ratio of a triangle with finite corners.
///
/// ```
/// use meshcore::degeneracy::measure;
/// let m = measure([0.0; 3], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]);
/// assert_eq!((m.area, m.ratio), (2.0, 0.25));
/// ```
pub fn measure(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> TriangleMeasure {
    let s = Scaled::new(a, b, c);
    let l2 = s.longest_squared();
    TriangleMeasure {
        area: s.area(),
        ratio: if l2 > 0.0 {
            s.half_cross_norm() / l2
        } else {
            0.0
        },
    }
}

/// The three edge vectors multiplied by `2^shift`, chosen so their largest component is in
/// `[1, 2)` (shift 0 when no rescaling is needed: powers of two commute exactly with the
/// arithmetic below as long as nothing under- or overflows).
struct Scaled {
    u: [f64; 3],
    v: [f64; 3],
    w: [f64; 3],
    shift: i32,
}

/// Edge vectors with a largest component in this range need no rescaling: the squared norm of
/// their cross product (a fourth power) neither underflows nor overflows.
const SAFE_LOW: f64 = 1e-70;
const SAFE_HIGH: f64 = 1e70;

impl Scaled {
    fn new(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Self {
        let u = sub(b, a);
        let v = sub(c, a);
        let w = sub(c, b);
        let m = u
            .iter()
            .chain(&v)
            .chain(&w)
            .fold(0.0f64, |m, x| m.max(x.abs()));
        if m == 0.0 || (SAFE_LOW..=SAFE_HIGH).contains(&m) || !m.is_finite() {
            return Scaled { u, v, w, shift: 0 };
        }
        let shift = -exponent(m);
        let f = |p: [f64; 3]| p.map(|x| times_pow2(x, shift));
        Scaled {
            u: f(u),
            v: f(v),
            w: f(w),
            shift,
        }
    }

    /// `0.5 |u x v|` in scaled units.
    fn half_cross_norm(&self) -> f64 {
        0.5 * norm(cross(self.u, self.v))
    }

    /// The longest edge squared in scaled units.
    fn longest_squared(&self) -> f64 {
        dot(self.u, self.u)
            .max(dot(self.v, self.v))
            .max(dot(self.w, self.w))
    }

    /// The area in the input's units.
    fn area(&self) -> f64 {
        times_pow2(self.half_cross_norm(), -2 * self.shift)
    }
}

/// `floor(log2(x))` of a finite `x > 0`, subnormals included.
fn exponent(x: f64) -> i32 {
    if x < f64::MIN_POSITIVE {
        return exponent(x * pow2(64)) - 64;
    }
    ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023
}

/// `2^k` for `k` in the normal exponent range.
fn pow2(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// `x * 2^k` for any `k`, in steps that stay in the normal range.
fn times_pow2(mut x: f64, mut k: i32) -> f64 {
    while k > 1000 {
        x *= pow2(1000);
        k -= 1000;
    }
    while k < -1000 {
        x *= pow2(-1000);
        k += 1000;
    }
    x * pow2(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scaled(p: [f64; 3], s: f64) -> [f64; 3] {
        p.map(|x| x * s)
    }

    #[test]
    fn the_verdict_and_the_ratio_do_not_depend_on_the_scale() {
        let tri = [[0.1, 0.2, 0.3], [0.7, -0.4, 0.9], [0.3, 0.6, -0.2]];
        let flat = [[0.1, 0.2, 0.3], [0.3, 0.5, 0.7], [0.2, 0.35, 0.5]];
        let unit = measure(tri[0], tri[1], tri[2]).ratio;
        for e in [-1070, -600, -300, -233, -232, -160, -1, 0, 1, 60, 100] {
            let s = 2f64.powi(e.max(-1022)) * if e < -1022 { 2f64.powi(e + 1022) } else { 1.0 };
            let t = tri.map(|p| scaled(p, s));
            let f = flat.map(|p| scaled(p, s));
            if e >= -600 {
                // Scaling by a power of two is exact while the coordinates stay normal.
                assert_eq!(measure(t[0], t[1], t[2]).ratio, unit, "scale 2^{e}");
                assert!(!AreaTolerance::default().is_degenerate(t[0], t[1], t[2]));
                assert!(AreaTolerance::default().is_degenerate(f[0], f[1], f[2]));
            } else {
                // Subnormal coordinates keep a few bits: the ratio is coarse but finite.
                let r = measure(t[0], t[1], t[2]).ratio;
                assert!(r.is_finite() && r >= 0.0, "scale 2^{e}: {r}");
            }
        }
    }

    #[test]
    fn the_absolute_area_is_the_plain_area_where_it_does_not_underflow() {
        let (a, b, c) = ([1.0, 2.0, 3.0], [4.0, 6.0, 3.0], [1.0, 2.0, 7.0]);
        // Legs 5 and 4 at a right angle.
        assert_eq!(measure(a, b, c).area, 10.0);
        assert!(AreaTolerance::Absolute(10.0).is_degenerate(a, b, c));
        assert!(!AreaTolerance::Absolute(9.999).is_degenerate(a, b, c));
        let tiny = measure([0.0; 3], [1e-160, 0.0, 0.0], [0.0, 2e-160, 0.0]);
        assert!((tiny.area - 1e-320).abs() <= 1e-323, "{}", tiny.area);
        assert!((tiny.ratio - 0.2).abs() < 1e-15, "{}", tiny.ratio);
        let big = measure([0.0; 3], [1e100, 0.0, 0.0], [0.0, 1e100, 0.0]);
        assert_eq!(big.area, 0.5 * 1e100 * 1e100);
        assert_eq!(big.ratio, 0.25);
    }

    #[test]
    fn coincident_corners_and_collinear_corners_are_degenerate_under_every_tolerance() {
        for tol in [AreaTolerance::Relative(0.0), AreaTolerance::Absolute(0.0)] {
            assert!(tol.is_degenerate([1.0; 3], [1.0; 3], [1.0; 3]));
            assert!(tol.is_degenerate([0.0; 3], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]));
        }
        assert_eq!(measure([1.0; 3], [1.0; 3], [1.0; 3]).ratio, 0.0);
    }

    #[test]
    fn the_default_separates_rounding_from_thin_faces() {
        // Height 1e-6 of the edge: a thin but real face.
        let thin = ([0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-6, 0.0]);
        assert!(!AreaTolerance::default().is_degenerate(thin.0, thin.1, thin.2));
        // Height 1e-13: flat for the default.
        let flat = ([0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-13, 0.0]);
        assert!(AreaTolerance::default().is_degenerate(flat.0, flat.1, flat.2));
        let m = measure(thin.0, thin.1, thin.2);
        assert!((m.ratio - 5e-7).abs() < 1e-18);
        assert!(AreaTolerance::default().is_degenerate_measure(measure(flat.0, flat.1, flat.2)));
    }
}
