//! Uniform, mean-of-neighbours and cotangent Laplacians (libigl sign convention: negative
//! semi-definite, `L_ii = -sum_{j != i} L_ij`).
//!
//! Degenerate triangles: libigl's `cotmatrix` divides by the double area, so a zero-area face
//! gives Inf/NaN. Here a face whose double area (Kahan's Heron formula on the edge lengths) is
//! exactly 0, or that repeats a vertex index, contributes nothing and is listed in
//! [`CotanReport::degenerate_faces`]; a half-cotangent whose magnitude exceeds
//! [`CotanOptions::max_half_cot`] (a needle or a cap) is clamped to that bound and counted in
//! [`CotanReport::clamped_entries`]. With no degenerate faces and no clamping the matrix equals
//! libigl's entry for entry.

use super::adjacency::{has_repeat, Adjacency};
use super::error::OpsError;
use super::geometry::{corners, double_area_from_lengths, squared_lengths};
use crate::arrays::check_arrays;
use rayon::prelude::*;
use sprs::CsMat;

/// Options of the cotangent Laplacian.
///
/// ```
/// let o = meshcore::ops::CotanOptions::default();
/// assert_eq!(o.max_half_cot, 1e8);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CotanOptions {
    /// Bound on `|1/2 cot(angle)|` per face corner; larger values are clamped to it. `1e8`
    /// corresponds to an angle of about 5e-9 rad, far below anything a sane mesh holds.
    pub max_half_cot: f64,
}

impl Default for CotanOptions {
    fn default() -> Self {
        CotanOptions { max_half_cot: 1e8 }
    }
}

/// What the cotangent Laplacian had to do about degenerate input.
///
/// ```
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
/// let (_, r) = meshcore::ops::cotan_laplacian(&v, &[[0, 1, 2]]).unwrap();
/// assert_eq!(r.degenerate_faces, vec![0]);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CotanReport {
    /// Faces that contribute nothing: zero double area or a repeated vertex index, ascending.
    pub degenerate_faces: Vec<u32>,
    /// Number of per-face half-cotangents clamped to [`CotanOptions::max_half_cot`].
    pub clamped_entries: usize,
}

/// The uniform (graph) Laplacian `A - diag(degree)`, `A` the vertex adjacency.
///
/// ```
/// let l = meshcore::ops::uniform_laplacian(3, &[[0, 1, 2]]).unwrap();
/// assert_eq!(l.get(0, 0), Some(&-2.0));
/// assert_eq!(l.get(0, 1), Some(&1.0));
/// ```
pub fn uniform_laplacian(n_vertices: usize, faces: &[[u32; 3]]) -> Result<CsMat<f64>, OpsError> {
    let adj = Adjacency::new(n_vertices, faces)?;
    Ok(uniform_from(&adj))
}

pub(crate) fn uniform_from(adj: &Adjacency) -> CsMat<f64> {
    adj.build_matrix(|i, vals| {
        let d = adj.diag_pos(i) - adj.row_ptr()[i];
        for (k, v) in vals.iter_mut().enumerate() {
            *v = if k == d { -(adj.degree(i) as f64) } else { 1.0 };
        }
    })
}

/// The row-normalised "mean of neighbours" Laplacian `D^-1 A - I`: `(L x)_i` is the mean of
/// the neighbours of `i` minus `x_i`. An isolated vertex has an all-zero row.
///
/// ```
/// let l = meshcore::ops::mean_neighbour_laplacian(3, &[[0, 1, 2]]).unwrap();
/// assert_eq!(l.get(0, 0), Some(&-1.0));
/// assert_eq!(l.get(0, 2), Some(&0.5));
/// ```
pub fn mean_neighbour_laplacian(
    n_vertices: usize,
    faces: &[[u32; 3]],
) -> Result<CsMat<f64>, OpsError> {
    let adj = Adjacency::new(n_vertices, faces)?;
    Ok(mean_from(&adj))
}

pub(crate) fn mean_from(adj: &Adjacency) -> CsMat<f64> {
    adj.build_matrix(|i, vals| {
        let deg = adj.degree(i);
        let d = adj.diag_pos(i) - adj.row_ptr()[i];
        for (k, v) in vals.iter_mut().enumerate() {
            *v = if deg == 0 {
                0.0
            } else if k == d {
                -1.0
            } else {
                1.0 / deg as f64
            };
        }
    })
}

/// Half-cotangents of one face from squared lengths (libigl `cotmatrix_entries`), or `None`
/// when the face has zero double area. Returns the number of clamped entries too.
#[inline]
pub(crate) fn half_cots(l2: [f64; 3], max: f64) -> Option<([f64; 3], usize)> {
    let dbl = double_area_from_lengths(l2.map(f64::sqrt));
    if dbl <= 0.0 || !dbl.is_finite() {
        return None;
    }
    let mut c = [
        (l2[1] + l2[2] - l2[0]) / dbl / 4.0,
        (l2[2] + l2[0] - l2[1]) / dbl / 4.0,
        (l2[0] + l2[1] - l2[2]) / dbl / 4.0,
    ];
    let mut clamped = 0;
    for x in &mut c {
        if x.is_nan() || x.abs() > max {
            *x = if x.is_nan() { 0.0 } else { x.clamp(-max, max) };
            clamped += 1;
        }
    }
    Some((c, clamped))
}

/// Per-face half-cotangent entries for edges `[1,2], [2,0], [0,1]` (libigl
/// `cotmatrix_entries`), with the degenerate handling of this module (degenerate faces get
/// `[0, 0, 0]`).
///
/// ```
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (c, _) = meshcore::ops::laplacian::cotan_entries(&v, &[[0, 1, 2]], Default::default()).unwrap();
/// assert!(c[0][0].abs() < 1e-15); // right angle at corner 0
/// assert!((c[0][1] - 0.5).abs() < 1e-15);
/// ```
pub fn cotan_entries(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    options: CotanOptions,
) -> Result<(Vec<[f64; 3]>, CotanReport), OpsError> {
    check_arrays(positions, faces)?;
    check_options(options)?;
    let per: Vec<Option<([f64; 3], usize)>> = faces
        .par_iter()
        .with_min_len(4096)
        .map(|&f| {
            if has_repeat(f) {
                None
            } else {
                half_cots(squared_lengths(corners(positions, f)), options.max_half_cot)
            }
        })
        .collect();
    Ok(collect_entries(per))
}

pub(crate) fn collect_entries(per: Vec<Option<([f64; 3], usize)>>) -> (Vec<[f64; 3]>, CotanReport) {
    let mut report = CotanReport::default();
    let entries = per
        .into_iter()
        .enumerate()
        .map(|(fi, e)| match e {
            Some((c, k)) => {
                report.clamped_entries += k;
                c
            }
            None => {
                report.degenerate_faces.push(fi as u32);
                [0.0; 3]
            }
        })
        .collect();
    (entries, report)
}

fn check_options(options: CotanOptions) -> Result<(), OpsError> {
    if options.max_half_cot.is_nan() || options.max_half_cot <= 0.0 {
        return Err(OpsError::Parameter {
            name: "max_half_cot",
            reason: format!("must be positive, got {}", options.max_half_cot),
        });
    }
    Ok(())
}

/// Assembles `L_ij = sum of the half-cotangents of the faces sharing edge ij`, `L_ii = -sum_j
/// L_ij`, from per-face entries, rows in parallel. Summation follows face order and, within
/// a face, edge order (the order of libigl's triplets).
pub(crate) fn assemble_cotan(
    adj: &Adjacency,
    faces: &[[u32; 3]],
    entries: &[[f64; 3]],
) -> CsMat<f64> {
    let row_ptr = adj.row_ptr();
    adj.build_matrix(|i, vals| {
        let start = row_ptr[i];
        let d = adj.diag_pos(i) - start;
        let mut diag = 0.0;
        for &fi in adj.vertex_faces(i) {
            let f = faces[fi as usize];
            let c = entries[fi as usize];
            for e in 0..3 {
                let (s, t) = (f[(e + 1) % 3], f[(e + 2) % 3]);
                let other = if s as usize == i {
                    t
                } else if t as usize == i {
                    s
                } else {
                    continue;
                };
                if let Some(p) = adj.pos(i, other) {
                    vals[p - start] += c[e];
                }
                diag -= c[e];
            }
        }
        vals[d] = diag;
    })
}

/// The cotangent Laplacian equal to libigl `cotmatrix`, with the default [`CotanOptions`].
///
/// ```
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let (l, report) = meshcore::ops::cotan_laplacian(&v, &[[0, 1, 2]]).unwrap();
/// assert_eq!(report.clamped_entries, 0);
/// assert!((l.get(1, 2).unwrap() - 0.0).abs() < 1e-15); // right angle opposite edge 1-2
/// assert!((l.get(0, 1).unwrap() - 0.5).abs() < 1e-15);
/// ```
pub fn cotan_laplacian(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
) -> Result<(CsMat<f64>, CotanReport), OpsError> {
    cotan_laplacian_with(positions, faces, CotanOptions::default())
}

/// The cotangent Laplacian with explicit options.
///
/// ```
/// use meshcore::ops::{cotan_laplacian_with, CotanOptions};
/// // A cap: the two tiny angles (half-cotangents about 2.5e5) and the near-pi angle (about
/// // -1.25e5, opposite edge 0-1) are all clamped to the bound 10.
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-6, 0.0]];
/// let (l, r) = cotan_laplacian_with(&v, &[[0, 1, 2]], CotanOptions { max_half_cot: 10.0 }).unwrap();
/// assert_eq!(r.clamped_entries, 3);
/// assert_eq!(l.get(0, 1), Some(&-10.0));
/// ```
pub fn cotan_laplacian_with(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    options: CotanOptions,
) -> Result<(CsMat<f64>, CotanReport), OpsError> {
    check_arrays(positions, faces)?;
    let adj = Adjacency::new(positions.len(), faces)?;
    let (entries, report) = cotan_entries(positions, faces, options)?;
    Ok((assemble_cotan(&adj, faces, &entries), report))
}
