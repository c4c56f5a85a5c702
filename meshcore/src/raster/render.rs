//! Rendering a raster: the textured mesh (the paper's `I_rendered`, and previews) or flat
//! shading, pixel for pixel from the same [`Raster`] as [`super::unwrap`] uses.

use super::texture::rotate;
use super::{Camera, Image, Projection, Raster, RasterError, Uvs};
use crate::vector::{area_vector, dot};
use rayon::prelude::*;

/// How [`render`] colours a covered pixel.
#[derive(Debug, Clone, Copy)]
pub enum Shading<'a> {
    /// The texture's bilinear sample at the pixel's UV (interpolated per corner, so seams stay
    /// sharp); the texture's channels.
    Texture {
        /// The layout.
        uvs: Uvs<'a>,
        /// The atlas (OBJ convention, see [`super::TexelMap`]).
        texture: &'a Image,
    },
    /// One grey value per face, `|cos|` of the angle between its normal and the ray to its
    /// centroid (a head-light); one channel.
    Flat,
}

/// The image of `raster` (of the mesh `positions`, `faces` seen by `camera`) under `shading`;
/// pixels no face covers get `background` (one value per channel, or all zero when empty).
///
/// ```
/// use meshcore::raster::*;
/// // Centred on the optical axis, facing the camera.
/// let v = [[-1.0, -1.0, 2.0], [1.0, -1.0, 2.0], [0.0, 2.0, 2.0]];
/// let cam = Camera::pinhole(16.0, 16.0, 8.0, 8.0, 16, 16);
/// let r = rasterize(&v, &[[0, 1, 2]], &cam, &RasterOptions::default()).unwrap();
/// let img = render(&v, &[[0, 1, 2]], &cam, &r, Shading::Flat, &[]).unwrap();
/// assert!((img.pixel(8, 8)[0] - 1.0).abs() < 1e-6);
/// assert_eq!(img.pixel(15, 0)[0], 0.0);
/// ```
pub fn render(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    camera: &Camera,
    raster: &Raster,
    shading: Shading<'_>,
    background: &[f32],
) -> Result<Image, RasterError> {
    crate::arrays::check_arrays(positions, faces)?;
    raster.check()?;
    if (raster.width, raster.height) != (camera.width, camera.height) {
        return Err(RasterError::Mismatch(format!(
            "the raster is {} x {}, the camera {} x {}",
            raster.width, raster.height, camera.width, camera.height
        )));
    }
    raster.check_faces(faces.len())?;
    let channels = match shading {
        Shading::Texture { uvs, texture } => {
            uvs.check(faces.len())?;
            texture.check()?;
            texture.channels
        }
        Shading::Flat => 1,
    };
    if !background.is_empty() && background.len() != channels {
        return Err(RasterError::Mismatch(format!(
            "{} background values for {channels} channels",
            background.len()
        )));
    }
    let grey: Vec<f32> = match shading {
        Shading::Flat => faces
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                let n = rotate(&camera.rotation, area_vector([a, b, c]));
                let centroid = camera.to_camera([0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0));
                let ray = match camera.projection {
                    Projection::Perspective => centroid,
                    Projection::Orthographic => [0.0, 0.0, 1.0],
                };
                let cos = dot(n, ray) / (dot(n, n) * dot(ray, ray)).sqrt();
                if cos.is_finite() {
                    cos.abs() as f32
                } else {
                    0.0
                }
            })
            .collect(),
        Shading::Texture { .. } => Vec::new(),
    };
    let (w, h) = (raster.width, raster.height);
    let mut out = Image::new(w, h, channels);
    out.data
        .par_chunks_mut(w * channels)
        .enumerate()
        .for_each(|(row, dst)| {
            for col in 0..w {
                let i = row * w + col;
                let px = &mut dst[col * channels..(col + 1) * channels];
                let Ok(f) = usize::try_from(raster.face_id[i]) else {
                    if !background.is_empty() {
                        px.copy_from_slice(background);
                    }
                    continue;
                };
                match shading {
                    Shading::Flat => px[0] = grey[f],
                    Shading::Texture { uvs, texture } => {
                        let b = raster.barycentric[i];
                        let mut uv = [0.0; 2];
                        for (&bk, &ci) in b.iter().zip(&uvs.faces[f]) {
                            let c = uvs.coords[ci as usize];
                            uv[0] += bk * c[0];
                            uv[1] += bk * c[1];
                        }
                        let x = uv[0] * texture.width as f64;
                        let y = (1.0 - uv[1]) * texture.height as f64;
                        texture.bilinear_into(x, y, px);
                    }
                }
            }
        });
    Ok(out)
}
