//! `meshlam operator MESH --kind KIND --out FILE.npz`: writes a differential operator of a mesh
//! (OBJ) as a sparse matrix in scipy's `save_npz` CSR layout (`scipy.sparse.load_npz` reads
//! it), and prints a one-line JSON summary (`kind`, `rows`, `nnz`, `degenerate_faces`,
//! `clamped_entries`, `flips`).
//!
//! Kinds: `uniform` (`A - diag(degree)`), `mean` (`D^-1 A - I`), `cotan` (libigl `cotmatrix`),
//! `cotan-intrinsic` (intrinsic Delaunay), `mass-barycentric`, `mass-voronoi` (libigl
//! `massmatrix`). Also home of the `meshlam bench cotan | mass | lap-loss` ops.
//!
//! ```no_run
//! use netbridge::cli::operator::{operator_matrix, Kind};
//! let (v, f) = netbridge::cli::operator::load_triangles(std::path::Path::new("head.obj")).unwrap();
//! let (l, summary) = operator_matrix(&v, &f, Kind::Cotan).unwrap();
//! assert_eq!(l.rows(), v.len());
//! println!("{summary}");
//! ```

use super::bench::{time_op, BenchReport};
use super::CliError;
use meshcore::ops::{self, CsMat, LaplacianLoss, MassKind};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Which operator to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// Graph Laplacian `A - diag(degree)`.
    Uniform,
    /// Mean-of-neighbours Laplacian `D^-1 A - I`.
    Mean,
    /// Cotangent Laplacian (libigl `cotmatrix`).
    Cotan,
    /// Cotangent Laplacian of the intrinsic Delaunay triangulation.
    CotanIntrinsic,
    /// Barycentric lumped mass.
    MassBarycentric,
    /// Voronoi (hybrid) lumped mass.
    MassVoronoi,
}

/// Arguments of `meshlam operator`.
#[derive(Debug, clap::Args)]
pub struct OperatorArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// The operator.
    #[arg(long, value_enum)]
    kind: Kind,
    /// Output `.npz` (scipy `save_npz` CSR layout).
    #[arg(long)]
    out: PathBuf,
}

/// Positions and triangles of a mesh.
pub type Triangles = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// Reads an OBJ and returns its positions and triangles, with every face index checked.
///
/// ```no_run
/// let (v, f) = netbridge::cli::operator::load_triangles(std::path::Path::new("head.obj")).unwrap();
/// assert!(f.iter().flatten().all(|&i| (i as usize) < v.len()));
/// ```
pub fn load_triangles(path: &Path) -> Result<Triangles, CliError> {
    let data = meshcore::import::read_obj(path).map_err(|e| super::inspect::obj_error(path, e))?;
    let faces = checked_faces(path, &data)?;
    Ok((data.positions, faces))
}

/// The faces of an OBJ as vertex indices, each checked against the vertices.
pub(crate) fn checked_faces(
    path: &Path,
    data: &meshcore::import::ObjData,
) -> Result<Vec<[u32; 3]>, CliError> {
    let n = data.positions.len();
    let mut faces = Vec::with_capacity(data.faces.len());
    for (fi, f) in data.faces.iter().enumerate() {
        let mut t = [0u32; 3];
        for k in 0..3 {
            if f[k] < 0 || f[k] as usize >= n || f[k] > u32::MAX as i64 {
                let line = data.face_lines.get(fi).copied().unwrap_or(0);
                let hint = if f[k] == -1 {
                    " (OBJ indices start at 1)"
                } else {
                    ""
                };
                return Err(CliError::Invalid(format!(
                    "{}: line {line}: vertex index {} (1-based) is out of range: there are {n} vertices{hint}",
                    path.display(),
                    f[k].saturating_add(1)
                )));
            }
            t[k] = f[k] as u32;
        }
        faces.push(t);
    }
    Ok(faces)
}

/// Computes the operator and a JSON summary of it.
///
/// ```
/// use netbridge::cli::operator::{operator_matrix, Kind};
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (m, s) = operator_matrix(&v, &[[0, 1, 2]], Kind::MassVoronoi).unwrap();
/// assert_eq!(m.nnz(), 3);
/// assert_eq!(s["kind"], "mass-voronoi");
/// ```
pub fn operator_matrix(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    kind: Kind,
) -> Result<(CsMat<f64>, Value), CliError> {
    let e = |err: ops::OpsError| CliError::Invalid(err.to_string());
    let (m, degenerate, clamped, flips) = match kind {
        Kind::Uniform => (
            ops::uniform_laplacian(positions.len(), faces).map_err(e)?,
            0,
            0,
            0,
        ),
        Kind::Mean => (
            ops::mean_neighbour_laplacian(positions.len(), faces).map_err(e)?,
            0,
            0,
            0,
        ),
        Kind::Cotan => {
            let (l, r) = ops::cotan_laplacian(positions, faces).map_err(e)?;
            (l, r.degenerate_faces.len(), r.clamped_entries, 0)
        }
        Kind::CotanIntrinsic => {
            let (l, r) = ops::intrinsic_delaunay_cotan_laplacian(positions, faces).map_err(e)?;
            (
                l,
                r.cotan.degenerate_faces.len(),
                r.cotan.clamped_entries,
                r.flips,
            )
        }
        Kind::MassBarycentric => (
            ops::mass_matrix(positions, faces, MassKind::Barycentric).map_err(e)?,
            0,
            0,
            0,
        ),
        Kind::MassVoronoi => (
            ops::mass_matrix(positions, faces, MassKind::Voronoi).map_err(e)?,
            0,
            0,
            0,
        ),
    };
    let name = clap::ValueEnum::to_possible_value(&kind)
        .map(|p| p.get_name().to_string())
        .unwrap_or_default();
    let summary = json!({
        "kind": name,
        "rows": m.rows(),
        "nnz": m.nnz(),
        "degenerate_faces": degenerate,
        "clamped_entries": clamped,
        "flips": flips,
    });
    Ok((m, summary))
}

/// Runs `meshlam operator`.
pub fn run(args: OperatorArgs) -> Result<(), CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    let (m, summary) = operator_matrix(&v, &f, args.kind)?;
    crate::tensor::write_csr_npz(&args.out, &m).map_err(CliError::other)?;
    crate::cli::out!(
        "{}",
        serde_json::to_string(&summary).map_err(CliError::other)?
    )?;
    Ok(())
}

/// Arguments of `meshlam bench cotan` and `meshlam bench mass`.
#[derive(Debug, clap::Args)]
pub struct BenchMeshArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// Timed repetitions.
    #[arg(long, default_value_t = 10)]
    repeat: usize,
}

/// Arguments of `meshlam bench lap-loss`.
#[derive(Debug, clap::Args)]
pub struct BenchLapLossArgs {
    /// The mesh file (OBJ); its topology is shared by the batch.
    mesh: PathBuf,
    /// Meshes in the batch (copies of the mesh, slightly displaced).
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Use single precision.
    #[arg(long)]
    f32: bool,
    /// Use the cotangent-weighted variant.
    #[arg(long)]
    cotan: bool,
    /// Timed repetitions.
    #[arg(long, default_value_t = 10)]
    repeat: usize,
}

/// `meshlam bench cotan MESH`: the cotangent Laplacian (OBJ parsing not timed).
pub fn bench_cotan(args: BenchMeshArgs) -> Result<BenchReport, CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    time_op("cotan", args.repeat, || {
        ops::cotan_laplacian(&v, &f).map_err(|e| CliError::Invalid(e.to_string()))
    })
}

/// `meshlam bench mass MESH`: the Voronoi mass matrix (OBJ parsing not timed).
pub fn bench_mass(args: BenchMeshArgs) -> Result<BenchReport, CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    time_op("mass", args.repeat, || {
        ops::mass_matrix(&v, &f, MassKind::Voronoi).map_err(|e| CliError::Invalid(e.to_string()))
    })
}

/// `meshlam bench lap-loss MESH --batch B`: loss value and gradient of a `B x N x 3` batch
/// (building the loss operator is not timed).
pub fn bench_lap_loss(args: BenchLapLossArgs) -> Result<BenchReport, CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    let e = |err: ops::OpsError| CliError::Invalid(err.to_string());
    let loss = if args.cotan {
        LaplacianLoss::cotangent(&v, &f)
    } else {
        LaplacianLoss::uniform(v.len(), &f)
    }
    .map_err(e)?;
    let batch: Vec<[f64; 3]> = (0..args.batch)
        .flat_map(|b| {
            v.iter()
                .map(move |p| p.map(|x| x * (1.0 + 1e-3 * b as f64)))
        })
        .collect();
    if args.f32 {
        let b32: Vec<[f32; 3]> = batch.iter().map(|p| p.map(|x| x as f32)).collect();
        let mut g = vec![[0.0f32; 3]; b32.len()];
        time_op("lap-loss", args.repeat, || {
            loss.batch_value_and_grad(&b32, &mut g).map_err(e)
        })
    } else {
        let mut g = vec![[0.0f64; 3]; batch.len()];
        time_op("lap-loss", args.repeat, || {
            loss.batch_value_and_grad(&batch, &mut g).map_err(e)
        })
    }
}
