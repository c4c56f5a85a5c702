//! What `meshlam transfer` runs: carries the rig of `SOURCE` (`builtin`, a FLAME `.pkl`, or an open-layout `.npz` such as a
//! `meshlam rerig` output) onto a mesh of any topology by robust skin-weight transfer of every
//! channel (see [`rig::transfer`]), and writes the new rig in the open npz layout. The target's
//! positions become the template; its UVs, when every face corner has one, become the rig's.
//!
//! ```no_run
//! use std::path::Path;
//! let report = netbridge::pipeline::transfer_files(
//!     "builtin", &Default::default(), Path::new("scan.obj"), Path::new("rig.npz"), &Default::default(),
//! ).unwrap();
//! println!("{} of {} vertices matched", report.transfer.matched, report.transfer.vertices);
//! ```

use super::mesh_input::obj_error;
use super::Error;
use crate::model_io::{load_model_with, write_model_npz, SideFiles};
use rig::model::UvLayout;
use rig::transfer::{transfer_rig, TransferParams, TransferReport};
use std::path::Path;
use std::time::Instant;

/// A target mesh as read from an OBJ.
#[derive(Debug, Clone)]
pub(crate) struct Target {
    /// One position per `v` line.
    pub(crate) positions: Vec<[f64; 3]>,
    /// Triangles.
    pub(crate) faces: Vec<[u32; 3]>,
    /// Per-corner UVs, when every face corner has one.
    pub(crate) uvs: Option<UvLayout>,
}

/// Reads a target OBJ: positions, faces (indices checked) and per-corner UVs when every corner
/// has one.
pub(crate) fn read_target(path: &Path) -> Result<Target, Error> {
    let data = meshcore::import::read_obj(path).map_err(|e| obj_error(path, e))?;
    let n = data.positions.len();
    let name = path.display().to_string();
    let index = |f: usize, x: i64, bound: usize, what: &str| -> Result<u32, Error> {
        if x >= 0 && (x as usize) < bound {
            Ok(x as u32)
        } else {
            Err(Error::mesh_refused(format!(
                "{name}: face {} (line {}) refers to {what} {} but there are {bound}",
                f,
                data.face_lines.get(f).copied().unwrap_or(0),
                x + 1
            )))
        }
    };
    let mut faces = Vec::with_capacity(data.faces.len());
    for (f, t) in data.faces.iter().enumerate() {
        faces.push([
            index(f, t[0], n, "vertex")?,
            index(f, t[1], n, "vertex")?,
            index(f, t[2], n, "vertex")?,
        ]);
    }
    if faces.is_empty() {
        return Err(Error::mesh_refused(format!(
            "{name}: the mesh has no faces"
        )));
    }
    let uvs = match &data.texcoord_faces {
        Some(tf) if !data.texcoords.is_empty() => {
            let m = data.texcoords.len();
            let mut ft = Vec::with_capacity(tf.len());
            for (f, t) in tf.iter().enumerate() {
                ft.push([
                    index(f, t[0], m, "texture coordinate")?,
                    index(f, t[1], m, "texture coordinate")?,
                    index(f, t[2], m, "texture coordinate")?,
                ]);
            }
            Some(UvLayout {
                coords: data.texcoords.clone(),
                faces: ft,
            })
        }
        _ => None,
    };
    Ok(Target {
        positions: data.positions,
        faces,
        uvs,
    })
}

/// What `meshlam transfer --json` prints: the transfer's report and the regressor fit's summary.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TransferSummary {
    /// The source rig as given.
    pub source: String,
    /// The transfer's report (without the regressor's, summarised below).
    #[serde(flatten)]
    pub transfer: TransferReport,
    /// Faces of the new rig.
    pub(crate) faces: usize,
    /// Whether every joint was refitted within the tolerance.
    pub regressor_exact: Option<bool>,
    /// The largest joint residual of the refit, model units.
    pub regressor_max_residual: Option<f64>,
    /// Negative entries of the refitted regressor.
    pub regressor_negative_entries: Option<usize>,
    /// Whether the new rig has UVs (the target's).
    pub has_uvs: bool,
    /// Seconds of the transfer (reading and writing not counted).
    pub seconds: f64,
}

/// Runs the transfer on files and returns its report.
pub fn transfer_files(
    source: &str,
    side: &SideFiles,
    target: &Path,
    out: &Path,
    params: &TransferParams,
) -> Result<TransferSummary, Error> {
    let model = load_model_with(source, side)?;
    let t = read_target(target)?;
    let start = Instant::now();
    let (rig, r) = transfer_rig(&model, t.positions, t.faces, t.uvs, params)
        .map_err(super::within(target.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    write_model_npz(out, &rig)?;
    let fit = r.regressor.as_ref();
    Ok(TransferSummary {
        source: source.to_string(),
        faces: rig.faces().len(),
        regressor_exact: fit.map(|f| f.exact),
        regressor_max_residual: fit.map(|f| f.max_residual),
        regressor_negative_entries: fit.map(|f| f.negative_entries),
        has_uvs: rig.uvs().is_some(),
        seconds,
        transfer: r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model_io::read_model_npz;
    use std::path::PathBuf;

    fn temp(name: &str) -> PathBuf {
        let dir = super::super::test_support::test_dir("transfer");
        dir.join(name)
    }

    #[test]
    fn the_builtin_rig_transfers_onto_an_isotropically_remeshed_head() {
        let head = rig::procedural::builtin_head();
        let mesh = meshcore::Mesh::from_triangles(head.template().to_vec(), head.faces()).unwrap();
        let params = meshcore::remesh::IsotropicParams::new(0.008);
        let re = meshcore::remesh::isotropic_remesh(&mesh, &params).unwrap();
        let target = temp("remeshed.obj");
        meshcore::import::save_obj(&re.mesh, &target).unwrap();
        let out = temp("rig.npz");
        let v = transfer_files(
            "builtin",
            &SideFiles::default(),
            &target,
            &out,
            &TransferParams::default(),
        )
        .unwrap();
        let rig = read_model_npz(&out).unwrap();
        assert_eq!(rig.n_vertices(), re.mesh.n_vertices());
        assert_eq!(v.transfer.vertices, rig.n_vertices());
        // A remeshing of the same surface: (almost) everything matches.
        assert!(v.transfer.matched as f64 > 0.95 * rig.n_vertices() as f64);
        assert_eq!(v.regressor_exact, Some(true));
        // The skeleton is the source's.
        for (a, b) in rig.rest_joints().iter().zip(head.rest_joints()) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_target_with_bad_indices_is_an_error_naming_the_line() {
        let target = temp("bad.obj");
        std::fs::write(&target, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").unwrap();
        let e = read_target(&target).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("vertex 7"), "{e}");
    }
}
