//! The robot's functions: each one planned program printed by [`super::expr`], with the
//! checks and the runtime calls the Rust module and `pkm`'s defaults wrap around it, in the
//! same order, so that the statuses are the Rust errors.

use super::body::{CFunction, STATUS, array, block, check, copy, leaf, print, try_call};
use super::expr::lit;
use super::solve::{self, Solves};
use super::tables::{c_string, double};
use super::{Context, ops};
use super::{closed_fkm, dynamics, implicit};
use crate::graph::expr::Var;
use crate::passes::ikm::ChainSolution;
use crate::passes::plan::Function;

/// The leaves of the fused graphs: sin q_k and cos q_k of a revolute chain are the solve's
/// `sq_k`, `cq_k`.
fn fused_leaf(ctx: &Context<'_>) -> impl Fn(Var) -> String + use<> {
    let plain = leaf(ctx);
    let n = ctx.kin.n;
    move |v: Var| match v {
        Var::Joint(i) if usize::from(i) >= n => {
            let i = usize::from(i);
            if i < 2 * n {
                format!("sq_{}", i - n + 1)
            } else {
                format!("cq_{}", i - 2 * n + 1)
            }
        }
        v => plain(v),
    }
}

/// The parts of every function that starts with the IKM.
struct IkmParts {
    inputs_and_coefficients: String,
    solves: Solves,
    joints_checked: String,
}

fn ikm_parts(ctx: &Context<'_>) -> IkmParts {
    let leaf = leaf(ctx);
    let ikm = print(ctx, Function::Ikm, &leaf);
    let solves = solve::solves(ctx.kin, &ikm.outputs, &leaf, ctx.scalar());
    let mut inputs = check("pose", "x", ctx.kin.n);
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            inputs.push_str(&try_call(&format!(
                "pkm_check_pose_range({}, x[{k}], {}, {}, err)",
                c_string(&v.name),
                double(lo),
                double(hi)
            )));
        }
    }
    inputs.push_str(
        "    if (!pkm_params_finite(p)) {\n        return pkm_non_finite(err, \"params\");\n    }\n",
    );
    inputs.push_str(&implicit::checked_prelude(ctx));
    inputs.push_str(&ikm.statements);
    let mut joints = array("q", &solves.joints);
    joints.push_str(&check("result", "q", ctx.kin.n));
    for (k, c) in ctx.model.chains.iter().enumerate() {
        if let Some((lo, hi)) = c.limits {
            joints.push_str(&try_call(&format!(
                "pkm_check_joint_range({}, q[{k}], {}, {}, err)",
                k + 1,
                double(lo),
                double(hi)
            )));
        }
    }
    IkmParts {
        inputs_and_coefficients: inputs,
        solves,
        joints_checked: joints,
    }
}

/// The `(void)` casts that keep unused arguments quiet under `-Wextra`.
fn unused(names: &[&str]) -> String {
    names.iter().map(|n| format!("    (void){n};\n")).collect()
}

fn ikm(ctx: &Context<'_>) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let parts = ikm_parts(ctx);
    let body = format!(
        "{STATUS}{}{}{}{}    return PKM_OK;\n",
        parts.inputs_and_coefficients,
        parts.solves.plain,
        parts.joints_checked,
        copy("q_out", "q", n)
    );
    CFunction {
        doc: vec![
            format!(
                "Inverse kinematics q = IKM(x) {}: x ({n}, SI), q_out ({n}, rad or m).",
                if ctx.kin.ikm.iter().any(ChainSolution::is_numeric) {
                    "by closed forms and numeric solves"
                } else {
                    "in closed form"
                }
            ),
            "Each revolute chain solves a cos q + b sin q = c, each prismatic chain its quadratic".to_owned(),
            "with the model's declared root (pkm's ikm).".to_owned(),
            "Statuses: UNREACHABLE (chain, discriminant), OUT_OF_RANGE (variable, value),".to_owned(),
            "NON_FINITE (\"pose\", \"params\", \"result\", \"discriminant\"), UNDERFLOW, BRANCH_CONDITION.".to_owned(),
        ]
        .into_iter()
        .chain(crate::passes::ikm::numeric_chains_doc(&ctx.kin.ikm).map_or_else(Vec::new, |d| wrap(&d, 90)))
        .chain([ops(ctx, Function::Ikm)])
        .collect(),
        signature: format!(
            "{p}_status {p}_ikm(const {p}_params *p, const {p}_real x[{n}], {p}_real q_out[{n}], {p}_error *err)"
        ),
        body,
    }
}

fn ikm_constraint_jacobians(ctx: &Context<'_>) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let parts = ikm_parts(ctx);
    let fused_leaf = fused_leaf(ctx);
    let fused = print(ctx, Function::IkmConstraintJacobians, &fused_leaf);
    let nn = n * n;
    let mut body = format!(
        "{STATUS}{}{}{}{}",
        parts.inputs_and_coefficients, parts.solves.fused, parts.joints_checked, fused.statements
    );
    body.push_str(&array("jxv", fused.outputs.get(..nn).unwrap_or_default()));
    body.push_str(&array("jqv", fused.outputs.get(nn..).unwrap_or_default()));
    body.push_str(&check("jacobian", "jxv", nn));
    body.push_str(&check("jacobian", "jqv", nn));
    body.push_str(&copy("q_out", "q", n));
    body.push_str(&copy("jx", "jxv", nn));
    body.push_str(&copy("jq", "jqv", nn));
    body.push_str("    return PKM_OK;\n");
    CFunction {
        doc: vec![
            format!("The IKM and the constraint Jacobians at (x, IKM(x)) in one function: q_out ({n}),"),
            format!("jx = df/dx and jq = -df/dq ({n} x {n} each, row-major); sin q and cos q of each revolute"),
            "chain come from its closed-form solve. Statuses: those of the IKM, NON_FINITE (\"jacobian\").".to_owned(),
            format!("Op count after the IKM's: {} (before common-subexpression elimination: {}).",
                ctx.plan.get(Function::IkmConstraintJacobians).ops.after,
                ctx.plan.get(Function::IkmConstraintJacobians).ops.before),
        ],
        signature: format!(
            "{p}_status {p}_ikm_constraint_jacobians(const {p}_params *p, const {p}_real x[{n}], {p}_real q_out[{n}], {p}_real jx[{nn}], {p}_real jq[{nn}], {p}_error *err)"
        ),
        body,
    }
}

/// A function of (x, q) without checks (always `OK`): `outputs` are the output arrays and
/// their lengths, filled from the program's outputs in order.
fn plain_fn(
    ctx: &Context<'_>,
    function: Function,
    name: &str,
    outputs: &[(&str, usize)],
    doc: Vec<String>,
) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let leaf = leaf(ctx);
    let program = print(ctx, function, &leaf);
    let mut body = unused(&["p", "x", "q"]);
    body.push_str(&program.statements);
    let mut at = 0;
    let mut args = String::new();
    for (out, len) in outputs {
        for k in 0..*len {
            let v = program
                .outputs
                .get(at + k)
                .cloned()
                .unwrap_or_else(|| lit(0.0, ctx.scalar()));
            body.push_str(&format!("    {out}[{k}] = {v};\n"));
        }
        at += len;
        args.push_str(&format!(", {p}_real {out}[{len}]"));
    }
    body.push_str("    return PKM_OK;\n");
    let mut doc = doc;
    doc.push("Always OK (no check, as the Rust function).".to_owned());
    doc.push(ops(ctx, function));
    CFunction {
        doc,
        signature: format!(
            "{p}_status {p}_{name}(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}]{args})"
        ),
        body,
    }
}

fn param_jacobians(ctx: &Context<'_>) -> CFunction {
    let (p, n, r, s) = (ctx.prefix(), ctx.kin.n, ctx.kin.r, ctx.model.param_slots);
    let leaf = leaf(ctx);
    let program = print(ctx, Function::ParamJacobians, &leaf);
    let mut body = unused(&["p", "x", "q"]);
    body.push_str(&check("pose", "x", n));
    body.push_str(&check("joints", "q", n));
    body.push_str(&program.statements);
    body.push_str(&array(
        "fp",
        program.outputs.get(..n * s).unwrap_or_default(),
    ));
    body.push_str(&array(
        "hp",
        program.outputs.get(n * s..).unwrap_or_default(),
    ));
    body.push_str(&check("result", "fp", n * s));
    let mut sig_h = String::new();
    if r > 0 {
        body.push_str(&check("result", "hp", r * s));
        body.push_str(&copy("dh_dp", "hp", r * s));
        sig_h = format!(", {p}_real dh_dp[{}]", r * s);
    }
    body.push_str(&copy("df_dp", "fp", n * s));
    body.push_str("    return PKM_OK;\n");
    CFunction {
        doc: vec![
            format!("Parameter Jacobians at (x, q): df_dp = df/dp ({n} x {s}) and dh_dp = dh/dp ({r} x {s}),"),
            format!("row-major, the columns the parameter slots in {p}_param_names order, h the measured"),
            "quantities (reading / ratio). Statuses: NON_FINITE (\"pose\", \"joints\", \"result\").".to_owned(),
            ops(ctx, Function::ParamJacobians),
        ],
        signature: format!(
            "{p}_status {p}_param_jacobians(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}], {p}_real df_dp[{}]{sig_h}, {p}_error *err)",
            n * s
        ),
        body,
    }
}

/// The input checks of `jacobians` and `tej` (ParallelRobot's check_inputs).
fn check_inputs(n: usize) -> String {
    format!("{}{}", check("pose", "x", n), check("joints", "q", n))
}

fn jacobians(ctx: &Context<'_>) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let nn = n * n;
    let body = format!(
        "{STATUS}    pkm_real jxv[{nn}], jqv[{nn}], jv[{nn}];\n{}    {p}_constraint_jacobians(p, x, q, jxv, jqv);\n{}{}{}{}    return PKM_OK;\n",
        check_inputs(n),
        try_call("pkm_solve_jacobian(jxv, jqv, jv, err)"),
        copy("jx", "jxv", nn),
        copy("jq", "jqv", nn),
        copy("j", "jv", nn),
    );
    CFunction {
        doc: vec![
            format!(
                "Velocity Jacobians at (x, q): jx, jq (as {p}_constraint_jacobians) and j = jx^-1 jq"
            ),
            format!(
                "(each {n} x {n}, row-major; xdot = j qdot), by the row-equilibrated pivoted elimination."
            ),
            "Statuses: SINGULAR (condition) past 1 / sqrt(eps), NON_FINITE (\"pose\", \"joints\","
                .to_owned(),
            "\"jacobian\", \"result\").".to_owned(),
            ops(ctx, Function::ConstraintJacobians),
        ],
        signature: format!(
            "{p}_status {p}_jacobians(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}], {p}_real jx[{nn}], {p}_real jq[{nn}], {p}_real j[{nn}], {p}_error *err)"
        ),
        body,
    }
}

fn inverse_jacobian(ctx: &Context<'_>) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let nn = n * n;
    let body = format!(
        "{STATUS}    pkm_real jxv[{nn}], jqv[{nn}], jv[{nn}];\n{}    {p}_constraint_jacobians(p, x, q, jxv, jqv);\n{}{}    return PKM_OK;\n",
        check_inputs(n),
        try_call("pkm_solve_jacobian(jqv, jxv, jv, err)"),
        copy("jinv", "jv", nn),
    );
    CFunction {
        doc: vec![
            format!(
                "The inverse velocity Jacobian jinv = jq^-1 jx ({n} x {n}, row-major; qdot = jinv xdot), as"
            ),
            "the controllers compute the desired joint rates. Statuses: as _jacobians.".to_owned(),
        ],
        signature: format!(
            "{p}_status {p}_inverse_jacobian(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}], {p}_real jinv[{nn}], {p}_error *err)"
        ),
        body,
    }
}

fn tej(ctx: &Context<'_>) -> CFunction {
    let (p, n, r) = (ctx.prefix(), ctx.kin.n, ctx.kin.r);
    let nn = n * n;
    let mut body = format!("{STATUS}{}", check_inputs(n));
    let sig_sensor = if r > 0 {
        format!(", {p}_real sensor[{}]", n * r)
    } else {
        String::new()
    };
    if r == 0 {
        body.push_str(&unused(&["p"]));
        for i in 0..n {
            for j in 0..n {
                body.push_str(&format!(
                    "    motor[{}] = {};\n",
                    i * n + j,
                    lit(if i == j { 1.0 } else { 0.0 }, ctx.scalar())
                ));
            }
        }
    } else {
        body.push_str(&format!(
            "    pkm_real jxv[{nn}], jqv[{nn}], jv[{nn}], hx[{rn}], hq[{rn}], h[{rn}], mo[{nn}], se[{nr}];\n    {p}_constraint_jacobians(p, x, q, jxv, jqv);\n{}    {p}_sensor_jacobians(p, x, q, hx, hq);\n{}{}{}{}",
            try_call("pkm_solve_jacobian(jxv, jqv, jv, err)"),
            try_call("pkm_total_sensor_jacobian(hx, hq, jv, h, err)"),
            try_call("pkm_tej_weighted(h, pkm_weights, mo, se, err)"),
            copy("motor", "mo", nn),
            copy("sensor", "se", n * r),
            rn = r * n,
            nr = n * r,
        ));
    }
    body.push_str("    return PKM_OK;\n");
    CFunction {
        doc: vec![
            format!("The TEJ M+ = (M^T W M)^-1 M^T W at (x, q), M = [I; H], H = dh/dx J + dh/dq, as blocks:"),
            format!("motor ({n} x {n}) and sensor ({n} x {r}), row-major; e = motor eq + sensor er (er in"),
            "reading / ratio units). One sensor: the rank-one closed form; more: a Cholesky solve.".to_owned(),
            "Statuses: those of _jacobians, NON_FINITE (\"sensor jacobian\", \"result\"), SINGULAR.".to_owned(),
        ],
        signature: format!(
            "{p}_status {p}_tej(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}], {p}_real motor[{nn}]{sig_sensor}, {p}_error *err)"
        ),
        body,
    }
}

/// `[jx, diag jq, hx, hq]` program outputs as the arrays `jxv`, `jqv` (full, diagonal) `hx`, `hq`.
fn step_arrays(outputs: &[String], n: usize, r: usize) -> String {
    let part = |from: usize, len: usize| outputs.get(from..from + len).unwrap_or_default().to_vec();
    // J_q is diagonal in the fused step (each chain's closure involves its own joint only).
    format!(
        "{}{}{}{}",
        array("jxv", &part(0, n * n)),
        array("jqd", &part(n * n, n)),
        array("hx", &part(n * n + n, r * n)),
        array("hq", &part(n * n + n + r * n, r * n)),
    )
}

fn tej_error(ctx: &Context<'_>) -> CFunction {
    let (p, n, r) = (ctx.prefix(), ctx.kin.n, ctx.kin.r);
    let mut body = String::from(STATUS);
    let sig_er = if r > 0 {
        format!(", const {p}_real er[{r}]")
    } else {
        String::new()
    };
    let mut doc = vec![
        format!(
            "e = M+(x, q) [eq; er] ({n}): eq the {n} motor errors, er the {r} sensor errors (reading /"
        ),
        "ratio units); the same value and statuses as _tej then its application.".to_owned(),
    ];
    if ctx.fused_step() {
        let leaf = leaf(ctx);
        let program = print(ctx, Function::TejJacobians, &leaf);
        body.push_str(&check_inputs(n));
        body.push_str(&program.statements);
        body.push_str(&step_arrays(&program.outputs, n, r));
        body.push_str(&format!("    pkm_real ev[{n}];\n"));
        body.push_str(&try_call(
            "pkm_tej_error(jxv, jqd, hx, hq, eq, er, ev, err)",
        ));
        body.push_str(&copy("e", "ev", n));
        doc.push(format!(
            "The Jacobians in one program; {}",
            ops(ctx, Function::TejJacobians)
        ));
    } else if r == 0 {
        body.push_str(&check_inputs(n));
        body.push_str(&unused(&["p"]));
        body.push_str(&copy("e", "eq", n));
    } else {
        body.push_str(&format!(
            "    pkm_real mo[{}], se[{}], ev[{n}];\n{}    pkm_apply_tej(mo, se, eq, er, ev);\n{}",
            n * n,
            n * r,
            try_call(&format!("{p}_tej(p, x, q, mo, se, err)")),
            copy("e", "ev", n)
        ));
    }
    body.push_str("    return PKM_OK;\n");
    CFunction {
        doc,
        signature: format!(
            "{p}_status {p}_tej_error(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}], const {p}_real eq[{n}]{sig_er}, {p}_real e[{n}], {p}_error *err)"
        ),
        body,
    }
}

fn control_step(ctx: &Context<'_>) -> CFunction {
    let (p, n, r) = (ctx.prefix(), ctx.kin.n, ctx.kin.r);
    let nn = n * n;
    let mut body = String::from(STATUS);
    let (sig_rm, sig_ro) = if r > 0 {
        (
            format!(", const {p}_real r_meas[{r}]"),
            format!(", {p}_real r_out[{r}]"),
        )
    } else {
        (String::new(), String::new())
    };
    let eq = format!(
        "    pkm_real eq[{n}], er[{r1}], ev[{n}];\n    (void)er;\n{}",
        (0..n)
            .map(|i| format!("    eq[{i}] = q[{i}] - q_meas[{i}];\n"))
            .collect::<String>(),
        r1 = r.max(1)
    );
    let er: String = (0..r)
        .map(|k| format!("    er[{k}] = (rv[{k}] - r_meas[{k}]) / pkm_ratios[{k}];\n"))
        .collect();
    let mut ops_line = String::new();
    if ctx.fused_step() {
        let parts = ikm_parts(ctx);
        let step_leaf = fused_leaf(ctx);
        let step = print(ctx, Function::ControlStep, &step_leaf);
        body.push_str(&parts.inputs_and_coefficients);
        body.push_str(&parts.solves.fused);
        body.push_str(&parts.joints_checked);
        body.push_str(&step.statements);
        let readings = step.outputs.get(nn + n..nn + n + r).unwrap_or_default();
        let jacobians: Vec<String> = step
            .outputs
            .iter()
            .enumerate()
            .filter(|(k, _)| !(nn + n..nn + n + r).contains(k))
            .map(|(_, t)| t.clone())
            .collect();
        body.push_str(&array("rv", readings));
        body.push_str(&step_arrays(&jacobians, n, r));
        body.push_str(&eq);
        body.push_str(&er);
        body.push_str(&try_call(
            "pkm_tej_error(jxv, jqd, hx, hq, eq, er, ev, err)",
        ));
        ops_line = format!(
            "The IKM, the Jacobians and the readings in one program; op count after the IKM: {} (before common-subexpression elimination: {}).",
            ctx.plan.get(Function::ControlStep).ops.after,
            ctx.plan.get(Function::ControlStep).ops.before
        );
    } else {
        body.push_str(&format!(
            "    pkm_real q[{n}], jxv[{nn}], jqv[{nn}], jv[{nn}];\n{}{}{}",
            try_call(&format!(
                "{p}_ikm_constraint_jacobians(p, x, q, jxv, jqv, err)"
            )),
            check_inputs(n),
            try_call("pkm_solve_jacobian(jxv, jqv, jv, err)"),
        ));
        body.push_str(&eq);
        if r == 0 {
            body.push_str(&copy("ev", "eq", n));
        } else {
            body.push_str(&format!(
                "    pkm_real hx[{rn}], hq[{rn}], h[{rn}], mo[{nn}], se[{rn}], rv[{r}];\n    {p}_sensor_jacobians(p, x, q, hx, hq);\n{}{}    {p}_rkm(p, x, q, rv);\n{er}    pkm_apply_tej(mo, se, eq, er, ev);\n",
                try_call("pkm_total_sensor_jacobian(hx, hq, jv, h, err)"),
                try_call("pkm_tej_weighted(h, pkm_weights, mo, se, err)"),
                rn = r * n
            ));
        }
    }
    body.push_str(&copy("q_out", "q", n));
    if r > 0 {
        body.push_str(&copy("r_out", "rv", r));
    }
    body.push_str(&copy("e_out", "ev", n));
    body.push_str("    return PKM_OK;\n");
    let mut doc = vec![
        format!(
            "One redundant-sensor control step at the set-point x: q_out = IKM(x) ({n}), r_out ="
        ),
        format!(
            "RKM(x, q) ({r}) and e_out = M+(x, q) [q - q_meas; (r - r_meas) / ratio] ({n}), the joint"
        ),
        "error the PID acts on. Statuses: those of _ikm, then of _tej.".to_owned(),
    ];
    if !ops_line.is_empty() {
        doc.push(ops_line);
    }
    CFunction {
        doc,
        signature: format!(
            "{p}_status {p}_control_step(const {p}_params *p, const {p}_real x[{n}], const {p}_real q_meas[{n}]{sig_rm}, {p}_real q_out[{n}]{sig_ro}, {p}_real e_out[{n}], {p}_error *err)"
        ),
        body,
    }
}

fn fkm(ctx: &Context<'_>) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let nn = n * n;
    let mut ranges = String::new();
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            // A pose on a bound converges a rounding error off it (the Rust snap_to_ranges).
            let (l, h) = (double(lo), double(hi));
            ranges.push_str(&format!(
                "        {{\n            const double v = (double)x[{k}], tol = (double)c->step_tolerance;\n            if (v < {l} && {l} - v <= tol * (1.0 + fabs({l}))) {{\n                x[{k}] = (pkm_real){l};\n            }} else if (v > {h} && v - {h} <= tol * (1.0 + fabs({h}))) {{\n                x[{k}] = (pkm_real){h};\n            }}\n        }}\n"
            ));
        }
    }
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            ranges.push_str(&format!(
                "        {{\n            const double v = (double)x[{k}];\n            if (!(v >= {} && v <= {})) {{\n                pkm_status s = pkm_fail(err, PKM_OTHER_ASSEMBLY_MODE);\n                if (err != NULL) {{\n                    err->iterations = k;\n                    err->outside_variable = {};\n                    err->outside_value = v;\n                    err->joint_mismatch = INFINITY;\n                }}\n                return s;\n            }}\n        }}\n",
                double(lo), double(hi), c_string(&v.name)
            ));
        }
    }
    // f and J_x at each iterate in one program (Function::ConstraintsAndJacobian), printed once.
    let newton = block(
        &print(ctx, Function::ConstraintsAndJacobian, &leaf(ctx)),
        &[("f", n), ("jx", nn)],
    )
    .lines()
    .map(|l| format!("    {l}\n"))
    .collect::<String>();
    let body = format!(
        "{STATUS}    {p}_fkm_config defaults = {p}_fkm_config_default();\n    const {p}_fkm_config *c = config != NULL ? config : &defaults;\n    pkm_real x[{n}], f[{n}], jx[{nn}], dx[{n}];\n    size_t i, k;\n{}{}\
         {}    for (k = 0; k <= c->max_iterations; ++k) {{\n        pkm_real residual;\n        if (k > 0) {{\n            /* The certified LU first; the exact solve decides whatever it does not. */\n            if (!pkm_certified_solve(jx, f, dx) && (st = pkm_solve_checked(jx, f, 1, dx, err)) != PKM_OK) {{\n                return st;\n            }}\n            pkm_limit_step(dx, c->max_step);\n            for (i = 0; i < {n}; ++i) {{\n                x[i] -= dx[i];\n            }}\n        }}\n{newton}        if (k == 0) {{\n    {}            continue;\n        }}\n        if (!pkm_all_finite(x, {n}) || !pkm_all_finite(f, {n})) {{\n            return pkm_non_finite(err, \"result\");\n        }}\n        residual = pkm_amax(f, {n});\n        if (pkm_amax(dx, {n}) <= c->step_tolerance * ((pkm_real)1 + pkm_amax(x, {n})) && residual <= c->residual_tolerance) {{\n            pkm_real qx[{n}], d[{n}];\n            double mismatch;\n{ranges}            if ({p}_ikm(p, x, qx, NULL) == PKM_OK) {{\n                for (i = 0; i < {n}; ++i) {{\n                    d[i] = qx[i] - q[i];\n                }}\n                if (pkm_amax(d, {n}) <= c->branch_tolerance) {{\n{}                    if (iterations != NULL) {{\n                        *iterations = k;\n                    }}\n                    if (residual_out != NULL) {{\n                        *residual_out = residual;\n                    }}\n                    return PKM_OK;\n                }}\n                mismatch = (double)pkm_amax(d, {n});\n            }} else {{\n                mismatch = INFINITY;\n            }}\n            st = pkm_fail(err, PKM_OTHER_ASSEMBLY_MODE);\n            if (err != NULL) {{\n                err->iterations = k;\n                err->joint_mismatch = mismatch;\n            }}\n            return st;\n        }}\n    }}\n    st = pkm_fail(err, PKM_NOT_CONVERGED);\n    if (err != NULL) {{\n        err->iterations = c->max_iterations;\n        err->residual = (double)pkm_amax(f, {n});\n    }}\n    return st;\n",
        check("joints", "q", n),
        check("pose", "start", n),
        copy("x", "start", n),
        check("result", "f", n).replace("\n    ", "\n        "),
        copy("                    x_out", "x", n)
            .replace("                        x_out", "                    x_out"),
    );
    CFunction {
        doc: vec![
            format!("Forward kinematics by Newton's method on f(x, q) = 0 from `start` ({n}, SI): x_out ({n}),"),
            "*iterations and *residual_out = |f|_inf (NULL accepted), with pkm::fkm::fkm's stopping rules".to_owned(),
            format!("(config NULL: {p}_fkm_config_default()) and its assembly-mode check: the pose must lie"),
            "in the declared ranges (a coordinate a rounding error past a bound put on it) and give back".to_owned(),
            "q through the IKM.".to_owned(),
            "Statuses: NON_FINITE (\"joints\", \"pose\", \"result\", \"jacobian\"), SINGULAR, NOT_CONVERGED".to_owned(),
            "(iterations, residual), OTHER_ASSEMBLY_MODE (iterations, outside_variable, outside_value,".to_owned(),
            "joint_mismatch).".to_owned(),
        ],
        signature: format!(
            "{p}_status {p}_fkm(const {p}_params *p, const {p}_real q[{n}], const {p}_real start[{n}], const {p}_fkm_config *config, {p}_real x_out[{n}], size_t *iterations, {p}_real *residual_out, {p}_error *err)"
        ),
        body,
    }
}

/// Every public function, in header order.
fn functions(ctx: &Context<'_>) -> Vec<CFunction> {
    let (n, r) = (ctx.kin.n, ctx.kin.r);
    let nn = n * n;
    let mut out = vec![ikm(ctx)];
    out.push(plain_fn(
        ctx,
        Function::Constraints,
        "constraints",
        &[("f", n)],
        vec![format!("Closure residuals f(x, q) ({n}), zero on a consistent configuration (m^2 for |A - B|^2 - L^2).")],
    ));
    out.push(plain_fn(
        ctx,
        Function::ConstraintJacobians,
        "constraint_jacobians",
        &[("jx", nn), ("jq", nn)],
        vec![format!("Constraint Jacobians jx = df/dx and jq = -df/dq ({n} x {n} each, row-major): jx xdot = jq qdot.")],
    ));
    out.push(jacobians(ctx));
    out.push(inverse_jacobian(ctx));
    out.push(ikm_constraint_jacobians(ctx));
    if r > 0 {
        out.push(plain_fn(
            ctx,
            Function::Rkm,
            "rkm",
            &[("r", r)],
            vec![format!("Redundant kinematic model: the {r} sensor readings r = ratio h(x, q) (reading units).")],
        ));
        out.push(plain_fn(
            ctx,
            Function::SensorJacobians,
            "sensor_jacobians",
            &[("hx", r * n), ("hq", r * n)],
            vec![format!("Sensor Jacobians hx = dh/dx and hq = dh/dq of the measured quantities h ({r} x {n} each, row-major).")],
        ));
    }
    if ctx.model.param_slots > 0 {
        out.push(param_jacobians(ctx));
    }
    out.push(tej(ctx));
    out.push(tej_error(ctx));
    out.push(control_step(ctx));
    // The closed form from the joints alone (a measured coordinate needs the readings).
    if ctx
        .kin
        .spheres
        .as_ref()
        .is_some_and(|s| s.measured.is_empty())
    {
        out.push(closed_fkm::roots(ctx));
        out.push(closed_fkm::fkm(ctx, fkm(ctx).signature));
    } else {
        out.push(fkm(ctx));
    }
    out.extend(closed_fkm::measured(ctx));
    if ctx.plan.has_dynamics {
        out.push(dynamics::mass_matrix(ctx));
        out.push(dynamics::inverse_dynamics(ctx));
    }
    out.extend(implicit::dependent_coordinates(ctx));
    out
}

/// The prototypes with their comments.
pub fn prototypes(ctx: &Context<'_>) -> String {
    let mut s = String::new();
    for f in functions(ctx) {
        s.push_str("/*\n");
        for l in &f.doc {
            s.push_str(&format!(" * {l}\n"));
        }
        s.push_str(" */\n");
        s.push_str(&f.signature);
        s.push_str(";\n\n");
    }
    s
}

/// The definitions: the FKM defaults, then every function.
pub fn definitions(ctx: &Context<'_>) -> String {
    let p = ctx.prefix();
    let scalar = ctx.scalar();
    let mut s = String::new();
    let floor = |v: f64, k: f64| {
        format!(
            "pkm_floor({}, PKM_EPS * {})",
            lit(v, scalar),
            lit(k, scalar)
        )
    };
    s.push_str(&format!(
        "static pkm_real pkm_floor(pkm_real v, pkm_real e) {{\n    return v > e ? v : e;\n}}\n\n\
         {p}_fkm_config {p}_fkm_config_default(void) {{\n    {p}_fkm_config c;\n    c.max_iterations = 50;\n    c.step_tolerance = {};\n    c.residual_tolerance = {};\n    c.max_step = {};\n    c.branch_tolerance = {};\n    return c;\n}}\n\n",
        floor(1e-12, 100.0),
        floor(1e-14, 100.0),
        lit(0.1, scalar),
        floor(1e-6, 1e3)
    ));
    for f in functions(ctx) {
        s.push_str(&f.signature);
        s.push_str(" {\n");
        s.push_str(&f.body);
        s.push_str("}\n\n");
    }
    s
}

/// `text` in lines of at most `width` characters, broken between words.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(line) if line.len() + 1 + word.len() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_owned()),
        }
    }
    lines
}
