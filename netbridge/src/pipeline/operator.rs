//! The differential operators `meshlam operator` writes, with a JSON summary of each (`kind`,
//! `rows`, `nnz`, `degenerate_faces`, `clamped_entries`, `flips`).
//!
//! Kinds: `uniform` (`A - diag(degree)`), `mean` (`D^-1 A - I`), `cotan` (libigl `cotmatrix`),
//! `cotan-intrinsic` (intrinsic Delaunay), `mass-barycentric`, `mass-voronoi` (libigl
//! `massmatrix`).

use super::Error;
use meshcore::ops::{self, CsMat, MassKind};

/// Which operator to write (`meshlam operator --kind` takes the same names).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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

impl Kind {
    /// The name `meshlam operator --kind` takes and the summary's `kind` shows.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Uniform => "uniform",
            Kind::Mean => "mean",
            Kind::Cotan => "cotan",
            Kind::CotanIntrinsic => "cotan-intrinsic",
            Kind::MassBarycentric => "mass-barycentric",
            Kind::MassVoronoi => "mass-voronoi",
        }
    }
}

/// Computes the operator and a JSON summary of it.
///
/// ```
/// use netbridge::pipeline::{operator_matrix, OperatorKind as Kind};
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (m, s) = operator_matrix(&v, &[[0, 1, 2]], Kind::MassVoronoi).unwrap();
/// assert_eq!(m.nnz(), 3);
/// assert_eq!(s.kind, "mass-voronoi");
/// ```
pub fn operator_matrix(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    kind: Kind,
) -> Result<(CsMat<f64>, OperatorSummary), Error> {
    let e = Error::from;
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
    let summary = OperatorSummary {
        kind: kind.name(),
        rows: m.rows(),
        nnz: m.nnz(),
        degenerate_faces: degenerate,
        clamped_entries: clamped,
        flips,
    };
    Ok((m, summary))
}

/// What `meshlam operator` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct OperatorSummary {
    /// The operator's name (see [`Kind::name`]).
    pub kind: &'static str,
    /// Rows (the vertices).
    pub rows: usize,
    /// Stored entries.
    pub nnz: usize,
    /// Faces the cotangent weights skipped as degenerate.
    pub degenerate_faces: usize,
    /// Cotangent entries clamped.
    pub clamped_entries: usize,
    /// Edge flips of the intrinsic Delaunay triangulation.
    pub flips: usize,
}
