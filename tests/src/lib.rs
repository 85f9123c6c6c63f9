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

// ---------------------------------------------------------------------------------------------
// Generic oracles for any generated robot (used by the delta, linear_delta and gough_stewart
// batteries): central finite differences of the IKM and of the measured quantities, and the
// SVD pseudo-inverse of the extended Jacobian.

/// Central finite differences of the IKM: `dq/dx` (`N x N`) at `x`, step `step` on every pose
/// coordinate (error O(step^2)).
///
/// # Panics
/// If `x +- step` is outside the workspace.
pub fn fd_ikm<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &nalgebra::SVector<f64, N>,
    step: f64,
) -> nalgebra::SMatrix<f64, N, N>
where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let mut out = nalgebra::SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += step;
        xm[j] -= step;
        let qp = Rb::ikm(p, &xp).expect("x + step reachable");
        let qm = Rb::ikm(p, &xm).expect("x - step reachable");
        out.set_column(j, &((qp - qm) / (2.0 * step)));
    }
    out
}

/// The measured quantities `h = reading / ratio` (`R`) at `(x, q)`.
pub fn measured<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &nalgebra::SVector<f64, N>,
    q: &nalgebra::SVector<f64, N>,
) -> nalgebra::SVector<f64, R>
where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let r = Rb::rkm(p, x, q);
    nalgebra::SVector::<f64, R>::from_fn(|k, _| r[k] / Rb::SENSORS[k].ratio)
}

/// Central finite differences of `h(x, q)` (`R x N` each): `(dh/dx, dh/dq)` with `x` and `q`
/// moved independently (the partial derivatives, off the closure manifold).
pub fn fd_sensor_partials<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &nalgebra::SVector<f64, N>,
    q: &nalgebra::SVector<f64, N>,
    step: f64,
) -> (nalgebra::SMatrix<f64, R, N>, nalgebra::SMatrix<f64, R, N>)
where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let mut hx = nalgebra::SMatrix::<f64, R, N>::zeros();
    let mut hq = nalgebra::SMatrix::<f64, R, N>::zeros();
    for j in 0..N {
        let (mut xp, mut xm, mut qp, mut qm) = (*x, *x, *q, *q);
        xp[j] += step;
        xm[j] -= step;
        qp[j] += step;
        qm[j] -= step;
        let dx = (measured::<Rb, N, R>(p, &xp, q) - measured::<Rb, N, R>(p, &xm, q)) / (2.0 * step);
        let dq = (measured::<Rb, N, R>(p, x, &qp) - measured::<Rb, N, R>(p, x, &qm)) / (2.0 * step);
        hx.set_column(j, &dx);
        hq.set_column(j, &dq);
    }
    (hx, hq)
}

/// Total sensor Jacobian `H = dh/dq` along the closure, by finite differences only: with
/// `G = d h(x, IKM(x)) / dx` (central differences) and `J^-1 = dq/dx` from [`fd_ikm`],
/// `H = G (J^-1)^-1`.
///
/// # Panics
/// If the finite-difference `dq/dx` is singular or a step leaves the workspace.
pub fn fd_sensor_jacobian<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &nalgebra::SVector<f64, N>,
    step: f64,
) -> nalgebra::SMatrix<f64, R, N>
where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let on_manifold = |x: &nalgebra::SVector<f64, N>| {
        let q = Rb::ikm(p, x).expect("reachable");
        measured::<Rb, N, R>(p, x, &q)
    };
    let mut g = nalgebra::SMatrix::<f64, R, N>::zeros();
    for j in 0..N {
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += step;
        xm[j] -= step;
        g.set_column(j, &((on_manifold(&xp) - on_manifold(&xm)) / (2.0 * step)));
    }
    let jinv = fd_ikm::<Rb, N, R>(p, x, step);
    g * jinv.try_inverse().expect("regular pose")
}

/// The TEJ as the SVD pseudo-inverse of `M = [I_N; H]` (`N x (N+R)`, dynamically sized), the
/// definition for unit weights.
pub fn pinv_extended<const N: usize, const R: usize>(
    h: &nalgebra::SMatrix<f64, R, N>,
) -> nalgebra::DMatrix<f64> {
    let m = nalgebra::DMatrix::<f64>::from_fn(N + R, N, |i, j| {
        if i < N {
            f64::from(u8::from(i == j))
        } else {
            h[(i - N, j)]
        }
    });
    m.pseudo_inverse(1e-14).expect("SVD converges")
}

/// The generated TEJ blocks `[motor | sensor]` as one `N x (N+R)` dynamic matrix.
pub fn tej_matrix<const N: usize, const R: usize>(
    t: &pkm::Tej<f64, N, R>,
) -> nalgebra::DMatrix<f64> {
    nalgebra::DMatrix::<f64>::from_fn(N, N + R, |i, j| {
        if j < N {
            t.motor[(i, j)]
        } else {
            t.sensor[(i, j - N)]
        }
    })
}

// ---------------------------------------------------------------------------------------------
// FKM and control tests (tests/tests/fkm.rs, tests/tests/control.rs): Gaussian noise and random
// directions.

impl Rng {
    /// Standard normal deviate (Box-Muller on two uniforms).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(0.0, 1.0); // in (0, 1]
        let u2 = self.uniform(0.0, 1.0);
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A vector of `N` coordinates in which the coordinates flagged in `group` form a random
    /// direction (uniform on their sphere) of norm `norm`, the others being zero.
    pub fn direction<const N: usize>(
        &mut self,
        group: &[bool; N],
        norm: f64,
    ) -> nalgebra::SVector<f64, N> {
        loop {
            let v =
                nalgebra::SVector::<f64, N>::from_fn(
                    |i, _| {
                        if group[i] { self.normal() } else { 0.0 }
                    },
                );
            let n = v.norm();
            if n > 1e-6 || !group.iter().any(|&g| g) {
                return if n > 0.0 { v * (norm / n) } else { v };
            }
        }
    }
}
