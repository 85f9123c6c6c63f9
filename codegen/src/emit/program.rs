//! Rust tokens for a scheduled [`Program`].
//!
//! Each step becomes one `let` binding named after its [`NodeId`], so the
//! output depends only on the graph and never on hashing or iteration order.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::graph::expr::{Graph, Node, NodeId, Var};
use crate::graph::op_rules;
use crate::graph::schedule::Program;

/// The emitted code of a program.
#[derive(Clone, Debug, Default)]
pub struct Emitted {
    /// One `let tN: T = ...;` statement per step, in program order.
    pub statements: TokenStream,
    /// One expression per program output, in order (a `tN`, a leaf or a literal).
    pub outputs: Vec<TokenStream>,
}

/// `leaf(v)` gives the tokens of a Var (e.g. `x[0]`, `p.l[2]`). `rt` is the path of the runtime's hidden module, e.g. quote!(::pkm::__private).
///
/// Each step becomes `let tN: T = ...;` (N = NodeId value), where `T` is the
/// caller's scalar type parameter and must be `Copy`. Constants are emitted
/// inline as `#rt::lit::<T>(1.5)`, wrapped as `(-(...))` when negative so no
/// negative literal token appears. Calls go through
/// `<T as #rt::ComplexField>::f(..)`, `atan2` through `<T as #rt::RealField>`.
/// The tokens from `leaf` are used as operands without parentheses, so they
/// must form a primary or postfix expression (a path, index, field or call).
pub fn emit(
    g: &Graph,
    p: &Program,
    leaf: &dyn Fn(Var) -> TokenStream,
    rt: &TokenStream,
) -> Emitted {
    let operand = |id: NodeId| -> TokenStream {
        match g.node(id) {
            Node::Const(bits) => lit(f64::from_bits(bits), rt),
            Node::Var(v) => leaf(v),
            _ => {
                let t = format_ident!("t{}", id.0);
                quote!(#t)
            }
        }
    };
    let mut statements = TokenStream::new();
    for &id in p.steps.iter().filter(|id| id.index() < g.len()) {
        let rhs = match g.node(id).op() {
            Some((op, [a, b])) => op_rules::emit(op, [operand(a), operand(b)], rt),
            // Leaves are never scheduled; emitting them inline keeps this total.
            None => operand(id),
        };
        let t = format_ident!("t{}", id.0);
        statements.extend(quote!(let #t: T = #rhs;));
    }
    let outputs = p
        .outputs
        .iter()
        .map(|&id| {
            if id.index() < g.len() {
                operand(id)
            } else {
                // A foreign id has no value; NaN keeps the output count intact.
                lit_nan(rt)
            }
        })
        .collect();
    Emitted {
        statements,
        outputs,
    }
}

/// A constant as `#rt::lit::<T>(abs)`, negated with parentheses when negative.
fn lit(v: f64, rt: &TokenStream) -> TokenStream {
    if !v.is_finite() {
        // Graph constants are finite by construction; stay total anyway.
        return lit_nan(rt);
    }
    let l = Literal::f64_unsuffixed(v.abs());
    if v.is_sign_negative() {
        quote!((-(#rt::lit::<T>(#l))))
    } else {
        quote!(#rt::lit::<T>(#l))
    }
}

/// NaN as `0/0` in `T`, for ids the graph does not hold.
fn lit_nan(rt: &TokenStream) -> TokenStream {
    let z = Literal::f64_unsuffixed(0.0);
    quote!((#rt::lit::<T>(#z) / #rt::lit::<T>(#z)))
}
