//! The batched frame path: [`PreparedIdentity::frames`] poses many frames of one identity while
//! reading the blocked bases once for the whole batch. Vertex ranges run in parallel; every
//! frame of a batch is bit-identical to the single frame, whatever the thread count.

use super::blocks::{block_offsets, skin_block, BlockData, FrameBlocks, SkinInputs, LANES, ROWS};
use super::{
    check_posed, Frame, FrameWorkspace, LbsError, Posed, PosedJoints, PreparedIdentity, Real,
};
use rayon::prelude::*;

/// How many blocks of vertices one parallel task of [`PreparedIdentity::frames`] covers. Fixed,
/// though the results would not change with another value.
const CHUNK_BLOCKS: usize = 16;

impl PreparedIdentity<'_> {
    /// Poses a batch of frames. The bases are read once for the whole batch: block by block,
    /// every frame's offsets are computed from the block while it is in cache (a matrix-matrix
    /// product `3 N x L` times `L x B`, the `f32` values widened once per block), then skinned;
    /// ranges of vertices run in parallel (rayon). Each frame's result is bit-identical to
    /// [`PreparedIdentity::frame`]'s, whatever the thread count.
    ///
    /// ```
    /// use rig::lbs::{Frame, PreparedIdentity};
    /// let model = rig::procedural::builtin_head();
    /// let id = PreparedIdentity::new(model, &[]).unwrap();
    /// let frames = vec![Frame { expression: vec![0.5], ..Default::default() }; 3];
    /// let posed = id.frames::<f32>(&frames).unwrap();
    /// assert_eq!(posed.len(), 3);
    /// assert_eq!(posed[1], id.frame::<f32>(&frames[1]).unwrap());
    /// ```
    pub fn frames<T: Real>(&self, frames: &[Frame]) -> Result<Vec<Posed<T>>, LbsError> {
        let n = self.model.n_vertices();
        let mut outs: Vec<Vec<[T; 3]>> = vec![vec![[T::default(); 3]; n]; frames.len()];
        let joints = self.frames_into(frames, &mut outs)?;
        Ok(outs
            .into_iter()
            .zip(joints)
            .map(|(vertices, joints)| Posed { vertices, joints })
            .collect())
    }

    /// [`PreparedIdentity::frames`] into caller's buffers (one of `N` vertices per frame);
    /// returns the posed joints of every frame.
    ///
    /// ```
    /// use rig::lbs::{Frame, PreparedIdentity};
    /// let model = rig::procedural::builtin_head();
    /// let id = PreparedIdentity::new(model, &[]).unwrap();
    /// let frames = vec![Frame::default(); 2];
    /// let mut outs = vec![vec![[0.0f64; 3]; model.n_vertices()]; 2];
    /// let joints = id.frames_into(&frames, &mut outs).unwrap();
    /// assert_eq!(joints.len(), 2);
    /// ```
    pub fn frames_into<T: Real>(
        &self,
        frames: &[Frame],
        outs: &mut [Vec<[T; 3]>],
    ) -> Result<Vec<PosedJoints>, LbsError> {
        if outs.len() != frames.len() {
            return Err(LbsError::BatchLength {
                expected: frames.len(),
                found: outs.len(),
            });
        }
        for o in outs.iter() {
            self.check_output(o)?;
        }
        let wss: Vec<FrameWorkspace> = frames
            .iter()
            .map(|f| {
                let mut ws = FrameWorkspace::new();
                self.setup(f, &mut ws).map(|()| ws)
            })
            .collect::<Result<_, _>>()?;
        let chunk_vertices = CHUNK_BLOCKS * LANES;
        let n_chunks = self.model.n_vertices().div_ceil(chunk_vertices);
        // Per chunk of vertices, every frame's slice of its output.
        let mut per_chunk: Vec<Vec<&mut [[T; 3]]>> = (0..n_chunks)
            .map(|_| Vec::with_capacity(outs.len()))
            .collect();
        for o in outs.iter_mut() {
            for (c, s) in o.chunks_mut(chunk_vertices).enumerate() {
                per_chunk[c].push(s);
            }
        }
        let fb = self.model.frame_blocks();
        per_chunk.into_par_iter().enumerate().for_each_init(
            Vec::new,
            |scratch, (c, mut slices)| {
                pulp::Arch::new().dispatch(BatchPass {
                    id: self,
                    fb,
                    wss: &wss,
                    c,
                    slices: &mut slices,
                    scratch,
                });
            },
        );
        for (frame, o) in outs.iter().enumerate() {
            check_posed(frame, o)?;
        }
        Ok(wss.into_iter().map(FrameWorkspace::into_joints).collect())
    }

    /// Chunk `c` of the batch: per block, the values widened to `f64` once (into `scratch` for
    /// `f32` storage), then every frame's offsets and skinning. Inlined into [`BatchPass`].
    #[inline(always)]
    fn batch_chunk<T: Real>(
        &self,
        fb: &FrameBlocks,
        wss: &[FrameWorkspace],
        c: usize,
        slices: &mut [&mut [[T; 3]]],
        scratch: &mut Vec<f64>,
    ) {
        let l = fb.n_components();
        let b0 = c * CHUNK_BLOCKS;
        let b1 = (b0 + CHUNK_BLOCKS).min(fb.n_blocks());
        let inputs: Vec<SkinInputs<'_>> = wss.iter().map(|w| w.skin_inputs(self.model)).collect();
        for b in b0..b1 {
            let range = b * l * ROWS..(b + 1) * l * ROWS;
            let block: &[f64] = match fb.data() {
                BlockData::F64(d) => &d[range],
                BlockData::F32(d) => {
                    scratch.clear();
                    scratch.extend(d[range].iter().map(|&x| f64::from(x)));
                    scratch
                }
            };
            let shaped = &self.shaped_blocks[b * ROWS..(b + 1) * ROWS];
            let weights = fb.block_weights(b);
            let lo = (b - b0) * LANES;
            for ((ws, s), out) in wss.iter().zip(&inputs).zip(slices.iter_mut()) {
                let hi = (lo + LANES).min(out.len());
                let offsets = block_offsets(block, &ws.coef);
                skin_block(shaped, &offsets, weights, s, b * LANES, &mut out[lo..hi]);
            }
        }
    }
}

/// One chunk of a batch as a [`pulp::WithSimd`] operation (see [`super::FramePass`]).
struct BatchPass<'a, 'b, 'm, T> {
    id: &'a PreparedIdentity<'m>,
    fb: &'a FrameBlocks,
    wss: &'a [FrameWorkspace],
    c: usize,
    slices: &'a mut [&'b mut [[T; 3]]],
    scratch: &'a mut Vec<f64>,
}

impl<T: Real> pulp::WithSimd for BatchPass<'_, '_, '_, T> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        self.id
            .batch_chunk(self.fb, self.wss, self.c, self.slices, self.scratch)
    }
}
