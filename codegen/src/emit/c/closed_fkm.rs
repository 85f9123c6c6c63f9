//! The closed-form FKM in C, for a model whose closures are spheres in the pose (the Rust
//! `pkm::fkm::fkm`, `fkm_roots` and `fkm_measured`): the generated centres, radii and
//! working-mode margins (the `fkm_spheres` program; with a measured pose coordinate, at that
//! coordinate read from the sensor), the runtime's `pkm_best_triple` and
//! `pkm_intersect_spheres`, then the Rust choice of the root: the one nearer `start` first,
//! accepted by the margins, the joint ranges and the pose ranges, else by the declared ranges
//! and the IKM.

use super::Context;
use super::body::{CFunction, STATUS, block, check, copy, leaf, print};
use super::tables::{c_string, double};
use crate::passes::plan::Function;

/// The spheres' program into `sph` (4 per chain) and, with margins, `mar` (4 per chain).
fn spheres_block(ctx: &Context<'_>) -> String {
    let program = print(ctx, Function::FkmSpheres, &leaf(ctx));
    let m = 4 * ctx.kin.n;
    if ctx.plan.has_working_mode {
        block(&program, &[("sph", m), ("mar", m)])
    } else {
        block(&program, &[("sph", m)])
    }
}

/// The margins' array in a declaration list (`, mar[4 M]`, empty without margins) and the
/// statement marking it used where a function only fills it.
fn margins_decl(ctx: &Context<'_>) -> (String, &'static str) {
    if ctx.plan.has_working_mode {
        (format!(", mar[{}]", 4 * ctx.kin.n), "    (void)mar;\n")
    } else {
        (String::new(), "")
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

/// The sphere coordinates of the pose and the measured ones (pose coordinate, sensor).
fn layout(ctx: &Context<'_>) -> ([usize; 3], Vec<(usize, usize)>) {
    ctx.kin
        .spheres
        .as_ref()
        .map_or(([0, 1, 2], Vec::new()), |s| {
            (
                s.free.map(usize::from),
                s.measured
                    .iter()
                    .map(|&(k, s)| (usize::from(k), s))
                    .collect(),
            )
        })
}

/// The fast acceptance of root `xr`: the margins of every chain, the joint ranges and the
/// pose ranges.
fn fast_test(ctx: &Context<'_>, free: [usize; 3]) -> String {
    if !ctx.plan.has_working_mode {
        return "        fast = false;\n".to_owned();
    }
    let [f0, f1, f2] = free;
    let mut s = format!(
        "        for (i = 0; i < {m}; ++i) {{\n            const pkm_real *c = sph + 4 * i, *g = mar + 4 * i;\n            fast = fast && g[0] * (xr[{f0}] - c[0]) + g[1] * (xr[{f1}] - c[1]) + g[2] * (xr[{f2}] - c[2]) + g[3] >= 0;\n        }}\n",
        m = ctx.kin.n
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
                "        fast = fast && (double)xr[{k}] >= {} && (double)xr[{k}] <= {};\n",
                double(lo),
                double(hi)
            ));
        }
    }
    s
}

/// The full test of root `xr` into `e` (`st`): the pose ranges, then the IKM.
fn full_test(ctx: &Context<'_>) -> String {
    let (p, n) = (ctx.prefix(), ctx.kin.n);
    let mut s = String::from("        st = PKM_OK;\n");
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            s.push_str(&format!(
                "        if (st == PKM_OK && !((double)xr[{k}] >= {lo} && (double)xr[{k}] <= {hi})) {{\n            st = pkm_fail(e, PKM_OTHER_ASSEMBLY_MODE);\n            e->outside_variable = {};\n            e->outside_value = (double)xr[{k}];\n            e->joint_mismatch = INFINITY;\n        }}\n",
                c_string(&v.name),
                lo = double(lo),
                hi = double(hi),
            ));
        }
    }
    s.push_str(&format!(
        "        if (st == PKM_OK) {{\n            pkm_real qx[{n}], d[{n}];\n            double mismatch = INFINITY;\n            if ({p}_ikm(p, xr, qx, NULL) == PKM_OK) {{\n                for (i = 0; i < {n}; ++i) {{\n                    d[i] = qx[i] - q[i];\n                }}\n                mismatch = (double)pkm_amax(d, {n});\n            }}\n            if (!(mismatch <= (double)c->branch_tolerance)) {{\n                st = pkm_fail(e, PKM_OTHER_ASSEMBLY_MODE);\n                e->joint_mismatch = mismatch;\n            }}\n        }}\n"
    ));
    s
}

/// Each root's coordinates within `step_tolerance (1 + |bound|)` outside a declared bound put
/// on it (the Rust `snap_to_ranges`; the Rust snaps only a root the fast test refuses, which
/// changes nothing: a root within its ranges is not moved, and one outside fails the fast
/// test).
fn snap(ctx: &Context<'_>) -> String {
    let n = ctx.kin.n;
    let mut s = String::new();
    for (k, v) in ctx.model.pose.iter().enumerate() {
        if let Some((lo, hi)) = v.range {
            let (lo, hi) = (double(lo), double(hi));
            s.push_str(&format!(
                "    for (pass = 0; pass < 2; ++pass) {{\n        const double v = (double)roots[{n} * pass + {k}], tol = (double)c->step_tolerance;\n        if (v < {lo} && {lo} - v <= tol * (1.0 + fabs({lo}))) {{\n            roots[{n} * pass + {k}] = (pkm_real){lo};\n        }} else if (v > {hi} && v - {hi} <= tol * (1.0 + fabs({hi}))) {{\n            roots[{n} * pass + {k}] = (pkm_real){hi};\n        }}\n    }}\n"
            ));
        }
    }
    s
}

/// The pose before the intersection into `x` (N): `start` with the measured coordinates from
/// the readings (`reading / ratio`), or zeros for the closed form from the joints alone.
fn known_pose(ctx: &Context<'_>, measured: &[(usize, usize)]) -> String {
    let n = ctx.kin.n;
    if measured.is_empty() {
        return format!("    for (i = 0; i < {n}; ++i) {{\n        x[i] = 0;\n    }}\n");
    }
    let mut s = copy("x", "start", n);
    for &(k, sensor) in measured {
        let ratio = ctx.model.sensors.get(sensor).map_or(1.0, |info| info.ratio);
        s.push_str(&format!(
            "    x[{k}] = r[{sensor}] / (pkm_real){};\n",
            double(ratio)
        ));
    }
    s
}

/// The body shared by `NAME_fkm` (closed form) and `NAME_fkm_measured`.
fn body(ctx: &Context<'_>, measured: &[(usize, usize)], free: [usize; 3]) -> String {
    let (p, n, r) = (ctx.prefix(), ctx.kin.n, ctx.kin.r);
    let (mar, mar_unused) = margins_decl(ctx);
    let readings = if measured.is_empty() {
        String::new()
    } else {
        check("readings", "r", r)
    };
    // The best-conditioned three chains (all of them for three).
    let triple = if n == 3 {
        "    for (i = 0; i < 12; ++i) {\n        tri[i] = sph[i];\n    }\n".to_owned()
    } else {
        format!(
            "    if ((st = pkm_best_triple(sph, {n}, best, err)) != PKM_OK) {{\n        return st;\n    }}\n    for (i = 0; i < 12; ++i) {{\n        tri[i] = sph[4 * best[i / 4] + i % 4];\n    }}\n"
        )
    };
    let best = if n == 3 { "" } else { ", best[3]" };
    let mut place = format!(
        "    for (i = 0; i < {n}; ++i) {{\n        roots[i] = x[i];\n        roots[{n} + i] = x[i];\n    }}\n"
    );
    for (j, k) in free.iter().enumerate() {
        place.push_str(&format!(
            "    roots[{k}] = ft[{j}] - ft[{t}];\n    roots[{n} + {k}] = ft[{j}] + ft[{t}];\n    toward += ft[{t}] * (start[{k}] - ft[{j}]);\n",
            t = j + 3
        ));
    }
    let [f0, f1, f2] = free;
    format!(
        "{STATUS}    {p}_fkm_config defaults = {p}_fkm_config_default();\n    const {p}_fkm_config *c = config != NULL ? config : &defaults;\n    pkm_real x[{n}], sph[{m4}]{mar}, tri[12], ft[6], roots[{n2}], toward = 0;\n    pkm_error refusals[2];\n    size_t i, pass, near{best};\n{}{}{readings}{}{}{mar_unused}{triple}    if ((st = pkm_intersect_spheres(tri, ft, err)) != PKM_OK) {{\n        return st;\n    }}\n{place}{}    /* |start - foot -+ tn|^2 differ by -+ 4 tn . (start - foot): the sign picks the nearer. */\n    near = toward > 0 ? 1 : 0;\n    for (pass = 0; pass < 2; ++pass) {{\n        const pkm_real *xr = roots + {n} * (pass == 0 ? near : 1 - near);\n        pkm_error *e = &refusals[pass];\n        bool fast = true;\n{}        if (!fast) {{\n{}        }}\n        if (fast || st == PKM_OK) {{\n            pkm_real residual = 0;\n            for (i = 0; i < {n}; ++i) {{\n                const pkm_real *s = sph + 4 * i;\n                const pkm_real dx = xr[{f0}] - s[0], dy = xr[{f1}] - s[1], dz = xr[{f2}] - s[2];\n                residual = pkm_max(residual, PKM_FABS((dx * dx + dy * dy + dz * dz) - s[3]));\n            }}\n{}            if (iterations != NULL) {{\n                *iterations = 0;\n            }}\n            if (residual_out != NULL) {{\n                *residual_out = residual;\n            }}\n            return PKM_OK;\n        }}\n    }}\n    if (err != NULL) {{\n        *err = refusals[0];\n    }}\n    return refusals[0].status;\n",
        check("joints", "q", n),
        check("pose", "start", n),
        known_pose(ctx, measured),
        spheres_block(ctx),
        snap(ctx),
        fast_test(ctx, free),
        full_test(ctx),
        copy("            x_out", "xr", n).replace("                x_out", "            x_out"),
        m4 = 4 * n,
        n2 = 2 * n,
    )
}

/// `NAME_fkm` by the closed form, with the signature of the Newton one.
pub fn fkm(ctx: &Context<'_>, signature: String) -> CFunction {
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
        body: body(ctx, &[], [0, 1, 2]),
    }
}

/// `NAME_fkm_measured` (pkm::fkm::fkm_measured), for a model whose sensors measure a pose
/// coordinate exactly and whose closures are spheres in the other three once it is known.
pub fn measured(ctx: &Context<'_>) -> Option<CFunction> {
    let (free, measured) = layout(ctx);
    if measured.is_empty() {
        return None;
    }
    let (p, n, r) = (ctx.prefix(), ctx.kin.n, ctx.kin.r);
    let name = |k: usize| ctx.model.pose.get(k).map_or("?", |v| v.name.as_str());
    let read: Vec<String> = measured
        .iter()
        .map(|&(k, s)| {
            let sensor = ctx.model.sensors.get(s).map_or("?", |v| v.name.as_str());
            format!("{} = r[{s}] ({sensor}) / ratio", name(k))
        })
        .collect();
    let spheres: Vec<&str> = free.iter().map(|&k| name(k)).collect();
    Some(CFunction {
        doc: vec![
            format!("Forward kinematics with measured pose coordinates (pkm::fkm::fkm_measured): {},", read.join(", ")),
            format!("the others ({}) where three of the {n} chains' spheres meet (the first triple of", spheres.join(", ")),
            "well-conditioned centres): the root nearer `start` if it is the model's (declared ranges, the".to_owned(),
            format!("working mode: the generated margins, else the IKM), else the other; x_out ({n}), *iterations = 0,"),
            "*residual_out = |f|_inf over every chain (the others' mismatch: the consistency of the".to_owned(),
            format!("motors with the readings; NULL accepted). q ({n}), r ({r}, reading units), start ({n}, SI)."),
            "Statuses: NON_FINITE (\"joints\", \"pose\", \"readings\", \"result\"), SINGULAR (collinear".to_owned(),
            "centres), UNREACHABLE (the spheres do not meet), OTHER_ASSEMBLY_MODE (the nearer root's refusal).".to_owned(),
            super::ops(ctx, Function::FkmSpheres),
        ],
        signature: format!(
            "{p}_status {p}_fkm_measured(const {p}_params *p, const {p}_real q[{n}], const {p}_real r[{r}], const {p}_real start[{n}], const {p}_fkm_config *config, {p}_real x_out[{n}], size_t *iterations, {p}_real *residual_out, {p}_error *err)"
        ),
        body: body(ctx, &measured, free),
    })
}
