//! Synthetic head models of any size with pseudo-random bases, for benchmarks and tests.
//!
//! The generator is a fixed SplitMix64 stream, so a seed always gives the same model.

use crate::model::{Basis, HeadModel, HeadModelParts};
use sprs::TriMat;

/// A deterministic pseudo-random stream (SplitMix64).
///
/// ```
/// let mut a = rig::synthetic::SplitMix64::new(7);
/// let mut b = rig::synthetic::SplitMix64::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let x = a.uniform();
/// assert!((0.0..1.0).contains(&x));
/// ```
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A stream from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[-a, a)`.
    pub fn symmetric(&mut self, a: f64) -> f64 {
        a * (2.0 * self.uniform() - 1.0)
    }
}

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
