//! Vertex provenance as the remeshers record it: one sparse row per element slot (a vertex, or
//! a face corner for the UV provenance), `(input element, weight)` pairs with weights summing
//! to 1, kept in one flat arena ([`RowArena`], crate-internal). Splits, collapses and
//! relaxation combine rows with exactly the weights they use for the positions, so `V_out = P
//! V_in` holds by construction; every remesher turns the rows of its output into the CSR
//! matrix `P` it returns (`N_out x N_in`, rows in output vertex order).

use rayon::prelude::*;
use sprs::CsMat;

/// Sparse rows in one flat arena, one row per element slot: the remeshers' internal form of a
/// provenance column. Rows are immutable once written, so copying a row is copying its span;
/// combining two rows appends their merged entries. No allocation per row.
#[derive(Debug, Clone, Default)]
pub(crate) struct RowArena {
    cols: Vec<u32>,
    weights: Vec<f64>,
    /// Per element slot: (start, len) into `cols` / `weights`.
    span: Vec<(u32, u32)>,
}

impl RowArena {
    /// `n` identity rows: slot `i` is input `i` with weight 1.
    pub(crate) fn identity(n: usize) -> Self {
        RowArena {
            cols: (0..n as u32).collect(),
            weights: vec![1.0; n],
            span: (0..n as u32).map(|i| (i, 1)).collect(),
        }
    }

    /// Appends `n` slots whose rows are the inputs `0..n` with weight 1 (on an empty arena:
    /// the same as [`RowArena::identity`], into the reserved room).
    pub(crate) fn push_identity(&mut self, n: usize) {
        for i in 0..n as u32 {
            self.span.push((self.cols.len() as u32, 1));
            self.cols.push(i);
            self.weights.push(1.0);
        }
    }

    /// An arena of `n` empty rows.
    pub(crate) fn empty(n: usize) -> Self {
        RowArena {
            cols: Vec::new(),
            weights: Vec::new(),
            span: vec![(0, 0); n],
        }
    }

    /// Reserves room for `slots` more slots and `entries` more entries.
    pub(crate) fn reserve(&mut self, slots: usize, entries: usize) {
        self.span.reserve(slots);
        self.cols.reserve(entries);
        self.weights.reserve(entries);
    }

    /// Number of slots.
    pub(crate) fn len(&self) -> usize {
        self.span.len()
    }

    /// Grows to `n` slots with empty rows.
    pub(crate) fn resize(&mut self, n: usize) {
        if n > self.span.len() {
            self.span.resize(n, (0, 0));
        }
    }

    /// The entries of slot `i`.
    #[cfg(test)]
    pub(crate) fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let (s, l) = self.span[i];
        let r = s as usize..(s + l) as usize;
        (&self.cols[r.clone()], &self.weights[r])
    }

    /// Makes `dst` the single entry `col` with weight 1.
    pub(crate) fn set_single(&mut self, dst: usize, col: u32) {
        self.span[dst] = (self.cols.len() as u32, 1);
        self.cols.push(col);
        self.weights.push(1.0);
    }

    /// Makes `dst` hold the row of `src`.
    pub(crate) fn copy(&mut self, dst: usize, src: usize) {
        self.span[dst] = self.span[src];
    }

    /// Writes `(1 - t) row(a) + t row(b)` into `dst` (`dst` may be `a` or `b`); a zero weight
    /// drops its row.
    pub(crate) fn mix(&mut self, dst: usize, a: usize, b: usize, t: f64) {
        let (sa, la) = self.span[a];
        let (sb, lb) = self.span[b];
        let (wa, wb) = (1.0 - t, t);
        let (la, lb) = (
            if wa == 0.0 { 0 } else { la as usize },
            if wb == 0.0 { 0 } else { lb as usize },
        );
        let (sa, sb) = (sa as usize, sb as usize);
        let start = self.cols.len();
        if la == 1 && lb == 1 {
            // Two single entries (a split of an input edge, or of corners at input vertices):
            // the common case, without the merge loop.
            let (ca, cb) = (self.cols[sa], self.cols[sb]);
            let (xa, xb) = (self.weights[sa] * wa, self.weights[sb] * wb);
            if ca == cb {
                self.cols.push(ca);
                self.weights.push(xa + xb);
            } else if ca < cb {
                self.cols.extend([ca, cb]);
                self.weights.extend([xa, xb]);
            } else {
                self.cols.extend([cb, ca]);
                self.weights.extend([xb, xa]);
            }
            self.span[dst] = (start as u32, (self.cols.len() - start) as u32);
            return;
        }
        self.cols.reserve(la + lb);
        self.weights.reserve(la + lb);
        // The merge of two sorted rows, then the rest of whichever is longer.
        let (mut i, mut j) = (0, 0);
        while i < la && j < lb {
            let (ca, cb) = (self.cols[sa + i], self.cols[sb + j]);
            let (c, w) = if ca < cb {
                i += 1;
                (ca, self.weights[sa + i - 1] * wa)
            } else if cb < ca {
                j += 1;
                (cb, self.weights[sb + j - 1] * wb)
            } else {
                i += 1;
                j += 1;
                (
                    ca,
                    self.weights[sa + i - 1] * wa + self.weights[sb + j - 1] * wb,
                )
            };
            self.cols.push(c);
            self.weights.push(w);
        }
        for (s, l, w, k) in [(sa, la, wa, i), (sb, lb, wb, j)] {
            for k in s + k..s + l {
                self.cols.push(self.cols[k]);
                self.weights.push(self.weights[k] * w);
            }
        }
        self.span[dst] = (start as u32, (self.cols.len() - start) as u32);
    }

    /// Appends a slot holding `(1 - t) row(a) + t row(b)`.
    pub(crate) fn push_mix(&mut self, a: usize, b: usize, t: f64) {
        self.span.push((0, 0));
        let dst = self.span.len() - 1;
        self.mix(dst, a, b, t);
    }

    /// Moves slot `from` to slot `to` for every `(from, to)` in order, then keeps the first
    /// `len` slots (the entries themselves stay where they are).
    pub(crate) fn relocate(&mut self, moves: &[(u32, u32)], len: usize) {
        for &(from, to) in moves {
            self.span[to as usize] = self.span[from as usize];
        }
        self.span.truncate(len);
    }

    /// Keeps the slots listed in `keep`, in that order (the arena itself is not shrunk).
    pub(crate) fn gather(&mut self, keep: &[u32]) {
        self.span = keep.iter().map(|&i| self.span[i as usize]).collect();
    }

    /// The CSR matrix whose row `r` is slot `order[r]`, with `n_cols` columns. Large matrices
    /// are copied in parallel blocks of rows; the result does not depend on the thread count.
    pub(crate) fn to_csr(&self, order: &[u32], n_cols: usize) -> CsMat<f64> {
        /// Rows per parallel block.
        const BLOCK: usize = 4096;
        /// Below this many rows one pass that appends each row is faster than the blocks
        /// (which first size and zero the arrays, then fill them).
        const PARALLEL_ROWS: usize = 1 << 17;
        if order.len() < PARALLEL_ROWS {
            return self.to_csr_sequential(order, n_cols);
        }
        let indptr = self.row_pointers(order);
        let nnz = indptr[order.len()];
        let mut indices = vec![0usize; nnz];
        let mut data = vec![0.0f64; nnz];
        let mut blocks = Vec::with_capacity(order.len() / BLOCK + 1);
        let (mut rest_i, mut rest_d) = (indices.as_mut_slice(), data.as_mut_slice());
        for (b, rows) in order.chunks(BLOCK).enumerate() {
            let first = b * BLOCK;
            let len = indptr[first + rows.len()] - indptr[first];
            let (bi, ri) = std::mem::take(&mut rest_i).split_at_mut(len);
            let (bd, rd) = std::mem::take(&mut rest_d).split_at_mut(len);
            (rest_i, rest_d) = (ri, rd);
            blocks.push((rows, bi, bd));
        }
        blocks.into_par_iter().for_each(|(rows, bi, bd)| {
            let mut at = 0;
            for &i in rows {
                let (s, l) = self.span[i as usize];
                let r = s as usize..(s + l) as usize;
                for (dst, &c) in bi[at..at + l as usize]
                    .iter_mut()
                    .zip(&self.cols[r.clone()])
                {
                    *dst = c as usize;
                }
                bd[at..at + l as usize].copy_from_slice(&self.weights[r]);
                at += l as usize;
            }
        });
        CsMat::new((order.len(), n_cols), indptr, indices, data)
    }

    /// The CSR row pointers of the rows `order` (the last one is the entry count).
    fn row_pointers(&self, order: &[u32]) -> Vec<usize> {
        let mut indptr = Vec::with_capacity(order.len() + 1);
        let mut nnz = 0usize;
        indptr.push(0usize);
        for &i in order {
            nnz += self.span[i as usize].1 as usize;
            indptr.push(nnz);
        }
        indptr
    }

    /// [`RowArena::to_csr`] on the calling thread: the row pointers, then one pass that
    /// appends each row (exactly sized, so no memory is reserved that the matrix does not use).
    fn to_csr_sequential(&self, order: &[u32], n_cols: usize) -> CsMat<f64> {
        let indptr = self.row_pointers(order);
        let nnz = indptr[order.len()];
        let mut indices: Vec<usize> = Vec::with_capacity(nnz);
        let mut data: Vec<f64> = Vec::with_capacity(nnz);
        for &i in order {
            let (s, l) = self.span[i as usize];
            let r = s as usize..(s + l) as usize;
            // Rows have a few entries: a plain loop (a copy call per row costs more).
            for (&c, &w) in self.cols[r.clone()].iter().zip(&self.weights[r]) {
                indices.push(c as usize);
                data.push(w);
            }
        }
        CsMat::new((order.len(), n_cols), indptr, indices, data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arena_rows_mix_like_weighted_sums_of_rows() {
        let mut a = RowArena::identity(3);
        a.push_mix(0, 1, 0.25);
        a.push_mix(3, 2, 0.5);
        a.mix(0, 0, 3, 1.0);
        assert_eq!(a.row(3), (&[0u32, 1][..], &[0.75, 0.25][..]));
        assert_eq!(a.row(4), (&[0u32, 1, 2][..], &[0.375, 0.125, 0.5][..]));
        assert_eq!(a.row(0), a.row(3));
        // Two single entries in either order, and the same entry twice.
        a.push_mix(2, 1, 0.25);
        assert_eq!(a.row(5), (&[1u32, 2][..], &[0.25, 0.75][..]));
        a.push_mix(1, 1, 0.25);
        assert_eq!(a.row(6), (&[1u32][..], &[1.0][..]));
        a.span.truncate(5);
        let p = a.to_csr(&[4, 1], 3);
        assert_eq!(
            p.outer_view(0).unwrap().to_dense().to_vec(),
            vec![0.375, 0.125, 0.5]
        );
        assert_eq!(
            p.outer_view(1).unwrap().to_dense().to_vec(),
            vec![0.0, 1.0, 0.0]
        );
    }
}
