//! `meshlam rasterize MESH|MODEL --camera CAM.json [--params P.npz] [--cull-back-faces]
//! --out RAST.npz [--json]`: the raw raster buffers of a mesh (OBJ) or of a posed model
//! (`builtin`, a FLAME `.pkl`, the open layout; posed with the first parameter set of
//! `--params`, the rest pose without) seen by a camera ([`crate::camera`]).
//!
//! RAST.npz holds `face_id` (H x W int32, -1 where no face), `barycentric` (H x W x 3 float64,
//! the weights of the face's three corners in the order of `faces`), `depth` (H x W float64,
//! camera z, inf where no face) and `faces` (F x 3 int64); pixel `(row, col)` has its centre at
//! `(col + 0.5, row + 0.5)`. See [`meshcore::raster`] for the fill rule and clipping.

use super::bench::{time_op, BenchReport};
use super::CliError;
use crate::tensor::{write_npz, Array, Compression, Tensors};
use meshcore::raster::{rasterize, rasterize_into, Camera, Raster, RasterError, RasterOptions};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `meshlam rasterize`.
#[derive(Debug, clap::Args)]
pub struct RasterizeArgs {
    /// A mesh (OBJ), or a model: `builtin`, a FLAME `.pkl`, an open-layout `.npz` / `.safetensors`.
    input: String,
    /// The camera (JSON, or an npz / safetensors with the same keys).
    #[arg(long)]
    camera: PathBuf,
    /// Model parameters (as for `meshlam pose`; the first set is used).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Skip faces seen from behind.
    #[arg(long)]
    cull_back_faces: bool,
    /// The buffers to write (.npz).
    #[arg(long)]
    out: PathBuf,
    /// Print one JSON report instead of text.
    #[arg(long)]
    json: bool,
}

/// The triangles a `rasterize` input names: an OBJ's, or a model's posed template and faces.
pub(crate) fn input_triangles(
    input: &str,
    params: Option<&Path>,
) -> Result<meshcore::generate::Triangles, CliError> {
    let m = super::texture::load_textured(input, params, false)?;
    Ok((m.positions, m.faces))
}

/// The buffers as the npz layout of the module docs.
pub fn raster_npz(r: &Raster, faces: &[[u32; 3]], name: &str) -> Result<Tensors, CliError> {
    let (h, w) = (r.height, r.width);
    let mut z = Tensors::new(name);
    let e = |e| CliError::other(e);
    z.insert(
        "face_id",
        Array::from_vec(&[h, w], r.face_id.clone()).map_err(e)?,
    );
    z.insert(
        "barycentric",
        Array::from_vec(
            &[h, w, 3],
            r.barycentric.iter().flatten().copied().collect(),
        )
        .map_err(e)?,
    );
    z.insert(
        "depth",
        Array::from_vec(&[h, w], r.depth.clone()).map_err(e)?,
    );
    z.insert(
        "faces",
        Array::from_vec(
            &[faces.len(), 3],
            faces.iter().flatten().map(|&i| i64::from(i)).collect(),
        )
        .map_err(e)?,
    );
    Ok(z)
}

/// The camera file at `path`, its errors as [`CliError::Invalid`].
pub(crate) fn camera(path: &Path) -> Result<Camera, CliError> {
    crate::camera::read_camera(path).map_err(|e| CliError::Invalid(e.to_string()))
}

/// Runs `meshlam rasterize`.
pub fn run(args: RasterizeArgs) -> Result<(), CliError> {
    let cam = camera(&args.camera)?;
    let (v, f) = input_triangles(&args.input, args.params.as_deref())?;
    let options = RasterOptions {
        cull_back_faces: args.cull_back_faces,
    };
    let start = Instant::now();
    let r = rasterize(&v, &f, &cam, &options).map_err(|e| CliError::Invalid(e.to_string()))?;
    let seconds = start.elapsed().as_secs_f64();
    let name = args.out.display().to_string();
    write_npz(&args.out, &raster_npz(&r, &f, &name)?, Compression::Stored)
        .map_err(|e| CliError::Invalid(e.to_string()))?;
    let report = json!({
        "width": r.width,
        "height": r.height,
        "faces": f.len(),
        "covered_pixels": r.covered(),
        "seconds": seconds,
    });
    if args.json {
        crate::cli::out!("{report}")?;
    } else {
        crate::cli::out!(
            "{} -> {name}: {} x {}, {} pixels covered ({:.4} s)",
            args.input,
            r.width,
            r.height,
            r.covered(),
            seconds
        )?;
    }
    Ok(())
}

/// Arguments of `meshlam bench rasterize`.
#[derive(Debug, clap::Args)]
pub struct BenchRasterizeArgs {
    /// A mesh (OBJ) or a model, as for `meshlam rasterize`.
    input: String,
    /// The camera file.
    #[arg(long)]
    camera: PathBuf,
    /// Timed repetitions.
    #[arg(long, default_value_t = 20)]
    repeat: usize,
    /// Rasterize into the same buffers each time (`rasterize_into`, as a loop over frames
    /// does) instead of allocating new ones.
    #[arg(long)]
    reuse: bool,
}

/// Runs `meshlam bench rasterize`: times [`rasterize`] (or `rasterize_into` with `--reuse`);
/// loading happens once, before.
pub fn bench_rasterize(args: BenchRasterizeArgs) -> Result<BenchReport, CliError> {
    let cam = camera(&args.camera)?;
    let (v, f) = input_triangles(&args.input, None)?;
    let options = RasterOptions::default();
    let invalid = |e: RasterError| CliError::Invalid(e.to_string());
    if args.reuse {
        let mut raster = Raster::default();
        time_op("rasterize_into", args.repeat, || {
            rasterize_into(&v, &f, &cam, &options, &mut raster).map_err(invalid)
        })
    } else {
        time_op("rasterize", args.repeat, || {
            rasterize(&v, &f, &cam, &options).map_err(invalid)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::test_support::{front_camera, test_dir};
    use crate::tensor::read_npz;

    #[test]
    fn the_builtin_head_seen_from_the_front_writes_the_documented_buffers() {
        let dir = test_dir("raster");
        let cam_path = front_camera(&dir, [64, 64], [128, 96]);
        let out = dir.join("r.npz");
        run(RasterizeArgs {
            input: "builtin".into(),
            camera: cam_path.clone(),
            params: None,
            cull_back_faces: false,
            out: out.clone(),
            json: true,
        })
        .unwrap();
        let z = read_npz(&out).unwrap();
        let ids = z.require("face_id").unwrap();
        assert_eq!(ids.shape(), &[96, 128]);
        assert_eq!(z.require("barycentric").unwrap().shape(), &[96, 128, 3]);
        assert_eq!(z.require("depth").unwrap().shape(), &[96, 128]);
        let ids = ids.to_vec::<i32>().unwrap();
        let covered = ids.iter().filter(|&&i| i >= 0).count();
        assert!(covered > 96 * 128 / 10, "{covered}");
        let depth = z.require("depth").unwrap().to_vec::<f64>().unwrap();
        for (i, &id) in ids.iter().enumerate() {
            assert_eq!(id < 0, depth[i] == f64::INFINITY);
        }
        // The same camera from an npz with the same keys.
        let mut t = crate::tensor::Tensors::new("cam.npz");
        for (k, v) in [
            ("fx", 300.0),
            ("fy", 300.0),
            ("cx", 64.0),
            ("cy", 64.0),
            ("width", 128.0),
            ("height", 96.0),
        ] {
            t.insert(k, Array::scalar(v));
        }
        t.insert(
            "R",
            Array::from_vec(&[3, 3], vec![1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0]).unwrap(),
        );
        t.insert("t", Array::from_vec(&[3], vec![0.0, 0.0, 0.6]).unwrap());
        let npz = dir.join("cam.npz");
        write_npz(&npz, &t, Compression::Stored).unwrap();
        assert_eq!(camera(&npz).unwrap(), camera(&cam_path).unwrap());
        // A mesh with --params is refused with a message.
        let e = input_triangles("m.obj", Some(Path::new("p.npz"))).unwrap_err();
        assert!(e.to_string().contains("--params"), "{e}");
    }
}
