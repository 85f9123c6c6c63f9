//! The generated functions of (x, q) on vectors: `constraints_vector`,
//! `constraint_jacobians_vector`, `rkm_vector`, `sensor_jacobians_vector` and
//! `param_jacobians_vector`, each one planned program emitted by `vector_fn`.

use super::{Context, Leaves, emit_function, matrix};
use crate::emit::program::Emitted;
use crate::graph::expr::Var;
use crate::passes::plan::{Function, Plan};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// The number of rows of a result.
#[derive(Clone, Copy)]
enum Rows {
    /// One per chain.
    N,
    /// One per sensor (functions whose outputs may not use every argument).
    R,
}

/// What a function returns: a vector, a pair of `rows x N` matrices (the outputs hold the
/// first matrix row-major, then the second), or the parameter Jacobians (`N x P` then
/// `R x P`, row-major).
enum Returns {
    Vector(Rows),
    MatrixPair(Rows),
    ParamPair,
}

/// One function `fn NAME_vector(p, x, q) -> ..` computing `function`'s planned program.
fn vector_fn(
    plan: &Plan,
    leaves: &Leaves<'_>,
    rt: &TokenStream,
    function: Function,
    doc: &str,
    (n, r, slots): (usize, usize, usize),
    returns: Returns,
) -> TokenStream {
    let leaf = |v: Var| leaves.tokens(v);
    let code = emit_function(plan, function, &leaf, rt);
    let stmts = &code.statements;
    let out = &code.outputs;
    let name = format_ident!("{}_vector", function.name());
    let rows = match returns {
        Returns::Vector(rows) | Returns::MatrixPair(rows) => rows,
        Returns::ParamPair => return param_pair_fn(&code, doc, (n, r), slots),
    };
    let (m, rows, allow) = match rows {
        Rows::N => (n, quote!(N), quote!()),
        Rows::R => (r, quote!(R), quote!(#[allow(unused_variables)])),
    };
    let (ret, value) = match returns {
        Returns::Vector(_) => (
            quote!(SVector<T, #rows>),
            quote!(SVector::<T, #rows>::from([#(#out),*])),
        ),
        Returns::MatrixPair(_) | Returns::ParamPair => {
            let first = matrix(out.get(..m * n).unwrap_or_default(), m, n);
            let second = matrix(out.get(m * n..).unwrap_or_default(), m, n);
            (
                quote!((SMatrix<T, #rows, N>, SMatrix<T, #rows, N>)),
                quote!((#first, #second)),
            )
        }
    };
    quote! {
        #[doc = #doc]
        #allow
        fn #name<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> #ret {
            #stmts
            #value
        }
    }
}

/// `param_jacobians_vector(p, x, q) -> (df/dp, dh/dp)`, `N x P` and `R x P` (an empty
/// matrix, not `from([])`, when the model has no parameter: its element type would be unknown).
fn param_pair_fn(code: &Emitted, doc: &str, (n, r): (usize, usize), slots: usize) -> TokenStream {
    let stmts = &code.statements;
    let out = &code.outputs;
    let (fp, hp) = if slots == 0 {
        (
            quote!(SMatrix::<T, N, 0>::zeros()),
            quote!(SMatrix::<T, R, 0>::zeros()),
        )
    } else {
        (
            matrix(out.get(..n * slots).unwrap_or_default(), n, slots),
            matrix(out.get(n * slots..).unwrap_or_default(), r, slots),
        )
    };
    quote! {
        #[doc = #doc]
        #[allow(unused_variables)]
        fn param_jacobians_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>) -> (SMatrix<T, N, PARAM_SLOTS>, SMatrix<T, R, PARAM_SLOTS>) {
            #stmts
            (#fp, #hp)
        }
    }
}

/// The five vector functions, in module order.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    let (plan, leaves, rt, docs) = (ctx.plan, &ctx.leaves, &ctx.rt, &ctx.docs);
    let sizes = (ctx.kin.n, ctx.kin.r, ctx.kin.p);
    let functions = [
        (
            Function::Constraints,
            &docs.constraints,
            Returns::Vector(Rows::N),
        ),
        (
            Function::ConstraintJacobians,
            &docs.constraint_jacobians,
            Returns::MatrixPair(Rows::N),
        ),
        (Function::Rkm, &docs.rkm, Returns::Vector(Rows::R)),
        (
            Function::SensorJacobians,
            &docs.sensor_jacobians,
            Returns::MatrixPair(Rows::R),
        ),
        (
            Function::ParamJacobians,
            &docs.param_jacobians,
            Returns::ParamPair,
        ),
    ];
    let items = functions
        .map(|(function, doc, returns)| vector_fn(plan, leaves, rt, function, doc, sizes, returns));
    quote! { #(#items)* }
}
