//! Helical Delta (robots/helical_delta.robot): a chain without a closed-form IKM, solved
//! numerically by the generated code, against an independent solve of the geometry written
//! here: the crank end `B_i(q) = R a_i + r (cos q a_i + sin q u_i) + lead q / (2 pi) ez`, the
//! rod to `P_i = D + e a_i`, the highest root of `|B_i - P_i|^2 = rod^2` in [-170, 170] deg,
//! bracketed on a scan of 20 000 joints and closed by bisection alone (no Newton, no slope).
//!
//! Test workspace: the cylinder of 30 mm radius, z from -280 to -240 mm
//! (`pkm_tests::registry::helical_delta_pose`). The generic battery (Jacobians, TEJ, f32,
//! robustness, FKM) runs it through the registry; the parameter Jacobians against dual numbers
//! are in tests/tests/param_jacobians.rs.

use nalgebra::Vector3;
use pkm::fkm::{FkmConfig, fkm};
use pkm::robots::helical_delta;
use pkm::{Error, ParallelRobot};
use pkm_tests::alloc_counter::{Counting, allocations_in};
use pkm_tests::registry::{HELICAL_DELTA, seed_offset};
use pkm_tests::{Bound, closure_residuals};

#[global_allocator]
static GLOBAL: Counting = Counting;

type V3 = Vector3<f64>;
type Helical = helical_delta::Robot;
const N: usize = 3;
const R: usize = 1;

const ALPHA_DEG: [f64; 3] = [90.0, 210.0, 330.0];
const SCREW_RADIUS: f64 = 0.200;
const CRANK: f64 = 0.100;
const LEAD: f64 = 0.040;
const ROD: f64 = 0.320;
const EFFECTOR: f64 = 0.040;
const RANGE_DEG: f64 = 170.0;

fn frame(i: usize) -> (V3, V3) {
    let a = ALPHA_DEG[i].to_radians();
    let radial = V3::new(a.cos(), a.sin(), 0.0);
    (radial, V3::z().cross(&radial))
}

/// `|B_i(q) - P_i|^2 - rod^2`.
fn closure(i: usize, d: &V3, q: f64) -> f64 {
    let (a, u) = frame(i);
    let b = SCREW_RADIUS * a
        + CRANK * (q.cos() * a + q.sin() * u)
        + V3::z() * (LEAD * q / std::f64::consts::TAU);
    let p = d + EFFECTOR * a;
    (b - p).norm_squared() - ROD * ROD
}

/// The highest root of chain `i` in the range: the last sign change of a fine scan, then
/// bisection to adjacent floats.
fn independent_joint(i: usize, d: &V3) -> Option<f64> {
    const STEPS: usize = 20_000;
    let (lo, hi) = (-RANGE_DEG.to_radians(), RANGE_DEG.to_radians());
    let at = |k: usize| lo + (hi - lo) * k as f64 / STEPS as f64;
    let k = (0..STEPS)
        .rev()
        .find(|&k| (closure(i, d, at(k)) < 0.0) != (closure(i, d, at(k + 1)) < 0.0))?;
    let (mut a, mut b) = (at(k), at(k + 1));
    let negative_at_a = closure(i, d, a) < 0.0;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (closure(i, d, m) < 0.0) == negative_at_a {
            a = m;
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

fn nominal() -> helical_delta::Params<f64> {
    helical_delta::Params::nominal()
}

#[test]
fn numeric_ikm_matches_an_independent_solve_at_1000_poses() {
    let p = nominal();
    let checks = [
        Bound::new("max |q - independent|", "rad", 1e-10),
        Bound::new("max |closure|", "m^2", 1e-15),
    ];
    let poses = HELICAL_DELTA.battery_poses(seed_offset::CLOSURE).take(1000);
    closure_residuals::<Helical, N, R, 2>(
        &p,
        poses,
        checks,
        |x, q| {
            let (mut dq, mut f) = (0.0f64, 0.0f64);
            for i in 0..3 {
                let reference = independent_joint(i, x).expect("a root in the test workspace");
                dq = dq.max((q[i] - reference).abs());
                f = f.max(closure(i, x, q[i]).abs());
            }
            [dq, f]
        },
        1e-15,
    );
}

#[test]
fn out_of_reach_is_unreachable_with_the_chain_and_bad_input_is_typed() {
    let p = nominal();
    // Far below: no rod reaches.
    let far = V3::new(0.0, 0.0, -0.395);
    match <Helical as ParallelRobot<f64, N, R>>::ikm(&p, &far) {
        Err(Error::Unreachable {
            chain,
            discriminant,
        }) => {
            assert!(
                (1..=3).contains(&chain) && discriminant < 0.0,
                "{chain} {discriminant}"
            );
        }
        other => panic!("{other:?}"),
    }
    let nan = V3::new(f64::NAN, 0.0, -0.26);
    assert!(matches!(
        <Helical as ParallelRobot<f64, N, R>>::ikm(&p, &nan),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn the_branch_is_the_highest_root_of_the_range() {
    // At the workspace centre each chain has two roots; the IKM takes the upper one.
    let p = nominal();
    let x = V3::new(0.0, 0.0, -0.26);
    let q = <Helical as ParallelRobot<f64, N, R>>::ikm(&p, &x).expect("reachable");
    for i in 0..3 {
        assert!(q[i] > 0.0 && q[i] < RANGE_DEG.to_radians(), "{q}");
        let lower = (-RANGE_DEG as i32..0)
            .map(|d| f64::from(d).to_radians())
            .any(|a| (closure(i, &x, a) < 0.0) != (closure(i, &x, a + 1f64.to_radians()) < 0.0));
        assert!(lower, "chain {} has its second root below 0", i + 1);
    }
}

#[test]
fn the_numeric_ikm_and_its_users_allocate_nothing() {
    let p = nominal();
    let poses: Vec<V3> = HELICAL_DELTA
        .battery_poses(seed_offset::CLOSURE)
        .take(200)
        .collect();
    let start = V3::new(0.0, 0.0, -0.26);
    let mut sink = 0.0;
    let count = allocations_in(|| {
        for x in &poses {
            if let Ok(q) = <Helical as ParallelRobot<f64, N, R>>::ikm(&p, x) {
                sink += q[0];
                if let Ok((q, jx, _)) =
                    <Helical as ParallelRobot<f64, N, R>>::ikm_with_constraint_jacobians(&p, x)
                {
                    sink += q[1] + jx[(0, 0)];
                }
                if let Ok(t) = <Helical as ParallelRobot<f64, N, R>>::tej(&p, x, &q) {
                    sink += t.sensor[0];
                }
                if let Ok(s) = fkm::<Helical, f64, N, R>(&p, &q, &start, &FkmConfig::default()) {
                    sink += s.pose[2];
                }
            }
            // The refusals allocate nothing either.
            let far = V3::new(x[0], x[1], -0.395);
            sink += f64::from(u8::from(
                <Helical as ParallelRobot<f64, N, R>>::ikm(&p, &far).is_err(),
            ));
        }
    });
    println!("allocations in 200 x (IKM, fused IKM, TEJ, FKM, a refusal): {count} ({sink:.3})");
    assert_eq!(count, 0);
    let control = allocations_in(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert!(control > 0, "the counter counts");
}
