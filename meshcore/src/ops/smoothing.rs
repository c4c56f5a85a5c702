//! Laplacian smoothing: explicit steps `x += lambda (W x - x)` with row-normalised uniform or
//! cotangent weights, and implicit smoothing `(M - lambda L) x = M x0` (cotangent `L`, Voronoi
//! `M`) solved per coordinate by Jacobi-preconditioned conjugate gradients.

use super::adjacency::Adjacency;
use super::cg::{conjugate_gradient, CgOptions, CgReport};
use super::error::OpsError;
use super::lap_loss::LaplacianLoss;
use super::laplacian::{assemble_cotan, cotan_entries, CotanOptions};
use super::mass::{vertex_masses, MassKind};
use crate::arrays::check_arrays;
use rayon::prelude::*;

/// Neighbour weights of explicit smoothing.
///
/// ```
/// assert_ne!(meshcore::ops::SmoothKind::Uniform, meshcore::ops::SmoothKind::Cotan);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SmoothKind {
    /// Mean of the neighbours.
    Uniform,
    /// Cotangent weights of the input positions, normalised per row (rows whose weights do not
    /// sum to a positive value use uniform weights).
    Cotan,
}

fn check_lambda(lambda: f64) -> Result<(), OpsError> {
    if lambda.is_nan() || lambda < 0.0 || !lambda.is_finite() {
        return Err(OpsError::Parameter {
            name: "lambda",
            reason: format!("must be finite and >= 0, got {lambda}"),
        });
    }
    Ok(())
}

/// `iterations` explicit steps `x_i += lambda (sum_j w_ij x_j - x_i)`; weights are fixed from
/// the input positions. Isolated vertices do not move.
///
/// ```
/// use meshcore::ops::{explicit_smooth, SmoothKind};
/// let v = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
/// let s = explicit_smooth(&v, &[[0, 1, 2]], SmoothKind::Uniform, 1.0, 1).unwrap();
/// assert_eq!(s[0], [1.0, 1.0, 0.0]);
/// ```
pub fn explicit_smooth(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    kind: SmoothKind,
    lambda: f64,
    iterations: usize,
) -> Result<Vec<[f64; 3]>, OpsError> {
    check_arrays(positions, faces)?;
    check_lambda(lambda)?;
    // K = I - W is exactly the loss operator; a step is x -= lambda K x.
    let k = match kind {
        SmoothKind::Uniform => LaplacianLoss::uniform(positions.len(), faces)?,
        SmoothKind::Cotan => LaplacianLoss::cotangent(positions, faces)?,
    };
    let mut x = positions.to_vec();
    for _ in 0..iterations {
        let r = k.residuals(&x);
        x.par_iter_mut().zip(r.par_iter()).for_each(|(p, ri)| {
            for d in 0..3 {
                p[d] -= lambda * ri[d];
            }
        });
    }
    Ok(x)
}

/// Implicit (backward Euler) smoothing: solves `(M - lambda L) x = M x0` for each coordinate.
/// Vertices with zero mass (isolated, or only on degenerate faces) are kept in place.
///
/// ```
/// use meshcore::ops::{implicit_smooth, CgOptions};
/// let v = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
/// let f = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
/// let (x, reports) = implicit_smooth(&v, &f, 0.1, CgOptions::default()).unwrap();
/// assert!(reports.iter().all(|r| r.converged));
/// // The tetrahedron shrinks towards its centre, uniformly.
/// assert!(x[0][0] < 1.0 && x[0][0] > 0.0);
/// ```
pub fn implicit_smooth(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    lambda: f64,
    options: CgOptions,
) -> Result<(Vec<[f64; 3]>, [CgReport; 3]), OpsError> {
    check_arrays(positions, faces)?;
    check_lambda(lambda)?;
    let n = positions.len();
    let adj = Adjacency::new(n, faces)?;
    let (entries, _) = cotan_entries(positions, faces, CotanOptions::default())?;
    let mut a = assemble_cotan(&adj, faces, &entries);
    let m = vertex_masses(positions, faces, MassKind::Voronoi)?;
    let pinned: Vec<bool> = m.iter().map(|&mi| mi.is_nan() || mi <= 0.0).collect();
    // A = M - lambda L; a pinned row becomes the identity row (x_i = x0_i) and its column
    // entries in other rows move to the right-hand side.
    let indptr = a.indptr().raw_storage().to_vec();
    let indices = a.indices().to_vec();
    let mut rhs_fix = vec![[0.0f64; 3]; n];
    {
        let data = a.data_mut();
        for i in 0..n {
            for k in indptr[i]..indptr[i + 1] {
                let j = indices[k];
                let lij = data[k];
                if pinned[i] {
                    data[k] = if i == j { 1.0 } else { 0.0 };
                } else if pinned[j] && i != j {
                    for d in 0..3 {
                        rhs_fix[i][d] += lambda * lij * positions[j][d];
                    }
                    data[k] = 0.0;
                } else {
                    data[k] = if i == j {
                        m[i] - lambda * lij
                    } else {
                        -lambda * lij
                    };
                }
            }
        }
    }
    let mut out = vec![[0.0f64; 3]; n];
    let mut reports = [CgReport {
        iterations: 0,
        relative_residual: 0.0,
        converged: true,
    }; 3];
    let results: Vec<Result<(Vec<f64>, CgReport), OpsError>> = (0..3)
        .into_par_iter()
        .map(|d| {
            let b: Vec<f64> = (0..n)
                .map(|i| {
                    if pinned[i] {
                        positions[i][d]
                    } else {
                        m[i] * positions[i][d] + rhs_fix[i][d]
                    }
                })
                .collect();
            let mut x: Vec<f64> = positions.iter().map(|p| p[d]).collect();
            let r = conjugate_gradient(&a, &b, &mut x, options)?;
            Ok((x, r))
        })
        .collect();
    for (d, res) in results.into_iter().enumerate() {
        let (x, r) = res?;
        reports[d] = r;
        for i in 0..n {
            out[i][d] = x[i];
        }
    }
    Ok((out, reports))
}
