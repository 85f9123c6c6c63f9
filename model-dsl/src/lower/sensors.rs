//! Redundant sensors: the measured quantity, ratio, resolution and weight of each.

use super::Lowerer;
use super::values::Value;
use crate::ast;
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::{ExprRef, Sensor};
use crate::units::Dim;

/// The fields of a sensor statement, once each was checked on its own.
struct SensorFields {
    measured: Option<(ExprRef, Dim)>,
    ratio: f64,
    resolution: Option<(f64, Dim, Span)>,
    weight: f64,
}

impl Lowerer<'_> {
    /// A sensor inside a chain template: lowered for chain `number` if its `in` range (if any)
    /// holds that chain.
    pub(super) fn chain_sensor(
        &mut self,
        stmt: &ast::Stmt,
        name: &ast::Ident,
        chains: &Option<((f64, f64), Span)>,
        fields: &[(ast::Ident, ast::Expr)],
        number: usize,
    ) {
        let on_this_chain = match chains {
            Some(((a, b), span)) => {
                if a.fract() != 0.0 || b.fract() != 0.0 || b < a {
                    self.err(
                        Diagnostic::new(
                            "sensor chains must be whole numbers in increasing order",
                            *span,
                        )
                        .label("bad chain range")
                        .hint("write `sensor s in 1 { ... }` or `in 1..2`"),
                    );
                    false
                } else {
                    (*a..=*b).contains(&(number as f64))
                }
            }
            None => true,
        };
        if on_this_chain {
            self.sensor(stmt, name, fields, Some(number));
        }
    }

    /// A sensor statement; `chain` is the number of the chain a template sensor is lowered for,
    /// appended to its name.
    pub(super) fn sensor(
        &mut self,
        stmt: &ast::Stmt,
        name: &ast::Ident,
        fields: &[(ast::Ident, ast::Expr)],
        chain: Option<usize>,
    ) {
        if !self.check_field_name(name, "sensor") {
            return;
        }
        let full = match chain {
            Some(n) => format!("{}{n}", name.name),
            None => name.name.clone(),
        };
        if self.model.sensors.iter().any(|s| s.name == full) {
            self.err(
                Diagnostic::new(format!("sensor `{full}` is already declared"), name.span)
                    .label("duplicate sensor")
                    .hint("give each sensor its own name"),
            );
            return;
        }
        let Some(SensorFields {
            measured,
            ratio,
            resolution,
            weight,
        }) = self.sensor_fields(fields)
        else {
            return;
        };
        let Some((measured, dim)) = measured else {
            self.err(
                Diagnostic::new(format!("sensor `{full}` measures nothing"), name.span)
                    .label("no `measures` field")
                    .hint("say what it reads: `measures theta;`"),
            );
            return;
        };
        let Some(resolution) = resolution else {
            self.err(
                Diagnostic::new(format!("sensor `{full}` has no resolution"), name.span)
                    .label("no `resolution` field")
                    .hint("give one count of the reading: `resolution 360 deg / 14400;`"),
            );
            return;
        };
        let (resolution, res_dim, res_span) = resolution;
        if res_dim != dim && res_dim != Dim::NONE {
            self.err(
                Diagnostic::new(
                    format!("resolution is {res_dim} but the sensor measures {dim}"),
                    res_span,
                )
                .label("unit does not match")
                .hint("the resolution is in the reading's unit"),
            );
            return;
        }
        if !measured.moves_with_pose() && !measured.uses_any_joint() {
            self.err(
                Diagnostic::new(format!("sensor `{full}` depends on nothing"), name.span)
                    .label("its reading is a constant")
                    .hint(
                        "a sensor measures an expression of the pose, the joints or passive joints",
                    ),
            );
            return;
        }
        self.model.sensors.push(Sensor {
            name: full,
            doc: stmt.doc.clone(),
            measured,
            dim,
            ratio,
            resolution,
            weight,
            span: name.span,
        });
    }

    /// Check each field on its own; `None` if any was wrong (all are reported).
    fn sensor_fields(&mut self, fields: &[(ast::Ident, ast::Expr)]) -> Option<SensorFields> {
        let mut out = SensorFields {
            measured: None,
            ratio: 1.0,
            resolution: None,
            weight: 1.0,
        };
        let mut ok = true;
        let mut seen: Vec<&str> = Vec::new();
        for (field, value) in fields {
            if seen.contains(&field.name.as_str()) {
                self.err(
                    Diagnostic::new(
                        format!("sensor field `{}` given twice", field.name),
                        field.span,
                    )
                    .label("duplicate field")
                    .hint("keep one"),
                );
                ok = false;
                continue;
            }
            seen.push(&field.name);
            ok &= self.sensor_field(&mut out, field, value);
        }
        ok.then_some(out)
    }

    /// Check one field into `out`; false if it is wrong.
    fn sensor_field(
        &mut self,
        out: &mut SensorFields,
        field: &ast::Ident,
        value: &ast::Expr,
    ) -> bool {
        let v = self.eval(value);
        if matches!(v, Value::Error) {
            return false;
        }
        match field.name.as_str() {
            "measures" => match v {
                Value::Scalar(e, d) => {
                    out.measured = Some((e, d));
                    true
                }
                other => {
                    let t = other.type_name();
                    self.err(
                        Diagnostic::new(
                            format!("a sensor measures a scalar, found {t}"),
                            value.span,
                        )
                        .label("expected a scalar")
                        .hint("measure one component, e.g. `dot(D, ez)` or `norm(A - B)`"),
                    );
                    false
                }
            },
            "ratio" | "resolution" | "weight" => {
                let Some((x, d)) = self.constant_scalar(&v, value.span, &field.name) else {
                    return false;
                };
                self.numeric_sensor_field(out, &field.name, x, d, value.span)
            }
            other => {
                self.err(
                    Diagnostic::new(format!("unknown sensor field `{other}`"), field.span)
                        .label("not a sensor field")
                        .hint("sensor fields are measures, ratio, resolution and weight"),
                );
                false
            }
        }
    }

    /// `ratio`, `resolution` or `weight` with constant value `x` of dimension `d`.
    fn numeric_sensor_field(
        &mut self,
        out: &mut SensorFields,
        field: &str,
        x: f64,
        d: Dim,
        span: Span,
    ) -> bool {
        let problem = match field {
            "ratio" => {
                out.ratio = x;
                if d != Dim::NONE {
                    Some(
                        Diagnostic::new(format!("ratio has dimension {d}"), span)
                            .label("expected a plain number")
                            .hint("an amplification ratio is dimensionless, e.g. `ratio 4;`"),
                    )
                } else if x == 0.0 {
                    Some(Diagnostic::new("ratio is zero", span).label("the reading would not move").hint("give the amplification from the measured quantity to the reading, e.g. `ratio 4;`"))
                } else {
                    None
                }
            }
            "resolution" => {
                out.resolution = Some((x, d, span));
                (x <= 0.0).then(|| {
                    Diagnostic::new("resolution must be positive", span)
                        .label("zero or negative")
                        .hint("give one count of the reading, e.g. `resolution 360 deg / 14400;`")
                })
            }
            _ => {
                out.weight = x;
                (d != Dim::NONE || x <= 0.0).then(|| {
                    Diagnostic::new("weight must be a positive number", span)
                        .label("bad weight")
                        .hint("weights are dimensionless and positive (default 1)")
                })
            }
        };
        match problem {
            Some(d) => {
                self.err(d);
                false
            }
            None => true,
        }
    }

    pub(super) fn constant_scalar(
        &mut self,
        v: &Value,
        span: Span,
        what: &str,
    ) -> Option<(f64, Dim)> {
        if let Value::Scalar(e, d) = v
            && let Some(x) = fold::as_num(e)
        {
            return Some((x, *d));
        }
        self.err(
            Diagnostic::new(format!("sensor {what} must be a constant number"), span)
                .label("not a constant")
                .hint("write a number with its unit, e.g. `0.025 deg`"),
        );
        None
    }
}
