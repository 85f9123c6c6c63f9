//! The closed-form FKM's input, for a model whose closures are spheres in the pose
//! ([`crate::passes::sphere_fkm`]): `fkm_spheres_vector` (the centres and radii at q and, when
//! every root is fixed at build time, the working-mode margins, one program) and the trait's
//! `fkm_spheres` and `JOINT_LIMITS`. Nothing for any other model (the trait's defaults keep
//! Newton).

use super::{Context, emit_function, ops_doc};
use crate::graph::expr::Var;
use crate::passes::plan::Function;
use proc_macro2::TokenStream;
use quote::quote;

/// `constraints_and_jacobian_vector`, and `fkm_spheres_vector` or nothing.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    let newton = newton_step(ctx);
    if !ctx.plan.has_spheres {
        return newton;
    }
    let rt = &ctx.rt;
    let leaf = |v: Var| ctx.leaves.tokens(v);
    let code = emit_function(ctx.plan, Function::FkmSpheres, &leaf, rt);
    let stmts = &code.statements;
    let (spheres, margins) = code.outputs.split_at(12.min(code.outputs.len()));
    let spheres = spheres.chunks(4).map(|s| {
        let (c, r2) = (s.get(..3).unwrap_or_default(), s.get(3));
        quote!(#rt::Sphere { centre: SVector::<T, 3>::from([#(#c),*]), radius_squared: #r2 })
    });
    let margins = if ctx.plan.has_working_mode {
        let m = margins.chunks(4).map(|m| {
            let (g, e) = (m.get(..3).unwrap_or_default(), m.get(3));
            quote!(#rt::ModeMargin { gradient: SVector::<T, 3>::from([#(#g),*]), offset: #e })
        });
        quote!(Some([#(#m),*]))
    } else {
        quote!(None)
    };
    let doc = format!(
        "The closures at the joints `q` as spheres in the pose: chain i's closure \
         `|A_i - B_i| = L_i` is `|x - c_i| = L_i` with the centre `c_i` (m, `A_i - B_i` at \
         `x = 0`, up to the signs of its pose variables) and the radius squared `L_i^2` \
         (m^2); with, when every chain's root is fixed at build time, the working-mode margin \
         `g_i . (x - c_i) + e_i = s_i df_i/dq_i` (`s_i` the sign of the chain's root): \
         functions of `q` and the parameters only, one program. The input of the closed-form \
         FKM (`pkm::fkm::intersect`).\n\n{}",
        ops_doc(&ctx.plan.get(Function::FkmSpheres).ops)
    );
    quote! {
        #newton
        #[doc = #doc]
        #[allow(unused_variables)]
        fn fkm_spheres_vector<T: RealField + Copy>(p: &Params<T>, q: &SVector<T, N>) -> #rt::ClosureSpheres<T> {
            #stmts
            #rt::ClosureSpheres { spheres: [#(#spheres),*], margins: #margins }
        }
    }
}

/// `f(x, q)` and `J_x` in one program (Newton's iteration).
fn newton_step(ctx: &Context<'_>) -> TokenStream {
    let leaf = |v: Var| ctx.leaves.tokens(v);
    let code = emit_function(ctx.plan, Function::ConstraintsAndJacobian, &leaf, &ctx.rt);
    let n = ctx.kin.n;
    let (stmts, out) = (&code.statements, &code.outputs);
    let (f, jx) = out.split_at(n.min(out.len()));
    let jx = super::matrix(jx, n, n);
    let doc = format!(
        "The closure residuals `f(x, q)` ({n}) and `J_x = df/dx` ({n} x {n}) in one program \
         (a Newton iteration of the FKM).\n\n{}",
        ops_doc(&ctx.plan.get(Function::ConstraintsAndJacobian).ops)
    );
    quote! {
        #[doc = #doc]
        #[allow(unused_variables)]
        fn constraints_and_jacobian_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> (SVector<T, N>, SMatrix<T, N, N>) {
            #stmts
            (SVector::<T, N>::from([#(#f),*]), #jx)
        }
    }
}

/// The trait's `constraints_and_jacobian`, and `fkm_spheres` and `JOINT_LIMITS` or nothing.
pub fn trait_methods(ctx: &Context<'_>) -> TokenStream {
    let newton = quote! {
        fn constraints_and_jacobian(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> (SVector<T, N>, SMatrix<T, N, N>) {
            constraints_and_jacobian_vector(p, x, q)
        }
    };
    if !ctx.plan.has_spheres {
        return newton;
    }
    let rt = &ctx.rt;
    quote! {
        #newton
        const JOINT_LIMITS: [Option<(f64, f64)>; N] = JOINT_LIMITS;
        fn fkm_spheres(p: &Params<T>, q: &SVector<T, N>) -> Option<#rt::ClosureSpheres<T>> {
            Some(fkm_spheres_vector(p, q))
        }
    }
}
