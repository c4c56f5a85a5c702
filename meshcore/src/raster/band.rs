//! Visibility: the image is cut into bands of rows; each band visits the triangles that reach
//! it, in face order, and keeps per pixel the nearest one by the depth key.

use super::triangle::TriangleSet;

/// Rows per band.
pub(crate) const BAND: usize = 16;

/// No triangle at this pixel.
pub(crate) const NONE: u32 = u32::MAX;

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

/// Writes into `winner` (the rows of one band, starting at `y0`, of an image `width` wide) the
/// index of the nearest of triangles `list` at each pixel, [`NONE`] where none covers it.
/// `key` is scratch space.
pub(crate) fn visibility(
    tris: &TriangleSet,
    list: &[u32],
    width: usize,
    y0: usize,
    winner: &mut [u32],
    key: &mut Vec<f64>,
) {
    let n = winner.len();
    let (top, bottom) = (y0 as i64, (y0 + n / width) as i64 - 1);
    key.clear();
    key.resize(n, f64::NEG_INFINITY);
    winner.fill(NONE);
    for &ti in list {
        let t = tris.coverage_of(ti);
        let (c0, c1) = (t.cols[0].max(0), t.cols[1].min(width as i64 - 1));
        if c0 > c1 {
            continue;
        }
        let steps = [t.step(0), t.step(1), t.step(2)];
        for row in t.rows[0].max(top)..=t.rows[1].min(bottom) {
            let mut e = [t.edge(0, row, c0), t.edge(1, row, c0), t.edge(2, row, c0)];
            let (k0, dk) = t.key(row, c0);
            let mut j = 0.0;
            let start = (row - top) as usize * width;
            let span = start + c0 as usize..=start + c1 as usize;
            for (slot, win) in key[span.clone()].iter_mut().zip(&mut winner[span]) {
                // Inside where all three are negative; strictly nearer, so that on equal keys
                // the earlier (lower) face stays.
                let k = k0 + dk * j;
                if (e[0] & e[1] & e[2]) < 0 && k > *slot {
                    *slot = k;
                    *win = ti;
                }
                e[0] += steps[0];
                e[1] += steps[1];
                e[2] += steps[2];
                j += 1.0;
            }
        }
    }
}
