//! FLAME side files added to a model: `FLAME_masks.pkl` (regions), `FLAME_texture.npz` (`vt`,
//! `ft`: per-corner UVs) and the eyelid `.npy` files.

use super::ModelIoError;
use crate::tensor::{read_npy, read_npz};
use rig::flame::{eyelids_from_arrays, load_flame_masks, uvs_from_arrays};
use rig::model::HeadModelParts;
use std::path::{Path, PathBuf};

/// The side files to add to a model; `None` keeps what the model has.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SideFiles {
    /// `FLAME_masks.pkl`.
    pub masks: Option<PathBuf>,
    /// `FLAME_texture.npz` (only `vt` and `ft` are used): the UV layout.
    pub uvs: Option<PathBuf>,
    /// `(l_eyelid.npy, r_eyelid.npy)`.
    pub eyelids: Option<(PathBuf, PathBuf)>,
}

impl SideFiles {
    /// Whether no side file is given.
    pub fn is_empty(&self) -> bool {
        self.masks.is_none() && self.uvs.is_none() && self.eyelids.is_none()
    }
}

/// Replaces the regions of `parts` with those of a `FLAME_masks.pkl`.
pub fn apply_masks(parts: &mut HeadModelParts, path: &Path) -> Result<(), ModelIoError> {
    parts.regions = load_flame_masks(path, parts.template.len())?;
    Ok(())
}

/// Replaces the UVs of `parts` with `vt` / `ft` of a `FLAME_texture.npz`.
pub fn apply_texture(parts: &mut HeadModelParts, path: &Path) -> Result<(), ModelIoError> {
    let z = read_npz(path)?;
    let vt = z.require("vt")?;
    vt.expect_shape(&[None, Some(2)])
        .map_err(|e| e.renamed(&z.entry_name("vt")))?;
    let ft = z.require("ft")?;
    ft.expect_shape(&[Some(parts.faces.len()), Some(3)])
        .map_err(|e| e.renamed(&z.entry_name("ft")))?;
    let vt = vt
        .to_f64_vec()
        .map_err(|e| e.renamed(&z.entry_name("vt")))?;
    let ft = ft
        .to_i64_vec()
        .map_err(|e| e.renamed(&z.entry_name("ft")))?;
    parts.uvs = Some(uvs_from_arrays(&vt, &ft)?);
    Ok(())
}

/// Replaces the eyelid blendshapes of `parts` with `l_eyelid.npy` and `r_eyelid.npy`.
pub fn apply_eyelids(
    parts: &mut HeadModelParts,
    left: &Path,
    right: &Path,
) -> Result<(), ModelIoError> {
    let n = parts.template.len();
    let read = |p: &Path| -> Result<Vec<f64>, ModelIoError> {
        let a = read_npy(p)?;
        let name = p.display().to_string();
        a.expect_shape(&[Some(n), Some(3)])
            .map_err(|e| e.renamed(&name))?;
        Ok(a.to_f64_vec().map_err(|e| e.renamed(&name))?)
    };
    parts.eyelids = Some(eyelids_from_arrays(&read(left)?, &read(right)?, n)?);
    Ok(())
}
