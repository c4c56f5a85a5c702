//! Per-face and per-vertex normals (libigl `per_face_normals`, `per_vertex_normals`).

use super::error::OpsError;
use super::geometry::{angles_from_squared, corners, squared_lengths};
use crate::arrays::check_arrays;
use crate::vector::{area_vector, norm, unit};
use rayon::prelude::*;

/// How face normals are weighted into a vertex normal.
///
/// ```
/// assert_eq!(meshcore::ops::NormalWeighting::default(), meshcore::ops::NormalWeighting::Angle);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NormalWeighting {
    /// Every incident face counts the same.
    Uniform,
    /// Weighted by face area.
    Area,
    /// Weighted by the internal angle at the vertex (libigl's default).
    #[default]
    Angle,
}

/// Unit normal of every face (right-hand rule on the corner order); a zero-area face gets
/// `[0, 0, 0]`.
///
/// ```
/// let n = meshcore::ops::face_normals(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).unwrap();
/// assert_eq!(n[0], [0.0, 0.0, 1.0]);
/// ```
pub fn face_normals(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Vec<[f64; 3]>, OpsError> {
    check_arrays(positions, faces)?;
    Ok(faces
        .par_iter()
        .with_min_len(4096)
        .map(|&f| {
            let p = corners(positions, f);
            unit(area_vector(p))
        })
        .collect())
}

/// Unit normal of every vertex: the weighted sum of its faces' unit normals, normalised; a
/// vertex with no (non-degenerate) incident face gets `[0, 0, 0]`.
///
/// ```
/// use meshcore::ops::{vertex_normals, NormalWeighting};
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0, 5.0, 5.0]];
/// let n = vertex_normals(&v, &[[0, 1, 2]], NormalWeighting::Area).unwrap();
/// assert_eq!(n[0], [0.0, 0.0, 1.0]);
/// assert_eq!(n[3], [0.0, 0.0, 0.0]);
/// ```
pub fn vertex_normals(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    weighting: NormalWeighting,
) -> Result<Vec<[f64; 3]>, OpsError> {
    check_arrays(positions, faces)?;
    // Weighted face normal per corner, computed in parallel ...
    let per: Vec<[[f64; 3]; 3]> = faces
        .par_iter()
        .with_min_len(4096)
        .map(|&f| {
            let p = corners(positions, f);
            let c = area_vector(p);
            let n = unit(c);
            let w = match weighting {
                NormalWeighting::Uniform => [1.0; 3],
                NormalWeighting::Area => [norm(c); 3],
                NormalWeighting::Angle => angles_from_squared(squared_lengths(p)),
            };
            [0, 1, 2].map(|k| n.map(|x| x * w[k]))
        })
        .collect();
    // ... then accumulated in face order (deterministic for any thread count).
    let mut acc = vec![[0.0f64; 3]; positions.len()];
    for (f, q) in faces.iter().zip(&per) {
        for k in 0..3 {
            let a = &mut acc[f[k] as usize];
            for d in 0..3 {
                a[d] += q[k][d];
            }
        }
    }
    Ok(acc.into_par_iter().map(unit).collect())
}
