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
//! - [`generate`]: grids, icospheres, tori for tests and benchmarks.
//! - [`queries`]: Euler characteristic, components, boundary loops, normals, areas, lengths.
//! - [`import`]: defect detection on raw arrays, strict and repair import, OBJ read and write.
//! - [`remesh`]: topology correction with provenance matrices.
//! - [`ops`]: differential operators (Laplacians, mass matrices, curvature, losses, smoothing).
//! - [`spatial`]: BVH closest-point and ray queries.
//! - [`raster`]: rasterization through a camera (face id, barycentrics, depth per pixel).
//!
//! Calling the editors in a loop (a correction every training step): they allocate and free
//! arrays of megabytes per call. With glibc's default allocator, freed memory of that size goes
//! back to the kernel and faults in again, zeroed, on the next call: the topology correction of
//! the procedural head took 14.4 to 14.8 ms that way against 7.6 to 9.6 ms with
//! `MALLOC_MMAP_THRESHOLD_` and `MALLOC_TRIM_THRESHOLD_` set to 1e9 (the same binary, 200 calls).
//! An allocator that keeps freed memory, such as mimalloc with `purge_delay` -1 (what the
//! `meshlam` binary uses), or those two glibc settings, avoid it.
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

pub mod attributes;
pub mod build;
pub mod edit;
pub mod generate;
pub mod handles;
pub mod import;
pub mod mesh;
pub mod ops;
pub mod queries;
pub mod raster;
pub mod remesh;
pub mod spatial;
mod union_find;
pub mod validate;

pub use attributes::{AttributeError, AttributeRule, AttributeValue, Attributes};
pub use build::BuildError;
pub use edit::{CompactionMaps, EditError, NotAllowed, SlotMoves};
pub use handles::{EdgeId, FaceId, HalfedgeId, VertexId};
pub use mesh::Mesh;
pub use validate::ValidationError;
