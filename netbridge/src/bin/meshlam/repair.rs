//! `meshlam repair IN OUT [--json]`: repair mode on a mesh file (OBJ,
//! [`netbridge::pipeline::repair_file`] documents the JSON keys); writes the repaired mesh (with
//! its UVs, when the input has them) as OBJ and reports what was repaired.

use crate::output::{print_json, CliError};
use netbridge::pipeline;
use std::path::PathBuf;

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
    let v = serde_json::to_value(pipeline::repair_file(&args.input, &args.output, &opts)?)?;
    if args.json {
        print_json(&v)?;
    } else {
        let r = &v["repaired"];
        let a = &v["after"];
        out!(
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
        out!(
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
