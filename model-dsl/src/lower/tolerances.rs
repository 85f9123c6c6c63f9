//! A parameter's `tolerance` clause: one `(lo, hi)` range of offsets from the nominal value per
//! slot, in SI. Each value is a finite constant of the parameter's dimension; a symmetric `T`
//! is `(-T, T)` with `T > 0`, a range `LO .. HI` needs `LO < HI`. One tolerance is used for
//! every element of an array, a list gives one per element, and a point's applies to each of
//! its x, y and z.

use super::Lowerer;
use super::values::{Value, mentions_a_variable};
use crate::ast::{self, ToleranceBound, ToleranceKind};
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::ParamElement;
use crate::units::Dim;

/// The parameter a tolerance belongs to, as declared.
pub(super) struct ParamShape<'a> {
    /// Its name.
    pub name: &'a ast::Ident,
    /// The dimension of its slots, which the tolerance must have.
    pub dim: Dim,
    /// `Some(n)` for an array of `n` elements.
    pub len: Option<usize>,
    /// Scalar or point elements.
    pub element: ParamElement,
}

/// One element's tolerance, evaluated but not yet checked, with where each value was written.
enum Entry {
    Symmetric(Value, Span),
    Range((Value, Span), (Value, Span)),
}

impl Lowerer<'_> {
    /// The tolerance of each slot of parameter `p` from its clause; `None` if the clause is
    /// wrong (reported: every wrong value of a list, once each).
    pub(super) fn param_tolerance(
        &mut self,
        p: &ParamShape<'_>,
        clause: &ast::Tolerance,
    ) -> Option<Vec<Option<(f64, f64)>>> {
        let entries = self.tolerance_entries(p, clause)?;
        let checked: Vec<Option<(f64, f64)>> = entries
            .into_iter()
            .map(|entry| self.tolerance_entry(p, entry))
            .collect();
        let per_element: Vec<(f64, f64)> = checked.into_iter().collect::<Option<_>>()?;
        let elements = p.len.unwrap_or(1);
        let slots = p.element.slots();
        // One entry for all elements, else exactly one per element (checked).
        let slot_ranges = (0..elements * slots).map(|k| {
            let e = if per_element.len() == 1 { 0 } else { k / slots };
            per_element.get(e).copied()
        });
        Some(slot_ranges.collect())
    }

    /// The clause's entries: one, or one per element of an array (a list written out, or an
    /// array or list constant named as a symmetric tolerance).
    fn tolerance_entries(
        &mut self,
        p: &ParamShape<'_>,
        clause: &ast::Tolerance,
    ) -> Option<Vec<Entry>> {
        let items = match &clause.kind {
            ToleranceKind::Each(ToleranceBound::Symmetric(e)) => {
                let v = self.eval(e);
                match (v, p.len) {
                    (Value::Array(items), Some(_)) => items
                        .into_iter()
                        .map(|v| Entry::Symmetric(v, e.span))
                        .collect(),
                    (Value::Vector(c, d), Some(_)) => c
                        .into_iter()
                        .map(|x| Entry::Symmetric(Value::Scalar(x, d), e.span))
                        .collect(),
                    (v, _) => return Some(vec![Entry::Symmetric(v, e.span)]),
                }
            }
            ToleranceKind::Each(range) => return Some(vec![self.entry(range)]),
            ToleranceKind::PerElement(items) => {
                if p.len.is_none() {
                    self.err(not_an_array(p, clause.span));
                    return None;
                }
                items.iter().map(|b| self.entry(b)).collect::<Vec<_>>()
            }
        };
        let n = p.len.unwrap_or(1);
        if items.len() != n {
            self.err(wrong_entry_count(p, items.len(), n, clause.span));
            return None;
        }
        Some(items)
    }

    fn entry(&mut self, bound: &ToleranceBound) -> Entry {
        match bound {
            ToleranceBound::Symmetric(e) => Entry::Symmetric(self.eval(e), e.span),
            ToleranceBound::Range(lo, hi) => {
                Entry::Range((self.eval(lo), lo.span), (self.eval(hi), hi.span))
            }
        }
    }

    /// One element's `(lo, hi)`; `None` if it is wrong (reported).
    fn tolerance_entry(&mut self, p: &ParamShape<'_>, entry: Entry) -> Option<(f64, f64)> {
        match entry {
            Entry::Symmetric(v, span) => {
                let t = self.tolerance_value(p, v, span)?;
                if t <= 0.0 {
                    self.err(
                        Diagnostic::new(
                            format!("tolerance of `{}` is not positive", p.name.name),
                            span,
                        )
                        .label("a tolerance must be positive")
                        .hint(format!(
                            "`tolerance T` allows offsets from -T to T; an asymmetric tolerance \
                             is a range, e.g. `tolerance -{0} .. {0}`",
                            example(p.dim)
                        )),
                    );
                    return None;
                }
                Some((-t, t))
            }
            Entry::Range((lo, lo_span), (hi, hi_span)) => {
                let l = self.tolerance_value(p, lo, lo_span);
                let h = self.tolerance_value(p, hi, hi_span);
                let (l, h) = (l?, h?);
                if l >= h {
                    self.err(
                        Diagnostic::new(
                            format!("empty tolerance range of `{}`", p.name.name),
                            lo_span.to(hi_span),
                        )
                        .label("the lower offset is not below the upper one")
                        .hint(format!(
                            "write `tolerance LOW .. HIGH` with LOW < HIGH, offsets from the \
                             nominal value, e.g. `tolerance -{0} .. {0}`",
                            example(p.dim)
                        )),
                    );
                    return None;
                }
                Some((l, h))
            }
        }
    }

    /// A tolerance value in SI: a finite constant scalar of the parameter's dimension; `None`
    /// if not (reported).
    fn tolerance_value(&mut self, p: &ParamShape<'_>, v: Value, span: Span) -> Option<f64> {
        let name = &p.name.name;
        let problem = match v {
            Value::Error => return None,
            Value::Scalar(e, d) if d == p.dim => match fold::as_num(&e) {
                Some(x) if x.is_finite() => return Some(x),
                Some(_) => Diagnostic::new(format!("tolerance of `{name}` is not finite"), span)
                    .label("not a finite number"),
                // Numbers only, yet not folded: the product overflowed.
                None if !mentions_a_variable(&e) => {
                    Diagnostic::new(format!("tolerance of `{name}` is not finite"), span)
                        .label("overflows to infinity")
                }
                None => Diagnostic::new(format!("tolerance of `{name}` is not a constant"), span)
                    .label("depends on the pose, a joint or a parameter")
                    .hint("a tolerance is a number with a unit, or a `const`"),
            },
            Value::Scalar(_, d) => Diagnostic::new(
                format!(
                    "tolerance of `{name}` is {}, but `{name}` is {}",
                    describe(d),
                    describe(p.dim)
                ),
                span,
            )
            .label("unit does not match")
            .hint(format!(
                "write the tolerance in the parameter's unit kind, e.g. `tolerance {}`",
                example(p.dim)
            )),
            other => Diagnostic::new(
                format!(
                    "tolerance of `{name}` is {}, expected a scalar {}",
                    other.type_name(),
                    p.dim
                ),
                span,
            )
            .label("not a scalar")
            .hint(
                "a tolerance is one value or a range `LO .. HI`; one per element is a list, \
                 `tolerance [T1, T2, ...]`",
            ),
        };
        let problem = if problem.hint.is_none() {
            problem.hint(format!(
                "a tolerance is a finite number with a unit, e.g. `tolerance {}`",
                example(p.dim)
            ))
        } else {
            problem
        };
        self.err(problem);
        None
    }
}

/// A dimension with its SI unit, for messages: `length (m)`, `angle (rad)`, `dimensionless`.
fn describe(d: Dim) -> String {
    let (name, unit) = (d.to_string(), d.si_unit());
    if unit.is_empty() || name == unit {
        name
    } else {
        format!("{name} ({unit})")
    }
}

/// A small value of dimension `d` as written in a model file, for hints.
fn example(d: Dim) -> String {
    match d {
        Dim::LENGTH => "0.2 mm".to_owned(),
        Dim::ANGLE => "0.1 deg".to_owned(),
        Dim::NONE => "0.01".to_owned(),
        other => format!("0.1 {}", other.si_unit()),
    }
}

/// A tolerance list on a parameter that is not an array.
fn not_an_array(p: &ParamShape<'_>, span: Span) -> Diagnostic {
    let name = &p.name.name;
    let point = match p.element {
        ParamElement::Point => " (a point's tolerance applies to each of x, y and z)",
        ParamElement::Scalar => "",
    };
    Diagnostic::new(
        format!("parameter `{name}` is not an array: it takes one tolerance"),
        span,
    )
    .label("a list of tolerances")
    .hint(format!(
        "give one tolerance, e.g. `tolerance {}`{point}",
        example(p.dim)
    ))
}

/// A tolerance list of `given` entries on an array of `n` elements.
fn wrong_entry_count(p: &ParamShape<'_>, given: usize, n: usize, span: Span) -> Diagnostic {
    let name = &p.name.name;
    let (elements, point) = match p.element {
        ParamElement::Point => ("points", "; a point's applies to each of x, y and z"),
        ParamElement::Scalar => ("elements", ""),
    };
    Diagnostic::new(
        format!("the tolerance of `{name}` lists {given} values, but `{name}` has {n} {elements}"),
        span,
    )
    .label("one tolerance per element")
    .hint(format!(
        "give one tolerance (used for every element) or exactly {n}, in element order{point}"
    ))
}
