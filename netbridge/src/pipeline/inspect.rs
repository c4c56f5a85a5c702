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
//! println!("{} edges, clean: {}", v.edges, v.clean);
//! ```

use super::mesh_input::{obj_data, read_mesh};
use super::Error;
use meshcore::import::{self, DefectReport, ImportOptions, ObjData};
use std::path::Path;

/// The texture coordinates (0-based) with a NaN or infinite component.
pub fn nonfinite_texcoords(data: &ObjData) -> Vec<u32> {
    (0..data.texcoords.len() as u32)
        .filter(|&i| !data.texcoords[i as usize].iter().all(|x| x.is_finite()))
        .collect()
}

/// Adds the texture coordinate counts of `data` to a summary: `texcoords`,
/// `nonfinite_texcoords` (also listed in `details`), and `clean` false when some are non-finite.
fn with_texcoords(mut v: DefectSummary, data: &ObjData) -> DefectSummary {
    let bad = nonfinite_texcoords(data);
    v.texcoords = Some(data.texcoords.len());
    v.nonfinite_texcoords = Some(bad.len());
    v.clean &= bad.is_empty();
    v.details.nonfinite_texcoords = Some(bad);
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

/// The `--json` summary of a report of `data`: the counts, the texture coordinates, the details.
pub fn inspect_json(report: &DefectReport, data: &ObjData) -> DefectSummary {
    with_texcoords(defect_summary(report), data)
}

/// The `--json` output of `meshlam inspect PATH` with the default options.
///
/// ```no_run
/// let v = netbridge::pipeline::inspect_file(std::path::Path::new("head.obj")).unwrap();
/// println!("{} non-manifold edges", v.non_manifold_edges);
/// ```
pub fn inspect_file(path: &Path) -> Result<DefectSummary, Error> {
    let (data, report) = read_and_inspect(path, &ImportOptions::default())?;
    Ok(inspect_json(&report, &data))
}

/// The defect report of mesh arrays, as `meshlam inspect --json` prints it for a file (indices
/// may be negative or out of range: they are reported).
///
/// ```
/// let p = [[0.0; 3], [1.0, 0.0, 0.0]];
/// let v = netbridge::pipeline::inspect_arrays(&p, &[[0, 1, 1], [0, 1, -4]]).unwrap();
/// assert_eq!(v.repeated_vertex_faces, 1);
/// assert_eq!(v.out_of_range_indices, 1);
/// ```
pub fn inspect_arrays(positions: &[[f64; 3]], faces: &[[i64; 3]]) -> Result<DefectSummary, Error> {
    let data = obj_data(positions, faces);
    let report = import::inspect(&data.positions, &data.faces, &ImportOptions::default())
        .map_err(Error::from)?;
    Ok(with_texcoords(defect_summary(&report), &data))
}

/// A defect report as the JSON of `meshlam inspect` shows it: counts, with the offending
/// indices in `details`; `texcoords` and `nonfinite_texcoords` only for parsed data.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DefectSummary {
    /// Vertices.
    pub vertices: usize,
    /// Faces.
    pub faces: usize,
    /// Faces whose three indices are in range and distinct.
    pub valid_faces: usize,
    /// Edges.
    pub edges: usize,
    /// Edges with one face.
    pub boundary_edges: usize,
    /// Connected components.
    pub components: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// `V - E + F`.
    pub euler_characteristic: i64,
    /// Edges with more than two faces.
    pub non_manifold_edges: usize,
    /// Vertices whose faces form more than one fan.
    pub non_manifold_vertices: usize,
    /// Flat faces.
    pub degenerate_faces: usize,
    /// Faces beyond the first of each group with the same vertices.
    pub duplicate_faces: usize,
    /// Pairs of faces wound against each other.
    pub orientation_conflicts: usize,
    /// Vertices no face uses.
    pub unreferenced_vertices: usize,
    /// Vertices with a NaN or infinite coordinate.
    pub nonfinite_vertices: usize,
    /// Vertices past the supported coordinate range.
    pub out_of_range_vertices: usize,
    /// Face indices naming no vertex.
    pub out_of_range_indices: usize,
    /// Faces naming a vertex twice.
    pub repeated_vertex_faces: usize,
    /// Texture coordinates of the data.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texcoords: Option<usize>,
    /// Of those, the ones with a NaN or infinite component.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonfinite_texcoords: Option<usize>,
    /// Whether no defect was found.
    pub clean: bool,
    /// The offending indices of every class (0-based).
    pub details: DefectDetails,
}

/// The offending indices of a [`DefectSummary`] (see [`DefectReport`]).
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct DefectDetails {
    pub out_of_range_indices: Vec<import::OutOfRangeIndex>,
    pub nonfinite_vertices: Vec<u32>,
    pub out_of_range_vertices: Vec<u32>,
    pub repeated_vertex_faces: Vec<import::RepeatedVertexFace>,
    pub degenerate_faces: Vec<import::DegenerateFace>,
    pub duplicate_faces: Vec<Vec<u32>>,
    pub non_manifold_edges: Vec<import::NonManifoldEdge>,
    pub non_manifold_vertices: Vec<import::NonManifoldVertex>,
    pub orientation_conflicts: Vec<import::OrientationConflict>,
    pub unreferenced_vertices: Vec<u32>,
    /// Texture coordinates with a NaN or infinite component (parsed data only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonfinite_texcoords: Option<Vec<u32>>,
}

/// The summary of a defect report.
pub(crate) fn defect_summary(r: &DefectReport) -> DefectSummary {
    DefectSummary {
        vertices: r.vertices,
        faces: r.faces,
        valid_faces: r.valid_faces,
        edges: r.edges,
        boundary_edges: r.boundary_edges,
        components: r.components,
        boundary_loops: r.boundary_loops,
        euler_characteristic: r.euler_characteristic,
        non_manifold_edges: r.non_manifold_edges.len(),
        non_manifold_vertices: r.non_manifold_vertices.len(),
        degenerate_faces: r.degenerate_faces.len(),
        duplicate_faces: r.duplicate_faces.iter().map(|g| g.len() - 1).sum(),
        orientation_conflicts: r.orientation_conflicts.len(),
        unreferenced_vertices: r.unreferenced_vertices.len(),
        nonfinite_vertices: r.nonfinite_vertices.len(),
        out_of_range_vertices: r.out_of_range_vertices.len(),
        out_of_range_indices: r.out_of_range_indices.len(),
        repeated_vertex_faces: r.repeated_vertex_faces.len(),
        texcoords: None,
        nonfinite_texcoords: None,
        clean: r.is_clean(),
        details: DefectDetails {
            out_of_range_indices: r.out_of_range_indices.clone(),
            nonfinite_vertices: r.nonfinite_vertices.clone(),
            out_of_range_vertices: r.out_of_range_vertices.clone(),
            repeated_vertex_faces: r.repeated_vertex_faces.clone(),
            degenerate_faces: r.degenerate_faces.clone(),
            duplicate_faces: r.duplicate_faces.clone(),
            non_manifold_edges: r.non_manifold_edges.clone(),
            non_manifold_vertices: r.non_manifold_vertices.clone(),
            orientation_conflicts: r.orientation_conflicts.clone(),
            unreferenced_vertices: r.unreferenced_vertices.clone(),
            nonfinite_texcoords: None,
        },
    }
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
        let v = serde_json::to_value(inspect_file(&p).unwrap()).unwrap();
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
