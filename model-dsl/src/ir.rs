//! Stage 3 output: the validated model. Names are resolved, chain templates expanded, units
//! converted to SI and vectors split into scalar expressions; what remains is what the
//! kinematic derivation needs.

use crate::diagnostic::Span;
use crate::op::Op;
use crate::units::Dim;
use std::collections::{HashMap, HashSet};
use std::rc::Rc;

/// A shared scalar expression.
pub type ExprRef = Rc<Expr>;

/// Scalar expression over the pose, the joints and the calibratable parameters (all SI).
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A constant (finite).
    Num(f64),
    /// Pose variable, by index into [`Model::pose`].
    Pose(usize),
    /// Joint variable of the chain with this 0-based index.
    Joint(usize),
    /// Calibratable parameter slot (see [`Param::first_slot`]).
    Param(usize),
    /// Implicit unknown, by index into [`Model::implicit`]: a dependent pose coordinate or a
    /// passive joint variable, a function of the pose that the [`Model::constraints`] define.
    Implicit(usize),
    /// A unary operation of the operation table ([`Op::arity`] 1).
    Unary(Op, ExprRef),
    /// A binary operation of the operation table ([`Op::arity`] 2).
    Binary(Op, ExprRef, ExprRef),
}

impl Expr {
    /// The operation at the root of this expression and its operands (`None` for leaves).
    pub fn operation(&self) -> Option<(Op, [Option<&ExprRef>; 2])> {
        match self {
            Expr::Num(_) | Expr::Pose(_) | Expr::Joint(_) | Expr::Param(_) | Expr::Implicit(_) => {
                None
            }
            Expr::Unary(op, a) => Some((*op, [Some(a), None])),
            Expr::Binary(op, a, b) => Some((*op, [Some(a), Some(b)])),
        }
    }

    /// The node applying `op` to `a` (and `b` for binary operations), without folding (see
    /// [`crate::fold`] for the folding constructors).
    pub fn apply(op: Op, a: ExprRef, b: ExprRef) -> Expr {
        if op.arity() == 1 {
            Expr::Unary(op, a)
        } else {
            Expr::Binary(op, a, b)
        }
    }

    /// Visit every distinct leaf node once, calling `f` on pose, joint and parameter
    /// references. Shared subtrees are walked once, so the cost is linear in the DAG.
    pub fn for_each_leaf(&self, f: &mut dyn FnMut(&Expr)) {
        // Explicit stack: expressions may be deep.
        let mut seen: HashSet<*const Expr> = HashSet::new();
        let mut stack: Vec<&Expr> = vec![self];
        while let Some(e) = stack.pop() {
            match e.operation() {
                None => f(e),
                Some((_, args)) => stack.extend(
                    args.into_iter()
                        .flatten()
                        .filter(|a| seen.insert(Rc::as_ptr(a)))
                        .map(|a| &**a),
                ),
            }
        }
    }

    /// Whether the expression mentions any pose variable.
    pub fn uses_pose(&self) -> bool {
        let mut found = false;
        self.for_each_leaf(&mut |e| found |= matches!(e, Expr::Pose(_)));
        found
    }

    /// Whether it mentions the pose, directly or through an implicit unknown (a function of it).
    pub fn moves_with_pose(&self) -> bool {
        let mut found = false;
        self.for_each_leaf(&mut |e| found |= matches!(e, Expr::Pose(_) | Expr::Implicit(_)));
        found
    }

    /// The implicit unknowns it mentions, in increasing index order.
    pub fn implicit_unknowns(&self) -> Vec<usize> {
        let mut found = Vec::new();
        self.for_each_leaf(&mut |e| {
            if let Expr::Implicit(k) = e {
                found.push(*k);
            }
        });
        found.sort_unstable();
        found.dedup();
        found
    }

    /// Whether it mentions joint `j`.
    pub fn uses_joint(&self, j: usize) -> bool {
        let mut found = false;
        self.for_each_leaf(&mut |e| found |= matches!(e, Expr::Joint(k) if *k == j));
        found
    }

    /// Whether it mentions any joint.
    pub fn uses_any_joint(&self) -> bool {
        let mut found = false;
        self.for_each_leaf(&mut |e| found |= matches!(e, Expr::Joint(_)));
        found
    }

    /// Value of an expression of parameters, with `param` giving each slot's value; `None` if
    /// it mentions the pose or a joint, or a slot has no value. Each shared node is evaluated
    /// once (post-order with an explicit stack and a memo by address).
    pub fn eval_nominal(&self, param: &dyn Fn(usize) -> Option<f64>) -> Option<f64> {
        self.eval_with(&|leaf| match leaf {
            Expr::Param(k) => param(*k),
            _ => None,
        })
    }

    /// Value of the expression with `leaf` giving the value of each pose, joint and parameter
    /// leaf; `None` if a leaf has no value. Each shared node is evaluated once (post-order
    /// with an explicit stack and a memo by address).
    pub fn eval_with(&self, leaf: &dyn Fn(&Expr) -> Option<f64>) -> Option<f64> {
        let mut value_of: HashMap<*const Expr, f64> = HashMap::new();
        let mut stack: Vec<&Expr> = vec![self];
        while let Some(&e) = stack.last() {
            let key: *const Expr = e;
            if value_of.contains_key(&key) {
                stack.pop();
                continue;
            }
            let value = match e.operation() {
                Some((op, [a, b])) => {
                    let pending: Vec<&Expr> = [a, b]
                        .into_iter()
                        .flatten()
                        .map(|x| &**x)
                        .filter(|x| !value_of.contains_key(&(*x as *const Expr)))
                        .collect();
                    if !pending.is_empty() {
                        stack.extend(pending);
                        continue;
                    }
                    let get = |x: &ExprRef| value_of.get(&Rc::as_ptr(x)).copied();
                    let x = get(a?)?;
                    let y = match b {
                        Some(b) => get(b)?,
                        None => 0.0,
                    };
                    op.eval(x, y)
                }
                None => match e {
                    Expr::Num(v) => *v,
                    other => leaf(other)?,
                },
            };
            stack.pop();
            value_of.insert(key, value);
        }
        value_of.get(&(self as *const Expr)).copied()
    }

    /// Structural equality (what `==` computes), comparing each pair of shared nodes once, so
    /// the cost is linear in the DAGs rather than in their expanded trees.
    pub fn same_as(&self, other: &Expr) -> bool {
        let mut done: HashSet<(*const Expr, *const Expr)> = HashSet::new();
        let mut stack: Vec<(&Expr, &Expr)> = vec![(self, other)];
        while let Some((a, b)) = stack.pop() {
            if !done.insert((a, b)) {
                continue;
            }
            match (a.operation(), b.operation()) {
                (None, None) => {
                    if a != b {
                        return false;
                    }
                }
                (Some((op_a, args_a)), Some((op_b, args_b))) if op_a == op_b => {
                    for (x, y) in args_a.into_iter().zip(args_b) {
                        match (x, y) {
                            (Some(x), Some(y)) if !Rc::ptr_eq(x, y) => stack.push((x, y)),
                            (Some(_), Some(_)) | (None, None) => {}
                            _ => return false,
                        }
                    }
                }
                _ => return false,
            }
        }
        true
    }
}

/// A dependent pose coordinate (`depends { }`) or a passive joint variable (`passive`).
#[derive(Clone, Debug, PartialEq)]
pub struct ImplicitVar {
    /// Name (a passive variable of a chain template gets the chain number appended).
    pub name: String,
    /// Length or angle.
    pub kind: PoseKind,
    /// Declared range (SI), if any: the solve starts at its middle (else at 0) and refuses a
    /// solution outside it.
    pub range: Option<(f64, f64)>,
    /// A `depends { }` coordinate (part of the robot's full pose) rather than a passive joint.
    pub dependent: bool,
    /// Declaration.
    pub span: Span,
}

/// One scalar `constraint` equation, `residual = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// `lhs - rhs` (of one coordinate for a vector constraint), SI.
    pub residual: ExprRef,
    /// Its dimension.
    pub dim: Dim,
    /// The coordinate (0, 1, 2) of a vector constraint, `None` for a scalar one.
    pub component: Option<usize>,
    /// The statement.
    pub span: Span,
}

/// A point in space as three scalar expressions.
pub type Point = [ExprRef; 3];

/// The whole validated model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Robot name (a Rust identifier).
    pub name: String,
    /// One-line description.
    pub description: Option<String>,
    /// Pose variables, in declaration order.
    pub pose: Vec<PoseVar>,
    /// The `pose { }` statement.
    pub pose_span: Span,
    /// Every top-level `body NAME = frame(origin, rotation)` whose rotation depends on the pose
    /// (angles or lengths), in declaration order; [`Model::orientation`] picks the pose's body.
    pub pose_frames: Vec<PoseFrame>,
    /// Calibratable parameters.
    pub params: Vec<Param>,
    /// Number of parameter slots (arrays count one slot per element).
    pub param_slots: usize,
    /// Chains, numbered 1..=n in order.
    pub chains: Vec<Chain>,
    /// Redundant sensors, in declaration order.
    pub sensors: Vec<Sensor>,
    /// Implicit unknowns: the `depends { }` coordinates, then the `passive` variables, in
    /// declaration order ([`Expr::Implicit`] indexes them).
    pub implicit: Vec<ImplicitVar>,
    /// The `constraint` equations, one per scalar (a vector constraint gives three), each
    /// `residual = lhs - rhs`, as many as [`Model::implicit`] (validated).
    pub constraints: Vec<Constraint>,
    /// The `check ikm` reference cases, in declaration order (the first one's pose is the
    /// model's reference pose).
    pub checks: Vec<IkmCheck>,
    /// Inertial data, for the generated dynamics.
    pub inertia: Inertia,
}

impl Model {
    /// The nominal value of every parameter slot, in slot order (a slot no parameter fills,
    /// which validation rules out, is NaN).
    pub fn nominal_slots(&self) -> Vec<f64> {
        let mut slots = vec![f64::NAN; self.param_slots];
        for param in &self.params {
            for (k, &v) in param.nominal.iter().enumerate() {
                if let Some(slot) = slots.get_mut(param.first_slot + k) {
                    *slot = v;
                }
            }
        }
        slots
    }

    /// A pose drawn in the declared pose ranges (else within +-0.5 m and +-1 rad), one
    /// `uniform(lo, hi)` draw per coordinate in declaration order; for probing the model at
    /// build time (the generator is the caller's, so this crate needs none).
    pub fn sample_pose(&self, uniform: &mut dyn FnMut(f64, f64) -> f64) -> Vec<f64> {
        self.pose
            .iter()
            .map(|v| match (v.range, v.kind) {
                (Some((lo, hi)), _) => uniform(lo, hi),
                (None, PoseKind::Length) => uniform(-0.5, 0.5),
                (None, PoseKind::Angle) => uniform(-1.0, 1.0),
            })
            .collect()
    }

    /// The body the pose describes: the one entry of [`Model::pose_frames`], or, when there
    /// are several, the one whose rotation angles are the pose variables themselves (H4's
    /// `bar = frame([x, y, z], rot_z(theta))` rather than its tool's `rot_z(4 * theta)`).
    /// `None` when the model has none (no rotation that depends on the pose, or a rotation not
    /// written as a `frame(...)` body) or when that still leaves several (ambiguous), so no
    /// orientation is derived rather than a wrong one.
    pub fn orientation(&self) -> Option<&PoseFrame> {
        if let [only] = self.pose_frames.as_slice() {
            return Some(only);
        }
        let mut direct = self.pose_frames.iter().filter(|f| {
            f.factors
                .iter()
                .all(|(_, angle)| matches!(**angle, Expr::Pose(_)))
        });
        match (direct.next(), direct.next()) {
            (Some(only), None) => Some(only),
            _ => None,
        }
    }

    /// The `depends { }` coordinates: each one's index into [`Model::implicit`] and the
    /// variable, in declaration order.
    pub fn dependent_coordinates(&self) -> impl Iterator<Item = (usize, &ImplicitVar)> + '_ {
        self.implicit
            .iter()
            .enumerate()
            .filter(|(_, v)| v.dependent)
    }

    /// Value of an expression of parameters at their nominal values; `None` if it mentions
    /// the pose or a joint.
    pub fn nominal_value(&self, e: &Expr) -> Option<f64> {
        if e.uses_pose() || e.uses_any_joint() {
            return None;
        }
        e.eval_nominal(&|slot| {
            self.params
                .iter()
                .find(|p| slot >= p.first_slot && slot < p.first_slot + p.nominal.len())
                .map(|p| p.nominal[slot - p.first_slot])
        })
    }
}

/// A body frame built by `frame(origin, rotation)` from the pose: its origin and its rotation
/// as the product of elementary rotations it was written as.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFrame {
    /// The body's name.
    pub body: String,
    /// Its origin in the fixed frame.
    pub origin: Point,
    /// `R = R_1 R_2 ... R_k`, outermost first: each factor a rotation by an angle expression
    /// about a constant unit axis (`rot_z(yaw) * rot_y(pitch) * rot_x(roll)` is
    /// `[(ez, yaw), (ey, pitch), (ex, roll)]`), neighbours about one axis merged.
    pub factors: Vec<([f64; 3], ExprRef)>,
    /// The `body` statement.
    pub span: Span,
}

/// Translation or rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseKind {
    /// In metres.
    Length,
    /// In radians.
    Angle,
}

impl PoseKind {
    /// The dimension of a variable of this kind.
    pub fn dim(self) -> Dim {
        match self {
            PoseKind::Length => Dim::LENGTH,
            PoseKind::Angle => Dim::ANGLE,
        }
    }
}

/// One pose variable.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseVar {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: PoseKind,
    /// Physical range `(lo, hi)` in SI (m or rad), `lo < hi`, both finite, if declared
    /// (`theta: angle in -45 deg .. 45 deg`). The IKM refuses a pose outside it and the FKM
    /// takes a solution outside it for another assembly mode.
    pub range: Option<(f64, f64)>,
    /// Declaration.
    pub span: Span,
}

/// A calibratable parameter: a scalar or a point, or an array of either (one per chain).
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Name.
    pub name: String,
    /// Doc lines.
    pub doc: Vec<String>,
    /// Dimension, shared by every slot (every coordinate of a point).
    pub dim: Dim,
    /// `Some(n)` for an array of n elements.
    pub len: Option<usize>,
    /// What one element is: a scalar (one slot) or a point (three slots).
    pub element: ParamElement,
    /// Nominal values in SI, one per slot: elements in order, a point's x, y, z together.
    pub nominal: Vec<f64>,
    /// Declared tolerance of each slot (same order as `nominal`): `(lo, hi)`, offsets from the
    /// nominal value in SI, finite with `lo < hi` (`tolerance 0.2 mm` is `(-0.0002, 0.0002)`);
    /// `None` where none is declared. A point element's tolerance is that of each coordinate.
    pub tolerance: Vec<Option<(f64, f64)>>,
    /// First slot in the flat parameter vector.
    pub first_slot: usize,
    /// Declaration.
    pub span: Span,
}

/// What one element of a parameter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamElement {
    /// A scalar: one slot.
    Scalar,
    /// A point or vector (x, y, z): three slots, one per coordinate.
    Point,
}

impl ParamElement {
    /// Slots per element: 1 or 3.
    pub fn slots(self) -> usize {
        match self {
            ParamElement::Scalar => 1,
            ParamElement::Point => 3,
        }
    }
}

/// Coordinate names of a point's slots, in slot order.
pub const POINT_COORDINATES: [&str; 3] = ["x", "y", "z"];

impl Param {
    /// Where slot `k` (0-based, counted from [`Param::first_slot`]) lies: the 0-based array
    /// element (`None` without `[n]`) and the 0-based coordinate (`None` for a scalar).
    pub fn slot_position(&self, k: usize) -> (Option<usize>, Option<usize>) {
        let per = self.element.slots();
        let element = self.len.map(|_| k / per);
        let coordinate = (self.element == ParamElement::Point).then_some(k % per);
        (element, coordinate)
    }

    /// The name of slot `k` as in the generated `PARAM_NAMES`: `h`, `l[2]`, `c.x`, `b[1].y`
    /// (array elements 1-based).
    pub fn slot_name(&self, k: usize) -> String {
        let (element, coordinate) = self.slot_position(k);
        let mut name = self.name.clone();
        if let Some(e) = element {
            name.push_str(&format!("[{}]", e + 1));
        }
        if let Some(c) = coordinate.and_then(|c| POINT_COORDINATES.get(c)) {
            name.push('.');
            name.push_str(c);
        }
        name
    }
}

/// Actuator kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuatorKind {
    /// A motor turning the joint; the joint variable is an angle.
    Revolute,
    /// A linear actuator; the joint variable is a length.
    Prismatic,
}

impl ActuatorKind {
    /// The dimension of the joint variable.
    pub fn dim(self) -> Dim {
        match self {
            ActuatorKind::Revolute => Dim::ANGLE,
            ActuatorKind::Prismatic => Dim::LENGTH,
        }
    }
}

/// Which root of the closure equation the IKM returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Branch {
    /// Revolute: q = atan2(b, a) + acos(c / sqrt(a^2 + b^2)).
    Plus,
    /// Revolute: q = atan2(b, a) - acos(c / sqrt(a^2 + b^2)).
    Minus,
    /// Prismatic: the larger root.
    Max,
    /// Prismatic: the smaller root.
    Min,
}

/// One kinematic chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// 1-based chain number.
    pub number: usize,
    /// Joint variable name in the generated API (e.g. `q1`).
    pub joint_name: String,
    /// Actuator kind.
    pub actuator: ActuatorKind,
    /// Where the actuator is declared.
    pub actuator_span: Span,
    /// Joint range (SI), if declared: the IKM refuses poses that need a joint outside it.
    pub limits: Option<(f64, f64)>,
    /// One count of the joint's encoder (`resolution E`), if declared: SI (rad for a revolute
    /// joint, m for a prismatic one), positive and finite. The kinematics do not use it; it is
    /// the joint step the workspace analysis turns into a tool pose error per count.
    pub joint_resolution: Option<f64>,
    /// Closure: |a - b| = length.
    pub closure_a: Point,
    /// Second point of the closure.
    pub closure_b: Point,
    /// Length of the closure (may depend on the joint, e.g. a prismatic leg).
    pub closure_length: ExprRef,
    /// A general closure `LHS = RHS` (not a distance), as `LHS - RHS`: then the closure is
    /// this residual and the points and length above are zero.
    pub closure_residual: Option<ExprRef>,
    /// Where the closure is declared.
    pub closure_span: Span,
    /// Where the closure's length expression is written.
    pub closure_length_span: Span,
    /// IKM branch.
    pub branch: Branch,
    /// Where the branch is declared.
    pub branch_span: Span,
    /// `branch where ...`: the condition the chosen root must satisfy. Until the code
    /// generator has decided which root it selects, `branch` is the first root (`Plus` or
    /// `Max`).
    pub branch_condition: Option<BranchCondition>,
}

/// A geometric branch choice: the root of the closure at which `value > 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchCondition {
    /// `lhs - rhs` for `lhs > rhs`, `rhs - lhs` for `lhs < rhs` (SI), an expression of the
    /// pose, the parameters and the chain's joint.
    pub value: ExprRef,
    /// Where the condition is written.
    pub span: Span,
}

/// A constant written with a unit in a `check ikm` statement.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// The value in SI.
    pub value: f64,
    /// Its dimension.
    pub dim: Dim,
    /// The unit it was written in (the SI unit if none), to report values in.
    pub unit: String,
    /// SI per written unit.
    pub scale: f64,
    /// Where it is written.
    pub span: Span,
}

/// `check ikm at [pose] = [joints] within tolerance;`: the IKM at the nominal parameters must
/// give these joints at this pose, each within the tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct IkmCheck {
    /// The pose, in pose order.
    pub pose: Vec<Quantity>,
    /// Where the pose list is written.
    pub pose_span: Span,
    /// The expected joints, in chain order.
    pub joints: Vec<Quantity>,
    /// Where the joint list is written.
    pub joints_span: Span,
    /// The largest accepted difference per joint.
    pub tolerance: Quantity,
    /// The whole statement.
    pub span: Span,
}

/// A redundant sensor: reading = ratio * measured(x, q).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// Name (chain sensors get the chain number appended).
    pub name: String,
    /// Doc lines.
    pub doc: Vec<String>,
    /// The measured quantity (SI).
    pub measured: ExprRef,
    /// Its dimension.
    pub dim: Dim,
    /// Amplification ratio from the measured quantity to the reading.
    pub ratio: f64,
    /// Resolution of the reading (SI, reading units).
    pub resolution: f64,
    /// Weight of the sensor's row in the error mapping.
    pub weight: f64,
    /// Declaration.
    pub span: Span,
}

/// The inertial data of a model (`gravity`, `mass`, `link`, `friction`; docs/dynamics.md),
/// all in SI. Empty when the model declares none: the robot then has kinematics only.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Inertia {
    /// Gravitational acceleration in the base frame (m/s^2), and where it is declared.
    pub gravity: Option<(Point, Span)>,
    /// Masses that move and weigh: point masses, and the centres of mass of rigid bodies.
    pub points: Vec<PointMass>,
    /// Masses that only weigh: the links' own mass, whose motion is in their link inertia.
    pub weights: Vec<PointMass>,
    /// The rotational inertia of rigid bodies (their translation is in `points`).
    pub rotations: Vec<RotationalInertia>,
    /// Actuated links' inertia about their axis, per chain that declares one.
    pub links: Vec<LinkInertia>,
    /// Motor friction, per chain that declares it.
    pub friction: Vec<Friction>,
}

impl Inertia {
    /// Whether the model declares any inertial data (then it gets generated dynamics).
    pub fn is_declared(&self) -> bool {
        self.gravity.is_some()
            || !self.points.is_empty()
            || !self.weights.is_empty()
            || !self.rotations.is_empty()
            || !self.links.is_empty()
            || !self.friction.is_empty()
    }
}

/// A mass at a point that may move with the pose and the joints.
#[derive(Clone, Debug, PartialEq)]
pub struct PointMass {
    /// Mass (kg): a constant or an expression of parameters.
    pub mass: ExprRef,
    /// Position in the base frame (m).
    pub at: Point,
    /// Declaration.
    pub span: Span,
}

/// The rotational part of a rigid body: its orientation and its inertia about its centre of
/// mass, in its own axes.
#[derive(Clone, Debug, PartialEq)]
pub struct RotationalInertia {
    /// Rotation matrix of the body's frame in the base frame, row-major.
    pub rotation: [ExprRef; 9],
    /// `Ixx, Iyy, Izz, Ixy, Ixz, Iyz` (kg m^2), in the body's axes.
    pub inertia: [ExprRef; 6],
    /// Declaration.
    pub span: Span,
}

/// An actuated link's inertia about its axis: kg m^2 for a revolute actuator, the moving mass
/// (kg) for a prismatic one.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkInertia {
    /// 0-based chain index.
    pub chain: usize,
    /// The inertia.
    pub inertia: ExprRef,
    /// Declaration.
    pub span: Span,
}

/// A motor's friction: `viscous * qdot + coulomb * sign(qdot)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Friction {
    /// 0-based chain index.
    pub chain: usize,
    /// Viscous coefficient (N m s/rad or N s/m).
    pub viscous: ExprRef,
    /// Coulomb friction (N m or N).
    pub coulomb: ExprRef,
    /// Declaration.
    pub span: Span,
}
