//! Texture space: the atlas correspondence of a UV layout ([`TexelMap`]), the paper's U operator
//! ([`unwrap`]: an image baked into the atlas through a camera) and UV feature maps sampled at
//! the vertices ([`sample_uv`]).
//!
//! The atlas follows the OBJ convention: texel `(row, col)` of a `W x H` atlas covers
//! `u in [col, col + 1) / W` and `v in [H - row - 1, H - row) / H` (v up, rows down), so UV point
//! `(u, v)` sits at atlas pixel coordinates `(u W, (1 - v) H)`.

use super::{
    check_camera, rasterize, Camera, Image, Projection, Raster, RasterError, RasterOptions,
};
use crate::vector::{area_vector, dot};
use rayon::prelude::*;

/// A UV layout: texture coordinates and, per face, the coordinate index of each corner (FLAME's
/// `vt` and `ft`, an OBJ's `vt` and the second indices of its `f` lines), so seams stay sharp.
#[derive(Debug, Clone, Copy)]
pub struct Uvs<'a> {
    /// Texture coordinates `(u, v)`.
    pub coords: &'a [[f64; 2]],
    /// Per face, the coordinate index of each corner.
    pub faces: &'a [[u32; 3]],
}

impl Uvs<'_> {
    /// Checks the layout against a mesh of `n_faces` faces.
    pub fn check(&self, n_faces: usize) -> Result<(), RasterError> {
        if self.faces.len() != n_faces {
            return Err(RasterError::UvFaceCount {
                uv_faces: self.faces.len(),
                faces: n_faces,
            });
        }
        if let Some(i) = self
            .coords
            .iter()
            .position(|c| !c.iter().all(|x| x.is_finite()))
        {
            return Err(RasterError::UvNonFinite(i));
        }
        for (face, t) in self.faces.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= self.coords.len()) {
                return Err(RasterError::UvIndex {
                    face,
                    index,
                    n_coords: self.coords.len(),
                });
            }
        }
        Ok(())
    }

    /// The UV of corner `k` of face `f`, in atlas pixel coordinates of a `w x h` atlas.
    fn atlas_point(&self, f: usize, k: usize, w: usize, h: usize) -> [f64; 2] {
        let [u, v] = self.coords[self.faces[f][k] as usize];
        [u * w as f64, (1.0 - v) * h as f64]
    }
}

/// Which face each texel of an atlas lies on, and where: the UV layout rasterized into the
/// atlas at texel centres (top-left rule on shared edges; where charts overlap, the lower face
/// id). It depends only on the layout, so a training loop builds it once.
///
/// ```
/// use meshcore::raster::{TexelMap, Uvs};
/// let uv = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
/// let map = TexelMap::new(Uvs { coords: &uv, faces: &[[0, 1, 2]] }, 8, 8).unwrap();
/// // The lower-left half of the atlas (v up, rows down) lies on the face.
/// assert_eq!(map.raster().pixel(7, 0).face, Some(0));
/// assert_eq!(map.raster().pixel(0, 7).face, None);
/// assert_eq!((map.n_faces(), map.raster().width), (1, 8));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TexelMap {
    /// Per texel, the face and its barycentric coordinates (depth is 1 everywhere covered);
    /// every face id shown is below `n_faces`.
    raster: Raster,
    /// Faces of the layout.
    n_faces: usize,
}

impl TexelMap {
    /// The map of a `width x height` atlas.
    pub fn new(uvs: Uvs<'_>, width: usize, height: usize) -> Result<TexelMap, RasterError> {
        let n_faces = uvs.faces.len();
        uvs.check(n_faces)?;
        let mut points = Vec::with_capacity(3 * n_faces);
        for f in 0..n_faces {
            for k in 0..3 {
                let [x, y] = uvs.atlas_point(f, k, width, height);
                points.push([x, y, 1.0]);
            }
        }
        if let Some(i) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(RasterError::UvNonFinite(uvs.faces[i / 3][i % 3] as usize));
        }
        let corners: Vec<[u32; 3]> = (0..n_faces as u32)
            .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
            .collect();
        let mut camera = Camera::pinhole(1.0, 1.0, 0.0, 0.0, width, height);
        camera.projection = Projection::Orthographic;
        let raster = rasterize(&points, &corners, &camera, &RasterOptions::default())?;
        Ok(TexelMap { raster, n_faces })
    }

    /// Per texel, the face and its barycentric coordinates (depth is 1 everywhere covered).
    pub fn raster(&self) -> &Raster {
        &self.raster
    }

    /// The number of faces of the layout it was built from.
    pub fn n_faces(&self) -> usize {
        self.n_faces
    }
}

/// Options of [`unwrap`].
#[derive(Debug, Clone, PartialEq)]
pub struct UnwrapOptions {
    /// A texel's point is visible when the camera raster shows its own face at the pixel it
    /// projects to, or a face whose plane, along the ray through the point, lies behind the
    /// point or in front of it by at most this fraction of the point's depth.
    pub depth_tolerance: f64,
    /// Texels whose face is seen at an angle with `|cos|` at most this are not seen.
    pub min_cos: f64,
    /// Passes of dilation: each pass gives every texel without a value that touches one with
    /// a value (8-neighbourhood) the mean of those, so that seams do not bleed.
    pub dilation: usize,
}

impl Default for UnwrapOptions {
    fn default() -> Self {
        UnwrapOptions {
            depth_tolerance: 1e-3,
            min_cos: 0.0,
            dilation: 2,
        }
    }
}

/// The result of [`unwrap`], per texel of the atlas (row-major, `W x H`).
#[derive(Debug, Clone, PartialEq)]
pub struct Unwrapped {
    /// The baked texture: the image's bilinear sample on the texels seen, the dilation around
    /// them, zero elsewhere; the image's channels.
    pub texture: Image,
    /// Whether the camera saw the texel's point.
    pub seen: Vec<bool>,
    /// `|cos|` of the angle between the face's normal and the view ray on the texels seen, 0
    /// elsewhere: a weight for blending several views.
    pub weight: Vec<f32>,
    /// Texels on some face of the layout.
    pub texels_on_faces: usize,
    /// Texels seen.
    pub texels_seen: usize,
}

/// The paper's U operator: `image`, taken by `camera` (whose raster of the same mesh is
/// `raster`), unwrapped into the atlas of `texels`. For every texel on a face: its 3D point (the
/// face's corners at the texel's barycentric coordinates), the point's projection, the
/// visibility test of [`UnwrapOptions::depth_tolerance`] against `raster`, a bilinear sample of
/// `image` there and the view-angle weight; then [`UnwrapOptions::dilation`] passes.
///
/// ```
/// use meshcore::raster::*;
/// // A square at depth 2 filling the view, its UVs the unit square.
/// let v = [[-1.0, -1.0, 2.0], [1.0, -1.0, 2.0], [1.0, 1.0, 2.0], [-1.0, 1.0, 2.0]];
/// let f = [[0, 1, 2], [0, 2, 3]];
/// let uv = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
/// let cam = Camera::pinhole(16.0, 16.0, 16.0, 16.0, 32, 32);
/// let raster = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
/// let image = Image::from_data(32, 32, 1, vec![0.25; 32 * 32]).unwrap();
/// let map = TexelMap::new(Uvs { coords: &uv, faces: &f }, 16, 16).unwrap();
/// let u = unwrap(&v, &f, &map, &cam, &raster, &image, &UnwrapOptions::default()).unwrap();
/// assert_eq!(u.texels_seen, 16 * 16);
/// assert!((u.texture.pixel(3, 5)[0] - 0.25).abs() < 1e-6);
/// ```
pub fn unwrap(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    texels: &TexelMap,
    camera: &Camera,
    raster: &Raster,
    image: &Image,
    options: &UnwrapOptions,
) -> Result<Unwrapped, RasterError> {
    check_camera(camera)?;
    crate::arrays::check_arrays(positions, faces)?;
    if texels.n_faces != faces.len() {
        return Err(RasterError::Mismatch(format!(
            "the texel map has {} faces, the mesh {}",
            texels.n_faces,
            faces.len()
        )));
    }
    raster.check()?;
    image.check()?;
    raster.check_faces(faces.len())?;
    let sizes = [
        (raster.width, raster.height, "raster"),
        (image.width, image.height, "image"),
    ];
    for (w, h, what) in sizes {
        if (w, h) != (camera.width, camera.height) {
            return Err(RasterError::Mismatch(format!(
                "the {what} is {w} x {h}, the camera {} x {}",
                camera.width, camera.height
            )));
        }
    }
    let tolerance = options.depth_tolerance;
    if !(tolerance.is_finite() && tolerance >= 0.0 && options.min_cos.is_finite()) {
        return Err(RasterError::Mismatch(
            "depth_tolerance must be finite and non-negative, min_cos finite".into(),
        ));
    }
    let cam: Vec<[f64; 3]> = positions.par_iter().map(|&p| camera.to_camera(p)).collect();
    // Unit face normals in camera axes (zero for degenerate faces).
    let normals: Vec<[f64; 3]> = faces
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| cam[i as usize]);
            let n = area_vector([a, b, c]);
            let l = dot(n, n).sqrt();
            if l > 0.0 && l.is_finite() {
                n.map(|x| x / l)
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let view = View {
        positions: &cam,
        faces,
        normals: &normals,
        camera,
        raster,
        image,
        options,
    };
    let map = &texels.raster;
    let (aw, ah) = (map.width, map.height);
    let ch = image.channels;
    let mut texture = Image::new(aw, ah, ch);
    let mut seen = vec![false; aw * ah];
    let mut weight = vec![0.0f32; aw * ah];
    let (texels_on_faces, texels_seen) = texture
        .data
        .par_chunks_mut(aw * ch)
        .zip(seen.par_chunks_mut(aw))
        .zip(weight.par_chunks_mut(aw))
        .enumerate()
        .map(|(row, ((tex, seen), weight))| {
            let texels = row * aw..(row + 1) * aw;
            let out = RowOut { tex, seen, weight };
            view.unwrap_row(&map.face_id[texels.clone()], &map.barycentric[texels], out)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    dilate(&mut texture, &seen, options.dilation);
    Ok(Unwrapped {
        texture,
        seen,
        weight,
        texels_on_faces,
        texels_seen,
    })
}

/// A camera's view of a mesh, in camera axes, and the photo it took.
struct View<'a> {
    positions: &'a [[f64; 3]],
    faces: &'a [[u32; 3]],
    /// Unit face normals (zero for degenerate faces).
    normals: &'a [[f64; 3]],
    camera: &'a Camera,
    raster: &'a Raster,
    image: &'a Image,
    options: &'a UnwrapOptions,
}

/// One atlas row of [`unwrap`]'s outputs.
struct RowOut<'a> {
    tex: &'a mut [f32],
    seen: &'a mut [bool],
    weight: &'a mut [f32],
}

impl View<'_> {
    /// Unwraps one atlas row (its texels' faces and barycentric coordinates) into `out`; the
    /// texels on a face and the texels seen.
    fn unwrap_row(&self, face_id: &[i32], bary: &[[f64; 3]], out: RowOut<'_>) -> (usize, usize) {
        let cam = self.camera;
        let perspective = cam.projection == Projection::Perspective;
        let (w, h) = (cam.width as f64, cam.height as f64);
        let ch = self.image.channels;
        let (mut on_faces, mut seen) = (0, 0);
        for (col, (&f, b)) in face_id.iter().zip(bary).enumerate() {
            let Ok(f) = usize::try_from(f) else {
                continue;
            };
            on_faces += 1;
            let t = &self.faces[f];
            let (v0, v1, v2) = (
                &self.positions[t[0] as usize],
                &self.positions[t[1] as usize],
                &self.positions[t[2] as usize],
            );
            let c = [
                b[0] * v0[0] + b[1] * v1[0] + b[2] * v2[0],
                b[0] * v0[1] + b[1] * v1[1] + b[2] * v2[1],
                b[0] * v0[2] + b[1] * v1[2] + b[2] * v2[2],
            ];
            if perspective && c[2] < cam.near {
                continue;
            }
            let [x, y] = cam.project(c);
            let inside = x >= 0.0 && y >= 0.0 && x < w && y < h;
            if !inside {
                continue;
            }
            let pixel = (y as usize) * cam.width + x as usize;
            let Ok(shown) = usize::try_from(self.raster.face_id[pixel]) else {
                continue;
            };
            if shown != f && !self.in_front_of(shown, c, x, y) {
                continue;
            }
            let n = self.normals[f];
            let cos = if perspective {
                (dot(n, c) / dot(c, c).sqrt()).abs()
            } else {
                n[2].abs()
            };
            if cos.partial_cmp(&self.options.min_cos) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            self.image
                .bilinear_into(x, y, &mut out.tex[col * ch..(col + 1) * ch]);
            out.seen[col] = true;
            out.weight[col] = cos as f32;
            seen += 1;
        }
        (on_faces, seen)
    }

    /// Whether camera point `c`, seen at image point `(x, y)` where the raster shows face `g`,
    /// is not behind `g`'s plane by more than the depth tolerance (or the plane's depth along
    /// the ray is undefined).
    fn in_front_of(&self, g: usize, c: [f64; 3], x: f64, y: f64) -> bool {
        let cam = self.camera;
        let n = self.normals[g];
        let a = self.positions[self.faces[g][0] as usize];
        let (rx, ry) = ((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy);
        let z = if cam.projection == Projection::Perspective {
            dot(n, a) / (n[0] * rx + n[1] * ry + n[2])
        } else {
            (dot(n, a) - n[0] * rx - n[1] * ry) / n[2]
        };
        !z.is_finite() || c[2] <= z + self.options.depth_tolerance * c[2].abs()
    }
}

/// Passes of dilation of `image` from the pixels `filled`: each pass gives every pixel that is
/// not filled but has a filled 8-neighbour the mean of its filled neighbours, then counts it
/// filled.
pub(super) fn dilate(image: &mut Image, filled: &[bool], passes: usize) {
    let (w, h, ch) = (image.width, image.height, image.channels);
    let mut bits = Bits::new(w, h, filled);
    let mut sum = vec![0.0f32; ch];
    for _ in 0..passes {
        let border = bits.border();
        if border.is_empty() {
            break;
        }
        // Every pixel of the border reads only pixels filled before this pass, so the values
        // can be written in place.
        for &i in &border {
            let (row, col) = (i / w, i % w);
            sum.fill(0.0);
            let mut n = 0u32;
            for r in row.saturating_sub(1)..(row + 2).min(h) {
                for c in col.saturating_sub(1)..(col + 2).min(w) {
                    if bits.get(r, c) {
                        n += 1;
                        let from = &image.data[(r * w + c) * ch..(r * w + c + 1) * ch];
                        sum.iter_mut().zip(from).for_each(|(s, &v)| *s += v);
                    }
                }
            }
            let to = &mut image.data[i * ch..(i + 1) * ch];
            to.iter_mut()
                .zip(&sum)
                .for_each(|(t, &s)| *t = s / n as f32);
        }
        for &i in &border {
            bits.set(i / w, i % w);
        }
    }
}

/// A `w x h` mask, a bit per pixel, each row in whole 64-bit words.
struct Bits {
    w: usize,
    h: usize,
    words: usize,
    data: Vec<u64>,
}

impl Bits {
    fn new(w: usize, h: usize, set: &[bool]) -> Self {
        let words = w.div_ceil(64);
        let mut data = vec![0u64; words * h];
        for (row, bits) in set.chunks(w).zip(data.chunks_mut(words)) {
            for (c, &on) in row.iter().enumerate() {
                bits[c / 64] |= u64::from(on) << (c % 64);
            }
        }
        Bits { w, h, words, data }
    }

    fn get(&self, row: usize, col: usize) -> bool {
        self.data[row * self.words + col / 64] >> (col % 64) & 1 == 1
    }

    fn set(&mut self, row: usize, col: usize) {
        self.data[row * self.words + col / 64] |= 1 << (col % 64);
    }

    /// Row `row` spread one pixel left and right, word `k`.
    fn spread(&self, row: usize, k: usize) -> u64 {
        let r = &self.data[row * self.words..(row + 1) * self.words];
        let left = if k > 0 { r[k - 1] >> 63 } else { 0 };
        let right = if k + 1 < self.words {
            r[k + 1] << 63
        } else {
            0
        };
        r[k] | r[k] << 1 | left | r[k] >> 1 | right
    }

    /// The pixels, in row-major order, that are not set but have a set 8-neighbour.
    fn border(&self) -> Vec<usize> {
        let mut out = Vec::new();
        for row in 0..self.h {
            for k in 0..self.words {
                let mut near = self.spread(row, k);
                if row > 0 {
                    near |= self.spread(row - 1, k);
                }
                if row + 1 < self.h {
                    near |= self.spread(row + 1, k);
                }
                let mut new = near & !self.data[row * self.words + k];
                while new != 0 {
                    let col = k * 64 + new.trailing_zeros() as usize;
                    if col < self.w {
                        out.push(row * self.w + col);
                    }
                    new &= new - 1;
                }
            }
        }
        out
    }
}

/// The paper's `F_{d->v}`: a UV feature map (`H x W x C`) sampled bilinearly at every corner's
/// UV and averaged over the corners of each vertex (a vertex on a seam has several): `C` values
/// per vertex, zeros for a vertex no face uses.
///
/// ```
/// use meshcore::raster::{sample_uv, Image, Uvs};
/// let map = Image::from_data(2, 2, 1, vec![0.0, 1.0, 0.0, 1.0]).unwrap();
/// let uv = [[0.25, 0.5], [0.75, 0.5], [0.25, 0.9]];
/// let s = sample_uv(&map, &[[0, 1, 2]], Uvs { coords: &uv, faces: &[[0, 1, 2]] }, 3).unwrap();
/// assert_eq!(s, vec![0.0, 1.0, 0.0]);
/// ```
pub fn sample_uv(
    map: &Image,
    faces: &[[u32; 3]],
    uvs: Uvs<'_>,
    n_vertices: usize,
) -> Result<Vec<f32>, RasterError> {
    uvs.check(faces.len())?;
    map.check()?;
    crate::arrays::check_faces(n_vertices, faces)?;
    let ch = map.channels;
    let mut sum = vec![0.0f64; n_vertices * ch];
    let mut count = vec![0u32; n_vertices];
    let mut s = vec![0.0f32; ch];
    for (f, t) in faces.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            let [x, y] = uvs.atlas_point(f, k, map.width, map.height);
            map.bilinear_into(x, y, &mut s);
            let v = v as usize;
            count[v] += 1;
            for (d, &x) in sum[v * ch..(v + 1) * ch].iter_mut().zip(&s) {
                *d += f64::from(x);
            }
        }
    }
    Ok(sum
        .chunks(ch.max(1))
        .zip(&count)
        .flat_map(|(s, &n)| {
            s.iter().map(move |&x| {
                if n > 0 {
                    (x / f64::from(n)) as f32
                } else {
                    0.0
                }
            })
        })
        .collect())
}

pub(crate) fn rotate(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}
