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
    /// `-a`
    Neg(ExprRef),
    /// `a + b`
    Add(ExprRef, ExprRef),
    /// `a - b`
    Sub(ExprRef, ExprRef),
    /// `a * b`
    Mul(ExprRef, ExprRef),
    /// `a / b`
    Div(ExprRef, ExprRef),
    /// `sqrt(a)`
    Sqrt(ExprRef),
    /// `sin(a)`
    Sin(ExprRef),
    /// `cos(a)`
    Cos(ExprRef),
    /// `tan(a)`
    Tan(ExprRef),
    /// `asin(a)`
    Asin(ExprRef),
    /// `acos(a)`
    Acos(ExprRef),
    /// `atan2(y, x)`
    Atan2(ExprRef, ExprRef),
}

impl Expr {
    /// The operation at the root of this expression and its operands (`None` for leaves).
    pub fn operation(&self) -> Option<(Op, [Option<&ExprRef>; 2])> {
        Some(match self {
            Expr::Num(_) | Expr::Pose(_) | Expr::Joint(_) | Expr::Param(_) => return None,
            Expr::Neg(a) => (Op::Neg, [Some(a), None]),
            Expr::Sqrt(a) => (Op::Sqrt, [Some(a), None]),
            Expr::Sin(a) => (Op::Sin, [Some(a), None]),
            Expr::Cos(a) => (Op::Cos, [Some(a), None]),
            Expr::Tan(a) => (Op::Tan, [Some(a), None]),
            Expr::Asin(a) => (Op::Asin, [Some(a), None]),
            Expr::Acos(a) => (Op::Acos, [Some(a), None]),
            Expr::Add(a, b) => (Op::Add, [Some(a), Some(b)]),
            Expr::Sub(a, b) => (Op::Sub, [Some(a), Some(b)]),
            Expr::Mul(a, b) => (Op::Mul, [Some(a), Some(b)]),
            Expr::Div(a, b) => (Op::Div, [Some(a), Some(b)]),
            Expr::Atan2(a, b) => (Op::Atan2, [Some(a), Some(b)]),
        })
    }

    /// The node applying `op` to `a` (and `b` for binary operations), without folding (see
    /// [`crate::fold`] for the folding constructors).
    pub fn apply(op: Op, a: ExprRef, b: ExprRef) -> Expr {
        match op {
            Op::Neg => Expr::Neg(a),
            Op::Add => Expr::Add(a, b),
            Op::Sub => Expr::Sub(a, b),
            Op::Mul => Expr::Mul(a, b),
            Op::Div => Expr::Div(a, b),
            Op::Sqrt => Expr::Sqrt(a),
            Op::Sin => Expr::Sin(a),
            Op::Cos => Expr::Cos(a),
            Op::Tan => Expr::Tan(a),
            Op::Asin => Expr::Asin(a),
            Op::Acos => Expr::Acos(a),
            Op::Atan2 => Expr::Atan2(a, b),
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
                    Expr::Param(k) => param(*k)?,
                    _ => return None,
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
    /// Every top-level `body NAME = frame(origin, rotation)` whose rotation mentions an angle
    /// pose variable, in declaration order; [`Model::orientation`] picks the pose's body.
    pub pose_frames: Vec<PoseFrame>,
    /// Calibratable parameters.
    pub params: Vec<Param>,
    /// Number of parameter slots (arrays count one slot per element).
    pub param_slots: usize,
    /// Chains, numbered 1..=n in order.
    pub chains: Vec<Chain>,
    /// Redundant sensors, in declaration order.
    pub sensors: Vec<Sensor>,
}

impl Model {
    /// The body the pose describes: the one entry of [`Model::pose_frames`], `None` when the
    /// model has none (no rotational pose variable, or a rotation not written as a
    /// `frame(...)` body) or several (ambiguous), so no orientation is derived rather than a
    /// wrong one.
    pub fn orientation(&self) -> Option<&PoseFrame> {
        match self.pose_frames.as_slice() {
            [only] => Some(only),
            _ => None,
        }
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

/// A calibratable parameter (scalar or one value per chain).
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Name.
    pub name: String,
    /// Doc lines.
    pub doc: Vec<String>,
    /// Dimension.
    pub dim: Dim,
    /// `Some(n)` for an array of n values.
    pub len: Option<usize>,
    /// Nominal values in SI (one, or n for an array).
    pub nominal: Vec<f64>,
    /// First slot in the flat parameter vector.
    pub first_slot: usize,
    /// Declaration.
    pub span: Span,
}

/// Actuator kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuatorKind {
    /// A motor turning the joint; the joint variable is an angle.
    Revolute,
    /// A linear actuator; the joint variable is a length.
    Prismatic,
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
    /// Closure: |a - b| = length.
    pub closure_a: Point,
    /// Second point of the closure.
    pub closure_b: Point,
    /// Length of the closure (may depend on the joint, e.g. a prismatic leg).
    pub closure_length: ExprRef,
    /// Where the closure is declared.
    pub closure_span: Span,
    /// Where the closure's length expression is written.
    pub closure_length_span: Span,
    /// IKM branch.
    pub branch: Branch,
    /// Where the branch is declared.
    pub branch_span: Span,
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
