//! # meshcore
//!
//! A half-edge triangle mesh with per-vertex, per-face and per-corner attributes, built for
//! avatar pipelines that edit a FLAME-like head and must never corrupt it.
//!
//! Catalogue:
//! - [`handles`]: typed `u32` handles (`VertexId`, `HalfedgeId`, `EdgeId`, `FaceId`).
//! - [`Mesh`] ([`mesh`]): structure-of-arrays connectivity, circulators, accessors.
//! - [`attributes`]: attribute registries per element kind that grow and compact with the mesh.
//! - [`build`]: strict construction from triangle arrays ([`Mesh::from_triangles`]).
//! - [`edit`]: `split_edge`, `flip_edge`, `collapse_edge`, `delete_face`, `compact`.
//! - [`validate`](mod@validate): the complete invariant check.
//! - `generate`: grids, icospheres, tori for tests and benchmarks (feature `test-support`).
//! - `random`: the seeded pseudo-random stream tests and benchmarks share (feature
//!   `test-support`).
//! - [`arrays`]: the checks every entry point runs on raw position and face arrays.
//! - [`range`](mod@range): the coordinate range every geometric entry point accepts.
//! - [`degeneracy`]: when a triangle is degenerate (flat), the one test import, repair and the
//!   remeshers share.
//! - [`queries`]: Euler characteristic, components, boundary loops, normals, areas, lengths.
//! - [`import`]: defect detection on raw arrays, strict and repair import, OBJ read and write.
//! - [`remesh`]: the paper's topology correction, continuous and isotropic remeshing, UV seams
//!   kept, each recording the provenance of every new vertex as a sparse matrix.
//! - [`ops`]: differential operators (Laplacians, mass matrices, curvature, losses, smoothing).
//! - [`spatial`]: BVH closest-point and ray queries.
//! - [`vector`]: 3-vector arithmetic on `[f64; 3]` (`sub`, `dot`, `cross`, `area_vector`, ...),
//!   the same bits wherever it is used.
//! - [`union_find`]: a disjoint-set forest over `u32` elements.
//! - [`raster`]: the paper's R and U operators: rasterization through a camera (face id,
//!   barycentrics, depth per pixel), unwrapping a photo into a UV atlas, rendering, UV maps
//!   sampled at the vertices.
//!
//! The editors allocate and free arrays of megabytes per call. In a loop (a correction every
//! training step) use an allocator that keeps freed memory for reuse, such as mimalloc with
//! `purge_delay` -1 (what the `meshlam` binary uses), or glibc with `MALLOC_MMAP_THRESHOLD_` and
//! `MALLOC_TRIM_THRESHOLD_` raised; `benches/README.md` has the measurement.
//!
//! ```
//! use meshcore::Mesh;
//! let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
//! let mesh = Mesh::from_triangles(positions, &[[0, 1, 2], [2, 1, 3]]).unwrap();
//! assert_eq!(mesh.n_faces(), 2);
//! assert_eq!(mesh.n_edges(), 5);
//! assert!(mesh.validate().is_ok());
//! ```
#![forbid(unsafe_code)]

pub mod arrays;
pub mod attributes;
mod buckets;
pub mod build;
pub mod degeneracy;
pub mod edit;
#[cfg(any(test, feature = "test-support"))]
pub mod generate;
pub mod handles;
pub mod import;
pub mod mesh;
pub mod ops;
pub mod queries;
#[cfg(any(test, feature = "test-support"))]
pub mod random;
pub mod range;
pub mod raster;
pub mod remesh;
pub mod spatial;
#[cfg(test)]
mod test_support;
pub mod union_find;
pub mod validate;
pub mod vector;

pub use attributes::{AttributeError, AttributeRule, AttributeValue, Attributes};
pub use build::BuildError;
pub use edit::{CompactionMaps, EditError, NotAllowed, SlotMoves};
pub use handles::{EdgeId, FaceId, HalfedgeId, VertexId};
pub use mesh::Mesh;
pub use validate::ValidationError;
