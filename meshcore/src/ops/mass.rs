//! Lumped (diagonal) mass matrices equal to libigl `massmatrix`: barycentric (a third of each
//! incident face's area) and Voronoi (Meyer et al.'s hybrid: circumcentric Voronoi areas in
//! non-obtuse triangles, half / quarter splits in obtuse ones).

use super::adjacency::has_repeat;
use super::adjacency::to_csr;
use super::error::OpsError;
use super::geometry::{corners, double_area_from_lengths, squared_lengths};
use crate::arrays::check_arrays;
use rayon::prelude::*;
use sprs::CsMat;

/// Which lumped mass matrix.
///
/// ```
/// assert_ne!(meshcore::ops::MassKind::Barycentric, meshcore::ops::MassKind::Voronoi);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MassKind {
    /// `A / 3` per incident face.
    Barycentric,
    /// Hybrid Voronoi areas (libigl `MASSMATRIX_TYPE_VORONOI`).
    Voronoi,
}

/// The per-corner mass contributions of one face for the chosen kind, from its squared
/// lengths (libigl's formulas, lengths-based double area). Degenerate faces give zeros.
#[inline]
pub(crate) fn corner_masses(l2: [f64; 3], kind: MassKind) -> [f64; 3] {
    let l = l2.map(f64::sqrt);
    let dbl = double_area_from_lengths(l);
    if dbl <= 0.0 || !dbl.is_finite() {
        return [0.0; 3];
    }
    match kind {
        MassKind::Barycentric => [dbl / 6.0; 3],
        MassKind::Voronoi => {
            let cos = [
                (l2[2] + l2[1] - l2[0]) / (l[1] * l[2] * 2.0),
                (l2[0] + l2[2] - l2[1]) / (l[2] * l[0] * 2.0),
                (l2[1] + l2[0] - l2[2]) / (l[0] * l[1] * 2.0),
            ];
            for k in 0..3 {
                if cos[k] < 0.0 {
                    let mut q = [0.125 * dbl; 3];
                    q[k] = 0.25 * dbl;
                    return q;
                }
            }
            // Barycentric coordinates of the circumcenter, normalised to sum 1.
            let mut b = [cos[0] * l[0], cos[1] * l[1], cos[2] * l[2]];
            let s = b[0] + b[1] + b[2];
            for x in &mut b {
                *x /= s;
            }
            let p = b.map(|x| x * dbl * 0.5);
            [
                (p[1] + p[2]) * 0.5,
                (p[2] + p[0]) * 0.5,
                (p[0] + p[1]) * 0.5,
            ]
        }
    }
}

/// Per-vertex lumped masses (the diagonal of [`mass_matrix`]).
///
/// ```
/// use meshcore::ops::{mass::vertex_masses, MassKind};
/// // An obtuse triangle of area 1: Voronoi masses [0.25, 0.25, 0.5].
/// let v = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]];
/// let m = vertex_masses(&v, &[[0, 1, 2]], MassKind::Voronoi).unwrap();
/// assert!((m[0] - 0.25).abs() < 1e-15 && (m[2] - 0.5).abs() < 1e-15);
/// ```
pub fn vertex_masses(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    kind: MassKind,
) -> Result<Vec<f64>, OpsError> {
    check_arrays(positions, faces)?;
    let per: Vec<[f64; 3]> = faces
        .par_iter()
        .with_min_len(4096)
        .map(|&f| {
            if has_repeat(f) {
                [0.0; 3]
            } else {
                corner_masses(squared_lengths(corners(positions, f)), kind)
            }
        })
        .collect();
    // Accumulated in face order, so the sum is the same for any thread count.
    let mut m = vec![0.0; positions.len()];
    for (f, q) in faces.iter().zip(&per) {
        for k in 0..3 {
            m[f[k] as usize] += q[k];
        }
    }
    Ok(m)
}

/// The diagonal mass matrix (libigl `massmatrix` with the barycentric or Voronoi type).
///
/// ```
/// use meshcore::ops::{mass_matrix, MassKind};
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let m = mass_matrix(&v, &[[0, 1, 2]], MassKind::Barycentric).unwrap();
/// assert!((m.get(2, 2).unwrap() - 1.0 / 6.0).abs() < 1e-15);
/// ```
pub fn mass_matrix(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    kind: MassKind,
) -> Result<CsMat<f64>, OpsError> {
    let m = vertex_masses(positions, faces, kind)?;
    let n = m.len();
    Ok(to_csr(n, (0..=n).collect(), (0..n).collect(), m))
}
