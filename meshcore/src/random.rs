//! The one seeded pseudo-random stream of the workspace, for tests, benchmarks and synthetic
//! data: the same seed gives the same numbers on every platform and thread count.

/// A deterministic pseudo-random stream (SplitMix64).
///
/// ```
/// let mut a = meshcore::random::SplitMix64::new(7);
/// let mut b = meshcore::random::SplitMix64::new(7);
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

    /// A point uniform in the cube `[-a, a)^3`.
    pub fn point(&mut self, a: f64) -> [f64; 3] {
        [0, 1, 2].map(|_| self.symmetric(a))
    }
}
