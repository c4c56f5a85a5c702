//! Pivoted Cholesky of a symmetric positive semi-definite Gram matrix, and solves with it.
//!
//! The regressor fits solve `G y = b` with `G = A A^T` of the (scaled) constraint rows; rows
//! that are numerically dependent on earlier pivots are dropped, so `y` is the solution on the
//! kept constraints and zero on the dropped ones.

use nalgebra::DMatrix;

/// `G_PP = L L^T` for the pivot set `P`, with `L` stored row by row in pivot order (row `k`
/// holds its `k + 1` entries), which keeps both triangular solves on contiguous memory.
#[derive(Debug, Clone)]
pub(crate) struct PivotedCholesky {
    /// Original indices of the kept constraints, in pivot order.
    pivots: Vec<usize>,
    /// Packed rows of `L`.
    l: Vec<f64>,
    /// The order of `G`.
    order: usize,
}

impl PivotedCholesky {
    /// Factors `g`, stopping when the largest remaining diagonal is at most `tol` times the
    /// largest initial one.
    pub(crate) fn new(g: &DMatrix<f64>, tol: f64) -> Self {
        let m = g.nrows();
        let mut d: Vec<f64> = (0..m).map(|i| g[(i, i)]).collect();
        let d0 = d.iter().fold(0.0f64, |a, &b| a.max(b));
        let mut done = vec![false; m];
        let mut pivots = Vec::new();
        // Columns of L by original row index (left-looking; contiguous updates).
        let mut cols: Vec<Vec<f64>> = Vec::new();
        if d0 > 0.0 {
            for _ in 0..m {
                let mut best: Option<usize> = None;
                for i in 0..m {
                    if !done[i] && best.is_none_or(|b| d[i] > d[b]) {
                        best = Some(i);
                    }
                }
                let Some(p) = best else { break };
                if d[p] <= tol * d0 {
                    break;
                }
                let piv = d[p].sqrt();
                let mut c: Vec<f64> = g.column(p).iter().copied().collect();
                for prev in &cols {
                    let f = prev[p];
                    if f != 0.0 {
                        for (ci, &x) in c.iter_mut().zip(prev) {
                            *ci -= f * x;
                        }
                    }
                }
                for i in 0..m {
                    c[i] = if done[i] { 0.0 } else { c[i] / piv };
                }
                c[p] = piv;
                done[p] = true;
                for i in 0..m {
                    if !done[i] {
                        d[i] -= c[i] * c[i];
                    }
                }
                pivots.push(p);
                cols.push(c);
            }
        }
        let r = pivots.len();
        let mut l = Vec::with_capacity(r * (r + 1) / 2);
        for (k, &pk) in pivots.iter().enumerate() {
            l.extend(cols[..=k].iter().map(|c| c[pk]));
        }
        PivotedCholesky {
            pivots,
            l,
            order: m,
        }
    }

    /// Kept constraints.
    pub(crate) fn rank(&self) -> usize {
        self.pivots.len()
    }

    /// Bytes held.
    pub(crate) fn bytes(&self) -> usize {
        8 * (self.l.len() + self.pivots.len())
    }

    fn row(&self, k: usize) -> &[f64] {
        let start = k * (k + 1) / 2;
        &self.l[start..start + k + 1]
    }

    /// Solves `G_PP y_P = b_P` for `C` right-hand sides at once (`b` and `y` hold one `[f64; C]`
    /// per constraint); `y` is zero off the pivots.
    pub(crate) fn solve_many<const C: usize>(&self, b: &[[f64; C]]) -> Vec<[f64; C]> {
        let r = self.rank();
        let mut z: Vec<[f64; C]> = Vec::with_capacity(r);
        for k in 0..r {
            let row = self.row(k);
            let mut s = b[self.pivots[k]];
            for (&lkj, zj) in row[..k].iter().zip(&z) {
                for c in 0..C {
                    s[c] -= lkj * zj[c];
                }
            }
            for sc in &mut s {
                *sc /= row[k];
            }
            z.push(s);
        }
        // L^T y = z, column by column of L^T (rows of L), so memory stays contiguous.
        for k in (0..r).rev() {
            let row = self.row(k);
            let mut yk = z[k];
            for v in &mut yk {
                *v /= row[k];
            }
            z[k] = yk;
            for (&lkj, zj) in row[..k].iter().zip(z.iter_mut()) {
                for c in 0..C {
                    zj[c] -= lkj * yk[c];
                }
            }
        }
        let mut y = vec![[0.0; C]; self.order];
        for (&p, zk) in self.pivots.iter().zip(z) {
            y[p] = zk;
        }
        y
    }

    /// `L^-1 A_P`: the rows of `a` at the pivots, in pivot order, whitened by the factor, so
    /// the result `R` (`rank x a.ncols()`) has orthonormal rows spanning the kept rows of `a`
    /// when `a a^T` is the factored matrix.
    pub(crate) fn whiten_rows(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        let r = self.rank();
        let mut l = DMatrix::<f64>::zeros(r, r);
        for k in 0..r {
            for (j, &x) in self.row(k).iter().enumerate() {
                l[(k, j)] = x;
            }
        }
        let mut rows = DMatrix::<f64>::zeros(r, a.ncols());
        for (k, &p) in self.pivots.iter().enumerate() {
            rows.row_mut(k).copy_from(&a.row(p));
        }
        // Blocked forward substitution: each block of rows first takes the product with the
        // rows already solved (a matrix product), then a small triangular solve.
        const BLOCK: usize = 64;
        let mut b0 = 0;
        while b0 < r {
            let nb = BLOCK.min(r - b0);
            let (done, mut todo) = rows.rows_range_pair_mut(0..b0, b0..b0 + nb);
            if b0 > 0 {
                todo.gemm(-1.0, &l.view((b0, 0), (nb, b0)), &done, 1.0);
            }
            // Every diagonal entry of `l` is a positive pivot, so the solve cannot fail.
            l.view((b0, b0), (nb, nb))
                .solve_lower_triangular_mut(&mut todo);
            b0 += nb;
        }
        rows
    }

    /// `L^-1 b_P`: the forward half of a solve, in pivot order (length: the rank).
    pub(crate) fn forward(&self, b: &[f64]) -> Vec<f64> {
        let mut z: Vec<f64> = Vec::with_capacity(self.rank());
        for (k, &p) in self.pivots.iter().enumerate() {
            let row = self.row(k);
            let s: f64 = row[..k].iter().zip(&z).map(|(l, zj)| l * zj).sum();
            z.push((b[p] - s) / row[k]);
        }
        z
    }

    /// [`Self::solve_many`] for one right-hand side.
    pub(crate) fn solve(&self, b: &[f64]) -> Vec<f64> {
        let wrapped: Vec<[f64; 1]> = b.iter().map(|&x| [x]).collect();
        self.solve_many(&wrapped).into_iter().map(|[x]| x).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    #[test]
    fn solves_a_rank_deficient_consistent_system() {
        // G = A A^T with A's third row the sum of the first two.
        let a = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 2.0, 0.0, 1.0, 0.0, 1.0, 3.0, 1.0, 1.0, 3.0, 3.0, 2.0],
        );
        let g = &a * a.transpose();
        let f = PivotedCholesky::new(&g, 1e-13);
        assert_eq!(f.rank(), 2);
        let b = vec![1.0, 2.0, 3.0];
        let y = f.solve(&b);
        let gy = &g * DVector::from_vec(y);
        for i in 0..3 {
            assert!((gy[i] - b[i]).abs() < 1e-12, "{i}: {}", gy[i]);
        }
    }

    #[test]
    fn whitened_rows_are_orthonormal_and_span_the_kept_rows() {
        let a = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 2.0, 0.0, 1.0, 0.0, 1.0, 3.0, 1.0, 1.0, 3.0, 3.0, 2.0],
        );
        let f = PivotedCholesky::new(&(&a * a.transpose()), 1e-13);
        let r = f.whiten_rows(&a);
        assert_eq!(r.shape(), (2, 4));
        let rrt = &r * r.transpose();
        assert!((rrt - DMatrix::<f64>::identity(2, 2)).abs().max() < 1e-12);
        // Every row of `a` (the third is the sum of the first two) lies in the span of `r`.
        let back = &a - (&a * r.transpose()) * &r;
        assert!(back.abs().max() < 1e-12, "{back}");
    }

    #[test]
    fn whitened_rows_are_orthonormal_over_several_blocks() {
        let mut rng = meshcore::random::SplitMix64::new(3);
        let a = DMatrix::from_fn(150, 230, |_, _| rng.symmetric(1.0));
        let f = PivotedCholesky::new(&(&a * a.transpose()), 1e-13);
        assert_eq!(f.rank(), 150);
        let r = f.whiten_rows(&a);
        let rrt = &r * r.transpose();
        assert!((rrt - DMatrix::<f64>::identity(150, 150)).abs().max() < 1e-9);
        let back = &a - (&a * r.transpose()) * &r;
        assert!(back.abs().max() < 1e-9);
    }

    #[test]
    fn several_right_hand_sides_match_one_at_a_time() {
        let a = DMatrix::from_fn(6, 9, |i, j| {
            ((i * 9 + j) as f64 * 0.7).sin() + if i == j { 2.0 } else { 0.0 }
        });
        let g = &a * a.transpose();
        let f = PivotedCholesky::new(&g, 1e-13);
        assert_eq!(f.rank(), 6);
        let b: Vec<[f64; 3]> = (0..6)
            .map(|i| [i as f64, 1.0, -(i as f64).sqrt()])
            .collect();
        let many = f.solve_many(&b);
        for c in 0..3 {
            let col: Vec<f64> = b.iter().map(|x| x[c]).collect();
            let one = f.solve(&col);
            let gy = &g * DVector::from_vec(one.clone());
            for i in 0..6 {
                assert_eq!(many[i][c], one[i]);
                assert!((gy[i] - col[i]).abs() < 1e-9);
            }
        }
    }
}
