//! What `meshlam rerig` runs: the paper's refinement loop on a rig (clip the offsets per part,
//! deform, correct the topology, carry every rig channel, refit the joint regressor; see
//! [`rig::rerig`]) with its offsets, limits and output files.
//!
//! The offsets:
//! - an `.npy` of shape `(N, 3)`: one field; with `--iterations N` it is applied in `N` equal
//!   steps on the original vertices (each step's share clipped on its own), so the total is the
//!   field wherever no limit binds;
//! - an `.npy` of shape `(I, N, 3)`: one field per iteration, on the original vertices;
//! - an `.npz` or `.safetensors` file with `offsets` (one field), or `offsets_1`,
//!   `offsets_2`, ... (one per iteration), or a single entry of any name. A field of iteration `t > 1` may instead have one
//!   row per vertex of that iteration's input mesh; a field with as many rows as the original
//!   model is read as on the original vertices (carried by the composed provenance).
//!
//! Any float dtype (f16, bf16, f32, f64) is accepted and widened to f64 exactly. `--iterations` defaults to the number of
//! fields given.
//!
//! The limits file (JSON; every key optional, unknown keys refused):
//! `{"mode": "per-axis" | "norm", "default": 0.003, "groups": [{"name": "hair", "regions":
//! ["scalp"], "limit": 0.08, "locked": false}, ...]}`; without `groups`, the paper's groups of
//! [`rig::clip::OffsetLimits::meshlam`]. A group may name vertex indices (`"vertices": [0, 1,
//! ...]`) besides or instead of regions, which is how a model without regions gets parts.
//!
//! The output is the open npz layout of [`crate::model_io`] (so `meshlam pose` and FLAME code
//! animate it) plus `provenance_data`, `provenance_indices`, `provenance_indptr`,
//! `provenance_shape` (the composed `P`, scipy CSR parts, `N_out x N_in` over the input model's
//! vertices) and `clipped_offsets` (`N_in x 3`, the offsets applied in iteration 1),
//! `clipped_offsets_2`, ... (later iterations, on that iteration's input mesh).
//!
//! ```no_run
//! use netbridge::model_io::SideFiles;
//! use netbridge::pipeline::{rerig_files, RerigOptions};
//! use std::path::Path;
//! let opts = RerigOptions::default();
//! let side = SideFiles::default();
//! let report =
//!     rerig_files("builtin", &side, Path::new("d.npy"), Path::new("rig.npz"), None, &opts).unwrap();
//! assert!(report.result.regressor_exact);
//! ```

use super::pose::write_posed_obj;
use super::Error;
use crate::model_io::{load_model_with, model_to_npz, npz_compression_for, SideFiles};
use crate::tensor::{csr_to_npz, read_tensors, write_npz, Array, Tensors};
use rig::clip::{ClipMode, GroupClipReport, LimitGroup, OffsetLimits};
use rig::model::HeadModel;
use rig::regressor::RegressorCache;
use rig::rerig::{rerig_loop_cached, IterationOffsets, Rerig, RerigParams, StepReport};
use std::path::Path;
use std::time::Instant;

/// What `rerig` needs besides the files.
#[derive(Debug, Clone, Default)]
pub struct RerigOptions {
    /// Iterations (`None`: one per offset field).
    pub iterations: Option<usize>,
    /// Loop parameters (eps, limits, pruning, regressor).
    pub params: RerigParams,
}

/// The offset fields of a file, in iteration order.
pub fn read_offsets(path: &Path) -> Result<Vec<Vec<[f64; 3]>>, Error> {
    let name = path.display().to_string();
    let bad = |m: String| Error::Input(format!("{name}: {m}"));
    let rows3 = |key: &str, a: &Array| -> Result<Vec<Vec<[f64; 3]>>, Error> {
        let what = if key.is_empty() {
            String::new()
        } else {
            format!("key {key:?}: ")
        };
        let s = a.shape().to_vec();
        let fields = match s.as_slice() {
            [_, 3] => 1,
            [i, _, 3] => *i,
            _ => {
                return Err(bad(format!(
                    "{what}expected an (N, 3) or (I, N, 3) array, got shape {s:?}"
                )));
            }
        };
        let v = a.to_f64_vec().map_err(|e| bad(format!("{what}{e}")))?;
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(bad(format!(
                "{what}the offset of vertex {} is not finite",
                (i / 3) % s[s.len() - 2].max(1)
            )));
        }
        let n = s[s.len() - 2];
        if n == 0 || fields == 0 {
            return Err(bad(format!(
                "{what}the array of shape {s:?} holds no offsets"
            )));
        }
        Ok(v.chunks_exact(3 * n)
            .map(|f| f.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
            .collect())
    };
    let z = read_tensors(path)?;
    // The numbered keys must run 1, 2, ... without a gap, and not sit beside `offsets`.
    let mut numbers: Vec<usize> = z
        .iter()
        .filter_map(|(k, _)| k.strip_prefix("offsets_")?.parse().ok())
        .collect();
    numbers.sort_unstable();
    if z.get("offsets").is_some() && !numbers.is_empty() {
        return Err(bad(format!(
            "holds both \"offsets\" and \"offsets_{}\": give one field or numbered fields",
            numbers[0]
        )));
    }
    if let Some(gap) = (1..=numbers.len()).zip(&numbers).find(|(i, n)| i != *n) {
        return Err(bad(format!(
            "the numbered fields must run offsets_1, offsets_2, ... without a gap; \
             offsets_{} is missing",
            gap.0
        )));
    }
    if let Some(a) = z.get("offsets") {
        return rows3("offsets", a);
    }
    let mut numbered = Vec::new();
    for t in 1.. {
        match z.get(&format!("offsets_{t}")) {
            Some(a) => {
                let mut f = rows3(&format!("offsets_{t}"), a)?;
                if f.len() != 1 {
                    return Err(bad(format!(
                        "key \"offsets_{t}\" must hold one (N, 3) field"
                    )));
                }
                numbered.push(f.remove(0));
            }
            None => break,
        }
    }
    if !numbered.is_empty() {
        return Ok(numbered);
    }
    let (key, a) = z.pick(&["offsets", "offsets_1"])?;
    rows3(if z.len() == 1 { "" } else { key }, a)
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    mode: Option<String>,
    default: Option<f64>,
    groups: Option<Vec<GroupFile>>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct GroupFile {
    name: String,
    #[serde(default)]
    regions: Vec<String>,
    #[serde(default)]
    vertices: Vec<u32>,
    limit: f64,
    #[serde(default)]
    locked: bool,
}

/// Reads a limits file (see the module docs).
pub fn read_limits(path: &Path) -> Result<OffsetLimits, Error> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| Error::io(&name, source))?;
    let f: LimitsFile = serde_json::from_str(&text).map_err(super::within(&name))?;
    let mut l = OffsetLimits::meshlam();
    if let Some(m) = f.mode {
        l.mode = match m.as_str() {
            "per-axis" => ClipMode::PerAxis,
            "norm" => ClipMode::Norm,
            other => {
                return Err(Error::Input(format!(
                    "{name}: mode {other:?}: expected \"per-axis\" or \"norm\""
                )));
            }
        };
    }
    if let Some(d) = f.default {
        l.default_limit = d;
    }
    if let Some(g) = f.groups {
        l.groups = g
            .into_iter()
            .map(|g| LimitGroup {
                name: g.name,
                regions: g.regions,
                vertices: g.vertices,
                limit: g.limit,
                locked: g.locked,
            })
            .collect();
    }
    l.check().map_err(super::within(&name))?;
    Ok(l)
}

/// Runs the loop on `model` with the fields of an offsets file (see the module docs).
pub(crate) fn run_loop(
    model: &HeadModel,
    fields: &[Vec<[f64; 3]>],
    opts: &RerigOptions,
) -> Result<Rerig, Error> {
    run_loop_cached(model, fields, opts, &mut RegressorCache::new())
}

/// Runs the loop on `model` with the fields of an offsets file (see the module docs), keeping
/// `model`'s regressor factorisations in `cache` across calls.
pub fn run_loop_cached(
    model: &HeadModel,
    fields: &[Vec<[f64; 3]>],
    opts: &RerigOptions,
    cache: &mut RegressorCache,
) -> Result<Rerig, Error> {
    if fields.is_empty() {
        return Err(Error::rig_refused("the offsets file holds no field"));
    }
    let iterations = opts.iterations.unwrap_or(fields.len());
    use rig::rerig::MAX_ITERATIONS;
    if iterations > MAX_ITERATIONS {
        return Err(Error::Input(format!(
            "--iterations {iterations} exceeds {MAX_ITERATIONS}"
        )));
    }
    if iterations == 0 {
        return Err(Error::Input("--iterations must be at least 1".into()));
    }
    let split = fields.len() == 1 && iterations > 1;
    if !split && fields.len() != iterations {
        return Err(Error::rig_refused(format!(
            "{iterations} iterations asked for, but the offsets file holds {} fields",
            fields.len()
        )));
    }
    let n0 = model.n_vertices();
    if fields[0].len() != n0 {
        return Err(Error::rig_refused(format!(
            "the offsets of iteration 1 have {} rows, the model has {n0} vertices",
            fields[0].len()
        )));
    }
    let share = 1.0 / iterations as f64;
    rerig_loop_cached(model, iterations, &opts.params, cache, |input| {
        let t = input.iteration;
        if split {
            let d = fields[0].iter().map(|v| v.map(|x| x * share)).collect();
            return Ok::<_, String>(IterationOffsets::Original(d));
        }
        let d = fields[t - 1].clone();
        Ok(if d.len() == n0 {
            IterationOffsets::Original(d)
        } else {
            IterationOffsets::Current(d)
        })
    })
    .map_err(Error::from)
}

/// One step's report as `meshlam rerig --json` prints it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StepSummary {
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
    /// Vertices clipped, over all parts.
    pub clipped: usize,
    /// Locked vertices.
    pub locked: usize,
    /// Clipping, per part.
    pub clip: Vec<GroupClipReport>,
    /// The topology correction.
    pub correction: StepCorrection,
    /// The skin weights.
    pub weights: StepWeights,
    /// The regressor fit.
    pub regressor: StepRegressor,
    /// Where the time went, seconds.
    pub seconds: StepSeconds,
}

/// The correction counts of a step's summary (fields as in [`meshcore::remesh::CorrectionReport`],
/// `max_unpinned_edge_out` its `max_unlocked_edge_out`).
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct StepCorrection {
    pub splits: usize,
    pub folds_fixed_by_flip: usize,
    pub folds_fixed_by_collapse: usize,
    pub folds_remaining: usize,
    pub removed_faces: usize,
    pub tiny_faces_remaining: usize,
    pub holes_filled: usize,
    pub pinned_long_edges: usize,
    pub max_edge_out: f64,
    pub max_unpinned_edge_out: f64,
}

/// The skin-weight counts of a step's summary (fields as in [`rig::carry::WeightReport`]).
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct StepWeights {
    pub max_influences: usize,
    pub pruned_vertices: usize,
    pub max_prune_deviation: f64,
}

/// The regressor fit of a step's summary (fields as in [`rig::regressor::RegressorReport`]);
/// `cached_joints` counts the joints whose row came from the regressor cache.
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct StepRegressor {
    pub exact: bool,
    pub cached_joints: usize,
    pub max_residual: f64,
    pub nonzeros: usize,
    pub negative_entries: usize,
    pub joints: Vec<JointSummary>,
}

/// One joint's fit in a step's summary (fields as in [`rig::regressor::JointFit`]).
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct JointSummary {
    pub joint: usize,
    pub base_residual: f64,
    pub residual: f64,
    pub exact: bool,
    pub support: usize,
    pub nonzeros: usize,
    pub negative: usize,
    pub min_entry: f64,
    pub dependent_constraints: usize,
    pub cached: bool,
}

/// The timings of a step's summary, seconds (fields as in [`rig::rerig::StepTimings`]).
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct StepSeconds {
    pub clip: f64,
    pub correct: f64,
    pub carry: f64,
    pub regressor: f64,
    pub assemble: f64,
    pub total: f64,
}

/// The summary of one step's report.
pub(crate) fn step_summary(s: &StepReport) -> StepSummary {
    let c = &s.correction;
    let r = &s.regressor;
    StepSummary {
        iteration: s.iteration,
        vertices_in: s.vertices_in,
        faces_in: s.faces_in,
        vertices_out: s.vertices_out,
        faces_out: s.faces_out,
        clipped: s.clip.clipped,
        locked: s.clip.locked,
        clip: s.clip.groups.clone(),
        correction: StepCorrection {
            splits: c.splits,
            folds_fixed_by_flip: c.folds_fixed_by_flip,
            folds_fixed_by_collapse: c.folds_fixed_by_collapse,
            folds_remaining: c.folds_remaining,
            removed_faces: c.removed_faces,
            tiny_faces_remaining: c.tiny_faces_remaining,
            holes_filled: c.holes_filled,
            pinned_long_edges: c.pinned_long_edges,
            max_edge_out: c.max_edge_out,
            max_unpinned_edge_out: c.max_unlocked_edge_out,
        },
        weights: StepWeights {
            max_influences: s.weights.max_influences,
            pruned_vertices: s.weights.pruned_vertices,
            max_prune_deviation: s.weights.max_prune_deviation,
        },
        regressor: StepRegressor {
            exact: r.exact,
            cached_joints: r.joints.iter().filter(|j| j.cached).count(),
            max_residual: r.max_residual,
            nonzeros: r.nonzeros,
            negative_entries: r.negative_entries,
            joints: r
                .joints
                .iter()
                .map(|j| JointSummary {
                    joint: j.joint,
                    base_residual: j.base_residual,
                    residual: j.residual,
                    exact: j.exact,
                    support: j.support,
                    nonzeros: j.nonzeros,
                    negative: j.negative,
                    min_entry: j.min_entry,
                    dependent_constraints: j.dependent_constraints,
                    cached: j.cached,
                })
                .collect(),
        },
        seconds: StepSeconds {
            clip: s.seconds.clip,
            correct: s.seconds.correct,
            carry: s.seconds.carry,
            regressor: s.seconds.regressor,
            assemble: s.seconds.assemble,
            total: s.seconds.total,
        },
    }
}

/// What a refinement loop did: the final mesh, whether every refit was exact, and each step
/// (the report of `Model.rerig` in the Python package).
#[derive(Debug, Clone, serde::Serialize)]
pub struct LoopSummary {
    /// Vertices of the final rig.
    pub vertices_out: usize,
    /// Faces of the final rig.
    pub faces_out: usize,
    /// Iterations run.
    pub iterations: usize,
    /// Whether every step's regressor fit was exact.
    pub regressor_exact: bool,
    /// The steps.
    pub steps: Vec<StepSummary>,
    /// One line per part of a step where clipping changed more than 1 % of the vertices
    /// ([`clip_warnings`]).
    pub warnings: Vec<String>,
}

/// The fraction of a part's vertices whose clipping earns a warning.
pub const CLIP_WARNING_FRACTION: f64 = 0.01;

/// One line per part of a step where clipping changed more than [`CLIP_WARNING_FRACTION`] of
/// the vertices: the iteration, the part, the count and the longest offset given.
pub fn clip_warnings(steps: &[StepReport]) -> Vec<String> {
    steps
        .iter()
        .flat_map(|s| {
            s.clip
                .warnings(CLIP_WARNING_FRACTION)
                .into_iter()
                .map(move |w| format!("iteration {}: {w}", s.iteration))
        })
        .collect()
}

/// Refuses, before any work, limits that name regions for a model without any (a FLAME file
/// loaded without its masks), with what to give instead, and limits other than the paper's
/// whose parts name a region the model lacks (or an empty name).
pub fn check_limits_for(
    model_name: &str,
    model: &HeadModel,
    limits: &rig::clip::OffsetLimits,
) -> Result<(), Error> {
    match limits.check_model(model) {
        Err(rig::clip::ClipError::NoRegions { default_limit }) => Err(Error::Input(format!(
            "{model_name} has no part regions, so every vertex would be clipped at the face \
             limit {default_limit}: give --masks FLAME_masks.pkl, a --limits file whose groups \
             name \"vertices\", or --uniform-limit METRES"
        ))),
        Err(e) => Err(Error::Input(format!("--limits: {e}"))),
        Ok(()) => {
            // The paper's groups name regions a model may lack (FLAME's masks have no eyelids
            // region); a group anyone wrote must name regions the model has.
            if limits.groups == OffsetLimits::meshlam().groups {
                return Ok(());
            }
            for g in &limits.groups {
                if let Some(r) = g.regions.iter().find(|r| model.region(r).is_none()) {
                    let have: Vec<&str> = model.regions().keys().map(String::as_str).collect();
                    return Err(Error::Input(format!(
                        "--limits: part {:?} names region {r:?}, which {model_name} does not \
                         have (it has: {})",
                        g.name,
                        have.join(", ")
                    )));
                }
            }
            Ok(())
        }
    }
}

/// The summary of a loop's result.
pub fn loop_summary(r: &Rerig) -> LoopSummary {
    LoopSummary {
        vertices_out: r.model.n_vertices(),
        faces_out: r.model.faces().len(),
        iterations: r.steps.len(),
        regressor_exact: r.steps.iter().all(|s| s.regressor.exact),
        steps: r.steps.iter().map(step_summary).collect(),
        warnings: clip_warnings(&r.steps),
    }
}

/// What `meshlam rerig --json` prints: the loop's summary with the input model and totals.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RerigSummary {
    /// The model as given.
    pub model: String,
    /// Vertices of the input model.
    pub vertices_in: usize,
    /// Faces of the input model.
    pub faces_in: usize,
    /// The loop.
    #[serde(flatten)]
    pub result: LoopSummary,
    /// Offsets clipped, over all steps.
    pub clipped: usize,
    /// The largest regressor residual over all steps.
    pub regressor_max_residual: f64,
    /// The longest edge after the last step.
    pub max_edge_out: Option<f64>,
    /// Seconds of the loop (reading and writing not counted).
    pub seconds: f64,
}

/// The archive `meshlam rerig` writes: the open layout of the final model, the composed
/// provenance under `provenance_*` and the clipped offsets of every iteration.
pub(crate) fn rerig_npz(out: &Rerig, name: &str) -> Tensors {
    let mut z = model_to_npz(&out.model, name);
    for (key, a) in csr_to_npz(&out.provenance, name).iter() {
        if key != "format" {
            z.insert(&format!("provenance_{key}"), a.clone());
        }
    }
    for (t, d) in out.clipped_offsets.iter().enumerate() {
        let key = if t == 0 {
            "clipped_offsets".to_string()
        } else {
            format!("clipped_offsets_{}", t + 1)
        };
        let flat: Vec<f64> = d.iter().flatten().copied().collect();
        if let Ok(a) = Array::from_vec(&[d.len(), 3], flat) {
            z.insert(&key, a);
        }
    }
    z
}

/// Runs `rerig` on files and returns its report.
pub fn rerig_files(
    model_spec: &str,
    side: &SideFiles,
    offsets: &Path,
    out: &Path,
    mesh: Option<&Path>,
    opts: &RerigOptions,
) -> Result<RerigSummary, Error> {
    let model = load_model_with(model_spec, side)?;
    check_limits_for(model_spec, &model, &opts.params.limits)?;
    let fields = read_offsets(offsets)?;
    let start = Instant::now();
    let result = run_loop(&model, &fields, opts)?;
    let seconds = start.elapsed().as_secs_f64();
    let name = out.display().to_string();
    let z = rerig_npz(&result, &name);
    write_npz(out, &z, npz_compression_for(&result.model)).map_err(super::within(&name))?;
    if let Some(m) = mesh {
        write_posed_obj(&result.model, result.model.template(), m)?;
    }
    let last = result.steps.last();
    Ok(RerigSummary {
        model: model_spec.to_string(),
        vertices_in: model.n_vertices(),
        faces_in: model.faces().len(),
        clipped: result.steps.iter().map(|s| s.clip.clipped).sum::<usize>(),
        regressor_max_residual: result
            .steps
            .iter()
            .map(|s| s.regressor.max_residual)
            .fold(0.0, f64::max),
        max_edge_out: last.map(|s| s.correction.max_edge_out),
        result: loop_summary(&result),
        seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model_io::read_model_npz;
    use crate::tensor::{
        bf16, f16, read_csr_npz, read_npz, write_npy, write_npz, write_safetensors, Compression,
    };
    use std::path::PathBuf;

    fn temp(name: &str) -> PathBuf {
        let dir = super::super::test_support::test_dir("rerig");
        dir.join(name)
    }

    #[test]
    fn offset_fields_are_one_or_numbered_without_a_gap() {
        let field = || Array::from_vec(&[2, 3], vec![0.0f64; 6]).unwrap();
        let write = |name: &str, keys: &[&str]| {
            let mut z = Tensors::new(name);
            for k in keys {
                z.insert(k, field());
            }
            let p = temp(name);
            write_npz(&p, &z, Compression::Stored).unwrap();
            p
        };
        let both = write("both.npz", &["offsets", "offsets_1"]);
        let e = read_offsets(&both).unwrap_err().to_string();
        assert!(e.contains("both \"offsets\" and \"offsets_1\""), "{e}");
        let gap = write("gap.npz", &["offsets_1", "offsets_3"]);
        let e = read_offsets(&gap).unwrap_err().to_string();
        assert!(e.contains("offsets_2 is missing"), "{e}");
        let late = write("late.npz", &["offsets_2"]);
        let e = read_offsets(&late).unwrap_err().to_string();
        assert!(e.contains("offsets_1 is missing"), "{e}");
        let good = write("good.npz", &["offsets_1", "offsets_2", "offsets_3"]);
        assert_eq!(read_offsets(&good).unwrap().len(), 3);
    }

    #[test]
    fn the_builtin_head_is_rerigged_into_a_model_meshlam_can_read_back() {
        let head = rig::procedural::builtin_head();
        let d = rig::synthetic::hair_offsets(head, 0.04);
        let offsets = temp("d.npy");
        let flat: Vec<f32> = d.iter().flatten().map(|&x| x as f32).collect();
        write_npy(&offsets, &Array::from_vec(&[d.len(), 3], flat).unwrap()).unwrap();
        let out = temp("rig.npz");
        let mesh = temp("rig.obj");
        let opts = RerigOptions {
            iterations: Some(2),
            ..Default::default()
        };
        let v = rerig_files(
            "builtin",
            &SideFiles::default(),
            &offsets,
            &out,
            Some(&mesh),
            &opts,
        )
        .unwrap();
        assert_eq!(v.result.iterations, 2);
        assert!(v.result.regressor_exact);
        let back = read_model_npz(&out).unwrap();
        assert_eq!(back.n_vertices(), v.result.vertices_out);
        assert!(back.n_vertices() > head.n_vertices());
        assert_eq!(back.n_joints(), 5);
        // The provenance parts read as a scipy CSR matrix over the input model's vertices.
        let z = read_npz(&out).unwrap();
        let mut pz = Tensors::new("p");
        for k in ["data", "indices", "indptr", "shape"] {
            pz.insert(k, z.require(&format!("provenance_{k}")).unwrap().clone());
        }
        pz.insert("format", Array::bytes_scalar(b"csr"));
        let pfile = temp("p.npz");
        write_npz(&pfile, &pz, Compression::Stored).unwrap();
        let p = read_csr_npz(&pfile).unwrap();
        assert_eq!((p.rows(), p.cols()), (back.n_vertices(), head.n_vertices()));
        assert_eq!(
            z.require("clipped_offsets").unwrap().shape(),
            &[head.n_vertices(), 3]
        );
        let second = z.require("clipped_offsets_2").unwrap().shape().to_vec();
        assert_eq!(second[1], 3);
        assert!(second[0] > head.n_vertices());
        // The OBJ holds the final template with UVs.
        let data = meshcore::import::read_obj(&mesh).unwrap();
        assert_eq!(data.positions.len(), back.n_vertices());
        assert!(data.texcoord_faces.is_some() && !data.texcoords.is_empty());
    }

    #[test]
    fn offsets_read_alike_from_npy_npz_and_safetensors_in_every_float_dtype() {
        let head = rig::procedural::builtin_head();
        let d = rig::synthetic::hair_offsets(head, 0.04);
        let n = d.len();
        // Values a half float holds exactly, so every dtype gives the same f64 field.
        let flat: Vec<f64> = d
            .iter()
            .flatten()
            .map(|&x| bf16::from_f64(x).to_f64())
            .collect();
        let arrays = [
            Array::from_vec(&[n, 3], flat.clone()).unwrap(),
            Array::from_vec(&[n, 3], flat.iter().map(|&x| x as f32).collect()).unwrap(),
            Array::from_vec(&[n, 3], flat.iter().map(|&x| f16::from_f64(x)).collect()).unwrap(),
            Array::from_vec(&[n, 3], flat.iter().map(|&x| bf16::from_f64(x)).collect()).unwrap(),
        ];
        let want: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        for (i, a) in arrays.iter().enumerate() {
            let mut t = Tensors::new("d");
            t.insert("offsets", a.clone());
            t.insert("unrelated", Array::scalar(1u8));
            let st = temp(&format!("d{i}.safetensors"));
            write_safetensors(&st, &t).unwrap();
            let got = read_offsets(&st).unwrap();
            // f16 cannot hold every bf16 value: compare with the f16-rounded field there.
            let expect: Vec<[f64; 3]> = if a.dtype() == crate::tensor::DType::F16 {
                want.iter()
                    .map(|p| p.map(|x| f16::from_f64(x).to_f64()))
                    .collect()
            } else {
                want.clone()
            };
            assert_eq!(got, vec![expect.clone()], "{}", a.dtype());
            if a.dtype() != crate::tensor::DType::BF16 {
                let npy = temp(&format!("d{i}.npy"));
                write_npy(&npy, a).unwrap();
                assert_eq!(read_offsets(&npy).unwrap(), vec![expect.clone()]);
                let npz = temp(&format!("d{i}.npz"));
                write_npz(&npz, &t, Compression::Stored).unwrap();
                assert_eq!(read_offsets(&npz).unwrap(), vec![expect]);
            }
        }
        // Several entries and none named `offsets`: the error lists them.
        let mut t = Tensors::new("d");
        t.insert("a", arrays[0].clone());
        t.insert("b", arrays[1].clone());
        let st = temp("ambiguous.safetensors");
        write_safetensors(&st, &t).unwrap();
        let e = read_offsets(&st).unwrap_err().to_string();
        assert!(
            e.contains("ambiguous.safetensors") && e.contains("a, b"),
            "{e}"
        );
    }

    #[test]
    fn offsets_and_limits_that_do_not_fit_are_errors_naming_the_problem() {
        let head = rig::procedural::builtin_head();
        let n = head.n_vertices();
        let bad = temp("bad.npy");
        write_npy(
            &bad,
            &Array::from_vec(&[n, 2], vec![0.0f64; 2 * n]).unwrap(),
        )
        .unwrap();
        let e = read_offsets(&bad).unwrap_err().to_string();
        assert!(e.contains("(N, 3)") && e.contains("bad.npy"), "{e}");
        let short = temp("short.npy");
        write_npy(&short, &Array::from_vec(&[5, 3], vec![0.0f64; 15]).unwrap()).unwrap();
        let fields = read_offsets(&short).unwrap();
        let e = run_loop(head, &fields, &RerigOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("5 rows"), "{e}");
        let mut nan = vec![0.0f64; 3 * n];
        nan[3 * 7 + 1] = f64::NAN;
        let nanf = temp("nan.npy");
        write_npy(&nanf, &Array::from_vec(&[n, 3], nan).unwrap()).unwrap();
        let e = read_offsets(&nanf).unwrap_err().to_string();
        assert!(e.contains("vertex 7"), "{e}");
        let lim = temp("limits.json");
        std::fs::write(
            &lim,
            r#"{"groups": [{"name": "hair", "regions": ["scalp"], "limit": -1}]}"#,
        )
        .unwrap();
        let e = read_limits(&lim).unwrap_err().to_string();
        assert!(e.contains("hair"), "{e}");
        std::fs::write(&lim, r#"{"defualt": 0.01}"#).unwrap();
        let e = read_limits(&lim).unwrap_err().to_string();
        assert!(e.contains("defualt"), "{e}");
        std::fs::write(&lim, r#"{"mode": "norm", "default": 0.01}"#).unwrap();
        let l = read_limits(&lim).unwrap();
        assert_eq!((l.mode, l.default_limit), (ClipMode::Norm, 0.01));
        assert_eq!(l.groups, OffsetLimits::meshlam().groups);
        let two = vec![vec![[0.0; 3]; n], vec![[0.0; 3]; n]];
        let opts = RerigOptions {
            iterations: Some(3),
            ..Default::default()
        };
        let e = run_loop(head, &two, &opts).unwrap_err().to_string();
        assert!(e.contains("2 fields"), "{e}");
    }
}
