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
//! face wins; equal depths go to the lower face id. Row bands are rasterized in parallel, each
//! visiting every face in order, so the result does not depend on the thread count.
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

use rayon::prelude::*;

/// How points are projected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// `u = fx x / z + cx`, `v = fy y / z + cy`.
    Perspective,
    /// `u = fx x + cx`, `v = fy y + cy` (depth is `z`).
    Orthographic,
}

/// A camera: intrinsics in pixels and world-to-camera extrinsics (OpenCV convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Focal lengths and principal point, pixels.
    pub fx: f64,
    /// See `fx`.
    pub fy: f64,
    /// See `fx`.
    pub cx: f64,
    /// See `fx`.
    pub cy: f64,
    /// Image size, pixels.
    pub width: usize,
    /// See `width`.
    pub height: usize,
    /// World-to-camera rotation (row-major).
    pub rotation: [[f64; 3]; 3],
    /// World-to-camera translation.
    pub translation: [f64; 3],
    /// The projection.
    pub projection: Projection,
    /// Points nearer than this (camera z) are clipped away.
    pub near: f64,
}

impl Camera {
    /// A perspective camera at the origin looking along +z.
    pub fn pinhole(fx: f64, fy: f64, cx: f64, cy: f64, width: usize, height: usize) -> Self {
        Camera {
            fx,
            fy,
            cx,
            cy,
            width,
            height,
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
            projection: Projection::Perspective,
            near: 1e-6,
        }
    }

    /// The same camera with extrinsics given in the OpenGL convention (x right, y up, z
    /// backward): converted to OpenCV's by flipping the camera's y and z axes.
    pub fn with_opengl_extrinsics(
        mut self,
        rotation: [[f64; 3]; 3],
        translation: [f64; 3],
    ) -> Self {
        self.rotation = [
            rotation[0],
            rotation[1].map(|x| -x),
            rotation[2].map(|x| -x),
        ];
        self.translation = [translation[0], -translation[1], -translation[2]];
        self
    }

    /// A point in camera coordinates.
    pub fn to_camera(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let t = &self.translation;
        [0, 1, 2].map(|i| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + t[i])
    }

    fn project(&self, c: [f64; 3]) -> [f64; 2] {
        match self.projection {
            Projection::Perspective => [
                self.fx * c[0] / c[2] + self.cx,
                self.fy * c[1] / c[2] + self.cy,
            ],
            Projection::Orthographic => [self.fx * c[0] + self.cx, self.fy * c[1] + self.cy],
        }
    }
}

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
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {vertex}, but there are only {n_vertices} vertices")]
    FaceIndex {
        /// The face.
        face: usize,
        /// The index.
        vertex: u32,
        /// Vertices given.
        n_vertices: usize,
    },
    /// A vertex has a non-finite coordinate.
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(usize),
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

/// The buffers of [`rasterize`], row-major (`row * width + col`).
#[derive(Debug, Clone, PartialEq)]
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

    /// Pixels covered by some face.
    pub fn covered(&self) -> usize {
        self.face_id.iter().filter(|&&f| f >= 0).count()
    }
}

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
    let mut out = vec![0.0; raster.face_id.len() * channels];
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

/// Subpixel precision of the snapped screen coordinates.
const SUBPIXEL: f64 = 256.0;
/// The guard band, pixels: faces are clipped to `[-GUARD, GUARD]^2` in screen space, so snapped
/// coordinates stay below 2^28 and the edge functions exact in `i64`.
const GUARD: f64 = (1u64 << 20) as f64;

/// A clipped triangle: snapped screen positions (coverage), exact ones (interpolation), camera
/// depths, and each corner as a combination of the original face's corners.
struct ScreenTriangle {
    face: u32,
    xy: [[i64; 2]; 3],
    exact: [[f64; 2]; 3],
    z: [f64; 3],
    perspective: bool,
    weights: [[f64; 3]; 3],
}

/// Rasterizes the triangles `faces` of `positions` as seen by `camera`.
pub fn rasterize(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    camera: &Camera,
    options: &RasterOptions,
) -> Result<Raster, RasterError> {
    check_camera(camera)?;
    if let Some(i) = positions
        .iter()
        .position(|p| !p.iter().all(|x| x.is_finite()))
    {
        return Err(RasterError::NonFinite(i));
    }
    for (face, t) in faces.iter().enumerate() {
        if let Some(&vertex) = t.iter().find(|&&v| v as usize >= positions.len()) {
            return Err(RasterError::FaceIndex {
                face,
                vertex,
                n_vertices: positions.len(),
            });
        }
    }
    let cam: Vec<[f64; 3]> = positions.iter().map(|&p| camera.to_camera(p)).collect();
    let mut tris = Vec::with_capacity(faces.len());
    for (f, t) in faces.iter().enumerate() {
        clip_and_project(
            f as u32,
            t.map(|v| cam[v as usize]),
            camera,
            options,
            &mut tris,
        );
    }
    let (w, h) = (camera.width, camera.height);
    let mut face_id = vec![-1i32; w * h];
    let mut barycentric = vec![[0.0; 3]; w * h];
    let mut depth = vec![f64::INFINITY; w * h];
    const BAND: usize = 16;
    face_id
        .par_chunks_mut(w * BAND)
        .zip(barycentric.par_chunks_mut(w * BAND))
        .zip(depth.par_chunks_mut(w * BAND))
        .enumerate()
        .for_each(|(band, ((ids, bary), dep))| {
            let y0 = band * BAND;
            let y1 = (y0 + BAND).min(h);
            for t in &tris {
                draw(t, w, y0, y1, ids, bary, dep);
            }
        });
    Ok(Raster {
        width: w,
        height: h,
        face_id,
        barycentric,
        depth,
    })
}

fn check_camera(c: &Camera) -> Result<(), RasterError> {
    let bad = |m: String| Err(RasterError::Camera(m));
    if c.width == 0 || c.height == 0 || c.width > 1 << 15 || c.height > 1 << 15 {
        return bad(format!(
            "image size {} x {} not in 1..=32768",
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

/// Clips a camera-space triangle against the near plane, projects and snaps it, and pushes the
/// resulting screen triangles.
fn clip_and_project(
    face: u32,
    c: [[f64; 3]; 3],
    camera: &Camera,
    options: &RasterOptions,
    out: &mut Vec<ScreenTriangle>,
) {
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    // Polygon vertices: camera position and weights of the original corners.
    let mut poly: Vec<([f64; 3], [f64; 3])> = (0..3).map(|k| (c[k], id[k])).collect();
    if camera.projection == Projection::Perspective {
        let near = camera.near;
        let mut clipped = Vec::with_capacity(4);
        for k in 0..poly.len() {
            let (a, wa) = poly[k];
            let (b, wb) = poly[(k + 1) % poly.len()];
            let (ina, inb) = (a[2] >= near, b[2] >= near);
            if ina {
                clipped.push((a, wa));
            }
            if ina != inb {
                let s = (near - a[2]) / (b[2] - a[2]);
                let p = [0, 1, 2].map(|i| a[i] + s * (b[i] - a[i]));
                let w = [0, 1, 2].map(|i| wa[i] + s * (wb[i] - wa[i]));
                clipped.push(([p[0], p[1], near], w));
            }
        }
        poly = clipped;
    }
    if poly.len() < 3 {
        return;
    }
    // Screen position plus attributes affine in screen space: 1/z and w/z for a perspective
    // camera (w: the original corner weights), 1, w and z for an orthographic one.
    let perspective = camera.projection == Projection::Perspective;
    let mut sp: Vec<([f64; 2], [f64; 5])> = poly
        .iter()
        .map(|(p, w)| {
            let s = camera.project(*p);
            let a = if perspective {
                let iz = 1.0 / p[2];
                [iz, w[0] * iz, w[1] * iz, w[2] * iz, 0.0]
            } else {
                [1.0, w[0], w[1], w[2], p[2]]
            };
            (s, a)
        })
        .collect();
    // Clipped to the guard band in screen space (near-plane corners project far away).
    for axis in 0..2 {
        for sign in [1.0, -1.0] {
            let inside = |v: &([f64; 2], [f64; 5])| sign * v.0[axis] <= GUARD;
            let mut next = Vec::with_capacity(sp.len() + 1);
            for k in 0..sp.len() {
                let (a, b) = (sp[k], sp[(k + 1) % sp.len()]);
                if inside(&a) {
                    next.push(a);
                }
                if inside(&a) != inside(&b) {
                    let u = (sign * GUARD - a.0[axis]) / (b.0[axis] - a.0[axis]);
                    let mut s = [0, 1].map(|i| a.0[i] + u * (b.0[i] - a.0[i]));
                    // Exactly on the band, whatever the rounding of huge coordinates.
                    s[axis] = sign * GUARD;
                    let at = [0, 1, 2, 3, 4].map(|i| a.1[i] + u * (b.1[i] - a.1[i]));
                    next.push((s, at));
                }
            }
            sp = next;
            if sp.len() < 3 {
                return;
            }
        }
    }
    if !sp
        .iter()
        .all(|(s, a)| s.iter().chain(a).all(|x| x.is_finite()))
    {
        return;
    }
    let screen: Vec<[f64; 2]> = sp.iter().map(|v| v.0).collect();
    let corner = |i: usize| -> (f64, [f64; 3]) {
        let a = sp[i].1;
        if perspective {
            (1.0 / a[0], [a[1] / a[0], a[2] / a[0], a[3] / a[0]])
        } else {
            (a[4], [a[1], a[2], a[3]])
        }
    };
    if !screen
        .iter()
        .flatten()
        .all(|x| x.abs() <= GUARD * (1.0 + 1e-9))
    {
        return;
    }
    let pts: Vec<[i64; 2]> = screen
        .iter()
        .map(|s| s.map(|x| (x * SUBPIXEL).round() as i64))
        .collect();
    for k in 1..sp.len() - 1 {
        // Wound to negative area (counter-clockwise on the y-down screen: front-facing).
        let area = edge(pts[0], pts[k], pts[k + 1]);
        if area == 0 {
            continue;
        }
        let front = area < 0;
        if options.cull_back_faces && !front {
            continue;
        }
        let idx = if front { [0, k, k + 1] } else { [0, k + 1, k] };
        let tri = ScreenTriangle {
            face,
            xy: idx.map(|i| pts[i]),
            exact: idx.map(|i| screen[i]),
            z: idx.map(|i| corner(i).0),
            perspective,
            weights: idx.map(|i| corner(i).1),
        };
        // Corners whose depth or weights overflowed (coordinates near the f64 range) are
        // dropped rather than drawn with non-finite values.
        let usable = tri
            .z
            .iter()
            .all(|z| z.is_finite() && (!perspective || *z > 0.0))
            && tri.weights.iter().flatten().all(|x| x.is_finite());
        if usable {
            out.push(tri);
        }
    }
}

/// Twice the signed area of `(a, b, c)` in snapped units: the edge function of `a b` at `c`.
fn edge(a: [i64; 2], b: [i64; 2], c: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn edge_f(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether edge `a -> b` of a triangle wound negative (front-facing, y down) is a top or left
/// edge, which owns the pixel centres exactly on it.
fn top_left(a: [i64; 2], b: [i64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    // Counter-clockwise on a y-down screen: the top edge runs right to left, left edges run
    // down. For the reversed edge of a neighbour exactly one of the two holds.
    (dy == 0 && dx < 0) || dy > 0
}

#[allow(clippy::too_many_arguments)]
fn draw(
    t: &ScreenTriangle,
    w: usize,
    y0: usize,
    y1: usize,
    ids: &mut [i32],
    bary: &mut [[f64; 3]],
    dep: &mut [f64],
) {
    let s = SUBPIXEL as i64;
    let xs = t.xy.map(|p| p[0]);
    let ys = t.xy.map(|p| p[1]);
    let min_x = (xs.iter().min().copied().unwrap_or(0) - s / 2)
        .div_euclid(s)
        .max(0);
    let max_x = (xs.iter().max().copied().unwrap_or(0) - s / 2)
        .div_euclid(s)
        .min(w as i64 - 1);
    let min_y = (ys.iter().min().copied().unwrap_or(0) - s / 2)
        .div_euclid(s)
        .max(y0 as i64);
    let max_y = (ys.iter().max().copied().unwrap_or(0) - s / 2)
        .div_euclid(s)
        .min(y1 as i64 - 1);
    if min_x > max_x || min_y > max_y {
        return;
    }
    let [a, b, c] = t.xy;
    let area = edge(a, b, c);
    // The exact positions interpolate; a sliver whose exact area does not have the snapped
    // one's sign interpolates over the snapped positions instead.
    let snapped = t.xy.map(|p| p.map(|x| x as f64 / SUBPIXEL));
    let [fa, fb, fc] = if edge_f(t.exact[0], t.exact[1], t.exact[2]) < 0.0 {
        t.exact
    } else {
        snapped
    };
    let area_f = edge_f(fa, fb, fc);
    let owns = [top_left(b, c), top_left(c, a), top_left(a, b)];
    for row in min_y..=max_y {
        let py = row * s + s / 2;
        for col in min_x..=max_x {
            let p = [col * s + s / 2, py];
            let e = [edge(b, c, p), edge(c, a, p), edge(a, b, p)];
            // Inside: every edge function has the sign of the area (negative), or is zero on
            // an edge the triangle owns.
            let inside = (0..3).all(|k| e[k] < 0 || (e[k] == 0 && owns[k]));
            if !inside {
                continue;
            }
            // Interpolation from the exact (unsnapped) screen positions.
            let pf = [col as f64 + 0.5, row as f64 + 0.5];
            let mut l =
                [edge_f(fb, fc, pf), edge_f(fc, fa, pf), edge_f(fa, fb, pf)].map(|x| x / area_f);
            if !l.iter().all(|x| x.is_finite()) {
                // A sliver: the exact integer edge functions give the weights.
                l = e.map(|x| x as f64 / area as f64);
            }
            let (z, pc) = if t.perspective {
                let q = [0, 1, 2].map(|k| l[k] / t.z[k]);
                let sum = q[0] + q[1] + q[2];
                let pc = q.map(|x| x / sum);
                if sum > 0.0 && sum.is_finite() && pc.iter().all(|x| x.is_finite()) {
                    (1.0 / sum, pc)
                } else {
                    (l[0] * t.z[0] + l[1] * t.z[1] + l[2] * t.z[2], l)
                }
            } else {
                (l[0] * t.z[0] + l[1] * t.z[1] + l[2] * t.z[2], l)
            };
            let b = [0, 1, 2].map(|k| {
                pc[0] * t.weights[0][k] + pc[1] * t.weights[1][k] + pc[2] * t.weights[2][k]
            });
            if !(z.is_finite() && b.iter().all(|x| x.is_finite())) {
                continue;
            }
            let i = (row as usize - y0) * w + col as usize;
            let better = z < dep[i] || (z == dep[i] && (t.face as i32) < ids[i]);
            if !better {
                continue;
            }
            dep[i] = z;
            ids[i] = t.face as i32;
            bary[i] = b;
        }
    }
}

#[cfg(test)]
mod tests;
