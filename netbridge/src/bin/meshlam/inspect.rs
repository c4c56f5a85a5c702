//! `meshlam inspect MESH [--json]`: the defect report of a mesh file (OBJ), computed on the raw
//! face list before any half-edge structure is built.
//!
//! With `--json` it prints one object whose keys `vertices`, `faces`, `edges`, `components`,
//! `boundary_loops`, `euler_characteristic`, `non_manifold_edges`, `non_manifold_vertices`,
//! `degenerate_faces`, `duplicate_faces`, `orientation_conflicts`, `unreferenced_vertices`,
//! `nonfinite_vertices`, `out_of_range_vertices` (coordinates past the supported magnitude
//! 2^100), `out_of_range_indices` (and `valid_faces`, `boundary_edges`,
//! `repeated_vertex_faces`, `texcoords`, `nonfinite_texcoords`) are counts (`duplicate_faces` counts the faces beyond
//! the first of each group), `clean` says whether no defect was found, and `details` lists
//! the offending indices of every class (0-based).
//!
//! ```no_run
//! let v = netbridge::cli::inspect::report_json(std::path::Path::new("head.obj")).unwrap();
//! assert!(v["edges"].as_u64().is_some());
//! ```

use super::CliError;
use meshcore::import::{self, DefectReport, ImportOptions, ObjData, ObjError};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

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

// The flag's default is the library's.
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
    let data = read_mesh(&args.mesh)?;
    let report = inspect_data(&args.mesh, &data, &opts)?;
    if args.json {
        let v = with_texcoords(report_to_json(&report), &data);
        crate::cli::out!("{}", serde_json::to_string(&v).map_err(CliError::other)?)?;
    } else {
        let text = report_text(
            &args.mesh.display().to_string(),
            &report,
            &data.face_lines,
            &nonfinite_texcoords(&data),
        );
        crate::cli::out!("{}", text.trim_end_matches('\n'))?;
    }
    Ok(())
}

/// The texture coordinates (0-based) with a NaN or infinite component.
fn nonfinite_texcoords(data: &ObjData) -> Vec<u32> {
    (0..data.texcoords.len() as u32)
        .filter(|&i| !data.texcoords[i as usize].iter().all(|x| x.is_finite()))
        .collect()
}

/// Adds the texture coordinate counts of `data` to a report object: `texcoords`,
/// `nonfinite_texcoords` (also listed in `details`), and `clean` false when some are non-finite.
fn with_texcoords(mut v: Value, data: &ObjData) -> Value {
    let bad = nonfinite_texcoords(data);
    v["texcoords"] = json!(data.texcoords.len());
    v["nonfinite_texcoords"] = json!(bad.len());
    if !bad.is_empty() {
        v["clean"] = json!(false);
    }
    v["details"]["nonfinite_texcoords"] = json!(bad);
    v
}

/// The `--json` output of `meshlam inspect PATH` with the default options, as a value.
///
/// ```no_run
/// let v = netbridge::cli::inspect::report_json(std::path::Path::new("head.obj")).unwrap();
/// println!("{} non-manifold edges", v["non_manifold_edges"]);
/// ```
pub fn report_json(path: &Path) -> Result<Value, CliError> {
    let data = read_mesh(path)?;
    let report = inspect_data(path, &data, &ImportOptions::default())?;
    Ok(with_texcoords(report_to_json(&report), &data))
}

/// The defect report of mesh arrays, as `meshlam inspect --json` prints it for a file (indices
/// may be negative or out of range: they are reported).
///
/// ```
/// let p = [[0.0; 3], [1.0, 0.0, 0.0]];
/// let v = netbridge::cli::inspect::inspect_arrays(&p, &[[0, 1, 1], [0, 1, -4]]).unwrap();
/// assert_eq!(v["repeated_vertex_faces"], 1);
/// assert_eq!(v["out_of_range_indices"], 1);
/// ```
pub fn inspect_arrays(positions: &[[f64; 3]], faces: &[[i64; 3]]) -> Result<Value, CliError> {
    let data = super::shared::obj_data(positions, faces);
    let report = import::inspect(&data.positions, &data.faces, &ImportOptions::default())
        .map_err(|e| CliError::Invalid(e.to_string()))?;
    Ok(with_texcoords(report_to_json(&report), &data))
}

/// Reads a mesh file; only OBJ is supported.
pub(crate) fn read_mesh(path: &Path) -> Result<ObjData, CliError> {
    let is_obj = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if !is_obj {
        return Err(CliError::Invalid(format!(
            "{}: only OBJ meshes (.obj) are supported",
            path.display()
        )));
    }
    import::read_obj(path).map_err(|e| obj_error(path, e))
}

/// Turns an OBJ error into a CLI error naming the file.
pub(crate) fn obj_error(path: &Path, e: ObjError) -> CliError {
    match e {
        ObjError::Io { source, .. } => CliError::Io {
            path: path.display().to_string(),
            source,
        },
        other => CliError::Invalid(format!("{}: {other}", path.display())),
    }
}

fn inspect_data(
    path: &Path,
    data: &ObjData,
    opts: &ImportOptions,
) -> Result<DefectReport, CliError> {
    import::inspect(&data.positions, &data.faces, opts)
        .map_err(|e| CliError::Invalid(format!("{}: {e}", path.display())))
}

/// The JSON object of a defect report: counts under the documented keys, indices in `details`.
pub fn report_to_json(r: &DefectReport) -> Value {
    let duplicates: usize = r.duplicate_faces.iter().map(|g| g.len() - 1).sum();
    json!({
        "vertices": r.vertices,
        "faces": r.faces,
        "valid_faces": r.valid_faces,
        "edges": r.edges,
        "boundary_edges": r.boundary_edges,
        "components": r.components,
        "boundary_loops": r.boundary_loops,
        "euler_characteristic": r.euler_characteristic,
        "non_manifold_edges": r.non_manifold_edges.len(),
        "non_manifold_vertices": r.non_manifold_vertices.len(),
        "degenerate_faces": r.degenerate_faces.len(),
        "duplicate_faces": duplicates,
        "orientation_conflicts": r.orientation_conflicts.len(),
        "unreferenced_vertices": r.unreferenced_vertices.len(),
        "nonfinite_vertices": r.nonfinite_vertices.len(),
        "out_of_range_vertices": r.out_of_range_vertices.len(),
        "out_of_range_indices": r.out_of_range_indices.len(),
        "repeated_vertex_faces": r.repeated_vertex_faces.len(),
        "clean": r.is_clean(),
        "details": {
            "out_of_range_indices": r.out_of_range_indices.iter()
                .map(|d| json!({"face": d.face, "corner": d.corner, "value": d.value})).collect::<Vec<_>>(),
            "nonfinite_vertices": r.nonfinite_vertices,
            "out_of_range_vertices": r.out_of_range_vertices,
            "repeated_vertex_faces": r.repeated_vertex_faces.iter()
                .map(|d| json!({"face": d.face, "vertex": d.vertex})).collect::<Vec<_>>(),
            "degenerate_faces": r.degenerate_faces.iter()
                .map(|d| json!({"face": d.face, "area": d.area})).collect::<Vec<_>>(),
            "duplicate_faces": r.duplicate_faces,
            "non_manifold_edges": r.non_manifold_edges.iter()
                .map(|d| json!({"vertices": d.vertices, "faces": d.faces})).collect::<Vec<_>>(),
            "non_manifold_vertices": r.non_manifold_vertices.iter()
                .map(|d| json!({"vertex": d.vertex, "fans": d.fans})).collect::<Vec<_>>(),
            "orientation_conflicts": r.orientation_conflicts.iter()
                .map(|d| json!({"edge": d.vertices, "faces": d.faces})).collect::<Vec<_>>(),
            "unreferenced_vertices": r.unreferenced_vertices,
        }
    })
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

    fn write_tmp(name: &str, text: &str) -> PathBuf {
        let dir = crate::cli::test_support::test_dir("inspect-test");
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn json_has_every_documented_key_with_counts() {
        // A quad with a flipped second face, a duplicate of the first, and an unused vertex.
        let p = write_tmp(
            "a.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 9 9 9\nf 1 2 3\nf 2 3 4\nf 3 2 1\n",
        );
        let v = report_json(&p).unwrap();
        for key in [
            "vertices",
            "faces",
            "edges",
            "components",
            "boundary_loops",
            "euler_characteristic",
            "non_manifold_edges",
            "non_manifold_vertices",
            "degenerate_faces",
            "duplicate_faces",
            "orientation_conflicts",
            "unreferenced_vertices",
            "nonfinite_vertices",
            "out_of_range_indices",
        ] {
            assert!(v[key].is_number(), "{key}");
        }
        assert_eq!(v["vertices"], 5);
        assert_eq!(v["edges"], 5);
        assert_eq!(v["duplicate_faces"], 1);
        assert_eq!(v["unreferenced_vertices"], 1);
        // V 5 - E 5 + F 3 (the duplicate is a valid face).
        assert_eq!(v["euler_characteristic"], 3);
        assert_eq!(v["details"]["unreferenced_vertices"][0], 4);
        assert_eq!(v["clean"], false);
    }

    #[test]
    fn unreadable_or_unsupported_files_are_errors() {
        assert!(matches!(
            report_json(Path::new("does-not-exist.obj")),
            Err(CliError::Io { .. })
        ));
        let p = write_tmp("b.ply", "ply\n");
        assert!(matches!(report_json(&p), Err(CliError::Invalid(_))));
        let p = write_tmp("c.obj", "v 0 0\n");
        let e = report_json(&p).unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn text_lists_the_first_indices() {
        let p = write_tmp("d.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
        let data = read_mesh(&p).unwrap();
        let r = inspect_data(&p, &data, &ImportOptions::default()).unwrap();
        let t = report_text("d.obj", &r, &data.face_lines, &[]);
        assert!(
            t.contains("1 out-of-range indices (line, corner, 1-based index; OBJ indices start at 1): (4, 2, 7)"),
            "{t}"
        );
    }
}
