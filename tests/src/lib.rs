//! Shared helpers for the numeric tests: a seeded generator and workspace sampling.

/// SplitMix64: small, seeded, reproducible.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

impl Rng {
    /// A pose `[x, y, z, theta]` uniform in the H4 test workspace of the ICRA 2002 paper
    /// (h4-model.md §3.1): x, y in [-0.1, 0.1] m, z in [-0.45, -0.35] m, theta in
    /// [-30, 30] deg (in rad).
    pub fn h4_pose(&mut self) -> [f64; 4] {
        let t = 30f64.to_radians();
        [
            self.uniform(-0.1, 0.1),
            self.uniform(-0.1, 0.1),
            self.uniform(-0.45, -0.35),
            self.uniform(-t, t),
        ]
    }
}

/// Relative error `|got - want|_F / |want|_F` (Frobenius norms) of two matrices of the same
/// shape, in f64.
pub fn rel_err<const R: usize, const C: usize>(
    got: &nalgebra::SMatrix<f64, R, C>,
    want: &nalgebra::SMatrix<f64, R, C>,
) -> f64 {
    (got - want).norm() / want.norm()
}

/// Largest absolute entry of `a - b`.
pub fn max_abs_diff<const R: usize, const C: usize>(
    a: &nalgebra::SMatrix<f64, R, C>,
    b: &nalgebra::SMatrix<f64, R, C>,
) -> f64 {
    (a - b).amax()
}
