//! Parsing of the `--pose` and `--params` arguments against a model.

use pkm_dsl::ir::Model;

/// The names of the parameter slots, as the generated `PARAM_NAMES` (arrays 1-based: `l[1]`,
/// point coordinates `b[1].x`).
pub fn slot_names(model: &Model) -> Vec<String> {
    let mut names = vec![String::new(); model.param_slots];
    for p in &model.params {
        for k in 0..p.nominal.len() {
            if let Some(slot) = names.get_mut(p.first_slot + k) {
                *slot = p.slot_name(k);
            }
        }
    }
    names
}

/// `FLAG: robot `NAME` has K WHAT (names), got N values`.
fn wrong_count(flag: &str, model: &Model, what: &str, names: &[&str], got: usize) -> String {
    format!(
        "{flag}: robot `{}` has {} {what} ({}), got {got} values",
        model.name,
        names.len(),
        names.join(", ")
    )
}

fn number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("`{}` is not a number", s.trim()))
}

/// A pose from `N` comma-separated numbers in SI units (m, rad), in the model's pose order.
///
/// # Errors
/// A message naming the expected variables when the count or a number is wrong.
pub fn parse_pose(model: &Model, spec: &str) -> Result<Vec<f64>, String> {
    let names: Vec<&str> = model.pose.iter().map(|v| v.name.as_str()).collect();
    let values = spec
        .split(',')
        .map(number)
        .collect::<Result<Vec<f64>, String>>()
        .map_err(|e| format!("--pose: {e}"))?;
    if values.len() != names.len() {
        return Err(wrong_count(
            "--pose",
            model,
            "pose variables",
            &names,
            values.len(),
        ));
    }
    Ok(values)
}

/// Parameter values from a spec: `nominal` (the model file's values), optionally followed by
/// overrides `NAME=VALUE` (SI units; `l[2]=0.31` sets one element of an array, `l=0.31` all of
/// them), e.g. `nominal,h=0.07,l[1]=0.301`; or exactly `PARAM_SLOTS` plain numbers.
///
/// # Errors
/// A message for an unknown name, a bad number or a wrong count.
pub fn parse_params(model: &Model, spec: &str) -> Result<Vec<f64>, String> {
    let mut values = model.nominal_slots();
    let names = slot_names(model);
    let items: Vec<&str> = spec
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if !items.is_empty() && items.iter().all(|s| s.parse::<f64>().is_ok()) {
        if items.len() != values.len() {
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            return Err(wrong_count(
                "--params",
                model,
                "parameter slots",
                &names,
                items.len(),
            ));
        }
        return items.iter().map(|s| number(s)).collect();
    }
    for (i, item) in items.iter().enumerate() {
        if *item == "nominal" {
            if i == 0 {
                continue;
            }
            return Err("--params: `nominal` can only come first".to_owned());
        }
        let Some((name, value)) = item.split_once('=') else {
            return Err(format!(
                "--params: expected `nominal` or NAME=VALUE, got `{item}`"
            ));
        };
        let (name, value) = (
            name.trim(),
            number(value).map_err(|e| format!("--params: {e}"))?,
        );
        let slots: Vec<usize> = match names.iter().position(|n| n == name) {
            Some(s) => vec![s],
            None => model
                .params
                .iter()
                .find(|p| p.name == name)
                .map(|p| (p.first_slot..p.first_slot + p.nominal.len()).collect())
                .unwrap_or_default(),
        };
        if slots.is_empty() {
            return Err(format!(
                "--params: robot `{}` has no parameter `{name}` (it has {})",
                model.name,
                names.join(", ")
            ));
        }
        for s in slots {
            if let Some(v) = values.get_mut(s) {
                *v = value;
            }
        }
    }
    Ok(values)
}
