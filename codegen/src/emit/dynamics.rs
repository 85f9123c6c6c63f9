//! The dynamics' generated functions (`closure_acceleration_vector`, `inertia_blocks_vector`,
//! `inertial_forces_vector`, `potential_energy_value`, `friction_vector`) and the robot's
//! `DynamicsTerms` and `RobotDynamics` impls; nothing for a model without inertial data.

use super::{Context, emit_function, matrix, ops_doc};
use crate::emit::program::Emitted;
use crate::graph::expr::Var;
use crate::passes::plan::Function;
use proc_macro2::TokenStream;
use quote::quote;

/// `SVector::<T, N>::from([..])` of `out[range]`.
fn vector(out: &[TokenStream]) -> TokenStream {
    quote!(SVector::<T, N>::from([#(#out),*]))
}

/// The emitted program of `function`, and its rustdoc: `what`, then the op count.
fn program(ctx: &Context<'_>, function: Function, what: &str) -> (Emitted, String) {
    let leaf = |v: Var| ctx.leaves.tokens(v);
    let code = emit_function(ctx.plan, function, &leaf, &ctx.rt);
    let doc = format!("{what}\n\n{}", ops_doc(&ctx.plan.get(function).ops));
    (code, doc)
}

/// The functions and impls, in module order.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    if !ctx.plan.has_dynamics {
        return quote!();
    }
    let (n, rt) = (ctx.kin.n, &ctx.rt);
    let (acc, acc_doc) = program(
        ctx,
        Function::ClosureAcceleration,
        "Second directional derivative of the closures along the rates v = (xd, qd), \
         D2f[v, v] (N), so that J_x xdd = J_q qdd - D2f[v, v]; symbolic.",
    );
    let (blocks, blocks_doc) = program(
        ctx,
        Function::InertiaBlocks,
        &format!(
            "Mass matrix of the chains cut at their closures, in z = (x, q): its blocks \
             [M_xx, M_xq, M_qq], each {n} x {n} (M_qx = M_xq^T), from the point masses, the \
             rigid bodies' rotation and the link inertias."
        ),
    );
    let (forces, forces_doc) = program(
        ctx,
        Function::InertialForces,
        "Forces of the cut chains in z at zero acceleration, (h_x, h_q): the velocity terms \
         (D2p[v, v] of each point mass, Euler's gyroscopic term of each rotating body) and the weight.",
    );
    let (energy, energy_doc) = program(
        ctx,
        Function::PotentialEnergy,
        "Gravitational potential energy -sum m g . p (J), zero at the base origin.",
    );
    let (friction, friction_doc) = program(
        ctx,
        Function::Friction,
        "Each motor's (viscous, Coulomb) friction coefficients.",
    );
    let [acc_s, blocks_s, forces_s, energy_s, friction_s] =
        [&acc, &blocks, &forces, &energy, &friction].map(|c| &c.statements);
    let acc_v = vector(&acc.outputs);
    let block = |k: usize| {
        matrix(
            blocks
                .outputs
                .get(k * n * n..(k + 1) * n * n)
                .unwrap_or_default(),
            n,
            n,
        )
    };
    let (mxx, mxq, mqq) = (block(0), block(1), block(2));
    let (hx, hq) = (
        vector(forces.outputs.get(..n).unwrap_or_default()),
        vector(forces.outputs.get(n..).unwrap_or_default()),
    );
    let v = energy
        .outputs
        .first()
        .cloned()
        .unwrap_or_else(|| quote!(T::zero()));
    let (viscous, coulomb) = (
        vector(friction.outputs.get(..n).unwrap_or_default()),
        vector(friction.outputs.get(n..).unwrap_or_default()),
    );
    let at = quote!(#rt::dynamics::Configuration::<Self, T, N, R>::new);
    quote! {
        #[doc = #acc_doc]
        #[allow(unused_variables)]
        fn closure_acceleration_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, xd: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
            #acc_s
            #acc_v
        }

        #[doc = #blocks_doc]
        #[allow(unused_variables)]
        fn inertia_blocks_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> [SMatrix<T, N, N>; 3] {
            #blocks_s
            [#mxx, #mxq, #mqq]
        }

        #[doc = #forces_doc]
        #[allow(unused_variables)]
        fn inertial_forces_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, xd: &SVector<T, N>, qd: &SVector<T, N>) -> (SVector<T, N>, SVector<T, N>) {
            #forces_s
            (#hx, #hq)
        }

        #[doc = #energy_doc]
        #[allow(unused_variables)]
        fn potential_energy_value<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> T {
            #energy_s
            #v
        }

        #[doc = #friction_doc]
        #[allow(unused_variables)]
        fn friction_vector<T: RealField + Copy>(p: &Params<T>) -> (SVector<T, N>, SVector<T, N>) {
            #friction_s
            (#viscous, #coulomb)
        }

        impl<T: RealField + Copy> #rt::DynamicsTerms<T, N, R> for Robot {
            fn closure_acceleration(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, xd: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> { closure_acceleration_vector(p, x, q, xd, qd) }
            fn inertia_blocks(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> [SMatrix<T, N, N>; 3] { inertia_blocks_vector(p, x, q) }
            fn inertial_forces(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, xd: &SVector<T, N>, qd: &SVector<T, N>) -> (SVector<T, N>, SVector<T, N>) { inertial_forces_vector(p, x, q, xd, qd) }
            fn gravity_potential(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> T { potential_energy_value(p, x, q) }
            fn friction_coefficients(p: &Params<T>) -> (SVector<T, N>, SVector<T, N>) { friction_vector(p) }
        }

        /// The rigid-body dynamics from the model file's inertial data (docs/dynamics.md).
        impl<T: RealField + Copy> #rt::RobotDynamics<T, N, R> for Robot {
            fn acceleration_bias(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, xd: &SVector<T, N>, qd: &SVector<T, N>) -> #rt::Result<SVector<T, N>> {
                #at(p, x, q)?.acceleration_bias(xd, qd)
            }
            fn mass_matrix(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> #rt::Result<SMatrix<T, N, N>> {
                #at(p, x, q)?.mass_matrix()
            }
            fn inverse_dynamics(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, qd: &SVector<T, N>, qdd: &SVector<T, N>) -> #rt::Result<SVector<T, N>> {
                #at(p, x, q)?.inverse_dynamics(qd, qdd)
            }
            fn kinetic_energy(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, qd: &SVector<T, N>) -> #rt::Result<T> {
                #at(p, x, q)?.kinetic_energy(qd)
            }
            fn potential_energy(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> #rt::Result<T> {
                #rt::dynamics::potential_energy::<Self, T, N, R>(p, x, q)
            }
            fn forward_dynamics(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, qd: &SVector<T, N>, tau: &SVector<T, N>) -> #rt::Result<SVector<T, N>> {
                #at(p, x, q)?.forward_dynamics(qd, tau)
            }
        }
    }
}
