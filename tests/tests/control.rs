//! Controllers (`pkm::control`) on H4.
//!
//! - Static check (the paper's simulation, quasi-static): geometric errors drawn in the
//!   paper's ranges, "real" robot = perturbed parameters, controllers on the nominal ones;
//!   the redundant controller's theta error against `e_joint / (1 + |j|^2)` on the 625-pose
//!   grid of Table 2, and the change of the x, y, z error norm.
//! - Closed loop: the three controllers driving a simulated H4 (unit-inertia joints with a
//!   load torque) settle at the equilibria of the static check.
//! - Sensor faults (drop, NaN, freeze, spike): fallback status, resumption, finite commands.
//! - NaN / bad inputs: typed errors, never a NaN command, state untouched.
//! - No allocation in any `step` (counting global allocator), nor in any generated function
//!   (kinematics and dynamics), FKM or redundant FKM of every robot of the test registry (`every_robot::*`).
//!
//! `cargo test -p pkm-tests --test control -- --nocapture` prints the figures.

use nalgebra::{SVector, Vector4};
use pkm::control::{
    CartesianPd, ComputedTorque, Controller as _, DesiredMotion, Fault, FaultConfig, JointPd, Mode,
    PidGains, RedundantPd,
};
use pkm::fkm::{FkmConfig, RedundantFkmConfig, fkm, fkm_redundant};
use pkm::robots::h4;
use pkm::{Error, ParallelRobot};
use pkm_sim::scenario::quintic;
use pkm_tests::Rng;
use pkm_tests::alloc_counter::{Counting, allocations_in};

type H4 = h4::Robot;
type V4 = Vector4<f64>;
type V1 = SVector<f64, 1>;
type P = h4::Params<f64>;

// Shorthands for the trait functions of H4 in f64.
fn ikm(p: &P, x: &V4) -> pkm::Result<V4> {
    <H4 as ParallelRobot<f64, 4, 1>>::ikm(p, x)
}
fn rkm(p: &P, x: &V4, q: &V4) -> V1 {
    <H4 as ParallelRobot<f64, 4, 1>>::rkm(p, x, q)
}
fn fkm_p(p: &P, q: &V4, start: &V4) -> pkm::Result<V4> {
    fkm::<H4, f64, 4, 1>(p, q, start, &FkmConfig::default()).map(|s| s.pose)
}

// ---------------------------------------------------------------------------------------------
// Counting allocator (`pkm_tests::alloc_counter`).

#[global_allocator]
static GLOBAL: Counting = Counting;

// ---------------------------------------------------------------------------------------------
// Geometric errors of the paper's simulation (docs/h4.md §3.1 and §2.7 item 7): forearms
// (parallelograms, L_i, 550 mm) -3..+10 mm, arms (motor-driven, l_i, 300 mm) -0.4..+0.6 mm,
// motor radii R_i +-0.5 mm, nacelle attachments d_i +-0.1 mm; uniform, seeded.

fn perturbed(rng: &mut Rng) -> P {
    let mut p = P::nominal();
    for i in 0..4 {
        p.L[i] += rng.uniform(-0.003, 0.010);
        p.l[i] += rng.uniform(-0.0004, 0.0006);
        p.R[i] += rng.uniform(-0.0005, 0.0005);
        p.d[i] += rng.uniform(-0.0001, 0.0001);
    }
    p
}

/// The 625 poses of Table 2: x, y in {-100, -50, 0, 50, 100} mm, z in {-450, -425, .., -350}
/// mm, theta in {-30, -15, 0, 15, 30} deg (nacelle).
fn grid() -> Vec<V4> {
    let mut poses = Vec::with_capacity(625);
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                for m in 0..5 {
                    poses.push(V4::new(
                        -0.1 + 0.05 * i as f64,
                        -0.1 + 0.05 * j as f64,
                        -0.45 + 0.025 * k as f64,
                        (-30.0 + 15.0 * m as f64).to_radians(),
                    ));
                }
            }
        }
    }
    poses
}

/// Quasi-static equilibrium of the redundant controller on the real robot `real`: the `q`
/// with `TEJ(x_d, q_d) [q_d - q; theta_d - theta_real(q)] = 0`, `theta_real(q)` from
/// `FKM_real(q)`, by Newton on `q` (Jacobian `-(motor + sensor H_real(q))`). Returns `q` and
/// the real pose.
fn redundant_equilibrium(nominal: &P, real: &P, x_d: &V4) -> (V4, V4) {
    let q_d = ikm(nominal, x_d).expect("grid pose reachable");
    let tej = <H4 as ParallelRobot<f64, 4, 1>>::tej(nominal, x_d, &q_d).expect("regular");
    let ratio = h4::SENSORS[0].ratio;
    let theta_d = rkm(nominal, x_d, &q_d)[0] / ratio;
    let mut q = q_d;
    let mut x = fkm_p(real, &q, x_d).expect("real FKM");
    for _ in 0..30 {
        let theta = rkm(real, &x, &q)[0] / ratio;
        let f = tej.apply(&(q_d - q), &V1::new(theta_d - theta));
        let h = <H4 as ParallelRobot<f64, 4, 1>>::sensor_jacobian(real, &x, &q).expect("regular");
        let jf = -(tej.motor + tej.sensor * h);
        let dq = jf.try_inverse().expect("regular equilibrium Jacobian") * f;
        q -= dq;
        x = fkm_p(real, &q, &x).expect("real FKM");
        if dq.amax() < 1e-15 {
            break;
        }
    }
    let theta = rkm(real, &x, &q)[0] / ratio;
    let f = tej.apply(&(q_d - q), &V1::new(theta_d - theta));
    assert!(f.amax() < 1e-13, "equilibrium not reached: {f:?}");
    (q, x)
}

/// The static check: 8 seeded draws of the geometric errors x the 625 grid poses.
///
/// - theta: `|e_red| <= 1.2 |e_joint| / (1 + |j|^2)` at every pose of every draw, `j` the
///   theta row of the nominal `J` at `x_d` (asserted);
/// - x, y, z: the norm of the x, y, z error, aggregated over the grid of each draw (rms, and
///   mean as in the paper's Table 3), changes by less than 10 % between the joint and the
///   redundant controller (asserted). Per pose the relative change is also computed and
///   printed (worst value, absolute change, count at or above 10 %): it is not bounded by
///   10 %, because at poses where the joint controller's x, y, z error is small (a few mm)
///   the redundant correction of theta moves x, y, z by a comparable absolute amount.
#[test]
fn static_check_redundant_vs_joint_on_table2_grid() {
    let nominal = P::nominal();
    let mut rng = Rng::new(2002);
    let poses = grid();
    let draws = 8;
    let (mut worst_ratio, mut worst_at) = (0.0f64, (0, V4::zeros()));
    let (mut worst_rel, mut worst_abs, mut worst_agg) = (0.0f64, 0.0f64, 0.0f64);
    let (mut violations, mut pose_xyz_over) = (0, 0);
    let (mut se_joint, mut se_red, mut sp_joint, mut sp_red, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut max_joint, mut max_red) = (0.0f64, 0.0f64);
    for draw in 0..draws {
        let real = perturbed(&mut rng);
        let (mut d_sp_joint, mut d_sp_red, mut d_p_joint, mut d_p_red) = (0.0, 0.0, 0.0, 0.0);
        for x_d in &poses {
            let q_d = ikm(&nominal, x_d).expect("grid pose reachable");
            let jac = <H4 as ParallelRobot<f64, 4, 1>>::jacobians(&nominal, x_d, &q_d).unwrap();
            let j = jac.j.row(3).transpose();
            // Joint PID at equilibrium: q = q_d, the real pose is FKM_real(q_d).
            let x_joint = fkm_p(&real, &q_d, x_d).expect("real FKM");
            let (_, x_red) = redundant_equilibrium(&nominal, &real, x_d);
            let e_joint = x_joint[3] - x_d[3];
            let e_red = x_red[3] - x_d[3];
            let predicted = e_joint.abs() / (1.0 + j.norm_squared());
            let ratio = e_red.abs() / predicted;
            if ratio > worst_ratio {
                worst_ratio = ratio;
                worst_at = (draw, *x_d);
            }
            if ratio > 1.2 {
                violations += 1;
            }
            let p_joint = (x_joint - x_d).fixed_rows::<3>(0).norm();
            let p_red = (x_red - x_d).fixed_rows::<3>(0).norm();
            let change = (p_red - p_joint).abs() / p_joint;
            worst_rel = worst_rel.max(change);
            worst_abs = worst_abs.max((p_red - p_joint).abs());
            if change >= 0.1 {
                pose_xyz_over += 1;
            }
            d_sp_joint += p_joint * p_joint;
            d_sp_red += p_red * p_red;
            d_p_joint += p_joint;
            d_p_red += p_red;
            se_joint += e_joint * e_joint;
            se_red += e_red * e_red;
            max_joint = max_joint.max(e_joint.abs());
            max_red = max_red.max(e_red.abs());
            n += 1.0;
        }
        let rms_change = ((d_sp_red / d_sp_joint).sqrt() - 1.0).abs();
        let mean_change = (d_p_red / d_p_joint - 1.0).abs();
        println!(
            "draw {draw}: xyz error rms joint {:.3} mm, redundant {:.3} mm ({:+.2} %); mean \
             {:.3} / {:.3} mm ({:+.2} %)",
            (d_sp_joint / 625.0).sqrt() * 1e3,
            (d_sp_red / 625.0).sqrt() * 1e3,
            ((d_sp_red / d_sp_joint).sqrt() - 1.0) * 100.0,
            d_p_joint / 625.0 * 1e3,
            d_p_red / 625.0 * 1e3,
            (d_p_red / d_p_joint - 1.0) * 100.0
        );
        worst_agg = worst_agg.max(rms_change).max(mean_change);
        sp_joint += d_sp_joint;
        sp_red += d_sp_red;
    }
    println!(
        "static check, {draws} error draws x 625 poses: theta error rms joint {:.3} deg \
         (max {:.3}), redundant {:.4} deg (max {:.4}); xyz error rms joint {:.3} mm, redundant \
         {:.3} mm",
        (se_joint / n).sqrt().to_degrees(),
        max_joint.to_degrees(),
        (se_red / n).sqrt().to_degrees(),
        max_red.to_degrees(),
        (sp_joint / n).sqrt() * 1e3,
        (sp_red / n).sqrt() * 1e3
    );
    println!(
        "worst |e_red| (1 + |j|^2) / |e_joint| = {worst_ratio:.4} (draw {}, pose {:?}); poses \
         above 1.2: {violations}",
        worst_at.0, worst_at.1,
    );
    println!(
        "xyz error norm: worst change of a draw's rms or mean {:.2} %; per pose: worst relative \
         change {:.1} %, worst absolute change {:.3} mm, {pose_xyz_over} of {} poses at or \
         above 10 %",
        worst_agg * 100.0,
        worst_rel * 100.0,
        worst_abs * 1e3,
        n
    );
    assert_eq!(violations, 0, "worst ratio {worst_ratio}");
    assert!(worst_agg < 0.1, "xyz error norm changed by {worst_agg}");
}

// ---------------------------------------------------------------------------------------------
// Closed loop on a simulated H4.

/// Joint inertia (kg m^2) and load torque (N m) of the simulated plant.
const INERTIA: f64 = 0.02;
const LOAD: f64 = 0.5;
const DT: f64 = 1e-3;

/// PID with a triple closed-loop pole at 10 Hz on `INERTIA`:
/// `(s + w)^3 = s^3 + 3 w s^2 + 3 w^2 s + w^3`.
fn gains() -> PidGains<f64, 4> {
    let w = std::f64::consts::TAU * 10.0;
    PidGains::uniform(
        3.0 * INERTIA * w * w,
        INERTIA * w.powi(3),
        3.0 * INERTIA * w,
    )
}

/// The three controllers behind one trait object, as a machine's control loop holds them.
type Controller = dyn pkm::Controller<f64, 4, 1>;

fn joint_pd() -> JointPd<H4, f64, 4, 1> {
    JointPd::new(P::nominal(), gains())
}
fn redundant_pd() -> RedundantPd<H4, f64, 4, 1> {
    RedundantPd::new(P::nominal(), gains())
}
/// Without the chi-square gate: the tests drive robots with geometric errors far beyond the
/// sensor sigmas on purpose (the gate itself: `tests/tests/ok_means_valid.rs`).
fn cartesian_pd() -> CartesianPd<H4, f64, 4, 1> {
    CartesianPd::new(
        P::nominal(),
        gains(),
        RedundantFkmConfig::quantisation::<H4>(1e-4).without_chi2_gate(),
    )
}

/// H4 plant: `INERTIA q'' = u - LOAD` per joint (semi-implicit Euler), pose `FKM_real(q)`,
/// gripper reading `RKM_real` quantised to the encoder resolution.
struct Plant {
    real: P,
    q: V4,
    q_dot: V4,
    x: V4,
}

impl Plant {
    fn at(real: P, x: &V4) -> Self {
        let q = ikm(&real, x).expect("reachable");
        Plant {
            real,
            q,
            q_dot: V4::zeros(),
            x: *x,
        }
    }
    fn reading(&self) -> V1 {
        let res = h4::SENSORS[0].resolution;
        rkm(&self.real, &self.x, &self.q).map(|v| (v / res).round() * res)
    }
    fn advance(&mut self, u: &V4) {
        self.q_dot += (u - V4::repeat(LOAD)) * (DT / INERTIA);
        self.q += self.q_dot * DT;
        self.x = fkm_p(&self.real, &self.q, &self.x).expect("plant FKM");
    }
}

/// Runs `ctl` on `plant` holding `x_d` for `steps` periods with sound readings; every
/// command must be finite and use `mode`.
fn hold(ctl: &mut Controller, plant: &mut Plant, x_d: &V4, steps: usize, mode: Mode) {
    for k in 0..steps {
        let r = plant.reading();
        let cmd = ctl
            .step(x_d, &V4::zeros(), &plant.q, Some(&r), DT)
            .expect("step");
        assert_eq!(cmd.status.mode, mode, "step {k}: {:?}", cmd.status);
        assert!(cmd.torque.iter().all(|v| v.is_finite()));
        plant.advance(&cmd.torque);
    }
}

/// The controllers settle where the static analysis says, under a constant load (integral).
#[test]
fn closed_loop_equilibria_match_static_analysis() {
    let nominal = P::nominal();
    let x_d = V4::new(0.1, -0.1, -0.4, 0.2);
    // Ideal robot, joint PID: no static error despite the load.
    let mut plant = Plant::at(nominal, &V4::new(0.09, -0.09, -0.41, 0.15));
    hold(&mut joint_pd(), &mut plant, &x_d, 3000, Mode::Joint);
    let ideal_err = (plant.x - x_d).amax();
    println!("ideal robot, joint PID: pose error {ideal_err:.2e} after 3 s");
    assert!(ideal_err < 1e-9, "{ideal_err:e}");

    let mut rng = Rng::new(77);
    for draw in 0..3 {
        let real = perturbed(&mut rng);
        let q_d = ikm(&nominal, &x_d).unwrap();
        let e_joint = fkm_p(&real, &q_d, &x_d).unwrap()[3] - x_d[3];
        let (_, x_red) = redundant_equilibrium(&nominal, &real, &x_d);
        let e_pred = x_red[3] - x_d[3];

        let mut plant = Plant::at(real, &x_d);
        hold(&mut joint_pd(), &mut plant, &x_d, 3000, Mode::Joint);
        let e_j = plant.x[3] - x_d[3];
        let mut plant = Plant::at(real, &x_d);
        hold(&mut redundant_pd(), &mut plant, &x_d, 3000, Mode::Redundant);
        let e_r = plant.x[3] - x_d[3];
        let mut plant = Plant::at(real, &x_d);
        hold(&mut cartesian_pd(), &mut plant, &x_d, 3000, Mode::Cartesian);
        let e_c = plant.x[3] - x_d[3];
        println!(
            "draw {draw}: theta error joint {:.4} deg (static {:.4}), redundant {:.4} deg \
             (static {:.4}), cartesian {:.4} deg",
            e_j.to_degrees(),
            e_joint.to_degrees(),
            e_r.to_degrees(),
            e_pred.to_degrees(),
            e_c.to_degrees()
        );
        // One gripper count is 1.09e-4 rad of theta: the quantised loop may rest within a few.
        let count = h4::SENSORS[0].resolution / h4::SENSORS[0].ratio;
        assert!((e_j - e_joint).abs() < 1e-9, "joint: {e_j} vs {e_joint}");
        assert!(
            (e_r - e_pred).abs() < 3.0 * count,
            "redundant: {e_r} vs {e_pred}"
        );
        // The Cartesian law trusts the gripper about (|j| sigma_q / sigma_r)^2 ~ 190 times more
        // than the motors for theta: its theta error is a small fraction of the joint one.
        assert!(
            e_c.abs() < 0.05 * e_joint.abs() + 3.0 * count,
            "cartesian: {e_c}"
        );
    }
}

/// What the test does to the reading at step `k` (given the true reading).
#[derive(Clone, Copy)]
enum Tamper {
    None,
    Drop,
    Nan,
    Freeze,
    Spike,
}

/// Runs `ctl` along a 0.5 s move (theta 0 -> 0.3 rad, 0.1 m in x, then a hold) on a perturbed
/// H4, tampering with the reading on `window` (steps); returns the statuses and checks that
/// every command is finite.
fn run_with_tamper(
    ctl: &mut Controller,
    tamper: Tamper,
    window: std::ops::Range<usize>,
    total: usize,
) -> Vec<(Mode, Option<Fault>)> {
    let mut rng = Rng::new(99);
    let real = perturbed(&mut rng);
    let a = V4::new(-0.05, 0.0, -0.42, 0.0);
    let b = V4::new(0.05, 0.02, -0.4, 0.3);
    let mut plant = Plant::at(real, &a);
    let mut frozen = V1::zeros();
    let mut out = Vec::with_capacity(total);
    for k in 0..total {
        let (x_d, xd) = quintic(&a, &b, 0.5, k as f64 * DT);
        let true_r = plant.reading();
        if k == window.start {
            frozen = true_r;
        }
        let inside = window.contains(&k);
        let r = match (inside, tamper) {
            (false, _) | (true, Tamper::None) => Some(true_r),
            (true, Tamper::Drop) => None,
            (true, Tamper::Nan) => Some(V1::new(f64::NAN)),
            (true, Tamper::Freeze) => Some(frozen),
            (true, Tamper::Spike) => Some(true_r + V1::new(1.0)),
        };
        let cmd = ctl.step(&x_d, &xd, &plant.q, r.as_ref(), DT).expect("step");
        assert!(
            cmd.torque.iter().all(|v| v.is_finite()),
            "NaN command at step {k}"
        );
        out.push((cmd.status.mode, cmd.status.fault));
        plant.advance(&cmd.torque);
    }
    out
}

fn check_faults(mut make: impl FnMut() -> Box<Controller>, own: Mode) {
    let total = 700;
    // Drop and NaN: every tampered step falls back, the next sound one resumes.
    for (tamper, expected) in [
        (Tamper::Drop, Fault::Missing),
        (Tamper::Nan, Fault::NonFinite { sensor: 0 }),
    ] {
        let s = run_with_tamper(&mut *make(), tamper, 100..160, total);
        for (k, st) in s.iter().enumerate() {
            if (100..160).contains(&k) {
                assert_eq!(*st, (Mode::Joint, Some(expected)), "step {k}");
            } else {
                assert_eq!(*st, (own, None), "step {k}");
            }
        }
    }
    // Spike: +1 rad of gripper reading (0.25 rad of theta) for 20 steps.
    let s = run_with_tamper(&mut *make(), Tamper::Spike, 200..220, total);
    for (k, st) in s.iter().enumerate() {
        if (200..220).contains(&k) {
            assert!(
                matches!(st, (Mode::Joint, Some(Fault::Implausible { sensor: 0, innovation })) if *innovation > 0.2),
                "step {k}: {st:?}"
            );
        } else {
            assert_eq!(*st, (own, None), "step {k}");
        }
    }
    // Freeze for 300 steps during the move: detected after frozen_steps (50) unchanged steps
    // and then on every step until the reading changes again.
    let frozen_steps = FaultConfig::<f64, 1>::default().frozen_steps;
    let s = run_with_tamper(&mut *make(), Tamper::Freeze, 100..400, total);
    let first = s
        .iter()
        .position(|st| matches!(st.1, Some(Fault::Frozen { .. })))
        .expect("freeze detected");
    println!("{own:?}: freeze from step 100 detected at step {first}");
    assert!(first <= 100 + frozen_steps + 1, "detected late: {first}");
    for (k, st) in s.iter().enumerate().take(400).skip(first) {
        assert!(
            matches!(st, (Mode::Joint, Some(Fault::Frozen { sensor: 0, .. }))),
            "step {k}: {st:?}"
        );
    }
    // After the freeze: resumes (possibly after an implausible jump back), and the last
    // 200 steps are all sound.
    for (k, st) in s.iter().enumerate().skip(total - 200) {
        assert_eq!(*st, (own, None), "step {k}");
    }
    // Untampered run: never a fault.
    let s = run_with_tamper(&mut *make(), Tamper::None, 0..0, total);
    assert!(s.iter().all(|st| *st == (own, None)));
}

#[test]
fn redundant_pd_sensor_faults_fall_back_and_resume() {
    check_faults(|| Box::new(redundant_pd()), Mode::Redundant);
}

#[test]
fn cartesian_pd_sensor_faults_fall_back_and_resume() {
    check_faults(|| Box::new(cartesian_pd()), Mode::Cartesian);
}

// ---------------------------------------------------------------------------------------------
// Bad inputs.

fn check_bad_inputs(make: &dyn Fn() -> Box<Controller>, own: Mode) {
    let x_d = V4::new(0.02, -0.03, -0.4, 0.1);
    let q = ikm(&P::nominal(), &x_d).unwrap();
    let r = rkm(&P::nominal(), &x_d, &q);
    let z = V4::zeros();
    let nan4 = |i: usize, v: f64| {
        let mut a = x_d;
        a[i] = v;
        a
    };
    let mut qn = q;
    qn[1] = f64::NAN;
    let cases: [(V4, V4, V4, f64, &str); 9] = [
        (nan4(0, f64::NAN), z, q, DT, "pose"),
        (nan4(3, f64::INFINITY), z, q, DT, "pose"),
        (x_d, V4::repeat(f64::NAN), q, DT, "desired velocity"),
        (x_d, z, qn, DT, "joints"),
        (x_d, z, V4::repeat(f64::NEG_INFINITY), DT, "joints"),
        (x_d, z, q, f64::NAN, "dt"),
        (x_d, z, q, f64::INFINITY, "dt"),
        (x_d, z, q, 0.0, "dt"),
        (x_d, z, q, -1e-3, "dt"),
    ];
    for (xd, xdd, qq, dt, what) in cases {
        let mut ctl = make();
        assert_eq!(
            ctl.step(&xd, &xdd, &qq, Some(&r), dt),
            Err(Error::NonFinite { what }),
            "{own:?} {what}"
        );
    }
    // Unreachable desired pose.
    let mut ctl = make();
    assert!(matches!(
        ctl.step(&V4::new(0.0, 0.0, -1.0, 0.0), &z, &q, Some(&r), DT),
        Err(Error::Unreachable { .. })
    ));
    // An erroring step leaves the state as it was: same commands as a fresh controller.
    let mut a = make();
    let mut b = make();
    let q2 = q + V4::repeat(1e-3);
    let _ = b.step(&x_d, &z, &qn, Some(&r), DT);
    let _ = b.step(&x_d, &z, &q, Some(&r), f64::NAN);
    for qq in [q, q2, q] {
        let ua = a.step(&x_d, &z, &qq, Some(&r), DT).unwrap();
        let ub = b.step(&x_d, &z, &qq, Some(&r), DT).unwrap();
        assert_eq!(ua, ub);
    }
    // NaN / infinite readings: a fallback (or ignored by the joint PID), a finite command.
    for rr in [V1::new(f64::NAN), V1::new(f64::INFINITY)] {
        let mut ctl = make();
        let cmd = ctl.step(&x_d, &z, &q2, Some(&rr), DT).unwrap();
        assert!(cmd.torque.iter().all(|v| v.is_finite()));
        if own == Mode::Joint {
            assert_eq!(cmd.status.fault, None);
        } else {
            assert_eq!(cmd.status.fault, Some(Fault::NonFinite { sensor: 0 }));
        }
    }
    // Everything NaN at once.
    let mut ctl = make();
    let all = V4::repeat(f64::NAN);
    assert!(
        ctl.step(&all, &all, &all, Some(&V1::new(f64::NAN)), f64::NAN)
            .is_err()
    );
}

#[test]
fn nan_inputs_give_errors_never_nan_commands() {
    check_bad_inputs(&|| Box::new(joint_pd()), Mode::Joint);
    check_bad_inputs(&|| Box::new(redundant_pd()), Mode::Redundant);
    check_bad_inputs(&|| Box::new(cartesian_pd()), Mode::Cartesian);
    // NaN gains: the command would be NaN, so it is an error.
    let mut ctl = redundant_pd();
    ctl.gains.kp[2] = f64::NAN;
    let x_d = V4::new(0.0, 0.0, -0.4, 0.0);
    let q = ikm(&P::nominal(), &x_d).unwrap() + V4::repeat(1e-3);
    assert_eq!(
        ctl.step(&x_d, &V4::zeros(), &q, None, DT),
        Err(Error::NonFinite { what: "command" })
    );
}

// ---------------------------------------------------------------------------------------------
// No allocation.

#[test]
fn no_allocation_in_steps_and_generated_functions() {
    let nominal = P::nominal();
    let mut rng = Rng::new(5);
    let real = perturbed(&mut rng);
    let a = V4::new(-0.05, 0.0, -0.42, 0.0);
    let b = V4::new(0.05, 0.02, -0.4, 0.3);
    let mut joint = joint_pd();
    let mut red = redundant_pd();
    let mut cart = cartesian_pd();
    let mut torque = ComputedTorque::new(redundant_pd());
    let mut plants = [
        Plant::at(real, &a),
        Plant::at(real, &a),
        Plant::at(real, &a),
        Plant::at(real, &a),
    ];
    let mut sink = 0.0;
    let count = allocations_in(|| {
        for k in 0..600 {
            let (x_d, xd) = quintic(&a, &b, 0.5, k as f64 * DT);
            for (c, plant) in plants.iter_mut().enumerate() {
                let r = plant.reading();
                // Sound readings, and a fault window in the middle.
                let r = match k {
                    200..210 => None,
                    210..220 => Some(V1::new(f64::NAN)),
                    220..230 => Some(r + V1::new(1.0)),
                    _ => Some(r),
                };
                let cmd = match c {
                    0 => joint.step(&x_d, &xd, &plant.q, r.as_ref(), DT),
                    1 => red.step(&x_d, &xd, &plant.q, r.as_ref(), DT),
                    2 => cart.step(&x_d, &xd, &plant.q, r.as_ref(), DT),
                    // Computed torque (the feed-forward of the generated inverse dynamics).
                    _ => {
                        let motion = DesiredMotion {
                            x: x_d,
                            xd,
                            xdd: V4::repeat(0.1),
                        };
                        torque.step_motion(&motion, &plant.q, r.as_ref(), DT)
                    }
                };
                if let Ok(cmd) = cmd {
                    plant.advance(&cmd.torque);
                }
            }
            // Erroring steps allocate nothing either.
            let _ = red.step(&V4::repeat(f64::NAN), &xd, &plants[1].q, None, DT);
            // The generated functions, typed and trait forms.
            let pose = h4::Pose::from_vector(&x_d);
            if let Ok(q) = h4::ikm(&nominal, &pose) {
                if let Ok(j) = h4::jacobians(&nominal, &pose, &q) {
                    sink += j.j[(3, 2)];
                }
                if let Ok(t) = h4::tej(&nominal, &pose, &q) {
                    sink += t[(0, 4)];
                }
                sink += h4::rkm(&nominal, &pose, &q).gripper;
            }
            if let Ok(q) = ikm(&nominal, &x_d) {
                if let Ok(t) = <H4 as ParallelRobot<f64, 4, 1>>::tej(&nominal, &x_d, &q) {
                    sink += t.sensor[0];
                }
                let r = rkm(&nominal, &x_d, &q);
                let cfg = RedundantFkmConfig::quantisation::<H4>(1e-4);
                if let Ok(s) = fkm_redundant::<H4, f64, 4, 1>(&nominal, &q, &r, &a, &cfg) {
                    sink += s.pose[0];
                }
            }
        }
    });
    println!("allocations in 600 x 4 controller steps + generated functions: {count} ({sink:.3})");
    assert_eq!(count, 0);
    // The counter works: a Vec allocates.
    let control = allocations_in(|| {
        let v = std::hint::black_box(vec![1u8; 16]);
        drop(v);
    });
    assert_eq!(control, 1);
}

/// Every generated function of every robot, and the solvers built on them, allocate nothing.
fn exercise<Rb: pkm::RobotDynamics<f64, N, R>, const N: usize, const R: usize>(sink: &mut f64) {
    let p = Rb::nominal();
    let x0 = pkm_tests::home::<Rb, N, R>();
    let cfg = RedundantFkmConfig::quantisation::<Rb>(1e-4);
    let count = allocations_in(|| {
        for k in 0..50 {
            let mut x = x0;
            x[0] += 1e-3 * k as f64;
            let Ok(q) = Rb::ikm(&p, &x) else { continue };
            *sink += Rb::constraints(&p, &x, &q)[0];
            *sink += Rb::constraint_jacobians(&p, &x, &q).0[(0, 0)];
            *sink += Rb::jacobians(&p, &x, &q).map_or(0.0, |j| j.j[(0, 0)]);
            *sink += Rb::rkm(&p, &x, &q).sum();
            *sink += Rb::sensor_jacobians(&p, &x, &q).0.sum();
            *sink += Rb::sensor_jacobian(&p, &x, &q).map_or(0.0, |h| h.sum());
            *sink += Rb::tej(&p, &x, &q).map_or(0.0, |t| t.motor[(0, 0)]);
            *sink += Rb::kinematics(&p, &x, &q).map_or(0.0, |(j, t)| j.j[(0, 0)] + t.motor[(0, 0)]);
            *sink += Rb::ikm_kinematics(&p, &x).map_or(0.0, |(q, _, _)| q[0]);
            *sink += Rb::ikm_with_constraint_jacobians(&p, &x).map_or(0.0, |(q, _, _)| q[0]);
            let (q_meas, r_meas) = (q * 0.99, Rb::rkm(&p, &x, &q) * 0.99);
            *sink += Rb::control_step(&p, &x, &q_meas, &r_meas).map_or(0.0, |s| s.e[0]);
            *sink += Rb::tej_error(&p, &x, &q, &(q - q_meas), &SVector::repeat(1e-4))
                .map_or(0.0, |e| e[0]);
            // The fused step's exact path (taken for a non-finite error) allocates nothing either.
            let nan = SVector::repeat(f64::NAN);
            *sink += Rb::tej_error(&p, &x, &q, &(q - q_meas), &nan).map_or(1.0, |e| e[0].min(1.0));
            let (mut df_dp, mut dh_dp) = ([0.0f64; 256], [0.0f64; 256]);
            let slots = Rb::PARAM_NAMES.len();
            if let (Some(f), Some(h)) = (df_dp.get_mut(..N * slots), dh_dp.get_mut(..R * slots)) {
                *sink +=
                    Rb::param_jacobians_into(&p, &x, &q, f, h).map_or(0.0, |()| f.iter().sum());
                *sink +=
                    Rb::param_sensitivities_into(&p, &x, &q, f, h).map_or(0.0, |()| f.iter().sum());
            }
            *sink += pkm::fkm::fkm::<Rb, f64, N, R>(&p, &q, &x0, &pkm::fkm::FkmConfig::default())
                .map_or(0.0, |s| s.pose[0]);
            let r = Rb::rkm(&p, &x, &q);
            *sink +=
                fkm_redundant::<Rb, f64, N, R>(&p, &q, &r, &x0, &cfg).map_or(0.0, |s| s.pose[0]);
            // The dynamics (docs/dynamics.md).
            let (qd, qdd) = (SVector::repeat(0.1), SVector::repeat(1.0));
            let xd = Rb::jacobians(&p, &x, &q).map_or(SVector::zeros(), |j| j.j * qd);
            *sink += Rb::acceleration_bias(&p, &x, &q, &xd, &qd).map_or(0.0, |b| b[0]);
            *sink += Rb::mass_matrix(&p, &x, &q).map_or(0.0, |m| m[(0, 0)]);
            *sink += Rb::inverse_dynamics(&p, &x, &q, &qd, &qdd).map_or(0.0, |t| t[0]);
            *sink += Rb::forward_dynamics(&p, &x, &q, &qd, &qdd).map_or(0.0, |a| a[0]);
            *sink += Rb::kinetic_energy(&p, &x, &q, &qd).unwrap_or(0.0);
            *sink += Rb::potential_energy(&p, &x, &q).unwrap_or(0.0);
            // Errors allocate nothing either.
            *sink += Rb::ikm(&p, &SVector::repeat(f64::NAN)).map_or(1.0, |q| q[0]);
            *sink += Rb::inverse_dynamics(&p, &x, &q, &SVector::repeat(f64::NAN), &qdd)
                .map_or(1.0, |t| t[0]);
        }
    });
    assert_eq!(count, 0, "{}: {count} allocations", Rb::NAME);
}

/// The allocation test, once per robot of the registry.
macro_rules! allocation_test {
    ($name:ident, $module:path, $n:literal, $r:literal, $entry:expr) => {
        mod $name {
            use $module as robot;

            #[test]
            fn every_generated_function_allocates_nothing() {
                let mut sink = 0.0;
                super::exercise::<robot::Robot, $n, $r>(&mut sink);
                assert!(sink.is_finite());
            }
        }
    };
}

/// One module per robot of the registry (beside `h4`, the model module imported above).
mod every_robot {
    use super::*;

    pkm_tests::for_every_robot!(allocation_test);
}
