//! The options every command that takes a MODEL shares: FLAME's side files, added to the model
//! as it is loaded (replacing what it has for those parts).

use crate::output::CliError;
use netbridge::model_io::SideFiles;
use std::path::PathBuf;

/// `--masks`, `--uvs`, `--eyelids`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SideArgs {
    /// FLAME_masks.pkl: the model's part regions (scalp, neck, eyeballs, ...), which the offset
    /// limits name.
    #[arg(long, value_name = "FLAME_masks.pkl")]
    pub masks: Option<PathBuf>,
    /// FLAME_texture.npz: the UV layout (`vt`, `ft`).
    #[arg(long, value_name = "FLAME_texture.npz")]
    pub uvs: Option<PathBuf>,
    /// Eyelid blendshapes: l_eyelid.npy then r_eyelid.npy.
    #[arg(long, num_args = 2, value_names = ["L_EYELID", "R_EYELID"])]
    pub eyelids: Option<Vec<PathBuf>>,
}

impl SideArgs {
    /// The side files given.
    pub fn files(&self) -> Result<SideFiles, CliError> {
        let eyelids = match &self.eyelids {
            Some(v) if v.len() == 2 => Some((v[0].clone(), v[1].clone())),
            Some(_) => return Err(CliError::Invalid("--eyelids takes two files".into())),
            None => None,
        };
        Ok(SideFiles {
            masks: self.masks.clone(),
            uvs: self.uvs.clone(),
            eyelids,
        })
    }
}
