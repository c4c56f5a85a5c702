//! Rasterization (the paper's R operator) on the CPU: per pixel, the face seen, its
//! perspective-correct barycentric coordinates and the camera depth, as nvdiffrast's
//! `rasterize` returns them.
//!
//! Conventions: [`Camera`] is a pinhole (or orthographic) camera in the OpenCV convention
//! (x right, y down, z forward; world to camera `x_c = R x + t`); pixel `(row, col)` has its
//! centre at `(col + 0.5, row + 0.5)`. Coverage follows the top-left fill rule on vertex
//! positions snapped to 1/256 pixel, with exact integer edge functions, so a pixel centre on an
//! edge shared by two faces belongs to exactly one of them and none is missed. Triangles are
//! clipped against the near plane; back faces (clockwise on screen) can be culled. The nearest
//! face wins (by `1/z`, or `-z` for an orthographic camera, interpolated in screen space); equal
//! depths go to the lower face id. Faces are set up in parallel; bands of 16 rows then keep, per
//! pixel, the nearest of the triangles reaching them (visited in face order), and the depth and
//! barycentric coordinates are computed for that winner only. The result does not depend on
//! the thread count. [`rasterize_into`] reuses the buffers of an earlier raster.
//!
//! ```
//! use meshcore::raster::{rasterize, Camera, RasterOptions};
//! let v = [[-1.0, -1.0, 5.0], [1.0, -1.0, 5.0], [0.0, 1.0, 5.0]];
//! let cam = Camera::pinhole(100.0, 100.0, 32.0, 32.0, 64, 64);
//! let r = rasterize(&v, &[[0, 1, 2]], &cam, &RasterOptions::default()).unwrap();
//! let centre = r.pixel(32, 32);
//! assert_eq!(centre.face, Some(0));
//! assert!((centre.depth - 5.0).abs() < 1e-12);
//! ```

mod band;
mod camera;
mod image;
mod interpolate;
mod render;
mod texture;
mod triangle;

pub use camera::{Camera, Projection};
pub use image::Image;
pub use interpolate::{interpolate_corners, interpolate_vertices};
use rayon::prelude::*;
pub use render::{render, Shading};
pub use texture::{sample_uv, unwrap, TexelMap, UnwrapOptions, Unwrapped, Uvs};
use triangle::{TriangleSet, Triangles};

/// The most pixels a raster may have (8192 x 8192).
pub const MAX_PIXELS: usize = 1 << 26;

/// Options of [`rasterize`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RasterOptions {
    /// Skip faces that are clockwise on screen (seen from behind).
    pub cull_back_faces: bool,
}

/// Why rasterization could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RasterError {
    /// A camera parameter is not usable.
    #[error("camera: {0}")]
    Camera(String),
    /// The arrays fail the [raw-array checks](crate::arrays): too many elements, a
    /// coordinate outside the supported range, or a face index that names no vertex.
    #[error(transparent)]
    Array(#[from] crate::arrays::ArrayError),
    /// An image is not usable (sizes, non-finite values).
    #[error("image: {0}")]
    Image(String),
    /// The UV faces do not match the faces.
    #[error("{uv_faces} UV faces for {faces} faces")]
    UvFaceCount {
        /// UV faces given.
        uv_faces: usize,
        /// Faces given.
        faces: usize,
    },
    /// A UV face refers to a coordinate that does not exist.
    #[error("UV face {face} refers to coordinate {index}, but there are only {n_coords}")]
    UvIndex {
        /// The face.
        face: usize,
        /// The index.
        index: u32,
        /// Coordinates given.
        n_coords: usize,
    },
    /// A texture coordinate is not finite.
    #[error("texture coordinate {0} is not finite")]
    UvNonFinite(usize),
    /// Buffers that must describe the same image, or the same mesh, do not.
    #[error("{0}")]
    Mismatch(String),
    /// The attributes to interpolate do not cover a face the raster shows.
    #[error("the attributes do not cover face {face} (the mesh has {n_faces} faces)")]
    Attributes {
        /// The face.
        face: usize,
        /// Faces of the mesh.
        n_faces: usize,
    },
}

/// One pixel of a [`Raster`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pixel {
    /// The face seen, if any.
    pub face: Option<u32>,
    /// Perspective-correct barycentric coordinates in the face's corner order (zero if none).
    pub barycentric: [f64; 3],
    /// Camera depth (z), infinite if no face.
    pub depth: f64,
}

/// The buffers of [`rasterize`], row-major (`row * width + col`); the default is an empty
/// raster to rasterize into.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Raster {
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Face id per pixel, -1 where no face.
    pub face_id: Vec<i32>,
    /// Barycentric coordinates per pixel.
    pub barycentric: Vec<[f64; 3]>,
    /// Depth per pixel.
    pub depth: Vec<f64>,
}

impl Raster {
    /// The pixel at `(row, col)`.
    pub fn pixel(&self, row: usize, col: usize) -> Pixel {
        let i = row * self.width + col;
        Pixel {
            face: u32::try_from(self.face_id[i]).ok(),
            barycentric: self.barycentric[i],
            depth: self.depth[i],
        }
    }

    /// Gives the buffers `width x height` pixels, keeping them when they have that size (their
    /// contents are then stale until written).
    fn resize(&mut self, width: usize, height: usize) {
        let n = width * height;
        (self.width, self.height) = (width, height);
        // New buffers are filled in parallel (a serial zeroing of 9 MiB costs as much as a
        // third of a 512 x 512 raster); every value is overwritten afterwards.
        fn fresh<T: Copy + Send + Sync>(v: &mut Vec<T>, n: usize, x: T) {
            if v.len() != n {
                *v = Vec::with_capacity(n);
                v.par_extend(rayon::iter::repeat_n(x, n));
            }
        }
        fresh(&mut self.face_id, n, 0);
        fresh(&mut self.barycentric, n, [0.0; 3]);
        fresh(&mut self.depth, n, 0.0);
    }

    /// Checks that the buffers have `width * height` entries each (the fields are public).
    pub(crate) fn check(&self) -> Result<(), RasterError> {
        let n = self.width.checked_mul(self.height);
        let lens = [self.face_id.len(), self.barycentric.len(), self.depth.len()];
        if lens.iter().any(|&l| Some(l) != n) {
            return Err(RasterError::Mismatch(format!(
                "a {} x {} raster has buffers of {lens:?} entries",
                self.width, self.height
            )));
        }
        Ok(())
    }

    /// Checks that the face ids shown are below `n_faces`.
    pub(crate) fn check_faces(&self, n_faces: usize) -> Result<(), RasterError> {
        let chunk = 1 << 16;
        let bad = self
            .face_id
            .par_chunks(chunk)
            .map(|ids| {
                ids.iter()
                    .copied()
                    .find(|&f| f >= 0 && f as usize >= n_faces)
            })
            .find_first(Option::is_some)
            .flatten();
        match bad {
            Some(f) => Err(RasterError::Attributes {
                face: f as usize,
                n_faces,
            }),
            None => Ok(()),
        }
    }

    /// Pixels covered by some face.
    pub fn covered(&self) -> usize {
        self.face_id.iter().filter(|&&f| f >= 0).count()
    }
}

/// Rasterizes the triangles `faces` of `positions` as seen by `camera`.
pub fn rasterize(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    camera: &Camera,
    options: &RasterOptions,
) -> Result<Raster, RasterError> {
    let mut raster = Raster::default();
    rasterize_into(positions, faces, camera, options, &mut raster)?;
    Ok(raster)
}

/// [`rasterize`] into `out`, whose buffers are reused when they have the camera's size already,
/// so that rasterizing frame after frame allocates no image. On error `out` is unchanged.
///
/// ```
/// use meshcore::raster::{rasterize_into, Camera, Raster, RasterOptions};
/// let f = [[0, 1, 2]];
/// let cam = Camera::pinhole(100.0, 100.0, 32.0, 32.0, 64, 64);
/// let mut raster = Raster::default();
/// for z in [5.0, 6.0] {
///     let v = [[-1.0, -1.0, z], [1.0, -1.0, z], [0.0, 1.0, z]];
///     rasterize_into(&v, &f, &cam, &RasterOptions::default(), &mut raster).unwrap();
///     assert!((raster.pixel(32, 32).depth - z).abs() < 1e-12);
/// }
/// ```
pub fn rasterize_into(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    camera: &Camera,
    options: &RasterOptions,
    out: &mut Raster,
) -> Result<(), RasterError> {
    check_camera(camera)?;
    crate::arrays::check_arrays(positions, faces)?;
    if !TriangleSet::fits(faces.len()) {
        return Err(RasterError::Camera(format!(
            "{} faces are more than rasterization numbers",
            faces.len()
        )));
    }
    let projected: Vec<triangle::Projected> = positions
        .par_iter()
        .map(|&p| triangle::project(p, camera))
        .collect();
    let chunk = triangle::FACES_PER_PART;
    let tris = TriangleSet {
        parts: faces
            .par_chunks(chunk)
            .enumerate()
            .map(|(part, fs)| {
                let mut out = Triangles::with_capacity(fs.len());
                for (k, t) in fs.iter().enumerate() {
                    let face = (part * chunk + k) as u32;
                    let v = t.map(|v| projected[v as usize]);
                    triangle::setup(face, v, camera, options, &mut out);
                }
                out
            })
            .collect(),
    };
    let (w, h) = (camera.width, camera.height);
    let bins = band::bin(&tris, w, h);
    out.resize(w, h);
    let rows = w * band::BAND;
    out.face_id
        .par_chunks_mut(rows)
        .zip(out.barycentric.par_chunks_mut(rows))
        .zip(out.depth.par_chunks_mut(rows))
        .zip(bins.par_iter())
        .enumerate()
        .for_each_init(
            band::Scratch::default,
            |scratch, (b, (((f, bc), d), list))| {
                let out = band::BandOut {
                    y0: b * band::BAND,
                    width: w,
                    face_id: f,
                    barycentric: bc,
                    depth: d,
                };
                band::draw(&tris, list, out, scratch);
            },
        );
    Ok(())
}

fn check_camera(c: &Camera) -> Result<(), RasterError> {
    let bad = |m: String| Err(RasterError::Camera(m));
    if c.width == 0 || c.height == 0 || c.width > 1 << 15 || c.height > 1 << 15 {
        return bad(format!(
            "image size {} x {} not in 1..=32768",
            c.width, c.height
        ));
    }
    if c.width * c.height > MAX_PIXELS {
        return bad(format!(
            "image size {} x {} exceeds {MAX_PIXELS} pixels (the buffers take 40 bytes each)",
            c.width, c.height
        ));
    }
    let scalars = [c.fx, c.fy, c.cx, c.cy, c.near];
    if !scalars.iter().all(|x| x.is_finite())
        || !c
            .rotation
            .iter()
            .flatten()
            .chain(&c.translation)
            .all(|x| x.is_finite())
    {
        return bad("a parameter is not finite".into());
    }
    if c.fx == 0.0 || c.fy == 0.0 {
        return bad("fx and fy must be non-zero".into());
    }
    if c.projection == Projection::Perspective && c.near <= 0.0 {
        return bad("near must be positive".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod texture_tests;
