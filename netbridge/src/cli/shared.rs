//! What the `correct` and `remesh` subcommands share: the repair-mode import of the input, the
//! provenance mapped back to the file's vertices, and the printed report.

use super::inspect::read_mesh;
use super::CliError;
use meshcore::import::{self, ImportMode, ImportOptions, Repaired};
use serde_json::Value;
use sprs::{CsMat, TriMat};
use std::path::Path;

/// Reads `input` and imports it in repair mode; returns the mesh and the file's vertex count.
/// A mesh the repair leaves without faces is an error (there is no surface to work on).
pub(crate) fn import_repaired(input: &Path) -> Result<(Repaired, usize), CliError> {
    let data = read_mesh(input)?;
    let n_file = data.positions.len();
    let name = input.display().to_string();
    let repaired = import::obj_to_mesh(&data, ImportMode::Repair, &ImportOptions::default())
        .map_err(|e| CliError::Invalid(format!("{name}: {e}")))?;
    require_faces(&repaired, &name, false)?;
    Ok((repaired, n_file))
}

/// An error when the repaired mesh has no face, naming the first dropped one and why; with
/// `empty_ok` an input that had no faces to begin with passes (empty in, empty out).
pub(crate) fn require_faces(r: &Repaired, name: &str, empty_ok: bool) -> Result<(), CliError> {
    let dropped = &r.report.dropped_faces;
    if r.mesh.n_faces() > 0 || (empty_ok && dropped.is_empty()) {
        return Ok(());
    }
    Err(CliError::Invalid(match dropped.first() {
        None => format!("{name}: the mesh has no faces"),
        Some(d) => format!(
            "{name}: no face is left to work on: the import repair dropped all {} (face {}: {:?})",
            dropped.len(),
            d.face,
            d.reason
        ),
    }))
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

/// [`repair_arrays`] for commands that work on the surface: a repair that dropped every face is
/// an error (an input without faces gives an empty result).
pub(crate) fn repair_surface(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
) -> Result<Repaired, CliError> {
    let r = repair_arrays(positions, faces)?;
    require_faces(&r, "the mesh", true)?;
    Ok(r)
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
/// else `INPUT -> OUTPUT: SUMMARY (SECONDS s)`, the seconds taken from the report, plus what the
/// import repair did when it dropped or re-wound faces.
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
        let count = |key: &str| v[key].as_u64().unwrap_or(0);
        let (dropped, rewound) = (count("import_dropped_faces"), count("import_rewound_faces"));
        let import = if dropped + rewound > 0 {
            format!("; the import repair dropped {dropped} faces and re-wound {rewound}")
        } else {
            String::new()
        };
        crate::cli::out!(
            "{} -> {}: {summary}{import} ({:.3} s)",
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
