//! What the `correct` and `remesh` subcommands share: the repair-mode import of the input, the
//! provenance mapped back to the file's vertices, and the printed report.

use super::inspect::read_mesh;
use super::CliError;
use meshcore::import::{self, ImportMode, ImportOptions, Repaired};
use serde_json::Value;
use sprs::{CsMat, TriMat};
use std::path::Path;

/// Reads `input` and imports it in repair mode; returns the mesh and the file's vertex count.
pub(crate) fn import_repaired(input: &Path) -> Result<(Repaired, usize), CliError> {
    let data = read_mesh(input)?;
    let n_file = data.positions.len();
    let repaired = import::obj_to_mesh(&data, ImportMode::Repair, &ImportOptions::default())
        .map_err(|e| CliError::Invalid(format!("{}: {e}", input.display())))?;
    Ok((repaired, n_file))
}

/// A provenance matrix whose columns are the repaired mesh's vertices, over the file's `n_file`
/// vertices instead: column `c` becomes column `vertex_map[c]`.
pub(crate) fn provenance_over_file(
    provenance: &CsMat<f64>,
    vertex_map: &[u32],
    n_file: usize,
) -> CsMat<f64> {
    let mut tri = TriMat::new((provenance.rows(), n_file));
    for (row, vec) in provenance.outer_iterator().enumerate() {
        for (col, &w) in vec.iter() {
            tri.add_triplet(row, vertex_map[col] as usize, w);
        }
    }
    tri.to_csr()
}

/// Prints the report `v` of a run that wrote `output` from `input`: one JSON line with `json`,
/// else `INPUT -> OUTPUT: SUMMARY (SECONDS s)`, the seconds taken from the report.
pub(crate) fn print_report(
    json: bool,
    v: &Value,
    input: &Path,
    output: &Path,
    summary: &str,
) -> Result<(), CliError> {
    if json {
        println!("{}", serde_json::to_string(v).map_err(CliError::other)?);
    } else {
        println!(
            "{} -> {}: {summary} ({:.3} s)",
            input.display(),
            output.display(),
            v["seconds"].as_f64().unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
