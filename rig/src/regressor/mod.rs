//! Fitting the joint regressor of a carried rig so that the skeleton stays where the original
//! model puts it, for every identity and expression coefficient vector.
//!
//! The joints of a FLAME-style rig are `J (T + S beta + E psi)`. After offsets `D` and a
//! remeshing with provenance `P`, the carried rig has template `T' = P (T + D)` and bases
//! `S' = P S`, `E' = P E`. The new regressor `J'` (`K x N_out`) must satisfy, for every joint `k`
//! and every coefficient vector,
//! `J'_k (T' + S' beta + E' psi) = J_k (T + S beta + E psi)`, that is the linear constraints
//! `J'_k T' = J_k T` (3 values), `J'_k S'_l = J_k S_l` and `J'_k E'_l = J_k E_l` (3 per
//! component) and `J'_k 1 = 1` (rows summing to 1): `m = 3 (S + E) + 4` constraints per joint.
//! The right-hand sides are given as [`JointTargets`] (the original model's rest joints and joint
//! dirs), so a loop of several corrections keeps targeting the original skeleton.
//!
//! [`fit_regressor`] starts from a base row (the old regressor carried by
//! [`carry_regressor`]: a source vertex that survives keeps its weight, others spread theirs
//! over the output vertices made from them), which already meets every basis constraint exactly
//! when its vertices survive; only the offsets move its joint. The correction `delta` is the
//! solution of smallest weighted norm `sum delta_i^2 / w_i` (`w_i` = the base weight plus a tenth
//! of the largest one, so corrections stay mostly on the old support and positive) of the
//! constraints restricted to a support: the base support plus the nearest output vertices
//! (Euclidean distance to the base support), `max(2 m, |base| + m)` of them, doubled until the
//! residual of every constraint is at most [`RegressorParams::tolerance`] (metres) or the support
//! is the whole mesh (or [`RegressorParams::max_support`]); the best solution found is kept
//! (least squares over that span) and its residual reported. A residual can stay flat over
//! several doublings (an offset that a blendshape reproduces on the support cannot be told
//! apart from it until the support reaches vertices where the two differ), so the growth does
//! not stop early. The system is solved by a pivoted Cholesky factorisation of the row-scaled Gram
//! matrix (numerically dependent constraints are dropped) with two steps of iterative
//! refinement. Joints are fitted in parallel; each joint's result does not depend on the thread
//! count.
//!
//! A generic rig needs a support of more than `m` vertices for an exact fit of a joint whose base
//! is moved by the offsets (a joint whose vertices carry no offset keeps its base row): 121
//! constraints for the built-in head, 1204 for FLAME's 400 components.
//!
//! ```
//! use rig::regressor::{fit_regressor, JointTargets, RegressorParams};
//! let head = rig::procedural::builtin_head();
//! // Move every vertex up by 1 mm: the base regressor (the model's own) would move every joint.
//! let moved: Vec<[f64; 3]> = head.template().iter().map(|p| [p[0], p[1] + 1e-3, p[2]]).collect();
//! let (reg, report) = fit_regressor(
//!     head.joint_regressor(), &moved, head.shape_basis(), head.expression_basis(),
//!     &JointTargets::of(head), &RegressorParams::default(),
//! ).unwrap();
//! assert!(report.max_residual <= 1e-12);
//! ```

use crate::model::{Basis, BasisData, HeadModel};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use sprs::{CsMat, TriMat};

pub mod cached;
mod cholesky;

pub use cached::{fit_regressor_cached, RegressorCache};
use cholesky::PivotedCholesky;

/// The right-hand sides of the regressor constraints: the joints (and their linear dependence on
/// the coefficients) that the fitted regressor must reproduce.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTargets {
    /// Rest joints `J T`, one per joint.
    pub rest: Vec<[f64; 3]>,
    /// `J S`, `3 K x S` row-major: element `(3 k + axis) * S + l`.
    pub shape_dirs: Vec<f64>,
    /// `J E`, `3 K x E` row-major.
    pub expression_dirs: Vec<f64>,
}

impl JointTargets {
    /// The joints of `model` as they are.
    pub fn of(model: &HeadModel) -> Self {
        JointTargets {
            rest: model.rest_joints().to_vec(),
            shape_dirs: model.joint_shape_dirs().to_vec(),
            expression_dirs: model.joint_expression_dirs().to_vec(),
        }
    }
}

/// Parameters of [`fit_regressor`].
#[derive(Debug, Clone, PartialEq)]
pub struct RegressorParams {
    /// The largest residual of a constraint accepted as exact, metres (the sum-to-one
    /// constraint is compared unitless against the same number).
    pub tolerance: f64,
    /// The largest support tried (vertices); `None`: the whole mesh.
    pub max_support: Option<usize>,
}

impl Default for RegressorParams {
    fn default() -> Self {
        RegressorParams {
            tolerance: 1e-12,
            max_support: None,
        }
    }
}

/// What fitting one joint's row found.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFit {
    /// The joint.
    pub joint: usize,
    /// Non-zero entries of the fitted row.
    pub nonzeros: usize,
    /// Vertices of the last support solved over (0: the base row was kept as it was).
    pub support: usize,
    /// The largest constraint residual of the fitted row, metres.
    pub residual: f64,
    /// The largest constraint residual of the base row, metres.
    pub base_residual: f64,
    /// Whether the residual is within the tolerance.
    pub exact: bool,
    /// Negative entries of the fitted row.
    pub negative: usize,
    /// The most negative entry (0 when none).
    pub min_entry: f64,
    /// Solves made (supports tried).
    pub solves: usize,
    /// Constraints of the kept solve that were numerically dependent on the others on its
    /// support and so not enforced (their residual is part of `residual`).
    pub dependent_constraints: usize,
    /// Whether the row came from a [`RegressorCache`] factorisation (see [`cached`]).
    pub cached: bool,
}

/// What [`fit_regressor`] did, per joint and overall.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressorReport {
    /// One entry per joint.
    pub joints: Vec<JointFit>,
    /// The largest residual over all joints, metres.
    pub max_residual: f64,
    /// Negative entries over all rows.
    pub negative_entries: usize,
    /// Non-zero entries over all rows.
    pub nonzeros: usize,
    /// Whether every joint was fitted within the tolerance.
    pub exact: bool,
}

/// Why a regressor could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegressorError {
    /// Inputs whose sizes do not fit together.
    #[error("{what}: {found}, expected {expected}")]
    Size {
        /// What was measured.
        what: &'static str,
        /// The size the other inputs imply.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// A position or target is not finite.
    #[error("{what} {index} is not finite")]
    NonFinite {
        /// `template` or `targets`.
        what: &'static str,
        /// The element.
        index: usize,
    },
}

/// The regressor `J` (`K x N_in`) carried through a provenance `P` (`N_out x N_in`): the weight of
/// a source vertex goes to its survivor (an output row of `P` that is exactly that vertex), or,
/// when it has none, is spread over the output vertices made from it in proportion to their
/// entries in its column of `P`. Rows keep their sums; when every source vertex of a row
/// survives, `J' P = J` exactly.
///
/// ```
/// let p = sprs::CsMat::new((3, 2), vec![0, 1, 2, 4], vec![0, 1, 0, 1], vec![1.0, 1.0, 0.5, 0.5]);
/// let j = sprs::CsMat::new((1, 2), vec![0, 2], vec![0, 1], vec![0.25, 0.75]);
/// let c = rig::regressor::carry_regressor(&p, &j).unwrap();
/// assert_eq!(c.outer_view(0).unwrap().to_dense().to_vec(), vec![0.25, 0.75, 0.0]);
/// ```
pub fn carry_regressor(p: &CsMat<f64>, j: &CsMat<f64>) -> Result<CsMat<f64>, RegressorError> {
    if p.cols() != j.cols() {
        return Err(RegressorError::Size {
            what: "provenance columns",
            expected: j.cols(),
            found: p.cols(),
        });
    }
    let p = p.to_csr();
    let n_in = p.cols();
    let mut survivor: Vec<Option<usize>> = vec![None; n_in];
    for (i, row) in p.outer_iterator().enumerate() {
        if row.nnz() == 1 && row.data()[0] == 1.0 {
            survivor[row.indices()[0]].get_or_insert(i);
        }
    }
    let pc = p.to_csc();
    let mut t = TriMat::new((j.rows(), p.rows()));
    for (k, row) in j.to_csr().outer_iterator().enumerate() {
        for (v, &w) in row.iter() {
            match survivor[v] {
                Some(i) => t.add_triplet(k, i, w),
                None => {
                    let col = pc.outer_view(v);
                    let total: f64 = col.iter().flat_map(|c| c.data().iter()).sum();
                    if let Some(col) = col
                        && total > 0.0
                    {
                        for (i, &x) in col.iter() {
                            t.add_triplet(k, i, w * x / total);
                        }
                    }
                }
            }
        }
    }
    Ok(t.to_csr())
}

/// The constraint columns of a rig: for vertex `i`, the value of every constraint row
/// (1, the template's three coordinates, then each basis's `(axis, component)` values).
struct Constraints<'a> {
    template: &'a [[f64; 3]],
    shape: &'a Basis,
    expression: &'a Basis,
    targets: &'a JointTargets,
}

impl Constraints<'_> {
    fn m(&self) -> usize {
        4 + 3 * (self.shape.n_components() + self.expression.n_components())
    }

    /// Writes vertex `i`'s column (length `m`) into `out`.
    fn column(&self, i: usize, out: &mut [f64]) {
        out[0] = 1.0;
        out[1..4].copy_from_slice(&self.template[i]);
        let mut at = 4;
        for b in [self.shape, self.expression] {
            let w = 3 * b.n_components();
            let dst = &mut out[at..at + w];
            match b.data() {
                BasisData::F64(d) => dst.copy_from_slice(&d[i * w..(i + 1) * w]),
                BasisData::F32(d) => {
                    for (o, &x) in dst.iter_mut().zip(&d[i * w..(i + 1) * w]) {
                        *o = f64::from(x);
                    }
                }
            }
            at += w;
        }
    }

    /// The targets of joint `k`, in the column order.
    fn target(&self, k: usize) -> Vec<f64> {
        let mut t = Vec::with_capacity(self.m());
        t.push(1.0);
        t.extend_from_slice(&self.targets.rest[k]);
        let s = self.shape.n_components();
        t.extend_from_slice(&self.targets.shape_dirs[3 * k * s..3 * (k + 1) * s]);
        let e = self.expression.n_components();
        t.extend_from_slice(&self.targets.expression_dirs[3 * k * e..3 * (k + 1) * e]);
        t
    }

    /// `A x - t` for a sparse row `x`.
    fn residual(&self, x: &[(usize, f64)], t: &[f64]) -> Vec<f64> {
        let m = self.m();
        let mut r: Vec<f64> = t.iter().map(|v| -v).collect();
        let mut col = vec![0.0; m];
        for &(i, w) in x {
            self.column(i, &mut col);
            for (ri, c) in r.iter_mut().zip(&col) {
                *ri += w * c;
            }
        }
        r
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Constraints whose remaining Gram diagonal falls below this fraction of the largest (the square
/// of a relative singular value of about 3e-7) are dropped as numerically dependent.
const PIVOT_TOLERANCE: f64 = 1e-13;

/// The weighted minimum-norm `delta` over `support` with `A delta = -r0` (least squares over
/// the span when that has no solution).
fn solve_on_support(
    c: &Constraints<'_>,
    support: &[usize],
    weights: &[f64],
    r0: &[f64],
) -> (Vec<f64>, usize) {
    let m = c.m();
    let s = support.len();
    let mut a = DMatrix::<f64>::zeros(m, s);
    let mut col = vec![0.0; m];
    for (j, &i) in support.iter().enumerate() {
        c.column(i, &mut col);
        let sw = weights[j].sqrt();
        for (dst, &x) in a.column_mut(j).iter_mut().zip(&col) {
            *dst = x * sw;
        }
    }
    // Row scaling: every row of the scaled matrix has unit norm (zero rows stay zero).
    let scale: Vec<f64> = (0..m)
        .map(|r| {
            let n = a.row(r).norm();
            if n > 0.0 {
                1.0 / n
            } else {
                0.0
            }
        })
        .collect();
    for (r, &sc) in scale.iter().enumerate() {
        a.row_mut(r).scale_mut(sc);
    }
    let b: Vec<f64> = r0.iter().zip(&scale).map(|(x, sc)| -x * sc).collect();
    let g = &a * a.transpose();
    let factor = PivotedCholesky::new(&g, PIVOT_TOLERANCE);
    let mut delta = DVector::<f64>::zeros(s);
    let mut rhs = b.clone();
    for _ in 0..3 {
        let y = factor.solve(&rhs);
        delta += a.tr_mul(&DVector::from_vec(y));
        let ad = &a * &delta;
        rhs = b.iter().zip(ad.iter()).map(|(bi, x)| bi - x).collect();
    }
    let delta = delta
        .iter()
        .zip(weights)
        .map(|(d, w)| d * w.sqrt())
        .collect();
    (delta, m - factor.rank())
}

/// One solve of [`fit_joint`]: the row, its residual, the support size and the constraints
/// dropped as dependent.
struct Attempt {
    row: Vec<(usize, f64)>,
    residual: f64,
    support: usize,
    dependent: usize,
}

impl JointFit {
    /// The record of a joint before any solve: its base row's residual decides `exact`.
    fn start(
        joint: usize,
        nonzeros: usize,
        base_residual: f64,
        tolerance: f64,
        cached: bool,
    ) -> Self {
        JointFit {
            joint,
            nonzeros,
            support: 0,
            residual: base_residual,
            base_residual,
            exact: base_residual <= tolerance,
            negative: 0,
            min_entry: 0.0,
            solves: 0,
            dependent_constraints: 0,
            cached,
        }
    }
}

/// The fitted row with its entry counts recorded in `fit`.
fn finish(x: Vec<(usize, f64)>, mut fit: JointFit) -> (Vec<(usize, f64)>, JointFit) {
    fit.nonzeros = x.len();
    fit.negative = x.iter().filter(|e| e.1 < 0.0).count();
    fit.min_entry = x.iter().fold(0.0f64, |a, e| a.min(e.1));
    (x, fit)
}

/// The vertices outside the base row, by squared distance to its nearest vertex, then index.
fn nearest_to_base(template: &[[f64; 3]], base: &[(usize, f64)]) -> Vec<usize> {
    let anchors: Vec<[f64; 3]> = base.iter().map(|&(i, _)| template[i]).collect();
    let in_base: std::collections::HashSet<usize> = base.iter().map(|e| e.0).collect();
    let mut order: Vec<(f64, usize)> = (0..template.len())
        .filter(|i| !in_base.contains(i))
        .map(|i| {
            let p = template[i];
            let d = anchors
                .iter()
                .map(|q| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                .fold(f64::INFINITY, f64::min);
            (d, i)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    order.into_iter().map(|e| e.1).collect()
}

/// A support of `size` vertices (the base row's first, in its order, then the nearest) and
/// their weights: a base vertex's weight plus a tenth of the largest, a tenth of the largest
/// for the others.
fn weighted_support(
    base: &[(usize, f64)],
    nearest: &[usize],
    size: usize,
) -> (Vec<usize>, Vec<f64>) {
    let w_max = base.iter().fold(0.0f64, |a, e| a.max(e.1.abs()));
    let eps = 0.1 * if w_max > 0.0 { w_max } else { 1.0 };
    let mut support: Vec<usize> = base.iter().map(|e| e.0).collect();
    let mut weights: Vec<f64> = base.iter().map(|e| e.1.max(0.0) + eps).collect();
    for &i in nearest.iter().take(size.saturating_sub(base.len())) {
        support.push(i);
        weights.push(eps);
    }
    (support, weights)
}

/// Fits one joint's row.
fn fit_joint(
    c: &Constraints<'_>,
    k: usize,
    base: Vec<(usize, f64)>,
    params: &RegressorParams,
) -> (Vec<(usize, f64)>, JointFit) {
    let n = c.template.len();
    let m = c.m();
    let t = c.target(k);
    let r0 = c.residual(&base, &t);
    let base_residual = max_abs(&r0);
    let mut fit = JointFit::start(k, base.len(), base_residual, params.tolerance, false);
    if fit.exact || base.is_empty() {
        return finish(base, fit);
    }
    let nearest = nearest_to_base(c.template, &base);
    let in_base: std::collections::HashMap<usize, f64> = base.iter().copied().collect();
    let cap = params.max_support.unwrap_or(n).clamp(base.len(), n);
    let mut size = (2 * m).max(base.len() + m).min(cap);
    let mut best: Option<Attempt> = None;
    loop {
        let (support, weights) = weighted_support(&base, &nearest, size);
        let (delta, dependent) = solve_on_support(c, &support, &weights, &r0);
        fit.solves += 1;
        let mut x: Vec<(usize, f64)> = support
            .iter()
            .zip(&delta)
            .map(|(&i, &d)| (i, in_base.get(&i).copied().unwrap_or(0.0) + d))
            .filter(|e| e.1 != 0.0)
            .collect();
        x.sort_by_key(|e| e.0);
        let res = max_abs(&c.residual(&x, &t));
        if best.as_ref().is_none_or(|b| res < b.residual) {
            best = Some(Attempt {
                row: x,
                residual: res,
                support: support.len(),
                dependent,
            });
        }
        if res <= params.tolerance || size >= cap {
            break;
        }
        size = (2 * size).min(cap);
    }
    let best = best.expect("at least one solve");
    fit.dependent_constraints = best.dependent;
    fit.residual = best.residual;
    fit.support = best.support;
    fit.exact = best.residual <= params.tolerance;
    finish(best.row, fit)
}

/// Checks the sizes and values of a fit's inputs.
fn check_inputs(base: &CsMat<f64>, c: &Constraints<'_>) -> Result<(), RegressorError> {
    let n = c.template.len();
    let k = base.rows();
    let size = |what, expected, found| {
        if expected == found {
            Ok(())
        } else {
            Err(RegressorError::Size {
                what,
                expected,
                found,
            })
        }
    };
    size("regressor columns", n, base.cols())?;
    size("shape basis vertices", n, c.shape.n_vertices())?;
    size("expression basis vertices", n, c.expression.n_vertices())?;
    size("target joints", k, c.targets.rest.len())?;
    size(
        "target shape dirs",
        3 * k * c.shape.n_components(),
        c.targets.shape_dirs.len(),
    )?;
    size(
        "target expression dirs",
        3 * k * c.expression.n_components(),
        c.targets.expression_dirs.len(),
    )?;
    if let Some(i) = c
        .template
        .iter()
        .position(|p| !p.iter().all(|x| x.is_finite()))
    {
        return Err(RegressorError::NonFinite {
            what: "template vertex",
            index: i,
        });
    }
    let all_targets = c
        .targets
        .rest
        .iter()
        .flatten()
        .chain(&c.targets.shape_dirs)
        .chain(&c.targets.expression_dirs);
    if let Some(i) = all_targets.clone().position(|x| !x.is_finite()) {
        return Err(RegressorError::NonFinite {
            what: "target value",
            index: i,
        });
    }
    Ok(())
}

/// Runs `fit` for every joint's base row (in parallel) and assembles the regressor and report.
fn fit_rows(
    base: &CsMat<f64>,
    n: usize,
    fit: impl Fn(usize, Vec<(usize, f64)>) -> (Vec<(usize, f64)>, JointFit) + Sync,
) -> (CsMat<f64>, RegressorReport) {
    let k = base.rows();
    let base = base.to_csr();
    let rows: Vec<Vec<(usize, f64)>> = base
        .outer_iterator()
        .map(|r| {
            r.iter()
                .map(|(i, &w)| (i, w))
                .filter(|e| e.1 != 0.0)
                .collect()
        })
        .collect();
    let fitted: Vec<(Vec<(usize, f64)>, JointFit)> = rows
        .into_par_iter()
        .enumerate()
        .map(|(j, row)| fit(j, row))
        .collect();
    let mut t = TriMat::new((k, n));
    let mut joints = Vec::with_capacity(k);
    for (j, (row, fit)) in fitted.into_iter().enumerate() {
        for (i, w) in row {
            t.add_triplet(j, i, w);
        }
        joints.push(fit);
    }
    let report = RegressorReport {
        max_residual: joints.iter().fold(0.0f64, |a, f| a.max(f.residual)),
        negative_entries: joints.iter().map(|f| f.negative).sum(),
        nonzeros: joints.iter().map(|f| f.nonzeros).sum(),
        exact: joints.iter().all(|f| f.exact),
        joints,
    };
    (t.to_csr(), report)
}

/// Fits a regressor for a rig with `template` and bases `shape`, `expression` (`N` vertices)
/// starting from `base` (`K x N`, e.g. [`carry_regressor`]'s), meeting `targets` (see the
/// module docs).
pub fn fit_regressor(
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
    Ok(fit_rows(base, template.len(), |j, row| {
        fit_joint(&c, j, row, params)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::builtin_head;

    #[test]
    fn a_uniform_shift_is_undone_exactly_and_an_unmoved_rig_keeps_its_regressor() {
        let head = builtin_head();
        let targets = JointTargets::of(head);
        let params = RegressorParams::default();
        let (same, r) = fit_regressor(
            head.joint_regressor(),
            head.template(),
            head.shape_basis(),
            head.expression_basis(),
            &targets,
            &params,
        )
        .unwrap();
        assert!(r.exact);
        assert!(r.joints.iter().all(|f| f.solves == 0));
        assert_eq!(same.to_dense(), head.joint_regressor().to_csr().to_dense());

        let moved: Vec<[f64; 3]> = head
            .template()
            .iter()
            .enumerate()
            .map(|(i, p)| [p[0] + 1e-3 * (i as f64 * 0.1).sin(), p[1] + 2e-3, p[2]])
            .collect();
        let (reg, r) = fit_regressor(
            head.joint_regressor(),
            &moved,
            head.shape_basis(),
            head.expression_basis(),
            &targets,
            &params,
        )
        .unwrap();
        assert!(r.exact, "{r:?}");
        for f in &r.joints {
            assert!(f.base_residual > 1e-4, "joint {} was not moved", f.joint);
            assert!(f.solves >= 1);
        }
        // Joints of the moved template through the new regressor are the original ones.
        for (k, row) in reg.outer_iterator().enumerate() {
            let sum: f64 = row.data().iter().sum();
            assert!((sum - 1.0).abs() < 1e-12);
            for a in 0..3 {
                let j: f64 = row.iter().map(|(i, w)| w * moved[i][a]).sum();
                assert!((j - head.rest_joints()[k][a]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn mismatched_sizes_and_non_finite_positions_are_errors() {
        let head = builtin_head();
        let targets = JointTargets::of(head);
        let short = &head.template()[1..];
        assert!(matches!(
            fit_regressor(
                head.joint_regressor(),
                short,
                head.shape_basis(),
                head.expression_basis(),
                &targets,
                &RegressorParams::default()
            ),
            Err(RegressorError::Size { .. })
        ));
        let mut bad = head.template().to_vec();
        bad[3][1] = f64::NAN;
        assert_eq!(
            fit_regressor(
                head.joint_regressor(),
                &bad,
                head.shape_basis(),
                head.expression_basis(),
                &targets,
                &RegressorParams::default()
            )
            .unwrap_err(),
            RegressorError::NonFinite {
                what: "template vertex",
                index: 3
            }
        );
    }
}
