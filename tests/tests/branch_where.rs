//! `branch where` with a root selected at run time: a planar 2-dof robot whose condition
//! ("the elbow on the +x side of its motor", `dot(B - P, ex) > 0`) selects the `+` root at
//! some poses and the `-` root at others, so the compiler emits the run-time selection
//! (`pkm_codegen::passes::branch_choice`). Checked against the same model compiled with `branch +;`
//! and `branch -;`: at 2000 poses the generated IKM returns the root that satisfies the
//! condition (the first, `+`, when both do), `Error::BranchCondition` naming the chain when
//! neither does, and the fused IKM + Jacobians agree with the plain functions.

use nalgebra::Vector2;
use pkm::{Error, ParallelRobot};

pkm::parallel_robot!(mod selected = "models/planar_selected.robot");
pkm::parallel_robot!(mod plus = "models/planar_plus.robot");
pkm::parallel_robot!(mod minus = "models/planar_minus.robot");

const MOTOR_X: [f64; 2] = [-0.150, 0.150];
const ARM: f64 = 0.200;
const FOREARM: f64 = 0.400;

/// Whether the elbow at joint `q` is on the +x side of its motor.
fn elbow_out(q: f64) -> bool {
    ARM * q.cos() > 0.0
}

/// Both roots of chain `k` at pose (x, z), independently of the generated code: with
/// w = A - P, |w - l (cos q, 0, -sin q)| = L reads w_x cos q - w_z sin q = c, c =
/// (|w|^2 + l^2 - L^2) / 2l; `None` when unreachable.
fn roots(k: usize, x: &Vector2<f64>) -> Option<[f64; 2]> {
    let (wx, wz) = (x[0] - MOTOR_X[k], x[1]);
    let c = (wx * wx + wz * wz + ARM * ARM - FOREARM * FOREARM) / (2.0 * ARM);
    let (a, b) = (wx, -wz);
    let rho = a.hypot(b);
    if c.abs() > rho {
        return None;
    }
    let (phi, delta) = (b.atan2(a), (c / rho).acos());
    Some([phi + delta, phi - delta])
}

/// The difference of two angles, modulo a turn.
fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// What the selected IKM must return at `x`, chain by chain: `Ok` of the joints with, for
/// each chain, the roots it may be (two when both satisfy the condition), or the error.
fn expected(x: &Vector2<f64>) -> Result<[Vec<f64>; 2], Error> {
    let mut out = [Vec::new(), Vec::new()];
    for (k, allowed) in out.iter_mut().enumerate() {
        let chain = k + 1;
        let Some(r) = roots(k, x) else {
            return Err(Error::Unreachable {
                chain,
                discriminant: f64::NAN,
            });
        };
        *allowed = r.into_iter().filter(|q| elbow_out(*q)).collect();
        if allowed.is_empty() {
            return Err(Error::BranchCondition { chain });
        }
    }
    Ok(out)
}

#[test]
fn the_root_satisfying_the_condition_or_a_typed_error() {
    let mut rng = pkm::rng::Rng::new(0xb7a2);
    let p = selected::Params::<f64>::nominal();
    let pp = plus::Params::<f64>::nominal();
    let (mut one_root, mut both_roots, mut refused, mut unreachable) = (0, 0, 0, 0);
    for _ in 0..2000 {
        let x = Vector2::new(rng.uniform(-0.5, 0.5), rng.uniform(-0.55, 0.55));
        let got = selected::Robot::ikm(&p, &x);
        match (&got, expected(&x)) {
            (Ok(q), Ok(allowed)) => {
                for k in 0..2 {
                    let near = |r: &f64| angle_gap(q[k], *r) < 1e-9;
                    assert!(allowed[k].iter().any(near), "x = {x:?}: {q:?}, {allowed:?}");
                    if allowed[k].len() == 2 {
                        // Both satisfy it: the first root, `+`.
                        let q_plus = plus::Robot::ikm(&pp, &x).expect("reachable");
                        assert!(angle_gap(q[k], q_plus[k]) < 1e-12, "x = {x:?}");
                        both_roots += 1;
                    } else {
                        one_root += 1;
                    }
                }
            }
            (Err(Error::BranchCondition { chain }), Err(Error::BranchCondition { chain: c })) => {
                assert_eq!(*chain, c, "x = {x:?}");
                refused += 1;
            }
            (Err(Error::Unreachable { chain, .. }), Err(Error::Unreachable { chain: c, .. })) => {
                assert_eq!(*chain, c, "x = {x:?}");
                unreachable += 1;
            }
            (got, want) => panic!("x = {x:?}: {got:?} vs {want:?}"),
        }
        // The fused function selects the same roots, with the Jacobians at them.
        let fused = selected::Robot::ikm_with_constraint_jacobians(&p, &x);
        match (&got, &fused) {
            (Ok(q), Ok((qf, jx, jq))) => {
                let (jx0, jq0) = selected::Robot::constraint_jacobians(&p, &x, q);
                assert!((q - qf).amax() < 1e-12, "x = {x:?}");
                assert!(
                    (jx - jx0).amax() < 1e-9 && (jq - jq0).amax() < 1e-9,
                    "x = {x:?}"
                );
            }
            (Err(e), Err(ef)) => assert_eq!(e, ef),
            _ => panic!("x = {x:?}: {got:?} vs {fused:?}"),
        }
    }
    println!(
        "branch_where: chains with one root satisfying the condition {one_root}, with both \
         {both_roots}; BranchCondition {refused}, Unreachable {unreachable} (of 2000 poses)"
    );
    // Each case occurs, and the selection is not one fixed root: `minus` differs somewhere.
    assert!(
        one_root > 100 && refused > 10 && unreachable > 10,
        "the cases are exercised"
    );
    let pm = minus::Params::<f64>::nominal();
    let x = Vector2::new(0.0, 0.3);
    let (q, q_plus, q_minus) = (
        selected::Robot::ikm(&p, &x).expect("reachable"),
        plus::Robot::ikm(&pp, &x).expect("reachable"),
        minus::Robot::ikm(&pm, &x).expect("reachable"),
    );
    assert!(
        (q - q_minus).amax() < 1e-12 && (q - q_plus).amax() > 1.0,
        "{q:?}"
    );
    let x = Vector2::new(0.0, -0.3);
    let q = selected::Robot::ikm(&p, &x).expect("reachable");
    let q_plus = plus::Robot::ikm(&pp, &x).expect("reachable");
    assert!((q - q_plus).amax() < 1e-12, "{q:?}");
}

#[test]
fn f32_selects_the_same_roots() {
    let p64 = selected::Params::<f64>::nominal();
    let p32 = selected::Params::<f32>::nominal();
    for (x, z) in [(0.0, -0.3), (0.0, 0.3), (0.1, 0.25)] {
        let q64 = selected::Robot::ikm(&p64, &Vector2::new(x, z)).expect("reachable");
        let q32 = selected::Robot::ikm(&p32, &Vector2::new(x as f32, z as f32)).expect("reachable");
        for k in 0..2 {
            assert!(
                (f64::from(q32[k]) - q64[k]).abs() < 1e-4,
                "({x}, {z}): {q32:?} vs {q64:?}"
            );
        }
    }
}
