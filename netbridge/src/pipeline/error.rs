//! The one error type of [`crate::pipeline`]: what failed (a file, a tensor, a model, the mesh,
//! the rig, an argument), the engine's own error as the source, and a context prefix (usually
//! the file) so that the message names what was refused.

use crate::avatar::AvatarError;
use crate::camera::CameraError;
use crate::image_io::ImageError;
use crate::model_io::ModelIoError;
use crate::tensor::TensorError;
use std::fmt::Display;

/// Why a pipeline operation failed. `Display` gives the whole message (`meshlam` prints it
/// after `meshlam: error: `); `context` is a prefix such as `"head.obj: "`, often empty.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A tensor file is unusable (format, missing key, dtype, shape); the source names the file
    /// and the key.
    #[error("{context}{source}")]
    Tensor {
        /// A prefix of the message.
        context: String,
        /// The tensor error.
        #[source]
        source: TensorError,
    },
    /// A model, camera or image file could not be read or written.
    #[error("{context}{source}")]
    File {
        /// A prefix of the message.
        context: String,
        /// The error of the reader or writer.
        #[source]
        source: FileError,
    },
    /// The mesh was refused, or an operation on it could not complete.
    #[error("{context}{source}")]
    Mesh {
        /// A prefix of the message.
        context: String,
        /// The mesh operation's error.
        #[source]
        source: MeshFailure,
    },
    /// The rig was refused, or an operation on it could not complete.
    #[error("{context}{source}")]
    Rig {
        /// A prefix of the message.
        context: String,
        /// The rig operation's error.
        #[source]
        source: RigFailure,
    },
    /// An argument or an input value that is not usable; the message says why.
    #[error("{0}")]
    Input(String),
}

/// The readers and writers of model, camera and image files.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// A model file.
    #[error(transparent)]
    Model(#[from] ModelIoError),
    /// A camera file.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// An image file.
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A limits file that is not the JSON the loop reads.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// The mesh operations' errors.
#[derive(Debug, thiserror::Error)]
pub enum MeshFailure {
    /// An OBJ file could not be read or parsed.
    #[error(transparent)]
    Obj(#[from] meshcore::import::ObjError),
    /// The import refused the mesh.
    #[error(transparent)]
    Import(#[from] meshcore::import::ImportError),
    /// The faces do not form a valid half-edge mesh.
    #[error(transparent)]
    Build(#[from] meshcore::BuildError),
    /// An attribute column could not be added.
    #[error(transparent)]
    Attribute(#[from] meshcore::AttributeError),
    /// The topology correction refused the input.
    #[error(transparent)]
    Correction(#[from] meshcore::remesh::CorrectionError),
    /// The isotropic remesher refused the input.
    #[error(transparent)]
    Isotropic(#[from] meshcore::remesh::IsotropicError),
    /// The continuous remesher refused the input.
    #[error(transparent)]
    Continuous(#[from] meshcore::remesh::continuous::ContinuousError),
    /// The rasterizer, the renderer or the unwrap refused the input.
    #[error(transparent)]
    Raster(#[from] meshcore::raster::RasterError),
    /// A differential operator refused the input.
    #[error(transparent)]
    Ops(#[from] meshcore::ops::OpsError),
    /// A spatial query refused the input.
    #[error(transparent)]
    Spatial(#[from] meshcore::spatial::SpatialError),
    /// A refusal of the pipeline itself (a mesh left without faces, an index out of range).
    #[error("{0}")]
    Refused(String),
}

/// The rig operations' errors.
#[derive(Debug, thiserror::Error)]
pub enum RigFailure {
    /// Posing refused the parameters.
    #[error(transparent)]
    Lbs(#[from] rig::lbs::LbsError),
    /// The refinement loop failed.
    #[error(transparent)]
    Rerig(#[from] rig::rerig::RerigError),
    /// The offset limits are not valid.
    #[error(transparent)]
    Clip(#[from] rig::clip::ClipError),
    /// The rig transfer failed.
    #[error(transparent)]
    Transfer(#[from] rig::transfer::TransferError),
    /// The glTF export failed.
    #[error(transparent)]
    Avatar(#[from] AvatarError),
    /// A refusal of the pipeline itself (offsets that do not fit the model).
    #[error("{0}")]
    Refused(String),
}

impl Error {
    /// The same error with `prefix` and `": "` put before its message.
    pub fn in_context(self, prefix: impl Display) -> Self {
        let grow = |c: String| format!("{prefix}: {c}");
        match self {
            Error::Io { path, source } => Error::Io {
                path: format!("{prefix}: {path}"),
                source,
            },
            Error::Tensor { context, source } => Error::Tensor {
                context: grow(context),
                source,
            },
            Error::File { context, source } => Error::File {
                context: grow(context),
                source,
            },
            Error::Mesh { context, source } => Error::Mesh {
                context: grow(context),
                source,
            },
            Error::Rig { context, source } => Error::Rig {
                context: grow(context),
                source,
            },
            Error::Input(m) => Error::Input(grow(m)),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Display, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_string(),
            source,
        }
    }

    /// A refusal of a mesh, with its message.
    pub fn mesh_refused(message: impl Into<String>) -> Self {
        MeshFailure::Refused(message.into()).into()
    }

    /// A refusal of a rig, with its message.
    pub fn rig_refused(message: impl Into<String>) -> Self {
        RigFailure::Refused(message.into()).into()
    }
}

/// `impl From<$source> for Error` as the variant `$variant` (with `$wrap` in between) and no
/// context.
macro_rules! from_source {
    ($variant:ident, $wrap:ty: $($source:ty),+ $(,)?) => {$(
        impl From<$source> for Error {
            fn from(e: $source) -> Self {
                Error::$variant {
                    context: String::new(),
                    source: <$wrap>::from(e),
                }
            }
        }
    )+};
}

from_source!(Tensor, TensorError: TensorError);
from_source!(
    File,
    FileError: FileError,
    ModelIoError,
    CameraError,
    ImageError,
    serde_json::Error,
);
from_source!(
    Mesh,
    MeshFailure: MeshFailure,
    meshcore::import::ObjError,
    meshcore::import::ImportError,
    meshcore::BuildError,
    meshcore::AttributeError,
    meshcore::remesh::CorrectionError,
    meshcore::remesh::IsotropicError,
    meshcore::remesh::continuous::ContinuousError,
    meshcore::raster::RasterError,
    meshcore::ops::OpsError,
    meshcore::spatial::SpatialError,
);
from_source!(
    Rig,
    RigFailure: RigFailure,
    rig::lbs::LbsError,
    rig::rerig::RerigError,
    rig::clip::ClipError,
    rig::transfer::TransferError,
    AvatarError,
);

/// A closure for `map_err` that turns an engine error into an [`Error`] prefixed by `prefix`.
pub(crate) fn within<E: Into<Error>>(prefix: impl Display) -> impl FnOnce(E) -> Error {
    move |e| e.into().in_context(prefix)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_context_is_put_before_the_message_and_the_kind_is_kept() {
        let e = Error::mesh_refused("the mesh has no faces").in_context("a.obj");
        assert_eq!(e.to_string(), "a.obj: the mesh has no faces");
        assert!(matches!(e, Error::Mesh { .. }));
        let e = Error::from(rig::lbs::LbsError::TooManyCoefficients {
            part: "shape",
            given: 9,
            max: 3,
        });
        assert!(matches!(e, Error::Rig { .. }), "{e:?}");
        let io = Error::io("x.npz", std::io::Error::other("gone")).in_context("--offsets");
        assert_eq!(io.to_string(), "--offsets: x.npz: gone");
    }
}
