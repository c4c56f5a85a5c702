//! Differential operators on triangle meshes: Laplacians, mass matrices, normals, curvature,
//! the Laplacian regularisation loss and smoothing.
//!
//! Everything works on plain arrays: positions `&[[f64; 3]]` and faces `&[[u32; 3]]` (a
//! compacted [`Mesh`](crate::Mesh) gives them through `to_triangles()`). Conventions follow
//! libigl: Laplacians are negative semi-definite (`L_ii = -sum_j L_ij`), per-face quantities
//! are ordered by the edge opposite each corner (`[1,2], [2,0], [0,1]`).
//!
//! Catalogue (one concept per module):
//! - [`error`]: [`OpsError`], the typed error of every entry point, and input validation.
//! - [`geometry`]: edge lengths, double areas, face areas, internal angles.
//! - [`adjacency`]: the vertex adjacency pattern shared by every sparse operator.
//! - [`laplacian`]: uniform, mean-of-neighbours and cotangent Laplacians.
//! - [`intrinsic`]: the intrinsic-Delaunay cotangent Laplacian (edge flips on lengths).
//! - [`mass`]: barycentric and Voronoi (hybrid Meyer) mass matrices.
//! - [`normals`]: per-face and per-vertex normals (uniform, area, angle weighting).
//! - [`curvature`]: Gaussian curvature (angle defect) and the mean-curvature normal.
//! - [`lap_loss`]: the Laplacian loss with its exact gradient, batched, `f32` and `f64`.
//! - [`cg`]: Jacobi-preconditioned conjugate gradients.
//! - [`smoothing`]: explicit and implicit Laplacian smoothing.
//!
//! ```
//! use meshcore::ops;
//! // A regular tetrahedron: every cotangent weight is 1/sqrt(3).
//! let v = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
//! let f = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
//! let (l, report) = ops::cotan_laplacian(&v, &f).unwrap();
//! assert_eq!(report.clamped_entries, 0);
//! assert!((l.get(0, 1).unwrap() - 1.0 / 3f64.sqrt()).abs() < 1e-12);
//! assert!((l.get(0, 0).unwrap() + 3f64.sqrt()).abs() < 1e-12);
//! ```

pub mod adjacency;
pub mod cg;
pub mod curvature;
pub mod error;
pub mod geometry;
pub mod intrinsic;
pub mod lap_loss;
pub mod laplacian;
pub mod mass;
pub mod normals;
pub mod smoothing;

pub use adjacency::Adjacency;
pub use cg::{conjugate_gradient, CgOptions, CgReport};
pub use curvature::{gaussian_curvature, mean_curvature_normal};
pub use error::OpsError;
pub use geometry::{double_areas, edge_lengths, face_areas, internal_angles};
pub use intrinsic::{intrinsic_delaunay_cotan_laplacian, IntrinsicReport};
pub use lap_loss::{LapLossKind, LaplacianLoss, LossScalar};
pub use laplacian::{
    cotan_laplacian, cotan_laplacian_with, mean_neighbour_laplacian, uniform_laplacian,
    CotanOptions, CotanReport,
};
pub use mass::{mass_matrix, MassKind};
pub use normals::{face_normals, vertex_normals, NormalWeighting};
pub use smoothing::{explicit_smooth, implicit_smooth, SmoothKind};
pub use sprs::CsMat;

#[cfg(test)]
mod tests;
