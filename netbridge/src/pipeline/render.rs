//! What `meshlam render` runs: a mesh or a posed model (posed by a parameters file) seen by a camera,
//! textured through its UVs (a PNG or JPEG atlas) or flat-shaded (grey `|cos|` of each face's
//! normal to the view ray), written as an image: RGBA, alpha 0 where no face.

use super::scene::{load_textured, read_camera};
use super::Error;
use crate::image_io::{read_image, write_image};
use crate::model_io::SideFiles;
use meshcore::raster::{rasterize, render, Image, RasterOptions, Shading};
use std::path::Path;
use std::time::Instant;

/// Renders `input` seen by the camera file `camera`, textured by the atlas `texture` or
/// flat-shaded without, writes the image to `out` and returns the report (`width`, `height`,
/// `covered_pixels`, `shading`, `seconds`).
pub fn render_file(
    input: &str,
    side: &SideFiles,
    camera: &Path,
    texture: Option<&Path>,
    params: Option<&Path>,
    out: &Path,
) -> Result<RenderReport, Error> {
    let cam = read_camera(camera)?;
    let mesh = load_textured(input, side, params, texture.is_some())?;
    let texture = texture.map(read_image).transpose()?;
    let start = Instant::now();
    let raster = rasterize(
        &mesh.positions,
        &mesh.faces,
        &cam,
        &RasterOptions::default(),
    )?;
    let shading = match &texture {
        Some(t) => Shading::Texture {
            uvs: mesh.uvs(input)?,
            texture: t,
        },
        None => Shading::Flat,
    };
    let img = render(&mesh.positions, &mesh.faces, &cam, &raster, shading, &[])?;
    let seconds = start.elapsed().as_secs_f64();
    let covered: Vec<bool> = raster.face_id.iter().map(|&f| f >= 0).collect();
    write_image(out, &rgba(&img, &covered))?;
    Ok(RenderReport {
        width: img.width,
        height: img.height,
        covered_pixels: raster.covered(),
        shading: if texture.is_some() { "texture" } else { "flat" },
        seconds,
    })
}

/// What `meshlam render --json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RenderReport {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Pixels with a face.
    pub covered_pixels: usize,
    /// `texture` or `flat`.
    pub shading: &'static str,
    /// Seconds of the rasterization and the shading.
    pub seconds: f64,
}

/// An image of 1 to 4 channels as RGBA, alpha multiplied by `covered`.
fn rgba(img: &Image, covered: &[bool]) -> Image {
    let ch = img.channels;
    let mut data = Vec::with_capacity(img.width * img.height * 4);
    for (px, &on) in img.data.chunks(ch.max(1)).zip(covered) {
        let (rgb, a) = match ch {
            1 => ([px[0]; 3], 1.0),
            2 => ([px[0]; 3], px[1]),
            3 => ([px[0], px[1], px[2]], 1.0),
            _ => ([px[0], px[1], px[2]], px[3]),
        };
        data.extend(rgb);
        data.push(if on { a } else { 0.0 });
    }
    Image {
        width: img.width,
        height: img.height,
        channels: 4,
        data,
    }
}
