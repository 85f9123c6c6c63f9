//! The closed-form joint solves as C: a [`closed_form::Backend`] that prints statements, and
//! each chain's solve (plain, and fused with sin q / cos q from the half-angle values) in the
//! order the Rust token backend (`emit::ikm`) writes them, the revolute angles after every
//! solve.

use super::Scalar;
use super::expr::{self, lit};
use crate::graph::expr::{NodeId, Var};
use crate::graph::schedule;
use crate::passes::closed_form::{self, Backend, HalfAngle};
use crate::passes::differentiate::Kinematics;
use crate::passes::ikm::ChainSolution;
use pkm_runtime::__private::RootSide;
use std::convert::Infallible;

/// Prints one chain's solve: statements, and the angle's binding apart when deferred.
struct CBackend {
    scalar: Scalar,
    chain: usize,
    joint: String,
    statements: String,
    deferred: Option<String>,
}

impl Backend for CBackend {
    type Value = String;
    type Error = Infallible;
    fn lit(&mut self, v: f64) -> String {
        lit(v, self.scalar)
    }
    fn neg(&mut self, a: String) -> String {
        format!("(-{a})")
    }
    fn add(&mut self, a: String, b: String) -> String {
        format!("({a} + {b})")
    }
    fn sub(&mut self, a: String, b: String) -> String {
        format!("({a} - {b})")
    }
    fn mul(&mut self, a: String, b: String) -> String {
        format!("({a} * {b})")
    }
    fn div(&mut self, a: String, b: String) -> String {
        format!("({a} / {b})")
    }
    fn bind<const K: usize>(
        &mut self,
        names: [&str; K],
        values: [String; K],
        _: bool,
    ) -> [String; K] {
        let names = names.map(|n| self.name(n));
        for (name, value) in names.iter().zip(values) {
            self.statements
                .push_str(&format!("    const pkm_real {name} = {value};\n"));
        }
        names
    }
    fn sqrt_discriminant(
        &mut self,
        chain: usize,
        plus: String,
        minus: String,
    ) -> Result<String, Infallible> {
        let name = format!("sd_{}", self.chain);
        self.statements.push_str(&format!(
            "    pkm_real {name};\n    if ((st = pkm_sqrt_discriminant({chain}, {plus}, {minus}, &{name}, err)) != PKM_OK) {{\n        return st;\n    }}\n"
        ));
        Ok(name)
    }
    fn revolute_angle(&mut self, y: String, x: String, r: String) -> String {
        format!("pkm_revolute_angle({y}, {x}, {r})")
    }
    fn bind_angle(&mut self, name: &str, y: String, x: String, r: String) -> String {
        let q = self.revolute_angle(y, x, r);
        let statement = format!("    const pkm_real {name} = {q};\n");
        self.deferred
            .as_mut()
            .unwrap_or(&mut self.statements)
            .push_str(&statement);
        name.to_owned()
    }
    fn sign(&mut self, v: String) -> String {
        let (one, minus_one) = (lit(1.0, self.scalar), lit(-1.0, self.scalar));
        format!("({v} > 0 ? {one} : {minus_one})")
    }
}

impl CBackend {
    /// The joint keeps its name; the other values get the chain's number (`n2_1`, `x_1`).
    fn name(&self, n: &str) -> String {
        if n == self.joint {
            n.to_owned()
        } else {
            format!("{}_{}", n.trim_end_matches('_'), self.chain)
        }
    }
}

/// The solve statements of every chain: plain, and fused (which also declares `sq_k`, `cq_k`).
pub struct Solves {
    /// For the IKM.
    pub plain: String,
    /// For the functions that continue with the fused Jacobians.
    pub fused: String,
    /// `q_1`, ..., `q_N`.
    pub joints: Vec<String>,
}

/// One chain's solve: its statements, its deferred angle, its half-angle names.
fn solve_chain(
    scalar: Scalar,
    chain: usize,
    solution: &ChainSolution,
    coefficients: &[String],
    defer_angle: bool,
) -> (String, String, Option<HalfAngle<String>>) {
    let q = format!("q_{chain}");
    let mut backend = CBackend {
        scalar,
        chain,
        joint: q.clone(),
        statements: String::new(),
        deferred: defer_angle.then(String::new),
    };
    let mut next = coefficients.iter().cloned();
    let mut coefficient = || next.next().unwrap_or_else(|| lit(0.0, scalar));
    let Ok(solved) = closed_form::solve(&mut backend, chain, solution, &mut coefficient, &q);
    (
        backend.statements,
        backend.deferred.unwrap_or_default(),
        solved.half_angle,
    )
}

/// Every chain's solve from the IKM program's outputs (the coefficients, in order).
pub fn solves(
    kin: &Kinematics,
    coefficients: &[String],
    leaf: &dyn Fn(Var) -> String,
    scalar: Scalar,
) -> Solves {
    let mut coefficients = coefficients.iter();
    let mut out = Solves {
        plain: String::new(),
        fused: String::new(),
        joints: Vec::new(),
    };
    let mut angles = String::new();
    for (k, solution) in kin.ikm.iter().enumerate() {
        let chain = k + 1;
        let q = format!("q_{chain}");
        if let Some(text) = numeric_solve(kin, leaf, scalar, k) {
            out.plain.push_str(&text);
            out.fused.push_str(&text);
            out.joints.push(q);
            continue;
        }
        let mine: Vec<String> = solution
            .coefficients()
            .iter()
            .map(|_| {
                coefficients
                    .next()
                    .cloned()
                    .unwrap_or_else(|| lit(0.0, scalar))
            })
            .collect();
        let selected = matches!(solution.branch(), Some((_, Some(_))));
        let (statements, angle, half_angle) =
            solve_chain(scalar, chain, solution, &mine, !selected);
        angles.push_str(&angle);
        let (plain, fused) = match solution.branch() {
            Some((first, Some(condition))) => {
                let other = solution.with_branch(ChainSolution::other_root(first), None);
                let (second, _, _) = solve_chain(scalar, chain, &other, &mine, false);
                let selection = Selection {
                    kin,
                    leaf,
                    scalar,
                    chain,
                    condition,
                };
                let carried: Vec<String> = match &half_angle {
                    Some(HalfAngle { y, x, r }) => vec![q.clone(), r.clone(), y.clone(), x.clone()],
                    None => vec![q.clone()],
                };
                (
                    selection.text(&statements, &second, std::slice::from_ref(&q)),
                    selection.text(&statements, &second, &carried),
                )
            }
            _ => (statements.clone(), statements),
        };
        out.plain.push_str(&plain);
        out.fused.push_str(&fused);
        if let Some(HalfAngle { y, x, r }) = half_angle {
            // x^2 + y^2 = r^2, so (sin q, cos q) = (y, x) / r; the solve refused an r below
            // the normal range. The other branch is never taken (as in the Rust).
            let one = lit(1.0, scalar);
            out.fused.push_str(&format!(
                "    pkm_real sq_{chain}, cq_{chain};\n    if ({r} > 0) {{\n        const pkm_real inv = {one} / {r};\n        sq_{chain} = {y} * inv;\n        cq_{chain} = {x} * inv;\n    }} else {{\n        const pkm_real angle = pkm_revolute_angle({y}, {x}, {r});\n        sq_{chain} = PKM_SIN(angle);\n        cq_{chain} = PKM_COS(angle);\n    }}\n    (void)sq_{chain};\n    (void)cq_{chain};\n"
            ));
        }
        out.joints.push(q);
    }
    out.plain.push_str(&angles);
    out.fused.push_str(&angles);
    out
}

/// A chain without a closed form (`None` for the others): the runtime's root search
/// (`pkm_root_begin` / `pkm_root_step`, as `pkm::__private::RootSearch`) driven by the
/// residual and its slope printed inline, joint `rs_k.q`.
fn numeric_solve(
    kin: &Kinematics,
    leaf: &dyn Fn(Var) -> String,
    scalar: Scalar,
    k: usize,
) -> Option<String> {
    let solve = kin.ikm.get(k)?.numeric()?;
    let chain = k + 1;
    let search = format!("rs_{chain}");
    let leaf = |v: Var| match v {
        Var::Joint(j) if usize::from(j) == k => format!("{search}.q"),
        v => leaf(v),
    };
    let graph = &kin.graph;
    let program = schedule::schedule(graph, &solve.outputs);
    let printed = expr::program(graph, &program, &leaf, scalar);
    let (f, df) = (printed.outputs.first()?, printed.outputs.get(1)?);
    let (lo, hi) = solve.range;
    let highest = solve.side == RootSide::Highest;
    let body: String = printed
        .statements
        .lines()
        .map(|l| format!("        {l}\n"))
        .collect();
    Some(format!(
        "    /* chain {chain}: no closed form, the root of its closure in the joint's range, numerically. */\n    pkm_real q_{chain};\n    {{\n        pkm_root_search {search};\n        if (!pkm_root_begin(&{search}, {chain}, {}, {}, {highest})) {{\n            return pkm_non_finite(err, \"joint range\");\n        }}\n        for (;;) {{\n{body}            if (pkm_root_step(&{search}, {f}, {df})) {{\n                break;\n            }}\n        }}\n        if ((st = pkm_root_result(&{search}, &q_{chain}, err)) != PKM_OK) {{\n            return st;\n        }}\n    }}\n",
        lit(lo, scalar),
        lit(hi, scalar),
    ))
}

/// A `branch where` chain whose root is selected at run time.
struct Selection<'a> {
    kin: &'a Kinematics,
    leaf: &'a dyn Fn(Var) -> String,
    scalar: Scalar,
    chain: usize,
    condition: NodeId,
}

impl Selection<'_> {
    /// Statements setting `holds` to whether the condition holds at `q_k`.
    fn holds(&self) -> String {
        let (k, chain) = (self.chain - 1, self.chain);
        let leaf = |v: Var| match v {
            Var::Joint(j) if usize::from(j) == k => format!("q_{chain}"),
            v => (self.leaf)(v),
        };
        let graph = &self.kin.graph;
        let program = schedule::schedule(graph, &[self.condition]);
        let printed = expr::program(graph, &program, &leaf, self.scalar);
        let value = printed
            .outputs
            .first()
            .cloned()
            .unwrap_or_else(|| "0".into());
        format!(
            "    {{\n{}    holds_{chain} = {value} > 0;\n    }}\n",
            printed.statements
        )
    }

    /// The first root; unless the condition holds there, the other root, and the typed error
    /// when it holds at neither. `carried` (the joint, then the half-angle values of the fused
    /// functions) are declared after the blocks under their usual names.
    fn text(&self, first: &str, second: &str, carried: &[String]) -> String {
        let chain = self.chain;
        let holds = self.holds();
        let declare: String = carried
            .iter()
            .map(|c| format!("    pkm_real sel_{c} = 0;\n"))
            .collect();
        let keep: String = carried
            .iter()
            .map(|c| format!("    sel_{c} = {c};\n"))
            .collect();
        let bind: String = carried
            .iter()
            .map(|c| format!("    const pkm_real {c} = sel_{c};\n"))
            .collect();
        let indent = |s: &str| -> String { s.lines().map(|l| format!("    {l}\n")).collect() };
        let block = format!(
            "{{\n{first}{holds}    if (holds_{chain}) {{\n{}    }}\n}}\n",
            indent(&keep)
        );
        let other = format!(
            "if (!holds_{chain}) {{\n{second}{holds}    if (!holds_{chain}) {{\n        return pkm_branch_condition(err, {chain});\n    }}\n{keep}}}\n"
        );
        format!(
            "{declare}    bool holds_{chain} = false;\n{}{}{bind}",
            indent(&block),
            indent(&other)
        )
    }
}
