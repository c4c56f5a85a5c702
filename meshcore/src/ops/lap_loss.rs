//! The Laplacian regularisation loss of MeshLAM, `L_lap = sum_i |v_i - mean_{j in N(i)} v_j|^2`,
//! and a cotangent-weighted variant, with the exact gradient, for one mesh or a batch of
//! meshes sharing one topology (`B x N x 3`, `f32` or `f64`).
//!
//! Both variants are `|K v|^2` for a fixed sparse matrix `K` (`K = I - W`, `W` row-stochastic
//! neighbour weights), so the gradient is exactly `2 K^T K v`. The cotangent weights are
//! computed once from reference positions (e.g. the template) and held fixed, so the loss stays
//! a quadratic form of the vertices. A row whose cotangent weights do not sum to a positive
//! value (many obtuse angles) falls back to uniform weights and is counted in
//! [`LaplacianLoss::fallback_rows`]. Values are accumulated in `f64` whatever the input type;
//! the sum over vertices adds fixed-size chunk sums in order, so the result is bit-identical
//! for any thread count and between the single and batched entry points.

use super::adjacency::Adjacency;
use super::error::OpsError;
use super::laplacian::{assemble_cotan, cotan_entries, CotanOptions};
use crate::arrays::check_faces;
use crate::buckets::Buckets;
use rayon::prelude::*;

const CHUNK: usize = 4096;

/// Scalar types the loss accepts (`f32`, `f64`).
///
/// ```
/// use meshcore::ops::LossScalar;
/// assert_eq!(<f32 as LossScalar>::from_f64(0.5).to_f64(), 0.5);
/// ```
pub trait LossScalar: Copy + Send + Sync + 'static {
    /// Widens to `f64`.
    fn to_f64(self) -> f64;
    /// Narrows from `f64` (rounding to nearest for `f32`).
    fn from_f64(v: f64) -> Self;
}

impl LossScalar for f64 {
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
}

impl LossScalar for f32 {
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

/// Which neighbour weights the loss uses.
///
/// ```
/// assert_ne!(meshcore::ops::LapLossKind::Uniform, meshcore::ops::LapLossKind::Cotan);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LapLossKind {
    /// The paper's loss: the plain mean of the neighbours.
    Uniform,
    /// Cotangent weights from reference positions, normalised per row.
    Cotan,
}

/// A Laplacian loss bound to one topology.
///
/// ```
/// use meshcore::ops::LaplacianLoss;
/// // One triangle: each vertex minus the mean of the other two.
/// let loss = LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap();
/// let v = [[0.0f64, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
/// let mut g = [[0.0f64; 3]; 3];
/// let value = loss.value_and_grad(&v, &mut g).unwrap();
/// // residuals (-1, -1, 0), (2, -1, 0), (-1, 2, 0): 2 + 5 + 5
/// assert!((value - 12.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct LaplacianLoss {
    n: usize,
    k_ptr: Vec<usize>,
    k_idx: Vec<u32>,
    k_val: Vec<f64>,
    /// The transpose of K: per column `j`, its `(row, weight)` entries by ascending row.
    kt: Buckets<(u32, f64)>,
    fallback_rows: usize,
}

impl LaplacianLoss {
    /// The paper's loss (uniform mean of the neighbours). Isolated vertices contribute 0.
    ///
    /// ```
    /// let loss = meshcore::ops::LaplacianLoss::uniform(4, &[[0, 1, 2]]).unwrap();
    /// assert_eq!(loss.n_vertices(), 4);
    /// ```
    pub fn uniform(n_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, OpsError> {
        let adj = Adjacency::new(n_vertices, faces)?;
        let rows: Vec<Vec<(u32, f64)>> = (0..n_vertices).map(|i| uniform_row(&adj, i)).collect();
        Ok(Self::from_rows(n_vertices, rows, 0))
    }

    /// The cotangent-weighted variant with weights from `reference` positions.
    ///
    /// ```
    /// let v = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
    /// let f = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
    /// let loss = meshcore::ops::LaplacianLoss::cotangent(&v, &f).unwrap();
    /// assert_eq!(loss.fallback_rows(), 0);
    /// ```
    pub fn cotangent(reference: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Self, OpsError> {
        let n = reference.len();
        check_faces(n, faces)?;
        let adj = Adjacency::new(n, faces)?;
        let (entries, _) = cotan_entries(reference, faces, CotanOptions::default())?;
        let l = assemble_cotan(&adj, faces, &entries);
        let mut fallback = 0;
        let rows: Vec<Vec<(u32, f64)>> = l
            .outer_iterator()
            .enumerate()
            .map(|(i, row)| {
                let w: f64 = -row.get(i).copied().unwrap_or(0.0);
                let abs: f64 = row
                    .iter()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, x)| x.abs())
                    .sum();
                if adj.degree(i) > 0 && w > 1e-12 * abs && w.is_finite() {
                    row.iter()
                        .map(|(j, &x)| (j as u32, if j == i { 1.0 } else { -x / w }))
                        .collect()
                } else {
                    if adj.degree(i) > 0 {
                        fallback += 1;
                    }
                    uniform_row(&adj, i)
                }
            })
            .collect();
        Ok(Self::from_rows(n, rows, fallback))
    }

    /// Builds the loss for `kind` (reference positions are needed only for [`LapLossKind::Cotan`]).
    ///
    /// ```
    /// use meshcore::ops::{LapLossKind, LaplacianLoss};
    /// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// assert!(LaplacianLoss::new(LapLossKind::Cotan, &v, &[[0, 1, 2]]).is_ok());
    /// ```
    pub fn new(
        kind: LapLossKind,
        reference: &[[f64; 3]],
        faces: &[[u32; 3]],
    ) -> Result<Self, OpsError> {
        match kind {
            LapLossKind::Uniform => Self::uniform(reference.len(), faces),
            LapLossKind::Cotan => Self::cotangent(reference, faces),
        }
    }

    fn from_rows(n: usize, rows: Vec<Vec<(u32, f64)>>, fallback_rows: usize) -> Self {
        let mut k_ptr = Vec::with_capacity(n + 1);
        k_ptr.push(0);
        let mut k_idx = Vec::new();
        let mut k_val = Vec::new();
        for r in &rows {
            for &(j, x) in r {
                k_idx.push(j);
                k_val.push(x);
            }
            k_ptr.push(k_idx.len());
        }
        let kt = Buckets::from_pairs(
            n,
            (0u32..)
                .zip(&rows)
                .flat_map(|(i, r)| r.iter().map(move |&(j, x)| (j, (i, x)))),
        );
        LaplacianLoss {
            n,
            k_ptr,
            k_idx,
            k_val,
            kt,
            fallback_rows,
        }
    }

    /// Number of vertices of the topology.
    ///
    /// ```
    /// assert_eq!(meshcore::ops::LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap().n_vertices(), 3);
    /// ```
    pub fn n_vertices(&self) -> usize {
        self.n
    }

    /// Rows of the cotangent variant that fell back to uniform weights (0 for uniform).
    ///
    /// ```
    /// assert_eq!(meshcore::ops::LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap().fallback_rows(), 0);
    /// ```
    pub fn fallback_rows(&self) -> usize {
        self.fallback_rows
    }

    #[inline]
    fn residual_row<T: LossScalar>(&self, v: &[[T; 3]], i: usize) -> [f64; 3] {
        let mut s = [0.0f64; 3];
        for k in self.k_ptr[i]..self.k_ptr[i + 1] {
            let w = self.k_val[k];
            let p = v[self.k_idx[k] as usize];
            s[0] += w * p[0].to_f64();
            s[1] += w * p[1].to_f64();
            s[2] += w * p[2].to_f64();
        }
        s
    }

    #[inline]
    fn grad_row(&self, r: &[[f64; 3]], j: usize) -> [f64; 3] {
        let mut s = [0.0f64; 3];
        for &(i, x) in self.kt.get(j) {
            let w = 2.0 * x;
            let p = r[i as usize];
            s[0] += w * p[0];
            s[1] += w * p[1];
            s[2] += w * p[2];
        }
        s
    }

    fn check_len(&self, what: &'static str, got: usize) -> Result<(), OpsError> {
        if got != self.n {
            return Err(OpsError::Shape {
                what,
                expected: self.n,
                got,
            });
        }
        Ok(())
    }

    /// The residuals `K x` of one mesh, rows in parallel.
    pub(crate) fn residuals(&self, v: &[[f64; 3]]) -> Vec<[f64; 3]> {
        (0..self.n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|i| self.residual_row(v, i))
            .collect()
    }

    /// Sequential evaluation of one mesh (used inside batches).
    fn eval_seq<T: LossScalar>(&self, v: &[[T; 3]], grad: Option<&mut [[T; 3]]>) -> f64 {
        let r: Vec<[f64; 3]> = (0..self.n).map(|i| self.residual_row(v, i)).collect();
        let value = chunked_sum(&r, false);
        if let Some(g) = grad {
            for (j, gj) in g.iter_mut().enumerate() {
                *gj = self.grad_row(&r, j).map(T::from_f64);
            }
        }
        value
    }

    /// The loss of one mesh.
    ///
    /// ```
    /// let loss = meshcore::ops::LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap();
    /// assert_eq!(loss.value(&[[1.0f32, 2.0, 3.0]; 3]).unwrap(), 0.0);
    /// ```
    pub fn value<T: LossScalar>(&self, v: &[[T; 3]]) -> Result<f64, OpsError> {
        self.check_len("loss vertices", v.len())?;
        let r: Vec<[f64; 3]> = (0..self.n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|i| self.residual_row(v, i))
            .collect();
        Ok(chunked_sum(&r, true))
    }

    /// The loss of one mesh and its exact gradient, written into `grad`.
    ///
    /// ```
    /// let loss = meshcore::ops::LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap();
    /// let v = [[0.0f32, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
    /// let mut g = [[0.0f32; 3]; 3];
    /// loss.value_and_grad(&v, &mut g).unwrap();
    /// // translation invariance: the gradient sums to zero
    /// assert!((g[0][0] + g[1][0] + g[2][0]).abs() < 1e-6);
    /// ```
    pub fn value_and_grad<T: LossScalar>(
        &self,
        v: &[[T; 3]],
        grad: &mut [[T; 3]],
    ) -> Result<f64, OpsError> {
        self.check_len("loss vertices", v.len())?;
        self.check_len("loss gradient", grad.len())?;
        let r: Vec<[f64; 3]> = (0..self.n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|i| self.residual_row(v, i))
            .collect();
        let value = chunked_sum(&r, true);
        grad.par_iter_mut()
            .with_min_len(CHUNK)
            .enumerate()
            .for_each(|(j, gj)| *gj = self.grad_row(&r, j).map(T::from_f64));
        Ok(value)
    }

    /// Loss values of a batch `B x N x 3` (flat, row-major); meshes run in parallel.
    ///
    /// ```
    /// let loss = meshcore::ops::LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap();
    /// let batch = [[[0.0f64; 3]; 3], [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]]];
    /// let vals = loss.batch_value(&batch.concat()).unwrap();
    /// assert_eq!(vals.len(), 2);
    /// assert!((vals[1] - 12.0).abs() < 1e-12);
    /// ```
    pub fn batch_value<T: LossScalar>(&self, batch: &[[T; 3]]) -> Result<Vec<f64>, OpsError> {
        let b = self.batch_count(batch.len())?;
        if b == 0 {
            return Ok(Vec::new());
        }
        Ok(batch
            .par_chunks(self.n)
            .map(|v| self.eval_seq(v, None))
            .collect())
    }

    /// Loss values and gradients of a batch `B x N x 3` (flat, row-major); meshes run in
    /// parallel and each mesh's value equals [`LaplacianLoss::value_and_grad`] bit for bit.
    ///
    /// ```
    /// let loss = meshcore::ops::LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap();
    /// let batch = vec![[1.0f32, 0.0, 0.0]; 6];
    /// let mut grad = vec![[0.0f32; 3]; 6];
    /// let vals = loss.batch_value_and_grad(&batch, &mut grad).unwrap();
    /// assert_eq!(vals, vec![0.0, 0.0]);
    /// ```
    pub fn batch_value_and_grad<T: LossScalar>(
        &self,
        batch: &[[T; 3]],
        grad: &mut [[T; 3]],
    ) -> Result<Vec<f64>, OpsError> {
        let b = self.batch_count(batch.len())?;
        if grad.len() != batch.len() {
            return Err(OpsError::Shape {
                what: "batch gradient",
                expected: batch.len(),
                got: grad.len(),
            });
        }
        if b == 0 {
            return Ok(Vec::new());
        }
        Ok(batch
            .par_chunks(self.n)
            .zip(grad.par_chunks_mut(self.n))
            .map(|(v, g)| self.eval_seq(v, Some(g)))
            .collect())
    }

    fn batch_count(&self, len: usize) -> Result<usize, OpsError> {
        if self.n == 0 {
            return if len == 0 {
                Ok(0)
            } else {
                Err(OpsError::Shape {
                    what: "batch (empty topology)",
                    expected: 0,
                    got: len,
                })
            };
        }
        if !len.is_multiple_of(self.n) {
            return Err(OpsError::Shape {
                what: "batch length (a multiple of the vertex count)",
                expected: (len / self.n + 1) * self.n,
                got: len,
            });
        }
        Ok(len / self.n)
    }
}

fn uniform_row(adj: &Adjacency, i: usize) -> Vec<(u32, f64)> {
    let deg = adj.degree(i);
    if deg == 0 {
        return Vec::new();
    }
    let w = 1.0 / deg as f64;
    adj.row(i)
        .iter()
        .map(|&j| (j, if j as usize == i { 1.0 } else { -w }))
        .collect()
}

/// Sum of squared norms in fixed chunks, chunk sums added in order (deterministic).
fn chunked_sum(r: &[[f64; 3]], parallel: bool) -> f64 {
    let f = |c: &[[f64; 3]]| {
        c.iter()
            .map(|x| x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
            .sum::<f64>()
    };
    let partial: Vec<f64> = if parallel {
        r.par_chunks(CHUNK).map(f).collect()
    } else {
        r.chunks(CHUNK).map(f).collect()
    };
    partial.iter().sum()
}
