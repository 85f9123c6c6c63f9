//! Inertial data: `gravity`, `mass` (point masses and rigid bodies), `link` and `friction`,
//! lowered into [`crate::ir::Inertia`] with their dimensions checked.

use super::Lowerer;
use super::values::Value;
use crate::ast::{self, StmtKind};
use crate::diagnostic::{Diagnostic, Span};
use crate::fold;
use crate::ir::{ActuatorKind, ExprRef, Friction, LinkInertia, PointMass, RotationalInertia};
use crate::units::Dim;

/// Viscous friction of a revolute motor, N m s/rad.
const ROTARY_VISCOUS: Dim = Dim::of(2, -1, 1, -1);
/// Viscous friction of a prismatic actuator, N s/m.
const LINEAR_VISCOUS: Dim = Dim::of(0, 0, 1, -1);

/// A `link` statement's parts: the inertia, the weight (`mass M at C`) and the rotor (`rotor J
/// gear n`).
struct Link<'a> {
    inertia: &'a ast::Expr,
    weight: Option<&'a (ast::Expr, ast::Expr)>,
    rotor: Option<&'a (ast::Expr, ast::Expr)>,
}

/// The chain a statement is in: its 0-based index and its actuator kind, once declared.
type InChain = Option<(usize, Option<ActuatorKind>)>;

impl Lowerer<'_> {
    /// Lower one inertial statement, at top level (`chain` = `None`) or in a chain.
    pub(super) fn inertia_statement(&mut self, s: &ast::Stmt, chain: InChain) {
        match &s.kind {
            StmtKind::Gravity { value } => match chain {
                None => self.gravity(s.span, value),
                Some(_) => self.err(
                    Diagnostic::new("`gravity` inside a chain", s.span)
                        .label("top-level only")
                        .hint("declare gravity once, outside the chains"),
                ),
            },
            StmtKind::Mass {
                body,
                mass,
                at,
                inertia,
            } => self.mass(s.span, body.as_ref(), mass, at, inertia.as_ref()),
            StmtKind::Link {
                inertia,
                weight,
                rotor,
            } => {
                if let Some((index, kind)) = self.chain_with_actuator(s, chain) {
                    let link = Link {
                        inertia,
                        weight: weight.as_ref(),
                        rotor: rotor.as_ref(),
                    };
                    self.link(s.span, index, kind, &link);
                }
            }
            StmtKind::Friction { viscous, coulomb } => {
                if let Some((index, kind)) = self.chain_with_actuator(s, chain) {
                    self.friction(s.span, index, kind, viscous.as_ref(), coulomb.as_ref());
                }
            }
            _ => {}
        }
    }

    /// Every inertial model needs gravity (even zero), so that none is forgotten silently.
    pub(super) fn finish_inertia(&mut self) {
        let inertia = &self.model.inertia;
        if inertia.gravity.is_none() && inertia.is_declared() {
            let span = inertia
                .points
                .first()
                .map_or_else(|| Span::new(0, 0), |p| p.span);
            self.err(
                Diagnostic::new("the model declares masses but no gravity", span)
                    .label("masses declared here")
                    .hint("add `gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];` (or a zero vector)"),
            );
        }
    }

    /// The chain of a `link` or `friction` statement, whose actuator must come first.
    fn chain_with_actuator(
        &mut self,
        s: &ast::Stmt,
        chain: InChain,
    ) -> Option<(usize, ActuatorKind)> {
        let word = if matches!(s.kind, StmtKind::Link { .. }) {
            "link"
        } else {
            "friction"
        };
        match chain {
            Some((index, Some(kind))) => Some((index, kind)),
            Some((_, None)) => {
                self.err(
                    Diagnostic::new(format!("`{word}` before the chain's actuator"), s.span)
                        .label("no actuator yet")
                        .hint("declare `actuator q revolute;` first: it sets the units"),
                );
                None
            }
            None => {
                self.err(
                    Diagnostic::new(format!("`{word}` outside a chain"), s.span)
                        .label("only allowed inside `chain { }`")
                        .hint("it describes one chain's motor: move it into the chain"),
                );
                None
            }
        }
    }

    fn gravity(&mut self, span: Span, value: &ast::Expr) {
        if let Some((_, first)) = &self.model.inertia.gravity {
            let first = *first;
            self.err(
                Diagnostic::new("gravity declared twice", span)
                    .label("second declaration")
                    .hint(format!(
                        "keep one `gravity` statement (the first is at byte {})",
                        first.start
                    )),
            );
            return;
        }
        let g = match self.eval(value) {
            Value::Vector(c, Dim::ACCELERATION) => Some(c),
            Value::Error => None,
            other => {
                self.wrong_inertial_value(
                    value.span,
                    &other,
                    "a vector of accelerations",
                    "write `gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];`",
                );
                None
            }
        };
        let g = g.filter(|g| self.constant_in_motion(value.span, "gravity", g));
        // A refused gravity still counts as declared (the model is refused anyway), so that
        // "no gravity" does not follow its own error.
        let g = g.unwrap_or_else(|| [0, 1, 2].map(|_| fold::num(0.0)));
        self.model.inertia.gravity = Some((g, span));
    }

    fn mass(
        &mut self,
        span: Span,
        body: Option<&ast::Ident>,
        mass: &ast::Expr,
        at: &ast::Expr,
        inertia: Option<&ast::Expr>,
    ) {
        let m = self.inertial_scalar(mass, &[Dim::MASS], "a mass", "e.g. `0.15 kg`");
        let Some(body) = body else {
            if let (Some(m), Some(at)) = (m, self.point(at)) {
                self.model
                    .inertia
                    .points
                    .push(PointMass { mass: m, at, span });
            }
            return;
        };
        let frame = self.name(body);
        let (origin, rot) = match frame {
            Value::Frame { origin, rot, .. } => (origin, rot),
            Value::Error => return,
            other => {
                self.wrong_inertial_value(
                    body.span,
                    &other,
                    "a body frame",
                    "a rigid body is fixed to a `body` declared with frame() or pivot()",
                );
                return;
            }
        };
        let local = self.point(at);
        let inertia = inertia.and_then(|e| self.inertia_tensor(e));
        let (Some(m), Some(local)) = (m, local) else {
            return;
        };
        let offset = rot.apply(&local);
        let com = [0, 1, 2].map(|i| fold::add(&origin[i], &offset[i]));
        self.model.inertia.points.push(PointMass {
            mass: m,
            at: com,
            span,
        });
        if let Some(inertia) = inertia {
            let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                .map(|e| rot.apply(&e.map(fold::num)));
            // Row i, column j of R is component i of the rotated axis j.
            let rotation = std::array::from_fn(|k| axes[k % 3][k / 3].clone());
            self.model.inertia.rotations.push(RotationalInertia {
                rotation,
                inertia,
                span,
            });
        }
    }

    /// `[Ixx, Iyy, Izz]` or `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` (kg m^2).
    fn inertia_tensor(&mut self, e: &ast::Expr) -> Option<[ExprRef; 6]> {
        let hint = "write `inertia [Ixx, Iyy, Izz]` or `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` in kg m^2";
        let entries: Vec<ExprRef> = match self.eval(e) {
            Value::Vector(c, Dim::INERTIA) => c.to_vec(),
            Value::Array(items) if items.len() == 6 => {
                let mut out = Vec::new();
                for item in items {
                    match item {
                        Value::Scalar(x, Dim::INERTIA) => out.push(x),
                        Value::Error => return None,
                        other => {
                            self.wrong_inertial_value(e.span, &other, "moments of inertia", hint);
                            return None;
                        }
                    }
                }
                out
            }
            Value::Error => return None,
            other => {
                self.wrong_inertial_value(e.span, &other, "moments of inertia", hint);
                return None;
            }
        };
        if !self.constant_in_motion(e.span, "an inertia", &entries) {
            return None;
        }
        let zero = fold::num(0.0);
        Some(std::array::from_fn(|k| {
            entries.get(k).cloned().unwrap_or_else(|| zero.clone())
        }))
    }

    fn link(&mut self, span: Span, chain: usize, kind: ActuatorKind, link: &Link<'_>) {
        let (dim, what) = match kind {
            ActuatorKind::Revolute => (Dim::INERTIA, "e.g. `0.02 kg m^2` about the motor axis"),
            ActuatorKind::Prismatic => (Dim::MASS, "the carriage's mass, e.g. `0.5 kg`"),
        };
        let inertia = self.inertial_scalar(link.inertia, &[dim], "a link inertia", what);
        let reflected = link.rotor.map(|(j, n)| self.rotor(kind, j, n));
        let inertia = match (inertia, reflected) {
            (Some(link), None) => Some(link),
            (Some(link), Some(Some(rotor))) => Some(fold::add(&link, &rotor)),
            _ => None,
        };
        if let Some(inertia) = inertia {
            self.model.inertia.links.push(LinkInertia {
                chain,
                inertia,
                span,
            });
        }
        if let Some((mass, at)) = link.weight {
            let m = self.inertial_scalar(mass, &[Dim::MASS], "a mass", "e.g. `0.3 kg`");
            if let (Some(mass), Some(at)) = (m, self.point(at)) {
                self.model
                    .inertia
                    .weights
                    .push(PointMass { mass, at, span });
            }
        }
    }

    /// `n^2 J`, the rotor inertia `J` (kg m^2) seen at the joint through the gear ratio `n`
    /// (rotor turns per joint turn, a number; or per metre of a prismatic joint, in rad/m or
    /// 1/m), as a joint inertia (kg m^2) or a carriage mass (kg).
    fn rotor(&mut self, kind: ActuatorKind, j: &ast::Expr, n: &ast::Expr) -> Option<ExprRef> {
        let j = self.inertial_scalar(j, &[Dim::INERTIA], "a rotor inertia", "e.g. `1e-5 kg m^2`");
        let (dims, hint): (&[Dim], &str) = match kind {
            ActuatorKind::Revolute => (&[Dim::NONE], "rotor turns per joint turn, e.g. `20`"),
            ActuatorKind::Prismatic => (
                &[Dim::of(-1, 1, 0, 0), Dim::of(-1, 0, 0, 0)],
                "rotor angle per joint travel, e.g. `2 * 3.14159 / 5 mm` for a 5 mm lead (1/m)",
            ),
        };
        let n = self.inertial_scalar(n, dims, "a gear ratio", hint)?;
        Some(fold::mul(&fold::mul(&n, &n), &j?))
    }

    fn friction(
        &mut self,
        span: Span,
        chain: usize,
        kind: ActuatorKind,
        viscous: Option<&ast::Expr>,
        coulomb: Option<&ast::Expr>,
    ) {
        let (viscous_dims, coulomb_dim, hint): (&[Dim], Dim, &str) = match kind {
            ActuatorKind::Revolute => (
                &[ROTARY_VISCOUS, Dim::TORQUE.times(Dim::TIME)],
                Dim::TORQUE,
                "a revolute motor's friction is in `N m s/rad` (viscous) and `N m` (Coulomb)",
            ),
            ActuatorKind::Prismatic => (
                &[LINEAR_VISCOUS],
                Dim::FORCE,
                "a prismatic actuator's friction is in `N s/m` (viscous) and `N` (Coulomb)",
            ),
        };
        let part = |cx: &mut Self, e: Option<&ast::Expr>, dims: &[Dim], what| match e {
            Some(e) => cx.inertial_scalar(e, dims, what, hint),
            None => Some(fold::num(0.0)),
        };
        let v = part(self, viscous, viscous_dims, "a viscous friction");
        let c = part(self, coulomb, &[coulomb_dim], "a Coulomb friction");
        if let (Some(viscous), Some(coulomb)) = (v, c) {
            self.model.inertia.friction.push(Friction {
                chain,
                viscous,
                coulomb,
                span,
            });
        }
    }

    /// A scalar of one of `dims` that does not depend on the pose or the joints.
    fn inertial_scalar(
        &mut self,
        e: &ast::Expr,
        dims: &[Dim],
        what: &str,
        hint: &str,
    ) -> Option<ExprRef> {
        match self.eval(e) {
            Value::Scalar(x, d) if dims.contains(&d) => self
                .constant_in_motion(e.span, what, std::slice::from_ref(&x))
                .then_some(x),
            Value::Error => None,
            other => {
                self.wrong_inertial_value(e.span, &other, what, hint);
                None
            }
        }
    }

    /// Whether none of `values` moves with the pose or the joints (reported if one does).
    fn constant_in_motion(&mut self, span: Span, what: &str, values: &[ExprRef]) -> bool {
        let moves = values
            .iter()
            .any(|x| x.moves_with_pose() || x.uses_any_joint());
        if moves {
            self.err(
                Diagnostic::new(format!("{what} that moves with the robot"), span)
                    .label("depends on the pose or a joint")
                    .hint("inertial data are constants or parameters; positions go after `at`"),
            );
        }
        !moves
    }

    fn wrong_inertial_value(&mut self, span: Span, found: &Value, expected: &str, hint: &str) {
        let t = found.type_name();
        self.err(
            Diagnostic::new(format!("expected {expected}, found {t}"), span)
                .label("wrong type or unit")
                .hint(hint.to_string()),
        );
    }
}

#[cfg(test)]
mod tests {
    use crate::ir::{Expr, Model};

    fn compile(extra_top: &str, extra_chain: &str) -> Model {
        let src = format!(
            "robot tiny;\npose {{ x: length; z: length; }}\nparam l = 200 mm;\nparam m = 150 g;\n\
             param I = 200 g mm^2;\n{extra_top}\n\
             chain i in 1..2 {{\n let P = [(2 * i - 3) * 150 mm, 0 mm, 0 mm];\n actuator q revolute;\n\
             let B = P + l * [cos(q), 0, -sin(q)];\n closure distance([x, 0 mm, z], B) = 400 mm;\n branch +;\n\
             {extra_chain}\n}}\n"
        );
        crate::compile(&src).unwrap_or_else(|d| panic!("{}", d.render("tiny", &src)))
    }

    #[test]
    fn params_reach_the_inertial_data() {
        let model = compile(
            "gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];",
            "mass at B: m / 2;\nlink inertia: I mass 2 * m at P;\nfriction viscous 0.01 N m s/rad;",
        );
        let inertia = &model.inertia;
        assert_eq!((inertia.points.len(), inertia.weights.len()), (2, 2));
        assert_eq!((inertia.links.len(), inertia.friction.len()), (2, 2));
        // The masses and the link inertia stay expressions of the params `m` (slot 1) and `I`.
        let nominal = |e: &Expr| model.nominal_value(e);
        assert_eq!(nominal(&inertia.points[0].mass), Some(0.075));
        assert!(!matches!(*inertia.points[0].mass, Expr::Num(_)));
        let i = nominal(&inertia.links[1].inertia).unwrap_or(f64::NAN);
        assert!((i - 2e-7).abs() < 1e-20, "{i}");
        assert_eq!(nominal(&inertia.friction[0].viscous), Some(0.01));
        assert_eq!(nominal(&inertia.friction[0].coulomb), Some(0.0));
        let g = inertia.gravity.as_ref().map(|(g, _)| nominal(&g[2]));
        assert_eq!(g, Some(Some(-9.81)));
    }

    #[test]
    fn a_rotor_adds_its_inertia_through_the_gear_squared() {
        let model = compile(
            "gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];\nparam J = 2e-5 kg m^2;",
            "link inertia: 0.01 kg m^2 rotor J gear 20;",
        );
        let link = &model.inertia.links[0].inertia;
        let i = model.nominal_value(link).unwrap_or(f64::NAN);
        // 0.01 + 20^2 * 2e-5 = 0.018 kg m^2, and the rotor's `J` stays a parameter.
        assert!((i - 0.018).abs() < 1e-15, "{i}");
        assert!(!matches!(**link, Expr::Num(_)));
    }

    #[test]
    fn a_rigid_body_turns_with_its_frame() {
        let model = compile(
            "gravity [0 m/s^2, 0 m/s^2, 0 m/s^2];\nbody top = frame([x, 0 mm, z], rot_z(30 deg));\n\
             mass top: 1 kg at [100 mm, 0 mm, 0 mm] inertia [1 kg m^2, 2 kg m^2, 3 kg m^2];",
            "",
        );
        let inertia = &model.inertia;
        assert_eq!((inertia.points.len(), inertia.rotations.len()), (1, 1));
        let r = &inertia.rotations[0].rotation;
        let c = 30f64.to_radians().cos();
        let s = 30f64.to_radians().sin();
        // Row-major rot_z(30 deg).
        let expected = [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0];
        for (e, want) in r.iter().zip(expected) {
            let got = model.nominal_value(e).unwrap_or(f64::NAN);
            assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        }
        // The centre of mass is the frame's origin plus R (100 mm, 0, 0): y = 0.1 sin 30 deg.
        let y = model
            .nominal_value(&inertia.points[0].at[1])
            .unwrap_or(f64::NAN);
        assert!((y - 0.1 * s).abs() < 1e-15, "{y}");
    }

    #[test]
    fn a_model_without_inertial_data_has_none() {
        assert!(!compile("", "").inertia.is_declared());
    }
}
