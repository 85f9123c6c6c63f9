//! The closed-form FKM in C, for a model whose closures are spheres in the pose (the Rust
//! `pkm::fkm::fkm` and `fkm_roots` of the translational platforms): the generated centres,
//! radii and working-mode margins (the `fkm_spheres` program), the runtime's
//! `pkm_intersect_spheres`, then the Rust choice of the root: the one nearer `start` first,
//! accepted by the margins, the joint ranges and the pose ranges, else by the declared ranges
//! and the IKM.

use super::Context;
use super::body::{CFunction, STATUS, block, check, copy, leaf, print};
use super::tables::{c_string, double};
use crate::passes::plan::Function;

/// The spheres' program into `sph` (12) and, with margins, `mar` (12).
fn spheres_block(ctx: &Context<'_>) -> String {
    let program = print(ctx, Function::FkmSpheres, &leaf(ctx));
    if ctx.plan.has_working_mode {
        block(&program, &[("sph", 12), ("mar", 12)])
    } else {
        block(&program, &[("sph", 12)])
    }
}

/// The margins' array in a declaration list (`, mar[12]`, empty without margins) and the
/// statement marking it used where a function only fills it.
fn margins_decl(ctx: &Context<'_>) -> (&'static str, &'static str) {
    if ctx.plan.has_working_mode {
        (", mar[12]", "    (void)mar;\n")
    } else {
        ("", "")
    }
}

/// `NAME_fkm_roots`: both roots, unchecked.
pub fn roots(ctx: &Context<'_>) -> CFunction {
    let p = ctx.prefix();
    let (mar, mar_unused) = margins_decl(ctx);
    let body = format!(
        "{STATUS}    pkm_real sph[12]{mar}, ft[6];\n    size_t i;\n{}{}{}    if ((st = pkm_intersect_spheres(sph, ft, err)) != PKM_OK) {{\n        return st;\n    }}\n    for (i = 0; i < 3; ++i) {{\n        roots[i] = ft[i] - ft[3 + i];\n        roots[3 + i] = ft[i] + ft[3 + i];\n    }}\n    return PKM_OK;\n",
        check("joints", "q", 3),
        spheres_block(ctx),
        mar_unused,
    );
    CFunction {
        doc: vec![
            "Both poses where the closures meet at the joints q (3, SI), unchecked (pkm::fkm::fkm_roots):".to_owned(),
            "roots (2 x 3, row-major, m), mirror images through the plane of the sphere centres.".to_owned(),
            "Statuses: NON_FINITE (\"joints\", \"result\"), SINGULAR (collinear centres), UNREACHABLE".to_owned(),
            "(chain 2 or 3, discriminant < 0 in m^2: no pose has these joints).".to_owned(),
            format!("{}", super::ops(ctx, Function::FkmSpheres)),
        ],
        signature: format!(
            "{p}_status {p}_fkm_roots(const {p}_params *p, const {p}_real q[3], {p}_real roots[6], {p}_error *err)"
        ),
        body,
    }
}

/// The fast acceptance of root `x`: the margins, the joint ranges and the pose ranges.
fn fast_test(ctx: &Context<'_>) -> String {
    if !ctx.plan.has_working_mode {
        return "        fast = false;\n".to_owned();
    }
    let mut s = String::from(
        "        for (i = 0; i < 3; ++i) {\n            const pkm_real *c = sph + 4 * i, *m = mar + 4 * i;\n            fast = fast && m[0] * (x[0] - c[0]) + m[1] * (x[1] - c[1]) + m[2] * (x[2] - c[2]) + m[3] >= 0;\n        }\n",
    );
    for (k, chain) in ctx.model.chains.iter().enumerate() {
        if let Some((lo, hi)) = chain.limits {
            s.push_str(&format!(
                "        fast = fast && (double)q[{k}] >= {} && (double)q[{k}] <= {};\n",
                double(lo),
                double(hi)
            ));
        }
    }
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            s.push_str(&format!(
                "        fast = fast && (double)x[{k}] >= {} && (double)x[{k}] <= {};\n",
                double(lo),
                double(hi)
            ));
        }
    }
    s
}

/// The full test of root `x` into `e` (`st`): the pose ranges, then the IKM.
fn full_test(ctx: &Context<'_>) -> String {
    let p = ctx.prefix();
    let mut s = String::from("        st = PKM_OK;\n");
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            s.push_str(&format!(
                "        if (st == PKM_OK && !((double)x[{k}] >= {lo} && (double)x[{k}] <= {hi})) {{\n            st = pkm_fail(e, PKM_OTHER_ASSEMBLY_MODE);\n            e->outside_variable = {};\n            e->outside_value = (double)x[{k}];\n            e->joint_mismatch = INFINITY;\n        }}\n",
                c_string(&v.name),
                lo = double(lo),
                hi = double(hi),
            ));
        }
    }
    s.push_str(&format!(
        "        if (st == PKM_OK) {{\n            pkm_real qx[3], d[3];\n            double mismatch = INFINITY;\n            if ({p}_ikm(p, x, qx, NULL) == PKM_OK) {{\n                for (i = 0; i < 3; ++i) {{\n                    d[i] = qx[i] - q[i];\n                }}\n                mismatch = (double)pkm_amax(d, 3);\n            }}\n            if (!(mismatch <= (double)c->branch_tolerance)) {{\n                st = pkm_fail(e, PKM_OTHER_ASSEMBLY_MODE);\n                e->joint_mismatch = mismatch;\n            }}\n        }}\n"
    ));
    s
}

/// Each root's coordinates within `step_tolerance (1 + |bound|)` outside a declared bound put
/// on it (the Rust `snap_to_ranges`).
fn snap(ctx: &Context<'_>) -> String {
    let mut s = String::new();
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            let (lo, hi) = (double(lo), double(hi));
            s.push_str(&format!(
                "    for (pass = 0; pass < 2; ++pass) {{\n        const double v = (double)roots[3 * pass + {k}], tol = (double)c->step_tolerance;\n        if (v < {lo} && {lo} - v <= tol * (1.0 + fabs({lo}))) {{\n            roots[3 * pass + {k}] = (pkm_real){lo};\n        }} else if (v > {hi} && v - {hi} <= tol * (1.0 + fabs({hi}))) {{\n            roots[3 * pass + {k}] = (pkm_real){hi};\n        }}\n    }}\n"
            ));
        }
    }
    s
}

/// `NAME_fkm` by the closed form, with the signature of the Newton one.
pub fn fkm(ctx: &Context<'_>, signature: String) -> CFunction {
    let p = ctx.prefix();
    let (mar, mar_unused) = margins_decl(ctx);
    let body = format!(
        "{STATUS}    {p}_fkm_config defaults = {p}_fkm_config_default();\n    const {p}_fkm_config *c = config != NULL ? config : &defaults;\n    pkm_real sph[12]{mar}, ft[6], roots[6], toward = 0;\n    pkm_error refusals[2];\n    size_t i, pass, near;\n{}{}{}{}    if ((st = pkm_intersect_spheres(sph, ft, err)) != PKM_OK) {{\n        return st;\n    }}\n    for (i = 0; i < 3; ++i) {{\n        roots[i] = ft[i] - ft[3 + i];\n        roots[3 + i] = ft[i] + ft[3 + i];\n        toward += ft[3 + i] * (start[i] - ft[i]);\n    }}\n{}    /* |start - foot -+ tn|^2 differ by -+ 4 tn . (start - foot): the sign picks the nearer. */\n    near = toward > 0 ? 1 : 0;\n    for (pass = 0; pass < 2; ++pass) {{\n        const pkm_real *x = roots + 3 * (pass == 0 ? near : 1 - near);\n        pkm_error *e = &refusals[pass];\n        bool fast = true;\n{}        if (!fast) {{\n{}        }}\n        if (fast || st == PKM_OK) {{\n            pkm_real residual = 0;\n            for (i = 0; i < 3; ++i) {{\n                const pkm_real *s = sph + 4 * i;\n                const pkm_real dx = x[0] - s[0], dy = x[1] - s[1], dz = x[2] - s[2];\n                residual = pkm_max(residual, PKM_FABS((dx * dx + dy * dy + dz * dz) - s[3]));\n            }}\n{}            if (iterations != NULL) {{\n                *iterations = 0;\n            }}\n            if (residual_out != NULL) {{\n                *residual_out = residual;\n            }}\n            return PKM_OK;\n        }}\n    }}\n    if (err != NULL) {{\n        *err = refusals[0];\n    }}\n    return refusals[0].status;\n",
        check("joints", "q", 3),
        check("pose", "start", 3),
        spheres_block(ctx),
        mar_unused,
        snap(ctx),
        fast_test(ctx),
        full_test(ctx),
        copy("            x_out", "x", 3).replace("                x_out", "            x_out"),
    );
    CFunction {
        doc: vec![
            "Forward kinematics by the closed form (pkm::fkm::fkm of a translational platform): the".to_owned(),
            "closures are spheres in the pose at q (3, SI); of the two poses where they meet".to_owned(),
            "(NAME_fkm_roots), the one nearer `start` is returned if it is the model's (declared ranges,".to_owned(),
            "the IKM's working mode: the generated margins, else the IKM), else the other; x_out (3),".to_owned(),
            "*iterations = 0, *residual_out = |f|_inf (NULL accepted); config: its branch_tolerance.".to_owned(),
            "Statuses: NON_FINITE (\"joints\", \"pose\", \"result\"), SINGULAR (collinear centres),".to_owned(),
            "UNREACHABLE (no pose has these joints), OTHER_ASSEMBLY_MODE (the refusal of the nearer root).".to_owned(),
        ],
        signature,
        body,
    }
}
