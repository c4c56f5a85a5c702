//! Differential operators on triangle meshes: Laplacians, mass matrices, normals, curvature,
//! the Laplacian regularisation loss and smoothing.
