//! The closed-form FKM's input, for a model whose closures are spheres in the pose
//! ([`crate::passes::sphere_fkm`]): `fkm_spheres_vector` (the centres and radii at q, one
//! program), `fkm_working_mode_vector` (the margins of the working-mode test) and the trait's
//! `fkm_spheres` and `fkm_in_working_mode`. Nothing for any other model (the trait's defaults
//! keep Newton and the IKM's test).

use super::{Context, emit_function, joint_limits, ops_doc};
use crate::graph::expr::Var;
use crate::passes::plan::Function;
use proc_macro2::TokenStream;
use quote::quote;

/// `fkm_spheres_vector`, or nothing.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    if !ctx.plan.has_spheres {
        return quote!();
    }
    let rt = &ctx.rt;
    let leaf = |v: Var| ctx.leaves.tokens(v);
    let code = emit_function(ctx.plan, Function::FkmSpheres, &leaf, rt);
    let stmts = &code.statements;
    let spheres = code.outputs.chunks(4).map(|s| {
        let (c, r2) = (s.get(..3).unwrap_or_default(), s.get(3));
        quote!(#rt::Sphere { centre: SVector::<T, 3>::from([#(#c),*]), radius_squared: #r2 })
    });
    let doc = format!(
        "The closures at the joints `q` as spheres in the pose: chain i's closure \
         `|A_i - B_i| = L_i` is `|x - c_i| = L_i` with the centre `c_i` (m, `A_i - B_i` at \
         `x = 0`, up to the signs of its pose variables) and the radius squared `L_i^2` \
         (m^2), functions of `q` and the parameters only. The input of the closed-form FKM \
         (`pkm::fkm::intersect`).\n\n{}",
        ops_doc(&ctx.plan.get(Function::FkmSpheres).ops)
    );
    let working_mode = working_mode(ctx);
    quote! {
        #[doc = #doc]
        #[allow(unused_variables)]
        fn fkm_spheres_vector<T: RealField + Copy>(p: &Params<T>, q: &SVector<T, N>) -> [#rt::Sphere<T>; 3] {
            #stmts
            [#(#spheres),*]
        }
        #working_mode
    }
}

/// `fkm_working_mode_vector`, or nothing.
fn working_mode(ctx: &Context<'_>) -> TokenStream {
    if !ctx.plan.has_working_mode {
        return quote!();
    }
    let rt = &ctx.rt;
    let leaf = |v: Var| ctx.leaves.tokens(v);
    let code = emit_function(ctx.plan, Function::FkmWorkingMode, &leaf, rt);
    let (stmts, out) = (&code.statements, &code.outputs);
    let doc = format!(
        "The working-mode margins at (x, q), one per chain: the sign of `df_i/dq_i` that the \
         chain's fixed root has (`jq_ii` for the `+` root, `-jq_ii` for the `-` root, \
         `-k2 jq_ii` for the larger, `k2 jq_ii` for the smaller); all `>= 0` exactly when the \
         IKM gives back `q` at a pose where the loops close.\n\n{}",
        ops_doc(&ctx.plan.get(Function::FkmWorkingMode).ops)
    );
    quote! {
        #[doc = #doc]
        #[allow(unused_variables)]
        fn fkm_working_mode_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> [T; N] {
            #stmts
            [#(#out),*]
        }
    }
}

/// The trait's `fkm_spheres`, or nothing.
pub fn trait_methods(ctx: &Context<'_>) -> TokenStream {
    if !ctx.plan.has_spheres {
        return quote!();
    }
    let rt = &ctx.rt;
    let working_mode = ctx.plan.has_working_mode.then(|| {
        let limits = joint_limits(ctx.model)
            .into_iter()
            .enumerate()
            .map(|(k, l)| {
                let chain = k + 1;
                l.map(|(lo, hi)| quote!(&& #rt::check_joint_range(#chain, q[#k], #lo, #hi).is_ok()))
            });
        let limits: TokenStream = limits.flatten().collect();
        quote! {
            fn fkm_in_working_mode(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> bool {
                fkm_working_mode_vector(p, x, q).iter().all(|m| *m >= T::zero()) #limits
            }
        }
    });
    quote! {
        fn fkm_spheres(p: &Params<T>, q: &SVector<T, N>) -> Option<[#rt::Sphere<T>; 3]> {
            Some(fkm_spheres_vector(p, q))
        }
        #working_mode
    }
}
