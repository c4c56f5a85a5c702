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
//! must stay in the null space of `R`, vanish where `y` must (a support vertex that did not
//! survive gets `y = 0`, so `d = -x0 / w^1/2` there) and restore the three template
//! constraints. The smallest such `d` is `Pi M^T l` with `Pi = I - R^T R`, `M` the rows of the
//! lost vertices and the (normalised) template rows, and `l` the solution of the small system
//! `(M Pi M^T) l = b`, of the size of the lost vertices plus three: a fit costs a few products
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

/// The correction of one fit (see the module docs): the smallest `d` with `R d = rho`,
/// `d_j = lost_values_j` at the lost support positions and `u^T d = want` for the three
/// template columns `u` (unit norm, zero at the lost positions). `None` when the small system
/// leaves a constraint unmet.
fn correction(
    f: &JointFactor,
    rho: &DVector<f64>,
    lost: &[usize],
    lost_values: &[f64],
    u: &DMatrix<f64>,
    want: &Vector3<f64>,
) -> Option<DVector<f64>> {
    let l = lost.len();
    // The part along the rows, then the rest in their null space: d = R^T rho + Pi M^T lambda.
    let along = f.r.tr_mul(rho);
    let rl = f.r.select_columns(lost);
    let ru = &f.r * u;
    let mut k = DMatrix::<f64>::zeros(l + 3, l + 3);
    let rl_rl = rl.tr_mul(&rl);
    let rl_ru = rl.tr_mul(&ru);
    let uu = u.tr_mul(u) - ru.tr_mul(&ru);
    for i in 0..l {
        for j in 0..l {
            k[(i, j)] = -rl_rl[(i, j)];
        }
        k[(i, i)] += 1.0;
        for a in 0..3 {
            k[(i, l + a)] = -rl_ru[(i, a)];
            k[(l + a, i)] = -rl_ru[(i, a)];
        }
    }
    for a in 0..3 {
        for b in 0..3 {
            k[(l + a, l + b)] = 0.5 * (uu[(a, b)] + uu[(b, a)]);
        }
    }
    let mut rhs = vec![0.0; l + 3];
    for (i, &j) in lost.iter().enumerate() {
        rhs[i] = lost_values[i] - along[j];
    }
    let ua = u.tr_mul(&along);
    for a in 0..3 {
        rhs[l + a] = want[a] - ua[a];
    }
    let kf = PivotedCholesky::new(&k, PIVOT_TOLERANCE);
    let lambda = kf.solve(&rhs);
    // M^T lambda, then its projection.
    let mut mt = u * Vector3::new(lambda[l], lambda[l + 1], lambda[l + 2]);
    for (i, &j) in lost.iter().enumerate() {
        mt[j] += lambda[i];
    }
    let projected = &mt - f.r.tr_mul(&(&f.r * &mt));
    let d = along + projected;
    d.iter().all(|x| x.is_finite()).then_some(d)
}

/// One joint through its factor; `None` when the cached path is not exact.
fn fit_cached(
    f: &JointFactor,
    c: &Constraints<'_>,
    k: usize,
    base0: &[(usize, f64)],
    survivor: &[Option<usize>],
    params: &RegressorParams,
) -> Option<(Vec<(usize, f64)>, JointFit)> {
    let cur: Vec<Option<usize>> = f
        .support
        .iter()
        .map(|&v| survivor.get(v).copied().flatten())
        .collect();
    let finish = |mut x: Vec<(usize, f64)>, fit: JointFit| {
        x.sort_by_key(|e| e.0);
        finish(x, fit)
    };
    let t = c.target(k);
    // The base row sits on the first |base0| support vertices (support_of puts them first).
    let x0: Vec<f64> = (0..f.support.len())
        .map(|j| base0.get(j).map_or(0.0, |e| e.1))
        .collect();
    let placed = |y: &[f64]| -> Vec<(usize, f64)> {
        cur.iter()
            .zip(y)
            .filter_map(|(i, &w)| i.map(|i| (i, w)))
            .filter(|e| e.1 != 0.0)
            .collect()
    };
    let row0 = placed(&x0);
    let r0 = c.residual(&row0, &t);
    let base_residual = max_abs(&r0);
    let mut fit = JointFit::start(k, row0.len(), base_residual, params.tolerance, true);
    if fit.exact && cur[..base0.len()].iter().all(Option::is_some) {
        return Some(finish(row0, fit));
    }
    let lost: Vec<usize> = (0..cur.len()).filter(|&j| cur[j].is_none()).collect();
    let lost_values: Vec<f64> = lost.iter().map(|&j| -x0[j] / f.sqrt_w[j]).collect();
    let s = f.support.len();
    let mut u = DMatrix::<f64>::zeros(s, 3);
    for (j, i) in cur.iter().enumerate() {
        if let Some(i) = *i {
            for a in 0..3 {
                u[(j, a)] = f.sqrt_w[j] * c.template[i][a];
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
    // The template residual of the row on the survivors; the basis rows are met by x0 itself.
    let mut want = Vector3::new(
        -r0[1] / u_norms[0],
        -r0[2] / u_norms[1],
        -r0[3] / u_norms[2],
    );
    let mut rho = DVector::<f64>::zeros(rank);
    let mut values = lost_values;
    let mut row = row0;
    for round in 0..3 {
        let d = correction(f, &rho, &lost, &values, &u, &want)?;
        for (j, yj) in y.iter_mut().enumerate() {
            *yj += f.sqrt_w[j] * d[j];
        }
        for &j in &lost {
            y[j] = 0.0;
        }
        row = placed(&y);
        let res = c.residual(&row, &t);
        fit.solves = round + 1;
        fit.residual = max_abs(&res);
        if fit.residual <= params.tolerance {
            break;
        }
        // Refine: the same system for what is left, with the lost entries kept at zero. The
        // scaled rows' residual, in the factor's whitened coordinates, is `L^-1 (-r_P / n_P)`.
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
        values = vec![0.0; lost.len()];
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
    for (i, row) in provenance.to_csr().outer_iterator().enumerate() {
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
    Ok(fit_rows(base, template.len(), |k, row| {
        if let Some(f) = &cache.joints[k]
            && let Some(done) = fit_cached(f, &c, k, &base0[k], &survivor, params)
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
