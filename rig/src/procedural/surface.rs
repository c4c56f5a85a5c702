//! The head's outer surface as a star-shaped radial function around an interior origin: a smooth
//! union (polynomial smooth maximum of far ray hits) of ellipsoids and an elliptic neck cylinder.

use nalgebra::Vector3;

pub(super) type V3 = Vector3<f64>;

/// One primitive of the union.
#[derive(Debug, Clone, Copy)]
pub(super) enum Prim {
    /// Axis-aligned ellipsoid: centre, radii, blend width.
    Ellipsoid { c: V3, r: V3, k: f64 },
    /// Vertical elliptic cylinder through `(cx, *, cz)` with radii `rx, rz`, for `y <= y_max`.
    Cylinder {
        cx: f64,
        cz: f64,
        rx: f64,
        rz: f64,
        y_max: f64,
        k: f64,
    },
}

/// Polynomial smooth maximum: exactly `max(a, b)` when `|a - b| >= k`.
fn smax(a: f64, b: f64, k: f64) -> f64 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.max(b) + h * h * k / 4.0
}

/// `smoothstep` from 0 at `e0` to 1 at `e1` (either order).
pub(super) fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The far hit of the ray `o + t d` (t > 0) with a unit quadric given by scaled coordinates.
///
/// A ray that misses gets the mirror image of the hit formula, `(-b - sqrt(-disc)) / 2a`: it
/// equals the tangent point's `t` at tangency and falls off beyond, so a primitive the origin
/// lies outside of fades out continuously instead of dropping to 0 at its silhouette (which,
/// inside a smooth-max blend, would leave a step in the surface).
fn far_hit(o: [f64; 3], d: [f64; 3]) -> f64 {
    let a: f64 = d.iter().map(|x| x * x).sum();
    let b: f64 = 2.0 * o.iter().zip(&d).map(|(x, y)| x * y).sum::<f64>();
    let c: f64 = o.iter().map(|x| x * x).sum::<f64>() - 1.0;
    let disc = b * b - 4.0 * a * c;
    if a <= 0.0 {
        return 0.0;
    }
    if disc < 0.0 {
        return ((-b - (-disc).sqrt()) / (2.0 * a)).max(0.0);
    }
    ((-b + disc.sqrt()) / (2.0 * a)).max(0.0)
}

impl Prim {
    fn hit(&self, o: &V3, d: &V3) -> f64 {
        match *self {
            Prim::Ellipsoid { c, r, .. } => {
                let oo = [(o.x - c.x) / r.x, (o.y - c.y) / r.y, (o.z - c.z) / r.z];
                far_hit(oo, [d.x / r.x, d.y / r.y, d.z / r.z])
            }
            Prim::Cylinder {
                cx,
                cz,
                rx,
                rz,
                y_max,
                ..
            } => {
                let t = far_hit(
                    [(o.x - cx) / rx, 0.0, (o.z - cz) / rz],
                    [d.x / rx, 0.0, d.z / rz],
                );
                if t > 0.0 && o.y + t * d.y <= y_max {
                    t
                } else {
                    0.0
                }
            }
        }
    }

    fn k(&self) -> f64 {
        match *self {
            Prim::Ellipsoid { k, .. } | Prim::Cylinder { k, .. } => k,
        }
    }
}

/// The radial head surface.
#[derive(Debug, Clone)]
pub(super) struct Surface {
    pub origin: V3,
    pub prims: Vec<Prim>,
}

impl Surface {
    /// Distance from the origin to the surface along unit direction `d`.
    pub fn radius(&self, d: &V3) -> f64 {
        let mut r = 0.0;
        for (i, p) in self.prims.iter().enumerate() {
            let h = p.hit(&self.origin, d);
            r = if i == 0 { h } else { smax(r, h, p.k()) };
        }
        r
    }

    /// The surface point in direction `d` (any length).
    pub fn point(&self, d: &V3) -> V3 {
        let u = d.normalize();
        self.origin + u * self.radius(&u)
    }

    /// The surface point seen from the front (+z) at `(x, y)`: the outermost crossing of the
    /// line `(x, y, z)` with the surface, found by bisection from the origin's depth.
    pub fn project_front(&self, x: f64, y: f64) -> V3 {
        let inside = |z: f64| {
            let q = V3::new(x, y, z) - self.origin;
            let n = q.norm();
            n < 1e-12 || n < self.radius(&(q / n))
        };
        let (mut lo, mut hi) = (self.origin.z, self.origin.z + 0.3);
        if !inside(lo) {
            // Outside already at the origin's depth: fall back to the radial point.
            return self.point(&V3::new(x - self.origin.x, y - self.origin.y, 0.0));
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if inside(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        V3::new(x, y, 0.5 * (lo + hi))
    }
}

impl Surface {
    /// The surface point seen from side `s` (`+1` left, `-1` right) at `(y, z)`: the outermost
    /// crossing of the line `(x, y, z)` on that side, found by bisection from the origin's `x`.
    pub fn project_side(&self, s: f64, y: f64, z: f64) -> V3 {
        let inside = |x: f64| {
            let q = V3::new(x, y, z) - self.origin;
            let n = q.norm();
            n < 1e-12 || n < self.radius(&(q / n))
        };
        let (mut lo, mut hi) = (self.origin.x, self.origin.x + s * 0.3);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if inside(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        V3::new(0.5 * (lo + hi), y, z)
    }
}

/// Unit direction for spherical angles: `theta` from +y (top), `phi` from -z (back) towards +x.
pub(super) fn direction(theta: f64, phi: f64) -> V3 {
    V3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}

/// Spherical angles `(theta, phi)` of a direction, `phi` in `[0, 2 pi)`.
pub(super) fn angles(d: &V3) -> (f64, f64) {
    let n = d.norm();
    let theta = (d.y / n).clamp(-1.0, 1.0).acos();
    let mut phi = d.x.atan2(-d.z);
    if phi < 0.0 {
        phi += std::f64::consts::TAU;
    }
    (theta, phi)
}
