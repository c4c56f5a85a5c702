//! Visibility and shading of one band of rows: the band visits the triangles that reach it, in
//! face order, keeps per pixel the nearest one by the depth key, then writes the winner's face,
//! barycentric coordinates and depth.

use super::triangle::TriangleSet;

/// Rows per band.
pub(crate) const BAND: usize = 16;

/// No triangle at this pixel.
const NONE: u32 = u32::MAX;

/// For every band, the indices of the triangles whose bounding box reaches it, ascending.
pub(crate) fn bin(tris: &TriangleSet, width: usize, height: usize) -> Vec<Vec<u32>> {
    let bands = height.div_ceil(BAND);
    let mut bins = vec![Vec::new(); bands];
    for (i, t) in tris.coverage() {
        let visible = t.cols[1] >= 0 && t.cols[0] < width as i64;
        if !visible || t.rows[1] < 0 || t.rows[0] >= height as i64 {
            continue;
        }
        let first = t.rows[0].max(0) as usize / BAND;
        let last = (t.rows[1] as usize).min(height - 1) / BAND;
        for b in &mut bins[first..=last] {
            b.push(i);
        }
    }
    bins
}

/// Scratch space of one band, reused from band to band.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    winner: Vec<u32>,
    key: Vec<f64>,
}

/// One band's share of the output buffers: rows `y0..`, `width` pixels each.
pub(crate) struct BandOut<'a> {
    pub y0: usize,
    pub width: usize,
    pub face_id: &'a mut [i32],
    pub barycentric: &'a mut [[f64; 3]],
    pub depth: &'a mut [f64],
}

/// Rasterizes the triangles `list` into one band of the output.
pub(crate) fn draw(tris: &TriangleSet, list: &[u32], out: BandOut<'_>, scratch: &mut Scratch) {
    let n = out.face_id.len();
    scratch.winner.clear();
    scratch.winner.resize(n, NONE);
    scratch.key.clear();
    scratch.key.resize(n, f64::NEG_INFINITY);
    visibility(
        tris,
        list,
        out.width,
        out.y0,
        &mut scratch.winner,
        &mut scratch.key,
    );
    shade(tris, &scratch.winner, out);
}

/// Writes into `winner` (the rows of one band, starting at `y0`, of an image `width` wide) the
/// index of the nearest of triangles `list` at each pixel; `key` holds the nearest key so far.
fn visibility(
    tris: &TriangleSet,
    list: &[u32],
    width: usize,
    y0: usize,
    winner: &mut [u32],
    key: &mut [f64],
) {
    let (top, bottom) = (y0 as i64, (y0 + winner.len() / width) as i64 - 1);
    for &ti in list {
        let t = tris.coverage_of(ti);
        let (c0, c1) = (t.cols[0].max(0), t.cols[1].min(width as i64 - 1));
        if c0 > c1 {
            continue;
        }
        let steps = [t.step(0), t.step(1), t.step(2)];
        let inv = steps.map(|s| 1.0 / s as f64);
        let len = c1 - c0;
        for row in t.rows[0].max(top)..=t.rows[1].min(bottom) {
            let e = [0, 1, 2].map(|k| t.edge(k, row, c0));
            let (lo, hi) = span(&e, &steps, &inv, len);
            if lo > hi {
                continue;
            }
            let (k0, dk) = t.key(row, c0);
            let start = (row - top) as usize * width + c0 as usize;
            let run = start + lo as usize..=start + hi as usize;
            let pixels = key[run.clone()].iter_mut().zip(&mut winner[run]);
            for (j, (slot, win)) in (lo..).zip(pixels) {
                // Strictly nearer, so that on equal keys the earlier (lower) face stays.
                let k = k0 + dk * j as f64;
                let nearer = k > *slot;
                *slot = if nearer { k } else { *slot };
                *win = if nearer { ti } else { *win };
            }
        }
    }
}

/// The columns `d` in `0..=len` (offsets from the bounding box's first) where the three edge
/// functions, `e[k] + steps[k] d`, are all negative: `lo..=hi`, empty when `lo > hi`. `inv`
/// holds the steps' reciprocals.
#[inline(always)]
pub(crate) fn span(e: &[i64; 3], steps: &[i64; 3], inv: &[f64; 3], len: i64) -> (i64, i64) {
    let (mut lo, mut hi) = (0, len);
    for k in 0..3 {
        let (e, s) = (e[k], steps[k]);
        let neg = |d: i64| i64::from(e + s * d < 0);
        if s == 0 {
            hi -= (1 - neg(0)) * (len + 1);
            continue;
        }
        // Where the function crosses zero, in floating point and truncated; clamped to the
        // range it is within two columns of the exact bound, which integer tests then give.
        let mut d = ((-e) as f64 * inv[k]).clamp(-1.0, (len + 1) as f64) as i64;
        if s > 0 {
            // Negative up to the crossing: the last such column.
            for _ in 0..2 {
                d += neg(d + 1);
                d -= 1 - neg(d);
            }
            hi = hi.min(d);
        } else {
            // Negative from the crossing on: the first such column.
            for _ in 0..2 {
                d -= neg(d - 1);
                d += 1 - neg(d);
            }
            lo = lo.max(d);
        }
    }
    (lo, hi)
}

/// Writes each pixel's winner, its barycentric coordinates and depth into the band's output.
fn shade(tris: &TriangleSet, winner: &[u32], out: BandOut<'_>) {
    let w = out.width;
    let rows = winner
        .chunks_exact(w)
        .zip(out.face_id.chunks_exact_mut(w))
        .zip(out.barycentric.chunks_exact_mut(w))
        .zip(out.depth.chunks_exact_mut(w));
    for (r, (((win, face), bary), depth)) in rows.enumerate() {
        let row = (out.y0 + r) as i64;
        let mut last = (NONE, None);
        let pixels = win.iter().zip(face).zip(bary).zip(depth);
        for (col, (((&t, face), bary), depth)) in pixels.enumerate() {
            if t != last.0 {
                last = (t, (t != NONE).then(|| tris.interpolation_of(t)));
            }
            let sample = last
                .1
                .and_then(|p| Some((p.face, p.sample(row, col as i64)?)));
            (*face, *bary, *depth) = match sample {
                Some((f, (d, b))) => (f as i32, b, d),
                None => (-1, [0.0; 3], f64::INFINITY),
            };
        }
    }
}
