//! Inputs the unit tests of several modules build alike.

use crate::generate::Triangles;
use crate::mesh::Mesh;

/// The mesh of `t` (which must build).
pub(crate) fn mesh(t: Triangles) -> Mesh {
    Mesh::from_triangles(t.0, &t.1).unwrap()
}

/// The mean edge length of `m`.
pub(crate) fn mean_edge(m: &Mesh) -> f64 {
    m.edges().map(|e| m.edge_length(e)).sum::<f64>() / m.n_edges() as f64
}

/// A unit right triangle in the plane z = 0 with its right angle at `(x, 0, 0)`: far from the
/// origin its coordinates are coarser than its edges allow to split.
pub(crate) fn shifted_unit_triangle(x: f64) -> Mesh {
    let v = vec![[x, 0.0, 0.0], [x + 1.0, 0.0, 0.0], [x, 1.0, 0.0]];
    Mesh::from_triangles(v, &[[0, 1, 2]]).unwrap()
}
