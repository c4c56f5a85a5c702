//! Import with validation and repair: defect detection on raw arrays, strict and repair modes,
//! OBJ reading and writing.
//!
//! Everything works on raw arrays before a half-edge structure exists: positions `N x 3` as
//! `f32` or `f64` ([`Coordinate`]), faces `M x 3` with `u32`, `i32` or `i64` indices
//! ([`FaceIndex`]).
//! - [`inspect`] reports every defect class with the offending indices ([`DefectReport`]).
//! - [`import_strict`] turns any defect into [`ImportError::Defects`].
//! - [`import_repair`] fixes them, lists every repair ([`RepairReport`]) and returns the maps
//!   back to the input ([`Repaired`]); its mesh always passes `validate()`.
//! - [`read_obj`] / [`parse_obj`] read OBJ text keeping the file's vertex numbering,
//!   [`obj_to_mesh`] feeds it through either mode and attaches the UVs as the per-corner
//!   attribute `"uv"`, [`write_obj`] writes it back losslessly.
//!
//! The definitions of every defect class and count are in [`defects`], the repair steps in
//! [`repair`], the OBJ conventions in [`obj`].
//!
//! ```
//! use meshcore::import::{import_repair, inspect, ImportOptions};
//! let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
//! // Face 1 is wound against face 0 and face 2 is a zero-area sliver.
//! let f = [[0u32, 1, 2], [1, 2, 3], [0, 0, 3]];
//! let opts = ImportOptions::default();
//! let report = inspect(&p, &f, &opts).unwrap();
//! assert_eq!(report.orientation_conflicts.len(), 1);
//! assert_eq!(report.repeated_vertex_faces.len(), 1);
//! let fixed = import_repair(&p, &f, &opts).unwrap();
//! assert_eq!(fixed.report.flipped_faces, vec![1]);
//! assert!(fixed.mesh.validate().is_ok());
//! ```

pub mod defects;
mod edge_table;
mod fans;
pub mod input;
pub mod obj;
pub mod repair;
pub mod strict;

#[cfg(test)]
mod tests;

pub use defects::{
    inspect, DefectReport, DegenerateFace, NonManifoldEdge, NonManifoldVertex, OrientationConflict,
    OutOfRangeIndex, RepeatedVertexFace,
};
pub use input::{Coordinate, FaceIndex};
pub use obj::{obj_to_mesh, parse_obj, read_obj, save_obj, write_obj, ObjData, ObjError};
pub use repair::{
    import_repair, CutEdge, DropReason, DroppedFace, RepairReport, Repaired, SplitVertex,
};
pub use strict::import_strict;

use crate::attributes::AttributeError;
use crate::build::BuildError;
use crate::validate::ValidationError;

/// Options shared by every import entry point.
///
/// ```
/// use meshcore::degeneracy::{AreaTolerance, DEFAULT_RELATIVE_AREA};
/// use meshcore::import::ImportOptions;
/// assert_eq!(
///     ImportOptions::default().area_tolerance,
///     AreaTolerance::Relative(DEFAULT_RELATIVE_AREA)
/// );
/// let exact_zero = ImportOptions { area_tolerance: AreaTolerance::Absolute(0.0) };
/// # let _ = exact_zero;
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImportOptions {
    /// Which faces are degenerate (see [`degeneracy`](crate::degeneracy)); the default is
    /// scale-free, relative to each face's longest edge. Must be finite and non-negative.
    pub area_tolerance: crate::degeneracy::AreaTolerance,
}

/// Which import mode [`obj_to_mesh`] uses.
///
/// ```
/// use meshcore::import::ImportMode;
/// assert_ne!(ImportMode::Strict, ImportMode::Repair);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImportMode {
    /// Any defect is an error.
    Strict,
    /// Defects are repaired and reported.
    Repair,
}

/// An error of an import entry point.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// Strict mode found defects; the report lists all of them.
    #[error("the input has defects: {0}")]
    Defects(Box<DefectReport>),
    /// Too many elements for `u32` handles, or a vertex with a finite coordinate outside
    /// the [supported range](crate::range) (the mesh is in the wrong unit, which no repair can
    /// fix). See [`arrays`](crate::arrays).
    #[error(transparent)]
    Array(#[from] crate::arrays::ArrayError),
    /// The options are not usable.
    #[error("invalid import options: {0}")]
    InvalidOptions(String),
    /// A face corner names a texture coordinate that does not exist.
    #[error(
        "face {face} corner {corner} refers to texture coordinate {value}, but there are {n_texcoords}"
    )]
    TexcoordOutOfRange {
        /// The (triangulated) face.
        face: u32,
        /// The corner (0, 1, 2).
        corner: u8,
        /// The 0-based index as resolved from the file.
        value: i64,
        /// The number of texture coordinates.
        n_texcoords: usize,
    },
    /// Strict mode: a face corner uses a texture coordinate that is NaN or infinite (repair
    /// mode drops such faces).
    #[error("face {face} corner {corner} uses texture coordinate {texcoord}, which is not finite")]
    TexcoordNonFinite {
        /// The (triangulated) face.
        face: u32,
        /// The corner (0, 1, 2).
        corner: u8,
        /// The 0-based texture coordinate.
        texcoord: u32,
    },
    /// The half-edge build refused the arrays (a bug in the checks if it follows a clean report).
    #[error("half-edge build failed: {0}")]
    Build(#[source] BuildError),
    /// The built mesh failed validation (a bug if it happens).
    #[error("built mesh failed validation: {0}")]
    Validation(#[source] ValidationError),
    /// Attaching an attribute failed.
    #[error("attribute error: {0}")]
    Attribute(#[source] AttributeError),
    /// An internal consistency check failed (a bug if it happens).
    #[error("internal error: {0}")]
    Internal(String),
}
