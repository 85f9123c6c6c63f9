//! The IR walks visit each shared node once: on a chain of `n` nodes that doubles a tree at
//! each step (2^n nodes expanded), each returns at once instead of running for 2^n steps.

use pkm_dsl::fold::{div, mul};
use pkm_dsl::ir::{Expr, ExprRef};
use std::rc::Rc;
use std::time::{Duration, Instant};

/// `e_k = e_{k-1} * e_{k-1} / p` from `leaf`: 2n + 1 nodes, a tree of more than 2^n.
fn doubling(leaf: Expr, n: usize) -> ExprRef {
    let p = Rc::new(Expr::Param(0));
    let mut e = Rc::new(leaf);
    for _ in 0..n {
        e = div(&mul(&e, &e), &p);
    }
    e
}

fn quick<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let out = f();
    let took = start.elapsed();
    assert!(took < Duration::from_secs(1), "{what} took {took:?}");
    out
}

#[test]
fn shared_dags_are_walked_once() {
    let n = 150;
    let e = doubling(Expr::Param(0), n);
    let mut leaves = 0;
    quick("for_each_leaf", || e.for_each_leaf(&mut |_| leaves += 1));
    assert!(leaves <= 2 * n + 1, "{leaves} leaves visited");
    // p * p / p = p at every step: the value stays the parameter's.
    let v = quick("eval_nominal", || e.eval_nominal(&|_| Some(0.3)));
    assert!((v.expect("a value") - 0.3).abs() < 1e-9);
    assert_eq!(
        quick("eval_nominal of a pose", || {
            doubling(Expr::Pose(0), n).eval_nominal(&|_| Some(0.3))
        }),
        None
    );
    // Equal trees built apart share no node, so only a memo keeps `same_as` linear.
    let (a, b) = (doubling(Expr::Param(0), n), doubling(Expr::Param(0), n));
    assert!(quick("same_as (equal)", || a.same_as(&b)));
    let c = doubling(Expr::Param(1), n);
    assert!(!quick("same_as (different leaf)", || a.same_as(&c)));
}

#[test]
fn a_doubling_let_chain_compiles_at_once() {
    let mut src = String::from("robot r; pose { z: length; } param L = 300 mm;\nlet e0 = L;\n");
    for k in 1..=60 {
        src += &format!("let e{k} = e{} * e{} / L;\n", k - 1, k - 1);
    }
    src += "chain 1 { actuator q prismatic; closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = e60; branch max; }\n";
    let model = quick("compile", || pkm_dsl::compile(&src));
    assert!(model.is_ok(), "{:?}", model.err());
}
