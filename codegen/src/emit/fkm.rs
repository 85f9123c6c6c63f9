//! The closed-form FKM's input, for a model whose closures are spheres in the pose
//! ([`crate::passes::sphere_fkm`]): `fkm_spheres_vector` (the centres and offsets at q, one
//! program) and the trait's `fkm_spheres`. Nothing for any other model (the trait's default
//! `None` keeps Newton).

use super::{Context, emit_function, ops_doc};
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
    quote! {
        #[doc = #doc]
        #[allow(unused_variables)]
        fn fkm_spheres_vector<T: RealField + Copy>(p: &Params<T>, q: &SVector<T, N>) -> [#rt::Sphere<T>; 3] {
            #stmts
            [#(#spheres),*]
        }
    }
}

/// The trait's `fkm_spheres`, or nothing.
pub fn trait_methods(ctx: &Context<'_>) -> TokenStream {
    if !ctx.plan.has_spheres {
        return quote!();
    }
    let rt = &ctx.rt;
    quote! {
        fn fkm_spheres(p: &Params<T>, q: &SVector<T, N>) -> Option<[#rt::Sphere<T>; 3]> {
            Some(fkm_spheres_vector(p, q))
        }
    }
}
