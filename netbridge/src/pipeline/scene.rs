//! What a camera sees: a mesh file (OBJ, with its `vt`) or a model (`builtin`, a FLAME `.pkl`, the
//! open layout) posed with the first parameter set of a parameters file, and the camera file.

use super::Error;
use crate::model_io::SideFiles;
use meshcore::raster::{Camera, Uvs};
use std::path::Path;

/// A mesh with its UV layout, if it has one.
pub(crate) struct TexturedMesh {
    /// The vertices.
    pub(crate) positions: Vec<[f64; 3]>,
    /// The triangles.
    pub(crate) faces: Vec<[u32; 3]>,
    /// The UV layout, if any.
    pub(crate) uv: Option<rig::model::UvLayout>,
}

impl TexturedMesh {
    /// The UV layout as the rasterizer takes it; an error naming `input` when there is none.
    pub(crate) fn uvs(&self, input: &str) -> Result<Uvs<'_>, Error> {
        let uv = self
            .uv
            .as_ref()
            .ok_or_else(|| Error::Input(format!("{input} has no texture coordinates (vt)")))?;
        Ok(Uvs {
            coords: &uv.coords,
            faces: &uv.faces,
        })
    }
}

/// Loads an OBJ (with its `vt` when every corner has one and `with_uv`) or a model posed with
/// the first parameter set of `params` (the rest pose without), and its UVs.
pub(crate) fn load_textured(
    input: &str,
    side: &SideFiles,
    params: Option<&Path>,
    with_uv: bool,
) -> Result<TexturedMesh, Error> {
    let is_obj = Path::new(input)
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if is_obj && !side.is_empty() {
        return Err(Error::Input(format!(
            "{input}: --masks, --uvs and --eyelids apply to a model, not to an OBJ mesh"
        )));
    }
    if !is_obj {
        let model = crate::model_io::load_model_with(input, side)?;
        let p = match params {
            Some(path) => super::pose::read_params(path)?
                .0
                .into_iter()
                .next()
                .unwrap_or_default(),
            None => rig::lbs::Params::default(),
        };
        let posed = rig::lbs::forward::<f64>(&model, &p)?;
        let uv = model.uvs().cloned();
        return Ok(TexturedMesh {
            positions: posed.vertices,
            faces: model.faces().to_vec(),
            uv: uv.filter(|_| with_uv),
        });
    }
    if params.is_some() {
        return Err(Error::Input(
            "--params needs a model, not a mesh file".into(),
        ));
    }
    let path = Path::new(input);
    let data = meshcore::import::read_obj(path)?;
    let faces = super::mesh_input::checked_faces(path, &data)?;
    let uv = match data.texcoord_faces.filter(|_| with_uv) {
        None => None,
        Some(tf) => {
            let n = data.texcoords.len();
            let mut out = Vec::with_capacity(tf.len());
            for (fi, t) in tf.iter().enumerate() {
                let mut c = [0u32; 3];
                for k in 0..3 {
                    c[k] = u32::try_from(t[k])
                        .ok()
                        .filter(|&i| (i as usize) < n)
                        .ok_or_else(|| {
                            Error::mesh_refused(format!(
                                "{input}: face {fi} refers to texture coordinate {} but there \
                                 are {n}",
                                t[k]
                            ))
                        })?;
                }
                out.push(c);
            }
            Some(rig::model::UvLayout {
                coords: data.texcoords,
                faces: out,
            })
        }
    };
    Ok(TexturedMesh {
        positions: data.positions,
        faces,
        uv,
    })
}

/// The triangles a `rasterize` input names: an OBJ's, or a model's posed template and faces.
pub fn input_triangles(
    input: &str,
    side: &SideFiles,
    params: Option<&Path>,
) -> Result<meshcore::generate::Triangles, Error> {
    let m = load_textured(input, side, params, false)?;
    Ok((m.positions, m.faces))
}

/// The camera file at `path` (JSON, or an npz / safetensors with the same keys).
pub fn read_camera(path: &Path) -> Result<Camera, Error> {
    Ok(crate::camera::read_camera(path)?)
}
