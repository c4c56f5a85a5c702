//! Synthetic head models of any size with pseudo-random bases, for benchmarks and tests.
//!
//! The generator is a fixed [`SplitMix64`] stream (meshcore's), so a seed always gives the same
//! model.

use crate::model::{Basis, HeadModel, HeadModelParts};
use meshcore::vector::{dot, norm};
use sprs::TriMat;

pub use meshcore::random::SplitMix64;

/// Counts of a synthetic model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyntheticSize {
    /// Vertices.
    pub vertices: usize,
    /// Identity components.
    pub shape: usize,
    /// Expression components.
    pub expression: usize,
    /// Joints (FLAME's chain: root, neck, then children of the neck).
    pub joints: usize,
}

impl SyntheticSize {
    /// FLAME's size: 5023 vertices, 300 + 100 components, 5 joints.
    pub const FLAME: SyntheticSize = SyntheticSize {
        vertices: 5023,
        shape: 300,
        expression: 100,
        joints: 5,
    };
}

/// A synthetic model: vertices on a sphere of radius 0.1 m, bases uniform in `+-1e-3`, pose
/// correctives uniform in `+-1e-4`, every vertex weighted to up to three joints, a regressor of
/// 8 vertices per joint, faces a strip over consecutive vertices (not a surface). `f32_bases`
/// chooses the storage precision.
///
/// ```
/// use rig::synthetic::{synthetic_model, SyntheticSize};
/// let m = synthetic_model(SyntheticSize { vertices: 50, shape: 4, expression: 3, joints: 5 }, 1, false);
/// assert_eq!(m.n_vertices(), 50);
/// assert_eq!(m.pose_basis().n_components(), 36);
/// ```
pub fn synthetic_model(size: SyntheticSize, seed: u64, f32_bases: bool) -> HeadModel {
    let n = size.vertices.max(3);
    let k = size.joints.max(1);
    let mut rng = SplitMix64::new(seed);
    let template: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = (i as f64 + 0.5) / n as f64;
            let z = 1.0 - 2.0 * t;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = i as f64 * 2.399_963_229_728_653;
            [0.1 * r * phi.cos(), 0.1 * z, 0.1 * r * phi.sin()]
        })
        .collect();
    let mut basis = |l: usize, a: f64| {
        let d: Vec<f64> = (0..3 * n * l).map(|_| rng.symmetric(a)).collect();
        if f32_bases {
            Basis::from_f32(n, l, d.iter().map(|&x| x as f32).collect())
        } else {
            Basis::from_f64(n, l, d)
        }
        .expect("length is 3 N L by construction")
    };
    let shape_basis = basis(size.shape, 1e-3);
    let expression_basis = basis(size.expression, 1e-3);
    let pose_basis = basis(9 * (k - 1), 1e-4);
    let parents: Vec<Option<usize>> = (0..k)
        .map(|j| match j {
            0 => None,
            1 => Some(0),
            _ => Some(1),
        })
        .collect();
    let mut reg = TriMat::new((k, n));
    for j in 0..k {
        for i in 0..8 {
            reg.add_triplet(j, (j * 997 + i * 131) % n, 1.0 / 8.0);
        }
    }
    let mut w = TriMat::new((n, k));
    for v in 0..n {
        let a = rng.uniform() + 0.1;
        let b = rng.uniform() + 0.1;
        let c = rng.uniform() + 0.1;
        let s = a + b + c;
        let j0 = v % k;
        let j1 = (v / 7 + 1) % k;
        let j2 = (v / 13 + 2) % k;
        for (j, x) in [(j0, a), (j1, b), (j2, c)] {
            w.add_triplet(v, j, x / s);
        }
    }
    let faces: Vec<[u32; 3]> = (0..n - 2)
        .map(|i| [i as u32, i as u32 + 1, i as u32 + 2])
        .collect();
    HeadModel::new(HeadModelParts {
        template,
        shape_basis,
        expression_basis,
        pose_basis,
        joint_regressor: reg.to_csr(),
        parents,
        skin_weights: w.to_csr(),
        faces,
        uvs: None,
        regions: Default::default(),
        eyelids: None,
    })
    .expect("the synthetic parts satisfy every check")
}

fn smoothstep01(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A hair-like offset field on `model`: every vertex of the `scalp` region (without one, the
/// vertices in the top 40 % of the template's height) moves along its rest normal by up to
/// `amplitude`, fading in over the lowest 30 % of the scalp's height and over the first five
/// rings of mesh edges from the scalp's border, and growing from half the amplitude at the front
/// to the full amplitude at the back; the other vertices stay. Smooth, outward, and with an
/// amplitude several times the edge length it stretches edges far past a correction's
/// `max_edge`.
///
/// ```
/// let head = rig::procedural::builtin_head();
/// let d = rig::synthetic::hair_offsets(head, 0.05);
/// let longest = d.iter().map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()).fold(0.0, f64::max);
/// assert!(longest > 0.04 && longest <= 0.05 + 1e-12);
/// let eye = head.region("left_eyeball").unwrap()[0] as usize;
/// assert_eq!(d[eye], [0.0; 3]);
/// ```
pub fn hair_offsets(model: &HeadModel, amplitude: f64) -> Vec<[f64; 3]> {
    let t = model.template();
    // A model's faces index its template (checked by HeadModel::new), so this cannot fail.
    let normals =
        meshcore::ops::vertex_normals(t, model.faces(), meshcore::ops::NormalWeighting::Area)
            .unwrap_or_else(|_| vec![[0.0; 3]; t.len()]);
    let scalp: Vec<usize> = match model.region("scalp") {
        Some(r) if !r.is_empty() => r.iter().map(|&v| v as usize).collect(),
        _ => {
            let (lo, hi) = t
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[1]), b.max(p[1]))
                });
            (0..t.len())
                .filter(|&v| t[v][1] >= hi - 0.4 * (hi - lo))
                .collect()
        }
    };
    let range = |axis: usize| {
        scalp
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(t[v][axis]), b.max(t[v][axis]))
            })
    };
    let (y0, y1) = range(1);
    let (z0, z1) = range(2);
    // Rings of mesh edges from the vertices outside the scalp (breadth first).
    const RINGS: usize = 5;
    let mut in_scalp = vec![false; t.len()];
    for &v in &scalp {
        in_scalp[v] = true;
    }
    let mut nb: Vec<Vec<usize>> = vec![Vec::new(); t.len()];
    for f in model.faces() {
        for k in 0..3 {
            let (a, b) = (f[k] as usize, f[(k + 1) % 3] as usize);
            nb[a].push(b);
            nb[b].push(a);
        }
    }
    let mut ring = vec![usize::MAX; t.len()];
    let mut queue: std::collections::VecDeque<usize> =
        (0..t.len()).filter(|&v| !in_scalp[v]).collect();
    for &v in &queue {
        ring[v] = 0;
    }
    while let Some(v) = queue.pop_front() {
        for &w in &nb[v] {
            if ring[w] == usize::MAX {
                ring[w] = ring[v] + 1;
                queue.push_back(w);
            }
        }
    }
    let mut out = vec![[0.0; 3]; t.len()];
    for &v in &scalp {
        let rise = smoothstep01((t[v][1] - y0) / (0.3 * (y1 - y0)).max(f64::MIN_POSITIVE));
        let inside = smoothstep01(ring[v].min(RINGS) as f64 / RINGS as f64);
        let back = (z1 - t[v][2]) / (z1 - z0).max(f64::MIN_POSITIVE);
        let s = amplitude * rise * inside * (0.5 + 0.5 * back.clamp(0.0, 1.0));
        out[v] = normals[v].map(|x| s * x);
    }
    out
}

/// How [`flame_size_head`] fills the components beyond the built-in head's own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtraBases {
    /// Independent values per vertex, uniform in `+-1 mm` (full rank on any support).
    Noise,
    /// Smooth fields: per component and axis a sum of three sinusoids of the rest position with
    /// wavelengths of 3 to 30 cm and amplitudes up to 1 mm (locally of low numerical rank, like
    /// the leading components of a shape space).
    Smooth,
}

/// The built-in head with FLAME's counts: 300 identity and 100 expression components (the head's
/// own components first, then [`ExtraBases`] from a seeded stream), the head's 36 pose
/// correctives, joints, weights, UVs, regions and eyelids. A stand-in for the licensed FLAME
/// model on a real head surface, for tests and benchmarks.
///
/// ```
/// use rig::synthetic::{flame_size_head, ExtraBases};
/// let m = flame_size_head(1, ExtraBases::Noise);
/// assert_eq!((m.n_shape(), m.n_expression()), (300, 100));
/// assert_eq!(m.n_vertices(), rig::procedural::builtin_head().n_vertices());
/// ```
pub fn flame_size_head(seed: u64, extra: ExtraBases) -> HeadModel {
    let head = crate::procedural::builtin_head();
    let n = head.n_vertices();
    let mut rng = SplitMix64::new(seed);
    let mut grow = |b: &Basis, want: usize| {
        let have = b.n_components();
        let own = b.to_f64_vec();
        let added = want.saturating_sub(have);
        let l = have + added;
        let mut d = vec![0.0; 3 * n * l];
        for r in 0..3 * n {
            d[r * l..r * l + have].copy_from_slice(&own[r * have..(r + 1) * have]);
        }
        match extra {
            ExtraBases::Noise => {
                for r in 0..3 * n {
                    for x in &mut d[r * l + have..(r + 1) * l] {
                        *x = rng.symmetric(1e-3);
                    }
                }
            }
            ExtraBases::Smooth => {
                for c in 0..added {
                    // Three waves: frequency vector, phase, amplitude per axis.
                    let waves: [([f64; 3], f64, [f64; 3]); 3] = std::array::from_fn(|_| {
                        let k = 2.0 * std::f64::consts::PI / (0.03 + 0.27 * rng.uniform());
                        let dir = [rng.symmetric(1.0), rng.symmetric(1.0), rng.symmetric(1.0)];
                        let len = norm(dir).max(1e-9);
                        let phase = rng.symmetric(std::f64::consts::PI);
                        let amp = [
                            rng.symmetric(1e-3),
                            rng.symmetric(1e-3),
                            rng.symmetric(1e-3),
                        ];
                        (dir.map(|x| k * x / len), phase, amp)
                    });
                    for (v, p) in head.template().iter().enumerate() {
                        for a in 0..3 {
                            d[(3 * v + a) * l + have + c] = waves
                                .iter()
                                .map(|(w, phase, amp)| amp[a] * (dot(*w, *p) + phase).sin())
                                .sum();
                        }
                    }
                }
            }
        }
        Basis::from_f64(n, l, d).expect("sized by construction")
    };
    let mut parts = head.parts().clone();
    parts.shape_basis = grow(head.shape_basis(), 300);
    parts.expression_basis = grow(head.expression_basis(), 100);
    HeadModel::new(parts).expect("the built-in head's parts with larger bases stay valid")
}

/// [`flame_size_head`] with noise components and a joint regressor as sparse as the published
/// FLAME files': each joint is the mean of the twelve vertices nearest its rest position in the
/// built-in head (ties to the lower index).
///
/// ```
/// let m = rig::synthetic::flame_like_head(1);
/// assert!(m.joint_regressor().outer_iterator().all(|r| r.nnz() == 12));
/// assert_eq!((m.n_shape(), m.n_expression()), (300, 100));
/// ```
pub fn flame_like_head(seed: u64) -> HeadModel {
    let model = flame_size_head(seed, ExtraBases::Noise);
    let t = model.template();
    let mut reg = TriMat::new((model.n_joints(), model.n_vertices()));
    for (k, j) in model.rest_joints().iter().enumerate() {
        let mut near: Vec<(f64, usize)> = t
            .iter()
            .enumerate()
            .map(|(v, p)| {
                let d = (p[0] - j[0]).powi(2) + (p[1] - j[1]).powi(2) + (p[2] - j[2]).powi(2);
                (d, v)
            })
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, v) in near.iter().take(12) {
            reg.add_triplet(k, v, 1.0 / 12.0);
        }
    }
    let mut parts = model.into_parts();
    parts.joint_regressor = reg.to_csr();
    HeadModel::new(parts).expect("a regressor over existing vertices keeps the model valid")
}

/// Offsets like a network's: [`hair_offsets`] of `amplitude` plus independent noise uniform in
/// `+-noise` on every coordinate of every vertex (a seeded stream). Noise of a few millimetres
/// folds faces all over the head, so the correction collapses hundreds of them.
///
/// ```
/// let head = rig::procedural::builtin_head();
/// let d = rig::synthetic::network_offsets(head, 0.06, 0.004, 3);
/// let h = rig::synthetic::hair_offsets(head, 0.06);
/// let gap = d.iter().zip(&h).flat_map(|(a, b)| (0..3).map(move |i| (a[i] - b[i]).abs()));
/// assert!(gap.fold(0.0, f64::max) <= 0.004);
/// ```
pub fn network_offsets(model: &HeadModel, amplitude: f64, noise: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut d = hair_offsets(model, amplitude);
    let mut rng = SplitMix64::new(seed);
    for v in &mut d {
        for x in v.iter_mut() {
            *x += rng.symmetric(noise);
        }
    }
    d
}
