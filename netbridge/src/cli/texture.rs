//! `meshlam render` and `meshlam unwrap`: a mesh (OBJ with `vt`) or a posed model (`builtin`, a
//! FLAME `.pkl`, the open layout, e.g. the rig `meshlam demo --rig` writes) seen by a camera
//! ([`crate::camera`]), rendered to a PNG, or a photo baked into its UV atlas.
//!
//! - `meshlam render MESH|MODEL --camera CAM.json [--texture T.png|T.jpg] [--params P.npz]
//!   --out IMG.png [--json]`: with `--texture`, the textured mesh; without, flat shading (grey
//!   `|cos|` of each face's normal to the view ray). RGBA, alpha 0 where no face.
//! - `meshlam unwrap MESH|MODEL --image I.png|I.jpg --camera CAM.json [--params P.npz]
//!   [--size 1024] [--dilation 2] [--depth-tolerance 1e-3] --out TEX.png [--mask MASK.png]
//!   [--json]`: the photo unwrapped into a `size x size` atlas (OBJ convention: v up, rows
//!   down; see [`meshcore::raster::unwrap`]); `--mask` writes 255 on the texels seen, 0
//!   elsewhere. The JSON gives the texels on faces and seen and the time of each step.

use super::bench::{time_op, BenchReport};
use super::CliError;
use crate::image_io::{read_image, write_image, write_mask_png};
use meshcore::raster::{
    rasterize, render, unwrap, Camera, Image, RasterOptions, Shading, TexelMap, UnwrapOptions, Uvs,
};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The largest atlas `--size` accepted.
const MAX_ATLAS: usize = 8192;

/// A mesh with its UV layout, if it has one.
pub(crate) struct TexturedMesh {
    pub positions: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
    pub uv: Option<rig::model::UvLayout>,
}

impl TexturedMesh {
    fn uvs(&self, input: &str) -> Result<Uvs<'_>, CliError> {
        let uv = self
            .uv
            .as_ref()
            .ok_or_else(|| CliError::Invalid(format!("{input} has no texture coordinates (vt)")))?;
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
    params: Option<&Path>,
    with_uv: bool,
) -> Result<TexturedMesh, CliError> {
    let is_obj = Path::new(input)
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if !is_obj {
        let model = crate::model_io::load_model(input).map_err(CliError::other)?;
        let p = match params {
            Some(path) => super::pose::read_params(path)?
                .0
                .into_iter()
                .next()
                .unwrap_or_default(),
            None => rig::lbs::Params::default(),
        };
        let posed = rig::lbs::forward::<f64>(&model, &p).map_err(CliError::other)?;
        let uv = model.uvs().cloned();
        return Ok(TexturedMesh {
            positions: posed.vertices,
            faces: model.faces().to_vec(),
            uv: uv.filter(|_| with_uv),
        });
    }
    if params.is_some() {
        return Err(CliError::Invalid(
            "--params needs a model, not a mesh file".into(),
        ));
    }
    let path = Path::new(input);
    let data = meshcore::import::read_obj(path).map_err(CliError::other)?;
    let faces = super::operator::checked_faces(path, &data)?;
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
                            CliError::Invalid(format!(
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

use super::rasterize::camera;

fn image(path: &Path) -> Result<Image, CliError> {
    read_image(path).map_err(|e| CliError::Invalid(e.to_string()))
}

fn invalid(e: impl std::fmt::Display) -> CliError {
    CliError::Invalid(e.to_string())
}

/// Arguments of `meshlam render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// A mesh (OBJ, with `vt` for a texture), or a model: `builtin`, a FLAME `.pkl`, an
    /// open-layout `.npz` / `.safetensors`.
    input: String,
    /// The camera (JSON, or an npz / safetensors with the same keys).
    #[arg(long)]
    camera: PathBuf,
    /// The texture atlas (PNG or JPEG); flat shading without.
    #[arg(long)]
    texture: Option<PathBuf>,
    /// Model parameters (as for `meshlam pose`; the first set is used).
    #[arg(long)]
    params: Option<PathBuf>,
    /// The image to write: .png (RGBA, transparent where no face) or .jpg (RGB).
    #[arg(long)]
    out: PathBuf,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `meshlam render`.
pub fn run_render(args: RenderArgs) -> Result<(), CliError> {
    let cam = camera(&args.camera)?;
    let mesh = load_textured(&args.input, args.params.as_deref(), args.texture.is_some())?;
    let texture = args.texture.as_deref().map(image).transpose()?;
    let start = Instant::now();
    let raster = rasterize(
        &mesh.positions,
        &mesh.faces,
        &cam,
        &RasterOptions::default(),
    )
    .map_err(invalid)?;
    let shading = match &texture {
        Some(t) => Shading::Texture {
            uvs: mesh.uvs(&args.input)?,
            texture: t,
        },
        None => Shading::Flat,
    };
    let img = render(&mesh.positions, &mesh.faces, &cam, &raster, shading, &[]).map_err(invalid)?;
    let seconds = start.elapsed().as_secs_f64();
    let covered: Vec<bool> = raster.face_id.iter().map(|&f| f >= 0).collect();
    write_image(&args.out, &rgba(&img, &covered)).map_err(invalid)?;
    let report = json!({
        "width": img.width,
        "height": img.height,
        "covered_pixels": raster.covered(),
        "shading": if texture.is_some() { "texture" } else { "flat" },
        "seconds": seconds,
    });
    if args.json {
        crate::cli::out!("{report}")?;
    } else {
        crate::cli::out!(
            "{} -> {}: {} x {}, {} pixels covered ({:.4} s)",
            args.input,
            args.out.display(),
            img.width,
            img.height,
            raster.covered(),
            seconds
        )?;
    }
    Ok(())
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

/// Arguments of `meshlam unwrap`.
#[derive(Debug, clap::Args)]
pub struct UnwrapArgs {
    /// A mesh (OBJ with `vt`), or a model with UVs: `builtin`, a FLAME `.pkl`, an open-layout
    /// `.npz` / `.safetensors`.
    input: String,
    /// The photo (PNG or JPEG), taken by `--camera`.
    #[arg(long)]
    image: PathBuf,
    /// The camera (JSON, or an npz / safetensors with the same keys); its size must be the
    /// photo's.
    #[arg(long)]
    camera: PathBuf,
    /// Model parameters (as for `meshlam pose`; the first set is used).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Width and height of the atlas, texels.
    #[arg(long, default_value_t = 1024)]
    size: usize,
    /// Passes of dilation around the texels seen.
    #[arg(long, default_value_t = 2)]
    dilation: usize,
    /// Visibility tolerance, a fraction of the depth (see `meshcore::raster::UnwrapOptions`).
    #[arg(long, default_value_t = 1e-3)]
    depth_tolerance: f64,
    /// The atlas to write: .png (the photo's channels) or .jpg.
    #[arg(long)]
    out: PathBuf,
    /// Also write the mask of the texels seen (.png, 255 seen, 0 elsewhere).
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

struct Prepared {
    mesh: TexturedMesh,
    camera: Camera,
    photo: Image,
    texels: TexelMap,
    raster: meshcore::raster::Raster,
    options: UnwrapOptions,
    seconds: [f64; 2],
}

impl Prepared {
    /// The unwrap of the prepared photo.
    fn unwrap(&self) -> Result<meshcore::raster::Unwrapped, CliError> {
        unwrap(
            &self.mesh.positions,
            &self.mesh.faces,
            &self.texels,
            &self.camera,
            &self.raster,
            &self.photo,
            &self.options,
        )
        .map_err(invalid)
    }
}

fn prepare(
    input: &str,
    params: Option<&Path>,
    camera_path: &Path,
    image_path: &Path,
    size: usize,
    options: UnwrapOptions,
) -> Result<Prepared, CliError> {
    if size == 0 || size > MAX_ATLAS {
        return Err(CliError::Invalid(format!(
            "--size {size} not in 1..={MAX_ATLAS}"
        )));
    }
    if options.dilation > size {
        return Err(CliError::Invalid(format!(
            "--dilation {} exceeds the atlas size {size}",
            options.dilation
        )));
    }
    let cam = camera(camera_path)?;
    let photo = image(image_path)?;
    if (photo.width, photo.height) != (cam.width, cam.height) {
        return Err(CliError::Invalid(format!(
            "{} is {} x {}, the camera {} x {}",
            image_path.display(),
            photo.width,
            photo.height,
            cam.width,
            cam.height
        )));
    }
    let mesh = load_textured(input, params, true)?;
    let t = Instant::now();
    let raster = rasterize(
        &mesh.positions,
        &mesh.faces,
        &cam,
        &RasterOptions::default(),
    )
    .map_err(invalid)?;
    let rasterize_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let texels = TexelMap::new(mesh.uvs(input)?, size, size).map_err(invalid)?;
    let map_seconds = t.elapsed().as_secs_f64();
    Ok(Prepared {
        mesh,
        camera: cam,
        photo,
        texels,
        raster,
        options,
        seconds: [rasterize_seconds, map_seconds],
    })
}

/// Runs `meshlam unwrap`.
pub fn run_unwrap(args: UnwrapArgs) -> Result<(), CliError> {
    let options = UnwrapOptions {
        depth_tolerance: args.depth_tolerance,
        dilation: args.dilation,
        ..UnwrapOptions::default()
    };
    let p = prepare(
        &args.input,
        args.params.as_deref(),
        &args.camera,
        &args.image,
        args.size,
        options,
    )?;
    let t = Instant::now();
    let u = p.unwrap()?;
    let unwrap_seconds = t.elapsed().as_secs_f64();
    write_image(&args.out, &u.texture).map_err(invalid)?;
    if let Some(m) = &args.mask {
        write_mask_png(m, args.size, args.size, &u.seen).map_err(invalid)?;
    }
    let report = json!({
        "size": args.size,
        "texels_on_faces": u.texels_on_faces,
        "texels_seen": u.texels_seen,
        "seconds": {
            "rasterize": p.seconds[0],
            "texel_map": p.seconds[1],
            "unwrap": unwrap_seconds,
        },
    });
    if args.json {
        crate::cli::out!("{report}")?;
    } else {
        crate::cli::out!(
            "{} -> {}: {} of {} texels on faces seen ({:.4} s)",
            args.input,
            args.out.display(),
            u.texels_seen,
            u.texels_on_faces,
            unwrap_seconds
        )?;
    }
    Ok(())
}

/// Arguments of `meshlam bench unwrap`.
#[derive(Debug, clap::Args)]
pub struct BenchUnwrapArgs {
    /// A mesh (OBJ with `vt`) or a model, as for `meshlam unwrap`.
    input: String,
    /// The photo.
    #[arg(long)]
    image: PathBuf,
    /// The camera file.
    #[arg(long)]
    camera: PathBuf,
    /// Width and height of the atlas.
    #[arg(long, default_value_t = 1024)]
    size: usize,
    /// Timed repetitions.
    #[arg(long, default_value_t = 20)]
    repeat: usize,
}

/// Runs `meshlam bench unwrap`: times [`unwrap`]; loading, the raster and the texel map happen
/// once, before (a training loop keeps the texel map of its UV layout).
pub fn bench_unwrap(args: BenchUnwrapArgs) -> Result<BenchReport, CliError> {
    let p = prepare(
        &args.input,
        None,
        &args.camera,
        &args.image,
        args.size,
        UnwrapOptions::default(),
    )?;
    time_op("unwrap", args.repeat, || p.unwrap())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::test_support::{front_camera, test_dir};

    #[test]
    fn the_builtin_head_renders_and_a_photo_bakes_into_its_atlas() {
        let dir = test_dir("texture");
        let cam_path = front_camera(&dir, [48, 48], [96, 96]);
        let flat = dir.join("flat.png");
        run_render(RenderArgs {
            input: "builtin".into(),
            camera: cam_path.clone(),
            texture: None,
            params: None,
            out: flat.clone(),
            json: true,
        })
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
        run_unwrap(UnwrapArgs {
            input: "builtin".into(),
            image: photo.clone(),
            camera: cam_path.clone(),
            params: None,
            size: 256,
            dilation: 2,
            depth_tolerance: 1e-3,
            out: tex.clone(),
            mask: Some(mask.clone()),
            json: true,
        })
        .unwrap();
        let m = read_image(&mask).unwrap();
        let seen = m.data.iter().filter(|&&x| x > 0.5).count();
        assert!(seen > 1000, "{seen}");
        let back = dir.join("back.png");
        run_render(RenderArgs {
            input: "builtin".into(),
            camera: cam_path.clone(),
            texture: Some(tex),
            params: None,
            out: back.clone(),
            json: false,
        })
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
        let e = prepare(
            "builtin",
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
        let e = prepare(
            obj.to_str().unwrap(),
            None,
            &cam_path,
            &photo,
            64,
            UnwrapOptions::default(),
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("no texture coordinates"), "{e}");
        let e = prepare(
            "builtin",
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
