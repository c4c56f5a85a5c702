//! Carrying every per-vertex and per-corner channel of a rig through a provenance matrix.
//!
//! A topology correction (or any remesher that records provenance) gives `P`, `N_out x N_in`,
//! non-negative with rows summing to 1, such that `V_out = P V_in`, and a corner provenance
//! `3 F_out x 3 F_in`. Every linear channel of the rig is carried by the same `P`, which is
//! exactly what makes the carried rig reproduce the old one (skinning is bilinear in weights
//! and positions):
//! - the identity and expression bases, the pose correctives and the eyelid blendshapes:
//!   `B_out = P B_in` (a row of `P` with a single 1 copies its source row bit for bit; sums run
//!   in `f64` and are rounded once to the basis's storage precision);
//! - the skin weights: `P W`, renormalised to sum to 1, optionally pruned to the `k` largest
//!   influences per vertex (then renormalised; the largest change is reported);
//! - regions: an output vertex belongs to the regions of its dominant source (the largest entry
//!   of its row of `P`, the lowest input vertex among equal ones);
//! - UVs: through the corner provenance (exact across seams: a corner only mixes corners of the
//!   faces it was cut from), then one UV index per distinct (vertex, value).
//!
//! The joint regressor is not linear in this sense (the joints must not move); it is fitted by
//! [`crate::regressor`].
//!
//! ```
//! use rig::carry::carry_basis;
//! use rig::model::Basis;
//! use sprs::CsMat;
//! // Two vertices, one component; output vertex 2 is their midpoint.
//! let b = Basis::from_f64(2, 1, vec![0.0, 0.0, 0.0, 2.0, 4.0, 6.0]).unwrap();
//! let p = CsMat::new((3, 2), vec![0, 1, 2, 4], vec![0, 1, 0, 1], vec![1.0, 1.0, 0.5, 0.5]);
//! let out = carry_basis(&p, &b).unwrap();
//! assert_eq!(out.get(2, 1, 0), 2.0);
//! ```

use crate::model::{Basis, BasisData, Eyelids, ModelError, UvLayout};
use sprs::{CsMat, TriMat};
use std::collections::BTreeMap;

/// Why a channel could not be carried.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CarryError {
    /// A matrix or channel has a size that does not fit the others.
    #[error("{what}: {found}, expected {expected}")]
    Size {
        /// What was measured.
        what: &'static str,
        /// The size the other inputs imply.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// A carried skin-weight row sums to zero (its sources had no weight).
    #[error("carried skin weights of vertex {vertex} sum to {sum}")]
    WeightSum {
        /// The output vertex.
        vertex: usize,
        /// Its weight sum before renormalising.
        sum: f64,
    },
    /// The carried parts do not form a valid basis.
    #[error(transparent)]
    Model(#[from] ModelError),
}

fn check_cols(what: &'static str, p: &CsMat<f64>, n_in: usize) -> Result<(), CarryError> {
    if p.cols() != n_in {
        return Err(CarryError::Size {
            what,
            expected: n_in,
            found: p.cols(),
        });
    }
    Ok(())
}

/// A stored value: `f32` or `f64`, widened exactly and rounded once.
trait Stored: Copy + Send + Sync + Default {
    fn widen(self) -> f64;
    fn round(x: f64) -> Self;
}

impl Stored for f32 {
    fn widen(self) -> f64 {
        f64::from(self)
    }
    fn round(x: f64) -> Self {
        x as f32
    }
}

impl Stored for f64 {
    fn widen(self) -> f64 {
        self
    }
    fn round(x: f64) -> Self {
        x
    }
}

/// Rows of `width` values each, `P data`: a single-entry row of weight 1 copies its source;
/// other rows sum in `f64` (in the row's column order) and round once. The output is written
/// once, in row order (no zero-filled buffer to overwrite).
fn carry_rows<T: Stored>(p: &CsMat<f64>, data: &[T], width: usize) -> Vec<T> {
    let n_out = p.rows();
    let mut out = Vec::with_capacity(n_out * width);
    if width == 0 {
        return out;
    }
    let p = p.to_csr();
    let mut acc = vec![0.0f64; width];
    for row in p.outer_iterator() {
        let (cols, ws) = (row.indices(), row.data());
        if cols.len() == 1 && ws[0] == 1.0 {
            let j = cols[0];
            out.extend_from_slice(&data[j * width..(j + 1) * width]);
            continue;
        }
        acc.fill(0.0);
        for (&j, &w) in cols.iter().zip(ws) {
            for (a, &x) in acc.iter_mut().zip(&data[j * width..(j + 1) * width]) {
                *a += w * x.widen();
            }
        }
        out.extend(acc.iter().map(|&a| T::round(a)));
    }
    out
}

/// `P B` for a basis (`N_in` vertices) in its own storage precision.
pub fn carry_basis(p: &CsMat<f64>, b: &Basis) -> Result<Basis, CarryError> {
    check_cols("provenance columns", p, b.n_vertices())?;
    let width = 3 * b.n_components();
    let data = match b.data() {
        BasisData::F32(d) => BasisData::F32(carry_rows(p, d, width)),
        BasisData::F64(d) => BasisData::F64(carry_rows(p, d, width)),
    };
    Ok(Basis::new(p.rows(), b.n_components(), data)?)
}

/// `P X` for one 3-vector per input vertex (positions, offsets, eyelid blendshapes).
///
/// ```
/// let p = sprs::CsMat::new((1, 2), vec![0, 2], vec![0, 1], vec![0.25, 0.75]);
/// let out = rig::carry::carry_points(&p, &[[0.0; 3], [4.0, 8.0, 0.0]]).unwrap();
/// assert_eq!(out, vec![[3.0, 6.0, 0.0]]);
/// ```
pub fn carry_points(p: &CsMat<f64>, x: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, CarryError> {
    check_cols("provenance columns", p, x.len())?;
    let flat: Vec<f64> = x.iter().flatten().copied().collect();
    Ok(carry_rows(p, &flat, 3)
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect())
}

/// Eyelid blendshapes carried by `P`.
pub fn carry_eyelids(p: &CsMat<f64>, e: &Eyelids) -> Result<Eyelids, CarryError> {
    Ok(Eyelids {
        left: carry_points(p, &e.left)?,
        right: carry_points(p, &e.right)?,
    })
}

/// What carrying the skin weights did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WeightReport {
    /// Output vertices whose weights were pruned to the top `k`.
    pub pruned_vertices: usize,
    /// The largest L1 change of a vertex's weights by pruning (0 without pruning).
    pub max_prune_deviation: f64,
    /// The largest number of influences of an output vertex, after pruning.
    pub max_influences: usize,
    /// The largest `|sum - 1|` of a carried row before renormalising.
    pub max_sum_error: f64,
}

/// Skin weights `W` (`N_in x K`) carried to `P W`, renormalised; with `top_k`, every row keeps
/// its `k` largest weights (the lower joint among equal ones), renormalised.
///
/// ```
/// let p = sprs::CsMat::new((1, 2), vec![0, 2], vec![0, 1], vec![0.5, 0.5]);
/// let w = sprs::CsMat::new((2, 2), vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
/// let (out, report) = rig::carry::carry_weights(&p, &w, None).unwrap();
/// assert_eq!(out.outer_view(0).unwrap().data(), &[0.5, 0.5]);
/// assert_eq!(report.max_influences, 2);
/// ```
pub fn carry_weights(
    p: &CsMat<f64>,
    w: &CsMat<f64>,
    top_k: Option<usize>,
) -> Result<(CsMat<f64>, WeightReport), CarryError> {
    check_cols("provenance columns", p, w.rows())?;
    let k = w.cols();
    let pw: CsMat<f64> = (&p.to_csr() * &w.to_csr()).to_csr();
    let mut report = WeightReport::default();
    let mut indptr = Vec::with_capacity(pw.rows() + 1);
    let mut indices = Vec::with_capacity(pw.nnz());
    let mut data = Vec::with_capacity(pw.nnz());
    indptr.push(0);
    let mut row: Vec<(usize, f64)> = Vec::with_capacity(k);
    for (v, r) in pw.outer_iterator().enumerate() {
        row.clear();
        row.extend(r.iter().filter(|(_, x)| **x != 0.0).map(|(j, &x)| (j, x)));
        let sum: f64 = row.iter().map(|e| e.1).sum::<f64>() + 0.0;
        if !(sum > 0.0 && sum.is_finite()) {
            return Err(CarryError::WeightSum { vertex: v, sum });
        }
        report.max_sum_error = report.max_sum_error.max((sum - 1.0).abs());
        for e in row.iter_mut() {
            e.1 /= sum;
        }
        if let Some(top) = top_k
            && row.len() > top.max(1)
        {
            let full = row.clone();
            row.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            row.truncate(top.max(1));
            row.sort_by_key(|e| e.0);
            let kept: f64 = row.iter().map(|e| e.1).sum();
            for e in row.iter_mut() {
                e.1 /= kept;
            }
            let mut dev = 0.0;
            let mut it = row.iter().peekable();
            for &(j, x) in &full {
                match it.peek() {
                    Some(&&(jj, y)) if jj == j => {
                        dev += (x - y).abs();
                        it.next();
                    }
                    _ => dev += x,
                }
            }
            report.pruned_vertices += 1;
            report.max_prune_deviation = report.max_prune_deviation.max(dev);
        }
        report.max_influences = report.max_influences.max(row.len());
        for &(j, x) in row.iter() {
            indices.push(j);
            data.push(x);
        }
        indptr.push(indices.len());
    }
    Ok((CsMat::new((pw.rows(), k), indptr, indices, data), report))
}

/// For every output vertex, its dominant source: the column of the largest entry of its row of
/// `P` (the lowest column among equal ones). `None` for an empty row.
pub fn dominant_sources(p: &CsMat<f64>) -> Vec<Option<usize>> {
    let p = p.to_csr();
    p.outer_iterator()
        .map(|row| {
            let mut best: Option<(usize, f64)> = None;
            for (j, &w) in row.iter() {
                match best {
                    Some((bj, bw)) if w < bw || (w == bw && j > bj) => {}
                    _ => best = Some((j, w)),
                }
            }
            best.map(|b| b.0)
        })
        .collect()
}

/// Regions carried by the dominant source of every output vertex (sorted vertex lists; a region
/// that ends up empty is kept, empty).
pub fn carry_regions(
    p: &CsMat<f64>,
    regions: &BTreeMap<String, Vec<u32>>,
) -> BTreeMap<String, Vec<u32>> {
    let n_in = p.cols();
    let names: Vec<&String> = regions.keys().collect();
    let mut member: Vec<Vec<usize>> = vec![Vec::new(); n_in];
    for (ri, name) in names.iter().enumerate() {
        for &v in &regions[*name] {
            if let Some(m) = member.get_mut(v as usize)
                && m.last() != Some(&ri)
            {
                m.push(ri);
            }
        }
    }
    let mut out: Vec<Vec<u32>> = vec![Vec::new(); names.len()];
    for (i, src) in dominant_sources(p).into_iter().enumerate() {
        if let Some(j) = src {
            for &ri in &member[j] {
                out[ri].push(i as u32);
            }
        }
    }
    names.into_iter().cloned().zip(out).collect()
}

/// UVs carried through a corner provenance `cp` (`3 F_out x 3 F_in`): output corner `3 f + k`
/// is the combination of input corners its row names, input corner `3 g + k` having the UV of
/// corner `k` of input face `g`. `faces_out` are the output faces (the vertex of each corner);
/// output corners at one vertex with the same value share one UV index.
pub fn carry_uvs(
    cp: &CsMat<f64>,
    uvs: &UvLayout,
    faces_out: &[[u32; 3]],
) -> Result<UvLayout, CarryError> {
    check_cols("corner provenance columns", cp, 3 * uvs.faces.len())?;
    if cp.rows() != 3 * faces_out.len() {
        return Err(CarryError::Size {
            what: "corner provenance rows",
            expected: 3 * faces_out.len(),
            found: cp.rows(),
        });
    }
    let corner_in: Vec<[f64; 2]> = uvs
        .faces
        .iter()
        .flat_map(|t| t.map(|i| uvs.coords[i as usize]))
        .collect();
    let flat: Vec<f64> = corner_in.iter().flatten().copied().collect();
    let values = carry_rows(cp, &flat, 2);
    // One UV index per distinct (vertex, value): per vertex, a chain of the indices made for it
    // (`first` per vertex, `next` per index), compared bit for bit.
    let n_vertices = faces_out
        .iter()
        .flatten()
        .map(|&v| v as usize + 1)
        .max()
        .unwrap_or(0);
    let mut first = vec![u32::MAX; n_vertices];
    let mut next: Vec<u32> = Vec::with_capacity(faces_out.len() * 2);
    let mut coords: Vec<[f64; 2]> = Vec::with_capacity(faces_out.len() * 2);
    let mut faces = Vec::with_capacity(faces_out.len());
    for (f, t) in faces_out.iter().enumerate() {
        let mut ft = [0u32; 3];
        for k in 0..3 {
            let c = 3 * f + k;
            let uv = [values[2 * c], values[2 * c + 1]];
            let v = t[k] as usize;
            let mut at = first[v];
            while at != u32::MAX {
                let q = coords[at as usize];
                if q[0].to_bits() == uv[0].to_bits() && q[1].to_bits() == uv[1].to_bits() {
                    break;
                }
                at = next[at as usize];
            }
            if at == u32::MAX {
                at = coords.len() as u32;
                coords.push(uv);
                next.push(first[v]);
                first[v] = at;
            }
            ft[k] = at;
        }
        faces.push(ft);
    }
    Ok(UvLayout { coords, faces })
}

/// The composition `P_2 P_1` of two provenance matrices (`N_2 x N_1` after `N_1 x N_0`).
///
/// ```
/// let p1 = sprs::CsMat::new((3, 2), vec![0, 1, 2, 4], vec![0, 1, 0, 1], vec![1.0, 1.0, 0.5, 0.5]);
/// let p2 = sprs::CsMat::new((1, 3), vec![0, 2], vec![0, 2], vec![0.5, 0.5]);
/// let p = rig::carry::compose(&p2, &p1).unwrap();
/// assert_eq!(p.outer_view(0).unwrap().to_dense().to_vec(), vec![0.75, 0.25]);
/// ```
pub fn compose(p2: &CsMat<f64>, p1: &CsMat<f64>) -> Result<CsMat<f64>, CarryError> {
    if p2.cols() != p1.rows() {
        return Err(CarryError::Size {
            what: "provenance columns",
            expected: p1.rows(),
            found: p2.cols(),
        });
    }
    Ok((&p2.to_csr() * &p1.to_csr()).to_csr())
}

/// The identity provenance of `n` vertices.
pub fn identity(n: usize) -> CsMat<f64> {
    let mut t = TriMat::new((n, n));
    for i in 0..n {
        t.add_triplet(i, i, 1.0);
    }
    t.to_csr()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn midpoint_p() -> CsMat<f64> {
        // 3 inputs; outputs: 0, 1, 2 copied, 3 = mid(0, 1), 4 = 0.25 * 1 + 0.75 * 2.
        CsMat::new(
            (5, 3),
            vec![0, 1, 2, 3, 5, 7],
            vec![0, 1, 2, 0, 1, 1, 2],
            vec![1.0, 1.0, 1.0, 0.5, 0.5, 0.25, 0.75],
        )
    }

    #[test]
    fn f32_bases_copy_survivors_exactly_and_round_mixes_once() {
        let d: Vec<f32> = (0..9).map(|i| 0.1 + i as f32 / 3.0).collect();
        let b = Basis::from_f32(3, 1, d.clone()).unwrap();
        let out = carry_basis(&midpoint_p(), &b).unwrap();
        assert!(out.is_f32());
        for v in 0..3 {
            for a in 0..3 {
                assert_eq!(out.get(v, a, 0), f64::from(d[3 * v + a]));
            }
        }
        for a in 0..3 {
            let want = 0.25 * f64::from(d[3 + a]) + 0.75 * f64::from(d[6 + a]);
            assert_eq!(out.get(4, a, 0), f64::from(want as f32));
        }
    }

    #[test]
    fn pruning_keeps_the_largest_weights_and_reports_the_change() {
        let w = CsMat::new((3, 3), vec![0, 1, 2, 3], vec![0, 1, 2], vec![1.0, 1.0, 1.0]);
        let (full, r) = carry_weights(&midpoint_p(), &w, None).unwrap();
        assert_eq!(r.pruned_vertices, 0);
        assert_eq!(full.outer_view(4).unwrap().data(), &[0.25, 0.75]);
        let (top1, r) = carry_weights(&midpoint_p(), &w, Some(1)).unwrap();
        assert_eq!(top1.outer_view(4).unwrap().indices(), &[2]);
        assert_eq!(top1.outer_view(4).unwrap().data(), &[1.0]);
        // Row 3 ties at 0.5: the lower joint stays.
        assert_eq!(top1.outer_view(3).unwrap().indices(), &[0]);
        assert_eq!(r.pruned_vertices, 2);
        assert_eq!(r.max_prune_deviation, 1.0);
        assert_eq!(r.max_influences, 1);
    }

    #[test]
    fn regions_follow_the_dominant_source() {
        let mut regions = BTreeMap::new();
        regions.insert("a".to_string(), vec![0]);
        regions.insert("b".to_string(), vec![1, 2]);
        let out = carry_regions(&midpoint_p(), &regions);
        // Output 3 ties between inputs 0 and 1: the lower input, 0, decides.
        assert_eq!(out["a"], vec![0, 3]);
        assert_eq!(out["b"], vec![1, 2, 4]);
    }

    #[test]
    fn uvs_are_mixed_per_corner_and_shared_per_vertex_and_value() {
        // One input face split into two at the midpoint of its edge 0-1.
        let uvs = UvLayout {
            coords: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            faces: vec![[0, 1, 2]],
        };
        let mut t = TriMat::new((6, 3));
        // Face 0: (0, 3, 2); face 1: (3, 1, 2).
        for (row, entries) in [
            vec![(0, 1.0)],
            vec![(0, 0.5), (1, 0.5)],
            vec![(2, 1.0)],
            vec![(0, 0.5), (1, 0.5)],
            vec![(1, 1.0)],
            vec![(2, 1.0)],
        ]
        .into_iter()
        .enumerate()
        {
            for (c, w) in entries {
                t.add_triplet(row, c, w);
            }
        }
        let out = carry_uvs(&t.to_csr(), &uvs, &[[0, 3, 2], [3, 1, 2]]).unwrap();
        assert_eq!(out.coords.len(), 4);
        assert_eq!(out.faces[0][1], out.faces[1][0]);
        assert_eq!(out.coords[out.faces[0][1] as usize], [0.5, 0.0]);
        assert!(carry_uvs(&t.to_csr(), &uvs, &[[0, 3, 2]]).is_err());
    }

    #[test]
    fn sizes_that_do_not_fit_are_errors() {
        let b = Basis::from_f64(2, 1, vec![0.0; 6]).unwrap();
        assert!(matches!(
            carry_basis(&midpoint_p(), &b),
            Err(CarryError::Size {
                expected: 2,
                found: 3,
                ..
            })
        ));
        let w = CsMat::new((3, 1), vec![0, 0, 1, 1], vec![0], vec![1.0]);
        assert!(matches!(
            carry_weights(&midpoint_p(), &w, None),
            Err(CarryError::WeightSum { vertex: 0, .. })
        ));
        assert!(compose(&midpoint_p(), &midpoint_p()).is_err());
    }
}
