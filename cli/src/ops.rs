//! Operation counts of the generated functions, after and before common-subexpression
//! elimination.
//!
//! The figures come from [`pkm_codegen::ops`], the same function the macro uses for the
//! generated `OP_COUNTS` const; `cli/tests/ops.rs` checks they agree for every robot.

use pkm_codegen::graph::schedule::OpCount;
pub use pkm_codegen::ops::{FunctionOps, op_counts};

/// The counts as a text table.
pub fn table(robot: &str, ops: &[FunctionOps]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "robot {robot}: operations per call of each generated function (add = add/sub/neg, call = sqrt/trig)"
    );
    let _ = writeln!(
        s,
        "{:<22} {:>6} {:>6} {:>6} {:>6} {:>7}   {:>6} {:>6} {:>6} {:>6} {:>7}   {:>6}",
        "function",
        "add",
        "mul",
        "div",
        "call",
        "total",
        "add",
        "mul",
        "div",
        "call",
        "total",
        "ratio"
    );
    let _ = writeln!(
        s,
        "{:<22} {:^35}   {:^35}   {:>6}",
        "", "after CSE", "before CSE", "before/after"
    );
    for f in ops {
        let (a, b) = (f.after, f.before);
        let ratio = if a.total() == 0 {
            "-".to_owned()
        } else {
            format!("{:.1}", b.total() as f64 / a.total() as f64)
        };
        let _ = writeln!(
            s,
            "{:<22} {:>6} {:>6} {:>6} {:>6} {:>7}   {:>6} {:>6} {:>6} {:>6} {:>7}   {:>6}",
            f.name,
            a.adds,
            a.muls,
            a.divs,
            a.calls,
            a.total(),
            b.adds,
            b.muls,
            b.divs,
            b.calls,
            b.total(),
            ratio
        );
    }
    s
}

/// The counts as JSON: `{"robot": .., "functions": [{"name", "after": {..}, "before": {..}}]}`.
pub fn json(robot: &str, ops: &[FunctionOps]) -> serde_json::Value {
    let c = |c: &OpCount| {
        serde_json::json!({
            "add": c.adds, "mul": c.muls, "div": c.divs, "call": c.calls, "total": c.total()
        })
    };
    serde_json::json!({
        "robot": robot,
        "functions": ops.iter().map(|f| serde_json::json!({
            "name": f.name, "after_cse": c(&f.after), "before_cse": c(&f.before)
        })).collect::<Vec<_>>(),
    })
}
