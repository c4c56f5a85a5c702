//! `meshlam operator MESH --kind KIND --out FILE.npz`: writes a differential operator of a mesh
//! (OBJ) as a sparse matrix in scipy's `save_npz` CSR layout (`scipy.sparse.load_npz` reads
//! it), and prints a one-line JSON summary ([`netbridge::pipeline::operator_matrix`]). Also home
//! of the `meshlam bench cotan | mass | lap-loss` ops.

use crate::bench::{time_op, BenchReport};
use crate::output::{print_json, CliError};
use meshcore::ops::{self, LaplacianLoss, MassKind};
use netbridge::pipeline::{self, load_triangles, OperatorKind};
use std::path::PathBuf;

/// Arguments of `meshlam operator`.
#[derive(Debug, clap::Args)]
pub struct OperatorArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// The operator.
    #[arg(long, value_enum)]
    kind: OperatorKind,
    /// Output `.npz` (scipy `save_npz` CSR layout).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `meshlam operator`.
pub fn run(args: OperatorArgs) -> Result<(), CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    let (m, summary) = pipeline::operator_matrix(&v, &f, args.kind)?;
    netbridge::tensor::write_csr_npz(&args.out, &m).map_err(pipeline::Error::from)?;
    print_json(&summary)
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
        ops::cotan_laplacian(&v, &f).map_err(pipeline::Error::from)
    })
}

/// `meshlam bench mass MESH`: the Voronoi mass matrix (OBJ parsing not timed).
pub fn bench_mass(args: BenchMeshArgs) -> Result<BenchReport, CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    time_op("mass", args.repeat, || {
        ops::mass_matrix(&v, &f, MassKind::Voronoi).map_err(pipeline::Error::from)
    })
}

/// `meshlam bench lap-loss MESH --batch B`: loss value and gradient of a `B x N x 3` batch
/// (building the loss operator is not timed).
pub fn bench_lap_loss(args: BenchLapLossArgs) -> Result<BenchReport, CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    let e = pipeline::Error::from;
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
