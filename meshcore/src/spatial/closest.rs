//! Closest points: on one triangle (exact region classification in `f64`) and on the mesh
//! through the BVH, single and batched.

use super::bvh::FaceBvh;
use super::SpatialError;
use crate::vector::{dist2, dot, sub};
use rayon::prelude::*;

/// The closest point of the mesh to a query.
///
/// ```
/// let c = meshcore::spatial::ClosestPoint { face: 0, barycentric: [1.0, 0.0, 0.0], point: [0.0; 3], sqr_distance: 0.0 };
/// assert_eq!(c.face, 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    /// The face holding the closest point.
    pub face: u32,
    /// Barycentric coordinates of the point in that face (corner order of the face).
    pub barycentric: [f64; 3],
    /// The closest point.
    pub point: [f64; 3],
    /// Squared distance from the query to the point.
    pub sqr_distance: f64,
}

#[inline]
fn combo(t: &[[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|d| b[0] * t[0][d] + b[1] * t[1][d] + b[2] * t[2][d])
}

/// Closest point on segment `a b` to `p`, as the parameter `s` of `a + s (b - a)`.
#[inline]
fn segment_param(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = sub(b, a);
    let l = dot(ab, ab);
    if l > 0.0 {
        (dot(sub(p, a), ab) / l).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Fallback for degenerate triangles: the best of the three edges.
fn closest_on_edges(p: [f64; 3], t: &[[f64; 3]; 3]) -> ([f64; 3], [f64; 3]) {
    let mut best = ([1.0, 0.0, 0.0], t[0]);
    let mut best_d = dist2(p, t[0]);
    for (i, j) in [(0usize, 1usize), (1, 2), (2, 0)] {
        let s = segment_param(p, t[i], t[j]);
        let mut b = [0.0; 3];
        b[i] = 1.0 - s;
        b[j] = s;
        let q = combo(t, b);
        let d = dist2(p, q);
        if d < best_d {
            best_d = d;
            best = (b, q);
        }
    }
    best
}

/// The closest point on triangle `t` to `p`: `(barycentric, point)`. Works for degenerate
/// triangles too (the closest point of their edges) and never returns NaN for finite input.
///
/// ```
/// use meshcore::spatial::closest_point_on_triangle;
/// let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (b, q) = closest_point_on_triangle([2.0, -1.0, 0.0], &t);
/// assert_eq!(b, [0.0, 1.0, 0.0]);
/// assert_eq!(q, [1.0, 0.0, 0.0]);
/// ```
pub fn closest_point_on_triangle(p: [f64; 3], t: &[[f64; 3]; 3]) -> ([f64; 3], [f64; 3]) {
    let a = t[0];
    let (ab, ac, ap) = (sub(t[1], a), sub(t[2], a), sub(p, a));
    let extent = [ab, ac, ap]
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    // The tests multiply four lengths: beyond 1e60 (or below 1e-60) they would overflow (or
    // underflow). Such a triangle is measured translated to `a` and scaled by a power of two
    // near 1 / extent (exact), and the point mapped back.
    if extent.is_finite() && (extent > 1e60 || (extent > 0.0 && extent < 1e-60)) {
        let s = 2f64.powi(-(extent.log2().round() as i32));
        let scaled = [[0.0; 3], ab.map(|x| x * s), ac.map(|x| x * s)];
        let (bary, _) = closest_point_unscaled(ap.map(|x| x * s), &scaled);
        let q = [0, 1, 2].map(|d| a[d] + ab[d] * bary[1] + ac[d] * bary[2]);
        if q.iter().all(|x| x.is_finite()) {
            return (bary, q);
        }
    }
    closest_point_unscaled(p, t)
}

fn closest_point_unscaled(p: [f64; 3], t: &[[f64; 3]; 3]) -> ([f64; 3], [f64; 3]) {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ([1.0, 0.0, 0.0], a);
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return ([0.0, 1.0, 0.0], b);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        if v.is_finite() {
            let bary = [1.0 - v, v, 0.0];
            return (bary, combo(t, bary));
        }
        return closest_on_edges(p, t);
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return ([0.0, 0.0, 1.0], c);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        if w.is_finite() {
            let bary = [1.0 - w, 0.0, w];
            return (bary, combo(t, bary));
        }
        return closest_on_edges(p, t);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        if w.is_finite() {
            let bary = [0.0, 1.0 - w, w];
            return (bary, combo(t, bary));
        }
        return closest_on_edges(p, t);
    }
    let denom = va + vb + vc;
    if denom.is_nan() || denom <= 0.0 || !denom.is_finite() {
        return closest_on_edges(p, t);
    }
    let v = vb / denom;
    let w = vc / denom;
    let bary = [1.0 - v - w, v, w];
    // p - q computed from a + v ab + w ac (Ericson's form keeps the interior point accurate).
    let q = [0, 1, 2].map(|d| a[d] + ab[d] * v + ac[d] * w);
    if q.iter().all(|x| x.is_finite()) {
        (bary, q)
    } else {
        closest_on_edges(p, t)
    }
}

#[inline]
fn box_sqr_dist(p: [f64; 3], lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let mut s = 0.0;
    for d in 0..3 {
        let e = if p[d] < lo[d] {
            lo[d] - p[d]
        } else if p[d] > hi[d] {
            p[d] - hi[d]
        } else {
            0.0
        };
        s += e * e;
    }
    s
}

/// Relative slack on the box bound so that rounding never prunes an exact tie.
const SLACK: f64 = 1.0 + 1e-12;

/// Reusable memory for closest-point queries: the BVH traversal stack. Give one to
/// [`FaceBvh::closest_point_from`] per thread and reuse it across queries, so a loop of queries
/// allocates once.
///
/// ```
/// use meshcore::spatial::{ClosestScratch, FaceBvh};
/// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
/// let bvh = FaceBvh::new(&v, &[[0, 1, 2], [2, 1, 3]]).unwrap();
/// let mut scratch = ClosestScratch::new();
/// let mut hint = None;
/// for q in [[0.2, 0.2, 1.0], [0.4, 0.4, 1.0], [0.8, 0.9, 1.0]] {
///     let c = bvh.closest_point_from(q, hint, &mut scratch).unwrap();
///     hint = Some(c.face); // the next query starts from this face
/// }
/// assert_eq!(hint, Some(1));
/// ```
#[derive(Debug, Clone, Default)]
pub struct ClosestScratch {
    /// Nodes still to visit, each with the squared distance from the query to its box.
    stack: Vec<(u32, f64)>,
}

impl ClosestScratch {
    /// Empty scratch memory (room for a stack of 64 nodes).
    pub fn new() -> Self {
        ClosestScratch {
            stack: Vec::with_capacity(64),
        }
    }
}

impl FaceBvh {
    /// The closest point of the mesh to `p`. Ties (equal squared distance) go to the lowest
    /// face index.
    ///
    /// ```
    /// use meshcore::spatial::FaceBvh;
    /// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    /// let bvh = FaceBvh::new(&v, &[[0, 1, 2], [2, 1, 3]]).unwrap();
    /// let c = bvh.closest_point([0.9, 0.9, 1.0]).unwrap();
    /// assert_eq!(c.face, 1);
    /// assert!((c.sqr_distance - 1.0).abs() < 1e-15);
    /// ```
    pub fn closest_point(&self, p: [f64; 3]) -> Result<ClosestPoint, SpatialError> {
        self.closest_point_from(p, None, &mut ClosestScratch::new())
    }

    /// The closest point of the mesh to `p`, as [`FaceBvh::closest_point`] (the same face and
    /// point, ties to the lowest face index), with two aids for many queries in a row: `hint`,
    /// a face likely to be closest or nearly so (for a point that moved a little: the face it
    /// was on), whose distance bounds the search from the start so fewer nodes are visited;
    /// and `scratch`, the traversal stack reused between queries. A hint that is not a face of
    /// the tree is ignored; the result never depends on the hint.
    ///
    /// ```
    /// use meshcore::spatial::{ClosestScratch, FaceBvh};
    /// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    /// let bvh = FaceBvh::new(&v, &[[0, 1, 2], [2, 1, 3]]).unwrap();
    /// let mut scratch = ClosestScratch::new();
    /// let q = [0.9, 0.9, 1.0];
    /// let hinted = bvh.closest_point_from(q, Some(0), &mut scratch).unwrap();
    /// assert_eq!(hinted, bvh.closest_point(q).unwrap());
    /// assert_eq!(hinted.face, 1);
    /// assert!(bvh.closest_point_from([f64::NAN; 3], Some(1), &mut scratch).is_err());
    /// ```
    pub fn closest_point_from(
        &self,
        p: [f64; 3],
        hint: Option<u32>,
        scratch: &mut ClosestScratch,
    ) -> Result<ClosestPoint, SpatialError> {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(SpatialError::NonFiniteQuery { query: 0 });
        }
        let c = self.closest_unchecked(p, hint, scratch);
        if !c.sqr_distance.is_finite() {
            return Err(SpatialError::DistanceOverflow { query: 0 });
        }
        Ok(c)
    }

    /// Closest points of a batch of queries, in parallel.
    ///
    /// ```
    /// use meshcore::spatial::{FaceBvh, SpatialError};
    /// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// let bvh = FaceBvh::new(&v, &[[0, 1, 2]]).unwrap();
    /// let r = bvh.closest_points(&[[0.0, 0.0, 1.0], [5.0, 0.0, 0.0]]).unwrap();
    /// assert_eq!(r[1].sqr_distance, 16.0);
    /// assert_eq!(bvh.closest_points(&[[0.0; 3], [f64::NAN; 3]]).unwrap_err(), SpatialError::NonFiniteQuery { query: 1 });
    /// ```
    pub fn closest_points(&self, points: &[[f64; 3]]) -> Result<Vec<ClosestPoint>, SpatialError> {
        if let Some(q) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(SpatialError::NonFiniteQuery { query: q });
        }
        let found: Vec<ClosestPoint> = points
            .par_iter()
            .with_min_len(64)
            .map_init(ClosestScratch::new, |scratch, &p| {
                self.closest_unchecked(p, None, scratch)
            })
            .collect();
        match found.iter().position(|c| !c.sqr_distance.is_finite()) {
            Some(query) => Err(SpatialError::DistanceOverflow { query }),
            None => Ok(found),
        }
    }

    /// The traversal behind every closest-point query. With a hint, the search starts from the
    /// hint face's distance (and skips that face in the leaves); a node is pruned when its box
    /// is farther than the best distance so far. Ties go to the lowest face index whatever the
    /// visiting order, so the hint changes only how many nodes are visited. Without a hint `p`
    /// must be finite (the public callers check); with one, a non-finite `p` gives the hint.
    pub(crate) fn closest_unchecked(
        &self,
        p: [f64; 3],
        hint: Option<u32>,
        scratch: &mut ClosestScratch,
    ) -> ClosestPoint {
        let mut best = ClosestPoint {
            face: u32::MAX,
            barycentric: [0.0; 3],
            point: [0.0; 3],
            sqr_distance: f64::INFINITY,
        };
        // The hint face, already measured (`u32::MAX`, never a face index: none).
        let mut skip = u32::MAX;
        if let Some(&slot) = hint.and_then(|f| self.slot_of.get(f as usize))
            && let Some(t) = self.tris.get(slot as usize)
        {
            let (b, q) = closest_point_on_triangle(p, t);
            skip = self.face_ids[slot as usize];
            best = ClosestPoint {
                face: skip,
                barycentric: b,
                point: q,
                sqr_distance: dist2(p, q),
            };
        }
        let stack = &mut scratch.stack;
        stack.clear();
        let root = &self.nodes[0];
        stack.push((0, box_sqr_dist(p, root.min, root.max)));
        while let Some((ni, bound)) = stack.pop() {
            if bound > best.sqr_distance * SLACK {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let start = node.first as usize;
                for k in start..start + node.count as usize {
                    let face = self.face_ids[k];
                    if face == skip {
                        continue;
                    }
                    let (b, q) = closest_point_on_triangle(p, &self.tris[k]);
                    let d = dist2(p, q);
                    if d < best.sqr_distance || (d == best.sqr_distance && face < best.face) {
                        best = ClosestPoint {
                            face,
                            barycentric: b,
                            point: q,
                            sqr_distance: d,
                        };
                    }
                }
            } else {
                let (l, r) = (node.first, node.first + 1);
                let nl = &self.nodes[l as usize];
                let nr = &self.nodes[r as usize];
                let dl = box_sqr_dist(p, nl.min, nl.max);
                let dr = box_sqr_dist(p, nr.min, nr.max);
                // Push the farther child first so the nearer one is explored first.
                if dl <= dr {
                    stack.push((r, dr));
                    stack.push((l, dl));
                } else {
                    stack.push((l, dl));
                    stack.push((r, dr));
                }
            }
        }
        debug_assert!(best.face != u32::MAX);
        best
    }
}
