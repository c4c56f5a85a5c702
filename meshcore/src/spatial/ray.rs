//! First-hit ray casting (Moller-Trumbore in `f64`, inclusive of edges).

use super::bvh::FaceBvh;
use super::SpatialError;
use crate::vector::{cross, dot, sub};
use rayon::prelude::*;

/// The first intersection of a ray with the mesh.
///
/// ```
/// let h = meshcore::spatial::RayHit { face: 3, t: 0.5, barycentric: [0.2, 0.3, 0.5] };
/// assert_eq!(h.face, 3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// The face hit.
    pub face: u32,
    /// The ray parameter: the hit is `origin + t * direction`, `t >= 0`.
    pub t: f64,
    /// Barycentric coordinates of the hit in that face.
    pub barycentric: [f64; 3],
}

/// Ray-triangle intersection: `(t, u, v)` with the hit at `(1-u-v) a + u b + v c`.
#[inline]
fn intersect(o: [f64; 3], d: [f64; 3], t: &[[f64; 3]; 3]) -> Option<(f64, f64, f64)> {
    let e1 = sub(t[1], t[0]);
    let e2 = sub(t[2], t[0]);
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let tv = sub(o, t[0]);
    let u = dot(tv, pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = cross(tv, e1);
    let v = dot(d, qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let tt = dot(e2, qv) * inv;
    if tt >= 0.0 && tt.is_finite() {
        Some((tt, u, v))
    } else {
        None
    }
}

/// Slab test: the entry parameter of the ray into the box, if it enters before `tmax`.
#[inline]
fn box_entry(o: [f64; 3], inv: [f64; 3], lo: [f64; 3], hi: [f64; 3], tmax: f64) -> Option<f64> {
    let mut t0 = 0.0f64;
    let mut t1 = tmax;
    for d in 0..3 {
        if inv[d].is_infinite() {
            // Direction parallel to this slab: inside or never.
            if o[d] < lo[d] || o[d] > hi[d] {
                return None;
            }
            continue;
        }
        let mut a = (lo[d] - o[d]) * inv[d];
        let mut b = (hi[d] - o[d]) * inv[d];
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        // Widen slightly so rounding never drops a box the ray grazes.
        let pad = 1e-12 * (a.abs().max(b.abs()));
        t0 = t0.max(a - pad);
        t1 = t1.min(b + pad);
        if t0 > t1 {
            return None;
        }
    }
    Some(t0)
}

impl FaceBvh {
    /// The first hit (smallest `t >= 0`) of the ray `origin + t direction`, or `None`. Hits on
    /// shared edges count for every face there; ties go to the lowest face index.
    ///
    /// ```
    /// use meshcore::spatial::FaceBvh;
    /// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// let bvh = FaceBvh::new(&v, &[[0, 1, 2]]).unwrap();
    /// let h = bvh.first_hit([0.2, 0.3, -2.0], [0.0, 0.0, 1.0]).unwrap().unwrap();
    /// assert_eq!(h.t, 2.0);
    /// assert!((h.barycentric[1] - 0.2).abs() < 1e-15 && (h.barycentric[2] - 0.3).abs() < 1e-15);
    /// assert!(bvh.first_hit([2.0, 2.0, -1.0], [0.0, 0.0, 1.0]).unwrap().is_none());
    /// ```
    pub fn first_hit(
        &self,
        origin: [f64; 3],
        direction: [f64; 3],
    ) -> Result<Option<RayHit>, SpatialError> {
        check_ray(0, origin, direction)?;
        Ok(self.first_hit_unchecked(origin, direction))
    }

    /// First hits of a batch of rays, in parallel.
    ///
    /// ```
    /// use meshcore::spatial::FaceBvh;
    /// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// let bvh = FaceBvh::new(&v, &[[0, 1, 2]]).unwrap();
    /// let h = bvh.first_hits(&[[0.1, 0.1, 1.0]; 2], &[[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]).unwrap();
    /// assert!(h[0].is_some() && h[1].is_none());
    /// ```
    pub fn first_hits(
        &self,
        origins: &[[f64; 3]],
        directions: &[[f64; 3]],
    ) -> Result<Vec<Option<RayHit>>, SpatialError> {
        if origins.len() != directions.len() {
            return Err(SpatialError::Shape {
                origins: origins.len(),
                directions: directions.len(),
            });
        }
        for (i, (o, d)) in origins.iter().zip(directions).enumerate() {
            check_ray(i, *o, *d)?;
        }
        Ok(origins
            .par_iter()
            .zip(directions.par_iter())
            .with_min_len(64)
            .map(|(&o, &d)| self.first_hit_unchecked(o, d))
            .collect())
    }

    fn first_hit_unchecked(&self, o: [f64; 3], d: [f64; 3]) -> Option<RayHit> {
        let inv = d.map(|x| 1.0 / x);
        let mut best: Option<RayHit> = None;
        let mut tmax = f64::INFINITY;
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        let root = &self.nodes[0];
        box_entry(o, inv, root.min, root.max, tmax)?;
        stack.push(0);
        while let Some(ni) = stack.pop() {
            let node = &self.nodes[ni as usize];
            if box_entry(o, inv, node.min, node.max, tmax).is_none() {
                continue;
            }
            if node.count > 0 {
                let start = node.first as usize;
                for k in start..start + node.count as usize {
                    if let Some((t, u, v)) = intersect(o, d, &self.tris[k]) {
                        let face = self.face_ids[k];
                        let better = match best {
                            None => true,
                            Some(b) => t < b.t || (t == b.t && face < b.face),
                        };
                        if better {
                            best = Some(RayHit {
                                face,
                                t,
                                barycentric: [1.0 - u - v, u, v],
                            });
                            tmax = t;
                        }
                    }
                }
            } else {
                let (l, r) = (node.first, node.first + 1);
                let tl = box_entry(
                    o,
                    inv,
                    self.nodes[l as usize].min,
                    self.nodes[l as usize].max,
                    tmax,
                );
                let tr = box_entry(
                    o,
                    inv,
                    self.nodes[r as usize].min,
                    self.nodes[r as usize].max,
                    tmax,
                );
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        if a <= b {
                            stack.push(r);
                            stack.push(l);
                        } else {
                            stack.push(l);
                            stack.push(r);
                        }
                    }
                    (Some(_), None) => stack.push(l),
                    (None, Some(_)) => stack.push(r),
                    (None, None) => {}
                }
            }
        }
        best
    }
}

fn check_ray(i: usize, o: [f64; 3], d: [f64; 3]) -> Result<(), SpatialError> {
    if !o.iter().chain(d.iter()).all(|c| c.is_finite()) {
        return Err(SpatialError::NonFiniteQuery { query: i });
    }
    if d == [0.0; 3] {
        return Err(SpatialError::ZeroDirection { query: i });
    }
    Ok(())
}
