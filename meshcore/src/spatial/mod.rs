//! Spatial queries: a BVH over the faces for closest-point and first-hit ray queries.
//!
//! The tree ([`FaceBvh`], built with obvhs) stores `f32` boxes rounded outwards, so it only
//! prunes; every distance, barycentric coordinate and ray parameter is computed exactly in
//! `f64` on the original coordinates. Batches run queries in parallel; each query is
//! independent, so results do not depend on the thread count. Exact ties (equal squared
//! distance, equal ray parameter) go to the lowest face index.
//!
//! - [`bvh`]: the tree and its construction.
//! - [`closest`]: closest point on a triangle and on the mesh (optionally from a hint face,
//!   with reusable scratch memory: [`FaceBvh::closest_point_from`]).
//! - [`ray`]: first-hit ray casting.
//!
//! ```
//! use meshcore::spatial::FaceBvh;
//! let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
//! let bvh = FaceBvh::new(&v, &[[0, 1, 2]]).unwrap();
//! let c = bvh.closest_point([0.25, 0.25, 2.0]).unwrap();
//! assert_eq!(c.face, 0);
//! assert_eq!(c.sqr_distance, 4.0);
//! let hit = bvh.first_hit([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]).unwrap().unwrap();
//! assert_eq!(hit.t, 1.0);
//! ```

pub mod bvh;
pub mod closest;
pub mod ray;

pub use bvh::FaceBvh;
pub use closest::{closest_point_on_triangle, ClosestPoint, ClosestScratch};
pub use ray::RayHit;

/// An error of a spatial query; each variant names the offending element.
///
/// ```
/// use meshcore::spatial::{FaceBvh, SpatialError};
/// assert_eq!(FaceBvh::new(&[[0.0; 3]], &[]).unwrap_err(), SpatialError::NoFaces);
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpatialError {
    /// The mesh has no faces, so there is nothing to query.
    #[error("the mesh has no faces")]
    NoFaces,
    /// The arrays fail the [raw-array checks](crate::arrays): too many elements, a
    /// coordinate outside the supported range (the tree's boxes are `f32`), or a face index
    /// that names no vertex.
    #[error(transparent)]
    Array(#[from] crate::arrays::ArrayError),
    /// A query point or ray has a NaN or infinite coordinate.
    #[error("query {query} has a non-finite coordinate")]
    NonFiniteQuery {
        /// The query's index in its batch (0 for a single query).
        query: usize,
    },
    /// The squared distance from a query to the mesh is past the `f64` range (the query is
    /// about 1e154 or more away).
    #[error("query {query} is too far from the mesh: its squared distance exceeds the f64 range")]
    DistanceOverflow {
        /// The query's index in its batch (0 for a single query).
        query: usize,
    },
    /// A ray direction is zero.
    #[error("ray {query} has a zero direction")]
    ZeroDirection {
        /// The ray's index in its batch.
        query: usize,
    },
    /// Batch arrays have different lengths.
    #[error("origins and directions differ in length: {origins} vs {directions}")]
    Shape {
        /// Number of origins.
        origins: usize,
        /// Number of directions.
        directions: usize,
    },
}

#[cfg(test)]
mod tests;
