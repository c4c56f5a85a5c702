//! `meshlam correct IN OUT --max-edge EPS [--reference REF] [--lock FILE] [--provenance P.npz]
//! [--json]`: the paper's topology correction on a mesh file, and `meshlam bench correct`.
//!
//! The input OBJ is imported in repair mode (faces wound against their neighbours are re-wound),
//! then [`meshcore::remesh::correct_topology`] runs (closed components wound inward are re-wound
//! outward); `rewound_faces` counts both (`import_rewound_faces` + `outward_rewound_faces`).
//! `REF` (an OBJ or an `N x 3` .npy) holds the positions before the deformation, one per vertex
//! of `IN`; `FILE` lists the vertex indices of `IN` to lock (an integer .npy or
//! whitespace-separated text).
//! The provenance matrix `P` (`N_out x N_in` over the vertices of `IN`) is written in scipy's
//! `save_npz` CSR layout.
//!
//! ```no_run
//! use std::path::Path;
//! let report = netbridge::cli::correct::correct_file(
//!     Path::new("deformed.obj"), Path::new("corrected.obj"), 0.01, None, None, None,
//!     meshcore::remesh::DEFAULT_MAX_FACES,
//! ).unwrap();
//! assert!(report["max_edge_out"].as_f64().unwrap() <= 0.01);
//! ```

use super::bench::{time_op, BenchReport};
use super::inspect::obj_error;
use super::shared::{import_repaired, print_report, provenance_over_file};
use super::CliError;
use meshcore::import::{self, Repaired};
use meshcore::remesh::{correct_topology, CorrectionParams};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `meshlam correct`.
#[derive(Debug, clap::Args)]
pub struct CorrectArgs {
    /// The deformed mesh (OBJ).
    input: PathBuf,
    /// The corrected mesh to write (OBJ, with UVs when the input has them).
    output: PathBuf,
    /// The longest edge allowed in the output (the paper's eps).
    #[arg(long)]
    max_edge: f64,
    /// Positions before the deformation (OBJ, or N x 3 in a tensor file: .npy, or `positions`
    /// of an .npz / .safetensors), one per vertex of the input.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Vertex indices of the input to lock (integer tensor file: .npy, or `locked` of an .npz /
    /// .safetensors; or whitespace-separated text).
    #[arg(long)]
    lock: Option<PathBuf>,
    /// Where to write the provenance matrix P (scipy CSR .npz).
    #[arg(long)]
    provenance: Option<PathBuf>,
    /// The most output faces accepted, checked on an estimate before any work (about 500 bytes
    /// of memory each).
    #[arg(long, default_value_t = meshcore::remesh::DEFAULT_MAX_FACES)]
    max_faces: usize,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Arguments of `meshlam bench correct`.
#[derive(Debug, clap::Args)]
pub struct BenchCorrectArgs {
    /// The deformed mesh (OBJ).
    mesh: PathBuf,
    /// The longest edge allowed.
    #[arg(long)]
    max_edge: f64,
    /// Positions before the deformation (OBJ or N x 3 .npy).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Timed repetitions.
    #[arg(long, default_value_t = 10)]
    repeat: usize,
}

fn read_positions(path: &Path) -> Result<Vec<[f64; 3]>, CliError> {
    if crate::tensor::TensorFormat::of_path(path).is_some() {
        let t = crate::tensor::read_tensors(path).map_err(CliError::other)?;
        let (_, a) = t
            .pick(&["positions", "reference"])
            .map_err(CliError::other)?;
        if a.shape().len() != 2 || a.shape()[1] != 3 {
            return Err(CliError::Invalid(format!(
                "{}: expected an N x 3 array, got shape {:?}",
                path.display(),
                a.shape()
            )));
        }
        let v = a.to_f64_vec().map_err(CliError::other)?;
        Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    } else {
        Ok(import::read_obj(path)
            .map_err(|e| obj_error(path, e))?
            .positions)
    }
}

fn read_indices(path: &Path) -> Result<Vec<usize>, CliError> {
    if crate::tensor::TensorFormat::of_path(path).is_some() {
        let t = crate::tensor::read_tensors(path).map_err(CliError::other)?;
        let (_, a) = t.pick(&["locked", "indices"]).map_err(CliError::other)?;
        return a
            .to_index_vec()
            .map_err(|e| CliError::Invalid(format!("--lock {}: {e}", path.display())));
    }
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Io {
        path: path.display().to_string(),
        source,
    })?;
    text.split_whitespace()
        .map(|t| {
            t.parse::<usize>().map_err(|_| {
                CliError::Invalid(format!("{}: {t:?} is not a vertex index", path.display()))
            })
        })
        .collect()
}

/// Builds the correction parameters over the repaired mesh's vertices from per-file-vertex
/// reference positions and locked indices.
fn params_for(
    repaired: &Repaired,
    n_file: usize,
    max_edge: f64,
    reference: Option<&[[f64; 3]]>,
    locked: Option<&[usize]>,
) -> Result<CorrectionParams, CliError> {
    let mut params = CorrectionParams::new(max_edge);
    let map = &repaired.vertex_map;
    if let Some(pos) = reference {
        if pos.len() != n_file {
            return Err(CliError::Invalid(format!(
                "reference: {} positions, but the mesh has {n_file} vertices",
                pos.len()
            )));
        }
        params.reference = Some(map.iter().map(|&i| pos[i as usize]).collect());
    }
    if let Some(l) = locked {
        let mut flags = vec![false; n_file];
        for &i in l {
            if i >= n_file {
                return Err(CliError::Invalid(format!(
                    "locked: vertex {i} out of range (the mesh has {n_file})"
                )));
            }
            flags[i] = true;
        }
        params.locked = map.iter().map(|&i| flags[i as usize]).collect();
    }
    Ok(params)
}

/// Imports `input` in repair mode and builds the correction parameters over its vertices.
fn prepare(
    input: &Path,
    max_edge: f64,
    reference: Option<&Path>,
    lock: Option<&Path>,
) -> Result<(Repaired, CorrectionParams, usize), CliError> {
    let (repaired, n_file) = import_repaired(input)?;
    let with_file = |p: &Path, e: CliError| match e {
        CliError::Invalid(m) => CliError::Invalid(format!("{}: {m}", p.display())),
        other => other,
    };
    let reference = reference
        .map(|r| read_positions(r).map(|v| (r, v)))
        .transpose()?;
    let locked = lock.map(|l| read_indices(l).map(|v| (l, v))).transpose()?;
    if let Some((r, pos)) = &reference
        && pos.len() != n_file
    {
        return Err(with_file(
            r,
            CliError::Invalid(format!(
                "{} vertices, but {} has {n_file}",
                pos.len(),
                input.display()
            )),
        ));
    }
    let params = params_for(
        &repaired,
        n_file,
        max_edge,
        reference.as_ref().map(|(_, v)| v.as_slice()),
        locked.as_ref().map(|(_, v)| v.as_slice()),
    )
    .map_err(|e| match &locked {
        Some((l, _)) => with_file(l, e),
        None => e,
    })?;
    Ok((repaired, params, n_file))
}

/// The correction of a mesh given as raw arrays, with everything mapped back to the input's
/// own vertices, faces and corners (the repair-mode import may drop or reorder them).
#[derive(Debug, Clone)]
pub struct CorrectedArrays {
    /// The corrected mesh.
    pub mesh: meshcore::Mesh,
    /// `N_out x N_in` over the input vertices.
    pub provenance: sprs::CsMat<f64>,
    /// Output face -> input face.
    pub face_provenance: Vec<u32>,
    /// `3 F_out x 3 F_in` over the input corners.
    pub corner_provenance: sprs::CsMat<f64>,
    /// The report, as `meshlam correct --json` prints it.
    pub report: Value,
}

/// Runs what `meshlam correct` runs (repair-mode import, then the correction) on parsed mesh
/// data; `reference` and `locked` are over the data's vertices.
///
/// ```
/// let (v, f) = meshcore::generate::icosphere(1);
/// let c = netbridge::cli::correct::correct_arrays(&v, &f, 0.3, None, None).unwrap();
/// assert_eq!(c.provenance.cols(), v.len());
/// assert!(c.report["max_edge_out"].as_f64().unwrap() <= 0.3 + 1e-12);
/// ```
pub fn correct_arrays(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    max_edge: f64,
    reference: Option<&[[f64; 3]]>,
    locked: Option<&[usize]>,
) -> Result<CorrectedArrays, CliError> {
    let repaired = super::shared::repair_surface(positions, &super::shared::wide_faces(faces))?;
    let params = params_for(&repaired, positions.len(), max_edge, reference, locked)?;
    let (c, report) = run_correction(&repaired, &params, positions.len())?;
    let face_provenance = c
        .face_provenance
        .iter()
        .map(|&f| repaired.face_map[f as usize])
        .collect();
    let mut corners = sprs::TriMat::new((c.corner_provenance.rows(), 3 * faces.len()));
    for (row, vec) in c.corner_provenance.outer_iterator().enumerate() {
        for (col, &w) in vec.iter() {
            let (f, k) = (col / 3, col % 3);
            let to = 3 * repaired.face_map[f] as usize + usize::from(repaired.corner_map[f][k]);
            corners.add_triplet(row, to, w);
        }
    }
    Ok(CorrectedArrays {
        provenance: provenance_over_file(&c.provenance, &repaired.vertex_map, positions.len()),
        face_provenance,
        corner_provenance: corners.to_csr(),
        mesh: c.mesh,
        report,
    })
}

/// The correction and its JSON report.
fn run_correction(
    repaired: &Repaired,
    params: &CorrectionParams,
    n_file: usize,
) -> Result<(meshcore::remesh::Correction, Value), CliError> {
    let start = Instant::now();
    let c =
        correct_topology(&repaired.mesh, params).map_err(|e| CliError::Invalid(e.to_string()))?;
    let seconds = start.elapsed().as_secs_f64();
    let r = &c.report;
    let report = json!({
        "vertices_in": n_file,
        "faces_in": repaired.report.before.faces,
        "vertices_out": r.vertices_out,
        "faces_out": r.faces_out,
        "splits": r.splits,
        "rewound_faces": repaired.report.flipped_faces.len() + r.rewound_faces,
        "import_rewound_faces": repaired.report.flipped_faces.len(),
        "outward_rewound_faces": r.rewound_faces,
        "folds_fixed": r.folds_fixed_by_flip + r.folds_fixed_by_collapse,
        "folds_fixed_by_flip": r.folds_fixed_by_flip,
        "folds_fixed_by_collapse": r.folds_fixed_by_collapse,
        "folds_remaining": r.folds_remaining,
        "removed_faces": r.removed_faces,
        "tiny_faces_remaining": r.tiny_faces_remaining,
        "holes_filled": r.holes_filled,
        "holes_unfilled": r.holes_unfilled,
        "deleted_faces": r.deleted_faces,
        "refine_flips": r.refine_flips,
        "locked_long_edges": r.locked_long_edges,
        "pinned_long_edges": r.pinned_long_edges,
        "max_edge_out": r.max_edge_out,
        "max_unpinned_edge_out": r.max_unlocked_edge_out,
        "rounds": r.rounds,
        "import_dropped_faces": repaired.report.dropped_faces.len(),
        "seconds": seconds,
    });
    Ok((c, report))
}

/// Runs the correction on files and returns the JSON report (see the module docs).
pub fn correct_file(
    input: &Path,
    output: &Path,
    max_edge: f64,
    reference: Option<&Path>,
    lock: Option<&Path>,
    provenance: Option<&Path>,
    max_faces: usize,
) -> Result<Value, CliError> {
    let (repaired, mut params, n_file) = prepare(input, max_edge, reference, lock)?;
    params.max_faces = max_faces;
    let (c, report) = run_correction(&repaired, &params, n_file)?;
    import::save_obj(&c.mesh, output).map_err(|e| obj_error(output, e))?;
    if let Some(p) = provenance {
        let matrix = provenance_over_file(&c.provenance, &repaired.vertex_map, n_file);
        crate::tensor::write_csr_npz(p, &matrix).map_err(CliError::other)?;
    }
    Ok(report)
}

/// Runs `meshlam correct`.
pub fn run(args: CorrectArgs) -> Result<(), CliError> {
    let v = correct_file(
        &args.input,
        &args.output,
        args.max_edge,
        args.reference.as_deref(),
        args.lock.as_deref(),
        args.provenance.as_deref(),
        args.max_faces,
    )?;
    let summary = format!(
        "{} -> {} vertices, {} splits, {} folds fixed ({} remaining), {} tiny faces removed, max edge {:.6}",
        v["vertices_in"],
        v["vertices_out"],
        v["splits"],
        v["folds_fixed"],
        v["folds_remaining"],
        v["removed_faces"],
        v["max_edge_out"].as_f64().unwrap_or(f64::NAN),
    );
    print_report(args.json, &v, &args.input, &args.output, &summary)
}

/// Runs `meshlam bench correct`: times `correct_topology` on the imported mesh; reading and
/// importing the files happens once, before the timed repetitions.
pub fn bench_correct(args: BenchCorrectArgs) -> Result<BenchReport, CliError> {
    let (repaired, params, _) =
        prepare(&args.mesh, args.max_edge, args.reference.as_deref(), None)?;
    time_op("correct", args.repeat, || {
        correct_topology(&repaired.mesh, &params).map_err(|e| CliError::Invalid(e.to_string()))
    })
}
