//! The definitions of the robot's constant tables (names, ranges, joint resolutions, sensors,
//! parameter tolerances), its nominal parameters, the slot conversions and the sensor weights and ratios
//! the runtime reads.

use super::expr::lit;
use super::{Context, Scalar};
use pkm_dsl::ir::{ActuatorKind, Model, PoseKind};

/// A C string literal (model names are identifiers; units ASCII).
pub fn c_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_ascii_graphic() || c == ' ' => out.push(c),
            c => out.push_str(&format!("\\x{:02x}", u32::from(c) & 0xff)),
        }
    }
    out.push('"');
    out
}

/// A `double` constant, exact.
pub fn double(v: f64) -> String {
    lit(v, Scalar::Double)
}

/// `{a, b, ...}`.
fn list(items: impl IntoIterator<Item = String>) -> String {
    let items: Vec<String> = items.into_iter().collect();
    format!("{{{}}}", items.join(", "))
}

/// `(lo, hi)` rows and their presence flags (`0, 0` where none is declared).
fn ranges(ranges: impl Iterator<Item = Option<(f64, f64)>>) -> (String, String) {
    let ranges: Vec<Option<(f64, f64)>> = ranges.collect();
    let rows = list(ranges.iter().map(|r| {
        let (lo, hi) = r.unwrap_or((0.0, 0.0));
        format!("{{{}, {}}}", double(lo), double(hi))
    }));
    let flags = list(ranges.iter().map(|r| r.is_some().to_string()));
    (rows, flags)
}

/// Each parameter slot as a C lvalue of `p` (`p->l[2]`, `p->P[0][1]`), in slot order.
pub fn param_slots(model: &Model, p: &str) -> Vec<String> {
    let mut slots = Vec::with_capacity(model.param_slots);
    for param in &model.params {
        for k in 0..param.nominal.len() {
            let index = match param.slot_position(k) {
                (Some(e), Some(c)) => format!("[{e}][{c}]"),
                (Some(e), None) | (None, Some(e)) => format!("[{e}]"),
                (None, None) => String::new(),
            };
            slots.push(format!("{p}->{}{index}", param.name));
        }
    }
    slots
}

/// The definitions, in the header's order.
pub fn definitions(ctx: &Context<'_>) -> String {
    let (model, prefix, scalar) = (ctx.model, ctx.prefix(), ctx.scalar());
    let mut s = String::new();
    let strings = |v: Vec<String>| list(v.iter().map(|n| c_string(n)));
    let pose_names = strings(model.pose.iter().map(|v| v.name.clone()).collect());
    let is_angle = list(
        model
            .pose
            .iter()
            .map(|v| (v.kind == PoseKind::Angle).to_string()),
    );
    let (pose_ranges, pose_has) = ranges(model.pose.iter().map(|v| v.range));
    let joint_names = strings(model.chains.iter().map(|c| c.joint_name.clone()).collect());
    let joint_units = strings(
        model
            .chains
            .iter()
            .map(|c| match c.actuator {
                ActuatorKind::Revolute => "rad".to_owned(),
                ActuatorKind::Prismatic => "m".to_owned(),
            })
            .collect(),
    );
    let (joint_limits, joint_has) = ranges(model.chains.iter().map(|c| c.limits));
    // 0 where none is declared, as the ranges.
    let resolutions: Vec<Option<f64>> = model.chains.iter().map(|c| c.joint_resolution).collect();
    let joint_resolutions = list(resolutions.iter().map(|r| double(r.unwrap_or(0.0))));
    let resolution_has = list(resolutions.iter().map(|r| r.is_some().to_string()));
    s.push_str(&format!(
        "const char *const {prefix}_pose_names[{n}] = {pose_names};\n\
         const bool {prefix}_pose_is_angle[{n}] = {is_angle};\n\
         const bool {prefix}_pose_has_range[{n}] = {pose_has};\n\
         const double {prefix}_pose_ranges[{n}][2] = {pose_ranges};\n\
         const char *const {prefix}_joint_names[{n}] = {joint_names};\n\
         const char *const {prefix}_joint_units[{n}] = {joint_units};\n\
         const bool {prefix}_joint_has_limits[{n}] = {joint_has};\n\
         const double {prefix}_joint_limits[{n}][2] = {joint_limits};\n\
         const bool {prefix}_joint_has_resolution[{n}] = {resolution_has};\n\
         const double {prefix}_joint_resolutions[{n}] = {joint_resolutions};\n",
        n = ctx.kin.n
    ));
    let r = ctx.kin.r;
    if r > 0 {
        let names = strings(model.sensors.iter().map(|x| x.name.clone()).collect());
        let units = strings(model.sensors.iter().map(|x| x.dim.si_unit()).collect());
        let field =
            |f: fn(&pkm_dsl::ir::Sensor) -> f64| list(model.sensors.iter().map(|x| double(f(x))));
        s.push_str(&format!(
            "const char *const {prefix}_sensor_names[{r}] = {names};\n\
             const char *const {prefix}_sensor_units[{r}] = {units};\n\
             const double {prefix}_sensor_ratios[{r}] = {};\n\
             const double {prefix}_sensor_resolutions[{r}] = {};\n\
             const double {prefix}_sensor_weights[{r}] = {};\n",
            field(|x| x.ratio),
            field(|x| x.resolution),
            field(|x| x.weight)
        ));
    }
    // The runtime's copies in the scalar type (one element when there is no sensor).
    // Only the sensors' code reads them (a robot without sensors has neither).
    if r > 0 {
        let in_scalar = |f: fn(&pkm_dsl::ir::Sensor) -> f64| {
            list(model.sensors.iter().map(|x| lit(f(x), scalar)))
        };
        s.push_str(&format!(
            "static const pkm_real pkm_weights[PKM_R1] = {};\nstatic const pkm_real pkm_ratios[PKM_R1] = {};\n",
            in_scalar(|x| x.weight),
            in_scalar(|x| x.ratio)
        ));
    }
    let slots = model.param_slots;
    if slots > 0 {
        let names = strings(
            model
                .params
                .iter()
                .flat_map(|p| (0..p.nominal.len()).map(|k| p.slot_name(k)))
                .collect(),
        );
        let (tolerances, has_tolerance) = ranges(
            model
                .params
                .iter()
                .flat_map(|p| p.tolerance.iter().copied()),
        );
        s.push_str(&format!(
            "const char *const {prefix}_param_names[{slots}] = {names};\n\
             const bool {prefix}_param_has_tolerance[{slots}] = {has_tolerance};\n\
             const double {prefix}_param_tolerances[{slots}][2] = {tolerances};\n"
        ));
    }
    // Nominal parameters, and the conversions to and from the slot array.
    let nominal: Vec<f64> = model
        .params
        .iter()
        .flat_map(|p| p.nominal.iter().copied())
        .collect();
    let lvalues = param_slots(model, "p");
    let mut body = String::new();
    for (l, v) in lvalues.iter().zip(&nominal) {
        body.push_str(&format!(
            "    {} = {};\n",
            l.replacen("p->", "p.", 1),
            lit(*v, scalar)
        ));
    }
    s.push_str(&format!(
        "\n{prefix}_params {prefix}_params_nominal(void) {{\n    {prefix}_params p;\n{}{body}    return p;\n}}\n",
        if slots == 0 { "    p.unused = 0;\n" } else { "" }
    ));
    let mut to = String::new();
    let mut from = String::new();
    for (k, l) in lvalues.iter().enumerate() {
        to.push_str(&format!("    slots[{k}] = {l};\n"));
        from.push_str(&format!("    {l} = slots[{k}];\n"));
    }
    s.push_str(&format!(
        "\nvoid {prefix}_params_to_slots(const {prefix}_params *p, {prefix}_real *slots) {{\n    (void)p;\n    (void)slots;\n{to}}}\n\
         \nvoid {prefix}_params_from_slots(const {prefix}_real *slots, {prefix}_params *p) {{\n    (void)p;\n    (void)slots;\n{from}}}\n"
    ));
    // Whether every slot is finite (Params::is_finite).
    // One branch-free sum (pkm_all_finite's v - v), not a chain of tests.
    let finite = if lvalues.is_empty() {
        "    return true;\n".to_owned()
    } else {
        // Two running sums, as pkm_all_finite: alternate slots.
        let sum = |parity: usize| {
            let terms: Vec<String> = lvalues
                .iter()
                .skip(parity)
                .step_by(2)
                .map(|l| format!("({l} - {l})"))
                .collect();
            if terms.is_empty() {
                "0".to_owned()
            } else {
                terms.join(" + ")
            }
        };
        format!(
            "    const pkm_real even = {}, odd = {};\n    return even + odd == 0;\n",
            sum(0),
            sum(1)
        )
    };
    s.push_str(&format!(
        "\nstatic bool pkm_params_finite(const {prefix}_params *p) {{\n    (void)p;\n{finite}}}\n"
    ));
    s
}
