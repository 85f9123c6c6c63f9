//! What every emitted function is assembled from: the function record, the leaves' names,
//! the printed programs, and the C statements of the checks, copies and loops.

use super::Context;
use super::expr::{self, CProgram};
use super::tables::{c_string, param_slots};
use crate::graph::expr::Var;
use crate::passes::plan::Function;

/// One public function: its comment, its signature and its body.
pub struct CFunction {
    /// The comment's lines.
    pub doc: Vec<String>,
    /// The signature, without `;`.
    pub signature: String,
    /// The body, without braces.
    pub body: String,
}

/// The C name of a leaf: the arguments `x`, `q`, `p`, and the rates `xd`, `qd`.
pub fn leaf(ctx: &Context<'_>) -> impl Fn(Var) -> String + use<> {
    let slots = param_slots(ctx.model, "p");
    let n = ctx.kin.n;
    move |v: Var| match v {
        Var::Pose(i) => format!("x[{i}]"),
        Var::Implicit(k) => format!("u[{k}]"),
        Var::Joint(i) => format!("q[{i}]"),
        Var::Param(i) => slots
            .get(usize::from(i))
            .cloned()
            .unwrap_or_else(|| "((pkm_real)NAN)".to_owned()),
        Var::Rate(i) if usize::from(i) < n => format!("xd[{i}]"),
        Var::Rate(i) => format!("qd[{}]", usize::from(i) - n),
    }
}

/// The C text of `function`'s planned program, its leaves named by `leaf`.
///
/// A program reading an implicit unknown starts with their solve (`u`), unless it follows the
/// IKM, which has solved them already (with its status).
pub fn print(ctx: &Context<'_>, function: Function, leaf: &dyn Fn(Var) -> String) -> CProgram {
    let (graph, program) = (ctx.plan.graph_of(function), &ctx.plan.get(function).program);
    let mut printed = expr::program(graph, program, leaf, ctx.scalar());
    let after_ikm = matches!(
        function,
        Function::Ikm | Function::IkmConstraintJacobians | Function::ControlStep
    );
    if !after_ikm && crate::emit::implicit::reads_unknowns(graph, program) {
        // The unknowns (NaN where their solve fails), as the Rust prelude binds them.
        let m = ctx.kin.implicit.count;
        let prelude = format!("    pkm_real u[{m}];\n    pkm_implicit_unknowns(p, x, u);\n");
        printed.statements = format!("{prelude}{}", printed.statements);
    }
    printed
}

/// `const pkm_real name[len] = {values};` (a zero when empty: no zero-length array).
pub fn array(name: &str, values: &[String]) -> String {
    if values.is_empty() {
        return format!("    const pkm_real {name}[1] = {{0}};\n    (void){name};\n");
    }
    format!(
        "    const pkm_real {name}[{}] = {{{}}};\n",
        values.len(),
        values.join(", ")
    )
}

/// `dst[i] = src[i];` for `i < len`.
pub fn copy(dst: &str, src: &str, len: usize) -> String {
    (0..len)
        .map(|i| format!("    {dst}[{i}] = {src}[{i}];\n"))
        .collect()
}

/// `return pkm_non_finite(err, what);` unless the `len` values of `v` are finite.
pub fn check(what: &str, v: &str, len: usize) -> String {
    format!(
        "    if (!pkm_all_finite({v}, {len})) {{\n        return pkm_non_finite(err, {});\n    }}\n",
        c_string(what)
    )
}

/// `if ((st = call) != PKM_OK) return st;`
pub fn try_call(call: &str) -> String {
    format!("    if ((st = {call}) != PKM_OK) {{\n        return st;\n    }}\n")
}

/// The status variable every body starts with.
pub const STATUS: &str = "    pkm_status st = PKM_OK;\n    (void)st;\n";

/// `program`'s statements in their own block (programs of one graph share step names),
/// storing its outputs in order into the arrays `parts` (name, length).
pub fn block(program: &CProgram, parts: &[(&str, usize)]) -> String {
    let mut stores = String::new();
    let mut at = 0;
    for (dst, len) in parts {
        for k in 0..*len {
            let v = program
                .outputs
                .get(at + k)
                .cloned()
                .unwrap_or_else(|| "((pkm_real)NAN)".to_owned());
            stores.push_str(&format!("    {dst}[{k}] = {v};\n"));
        }
        at += len;
    }
    let inner: String = format!("{}{stores}", program.statements)
        .lines()
        .map(|l| format!("    {l}\n"))
        .collect();
    format!("    {{\n{inner}    }}\n")
}

/// `out[i] = sum_k a[i][k] b[k]` (or with `a` transposed), `a` row-major `n x n`.
pub fn mat_vec(out: &str, a: &str, b: &str, n: usize, transposed: bool) -> String {
    let index = if transposed {
        "k * PKM_N + i"
    } else {
        "i * PKM_N + k"
    };
    format!(
        "    for (i = 0; i < {n}; ++i) {{\n        pkm_real s = 0;\n        for (k = 0; k < {n}; ++k) {{\n            s += {a}[{index}] * {b}[k];\n        }}\n        {out}[i] = s;\n    }}\n"
    )
}
