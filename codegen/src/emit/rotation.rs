//! The pose body's frame, for a model with an orientation ([`pkm_dsl::ir::Model::orientation`]):
//! `rotation_vector` (`R(x)`), `euler_rates_vector` (`E(x)`), `frame_origin_vector` (`t(x)`,
//! `dt/dx`), the `RobotFrame` impl and the public rotation and twist functions. Nothing for a
//! model without one.

use super::{Context, emit_function, matrix, ops_doc};
use crate::graph::expr::Var;
use crate::passes::plan::Function;
use crate::passes::rotation::FrameNodes;
use proc_macro2::TokenStream;
use quote::quote;

/// The frame functions, the trait impl and the public functions, in module order.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    let Some(frame) = &ctx.kin.frame else {
        return quote!();
    };
    let functions = frame_functions(ctx, frame);
    let trait_impl = trait_impl(ctx, frame);
    let public = public_functions(&ctx.rt);
    quote! {
        #functions
        #trait_impl
        #public
    }
}

fn frame_functions(ctx: &Context<'_>, frame: &FrameNodes) -> TokenStream {
    let (plan, rt, n) = (ctx.plan, &ctx.rt, ctx.kin.n);
    let leaf = |v: Var| ctx.leaves.tokens(v);
    let body = &frame.body;
    let ops = |f: Function| ops_doc(&plan.get(f).ops);
    let rotation = emit_function(plan, Function::Rotation, &leaf, rt);
    let (r_stmts, r_value) = (&rotation.statements, matrix(&rotation.outputs, 3, 3));
    let rotation_doc = format!(
        "Rotation R(x) of the body `{body}` (body to fixed frame, 3 x 3), the product of the \
         elementary rotations of its `frame(...)`.\n\n{}",
        ops(Function::Rotation)
    );
    let rates = emit_function(plan, Function::EulerRates, &leaf, rt);
    let (e_stmts, e_value) = (&rates.statements, matrix(&rates.outputs, 3, n));
    let rates_doc = format!(
        "Euler-rate map E(x) of the body `{body}` (3 x {n}): its angular velocity in the fixed \
         frame is omega = E(x) xdot, column k being vee(dR/dx_k R^T) (zero for a translation).\n\n{}",
        ops(Function::EulerRates)
    );
    let origin = emit_function(plan, Function::FrameOrigin, &leaf, rt);
    let o_stmts = &origin.statements;
    let t = origin.outputs.get(..3).unwrap_or_default();
    let dt = matrix(origin.outputs.get(3..).unwrap_or_default(), 3, n);
    let origin_doc = format!(
        "Origin t(x) of the body `{body}` (3) and its Jacobian dt/dx (3 x {n}).\n\n{}",
        ops(Function::FrameOrigin)
    );
    quote! {
        #[doc = #rotation_doc]
        #[allow(unused_variables)]
        fn rotation_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>) -> SMatrix<T, 3, 3> {
            #r_stmts
            #r_value
        }

        #[doc = #rates_doc]
        #[allow(unused_variables)]
        fn euler_rates_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>) -> SMatrix<T, 3, N> {
            #e_stmts
            #e_value
        }

        #[doc = #origin_doc]
        #[allow(unused_variables)]
        fn frame_origin_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>) -> (SVector<T, 3>, SMatrix<T, 3, N>) {
            #o_stmts
            (SVector::<T, 3>::from([#(#t),*]), #dt)
        }
    }
}

/// Which rows of `[dt/dx; E]` are not identically zero (the generated `TWIST_ROWS`).
fn twist_rows(ctx: &Context<'_>, frame: &FrameNodes) -> [bool; 6] {
    let n = ctx.kin.n;
    let rows = [frame.origin_rates.as_slice(), &frame.euler_rates].concat();
    let graph = &frame.graph;
    [0, 1, 2, 3, 4, 5].map(|r| {
        rows.get(r * n..(r + 1) * n)
            .unwrap_or_default()
            .iter()
            .any(|&id| graph.as_const(id) != Some(0.0))
    })
}

fn trait_impl(ctx: &Context<'_>, frame: &FrameNodes) -> TokenStream {
    let rt = &ctx.rt;
    let body = &frame.body;
    let rows = twist_rows(ctx, frame);
    let convention = match frame.elementary.as_deref() {
        Some(&[(axis, angle)]) => quote!(#rt::Convention::Axis { axis: #axis, angle: #angle }),
        Some(&[(2, yaw), (1, pitch), (0, roll)]) => {
            quote!(#rt::Convention::ZyxFixed { roll: #roll, pitch: #pitch, yaw: #yaw })
        }
        _ => quote!(#rt::Convention::General),
    };
    quote! {
        /// The frame constants without the trait's generic parameters.
        impl Robot {
            /// The model's body whose frame the pose describes.
            pub const BODY: &'static str = #body;
            /// Which twist components (vx, vy, vz, omega_x, omega_y, omega_z) the pose moves.
            pub const TWIST_ROWS: [bool; 6] = [#(#rows),*];
        }

        impl<T: RealField + Copy> #rt::RobotFrame<T, N, R> for Robot {
            const BODY: &'static str = Robot::BODY;
            const TWIST_ROWS: [bool; 6] = Robot::TWIST_ROWS;
            const CONVENTION: #rt::Convention = #convention;
            fn rotation_matrix(p: &Params<T>, x: &SVector<T, N>) -> SMatrix<T, 3, 3> { rotation_vector(p, x) }
            fn euler_rates(p: &Params<T>, x: &SVector<T, N>) -> SMatrix<T, 3, N> { euler_rates_vector(p, x) }
            fn frame_origin(p: &Params<T>, x: &SVector<T, N>) -> (SVector<T, 3>, SMatrix<T, 3, N>) { frame_origin_vector(p, x) }
        }
    }
}

fn public_functions(rt: &TokenStream) -> TokenStream {
    let na = quote!(#rt::nalgebra);
    let frame = quote!(<Robot as #rt::RobotFrame<T, N, R>>);
    quote! {
        /// The pose body's rotation at `x` (see `pkm::RobotFrame::rotation`).
        ///
        /// # Errors
        /// `NonFinite` for a non-finite pose or parameters.
        pub fn rotation<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>) -> #rt::Result<#na::Rotation3<T>> {
            #frame::rotation(p, &x.to_vector())
        }

        /// The pose body's rotation at `x` as a unit quaternion.
        ///
        /// # Errors
        /// As [`rotation`].
        pub fn quaternion<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>) -> #rt::Result<#na::UnitQuaternion<T>> {
            #frame::quaternion(p, &x.to_vector())
        }

        /// The twist Jacobian (6 x N) at (x, q): (tdot, omega) = J_twist qdot, omega the
        /// angular velocity in the fixed frame (see `pkm::RobotFrame::twist_jacobian`).
        ///
        /// # Errors
        /// `Singular` near a parallel singularity, `NonFinite` for bad inputs.
        pub fn twist_jacobian<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>, q: &Joints<T>) -> #rt::Result<SMatrix<T, 6, N>> {
            #frame::twist_jacobian(p, &x.to_vector(), &q.to_vector())
        }

        /// The pose with the body's origin at `position` and its rotation `rotation` (see
        /// `pkm::RobotFrame::pose_from_rotation`).
        ///
        /// # Errors
        /// `Unrepresentable` for a rotation the pose cannot make, `Singular` at the Euler
        /// singularity, `OutOfRange` outside the declared pose ranges.
        pub fn pose_from_rotation<T: RealField + Copy>(p: &Params<T>, position: &SVector<T, 3>, rotation: &#na::Rotation3<T>) -> #rt::Result<Pose<T>> {
            #frame::pose_from_rotation(p, position, rotation).map(|x| Pose::from_vector(&x))
        }

        /// The pose with the body's origin at `position` and its rotation `quaternion`.
        ///
        /// # Errors
        /// As [`pose_from_rotation`].
        pub fn pose_from_quaternion<T: RealField + Copy>(p: &Params<T>, position: &SVector<T, 3>, quaternion: &#na::UnitQuaternion<T>) -> #rt::Result<Pose<T>> {
            #frame::pose_from_quaternion(p, position, quaternion).map(|x| Pose::from_vector(&x))
        }
    }
}
