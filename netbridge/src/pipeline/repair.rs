//! Repair mode on a mesh (OBJ file or arrays): the repaired mesh, written with its UVs when the
//! input has them, and what `meshlam repair --json` prints.
//!
//! The object: `repaired` holds the number of repairs of each kind
//! (`dropped_faces` with a breakdown `dropped_by_reason`, `split_vertices`, `cut_edges`,
//! `flipped_faces`, `outward_flipped_components`, `dropped_vertices`, `detached_faces`) and
//! `details` the input indices involved; `after` is the `meshlam inspect --json` object of
//! the output, `before` the one of the input.
//!
//! ```no_run
//! use std::path::Path;
//! let v = netbridge::pipeline::repair_file(Path::new("in.obj"), Path::new("out.obj"), &Default::default()).unwrap();
//! assert_eq!(v["after"]["clean"], true);
//! ```

use super::inspect::report_to_json;
use super::mesh_input::{obj_error, read_mesh};
use super::Error;
use meshcore::import::{self, DropReason, ImportMode, ImportOptions, RepairReport};
use serde_json::{json, Value};
use std::path::Path;

/// Repairs `input` into `output` with `opts` and returns the `--json` report.
pub fn repair_file(input: &Path, output: &Path, opts: &ImportOptions) -> Result<Value, Error> {
    let data = read_mesh(input)?;
    let r = import::obj_to_mesh(&data, ImportMode::Repair, opts)
        .map_err(super::within(input.display()))?;
    import::save_obj(&r.mesh, output).map_err(|e| obj_error(output, e))?;
    Ok(repair_report_json(&r.report))
}

/// What `meshlam repair` does, on mesh arrays (indices may be negative or out of range: such
/// faces are dropped and reported): the repaired import (mesh, the maps back to the input) and
/// the JSON report.
///
/// ```
/// let p = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (r, report) = netbridge::pipeline::repair_arrays(&p, &[[0, 1, 2], [0, 1, 2]]).unwrap();
/// assert_eq!(r.mesh.n_faces(), 1);
/// assert_eq!(report["repaired"]["dropped_faces"], 1);
/// ```
pub fn repair_arrays(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
) -> Result<(meshcore::import::Repaired, Value), Error> {
    let r = super::mesh_input::repair_import(positions, faces)?;
    let report = repair_report_json(&r.report);
    Ok((r, report))
}

fn reason_name(r: &DropReason) -> &'static str {
    match r {
        DropReason::OutOfRange { .. } => "out_of_range_index",
        DropReason::RepeatedVertex { .. } => "repeated_vertex",
        DropReason::NonFiniteVertex { .. } => "nonfinite_vertex",
        DropReason::NonFiniteTexcoord { .. } => "nonfinite_texcoord",
        DropReason::Degenerate { .. } => "degenerate",
        DropReason::Duplicate { .. } => "duplicate",
    }
}

/// The JSON object of a repair report (see the module doc).
pub(crate) fn repair_report_json(r: &RepairReport) -> Value {
    let mut by_reason = serde_json::Map::new();
    for name in [
        "out_of_range_index",
        "repeated_vertex",
        "nonfinite_vertex",
        "nonfinite_texcoord",
        "degenerate",
        "duplicate",
    ] {
        by_reason.insert(name.into(), json!(0));
    }
    for d in &r.dropped_faces {
        let k = reason_name(&d.reason);
        by_reason[k] = json!(by_reason[k].as_u64().unwrap_or(0) + 1);
    }
    let dropped: Vec<Value> =
        r.dropped_faces
            .iter()
            .map(|d| {
                let mut v = json!({"face": d.face, "reason": reason_name(&d.reason)});
                match d.reason {
                    DropReason::OutOfRange { corner, value } => {
                        v["corner"] = json!(corner);
                        v["value"] = json!(value);
                    }
                    DropReason::RepeatedVertex { vertex }
                    | DropReason::NonFiniteVertex { vertex } => v["vertex"] = json!(vertex),
                    DropReason::NonFiniteTexcoord { corner, texcoord } => {
                        v["corner"] = json!(corner);
                        v["texcoord"] = json!(texcoord);
                    }
                    DropReason::Degenerate { area } => v["area"] = json!(area),
                    DropReason::Duplicate { of } => v["of"] = json!(of),
                }
                v
            })
            .collect();
    json!({
        "repaired": {
            "dropped_faces": r.dropped_faces.len(),
            "dropped_by_reason": by_reason,
            "split_vertices": r.split_vertices.len(),
            "cut_edges": r.cut_edges.len(),
            "flipped_faces": r.flipped_faces.len(),
            "outward_flipped_components": r.outward_flipped_components.len(),
            "dropped_vertices": r.dropped_vertices.len(),
            "detached_faces": r.detached_faces.len(),
        },
        "details": {
            "dropped_faces": dropped,
            "split_vertices": r.split_vertices.iter()
                .map(|s| json!({"vertex": s.vertex, "copies": s.copies})).collect::<Vec<_>>(),
            "cut_edges": r.cut_edges.iter()
                .map(|c| json!({"vertices": c.vertices, "faces": c.faces})).collect::<Vec<_>>(),
            "flipped_faces": r.flipped_faces,
            "outward_flipped_components": r.outward_flipped_components,
            "dropped_vertices": r.dropped_vertices,
            "detached_faces": r.detached_faces,
        },
        "before": report_to_json(&r.before),
        "after": report_to_json(&r.after),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repairs_a_bowtie_with_a_flipped_face_and_writes_a_clean_obj() {
        let dir = super::super::test_support::test_dir("repair-test");
        let input = dir.join("in.obj");
        let output = dir.join("out.obj");
        // Two triangles sharing only vertex 3, a third wound against the first, a sliver.
        std::fs::write(
            &input,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\nv 1 2 0\nv 3 3 0\nf 1 2 3\nf 2 3 4\nf 4 5 6\nf 1 5 4\n",
        )
        .unwrap();
        let v = repair_file(&input, &output, &ImportOptions::default()).unwrap();
        assert_eq!(v["before"]["orientation_conflicts"], 1);
        assert_eq!(v["repaired"]["flipped_faces"], 1);
        assert_eq!(v["repaired"]["dropped_vertices"], 1);
        assert_eq!(v["after"]["clean"], true);
        let again = super::super::inspect::inspect_file(&output).unwrap();
        assert_eq!(again["clean"], true);
        assert_eq!(again["faces"], v["after"]["faces"]);
    }
}
