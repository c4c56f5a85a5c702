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

use crate::bench::{time_op, BenchReport};
use crate::output::{print_report, CliError};
use crate::progress::{bar, ProgressLine};
use meshcore::remesh::isotropic::AdaptiveSizing;
use meshcore::remesh::{IsotropicParams, IsotropicProgress};
use netbridge::pipeline::{self, RemeshOptions};
use std::io::IsTerminal;
use std::path::PathBuf;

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
        RemeshOptions { params }
    }
}

/// The progress line after an iteration.
fn progress_text(at: IsotropicProgress, seconds: f64) -> String {
    format!(
        "remesh {} {}/{} iterations, {} faces, {seconds:.1} s",
        bar(at.iteration, at.iterations),
        at.iteration,
        at.iterations,
        at.faces
    )
}

/// Runs `f` with a progress callback that redraws a progress line on standard error (when
/// `enabled`), then ends the line.
fn with_progress<T>(enabled: bool, f: impl FnOnce(pipeline::Progress<'_>) -> T) -> T {
    let mut line = ProgressLine::new(enabled);
    let out = f(&mut |at| line.show(&progress_text(at, line.seconds())));
    line.finish();
    out
}

/// Runs `meshlam remesh`.
pub fn run(args: RemeshArgs) -> Result<(), CliError> {
    let options = args.options.to_options();
    let v = with_progress(std::io::stderr().is_terminal(), |progress| {
        pipeline::remesh_file(
            &args.input,
            &args.output,
            &options,
            args.provenance.as_deref(),
            progress,
        )
    })?;
    let v = serde_json::to_value(v)?;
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
    let (repaired, _) = pipeline::import_repaired(&args.mesh)?;
    let options = args.options.to_options();
    time_op("remesh", args.repeat, || {
        pipeline::remesh_mesh(&repaired.mesh, &options, &mut |_| {})
    })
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
