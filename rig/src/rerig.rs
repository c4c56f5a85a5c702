//! The paper's refinement loop on a rig: clip the offsets per part, deform the template, run the
//! topology correction, carry every rig channel onto the corrected mesh and refit the joint
//! regressor, so the result is again a complete, animatable [`HeadModel`].
//!
//! [`rerig_step`] does one iteration; [`rerig_loop`] runs several, asking a callback for each
//! iteration's offsets (how a network in the loop supplies them), and keeps the composed
//! provenance `P_total = P_t ... P_1` from the original template to the current mesh. Every
//! iteration's regressor targets the original model's joints ([`JointTargets`]), so the skeleton
//! of the result is the original one for every coefficient vector.
//!
//! Per step (see [`crate::clip`], [`crate::carry`], [`crate::regressor`]):
//! 1. the offsets are clipped to their parts' limits; the locked parts (the eyes) are locked in
//!    the correction;
//! 2. the template plus the clipped offsets is corrected with
//!    [`meshcore::remesh::correct_topology`] (folds judged against the template before the
//!    offsets), which gives `P` (`N_out x N_in`) and the corner provenance;
//! 3. the template becomes the corrected positions (`P (T + D)`), the bases, pose correctives
//!    and eyelids `P B`, the skin weights `P W` (renormalised, optionally pruned), regions and
//!    UVs carried, faces those of the corrected mesh;
//! 4. the regressor is the old one carried through `P` and refitted.
//!
//! ```
//! use rig::rerig::{rerig_step, RerigParams};
//! use rig::regressor::JointTargets;
//! let head = rig::procedural::builtin_head();
//! let offsets = rig::synthetic::hair_offsets(head, 0.05);
//! let step = rerig_step(head, &offsets, &JointTargets::of(head), &RerigParams::default()).unwrap();
//! assert!(step.model.n_vertices() > head.n_vertices());
//! assert_eq!(step.provenance.rows(), step.model.n_vertices());
//! assert!(step.report.regressor.exact);
//! ```

use crate::carry::{
    carry_basis, carry_eyelids, carry_regions, carry_uvs, carry_weights, compose, CarryError,
    WeightReport,
};
use crate::clip::{clip_offsets, ClipError, ClipReport, OffsetLimits};
use crate::model::{HeadModel, HeadModelParts, ModelError};
use crate::regressor::{
    carry_regressor, fit_regressor, fit_regressor_cached, JointTargets, RegressorCache,
    RegressorError, RegressorParams, RegressorReport,
};
use meshcore::remesh::{correct_topology, CorrectionError, CorrectionParams, CorrectionReport};
use meshcore::{BuildError, Mesh};
use sprs::CsMat;
use std::time::Instant;

/// The most iterations [`rerig_loop`] runs (the paper uses 2; more than this is a typo, not a
/// request).
pub const MAX_ITERATIONS: usize = 1000;

/// Parameters of [`rerig_step`] and [`rerig_loop`].
#[derive(Debug, Clone, PartialEq)]
pub struct RerigParams {
    /// The longest edge allowed after the correction (the paper's eps), model units.
    pub max_edge: f64,
    /// The per-part offset limits.
    pub limits: OffsetLimits,
    /// The correction's tiny-face threshold (see [`CorrectionParams::area_tolerance`]).
    pub area_tolerance: f64,
    /// The correction's rounds (see [`CorrectionParams::max_rounds`]).
    pub max_rounds: usize,
    /// Keep only this many skin influences per vertex (`None`: all of `P W`).
    pub prune_weights: Option<usize>,
    /// How the regressor is fitted.
    pub regressor: RegressorParams,
}

impl Default for RerigParams {
    /// eps 0.01, the paper's limits, the correction's defaults, no pruning.
    fn default() -> Self {
        let c = CorrectionParams::new(0.01);
        RerigParams {
            max_edge: 0.01,
            limits: OffsetLimits::meshlam(),
            area_tolerance: c.area_tolerance,
            max_rounds: c.max_rounds,
            prune_weights: None,
            regressor: RegressorParams::default(),
        }
    }
}

/// Seconds spent in each phase of a step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepTimings {
    /// Clipping and deforming.
    pub clip: f64,
    /// Building the mesh and correcting it.
    pub correct: f64,
    /// Carrying bases, weights, regions, UVs.
    pub carry: f64,
    /// Carrying and fitting the regressor.
    pub regressor: f64,
    /// Checking and assembling the new model.
    pub assemble: f64,
    /// The whole step.
    pub total: f64,
}

/// What one step did.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// The iteration, from 1.
    pub iteration: usize,
    /// Vertices before the step.
    pub vertices_in: usize,
    /// Faces before the step.
    pub faces_in: usize,
    /// Vertices after the step.
    pub vertices_out: usize,
    /// Faces after the step.
    pub faces_out: usize,
    /// Clipping, per part.
    pub clip: ClipReport,
    /// The topology correction.
    pub correction: CorrectionReport,
    /// The skin weights.
    pub weights: WeightReport,
    /// The regressor fit.
    pub regressor: RegressorReport,
    /// Where the time went.
    pub seconds: StepTimings,
}

/// One step's result.
#[derive(Debug, Clone)]
pub struct RerigStep {
    /// The carried rig on the corrected mesh.
    pub model: HeadModel,
    /// `N_out x N_in`: the step's vertex provenance (`template_out = P (template_in + offsets)`).
    pub provenance: CsMat<f64>,
    /// `3 F_out x 3 F_in`: the step's corner provenance.
    pub corner_provenance: CsMat<f64>,
    /// Output face -> the input face it was cut from.
    pub face_provenance: Vec<u32>,
    /// The offsets actually applied, one per input vertex.
    pub clipped_offsets: Vec<[f64; 3]>,
    /// With a [`Lineage`]: the composed provenance from its original model to the output
    /// (`P` times the lineage's provenance).
    pub composed_provenance: Option<CsMat<f64>>,
    /// What was done.
    pub report: StepReport,
}

/// Where a rig came from, for [`rerig_step_in`]: the original model, the composed provenance
/// from it to the step's input (`N_in x N_0`), and the regressor factorisations of the original
/// (kept across steps and calls).
#[derive(Debug)]
pub struct Lineage<'a> {
    /// The original model.
    pub original: &'a HeadModel,
    /// `N_in x N_0`.
    pub provenance: &'a CsMat<f64>,
    /// The original model's regressor factorisations.
    pub cache: &'a mut RegressorCache,
}

/// Why a step could not run.
#[derive(Debug, thiserror::Error)]
pub enum RerigError {
    /// The offsets could not be clipped.
    #[error("offsets: {0}")]
    Clip(#[from] ClipError),
    /// The model's faces do not form a valid half-edge mesh.
    #[error("the model's faces are not a valid mesh: {0}")]
    Mesh(#[from] BuildError),
    /// The correction refused the input.
    #[error("topology correction: {0}")]
    Correction(#[from] CorrectionError),
    /// A channel could not be carried.
    #[error("carrying the rig: {0}")]
    Carry(#[from] CarryError),
    /// The regressor could not be fitted.
    #[error("joint regressor: {0}")]
    Regressor(#[from] RegressorError),
    /// The carried parts failed the model checks.
    #[error("carried rig: {0}")]
    Model(#[from] ModelError),
    /// The offsets callback of [`rerig_loop`] failed.
    #[error("offsets of iteration {iteration}: {message}")]
    Callback {
        /// The iteration.
        iteration: usize,
        /// The callback's message.
        message: String,
    },
    /// More iterations than [`MAX_ITERATIONS`] asked for.
    #[error("iterations: {given} exceeds {MAX_ITERATIONS}")]
    Iterations {
        /// The iterations asked for.
        given: usize,
    },
    /// An offset field fits neither the original vertices nor the current mesh.
    #[error(
        "offsets of iteration {iteration}: {found} rows, expected {original} (original vertices) \
         or {current} (current mesh)"
    )]
    OffsetRows {
        /// The iteration.
        iteration: usize,
        /// The rows given.
        found: usize,
        /// Original vertex count.
        original: usize,
        /// Current vertex count.
        current: usize,
    },
}

/// One refinement iteration on `model` with `offsets` (one per vertex, `f32` or `f64`); the
/// refitted regressor meets `targets` (usually the original model's, [`JointTargets::of`]).
pub fn rerig_step<T: Copy + Into<f64>>(
    model: &HeadModel,
    offsets: &[[T; 3]],
    targets: &JointTargets,
    params: &RerigParams,
) -> Result<RerigStep, RerigError> {
    rerig_step_numbered(model, offsets, targets, params, 1, None)
}

/// [`rerig_step`] for a rig carried from `lineage.original`: the regressor is fitted through the
/// original's cached factorisations where they apply ([`fit_regressor_cached`]), which makes
/// repeated steps (a loop, a training step after another) much cheaper, and the composed
/// provenance is returned. The result is the same constraints met to the same tolerance.
///
/// ```
/// use rig::regressor::{JointTargets, RegressorCache};
/// use rig::rerig::{rerig_step_in, Lineage, RerigParams};
/// let head = rig::procedural::builtin_head();
/// let mut cache = RegressorCache::new();
/// let identity = rig::carry::identity(head.n_vertices());
/// let d = rig::synthetic::hair_offsets(head, 0.05);
/// for _ in 0..2 {
///     let lineage = Lineage { original: head, provenance: &identity, cache: &mut cache };
///     let step = rerig_step_in(head, &d, &JointTargets::of(head), &RerigParams::default(), lineage).unwrap();
///     assert!(step.report.regressor.exact);
/// }
/// assert!(cache.factored_joints() > 0);
/// ```
pub fn rerig_step_in<T: Copy + Into<f64>>(
    model: &HeadModel,
    offsets: &[[T; 3]],
    targets: &JointTargets,
    params: &RerigParams,
    lineage: Lineage<'_>,
) -> Result<RerigStep, RerigError> {
    rerig_step_numbered(model, offsets, targets, params, 1, Some(lineage))
}

fn rerig_step_numbered<T: Copy + Into<f64>>(
    model: &HeadModel,
    offsets: &[[T; 3]],
    targets: &JointTargets,
    params: &RerigParams,
    iteration: usize,
    lineage: Option<Lineage<'_>>,
) -> Result<RerigStep, RerigError> {
    let start = Instant::now();
    let mut seconds = StepTimings::default();
    let clipped = clip_offsets(model, offsets, &params.limits)?;
    let deformed: Vec<[f64; 3]> = model
        .template()
        .iter()
        .zip(&clipped.offsets)
        .map(|(p, d)| [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
        .collect();
    seconds.clip = start.elapsed().as_secs_f64();

    let t = Instant::now();
    let mesh = Mesh::from_triangles(deformed, model.faces())?;
    let cparams = CorrectionParams {
        max_edge: params.max_edge,
        reference: Some(model.template().to_vec()),
        locked: clipped.locked.clone(),
        area_tolerance: params.area_tolerance,
        max_rounds: params.max_rounds,
        ..CorrectionParams::new(params.max_edge)
    };
    let corr = correct_topology(&mesh, &cparams)?;
    drop(mesh);
    seconds.correct = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let p = &corr.provenance;
    let (template, faces) = corr.mesh.to_triangles();
    // The bases are the bulk of the bytes; each is written by one thread.
    let (shape_basis, (expression_basis, pose_basis)) = rayon::join(
        || carry_basis(p, model.shape_basis()),
        || {
            rayon::join(
                || carry_basis(p, model.expression_basis()),
                || carry_basis(p, model.pose_basis()),
            )
        },
    );
    let (shape_basis, expression_basis, pose_basis) =
        (shape_basis?, expression_basis?, pose_basis?);
    let (skin_weights, weights) = carry_weights(p, model.skin_weights(), params.prune_weights)?;
    let regions = carry_regions(p, model.regions());
    let uvs = match model.uvs() {
        Some(uv) => Some(carry_uvs(&corr.corner_provenance, uv, &faces)?),
        None => None,
    };
    let eyelids = match model.eyelids() {
        Some(e) => Some(carry_eyelids(p, e)?),
        None => None,
    };
    seconds.carry = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let base = carry_regressor(p, model.joint_regressor())?;
    let mut composed_provenance = None;
    let (joint_regressor, regressor) = match lineage {
        None => fit_regressor(
            &base,
            &template,
            &shape_basis,
            &expression_basis,
            targets,
            &params.regressor,
        )?,
        Some(l) => {
            let total = compose(p, l.provenance)?;
            let fit = fit_regressor_cached(
                l.cache,
                l.original,
                &total,
                &base,
                &template,
                &shape_basis,
                &expression_basis,
                targets,
                &params.regressor,
            )?;
            composed_provenance = Some(total);
            fit
        }
    };
    seconds.regressor = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let (vertices_out, faces_out) = (template.len(), faces.len());
    let new_model = HeadModel::new(HeadModelParts {
        template,
        shape_basis,
        expression_basis,
        pose_basis,
        joint_regressor,
        parents: model.parents().to_vec(),
        skin_weights,
        faces,
        uvs,
        regions,
        eyelids,
    })?;
    seconds.assemble = t.elapsed().as_secs_f64();
    seconds.total = start.elapsed().as_secs_f64();
    Ok(RerigStep {
        model: new_model,
        report: StepReport {
            iteration,
            vertices_in: model.n_vertices(),
            faces_in: model.faces().len(),
            vertices_out,
            faces_out,
            clip: clipped.report,
            correction: corr.report,
            weights,
            regressor,
            seconds,
        },
        provenance: corr.provenance,
        corner_provenance: corr.corner_provenance,
        face_provenance: corr.face_provenance,
        clipped_offsets: clipped.offsets,
        composed_provenance,
    })
}

/// The offsets of one iteration, as a [`rerig_loop`] callback returns them.
#[derive(Debug, Clone, PartialEq)]
pub enum IterationOffsets {
    /// One offset per vertex of the current mesh (the previous iteration's output).
    Current(Vec<[f64; 3]>),
    /// One offset per vertex of the original model, carried onto the current mesh by the
    /// composed provenance before clipping.
    Original(Vec<[f64; 3]>),
}

/// What a [`rerig_loop`] callback sees at the start of an iteration.
#[derive(Debug, Clone, Copy)]
pub struct IterationInput<'a> {
    /// The iteration, from 1.
    pub iteration: usize,
    /// The current rig (the original model in iteration 1).
    pub model: &'a HeadModel,
    /// The composed provenance from the original model to the current rig (`N_cur x N_0`).
    pub provenance: &'a CsMat<f64>,
}

/// The result of [`rerig_loop`].
#[derive(Debug, Clone)]
pub struct Rerig {
    /// The final rig.
    pub model: HeadModel,
    /// `P_total = P_t ... P_1`, `N_out x N_0`: every output vertex as a combination of the
    /// original template's vertices.
    pub provenance: CsMat<f64>,
    /// Per iteration, the offsets actually applied, on that iteration's input mesh.
    pub clipped_offsets: Vec<Vec<[f64; 3]>>,
    /// Per iteration, what was done.
    pub steps: Vec<StepReport>,
}

/// Runs `iterations` refinement steps from `model`, taking each iteration's offsets from
/// `offsets_for` (given the current rig and the composed provenance). The regressor always
/// targets `model`'s joints.
///
/// ```
/// use rig::rerig::{rerig_loop, IterationOffsets, RerigParams};
/// let head = rig::procedural::builtin_head();
/// let d = rig::synthetic::hair_offsets(head, 0.02);
/// let out = rerig_loop(head, 2, &RerigParams::default(), |_| {
///     Ok::<_, String>(IterationOffsets::Original(d.clone()))
/// })
/// .unwrap();
/// assert_eq!(out.steps.len(), 2);
/// assert_eq!(out.provenance.cols(), head.n_vertices());
/// assert_eq!(out.provenance.rows(), out.model.n_vertices());
/// ```
pub fn rerig_loop<E: std::fmt::Display>(
    model: &HeadModel,
    iterations: usize,
    params: &RerigParams,
    offsets_for: impl FnMut(IterationInput<'_>) -> Result<IterationOffsets, E>,
) -> Result<Rerig, RerigError> {
    rerig_loop_cached(
        model,
        iterations,
        params,
        &mut RegressorCache::new(),
        offsets_for,
    )
}

/// [`rerig_loop`] with the regressor factorisations of `model` kept in `cache`, so calls after
/// the first (a training loop) reuse them.
pub fn rerig_loop_cached<E: std::fmt::Display>(
    model: &HeadModel,
    iterations: usize,
    params: &RerigParams,
    cache: &mut RegressorCache,
    mut offsets_for: impl FnMut(IterationInput<'_>) -> Result<IterationOffsets, E>,
) -> Result<Rerig, RerigError> {
    if iterations > MAX_ITERATIONS {
        return Err(RerigError::Iterations { given: iterations });
    }
    let targets = JointTargets::of(model);
    let n0 = model.n_vertices();
    let mut owned: Option<HeadModel> = None;
    let mut total = crate::carry::identity(n0);
    // Grown as the loop runs: a huge `iterations` costs time, never an allocation up front.
    let mut clipped_offsets = Vec::with_capacity(iterations.min(64));
    let mut steps = Vec::with_capacity(iterations.min(64));
    for iteration in 1..=iterations {
        let current = owned.as_ref().unwrap_or(model);
        let given = offsets_for(IterationInput {
            iteration,
            model: current,
            provenance: &total,
        })
        .map_err(|e| RerigError::Callback {
            iteration,
            message: e.to_string(),
        })?;
        let offsets = match given {
            IterationOffsets::Current(d) if d.len() == current.n_vertices() => d,
            IterationOffsets::Original(d) if d.len() == n0 => {
                crate::carry::carry_points(&total, &d)?
            }
            IterationOffsets::Current(d) | IterationOffsets::Original(d) => {
                return Err(RerigError::OffsetRows {
                    iteration,
                    found: d.len(),
                    original: n0,
                    current: current.n_vertices(),
                });
            }
        };
        let lineage = Lineage {
            original: model,
            provenance: &total,
            cache: &mut *cache,
        };
        let step = rerig_step_numbered(
            current,
            &offsets,
            &targets,
            params,
            iteration,
            Some(lineage),
        )?;
        total = match step.composed_provenance {
            Some(p) => p,
            None => compose(&step.provenance, &total)?,
        };
        clipped_offsets.push(step.clipped_offsets);
        steps.push(step.report);
        owned = Some(step.model);
    }
    Ok(Rerig {
        model: owned.unwrap_or_else(|| model.clone()),
        provenance: total,
        clipped_offsets,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_absurd_iteration_count_is_refused_before_any_work() {
        let head = crate::procedural::builtin_head();
        let mut asked = 0;
        let r = rerig_loop(head, MAX_ITERATIONS + 1, &RerigParams::default(), |_| {
            asked += 1;
            Ok::<_, String>(IterationOffsets::Original(vec![
                [0.0; 3];
                head.n_vertices()
            ]))
        });
        assert!(matches!(r, Err(RerigError::Iterations { given }) if given == MAX_ITERATIONS + 1));
        assert_eq!(asked, 0);
    }
}
