//! Closed-form IKM by recognising the shape of each chain's closure equation in its actuator
//! variable q:
//! - revolute: f is a polynomial of degree <= 2 in (cos q, sin q) whose quadratic part is
//!   k (cos^2 q + sin^2 q), i.e. f = 0 reads a cos q + b sin q = c;
//! - prismatic: f is a polynomial of degree <= 2 in q.
//!
//! The coefficients are graph nodes (functions of pose and parameters), so the emitted IKM is
//! straight-line code plus one square root and one atan2 per revolute chain.

use crate::graph::eval;
use crate::graph::expr::{Graph, Node, NodeId, Terms, Var};
use pkm_dsl::Diagnostic;
use pkm_dsl::ir::{ActuatorKind, Branch, Model};
use pkm_dsl::op::Op;
use pkm_runtime::__private::RootSide;

/// How one chain's joint is computed from the pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChainSolution {
    /// a cos q + b sin q = c; q = atan2(b c +- a s, a c -+ b s) with s = sqrt(a^2 + b^2 - c^2).
    Revolute {
        /// Coefficient of cos q.
        a: NodeId,
        /// Coefficient of sin q.
        b: NodeId,
        /// Right-hand side.
        c: NodeId,
        /// Plus or minus root (the one tried first when `condition` is set).
        branch: Branch,
        /// The value node of a `branch where` condition selected at run time (see
        /// [`crate::passes::reference_check`]): the IKM takes the root at which it is positive.
        condition: Option<NodeId>,
    },
    /// k2 q^2 + k1 q + k0 = 0 with k2 not identically zero.
    Quadratic {
        /// Coefficient of q^2.
        k2: NodeId,
        /// Coefficient of q.
        k1: NodeId,
        /// Constant term.
        k0: NodeId,
        /// Larger or smaller root (the one tried first when `condition` is set).
        branch: Branch,
        /// As for [`ChainSolution::Revolute`].
        condition: Option<NodeId>,
    },
    /// k1 q + k0 = 0.
    Linear {
        /// Coefficient of q.
        k1: NodeId,
        /// Constant term.
        k0: NodeId,
    },
    /// No closed form: `residual(q) = 0` solved at run time inside the joint's declared range
    /// (`pkm::__private::solve_in_range`: a scan, then safeguarded Newton).
    Numeric {
        /// The closure `f(x, p, q)`.
        residual: NodeId,
        /// `df/dq`.
        slope: NodeId,
        /// The joint's declared range (SI).
        range: (f64, f64),
        /// `Plus` / `Max`: the highest root of the range; `Minus` / `Min`: the lowest.
        branch: Branch,
        /// Why no closed form was recognised (for the compiler's note).
        reason: NoClosedForm,
    },
}

impl ChainSolution {
    /// The root tried first, and the value node of a condition selecting it at run time.
    pub fn branch(&self) -> Option<(Branch, Option<NodeId>)> {
        match *self {
            ChainSolution::Revolute {
                branch, condition, ..
            }
            | ChainSolution::Quadratic {
                branch, condition, ..
            } => Some((branch, condition)),
            ChainSolution::Linear { .. } | ChainSolution::Numeric { .. } => None,
        }
    }

    /// The same solve with `branch` as its root and `condition` as its run-time selection.
    pub fn with_branch(self, branch: Branch, condition: Option<NodeId>) -> ChainSolution {
        match self {
            ChainSolution::Revolute { a, b, c, .. } => ChainSolution::Revolute {
                a,
                b,
                c,
                branch,
                condition,
            },
            ChainSolution::Quadratic { k2, k1, k0, .. } => ChainSolution::Quadratic {
                k2,
                k1,
                k0,
                branch,
                condition,
            },
            linear @ ChainSolution::Linear { .. } => linear,
            ChainSolution::Numeric {
                residual,
                slope,
                range,
                reason,
                ..
            } => ChainSolution::Numeric {
                residual,
                slope,
                range,
                branch,
                reason,
            },
        }
    }

    /// The other root of the same closed form (`+` / `-`, `max` / `min`).
    pub fn other_root(branch: Branch) -> Branch {
        match branch {
            Branch::Plus => Branch::Minus,
            Branch::Minus => Branch::Plus,
            Branch::Max => Branch::Min,
            Branch::Min => Branch::Max,
        }
    }

    /// The coefficient nodes, in the order the closed-form solve reads them: (a, b, c),
    /// (k2, k1, k0) or (k1, k0); none for a numeric chain (its residual depends on q).
    pub fn coefficients(&self) -> Vec<NodeId> {
        match *self {
            ChainSolution::Revolute { a, b, c, .. } => vec![a, b, c],
            ChainSolution::Quadratic { k2, k1, k0, .. } => vec![k2, k1, k0],
            ChainSolution::Linear { k1, k0 } => vec![k1, k0],
            ChainSolution::Numeric { .. } => Vec::new(),
        }
    }

    /// Whether the chain is solved numerically.
    pub fn is_numeric(&self) -> bool {
        matches!(self, ChainSolution::Numeric { .. })
    }

    /// A numeric chain's solve as the back ends print it (`None` for a closed form).
    pub fn numeric(&self) -> Option<NumericSolve> {
        match *self {
            ChainSolution::Numeric {
                residual,
                slope,
                range,
                branch,
                ..
            } => Some(NumericSolve {
                outputs: [residual, slope],
                range,
                side: match branch {
                    Branch::Plus | Branch::Max => RootSide::Highest,
                    Branch::Minus | Branch::Min => RootSide::Lowest,
                },
            }),
            _ => None,
        }
    }
}

/// The documentation sentence on the chains solved numerically (`None` when every chain has
/// a closed form): which, how, and that the op count leaves their residual evaluations out.
pub fn numeric_chains_doc(solutions: &[ChainSolution]) -> Option<String> {
    let numeric: Vec<String> = solutions
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_numeric())
        .map(|(k, _)| (k + 1).to_string())
        .collect();
    let (last, rest) = numeric.split_last()?;
    let chains = if rest.is_empty() {
        format!("Chain {last} has")
    } else {
        format!("Chains {} and {last} have", rest.join(", "))
    };
    Some(format!(
        "{chains} no closed form: each is solved numerically inside its joint's declared range (the closure and its slope evaluated at {} joints from the branch's end of the range, then safeguarded Newton, at most {} steps, in the first bracket; the pose is refused as unreachable when no sign change is found, as not converged when the bracket does not close). The op count leaves these evaluations out.",
        pkm_runtime::__private::SCAN_POINTS,
        pkm_runtime::__private::MAX_REFINE_STEPS
    ))
}

/// What a back end prints of a numeric chain: the program of `outputs` (the closure and its
/// slope, leaves the pose, the parameters and the chain's joint) driving the runtime's root
/// search over `range` from `side`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NumericSolve {
    /// `[f, df/dq]`.
    pub outputs: [NodeId; 2],
    /// The joint's declared range (SI).
    pub range: (f64, f64),
    /// Which root of the range.
    pub side: RootSide,
}

/// Every chain's coefficient nodes, chain after chain: the outputs of the IKM program.
pub fn coefficients(solutions: &[ChainSolution]) -> Vec<NodeId> {
    solutions
        .iter()
        .flat_map(ChainSolution::coefficients)
        .collect()
}

/// Monomials of (C, S) = (cos q, sin q) up to degree 2: exponents of C and S.
const MONOMIALS: [(u8, u8); 6] = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)];

fn monomial(ec: u8, es: u8) -> Option<usize> {
    MONOMIALS.iter().position(|&m| m == (ec, es))
}

/// Why a closure is not of a solvable shape.
#[derive(Clone, Copy)]
enum Shape {
    Outside(&'static str),
    Degree,
    NotLinearArgument,
}

impl Shape {
    fn reason(self) -> NoClosedForm {
        match self {
            Shape::Outside(what) => NoClosedForm::Inside(what),
            Shape::Degree => NoClosedForm::Degree,
            Shape::NotLinearArgument => NoClosedForm::TrigArgument,
        }
    }
}

/// Why a chain has no closed-form IKM (the note on its numeric solve).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoClosedForm {
    /// The joint appears inside this (`"a square root"`, ...).
    Inside(&'static str),
    /// Degree above 2 in the joint (or in its cosine and sine).
    Degree,
    /// A trigonometric argument other than the joint plus a constant.
    TrigArgument,
    /// A revolute closure not of the form `a cos q + b sin q = c`.
    NotCircle,
}

impl NoClosedForm {
    /// The reason, naming the joint `joint`.
    pub fn describe(self, joint: &str) -> String {
        match self {
            NoClosedForm::Inside(what) => format!("`{joint}` appears inside {what}"),
            NoClosedForm::Degree => format!("the closure has degree above 2 in `{joint}`"),
            NoClosedForm::TrigArgument => {
                format!("a trigonometric argument is not `{joint}` plus a constant")
            }
            NoClosedForm::NotCircle => {
                format!("the closure is not of the form a cos {joint} + b sin {joint} = c")
            }
        }
    }
}

/// Recognise chain `k`'s closure `f` and return its closed-form solution; without one, the
/// numeric solve when the joint's range is declared.
///
/// # Errors
/// The shape's diagnostic when the range is not declared (the hint says how to get the
/// numeric solve), and a `branch where` on a chain without a closed form.
pub fn solve(
    g: &mut Graph,
    model: &Model,
    k: usize,
    f: NodeId,
) -> Result<ChainSolution, Diagnostic> {
    let (diagnostic, reason) = match closed_form(g, model, k, f) {
        Ok(s) => return Ok(s),
        Err(e) => e,
    };
    let chain = &model.chains[k];
    let Some(range) = chain.limits else {
        // The same words in every copy of a template line, so that its copies merge.
        let hint = diagnostic.hint.clone().unwrap_or_default();
        return Err(diagnostic.hint(format!(
            "{hint}; or declare the joint's range in its actuator line (`actuator q revolute in -90 deg .. 90 deg;`) and the IKM solves the chain numerically inside it"
        )));
    };
    if let Some(condition) = &chain.branch_condition {
        return Err(Diagnostic::new(
            format!(
                "chain {} has no closed-form IKM ({}), and `branch where` does not apply to its numeric solve",
                chain.number,
                reason.describe(&chain.joint_name)
            ),
            condition.span,
        )
        .label("a condition on the root")
        .hint("a numerically solved chain takes the highest root of its joint range (`branch +` or `branch max`) or the lowest (`branch -` or `branch min`)"));
    }
    let slope = crate::graph::diff::derivative(g, f, Var::Joint(k as u16));
    Ok(ChainSolution::Numeric {
        residual: f,
        slope,
        range,
        branch: chain.branch,
        reason,
    })
}

/// Chain `k`'s closed form, or the shape's diagnostic and what it says in a few words.
fn closed_form(
    g: &mut Graph,
    model: &Model,
    k: usize,
    f: NodeId,
) -> Result<ChainSolution, (Diagnostic, NoClosedForm)> {
    let chain = &model.chains[k];
    let q = Var::Joint(k as u16);
    let shape_error = |s: Shape| (shape_error(model, k, s), s.reason());
    match chain.actuator {
        ActuatorKind::Revolute => {
            let coeffs = trig_poly(g, f, q).map_err(shape_error)?;
            if !identity_holds(g, model, &coeffs) {
                return Err((Diagnostic::new(
                    format!("the closure of chain {} is not of the form a cos q + b sin q = c", chain.number),
                    chain.closure_span,
                )
                .label("the IKM solver cannot handle this shape")
                .hint("the arm end must move on a circle about the motor axis: `B = P + l * (cos(q) * a - sin(q) * ez)` with a perpendicular to ez and of unit length"), NoClosedForm::NotCircle));
            }
            let [k0, kc, ks, kcc, _, _] = coeffs;
            let sum = g.add(k0, kcc);
            let c = g.neg(sum);
            Ok(ChainSolution::Revolute {
                a: kc,
                b: ks,
                c,
                branch: chain.branch,
                condition: None,
            })
        }
        ActuatorKind::Prismatic => {
            let [k0, k1, k2] = poly(g, f, q).map_err(shape_error)?;
            if g.as_const(k2) == Some(0.0) {
                Ok(ChainSolution::Linear { k1, k0 })
            } else {
                Ok(ChainSolution::Quadratic {
                    k2,
                    k1,
                    k0,
                    branch: chain.branch,
                    condition: None,
                })
            }
        }
    }
}

fn shape_error(model: &Model, k: usize, s: Shape) -> Diagnostic {
    let chain = &model.chains[k];
    let (what, hint) = match (s, chain.actuator) {
        (Shape::Outside(f), ActuatorKind::Revolute) if f == "a square root" => (
            format!("`{}` appears inside {f}", chain.joint_name),
            "a revolute joint may only appear as cos(q) and sin(q) (or of q plus a constant); a closure length written as one square root of such terms, `= sqrt(a^2 + b^2 + 2 * a * b * cos(q))`, is squared back and solved (the length may depend on the joint and the pose)",
        ),
        (Shape::Outside(f), ActuatorKind::Revolute) => (
            format!("`{}` appears inside {f}", chain.joint_name),
            "a revolute joint may only appear as cos(q) and sin(q) (or of q plus a constant)",
        ),
        (Shape::Outside(f), ActuatorKind::Prismatic) => (
            format!("`{}` appears inside {f}", chain.joint_name),
            "a prismatic joint may only appear polynomially (degree 2 at most)",
        ),
        (Shape::Degree, _) => (
            "the closure has degree above 2 in the joint".to_string(),
            "write the arm end as an affine function of cos(q), sin(q) (revolute) or of q (prismatic)",
        ),
        (Shape::NotLinearArgument, _) => (
            "a trigonometric argument is not `q` plus a constant".to_string(),
            "use cos(q), sin(q), cos(q + c) or sin(q - c)",
        ),
    };
    Diagnostic::new(
        format!(
            "the IKM solver cannot handle the closure of chain {}: {what}",
            chain.number
        ),
        chain.closure_span,
    )
    .label("closure shape not recognised")
    .hint(hint)
}

/// The sum (or difference) of two polynomials, coefficient by coefficient.
fn coefficientwise<const K: usize>(
    g: &mut Graph,
    pa: &[NodeId; K],
    pb: &[NodeId; K],
    sub: bool,
) -> [NodeId; K] {
    let mut p = *pa;
    for (c, &b) in p.iter_mut().zip(pb) {
        *c = if sub { g.sub(*c, b) } else { g.add(*c, b) };
    }
    p
}

/// The rules both polynomial forms share: a negation, a sum or a difference, and a division
/// by a term free of q, act coefficient by coefficient (other nodes are not theirs).
fn linear_rule<const K: usize>(
    g: &mut Graph,
    node: Node,
    pass: &Pass<K>,
) -> Result<[NodeId; K], Shape> {
    let get = |c: NodeId| pass.get(c);
    match node {
        Node::Unary(Op::Neg, a) => Ok(get(a)?.map(|c| g.neg(c))),
        Node::Binary(op @ (Op::Add | Op::Sub), a, b) => {
            let (pa, pb) = (get(a)?, get(b)?);
            Ok(coefficientwise(g, &pa, &pb, op == Op::Sub))
        }
        Node::Binary(Op::Div, a, b) => {
            if pass.depends(b) {
                return Err(Shape::Outside("a denominator"));
            }
            Ok(get(a)?.map(|c| g.div(c, b)))
        }
        _ => Err(Shape::Degree),
    }
}

/// What `q` appears inside, for an operation no shape rule takes (the message of
/// [`Shape::Outside`]).
fn outside(node: Node) -> &'static str {
    match node.op() {
        Some((Op::Asin | Op::Acos | Op::Atan | Op::Atan2, _)) => {
            "an inverse trigonometric function"
        }
        Some((op, _)) => op.name(),
        None => "a leaf",
    }
}

/// Forward pass over the graph: which nodes depend on `q`.
fn dependence(g: &Graph, upto: NodeId, q: Var) -> Vec<bool> {
    let mut dep = vec![false; upto.index() + 1];
    for i in 0..=upto.index() {
        let node = g.node(NodeId(i as u32));
        dep[i] = match node {
            Node::Var(v) => v == q,
            _ => node
                .children()
                .iter()
                .flatten()
                .any(|c| dep.get(c.index()).copied().unwrap_or(false)),
        };
    }
    dep
}

/// One pass over the graph up to some node, children before parents, finding each node's
/// coefficients of a polynomial form in `q` (`K` of them, the free term first).
struct Pass<const K: usize> {
    q: Var,
    /// Which nodes depend on `q`.
    dep: Vec<bool>,
    /// The coefficients of the nodes visited so far; failures are stored, and only matter if a
    /// parent uses them.
    memo: Vec<Result<[NodeId; K], Shape>>,
    zero: NodeId,
}

impl<const K: usize> Pass<K> {
    /// The coefficients of `f`, applying `rule` to each node that depends on `q` (a node free
    /// of `q` is its own free term).
    fn run(
        g: &mut Graph,
        f: NodeId,
        q: Var,
        rule: fn(&mut Graph, Node, &Pass<K>) -> Result<[NodeId; K], Shape>,
    ) -> Result<[NodeId; K], Shape> {
        let mut pass = Pass {
            q,
            dep: dependence(g, f, q),
            memo: Vec::with_capacity(f.index() + 1),
            zero: g.zero(),
        };
        for i in 0..=f.index() {
            let id = NodeId(i as u32);
            let coefficients = if pass.depends(id) {
                rule(g, g.node(id), &pass)
            } else {
                let mut p = [pass.zero; K];
                p[0] = id;
                Ok(p)
            };
            pass.memo.push(coefficients);
        }
        pass.get(f)
    }

    /// The coefficients of an already visited node.
    fn get(&self, c: NodeId) -> Result<[NodeId; K], Shape> {
        self.memo
            .get(c.index())
            .copied()
            .unwrap_or(Err(Shape::Degree))
    }

    /// Whether `c` depends on `q` (a node beyond the pass is taken to).
    fn depends(&self, c: NodeId) -> bool {
        self.dep.get(c.index()).copied().unwrap_or(true)
    }
}

type Trig = [NodeId; 6];

/// Coefficients of `f` as a polynomial in (cos q, sin q).
fn trig_poly(g: &mut Graph, f: NodeId, q: Var) -> Result<Trig, Shape> {
    Pass::run(g, f, q, trig_node)
}

/// The coefficients of one node of [`trig_poly`] that depends on `q`.
fn trig_node(g: &mut Graph, node: Node, pass: &Pass<6>) -> Result<Trig, Shape> {
    let (q, zero) = (pass.q, pass.zero);
    let get = |c: NodeId| pass.get(c);
    Ok(match node {
        Node::Var(_) => return Err(Shape::Outside("a polynomial term (not as cos or sin)")),
        Node::Unary(Op::Neg, _) | Node::Binary(Op::Add | Op::Sub | Op::Div, ..) => {
            linear_rule(g, node, pass)?
        }
        Node::Binary(Op::Mul, a, b) => {
            let (pa, pb) = (get(a)?, get(b)?);
            let mut p = [zero; 6];
            for (ma, &(ca, sa)) in MONOMIALS.iter().enumerate() {
                for (mb, &(cb, sb)) in MONOMIALS.iter().enumerate() {
                    if g.as_const(pa[ma]) == Some(0.0) || g.as_const(pb[mb]) == Some(0.0) {
                        continue;
                    }
                    let m = monomial(ca + cb, sa + sb).ok_or(Shape::Degree)?;
                    let t = g.mul(pa[ma], pb[mb]);
                    p[m] = g.add(p[m], t);
                }
            }
            p
        }
        Node::Unary(op @ (Op::Cos | Op::Sin), arg) => {
            let r = linear_argument(g, arg, q, &pass.dep)?;
            let (kq, r) = r;
            let (cr, sr) = (g.cos(r), g.sin(r));
            let mut p = [zero; 6];
            // cos(kq + r) = cos q cos r - k sin q sin r;  sin(kq + r) = k sin q cos r + cos q sin r
            let ks = if kq > 0.0 { g.one() } else { g.constant(-1.0) };
            if op == Op::Cos {
                p[1] = cr;
                let t = g.mul(ks, sr);
                p[2] = g.neg(t);
            } else {
                p[1] = sr;
                p[2] = g.mul(ks, cr);
            }
            p
        }
        Node::Unary(Op::Sqrt, _) => return Err(Shape::Outside("a square root")),
        Node::Unary(..) | Node::Binary(..) => return Err(Shape::Outside(outside(node))),
        Node::Const(_) => [zero; 6],
    })
}

/// `arg` as k q + r with k = +-1 and r free of q.
fn linear_argument(
    g: &mut Graph,
    arg: NodeId,
    q: Var,
    dep: &[bool],
) -> Result<(f64, NodeId), Shape> {
    let is_dep = |n: NodeId| dep.get(n.index()).copied().unwrap_or(false);
    let node = g.node(arg);
    match node {
        Node::Var(v) if v == q => Ok((1.0, g.zero())),
        Node::Unary(Op::Neg, a) => {
            let (k, r) = linear_argument(g, a, q, dep)?;
            Ok((-k, g.neg(r)))
        }
        Node::Binary(op @ (Op::Add | Op::Sub), a, b) => {
            let sub = op == Op::Sub;
            match (is_dep(a), is_dep(b)) {
                (true, false) => {
                    let (k, r) = linear_argument(g, a, q, dep)?;
                    Ok((k, if sub { g.sub(r, b) } else { g.add(r, b) }))
                }
                (false, true) => {
                    let (k, r) = linear_argument(g, b, q, dep)?;
                    Ok(if sub {
                        (-k, g.sub(a, r))
                    } else {
                        (k, g.add(a, r))
                    })
                }
                _ => Err(Shape::NotLinearArgument),
            }
        }
        _ => Err(Shape::NotLinearArgument),
    }
}

type Poly = [NodeId; 3];

/// Coefficients of `f` as a polynomial in q (degree <= 2).
fn poly(g: &mut Graph, f: NodeId, q: Var) -> Result<Poly, Shape> {
    Pass::run(g, f, q, poly_node)
}

/// The coefficients of one node of [`poly`] that depends on `q`.
fn poly_node(g: &mut Graph, node: Node, pass: &Pass<3>) -> Result<Poly, Shape> {
    let zero = pass.zero;
    let get = |c: NodeId| pass.get(c);
    Ok(match node {
        Node::Var(_) => [zero, g.one(), zero],
        Node::Unary(Op::Neg, _) | Node::Binary(Op::Add | Op::Sub | Op::Div, ..) => {
            linear_rule(g, node, pass)?
        }
        Node::Binary(Op::Mul, a, b) => {
            let (pa, pb) = (get(a)?, get(b)?);
            let mut p = [zero; 3];
            for (da, &ca) in pa.iter().enumerate() {
                for (db, &cb) in pb.iter().enumerate() {
                    if g.as_const(ca) == Some(0.0) || g.as_const(cb) == Some(0.0) {
                        continue;
                    }
                    if da + db > 2 {
                        return Err(Shape::Degree);
                    }
                    let t = g.mul(ca, cb);
                    p[da + db] = g.add(p[da + db], t);
                }
            }
            p
        }
        Node::Unary(Op::Sqrt, _) => return Err(Shape::Outside("a square root")),
        Node::Unary(Op::Sin | Op::Cos | Op::Tan, _) => {
            return Err(Shape::Outside("a trigonometric function"));
        }
        Node::Unary(..) | Node::Binary(..) => return Err(Shape::Outside(outside(node))),
        Node::Const(_) => [zero; 3],
    })
}

/// The quadratic part must be k (cos^2 + sin^2): check coef(CS) = 0 and coef(C^2) = coef(S^2)
/// at random points (polynomial identity testing; a false identity fails with probability ~0).
fn identity_holds(g: &Graph, model: &Model, c: &Trig) -> bool {
    // Seeded, so compilation is reproducible.
    let mut rng = pkm_rng::Rng::new(0x9e37_79b9_7f4a_7c15);
    let nominal = model.nominal_slots();
    for _ in 0..8 {
        let pose = model.sample_pose(&mut |lo, hi| rng.uniform(lo, hi));
        let params: Vec<f64> = nominal
            .iter()
            .map(|v| v * rng.uniform(0.8, 1.2) + rng.uniform(-1e-3, 1e-3))
            .collect();
        // An identity in free unknowns holds on their constraints' solutions too.
        let unknowns: Vec<f64> = model
            .implicit
            .iter()
            .map(|_| rng.uniform(-1.0, 1.0))
            .collect();
        let env = |v: Var| match v {
            Var::Pose(i) => pose.get(i as usize).copied().unwrap_or(0.0),
            Var::Param(i) => params.get(i as usize).copied().unwrap_or(0.0),
            Var::Implicit(k) => unknowns.get(usize::from(k)).copied().unwrap_or(0.0),
            Var::Joint(_) | Var::Rate(_) => 0.0,
        };
        let vals = eval::eval(g, c, &env);
        let scale = vals
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        let (cs, cc, ss) = (vals[4], vals[3], vals[5]);
        if !(cs.abs() <= 1e-9 * scale && (cc - ss).abs() <= 1e-9 * scale) {
            return false;
        }
    }
    true
}
