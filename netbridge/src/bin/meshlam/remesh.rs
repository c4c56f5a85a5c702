//! `meshlam remesh IN OUT --target-edge L [--iterations N] [--adaptive] [--feature-angle DEG]
//! [--ignore-seams] [--provenance P.npz] [--json]`: isotropic remeshing of a mesh file, and
//! `meshlam bench remesh MESH --target-edge L [--iterations N] [--repeat R]`.
//!
//! The input OBJ is imported in repair mode, then [`meshcore::remesh::isotropic_remesh`] runs.
//! The UV seams of the input are kept as lines unless `--ignore-seams` is given.
//! `--adaptive` sizes edges by curvature between `L / 4` and `4 L` with the approximation
//! tolerance `L / 10`, graded by 0.3 (override with `--min-edge`, `--max-edge`, `--error`,
//! `--gradation`). The provenance
//! matrix `P` (`N_out x N_in` over the vertices of `IN`: the barycentric location of every output
//! vertex on the input) is written in scipy's `save_npz` CSR layout. When standard error is a
//! terminal, a progress bar there shows the iterations done (logs and pipes get only the report).
//!
//! ```no_run
//! use std::path::Path;
//! let report = netbridge::cli::remesh::remesh_file(
//!     Path::new("in.obj"), Path::new("out.obj"), &netbridge::cli::remesh::RemeshOptions::new(0.01), None,
//! ).unwrap();
//! assert!(report["band_fraction"].as_f64().unwrap() > 0.5);
//! ```

use super::bench::{time_op, BenchReport};
use super::inspect::obj_error;
use super::shared::{import_repaired, print_report, provenance_over_file, ProgressLine};
use super::CliError;
use meshcore::import;
use meshcore::remesh::isotropic::{AdaptiveSizing, IsotropicRemesh};
use meshcore::remesh::{isotropic_remesh_with_progress, IsotropicParams, IsotropicProgress};
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `meshlam remesh`.
#[derive(Debug, clap::Args)]
pub struct RemeshArgs {
    /// The mesh to remesh (OBJ).
    input: PathBuf,
    /// The remeshed mesh to write (OBJ, with UVs when the input has them).
    output: PathBuf,
    #[command(flatten)]
    options: RemeshOptionArgs,
    /// Where to write the provenance matrix P (scipy CSR .npz).
    #[arg(long)]
    provenance: Option<PathBuf>,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// The remeshing options shared by `meshlam remesh` and `meshlam bench remesh`.
#[derive(Debug, Clone, clap::Args)]
pub struct RemeshOptionArgs {
    /// The target edge length L.
    #[arg(long)]
    target_edge: f64,
    /// Iterations of split / collapse / flip / relax / project.
    #[arg(long, default_value_t = 10)]
    iterations: usize,
    /// Curvature-adaptive edge lengths.
    #[arg(long)]
    adaptive: bool,
    /// Adaptive sizing: shortest target edge (default L / 4).
    #[arg(long)]
    min_edge: Option<f64>,
    /// Adaptive sizing: longest target edge (default 4 L).
    #[arg(long)]
    max_edge: Option<f64>,
    /// Adaptive sizing: approximation tolerance (default L / 10).
    #[arg(long)]
    error: Option<f64>,
    /// Adaptive sizing: how fast the target may grow per unit length (default 0.3; "inf":
    /// no grading).
    #[arg(long)]
    gradation: Option<f64>,
    /// Keep edges whose dihedral angle is above DEG degrees.
    #[arg(long)]
    feature_angle: Option<f64>,
    /// Surface tolerance as a fraction of the target length (0: no check).
    #[arg(long, default_value_t = 0.1)]
    surface_tolerance: f64,
    /// Let faces cross UV seams (by default the seams of the input's UVs are kept as lines, so
    /// every output UV is interpolated inside its own chart).
    #[arg(long)]
    ignore_seams: bool,
    /// The most output faces accepted, checked on an estimate before any work (about 500 bytes
    /// of memory each).
    #[arg(long, default_value_t = meshcore::remesh::DEFAULT_MAX_FACES)]
    max_faces: usize,
}

/// Options of [`remesh_file`].
#[derive(Debug, Clone, PartialEq)]
pub struct RemeshOptions {
    /// The parameters passed to the remesher (`locked` is ignored: the file has no lock list).
    pub params: IsotropicParams,
    /// Draw a progress bar on standard error, one step per iteration.
    pub progress: bool,
}

impl RemeshOptions {
    /// Defaults for target edge length `l` (see [`IsotropicParams::new`]).
    pub fn new(l: f64) -> Self {
        RemeshOptions {
            params: IsotropicParams::new(l),
            progress: false,
        }
    }
}

impl RemeshOptionArgs {
    fn to_options(&self) -> RemeshOptions {
        let l = self.target_edge;
        let mut params = IsotropicParams::new(l);
        params.iterations = self.iterations;
        params.feature_angle_deg = self.feature_angle;
        params.surface_tolerance = Some(self.surface_tolerance);
        params.keep_seams = !self.ignore_seams;
        params.max_faces = self.max_faces;
        if self.adaptive {
            params.adaptive = Some(
                AdaptiveSizing::new(
                    self.min_edge.unwrap_or(0.25 * l),
                    self.max_edge.unwrap_or(4.0 * l),
                    self.error.unwrap_or(0.1 * l),
                )
                .with_gradation(self.gradation.unwrap_or(AdaptiveSizing::DEFAULT_GRADATION)),
            );
        }
        RemeshOptions {
            params,
            progress: std::io::stderr().is_terminal(),
        }
    }
}

/// The most remeshing iterations a command runs (the defaults use 10).
const MAX_ITERATIONS: usize = 10_000;

fn remesh(mesh: &meshcore::Mesh, options: &RemeshOptions) -> Result<IsotropicRemesh, CliError> {
    if options.params.iterations > MAX_ITERATIONS {
        return Err(CliError::Invalid(format!(
            "--iterations {} exceeds {MAX_ITERATIONS}",
            options.params.iterations
        )));
    }
    let mut line = ProgressLine::new(options.progress);
    let start = IsotropicProgress {
        iteration: 0,
        iterations: options.params.iterations,
        faces: mesh.n_faces(),
    };
    line.show(&progress_text(start, 0.0));
    let out = isotropic_remesh_with_progress(mesh, &options.params, &mut |at| {
        line.show(&progress_text(at, line.seconds()))
    });
    line.finish();
    out.map_err(|e| CliError::Invalid(e.to_string()))
}

/// The progress line after an iteration.
fn progress_text(at: IsotropicProgress, seconds: f64) -> String {
    format!(
        "remesh {} {}/{} iterations, {} faces, {seconds:.1} s",
        super::shared::bar(at.iteration, at.iterations),
        at.iteration,
        at.iterations,
        at.faces
    )
}

/// Remeshes `input` into `output` and returns the JSON report (see the module docs).
pub fn remesh_file(
    input: &Path,
    output: &Path,
    options: &RemeshOptions,
    provenance: Option<&Path>,
) -> Result<Value, CliError> {
    let (repaired, n_file) = import_repaired(input)?;
    let (out, report) = remesh_repaired(&repaired, n_file, options)?;
    import::save_obj(&out.mesh, output).map_err(|e| obj_error(output, e))?;
    if let Some(p) = provenance {
        let matrix = provenance_over_file(&out.provenance, &repaired.vertex_map, n_file);
        crate::tensor::write_csr_npz(p, &matrix).map_err(CliError::other)?;
    }
    Ok(report)
}

/// What `meshlam remesh` runs (repair-mode import, then the remeshing) on mesh arrays: the
/// remeshed mesh, its provenance over the input vertices and the JSON report.
///
/// ```
/// use netbridge::cli::remesh::{remesh_arrays, RemeshOptions};
/// let (v, f) = meshcore::generate::icosphere(2);
/// let (mesh, p, report) = remesh_arrays(&v, &f, &RemeshOptions::new(0.2)).unwrap();
/// assert_eq!((p.rows(), p.cols()), (mesh.n_vertices(), v.len()));
/// assert!(report["edge_mean"].as_f64().unwrap() > 0.1);
/// ```
pub fn remesh_arrays(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    options: &RemeshOptions,
) -> Result<(meshcore::Mesh, sprs::CsMat<f64>, Value), CliError> {
    let repaired = super::shared::repair_surface(positions, &super::shared::wide_faces(faces))?;
    let (out, report) = remesh_repaired(&repaired, positions.len(), options)?;
    let p = provenance_over_file(&out.provenance, &repaired.vertex_map, positions.len());
    Ok((out.mesh, p, report))
}

/// One continuous remeshing step ([`meshcore::remesh::continuous::continuous_remesh_step`]) of
/// mesh arrays, after the repair-mode import the other array entry points use: the result with
/// its provenance and face provenance over the input's own vertices and faces, and the report.
/// `edge_length` holds one value, or one per input vertex; `locked` lists input vertices.
///
/// ```
/// let (v, f) = meshcore::generate::icosphere(2);
/// let s = netbridge::cli::remesh::continuous_step_arrays(&v, &f, &[0.15], None, true).unwrap();
/// assert_eq!(s.provenance.cols(), v.len());
/// assert_eq!(s.edge_length.len(), s.mesh.n_vertices());
/// ```
pub fn continuous_step_arrays(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    edge_length: &[f64],
    locked: Option<&[usize]>,
    flip: bool,
) -> Result<ContinuousArrays, CliError> {
    use meshcore::remesh::continuous::{continuous_remesh_step, ContinuousParams, EdgeLength};
    let n = positions.len();
    let repaired = super::shared::repair_surface(positions, &super::shared::wide_faces(faces))?;
    let map = &repaired.vertex_map;
    let lengths = match edge_length {
        [l] => EdgeLength::Uniform(*l),
        ls if ls.len() == n => EdgeLength::PerVertex(map.iter().map(|&i| ls[i as usize]).collect()),
        ls => {
            return Err(CliError::Invalid(format!(
                "edge_length: {} values, expected 1 or one per vertex ({n})",
                ls.len()
            )))
        }
    };
    let mut params = ContinuousParams::new(lengths);
    params.flip = flip;
    if let Some(l) = locked {
        let mut flags = vec![false; n];
        for &i in l {
            if i >= n {
                return Err(CliError::Invalid(format!(
                    "locked: vertex {i} out of range (the mesh has {n})"
                )));
            }
            flags[i] = true;
        }
        params.locked = map.iter().map(|&i| flags[i as usize]).collect();
    }
    let start = Instant::now();
    let step = continuous_remesh_step(&repaired.mesh, &params)
        .map_err(|e| CliError::Invalid(e.to_string()))?;
    let r = &step.report;
    let report = json!({
        "vertices_in": n,
        "faces_in": faces.len(),
        "vertices_out": r.vertices_out,
        "faces_out": r.faces_out,
        "collapses": r.collapses,
        "splits": r.splits,
        "flips": r.flips,
        "import_dropped_faces": repaired.report.dropped_faces.len(),
        "seconds": start.elapsed().as_secs_f64(),
    });
    Ok(ContinuousArrays {
        provenance: provenance_over_file(&step.provenance, map, n),
        face_provenance: step
            .face_provenance
            .iter()
            .map(|&f| repaired.face_map[f as usize])
            .collect(),
        edge_length: step.edge_length,
        mesh: step.mesh,
        report,
    })
}

/// The result of [`continuous_step_arrays`].
#[derive(Debug, Clone)]
pub struct ContinuousArrays {
    /// The remeshed mesh.
    pub mesh: meshcore::Mesh,
    /// `N_out x N_in` over the input vertices.
    pub provenance: sprs::CsMat<f64>,
    /// Output face -> input face.
    pub face_provenance: Vec<u32>,
    /// The reference edge length per output vertex.
    pub edge_length: Vec<f64>,
    /// What was done.
    pub report: Value,
}

fn remesh_repaired(
    repaired: &meshcore::import::Repaired,
    n_file: usize,
    options: &RemeshOptions,
) -> Result<(IsotropicRemesh, Value), CliError> {
    let start = Instant::now();
    let out = remesh(&repaired.mesh, options)?;
    let seconds = start.elapsed().as_secs_f64();
    let r = &out.report;
    let report = json!({
        "vertices_in": n_file,
        "faces_in": repaired.report.before.faces,
        "vertices_out": r.vertices_out,
        "faces_out": r.faces_out,
        "target_edge": options.params.target_edge,
        "iterations": r.iterations,
        "adaptive": options.params.adaptive.is_some(),
        "splits": r.splits,
        "collapses": r.collapses,
        "flips": r.flips,
        "cap_flips": r.cap_flips,
        "flat_removals": r.flat_removals,
        "flat_faces": r.flat_faces,
        "feature_edges": r.feature_edges,
        "seam_edges": r.seam_edges,
        "edge_min": r.edge_min,
        "edge_mean": r.edge_mean,
        "edge_max": r.edge_max,
        "band_fraction": r.band_fraction,
        "min_angle_deg": r.min_angle_deg,
        "max_angle_deg": r.max_angle_deg,
        "import_dropped_faces": repaired.report.dropped_faces.len(),
        "seconds": seconds,
    });
    Ok((out, report))
}

/// Runs `meshlam remesh`.
pub fn run(args: RemeshArgs) -> Result<(), CliError> {
    let v = remesh_file(
        &args.input,
        &args.output,
        &args.options.to_options(),
        args.provenance.as_deref(),
    )?;
    let summary = format!(
        "{} -> {} faces, {} splits, {} collapses, {} flips, edges in band {:.3}, min angle {:.2} deg",
        v["faces_in"],
        v["faces_out"],
        v["splits"],
        v["collapses"],
        v["flips"],
        v["band_fraction"].as_f64().unwrap_or(f64::NAN),
        v["min_angle_deg"].as_f64().unwrap_or(f64::NAN),
    );
    print_report(args.json, &v, &args.input, &args.output, &summary)
}

/// Arguments of `meshlam bench remesh`.
#[derive(Debug, clap::Args)]
pub struct BenchRemeshArgs {
    /// The mesh (OBJ).
    mesh: PathBuf,
    #[command(flatten)]
    options: RemeshOptionArgs,
    /// Timed repetitions.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
}

/// Runs `meshlam bench remesh`: times `isotropic_remesh` on the imported mesh (import not timed).
pub fn bench_remesh(args: BenchRemeshArgs) -> Result<BenchReport, CliError> {
    let (repaired, _) = import_repaired(&args.mesh)?;
    let options = RemeshOptions {
        progress: false,
        ..args.options.to_options()
    };
    time_op("remesh", args.repeat, || remesh(&repaired.mesh, &options))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_text_names_the_iteration_and_the_faces() {
        let at = IsotropicProgress {
            iteration: 3,
            iterations: 10,
            faces: 12345,
        };
        assert_eq!(
            progress_text(at, 1.25),
            format!(
                "remesh [{}{}] 3/10 iterations, 12345 faces, 1.2 s",
                "#".repeat(6),
                " ".repeat(14)
            )
        );
    }
}
