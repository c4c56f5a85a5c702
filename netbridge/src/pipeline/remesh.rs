//! Isotropic remeshing of a mesh file or of mesh arrays, and one continuous remeshing step of
//! mesh arrays.
//!
//! The input is imported in repair mode, then [`meshcore::remesh::isotropic_remesh`] runs. The
//! provenance matrix `P` (`N_out x N_in` over the input's vertices: the barycentric location of
//! every output vertex on the input) is written in scipy's `save_npz` CSR layout.
//!
//! ```no_run
//! use netbridge::pipeline::{remesh_file, RemeshOptions};
//! use std::path::Path;
//! let report = remesh_file(
//!     Path::new("in.obj"), Path::new("out.obj"), &RemeshOptions::new(0.01), None, &mut |_| {},
//! ).unwrap();
//! assert!(report.remesh.band_fraction > 0.5);
//! ```

use super::mesh_input::{
    import_repaired, obj_error, provenance_over_file, repair_surface, wide_faces,
};
use super::Error;
use meshcore::import;
use meshcore::remesh::continuous::ContinuousReport;
use meshcore::remesh::isotropic::{IsotropicRemesh, IsotropicReport};
use meshcore::remesh::{isotropic_remesh_with_progress, IsotropicParams, IsotropicProgress};
use std::path::Path;
use std::time::Instant;

/// What a remeshing run reports after every iteration (a progress bar, or nothing).
pub type Progress<'a> = &'a mut dyn FnMut(IsotropicProgress);

/// Options of [`remesh_file`] and [`remesh_arrays`].
#[derive(Debug, Clone, PartialEq)]
pub struct RemeshOptions {
    /// The parameters passed to the remesher (`locked` is ignored: the file has no lock list).
    pub params: IsotropicParams,
}

impl RemeshOptions {
    /// Defaults for target edge length `l` (see [`IsotropicParams::new`]).
    pub fn new(l: f64) -> Self {
        RemeshOptions {
            params: IsotropicParams::new(l),
        }
    }
}

/// The most remeshing iterations a command runs (the defaults use 10).
const MAX_ITERATIONS: usize = 10_000;

/// Remeshes `mesh`, calling `progress` at the start and after every iteration; more than
/// 10 000 iterations are refused.
pub fn remesh_mesh(
    mesh: &meshcore::Mesh,
    options: &RemeshOptions,
    progress: Progress<'_>,
) -> Result<IsotropicRemesh, Error> {
    if options.params.iterations > MAX_ITERATIONS {
        return Err(Error::Input(format!(
            "--iterations {} exceeds {MAX_ITERATIONS}",
            options.params.iterations
        )));
    }
    progress(IsotropicProgress {
        iteration: 0,
        iterations: options.params.iterations,
        faces: mesh.n_faces(),
    });
    Ok(isotropic_remesh_with_progress(
        mesh,
        &options.params,
        progress,
    )?)
}

/// Remeshes `input` into `output` and returns the JSON report (see the module docs).
pub fn remesh_file(
    input: &Path,
    output: &Path,
    options: &RemeshOptions,
    provenance: Option<&Path>,
    progress: Progress<'_>,
) -> Result<RemeshReport, Error> {
    let (repaired, n_file) = import_repaired(input)?;
    let (out, report) = remesh_repaired(&repaired, n_file, options, progress)?;
    import::save_obj(&out.mesh, output).map_err(|e| obj_error(output, e))?;
    if let Some(p) = provenance {
        let matrix = provenance_over_file(&out.provenance, &repaired.vertex_map, n_file);
        crate::tensor::write_csr_npz(p, &matrix)?;
    }
    Ok(report)
}

/// What `meshlam remesh` runs (repair-mode import, then the remeshing) on mesh arrays: the
/// remeshed mesh, its provenance over the input vertices and the JSON report.
///
/// ```
/// use netbridge::pipeline::{remesh_arrays, RemeshOptions};
/// let (v, f) = meshcore::generate::icosphere(2);
/// let (mesh, p, report) = remesh_arrays(&v, &f, &RemeshOptions::new(0.2)).unwrap();
/// assert_eq!((p.rows(), p.cols()), (mesh.n_vertices(), v.len()));
/// assert!(report.remesh.edge_mean > 0.1);
/// ```
pub fn remesh_arrays(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    options: &RemeshOptions,
) -> Result<(meshcore::Mesh, sprs::CsMat<f64>, RemeshReport), Error> {
    let repaired = repair_surface(positions, &wide_faces(faces))?;
    let (out, report) = remesh_repaired(&repaired, positions.len(), options, &mut |_| {})?;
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
/// let s = netbridge::pipeline::continuous_step_arrays(&v, &f, &[0.15], None, true).unwrap();
/// assert_eq!(s.provenance.cols(), v.len());
/// assert_eq!(s.edge_length.len(), s.mesh.n_vertices());
/// ```
pub fn continuous_step_arrays(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    edge_length: &[f64],
    locked: Option<&[usize]>,
    flip: bool,
) -> Result<ContinuousArrays, Error> {
    use meshcore::remesh::continuous::{continuous_remesh_step, ContinuousParams, EdgeLength};
    let n = positions.len();
    let repaired = repair_surface(positions, &wide_faces(faces))?;
    let map = &repaired.vertex_map;
    let lengths = match edge_length {
        [l] => EdgeLength::Uniform(*l),
        ls if ls.len() == n => EdgeLength::PerVertex(map.iter().map(|&i| ls[i as usize]).collect()),
        ls => {
            return Err(Error::Input(format!(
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
                return Err(Error::Input(format!(
                    "locked: vertex {i} out of range (the mesh has {n})"
                )));
            }
            flags[i] = true;
        }
        params.locked = map.iter().map(|&i| flags[i as usize]).collect();
    }
    let start = Instant::now();
    let step = continuous_remesh_step(&repaired.mesh, &params)?;
    let report = ContinuousStepReport {
        step: ContinuousReport {
            vertices_in: n,
            faces_in: faces.len(),
            ..step.report.clone()
        },
        import_dropped_faces: repaired.report.dropped_faces.len(),
        seconds: start.elapsed().as_secs_f64(),
    };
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
    pub report: ContinuousStepReport,
}

/// The report of one continuous remeshing step: the engine's, with `vertices_in` and `faces_in`
/// counting the input's own vertices and faces, plus the import's dropped faces.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ContinuousStepReport {
    /// The step's report.
    #[serde(flatten)]
    pub step: ContinuousReport,
    /// Faces the import dropped.
    pub import_dropped_faces: usize,
    /// Seconds of the step.
    pub seconds: f64,
}

/// What `meshlam remesh --json` prints: the engine's report, with `vertices_in` and `faces_in`
/// counting the input's own vertices and faces (before the import repair), plus the options.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RemeshReport {
    /// The remesher's report.
    #[serde(flatten)]
    pub remesh: IsotropicReport,
    /// The target edge length.
    pub target_edge: f64,
    /// Whether the sizing was curvature-adaptive.
    pub adaptive: bool,
    /// Faces the import dropped.
    pub import_dropped_faces: usize,
    /// Seconds of the remeshing (the import not counted).
    pub seconds: f64,
}

fn remesh_repaired(
    repaired: &meshcore::import::Repaired,
    n_file: usize,
    options: &RemeshOptions,
    progress: Progress<'_>,
) -> Result<(IsotropicRemesh, RemeshReport), Error> {
    let start = Instant::now();
    let out = remesh_mesh(&repaired.mesh, options, progress)?;
    let seconds = start.elapsed().as_secs_f64();
    let report = RemeshReport {
        remesh: IsotropicReport {
            vertices_in: n_file,
            faces_in: repaired.report.before.faces,
            ..out.report.clone()
        },
        target_edge: options.params.target_edge,
        adaptive: options.params.adaptive.is_some(),
        import_dropped_faces: repaired.report.dropped_faces.len(),
        seconds,
    };
    Ok((out, report))
}
