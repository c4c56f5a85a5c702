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

/// Mesh arrays as parsed OBJ data (no UVs; face `i` on "line" `i + 1`), so array callers run
/// exactly what the file commands run.
/// Indices may be negative or out of range: the import reports them.
pub(crate) fn obj_data(positions: &[[f64; 3]], faces: &[[i64; 3]]) -> import::ObjData {
    import::ObjData {
        positions: positions.to_vec(),
        texcoords: Vec::new(),
        faces: faces.to_vec(),
        texcoord_faces: None,
        face_lines: (1..=faces.len() as u32).collect(),
    }
}

/// Faces as the `i64` indices of parsed data.
pub(crate) fn wide_faces(faces: &[[u32; 3]]) -> Vec<[i64; 3]> {
    faces.iter().map(|t| t.map(i64::from)).collect()
}

/// [`import_repaired`] on arrays.
pub(crate) fn repair_arrays(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
) -> Result<Repaired, CliError> {
    import::obj_to_mesh(
        &obj_data(positions, faces),
        ImportMode::Repair,
        &ImportOptions::default(),
    )
    .map_err(|e| CliError::Invalid(e.to_string()))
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
        crate::cli::out!("{}", serde_json::to_string(v).map_err(CliError::other)?)?;
    } else {
        crate::cli::out!(
            "{} -> {}: {summary} ({:.3} s)",
            input.display(),
            output.display(),
            v["seconds"].as_f64().unwrap_or(f64::NAN),
        )?;
    }
    Ok(())
}

/// A progress line on standard error, redrawn in place (`\r`). Disabled, it draws nothing; the
/// commands enable it only when standard error is a terminal.
pub(crate) struct ProgressLine {
    enabled: bool,
    drawn: bool,
    start: std::time::Instant,
}

impl ProgressLine {
    pub(crate) fn new(enabled: bool) -> Self {
        ProgressLine {
            enabled,
            drawn: false,
            start: std::time::Instant::now(),
        }
    }

    /// Seconds since the line was made.
    pub(crate) fn seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Replaces the line by `text`.
    pub(crate) fn show(&mut self, text: &str) {
        if self.enabled {
            // Carriage return, then erase to the end of the line.
            eprint!("\r{text}\x1b[K");
            self.drawn = true;
        }
    }

    /// Ends the line (a newline if anything was drawn).
    pub(crate) fn finish(&mut self) {
        if self.drawn {
            eprintln!();
            self.drawn = false;
        }
    }
}

/// A text bar of 20 cells for `done` of `total` steps: `[#####               ]`.
pub(crate) fn bar(done: usize, total: usize) -> String {
    const CELLS: usize = 20;
    let full = (done.min(total) * CELLS)
        .checked_div(total)
        .unwrap_or(CELLS);
    format!("[{}{}]", "#".repeat(full), " ".repeat(CELLS - full))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_fills_in_proportion_and_never_overflows() {
        assert_eq!(bar(0, 10), format!("[{}]", " ".repeat(20)));
        assert_eq!(
            bar(5, 10),
            format!("[{}{}]", "#".repeat(10), " ".repeat(10))
        );
        assert_eq!(bar(10, 10), format!("[{}]", "#".repeat(20)));
        assert_eq!(bar(1, 3), format!("[{}{}]", "#".repeat(6), " ".repeat(14)));
        // More steps than announced, or none announced: a full bar.
        assert_eq!(bar(12, 10), bar(10, 10));
        assert_eq!(bar(0, 0), bar(10, 10));
    }

    #[test]
    fn a_disabled_line_draws_nothing() {
        let mut line = ProgressLine::new(false);
        line.show("x");
        assert!(!line.drawn);
        line.finish();
        assert!(!line.drawn);
    }
}
