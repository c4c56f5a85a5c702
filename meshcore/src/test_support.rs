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

/// The tests' pseudo-random numbers: a 64-bit linear congruential generator.
pub(crate) struct Lcg(pub(crate) u64);

impl Lcg {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// Uniform in `[0, 1)`.
    pub(crate) fn next(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[-s, s)^3`.
    pub(crate) fn point(&mut self, s: f64) -> [f64; 3] {
        [0, 1, 2].map(|_| s * (2.0 * self.next() - 1.0))
    }
}
