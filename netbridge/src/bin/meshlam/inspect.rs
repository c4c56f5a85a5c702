//! `meshlam inspect MESH [--json]`: the defect report of a mesh file (OBJ), computed on the raw
//! face list before any half-edge structure is built ([`netbridge::pipeline::inspect_file`]
//! documents the JSON keys), printed as JSON or as text.

use crate::output::{print_json, CliError};
use meshcore::import::{DefectReport, ImportOptions};
use netbridge::pipeline;
use std::path::PathBuf;

/// Arguments of `meshlam inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    degeneracy: DegeneracyArgs,
}

/// When a face is degenerate: the flags `inspect` and `repair` share.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct DegeneracyArgs {
    /// A face is degenerate when its area is at most this times its longest edge squared
    /// (scale-free; the default flags faces flat up to rounding).
    #[arg(
        long,
        default_value = "1e-12",
        conflicts_with = "area_tolerance",
        value_name = "RATIO"
    )]
    relative_area_tolerance: f64,
    /// A face is degenerate when its area is at most this, in squared units of the file
    /// (0 means exactly zero area); replaces the relative test.
    #[arg(long, value_name = "AREA")]
    area_tolerance: Option<f64>,
}

const _: () = assert!(meshcore::degeneracy::DEFAULT_RELATIVE_AREA == 1e-12);

impl DegeneracyArgs {
    /// The import options these flags select.
    pub fn options(self) -> ImportOptions {
        use meshcore::degeneracy::AreaTolerance;
        ImportOptions {
            area_tolerance: match self.area_tolerance {
                Some(a) => AreaTolerance::Absolute(a),
                None => AreaTolerance::Relative(self.relative_area_tolerance),
            },
        }
    }
}

/// Runs `meshlam inspect`.
pub fn run(args: InspectArgs) -> Result<(), CliError> {
    let opts = args.degeneracy.options();
    let (data, report) = pipeline::read_and_inspect(&args.mesh, &opts)?;
    if args.json {
        print_json(&pipeline::inspect_json(&report, &data))?;
    } else {
        let text = report_text(
            &args.mesh.display().to_string(),
            &report,
            &data.face_lines,
            &pipeline::nonfinite_texcoords(&data),
        );
        out!("{}", text.trim_end_matches('\n'))?;
    }
    Ok(())
}

/// The text output: the summary counts, then one line per defect class with its first indices
/// (out-of-range indices by the file's line, `face_lines`, and as 1-based OBJ indices).
pub(crate) fn report_text(
    name: &str,
    r: &DefectReport,
    face_lines: &[u32],
    nonfinite_texcoords: &[u32],
) -> String {
    fn head<T: std::fmt::Debug>(items: &[T]) -> String {
        let shown: Vec<String> = items.iter().take(8).map(|x| format!("{x:?}")).collect();
        let more = if items.len() > 8 {
            format!(", ... ({} more)", items.len() - 8)
        } else {
            String::new()
        };
        format!("{}{more}", shown.join(", "))
    }
    let mut s = format!(
        "{name}: {} vertices, {} faces ({} valid), {} edges, {} components, {} boundary loops, Euler characteristic {}\n",
        r.vertices,
        r.faces,
        r.valid_faces,
        r.edges,
        r.components,
        r.boundary_loops,
        r.euler_characteristic
    );
    let oor: Vec<(u32, u8, i64)> = r
        .out_of_range_indices
        .iter()
        .map(|d| {
            let line = face_lines.get(d.face as usize).copied().unwrap_or(0);
            (line, d.corner, d.value.saturating_add(1))
        })
        .collect();
    let rep: Vec<(u32, u32)> = r
        .repeated_vertex_faces
        .iter()
        .map(|d| (d.face, d.vertex))
        .collect();
    let deg: Vec<u32> = r.degenerate_faces.iter().map(|d| d.face).collect();
    let nme: Vec<[u32; 2]> = r.non_manifold_edges.iter().map(|d| d.vertices).collect();
    let nmv: Vec<u32> = r.non_manifold_vertices.iter().map(|d| d.vertex).collect();
    let oc: Vec<[u32; 2]> = r.orientation_conflicts.iter().map(|d| d.faces).collect();
    let lines: [(&str, usize, String); 11] = [
        (
            "out-of-range indices (line, corner, 1-based index; OBJ indices start at 1)",
            oor.len(),
            head(&oor),
        ),
        (
            "non-finite vertices",
            r.nonfinite_vertices.len(),
            head(&r.nonfinite_vertices),
        ),
        (
            "vertices outside the supported coordinate range (magnitude above 2^100)",
            r.out_of_range_vertices.len(),
            head(&r.out_of_range_vertices),
        ),
        (
            "faces repeating a vertex (face, vertex)",
            rep.len(),
            head(&rep),
        ),
        ("degenerate faces", deg.len(), head(&deg)),
        (
            "duplicate face groups",
            r.duplicate_faces.len(),
            head(&r.duplicate_faces),
        ),
        ("non-manifold edges", nme.len(), head(&nme)),
        ("non-manifold vertices", nmv.len(), head(&nmv)),
        ("orientation conflicts (face pairs)", oc.len(), head(&oc)),
        (
            "unreferenced vertices",
            r.unreferenced_vertices.len(),
            head(&r.unreferenced_vertices),
        ),
        (
            "non-finite texture coordinates (the repair drops their faces)",
            nonfinite_texcoords.len(),
            head(nonfinite_texcoords),
        ),
    ];
    if r.is_clean() && nonfinite_texcoords.is_empty() {
        s.push_str("defects: none\n");
    }
    for (what, n, list) in lines {
        if n > 0 {
            s.push_str(&format!("  {n} {what}: {list}\n"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_lists_the_first_indices() {
        let p =
            std::env::temp_dir().join(format!("meshlam-inspect-text-{}.obj", std::process::id()));
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").unwrap();
        let (data, r) = pipeline::read_and_inspect(&p, &ImportOptions::default()).unwrap();
        std::fs::remove_file(&p).unwrap();
        let t = report_text("d.obj", &r, &data.face_lines, &[]);
        assert!(
            t.contains("1 out-of-range indices (line, corner, 1-based index; OBJ indices start at 1): (4, 2, 7)"),
            "{t}"
        );
    }
}
