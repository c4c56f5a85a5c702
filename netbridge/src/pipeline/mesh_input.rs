//! Mesh files and mesh arrays as every front end reads them: OBJ only, the repair-mode import
//! with a refusal when no face is left, arrays as parsed OBJ data, and a provenance matrix mapped
//! back to the file's own vertices.

use super::Error;
use meshcore::import::{self, ImportMode, ImportOptions, ObjData, ObjError, Repaired};
use sprs::{CsMat, TriMat};
use std::path::Path;

/// Reads a mesh file; only OBJ is supported.
pub(crate) fn read_mesh(path: &Path) -> Result<ObjData, Error> {
    let is_obj = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if !is_obj {
        return Err(Error::Input(format!(
            "{}: only OBJ meshes (.obj) are supported",
            path.display()
        )));
    }
    import::read_obj(path).map_err(|e| obj_error(path, e))
}

/// Turns an OBJ error into an error naming the file.
pub(crate) fn obj_error(path: &Path, e: ObjError) -> Error {
    match e {
        ObjError::Io { source, .. } => Error::io(path.display(), source),
        other => Error::from(other).in_context(path.display()),
    }
}

/// Reads `input` and imports it in repair mode; returns the mesh and the file's vertex count.
/// A mesh the repair leaves without faces is an error (there is no surface to work on).
pub fn import_repaired(input: &Path) -> Result<(Repaired, usize), Error> {
    let data = read_mesh(input)?;
    let n_file = data.positions.len();
    let name = input.display().to_string();
    let repaired = import::obj_to_mesh(&data, ImportMode::Repair, &ImportOptions::default())
        .map_err(super::within(&name))?;
    require_faces(&repaired, &name, false)?;
    Ok((repaired, n_file))
}

/// An error when the repaired mesh has no face, naming the first dropped one and why; with
/// `empty_ok` an input that had no faces to begin with passes (empty in, empty out).
pub(crate) fn require_faces(r: &Repaired, name: &str, empty_ok: bool) -> Result<(), Error> {
    let dropped = &r.report.dropped_faces;
    if r.mesh.n_faces() > 0 || (empty_ok && dropped.is_empty()) {
        return Ok(());
    }
    Err(Error::mesh_refused(match dropped.first() {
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
pub(crate) fn obj_data(positions: &[[f64; 3]], faces: &[[i64; 3]]) -> ObjData {
    ObjData {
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
pub(crate) fn repair_import(positions: &[[f64; 3]], faces: &[[i64; 3]]) -> Result<Repaired, Error> {
    import::obj_to_mesh(
        &obj_data(positions, faces),
        ImportMode::Repair,
        &ImportOptions::default(),
    )
    .map_err(Error::from)
}

/// [`repair_import`] for commands that work on the surface: a repair that dropped every face is
/// an error (an input without faces gives an empty result).
pub(crate) fn repair_surface(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
) -> Result<Repaired, Error> {
    let r = repair_import(positions, faces)?;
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

/// Positions and triangles of a mesh.
pub type Triangles = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// Reads an OBJ and returns its positions and triangles, with every face index checked.
///
/// ```no_run
/// let (v, f) = netbridge::pipeline::load_triangles(std::path::Path::new("head.obj")).unwrap();
/// assert!(f.iter().flatten().all(|&i| (i as usize) < v.len()));
/// ```
pub fn load_triangles(path: &Path) -> Result<Triangles, Error> {
    let data = import::read_obj(path).map_err(|e| obj_error(path, e))?;
    let faces = checked_faces(path, &data)?;
    Ok((data.positions, faces))
}

/// The faces of an OBJ as vertex indices, each checked against the vertices.
pub(crate) fn checked_faces(path: &Path, data: &ObjData) -> Result<Vec<[u32; 3]>, Error> {
    let n = data.positions.len();
    let mut faces = Vec::with_capacity(data.faces.len());
    for (fi, f) in data.faces.iter().enumerate() {
        let mut t = [0u32; 3];
        for k in 0..3 {
            if f[k] < 0 || f[k] as usize >= n || f[k] > u32::MAX as i64 {
                let line = data.face_lines.get(fi).copied().unwrap_or(0);
                let hint = if f[k] == -1 {
                    " (OBJ indices start at 1)"
                } else {
                    ""
                };
                return Err(Error::mesh_refused(format!(
                    "{}: line {line}: vertex index {} (1-based) is out of range: there are {n} vertices{hint}",
                    path.display(),
                    f[k].saturating_add(1)
                )));
            }
            t[k] = f[k] as u32;
        }
        faces.push(t);
    }
    Ok(faces)
}
