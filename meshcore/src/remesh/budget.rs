//! What a refinement may produce: the output estimate the topology correction and the
//! isotropic remesher check before any work, and the shortest edge the coordinates resolve.
//!
//! ```
//! use meshcore::remesh::budget::{estimated_faces, resolution_floor};
//! use meshcore::{generate, Mesh};
//! let (v, f) = generate::grid(1, 1);
//! let m = Mesh::from_triangles(v, &f).unwrap();
//! // A unit square in edges of 0.01: 2 * 1 / (sqrt(3) / 4 * 1e-4) = 46188 faces from its area,
//! // 2 * 536 from the splits of its five edges, and its 2 faces.
//! let n = estimated_faces(&m, 0.01);
//! assert!((n - 47262.7).abs() < 1.0, "{n}");
//! // Coordinates up to 1 are spaced 2.2e-16 apart: edges down to 2^10 times that resolve.
//! assert_eq!(resolution_floor(&m), (1.0, 1024.0 * f64::EPSILON));
//! ```

use crate::mesh::Mesh;
use crate::vector::{cross, dot, sub};

/// The default limit on output faces: about 10 GB of working memory.
pub const DEFAULT_MAX_FACES: usize = 20_000_000;

/// Working memory per output face of the correction or the remesher (measured peak, rounded
/// up).
const BYTES_PER_FACE: f64 = 500.0;

/// The spacing of the edge length accepted over the spacing of the coordinates.
const RESOLUTION_FACTOR: f64 = 1024.0;

/// An estimate of the faces of `mesh` refined until no edge is longer than `edge`: the input
/// faces, plus twice the area in equilateral faces of side `edge` (a split-only refinement
/// makes faces about half that size), plus two per split of every edge longer than `edge`
/// (what long thin faces need beyond their area). Areas are computed in units of `edge`, so
/// neither a mesh at 1e-154 (whose squared lengths underflow) nor one at 1e30 loses its
/// estimate. Non-finite terms are left out.
pub fn estimated_faces(mesh: &Mesh, edge: f64) -> f64 {
    // The area in units of edge^2.
    let mut area = 0.0;
    let unit = |p: [f64; 3]| p.map(|x| x / edge);
    for f in mesh.faces() {
        let [a, b, c] = mesh.face_vertices(f).map(|v| mesh.position(v));
        let n = cross(unit(sub(b, a)), unit(sub(c, a)));
        let x = 0.5 * dot(n, n).sqrt();
        if x.is_finite() {
            area += x;
        }
    }
    let mut splits = 0.0;
    for e in mesh.edges() {
        let l = mesh.edge_length(e) / edge;
        if l.is_finite() && l > 1.0 {
            splits += l - 1.0;
        }
    }
    mesh.n_faces() as f64 + 2.0 * area / (3f64.sqrt() / 4.0) + 2.0 * splits
}

/// The largest coordinate magnitude of the live vertices and the shortest edge length the
/// refinement accepts there: 2^10 times the spacing of `f64` at that magnitude (below it,
/// midpoints round onto the coordinate grid and splits stop shortening edges).
pub fn resolution_floor(mesh: &Mesh) -> (f64, f64) {
    let magnitude = mesh
        .vertices()
        .flat_map(|v| mesh.position(v))
        .map(f64::abs)
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max);
    let spacing = if magnitude > 0.0 {
        f64::from_bits(magnitude.to_bits() + 1) - magnitude
    } else {
        f64::MIN_POSITIVE
    };
    (magnitude, RESOLUTION_FACTOR * spacing)
}

/// The memory `faces` output faces need, as text ("4.2 GB").
pub(crate) fn memory_text(faces: f64) -> String {
    let bytes = faces * BYTES_PER_FACE;
    if bytes >= 1e15 {
        format!("{:.1e} GB", bytes / 1e9)
    } else if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else {
        format!("{:.0} MB", (bytes / 1e6).max(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate;

    #[test]
    fn the_estimate_does_not_depend_on_the_scale() {
        let (v, f) = generate::icosphere(1);
        let at = |k: i32| {
            let s = 2f64.powi(k);
            let m = Mesh::from_triangles(v.iter().map(|p| p.map(|x| x * s)).collect(), &f).unwrap();
            estimated_faces(&m, 0.01 * s)
        };
        let unit = at(0);
        assert!(unit.is_finite() && unit > 80.0);
        // Squared lengths underflow at 2^-513 and would be near the top of f64 at 2^100: the
        // estimate is the same number (scaling by powers of two is exact).
        for k in [-513, -300, 60, 100] {
            assert_eq!(at(k), unit, "scale 2^{k}");
        }
    }
}
