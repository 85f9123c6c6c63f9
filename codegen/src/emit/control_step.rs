//! The fused redundant-sensor step: `control_step_vector` (the IKM, then `J_x`, the diagonal
//! of `J_q`, the readings, `dh/dx` and `dh/dq` at q = IKM(x) in one program, sin q and cos q
//! from the closed-form solves) and `tej_error_vector` (the same Jacobians at a given (x, q)),
//! both ending in the runtime's `tej_error` (one transposed solve per sensor, no `J`, `H` or
//! `M+`). Emitted only for robots with sensors and a diagonal `J_q`; the others keep the
//! trait's defaults.

use super::ikm::{fused_leaf, fused_prologue};
use super::{Context, emit_function, matrix};
use crate::graph::expr::Var;
use crate::passes::plan::Function;
use proc_macro2::TokenStream;
use quote::quote;

/// Whether the fused step functions are emitted for this robot.
pub fn emitted(ctx: &Context<'_>) -> bool {
    ctx.kin.r > 0 && ctx.plan.jq_diagonal
}

/// `rt::StepJacobians { .. }` from the outputs `[J_x, diag J_q, dh/dx, dh/dq]` (`n x n`, `n`,
/// `r x n`, `r x n`).
fn step_jacobians(outputs: &[TokenStream], n: usize, r: usize, rt: &TokenStream) -> TokenStream {
    let part = |from: usize, len: usize| outputs.get(from..from + len).unwrap_or_default();
    let jx = matrix(part(0, n * n), n, n);
    let jq = part(n * n, n);
    let hx = matrix(part(n * n + n, r * n), r, n);
    let hq = matrix(part(n * n + n + r * n, r * n), r, n);
    quote!(#rt::StepJacobians { jx: #jx, jq: SVector::<T, N>::from([#(#jq),*]), hx: #hx, hq: #hq })
}

/// `control_step_vector` and `tej_error_vector`, or nothing (see [`emitted`]).
pub fn items(ctx: &Context<'_>) -> TokenStream {
    if !emitted(ctx) {
        return TokenStream::new();
    }
    let Context {
        kin,
        plan,
        leaves,
        rt,
        ..
    } = ctx;
    let (n, r) = (kin.n, kin.r);
    let prologue = fused_prologue(ctx);
    let step_leaf = |v: Var| fused_leaf(leaves, n, v);
    let step = emit_function(plan, Function::ControlStep, &step_leaf, rt);
    let step_stmts = &step.statements;
    // The step's outputs are [J_x, diag J_q, readings, dh/dx, dh/dq].
    let readings = step
        .outputs
        .get(n * n + n..n * n + n + r)
        .unwrap_or_default();
    let jacobians: Vec<TokenStream> = step
        .outputs
        .iter()
        .enumerate()
        .filter(|(k, _)| !(n * n + n..n * n + n + r).contains(k))
        .map(|(_, t)| t.clone())
        .collect();
    let step_jac = step_jacobians(&jacobians, n, r, rt);
    let leaf = |v: Var| leaves.tokens(v);
    let tej = emit_function(plan, Function::TejJacobians, &leaf, rt);
    let tej_stmts = &tej.statements;
    let tej_jac = step_jacobians(&tej.outputs, n, r, rt);
    let step_doc = format!(
        "One redundant-sensor control step at x: q = IKM(x), r = RKM(x, q) and \
         e = M+(x, q) [q - q_meas; (r - r_meas) / ratio], the IKM, the constraint and sensor \
         Jacobians and the readings in one program, then one transposed solve per sensor.\n\n\
         Op count of the program after the IKM: {} (before common-subexpression elimination: {}).",
        plan.get(Function::ControlStep).ops.after,
        plan.get(Function::ControlStep).ops.before,
    );
    let tej_doc = format!(
        "e = M+(x, q) [eq; er] with the constraint and sensor Jacobians at (x, q) in one \
         program, then one transposed solve per sensor.\n\n\
         Op count: {} (before common-subexpression elimination: {}).",
        plan.get(Function::TejJacobians).ops.after,
        plan.get(Function::TejJacobians).ops.before,
    );
    quote! {
        #[doc = #step_doc]
        fn control_step_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q_meas: &SVector<T, N>, r_meas: &SVector<T, R>) -> #rt::Result<#rt::ControlStep<T, N, R>> {
            #prologue
            #step_stmts
            let r = SVector::<T, R>::from([#(#readings),*]);
            let jac = #step_jac;
            let ratio = SVector::<T, R>::from_fn(|k, _| #rt::lit::<T>(SENSORS[k].ratio));
            let e = #rt::tej_error::<Robot, T, N, R>(&jac, &(q - q_meas), &(r - r_meas).component_div(&ratio))?;
            Ok(#rt::ControlStep { q, r, e })
        }

        #[doc = #tej_doc]
        fn tej_error_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, eq: &SVector<T, N>, er: &SVector<T, R>) -> #rt::Result<SVector<T, N>> {
            #rt::check_finite("pose", x)?;
            #rt::check_finite("joints", q)?;
            #tej_stmts
            #rt::tej_error::<Robot, T, N, R>(&#tej_jac, eq, er)
        }
    }
}

/// The `ParallelRobot` methods that call them, or nothing.
pub fn trait_methods(ctx: &Context<'_>) -> TokenStream {
    if !emitted(ctx) {
        return TokenStream::new();
    }
    let rt = &ctx.rt;
    quote! {
        fn tej_error(p: &Params<T>, x: &SVector<T, N>, q: &SVector<T, N>, eq: &SVector<T, N>, er: &SVector<T, R>) -> #rt::Result<SVector<T, N>> { tej_error_vector(p, x, q, eq, er) }
        fn control_step(p: &Params<T>, x: &SVector<T, N>, q_meas: &SVector<T, N>, r_meas: &SVector<T, R>) -> #rt::Result<#rt::ControlStep<T, N, R>> { control_step_vector(p, x, q_meas, r_meas) }
    }
}
