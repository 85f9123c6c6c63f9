//! `Robot`, its `ParallelRobot` implementation (how FKM, controllers and simulation use every
//! generated robot) and the public functions on the named `Pose` / `Joints` types.

use super::{Context, Docs};
use pkm_dsl::ir::{ActuatorKind, PoseKind};
use proc_macro2::TokenStream;
use quote::quote;

/// The `Robot` type, its trait impl and the public functions.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    let Context {
        model, docs, rt, ..
    } = ctx;
    let e = ctx.kin.n + ctx.kin.r;
    let step_methods = super::control_step::trait_methods(ctx);
    let fkm_methods = super::fkm::trait_methods(ctx);
    let robot_type = robot_type(ctx);
    let dependent_methods = dependent_methods(ctx);
    let robot_name = &model.name;
    let pose_is_angle = model.pose.iter().map(|v| v.kind == PoseKind::Angle);
    let joint_is_angle = model
        .chains
        .iter()
        .map(|c| c.actuator == ActuatorKind::Revolute);
    let Docs {
        ikm: ikm_doc,
        constraints: cons_doc,
        constraint_jacobians: jac_doc,
        rkm: rkm_doc,
        sensor_jacobians: sj_doc,
        param_jacobians: pj_doc,
    } = docs;
    quote! {
        #robot_type

        impl<T: RealField + Copy> #rt::ParallelRobot<T, N, R> for Robot {
            type Params = Params<T>;
            const NAME: &'static str = #robot_name;
            const POSE_NAMES: [&'static str; N] = POSE_NAMES;
            const JOINT_NAMES: [&'static str; N] = JOINT_NAMES;
            const POSE_IS_ANGLE: [bool; N] = [#(#pose_is_angle),*];
            const JOINT_IS_ANGLE: [bool; N] = [#(#joint_is_angle),*];
            const POSE_RANGES: [Option<(f64, f64)>; N] = POSE_RANGES;
            const JOINT_RESOLUTIONS: [Option<f64>; N] = JOINT_RESOLUTIONS;
            const SENSORS: [#rt::SensorInfo; R] = SENSORS;
            fn nominal() -> Params<T> { Params::nominal() }
            const PARAM_NAMES: &'static [&'static str] = &PARAM_NAMES;
            const PARAM_TOLERANCES: &'static [Option<(f64, f64)>] = &PARAM_TOLERANCES;
            fn param(p: &Params<T>, slot: usize) -> Option<T> {
                p.to_array().get(slot).copied()
            }
            fn set_param(p: &mut Params<T>, slot: usize, value: T) -> bool {
                let mut a = p.to_array();
                match a.get_mut(slot) {
                    Some(v) => {
                        *v = value;
                        *p = Params::from_array(&a);
                        true
                    }
                    None => false,
                }
            }
            fn ikm(p: &Params<T>, x: &SVector<T, N>) -> #rt::Result<SVector<T, N>> { ikm_vector(p, x) }
            fn constraints(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> SVector<T, N> { constraints_vector(p, x, q) }
            fn constraint_jacobians(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> (SMatrix<T, N, N>, SMatrix<T, N, N>) { constraint_jacobians_vector(p, x, q) }
            fn rkm(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> SVector<T, R> { rkm_vector(p, x, q) }
            fn sensor_jacobians(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> (SMatrix<T, R, N>, SMatrix<T, R, N>) { sensor_jacobians_vector(p, x, q) }
            fn ikm_with_constraint_jacobians(p: &Params<T>, x: &SVector<T, N>) -> #rt::Result<(SVector<T, N>, SMatrix<T, N, N>, SMatrix<T, N, N>)> { ikm_constraint_jacobians_vector(p, x) }
            fn param_jacobians_into(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, df_dp: &mut [T], dh_dp: &mut [T]) -> #rt::Result<()> {
                #rt::check_param_jacobian_lengths(N, R, PARAM_SLOTS, df_dp.len(), dh_dp.len())?;
                #rt::check_finite("pose", x)?;
                #rt::check_finite("joints", q)?;
                let (fp, hp) = param_jacobians_vector(p, x, q);
                #rt::check_finite("result", &fp)?;
                #rt::check_finite("result", &hp)?;
                for (out, v) in df_dp.iter_mut().zip(fp.iter()).chain(dh_dp.iter_mut().zip(hp.iter())) {
                    *out = *v;
                }
                Ok(())
            }
            #step_methods
            #fkm_methods
            #dependent_methods
        }

        #[doc = #ikm_doc]
        ///
        /// # Errors
        /// `Unreachable { chain, .. }` when a chain cannot reach the pose, `NonFinite` for
        /// non-finite inputs or parameters.
        pub fn ikm<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>) -> #rt::Result<Joints<T>> {
            ikm_vector(p, &x.to_vector()).map(|q| Joints::from_vector(&q))
        }

        #[doc = #cons_doc]
        pub fn constraints<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> SVector<T, N> {
            constraints_vector(p, &x.to_vector(), &q.to_vector())
        }

        #[doc = #jac_doc]
        pub fn constraint_jacobians<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> (SMatrix<T, N, N>, SMatrix<T, N, N>) {
            constraint_jacobians_vector(p, &x.to_vector(), &q.to_vector())
        }

        /// Jacobians (J_x, J_q, J) at (x, q), with J = J_x^-1 J_q (N x N) solved by a
        /// fixed-size LU, so that xdot = J qdot.
        ///
        /// # Errors
        /// `Singular { condition }` near a parallel singularity, `NonFinite` for bad inputs.
        pub fn jacobians<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> #rt::Result<#rt::Jacobians<T, N>> {
            <Robot as #rt::ParallelRobot<T, N, R>>::jacobians(p, &x.to_vector(), &q.to_vector())
        }

        #[doc = #rkm_doc]
        pub fn rkm<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> Readings<T> {
            Readings::from_vector(&rkm_vector(p, &x.to_vector(), &q.to_vector()))
        }

        #[doc = #sj_doc]
        pub fn sensor_jacobians<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> (SMatrix<T, R, N>, SMatrix<T, R, N>) {
            sensor_jacobians_vector(p, &x.to_vector(), &q.to_vector())
        }

        #[doc = #pj_doc]
        pub fn param_jacobians<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> (SMatrix<T, N, PARAM_SLOTS>, SMatrix<T, R, PARAM_SLOTS>) {
            param_jacobians_vector(p, &x.to_vector(), &q.to_vector())
        }

        /// Total sensor Jacobian H = dh/dx J + dh/dq (R x N): how the measured quantities move
        /// with the motors.
        ///
        /// # Errors
        /// As [`jacobians`].
        pub fn sensor_jacobian<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> #rt::Result<SMatrix<T, R, N>> {
            <Robot as #rt::ParallelRobot<T, N, R>>::sensor_jacobian(p, &x.to_vector(), &q.to_vector())
        }

        /// The extended-to-joint matrix TEJ = M+ = (M^T W M)^-1 M^T W (N x (N+R)), with
        /// M = [I_N; H] and W = diag(1, .., 1, weights); maps the extended error
        /// [e_q; e_r] (e_r = reading error / ratio) to modified joint errors. For one sensor
        /// it uses the rank-one closed form.
        ///
        /// # Errors
        /// As [`jacobians`].
        pub fn tej<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> #rt::Result<SMatrix<T, N, #e>> {
            let t = <Robot as #rt::ParallelRobot<T, N, R>>::tej(p, &x.to_vector(), &q.to_vector())?;
            Ok(SMatrix::<T, N, #e>::from_fn(|i, j| if j < N { t.motor[(i, j)] } else { t.sensor[(i, j - N)] }))
        }
    }
}

/// `struct Robot` and its inherent constants (the trait's, without its generic parameters).
fn robot_type(ctx: &Context<'_>) -> TokenStream {
    let (robot_name, rt) = (&ctx.model.name, &ctx.rt);
    quote! {
        /// The robot as a type, so FKM, controllers and simulation are written once for
        /// every generated robot (see [`::pkm::ParallelRobot`]).
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct Robot;

        /// The trait's constants and the nominal parameters without its generic parameters
        /// (`Robot::NAME`, `Robot::nominal()`): the trait cannot infer `T` for items with no
        /// argument of type `T`. The trait's functions (`Robot::ikm(&p, &x)`, ..) need only
        /// `use pkm::ParallelRobot`, their arguments fix `T`.
        impl Robot {
            /// Robot name from the model file.
            pub const NAME: &'static str = #robot_name;
            /// Names of the pose coordinates, in the order of `x`.
            pub const POSE_NAMES: [&'static str; N] = POSE_NAMES;
            /// Names of the motors, in the order of `q`.
            pub const JOINT_NAMES: [&'static str; N] = JOINT_NAMES;
            /// The redundant sensors, in the order of the readings.
            pub const SENSORS: [#rt::SensorInfo; R] = SENSORS;
            /// Names of the parameter slots.
            pub const PARAM_NAMES: &'static [&'static str] = &PARAM_NAMES;
            /// Declared tolerances of the parameter slots (SI offsets from the nominal
            /// values), `None` where there is none.
            pub const PARAM_TOLERANCES: &'static [Option<(f64, f64)>] = &PARAM_TOLERANCES;
            /// Nominal parameters from the model file, in `f64`.
            pub fn nominal() -> Params<f64> { Params::nominal() }
        }
    }
}

/// The trait's dependent coordinates, for a model with `depends { }`.
fn dependent_methods(ctx: &Context<'_>) -> TokenStream {
    let rt = &ctx.rt;
    let d = ctx.model.dependent_coordinates().count();
    if d == 0 {
        return quote!();
    }
    quote! {
        const DEPENDENT_NAMES: &'static [&'static str] = &DEPENDENT_NAMES;
        fn dependent_coordinates_into(p: &Params<T>, x: &SVector<T, N>, out: &mut [T]) -> #rt::Result<()> {
            if out.len() != #d {
                return Err(#rt::Error::Length { what: "dependent coordinates", expected: #d, found: out.len() });
            }
            let d = dependent_coordinates(p, &Pose::from_vector(x))?;
            for (slot, v) in out.iter_mut().zip(d) {
                *slot = v;
            }
            Ok(())
        }
    }
}
