//! Operation counts of the generated functions, after and before common-subexpression
//! elimination.
//!
//! Computed from the derived kinematics with [`pkm_codegen::schedule`], scheduling exactly the
//! outputs that `pkm_codegen::emit::module` schedules for each function (and adding the same
//! hand-emitted per-chain solve cost to the IKM), so the figures equal the generated
//! `OP_COUNTS` const; `cli/tests/ops.rs` checks that for every robot of `pkm::robots`.

use pkm_codegen::expr::{Graph, NodeId};
use pkm_codegen::ikm::ChainSolution;
use pkm_codegen::kin::Kinematics;
use pkm_codegen::schedule::{OpCount, count_scheduled, count_tree, schedule};
use pkm_dsl::ir::Model;

/// The counts of one generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FunctionOps {
    /// Name as in `OP_COUNTS`.
    pub name: &'static str,
    /// Each scheduled operation once (the emitted straight-line code).
    pub after: OpCount,
    /// The outputs expanded as trees (every shared subterm counted once per use).
    pub before: OpCount,
}

impl FunctionOps {
    /// `[adds, muls, divs, calls]` after and before CSE, the layout of `OP_COUNTS`.
    pub fn arrays(&self) -> ([u64; 4], [u64; 4]) {
        let a = |c: &OpCount| [c.adds, c.muls, c.divs, c.calls];
        (a(&self.after), a(&self.before))
    }
}

fn counted(name: &'static str, g: &Graph, outputs: &[NodeId]) -> FunctionOps {
    FunctionOps {
        name,
        after: count_scheduled(g, &schedule(g, outputs)),
        before: count_tree(g, outputs),
    }
}

/// The hand-emitted solve of one chain (square root, atan2 or root formula), as emit.rs
/// counts it.
fn solve_cost(s: &ChainSolution) -> OpCount {
    let (adds, muls, divs, calls) = match s {
        ChainSolution::Revolute { .. } => (4, 7, 0, 2),
        ChainSolution::Quadratic { .. } => (3, 5, 1, 1),
        ChainSolution::Linear { .. } => (1, 0, 1, 0),
    };
    OpCount {
        adds,
        muls,
        divs,
        calls,
    }
}

/// The IKM coefficient nodes in emission order: (a, b, c), (k2, k1, k0) or (k1, k0) per chain.
pub fn ikm_outputs(kin: &Kinematics) -> Vec<NodeId> {
    let mut out = Vec::new();
    for s in &kin.ikm {
        match *s {
            ChainSolution::Revolute { a, b, c, .. } => out.extend([a, b, c]),
            ChainSolution::Quadratic { k2, k1, k0, .. } => out.extend([k2, k1, k0]),
            ChainSolution::Linear { k1, k0 } => out.extend([k1, k0]),
        }
    }
    out
}

/// Counts of `ikm`, `constraints`, `constraint_jacobians`, `rkm`, `sensor_jacobians`, in the
/// order of the generated `OP_COUNTS`.
pub fn op_counts(model: &Model, kin: &Kinematics) -> Vec<FunctionOps> {
    let g = &kin.graph;
    let mut ikm = counted("ikm", g, &ikm_outputs(kin));
    for s in &kin.ikm {
        ikm.after += solve_cost(s);
        ikm.before += solve_cost(s);
    }
    let cons = counted("constraints", g, &kin.constraints);
    let mut jac_outputs = kin.jx.clone();
    jac_outputs.extend(&kin.jq);
    let jac = counted("constraint_jacobians", g, &jac_outputs);
    // Readings are ratio * h, built in a copy of the graph as emit.rs does.
    let mut gk = g.clone();
    let readings: Vec<NodeId> = model
        .sensors
        .iter()
        .zip(&kin.sensors)
        .map(|(s, &h)| {
            let ratio = gk.constant(s.ratio);
            gk.mul(ratio, h)
        })
        .collect();
    let rkm = counted("rkm", &gk, &readings);
    let mut sj_outputs = kin.hx.clone();
    sj_outputs.extend(&kin.hq);
    let sj = counted("sensor_jacobians", g, &sj_outputs);
    vec![ikm, cons, jac, rkm, sj]
}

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
