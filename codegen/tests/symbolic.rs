//! Tests of the symbolic engine: derivative rules against finite differences,
//! common-subexpression sharing, constant folding, and deterministic emission.

use pkm_codegen::emit::program::emit;
use pkm_codegen::graph::diff::{derivative, gradient};
use pkm_codegen::graph::eval::{eval, eval_all};
use pkm_codegen::graph::expr::{Graph, Node, NodeId, Terms, Var};
use pkm_codegen::graph::schedule::{OpCount, count_scheduled, count_tree, schedule};
use pkm_dsl::op::Op;
use proc_macro2::TokenStream;
use quote::quote;

/// Central-difference step.
const H: f64 = 1e-6;
/// Relative tolerance: |fd - d| <= TOL * max(1, |d|). The central difference
/// has O(h^2) ~ 1e-12 truncation and ~1e-10 rounding error, well inside it.
const TOL: f64 = 1e-7;

const X: Var = Var::Joint(0);
const Y: Var = Var::Param(1);

/// A fresh graph with the variables `x` and `y`.
fn graph_xy() -> (Graph, NodeId, NodeId) {
    let mut g = Graph::new();
    let (x, y) = (g.var(X), g.var(Y));
    (g, x, y)
}

/// Builds `f(x, y)` with `build`, then checks df/dx and df/dy at each point
/// against central finite differences of `eval`.
fn check(label: &str, build: impl Fn(&mut Graph, NodeId, NodeId) -> NodeId, points: &[(f64, f64)]) {
    let (mut g, x, y) = graph_xy();
    let f = build(&mut g, x, y);
    let grad = gradient(&mut g, f, &[X, Y]);
    for &(px, py) in points {
        let at = |vx: f64, vy: f64| move |v: Var| if v == X { vx } else { vy };
        let d = eval(&g, &grad, &at(px, py));
        let fx = eval(&g, &[f], &at(px + H, py))[0] - eval(&g, &[f], &at(px - H, py))[0];
        let fy = eval(&g, &[f], &at(px, py + H))[0] - eval(&g, &[f], &at(px, py - H))[0];
        for (k, fd) in [fx / (2.0 * H), fy / (2.0 * H)].into_iter().enumerate() {
            let err = (fd - d[k]).abs();
            assert!(
                err <= TOL * d[k].abs().max(1.0),
                "{label}: d/d{} at ({px}, {py}): symbolic {} vs finite difference {fd}",
                ["x", "y"][k],
                d[k]
            );
        }
    }
}

const POINTS: &[(f64, f64)] = &[(0.3, 0.7), (-1.2, 0.4), (2.5, -1.9), (0.05, 3.1)];
/// Points inside (-1, 1) for asin/acos.
const UNIT_POINTS: &[(f64, f64)] = &[(0.3, 0.2), (-0.5, 0.4), (0.6, -0.1), (0.1, 0.6)];

/// The operands of `op` in its derivative test (nonlinear in x and y, so the chain rule is
/// exercised), and the points inside its domain. A new operation must be given its line.
fn test_operands(
    g: &mut Graph,
    op: Op,
    x: NodeId,
    y: NodeId,
) -> ([NodeId; 2], &'static [(f64, f64)]) {
    let xy = g.mul(x, y);
    let points = if matches!(op, Op::Asin | Op::Acos) {
        UNIT_POINTS
    } else {
        POINTS
    };
    let operands = match op {
        Op::Neg | Op::Sin => [xy, xy],
        Op::Add => [g.mul(x, x), y],
        Op::Sub => [x, g.mul(y, y)],
        Op::Mul => [x, g.sin(y)],
        Op::Div => {
            let (two, c) = (g.constant(2.0), g.cos(x));
            [xy, g.add(two, c)]
        }
        Op::Sqrt => {
            let (x2, y2) = (g.mul(x, x), g.mul(y, y));
            [g.add(x2, y2); 2]
        }
        Op::Cos | Op::Acos => [g.sub(x, y); 2],
        // A quarter of x y keeps the tangent away from its poles.
        Op::Tan => {
            let quarter = g.constant(0.25);
            [g.mul(quarter, xy); 2]
        }
        Op::Asin => [g.add(x, y); 2],
        // Over every real: x^2 / y spans both signs and large values at the points.
        Op::Atan => {
            let x2 = g.mul(x, x);
            [g.div(x2, y); 2]
        }
        Op::Atan2 => [y, x],
    };
    (operands, points)
}

#[test]
fn d_every_op() {
    for op in Op::ALL {
        let (mut g, x, y) = graph_xy();
        let (_, points) = test_operands(&mut g, op, x, y);
        check(
            op.name(),
            |g, x, y| {
                let ([a, b], _) = test_operands(g, op, x, y);
                g.apply(op, a, b)
            },
            points,
        );
    }
}

#[test]
fn d_composite() {
    // atan2(sqrt(x*y), cos(x)/y), at points with x*y > 0.
    check(
        "composite",
        |g, x, y| {
            let m = g.mul(x, y);
            let s = g.sqrt(m);
            let c = g.cos(x);
            let q = g.div(c, y);
            g.atan2(s, q)
        },
        &[(0.3, 0.7), (1.2, 0.4), (-2.5, -1.9), (0.05, 3.1)],
    );
}

#[test]
fn d_second_order() {
    // d/dx of d/dx sin(x*y) = -y^2 sin(x*y): derivatives compose.
    let (mut g, x, y) = graph_xy();
    let m = g.mul(x, y);
    let f = g.sin(m);
    let d1 = derivative(&mut g, f, X);
    let d2 = derivative(&mut g, d1, X);
    let (px, py) = (0.4, 1.3);
    let v = eval(&g, &[d2], &|v| if v == X { px } else { py })[0];
    let expected = -py * py * (px * py).sin();
    assert!((v - expected).abs() <= 1e-14);
}

#[test]
fn d_linear_is_constant() {
    let mut g = Graph::new();
    let x = g.var(X);
    let three = g.constant(3.0);
    let f = g.mul(three, x);
    let d = derivative(&mut g, f, X);
    assert_eq!(g.as_const(d), Some(3.0));
}

#[test]
fn d_foreign_node_is_zero() {
    // An id that is not in the graph has nothing to differentiate, and does not panic.
    let mut g = Graph::new();
    let d = derivative(&mut g, NodeId(42), X);
    assert_eq!(g.as_const(d), Some(0.0));
}

#[test]
fn d_unrelated_var_is_zero() {
    let mut g = Graph::new();
    let x = g.var(X);
    let f = g.tan(x);
    let d = derivative(&mut g, f, Var::Pose(3));
    assert_eq!(g.as_const(d), Some(0.0));
}

#[test]
fn cse_same_subexpression_same_id() {
    let mut g = Graph::new();
    let build = |g: &mut Graph| {
        let x = g.var(X);
        let y = g.var(Y);
        let m = g.mul(x, y);
        let s = g.sin(m);
        g.atan2(s, x)
    };
    let a = build(&mut g);
    let len = g.len();
    let b = build(&mut g);
    assert_eq!(a, b);
    assert_eq!(g.len(), len, "rebuilding added nodes");
}

#[test]
fn cse_add_mul_commutative() {
    let (mut g, x, y) = graph_xy();
    let two = g.constant(2.0);
    assert_eq!(g.add(x, y), g.add(y, x));
    assert_eq!(g.mul(x, y), g.mul(y, x));
    assert_eq!(g.mul(x, two), g.mul(two, x));
    assert_eq!(g.add(x, two), g.add(two, x));
    // Constant operands come first.
    let m = g.mul(x, two);
    assert_eq!(g.node(m), Node::Binary(Op::Mul, two, x));
}

#[test]
fn cse_scheduled_less_than_tree() {
    let (mut g, x, y) = graph_xy();
    let mut e = g.add(x, y);
    // e_{k+1} = e_k * e_k + sin(e_k): the tree doubles at each level.
    for _ in 0..10 {
        let sq = g.mul(e, e);
        let s = g.sin(e);
        e = g.add(sq, s);
    }
    let p = schedule(&g, &[e]);
    let dag = count_scheduled(&g, &p);
    let tree = count_tree(&g, &[e]);
    assert!(dag.total() < tree.total(), "{dag} vs {tree}");
    assert_eq!(dag.total(), 1 + 3 * 10);
}

#[test]
fn cse_exact_counts_small_case() {
    // m = x*y; r = (m + sin m) * m; outputs [r, m].
    let (mut g, x, y) = graph_xy();
    let m = g.mul(x, y);
    let s = g.sin(m);
    let a = g.add(m, s);
    let r = g.mul(a, m);
    // An unreachable node must not be scheduled.
    let _dead = g.cos(x);
    let p = schedule(&g, &[r, m]);
    assert_eq!(p.steps, vec![m, s, a, r]);
    assert_eq!(p.outputs, vec![r, m]);
    let dag = count_scheduled(&g, &p);
    assert_eq!(
        dag,
        OpCount {
            adds: 1,
            muls: 2,
            divs: 0,
            calls: 1
        }
    );
    assert_eq!(dag.to_string(), "1 add, 2 mul, 0 div, 1 call");
    // r expands to 4 muls (its own, m twice inside, m once more), m to 1 more.
    assert_eq!(
        count_tree(&g, &[r, m]),
        OpCount {
            adds: 1,
            muls: 5,
            divs: 0,
            calls: 1
        }
    );
}

#[test]
fn fold_sin_pi_exact() {
    let mut g = Graph::new();
    let pi = g.constant(std::f64::consts::PI);
    let s = g.sin(pi);
    assert_eq!(g.as_const(s).map(f64::to_bits), Some(0.0f64.to_bits()));
    // Placement angles given in degrees land on quarter turns too.
    for (deg, sin, cos) in [
        (90.0, 1.0, 0.0),
        (180.0, 0.0, -1.0),
        (270.0, -1.0, 0.0),
        (-90.0, -1.0, 0.0),
        (360.0, 0.0, 1.0),
    ] {
        let a = g.constant(f64::to_radians(deg));
        let (s, c) = (g.sin(a), g.cos(a));
        assert_eq!(g.as_const(s), Some(sin), "sin({deg} deg)");
        assert_eq!(g.as_const(c), Some(cos), "cos({deg} deg)");
    }
    let t = g.tan(pi);
    assert_eq!(g.as_const(t), Some(0.0));
    // tan at its pole stays symbolic.
    let half = g.constant(std::f64::consts::FRAC_PI_2);
    let t = g.tan(half);
    assert!(matches!(g.node(t), Node::Unary(Op::Tan, _)));
}

#[test]
fn fold_cos_pi_exact() {
    let mut g = Graph::new();
    let pi = g.constant(std::f64::consts::PI);
    let c = g.cos(pi);
    assert_eq!(g.as_const(c), Some(-1.0));
    let half = g.constant(std::f64::consts::FRAC_PI_2);
    let c = g.cos(half);
    assert_eq!(g.as_const(c), Some(0.0));
    // Ordinary angles fold numerically.
    let one = g.one();
    let c = g.cos(one);
    assert_eq!(g.as_const(c), Some(1.0f64.cos()));
}

#[test]
fn fold_mul_zero() {
    let mut g = Graph::new();
    let x = g.var(X);
    let zero = g.zero();
    let m = g.mul(x, zero);
    assert_eq!(g.as_const(m), Some(0.0));
    assert_eq!(g.mul(zero, x), m);
}

/// A non-finite constant is stored as the expression that evaluates to it.
#[test]
fn non_finite_constants_evaluate_to_themselves() {
    let mut g = Graph::new();
    let ids = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN].map(|v| g.constant(v));
    let v = eval(&g, &ids, &|_| 0.0);
    assert_eq!(v[..2], [f64::INFINITY, f64::NEG_INFINITY]);
    assert!(v[2].is_nan());
}

#[test]
fn fold_div_by_zero_not_folded() {
    let mut g = Graph::new();
    let (zero, one) = (g.zero(), g.one());
    let d = g.div(one, zero);
    assert_eq!(g.node(d), Node::Binary(Op::Div, one, zero));
    assert_eq!(eval(&g, &[d], &|_| 0.0)[0], f64::INFINITY);
    // sqrt(-1), asin(2) and 0/0 (NaN, not 0) stay nodes: never folded to a number.
    let (m1, two) = (g.constant(-1.0), g.constant(2.0));
    let kept = [g.sqrt(m1), g.asin(two), g.div(zero, zero)];
    assert!(matches!(
        kept.map(|k| g.node(k)),
        [
            Node::Unary(Op::Sqrt, _),
            Node::Unary(Op::Asin, _),
            Node::Binary(Op::Div, ..)
        ]
    ));
}

#[test]
fn fold_x_minus_x() {
    let mut g = Graph::new();
    let x = g.var(X);
    let s = g.sin(x);
    let d = g.sub(s, s);
    assert_eq!(g.as_const(d), Some(0.0));
}

#[test]
fn fold_local_identities() {
    let (mut g, x, y) = graph_xy();
    let (zero, one) = (g.zero(), g.one());
    let m1 = g.constant(-1.0);
    assert_eq!(g.add(x, zero), x);
    assert_eq!(g.add(zero, x), x);
    assert_eq!(g.sub(x, zero), x);
    let nx = g.neg(x);
    assert_eq!(g.sub(zero, x), nx);
    assert_eq!(g.neg(nx), x);
    assert_eq!(g.mul(x, one), x);
    assert_eq!(g.mul(x, m1), nx);
    assert_eq!(g.div(x, one), x);
    assert_eq!(g.div(x, m1), nx);
    let zx = g.div(zero, x);
    assert_eq!(g.as_const(zx), Some(0.0));
    let ny = g.neg(y);
    assert_eq!(g.add(x, ny), g.sub(x, y));
    assert_eq!(g.sub(x, ny), g.add(x, y));
    assert_eq!(g.mul(nx, ny), g.mul(x, y));
    let xy = g.mul(x, y);
    assert_eq!(g.mul(nx, y), g.neg(xy));
    let (two, three, six) = (g.constant(2.0), g.constant(3.0), g.constant(6.0));
    let tx = g.mul(three, x);
    assert_eq!(g.mul(two, tx), g.mul(six, x));
    // Folding never keeps a non-finite result as a constant.
    let big = g.constant(1e308);
    let b = g.mul(big, big);
    assert!(matches!(g.node(b), Node::Binary(Op::Mul, ..)));
}

#[test]
fn eval_all_matches_eval() {
    let (mut g, x, y) = graph_xy();
    let q = g.div(x, y);
    let f = g.atan2(q, x);
    let env = |v: Var| if v == X { 0.8 } else { -0.3 };
    let all = eval_all(&g, f, &env);
    assert_eq!(all.len(), f.0 as usize + 1);
    assert_eq!(all[f.0 as usize], eval(&g, &[f], &env)[0]);
}

/// A small graph and its emitted tokens, built from scratch.
fn emit_small() -> (String, Vec<String>) {
    let mut g = Graph::new();
    let x = g.var(Var::Pose(0));
    let l = g.var(Var::Param(2));
    let s = g.sin(x);
    let c = g.constant(-1.5);
    let m = g.mul(c, s);
    let d = g.sub(m, l);
    let h = g.constant(0.5);
    let q = g.div(h, d);
    let r = g.sqrt(q);
    let a = g.atan2(r, x);
    let p = schedule(&g, &[a, l, h, c]);
    let leaf = |v: Var| -> TokenStream {
        match v {
            Var::Pose(i) => {
                let i = usize::from(i);
                quote!(x[#i])
            }
            Var::Joint(i) => {
                let i = usize::from(i);
                quote!(q[#i])
            }
            Var::Param(i) => {
                let i = usize::from(i);
                quote!(p.l[#i])
            }
            Var::Rate(i) => {
                let i = usize::from(i);
                quote!(v[#i])
            }
            Var::Implicit(i) => {
                let i = usize::from(i);
                quote!(u[#i])
            }
        }
    };
    let e = emit(&g, &p, &leaf, &quote!(::pkm::__private));
    (
        e.statements.to_string(),
        e.outputs.iter().map(ToString::to_string).collect(),
    )
}

#[test]
fn determinism_emit_identical() {
    let a = emit_small();
    let b = emit_small();
    assert_eq!(a, b);
}

#[test]
fn emit_let_statements_in_order() {
    let (stmts, outputs) = emit_small();
    let expected = "let t2 : T = < T as :: pkm :: __private :: ComplexField > :: sin (x [0usize]) ; \
        let t4 : T = (- (:: pkm :: __private :: lit :: < T > (1.5))) * t2 ; \
        let t5 : T = t4 - p . l [2usize] ; \
        let t7 : T = :: pkm :: __private :: lit :: < T > (0.5) / t5 ; \
        let t8 : T = < T as :: pkm :: __private :: ComplexField > :: sqrt (t7) ; \
        let t9 : T = < T as :: pkm :: __private :: RealField > :: atan2 (t8 , x [0usize]) ;";
    assert_eq!(stmts, expected);
    assert_eq!(
        outputs,
        vec![
            "t9".to_string(),
            "p . l [2usize]".to_string(),
            ":: pkm :: __private :: lit :: < T > (0.5)".to_string(),
            "(- (:: pkm :: __private :: lit :: < T > (1.5)))".to_string(),
        ]
    );
    // Every statement is a `let tN: T = ...;` and N increases.
    let ids: Vec<u32> = stmts
        .split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            let rest = s
                .strip_prefix("let t")
                .expect("statement starts with `let t`");
            let (n, rhs) = rest.split_once(" : T = ").expect("typed binding");
            assert!(!rhs.is_empty());
            n.parse().expect("numeric suffix")
        })
        .collect();
    assert_eq!(ids.len(), 6);
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "{ids:?}");
    // No negative literal token anywhere.
    assert!(!stmts.contains("(-1.5)") && !stmts.contains("- 1.5"));
}

#[test]
fn deep_chain_has_no_recursion() {
    // 20k nested operations: every pass is iterative, so no stack overflow.
    let mut g = Graph::new();
    let x = g.var(X);
    let mut e = x;
    for _ in 0..20_000 {
        let s = g.sin(e);
        e = g.add(s, x);
    }
    let d = derivative(&mut g, e, X);
    let p = schedule(&g, &[e, d]);
    let v = eval(&g, &[e, d], &|_| 0.1);
    assert!(v.iter().all(|v| v.is_finite()));
    let e = emit(&g, &p, &|_| quote!(x), &quote!(rt));
    assert_eq!(e.outputs.len(), 2);
}
