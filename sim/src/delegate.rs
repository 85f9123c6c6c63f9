//! [`delegate_kinematics!`](crate::delegate_kinematics): a robot type whose kinematics are
//! another robot's, to the bit, with parameters that hold the other robot's (the wrappers of
//! [`crate::lumped`] and [`crate::conservative`], which change only the dynamics).

/// `impl ParallelRobot<f64, N, R> for $wrapper<Rb>` (with `Rb: ParallelRobot<f64, N, R> +
/// $bound`), every function and constant `Rb`'s, on the place `$inner` of the wrapper's
/// parameters `$p` (e.g. `p.geometry`, or `*p` when they are `Rb`'s own).
#[macro_export]
macro_rules! delegate_kinematics {
    ($wrapper:ident, $bound:path, params = $params:ty, nominal = $nominal:expr, |$p:ident| $inner:expr) => {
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
            fn param($p: &Self::Params, slot: usize) -> Option<f64> {
                Rb::param(&$inner, slot)
            }
            fn set_param($p: &mut Self::Params, slot: usize, value: f64) -> bool {
                Rb::set_param(&mut $inner, slot, value)
            }
            fn ikm(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
            ) -> core::result::Result<nalgebra::SVector<f64, N>, pkm::Error> {
                Rb::ikm(&$inner, x)
            }
            fn constraints(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> nalgebra::SVector<f64, N> {
                Rb::constraints(&$inner, x, q)
            }
            fn constraint_jacobians(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> (nalgebra::SMatrix<f64, N, N>, nalgebra::SMatrix<f64, N, N>) {
                Rb::constraint_jacobians(&$inner, x, q)
            }
            fn rkm(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> nalgebra::SVector<f64, R> {
                Rb::rkm(&$inner, x, q)
            }
            fn sensor_jacobians(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> (nalgebra::SMatrix<f64, R, N>, nalgebra::SMatrix<f64, R, N>) {
                Rb::sensor_jacobians(&$inner, x, q)
            }
            fn param_jacobians_into(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
                df_dp: &mut [f64],
                dh_dp: &mut [f64],
            ) -> core::result::Result<(), pkm::Error> {
                Rb::param_jacobians_into(&$inner, x, q, df_dp, dh_dp)
            }
            fn param_sensitivities_into(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
                dx_dp: &mut [f64],
                dh_dp: &mut [f64],
            ) -> core::result::Result<(), pkm::Error> {
                Rb::param_sensitivities_into(&$inner, x, q, dx_dp, dh_dp)
            }
            fn jacobians(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> core::result::Result<pkm::Jacobians<f64, N>, pkm::Error> {
                Rb::jacobians(&$inner, x, q)
            }
            fn sensor_jacobian(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> core::result::Result<nalgebra::SMatrix<f64, R, N>, pkm::Error> {
                Rb::sensor_jacobian(&$inner, x, q)
            }
            fn tej(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> core::result::Result<pkm::Tej<f64, N, R>, pkm::Error> {
                Rb::tej(&$inner, x, q)
            }
            fn kinematics(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
            ) -> core::result::Result<(pkm::Jacobians<f64, N>, pkm::Tej<f64, N, R>), pkm::Error>
            {
                Rb::kinematics(&$inner, x, q)
            }
            fn ikm_with_constraint_jacobians(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
            ) -> core::result::Result<
                (
                    nalgebra::SVector<f64, N>,
                    nalgebra::SMatrix<f64, N, N>,
                    nalgebra::SMatrix<f64, N, N>,
                ),
                pkm::Error,
            > {
                Rb::ikm_with_constraint_jacobians(&$inner, x)
            }
            fn ikm_kinematics(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
            ) -> core::result::Result<
                (
                    nalgebra::SVector<f64, N>,
                    pkm::Jacobians<f64, N>,
                    pkm::Tej<f64, N, R>,
                ),
                pkm::Error,
            > {
                Rb::ikm_kinematics(&$inner, x)
            }
            fn tej_error(
                $p: &Self::Params,
                x: &nalgebra::SVector<f64, N>,
                q: &nalgebra::SVector<f64, N>,
                eq: &nalgebra::SVector<f64, N>,
                er: &nalgebra::SVector<f64, R>,
            ) -> core::result::Result<nalgebra::SVector<f64, N>, pkm::Error> {
                Rb::tej_error(&$inner, x, q, eq, er)
            }
            fn control_step(
                $p: &Self::Params,
                x_d: &nalgebra::SVector<f64, N>,
                q_meas: &nalgebra::SVector<f64, N>,
                r_meas: &nalgebra::SVector<f64, R>,
            ) -> core::result::Result<pkm::ControlStep<f64, N, R>, pkm::Error> {
                Rb::control_step(&$inner, x_d, q_meas, r_meas)
            }
        }
    };
}
