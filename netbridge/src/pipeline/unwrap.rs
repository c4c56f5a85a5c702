//! What `meshlam unwrap` runs: a photo baked into the UV atlas of a mesh or of a model posed by a
//! parameters file, seen by the photo's camera (the paper's U operator; OBJ convention: v up,
//! rows down; see [`meshcore::raster::unwrap`]), with the mask of the texels seen.

use super::scene::{load_textured, read_camera, TexturedMesh};
use super::Error;
use crate::image_io::{read_image, write_image, write_mask_png};
use crate::model_io::SideFiles;
use meshcore::raster::{rasterize, unwrap, Camera, Image, RasterOptions, TexelMap, UnwrapOptions};
use std::path::Path;
use std::time::Instant;

/// The largest atlas `--size` accepted.
const MAX_ATLAS: usize = 8192;

/// A photo, the raster of its camera and the texel map of an atlas: everything the unwrap reads.
pub struct UnwrapJob {
    mesh: TexturedMesh,
    camera: Camera,
    photo: Image,
    texels: TexelMap,
    raster: meshcore::raster::Raster,
    options: UnwrapOptions,
    /// Seconds of the raster and of the texel map.
    pub seconds: [f64; 2],
}

impl UnwrapJob {
    /// The unwrap of the prepared photo.
    pub fn unwrap(&self) -> Result<meshcore::raster::Unwrapped, Error> {
        unwrap(
            &self.mesh.positions,
            &self.mesh.faces,
            &self.texels,
            &self.camera,
            &self.raster,
            &self.photo,
            &self.options,
        )
        .map_err(Error::from)
    }
}

/// Reads and checks everything an unwrap of `image_path` into a `size x size` atlas reads: the
/// camera (its size must be the photo's), the photo, the mesh with its UVs, its raster and the
/// texel map.
#[allow(clippy::too_many_arguments)]
pub fn prepare_unwrap(
    input: &str,
    side: &SideFiles,
    params: Option<&Path>,
    camera_path: &Path,
    image_path: &Path,
    size: usize,
    options: UnwrapOptions,
) -> Result<UnwrapJob, Error> {
    if size == 0 || size > MAX_ATLAS {
        return Err(Error::Input(format!(
            "--size {size} not in 1..={MAX_ATLAS}"
        )));
    }
    if options.dilation > size {
        return Err(Error::Input(format!(
            "--dilation {} exceeds the atlas size {size}",
            options.dilation
        )));
    }
    let cam = read_camera(camera_path)?;
    let photo = read_image(image_path)?;
    if (photo.width, photo.height) != (cam.width, cam.height) {
        return Err(Error::Input(format!(
            "{} is {} x {}, the camera {} x {}",
            image_path.display(),
            photo.width,
            photo.height,
            cam.width,
            cam.height
        )));
    }
    let mesh = load_textured(input, side, params, true)?;
    let t = Instant::now();
    let raster = rasterize(
        &mesh.positions,
        &mesh.faces,
        &cam,
        &RasterOptions::default(),
    )?;
    let rasterize_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let texels = TexelMap::new(mesh.uvs(input)?, size, size)?;
    let map_seconds = t.elapsed().as_secs_f64();
    Ok(UnwrapJob {
        mesh,
        camera: cam,
        photo,
        texels,
        raster,
        options,
        seconds: [rasterize_seconds, map_seconds],
    })
}

/// Unwraps the photo `image` taken by `camera` into a `size x size` atlas of `input`'s UVs,
/// writes it to `out` (and the mask of the texels seen to `mask`) and returns the report
/// (`size`, `texels_on_faces`, `texels_seen`, the `seconds` of each step).
#[allow(clippy::too_many_arguments)]
pub fn unwrap_file(
    input: &str,
    side: &SideFiles,
    image: &Path,
    camera: &Path,
    params: Option<&Path>,
    size: usize,
    options: UnwrapOptions,
    out: &Path,
    mask: Option<&Path>,
) -> Result<UnwrapReport, Error> {
    let p = prepare_unwrap(input, side, params, camera, image, size, options)?;
    let t = Instant::now();
    let u = p.unwrap()?;
    let unwrap_seconds = t.elapsed().as_secs_f64();
    write_image(out, &u.texture)?;
    if let Some(m) = mask {
        write_mask_png(m, size, size, &u.seen)?;
    }
    Ok(UnwrapReport {
        size,
        texels_on_faces: u.texels_on_faces,
        texels_seen: u.texels_seen,
        seconds: UnwrapSeconds {
            rasterize: p.seconds[0],
            texel_map: p.seconds[1],
            unwrap: unwrap_seconds,
        },
    })
}

/// What `meshlam unwrap --json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct UnwrapReport {
    /// Width and height of the atlas.
    pub size: usize,
    /// Texels inside a face of the UV layout.
    pub texels_on_faces: usize,
    /// Of those, the texels the camera saw.
    pub texels_seen: usize,
    /// Seconds of each step.
    pub seconds: UnwrapSeconds,
}

/// The seconds of the raster, the texel map and the unwrap.
#[derive(Debug, Clone, serde::Serialize)]
#[allow(missing_docs)]
pub struct UnwrapSeconds {
    pub rasterize: f64,
    pub texel_map: f64,
    pub unwrap: f64,
}

#[cfg(test)]
mod tests {
    use super::super::render::render_file;
    use super::super::test_support::{front_camera, test_dir};
    use super::*;
    use crate::image_io::read_image;

    #[test]
    fn the_builtin_head_renders_and_a_photo_bakes_into_its_atlas() {
        let dir = test_dir("texture");
        let cam_path = front_camera(&dir, [48, 48], [96, 96]);
        let flat = dir.join("flat.png");
        render_file(
            "builtin",
            &SideFiles::default(),
            &cam_path,
            None,
            None,
            &flat,
        )
        .unwrap();
        let img = read_image(&flat).unwrap();
        assert_eq!((img.width, img.height, img.channels), (96, 96, 4));
        let covered = img.data.chunks(4).filter(|p| p[3] > 0.5).count();
        assert!(covered > 96 * 96 / 10, "{covered}");
        // Bake the flat render into the atlas, then render with that atlas: the covered pixels
        // come back close to the flat render's grey.
        let photo = dir.join("photo.png");
        let grey = Image {
            width: 96,
            height: 96,
            channels: 3,
            data: img
                .data
                .chunks(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect(),
        };
        crate::image_io::write_png(&photo, &grey).unwrap();
        let (tex, mask) = (dir.join("tex.png"), dir.join("mask.png"));
        let options = UnwrapOptions {
            depth_tolerance: 1e-3,
            dilation: 2,
            ..UnwrapOptions::default()
        };
        let report = unwrap_file(
            "builtin",
            &SideFiles::default(),
            &photo,
            &cam_path,
            None,
            256,
            options,
            &tex,
            Some(&mask),
        )
        .unwrap();
        assert_eq!(report.size, 256);
        let m = read_image(&mask).unwrap();
        let seen = m.data.iter().filter(|&&x| x > 0.5).count();
        assert!(seen > 1000, "{seen}");
        let back = dir.join("back.png");
        render_file(
            "builtin",
            &SideFiles::default(),
            &cam_path,
            Some(&tex),
            None,
            &back,
        )
        .unwrap();
        let b = read_image(&back).unwrap();
        let mut close = 0;
        for (p, q) in b.data.chunks(4).zip(img.data.chunks(4)) {
            if q[3] > 0.5 && (p[0] - q[0]).abs() < 0.1 {
                close += 1;
            }
        }
        assert!(close * 10 > covered * 8, "{close} of {covered}");
        // A photo of the wrong size, and a mesh without UVs, are refused with messages.
        let small = dir.join("small.png");
        crate::image_io::write_png(&small, &Image::new(8, 8, 3)).unwrap();
        let e = prepare_unwrap(
            "builtin",
            &SideFiles::default(),
            None,
            &cam_path,
            &small,
            64,
            UnwrapOptions::default(),
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("8 x 8"), "{e}");
        let obj = dir.join("plain.obj");
        std::fs::write(&obj, "v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n").unwrap();
        let e = prepare_unwrap(
            obj.to_str().unwrap(),
            &SideFiles::default(),
            None,
            &cam_path,
            &photo,
            64,
            UnwrapOptions::default(),
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("no texture coordinates"), "{e}");
        let e = prepare_unwrap(
            "builtin",
            &SideFiles::default(),
            None,
            &cam_path,
            &photo,
            100_000,
            UnwrapOptions::default(),
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("--size"), "{e}");
    }
}
