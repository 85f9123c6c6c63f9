//! `NAME.h`: the types, the constant tables and the prototypes, each function with its
//! dimensions, units, layout (row-major) and operation counts from the plan.

use super::Context;
use pkm_dsl::ir::{ActuatorKind, ParamElement, PoseKind};

/// A block comment from lines (each prefixed ` * `).
fn doc(lines: &[String]) -> String {
    let mut s = String::from("/*\n");
    for l in lines {
        if l.is_empty() {
            s.push_str(" *\n");
        } else {
            s.push_str(&format!(" * {l}\n"));
        }
    }
    s.push_str(" */\n");
    s
}

/// Every status, in enum order (`OK` = 0), with its comment: the header's enum, the source's
/// `PKM_` aliases and `NAME_status_name` all print from this table.
pub(crate) const STATUSES: [(&str, &str); 9] = [
    ("OK", "Success: the outputs are written."),
    (
        "UNREACHABLE",
        "pkm::Error::Unreachable: chain `chain` (1-based) cannot reach the pose; `discriminant` < 0 says by how much (a joint range: minus the distance outside it).",
    ),
    (
        "SINGULAR",
        "pkm::Error::Singular: a matrix to invert is (near) singular; `condition` is the row-equilibrated 1-norm condition number (infinite for a zero row or pivot).",
    ),
    (
        "NON_FINITE",
        "pkm::Error::NonFinite: a NaN or infinity in `what` (\"pose\", \"params\", \"joints\", \"jacobian\", \"result\", ...).",
    ),
    (
        "NOT_CONVERGED",
        "pkm::Error::NotConverged: Newton stopped after `iterations` with residual norm `residual`.",
    ),
    (
        "OUT_OF_RANGE",
        "pkm::Error::OutOfRange: pose variable `variable` is `value`, outside its declared range.",
    ),
    (
        "OTHER_ASSEMBLY_MODE",
        "pkm::Error::OtherAssemblyMode: the FKM converged after `iterations` to another assembly mode: `outside_variable` (NULL if none) is outside its range at `outside_value`, else the IKM of the pose misses the joints by `joint_mismatch` (infinite when the IKM refuses it).",
    ),
    (
        "UNDERFLOW",
        "pkm::Error::Underflow: chain `chain`'s closure terms (`scale`) are below the normal range of the scalar type.",
    ),
    (
        "BRANCH_CONDITION",
        "pkm::Error::BranchCondition: no root of chain `chain` satisfies its `branch where` condition.",
    ),
];

/// The status enum, mirroring `pkm::Error`'s variants, and the error record (its fields).
fn status_and_error(p: &str, u: &str) -> String {
    let mut s = doc(&[
        "Status of every function: PREFIX_OK, or the pkm::Error variant with its fields in the"
            .replace("PREFIX", u),
        "error record (when the caller passes one; NULL is accepted). On any status but".to_owned(),
        format!("{u}_OK the outputs are left untouched."),
    ]);
    s.push_str(&format!("typedef enum {p}_status {{\n"));
    for (k, (name, text)) in STATUSES.iter().enumerate() {
        s.push_str(&format!("    /* {text} */\n    {u}_{name} = {k},\n"));
    }
    s.push_str(&format!("}} {p}_status;\n\n"));
    s.push_str(&doc(&[
        "The fields of a failure (pkm::Error's), zero or NULL where the status has none."
            .to_owned(),
    ]));
    s.push_str(&format!(
        "typedef struct {p}_error {{\n    {p}_status status;\n    size_t chain;\n    double discriminant;\n    double condition;\n    const char *what;\n    size_t iterations;\n    double residual;\n    const char *variable;\n    double value;\n    const char *outside_variable;\n    double outside_value;\n    double joint_mismatch;\n    double scale;\n}} {p}_error;\n\n"
    ));
    s.push_str(&format!(
        "/* The enumerator's name without the prefix (\"OK\", \"SINGULAR\", ...). */\nconst char *{p}_status_name({p}_status status);\n\n"
    ));
    s
}

/// The parameter struct, one named field per model parameter (slot order = the names table).
fn params(ctx: &Context<'_>) -> String {
    let p = ctx.prefix();
    let mut s = doc(&[
        "Calibratable geometry (SI units). Fields in declaration order; their slots, in".to_owned(),
        format!("{p}_param_names order, are the fields' elements in memory order."),
    ]);
    s.push_str(&format!("typedef struct {p}_params {{\n"));
    for param in &ctx.model.params {
        let unit = param.dim.si_unit();
        let unit = if unit.is_empty() {
            "-".to_owned()
        } else {
            unit
        };
        let text = if param.doc.is_empty() {
            format!("Parameter `{}`.", param.name)
        } else {
            param.doc.join(" ")
        };
        let shape = match (param.len, param.element) {
            (Some(k), ParamElement::Scalar) => format!("[{k}]"),
            (None, ParamElement::Scalar) => String::new(),
            (Some(k), ParamElement::Point) => format!("[{k}][3]"),
            (None, ParamElement::Point) => "[3]".to_owned(),
        };
        s.push_str(&format!(
            "    /* {} ({unit}) */\n    {p}_real {}{shape};\n",
            text.replace("*/", "* /"),
            param.name
        ));
    }
    if ctx.model.params.is_empty() {
        s.push_str(&format!(
            "    /* The model has no parameter. */\n    {p}_real unused;\n"
        ));
    }
    s.push_str(&format!("}} {p}_params;\n\n"));
    s
}

/// `NAME.h`.
pub fn header(ctx: &Context<'_>) -> String {
    let (p, u) = (ctx.prefix(), ctx.upper());
    let (n, r, slots) = (ctx.kin.n, ctx.kin.r, ctx.model.param_slots);
    let m = ctx.model;
    let mut s = String::new();
    let pose: Vec<String> = m
        .pose
        .iter()
        .map(|v| {
            let unit = match v.kind {
                PoseKind::Length => "m",
                PoseKind::Angle => "rad",
            };
            format!("{} ({unit})", v.name)
        })
        .collect();
    let joints: Vec<String> = m
        .chains
        .iter()
        .map(|c| {
            let unit = match c.actuator {
                ActuatorKind::Revolute => "rad",
                ActuatorKind::Prismatic => "m",
            };
            format!("{} ({unit})", c.joint_name)
        })
        .collect();
    let sensors: Vec<String> = m.sensors.iter().map(|x| x.name.clone()).collect();
    s.push_str(&doc(&[
        format!(
            "{p}.h: generated by `pkmc emit-c` from `{}`: {}.",
            ctx.options.source_name,
            m.description.as_deref().unwrap_or(&m.name)
        ),
        "Do not edit: regenerate.".to_owned(),
        String::new(),
        format!("{n} degrees of freedom, pose x = ({}),", pose.join(", ")),
        format!("joints q = ({}),", joints.join(", ")),
        format!(
            "{r} redundant sensor{}{}.",
            if r == 1 { "" } else { "s" },
            if r > 0 {
                format!(" ({})", sensors.join(", "))
            } else {
                String::new()
            }
        ),
        "All quantities in SI units (m, rad); matrices row-major. Reentrant: no global state,"
            .to_owned(),
        "no allocation. C99, and C++ through extern \"C\".".to_owned(),
    ]));
    s.push_str(&format!(
        "#ifndef {u}_H\n#define {u}_H\n\n#include <stdbool.h>\n#include <stddef.h>\n#include <stdint.h>\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
    ));
    s.push_str(&format!(
        "/* The scalar type of every function. */\ntypedef {} {p}_real;\n\n",
        ctx.scalar().c_type()
    ));
    s.push_str(&format!(
        "/* Pose variables = chains = actuated joints. */\n#define {u}_N {n}\n/* Redundant sensors. */\n#define {u}_R {r}\n/* Scalar parameter slots. */\n#define {u}_PARAM_SLOTS {slots}\n\n"
    ));
    s.push_str(&status_and_error(p, &u));
    s.push_str(&params(ctx));
    s.push_str(&format!(
        "/* The nominal parameters of the model file. */\n{p}_params {p}_params_nominal(void);\n\
         /* All {slots} slots, in {p}_param_names order (slots: {u}_PARAM_SLOTS values). */\n\
         void {p}_params_to_slots(const {p}_params *p, {p}_real *slots);\n\
         /* The parameters from all slots, in {p}_param_names order. */\n\
         void {p}_params_from_slots(const {p}_real *slots, {p}_params *p);\n\n"
    ));
    s.push_str(&format!(
        "/* Pose variable names, in vector order; whether each is an angle; its declared range\n * (SI) where {p}_pose_has_range says there is one. */\n\
         extern const char *const {p}_pose_names[{u}_N];\n\
         extern const bool {p}_pose_is_angle[{u}_N];\n\
         extern const bool {p}_pose_has_range[{u}_N];\n\
         extern const double {p}_pose_ranges[{u}_N][2];\n\
         /* Joint names, units (\"rad\", \"m\") and declared ranges (SI), in vector order. */\n\
         extern const char *const {p}_joint_names[{u}_N];\n\
         extern const char *const {p}_joint_units[{u}_N];\n\
         extern const bool {p}_joint_has_limits[{u}_N];\n\
         extern const double {p}_joint_limits[{u}_N][2];\n\
         /* The declared encoder resolution of each joint, one count (SI: rad or m), where\n * {p}_joint_has_resolution says there is one (0 elsewhere); the kinematics do not use it. */\n\
         extern const bool {p}_joint_has_resolution[{u}_N];\n\
         extern const double {p}_joint_resolutions[{u}_N];\n"
    ));
    if r > 0 {
        s.push_str(&format!(
            "/* The redundant sensors: names, units of the measured quantity h, ratio (reading =\n * ratio h), resolution (reading units) and TEJ weight. */\n\
             extern const char *const {p}_sensor_names[{u}_R];\n\
             extern const char *const {p}_sensor_units[{u}_R];\n\
             extern const double {p}_sensor_ratios[{u}_R];\n\
             extern const double {p}_sensor_resolutions[{u}_R];\n\
             extern const double {p}_sensor_weights[{u}_R];\n"
        ));
    }
    if slots > 0 {
        s.push_str(&format!(
            "/* Parameter slot names (arrays 1-based, points .x .y .z); the declared tolerance of each\n * slot, (lo, hi) offsets from the nominal value (SI), where {p}_param_has_tolerance says\n * there is one. */\n\
             extern const char *const {p}_param_names[{u}_PARAM_SLOTS];\n\
             extern const bool {p}_param_has_tolerance[{u}_PARAM_SLOTS];\n\
             extern const double {p}_param_tolerances[{u}_PARAM_SLOTS][2];\n"
        ));
    }
    s.push('\n');
    s.push_str(&format!(
        "/* Newton's stopping rules and step limit (pkm::fkm::FkmConfig). */\ntypedef struct {p}_fkm_config {{\n    /* Iteration limit; past it {u}_NOT_CONVERGED. */\n    size_t max_iterations;\n    /* Converged when |dx|_inf <= step_tolerance (1 + |x|_inf) ... */\n    {p}_real step_tolerance;\n    /* ... and |f(x, q)|_inf <= residual_tolerance (m^2 for the usual closures). */\n    {p}_real residual_tolerance;\n    /* Largest step, max-norm (m or rad); longer steps are scaled down. */\n    {p}_real max_step;\n    /* Largest |IKM(x) - q|_inf accepted as the model's working mode. */\n    {p}_real branch_tolerance;\n}} {p}_fkm_config;\n\n\
         /* The defaults of pkm::fkm::FkmConfig: 50 iterations, step 1e-12, residual 1e-14 (each at\n * least 100 eps), step limit 0.1, working-mode check 1e-6 (at least 1000 eps). */\n{p}_fkm_config {p}_fkm_config_default(void);\n\n"
    ));
    s.push_str(&super::functions::prototypes(ctx));
    s.push_str(&format!(
        "#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {u}_H */\n"
    ));
    s
}

/// The definition of `NAME_status_name`, one case a status.
pub fn status_name(ctx: &Context<'_>) -> String {
    let (p, u) = (ctx.prefix(), ctx.upper());
    let mut s =
        format!("const char *{p}_status_name({p}_status status) {{\n    switch (status) {{\n");
    for (name, _) in STATUSES {
        s.push_str(&format!(
            "    case {u}_{name}:\n        return \"{name}\";\n"
        ));
    }
    s.push_str("    }\n    return \"UNKNOWN\";\n}\n\n");
    s
}
