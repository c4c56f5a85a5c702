//! Carrying a rig onto a mesh of any topology (a mesh edited elsewhere, a scan), without a
//! provenance matrix: robust skin-weight transfer (Abdrashitov et al. 2023) for every channel.
//!
//! 1. Match: every target vertex takes the closest point on the source surface and its
//!    barycentric coordinates; it is matched when its distance is at most
//!    [`TransferParams::max_distance_ratio`] times the target's bounding-box diagonal and its
//!    normal is within [`TransferParams::max_normal_angle_deg`] of the source normal
//!    interpolated there (angle-weighted vertex normals on both meshes; not flipped).
//! 2. Inpaint: the channels of unmatched vertices minimise `tr(X^T Q X)` with
//!    `Q = -L + L M^-1 L` (cotangent Laplacian `L`, Voronoi mass `M`, both of the target, from
//!    `meshcore::ops`) and the matched rows fixed: `Q_uu X_u = -Q_um X_m`, solved column by
//!    column with conjugate gradients. A connected component without any matched vertex takes
//!    the values at its vertices' closest source points instead, and is reported.
//! 3. Optionally, smoothing passes over the inpainted vertices and their neighbours:
//!    `x_i <- (1 - alpha) x_i + alpha mean(x_j)` over the mesh neighbours `j`.
//! 4. Skin weights are clamped to be non-negative and renormalised; regions are carried as
//!    indicator channels (a vertex is in a region when its value is at least 1/2; matched
//!    vertices take the regions of the corner with the largest barycentric coordinate).
//!
//! The bases, pose correctives and eyelids go through the same map, the target's positions
//! become the template, and the regressor is fitted as after a correction
//! ([`crate::regressor`]) so the skeleton stays the source's.
//!
//! ```
//! use rig::transfer::{transfer_rig, TransferParams};
//! let head = rig::procedural::builtin_head();
//! // The head itself, a little larger: every vertex matches its own source point.
//! let target: Vec<[f64; 3]> = head.template().iter().map(|p| p.map(|x| 1.001 * x)).collect();
//! let (rig, report) = transfer_rig(head, target, head.faces().to_vec(), None, &TransferParams::default()).unwrap();
//! assert_eq!(report.matched, head.n_vertices());
//! assert_eq!(rig.n_vertices(), head.n_vertices());
//! ```

use crate::model::{Basis, BasisData, Eyelids, HeadModel, HeadModelParts, ModelError, UvLayout};
use crate::regressor::{
    carry_regressor, fit_regressor, JointTargets, RegressorError, RegressorParams, RegressorReport,
};
use meshcore::ops::{
    conjugate_gradient, cotan_laplacian, mass_matrix, vertex_normals, CgOptions, MassKind,
    NormalWeighting, OpsError,
};
use meshcore::spatial::{ClosestScratch, FaceBvh, SpatialError};
use meshcore::union_find::UnionFind;
use meshcore::vector::dot;
use rayon::prelude::*;
use sprs::{CsMat, TriMat};
use std::collections::BTreeMap;

/// Parameters of the transfer.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferParams {
    /// The largest match distance, as a fraction of the target's bounding-box diagonal.
    pub max_distance_ratio: f64,
    /// The largest angle between a target normal and the interpolated source normal, degrees.
    pub max_normal_angle_deg: f64,
    /// Smoothing passes over the inpainted vertices and their neighbours (0: none; at most
    /// [`MAX_SMOOTHING_PASSES`]).
    pub smoothing_passes: usize,
    /// The smoothing step `alpha`.
    pub smoothing_alpha: f64,
    /// The conjugate-gradient tolerance (relative residual) of the inpainting solves.
    pub cg_tolerance: f64,
    /// How the regressor is fitted.
    pub regressor: RegressorParams,
}

impl Default for TransferParams {
    /// The paper's values: 0.05 of the diagonal, 30 degrees, no smoothing (alpha 0.2 when
    /// enabled), CG to 1e-12.
    fn default() -> Self {
        TransferParams {
            max_distance_ratio: 0.05,
            max_normal_angle_deg: 30.0,
            smoothing_passes: 0,
            smoothing_alpha: 0.2,
            cg_tolerance: 1e-12,
            regressor: RegressorParams::default(),
        }
    }
}

/// The closest source point of one target vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourcePoint {
    /// The source face.
    pub face: u32,
    /// Barycentric coordinates in it (corner order of the face).
    pub barycentric: [f64; 3],
    /// Distance to the target vertex.
    pub distance: f64,
    /// Whether the vertex is matched (distance and normal within the thresholds).
    pub matched: bool,
}

/// What the transfer did (serialized without `regressor`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TransferReport {
    /// Target vertices.
    pub vertices: usize,
    /// Vertices matched to the source.
    pub matched: usize,
    /// Vertices inpainted.
    pub inpainted: usize,
    /// Vertices of components without a matched vertex (given their closest source values).
    pub nearest_filled: usize,
    /// Connected components of the target.
    pub components: usize,
    /// Components without a matched vertex.
    pub components_without_match: usize,
    /// The distance threshold used, model units.
    pub max_distance: f64,
    /// The most CG iterations one inpainting column needed.
    pub max_cg_iterations: usize,
    /// Columns whose CG solve did not reach the tolerance.
    pub cg_unconverged: usize,
    /// Negative skin weights clamped to zero.
    pub clamped_weights: usize,
    /// The regressor fit (absent for [`transfer_weights`]).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub regressor: Option<RegressorReport>,
}

/// Why a transfer could not run.
#[derive(Debug, thiserror::Error)]
pub enum TransferError {
    /// The source or target mesh is unusable for the operators (bad index, non-finite value).
    #[error("{mesh} mesh: {source}")]
    Ops {
        /// `source` or `target`.
        mesh: &'static str,
        /// The operator's error.
        source: OpsError,
    },
    /// The source surface cannot be queried.
    #[error("source mesh: {0}")]
    Spatial(#[from] SpatialError),
    /// A target vertex lies in no face (the Voronoi mass is 0 there).
    #[error("target vertex {0} is in no face")]
    Unreferenced(usize),
    /// A parameter is out of range.
    #[error("{name}: {reason}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A channel has another number of rows than its mesh has vertices.
    #[error("{what}: {found} rows, expected {expected}")]
    Size {
        /// The channel.
        what: &'static str,
        /// The vertex count.
        expected: usize,
        /// The rows given.
        found: usize,
    },
    /// A transferred vertex has no skin weight left after clamping.
    #[error("target vertex {0}: all transferred skin weights are negative or zero")]
    WeightSum(usize),
    /// The regressor could not be fitted.
    #[error("joint regressor: {0}")]
    Regressor(#[from] RegressorError),
    /// The transferred parts failed the model checks.
    #[error("transferred rig: {0}")]
    Model(#[from] ModelError),
}

fn ops(mesh: &'static str) -> impl Fn(OpsError) -> TransferError {
    move |source| TransferError::Ops { mesh, source }
}

/// The most smoothing passes [`TransferParams::smoothing_passes`] accepts (each is one pass over
/// the inpainted vertices; more than this is a typo, not a request).
pub const MAX_SMOOTHING_PASSES: usize = 1000;

/// The closest source point of every target vertex and whether it matches (step 1 of the
/// module docs).
pub fn match_target(
    source: (&[[f64; 3]], &[[u32; 3]]),
    target: (&[[f64; 3]], &[[u32; 3]]),
    params: &TransferParams,
) -> Result<(Vec<SourcePoint>, f64), TransferError> {
    let (sp, sf) = source;
    let (tp, tf) = target;
    if params.smoothing_passes > MAX_SMOOTHING_PASSES {
        return Err(TransferError::Parameter {
            name: "smoothing_passes",
            reason: format!("{} exceeds {MAX_SMOOTHING_PASSES}", params.smoothing_passes),
        });
    }
    for (name, x) in [
        ("max_distance_ratio", params.max_distance_ratio),
        ("max_normal_angle_deg", params.max_normal_angle_deg),
    ] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(TransferError::Parameter {
                name,
                reason: format!("must be finite and non-negative, got {x}"),
            });
        }
    }
    let sn = vertex_normals(sp, sf, NormalWeighting::Angle).map_err(ops("source"))?;
    let tn = vertex_normals(tp, tf, NormalWeighting::Angle).map_err(ops("target"))?;
    let bvh = FaceBvh::new(sp, sf)?;
    let (lo, hi) = tp.iter().fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [0, 1, 2].map(|a| lo[a].min(p[a])),
                [0, 1, 2].map(|a| hi[a].max(p[a])),
            )
        },
    );
    let diag = if tp.is_empty() {
        0.0
    } else {
        ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
    };
    let max_distance = params.max_distance_ratio * diag;
    let cos_max = params.max_normal_angle_deg.to_radians().cos();
    let out: Vec<SourcePoint> = tp
        .par_iter()
        .zip(&tn)
        .with_min_len(256)
        .map_init(ClosestScratch::new, |scratch, (p, n)| {
            let c = bvh.closest_point_from(*p, None, scratch)?;
            let t = sf[c.face as usize];
            let b = c.barycentric;
            let mut m = [0.0; 3];
            for k in 0..3 {
                for a in 0..3 {
                    m[a] += b[k] * sn[t[k] as usize][a];
                }
            }
            let distance = c.sqr_distance.sqrt();
            let len = dot(m, m).sqrt() * dot(*n, *n).sqrt();
            let normal_ok = len > 0.0 && dot(m, *n) >= cos_max * len;
            Ok(SourcePoint {
                face: c.face,
                barycentric: b,
                distance,
                matched: distance <= max_distance && normal_ok,
            })
        })
        .collect::<Result<_, SpatialError>>()?;
    Ok((out, max_distance))
}

/// The inpainting system of a target mesh for a set of matched vertices (step 2).
pub struct Inpainting {
    /// Per target vertex, its index among the unknowns (`None`: fixed or nearest-filled).
    unknown: Vec<Option<usize>>,
    /// The unknowns' rows of `Q`, restricted to the unknowns (CSR, SPD).
    q_uu: CsMat<f64>,
    /// The unknowns' rows of `Q`, restricted to the fixed vertices (CSR over all vertices).
    q_um: CsMat<f64>,
    /// Per target vertex, whether it lies in a component without a matched vertex.
    nearest: Vec<bool>,
    components: usize,
    components_without_match: usize,
}

impl Inpainting {
    /// Builds `Q` and its blocks for `matched` (one flag per target vertex).
    pub fn new(
        positions: &[[f64; 3]],
        faces: &[[u32; 3]],
        matched: &[bool],
    ) -> Result<Self, TransferError> {
        let n = positions.len();
        if matched.len() != n {
            return Err(TransferError::Size {
                what: "match flags",
                expected: n,
                found: matched.len(),
            });
        }
        let (l, _) = cotan_laplacian(positions, faces).map_err(ops("target"))?;
        let m = mass_matrix(positions, faces, MassKind::Voronoi).map_err(ops("target"))?;
        let mut inv = vec![0.0; n];
        for (i, x) in inv.iter_mut().enumerate() {
            let mi = m.get(i, i).copied().unwrap_or(0.0);
            if mi <= 0.0 {
                return Err(TransferError::Unreferenced(i));
            }
            *x = 1.0 / mi;
        }
        let l = l.to_csr();
        let mut minv_l = l.clone();
        for (i, mut row) in minv_l.outer_iterator_mut().enumerate() {
            for (_, v) in row.iter_mut() {
                *v *= inv[i];
            }
        }
        let llm: CsMat<f64> = (&l * &minv_l).to_csr();
        let q: CsMat<f64> = (&llm - &l).to_csr();
        // Components over the faces.
        let mut components = UnionFind::new(n);
        for t in faces {
            for k in 0..3 {
                components.union(t[k], t[(k + 1) % 3]);
            }
        }
        let roots: Vec<usize> = (0..n).map(|i| components.find(i as u32) as usize).collect();
        let mut has_match = vec![false; n];
        let mut is_root = vec![false; n];
        for i in 0..n {
            is_root[roots[i]] = true;
            if matched[i] {
                has_match[roots[i]] = true;
            }
        }
        let components = is_root.iter().filter(|&&r| r).count();
        let components_without_match = (0..n).filter(|&i| is_root[i] && !has_match[i]).count();
        let nearest: Vec<bool> = (0..n).map(|i| !has_match[roots[i]]).collect();
        let mut unknown = vec![None; n];
        let mut count = 0;
        for i in 0..n {
            if !matched[i] && !nearest[i] {
                unknown[i] = Some(count);
                count += 1;
            }
        }
        let mut uu = TriMat::new((count, count));
        let mut um = TriMat::new((count, n));
        for (i, row) in q.outer_iterator().enumerate() {
            let Some(ui) = unknown[i] else { continue };
            for (j, &v) in row.iter() {
                match unknown[j] {
                    Some(uj) => uu.add_triplet(ui, uj, v),
                    None if matched[j] => um.add_triplet(ui, j, v),
                    None => {}
                }
            }
        }
        Ok(Inpainting {
            unknown,
            q_uu: uu.to_csr(),
            q_um: um.to_csr(),
            nearest,
            components,
            components_without_match,
        })
    }

    /// Solves every column of `x` (`N x c`, row-major) for the unknown rows, the matched rows
    /// given; returns the most CG iterations and the unconverged columns.
    pub fn solve(
        &self,
        x: &mut [f64],
        c: usize,
        tolerance: f64,
    ) -> Result<(usize, usize), TransferError> {
        let n = self.unknown.len();
        let count = self.q_uu.rows();
        if x.len() != n * c {
            return Err(TransferError::Size {
                what: "inpainting channel values",
                expected: n * c,
                found: x.len(),
            });
        }
        if count == 0 || c == 0 {
            return Ok((0, 0));
        }
        let columns: Vec<(Vec<f64>, usize, bool)> = (0..c)
            .into_par_iter()
            .map(|col| {
                let mut b = vec![0.0; count];
                for (ui, row) in self.q_um.outer_iterator().enumerate() {
                    b[ui] = -row.iter().map(|(j, &v)| v * x[j * c + col]).sum::<f64>();
                }
                let mut sol = vec![0.0; count];
                let opts = CgOptions {
                    tolerance,
                    max_iterations: 20 * count + 100,
                };
                let r =
                    conjugate_gradient(&self.q_uu, &b, &mut sol, opts).map_err(ops("target"))?;
                Ok((sol, r.iterations, r.converged))
            })
            .collect::<Result<_, TransferError>>()?;
        let mut max_it = 0;
        let mut unconverged = 0;
        for (col, (sol, it, ok)) in columns.into_iter().enumerate() {
            max_it = max_it.max(it);
            if !ok {
                unconverged += 1;
            }
            for (i, u) in self.unknown.iter().enumerate() {
                if let Some(ui) = *u {
                    x[i * c + col] = sol[ui];
                }
            }
        }
        Ok((max_it, unconverged))
    }
}

fn neighbour_lists(n: usize, faces: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut nb: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in faces {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            nb[a as usize].push(b);
            nb[b as usize].push(a);
        }
    }
    for l in nb.iter_mut() {
        l.sort_unstable();
        l.dedup();
    }
    nb
}

/// The shared state of one transfer: the matches, the inpainting system, the neighbours.
struct Transfer<'a> {
    source_faces: &'a [[u32; 3]],
    points: Vec<SourcePoint>,
    inpainting: Inpainting,
    neighbours: Vec<Vec<u32>>,
    params: &'a TransferParams,
    stats: (usize, usize),
    max_distance: f64,
}

impl<'a> Transfer<'a> {
    fn new(
        source: (&'a [[f64; 3]], &'a [[u32; 3]]),
        target: (&[[f64; 3]], &[[u32; 3]]),
        params: &'a TransferParams,
    ) -> Result<Self, TransferError> {
        let (points, max_distance) = match_target(source, target, params)?;
        let matched: Vec<bool> = points.iter().map(|p| p.matched).collect();
        let inpainting = Inpainting::new(target.0, target.1, &matched)?;
        Ok(Transfer {
            source_faces: source.1,
            neighbours: neighbour_lists(target.0.len(), target.1),
            points,
            inpainting,
            params,
            stats: (0, 0),
            max_distance,
        })
    }

    /// One channel (`c` values per source vertex) transferred: interpolated at the matched and
    /// nearest-filled vertices, inpainted elsewhere, then smoothed if asked.
    fn channel(&mut self, values: &[f64], c: usize) -> Result<Vec<f64>, TransferError> {
        let n = self.points.len();
        let mut x = vec![0.0; n * c];
        for (i, p) in self.points.iter().enumerate() {
            if p.matched || self.inpainting.nearest[i] {
                let t = self.source_faces[p.face as usize];
                let dst = &mut x[i * c..(i + 1) * c];
                for k in 0..3 {
                    let b = p.barycentric[k];
                    let src = &values[t[k] as usize * c..(t[k] as usize + 1) * c];
                    for (d, &s) in dst.iter_mut().zip(src) {
                        *d += b * s;
                    }
                }
            }
        }
        let (it, unconverged) = self.inpainting.solve(&mut x, c, self.params.cg_tolerance)?;
        self.stats.0 = self.stats.0.max(it);
        self.stats.1 += unconverged;
        if self.params.smoothing_passes > 0 {
            self.smooth(&mut x, c);
        }
        Ok(x)
    }

    /// The smoothing passes over the inpainted vertices and their neighbours.
    fn smooth(&self, x: &mut [f64], c: usize) {
        let n = self.points.len();
        let nb = &self.neighbours;
        let mut active = vec![false; n];
        for i in 0..n {
            if self.inpainting.unknown[i].is_some() {
                active[i] = true;
                for &j in &nb[i] {
                    active[j as usize] = true;
                }
            }
        }
        let a = self.params.smoothing_alpha;
        for _ in 0..self.params.smoothing_passes {
            let prev = x.to_vec();
            for i in (0..n).filter(|&i| active[i] && !nb[i].is_empty()) {
                let inv = 1.0 / nb[i].len() as f64;
                for col in 0..c {
                    let mean: f64 = nb[i]
                        .iter()
                        .map(|&j| prev[j as usize * c + col])
                        .sum::<f64>()
                        * inv;
                    x[i * c + col] = (1.0 - a) * prev[i * c + col] + a * mean;
                }
            }
        }
    }

    fn basis(&mut self, b: &Basis) -> Result<Basis, TransferError> {
        let c = 3 * b.n_components();
        let n = self.points.len();
        let x = self.channel(&b.to_f64_vec(), c)?;
        Ok(match b.data() {
            BasisData::F32(_) => {
                Basis::from_f32(n, b.n_components(), x.iter().map(|&v| v as f32).collect())?
            }
            BasisData::F64(_) => Basis::from_f64(n, b.n_components(), x)?,
        })
    }

    fn points3(&mut self, p: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, TransferError> {
        let flat: Vec<f64> = p.iter().flatten().copied().collect();
        Ok(self
            .channel(&flat, 3)?
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect())
    }

    /// Skin weights transferred, clamped and renormalised; returns the clamped count.
    fn weights(&mut self, w: &CsMat<f64>) -> Result<(CsMat<f64>, usize), TransferError> {
        let k = w.cols();
        let mut dense = vec![0.0; w.rows() * k];
        for (v, (r, c)) in w.iter() {
            dense[r * k + c] += *v;
        }
        let x = self.channel(&dense, k)?;
        let mut t = TriMat::new((self.points.len(), k));
        let mut clamped = 0;
        for (i, row) in x.chunks_exact(k).enumerate() {
            clamped += row.iter().filter(|&&v| v < 0.0).count();
            let sum: f64 = row.iter().map(|&v| v.max(0.0)).sum();
            if !(sum > 0.0 && sum.is_finite()) {
                return Err(TransferError::WeightSum(i));
            }
            for (j, &v) in row.iter().enumerate() {
                if v > 0.0 {
                    t.add_triplet(i, j, v / sum);
                }
            }
        }
        Ok((t.to_csr(), clamped))
    }

    /// Regions: matched vertices take the regions of their dominant corner, nearest-filled
    /// ones too, inpainted ones those whose indicator is at least 1/2.
    fn regions(
        &mut self,
        regions: &BTreeMap<String, Vec<u32>>,
        n_source: usize,
    ) -> Result<BTreeMap<String, Vec<u32>>, TransferError> {
        let names: Vec<&String> = regions.keys().collect();
        let r = names.len();
        let mut ind = vec![0.0; n_source * r];
        for (ri, name) in names.iter().enumerate() {
            for &v in &regions[*name] {
                if let Some(x) = ind.get_mut(v as usize * r + ri) {
                    *x = 1.0;
                }
            }
        }
        let x = self.channel(&ind, r)?;
        let mut out: Vec<Vec<u32>> = vec![Vec::new(); r];
        for (i, p) in self.points.iter().enumerate() {
            if p.matched || self.inpainting.nearest[i] {
                let t = self.source_faces[p.face as usize];
                let b = p.barycentric;
                let k = (0..3).fold(0, |best, k| if b[k] > b[best] { k } else { best });
                let src = t[k] as usize;
                for (ri, list) in out.iter_mut().enumerate() {
                    if ind[src * r + ri] == 1.0 {
                        list.push(i as u32);
                    }
                }
            } else {
                for (ri, list) in out.iter_mut().enumerate() {
                    if x[i * r + ri] >= 0.5 {
                        list.push(i as u32);
                    }
                }
            }
        }
        Ok(names.into_iter().cloned().zip(out).collect())
    }

    fn report(&self, clamped_weights: usize, regressor: Option<RegressorReport>) -> TransferReport {
        let matched = self.points.iter().filter(|p| p.matched).count();
        let nearest_filled = self.inpainting.nearest.iter().filter(|&&x| x).count();
        TransferReport {
            vertices: self.points.len(),
            matched,
            inpainted: self.inpainting.q_uu.rows(),
            nearest_filled,
            components: self.inpainting.components,
            components_without_match: self.inpainting.components_without_match,
            max_distance: self.max_distance,
            max_cg_iterations: self.stats.0,
            cg_unconverged: self.stats.1,
            clamped_weights,
            regressor,
        }
    }

    /// The interpolation rows of the matched and nearest-filled vertices (`N_t x N_s`), for the
    /// base regressor.
    fn interpolation(&self, n_source: usize) -> CsMat<f64> {
        let mut t = TriMat::new((self.points.len(), n_source));
        for (i, p) in self.points.iter().enumerate() {
            if p.matched || self.inpainting.nearest[i] {
                let f = self.source_faces[p.face as usize];
                for k in 0..3 {
                    if p.barycentric[k] != 0.0 {
                        t.add_triplet(i, f[k] as usize, p.barycentric[k]);
                    }
                }
            }
        }
        t.to_csr()
    }
}

/// Skin weights only: `weights` (`N_s x K`) of the source mesh transferred onto the target
/// (steps 1 to 4).
///
/// ```
/// use rig::transfer::{transfer_weights, TransferParams};
/// let head = rig::procedural::builtin_head();
/// let (w, report) = transfer_weights(
///     (head.template(), head.faces()), head.skin_weights(),
///     (head.template(), head.faces()), &TransferParams::default(),
/// ).unwrap();
/// assert_eq!(report.inpainted, 0);
/// assert_eq!(w.rows(), head.n_vertices());
/// ```
pub fn transfer_weights(
    source: (&[[f64; 3]], &[[u32; 3]]),
    weights: &CsMat<f64>,
    target: (&[[f64; 3]], &[[u32; 3]]),
    params: &TransferParams,
) -> Result<(CsMat<f64>, TransferReport), TransferError> {
    if weights.rows() != source.0.len() {
        return Err(TransferError::Size {
            what: "source skin weights",
            expected: source.0.len(),
            found: weights.rows(),
        });
    }
    let mut t = Transfer::new(source, target, params)?;
    let (w, clamped) = t.weights(weights)?;
    Ok((w, t.report(clamped, None)))
}

/// The whole rig of `source` transferred onto the target mesh (`positions`, `faces`, optional
/// per-corner `uvs` of the target): every channel through the same map, the target positions as
/// the template, the regressor refitted to the source's skeleton.
pub fn transfer_rig(
    source: &HeadModel,
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    uvs: Option<UvLayout>,
    params: &TransferParams,
) -> Result<(HeadModel, TransferReport), TransferError> {
    let mut t = Transfer::new(
        (source.template(), source.faces()),
        (&positions, &faces),
        params,
    )?;
    let shape_basis = t.basis(source.shape_basis())?;
    let expression_basis = t.basis(source.expression_basis())?;
    let pose_basis = t.basis(source.pose_basis())?;
    let (skin_weights, clamped) = t.weights(source.skin_weights())?;
    let regions = t.regions(source.regions(), source.n_vertices())?;
    let eyelids = match source.eyelids() {
        Some(e) => Some(Eyelids {
            left: t.points3(&e.left)?,
            right: t.points3(&e.right)?,
        }),
        None => None,
    };
    let mut base = carry_regressor(
        &t.interpolation(source.n_vertices()),
        source.joint_regressor(),
    )?;
    // A joint none of whose source vertices is near a matched target vertex starts from the
    // target vertex nearest its rest position.
    let empty: Vec<usize> = base
        .outer_iterator()
        .enumerate()
        .filter(|(_, r)| r.nnz() == 0)
        .map(|(k, _)| k)
        .collect();
    if !empty.is_empty() {
        let mut tri = TriMat::new((base.rows(), base.cols()));
        for (k, row) in base.outer_iterator().enumerate() {
            for (i, &w) in row.iter() {
                tri.add_triplet(k, i, w);
            }
        }
        for k in empty {
            let j = source.rest_joints()[k];
            let nearest = (0..positions.len()).min_by(|&a, &b| {
                let d = |i: usize| {
                    let p = positions[i];
                    (p[0] - j[0]).powi(2) + (p[1] - j[1]).powi(2) + (p[2] - j[2]).powi(2)
                };
                d(a).total_cmp(&d(b)).then(a.cmp(&b))
            });
            if let Some(i) = nearest {
                tri.add_triplet(k, i, 1.0);
            }
        }
        base = tri.to_csr();
    }
    let (joint_regressor, fit) = fit_regressor(
        &base,
        &positions,
        &shape_basis,
        &expression_basis,
        &JointTargets::of(source),
        &params.regressor,
    )?;
    let report = t.report(clamped, Some(fit));
    let model = HeadModel::new(HeadModelParts {
        template: positions,
        shape_basis,
        expression_basis,
        pose_basis,
        joint_regressor,
        parents: source.parents().to_vec(),
        skin_weights,
        faces,
        uvs,
        regions,
        eyelids,
    })?;
    Ok((model, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshcore::generate;

    #[test]
    fn unmatched_vertices_are_inpainted_smoothly_between_matched_values() {
        // Source: a flat 8 x 8 grid over [0, 8]^2 whose weights blend from joint 0 to joint 1
        // along x.
        let (sv, sf) = generate::grid(8, 8);
        let n = sv.len();
        let mut w = TriMat::new((n, 2));
        for (i, p) in sv.iter().enumerate() {
            let t = p[0] / 8.0;
            w.add_triplet(i, 0, 1.0 - t);
            w.add_triplet(i, 1, t);
        }
        let w: CsMat<f64> = w.to_csr();
        // Target: the same grid, its columns x = 3, 4, 5 lifted far off the source.
        let tv: Vec<[f64; 3]> = sv
            .iter()
            .map(|p| {
                let lift = if (2.5..5.5).contains(&p[0]) { 4.0 } else { 0.0 };
                [p[0], p[1], p[2] + lift]
            })
            .collect();
        let (out, r) =
            transfer_weights((&sv, &sf), &w, (&tv, &sf), &TransferParams::default()).unwrap();
        assert!(r.inpainted > 0 && r.matched > 0);
        assert_eq!(r.matched + r.inpainted, n);
        assert_eq!(r.cg_unconverged, 0);
        for (i, row) in out.outer_iterator().enumerate() {
            let s: f64 = row.data().iter().sum();
            assert!((s - 1.0).abs() < 1e-12);
            // Inpainted weights stay between the matched neighbours' values.
            let w1 = out.get(i, 1).copied().unwrap_or(0.0);
            assert!((-1e-9..=1.0 + 1e-9).contains(&w1), "{i}: {w1}");
        }
    }

    #[test]
    fn a_component_far_from_the_source_takes_its_nearest_values_and_is_reported() {
        let (sv, sf) = generate::grid(4, 4);
        let n = sv.len();
        let mut w = TriMat::new((n, 1));
        for i in 0..n {
            w.add_triplet(i, 0, 1.0);
        }
        let w: CsMat<f64> = w.to_csr();
        let mut tv = sv.clone();
        let mut tf = sf.clone();
        let off = tv.len() as u32;
        tv.extend(sv.iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
        tf.extend(sf.iter().map(|t| t.map(|i| i + off)));
        let (out, r) =
            transfer_weights((&sv, &sf), &w, (&tv, &tf), &TransferParams::default()).unwrap();
        assert_eq!(r.components, 2);
        assert_eq!(r.components_without_match, 1);
        assert_eq!(r.nearest_filled, n);
        assert_eq!(out.rows(), 2 * n);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (sv, sf) = generate::grid(3, 3);
        let w = CsMat::new((2, 1), vec![0, 1, 2], vec![0, 0], vec![1.0, 1.0]);
        assert!(matches!(
            transfer_weights((&sv, &sf), &w, (&sv, &sf), &TransferParams::default()),
            Err(TransferError::Size { .. })
        ));
        let mut tv = sv.clone();
        tv.push([5.0, 5.0, 5.0]);
        let n = sv.len();
        let mut wt = TriMat::new((n, 1));
        for i in 0..n {
            wt.add_triplet(i, 0, 1.0);
        }
        assert!(matches!(
            transfer_weights((&sv, &sf), &wt.to_csr(), (&tv, &sf), &TransferParams::default()),
            Err(TransferError::Unreferenced(i)) if i == n
        ));
        let p = TransferParams {
            max_normal_angle_deg: f64::NAN,
            ..TransferParams::default()
        };
        assert!(matches!(
            transfer_weights((&sv, &sf), &wt.to_csr(), (&sv, &sf), &p),
            Err(TransferError::Parameter { .. })
        ));
        // An absurd pass count is refused before any work.
        let p = TransferParams {
            smoothing_passes: 1_000_000_000,
            ..TransferParams::default()
        };
        assert!(matches!(
            transfer_weights((&sv, &sf), &wt.to_csr(), (&sv, &sf), &p),
            Err(TransferError::Parameter {
                name: "smoothing_passes",
                ..
            })
        ));
    }
}
