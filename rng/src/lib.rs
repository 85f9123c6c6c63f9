//! One seeded generator for the whole workspace, with the few draws the compiler, the
//! simulation and the tests need (uniform, standard normal, index below a bound).
//!
//! The generator is `rand_pcg`'s [`Pcg64Mcg`] (O'Neill's `pcg64_fast`), seeded through
//! `SeedableRng::seed_from_u64`; the draws are `rand`'s [`Uniform`] and `rand_distr`'s
//! [`StandardNormal`] (ziggurat). A `no_std` crate without allocation, so that both the code
//! generator (which samples poses at compile time) and the runtime (`pkm::rng`) can use it.
//!
//! Reproducibility: the same seed gives the same sequence. `rand_pcg` documents its generators
//! as portable and tests them against reference vectors; `rand` and `rand_distr` keep the values
//! of their distributions within a release series and list value-breaking changes in their
//! change logs ("Reproducibility-breaking changes"), which is why `Cargo.lock` pins them and the
//! test `reference_sequence` below pins the values. `Uniform<usize>` samples through `u32` where
//! the bound fits, so [`Rng::below`] is the same on 32- and 64-bit targets. One caveat:
//! `StandardNormal` calls `exp` and `ln` on its rare tail and edge paths, through `num-traits`,
//! which uses the platform's `std` maths when any crate of the build enables `num-traits/std`
//! (this workspace does, through `nalgebra`), so a platform whose `exp`/`ln` round differently
//! in the last bit could differ on such a draw; `reference_sequence` checks 10 000 normals.

#![no_std]

use rand::distr::{Distribution, Uniform};
use rand::{Rng as _, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;

/// The seeded generator: small, fast, reproducible; not for cryptography.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng(Pcg64Mcg);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(Pcg64Mcg::seed_from_u64(seed))
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in `[lo, hi)` (`rand`'s [`Uniform`]; one 64-bit draw). An empty or
    /// non-finite range gives `lo + (hi - lo) * u` with `u` uniform in `[0, 1)`, so the
    /// stream advances by one draw whatever the range.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        match Uniform::new(lo, hi) {
            Ok(range) => range.sample(&mut self.0),
            Err(_) => {
                let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                lo + (hi - lo) * u
            }
        }
    }

    /// Standard normal (`rand_distr`'s [`StandardNormal`], ziggurat).
    pub fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.0)
    }

    /// An index in `0..n`, uniform (`rand`'s [`Uniform`] over `usize`, whose bias `rand`
    /// bounds by one in 2^64 draws); 0 when `n == 0`, without drawing.
    pub fn below(&mut self, n: usize) -> usize {
        match Uniform::new(0, n) {
            Ok(range) => range.sample(&mut self.0),
            Err(_) => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::Rng;

    /// FNV-1a over the bits of many draws: one number that changes if any draw does.
    fn fingerprint(draws: impl Iterator<Item = u64>) -> u64 {
        draws.fold(0xcbf2_9ce4_8422_2325, |h, v| {
            (h ^ v).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    #[test]
    fn reference_sequence() {
        // Pcg64Mcg::seed_from_u64(0): the value rand_pcg's own documentation gives.
        let mut rng = Rng::new(0);
        assert_eq!(rng.next_u64(), 0x5603_f242_407d_eca2);
        // The sequence of each draw from seed 2002 (the main job's seed), pinned: a change of
        // generator, seeding or distribution algorithm changes these.
        let mut rng = Rng::new(2002);
        let firsts = [
            rng.next_u64(),
            rng.uniform(-2.0, 3.0).to_bits(),
            rng.normal().to_bits(),
            rng.below(1000) as u64,
        ];
        assert_eq!(
            firsts,
            [
                0x765f402fa2b3d422,
                0x4002e3e255227330,
                0x3ff4017cef550644,
                0x30
            ],
            "{firsts:#x?}"
        );
        let mut rng = Rng::new(7);
        let u = fingerprint((0..10_000).map(|_| rng.uniform(0.0, 1.0).to_bits()));
        let n = fingerprint((0..10_000).map(|_| rng.normal().to_bits()));
        let b = fingerprint((0..10_000).map(|_| rng.below(37) as u64));
        assert_eq!(
            [u, n, b],
            [
                0x2e9c_8a24_c3e5_6983,
                0x3e9d_d42c_b03c_3c3b,
                0xabbd_b82c_be37_42cf
            ],
            "{:#x?}",
            [u, n, b]
        );
        assert_eq!(Rng::new(7), Rng::new(7));
        assert_ne!(Rng::new(7), Rng::new(8));
    }

    #[test]
    fn draws_stay_in_range() {
        let mut rng = Rng::new(2002);
        for _ in 0..10_000 {
            let u = rng.uniform(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&u), "{u}");
            assert!(rng.below(5) < 5);
            assert!(rng.normal().is_finite());
        }
        let before = rng.clone();
        assert_eq!(rng.below(0), 0);
        assert_eq!(rng, before, "below(0) draws nothing");
        // An empty range still draws once and gives its low end.
        assert_eq!(rng.uniform(1.5, 1.5), 1.5);
        assert_ne!(rng, before);
    }

    #[test]
    fn moments() {
        // 100 000 draws: the mean is within 5 standard errors of 0 (uniform on [-1, 1): sd
        // 0.577; normal: sd 1), the normal's variance within 5 standard errors (sqrt(2/n)) of 1.
        let n = 100_000;
        let mut rng = Rng::new(11);
        let (mut su, mut sn, mut sn2) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            su += rng.uniform(-1.0, 1.0);
            let z = rng.normal();
            sn += z;
            sn2 += z * z;
        }
        let nf = n as f64;
        let se = 1.0 / std::primitive::f64::sqrt(nf);
        assert!((su / nf).abs() < 5.0 * 0.577 * se, "{}", su / nf);
        assert!((sn / nf).abs() < 5.0 * se, "{}", sn / nf);
        assert!((sn2 / nf - 1.0).abs() < 5.0 * 1.414 * se, "{}", sn2 / nf);
    }
}
