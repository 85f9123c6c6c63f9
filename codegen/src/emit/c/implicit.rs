//! The implicit unknowns in C, as the Rust module has them (`emit::implicit`): one residual
//! function per block for the runtime's `pkm_solve_block`, `pkm_implicit_solve` (the IKM's,
//! with its status) and `pkm_implicit_unknowns` (NaN where the solve fails, which the programs
//! reading an unknown start with: `body::print`), and the public
//! `PREFIX_dependent_coordinates`. Nothing is printed for a model without implicit unknowns.

use super::Context;
use super::body::{CFunction, STATUS, check, leaf, try_call};
use super::expr;
use super::tables::{c_string, double};
use crate::graph::expr::Var;
use crate::graph::schedule;
use crate::passes::implicit::BlockSolve;

/// The IKM's `u`, the solve's status returned, or nothing without implicit unknowns.
pub fn checked_prelude(ctx: &Context<'_>) -> String {
    let m = ctx.kin.implicit.count;
    if m == 0 {
        return String::new();
    }
    format!(
        "    pkm_real u[{m}];\n{}    (void)u;\n",
        try_call("pkm_implicit_solve(p, x, u, err)")
    )
}

/// The static functions, after the runtime; empty without implicit unknowns.
pub fn definitions(ctx: &Context<'_>) -> String {
    let m = ctx.kin.implicit.count;
    if m == 0 {
        return String::new();
    }
    let p = ctx.prefix();
    let n = ctx.kin.n;
    let mut s = format!(
        "/* Where the implicit unknowns are solved: the parameters and the pose. */\ntypedef struct pkm_implicit_at {{\n    const {p}_params *p;\n    const pkm_real *x;\n}} pkm_implicit_at;\n\n"
    );
    for (b, block) in ctx.kin.implicit.blocks.iter().enumerate() {
        s.push_str(&residual_fn(ctx, b, block));
    }
    let names: Vec<String> = ctx.model.implicit.iter().map(|v| v.name.clone()).collect();
    s.push_str(&format!(
        "/* The implicit unknowns [{}] (SI) at pose x, each block solved from the middle of its\n * declared ranges (else 0) (the Rust implicit_solve). */\nstatic pkm_status pkm_implicit_solve(const {p}_params *p, const pkm_real x[{n}], pkm_real u[{m}],\n                                     pkm_error *err) {{\n{STATUS}    pkm_implicit_at at;\n    at.p = p;\n    at.x = x;\n    (void)at;\n",
        names.join(", ")
    ));
    for (b, block) in ctx.kin.implicit.blocks.iter().enumerate() {
        s.push_str(&block_call(ctx, b, block));
    }
    s.push_str(&closed_forms(ctx));
    s.push_str("    return PKM_OK;\n}\n\n");
    s.push_str(&format!(
        "/* pkm_implicit_solve with NaN for every unknown where it fails. */\nstatic inline void pkm_implicit_unknowns(const {p}_params *p, const pkm_real x[{n}], pkm_real u[{m}]) {{\n    size_t i;\n    if (pkm_implicit_solve(p, x, u, NULL) != PKM_OK) {{\n        for (i = 0; i < {m}; ++i) {{\n            u[i] = (pkm_real)NAN;\n        }}\n    }}\n}}\n\n"
    ));
    s
}

/// The unknowns solved in closed form, written into `u` and checked (finite, in range).
fn closed_forms(ctx: &Context<'_>) -> String {
    let closed = &ctx.kin.implicit.closed;
    if closed.is_empty() {
        return String::new();
    }
    let g = &ctx.kin.graph;
    let values: Vec<_> = closed.iter().map(|c| c.value).collect();
    let program = schedule::schedule(g, &values);
    let printed = expr::program(g, &program, &leaf(ctx), ctx.scalar());
    let mut body = printed.statements.clone();
    for (c, v) in closed.iter().zip(&printed.outputs) {
        let k = c.unknown;
        body.push_str(&format!("    u[{k}] = {v};\n"));
        body.push_str(&check("implicit unknowns", &format!("&u[{k}]"), 1));
        if let Some((lo, hi)) = c.range {
            body.push_str(&try_call(&format!(
                "pkm_check_pose_range({}, u[{k}], {}, {}, err)",
                c_string(&c.name),
                double(lo),
                double(hi)
            )));
        }
    }
    let inner: String = body.lines().map(|l| format!("    {l}\n")).collect();
    format!(
        "    /* Solved in closed form (one equation affine in its unknown). */\n    {{\n{inner}    }}\n"
    )
}

/// Block `b`'s residual and Jacobian at the trial `ub`.
fn residual_fn(ctx: &Context<'_>, b: usize, block: &BlockSolve) -> String {
    let p = ctx.prefix();
    let m = block.unknowns.len();
    let plain = leaf(ctx);
    let position = |k: u16| block.unknowns.iter().position(|&u| u == usize::from(k));
    let block_leaf = |v: Var| match v {
        Var::Implicit(k) => match position(k) {
            Some(i) => format!("ub[{i}]"),
            None => plain(v),
        },
        v => plain(v),
    };
    let g = &ctx.kin.graph;
    let program = schedule::schedule(g, &block.outputs);
    let printed = expr::program(g, &program, &block_leaf, ctx.scalar());
    let mut stores = String::new();
    for (k, v) in printed.outputs.iter().enumerate() {
        if k < m {
            stores.push_str(&format!("    g[{k}] = {v};\n"));
        } else {
            stores.push_str(&format!("    jac[{}] = {v};\n", k - m));
        }
    }
    format!(
        "/* Block {} ({}): the residuals of its constraints and their Jacobian in its unknowns. */\nstatic void pkm_implicit_residual_{b}(const void *ctx, const pkm_real *ub, pkm_real *g, pkm_real *jac) {{\n    const pkm_implicit_at *at = (const pkm_implicit_at *)ctx;\n    const {p}_params *p = at->p;\n    const pkm_real *x = at->x;\n    (void)p;\n    (void)x;\n{}{stores}}}\n\n",
        b + 1,
        block.names.join(", "),
        printed.statements
    )
}

/// The call solving block `b` into `u`.
fn block_call(ctx: &Context<'_>, b: usize, block: &BlockSolve) -> String {
    let m = block.unknowns.len();
    let start: Vec<String> = block
        .start
        .iter()
        .map(|&v| expr::lit(v, ctx.scalar()))
        .collect();
    let names: Vec<String> = block.names.iter().map(|n| c_string(n)).collect();
    let bound = |f: fn(&(f64, f64)) -> f64| -> Vec<String> {
        block
            .ranges
            .iter()
            .map(|r| {
                r.as_ref()
                    .map_or_else(|| "0.0".to_owned(), |r| double(f(r)))
            })
            .collect()
    };
    let bounded: Vec<&str> = block
        .ranges
        .iter()
        .map(|r| if r.is_some() { "true" } else { "false" })
        .collect();
    let stores: String = block
        .unknowns
        .iter()
        .enumerate()
        .map(|(i, k)| format!("        u[{k}] = ub[{i}];\n"))
        .collect();
    format!(
        "    {{\n        pkm_real ub[{m}] = {{{}}};\n        static const char *const names[{m}] = {{{}}};\n        static const double lo[{m}] = {{{}}}, hi[{m}] = {{{}}};\n        static const bool bounded[{m}] = {{{}}};\n    {}{stores}    }}\n",
        start.join(", "),
        names.join(", "),
        bound(|r| r.0).join(", "),
        bound(|r| r.1).join(", "),
        bounded.join(", "),
        try_call(&format!(
            "pkm_solve_block({m}, ub, names, lo, hi, bounded, pkm_implicit_residual_{b}, &at, err)"
        ))
        .replace("\n    ", "\n        "),
    )
}

/// `PREFIX_dependent_coordinates`, for a model with `depends { }`.
pub fn dependent_coordinates(ctx: &Context<'_>) -> Option<CFunction> {
    let dependent: Vec<(usize, &str)> = ctx
        .model
        .dependent_coordinates()
        .map(|(k, v)| (k, v.name.as_str()))
        .collect();
    if dependent.is_empty() {
        return None;
    }
    let (p, n, m, d) = (
        ctx.prefix(),
        ctx.kin.n,
        ctx.kin.implicit.count,
        dependent.len(),
    );
    let mut body = format!("{STATUS}    pkm_real u[{m}];\n");
    body.push_str(&check("pose", "x", n));
    body.push_str(&try_call("pkm_implicit_solve(p, x, u, err)"));
    for (i, (k, _)) in dependent.iter().enumerate() {
        body.push_str(&format!("    d_out[{i}] = u[{k}];\n"));
    }
    body.push_str("    return PKM_OK;\n");
    let names: Vec<&str> = dependent.iter().map(|(_, n)| *n).collect();
    Some(CFunction {
        doc: vec![
            format!(
                "The dependent pose coordinates d_out = [{}] ({d}, SI) at pose x ({n}): the rest of the",
                names.join(", ")
            ),
            "full pose, solved from the model's constraints (pkm's dependent_coordinates).".to_owned(),
            "Statuses: NON_FINITE (\"pose\", \"implicit unknowns\"), SINGULAR, NOT_CONVERGED (iterations,".to_owned(),
            "residual), OUT_OF_RANGE (variable, value).".to_owned(),
        ],
        signature: format!(
            "{p}_status {p}_dependent_coordinates(const {p}_params *p, const {p}_real x[{n}], {p}_real d_out[{d}], {p}_error *err)"
        ),
        body,
    })
}
