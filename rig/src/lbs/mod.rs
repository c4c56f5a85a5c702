//! Linear blend skinning (the FLAME forward pass), batched.
//!
//! The formulas are FLAME's (as in smplx's `lbs`): `v_shaped = T + S beta + E psi`; joints
//! `J = J_regressor v_shaped` (through the precomputed regressions, joints being linear in the
//! coefficients); Rodrigues rotations with `theta = |r + 1e-8|`; the `lrotmin` pose feature
//! `vec(R_j - I)` for `j >= 1` times the pose correctives; the kinematic chain
//! `G_k = G_parent * [R_k | J_k - J_parent]`; relative transforms `A_k = G_k T(-J_k)`; skinning
//! `v' = (sum_k w_vk A_k) (v_posed, 1)`; then the global translation; then the eyelid blendshapes.
//!
//! [`PreparedIdentity`] computes the shaped template and joints once per identity, so a frame
//! costs the expression blend, the pose correctives and the skinning only, fused in one pass
//! over blocks of vertices that reads each basis value once (a blocked copy of the expression
//! and pose bases built once per model, see `blocks.rs`). [`PreparedIdentity::frame_with`]
//! reuses a [`FrameWorkspace`] and a caller's output buffer, so a frame allocates nothing.
//! [`PreparedIdentity::frames`] poses a batch reading the bases once for the whole batch (a
//! matrix-matrix product, block by block, vertex ranges in parallel); each frame of a batch is
//! bit-identical to the single frame, and results never depend on the number of threads (see
//! `batch.rs`).

mod batch;
pub(crate) mod blocks;

use crate::model::{BasisData, HeadModel};
use blocks::{block_offsets, skin_block, BlockData, Elem, FrameBlocks, SkinInputs, LANES, ROWS};
use nalgebra::{Matrix3, Matrix4, Vector3};
use rayon::prelude::*;

/// Models with at least this many vertices pose a single frame on all of rayon's threads.
const PARALLEL_FRAME_VERTICES: usize = 2048;

/// Vertices per parallel task of a single frame (a whole number of blocks).
const PARALLEL_FRAME_CHUNK: usize = 64 * LANES;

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
    /// Finite parameters gave a vertex that is not finite: values beyond the output type's
    /// range (`f32` overflows past about 3.4e38).
    #[error("frame {frame}: vertex {vertex} came out non-finite (the parameters are too large)")]
    NonFiniteResult {
        /// The frame of the batch (0 for a single frame).
        frame: usize,
        /// The first such vertex.
        vertex: usize,
    },
    /// A batch was given a different number of output buffers than frames.
    #[error("{found} output buffers given for {expected} frames")]
    BatchLength {
        /// The number of frames.
        expected: usize,
        /// The number of buffers.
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
#[derive(Debug, Clone, Default, PartialEq)]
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
    /// Whether the value is neither infinite nor NaN.
    fn finite(self) -> bool;
}

impl Real for f32 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Real for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// Checks that frame `frame`'s posed vertices are finite.
fn check_posed<T: Real>(frame: usize, out: &[[T; 3]]) -> Result<(), LbsError> {
    match out.iter().position(|p| !p.iter().all(|x| x.finite())) {
        Some(vertex) => Err(LbsError::NonFiniteResult { frame, vertex }),
        None => Ok(()),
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

/// Reusable per-frame buffers: the coefficients, the joint chain and the posed joints of the
/// last frame posed with it. After the first frame of a model, posing into the same workspace
/// allocates nothing.
///
/// ```
/// use rig::lbs::{Frame, FrameWorkspace, PreparedIdentity};
/// let model = rig::procedural::builtin_head();
/// let id = PreparedIdentity::new(model, &[]).unwrap();
/// let mut ws = FrameWorkspace::new();
/// let mut out = vec![[0.0f64; 3]; model.n_vertices()];
/// for t in 0..3 {
///     let f = Frame { expression: vec![0.1 * t as f64], ..Default::default() };
///     id.frame_with(&f, &mut ws, &mut out).unwrap();
/// }
/// assert_eq!(ws.joints().positions.len(), model.n_joints());
/// ```
#[derive(Debug, Clone, Default)]
pub struct FrameWorkspace {
    /// Expression coefficients padded to `E`, then the pose feature (`9 (K - 1)` values if the
    /// model has correctives): the order of the blocked bases.
    coef: Vec<f64>,
    /// The frame's shaped joints `J_T + J_S beta + J_E psi`, `3 K` values.
    rest_joints: Vec<f64>,
    /// Joint rotations.
    rot: Vec<Matrix3<f64>>,
    /// World transforms `G_k`.
    g: Vec<Matrix4<f64>>,
    /// Relative transforms as 3 x 4 row-major.
    a: Vec<[f64; 12]>,
    translation: [f64; 3],
    eyelids: [f64; 2],
    joints: PosedJoints,
}

impl FrameWorkspace {
    /// An empty workspace (its buffers grow on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// The posed joints of the last frame posed with this workspace.
    pub fn joints(&self) -> &PosedJoints {
        &self.joints
    }

    /// Gives the posed joints of the last frame away.
    pub fn into_joints(self) -> PosedJoints {
        self.joints
    }

    fn skin_inputs<'a>(&'a self, m: &'a HeadModel) -> SkinInputs<'a> {
        SkinInputs {
            a: &self.a,
            translation: self.translation,
            eyelids: match m.eyelids() {
                Some(e) if self.eyelids != [0.0; 2] => Some((&e.left, &e.right, self.eyelids)),
                _ => None,
            },
        }
    }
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
    /// The same values in block row order (`ROWS` per block of `LANES` vertices, zero padded).
    shaped_blocks: Vec<f64>,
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
        let mut shaped_blocks = vec![0.0; n.div_ceil(LANES) * ROWS];
        for (v, p) in shaped.chunks_exact(3).enumerate() {
            let (b, j) = (v / LANES, v % LANES);
            for axis in 0..3 {
                shaped_blocks[b * ROWS + axis * LANES + j] = p[axis];
            }
        }
        let mut joints: Vec<f64> = model.rest_joints().iter().flatten().copied().collect();
        add_matvec(&mut joints, model.joint_shape_dirs(), &beta);
        Ok(PreparedIdentity {
            model,
            shaped,
            shaped_blocks,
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

    /// The bytes one frame reads from memory: the blocked expression and pose bases, the dense
    /// per-block skin weights and the blocked shaped template (the basis layout is built here
    /// if it was not yet).
    ///
    /// ```
    /// let model = rig::procedural::builtin_head();
    /// let id = rig::lbs::PreparedIdentity::new(model, &[]).unwrap();
    /// assert!(id.frame_bytes() > model.expression_basis().byte_len());
    /// ```
    pub fn frame_bytes(&self) -> usize {
        self.model.frame_blocks().byte_len() + 8 * self.shaped_blocks.len()
    }

    /// Checks a frame and computes everything before the vertex pass into `ws`: coefficients,
    /// pose feature, joint chain, relative transforms and posed joints.
    fn setup(&self, frame: &Frame, ws: &mut FrameWorkspace) -> Result<(), LbsError> {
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
        let n_e = m.n_expression();
        ws.coef.clear();
        ws.coef.extend_from_slice(&frame.expression);
        ws.coef.resize(n_e, 0.0);
        ws.rest_joints.clear();
        ws.rest_joints.extend_from_slice(&self.joints);
        add_matvec(&mut ws.rest_joints, m.joint_expression_dirs(), &ws.coef);
        ws.rot.clear();
        for i in 0..k {
            let r = match frame.pose.get(3 * i..3 * i + 3) {
                Some(r) => [r[0], r[1], r[2]],
                None => [0.0; 3],
            };
            ws.rot.push(rodrigues(r));
        }
        if m.has_pose_correctives() {
            for r in &ws.rot[1..] {
                for a in 0..3 {
                    for b in 0..3 {
                        ws.coef.push(r[(a, b)] - if a == b { 1.0 } else { 0.0 });
                    }
                }
            }
        }
        let j = &ws.rest_joints;
        let jv = |i: usize| Vector3::new(j[3 * i], j[3 * i + 1], j[3 * i + 2]);
        ws.g.clear();
        for (i, r) in ws.rot.iter().enumerate() {
            let (parent_g, rel) = match m.parents()[i] {
                Some(p) => (Some(ws.g[p]), jv(i) - jv(p)),
                None => (None, jv(i)),
            };
            let mut local = Matrix4::identity();
            local.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
            local.fixed_view_mut::<3, 1>(0, 3).copy_from(&rel);
            ws.g.push(match parent_g {
                Some(pg) => pg * local,
                None => local,
            });
        }
        let t = Vector3::from(frame.translation);
        ws.joints.transforms.clear();
        ws.joints.positions.clear();
        ws.a.clear();
        for (i, gi) in ws.g.iter().enumerate() {
            let rg = gi.fixed_view::<3, 3>(0, 0).into_owned();
            let tg = gi.fixed_view::<3, 1>(0, 3).into_owned();
            let ta = tg - rg * jv(i);
            let mut ai = *gi;
            ai.fixed_view_mut::<3, 1>(0, 3).copy_from(&ta);
            ws.joints.transforms.push(ai);
            let p = tg + t;
            ws.joints.positions.push([p.x, p.y, p.z]);
            let mut flat = [0.0; 12];
            for r in 0..3 {
                for c in 0..4 {
                    flat[4 * r + c] = ai[(r, c)];
                }
            }
            ws.a.push(flat);
        }
        ws.translation = frame.translation;
        ws.eyelids = frame.eyelids;
        Ok(())
    }

    fn check_output<T>(&self, out: &[T]) -> Result<(), LbsError> {
        let n = self.model.n_vertices();
        if out.len() != n {
            return Err(LbsError::OutputLength {
                expected: n,
                found: out.len(),
            });
        }
        Ok(())
    }

    /// Poses one frame (vertex ranges on all of rayon's threads for models of 2048 vertices
    /// or more; the same bits for any thread count).
    pub fn frame<T: Real>(&self, frame: &Frame) -> Result<Posed<T>, LbsError> {
        let mut vertices = vec![[T::default(); 3]; self.model.n_vertices()];
        let joints = self.frame_into(frame, &mut vertices)?;
        Ok(Posed { vertices, joints })
    }

    /// Poses one frame into a caller's buffer of `N` vertices (threads as in
    /// [`PreparedIdentity::frame`]).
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
        let mut ws = FrameWorkspace::new();
        self.frame_with(frame, &mut ws, out)?;
        Ok(ws.into_joints())
    }

    /// Poses one frame into a caller's buffer of `N` vertices with a reusable workspace (which
    /// then holds the posed joints): no allocation once the workspace has been
    /// used with this model. The vertices are exactly [`PreparedIdentity::frame`]'s.
    ///
    /// ```
    /// use rig::lbs::{Frame, FrameWorkspace, PreparedIdentity};
    /// let model = rig::procedural::builtin_head();
    /// let id = PreparedIdentity::new(model, &[]).unwrap();
    /// let mut ws = FrameWorkspace::new();
    /// let mut out = vec![[0.0f64; 3]; model.n_vertices()];
    /// let f = Frame { expression: vec![0.5], ..Default::default() };
    /// id.frame_with(&f, &mut ws, &mut out).unwrap();
    /// assert_eq!(out, id.frame::<f64>(&f).unwrap().vertices);
    /// ```
    pub fn frame_with<T: Real>(
        &self,
        frame: &Frame,
        ws: &mut FrameWorkspace,
        out: &mut [[T; 3]],
    ) -> Result<(), LbsError> {
        self.frame_with_arch(pulp::Arch::new(), frame, ws, out)
    }

    /// [`PreparedIdentity::frame_with`] with the vertex pass compiled for `arch` (tests compare
    /// the instruction sets).
    fn frame_with_arch<T: Real>(
        &self,
        arch: pulp::Arch,
        frame: &Frame,
        ws: &mut FrameWorkspace,
        out: &mut [[T; 3]],
    ) -> Result<(), LbsError> {
        self.check_output(out)?;
        self.setup(frame, ws)?;
        let fb = self.model.frame_blocks();
        let ws = &*ws;
        if out.len() >= PARALLEL_FRAME_VERTICES && rayon::current_num_threads() > 1 {
            // Vertex ranges in parallel: every vertex is computed exactly as in one pass.
            out.par_chunks_mut(PARALLEL_FRAME_CHUNK)
                .enumerate()
                .for_each(|(c, chunk)| {
                    arch.dispatch(FramePass {
                        id: self,
                        fb,
                        ws,
                        out: chunk,
                        first_block: c * PARALLEL_FRAME_CHUNK / LANES,
                    })
                });
        } else {
            arch.dispatch(FramePass {
                id: self,
                fb,
                ws,
                out,
                first_block: 0,
            });
        }
        check_posed(0, out)
    }

    /// The fused pass over the blocks: expression blend and pose correctives (one read of each
    /// basis value), skinning, translation, eyelids. Inlined into [`FramePass`], so it is
    /// compiled for the instruction set the dispatch picked.
    #[inline(always)]
    fn vertex_pass<TE: Elem, T: Real>(
        &self,
        data: &[TE],
        fb: &FrameBlocks,
        ws: &FrameWorkspace,
        out: &mut [[T; 3]],
        first_block: usize,
    ) {
        let l = fb.n_components();
        let inputs = ws.skin_inputs(self.model);
        for (i, o) in out.chunks_mut(LANES).enumerate() {
            let b = first_block + i;
            let offsets = block_offsets(&data[b * l * ROWS..(b + 1) * l * ROWS], &ws.coef);
            let shaped = &self.shaped_blocks[b * ROWS..(b + 1) * ROWS];
            skin_block(shaped, &offsets, fb.block_weights(b), &inputs, b * LANES, o);
        }
    }
}

/// The single-frame vertex pass as a [`pulp::WithSimd`] operation: `pulp::Arch::dispatch`
/// runs it inside a function compiled for the best instruction set the CPU has (AVX2 and FMA
/// when present, else baseline SSE2). The kernels are plain code without fused multiply-adds,
/// so every instruction set computes the same roundings: results are identical on every CPU.
struct FramePass<'a, 'm, T> {
    id: &'a PreparedIdentity<'m>,
    fb: &'a FrameBlocks,
    ws: &'a FrameWorkspace,
    out: &'a mut [[T; 3]],
    /// The block of `out[0]`.
    first_block: usize,
}

impl<T: Real> pulp::WithSimd for FramePass<'_, '_, T> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        match self.fb.data() {
            BlockData::F32(d) => {
                self.id
                    .vertex_pass(d, self.fb, self.ws, self.out, self.first_block)
            }
            BlockData::F64(d) => {
                self.id
                    .vertex_pass(d, self.fb, self.ws, self.out, self.first_block)
            }
        }
    }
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
/// eyelids) (threads as in [`PreparedIdentity::frame`]).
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
    params
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            forward(model, p).map_err(|e| match e {
                LbsError::NonFiniteResult { vertex, .. } => {
                    LbsError::NonFiniteResult { frame: i, vertex }
                }
                e => e,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests;
