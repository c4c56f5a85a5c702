//! `meshlam convert-model MODEL OUT.npz|OUT.safetensors [--masks M.pkl] [--uvs T.npz]
//! [--eyelids L.npy R.npy]`: writes a model (`builtin`, a FLAME pickle or the open layout) in the
//! open layout of [`netbridge::model_io`], which numpy and FLAME code read directly (as an npz, or
//! as a safetensors file with the same keys).

use crate::output::CliError;
use netbridge::model_io::{load_model_with, write_model_file, SideFiles};
use netbridge::pipeline;
use std::path::PathBuf;

/// Arguments of `meshlam convert-model`.
#[derive(Debug, clap::Args)]
pub struct ConvertModelArgs {
    /// `builtin`, a FLAME .pkl or an open-layout .npz / .safetensors.
    pub model: String,
    /// The .npz (or .safetensors) to write.
    pub out: PathBuf,
    /// FLAME_masks.pkl: named vertex regions.
    #[arg(long)]
    pub masks: Option<PathBuf>,
    /// FLAME_texture.npz: per-corner UVs (`vt`, `ft`); `--texture` is the same option.
    #[arg(long, alias = "texture", value_name = "FLAME_texture.npz")]
    pub uvs: Option<PathBuf>,
    /// Eyelid blendshapes: l_eyelid.npy then r_eyelid.npy.
    #[arg(long, num_args = 2, value_names = ["L_EYELID", "R_EYELID"])]
    pub eyelids: Option<Vec<PathBuf>>,
}

/// Runs the subcommand: loads, adds the side files, writes, prints a one-line summary.
pub fn run(args: ConvertModelArgs) -> Result<(), CliError> {
    let eyelids = match args.eyelids {
        Some(v) if v.len() == 2 => Some((v[0].clone(), v[1].clone())),
        Some(_) => return Err(CliError::Invalid("--eyelids takes two files".into())),
        None => None,
    };
    let side = SideFiles {
        masks: args.masks,
        uvs: args.uvs,
        eyelids,
    };
    let model = load_model_with(&args.model, &side).map_err(pipeline::Error::from)?;
    write_model_file(&args.out, &model).map_err(pipeline::Error::from)?;
    out!(
        "wrote {}: {} vertices, {} faces, {} shape + {} expression components, {} joints, {} regions{}{}",
        args.out.display(),
        model.n_vertices(),
        model.faces().len(),
        model.n_shape(),
        model.n_expression(),
        model.n_joints(),
        model.regions().len(),
        if model.uvs().is_some() { ", UVs" } else { "" },
        if model.eyelids().is_some() {
            ", eyelids"
        } else {
            ""
        },
    )?;
    Ok(())
}
