//! The [`ParallelRobot`] trait that every generated robot implements, so that
//! forward kinematics, controllers and simulation are written once for all
//! robots, and the plain data types it returns.

use nalgebra::{RealField, SMatrix, SVector};
// Without std, `f64::sqrt` is the trait method (libm); with std the inherent one.
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

use crate::error::{Error, Result};
use crate::linalg;

/// Static description of one redundant sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorInfo {
    /// Name of the sensor in the model file.
    pub name: &'static str,
    /// Reading per unit of the measured quantity: `reading = ratio * h(x, q)`.
    pub ratio: f64,
    /// Smallest reading increment, in reading units.
    pub resolution: f64,
    /// Weight of this sensor in the TEJ (motors weigh 1).
    pub weight: f64,
    /// Unit of the measured quantity `h`: `"m"`, `"rad"` or `""`.
    pub unit: &'static str,
}

/// Jacobians at one configuration: `jx xdot = jq qdot`, `j = jx^-1 jq`
/// (`xdot = j qdot`); all `N x N`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobians<T, const N: usize> {
    /// `df/dx`, the parallel Jacobian (singular at parallel singularities).
    pub jx: SMatrix<T, N, N>,
    /// `-df/dq`, the serial Jacobian (singular at serial singularities).
    pub jq: SMatrix<T, N, N>,
    /// `jx^-1 jq`, mapping motor velocities to pose velocities.
    pub j: SMatrix<T, N, N>,
}

/// The TEJ (`M+`, `N x (N+R)`) as blocks: modified error
/// `= motor * e_q + sensor * e_r` (`e_r` in the measured quantity's units,
/// i.e. reading / ratio).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tej<T, const N: usize, const R: usize> {
    /// Motor block (`N x N`), applied to the `N` motor errors.
    pub motor: SMatrix<T, N, N>,
    /// Sensor block (`N x R`), applied to the `R` redundant sensor errors.
    pub sensor: SMatrix<T, N, R>,
}

impl<T: RealField + Copy, const N: usize, const R: usize> Tej<T, N, R> {
    /// The TEJ of a robot without redundant sensors (or with all weights
    /// zero): `motor = I` (`N x N`), `sensor = 0` (`N x R`).
    pub fn identity() -> Self {
        Self {
            motor: SMatrix::identity(),
            sensor: SMatrix::zeros(),
        }
    }

    /// Modified joint error `motor e_q + sensor e_r` (`N`) from the `N` motor
    /// errors `eq` and the `R` sensor errors `er` (reading / ratio units).
    pub fn apply(&self, eq: &SVector<T, N>, er: &SVector<T, R>) -> SVector<T, N> {
        linalg::apply_tej(&self.motor, &self.sensor, eq, er)
    }
}

/// What [`ParallelRobot::control_step`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlStep<T, const N: usize, const R: usize> {
    /// The joints `q = IKM(x_d)` (`N`).
    pub q: SVector<T, N>,
    /// The expected readings `r = RKM(x_d, q)` (`R`, reading units).
    pub r: SVector<T, R>,
    /// The mapped joint error `M+(x_d, q) [q - q_meas; (r - r_meas) / ratio]` (`N`).
    pub e: SVector<T, N>,
}

/// The sensor weights of `Rb` (`R`, from [`ParallelRobot::SENSORS`]).
pub fn sensor_weights<Rb, T, const N: usize, const R: usize>() -> SVector<T, R>
where
    Rb: ParallelRobot<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    sensor_field::<Rb, T, N, R>(|s| s.weight)
}

/// The sensor ratios of `Rb` (`R`, from [`ParallelRobot::SENSORS`]):
/// reading = ratio x measured quantity.
pub fn sensor_ratios<Rb, T, const N: usize, const R: usize>() -> SVector<T, R>
where
    Rb: ParallelRobot<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    sensor_field::<Rb, T, N, R>(|s| s.ratio)
}

/// One numeric field of each of `Rb`'s [`ParallelRobot::SENSORS`] (`R`).
fn sensor_field<Rb, T, const N: usize, const R: usize>(
    field: fn(&SensorInfo) -> f64,
) -> SVector<T, R>
where
    Rb: ParallelRobot<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    SVector::from_fn(|k, _| {
        Rb::SENSORS
            .get(k)
            .map_or_else(T::one, |s| nalgebra::convert(field(s)))
    })
}

/// A parallel robot with `N` degrees of freedom (pose `x` and motors `q` both
/// of size `N`) and `R` redundant sensors, with scalar type `T`.
///
/// Implementations (generated from a model file) supply the closure
/// equations and their derivatives; the provided methods derive the velocity
/// Jacobian, the sensor sensitivity and the TEJ from them.
pub trait ParallelRobot<T: RealField + Copy, const N: usize, const R: usize> {
    /// Geometric parameters of the robot (lengths, anchor points, ...).
    type Params: Clone + core::fmt::Debug;
    /// Robot name from the model file.
    const NAME: &'static str;
    /// Names of the `N` pose coordinates, in the order of `x`.
    const POSE_NAMES: [&'static str; N];
    /// Names of the `N` motors, in the order of `q`.
    const JOINT_NAMES: [&'static str; N];
    /// Which pose variables are rotations (rad); the others are translations (m).
    const POSE_IS_ANGLE: [bool; N] = [false; N];
    /// Which joints are revolute (rad); the others are prismatic (m). Generated robots set it
    /// from their actuators; the default says revolute.
    const JOINT_IS_ANGLE: [bool; N] = [true; N];
    /// Declared physical range `(lo, hi)` of each pose variable (m or rad), `None` where the
    /// model declares none. The IKM refuses a pose outside them ([`Error::OutOfRange`]) and
    /// the FKM takes a solution outside them for another assembly mode
    /// ([`Error::OtherAssemblyMode`]).
    const POSE_RANGES: [Option<(f64, f64)>; N] = [None; N];
    /// The `R` redundant sensors, in the order of the readings.
    const SENSORS: [SensorInfo; R];

    /// Nominal parameters from the model file.
    fn nominal() -> Self::Params;

    /// Names of the calibratable parameter slots (arrays 1-based, e.g. `L[2]`), so generic code
    /// (calibration, error draws) can address parameters without knowing the robot.
    const PARAM_NAMES: &'static [&'static str] = &[];

    /// Declared tolerance of each parameter slot, `PARAM_NAMES` order: `Some((lo, hi))`, the
    /// range (SI, offsets from the nominal value, `lo < hi`) in which the real value is
    /// expected (`tolerance 0.2 mm` is `(-0.0002, 0.0002)`), `None` where the model declares
    /// none. Calibration reads it as a prior; the simulation draws geometric errors in it.
    /// Empty by default (a hand-written robot declaring none); a generated robot lists every
    /// slot, `None` throughout when its model declares no tolerance.
    const PARAM_TOLERANCES: &'static [Option<(f64, f64)>] = &[];

    /// Value of parameter slot `slot` (SI), `None` past the last slot.
    fn param(p: &Self::Params, slot: usize) -> Option<T> {
        let _ = (p, slot);
        None
    }

    /// Set parameter slot `slot` (SI); `false` (and no change) past the last slot.
    fn set_param(p: &mut Self::Params, slot: usize, value: T) -> bool {
        let _ = (p, slot, value);
        false
    }

    /// Inverse kinematic model `q = ikm(x)` (`N -> N`).
    ///
    /// # Errors
    /// [`Error::Unreachable`] outside the workspace, [`Error::NonFinite`] on
    /// non-finite input.
    fn ikm(p: &Self::Params, x: &SVector<T, N>) -> Result<SVector<T, N>>;

    /// Closure residuals `f(x, q)` (`N`, one per chain; zero on a consistent
    /// configuration).
    fn constraints(p: &Self::Params, x: &SVector<T, N>, q: &SVector<T, N>) -> SVector<T, N>;

    /// `(jx, jq) = (df/dx, -df/dq)` (both `N x N`), not inverted.
    fn constraint_jacobians(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> (SMatrix<T, N, N>, SMatrix<T, N, N>);

    /// `(f(x, q), J_x)`: [`constraints`](Self::constraints) and the first matrix of
    /// [`constraint_jacobians`](Self::constraint_jacobians) at once (Newton's iteration;
    /// generated robots compute both in one program).
    fn constraints_and_jacobian(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> (SVector<T, N>, SMatrix<T, N, N>) {
        (
            Self::constraints(p, x, q),
            Self::constraint_jacobians(p, x, q).0,
        )
    }

    /// Declared range `(lo, hi)` of each joint (rad or m), `None` where the model declares
    /// none: the IKM refuses a pose needing a joint outside it.
    const JOINT_LIMITS: [Option<(f64, f64)>; N] = [None; N];

    /// Declared encoder resolution of each joint: one count (rad or m), `None` where the model
    /// declares none. The kinematics do not use it; the workspace analysis turns it into the
    /// tool pose error per count.
    const JOINT_RESOLUTIONS: [Option<f64>; N] = [None; N];

    /// The pose coordinates of the closed form's spheres ([`fkm_spheres`](Self::fkm_spheres)),
    /// in pose order; `None` without them.
    const FKM_SPHERE_COORDINATES: Option<[usize; 3]> = None;

    /// The other pose coordinates, each measured exactly by a redundant sensor
    /// (`(coordinate, sensor)`): known from the readings before the spheres
    /// ([`crate::fkm::fkm_measured`]). Empty when the joints alone give the spheres.
    const FKM_MEASURED: &'static [(usize, usize)] = &[];

    /// The closures at the joints `q` as spheres in the coordinates
    /// [`FKM_SPHERE_COORDINATES`](Self::FKM_SPHERE_COORDINATES) (`|x - c_i| = L_i`), with
    /// their working-mode margins, when the compiler recognised that shape (each closure's
    /// difference vector is those coordinates, up to signs, plus terms without them): the input
    /// of the closed-form FKM ([`crate::spheres::intersect`]). `x` supplies the measured
    /// coordinates ([`FKM_MEASURED`](Self::FKM_MEASURED)); its others are not read. `None`
    /// (the default) for every other model.
    fn fkm_spheres(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> Option<crate::spheres::ClosureSpheres<T, N>> {
        let _ = (p, x, q);
        None
    }

    /// Names of the dependent pose coordinates (a model's `depends { }`): the rest of the full
    /// pose, which the model's constraints fix from the `N` independent coordinates `x`.
    /// Empty for most robots.
    const DEPENDENT_NAMES: &'static [&'static str] = &[];

    /// The dependent pose coordinates at `x` (SI, [`DEPENDENT_NAMES`](Self::DEPENDENT_NAMES)
    /// order) written into `out`; nothing to write by default.
    ///
    /// # Errors
    /// [`Error::Length`] when `out` does not have `DEPENDENT_NAMES.len()` entries; a generated
    /// robot with dependent coordinates returns its constraints' solve errors
    /// (`NotConverged`, `Singular`, `NonFinite`, `OutOfRange`).
    fn dependent_coordinates_into(
        p: &Self::Params,
        x: &SVector<T, N>,
        out: &mut [T],
    ) -> Result<()> {
        let _ = (p, x);
        if out.len() != Self::DEPENDENT_NAMES.len() {
            return Err(Error::Length {
                what: "dependent coordinates",
                expected: Self::DEPENDENT_NAMES.len(),
                found: out.len(),
            });
        }
        Ok(())
    }

    /// Redundant readings `r = ratio * h(x, q)` (`R`).
    fn rkm(p: &Self::Params, x: &SVector<T, N>, q: &SVector<T, N>) -> SVector<T, R>;

    /// `(dh/dx, dh/dq)` (both `R x N`) of the measured quantities `h`
    /// (readings divided by their ratio).
    fn sensor_jacobians(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> (SMatrix<T, R, N>, SMatrix<T, R, N>);

    /// Parameter Jacobians `df/dp` (`N x P`) and `dh/dp` (`R x P`) at `(x, q)`, with
    /// `P = PARAM_NAMES.len()` and the slots in [`PARAM_NAMES`](Self::PARAM_NAMES) order,
    /// written column-major into `df_dp` (`N * P` entries, `(i, s)` at `s * N + i`) and
    /// `dh_dp` (`R * P` entries, `(k, s)` at `s * R + k`); `h` is the measured quantity
    /// (reading / ratio). No allocation.
    ///
    /// Generated robots override it with the symbolic derivatives; this default uses central
    /// differences through [`set_param`](Self::set_param) (step `sqrt(eps) * max(1, |p_s|)`),
    /// so hand-written robots get a usable approximation.
    ///
    /// # Errors
    /// [`Error::Length`] when a slice has the wrong length (nothing written);
    /// [`Error::NonFinite`] for non-finite `x`, `q` or a non-finite result.
    fn param_jacobians_into(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        df_dp: &mut [T],
        dh_dp: &mut [T],
    ) -> Result<()> {
        let slots = Self::PARAM_NAMES.len();
        check_param_jacobian_lengths(N, R, slots, df_dp.len(), dh_dp.len())?;
        check_inputs(x, q)?;
        let ratios = sensor_ratios::<Self, T, N, R>();
        let eps: T = nalgebra::convert(f64::EPSILON.sqrt());
        let two: T = nalgebra::convert(2.0);
        for s in 0..slots {
            let Some(v) = Self::param(p, s) else {
                continue;
            };
            let step = eps * v.abs().max(T::one());
            let (mut up, mut down) = (p.clone(), p.clone());
            Self::set_param(&mut up, s, v + step);
            Self::set_param(&mut down, s, v - step);
            let df = (Self::constraints(&up, x, q) - Self::constraints(&down, x, q)) / (two * step);
            let dr = (Self::rkm(&up, x, q) - Self::rkm(&down, x, q)) / (two * step);
            for (i, d) in df.iter().enumerate() {
                if let Some(slot) = df_dp.get_mut(s * N + i) {
                    *slot = *d;
                }
            }
            for (k, d) in dr.iter().enumerate() {
                if let Some(slot) = dh_dp.get_mut(s * R + k) {
                    *slot = *d / ratios[k];
                }
            }
        }
        check_finite_result(df_dp, dh_dp)
    }

    /// The pose's and the measured quantities' sensitivity to the parameters at fixed motors,
    /// from [`param_jacobians_into`](Self::param_jacobians_into): differentiating
    /// `f(x(p), q; p) = 0` gives
    ///
    /// `dx/dp = -J_x^-1 df/dp` (`N x P`) and `dh/dp|total = dh/dp + dh/dx dx/dp` (`R x P`),
    ///
    /// written column-major into `dx_dp` (`N * P`) and `dh_dp` (`R * P`), as
    /// `param_jacobians_into` lays them out. No allocation (the slices are transformed in
    /// place, one column at a time).
    ///
    /// # Errors
    /// Those of `param_jacobians_into`; [`Error::Singular`] near a parallel singularity
    /// (`J_x` is inverted by [`linalg::solve_jacobian`]), [`Error::NonFinite`] for a
    /// non-finite result.
    fn param_sensitivities_into(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        dx_dp: &mut [T],
        dh_dp: &mut [T],
    ) -> Result<()> {
        Self::param_jacobians_into(p, x, q, dx_dp, dh_dp)?;
        let (jx, _) = Self::constraint_jacobians(p, x, q);
        let jx_inv = linalg::solve_jacobian(&jx, &SMatrix::<T, N, N>::identity())?;
        let (hx, _) = Self::sensor_jacobians(p, x, q);
        for s in 0..Self::PARAM_NAMES.len() {
            // Lengths were checked by `param_jacobians_into`.
            let Some(f_col) = dx_dp.get_mut(s * N..(s + 1) * N) else {
                break;
            };
            let df = SVector::<T, N>::from_fn(|i, _| f_col.get(i).copied().unwrap_or_else(T::zero));
            let dx = -(jx_inv * df);
            for (out, v) in f_col.iter_mut().zip(dx.iter()) {
                *out = *v;
            }
            if let Some(h_col) = dh_dp.get_mut(s * R..(s + 1) * R) {
                for (out, v) in h_col.iter_mut().zip((hx * dx).iter()) {
                    *out += *v;
                }
            }
        }
        check_finite_result(dx_dp, dh_dp)
    }

    /// Velocity Jacobians at `(x, q)`: `J = jx^-1 jq` (`N x N`) via
    /// [`linalg::solve_jacobian`].
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite `x` (`"pose"`), `q` (`"joints"`) or
    /// Jacobian entries; [`Error::Singular`] near a parallel singularity.
    fn jacobians(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> Result<Jacobians<T, N>> {
        check_inputs(x, q)?;
        let (jx, jq) = Self::constraint_jacobians(p, x, q);
        let j = linalg::solve_jacobian(&jx, &jq)?;
        Ok(Jacobians { jx, jq, j })
    }

    /// Total sensitivity of the measured quantities to the motors,
    /// `H = dh/dx J + dh/dq` (`R x N`), since `hdot = dh/dx xdot + dh/dq qdot`
    /// and `xdot = J qdot`.
    ///
    /// # Errors
    /// Those of [`jacobians`](Self::jacobians), and [`Error::NonFinite`] for
    /// non-finite sensor Jacobians (`"sensor jacobian"`) or result.
    fn sensor_jacobian(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> Result<SMatrix<T, R, N>> {
        let jac = Self::jacobians(p, x, q)?;
        let (hx, hq) = Self::sensor_jacobians(p, x, q);
        total_sensor_jacobian(&hx, &hq, &jac.j)
    }

    /// TEJ at `(x, q)`: `M+ = (M^T W M)^-1 M^T W` (`N x (N+R)`, as blocks) with
    /// `M = [I; H]`, `H` from [`sensor_jacobian`](Self::sensor_jacobian) and
    /// `W = diag(1, .., 1, SENSORS[k].weight)`.
    ///
    /// With `R == 0` it is the identity (only the inputs are checked: no
    /// Jacobian is needed, so it also holds at singular poses). With `R == 1`
    /// it uses the closed form [`linalg::tej_rank_one`] (exact, no
    /// factorisation, the paper's formula); otherwise [`linalg::tej`].
    ///
    /// When the Jacobians are needed as well, [`kinematics`](Self::kinematics)
    /// gives both from one Jacobian solve.
    ///
    /// # Errors
    /// Those of [`sensor_jacobian`](Self::sensor_jacobian) and of
    /// [`linalg::tej`].
    fn tej(p: &Self::Params, x: &SVector<T, N>, q: &SVector<T, N>) -> Result<Tej<T, N, R>> {
        if R == 0 {
            check_inputs(x, q)?;
            return Ok(Tej::identity());
        }
        let h = Self::sensor_jacobian(p, x, q)?;
        tej_of::<Self, T, N, R>(&h)
    }

    /// [`jacobians`](Self::jacobians) and [`tej`](Self::tej) at `(x, q)`
    /// together, from one constraint-Jacobian evaluation and one Jacobian
    /// solve (`tej` alone recomputes the Jacobians). Same values as the two
    /// calls.
    ///
    /// # Errors
    /// Those of [`jacobians`](Self::jacobians), then those of
    /// [`tej`](Self::tej); unlike `tej` with `R == 0`, a singular pose is an
    /// error here (the Jacobians are part of the result).
    fn kinematics(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
    ) -> Result<(Jacobians<T, N>, Tej<T, N, R>)> {
        check_inputs(x, q)?;
        let (jx, jq) = Self::constraint_jacobians(p, x, q);
        kinematics_from::<Self, T, N, R>(p, x, q, jx, jq)
    }

    /// `q = ikm(x)` and the constraint Jacobians `(jx, jq)` at `(x, q)`, in
    /// one call. The default is [`ikm`](Self::ikm) then
    /// [`constraint_jacobians`](Self::constraint_jacobians); generated robots
    /// override it with a fused function that reuses the IKM's intermediate
    /// values (e.g. `sin q_i` and `cos q_i` from the closed-form solve instead
    /// of libm calls). Same values to rounding.
    ///
    /// # Errors
    /// Those of [`ikm`](Self::ikm).
    #[allow(clippy::type_complexity)]
    fn ikm_with_constraint_jacobians(
        p: &Self::Params,
        x: &SVector<T, N>,
    ) -> Result<(SVector<T, N>, SMatrix<T, N, N>, SMatrix<T, N, N>)> {
        let q = Self::ikm(p, x)?;
        let (jx, jq) = Self::constraint_jacobians(p, x, &q);
        Ok((q, jx, jq))
    }

    /// The kinematics of a control step at the set-point `x`: `q = ikm(x)`,
    /// then [`kinematics`](Self::kinematics) at `(x, q)`, with the IKM and the
    /// constraint Jacobians fused
    /// ([`ikm_with_constraint_jacobians`](Self::ikm_with_constraint_jacobians)).
    ///
    /// # Errors
    /// Those of [`ikm`](Self::ikm), then those of
    /// [`kinematics`](Self::kinematics).
    #[allow(clippy::type_complexity)]
    fn ikm_kinematics(
        p: &Self::Params,
        x: &SVector<T, N>,
    ) -> Result<(SVector<T, N>, Jacobians<T, N>, Tej<T, N, R>)> {
        let (q, jx, jq) = Self::ikm_with_constraint_jacobians(p, x)?;
        check_inputs(x, &q)?;
        let (jac, tej) = kinematics_from::<Self, T, N, R>(p, x, &q, jx, jq)?;
        Ok((q, jac, tej))
    }

    /// The mapped joint error of the redundant-sensor law at `(x, q)`:
    /// `e = M+(x, q) [eq; er]` (`N`), `M+` the [`tej`](Self::tej), `eq` the `N` motor errors
    /// and `er` the `R` sensor errors (reading / ratio units).
    ///
    /// The default is `tej(p, x, q)?.apply(eq, er)`. Generated robots with sensors override it
    /// with one fused function (the constraint and sensor Jacobians in one program, one
    /// transposed solve per sensor instead of `J`, no `M+`; [`crate::step`]); same values to
    /// rounding, same errors.
    ///
    /// # Errors
    /// Those of [`tej`](Self::tej).
    fn tej_error(
        p: &Self::Params,
        x: &SVector<T, N>,
        q: &SVector<T, N>,
        eq: &SVector<T, N>,
        er: &SVector<T, R>,
    ) -> Result<SVector<T, N>> {
        Ok(Self::tej(p, x, q)?.apply(eq, er))
    }

    /// One redundant-sensor control step at the set-point `x_d` with the measured motors
    /// `q_meas` (`N`) and readings `r_meas` (`R`): `q = ikm(x_d)`, `r = rkm(x_d, q)` and
    /// `e = M+(x_d, q) [q - q_meas; (r - r_meas) / ratio]`.
    ///
    /// The default is [`ikm_kinematics`](Self::ikm_kinematics), [`rkm`](Self::rkm) and
    /// [`Tej::apply`]. Generated robots with sensors override it with one fused function: the
    /// IKM, the constraint and sensor Jacobians and the readings in one program (sin q and
    /// cos q from the closed-form solves), then the tail of [`crate::step`]; same values to
    /// rounding, same errors.
    ///
    /// # Errors
    /// Those of [`ikm_kinematics`](Self::ikm_kinematics).
    fn control_step(
        p: &Self::Params,
        x_d: &SVector<T, N>,
        q_meas: &SVector<T, N>,
        r_meas: &SVector<T, R>,
    ) -> Result<ControlStep<T, N, R>> {
        let (q, _, tej) = Self::ikm_kinematics(p, x_d)?;
        let r = Self::rkm(p, x_d, &q);
        let er = (r - r_meas).component_div(&sensor_ratios::<Self, T, N, R>());
        let e = tej.apply(&(q - q_meas), &er);
        Ok(ControlStep { q, r, e })
    }
}

/// The shared tail of [`ParallelRobot::kinematics`]: `J` from `(jx, jq)`, then
/// `H` and the TEJ from that `J`.
fn kinematics_from<Rb, T, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<T, N>,
    q: &SVector<T, N>,
    jx: SMatrix<T, N, N>,
    jq: SMatrix<T, N, N>,
) -> Result<(Jacobians<T, N>, Tej<T, N, R>)>
where
    Rb: ParallelRobot<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    let j = linalg::solve_jacobian(&jx, &jq)?;
    let jac = Jacobians { jx, jq, j };
    if R == 0 {
        return Ok((jac, Tej::identity()));
    }
    let (hx, hq) = Rb::sensor_jacobians(p, x, q);
    let h = total_sensor_jacobian(&hx, &hq, &j)?;
    Ok((jac, tej_of::<Rb, T, N, R>(&h)?))
}

/// `H = hx J + hq` with the finiteness checks of
/// [`ParallelRobot::sensor_jacobian`].
fn total_sensor_jacobian<T: RealField + Copy, const N: usize, const R: usize>(
    hx: &SMatrix<T, R, N>,
    hq: &SMatrix<T, R, N>,
    j: &SMatrix<T, N, N>,
) -> Result<SMatrix<T, R, N>> {
    if !linalg::all_finite(hx) || !linalg::all_finite(hq) {
        return Err(Error::NonFinite {
            what: "sensor jacobian",
        });
    }
    let h = hx * j + hq;
    if !linalg::all_finite(&h) {
        return Err(Error::NonFinite { what: "result" });
    }
    Ok(h)
}

/// The TEJ of [`ParallelRobot::tej`] from `H` (`R >= 1`).
fn tej_of<Rb, T, const N: usize, const R: usize>(h: &SMatrix<T, R, N>) -> Result<Tej<T, N, R>>
where
    Rb: ParallelRobot<T, N, R> + ?Sized,
    T: RealField + Copy,
{
    tej_weighted(h, &sensor_weights::<Rb, T, N, R>())
}

/// `M+ [eq; er]` from the constraint and sensor Jacobians, by the separate calls' steps: `J`
/// ([`linalg::solve_jacobian`], with its exact condition), `H`, the TEJ of
/// [`ParallelRobot::tej`] with the weights `w`, [`Tej::apply`]. The exact path of
/// [`crate::step::tej_error`].
pub(crate) fn exact_tej_error<T: RealField + Copy, const N: usize, const R: usize>(
    jx: &SMatrix<T, N, N>,
    jq: &SMatrix<T, N, N>,
    (hx, hq): (&SMatrix<T, R, N>, &SMatrix<T, R, N>),
    w: &SVector<T, R>,
    eq: &SVector<T, N>,
    er: &SVector<T, R>,
) -> Result<SVector<T, N>> {
    let j = linalg::solve_jacobian(jx, jq)?;
    if R == 0 {
        return Ok(*eq);
    }
    let h = total_sensor_jacobian(hx, hq, &j)?;
    Ok(tej_weighted(&h, w)?.apply(eq, er))
}

/// The TEJ of `H` (`R >= 1`) with the sensor weights `w`.
fn tej_weighted<T: RealField + Copy, const N: usize, const R: usize>(
    h: &SMatrix<T, R, N>,
    w: &SVector<T, R>,
) -> Result<Tej<T, N, R>> {
    if R == 1 {
        // The single row of H as a column; indices are bounded by N and R == 1.
        let j = SVector::<T, N>::from_fn(|i, _| h.get((0, i)).copied().unwrap_or_else(T::zero));
        let w0 = w.get(0).copied().unwrap_or_else(T::one);
        let (motor, s) = linalg::tej_rank_one(&j, w0)?;
        let sensor = SMatrix::<T, N, R>::from_fn(|i, _| s.get(i).copied().unwrap_or_else(T::zero));
        return Ok(Tej { motor, sensor });
    }
    let (motor, sensor) = linalg::tej(h, w)?;
    Ok(Tej { motor, sensor })
}

/// [`Error::Length`] unless the output slices of
/// [`ParallelRobot::param_jacobians_into`] hold `n * slots` and `r * slots` entries. Public
/// (hidden) so the generated override shares it.
#[doc(hidden)]
pub fn check_param_jacobian_lengths(
    n: usize,
    r: usize,
    slots: usize,
    df_len: usize,
    dh_len: usize,
) -> Result<()> {
    if df_len != n * slots {
        return Err(Error::Length {
            what: "df_dp",
            expected: n * slots,
            found: df_len,
        });
    }
    if dh_len != r * slots {
        return Err(Error::Length {
            what: "dh_dp",
            expected: r * slots,
            found: dh_len,
        });
    }
    Ok(())
}

/// NonFinite (`"result"`) unless every entry of both parameter-Jacobian slices is finite.
fn check_finite_result<T: RealField + Copy>(first: &[T], second: &[T]) -> Result<()> {
    if first.iter().chain(second).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite { what: "result" })
    }
}

/// NonFinite for a non-finite pose or joint vector.
fn check_inputs<T: RealField + Copy, const N: usize>(
    x: &SVector<T, N>,
    q: &SVector<T, N>,
) -> Result<()> {
    if !linalg::all_finite(x) {
        return Err(Error::NonFinite { what: "pose" });
    }
    if !linalg::all_finite(q) {
        return Err(Error::NonFinite { what: "joints" });
    }
    Ok(())
}

#[cfg(test)]
mod tests;
