//! The defect report of a mesh (OBJ file or arrays), computed on the raw face list before any
//! half-edge structure is built: what `meshlam inspect --json` prints.
//!
//! The object's keys `vertices`, `faces`, `edges`, `components`,
//! `boundary_loops`, `euler_characteristic`, `non_manifold_edges`, `non_manifold_vertices`,
//! `degenerate_faces`, `duplicate_faces`, `orientation_conflicts`, `unreferenced_vertices`,
//! `nonfinite_vertices`, `out_of_range_vertices` (coordinates past the supported magnitude
//! 2^100), `out_of_range_indices` (and `valid_faces`, `boundary_edges`,
//! `repeated_vertex_faces`, `texcoords`, `nonfinite_texcoords`) are counts (`duplicate_faces` counts the faces beyond
//! the first of each group), `clean` says whether no defect was found, and `details` lists
//! the offending indices of every class (0-based).
//!
//! ```no_run
//! let v = netbridge::pipeline::inspect_file(std::path::Path::new("head.obj")).unwrap();
//! assert!(v["edges"].as_u64().is_some());
//! ```

use super::mesh_input::{obj_data, read_mesh};
use super::Error;
use meshcore::import::{self, DefectReport, ImportOptions, ObjData};
use serde_json::{json, Value};
use std::path::Path;

/// The texture coordinates (0-based) with a NaN or infinite component.
pub fn nonfinite_texcoords(data: &ObjData) -> Vec<u32> {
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

/// Reads a mesh file and computes its defect report with `opts`; returns the parsed data too
/// (its face lines and texture coordinates are part of the text report).
pub fn read_and_inspect(
    path: &Path,
    opts: &ImportOptions,
) -> Result<(ObjData, DefectReport), Error> {
    let data = read_mesh(path)?;
    let report = import::inspect(&data.positions, &data.faces, opts)
        .map_err(super::within(path.display()))?;
    Ok((data, report))
}

/// The `--json` object of a report of `data`: the counts, the texture coordinates, the details.
pub fn inspect_json(report: &DefectReport, data: &ObjData) -> Value {
    with_texcoords(report_to_json(report), data)
}

/// The `--json` output of `meshlam inspect PATH` with the default options, as a value.
///
/// ```no_run
/// let v = netbridge::pipeline::inspect_file(std::path::Path::new("head.obj")).unwrap();
/// println!("{} non-manifold edges", v["non_manifold_edges"]);
/// ```
pub fn inspect_file(path: &Path) -> Result<Value, Error> {
    let (data, report) = read_and_inspect(path, &ImportOptions::default())?;
    Ok(inspect_json(&report, &data))
}

/// The defect report of mesh arrays, as `meshlam inspect --json` prints it for a file (indices
/// may be negative or out of range: they are reported).
///
/// ```
/// let p = [[0.0; 3], [1.0, 0.0, 0.0]];
/// let v = netbridge::pipeline::inspect_arrays(&p, &[[0, 1, 1], [0, 1, -4]]).unwrap();
/// assert_eq!(v["repeated_vertex_faces"], 1);
/// assert_eq!(v["out_of_range_indices"], 1);
/// ```
pub fn inspect_arrays(positions: &[[f64; 3]], faces: &[[i64; 3]]) -> Result<Value, Error> {
    let data = obj_data(positions, faces);
    let report = import::inspect(&data.positions, &data.faces, &ImportOptions::default())
        .map_err(Error::from)?;
    Ok(with_texcoords(report_to_json(&report), &data))
}

/// The JSON object of a defect report: counts under the documented keys, indices in `details`.
pub(crate) fn report_to_json(r: &DefectReport) -> Value {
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

#[cfg(test)]
mod tests {
    use super::*;

    use std::path::PathBuf;

    fn write_tmp(name: &str, text: &str) -> PathBuf {
        let dir = super::super::test_support::test_dir("inspect-test");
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
        let v = inspect_file(&p).unwrap();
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
            inspect_file(Path::new("does-not-exist.obj")),
            Err(Error::Io { .. })
        ));
        let p = write_tmp("b.ply", "ply\n");
        assert!(matches!(inspect_file(&p), Err(Error::Input(_))));
        let p = write_tmp("c.obj", "v 0 0\n");
        let e = inspect_file(&p).unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
    }
}
