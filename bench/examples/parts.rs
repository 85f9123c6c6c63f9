//! Micro-benchmark of the hot parts of the H4 control step and FKM, robust to a loaded
//! machine: each function is timed in 30 batches of about 2 ms, and both the **minimum** and
//! the median ns per call are printed (the minimum is what the code costs when nothing else
//! runs on the core; the median is what `cargo bench` reports).
//!
//! ```sh
//! cargo run --release -p pkm-bench --example parts            # h4
//! cargo run --release -p pkm-bench --example parts -- all     # every robot
//! ```

use std::hint::black_box;

use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::fkm::{FkmConfig, fkm};
use pkm_bench::{opaque_call, opaque_pose_call};

/// Poses per trajectory.
const K: usize = pkm_bench::TRAJECTORY_POSES;
/// Timed batches per function.
const BATCHES: usize = 30;

/// (minimum, median) ns per call of `f(i)`: batches of about 2 ms, calibrated on 0.5 ms.
fn time(f: impl FnMut(usize)) -> (f64, f64) {
    let v = pkm_bench::batch_times(f, 5e-4, 2e-3, BATCHES);
    (v[0], v[BATCHES / 2])
}

fn robot<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    name: &str,
    centre: [f64; N],
    amplitude: [f64; N],
) {
    let p = Rb::nominal();
    let (xs, qs, q_meas, r_meas) = pkm_bench::trajectory::<Rb, N, R>(&p, centre, amplitude);
    let jac: Vec<_> = (0..K)
        .map(|k| Rb::constraint_jacobians(&p, &xs[k], &qs[k]))
        .collect();
    let prev = |k: usize| (k + K - 1) % K;
    let cfg = FkmConfig::default();
    let step = |k: usize| -> pkm::Result<SVector<f64, N>> {
        let (q, jac, t) = Rb::ikm_kinematics(black_box(&p), black_box(&xs[k]))?;
        black_box(&jac);
        let r = Rb::rkm(&p, &xs[k], &q);
        let er = SVector::<f64, R>::from_fn(|i, _| (r[i] - r_meas[k][i]) / Rb::SENSORS[i].ratio);
        Ok(t.apply(&(q - black_box(&q_meas[k])), &er))
    };
    let rows: Vec<(&str, (f64, f64))> = vec![
        ("ikm", time(|i| opaque_pose_call(Rb::ikm, &p, &xs, i % K))),
        (
            "ikm_with_constraint_jacobians",
            time(|i| opaque_pose_call(Rb::ikm_with_constraint_jacobians, &p, &xs, i % K)),
        ),
        (
            "constraints",
            time(|i| opaque_call(Rb::constraints, &p, &xs, &qs, i % K)),
        ),
        (
            "constraint_jacobians",
            time(|i| opaque_call(Rb::constraint_jacobians, &p, &xs, &qs, i % K)),
        ),
        (
            "linalg::solve_jacobian",
            time(|i| {
                let k = i % K;
                black_box(
                    pkm::linalg::solve_jacobian(black_box(&jac[k].0), black_box(&jac[k].1)).ok(),
                );
            }),
        ),
        (
            "jacobians",
            time(|i| opaque_call(Rb::jacobians, &p, &xs, &qs, i % K)),
        ),
        (
            "kinematics (J + TEJ)",
            time(|i| opaque_call(Rb::kinematics, &p, &xs, &qs, i % K)),
        ),
        (
            "ikm_kinematics",
            time(|i| opaque_pose_call(Rb::ikm_kinematics, &p, &xs, i % K)),
        ),
        (
            "step",
            time(|i| {
                black_box(step(i % K).ok());
            }),
        ),
        (
            "control_step (fused)",
            time(|i| {
                let k = i % K;
                black_box(
                    Rb::control_step(
                        black_box(&p),
                        black_box(&xs[k]),
                        black_box(&q_meas[k]),
                        black_box(&r_meas[k]),
                    )
                    .ok(),
                );
            }),
        ),
        (
            "tej_error (fused, at q)",
            time(|i| {
                let k = i % K;
                let (eq, er) = (q_meas[k] - qs[k], SVector::<f64, R>::repeat(1e-4));
                black_box(
                    Rb::tej_error(
                        black_box(&p),
                        black_box(&xs[k]),
                        black_box(&qs[k]),
                        &eq,
                        &er,
                    )
                    .ok(),
                );
            }),
        ),
        (
            "fkm",
            time(|i| {
                let k = i % K;
                black_box(
                    fkm::<Rb, f64, N, R>(black_box(&p), black_box(&qs[k]), &xs[prev(k)], &cfg).ok(),
                );
            }),
        ),
    ];
    for (f, (min, med)) in rows {
        println!("{name}/{f:<32} min {min:>9.1} ns   median {med:>9.1} ns");
    }
}

fn main() {
    let all = std::env::args().any(|a| a == "all");
    use pkm::robots::{delta, gough_stewart, h4, linear_delta};
    let deg = std::f64::consts::PI / 180.0;
    robot::<h4::Robot, 4, 1>("h4", [0.0, 0.0, -0.4, 0.0], [0.08, 0.08, 0.04, 25.0 * deg]);
    if all {
        robot::<delta::Robot, 3, 1>("delta", [0.0, 0.0, -0.95], [0.25, 0.25, 0.1]);
        robot::<linear_delta::Robot, 3, 1>("linear_delta", [0.0, 0.0, 0.1], [0.05, 0.05, 0.08]);
        robot::<gough_stewart::Robot, 6, 2>(
            "gough_stewart",
            [0.0, 0.0, 0.7, 0.0, 0.0, 0.0],
            [0.08, 0.08, 0.08, 8.0 * deg, 8.0 * deg, 8.0 * deg],
        );
    }
}
