//! Parsing of the number-list arguments (`--pose`, `--joints`, `--readings`, `--start`) and of
//! `--params` against a model.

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

/// A bad number-list or `--params` argument; `flag` is the argument's name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// A value that is not a number.
    #[error("{flag}: `{text}` is not a number")]
    NotANumber {
        /// The argument.
        flag: &'static str,
        /// The value, trimmed.
        text: String,
    },
    /// Not as many values as the model has.
    #[error("{flag}: robot `{robot}` has {} {what} ({}), got {got} values", names.len(), names.join(", "))]
    WrongCount {
        /// The argument.
        flag: &'static str,
        /// The model's name.
        robot: String,
        /// `pose variables`, `joints`, `sensors` or `parameter slots`.
        what: &'static str,
        /// Their names.
        names: Vec<String>,
        /// The number of values given.
        got: usize,
    },
    /// `nominal` after an override.
    #[error("--params: `nominal` can only come first")]
    NominalNotFirst,
    /// An item that is neither `nominal` nor `NAME=VALUE`.
    #[error("--params: expected `nominal` or NAME=VALUE, got `{0}`")]
    NotAnOverride(String),
    /// An override of a parameter the model does not have.
    #[error("--params: robot `{robot}` has no parameter `{name}` (it has {})", names.join(", "))]
    UnknownParameter {
        /// The model's name.
        robot: String,
        /// The name given.
        name: String,
        /// The model's slot names.
        names: Vec<String>,
    },
    /// A parameter file that cannot be read or is not the model's.
    #[error("--params: {path}: {message}")]
    File {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

fn number(flag: &'static str, s: &str) -> Result<f64, ParamsError> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| ParamsError::NotANumber {
            flag,
            text: s.trim().to_owned(),
        })
}

/// `names.len()` comma-separated numbers for `flag` (SI units, no unit suffixes).
fn parse_list(
    model: &Model,
    flag: &'static str,
    what: &'static str,
    names: Vec<String>,
    spec: &str,
) -> Result<Vec<f64>, ParamsError> {
    let values = spec
        .split(',')
        .map(|s| number(flag, s))
        .collect::<Result<Vec<f64>, ParamsError>>()?;
    if values.len() != names.len() {
        return Err(ParamsError::WrongCount {
            flag,
            robot: model.name.clone(),
            what,
            names,
            got: values.len(),
        });
    }
    Ok(values)
}

fn pose_names(model: &Model) -> Vec<String> {
    model.pose.iter().map(|v| v.name.clone()).collect()
}

/// A pose from `N` comma-separated numbers in SI units (m, rad), in the model's pose order.
///
/// # Errors
/// [`ParamsError`] naming the expected variables when the count or a number is wrong.
pub fn parse_pose(model: &Model, spec: &str) -> Result<Vec<f64>, ParamsError> {
    parse_list(model, "--pose", "pose variables", pose_names(model), spec)
}

/// `pkmc fkm --start`: a pose, as [`parse_pose`].
///
/// # Errors
/// As [`parse_pose`], for `--start`.
pub fn parse_start(model: &Model, spec: &str) -> Result<Vec<f64>, ParamsError> {
    parse_list(model, "--start", "pose variables", pose_names(model), spec)
}

/// Joints from `N` comma-separated numbers in SI units (rad, m), in chain order.
///
/// # Errors
/// [`ParamsError`] naming the joints when the count or a number is wrong.
pub fn parse_joints(model: &Model, spec: &str) -> Result<Vec<f64>, ParamsError> {
    let names = model.chains.iter().map(|c| c.joint_name.clone()).collect();
    parse_list(model, "--joints", "joints", names, spec)
}

/// Sensor readings from `R` comma-separated numbers in reading units (SI), in the model's
/// sensor order.
///
/// # Errors
/// [`ParamsError`] naming the sensors when the count or a number is wrong.
pub fn parse_readings(model: &Model, spec: &str) -> Result<Vec<f64>, ParamsError> {
    let names = model.sensors.iter().map(|s| s.name.clone()).collect();
    parse_list(model, "--readings", "sensors", names, spec)
}

/// `--params`: a parameter file (a path ending in `.toml`, the `pkm::params_file` format that
/// `pkmc calibrate --out` writes), else a spec of [`parse_params`].
///
/// # Errors
/// [`ParamsError::File`] for an unreadable file or one of another robot or with other
/// slots, else those of [`parse_params`].
pub fn load_params(model: &Model, spec: &str) -> Result<Vec<f64>, ParamsError> {
    let path = spec.trim();
    if !path.ends_with(".toml") {
        return parse_params(model, spec);
    }
    let file_error = |message: String| ParamsError::File {
        path: path.to_owned(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| file_error(e.to_string()))?;
    pkm::params_file::parse_slots(&text, &model.name, &slot_names(model))
        .map_err(|e| file_error(e.to_string()))
}

/// Parameter values from a spec: `nominal` (the model file's values), optionally followed by
/// overrides `NAME=VALUE` (SI units; `l[2]=0.31` sets one element of an array, `l=0.31` all of
/// them), e.g. `nominal,h=0.07,l[1]=0.301`; or exactly `PARAM_SLOTS` plain numbers.
///
/// # Errors
/// [`ParamsError`] for an unknown name, a bad number or a wrong count.
pub fn parse_params(model: &Model, spec: &str) -> Result<Vec<f64>, ParamsError> {
    let mut values = model.nominal_slots();
    let names = slot_names(model);
    let items: Vec<&str> = spec
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if !items.is_empty() && items.iter().all(|s| s.parse::<f64>().is_ok()) {
        if items.len() != values.len() {
            return Err(ParamsError::WrongCount {
                flag: "--params",
                robot: model.name.clone(),
                what: "parameter slots",
                names,
                got: items.len(),
            });
        }
        return items.iter().map(|s| number("--params", s)).collect();
    }
    for (i, item) in items.iter().enumerate() {
        if *item == "nominal" {
            if i == 0 {
                continue;
            }
            return Err(ParamsError::NominalNotFirst);
        }
        let Some((name, value)) = item.split_once('=') else {
            return Err(ParamsError::NotAnOverride((*item).to_owned()));
        };
        let (name, value) = (name.trim(), number("--params", value)?);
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
            return Err(ParamsError::UnknownParameter {
                robot: model.name.clone(),
                name: name.to_owned(),
                names,
            });
        }
        for s in slots {
            if let Some(v) = values.get_mut(s) {
                *v = value;
            }
        }
    }
    Ok(values)
}
