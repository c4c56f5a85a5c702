//! Attributes of the mesh at the pixels of a [`Raster`].

use super::{Raster, RasterError};

/// Per-vertex attributes (`C` values per vertex) interpolated at every covered pixel with the
/// raster's barycentric coordinates: `C` values per pixel, zeros where no face.
///
/// ```
/// use meshcore::raster::{interpolate_vertices, rasterize, Camera, RasterOptions};
/// let v = [[-1.0, -1.0, 5.0], [1.0, -1.0, 5.0], [0.0, 1.0, 5.0]];
/// let r = rasterize(&v, &[[0, 1, 2]], &Camera::pinhole(100.0, 100.0, 8.0, 8.0, 16, 16), &RasterOptions::default()).unwrap();
/// let z = interpolate_vertices(&r, &[[0, 1, 2]], &[5.0, 5.0, 5.0], 1).unwrap();
/// assert_eq!(z[8 * 16 + 8], 5.0);
/// ```
pub fn interpolate_vertices(
    raster: &Raster,
    faces: &[[u32; 3]],
    values: &[f64],
    channels: usize,
) -> Result<Vec<f64>, RasterError> {
    interpolate(raster, faces.len(), channels, |f, k| {
        let v = faces.get(f)?[k] as usize;
        values.get(v * channels..(v + 1) * channels)
    })
}

/// Per-corner attributes (`C` values per corner `3 f + k`, e.g. UVs, so seams stay sharp)
/// interpolated at every covered pixel: `C` values per pixel, zeros where no face.
pub fn interpolate_corners(
    raster: &Raster,
    n_faces: usize,
    values: &[f64],
    channels: usize,
) -> Result<Vec<f64>, RasterError> {
    interpolate(raster, n_faces, channels, |f, k| {
        let c = 3 * f + k;
        values.get(c * channels..(c + 1) * channels)
    })
}

fn interpolate<'a>(
    raster: &Raster,
    n_faces: usize,
    channels: usize,
    corner: impl Fn(usize, usize) -> Option<&'a [f64]> + Sync,
) -> Result<Vec<f64>, RasterError> {
    raster.check()?;
    // At most 2^31 values (16 GiB), refused rather than left to abort the process.
    let len = raster
        .face_id
        .len()
        .checked_mul(channels)
        .filter(|&n| n <= 1 << 31)
        .ok_or_else(|| {
            RasterError::Mismatch(format!("{channels} channels per pixel are too many"))
        })?;
    let mut out = vec![0.0; len];
    if channels == 0 {
        return Ok(out);
    }
    for (i, &id) in raster.face_id.iter().enumerate() {
        if id < 0 {
            continue;
        }
        let f = id as usize;
        let b = raster.barycentric[i];
        let dst = &mut out[i * channels..(i + 1) * channels];
        for (k, &bk) in b.iter().enumerate() {
            let src = corner(f, k).ok_or(RasterError::Attributes { face: f, n_faces })?;
            for (d, &x) in dst.iter_mut().zip(src) {
                *d += bk * x;
            }
        }
    }
    Ok(out)
}
