//! The per-frame basis layout and its kernels.
//!
//! A frame reads the expression basis (`3 N x E`) and the pose correctives (`3 N x P`) once. The
//! model's row-major storage keeps one vertex coordinate's components together, which makes
//! each output a horizontal dot product. For the frame we re-lay both bases out once per model
//! ([`FrameBlocks`], built lazily by [`crate::model::HeadModel`]) as blocks of [`LANES`]
//! vertices: inside a block, component `l` (expression components first, then the pose
//! correctives) holds the [`ROWS`] values `axis * LANES + j` for the block's vertices `j` and the
//! three axes. A frame then streams the blocks once, in order, and every output coordinate is a
//! plain sequential sum over `l` (`((0 + c_0 b_0) + c_1 b_1) + ...`) kept in its own
//! accumulator: the compiler vectorises across the [`ROWS`] independent accumulators (SSE2 or
//! wider, the same arithmetic either way), the summation order is fixed by the code, and a
//! batch that runs the same kernel per frame on a block that stays in cache gives bit-identical
//! results to the single-frame path.
//!
//! The skin weights are kept densely per block as well (`K x LANES` per block), so skinning is
//! vectorised across the block's vertices too.

use crate::model::{BasisData, HeadModel};

/// Vertices per block.
pub(crate) const LANES: usize = 8;
/// Coordinate rows per block: `3 LANES`.
pub(crate) const ROWS: usize = 3 * LANES;

/// A block's stored basis values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum BlockData {
    /// Both bases are stored in single precision.
    F32(Vec<f32>),
    /// At least one basis is stored in double precision.
    F64(Vec<f64>),
}

/// The expression basis and pose correctives of a model, interleaved per block of [`LANES`]
/// vertices, plus the dense per-block skin weights (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FrameBlocks {
    n_blocks: usize,
    n_expression: usize,
    n_pose: usize,
    n_joints: usize,
    /// Element `(block b, component l, row r)` at `(b L + l) ROWS + r`, `L = E + P`.
    data: BlockData,
    /// Weight of joint `k` for vertex `j` of block `b` at `(b K + k) LANES + j`.
    weights: Vec<f64>,
}

/// A basis element type that widens to `f64` exactly.
pub(crate) trait Elem: Copy + Send + Sync {
    /// The value as `f64` (exact).
    fn widen(self) -> f64;
}

impl Elem for f32 {
    #[inline(always)]
    fn widen(self) -> f64 {
        f64::from(self)
    }
}

impl Elem for f64 {
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
}

/// Copies basis `src` (`3 N x l_src`, row-major) into the blocked layout at component offset
/// `l0` of `L` components.
fn scatter<S: Copy, D: Copy>(
    dst: &mut [D],
    src: &[S],
    l_src: usize,
    l0: usize,
    l_all: usize,
    conv: impl Fn(S) -> D,
) {
    if l_src == 0 {
        return;
    }
    for (row, vals) in src.chunks_exact(l_src).enumerate() {
        let (v, axis) = (row / 3, row % 3);
        let (b, j) = (v / LANES, v % LANES);
        let r = axis * LANES + j;
        for (l, &x) in vals.iter().enumerate() {
            dst[(b * l_all + l0 + l) * ROWS + r] = conv(x);
        }
    }
}

impl FrameBlocks {
    /// Builds the layout of `model`'s expression and pose bases and skin weights.
    pub(crate) fn new(model: &HeadModel) -> Self {
        let n = model.n_vertices();
        let n_blocks = n.div_ceil(LANES);
        let e = model.expression_basis();
        let p = model.pose_basis();
        let (le, lp) = (e.n_components(), p.n_components());
        let l_all = le + lp;
        let len = n_blocks * l_all * ROWS;
        // Single precision only if every basis with values is single precision.
        let all_f32 = (le == 0 || e.is_f32()) && (lp == 0 || p.is_f32()) && l_all > 0;
        let data = if all_f32 {
            let mut d = vec![0.0f32; len];
            for (basis, l, l0) in [(e, le, 0), (p, lp, le)] {
                if let BasisData::F32(src) = basis.data() {
                    scatter(&mut d, src, l, l0, l_all, |x| x);
                }
            }
            BlockData::F32(d)
        } else {
            let mut d = vec![0.0f64; len];
            for (basis, l, l0) in [(e, le, 0), (p, lp, le)] {
                match basis.data() {
                    BasisData::F32(src) => scatter(&mut d, src, l, l0, l_all, f64::from),
                    BasisData::F64(src) => scatter(&mut d, src, l, l0, l_all, |x| x),
                }
            }
            BlockData::F64(d)
        };
        let k = model.n_joints();
        let mut weights = vec![0.0; n_blocks * k * LANES];
        let w = model.skin_weights();
        for (v, row) in w.outer_iterator().enumerate() {
            let (b, j) = (v / LANES, v % LANES);
            for (joint, &x) in row.iter() {
                weights[(b * k + joint) * LANES + j] += x;
            }
        }
        FrameBlocks {
            n_blocks,
            n_expression: le,
            n_pose: lp,
            n_joints: k,
            data,
            weights,
        }
    }

    /// Number of blocks, `ceil(N / LANES)`.
    pub(crate) fn n_blocks(&self) -> usize {
        self.n_blocks
    }

    /// Components per block row group, `E + P`.
    pub(crate) fn n_components(&self) -> usize {
        self.n_expression + self.n_pose
    }

    /// The stored values.
    pub(crate) fn data(&self) -> &BlockData {
        &self.data
    }

    /// Dense weights of block `b`: `K x LANES`.
    #[inline(always)]
    pub(crate) fn block_weights(&self, b: usize) -> &[f64] {
        let k = self.n_joints;
        &self.weights[b * k * LANES..(b + 1) * k * LANES]
    }

    /// The bytes one frame streams: the blocked bases and the dense weights.
    pub(crate) fn byte_len(&self) -> usize {
        let d = match &self.data {
            BlockData::F32(d) => 4 * d.len(),
            BlockData::F64(d) => 8 * d.len(),
        };
        d + 8 * self.weights.len()
    }
}

/// The blend-shape offsets of one block: `acc[r] = sum_l coef[l] * block[l ROWS + r]`, summed
/// sequentially over `l` per row (the order the module docs state).
#[inline(always)]
pub(crate) fn block_offsets<T: Elem>(block: &[T], coef: &[f64]) -> [f64; ROWS] {
    let mut acc = [0.0f64; ROWS];
    for (vals, &c) in block.chunks_exact(ROWS).zip(coef) {
        for r in 0..ROWS {
            acc[r] += c * vals[r].widen();
        }
    }
    acc
}

/// Eyelid blendshapes and their coefficients: `(left, right, [c_left, c_right])`.
pub(crate) type EyelidInputs<'a> = (&'a [[f64; 3]], &'a [[f64; 3]], [f64; 2]);

/// The per-frame inputs of the skinning of a block.
pub(crate) struct SkinInputs<'a> {
    /// Relative transforms `A_k`, 3 x 4 row-major.
    pub a: &'a [[f64; 12]],
    /// Global translation.
    pub translation: [f64; 3],
    /// Eyelid blendshapes `(left, right, [c_left, c_right])`, when they apply.
    pub eyelids: Option<EyelidInputs<'a>>,
}

/// Skins one block: `x = shaped + offsets` (both in block row order), `M_j = sum_k w_jk A_k`,
/// `y = M_j (x, 1) + t (+ eyelids)`, written to `out` (the block's vertices, at most [`LANES`]),
/// `v0` being the block's first vertex.
#[inline(always)]
pub(crate) fn skin_block<T: crate::lbs::Real>(
    shaped: &[f64],
    offsets: &[f64; ROWS],
    weights: &[f64],
    s: &SkinInputs<'_>,
    v0: usize,
    out: &mut [[T; 3]],
) {
    let shaped = &shaped[..ROWS];
    let mut x = [0.0f64; ROWS];
    for r in 0..ROWS {
        x[r] = shaped[r] + offsets[r];
    }
    let mut m = [[0.0f64; LANES]; 12];
    for (wk, ak) in weights.chunks_exact(LANES).zip(s.a) {
        for c in 0..12 {
            let a = ak[c];
            for j in 0..LANES {
                m[c][j] += wk[j] * a;
            }
        }
    }
    let mut y = [[0.0f64; LANES]; 3];
    for axis in 0..3 {
        for j in 0..LANES {
            y[axis][j] = m[4 * axis][j] * x[j]
                + m[4 * axis + 1][j] * x[LANES + j]
                + m[4 * axis + 2][j] * x[2 * LANES + j]
                + m[4 * axis + 3][j]
                + s.translation[axis];
        }
    }
    if let Some((left, right, c)) = s.eyelids {
        for j in 0..out.len().min(LANES) {
            let v = v0 + j;
            for axis in 0..3 {
                y[axis][j] += right[v][axis] * c[1] + left[v][axis] * c[0];
            }
        }
    }
    for (j, o) in out.iter_mut().enumerate() {
        for axis in 0..3 {
            o[axis] = T::from_f64(y[axis][j]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::{synthetic_model, SyntheticSize};

    fn size(vertices: usize) -> SyntheticSize {
        SyntheticSize {
            vertices,
            shape: 3,
            expression: 5,
            joints: 5,
        }
    }

    #[test]
    fn every_basis_value_lands_at_its_documented_place() {
        // 21 vertices: two full blocks and a partial one padded with zeros.
        for f32_bases in [false, true] {
            let m = synthetic_model(size(21), 2, f32_bases);
            let fb = FrameBlocks::new(&m);
            assert_eq!(fb.n_blocks(), 3);
            assert_eq!(fb.n_components(), 5 + 36);
            let get = |b: usize, l: usize, r: usize| match fb.data() {
                BlockData::F32(d) => f64::from(d[(b * 41 + l) * ROWS + r]),
                BlockData::F64(d) => d[(b * 41 + l) * ROWS + r],
            };
            assert_eq!(matches!(fb.data(), BlockData::F32(_)), f32_bases);
            for b in 0..3 {
                for l in 0..41 {
                    for axis in 0..3 {
                        for j in 0..LANES {
                            let v = b * LANES + j;
                            let expected = match (v < 21, l < 5) {
                                (false, _) => 0.0,
                                (true, true) => m.expression_basis().get(v, axis, l),
                                (true, false) => m.pose_basis().get(v, axis, l - 5),
                            };
                            assert_eq!(get(b, l, axis * LANES + j), expected);
                        }
                    }
                }
            }
            // Dense weights equal the sparse rows; padding vertices weigh nothing.
            let w = m.skin_weights().to_dense();
            for b in 0..3 {
                let bw = fb.block_weights(b);
                for k in 0..5 {
                    for j in 0..LANES {
                        let v = b * LANES + j;
                        let expected = if v < 21 { w[[v, k]] } else { 0.0 };
                        assert_eq!(bw[k * LANES + j], expected);
                    }
                }
            }
        }
    }

    #[test]
    fn block_offsets_are_the_sequential_sums() {
        let m = synthetic_model(size(16), 5, false);
        let fb = FrameBlocks::new(&m);
        let coef: Vec<f64> = (0..41).map(|l| (l as f64 * 0.37).sin()).collect();
        let BlockData::F64(d) = fb.data() else {
            panic!("f64 bases give f64 blocks");
        };
        for b in 0..2 {
            let block = &d[b * 41 * ROWS..(b + 1) * 41 * ROWS];
            let acc = block_offsets(block, &coef);
            for axis in 0..3 {
                for j in 0..LANES {
                    let v = b * LANES + j;
                    let mut s = 0.0;
                    for l in 0..5 {
                        s += coef[l] * m.expression_basis().get(v, axis, l);
                    }
                    for l in 0..36 {
                        s += coef[5 + l] * m.pose_basis().get(v, axis, l);
                    }
                    assert_eq!(acc[axis * LANES + j].to_bits(), s.to_bits());
                }
            }
        }
    }

    #[test]
    fn a_model_without_correctives_or_expressions_has_empty_blocks() {
        let m = synthetic_model(
            SyntheticSize {
                vertices: 9,
                shape: 2,
                expression: 0,
                joints: 1,
            },
            1,
            true,
        );
        let fb = FrameBlocks::new(&m);
        assert_eq!(fb.n_components(), 0);
        assert_eq!(fb.n_blocks(), 2);
        assert_eq!(block_offsets::<f64>(&[], &[]), [0.0; ROWS]);
    }
}
