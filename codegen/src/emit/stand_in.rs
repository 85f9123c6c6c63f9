//! The stand-in for a model that failed to compile: a trivial model with the failed one's
//! public shape (robot name, pose variables, joints, sensors and parameters, as far as they
//! parsed, and the pose body's frame and the dynamics when the model has them), compiled by
//! the normal pipeline. The macro emits it after the `compile_error!`, so
//! user code written for the real model (`Pose::new` with its arity, the `ParallelRobot`
//! impl for its `N` and `R`, every constant and function) type-checks and the model mistake is
//! the only error reported.

use pkm_dsl::ast::{Expr, ExprKind, File, Stmt, StmtKind};
use std::fmt::Write as _;

/// The public shape of a model, read from its syntax tree.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shape {
    /// Robot name (the module's `NAME`).
    pub name: Option<String>,
    /// Pose variables and whether each is an angle.
    pub pose: Vec<(String, bool)>,
    /// The dependent coordinates (`depends { }`) and whether each is an angle.
    pub dependent: Vec<(String, bool)>,
    /// Joint names (`q1`, ...), in chain order.
    pub joints: Vec<String>,
    /// Sensor names, in declaration order.
    pub sensors: Vec<String>,
    /// Parameters and their array lengths.
    pub params: Vec<(String, Option<usize>)>,
    /// The parameters whose elements are points (written as lists of three, or of lists).
    pub points: Vec<String>,
    /// The first top-level `body NAME = frame(...)`: with angle pose variables, the model's
    /// orientation (`RobotFrame`, `rotation`, `twist_jacobian`, ...).
    pub frame: Option<String>,
    /// Whether the model declares inertial data (a `gravity` statement: `RobotDynamics`).
    pub dynamics: bool,
}

/// The shape of `source` as far as it parses (statements that fail to parse are skipped).
pub fn shape_of(source: &str) -> Shape {
    let mut ignored = Vec::new();
    let tokens = pkm_dsl::lexer::lex(source, &mut ignored);
    let file: File = pkm_dsl::parser::parse(&tokens, &mut ignored);
    let mut shape = Shape::default();
    // Top-level constants, so that `param b[6] = B;` reads as the list `B` names.
    let mut consts: Vec<(&str, &Expr)> = Vec::new();
    for stmt in &file.stmts {
        match &stmt.kind {
            StmtKind::Const { name, value } => consts.push((&name.name, value)),
            StmtKind::Robot { name, .. } => shape.name = Some(name.name.clone()),
            StmtKind::Pose { vars } => {
                shape.pose.extend(
                    vars.iter()
                        .map(|v| (v.name.name.clone(), v.kind.name == "angle")),
                );
            }
            StmtKind::Depends { vars } => {
                shape.dependent.extend(
                    vars.iter()
                        .map(|v| (v.name.name.clone(), v.kind.name == "angle")),
                );
            }
            StmtKind::Param {
                name, len, value, ..
            } => {
                let len = len.and_then(|(n, _)| whole(n));
                let value = match &value.kind {
                    ExprKind::Name(named) => consts
                        .iter()
                        .rev()
                        .find(|(c, _)| *c == named.name)
                        .map_or(value, |(_, v)| *v),
                    _ => value,
                };
                if written_as_points(value, len) {
                    shape.points.push(name.name.clone());
                }
                shape.params.push((name.name.clone(), len));
            }
            StmtKind::Chain { range, body, .. } => chain_shape(&mut shape, *range, body),
            StmtKind::Sensor { name, .. } => shape.sensors.push(name.name.clone()),
            StmtKind::Let {
                name,
                value,
                is_body: true,
            } if shape.frame.is_none()
                && matches!(&value.kind, ExprKind::Call(f, _) if f.name == "frame") =>
            {
                shape.frame = Some(name.name.clone());
            }
            StmtKind::Gravity { .. } => shape.dynamics = true,
            _ => {}
        }
    }
    shape
}

/// Whether a parameter's value (or the constant it names) reads as a point (`[x, y, z]`
/// without a length) or as a list of points (a list of lists with one).
fn written_as_points(value: &Expr, len: Option<usize>) -> bool {
    let ExprKind::List(items) = &value.kind else {
        return false;
    };
    match len {
        None => items.len() == 3 && !items.iter().any(|it| matches!(it.kind, ExprKind::List(_))),
        Some(_) => items.iter().any(|it| matches!(it.kind, ExprKind::List(_))),
    }
}

/// A whole number up to a size any real model stays below, or `None`.
fn whole(v: f64) -> Option<usize> {
    (v.fract() == 0.0 && (1.0..=64.0).contains(&v)).then_some(v as usize)
}

fn chain_shape(shape: &mut Shape, (first, last): (f64, f64), body: &[Stmt]) {
    let (Some(first), Some(last)) = (whole(first), whole(last)) else {
        return;
    };
    for number in first..=last {
        for stmt in body {
            match &stmt.kind {
                StmtKind::Actuator { name, .. } => {
                    shape.joints.push(format!("{}{number}", name.name));
                }
                StmtKind::Sensor { name, chains, .. } => {
                    let on =
                        chains.is_none_or(|((lo, hi), _)| (lo..=hi).contains(&(number as f64)));
                    if on {
                        shape.sensors.push(format!("{}{number}", name.name));
                    }
                }
                _ => {}
            }
        }
    }
}

/// The text of a trivial model with this shape, or `None` when the shape has no pose. The
/// pose decides `N`; joints missing from the shape are named `q1`, `q2`, ...
pub fn stand_in_source(shape: &Shape) -> Option<String> {
    if shape.pose.is_empty() {
        return None;
    }
    let mut s = String::new();
    let _ = writeln!(s, "robot {};", shape.name.as_deref().unwrap_or("robot"));
    let vars: Vec<String> = shape
        .pose
        .iter()
        .map(|(v, angle)| format!("{v}: {};", if *angle { "angle" } else { "length" }))
        .collect();
    let _ = writeln!(s, "pose {{ {} }}", vars.join(" "));
    if !shape.dependent.is_empty() {
        // Each dependent coordinate fixed at zero by an equation of its own.
        let kind = |angle: bool| {
            if angle {
                ("angle", "rad")
            } else {
                ("length", "m")
            }
        };
        let vars: Vec<String> = shape
            .dependent
            .iter()
            .map(|(v, angle)| format!("{v}: {};", kind(*angle).0))
            .collect();
        let _ = writeln!(s, "depends {{ {} }}", vars.join(" "));
        for (v, angle) in &shape.dependent {
            let _ = writeln!(s, "constraint {v} = 0 {};", kind(*angle).1);
        }
    }
    for (name, len) in &shape.params {
        let point = shape.points.contains(name);
        match (len, point) {
            (Some(n), true) => {
                let points = vec!["[1, 1, 1]"; *n].join(", ");
                _ = writeln!(s, "param {name}[{n}] = [{points}];");
            }
            (None, true) => _ = writeln!(s, "param {name} = [1, 1, 1];"),
            (Some(n), false) => _ = writeln!(s, "param {name}[{n}] = 1;"),
            (None, false) => _ = writeln!(s, "param {name} = 1;"),
        }
    }
    let angles: Vec<&String> = shape
        .pose
        .iter()
        .filter(|(_, a)| *a)
        .map(|(v, _)| v)
        .collect();
    if let Some(body) = &shape.frame {
        // Elementary rotations about z, y, x in turn, one per angle (no two neighbours share
        // an axis, so none merge): the pose body, with the model's body name. A pose of
        // lengths alone turns it by its first coordinate in metres (a rotation that depends on
        // the pose is an orientation, whatever the pose's kinds).
        let first_length = shape
            .pose
            .first()
            .map(|(v, _)| format!("{v} / 1 m * 1 rad"));
        let angles: Vec<String> = if angles.is_empty() {
            first_length.into_iter().collect()
        } else {
            angles.iter().map(|v| v.to_string()).collect()
        };
        let factors: Vec<String> = angles
            .iter()
            .enumerate()
            .map(|(k, v)| format!("rot_{}({v})", ["z", "y", "x"][k % 3]))
            .collect();
        _ = writeln!(
            s,
            "body {body} = frame([0 m, 0 m, 0 m], {});",
            factors.join(" * ")
        );
    }
    if shape.dynamics {
        _ = writeln!(s, "gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];");
    }
    let link = if shape.dynamics {
        " link inertia: 1 kg;"
    } else {
        ""
    };
    for (k, (v, angle)) in shape.pose.iter().enumerate() {
        let number = k + 1;
        let joint = shape.joints.get(k).cloned().unwrap_or(format!("q{number}"));
        // The joint's base name: the chain number is appended again by the language.
        let base = joint.strip_suffix(&number.to_string()).unwrap_or(&joint);
        let along = if *angle {
            format!("cos({v}) * 1 m")
        } else {
            v.clone()
        };
        let _ = writeln!(
            s,
            "chain {number} {{ actuator {base} prismatic; closure distance([0 m, 0 m, 0 m], [{along}, 1 m, {base}]) = 3 m; branch max;{link} }}"
        );
    }
    let (first, angle) = &shape.pose[0];
    let resolution = if *angle { "1 deg" } else { "1 mm" };
    for sensor in &shape.sensors {
        let _ = writeln!(
            s,
            "sensor {sensor} {{ measures {first}; resolution {resolution}; }}"
        );
    }
    Some(s)
}
