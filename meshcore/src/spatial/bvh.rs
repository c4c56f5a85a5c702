//! The face BVH: obvhs' binary PLOC tree over conservative `f32` face boxes, with the faces'
//! `f64` corners stored in leaf order.

use super::SpatialError;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use std::time::Duration;

/// A bounding volume hierarchy over the faces of a triangle mesh.
///
/// ```
/// use meshcore::spatial::FaceBvh;
/// let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
/// let bvh = FaceBvh::new(&v, &[[0, 1, 2], [2, 1, 3]]).unwrap();
/// assert_eq!(bvh.n_faces(), 2);
/// ```
#[derive(Clone)]
pub struct FaceBvh {
    pub(crate) nodes: Vec<Node>,
    /// Triangle corners in leaf order.
    pub(crate) tris: Vec<[[f64; 3]; 3]>,
    /// The original face index of each entry of `tris`.
    pub(crate) face_ids: Vec<u32>,
    /// The inverse of `face_ids`: the entry of `tris` holding each original face.
    pub(crate) slot_of: Vec<u32>,
}

impl std::fmt::Debug for FaceBvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FaceBvh")
            .field("faces", &self.tris.len())
            .field("nodes", &self.nodes.len())
            .finish()
    }
}

/// A tree node in `f64`: children are `first, first + 1` for an inner node (`count == 0`),
/// else the leaf holds `tris[first..first + count]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    pub(crate) min: [f64; 3],
    pub(crate) max: [f64; 3],
    pub(crate) first: u32,
    pub(crate) count: u32,
}

/// The largest `f32` not above `x`.
fn down(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) <= x {
        f
    } else {
        step(f, false)
    }
}

/// The smallest `f32` not below `x`.
fn up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) >= x {
        f
    } else {
        step(f, true)
    }
}

/// The adjacent finite `f32` towards +inf (`up`) or -inf.
fn step(f: f32, towards_up: bool) -> f32 {
    if f == 0.0 {
        let tiny = f32::from_bits(1);
        return if towards_up { tiny } else { -tiny };
    }
    let bits = f.to_bits();
    let next = if (f > 0.0) == towards_up {
        bits + 1
    } else {
        bits - 1
    };
    let g = f32::from_bits(next);
    if g.is_finite() {
        g
    } else {
        f
    }
}

impl FaceBvh {
    /// Builds the tree. Errors on an empty face list, an out-of-range index or a coordinate
    /// outside the [supported range](crate::range). Degenerate faces are kept (their closest
    /// points are on their edges).
    ///
    /// ```
    /// use meshcore::arrays::ArrayError;
    /// use meshcore::spatial::{FaceBvh, SpatialError};
    /// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// assert!(matches!(FaceBvh::new(&v, &[[0, 1, 3]]), Err(SpatialError::Array(ArrayError::IndexOutOfRange { face: 0, .. }))));
    /// ```
    pub fn new(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Self, SpatialError> {
        crate::arrays::check_arrays(positions, faces)?;
        if faces.is_empty() {
            return Err(SpatialError::NoFaces);
        }
        let boxes: Vec<Aabb> = faces
            .iter()
            .map(|f| {
                let p = f.map(|v| positions[v as usize]);
                let mut lo = [0f32; 3];
                let mut hi = [0f32; 3];
                for d in 0..3 {
                    lo[d] = down(p[0][d].min(p[1][d]).min(p[2][d]));
                    hi[d] = up(p[0][d].max(p[1][d]).max(p[2][d]));
                }
                Aabb::new(lo.into(), hi.into())
            })
            .collect();
        let tree: Bvh2 = obvhs::bvh2::builder::build_bvh2(
            &boxes,
            obvhs::BvhBuildParams::fast_build(),
            &mut Duration::default(),
        );
        let mut tris = Vec::with_capacity(faces.len());
        let mut face_ids = Vec::with_capacity(faces.len());
        for &pi in &tree.primitive_indices {
            let f = faces[pi as usize];
            tris.push(f.map(|v| positions[v as usize]));
            face_ids.push(pi);
        }
        // obvhs lists every primitive exactly once.
        debug_assert_eq!(face_ids.len(), faces.len());
        let mut slot_of = vec![u32::MAX; faces.len()];
        for (slot, &face) in face_ids.iter().enumerate() {
            slot_of[face as usize] = slot as u32;
        }
        let nodes = tree
            .nodes
            .iter()
            .map(|n| {
                let a = n.aabb();
                let (lo, hi): ([f32; 3], [f32; 3]) = (a.min.into(), a.max.into());
                Node {
                    min: lo.map(f64::from),
                    max: hi.map(f64::from),
                    first: n.first_index,
                    count: n.prim_count,
                }
            })
            .collect();
        Ok(FaceBvh {
            nodes,
            tris,
            face_ids,
            slot_of,
        })
    }

    /// Number of faces in the tree.
    ///
    /// ```
    /// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// assert_eq!(meshcore::spatial::FaceBvh::new(&v, &[[0, 1, 2]]).unwrap().n_faces(), 1);
    /// ```
    pub fn n_faces(&self) -> usize {
        self.tris.len()
    }
}
