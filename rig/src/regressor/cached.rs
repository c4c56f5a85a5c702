//! The fast path of the regressor fit: per-joint factorisations of the original model's basis
//! constraints, computed once and reused by every later fit of a rig carried from that model,
//! whatever the correction did to the vertices.
//!
//! A vertex of the original model *survives* in the current rig when a row of the composed
//! provenance is exactly that vertex; survivors carry the original basis rows bit for bit. For
//! joint `k` the factor holds a support `S` of original vertices (the base row first, then the
//! nearest) with weights `w`, and `R`, an orthonormal basis (rows) of the span of the constant
//! and basis constraint rows on `S`, scaled by `w^1/2`. The fitted row is
//! `y = x0 + W^1/2 d` on `S` placed at the survivors, where `x0` is the original regressor row:
//! `x0` already meets the constant and every basis constraint (those are the targets), so `d`
//! must stay in the null space of `R`. Lost support vertices are grouped into clusters by the
//! output vertices made from them (a collapse merges two or three): on a cluster `y` must be a
//! combination of those merged rows of the provenance (then placed on them), which is a few
//! linear constraints per cluster (one for a merged pair), and `y = 0` on a lost vertex whose
//! merged rows reach outside the support. `d` must also restore the three template
//! constraints. The smallest such `d` is `Pi M^T l` with `Pi = I - R^T R`, `M` the cluster
//! constraints and the (normalised) template rows, and `l` the solution of the small system
//! `(M Pi M^T) l = b`, of the size of those constraints plus three: a fit costs a few products
//! with `R` and that system instead of a new factorisation. Up to two rounds of iterative
//! refinement follow; a row that is still not within the tolerance takes the general path.

use super::{
    check_inputs, finish, fit_joint, fit_rows, max_abs, nearest_to_base, weighted_support,
    Constraints, JointFit, JointTargets, PivotedCholesky, RegressorError, RegressorParams,
    RegressorReport, PIVOT_TOLERANCE,
};
use crate::model::{Basis, BasisData, HeadModel};
use nalgebra::{DMatrix, DVector, Vector3};
use rayon::prelude::*;
use sprs::CsMat;

/// One joint's factorisation (see the module docs).
#[derive(Debug, Clone)]
struct JointFactor {
    /// Support vertices, original indices.
    support: Vec<usize>,
    /// Square roots of their weights.
    sqrt_w: Vec<f64>,
    /// The norms that scaled the constant and basis rows (columns already scaled by `sqrt_w`)
    /// to unit length.
    row_norms: Vec<f64>,
    /// The factor of the scaled rows' Gram matrix `a a^T`.
    gram: PivotedCholesky,
    /// `L^-1 a_P`: orthonormal rows spanning the kept scaled rows (`rank x |support|`).
    r: DMatrix<f64>,
}

impl JointFactor {
    fn bytes(&self) -> usize {
        8 * (self.r.len() + self.sqrt_w.len() + self.support.len() + self.row_norms.len())
            + self.gram.bytes()
    }
}

/// The basis-constraint factorisations of one original model, per joint, built on first need.
/// Keep one per original model across calls (a training loop, the iterations of
/// [`crate::rerig::rerig_loop`]); a cache handed another model is reset.
///
/// ```
/// let cache = rig::regressor::RegressorCache::new();
/// assert_eq!(cache.factored_joints(), 0);
/// ```
#[derive(Debug, Clone, Default)]
pub struct RegressorCache {
    /// What identifies the model the factors belong to (vertex count, component counts and the
    /// template's coordinate sum).
    key: Option<(usize, usize, usize, u64)>,
    joints: Vec<Option<JointFactor>>,
}

impl RegressorCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Joints with a factorisation.
    pub fn factored_joints(&self) -> usize {
        self.joints.iter().filter(|j| j.is_some()).count()
    }

    /// The bytes the factorisations hold.
    pub fn bytes(&self) -> usize {
        self.joints.iter().flatten().map(JointFactor::bytes).sum()
    }

    fn key_of(m: &HeadModel) -> (usize, usize, usize, u64) {
        let sum: f64 = m.template().iter().flatten().sum();
        (m.n_vertices(), m.n_shape(), m.n_expression(), sum.to_bits())
    }

    fn prepare(&mut self, m: &HeadModel) {
        let key = Self::key_of(m);
        if self.key != Some(key) {
            self.key = Some(key);
            self.joints = vec![None; m.n_joints()];
        }
    }
}

/// The support and weights of joint `k`'s first general attempt, on the original model.
fn support_of(
    m: &HeadModel,
    base: &[(usize, f64)],
    n_constraints: usize,
) -> (Vec<usize>, Vec<f64>) {
    let n = m.n_vertices();
    let size = (2 * n_constraints).max(base.len() + n_constraints).min(n);
    weighted_support(base, &nearest_to_base(m.template(), base), size)
}

fn basis_row(b: &Basis, i: usize, out: &mut [f64]) {
    let w = 3 * b.n_components();
    match b.data() {
        BasisData::F64(d) => out.copy_from_slice(&d[i * w..(i + 1) * w]),
        BasisData::F32(d) => {
            for (o, &x) in out.iter_mut().zip(&d[i * w..(i + 1) * w]) {
                *o = f64::from(x);
            }
        }
    }
}

fn factor(m: &HeadModel, base: &[(usize, f64)]) -> JointFactor {
    let (s, e) = (m.n_shape(), m.n_expression());
    let rows = 1 + 3 * (s + e);
    let (support, weights) = support_of(m, base, rows + 3);
    let sqrt_w: Vec<f64> = weights.iter().map(|w| w.sqrt()).collect();
    let mut a = DMatrix::<f64>::zeros(rows, support.len());
    let mut col = vec![0.0; rows];
    for (j, &i) in support.iter().enumerate() {
        col[0] = 1.0;
        basis_row(m.shape_basis(), i, &mut col[1..1 + 3 * s]);
        basis_row(m.expression_basis(), i, &mut col[1 + 3 * s..]);
        for (dst, &x) in a.column_mut(j).iter_mut().zip(&col) {
            *dst = x * sqrt_w[j];
        }
    }
    let mut row_norms = Vec::with_capacity(rows);
    for r in 0..rows {
        let n = a.row(r).norm();
        row_norms.push(n);
        a.row_mut(r).scale_mut(if n > 0.0 { 1.0 / n } else { 0.0 });
    }
    let g = &a * a.transpose();
    let gram = PivotedCholesky::new(&g, PIVOT_TOLERANCE);
    let r = gram.whiten_rows(&a);
    JointFactor {
        support,
        sqrt_w,
        row_norms,
        gram,
        r,
    }
}

/// `R X` for a column-major `R` (`r x s`) and `X` with `C` columns (`s x C`): one pass over
/// `R`'s columns, each contiguous.
fn r_times<const C: usize>(r: &DMatrix<f64>, x: &DMatrix<f64>) -> DMatrix<f64> {
    let rows = r.nrows();
    let mut out = DMatrix::<f64>::zeros(rows, C);
    let data = r.as_slice();
    let mut acc = vec![[0.0; C]; rows];
    for j in 0..r.ncols() {
        let w: [f64; C] = std::array::from_fn(|a| x[(j, a)]);
        if w.iter().all(|&v| v == 0.0) {
            continue;
        }
        for (o, &v) in acc.iter_mut().zip(&data[j * rows..(j + 1) * rows]) {
            for a in 0..C {
                o[a] += w[a] * v;
            }
        }
    }
    for (i, o) in acc.iter().enumerate() {
        for a in 0..C {
            out[(i, a)] = o[a];
        }
    }
    out
}

/// `R^T v` for a column-major `R`: one dot product per (contiguous) column.
fn r_tr_times(r: &DMatrix<f64>, v: &DVector<f64>) -> DVector<f64> {
    let rows = r.nrows();
    let v = v.as_slice();
    DVector::from_iterator(
        r.ncols(),
        r.as_slice()
            .chunks_exact(rows.max(1))
            .map(|col| dot4(col, v)),
    )
}

/// A dot product in four interleaved partial sums (a fixed order: the same bits every call).
fn dot4(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            s[i] += x[i] * y[i];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// An output vertex made from lost support vertices only (and possibly survivors): its row of
/// the composed provenance, split by kind.
#[derive(Debug, Clone)]
struct MergedRow {
    /// The output vertex.
    output: usize,
    /// Its entries on lost support positions.
    lost: Vec<(usize, f64)>,
    /// Its entries on surviving support vertices, by their output index.
    survivors: Vec<(usize, f64)>,
}

/// Lost support positions joined by the output vertices made from them: the fitted row may
/// take, on the cluster's positions, any combination of its merged rows, and nothing else.
#[derive(Debug, Clone)]
struct Cluster {
    /// Support positions, ascending.
    positions: Vec<usize>,
    /// The merged rows over them whose every source vertex is in the support.
    rows: Vec<MergedRow>,
}

/// A constraint of the correction on lost positions: `sum g_i d[pos_i] = rhs`, unit norm.
#[derive(Debug, Clone)]
struct LostConstraint {
    entries: Vec<(usize, f64)>,
    /// The value the base row needs (`-n . x0`, scaled with the row).
    base_rhs: f64,
    cluster: usize,
}

/// The lost support positions of one joint grouped into clusters (see [`Cluster`]).
fn clusters(
    f: &JointFactor,
    cur: &[Option<usize>],
    position: &std::collections::HashMap<usize, usize>,
    columns: &CsMat<f64>,
    rows: &CsMat<f64>,
) -> Vec<Cluster> {
    let s = cur.len();
    // Usable merged rows touching each lost position.
    let mut touching: Vec<Vec<usize>> = vec![Vec::new(); s];
    let mut merged: Vec<MergedRow> = Vec::new();
    let mut seen = std::collections::HashMap::<usize, Option<usize>>::new();
    for j in (0..s).filter(|&j| cur[j].is_none()) {
        let Some(col) = columns.outer_view(f.support[j]) else {
            continue;
        };
        for (i, _) in col.iter() {
            let id = *seen.entry(i).or_insert_with(|| {
                let row = rows.outer_view(i)?;
                let mut m = MergedRow {
                    output: i,
                    lost: Vec::new(),
                    survivors: Vec::new(),
                };
                for (v, &x) in row.iter() {
                    let &p = position.get(&v)?;
                    match cur[p] {
                        Some(o) => m.survivors.push((o, x)),
                        None => m.lost.push((p, x)),
                    }
                }
                merged.push(m);
                Some(merged.len() - 1)
            });
            if let Some(id) = id {
                touching[j].push(id);
            }
        }
    }
    // Breadth first over lost positions through shared merged rows.
    let mut cluster_of = vec![usize::MAX; s];
    let mut out = Vec::new();
    for start in (0..s).filter(|&j| cur[j].is_none()) {
        if cluster_of[start] != usize::MAX {
            continue;
        }
        let id = out.len();
        let mut positions = vec![start];
        let mut row_ids: Vec<usize> = Vec::new();
        cluster_of[start] = id;
        let mut at = 0;
        while at < positions.len() {
            let j = positions[at];
            at += 1;
            for &r in &touching[j] {
                if !row_ids.contains(&r) {
                    row_ids.push(r);
                }
                for &(p, _) in &merged[r].lost {
                    if cluster_of[p] == usize::MAX {
                        cluster_of[p] = id;
                        positions.push(p);
                    }
                }
            }
        }
        positions.sort_unstable();
        row_ids.sort_unstable();
        out.push(Cluster {
            positions,
            rows: row_ids.into_iter().map(|r| merged[r].clone()).collect(),
        });
    }
    out
}

/// The merged rows of a cluster as a dense `rows x positions` matrix.
fn cluster_matrix(c: &Cluster) -> DMatrix<f64> {
    let mut q = DMatrix::<f64>::zeros(c.rows.len(), c.positions.len());
    for (r, row) in c.rows.iter().enumerate() {
        for &(p, x) in &row.lost {
            let at = c
                .positions
                .binary_search(&p)
                .expect("a row's lost entries are in its cluster");
            q[(r, at)] = x;
        }
    }
    q
}

/// The constraints a cluster puts on the fitted row `y = x0 + W^1/2 d`: `y` restricted to the
/// cluster must be a combination of its merged rows, so orthogonal to their null space.
fn cluster_constraints(
    f: &JointFactor,
    x0: &[f64],
    c: &Cluster,
    id: usize,
    out: &mut Vec<LostConstraint>,
) {
    let q = cluster_matrix(c);
    let k = c.positions.len();
    let null: Vec<Vec<f64>> = if c.rows.is_empty() {
        (0..k)
            .map(|i| (0..k).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
            .collect()
    } else if k == 2 && c.rows.len() == 1 {
        vec![vec![q[(0, 1)], -q[(0, 0)]]]
    } else {
        let e = nalgebra::SymmetricEigen::new(q.tr_mul(&q));
        let top = e.eigenvalues.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        (0..k)
            .filter(|&i| e.eigenvalues[i].abs() <= 1e-12 * top)
            .map(|i| e.eigenvectors.column(i).iter().copied().collect())
            .collect()
    };
    for n in null {
        let entries: Vec<(usize, f64)> = c
            .positions
            .iter()
            .zip(&n)
            .filter(|e| *e.1 != 0.0)
            .map(|(&p, &x)| (p, x * f.sqrt_w[p]))
            .collect();
        let norm = entries.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let base: f64 = c.positions.iter().zip(&n).map(|(&p, &x)| x * x0[p]).sum();
        out.push(LostConstraint {
            entries: entries.into_iter().map(|(p, x)| (p, x / norm)).collect(),
            base_rhs: -base / norm,
            cluster: id,
        });
    }
}

/// The correction of one fit (see the module docs): the smallest `d` with `R d = rho`, the
/// lost constraints met with their right-hand sides `lost_rhs`, and `u^T d = want` for the
/// three template columns `u` (unit norm). `None` when the result is not finite.
fn correction(
    f: &JointFactor,
    rho: &DVector<f64>,
    lost: &[LostConstraint],
    lost_rhs: &[f64],
    u: &DMatrix<f64>,
    want: &Vector3<f64>,
) -> Option<DVector<f64>> {
    let l = lost.len();
    let r = f.r.nrows();
    // The part along the rows, then the rest in their null space: d = R^T rho + Pi M^T lambda.
    let along = if rho.iter().all(|&x| x == 0.0) {
        DVector::zeros(f.r.ncols())
    } else {
        r_tr_times(
            &f.r,
            &DVector::from_iterator(rho.len(), rho.iter().copied()),
        )
    };
    let mut rl = DMatrix::<f64>::zeros(r, l);
    for (t, c) in lost.iter().enumerate() {
        let mut col = rl.column_mut(t);
        for &(p, g) in &c.entries {
            col.axpy(g, &f.r.column(p), 1.0);
        }
    }
    let ru = r_times::<3>(&f.r, u);
    let mut k = DMatrix::<f64>::zeros(l + 3, l + 3);
    // Through an explicit transpose, so both products are blocked matrix products.
    let rlt = rl.transpose();
    let rl_rl = &rlt * &rl;
    let rl_ru = &rlt * &ru;
    let uu = u.tr_mul(u) - ru.tr_mul(&ru);
    for i in 0..l {
        for j in 0..l {
            k[(i, j)] = -rl_rl[(i, j)];
        }
        for a in 0..3 {
            let mu: f64 = lost[i].entries.iter().map(|&(p, g)| g * u[(p, a)]).sum();
            k[(i, l + a)] = mu - rl_ru[(i, a)];
            k[(l + a, i)] = mu - rl_ru[(i, a)];
        }
    }
    // M M^T on the lost rows: rows of different clusters share no position.
    let mut start = 0;
    while start < l {
        let mut end = start;
        while end < l && lost[end].cluster == lost[start].cluster {
            end += 1;
        }
        for i in start..end {
            for j in start..end {
                let dot: f64 = lost[i]
                    .entries
                    .iter()
                    .filter_map(|&(p, a)| {
                        lost[j]
                            .entries
                            .iter()
                            .find(|e| e.0 == p)
                            .map(|&(_, b)| a * b)
                    })
                    .sum();
                k[(i, j)] += dot;
            }
        }
        start = end;
    }
    for a in 0..3 {
        for b in 0..3 {
            k[(l + a, l + b)] = 0.5 * (uu[(a, b)] + uu[(b, a)]);
        }
    }
    let mut rhs = vec![0.0; l + 3];
    for (i, c) in lost.iter().enumerate() {
        let at: f64 = c.entries.iter().map(|&(p, g)| g * along[p]).sum();
        rhs[i] = lost_rhs[i] - at;
    }
    let ua = u.tr_mul(&along);
    for a in 0..3 {
        rhs[l + a] = want[a] - ua[a];
    }
    let kf = PivotedCholesky::new(&k, PIVOT_TOLERANCE);
    let lambda = kf.solve(&rhs);
    // M^T lambda, then its projection.
    let mut mt = u * Vector3::new(lambda[l], lambda[l + 1], lambda[l + 2]);
    for (c, &lam) in lost.iter().zip(&lambda) {
        for &(p, g) in &c.entries {
            mt[p] += g * lam;
        }
    }
    let rmt = r_times::<1>(
        &f.r,
        &DMatrix::from_column_slice(mt.len(), 1, mt.as_slice()),
    );
    let rmt = DVector::from_column_slice(rmt.as_slice());
    let projected = &mt - r_tr_times(&f.r, &rmt);
    let d = along + projected;
    d.iter().all(|x| x.is_finite()).then_some(d)
}

/// The fitted row on the output vertices for `y` on the support: survivors take their value,
/// each cluster the combination of its merged rows that reproduces `y` there (least squares),
/// less what those rows put on survivors.
fn place(y: &[f64], cur: &[Option<usize>], clusters: &[Cluster]) -> Vec<(usize, f64)> {
    let mut row: std::collections::BTreeMap<usize, f64> = cur
        .iter()
        .zip(y)
        .filter_map(|(i, &w)| i.map(|i| (i, w)))
        .collect();
    for c in clusters.iter().filter(|c| !c.rows.is_empty()) {
        let q = cluster_matrix(c);
        let yc = DVector::from_iterator(c.positions.len(), c.positions.iter().map(|&p| y[p]));
        let Ok(coef) = q.transpose().svd(true, true).solve(&yc, 1e-14) else {
            continue;
        };
        for (m, &a) in c.rows.iter().zip(coef.iter()) {
            *row.entry(m.output).or_insert(0.0) += a;
            for &(o, x) in &m.survivors {
                *row.entry(o).or_insert(0.0) -= a * x;
            }
        }
    }
    row.into_iter().filter(|e| e.1 != 0.0).collect()
}

/// One joint through its factor; `None` when the cached path is not exact.
#[allow(clippy::too_many_arguments)]
fn fit_cached(
    f: &JointFactor,
    c: &Constraints<'_>,
    k: usize,
    base0: &[(usize, f64)],
    survivor: &[Option<usize>],
    columns: &CsMat<f64>,
    rows: &CsMat<f64>,
    params: &RegressorParams,
) -> Option<(Vec<(usize, f64)>, JointFit)> {
    let cur: Vec<Option<usize>> = f
        .support
        .iter()
        .map(|&v| survivor.get(v).copied().flatten())
        .collect();
    let t = c.target(k);
    // The base row sits on the first |base0| support vertices (support_of puts them first).
    let x0: Vec<f64> = (0..f.support.len())
        .map(|j| base0.get(j).map_or(0.0, |e| e.1))
        .collect();
    let row0 = place(&x0, &cur, &[]);
    let r0 = c.residual(&row0, &t);
    let base_residual = max_abs(&r0);
    let mut fit = JointFit::start(k, row0.len(), base_residual, params.tolerance, true);
    if fit.exact && cur[..base0.len()].iter().all(Option::is_some) {
        return Some(finish(row0, fit));
    }
    let position: std::collections::HashMap<usize, usize> =
        f.support.iter().enumerate().map(|(j, &v)| (v, j)).collect();
    let groups = clusters(f, &cur, &position, columns, rows);
    let mut lost = Vec::new();
    for (id, g) in groups.iter().enumerate() {
        cluster_constraints(f, &x0, g, id, &mut lost);
    }
    let s = f.support.len();
    // Positions for the template rows: a survivor's own; on a cluster, any `X` with
    // `Q X = T~` on its merged rows (the smallest), since the fitted row there is `Q^T c` and
    // contributes `c . T~`; zero where the row must vanish.
    let mut positions: Vec<[f64; 3]> = cur
        .iter()
        .map(|i| i.map_or([0.0; 3], |i| c.template[i]))
        .collect();
    for g in groups.iter().filter(|g| !g.rows.is_empty()) {
        let q = cluster_matrix(g);
        // The part of each merged row's position that comes from the cluster (its survivors'
        // share taken out): consistent with the source positions, so `Q X = T~` is solvable.
        let tq = DMatrix::from_fn(g.rows.len(), 3, |r, a| {
            let m = &g.rows[r];
            let from_survivors: f64 = m.survivors.iter().map(|&(o, x)| x * c.template[o][a]).sum();
            c.template[m.output][a] - from_survivors
        });
        let x = q.svd(true, true).solve(&tq, 1e-14).ok()?;
        for (at, &p) in g.positions.iter().enumerate() {
            positions[p] = [x[(at, 0)], x[(at, 1)], x[(at, 2)]];
        }
    }
    let mut u = DMatrix::<f64>::zeros(s, 3);
    let mut lost_template = [0.0; 3];
    for j in 0..s {
        for a in 0..3 {
            u[(j, a)] = f.sqrt_w[j] * positions[j][a];
            if cur[j].is_none() {
                lost_template[a] += x0[j] * positions[j][a];
            }
        }
    }
    let mut u_norms = [0.0; 3];
    for (a, n) in u_norms.iter_mut().enumerate() {
        *n = u.column(a).norm();
        if *n == 0.0 {
            return None;
        }
        u.column_mut(a).scale_mut(1.0 / *n);
    }
    let rank = f.gram.rank();
    let mut y = x0.clone();
    // The template residual of the row on the survivors (the lost positions carry their base
    // weight in `y` until the first correction moves it onto merged rows or removes it).
    let mut want = Vector3::new(
        -(r0[1] + lost_template[0]) / u_norms[0],
        -(r0[2] + lost_template[1]) / u_norms[1],
        -(r0[3] + lost_template[2]) / u_norms[2],
    );
    let mut rho = DVector::<f64>::zeros(rank);
    let mut lost_rhs: Vec<f64> = lost.iter().map(|l| l.base_rhs).collect();
    let mut row = row0;
    for round in 0..3 {
        let d = correction(f, &rho, &lost, &lost_rhs, &u, &want)?;
        for (j, yj) in y.iter_mut().enumerate() {
            *yj += f.sqrt_w[j] * d[j];
        }
        row = place(&y, &cur, &groups);
        let res = c.residual(&row, &t);
        fit.solves = round + 1;
        fit.residual = max_abs(&res);
        if fit.residual <= params.tolerance {
            break;
        }
        // Refine: the same system for what is left. The scaled rows' residual, in the factor's
        // whitened coordinates, is `L^-1 (-r_P / n_P)`; the lost constraints are met already.
        let scaled: Vec<f64> = (0..f.row_norms.len())
            .map(|i| {
                let ci = if i == 0 { 0 } else { i + 3 };
                if f.row_norms[i] > 0.0 {
                    -res[ci] / f.row_norms[i]
                } else {
                    0.0
                }
            })
            .collect();
        rho = DVector::from_vec(f.gram.forward(&scaled));
        lost_rhs = vec![0.0; lost.len()];
        want = Vector3::new(
            -res[1] / u_norms[0],
            -res[2] / u_norms[1],
            -res[3] / u_norms[2],
        );
    }
    fit.support = s;
    fit.exact = fit.residual <= params.tolerance;
    fit.dependent_constraints = f.row_norms.len() - rank;
    if !fit.exact {
        return None;
    }
    Some(finish(row, fit))
}

/// [`super::fit_regressor`] for a rig carried from `original` by the composed `provenance`
/// (`N x N_0`), through the factorisations of `cache` where they apply (building those it
/// lacks), the general fit from `base` elsewhere. The same constraints and tolerance; the
/// report marks the rows that came from the cache.
#[allow(clippy::too_many_arguments)]
pub fn fit_regressor_cached(
    cache: &mut RegressorCache,
    original: &HeadModel,
    provenance: &CsMat<f64>,
    base: &CsMat<f64>,
    template: &[[f64; 3]],
    shape: &Basis,
    expression: &Basis,
    targets: &JointTargets,
    params: &RegressorParams,
) -> Result<(CsMat<f64>, RegressorReport), RegressorError> {
    let c = Constraints {
        template,
        shape,
        expression,
        targets,
    };
    check_inputs(base, &c)?;
    if provenance.cols() != original.n_vertices() || provenance.rows() != template.len() {
        return Err(RegressorError::Size {
            what: "composed provenance",
            expected: original.n_vertices(),
            found: provenance.cols(),
        });
    }
    let same_bases = original.n_shape() == shape.n_components()
        && original.n_expression() == expression.n_components()
        && original.n_joints() == base.rows();
    if !same_bases {
        return fit_with(base, &c, params);
    }
    let mut survivor: Vec<Option<usize>> = vec![None; original.n_vertices()];
    let rows = provenance.to_csr();
    for (i, row) in rows.outer_iterator().enumerate() {
        if row.nnz() == 1 && row.data()[0] == 1.0 {
            survivor[row.indices()[0]].get_or_insert(i);
        }
    }
    let reg = original.joint_regressor().to_csr();
    let base0: Vec<Vec<(usize, f64)>> = reg
        .outer_iterator()
        .map(|r| {
            r.iter()
                .map(|(i, &w)| (i, w))
                .filter(|e| e.1 != 0.0)
                .collect()
        })
        .collect();
    // Joints whose carried base row misses a constraint need a fit: factor them.
    cache.prepare(original);
    let carried = base.to_csr();
    let need: Vec<bool> = base0
        .iter()
        .enumerate()
        .map(|(k, row)| {
            if row.is_empty() || cache.joints[k].is_some() {
                return false;
            }
            let x: Vec<(usize, f64)> = carried
                .outer_view(k)
                .map(|r| r.iter().map(|(i, &w)| (i, w)).collect())
                .unwrap_or_default();
            max_abs(&c.residual(&x, &c.target(k))) > params.tolerance
        })
        .collect();
    let built: Vec<(usize, JointFactor)> = (0..base0.len())
        .into_par_iter()
        .filter(|&k| need[k])
        .map(|k| (k, factor(original, &base0[k])))
        .collect();
    for (k, f) in built {
        cache.joints[k] = Some(f);
    }
    let cache = &*cache;
    let columns = rows.to_csc();
    Ok(fit_rows(base, template.len(), |k, row| {
        if let Some(f) = &cache.joints[k]
            && let Some(done) = fit_cached(f, &c, k, &base0[k], &survivor, &columns, &rows, params)
        {
            return done;
        }
        fit_joint(&c, k, row, params)
    }))
}

fn fit_with(
    base: &CsMat<f64>,
    c: &Constraints<'_>,
    params: &RegressorParams,
) -> Result<(CsMat<f64>, RegressorReport), RegressorError> {
    Ok(fit_rows(base, c.template.len(), |k, row| {
        fit_joint(c, k, row, params)
    }))
}
