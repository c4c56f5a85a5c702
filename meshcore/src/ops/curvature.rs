//! Gaussian curvature as the raw angle defect (libigl `gaussian_curvature`) and the
//! mean-curvature normal `H n = -1/2 M^-1 L x` (cotangent Laplacian, Voronoi mass).

use super::error::OpsError;
use super::geometry::{angles_from_squared, corners, squared_lengths};
use super::laplacian::cotan_laplacian;
use super::mass::{vertex_masses, MassKind};
use crate::arrays::check_arrays;
use rayon::prelude::*;

/// The angle defect `2 pi - sum of incident angles` of every vertex, not divided by any area
/// (libigl's convention; boundary vertices get the same formula). Sums to `2 pi chi` on a
/// closed mesh.
///
/// ```
/// let v = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
/// let f = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
/// let k = meshcore::ops::gaussian_curvature(&v, &f).unwrap();
/// assert!((k[0] - std::f64::consts::PI).abs() < 1e-12); // 2 pi - 3 * pi / 3
/// ```
pub fn gaussian_curvature(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
) -> Result<Vec<f64>, OpsError> {
    check_arrays(positions, faces)?;
    let angles: Vec<[f64; 3]> = faces
        .par_iter()
        .with_min_len(4096)
        .map(|&f| angles_from_squared(squared_lengths(corners(positions, f))))
        .collect();
    let mut k = vec![2.0 * std::f64::consts::PI; positions.len()];
    for (f, a) in faces.iter().zip(&angles) {
        for c in 0..3 {
            k[f[c] as usize] -= a[c];
        }
    }
    Ok(k)
}

/// The mean-curvature normal `H n = -1/2 M^-1 L x` per vertex (`L` the cotangent Laplacian,
/// `M` the Voronoi mass); `H` is the mean of the principal curvatures, so a unit sphere gives
/// the outward unit normal. A vertex with zero mass gets `[0, 0, 0]`.
///
/// ```
/// // Regular tetrahedron: by symmetry H n points away from the centre.
/// let v = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
/// let f = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
/// let hn = meshcore::ops::mean_curvature_normal(&v, &f).unwrap();
/// assert!(hn[0][0] > 0.0 && (hn[0][0] - hn[0][1]).abs() < 1e-12);
/// ```
pub fn mean_curvature_normal(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
) -> Result<Vec<[f64; 3]>, OpsError> {
    check_arrays(positions, faces)?;
    let (l, _) = cotan_laplacian(positions, faces)?;
    let m = vertex_masses(positions, faces, MassKind::Voronoi)?;
    let out = l
        .outer_iterator()
        .enumerate()
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(i, row)| {
            let mut s = [0.0f64; 3];
            for (j, &w) in row.iter() {
                for d in 0..3 {
                    s[d] += w * positions[j][d];
                }
            }
            if m[i] > 0.0 {
                s.map(|x| -0.5 * x / m[i])
            } else {
                [0.0; 3]
            }
        })
        .collect();
    Ok(out)
}
