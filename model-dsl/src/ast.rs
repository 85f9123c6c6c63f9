//! Stage 2 output: the syntax tree of a model file, every node with its span.

use crate::diagnostic::Span;

/// A name and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The text.
    pub name: String,
    /// Where.
    pub span: Span,
}

/// A whole model file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct File {
    /// Top-level statements in source order.
    pub stmts: Vec<Stmt>,
    /// Whether parsing gave up before the end (nesting past [`crate::limits::MAX_DEPTH`]);
    /// such a file is not lowered, so only its syntax errors are reported.
    pub truncated: bool,
}

/// A statement, at top level or inside a chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    /// `///` lines written just before it.
    pub doc: Vec<String>,
    /// What it says.
    pub kind: StmtKind,
    /// The whole statement.
    pub span: Span,
}

/// One entry of `pose { }`: `NAME: KIND` or `NAME: KIND in LO .. HI`.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseDecl {
    /// Variable name.
    pub name: Ident,
    /// Its kind (`length` or `angle`; `?` after a reported syntax error).
    pub kind: Ident,
    /// The physical range `in LO .. HI`, if declared.
    pub range: Option<(Expr, Expr)>,
}

/// A parameter's `tolerance` clause: where its real value is expected, as offsets from the
/// nominal value.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    /// One bound for every element, or one per element of an array.
    pub kind: ToleranceKind,
    /// From the `tolerance` keyword to the end of the clause.
    pub span: Span,
}

/// The forms of a `tolerance` clause.
#[derive(Clone, Debug, PartialEq)]
pub enum ToleranceKind {
    /// `tolerance 0.2 mm` or `tolerance -3 mm .. 10 mm`: the same for every element.
    Each(ToleranceBound),
    /// `tolerance [0.1 mm, -1 mm .. 2 mm, ...]`: one per element of an array.
    PerElement(Vec<ToleranceBound>),
}

/// One tolerance: symmetric or a range of offsets.
#[derive(Clone, Debug, PartialEq)]
pub enum ToleranceBound {
    /// `T`: offsets from -T to T.
    Symmetric(Expr),
    /// `LO .. HI`: offsets from LO to HI.
    Range(Expr, Expr),
}

/// The kinds of statement.
#[derive(Clone, Debug, PartialEq)]
pub enum StmtKind {
    /// `robot NAME "description";`
    Robot {
        /// Robot (and module) name.
        name: Ident,
        /// Optional one-line description.
        description: Option<String>,
    },
    /// `pose { x: length; theta: angle in -45 deg .. 45 deg; }`
    Pose {
        /// The variables, in declaration order.
        vars: Vec<PoseDecl>,
    },
    /// `depends { x: length; psi: angle; }`: pose coordinates the constraints determine.
    Depends {
        /// The dependent coordinates, in declaration order.
        vars: Vec<PoseDecl>,
    },
    /// `passive NAME: KIND [in LO .. HI];`: a passive joint variable the constraints determine.
    Passive {
        /// Its name.
        name: Ident,
        /// `length` or `angle`.
        kind: Ident,
        /// The declared range, if any.
        range: Option<(Expr, Expr)>,
    },
    /// `constraint LHS = RHS;`: one scalar equation, or one per coordinate of two vectors.
    Constraint {
        /// Left side.
        lhs: Expr,
        /// Right side.
        rhs: Expr,
    },
    /// `param NAME[LEN] = VALUE [tolerance T];` (calibratable, a runtime field of `Params`).
    Param {
        /// Name.
        name: Ident,
        /// Array length, if per chain.
        len: Option<(f64, Span)>,
        /// Nominal value: a scalar or a list of LEN scalars.
        value: Expr,
        /// The declared tolerance, if any.
        tolerance: Option<Tolerance>,
    },
    /// `const NAME = VALUE;` (structural, folded at compile time).
    Const {
        /// Name.
        name: Ident,
        /// Value.
        value: Expr,
    },
    /// `let NAME = VALUE;` or `body NAME = VALUE;` (a body must be a frame).
    Let {
        /// Name.
        name: Ident,
        /// Value.
        value: Expr,
        /// Written with `body`.
        is_body: bool,
    },
    /// `chain i in 1..4 { ... }` or `chain 3 { ... }`.
    Chain {
        /// Index variable, if a template.
        var: Option<Ident>,
        /// First and last chain number (inclusive).
        range: (f64, f64),
        /// Span of the range.
        range_span: Span,
        /// Statements of the chain.
        body: Vec<Stmt>,
    },
    /// `actuator q revolute;` or `actuator q prismatic in 600 mm .. 1000 mm resolution 1 um;`
    Actuator {
        /// Joint variable name.
        name: Ident,
        /// `revolute` or `prismatic`.
        kind: Ident,
        /// Optional joint range `in LO .. HI`.
        range: Option<(Expr, Expr)>,
        /// Optional encoder resolution `resolution E` (one count of the joint).
        resolution: Option<Expr>,
    },
    /// `closure distance(A, B) = L;`
    Closure {
        /// Left side (a `distance` call).
        lhs: Expr,
        /// Right side (the length).
        rhs: Expr,
    },
    /// `branch +;` `branch -;` `branch max;` `branch min;`
    Branch {
        /// The branch word.
        which: Ident,
    },
    /// `branch where LHS > RHS;` (or `<`): the root of the closure at which the condition holds.
    BranchWhere {
        /// The sign condition.
        condition: Condition,
    },
    /// `check ikm at [POSE] = [JOINTS] within TOL;`: a reference case the compiler evaluates.
    CheckIkm {
        /// The pose, a list in pose order.
        pose: Expr,
        /// The expected joints, a list in chain order.
        joints: Expr,
        /// The largest accepted difference per joint.
        tolerance: Expr,
    },
    /// `sensor NAME { measures E; ratio E; resolution E; weight E; }`; inside a chain template,
    /// `sensor NAME in 1 { ... }` or `in 1..2` puts it on those chains only.
    Sensor {
        /// Sensor name.
        name: Ident,
        /// Chains of the template that carry it (inclusive), if restricted.
        chains: Option<((f64, f64), Span)>,
        /// Fields in order.
        fields: Vec<(Ident, Expr)>,
    },
    /// `gravity G;`: the gravitational acceleration, a vector (m/s^2) in the base frame.
    Gravity {
        /// The acceleration vector.
        value: Expr,
    },
    /// `mass at P: M;` (a point mass at the point `P`), or `mass BODY: M at C;` and
    /// `mass BODY: M at C inertia I;` (a rigid body fixed to the frame `BODY`, centre of mass
    /// `C` and inertia `I` in that frame).
    Mass {
        /// The body frame it is fixed to; `None` for a point mass at a point.
        body: Option<Ident>,
        /// The mass (kg).
        mass: Expr,
        /// The centre of mass: a point, or (with a body) its coordinates in the body's frame.
        at: Expr,
        /// `[Ixx, Iyy, Izz]` or `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` about the centre of mass, in
        /// the body's axes (kg m^2).
        inertia: Option<Expr>,
    },
    /// `link inertia: I;` or `link inertia: I mass M at C;` (in a chain): the actuated link's
    /// inertia about the motor axis (kg m^2; the carriage mass in kg for a prismatic actuator),
    /// and optionally its mass and centre of mass `C`, which only weigh.
    Link {
        /// Inertia about the actuator axis (or the carriage mass).
        inertia: Expr,
        /// The link's mass and centre of mass, for its weight.
        weight: Option<(Expr, Expr)>,
        /// The motor's rotor inertia and the gear ratio between rotor and joint
        /// (`rotor J gear n`): the rotor adds `n^2 J` to the link inertia.
        rotor: Option<(Expr, Expr)>,
    },
    /// `friction viscous V coulomb C;` (in a chain; either part may be left out).
    Friction {
        /// Viscous coefficient (N m s/rad, or N s/m for a prismatic actuator).
        viscous: Option<Expr>,
        /// Coulomb friction (N m, or N).
        coulomb: Option<Expr>,
    },
    /// A statement that failed to parse (already reported).
    Error,
}

/// `LHS > RHS` or `LHS < RHS`.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// Left side.
    pub lhs: Expr,
    /// The comparison.
    pub comparison: Comparison,
    /// Right side.
    pub rhs: Expr,
    /// The whole condition.
    pub span: Span,
}

/// The comparisons of a sign condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Comparison {
    /// `>`
    Greater,
    /// `<`
    Less,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where.
    pub span: Span,
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^` (integer exponent)
    Pow,
}

/// Expression kinds.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A plain number.
    Number(f64),
    /// A number with a unit, e.g. `300 mm`.
    Quantity(f64, Ident),
    /// A name.
    Name(Ident),
    /// `-e`
    Neg(Box<Expr>),
    /// `a op b`
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `f(args)`
    Call(Ident, Vec<Expr>),
    /// `[a, b, c]`: a vector when it holds three scalars of one dimension, else an array.
    List(Vec<Expr>),
    /// `a[i]` (1-based).
    Index(Box<Expr>, Box<Expr>),
    /// `a.field`
    Field(Box<Expr>, Ident),
    /// A parse error (already reported).
    Error,
}
