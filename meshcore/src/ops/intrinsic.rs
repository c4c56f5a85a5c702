//! The intrinsic-Delaunay cotangent Laplacian: edge flips on intrinsic edge lengths until
//! every interior edge is Delaunay (opposite angles sum to at most pi), then the cotangent
//! Laplacian of that intrinsic triangulation (libigl `intrinsic_delaunay_cotmatrix`). Its
//! weights are non-negative, so it is the robust alternative on meshes with obtuse angles.
//!
//! Edges on the boundary, non-manifold edges and edges whose two faces disagree in orientation
//! are never flipped. A flip whose two opposite corners are the same vertex, or that would
//! create a degenerate triangle, is skipped (counted in [`IntrinsicReport::skipped`]).

use super::adjacency::{has_repeat, Adjacency};
use super::error::OpsError;
use super::geometry::{corners, squared_lengths};
use super::laplacian::{assemble_cotan, collect_entries, half_cots, CotanOptions, CotanReport};
use crate::arrays::check_arrays;
use sprs::CsMat;
use std::collections::HashMap;

const NONE: u32 = u32::MAX;

/// What the intrinsic Delaunay construction did.
///
/// ```
/// let r = meshcore::ops::IntrinsicReport::default();
/// assert_eq!(r.flips, 0);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IntrinsicReport {
    /// Number of intrinsic edge flips performed.
    pub flips: usize,
    /// Non-Delaunay edges left unflipped (see the module documentation).
    pub skipped: usize,
    /// The degenerate-face handling of the final cotangent assembly.
    pub cotan: CotanReport,
}

/// The intrinsic triangulation: faces (corner vertices), per-side lengths (side `k` is
/// opposite corner `k`), and per-side twins (`3 * face + side`, or `NONE`).
struct Intrinsic {
    tri: Vec<[u32; 3]>,
    len: Vec<[f64; 3]>,
    twin: Vec<u32>,
}

/// Half-cotangent of the angle opposite side `k` from the three side lengths.
fn half_cot_opposite(l: [f64; 3], k: usize) -> f64 {
    let l2 = l.map(|x| x * x);
    match half_cots(l2, f64::INFINITY) {
        Some((c, _)) => c[k],
        None => 0.0,
    }
}

impl Intrinsic {
    fn new(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Self {
        let tri = faces.to_vec();
        let len = faces
            .iter()
            .map(|&f| squared_lengths(corners(positions, f)).map(f64::sqrt))
            .collect();
        let mut twin = vec![NONE; faces.len() * 3];
        // Directed side (from, to) -> slot, or NONE once seen twice (non-manifold / misoriented).
        let mut dir: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3);
        let mut bad: std::collections::HashSet<(u32, u32)> = std::collections::HashSet::new();
        for (fi, f) in faces.iter().enumerate() {
            if has_repeat(*f) {
                continue;
            }
            for k in 0..3 {
                let key = (f[(k + 1) % 3], f[(k + 2) % 3]);
                if dir.insert(key, (3 * fi + k) as u32).is_some() {
                    bad.insert(key);
                }
            }
        }
        for (&(a, b), &slot) in dir.iter() {
            if bad.contains(&(a, b)) || bad.contains(&(b, a)) {
                continue;
            }
            if let Some(&other) = dir.get(&(b, a)) {
                twin[slot as usize] = other;
            }
        }
        Intrinsic { tri, len, twin }
    }

    /// Whether the side `slot` is an interior edge that is not Delaunay.
    fn non_delaunay(&self, slot: u32) -> bool {
        let t = self.twin[slot as usize];
        if t == NONE {
            return false;
        }
        let (f, k) = (slot as usize / 3, slot as usize % 3);
        let (g, m) = (t as usize / 3, t as usize % 3);
        let a = half_cot_opposite(self.len[f], k);
        let b = half_cot_opposite(self.len[g], m);
        a + b < -1e-12 * (a.abs() + b.abs())
    }

    /// Flips side `slot` (face f, corner p opposite) with its twin (face g, corner s).
    /// Returns false (and changes nothing) when the flip is not possible.
    fn flip(&mut self, slot: u32) -> bool {
        let t = self.twin[slot as usize];
        let (f, k) = (slot as usize / 3, slot as usize % 3);
        let (g, m) = (t as usize / 3, t as usize % 3);
        let (p, q, r) = (
            self.tri[f][k],
            self.tri[f][(k + 1) % 3],
            self.tri[f][(k + 2) % 3],
        );
        let s = self.tri[g][m];
        if p == s {
            return false;
        }
        // Lengths: in f, side k is qr, side k+1 is rp, side k+2 is pq; in g (s, r, q), side m is
        // rq, side m+1 is qs, side m+2 is sr.
        let lqr = self.len[f][k];
        let lrp = self.len[f][(k + 1) % 3];
        let lpq = self.len[f][(k + 2) % 3];
        let lqs = self.len[g][(m + 1) % 3];
        let lsr = self.len[g][(m + 2) % 3];
        // Lay the quad out in the plane: q at the origin, r on the x axis.
        let xp = (lpq * lpq - lrp * lrp + lqr * lqr) / (2.0 * lqr);
        let yp = (lpq * lpq - xp * xp).max(0.0).sqrt();
        let xs = (lqs * lqs - lsr * lsr + lqr * lqr) / (2.0 * lqr);
        let ys = -(lqs * lqs - xs * xs).max(0.0).sqrt();
        let lps = ((xp - xs).powi(2) + (yp - ys).powi(2)).sqrt();
        if lps.is_nan() || lps <= 0.0 || !lps.is_finite() {
            return false;
        }
        // New faces f' = [p, q, s] and g' = [s, r, p].
        let lf = [lqs, lps, lpq]; // opposite p: qs, opposite q: sp, opposite s: pq
        let lg = [lrp, lps, lsr]; // opposite s: rp, opposite r: ps, opposite p: sr
        if super::geometry::double_area_from_lengths(lf) <= 0.0
            || super::geometry::double_area_from_lengths(lg) <= 0.0
        {
            return false;
        }
        // Outer twins before the flip.
        let t_qs = self.twin[3 * g + (m + 1) % 3];
        let t_sr = self.twin[3 * g + (m + 2) % 3];
        let t_rp = self.twin[3 * f + (k + 1) % 3];
        let t_pq = self.twin[3 * f + (k + 2) % 3];
        self.tri[f] = [p, q, s];
        self.len[f] = lf;
        self.tri[g] = [s, r, p];
        self.len[g] = lg;
        let set = |tw: &mut Vec<u32>, a: usize, b: u32| {
            tw[a] = b;
            if b != NONE {
                tw[b as usize] = a as u32;
            }
        };
        set(&mut self.twin, 3 * f, t_qs);
        set(&mut self.twin, 3 * f + 1, (3 * g + 1) as u32);
        set(&mut self.twin, 3 * f + 2, t_pq);
        set(&mut self.twin, 3 * g, t_rp);
        set(&mut self.twin, 3 * g + 2, t_sr);
        true
    }
}

/// The cotangent Laplacian of the intrinsic Delaunay triangulation of the mesh.
///
/// ```
/// use meshcore::ops::{cotan_laplacian, intrinsic_delaunay_cotan_laplacian};
/// // Two triangles sharing a long diagonal with very obtuse opposite angles: the diagonal is
/// // flipped intrinsically and every off-diagonal weight becomes non-negative.
/// let v = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.2, 0.0], [1.0, -0.2, 0.0]];
/// let f = [[0, 1, 2], [1, 0, 3]];
/// let (l, _) = cotan_laplacian(&v, &f).unwrap();
/// assert!(*l.get(0, 1).unwrap() < 0.0);
/// let (li, report) = intrinsic_delaunay_cotan_laplacian(&v, &f).unwrap();
/// assert_eq!(report.flips, 1);
/// assert!(li.iter().all(|(x, (i, j))| i == j || *x >= 0.0));
/// ```
pub fn intrinsic_delaunay_cotan_laplacian(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
) -> Result<(CsMat<f64>, IntrinsicReport), OpsError> {
    check_arrays(positions, faces)?;
    let mut it = Intrinsic::new(positions, faces);
    let mut report = IntrinsicReport::default();
    let mut stack: Vec<u32> = (0..faces.len() as u32 * 3).rev().collect();
    let mut queued = vec![true; faces.len() * 3];
    let max_flips = 50 * faces.len() + 100;
    while let Some(slot) = stack.pop() {
        queued[slot as usize] = false;
        if !it.non_delaunay(slot) {
            continue;
        }
        let (f, g) = (slot as usize / 3, it.twin[slot as usize] as usize / 3);
        if report.flips >= max_flips || !it.flip(slot) {
            report.skipped += 1;
            continue;
        }
        report.flips += 1;
        for s in [3 * f, 3 * f + 2, 3 * g, 3 * g + 2] {
            for x in [s as u32, it.twin[s]] {
                if x != NONE && !queued[x as usize] {
                    queued[x as usize] = true;
                    stack.push(x);
                }
            }
        }
    }
    let per: Vec<Option<([f64; 3], usize)>> = it
        .tri
        .iter()
        .zip(&it.len)
        .map(|(t, l)| {
            if has_repeat(*t) {
                None
            } else {
                half_cots(l.map(|x| x * x), CotanOptions::default().max_half_cot)
            }
        })
        .collect();
    let (entries, cotan) = collect_entries(per);
    report.cotan = cotan;
    let adj = Adjacency::new(positions.len(), &it.tri)?;
    Ok((assemble_cotan(&adj, &it.tri, &entries), report))
}
