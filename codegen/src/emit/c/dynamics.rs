//! The dynamics' functions of a model with inertial data: the mass matrix and the inverse
//! dynamics (`pkm::dynamics::Configuration`'s), each term one planned program of the
//! dynamics graph in its own block.

use super::body::{CFunction, STATUS, block, check, copy, leaf, mat_vec, print, try_call};
use super::{Context, ops};
use crate::passes::plan::Function;

/// `NAME_mass_matrix`.
pub fn mass_matrix(ctx: &Context<'_>) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let nn = n * n;
    let leaf = leaf(ctx);
    let blocks = print(ctx, Function::InertiaBlocks, &leaf);
    let body = format!(
        "{STATUS}    pkm_real jxv[{nn}], jqv[{nn}], jv[{nn}], mxx[{nn}], mxq[{nn}], mqq[{nn}], cross[{nn}], m[{nn}];\n    size_t i, j, k;\n{}{}{}{}         for (i = 0; i < {n}; ++i) {{\n        for (j = 0; j < {n}; ++j) {{\n            pkm_real s = 0;\n            for (k = 0; k < {n}; ++k) {{\n                s += jv[k * PKM_N + i] * mxq[k * PKM_N + j];\n            }}\n            cross[i * PKM_N + j] = s;\n        }}\n    }}\n         for (i = 0; i < {n}; ++i) {{\n        for (j = 0; j < {n}; ++j) {{\n            pkm_real s = 0;\n            size_t l;\n            for (k = 0; k < {n}; ++k) {{\n                pkm_real t = 0;\n                for (l = 0; l < {n}; ++l) {{\n                    t += jv[l * PKM_N + i] * mxx[l * PKM_N + k];\n                }}\n                s += t * jv[k * PKM_N + j];\n            }}\n            m[i * PKM_N + j] = s + cross[i * PKM_N + j] + cross[j * PKM_N + i] + mqq[i * PKM_N + j];\n        }}\n    }}\n{}{}    return PKM_OK;\n",
        try_call(&format!("{p}_jacobians(p, x, q, jxv, jqv, jv, err)")),
        block(&blocks, &[("mxx", nn), ("mxq", nn), ("mqq", nn)]),
        "",
        "",
        check("result", "m", nn),
        copy("mass", "m", nn),
    );
    CFunction {
        doc: vec![
            format!("The joint-space mass matrix M = J^T M_xx J + J^T M_xq + M_xq^T J + M_qq ({n} x {n}, row-major;"),
            "kg m^2 or kg) at (x, q), from the model's inertial data. Statuses: those of _jacobians,".to_owned(),
            "NON_FINITE (\"result\").".to_owned(),
            ops(ctx, Function::InertiaBlocks),
        ],
        signature: format!(
            "{p}_status {p}_mass_matrix(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}], {p}_real mass[{nn}], {p}_error *err)"
        ),
        body,
    }
}

/// `NAME_inverse_dynamics`.
pub fn inverse_dynamics(ctx: &Context<'_>) -> CFunction {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let nn = n * n;
    let leaf = leaf(ctx);
    let acc = print(ctx, Function::ClosureAcceleration, &leaf);
    let blocks = print(ctx, Function::InertiaBlocks, &leaf);
    let forces = print(ctx, Function::InertialForces, &leaf);
    let friction = print(ctx, Function::Friction, &leaf);
    let mut body = format!(
        "{STATUS}    pkm_real jxv[{nn}], jqv[{nn}], jv[{nn}], xd[{n}], d2[{n}], bias[{n}], xdd[{n}];\n    pkm_real mxx[{nn}], mxq[{nn}], mqq[{nn}], hx[{n}], hq[{n}], visc[{n}], coul[{n}];\n    pkm_real fx[{n}], fq[{n}], a[{n}], b[{n}], t[{n}];\n    size_t i, k;\n{}",
        try_call(&format!("{p}_jacobians(p, x, q, jxv, jqv, jv, err)")),
    );
    body.push_str(&check("joint acceleration", "qdd", n));
    body.push_str(&mat_vec("xd", "jv", "qd", n, false));
    body.push_str(&check("pose rate", "xd", n));
    body.push_str(&check("joint rate", "qd", n));
    body.push_str(&block(&acc, &[("d2", n)]));
    body.push_str(&format!(
        "    for (i = 0; i < {n}; ++i) {{\n        d2[i] = -d2[i];\n    }}\n"
    ));
    body.push_str(&try_call("pkm_solve_checked(jxv, d2, 1, bias, err)"));
    body.push_str(&mat_vec("xdd", "jv", "qdd", n, false));
    body.push_str(&format!(
        "    for (i = 0; i < {n}; ++i) {{\n        xdd[i] += bias[i];\n    }}\n"
    ));
    body.push_str(&block(&blocks, &[("mxx", nn), ("mxq", nn), ("mqq", nn)]));
    body.push_str(&block(&forces, &[("hx", n), ("hq", n)]));
    body.push_str(&block(&friction, &[("visc", n), ("coul", n)]));
    body.push_str(&mat_vec("a", "mxx", "xdd", n, false));
    body.push_str(&mat_vec("b", "mxq", "qdd", n, false));
    body.push_str(&format!(
        "    for (i = 0; i < {n}; ++i) {{\n        fx[i] = a[i] + b[i] + hx[i];\n    }}\n"
    ));
    body.push_str(&mat_vec("a", "mxq", "xdd", n, true));
    body.push_str(&mat_vec("b", "mqq", "qdd", n, false));
    body.push_str(&format!(
        "    for (i = 0; i < {n}; ++i) {{\n        fq[i] = a[i] + b[i] + hq[i];\n    }}\n"
    ));
    body.push_str(&mat_vec("a", "jv", "fx", n, true));
    body.push_str(&format!(
        "    for (i = 0; i < {n}; ++i) {{\n        const pkm_real sign = qd[i] > 0 ? (pkm_real)1 : (qd[i] < 0 ? (pkm_real)-1 : (pkm_real)0);\n        t[i] = a[i] + fq[i] + visc[i] * qd[i] + coul[i] * sign;\n    }}\n"
    ));
    body.push_str(&check("result", "t", n));
    body.push_str(&copy("tau", "t", n));
    body.push_str("    return PKM_OK;\n");
    CFunction {
        doc: vec![
            format!("Inverse dynamics tau(x, q, qd, qdd) ({n}; N m or N): the motor torques giving the joint"),
            format!("accelerations qdd ({n}) at the joint rates qd ({n}), with gravity and friction, from the"),
            "model's inertial data (pkm::RobotDynamics::inverse_dynamics). Statuses: those of _jacobians,".to_owned(),
            "SINGULAR, NON_FINITE (\"joint acceleration\", \"pose rate\", \"joint rate\", \"result\").".to_owned(),
        ],
        signature: format!(
            "{p}_status {p}_inverse_dynamics(const {p}_params *p, const {p}_real x[{n}], const {p}_real q[{n}], const {p}_real qd[{n}], const {p}_real qdd[{n}], {p}_real tau[{n}], {p}_error *err)"
        ),
        body,
    }
}
