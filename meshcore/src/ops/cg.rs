//! Jacobi-preconditioned conjugate gradients for sparse symmetric positive definite systems.
//!
//! Matrix-vector products run rows in parallel; dot products sum fixed-size chunks in
//! parallel and then add the chunk sums in order, so results are bit-identical for any
//! number of threads.

use super::error::OpsError;
use rayon::prelude::*;
use sprs::CsMat;

const CHUNK: usize = 4096;

/// Options of [`conjugate_gradient`].
///
/// ```
/// let o = meshcore::ops::CgOptions::default();
/// assert_eq!(o.max_iterations, 10_000);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgOptions {
    /// Stop when `|b - A x| <= tolerance * |b|`.
    pub tolerance: f64,
    /// Give up after this many iterations (the report says it did not converge).
    pub max_iterations: usize,
}

impl Default for CgOptions {
    fn default() -> Self {
        CgOptions {
            tolerance: 1e-10,
            max_iterations: 10_000,
        }
    }
}

/// How a solve went.
///
/// ```
/// let r = meshcore::ops::CgReport { iterations: 3, relative_residual: 1e-12, converged: true };
/// assert!(r.converged);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgReport {
    /// Iterations run.
    pub iterations: usize,
    /// Final `|b - A x| / |b|` (0 when `b = 0`).
    pub relative_residual: f64,
    /// Whether the tolerance was reached.
    pub converged: bool,
}

/// Deterministic dot product (fixed chunks, ordered sum of chunk sums).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let partial: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>())
        .collect();
    partial.iter().sum()
}

/// `y = A x`, rows in parallel.
pub(crate) fn spmv(a: &CsMat<f64>, x: &[f64], y: &mut [f64]) {
    let indptr = a.indptr();
    let indptr = indptr.raw_storage();
    let (idx, val) = (a.indices(), a.data());
    y.par_iter_mut()
        .with_min_len(1024)
        .enumerate()
        .for_each(|(i, yi)| {
            let mut s = 0.0;
            for k in indptr[i]..indptr[i + 1] {
                s += val[k] * x[idx[k]];
            }
            *yi = s;
        });
}

/// Solves `A x = b` for a symmetric positive definite CSR matrix `A`, starting from `x` (its
/// content on entry is the initial guess), with a Jacobi preconditioner.
///
/// Errors: shape mismatch, a non-finite value in `b` or `x`, or a non-positive diagonal entry
/// (the matrix cannot be SPD), naming the row.
///
/// ```
/// use meshcore::ops::{conjugate_gradient, CgOptions, CsMat};
/// let a = CsMat::new((2, 2), vec![0, 2, 4], vec![0, 1, 0, 1], vec![4.0, 1.0, 1.0, 3.0]);
/// let mut x = vec![0.0; 2];
/// let r = conjugate_gradient(&a, &[1.0, 2.0], &mut x, CgOptions::default()).unwrap();
/// assert!(r.converged);
/// assert!((x[0] - 1.0 / 11.0).abs() < 1e-12 && (x[1] - 7.0 / 11.0).abs() < 1e-12);
/// ```
pub fn conjugate_gradient(
    a: &CsMat<f64>,
    b: &[f64],
    x: &mut [f64],
    options: CgOptions,
) -> Result<CgReport, OpsError> {
    let n = b.len();
    if a.rows() != n || a.cols() != n || !a.is_csr() {
        return Err(OpsError::Shape {
            what: "CG matrix (square CSR, rows = len(b))",
            expected: n,
            got: a.rows(),
        });
    }
    if x.len() != n {
        return Err(OpsError::Shape {
            what: "CG solution vector",
            expected: n,
            got: x.len(),
        });
    }
    if options.tolerance.is_nan() || options.tolerance < 0.0 {
        return Err(OpsError::Parameter {
            name: "tolerance",
            reason: format!("must be >= 0, got {}", options.tolerance),
        });
    }
    if let Some(i) = b.iter().position(|v| !v.is_finite()) {
        return Err(OpsError::Parameter {
            name: "b",
            reason: format!("entry {i} is not finite"),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(OpsError::Parameter {
            name: "x",
            reason: format!("entry {i} is not finite"),
        });
    }
    let mut inv_diag = vec![0.0; n];
    for (i, row) in a.outer_iterator().enumerate() {
        let d = row.get(i).copied().unwrap_or(0.0);
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err(OpsError::NotPositiveDefinite { row: i, value: d });
        }
        inv_diag[i] = 1.0 / d;
    }
    let bnorm = dot(b, b).sqrt();
    let mut r = vec![0.0; n];
    spmv(a, x, &mut r);
    r.par_iter_mut()
        .zip(b.par_iter())
        .for_each(|(ri, bi)| *ri = bi - *ri);
    if bnorm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Ok(CgReport {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        });
    }
    let mut z: Vec<f64> = r.iter().zip(&inv_diag).map(|(ri, di)| ri * di).collect();
    let mut p = z.clone();
    let mut ap = vec![0.0; n];
    let mut rz = dot(&r, &z);
    let mut rel = dot(&r, &r).sqrt() / bnorm;
    let mut it = 0;
    while rel > options.tolerance && it < options.max_iterations {
        spmv(a, &p, &mut ap);
        let pap = dot(&p, &ap);
        if pap.is_nan() || pap <= 0.0 {
            // Breakdown: the matrix is not positive definite along p (or p vanished).
            break;
        }
        let alpha = rz / pap;
        x.par_iter_mut()
            .zip(p.par_iter())
            .for_each(|(xi, pi)| *xi += alpha * pi);
        r.par_iter_mut()
            .zip(ap.par_iter())
            .for_each(|(ri, api)| *ri -= alpha * api);
        z.par_iter_mut()
            .zip(r.par_iter().zip(inv_diag.par_iter()))
            .for_each(|(zi, (ri, di))| *zi = ri * di);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        p.par_iter_mut()
            .zip(z.par_iter())
            .for_each(|(pi, zi)| *pi = zi + beta * *pi);
        rel = dot(&r, &r).sqrt() / bnorm;
        it += 1;
    }
    Ok(CgReport {
        iterations: it,
        relative_residual: rel,
        converged: rel <= options.tolerance,
    })
}
