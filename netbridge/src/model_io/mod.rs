//! Head-model files: the open npz layout, FLAME pickles and their side files (masks, texture,
//! eyelids), and [`load_model`], which every subcommand taking a `MODEL` argument uses.
//!
//! ```
//! let m = netbridge::model_io::load_model("builtin").unwrap();
//! assert!(m.n_vertices() > 1000);
//! assert!(netbridge::model_io::load_model("model.obj").is_err());
//! ```

mod layout;
mod side;

pub use layout::{
    model_from_npz, model_to_npz, npz_compression_for, read_model_npz, write_model_file,
    write_model_npz, LAYOUT_VERSION,
};
pub use side::{apply_eyelids, apply_masks, apply_texture, SideFiles};

use crate::tensor::TensorError;
use rig::flame::{FlameError, FlameOptions};
use rig::model::{HeadModel, ModelError};
use std::path::Path;

/// Why a model file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ModelIoError {
    /// A tensor file (npz, npy) could not be read or written.
    #[error(transparent)]
    Tensor(#[from] TensorError),
    /// A FLAME pickle (model or masks) was refused.
    #[error(transparent)]
    Flame(#[from] FlameError),
    /// The parts read do not form a valid head model.
    #[error("{file}: invalid model: {source}")]
    Model {
        /// The file the parts came from.
        file: String,
        /// What the model check found.
        source: ModelError,
    },
    /// An entry of a file has the wrong shape, type or value.
    #[error("{file}: key {key:?}: {reason}")]
    BadEntry {
        /// The file.
        file: String,
        /// The key.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// The model argument is neither `builtin` nor a `.pkl` / `.npz` / `.safetensors` file.
    #[error("{0:?}: a model is `builtin`, a FLAME .pkl or an open-layout .npz or .safetensors")]
    UnknownSpec(String),
}

/// Loads a head model: `builtin` (the procedural head), a FLAME `.pkl` (restricted unpickler,
/// FLAME's 300 identity components first) or the open layout (see [`write_model_npz`]) in an
/// `.npz` or a `.safetensors` file (the same keys; string entries are not needed).
pub fn load_model(spec: &str) -> Result<HeadModel, ModelIoError> {
    if spec == "builtin" {
        return Ok(rig::procedural::builtin_head().clone());
    }
    let ext = Path::new(spec)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("pkl") => Ok(rig::flame::load_flame_pickle(
            spec,
            &FlameOptions::default(),
        )?),
        Some("npz") => read_model_npz(spec),
        Some("safetensors") => Ok(model_from_npz(&crate::tensor::read_safetensors(spec)?)?),
        _ => Err(ModelIoError::UnknownSpec(spec.to_string())),
    }
}

/// Loads a head model as [`load_model`] does and adds the side files given (regions from a
/// `FLAME_masks.pkl`, UVs from a `FLAME_texture.npz`, eyelids from two `.npy` files), replacing
/// what the model had for those parts.
///
/// ```
/// use netbridge::model_io::{load_model_with, SideFiles};
/// let m = load_model_with("builtin", &SideFiles::default()).unwrap();
/// assert!(m.uvs().is_some());
/// ```
pub fn load_model_with(spec: &str, side: &SideFiles) -> Result<HeadModel, ModelIoError> {
    let model = load_model(spec)?;
    if side.is_empty() {
        return Ok(model);
    }
    let mut parts = model.into_parts();
    if let Some(m) = &side.masks {
        apply_masks(&mut parts, m)?;
    }
    if let Some(t) = &side.uvs {
        apply_texture(&mut parts, t)?;
    }
    if let Some((l, r)) = &side.eyelids {
        apply_eyelids(&mut parts, l, r)?;
    }
    HeadModel::new(parts).map_err(|source| ModelIoError::Model {
        file: spec.to_string(),
        source,
    })
}
