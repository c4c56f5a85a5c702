//! Visibility and shading of one band of rows: the band visits the triangles that reach it, in
//! face order, keeps per pixel the nearest one by the depth key, then writes the winner's face,
//! barycentric coordinates and depth.

use super::triangle::{Coverage, TriangleSet};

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
        let len = c1 - c0;
        let edges = [0, 1, 2].map(|k| RowEdge::new(t, k, c0));
        for row in t.rows[0].max(top)..=t.rows[1].min(bottom) {
            let Some((lo, hi)) = span(&edges, row, len) else {
                continue;
            };
            let (k0, dk) = t.key(row, c0);
            let start = (row - top) as usize * width + (c0 + lo) as usize;
            let count = (hi - lo + 1) as usize;
            let slots = key[start..start + count].iter_mut();
            for (j, (slot, win)) in slots.zip(&mut winner[start..]).enumerate() {
                // Strictly nearer, so that on equal keys the earlier (lower) face stays.
                let k = k0 + dk * (lo + j as i64) as f64;
                if k > *slot {
                    *slot = k;
                    *win = ti;
                }
            }
        }
    }
}

/// One edge function of a triangle along the rows of its bounding box, from column `c0`.
struct RowEdge<'a> {
    t: &'a Coverage,
    k: usize,
    c0: i64,
    /// The change per column, and its reciprocal.
    step: i64,
    inv_step: f64,
}

impl<'a> RowEdge<'a> {
    fn new(t: &'a Coverage, k: usize, c0: i64) -> Self {
        let step = t.step(k);
        RowEdge {
            t,
            k,
            c0,
            step,
            inv_step: 1.0 / step as f64,
        }
    }

    /// The columns `c0 + d`, `d` in `0..=len`, of row `row` where the edge function is negative:
    /// `lo..=hi` in `d` (empty when `lo > hi`).
    fn inside(&self, row: i64, len: i64) -> (i64, i64) {
        let e = self.t.edge(self.k, row, self.c0);
        let s = self.step;
        let neg = |d: i64| e + s * d < 0;
        if s == 0 {
            return if e < 0 { (0, len) } else { (1, 0) };
        }
        // The crossing estimated in floating point (truncated), then made exact in integers:
        // once clamped to the range the estimate is off by at most one or two.
        let g = ((-e) as f64 * self.inv_step).clamp(-1.0, (len + 1) as f64) as i64;
        if s > 0 {
            // Negative for d below the crossing: the last such d.
            let mut d = g;
            while d < len && neg(d + 1) {
                d += 1;
            }
            while d >= 0 && !neg(d) {
                d -= 1;
            }
            (0, d)
        } else {
            // Negative for d above the crossing: the first such d.
            let mut d = g;
            while d > 0 && neg(d - 1) {
                d -= 1;
            }
            while d <= len && !neg(d) {
                d += 1;
            }
            (d, len)
        }
    }
}

/// The columns (offsets from the bounding box's first) of row `row` inside all three edges.
#[inline]
fn span(edges: &[RowEdge<'_>; 3], row: i64, len: i64) -> Option<(i64, i64)> {
    let (mut lo, mut hi) = (0, len);
    for e in edges {
        let (a, b) = e.inside(row, len);
        lo = lo.max(a);
        hi = hi.min(b);
        if lo > hi {
            return None;
        }
    }
    Some((lo, hi))
}

/// Writes each pixel's winner, its barycentric coordinates and depth into the band's output.
fn shade(tris: &TriangleSet, winner: &[u32], out: BandOut<'_>) {
    let w = out.width;
    let pixels = out
        .face_id
        .iter_mut()
        .zip(out.barycentric.iter_mut())
        .zip(out.depth.iter_mut());
    for (i, ((face, bary), depth)) in pixels.enumerate() {
        let t = winner[i];
        let sample = (t != NONE).then(|| tris.interpolation_of(t)).and_then(|t| {
            let (d, b) = t.sample((out.y0 + i / w) as i64, (i % w) as i64)?;
            Some((t.face as i32, b, d))
        });
        (*face, *bary, *depth) = sample.unwrap_or((-1, [0.0; 3], f64::INFINITY));
    }
}
