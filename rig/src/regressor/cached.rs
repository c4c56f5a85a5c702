//! The fast path of the regressor fit: per-joint factorisations of the original model's basis
//! constraints, computed once and reused by every later fit of a rig carried from that model.
//!
//! When every vertex of a joint's support in the original model survives in the current rig (a
//! row of the composed provenance that is exactly that vertex, as after split-only corrections),
//! the base row (the original regressor placed at the survivors) already meets the constant and
//! every basis constraint exactly, because survivors carry the original basis rows bit for bit:
//! only the three template constraints are off, by `J_k D` for the offsets `D` the support
//! took. The correction of smallest weighted norm that keeps the other constraints is then
//! `delta = W^1/2 Pi u c`, with `u = W^1/2 T'` on the support, `Pi` the projection onto the null
//! space of the (weighted, row-scaled) constant and basis rows, and `c` the solution of the 3 x 3
//! system `(u^T Pi u) c = -r`. `Pi` needs the factorisation of the Gram matrix of those rows on
//! the support, which depends on the original model only: [`RegressorCache`] keeps it, so a fit
//! costs a few products of the support's rows with three vectors instead of a new
//! factorisation. The support and weights are those of the general fit's first attempt
//! (`max(2 m, |base| + m)` nearest vertices in the original template). A fit that is not exact
//! this way, or a joint whose support lost a vertex (a collapse), takes the general path.

use super::{
    check_inputs, finish, fit_joint, fit_rows, max_abs, nearest_to_base, weighted_support,
    Constraints, JointFit, JointTargets, PivotedCholesky, RegressorError, RegressorParams,
    RegressorReport, PIVOT_TOLERANCE,
};
use crate::model::{Basis, BasisData, HeadModel};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rayon::prelude::*;
use sprs::CsMat;

/// One joint's factorisation (see the module docs).
#[derive(Debug, Clone)]
struct JointFactor {
    /// Support vertices, original indices.
    support: Vec<usize>,
    /// Square roots of their weights.
    sqrt_w: Vec<f64>,
    /// The constant and basis rows on the support, columns scaled by `sqrt_w`, rows to unit norm.
    a: DMatrix<f64>,
    /// The factor of `a a^T`.
    gram: PivotedCholesky,
}

impl JointFactor {
    fn bytes(&self) -> usize {
        8 * (self.a.len() + self.sqrt_w.len() + self.support.len()) + self.gram.bytes()
    }

    /// `G^+ (a v)` for a vector `v` on the support.
    fn solve_one(&self, v: &DVector<f64>) -> DVector<f64> {
        let av = &self.a * v;
        DVector::from_vec(self.gram.solve(av.as_slice()))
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
    for r in 0..rows {
        let n = a.row(r).norm();
        a.row_mut(r).scale_mut(if n > 0.0 { 1.0 / n } else { 0.0 });
    }
    let g = &a * a.transpose();
    JointFactor {
        support,
        sqrt_w,
        a,
        gram: PivotedCholesky::new(&g, PIVOT_TOLERANCE),
    }
}

/// Solves the symmetric 3 x 3 system by its pseudo-inverse (singular values below 1e-14 of the
/// largest dropped).
fn solve3(s: &Matrix3<f64>, r: &Vector3<f64>) -> Vector3<f64> {
    let svd = s.svd(true, true);
    svd.solve(r, 1e-14 * svd.singular_values.max())
        .unwrap_or_else(|_| Vector3::zeros())
}

/// One joint through its factor; `None` when the cached path does not apply or is not exact.
fn fit_cached(
    f: &JointFactor,
    c: &Constraints<'_>,
    k: usize,
    base0: &[(usize, f64)],
    survivor: &[Option<usize>],
    params: &RegressorParams,
) -> Option<(Vec<(usize, f64)>, JointFit)> {
    let cur: Vec<usize> = f
        .support
        .iter()
        .map(|&v| survivor.get(v).copied().flatten())
        .collect::<Option<_>>()?;
    // The base row sits on the first |base0| support vertices (support_of puts them first).
    let x0: Vec<(usize, f64)> = base0.iter().zip(&cur).map(|(&(_, w), &i)| (i, w)).collect();
    let t = c.target(k);
    let r0 = c.residual(&x0, &t);
    let base_residual = max_abs(&r0);
    let mut fit = JointFit::start(k, x0.len(), base_residual, params.tolerance, true);
    let finish = |mut x: Vec<(usize, f64)>, fit: JointFit| {
        x.sort_by_key(|e| e.0);
        finish(x, fit)
    };
    if fit.exact {
        return Some(finish(x0, fit));
    }
    // Only the template rows may be off; otherwise the survivors do not carry the original
    // basis rows and the general path decides.
    if r0[0].abs() > params.tolerance || max_abs(&r0[4..]) > params.tolerance {
        return None;
    }
    let s = f.support.len();
    let mut u = DMatrix::<f64>::zeros(s, 3);
    for (j, &i) in cur.iter().enumerate() {
        for a in 0..3 {
            u[(j, a)] = f.sqrt_w[j] * c.template[i][a];
        }
    }
    // With y = G^+ (a u): Pi u = u - a^T y, and u^T Pi u = u^T u - (a u)^T y, so the 3 x 3
    // system needs one product with `a`, and the correction one more with `a^T`.
    let au = &f.a * &u;
    let rows: Vec<[f64; 3]> = au.row_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let y = f.gram.solve_many(&rows);
    let gram: Matrix3<f64> = Matrix3::from_fn(|i, j| {
        let projected: f64 = rows.iter().zip(&y).map(|(a, b)| a[i] * b[j]).sum();
        u.column(i).dot(&u.column(j)) - projected
    });
    let gram = (gram + gram.transpose()) * 0.5;
    // Pi u c = u c - a^T (y c).
    let project = |coef: &Vector3<f64>, extra: Option<&DVector<f64>>| -> DVector<f64> {
        let mut w = DVector::from_iterator(
            y.len(),
            y.iter()
                .map(|v| v[0] * coef[0] + v[1] * coef[1] + v[2] * coef[2]),
        );
        if let Some(e) = extra {
            w += e;
        }
        &u * coef - f.a.tr_mul(&w)
    };
    let want = Vector3::new(-r0[1], -r0[2], -r0[3]);
    let mut dt = project(&solve3(&gram, &want), None);
    let mut x: Vec<(usize, f64)> = Vec::new();
    for round in 0..3 {
        let mut w: Vec<(usize, f64)> = cur
            .iter()
            .enumerate()
            .map(|(j, &i)| (i, f.sqrt_w[j] * dt[j]))
            .collect();
        for (e, &(_, b)) in w.iter_mut().zip(base0) {
            e.1 += b;
        }
        w.retain(|e| e.1 != 0.0);
        let res = max_abs(&c.residual(&w, &t));
        fit.solves = round + 1;
        fit.residual = res;
        x = w;
        if res <= params.tolerance {
            break;
        }
        // Refine: project the rounding left in the basis rows out again (dt - a^T g), then
        // restore the template rows along Pi u.
        let g = f.solve_one(&dt);
        let ag: Vec<f64> = (0..3)
            .map(|i| rows.iter().zip(g.iter()).map(|(a, b)| a[i] * b).sum())
            .collect();
        let got = u.tr_mul(&dt);
        let miss = Vector3::new(
            want[0] - (got[0] - ag[0]),
            want[1] - (got[1] - ag[1]),
            want[2] - (got[2] - ag[2]),
        );
        let step = project(&solve3(&gram, &miss), Some(&g));
        // dt - a^T g + Pi u c2 = dt + u c2 - a^T (g + y c2).
        dt += step;
    }
    fit.support = s;
    fit.exact = fit.residual <= params.tolerance;
    fit.dependent_constraints = f.a.nrows() - f.gram.rank();
    if !fit.exact {
        return None;
    }
    Some(finish(x, fit))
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
    // Joints whose original support survives and whose base row is moved: factor them.
    cache.prepare(original);
    let need: Vec<bool> = base0
        .iter()
        .enumerate()
        .map(|(k, row)| {
            if row.is_empty() || cache.joints[k].is_some() {
                return false;
            }
            let Some(x0) = row
                .iter()
                .map(|&(v, w)| survivor[v].map(|i| (i, w)))
                .collect::<Option<Vec<_>>>()
            else {
                return false;
            };
            max_abs(&c.residual(&x0, &c.target(k))) > params.tolerance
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
