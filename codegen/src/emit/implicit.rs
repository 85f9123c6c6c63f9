//! The implicit unknowns' solve (`implicit_solve`, `implicit_unknowns`), the prelude that binds
//! them (`u`) in every function that reads one, and the dependent coordinates' public
//! function (`dependent_coordinates`, `DEPENDENT_NAMES`). Nothing is emitted for a model
//! without implicit unknowns.

use super::Leaves;
use super::program;
use crate::graph::expr::{Graph, Node, Var};
use crate::graph::schedule::{self, Program};
use crate::passes::differentiate::Kinematics;
use crate::passes::implicit::BlockSolve;
use pkm_dsl::ir::Model;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// Whether `program` (of graph `g`) reads an implicit unknown.
pub fn reads_unknowns(g: &Graph, program: &Program) -> bool {
    let is_unknown = |id: crate::graph::expr::NodeId| {
        id.index() < g.len() && matches!(g.node(id), Node::Var(Var::Implicit(_)))
    };
    program.outputs.iter().any(|&id| is_unknown(id))
        || program.steps.iter().any(|&id| {
            id.index() < g.len() && g.node(id).children().into_iter().flatten().any(is_unknown)
        })
}

/// `let u = implicit_unknowns(p, x);`: the unknowns, NaN where the solve fails (a function
/// without an error return; its results are then NaN, which its callers check).
pub fn prelude() -> TokenStream {
    quote!(let u = implicit_unknowns(p, x);)
}

/// `let u = implicit_solve(p, x)?;` (the IKM's: the solve's error is the IKM's), or nothing
/// without implicit unknowns.
pub fn checked_prelude(model: &Model) -> TokenStream {
    if model.implicit.is_empty() {
        return quote!();
    }
    quote! {
        #[allow(unused_variables)]
        let u = implicit_solve(p, x)?;
    }
}

/// The module's implicit functions; nothing without implicit unknowns.
pub fn items(
    model: &Model,
    kin: &Kinematics,
    leaves: &Leaves<'_>,
    rt: &TokenStream,
) -> TokenStream {
    let m = kin.implicit.count;
    if m == 0 {
        return quote!();
    }
    let blocks: Vec<TokenStream> = kin
        .implicit
        .blocks
        .iter()
        .map(|b| block_solve(&kin.graph, b, leaves, rt))
        .collect();
    let names: Vec<&str> = model.implicit.iter().map(|v| v.name.as_str()).collect();
    let doc = format!(
        "The implicit unknowns `[{}]` (SI) at pose `x`: each block of `constraint` equations \
         solved by a damped Newton iteration from the middle of the declared ranges (else 0), \
         an equation affine in its one unknown in closed form, the solution checked against \
         the ranges.\n\n# Errors\n`NotConverged`, `Singular`, `NonFinite` from the solve; \
         `OutOfRange` when an unknown lands outside its range.",
        names.join(", ")
    );
    let closed = closed_forms(kin, leaves, rt);
    // Only the unknowns a Newton block solves stay leaves that functions read.
    let unknowns = (!kin.implicit.blocks.is_empty()).then(|| {
        quote! {
            /// [`implicit_solve`] with NaN for every unknown where it fails.
            fn implicit_unknowns<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>) -> [T; #m] {
                implicit_solve(p, x).unwrap_or([T::zero() / T::zero(); #m])
            }
        }
    });
    let dependent = dependent_items(model, rt);
    quote! {
        #[doc = #doc]
        fn implicit_solve<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>) -> #rt::Result<[T; #m]> {
            let mut u: [T; #m] = [T::zero(); #m];
            #(#blocks)*
            #closed
            Ok(u)
        }

        #unknowns

        #dependent
    }
}

/// The unknowns solved in closed form, written into `u` and checked (finite, in range).
fn closed_forms(kin: &Kinematics, leaves: &Leaves<'_>, rt: &TokenStream) -> TokenStream {
    let closed = &kin.implicit.closed;
    if closed.is_empty() {
        return quote!();
    }
    let g = &kin.graph;
    let values: Vec<_> = closed.iter().map(|c| c.value).collect();
    let program = schedule::schedule(g, &values);
    let leaf = |v: Var| leaves.tokens(v);
    let emitted = program::emit(g, &program, &leaf, rt);
    let statements = &emitted.statements;
    let stores = closed.iter().zip(&emitted.outputs).map(|(c, v)| {
        let k = c.unknown;
        let name = &c.name;
        let range = c.range.map(|(lo, hi)| {
            let (lo, hi) = (Literal::f64_unsuffixed(lo), Literal::f64_unsuffixed(hi));
            quote!(#rt::check_pose_range(#name, u[#k], #lo, #hi)?;)
        });
        quote! {
            u[#k] = #v;
            if !#rt::all_finite_array(&[u[#k]]) {
                return Err(#rt::Error::NonFinite { what: "implicit unknowns" });
            }
            #range
        }
    });
    quote! {
        // Solved in closed form (one equation affine in its unknown).
        {
            #statements
            #(#stores)*
        }
    }
}

/// One block's solve, writing its unknowns into `u`.
fn block_solve(
    g: &Graph,
    block: &BlockSolve,
    leaves: &Leaves<'_>,
    rt: &TokenStream,
) -> TokenStream {
    let m = block.unknowns.len();
    let program = schedule::schedule(g, &block.outputs);
    let position = |k: u16| block.unknowns.iter().position(|&u| u == usize::from(k));
    let leaf = |v: Var| match v {
        Var::Implicit(k) => match position(k) {
            Some(i) => quote!(b[#i]),
            None => leaves.tokens(v),
        },
        v => leaves.tokens(v),
    };
    let emitted = program::emit(g, &program, &leaf, rt);
    let statements = &emitted.statements;
    let (residuals, jacobian) = emitted.outputs.split_at(m.min(emitted.outputs.len()));
    let start = block.start.iter().map(|&s| Literal::f64_unsuffixed(s));
    let names = &block.names;
    let ranges = block.ranges.iter().map(|r| match r {
        Some((lo, hi)) => {
            let (lo, hi) = (Literal::f64_unsuffixed(*lo), Literal::f64_unsuffixed(*hi));
            quote!(Some((#lo, #hi)))
        }
        None => quote!(None),
    });
    let store = block
        .unknowns
        .iter()
        .enumerate()
        .map(|(i, &k)| quote!(u[#k] = b[#i];));
    let indices = 0..m;
    quote! {
        {
            let mut b: [T; #m] = [#(#rt::lit::<T>(#start)),*];
            #rt::solve_block(&mut b, &[#(#names),*], &[#(#ranges),*], |trial: &[T], g: &mut [T], jac: &mut [T]| {
                let b: [T; #m] = [#(trial.get(#indices).copied().unwrap_or(T::zero() / T::zero())),*];
                #statements
                for (slot, v) in g.iter_mut().zip([#(#residuals),*]) {
                    *slot = v;
                }
                for (slot, v) in jac.iter_mut().zip([#(#jacobian),*]) {
                    *slot = v;
                }
            })?;
            #(#store)*
        }
    }
}

/// `DEPENDENT_NAMES` and `dependent_coordinates`, for a model with `depends { }`.
fn dependent_items(model: &Model, rt: &TokenStream) -> TokenStream {
    let dependent: Vec<(usize, &str)> = model
        .dependent_coordinates()
        .map(|(k, v)| (k, v.name.as_str()))
        .collect();
    let d = dependent.len();
    let names = dependent.iter().map(|(_, n)| n);
    let picks = dependent.iter().map(|(k, _)| quote!(u[#k]));
    let doc = format!(
        "The dependent pose coordinates `[{}]` (SI: m, rad) at pose `x`: what the `depends` \
         block's coordinates are when the independent ones are `x` (the rest of the full \
         pose).\n\n# Errors\nAs the implicit solve: `NotConverged`, `Singular`, `NonFinite`, \
         `OutOfRange`.",
        dependent
            .iter()
            .map(|(_, n)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    );
    quote! {
        /// Names of the dependent pose coordinates (`depends { }`), in declaration order.
        pub const DEPENDENT_NAMES: [&str; #d] = [#(#names),*];

        #[doc = #doc]
        pub fn dependent_coordinates<T: RealField + Copy>(p: &Params<T>, x: &Pose<T>) -> #rt::Result<[T; #d]> {
            let x = x.to_vector();
            #rt::check_finite("pose", &x)?;
            let u = implicit_solve(p, &x)?;
            Ok([#(#picks),*])
        }
    }
}
