//! The paper's topology correction on a mesh file or on mesh arrays.
//!
//! The input is imported in repair mode (faces wound against their neighbours are re-wound),
//! then [`meshcore::remesh::correct_topology`] runs (closed components wound inward are re-wound
//! outward); `rewound_faces` counts both (`import_rewound_faces` + `outward_rewound_faces`).
//! The reference (an OBJ or an `N x 3` tensor) holds the positions before the deformation, one
//! per input vertex; the lock file lists the vertex indices to lock (an integer tensor or
//! whitespace-separated text). The provenance matrix `P` (`N_out x N_in` over the input's
//! vertices) is written in scipy's `save_npz` CSR layout.
//!
//! ```no_run
//! use std::path::Path;
//! let report = netbridge::pipeline::correct_file(
//!     Path::new("deformed.obj"), Path::new("corrected.obj"), 0.01, None, None, None,
//!     meshcore::remesh::DEFAULT_MAX_FACES,
//! ).unwrap();
//! assert!(report.correction.max_edge_out <= 0.01);
//! ```

use super::mesh_input::{
    import_repaired, obj_error, provenance_over_file, repair_surface, wide_faces,
};
use super::Error;
use meshcore::import::{self, Repaired};
use meshcore::remesh::{correct_topology, CorrectionParams, CorrectionReport};
use std::path::Path;
use std::time::Instant;

fn read_positions(path: &Path) -> Result<Vec<[f64; 3]>, Error> {
    if crate::tensor::TensorFormat::of_path(path).is_some() {
        let t = crate::tensor::read_tensors(path)?;
        let (_, a) = t.pick(&["positions", "reference"])?;
        if a.shape().len() != 2 || a.shape()[1] != 3 {
            return Err(Error::Input(format!(
                "{}: expected an N x 3 array, got shape {:?}",
                path.display(),
                a.shape()
            )));
        }
        let v = a.to_f64_vec()?;
        Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    } else {
        Ok(import::read_obj(path)
            .map_err(|e| obj_error(path, e))?
            .positions)
    }
}

fn read_indices(path: &Path) -> Result<Vec<usize>, Error> {
    if crate::tensor::TensorFormat::of_path(path).is_some() {
        let t = crate::tensor::read_tensors(path)?;
        let (_, a) = t.pick(&["locked", "indices"])?;
        return a
            .to_index_vec()
            .map_err(super::within(format!("--lock {}", path.display())));
    }
    let text = std::fs::read_to_string(path).map_err(|source| Error::io(path.display(), source))?;
    text.split_whitespace()
        .map(|t| {
            t.parse::<usize>().map_err(|_| {
                Error::Input(format!("{}: {t:?} is not a vertex index", path.display()))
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
) -> Result<CorrectionParams, Error> {
    let mut params = CorrectionParams::new(max_edge);
    let map = &repaired.vertex_map;
    if let Some(pos) = reference {
        if pos.len() != n_file {
            return Err(Error::Input(format!(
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
                return Err(Error::Input(format!(
                    "locked: vertex {i} out of range (the mesh has {n_file})"
                )));
            }
            flags[i] = true;
        }
        params.locked = map.iter().map(|&i| flags[i as usize]).collect();
    }
    Ok(params)
}

/// Imports `input` in repair mode and builds the correction parameters over its vertices from
/// the reference and lock files; returns the file's vertex count too.
pub fn prepare_correction(
    input: &Path,
    max_edge: f64,
    reference: Option<&Path>,
    lock: Option<&Path>,
) -> Result<(Repaired, CorrectionParams, usize), Error> {
    let (repaired, n_file) = import_repaired(input)?;
    let with_file = |p: &Path, e: Error| match e {
        Error::Input(m) => Error::Input(format!("{}: {m}", p.display())),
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
            Error::Input(format!(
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
    pub report: CorrectReport,
}

/// Runs what `meshlam correct` runs (repair-mode import, then the correction) on parsed mesh
/// data; `reference` and `locked` are over the data's vertices.
///
/// ```
/// let (v, f) = meshcore::generate::icosphere(1);
/// let c = netbridge::pipeline::correct_arrays(&v, &f, 0.3, None, None).unwrap();
/// assert_eq!(c.provenance.cols(), v.len());
/// assert!(c.report.correction.max_edge_out <= 0.3 + 1e-12);
/// ```
pub fn correct_arrays(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    max_edge: f64,
    reference: Option<&[[f64; 3]]>,
    locked: Option<&[usize]>,
) -> Result<CorrectedArrays, Error> {
    let repaired = repair_surface(positions, &wide_faces(faces))?;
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

/// What `meshlam correct --json` prints: the engine's report, with `vertices_in` and `faces_in`
/// counting the input's own vertices and faces (before the import repair) and `rewound_faces`
/// the faces the import re-wound too, plus the counts of the import.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CorrectReport {
    /// The correction's report.
    #[serde(flatten)]
    pub correction: CorrectionReport,
    /// Faces the import re-wound against their neighbours.
    pub import_rewound_faces: usize,
    /// Faces the correction re-wound because their closed component faced inward.
    pub outward_rewound_faces: usize,
    /// Folds fixed by a flip or a collapse.
    pub folds_fixed: usize,
    /// Faces the import dropped.
    pub import_dropped_faces: usize,
    /// Seconds of the correction (the import not counted).
    pub seconds: f64,
}

/// The correction and its report.
fn run_correction(
    repaired: &Repaired,
    params: &CorrectionParams,
    n_file: usize,
) -> Result<(meshcore::remesh::Correction, CorrectReport), Error> {
    let start = Instant::now();
    let c = correct_topology(&repaired.mesh, params)?;
    let seconds = start.elapsed().as_secs_f64();
    let r = &c.report;
    let import_rewound = repaired.report.flipped_faces.len();
    let report = CorrectReport {
        correction: CorrectionReport {
            vertices_in: n_file,
            faces_in: repaired.report.before.faces,
            rewound_faces: import_rewound + r.rewound_faces,
            ..r.clone()
        },
        import_rewound_faces: import_rewound,
        outward_rewound_faces: r.rewound_faces,
        folds_fixed: r.folds_fixed_by_flip + r.folds_fixed_by_collapse,
        import_dropped_faces: repaired.report.dropped_faces.len(),
        seconds,
    };
    Ok((c, report))
}

/// Runs the correction on files and returns its report (see the module docs).
pub fn correct_file(
    input: &Path,
    output: &Path,
    max_edge: f64,
    reference: Option<&Path>,
    lock: Option<&Path>,
    provenance: Option<&Path>,
    max_faces: usize,
) -> Result<CorrectReport, Error> {
    let (repaired, mut params, n_file) = prepare_correction(input, max_edge, reference, lock)?;
    params.max_faces = max_faces;
    let (c, report) = run_correction(&repaired, &params, n_file)?;
    import::save_obj(&c.mesh, output).map_err(|e| obj_error(output, e))?;
    if let Some(p) = provenance {
        let matrix = provenance_over_file(&c.provenance, &repaired.vertex_map, n_file);
        crate::tensor::write_csr_npz(p, &matrix)?;
    }
    Ok(report)
}
