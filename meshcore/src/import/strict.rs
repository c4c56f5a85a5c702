//! Strict mode: any defect of any class is an error; a clean input is built as it is.
//!
//! ```
//! use meshcore::import::{import_strict, ImportError, ImportOptions};
//! let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0, 5.0, 5.0]];
//! // Vertex 3 is unreferenced.
//! match import_strict(&p, &[[0u32, 1, 2]], &ImportOptions::default()) {
//!     Err(ImportError::Defects(r)) => assert_eq!(r.unreferenced_vertices, vec![3]),
//!     _ => unreachable!(),
//! }
//! let mesh = import_strict(&p[..3], &[[0u32, 1, 2]], &ImportOptions::default()).unwrap();
//! assert_eq!(mesh.n_faces(), 1);
//! ```

use super::defects::analyze;
use super::input::{widen_faces, widen_positions, Coordinate, FaceIndex};
use super::{ImportError, ImportOptions};
use crate::mesh::Mesh;

/// Builds a mesh from raw arrays, refusing any input with a defect
/// ([`ImportError::Defects`] holds the full report). Vertex and face numbering are kept.
///
/// ```
/// use meshcore::import::{import_strict, ImportOptions};
/// let p = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// assert!(import_strict(&p, &[[0i32, 1, -1]], &ImportOptions::default()).is_err());
/// assert!(import_strict(&p, &[[0i32, 1, 2]], &ImportOptions::default()).is_ok());
/// ```
pub fn import_strict<C: Coordinate, I: FaceIndex>(
    positions: &[[C; 3]],
    faces: &[[I; 3]],
    opts: &ImportOptions,
) -> Result<Mesh, ImportError> {
    let p = widen_positions(positions);
    let f = widen_faces(faces);
    strict_arrays(p, &f, opts)
}

/// Strict mode on widened arrays.
pub(crate) fn strict_arrays(
    positions: Vec<[f64; 3]>,
    faces: &[[i64; 3]],
    opts: &ImportOptions,
) -> Result<Mesh, ImportError> {
    let a = analyze(&positions, faces, opts)?;
    if !a.report.is_clean() {
        return Err(ImportError::Defects(Box::new(a.report)));
    }
    let mesh = Mesh::from_triangles(positions, &a.tris).map_err(ImportError::Build)?;
    mesh.validate().map_err(ImportError::Validation)?;
    Ok(mesh)
}
