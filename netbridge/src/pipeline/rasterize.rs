//! What `meshlam rasterize` runs: the raw raster buffers of a mesh (OBJ) or of a posed model
//! (`builtin`, a FLAME `.pkl`, the open layout; posed with the first parameter set of
//! `--params`, the rest pose without) seen by a camera ([`crate::camera`]).
//!
//! RAST.npz holds `face_id` (H x W int32, -1 where no face), `barycentric` (H x W x 3 float64,
//! the weights of the face's three corners in the order of `faces`), `depth` (H x W float64,
//! camera z, inf where no face) and `faces` (F x 3 int64); pixel `(row, col)` has its centre at
//! `(col + 0.5, row + 0.5)`. See [`meshcore::raster`] for the fill rule and clipping.

use super::scene::{input_triangles, read_camera};
use super::Error;
use crate::model_io::SideFiles;
use crate::tensor::{write_npz, Array, Compression, Tensors};
use meshcore::raster::{rasterize, Raster, RasterOptions};
use std::path::Path;
use std::time::Instant;

/// The buffers as the npz layout of the module docs.
pub(crate) fn raster_npz(r: &Raster, faces: &[[u32; 3]], name: &str) -> Result<Tensors, Error> {
    let (h, w) = (r.height, r.width);
    let mut z = Tensors::new(name);
    let e = Error::from;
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

/// Rasterizes `input` (an OBJ, or a model posed by `params`) seen by the camera file `camera`, writes the buffers
/// to `out` and returns the report (`width`, `height`, `faces`, `covered_pixels`, `seconds`).
pub fn rasterize_file(
    input: &str,
    side: &SideFiles,
    camera: &Path,
    params: Option<&Path>,
    options: &RasterOptions,
    out: &Path,
) -> Result<RasterizeReport, Error> {
    let cam = read_camera(camera)?;
    let (v, f) = input_triangles(input, side, params)?;
    let start = Instant::now();
    let r = rasterize(&v, &f, &cam, options)?;
    let seconds = start.elapsed().as_secs_f64();
    let name = out.display().to_string();
    write_npz(out, &raster_npz(&r, &f, &name)?, Compression::Stored)?;
    Ok(RasterizeReport {
        width: r.width,
        height: r.height,
        faces: f.len(),
        covered_pixels: r.covered(),
        seconds,
    })
}

/// What `meshlam rasterize --json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RasterizeReport {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Faces rasterized.
    pub faces: usize,
    /// Pixels with a face.
    pub covered_pixels: usize,
    /// Seconds of the rasterization.
    pub seconds: f64,
}

#[cfg(test)]
mod tests {
    use super::super::scene::input_triangles;
    use super::super::test_support::{front_camera, test_dir};
    use super::*;
    use crate::tensor::read_npz;

    #[test]
    fn the_builtin_head_seen_from_the_front_writes_the_documented_buffers() {
        let dir = test_dir("raster");
        let cam_path = front_camera(&dir, [64, 64], [128, 96]);
        let out = dir.join("r.npz");
        let report = rasterize_file(
            "builtin",
            &SideFiles::default(),
            &cam_path,
            None,
            &RasterOptions::default(),
            &out,
        )
        .unwrap();
        assert_eq!(report.width, 128);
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
        assert_eq!(read_camera(&npz).unwrap(), read_camera(&cam_path).unwrap());
        // A mesh with --params is refused with a message.
        let e =
            input_triangles("m.obj", &SideFiles::default(), Some(Path::new("p.npz"))).unwrap_err();
        assert!(e.to_string().contains("--params"), "{e}");
    }
}
