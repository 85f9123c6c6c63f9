//! The code generator's half of the operation table: for each [`Op`](pkm_dsl::op::Op), its derivative rule, its
//! emitted Rust tokens, its C text and its cost, side by side in one place.
//!
//! The other half (name, arity, `f64` evaluation, constant folding) is [`pkm_dsl::op`], shared
//! with the model language, which cannot depend on `proc_macro2`. Differentiation
//! ([`crate::graph::diff`]), evaluation ([`crate::graph::eval`]), op counting ([`crate::graph::schedule`], in [`OpCount`](crate::graph::op_count::OpCount) units) and
//! emission ([`crate::emit::program`]) all dispatch through these two tables, so an operation is
//! matched only here, in `pkm_dsl::op` and in the two node conversions of [`crate::graph::expr`].

use crate::graph::expr::{Graph, NodeId, Terms};
use crate::graph::op_count::OpCount;
use pkm_dsl::op::Op;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// The derivative of node `id` = `op(a, b)`, given the operands' derivatives `da`, `db`.
///
/// Rules (with `u'` the derivative of the operand):
/// - `sqrt u -> u' / (2 sqrt u)`, reusing the `sqrt` node;
/// - `sin u -> cos(u) u'`, `cos u -> -(sin(u) u')`;
/// - `tan u -> u' (1 + tan(u)^2)`, reusing the `tan` node;
/// - `asin u -> u' / sqrt(1 - u^2)`, `acos u -> -(u' / sqrt(1 - u^2))`;
/// - `atan u -> u' / (1 + u^2)`;
/// - `atan2(y, x) -> (x y' - y x') / (x^2 + y^2)`;
/// - `a / b -> (a' - q b') / b` with `q = a / b` the quotient node itself,
///   which reuses the division and needs no `b^2`.
pub fn derivative(
    g: &mut Graph,
    op: Op,
    id: NodeId,
    [a, b]: [NodeId; 2],
    [da, db]: [NodeId; 2],
) -> NodeId {
    match op {
        Op::Neg => g.neg(da),
        Op::Add => g.add(da, db),
        Op::Sub => g.sub(da, db),
        Op::Mul => {
            let l = g.mul(da, b);
            let r = g.mul(a, db);
            g.add(l, r)
        }
        Op::Div => {
            let qdb = g.mul(id, db);
            let num = g.sub(da, qdb);
            g.div(num, b)
        }
        Op::Sqrt => {
            let two = g.constant(2.0);
            let den = g.mul(two, id);
            g.div(da, den)
        }
        Op::Sin => {
            let c = g.cos(a);
            g.mul(c, da)
        }
        Op::Cos => {
            let s = g.sin(a);
            let m = g.mul(s, da);
            g.neg(m)
        }
        Op::Tan => {
            let one = g.one();
            let t2 = g.mul(id, id);
            let sec2 = g.add(one, t2);
            g.mul(da, sec2)
        }
        Op::Asin | Op::Acos => {
            let one = g.one();
            let a2 = g.mul(a, a);
            let rest = g.sub(one, a2);
            let den = g.sqrt(rest);
            let q = g.div(da, den);
            if op == Op::Acos { g.neg(q) } else { q }
        }
        Op::Atan => {
            let one = g.one();
            let a2 = g.mul(a, a);
            let den = g.add(one, a2);
            g.div(da, den)
        }
        Op::Atan2 => {
            let (y, x, dy, dx) = (a, b, da, db);
            let l = g.mul(x, dy);
            let r = g.mul(y, dx);
            let num = g.sub(l, r);
            let x2 = g.mul(x, x);
            let y2 = g.mul(y, y);
            let den = g.add(x2, y2);
            g.div(num, den)
        }
    }
}

/// The Rust expression computing `op(a, b)` in the scalar type `T` (operands already tokens;
/// `rt` is the runtime's hidden module). Calls go through `<T as #rt::ComplexField>`, `atan2`
/// through `<T as #rt::RealField>`.
pub fn emit(op: Op, [a, b]: [TokenStream; 2], rt: &TokenStream) -> TokenStream {
    match op {
        Op::Neg => quote!(-#a),
        Op::Add => quote!(#a + #b),
        Op::Sub => quote!(#a - #b),
        Op::Mul => quote!(#a * #b),
        Op::Div => quote!(#a / #b),
        Op::Atan2 => quote!(<T as #rt::RealField>::atan2(#a, #b)),
        Op::Sqrt | Op::Sin | Op::Cos | Op::Tan | Op::Asin | Op::Acos | Op::Atan => {
            let f = format_ident!("{}", op.name());
            quote!(<T as #rt::ComplexField>::#f(#a))
        }
    }
}

/// The C expression computing `op(a, b)` (operands already C text, `b` unused by unary
/// operations), parenthesised so that the expression tree is the graph's whatever surrounds it.
/// Calls go through the `PKM_NAME` macros the emitted source defines from [`Op::is_call`]
/// (`sin` or `sinf` by scalar type).
pub fn c(op: Op, [a, b]: [&str; 2]) -> String {
    let call = || op.name().to_ascii_uppercase();
    match op {
        Op::Neg => format!("(-{a})"),
        Op::Add => format!("({a} + {b})"),
        Op::Sub => format!("({a} - {b})"),
        Op::Mul => format!("({a} * {b})"),
        Op::Div => format!("({a} / {b})"),
        Op::Atan2 => format!("PKM_{}({a}, {b})", call()),
        Op::Sqrt | Op::Sin | Op::Cos | Op::Tan | Op::Asin | Op::Acos | Op::Atan => {
            format!("PKM_{}({a})", call())
        }
    }
}

/// The cost of one application of `op`: negations count as additions, every call as one call.
pub fn cost(op: Op) -> OpCount {
    let mut c = OpCount::default();
    match op {
        Op::Neg | Op::Add | Op::Sub => c.adds = 1,
        Op::Mul => c.muls = 1,
        Op::Div => c.divs = 1,
        Op::Sqrt | Op::Sin | Op::Cos | Op::Tan | Op::Asin | Op::Acos | Op::Atan | Op::Atan2 => {
            c.calls = 1
        }
    }
    c
}
