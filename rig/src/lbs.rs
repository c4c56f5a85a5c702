//! Linear blend skinning (the FLAME forward pass), batched.
//!
//! The formulas follow `flame.md` (smplx's `lbs`): `v_shaped = T + S beta + E psi`; joints
//! `J = J_regressor v_shaped` (through the precomputed regressions, joints being linear in the
//! coefficients); Rodrigues rotations with `theta = |r + 1e-8|`; the `lrotmin` pose feature
//! `vec(R_j - I)` for `j >= 1` times the pose correctives; the kinematic chain
//! `G_k = G_parent * [R_k | J_k - J_parent]`; relative transforms `A_k = G_k T(-J_k)`; skinning
//! `v' = (sum_k w_vk A_k) (v_posed, 1)`; then the global translation; then the eyelid blendshapes.
//!
//! [`PreparedIdentity`] computes the shaped template and joints once per identity, so a frame
//! costs the expression blend, the pose correctives and the skinning only, fused in one pass over
//! the vertices that streams each basis row once. [`PreparedIdentity::frames`] poses a batch with
//! a matrix-matrix product (each basis block read once per group of frames), in parallel.
//! Results do not depend on the number of threads.

use crate::model::{BasisData, HeadModel};
use nalgebra::{DMatrix, DMatrixView, Matrix3, Matrix4, Vector3};
use rayon::prelude::*;

/// Why a parameter set cannot be posed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LbsError {
    /// More coefficients than the model has components.
    #[error("{part}: {given} coefficients given, the model has {max}")]
    TooManyCoefficients {
        /// `shape` or `expression`.
        part: &'static str,
        /// How many were given.
        given: usize,
        /// How many the model has.
        max: usize,
    },
    /// The pose vector is neither empty nor `3 K` long.
    #[error("pose: {found} values given, expected {expected} (3 per joint) or none")]
    PoseLength {
        /// `3 K`.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A parameter is NaN or infinite.
    #[error("{part}[{index}] is not finite")]
    NonFinite {
        /// Which parameter (`shape`, `expression`, `pose`, `translation`, `eyelids`).
        part: &'static str,
        /// Its index.
        index: usize,
    },
    /// Non-zero eyelid coefficients for a model without eyelid blendshapes.
    #[error("eyelids: coefficients given but the model has no eyelid blendshapes")]
    NoEyelids,
    /// An output buffer has the wrong length.
    #[error("output buffer holds {found} vertices, the model has {expected}")]
    OutputLength {
        /// `N`.
        expected: usize,
        /// The buffer's length.
        found: usize,
    },
}

/// The per-frame parameters: everything except the identity.
///
/// ```
/// let f = rig::lbs::Frame::default();
/// assert!(f.expression.is_empty() && f.pose.is_empty());
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Expression coefficients; fewer than `E` means the rest are zero.
    pub expression: Vec<f64>,
    /// Axis-angle rotations, 3 per joint in joint order (15 for FLAME); empty means zero pose.
    pub pose: Vec<f64>,
    /// Global translation, added after skinning.
    pub translation: [f64; 3],
    /// Eyelid coefficients `[left, right]`, applied after skinning if the model has eyelids.
    pub eyelids: [f64; 2],
}

/// A full parameter set: identity plus frame.
///
/// ```
/// let p = rig::lbs::Params { shape: vec![0.5], ..Default::default() };
/// assert_eq!(p.frame.translation, [0.0; 3]);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params {
    /// Identity coefficients; fewer than `S` means the rest are zero.
    pub shape: Vec<f64>,
    /// Expression, pose, translation and eyelids.
    pub frame: Frame,
}

/// The result of a forward pass.
#[derive(Debug, Clone, PartialEq)]
pub struct Posed<T> {
    /// Posed vertices (translation and eyelids included).
    pub vertices: Vec<[T; 3]>,
    /// The joints and their transforms.
    pub joints: PosedJoints,
}

/// Posed joints and transforms of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedJoints {
    /// Posed joint positions `G_k[:3, 3] + translation`.
    pub positions: Vec<[f64; 3]>,
    /// Relative transforms `A_k = G_k T(-J_k)` (rest space to posed space, before the global
    /// translation), as smplx returns them.
    pub transforms: Vec<Matrix4<f64>>,
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// An output precision: `f32` or `f64`. Everything is computed in `f64` and rounded once.
pub trait Real: sealed::Sealed + Copy + Send + Sync + Default + 'static {
    /// Rounds an `f64` to this type.
    fn from_f64(x: f64) -> Self;
}

impl Real for f32 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
}

impl Real for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
}

/// A basis element type that widens to `f64` exactly.
trait Elem: Copy + Send + Sync {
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

/// Rodrigues' formula as FLAME computes it: `theta = |r + 1e-8|` (the offset added to every
/// component), `k = r / theta`, `R = I + sin(theta) K + (1 - cos(theta)) K^2`.
///
/// ```
/// let r = rig::lbs::rodrigues([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
/// assert!((r[(1, 0)] - 1.0).abs() < 1e-7);
/// ```
pub fn rodrigues(r: [f64; 3]) -> Matrix3<f64> {
    let eps = 1e-8;
    let theta = Vector3::new(r[0] + eps, r[1] + eps, r[2] + eps).norm();
    let k = Vector3::new(r[0] / theta, r[1] / theta, r[2] / theta);
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Matrix3::identity() + kx * theta.sin() + kx * kx * (1.0 - theta.cos())
}

/// Dot product of a basis row with `f64` coefficients, 8 independent `f64` accumulators in a
/// fixed order (vectorises, deterministic).
#[inline(always)]
fn dot<T: Elem>(row: &[T], c: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let rc = row.chunks_exact(8);
    let cc = c.chunks_exact(8);
    let (rr, cr) = (rc.remainder(), cc.remainder());
    for (x, y) in rc.zip(cc) {
        for i in 0..8 {
            acc[i] += x[i].widen() * y[i];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in rr.iter().zip(cr) {
        s += x.widen() * y;
    }
    s
}

/// Dot products of three consecutive rows of length `l` (one vertex's x, y, z rows) with the
/// same coefficients: the coefficient loads are shared; 4 accumulators per row, fixed order.
#[inline(always)]
fn dot3<T: Elem>(rows: &[T], l: usize, c: &[f64]) -> [f64; 3] {
    let (r0, rest) = rows.split_at(l);
    let (r1, r2) = rest.split_at(l);
    let c = &c[..l];
    let mut a0 = [0.0f64; 4];
    let mut a1 = [0.0f64; 4];
    let mut a2 = [0.0f64; 4];
    let chunks = r0
        .chunks_exact(4)
        .zip(r1.chunks_exact(4))
        .zip(r2.chunks_exact(4).zip(c.chunks_exact(4)));
    for ((x0, x1), (x2, ck)) in chunks {
        for i in 0..4 {
            a0[i] += x0[i].widen() * ck[i];
            a1[i] += x1[i].widen() * ck[i];
            a2[i] += x2[i].widen() * ck[i];
        }
    }
    let n4 = l / 4 * 4;
    let mut out = [0.0; 3];
    for (o, (a, row)) in out.iter_mut().zip([(a0, r0), (a1, r1), (a2, r2)]) {
        let mut s = (a[0] + a[2]) + (a[1] + a[3]);
        for (x, y) in row[n4..].iter().zip(&c[n4..]) {
            s += x.widen() * y;
        }
        *o = s;
    }
    out
}

fn check_finite(part: &'static str, v: &[f64]) -> Result<(), LbsError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(LbsError::NonFinite { part, index }),
        None => Ok(()),
    }
}

fn check_coefficients(part: &'static str, v: &[f64], max: usize) -> Result<(), LbsError> {
    if v.len() > max {
        return Err(LbsError::TooManyCoefficients {
            part,
            given: v.len(),
            max,
        });
    }
    check_finite(part, v)
}

/// Per-frame quantities computed before the vertex pass.
struct FrameSetup {
    /// Expression coefficients padded to `E`.
    psi: Vec<f64>,
    /// Pose feature, `9 (K - 1)` values (empty if the model has no correctives).
    feature: Vec<f64>,
    /// Relative transforms as 3 x 4 row-major.
    a: Vec<[f64; 12]>,
    /// Global translation.
    translation: [f64; 3],
    /// Eyelid coefficients `[left, right]`.
    eyelids: [f64; 2],
    joints: PosedJoints,
}

/// The identity part of the forward pass, computed once: the shaped template
/// `T + S beta` and its joints. A frame then costs expression, pose and skinning only.
///
/// ```
/// use rig::lbs::{Frame, PreparedIdentity};
/// let model = rig::procedural::builtin_head();
/// let id = PreparedIdentity::new(model, &[0.5, -0.2]).unwrap();
/// let posed = id.frame::<f64>(&Frame::default()).unwrap();
/// assert_eq!(posed.vertices.len(), model.n_vertices());
/// ```
#[derive(Debug, Clone)]
pub struct PreparedIdentity<'m> {
    model: &'m HeadModel,
    /// `T + S beta`, `3 N` values.
    shaped: Vec<f64>,
    /// `J_T + J_S beta`, `3 K` values.
    joints: Vec<f64>,
}

impl<'m> PreparedIdentity<'m> {
    /// Shapes the template with identity coefficients `shape` (fewer than `S` means the rest are
    /// zero).
    pub fn new(model: &'m HeadModel, shape: &[f64]) -> Result<Self, LbsError> {
        check_coefficients("shape", shape, model.n_shape())?;
        let n = model.n_vertices();
        let mut beta = shape.to_vec();
        beta.resize(model.n_shape(), 0.0);
        let mut shaped: Vec<f64> = model.template().iter().flatten().copied().collect();
        if shape.iter().any(|&b| b != 0.0) {
            let s = model.shape_basis();
            let l = s.n_components();
            match s.data() {
                BasisData::F32(d) => blend_rows(&mut shaped, d, l, &beta),
                BasisData::F64(d) => blend_rows(&mut shaped, d, l, &beta),
            }
        }
        debug_assert_eq!(shaped.len(), 3 * n);
        let mut joints: Vec<f64> = model.rest_joints().iter().flatten().copied().collect();
        add_matvec(&mut joints, model.joint_shape_dirs(), &beta);
        Ok(PreparedIdentity {
            model,
            shaped,
            joints,
        })
    }

    /// The model.
    pub fn model(&self) -> &'m HeadModel {
        self.model
    }

    /// The shaped template `T + S beta`, flat `x0 y0 z0 x1 ...`.
    pub fn shaped(&self) -> &[f64] {
        &self.shaped
    }

    /// The shaped rest joints `J_regressor (T + S beta)`, flat.
    pub fn shaped_joints(&self) -> &[f64] {
        &self.joints
    }

    fn setup(&self, frame: &Frame) -> Result<FrameSetup, LbsError> {
        let m = self.model;
        let k = m.n_joints();
        check_coefficients("expression", &frame.expression, m.n_expression())?;
        if !frame.pose.is_empty() && frame.pose.len() != 3 * k {
            return Err(LbsError::PoseLength {
                expected: 3 * k,
                found: frame.pose.len(),
            });
        }
        check_finite("pose", &frame.pose)?;
        check_finite("translation", &frame.translation)?;
        check_finite("eyelids", &frame.eyelids)?;
        if m.eyelids().is_none() && frame.eyelids != [0.0; 2] {
            return Err(LbsError::NoEyelids);
        }
        let mut psi = frame.expression.clone();
        psi.resize(m.n_expression(), 0.0);
        let mut j = self.joints.clone();
        add_matvec(&mut j, m.joint_expression_dirs(), &psi);
        let rot: Vec<Matrix3<f64>> = (0..k)
            .map(|i| {
                let r = if frame.pose.is_empty() {
                    [0.0; 3]
                } else {
                    [
                        frame.pose[3 * i],
                        frame.pose[3 * i + 1],
                        frame.pose[3 * i + 2],
                    ]
                };
                rodrigues(r)
            })
            .collect();
        let feature = if m.has_pose_correctives() {
            let mut f = Vec::with_capacity(9 * (k - 1));
            for r in &rot[1..] {
                for a in 0..3 {
                    for b in 0..3 {
                        f.push(r[(a, b)] - if a == b { 1.0 } else { 0.0 });
                    }
                }
            }
            f
        } else {
            Vec::new()
        };
        let jv = |i: usize| Vector3::new(j[3 * i], j[3 * i + 1], j[3 * i + 2]);
        let mut g: Vec<Matrix4<f64>> = Vec::with_capacity(k);
        for (i, r) in rot.iter().enumerate() {
            let (parent_g, rel) = match m.parents()[i] {
                Some(p) => (Some(g[p]), jv(i) - jv(p)),
                None => (None, jv(i)),
            };
            let mut local = Matrix4::identity();
            local.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
            local.fixed_view_mut::<3, 1>(0, 3).copy_from(&rel);
            g.push(match parent_g {
                Some(pg) => pg * local,
                None => local,
            });
        }
        let t = Vector3::from(frame.translation);
        let mut transforms = Vec::with_capacity(k);
        let mut positions = Vec::with_capacity(k);
        let mut a = Vec::with_capacity(k);
        for (i, gi) in g.iter().enumerate() {
            let rg = gi.fixed_view::<3, 3>(0, 0).into_owned();
            let tg = gi.fixed_view::<3, 1>(0, 3).into_owned();
            let ta = tg - rg * jv(i);
            let mut ai = *gi;
            ai.fixed_view_mut::<3, 1>(0, 3).copy_from(&ta);
            transforms.push(ai);
            let p = tg + t;
            positions.push([p.x, p.y, p.z]);
            let mut flat = [0.0; 12];
            for r in 0..3 {
                for c in 0..4 {
                    flat[4 * r + c] = ai[(r, c)];
                }
            }
            a.push(flat);
        }
        Ok(FrameSetup {
            psi,
            feature,
            a,
            translation: frame.translation,
            eyelids: frame.eyelids,
            joints: PosedJoints {
                positions,
                transforms,
            },
        })
    }

    /// Poses one frame, single-threaded.
    pub fn frame<T: Real>(&self, frame: &Frame) -> Result<Posed<T>, LbsError> {
        let mut vertices = vec![[T::default(); 3]; self.model.n_vertices()];
        let joints = self.frame_into(frame, &mut vertices)?;
        Ok(Posed { vertices, joints })
    }

    /// Poses one frame into a caller's buffer of `N` vertices (no allocation in the vertex pass).
    ///
    /// ```
    /// use rig::lbs::{Frame, PreparedIdentity};
    /// let model = rig::procedural::builtin_head();
    /// let id = PreparedIdentity::new(model, &[]).unwrap();
    /// let mut out = vec![[0.0f32; 3]; model.n_vertices()];
    /// id.frame_into(&Frame { expression: vec![1.0], ..Default::default() }, &mut out).unwrap();
    /// ```
    pub fn frame_into<T: Real>(
        &self,
        frame: &Frame,
        out: &mut [[T; 3]],
    ) -> Result<PosedJoints, LbsError> {
        let n = self.model.n_vertices();
        if out.len() != n {
            return Err(LbsError::OutputLength {
                expected: n,
                found: out.len(),
            });
        }
        let s = self.setup(frame)?;
        let m = self.model;
        let e = m.expression_basis();
        let p = m.pose_basis();
        match (e.data(), p.data()) {
            (BasisData::F32(ed), BasisData::F32(pd)) => self.vertex_pass(ed, pd, &s, out),
            (BasisData::F32(ed), BasisData::F64(pd)) => self.vertex_pass(ed, pd, &s, out),
            (BasisData::F64(ed), BasisData::F32(pd)) => self.vertex_pass(ed, pd, &s, out),
            (BasisData::F64(ed), BasisData::F64(pd)) => self.vertex_pass(ed, pd, &s, out),
        }
        Ok(s.joints)
    }

    /// The fused per-vertex pass: expression blend, pose correctives, skinning, translation.
    fn vertex_pass<TE: Elem, TP: Elem, T: Real>(
        &self,
        ed: &[TE],
        pd: &[TP],
        s: &FrameSetup,
        out: &mut [[T; 3]],
    ) {
        let m = self.model;
        let le = m.expression_basis().n_components();
        let lp = m.pose_basis().n_components();
        self.skin_range(s, 0..m.n_vertices(), out, |_, v| {
            let mut val = [0.0; 3];
            if le > 0 {
                val = dot3(&ed[3 * v * le..3 * (v + 1) * le], le, &s.psi);
            }
            if lp > 0 {
                let p = dot3(&pd[3 * v * lp..3 * (v + 1) * lp], lp, &s.feature);
                for a in 0..3 {
                    val[a] += p[a];
                }
            }
            val
        });
    }

    /// Skins vertices `range` into `out` (one slot per vertex of the range): `offset(local, v)`
    /// gives the blend-shape offset (expression + pose correctives) of vertex `v`, `local`
    /// counting from the range's start.
    #[inline(always)]
    fn skin_range<T: Real>(
        &self,
        s: &FrameSetup,
        range: std::ops::Range<usize>,
        out: &mut [[T; 3]],
        offset: impl Fn(usize, usize) -> [f64; 3],
    ) {
        let m = self.model;
        let w = m.skin_weights();
        let (indptr, indices, wdata) = (w.indptr(), w.indices(), w.data());
        let indptr = indptr.raw_storage();
        let t = s.translation;
        let lids = match m.eyelids() {
            Some(e) if s.eyelids != [0.0; 2] => Some((&e.left, &e.right, s.eyelids)),
            _ => None,
        };
        let v0 = range.start;
        for (v, o) in range.zip(out.iter_mut()) {
            let d = offset(v - v0, v);
            let x = [
                self.shaped[3 * v] + d[0],
                self.shaped[3 * v + 1] + d[1],
                self.shaped[3 * v + 2] + d[2],
            ];
            let mut mtx = [0.0f64; 12];
            for idx in indptr[v]..indptr[v + 1] {
                let wk = wdata[idx];
                let ak = &s.a[indices[idx]];
                for c in 0..12 {
                    mtx[c] += wk * ak[c];
                }
            }
            for axis in 0..3 {
                let row = &mtx[4 * axis..4 * axis + 4];
                let mut y = row[0] * x[0] + row[1] * x[1] + row[2] * x[2] + row[3] + t[axis];
                if let Some((left, right, c)) = lids {
                    y += right[v][axis] * c[1] + left[v][axis] * c[0];
                }
                o[axis] = T::from_f64(y);
            }
        }
    }
}

/// How many frames [`PreparedIdentity::frames`] poses together (one read of the bases per group).
/// Fixed, so results never depend on the thread count.
const FRAME_GROUP: usize = 16;
/// How many vertices one block of the batched product covers.
const VERTEX_BLOCK: usize = 64;

impl PreparedIdentity<'_> {
    /// Poses a batch of frames: per group of frames the bases are read once, block by block, as a
    /// matrix-matrix product; groups run in parallel (rayon). The results do not depend on the
    /// thread count; they equal [`PreparedIdentity::frame`]'s up to rounding (summation order).
    ///
    /// ```
    /// use rig::lbs::{Frame, PreparedIdentity};
    /// let model = rig::procedural::builtin_head();
    /// let id = PreparedIdentity::new(model, &[]).unwrap();
    /// let frames = vec![Frame { expression: vec![0.5], ..Default::default() }; 3];
    /// let posed = id.frames::<f32>(&frames).unwrap();
    /// assert_eq!(posed.len(), 3);
    /// ```
    pub fn frames<T: Real>(&self, frames: &[Frame]) -> Result<Vec<Posed<T>>, LbsError> {
        let setups: Vec<FrameSetup> = frames
            .iter()
            .map(|f| self.setup(f))
            .collect::<Result<_, _>>()?;
        let n = self.model.n_vertices();
        let mut outs: Vec<Vec<[T; 3]>> = vec![vec![[T::default(); 3]; n]; frames.len()];
        outs.par_chunks_mut(FRAME_GROUP)
            .zip(setups.par_chunks(FRAME_GROUP))
            .for_each(|(o, s)| self.group_pass(s, o));
        Ok(outs
            .into_iter()
            .zip(setups)
            .map(|(vertices, s)| Posed {
                vertices,
                joints: s.joints,
            })
            .collect())
    }

    /// One group of frames through the blocked product and the skinning.
    fn group_pass<T: Real>(&self, setups: &[FrameSetup], outs: &mut [Vec<[T; 3]>]) {
        let m = self.model;
        let n = m.n_vertices();
        let g = setups.len();
        let e = m.expression_basis();
        let p = m.pose_basis();
        let (le, lp) = (e.n_components(), p.n_components());
        // Coefficients as G x L column-major (frame g, component l at l * G + g).
        let ce = DMatrix::from_fn(g, le, |gi, l| setups[gi].psi[l]);
        let cp = DMatrix::from_fn(g, lp, |gi, l| setups[gi].feature[l]);
        let mut scratch = Vec::new();
        let mut ye = DMatrix::<f64>::zeros(g, 3 * VERTEX_BLOCK);
        let mut yp = DMatrix::<f64>::zeros(g, 3 * VERTEX_BLOCK);
        let mut v0 = 0;
        while v0 < n {
            let v1 = (v0 + VERTEX_BLOCK).min(n);
            let rows = 3 * (v1 - v0);
            let mut ye_b = ye.columns_mut(0, rows);
            block_product(e, 3 * v0, rows, &ce, &mut scratch, &mut ye_b);
            let mut yp_b = yp.columns_mut(0, rows);
            block_product(p, 3 * v0, rows, &cp, &mut scratch, &mut yp_b);
            for (gi, (s, out)) in setups.iter().zip(outs.iter_mut()).enumerate() {
                let ye_b = &ye;
                let yp_b = &yp;
                self.skin_range(s, v0..v1, &mut out[v0..v1], |local, _| {
                    let mut val = [0.0; 3];
                    for (a, x) in val.iter_mut().enumerate() {
                        if le > 0 {
                            *x += ye_b[(gi, 3 * local + a)];
                        }
                        if lp > 0 {
                            *x += yp_b[(gi, 3 * local + a)];
                        }
                    }
                    val
                });
            }
            v0 = v1;
        }
    }
}

/// `y (G x rows) = C (G x L) * B[rows r0.., :]^T`, the basis block widened to `f64` if needed.
fn block_product(
    b: &crate::model::Basis,
    r0: usize,
    rows: usize,
    c: &DMatrix<f64>,
    scratch: &mut Vec<f64>,
    y: &mut nalgebra::DMatrixViewMut<'_, f64>,
) {
    let l = b.n_components();
    if l == 0 {
        return;
    }
    let block: &[f64] = match b.data() {
        BasisData::F64(d) => &d[r0 * l..(r0 + rows) * l],
        BasisData::F32(d) => {
            scratch.clear();
            scratch.extend(d[r0 * l..(r0 + rows) * l].iter().map(|&x| f64::from(x)));
            scratch
        }
    };
    // The row-major block (rows x L) is the column-major L x rows matrix B^T.
    let bt = DMatrixView::from_slice(block, l, rows);
    y.gemm(1.0, c, &bt, 0.0);
}

/// `shaped[r] += sum_l B[r, l] * coef[l]` for every row.
fn blend_rows<T: Elem>(shaped: &mut [f64], data: &[T], l: usize, coef: &[f64]) {
    if l == 0 {
        return;
    }
    for (r, s) in shaped.iter_mut().enumerate() {
        *s += dot(&data[r * l..(r + 1) * l], coef);
    }
}

/// `y += M c` for a row-major `M` with `c.len()` columns.
fn add_matvec(y: &mut [f64], m: &[f64], c: &[f64]) {
    let l = c.len();
    if l == 0 {
        return;
    }
    for (r, yr) in y.iter_mut().enumerate() {
        *yr += dot(&m[r * l..(r + 1) * l], c);
    }
}

/// The full forward pass for one parameter set (identity, expression, pose, translation,
/// eyelids), single-threaded.
///
/// ```
/// use rig::lbs::{forward, Params};
/// let model = rig::procedural::builtin_head();
/// let posed = forward::<f64>(model, &Params::default()).unwrap();
/// // Zero coefficients and zero pose give the template.
/// for (p, t) in posed.vertices.iter().zip(model.template()) {
///     for a in 0..3 {
///         assert!((p[a] - t[a]).abs() < 1e-12);
///     }
/// }
/// ```
pub fn forward<T: Real>(model: &HeadModel, params: &Params) -> Result<Posed<T>, LbsError> {
    PreparedIdentity::new(model, &params.shape)?.frame(&params.frame)
}

/// The forward pass for a batch of parameter sets, in parallel (rayon). Each result is exactly
/// [`forward`]'s, whatever the thread count.
///
/// ```
/// use rig::lbs::{forward_batch, Params};
/// let model = rig::procedural::builtin_head();
/// let batch = vec![Params::default(); 4];
/// assert_eq!(forward_batch::<f32>(model, &batch).unwrap().len(), 4);
/// ```
pub fn forward_batch<T: Real>(
    model: &HeadModel,
    params: &[Params],
) -> Result<Vec<Posed<T>>, LbsError> {
    params.par_iter().map(|p| forward(model, p)).collect()
}
