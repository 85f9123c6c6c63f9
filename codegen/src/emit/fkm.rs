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
    let Some(spheres) = &ctx.kin.spheres else {
        return newton;
    };
    let (rt, n) = (&ctx.rt, ctx.kin.n);
    let leaf = |v: Var| ctx.leaves.tokens(v);
    let code = emit_function(ctx.plan, Function::FkmSpheres, &leaf, rt);
    let stmts = &code.statements;
    let (chains, margins) = code.outputs.split_at((4 * n).min(code.outputs.len()));
    let chains = chains.chunks(4).map(|s| {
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
    let names: Vec<&str> = spheres
        .free
        .iter()
        .filter_map(|&k| ctx.model.pose.get(usize::from(k)).map(|v| v.name.as_str()))
        .collect();
    let measured: Vec<&str> = spheres
        .measured
        .iter()
        .filter_map(|&(k, _)| ctx.model.pose.get(usize::from(k)).map(|v| v.name.as_str()))
        .collect();
    let given = if measured.is_empty() {
        String::new()
    } else {
        format!(
            " once `{}` (read from `x`: measured by a sensor) is known",
            measured.join("`, `")
        )
    };
    let doc = format!(
        "The closures at the joints `q` as spheres in ({}){given}: chain i's closure \
         `|A_i - B_i| = L_i` is `|t - c_i| = L_i` with the centre `c_i` (m, `A_i - B_i` at \
         `t = 0`, up to the signs of its coordinates) and the radius squared `L_i^2` (m^2); \
         with, when every chain's root is fixed at build time, the working-mode margin \
         `g_i . (t - c_i) + e_i = s_i df_i/dq_i` (`s_i` the sign of the chain's root): one \
         program. The input of the closed-form FKM (`pkm::fkm::intersect`).\n\n{}",
        names.join(", "),
        ops_doc(&ctx.plan.get(Function::FkmSpheres).ops)
    );
    quote! {
        #newton
        #[doc = #doc]
        #[allow(unused_variables)]
        #[inline(always)]
        fn fkm_spheres_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> #rt::ClosureSpheres<T, N> {
            #stmts
            #rt::ClosureSpheres { spheres: [#(#chains),*], margins: #margins }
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

/// The trait's `constraints_and_jacobian`, and `fkm_spheres`, its layout and `JOINT_LIMITS` or
/// nothing.
pub fn trait_methods(ctx: &Context<'_>) -> TokenStream {
    let newton = quote! {
        fn constraints_and_jacobian(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> (SVector<T, N>, SMatrix<T, N, N>) {
            constraints_and_jacobian_vector(p, x, q)
        }
    };
    let Some(spheres) = &ctx.kin.spheres else {
        return newton;
    };
    let rt = &ctx.rt;
    let free = spheres.free.map(usize::from);
    let measured = spheres.measured.iter().map(|&(k, s)| {
        let k = usize::from(k);
        quote!((#k, #s))
    });
    quote! {
        #newton
        const JOINT_LIMITS: [Option<(f64, f64)>; N] = JOINT_LIMITS;
        const FKM_SPHERE_COORDINATES: Option<[usize; 3]> = Some([#(#free),*]);
        const FKM_MEASURED: &'static [(usize, usize)] = &[#(#measured),*];
        #[inline(always)]
        fn fkm_spheres(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> Option<#rt::ClosureSpheres<T, N>> {
            Some(fkm_spheres_vector(p, x, q))
        }
    }
}
