//! Shared helpers for the numeric tests: a seeded generator, workspace sampling, generic
//! finite-difference oracles and the numeric battery common to every generated robot.

/// The workspace's seeded generator ([`pkm::rng::Rng`], PCG64 MCG), with the test-workspace
/// samplers below; every draw of [`pkm::rng::Rng`] is reached through `Deref`.
#[derive(Clone, Debug)]
pub struct Rng(pkm::rng::Rng);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(pkm::rng::Rng::new(seed))
    }
}

impl core::ops::Deref for Rng {
    type Target = pkm::rng::Rng;
    fn deref(&self) -> &pkm::rng::Rng {
        &self.0
    }
}

impl core::ops::DerefMut for Rng {
    fn deref_mut(&mut self) -> &mut pkm::rng::Rng {
        &mut self.0
    }
}

impl Rng {
    /// A pose `[x, y, z, theta]` uniform in the H4 test workspace of the ICRA 2002 paper
    /// (docs/h4.md §3.1): x, y in [-0.1, 0.1] m, z in [-0.45, -0.35] m, theta in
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

    /// A pose `[x, y, z, roll, pitch, yaw]` uniform in the Gough-Stewart test workspace:
    /// x, y in [-0.1, 0.1] m, z in [0.6, 0.8] m, angles in [-10, 10] deg (in rad).
    pub fn gough_stewart_pose(&mut self) -> [f64; 6] {
        let a = 10f64.to_radians();
        [
            self.uniform(-0.1, 0.1),
            self.uniform(-0.1, 0.1),
            self.uniform(0.6, 0.8),
            self.uniform(-a, a),
            self.uniform(-a, a),
            self.uniform(-a, a),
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
// Generic oracles for any generated robot (used by the delta, linear_delta, gough_stewart and h4
// batteries): central finite differences of any function, of the IKM and of the measured
// quantities, and the SVD pseudo-inverse of the extended Jacobian.

/// Central finite differences of `f` at `x` (`M x N`), step `step` on every coordinate of `x`
/// (error O(step^2)): column `j` is `(f(x + step e_j) - f(x - step e_j)) / (2 step)`.
pub fn central_diff<const M: usize, const N: usize>(
    x: &nalgebra::SVector<f64, N>,
    step: f64,
    mut f: impl FnMut(&nalgebra::SVector<f64, N>) -> nalgebra::SVector<f64, M>,
) -> nalgebra::SMatrix<f64, M, N> {
    let mut out = nalgebra::SMatrix::<f64, M, N>::zeros();
    for j in 0..N {
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += step;
        xm[j] -= step;
        out.set_column(j, &((f(&xp) - f(&xm)) / (2.0 * step)));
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

/// Central-difference oracles of one robot at the parameters `p`, step `step` on every
/// coordinate (error O(step^2)).
///
/// # Panics
/// The methods that evaluate the IKM panic if a step leaves the workspace;
/// [`sensor_jacobian`](Self::sensor_jacobian) also at a singular pose.
pub struct FiniteDifferences<'a, Rb, const N: usize, const R: usize>
where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    /// The robot's parameters.
    pub p: &'a Rb::Params,
    /// The step (m or rad).
    pub step: f64,
}

impl<Rb, const N: usize, const R: usize> FiniteDifferences<'_, Rb, N, R>
where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    /// `dq/dx` (`N x N`) of the IKM at `x`.
    pub fn ikm(&self, x: &nalgebra::SVector<f64, N>) -> nalgebra::SMatrix<f64, N, N> {
        central_diff(x, self.step, |x| {
            Rb::ikm(self.p, x).expect("x +- step reachable")
        })
    }

    /// `(dh/dx, dh/dq)` (`R x N` each) of the measured quantities at `(x, q)`, `x` and `q`
    /// moved independently (the partial derivatives, off the closure manifold).
    pub fn sensor_partials(
        &self,
        x: &nalgebra::SVector<f64, N>,
        q: &nalgebra::SVector<f64, N>,
    ) -> (nalgebra::SMatrix<f64, R, N>, nalgebra::SMatrix<f64, R, N>) {
        (
            central_diff(x, self.step, |x| measured::<Rb, N, R>(self.p, x, q)),
            central_diff(q, self.step, |q| measured::<Rb, N, R>(self.p, x, q)),
        )
    }

    /// `G = d h(x, IKM(x)) / dx` (`R x N`): the measured quantities along the closure
    /// manifold, `G = H J^-1`.
    pub fn sensor_along_closure(
        &self,
        x: &nalgebra::SVector<f64, N>,
    ) -> nalgebra::SMatrix<f64, R, N> {
        central_diff(x, self.step, |x| {
            let q = Rb::ikm(self.p, x).expect("reachable");
            measured::<Rb, N, R>(self.p, x, &q)
        })
    }

    /// The total sensor Jacobian `H = dh/dq` along the closure, by finite differences only:
    /// `H = G (J^-1)^-1` with `G` from [`sensor_along_closure`](Self::sensor_along_closure)
    /// and `J^-1 = dq/dx` from [`ikm`](Self::ikm).
    pub fn sensor_jacobian(&self, x: &nalgebra::SVector<f64, N>) -> nalgebra::SMatrix<f64, R, N> {
        let jinv = self.ikm(x);
        self.sensor_along_closure(x) * jinv.try_inverse().expect("regular pose")
    }
}

/// The TEJ as the SVD pseudo-inverse of `M = [I_N; H]` (`N x (N+R)`, dynamically sized), the
/// definition for unit weights.
pub fn pinv_extended<const N: usize, const R: usize>(
    h: &nalgebra::SMatrix<f64, R, N>,
) -> nalgebra::DMatrix<f64> {
    weighted_pinv_extended(h, &[1.0; R])
}

/// The TEJ as the weighted pseudo-inverse `M+ = (W^1/2 M)^+ W^1/2` of `M = [I_N; H]`
/// (`N x (N+R)`, dynamically sized), `W = diag(1, .., 1, weights)`: the minimiser of
/// `|W^1/2 (M dx - e)|` (runtime/src/robot.rs, `ParallelRobot::tej`). With unit weights
/// every scaling is by exactly 1, so it is [`pinv_extended`] to the last bit.
pub fn weighted_pinv_extended<const N: usize, const R: usize>(
    h: &nalgebra::SMatrix<f64, R, N>,
    weights: &[f64; R],
) -> nalgebra::DMatrix<f64> {
    let sqrt_w = |i: usize| if i < N { 1.0 } else { weights[i - N].sqrt() };
    let m = nalgebra::DMatrix::<f64>::from_fn(N + R, N, |i, j| {
        let entry = if i < N {
            f64::from(u8::from(i == j))
        } else {
            h[(i - N, j)]
        };
        sqrt_w(i) * entry
    });
    let x = m.clone().pseudo_inverse(1e-14).expect("SVD converges");
    // nalgebra's SVD leaves errors up to ~1.6e-11 when singular values repeat, which they do
    // here (M = [I; H] has N - R singular values equal to 1): one Newton-Schulz step
    // X <- 2X - X M X, quadratically convergent to M+, brings the reference to ~1e-16.
    let x = &x * 2.0 - &x * &m * &x;
    nalgebra::DMatrix::<f64>::from_fn(N, N + R, |i, j| x[(i, j)] * sqrt_w(j))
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

/// Asserts that every named worst-case error is below `bound`.
///
/// # Panics
/// On the first error `e` with `!(e < bound)` (so also on NaN), naming it.
pub fn assert_all_below(errors: &[(&str, f64)], bound: f64) {
    for &(name, e) in errors {
        assert!(e < bound, "{name}: relative error {e:e} >= {bound:e}");
    }
}

/// Prints `title: name error, ...` on one line, then [`assert_all_below`].
pub fn report_all_below(title: &str, errors: &[(&str, f64)], bound: f64) {
    let list: Vec<String> = errors
        .iter()
        .map(|(name, e)| format!("{name} {e:.3e}"))
        .collect();
    println!("{title}: {}", list.join(", "));
    assert_all_below(errors, bound);
}

/// The largest error seen under each name, in the order the names first appear; a NaN
/// counts as infinite (so that `f64::max` cannot hide it).
#[derive(Clone, Debug, Default)]
pub struct Worst(Vec<(&'static str, f64)>);

impl Worst {
    /// Records `error` under `name`.
    pub fn record(&mut self, name: &'static str, error: f64) {
        let error = if error.is_nan() { f64::INFINITY } else { error };
        match self.0.iter_mut().find(|(n, _)| *n == name) {
            Some((_, worst)) => *worst = worst.max(error),
            None => self.0.push((name, error)),
        }
    }

    /// [`report_all_below`] on the worst errors.
    pub fn report_below(&self, title: &str, bound: f64) {
        report_all_below(title, &self.0, bound);
    }
}

// ---------------------------------------------------------------------------------------------
// The numeric battery: each function is one battery item over the poses it is given, prints
// its worst errors on one line and asserts them. tests/tests/battery.rs runs the generic items
// on every robot of the registry ([`registry`]); the robot's own test file runs the items that
// need its independent reference model (closure, sensor model).

/// `count` poses drawn by `sample` from a generator seeded with `seed`.
pub fn draw<const N: usize>(
    seed: u64,
    count: usize,
    mut sample: impl FnMut(&mut Rng) -> nalgebra::SVector<f64, N>,
) -> impl Iterator<Item = nalgebra::SVector<f64, N>> {
    let mut rng = Rng::new(seed);
    (0..count).map(move |_| sample(&mut rng))
}

/// The IKM at a pose of the test workspace.
///
/// # Panics
/// If `x` is unreachable.
fn ikm_in_workspace<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &nalgebra::SVector<f64, N>,
) -> nalgebra::SVector<f64, N>
where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    Rb::ikm(p, x).expect("reachable")
}

/// A worst-case error of a battery: how it is printed (`label = worst unit`) and the bound it
/// must stay strictly below.
#[derive(Clone, Copy, Debug)]
pub struct Bound {
    /// Printed name, e.g. `"max |q - Klipper|"`.
    pub label: &'static str,
    /// Printed unit, e.g. `"m"`.
    pub unit: &'static str,
    /// Strict upper bound of the worst error.
    pub below: f64,
}

impl Bound {
    /// `label = worst unit`, with `worst < below` required.
    pub const fn new(label: &'static str, unit: &'static str, below: f64) -> Self {
        Self { label, unit, below }
    }
}

/// Closure battery: at every pose, `q = IKM(x)`; `independent(x, q)` gives the robot's own
/// errors against its independent model (one per entry of `checks`, worst kept) and the
/// generated closure residuals `f(x, q)` must stay below `f_below` (m^2). Prints
/// `checks[0].label = worst unit, ..., max f = worst m^2` and asserts every bound.
///
/// # Panics
/// If a pose is unreachable or a bound is exceeded (or in `independent`).
pub fn closure_residuals<Rb, const N: usize, const R: usize, const K: usize>(
    p: &Rb::Params,
    poses: impl IntoIterator<Item = nalgebra::SVector<f64, N>>,
    checks: [Bound; K],
    mut independent: impl FnMut(&nalgebra::SVector<f64, N>, &nalgebra::SVector<f64, N>) -> [f64; K],
    f_below: f64,
) where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let (mut worst, mut worst_f) = ([0.0f64; K], 0.0f64);
    for x in poses {
        let q = ikm_in_workspace::<Rb, N, R>(p, &x);
        for (w, e) in worst.iter_mut().zip(independent(&x, &q)) {
            *w = w.max(e);
        }
        worst_f = worst_f.max(Rb::constraints(p, &x, &q).amax());
    }
    let mut line: Vec<String> = checks
        .iter()
        .zip(worst)
        .map(|(c, w)| format!("{} = {w:e} {}", c.label, c.unit))
        .collect();
    line.push(format!("max f = {worst_f:e} m^2"));
    println!("{}", line.join(", "));
    for (c, w) in checks.iter().zip(worst) {
        assert!(
            w < c.below,
            "{} = {w:e} {} >= {:e}",
            c.label,
            c.unit,
            c.below
        );
    }
    assert!(worst_f < f_below, "max f = {worst_f:e} m^2 >= {f_below:e}");
}

/// Inverse-Jacobian battery: `J^-1 = J_q^-1 J_x` against the central differences of the IKM
/// (relative Frobenius error below 1e-6), and `J (dq/dx)_FD = I` to 1e-6 at every pose.
///
/// # Panics
/// If a pose is unreachable or singular, or a bound is exceeded.
pub fn inverse_jacobian_matches_fd<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    poses: impl IntoIterator<Item = nalgebra::SVector<f64, N>>,
    step: f64,
) where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let mut worst = 0.0f64;
    for x in poses {
        let q = ikm_in_workspace::<Rb, N, R>(p, &x);
        let jac = Rb::jacobians(p, &x, &q).expect("regular");
        let jinv = jac.jq.try_inverse().expect("no serial singularity") * jac.jx;
        let fd = FiniteDifferences::<Rb, N, R> { p, step }.ikm(&x);
        worst = worst.max(rel_err(&jinv, &fd));
        let d = max_abs_diff(&(jac.j * fd), &nalgebra::SMatrix::<f64, N, N>::identity());
        assert!(d < 1e-6, "{x:?}: |J (dq/dx)_FD - I| = {d:e}");
    }
    println!(
        "{}: max relative error of J^-1 = J_q^-1 J_x vs central FD (step {step}): {worst:e}",
        Rb::NAME
    );
    assert!(worst < 1e-6, "J^-1 vs FD: {worst:e}");
}

/// `dq/dx` by dual numbers through the IKM (through any numeric solve in it) against
/// `J^-1 = (J_x^-1 J_q)^-1` at every pose: the worst difference relative to `max |J^-1|`.
///
/// # Panics
/// If a pose is unreachable or `J` singular.
pub fn ikm_dual_derivative_vs_inverse_jacobian<Rb, const N: usize, const R: usize>(
    poses: impl IntoIterator<Item = nalgebra::SVector<f64, N>>,
) -> f64
where
    Rb: pkm::ParallelRobot<f64, N, R> + pkm::ParallelRobot<num_dual::Dual64, N, R>,
{
    use num_dual::Dual64;
    let p = <Rb as pkm::ParallelRobot<f64, N, R>>::nominal();
    let pd = <Rb as pkm::ParallelRobot<Dual64, N, R>>::nominal();
    let mut worst = 0.0f64;
    for x in poses {
        let q = <Rb as pkm::ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
        let jac = <Rb as pkm::ParallelRobot<f64, N, R>>::jacobians(&p, &x, &q).expect("regular");
        let inverse = jac.j.try_inverse().expect("invertible");
        let scale = inverse.amax();
        for j in 0..N {
            let mut xd = x.map(Dual64::from_re);
            xd[j] = Dual64::new(x[j], 1.0);
            let qd = <Rb as pkm::ParallelRobot<Dual64, N, R>>::ikm(&pd, &xd).expect("reachable");
            for i in 0..N {
                worst = worst.max((qd[i].eps - inverse[(i, j)]).abs() / scale);
            }
        }
    }
    worst
}

/// How the measured quantities depend on the motors directly (`dh/dq`).
#[derive(Clone, Copy, Debug)]
pub enum DirectQ {
    /// `h` depends on `q`: `dh/dq` is checked against central differences, like `dh/dx`.
    Depends,
    /// `h` does not depend on `q`: `dh/dq` must equal its central differences exactly (both
    /// zero); the message says why.
    Independent(&'static str),
}

/// Sensor-model battery: `independent(x, q)` is the error of the generated readings against the
/// robot's independent sensor model; its worst must stay below `model.below`. Prints
/// `label: worst unit`.
///
/// # Panics
/// If a pose is unreachable or the bound is exceeded.
pub fn sensor_model_matches<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    poses: impl IntoIterator<Item = nalgebra::SVector<f64, N>>,
    model: Bound,
    mut independent: impl FnMut(&nalgebra::SVector<f64, N>, &nalgebra::SVector<f64, N>) -> f64,
) where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let mut worst = 0.0f64;
    for x in poses {
        let q = ikm_in_workspace::<Rb, N, R>(p, &x);
        worst = worst.max(independent(&x, &q));
    }
    println!("{}: {worst:e} {}", model.label, model.unit);
    assert!(worst < model.below, "{}: {worst:e}", model.label);
}

/// Sensor-Jacobian battery: the partials `(dh/dx, dh/dq)` match their central differences
/// (see [`DirectQ`]) and the total `H` matches [`FiniteDifferences::sensor_jacobian`], both to a relative
/// 1e-6.
///
/// # Panics
/// If a pose is unreachable or singular, or a bound is exceeded.
pub fn sensors_match_fd<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    poses: impl IntoIterator<Item = nalgebra::SVector<f64, N>>,
    step: f64,
    direct: DirectQ,
) where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let (mut worst_part, mut worst_tot) = (0.0f64, 0.0f64);
    let fd = FiniteDifferences::<Rb, N, R> { p, step };
    for x in poses {
        let q = ikm_in_workspace::<Rb, N, R>(p, &x);
        let (hx, hq) = Rb::sensor_jacobians(p, &x, &q);
        let (fx, fq) = fd.sensor_partials(&x, &q);
        worst_part = worst_part.max(rel_err(&hx, &fx));
        match direct {
            DirectQ::Depends => worst_part = worst_part.max(rel_err(&hq, &fq)),
            DirectQ::Independent(why) => assert_eq!(hq, fq, "{why}"),
        }
        let h = Rb::sensor_jacobian(p, &x, &q).expect("regular pose");
        worst_tot = worst_tot.max(rel_err(&h, &fd.sensor_jacobian(&x)));
    }
    let partials = match direct {
        DirectQ::Depends => "partials",
        DirectQ::Independent(_) => "dh/dx",
    };
    println!(
        "{}: {partials} vs FD: {worst_part:e}; H vs FD: {worst_tot:e}",
        Rb::NAME
    );
    assert!(worst_part < 1e-6, "{partials} vs FD: {worst_part:e}");
    assert!(worst_tot < 1e-6, "H vs FD: {worst_tot:e}");
}

/// TEJ battery: the generated TEJ equals the SVD pseudo-inverse of `M = [I; H]`, weighted by
/// the sensors' weights ([`weighted_pinv_extended`]), to 1e-12 (max abs entry); `extra(x, q, tej)` adds the robot's own checks at every pose (its typed module
/// function, say).
///
/// # Panics
/// If a pose is unreachable or singular, or the bound is exceeded (or in `extra`).
pub fn tej_matches_pinv<Rb, const N: usize, const R: usize>(
    p: &Rb::Params,
    poses: impl IntoIterator<Item = nalgebra::SVector<f64, N>>,
    mut extra: impl FnMut(&nalgebra::SVector<f64, N>, &nalgebra::SVector<f64, N>, &pkm::Tej<f64, N, R>),
) where
    Rb: pkm::ParallelRobot<f64, N, R>,
{
    let mut worst = 0.0f64;
    for x in poses {
        let q = ikm_in_workspace::<Rb, N, R>(p, &x);
        let h = Rb::sensor_jacobian(p, &x, &q).unwrap();
        let t = Rb::tej(p, &x, &q).unwrap();
        let weights = std::array::from_fn(|k| Rb::SENSORS[k].weight);
        worst = worst.max((tej_matrix(&t) - weighted_pinv_extended(&h, &weights)).amax());
        extra(&x, &q, &t);
    }
    println!("{}: max |TEJ - pinv([I; H])| = {worst:e}", Rb::NAME);
    assert!(worst < 1e-12, "TEJ vs pinv([I; H]): {worst:e}");
}

/// f32 battery: the f32 instantiation (at the pose cast to f32) against the f64 one: joints
/// (max abs, printed in `q_unit`), `J` (relative Frobenius) and the TEJ blocks (max abs), all
/// below 1e-4.
///
/// # Panics
/// If a pose is unreachable or singular in either precision, or a bound is exceeded.
pub fn f32_agrees_with_f64<Rb, const N: usize, const R: usize>(
    p64: &<Rb as pkm::ParallelRobot<f64, N, R>>::Params,
    p32: &<Rb as pkm::ParallelRobot<f32, N, R>>::Params,
    poses: impl IntoIterator<Item = nalgebra::SVector<f64, N>>,
    q_unit: &str,
) where
    Rb: pkm::ParallelRobot<f64, N, R> + pkm::ParallelRobot<f32, N, R>,
{
    let (mut wq, mut wj, mut wt) = (0.0f64, 0.0f64, 0.0f64);
    for x in poses {
        let x32: nalgebra::SVector<f32, N> = x.cast();
        let q = ikm_in_workspace::<Rb, N, R>(p64, &x);
        let q32 = <Rb as pkm::ParallelRobot<f32, N, R>>::ikm(p32, &x32).unwrap();
        wq = wq.max((q32.cast::<f64>() - q).amax());
        let j = <Rb as pkm::ParallelRobot<f64, N, R>>::jacobians(p64, &x, &q).unwrap();
        let j32 = <Rb as pkm::ParallelRobot<f32, N, R>>::jacobians(p32, &x32, &q32).unwrap();
        wj = wj.max(rel_err(&j32.j.cast::<f64>(), &j.j));
        let t = <Rb as pkm::ParallelRobot<f64, N, R>>::tej(p64, &x, &q).unwrap();
        let t32 = <Rb as pkm::ParallelRobot<f32, N, R>>::tej(p32, &x32, &q32).unwrap();
        wt = wt
            .max((t32.motor.cast::<f64>() - t.motor).amax())
            .max((t32.sensor.cast::<f64>() - t.sensor).amax());
    }
    println!(
        "{}: f32 vs f64: q {wq:e} {q_unit}, J (relative) {wj:e}, TEJ {wt:e}",
        <Rb as pkm::ParallelRobot<f64, N, R>>::NAME
    );
    assert!(wq < 1e-4, "q: {wq:e}");
    assert!(wj < 1e-4, "J: {wj:e}");
    assert!(wt < 1e-4, "TEJ: {wt:e}");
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

/// A reachable, non-singular pose on the vertical axis (pose index 2, all others 0), scanned
/// outwards from 0 in 5 mm steps.
///
/// # Panics
/// If none exists within 2 m.
pub fn home<Rb: pkm::ParallelRobot<f64, N, R>, const N: usize, const R: usize>()
-> nalgebra::SVector<f64, N> {
    let p = Rb::nominal();
    for k in 0..400 {
        let mut x = nalgebra::SVector::<f64, N>::zeros();
        x[2] = if k % 2 == 0 {
            -0.005 * k as f64
        } else {
            0.005 * k as f64
        };
        if let Ok(q) = Rb::ikm(&p, &x)
            && Rb::jacobians(&p, &x, &q).is_ok()
        {
            return x;
        }
    }
    panic!("{}: no reachable pose on the z axis", Rb::NAME);
}

// ---------------------------------------------------------------------------------------------
// The test registry: every robot once, with its workspace and settings (`for_every_robot!`).

pub mod alloc_counter;
pub mod registry;
