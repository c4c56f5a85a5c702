//! A procedurally painted base-colour texture for a head rig with UVs and FLAME's region names,
//! so a demo avatar does not look blank: skin with a little mottling, redder lips and ears,
//! darker hair over the scalp with strands, white eyeballs with an iris and a pupil facing +z.
//! Texels are painted per face by rasterising its UV triangle (the face's 3D points interpolated
//! for the patterns); texels in no face get the skin colour.
//!
//! ```
//! let head = rig::procedural::builtin_head();
//! let png = netbridge::avatar::paint::paint_png(head, 64).unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! ```

// Index loops over colour channels and triangle corners read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

use super::AvatarError;
use rayon::prelude::*;
use rig::model::HeadModel;

const SKIN: [f64; 3] = [222.0, 170.0, 138.0];
const LIPS: [f64; 3] = [186.0, 92.0, 92.0];
const HAIR: [f64; 3] = [62.0, 40.0, 27.0];
const SCLERA: [f64; 3] = [236.0, 234.0, 228.0];
const IRIS: [f64; 3] = [72.0, 108.0, 150.0];
const PUPIL: [f64; 3] = [18.0, 16.0, 16.0];

/// A deterministic hash noise in [0, 1) of a 3D point on a lattice of `scale`.
fn noise(p: [f64; 3], scale: f64) -> f64 {
    let q = p.map(|x| (x * scale).floor() as i64);
    let mut h = (q[0].wrapping_mul(73_856_093)
        ^ q[1].wrapping_mul(19_349_663)
        ^ q[2].wrapping_mul(83_492_791)) as u64;
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h % 10_000) as f64 / 10_000.0
}

#[derive(Clone, Copy, PartialEq)]
enum Part {
    Skin,
    Lips,
    Ear,
    Hair,
    Eye(usize),
}

/// The RGB texture (`size x size`, row 0 at the top, v up) of `model`.
pub fn paint_rgb(model: &HeadModel, size: usize) -> Result<Vec<u8>, AvatarError> {
    let uv = model
        .uvs()
        .ok_or_else(|| AvatarError::Texture("the rig has no UVs to paint".into()))?;
    if !(8..=8192).contains(&size) {
        return Err(AvatarError::Texture(format!(
            "size {size} is not in 8..=8192"
        )));
    }
    let part = vertex_parts(model);
    let canvas = Canvas {
        uv,
        template: model.template(),
        centre: eye_centres(model.template(), &part),
        part,
        size,
    };
    let mut img = vec![0u8; size * size * 3];
    let mut painted = vec![false; size * size];
    // Bands of rows are painted in parallel; each band visits every face in order, so a texel
    // gets the colour of the last face covering it, whatever the thread count.
    const BAND: usize = 32;
    img.par_chunks_mut(3 * size * BAND)
        .zip(painted.par_chunks_mut(size * BAND))
        .enumerate()
        .for_each(|(band, (img, painted))| {
            let rows = band * BAND..((band + 1) * BAND).min(size);
            for (f, tri) in model.faces().iter().enumerate() {
                canvas.paint_face(f, tri, rows.clone(), img, painted);
            }
        });
    dilate(&mut img, &mut painted, size);
    Ok(img)
}

/// The part of every vertex, from the model's regions.
fn vertex_parts(model: &HeadModel) -> Vec<Part> {
    let mut part = vec![Part::Skin; model.n_vertices()];
    let mut mark = |name: &str, p: Part| {
        for &v in model.region(name).unwrap_or(&[]) {
            part[v as usize] = p;
        }
    };
    mark("scalp", Part::Hair);
    mark("left_ear", Part::Ear);
    mark("right_ear", Part::Ear);
    mark("lips", Part::Lips);
    mark("left_eyeball", Part::Eye(0));
    mark("right_eyeball", Part::Eye(1));
    part
}

/// The centre of each eyeball's vertices (the origin for an eye without vertices).
fn eye_centres(t: &[[f64; 3]], part: &[Part]) -> [[f64; 3]; 2] {
    let mut centre = [[0.0f64; 3]; 2];
    let mut count = [0usize; 2];
    for v in 0..t.len() {
        if let Part::Eye(e) = part[v] {
            for a in 0..3 {
                centre[e][a] += t[v][a];
            }
            count[e] += 1;
        }
    }
    for e in 0..2 {
        if count[e] > 0 {
            centre[e] = centre[e].map(|x| x / count[e] as f64);
        }
    }
    centre
}

/// The colour of part `p` at the rest position `x`; `centre` holds the eyeball centres.
fn colour(p: Part, x: [f64; 3], centre: &[[f64; 3]; 2]) -> [f64; 3] {
    let m = noise(x, 400.0) - 0.5;
    match p {
        Part::Skin => SKIN.map(|c| c * (1.0 + 0.05 * m)),
        Part::Ear => [SKIN[0] * 1.02, SKIN[1] * 0.93, SKIN[2] * 0.92].map(|c| c * (1.0 + 0.05 * m)),
        Part::Lips => LIPS.map(|c| c * (1.0 + 0.06 * m)),
        Part::Hair => {
            let strand = noise([x[0] * 4.0, x[1], x[2] * 4.0], 900.0) - 0.5;
            HAIR.map(|c| c * (1.0 + 0.35 * strand))
        }
        Part::Eye(e) => {
            let d = [
                x[0] - centre[e][0],
                x[1] - centre[e][1],
                x[2] - centre[e][2],
            ];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-12);
            let angle = (d[2] / len).clamp(-1.0, 1.0).acos();
            if angle < 0.16 {
                PUPIL
            } else if angle < 0.42 {
                IRIS.map(|c| c * (1.0 + 0.25 * (noise(x, 3000.0) - 0.5)))
            } else {
                SCLERA
            }
        }
    }
}

/// What painting a face reads: the UV layout, the rest positions, the parts and the canvas size.
struct Canvas<'a> {
    uv: &'a rig::model::UvLayout,
    template: &'a [[f64; 3]],
    part: Vec<Part>,
    centre: [[f64; 3]; 2],
    size: usize,
}

impl Canvas<'_> {
    /// Paints face `f` (vertices `tri`) into the texel rows `rows` held by `img` and `painted`.
    fn paint_face(
        &self,
        f: usize,
        tri: &[u32; 3],
        rows: std::ops::Range<usize>,
        img: &mut [u8],
        painted: &mut [bool],
    ) {
        let (uv, t, part, size) = (self.uv, self.template, &self.part, self.size);
        let (band_y0, band_y1) = (rows.start, rows.end);
        let s = size as f64;
        let ft = uv.faces[f];
        let q: [[f64; 2]; 3] = ft.map(|i| {
            let c = uv.coords[i as usize];
            [c[0] * s, (1.0 - c[1]) * s]
        });
        let p3 = tri.map(|v| t[v as usize]);
        // The face's part: its first corner's, unless another corner is an eye (eyes win).
        let parts = tri.map(|v| part[v as usize]);
        let fp = parts
            .iter()
            .copied()
            .find(|p| matches!(p, Part::Eye(_)))
            .unwrap_or(parts[0]);
        let x0 = q
            .iter()
            .map(|c| c[0])
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let x1 = q
            .iter()
            .map(|c| c[0])
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil()
            .min(s) as usize;
        let y0 = q
            .iter()
            .map(|c| c[1])
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let y1 = q
            .iter()
            .map(|c| c[1])
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil()
            .min(s) as usize;
        let (y0, y1) = (y0.max(band_y0), y1.min(band_y1));
        if y0 >= y1 {
            return;
        }
        let det =
            (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]);
        if det.abs() < 1e-12 {
            return;
        }
        for y in y0..y1 {
            for x in x0..x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let b1 = ((px - q[0][0]) * (q[2][1] - q[0][1])
                    - (q[2][0] - q[0][0]) * (py - q[0][1]))
                    / det;
                let b2 = ((q[1][0] - q[0][0]) * (py - q[0][1])
                    - (px - q[0][0]) * (q[1][1] - q[0][1]))
                    / det;
                let b0 = 1.0 - b1 - b2;
                // Slightly generous, so shared edges leave no gap.
                if b0 < -0.02 || b1 < -0.02 || b2 < -0.02 {
                    continue;
                }
                let pt = [0, 1, 2].map(|a| b0 * p3[0][a] + b1 * p3[1][a] + b2 * p3[2][a]);
                let c = colour(fp, pt, &self.centre);
                let i = (y - band_y0) * size + x;
                for k in 0..3 {
                    img[3 * i + k] = c[k].clamp(0.0, 255.0) as u8;
                }
                painted[i] = true;
            }
        }
    }
}

/// Dilation: texels next to painted ones take their mean, a few times over, so filtering
/// across a UV seam does not bleed the background in; the rest get the skin colour.
fn dilate(img: &mut [u8], painted: &mut [bool], size: usize) {
    for _ in 0..4 {
        let before = painted.to_vec();
        let src = img.to_vec();
        for y in 0..size {
            for x in 0..size {
                let i = y * size + x;
                if before[i] {
                    continue;
                }
                let mut acc = [0u32; 3];
                let mut n = 0;
                for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    if xx < 0 || yy < 0 || xx >= size as i64 || yy >= size as i64 {
                        continue;
                    }
                    let j = yy as usize * size + xx as usize;
                    if before[j] {
                        for k in 0..3 {
                            acc[k] += u32::from(src[3 * j + k]);
                        }
                        n += 1;
                    }
                }
                for k in 0..3 {
                    if let Some(mean) = acc[k].checked_div(n) {
                        img[3 * i + k] = mean as u8;
                        painted[i] = true;
                    }
                }
            }
        }
    }
    for (i, done) in painted.iter().enumerate() {
        if !done {
            for k in 0..3 {
                img[3 * i + k] = SKIN[k] as u8;
            }
        }
    }
}

/// [`paint_rgb`] encoded as PNG.
pub fn paint_png(model: &HeadModel, size: usize) -> Result<Vec<u8>, AvatarError> {
    let rgb = paint_rgb(model, size)?;
    encode_png(&rgb, size, size)
}

/// RGB8 pixels as PNG bytes.
pub fn encode_png(rgb: &[u8], width: usize, height: usize) -> Result<Vec<u8>, AvatarError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut w = enc
            .write_header()
            .map_err(|e| AvatarError::Texture(e.to_string()))?;
        w.write_image_data(rgb)
            .map_err(|e| AvatarError::Texture(e.to_string()))?;
    }
    Ok(out)
}
