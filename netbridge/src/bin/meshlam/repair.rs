//! `meshlam repair IN OUT [--json]`: repair mode on a mesh file (OBJ); writes the repaired mesh
//! (with its UVs, when the input has them) as OBJ and reports what was repaired.
//!
//! With `--json` it prints one object: `repaired` holds the number of repairs of each kind
//! (`dropped_faces` with a breakdown `dropped_by_reason`, `split_vertices`, `cut_edges`,
//! `flipped_faces`, `outward_flipped_components`, `dropped_vertices`, `detached_faces`) and
//! `details` the input indices involved; `after` is the `meshlam inspect --json` object of
//! the output, `before` the one of the input.
//!
//! ```no_run
//! use std::path::Path;
//! let v = netbridge::cli::repair::repair_json(Path::new("in.obj"), Path::new("out.obj")).unwrap();
//! assert_eq!(v["after"]["clean"], true);
//! ```

use super::inspect::{obj_error, read_mesh, report_to_json};
use super::CliError;
use meshcore::import::{self, DropReason, ImportMode, ImportOptions, RepairReport};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Arguments of `meshlam repair`.
#[derive(Debug, clap::Args)]
pub struct RepairArgs {
    /// The input mesh file (OBJ).
    input: PathBuf,
    /// The repaired mesh file to write (OBJ).
    output: PathBuf,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
    /// Degenerate faces are dropped.
    #[command(flatten)]
    degeneracy: super::inspect::DegeneracyArgs,
}

/// Runs `meshlam repair`.
pub fn run(args: RepairArgs) -> Result<(), CliError> {
    let opts = args.degeneracy.options();
    let v = repair_with(&args.input, &args.output, &opts)?;
    if args.json {
        crate::cli::out!("{}", serde_json::to_string(&v).map_err(CliError::other)?)?;
    } else {
        let r = &v["repaired"];
        let a = &v["after"];
        crate::cli::out!(
            "{} -> {}: dropped {} faces and {} vertices, split {} vertices, cut {} edges, flipped {} faces \
             ({} closed components turned outward)",
            args.input.display(),
            args.output.display(),
            r["dropped_faces"],
            r["dropped_vertices"],
            r["split_vertices"],
            r["cut_edges"],
            r["flipped_faces"],
            r["outward_flipped_components"],
        )?;
        crate::cli::out!(
            "after: {} vertices, {} faces, {} edges, {} components, {} boundary loops, Euler characteristic {}",
            a["vertices"],
            a["faces"],
            a["edges"],
            a["components"],
            a["boundary_loops"],
            a["euler_characteristic"]
        )?;
    }
    Ok(())
}

/// Repairs `input` into `output` with the default options and returns the `--json` report.
///
/// ```no_run
/// use std::path::Path;
/// let v = netbridge::cli::repair::repair_json(Path::new("in.obj"), Path::new("out.obj")).unwrap();
/// println!("{} faces dropped", v["repaired"]["dropped_faces"]);
/// ```
pub fn repair_json(input: &Path, output: &Path) -> Result<Value, CliError> {
    repair_with(input, output, &ImportOptions::default())
}

fn repair_with(input: &Path, output: &Path, opts: &ImportOptions) -> Result<Value, CliError> {
    let data = read_mesh(input)?;
    let r = import::obj_to_mesh(&data, ImportMode::Repair, opts)
        .map_err(|e| CliError::Invalid(format!("{}: {e}", input.display())))?;
    import::save_obj(&r.mesh, output).map_err(|e| obj_error(output, e))?;
    Ok(repair_report_json(&r.report))
}

/// What `meshlam repair` does, on mesh arrays (indices may be negative or out of range: such
/// faces are dropped and reported): the repaired import (mesh, the maps back to the input) and
/// the JSON report.
///
/// ```
/// let p = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (r, report) = netbridge::cli::repair::repair_arrays(&p, &[[0, 1, 2], [0, 1, 2]]).unwrap();
/// assert_eq!(r.mesh.n_faces(), 1);
/// assert_eq!(report["repaired"]["dropped_faces"], 1);
/// ```
pub fn repair_arrays(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
) -> Result<(meshcore::import::Repaired, Value), CliError> {
    let r = super::shared::repair_arrays(positions, faces)?;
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
pub fn repair_report_json(r: &RepairReport) -> Value {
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
        let dir = crate::cli::test_support::test_dir("repair-test");
        let input = dir.join("in.obj");
        let output = dir.join("out.obj");
        // Two triangles sharing only vertex 3, a third wound against the first, a sliver.
        std::fs::write(
            &input,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\nv 1 2 0\nv 3 3 0\nf 1 2 3\nf 2 3 4\nf 4 5 6\nf 1 5 4\n",
        )
        .unwrap();
        let v = repair_json(&input, &output).unwrap();
        assert_eq!(v["before"]["orientation_conflicts"], 1);
        assert_eq!(v["repaired"]["flipped_faces"], 1);
        assert_eq!(v["repaired"]["dropped_vertices"], 1);
        assert_eq!(v["after"]["clean"], true);
        let again = super::super::inspect::report_json(&output).unwrap();
        assert_eq!(again["clean"], true);
        assert_eq!(again["faces"], v["after"]["faces"]);
    }
}
