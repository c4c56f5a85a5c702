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
//! assert!(v.after.clean);
//! ```

use super::inspect::{defect_summary, DefectSummary};
use super::mesh_input::{obj_error, read_mesh};
use super::Error;
use meshcore::import::{self, DropReason, ImportMode, ImportOptions, RepairReport};
use std::path::Path;

/// Repairs `input` into `output` with `opts` and returns the `--json` report.
pub fn repair_file(
    input: &Path,
    output: &Path,
    opts: &ImportOptions,
) -> Result<RepairSummary, Error> {
    let data = read_mesh(input)?;
    let r = import::obj_to_mesh(&data, ImportMode::Repair, opts)
        .map_err(super::within(input.display()))?;
    import::save_obj(&r.mesh, output).map_err(|e| obj_error(output, e))?;
    Ok(repair_summary(&r.report))
}

/// What `meshlam repair` does, on mesh arrays (indices may be negative or out of range: such
/// faces are dropped and reported): the repaired import (mesh, the maps back to the input) and
/// the JSON report.
///
/// ```
/// let p = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (r, report) = netbridge::pipeline::repair_arrays(&p, &[[0, 1, 2], [0, 1, 2]]).unwrap();
/// assert_eq!(r.mesh.n_faces(), 1);
/// assert_eq!(report.repaired.dropped_faces, 1);
/// ```
pub fn repair_arrays(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
) -> Result<(meshcore::import::Repaired, RepairSummary), Error> {
    let r = super::mesh_input::repair_import(positions, faces)?;
    let report = repair_summary(&r.report);
    Ok((r, report))
}

/// What `meshlam repair --json` prints (see the module docs).
#[derive(Debug, Clone, serde::Serialize)]
pub struct RepairSummary {
    /// The number of repairs of each kind.
    pub repaired: RepairCounts,
    /// The input indices involved.
    pub details: RepairDetails,
    /// The defects of the input.
    pub before: DefectSummary,
    /// The defects of the output.
    pub after: DefectSummary,
}

/// The repairs of each kind (see [`RepairReport`]).
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct RepairCounts {
    pub dropped_faces: usize,
    pub dropped_by_reason: DropCounts,
    pub split_vertices: usize,
    pub cut_edges: usize,
    pub flipped_faces: usize,
    pub outward_flipped_components: usize,
    pub dropped_vertices: usize,
    pub detached_faces: usize,
}

/// Dropped faces per [`DropReason`].
#[derive(Debug, Clone, Default, serde::Serialize)]
#[allow(missing_docs)]
pub struct DropCounts {
    pub out_of_range_index: usize,
    pub repeated_vertex: usize,
    pub nonfinite_vertex: usize,
    pub nonfinite_texcoord: usize,
    pub degenerate: usize,
    pub duplicate: usize,
}

/// The input indices of every repair (see [`RepairReport`]).
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct RepairDetails {
    pub dropped_faces: Vec<import::DroppedFace>,
    pub split_vertices: Vec<import::SplitVertex>,
    pub cut_edges: Vec<import::CutEdge>,
    pub flipped_faces: Vec<u32>,
    pub outward_flipped_components: Vec<u32>,
    pub dropped_vertices: Vec<u32>,
    pub detached_faces: Vec<u32>,
}

/// The summary of a repair report.
pub(crate) fn repair_summary(r: &RepairReport) -> RepairSummary {
    let mut by_reason = DropCounts::default();
    for d in &r.dropped_faces {
        *match d.reason {
            DropReason::OutOfRange { .. } => &mut by_reason.out_of_range_index,
            DropReason::RepeatedVertex { .. } => &mut by_reason.repeated_vertex,
            DropReason::NonFiniteVertex { .. } => &mut by_reason.nonfinite_vertex,
            DropReason::NonFiniteTexcoord { .. } => &mut by_reason.nonfinite_texcoord,
            DropReason::Degenerate { .. } => &mut by_reason.degenerate,
            DropReason::Duplicate { .. } => &mut by_reason.duplicate,
        } += 1;
    }
    RepairSummary {
        repaired: RepairCounts {
            dropped_faces: r.dropped_faces.len(),
            dropped_by_reason: by_reason,
            split_vertices: r.split_vertices.len(),
            cut_edges: r.cut_edges.len(),
            flipped_faces: r.flipped_faces.len(),
            outward_flipped_components: r.outward_flipped_components.len(),
            dropped_vertices: r.dropped_vertices.len(),
            detached_faces: r.detached_faces.len(),
        },
        details: RepairDetails {
            dropped_faces: r.dropped_faces.clone(),
            split_vertices: r.split_vertices.clone(),
            cut_edges: r.cut_edges.clone(),
            flipped_faces: r.flipped_faces.clone(),
            outward_flipped_components: r.outward_flipped_components.clone(),
            dropped_vertices: r.dropped_vertices.clone(),
            detached_faces: r.detached_faces.clone(),
        },
        before: defect_summary(&r.before),
        after: defect_summary(&r.after),
    }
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
        assert_eq!(v.before.orientation_conflicts, 1);
        assert_eq!(v.repaired.flipped_faces, 1);
        assert_eq!(v.repaired.dropped_vertices, 1);
        assert!(v.after.clean);
        let again = super::super::inspect::inspect_file(&output).unwrap();
        assert!(again.clean);
        assert_eq!(again.faces, v.after.faces);
    }
}
