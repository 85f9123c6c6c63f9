//! The macros of the wrapper robots of [`crate::lumped`] and [`crate::conservative`], which
//! change only the dynamics: [`delegate_kinematics!`](crate::delegate_kinematics) (the
//! kinematics another robot's, to the bit), [`delegate_to!`](crate::delegate_to) (functions
//! that forward to another robot's) and [`dynamics_at!`](crate::dynamics_at) (the dynamics
//! evaluated on one configuration, as the generated robots' are).

/// `impl ParallelRobot<f64, N, R> for $wrapper<Rb>` (with `Rb: ParallelRobot<f64, N, R> +
/// $bound`), every function and constant `Rb`'s, on the place `$inner` of the wrapper's
/// parameters `$p` (e.g. `p.geometry`, or `*p` when they are `Rb`'s own).
#[macro_export]
macro_rules! delegate_kinematics {
    ($wrapper:ident, $bound:path, params = $params:ty, nominal = $nominal:expr, |$p:ident| $inner:expr) => {
        // The block holds the imports of the signatures below.
        const _: () = {
            use nalgebra::{SMatrix, SVector};
            use pkm::{ControlStep, Error, Jacobians, Tej};

            impl<Rb, const N: usize, const R: usize> pkm::ParallelRobot<f64, N, R> for $wrapper<Rb>
            where
                Rb: pkm::ParallelRobot<f64, N, R> + $bound,
            {
                type Params = $params;
                const NAME: &'static str = Rb::NAME;
                const POSE_NAMES: [&'static str; N] = Rb::POSE_NAMES;
                const JOINT_NAMES: [&'static str; N] = Rb::JOINT_NAMES;
                const POSE_IS_ANGLE: [bool; N] = Rb::POSE_IS_ANGLE;
                const POSE_RANGES: [Option<(f64, f64)>; N] = Rb::POSE_RANGES;
                const SENSORS: [pkm::SensorInfo; R] = Rb::SENSORS;
                const PARAM_NAMES: &'static [&'static str] = Rb::PARAM_NAMES;

                fn nominal() -> Self::Params {
                    $nominal
                }
                fn set_param($p: &mut Self::Params, slot: usize, value: f64) -> bool {
                    Rb::set_param(&mut $inner, slot, value)
                }
                $crate::delegate_to! { Rb, |$p| &$inner;
                    fn param(slot: usize) -> Option<f64>;
                    fn ikm(x: &SVector<f64, N>) -> Result<SVector<f64, N>, Error>;
                    fn constraints(x: &SVector<f64, N>, q: &SVector<f64, N>) -> SVector<f64, N>;
                    fn constraint_jacobians(x: &SVector<f64, N>, q: &SVector<f64, N>)
                        -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>);
                    fn rkm(x: &SVector<f64, N>, q: &SVector<f64, N>) -> SVector<f64, R>;
                    fn sensor_jacobians(x: &SVector<f64, N>, q: &SVector<f64, N>)
                        -> (SMatrix<f64, R, N>, SMatrix<f64, R, N>);
                    fn param_jacobians_into(
                        x: &SVector<f64, N>, q: &SVector<f64, N>, df_dp: &mut [f64], dh_dp: &mut [f64]
                    ) -> Result<(), Error>;
                    fn param_sensitivities_into(
                        x: &SVector<f64, N>, q: &SVector<f64, N>, dx_dp: &mut [f64], dh_dp: &mut [f64]
                    ) -> Result<(), Error>;
                    fn jacobians(x: &SVector<f64, N>, q: &SVector<f64, N>) -> Result<Jacobians<f64, N>, Error>;
                    fn sensor_jacobian(x: &SVector<f64, N>, q: &SVector<f64, N>)
                        -> Result<SMatrix<f64, R, N>, Error>;
                    fn tej(x: &SVector<f64, N>, q: &SVector<f64, N>) -> Result<Tej<f64, N, R>, Error>;
                    fn kinematics(x: &SVector<f64, N>, q: &SVector<f64, N>)
                        -> Result<(Jacobians<f64, N>, Tej<f64, N, R>), Error>;
                    fn ikm_with_constraint_jacobians(x: &SVector<f64, N>)
                        -> Result<(SVector<f64, N>, SMatrix<f64, N, N>, SMatrix<f64, N, N>), Error>;
                    fn ikm_kinematics(x: &SVector<f64, N>)
                        -> Result<(SVector<f64, N>, Jacobians<f64, N>, Tej<f64, N, R>), Error>;
                    fn tej_error(
                        x: &SVector<f64, N>, q: &SVector<f64, N>, eq: &SVector<f64, N>, er: &SVector<f64, R>
                    ) -> Result<SVector<f64, N>, Error>;
                    fn control_step(
                        x_d: &SVector<f64, N>, q_meas: &SVector<f64, N>, r_meas: &SVector<f64, R>
                    ) -> Result<ControlStep<f64, N, R>, Error>;
                }
            }
        };
    };
}

/// One function per signature `fn name(args) -> ret;` of the list, with the parameters
/// `$p: &Self::Params` first: `$to::name($inner, args)`, `$inner` the reference to `$to`'s
/// parameters in `$p` (inside an `impl` whose `Self` wraps `$to`).
#[macro_export]
macro_rules! delegate_to {
    ($to:ident, |$p:ident| $inner:expr; $(fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty;)*) => {
        $(
            fn $name($p: &Self::Params, $($arg: $ty),*) -> $ret {
                $to::$name($inner, $($arg),*)
            }
        )*
    };
}

/// `impl RobotDynamics<f64, N, R> for $wrapper<Rb>` (with `Rb: ParallelRobot<f64, N, R> +
/// $bound`): every function but the potential on the configuration `$at(p, x, q)?`, a value
/// with the functions of the same names on the remaining arguments (as
/// [`pkm::dynamics::Configuration`] has), and the potential, defined at singularities too, by
/// `$potential(p, x, q)`.
#[macro_export]
macro_rules! dynamics_at {
    ($wrapper:ident, $bound:path, at = $at:path, potential = $potential:path) => {
        // The block holds the imports of the signatures below.
        const _: () = {
            use nalgebra::{SMatrix, SVector};
            use pkm::Error;

            impl<Rb, const N: usize, const R: usize> pkm::dynamics::RobotDynamics<f64, N, R>
                for $wrapper<Rb>
            where
                Rb: pkm::ParallelRobot<f64, N, R> + $bound,
            {
                $crate::dynamics_at! { @configuration $at;
                    fn acceleration_bias(xd: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N>;
                    fn mass_matrix() -> SMatrix<f64, N, N>;
                    fn inverse_dynamics(qd: &SVector<f64, N>, qdd: &SVector<f64, N>) -> SVector<f64, N>;
                    fn kinetic_energy(qd: &SVector<f64, N>) -> f64;
                    fn forward_dynamics(qd: &SVector<f64, N>, tau: &SVector<f64, N>) -> SVector<f64, N>;
                }

                fn potential_energy(
                    p: &Self::Params,
                    x: &SVector<f64, N>,
                    q: &SVector<f64, N>,
                ) -> Result<f64, Error> {
                    $potential(p, x, q)
                }
            }
        };
    };
    (@configuration $at:path; $(fn $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty;)*) => {
        $(
            fn $name(
                p: &Self::Params,
                x: &SVector<f64, N>,
                q: &SVector<f64, N>,
                $($arg: $ty),*
            ) -> Result<$ret, Error> {
                $at(p, x, q)?.$name($($arg),*)
            }
        )*
    };
}
