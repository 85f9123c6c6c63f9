//! The parts of the fused control step (`ikm`, the fused IKM + constraint Jacobians, the
//! runtime tail `pkm::__private::tej_error` alone, `tej_error` at a given q, the whole
//! `control_step`) for h4 and delta, timed in 7 interleaved rounds (10 batches of ~2 ms each),
//! printing the median of the round medians and the minimum batch: the variants compared
//! under the same load.
//!
//! ```sh
//! cargo run --release -p pkm-bench --example step_parts [-- h4|delta]
//! PROFILE_SECS=4 perf record -e cpu-clock target/release/examples/step_parts h4   # only control_step, in a loop
//! ```
use nalgebra::SVector;
use pkm::__private::{StepJacobians, tej_error};
use pkm::ParallelRobot;
use pkm_bench::opaque_pose_call;
use std::hint::black_box;

/// Poses per trajectory.
const K: usize = pkm_bench::TRAJECTORY_POSES;

/// A timed part: its label and one call on call index `i`.
type Variant<'a> = (&'static str, Box<dyn FnMut(usize) + 'a>);

fn robot<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    name: &str,
    centre: [f64; N],
    amplitude: [f64; N],
    loop_secs: f64,
) {
    let p = Rb::nominal();
    let (xs, qs, q_meas, r_meas) = pkm_bench::trajectory::<Rb, N, R>(&p, centre, amplitude);
    let jac: Vec<StepJacobians<f64, N, R>> = (0..K)
        .map(|k| {
            let (jx, jq) = Rb::constraint_jacobians(&p, &xs[k], &qs[k]);
            let (hx, hq) = Rb::sensor_jacobians(&p, &xs[k], &qs[k]);
            StepJacobians {
                jx,
                jq: jq.diagonal(),
                hx,
                hq,
            }
        })
        .collect();
    let eq: Vec<SVector<f64, N>> = (0..K).map(|k| qs[k] - q_meas[k]).collect();
    let er = SVector::<f64, R>::repeat(1e-4);
    // One opaque call of each part on pose k.
    let step = |k: usize| {
        let (x, qm, rm) = (
            black_box(&xs[k]),
            black_box(&q_meas[k]),
            black_box(&r_meas[k]),
        );
        black_box(Rb::control_step(black_box(&p), x, qm, rm).ok());
    };
    let tail = |k: usize| {
        let (j, e) = (black_box(&jac[k]), black_box(&eq[k]));
        black_box(tej_error::<Rb, f64, N, R>(j, e, black_box(&er)).ok());
    };
    let at_q = |k: usize| {
        let (x, q, e) = (black_box(&xs[k]), black_box(&qs[k]), black_box(&eq[k]));
        black_box(Rb::tej_error(black_box(&p), x, q, e, black_box(&er)).ok());
    };
    if loop_secs > 0.0 {
        let t = std::time::Instant::now();
        let mut i = 0usize;
        while t.elapsed().as_secs_f64() < loop_secs {
            for _ in 0..1000 {
                step(i % K);
                i += 1;
            }
        }
        return;
    }
    let mut variants: Vec<Variant<'_>> = vec![
        (
            "ikm",
            Box::new(|i| opaque_pose_call(Rb::ikm, &p, &xs, i % K)),
        ),
        (
            "ikm+cj",
            Box::new(|i| opaque_pose_call(Rb::ikm_with_constraint_jacobians, &p, &xs, i % K)),
        ),
        ("tail", Box::new(|i| tail(i % K))),
        ("tej_error", Box::new(|i| at_q(i % K))),
        ("control_step", Box::new(|i| step(i % K))),
    ];
    let rounds = 7;
    let mut med = vec![Vec::new(); variants.len()];
    let mut min = vec![f64::INFINITY; variants.len()];
    for _ in 0..rounds {
        for (j, (_, f)) in variants.iter_mut().enumerate() {
            let v = pkm_bench::batch_times(&mut *f, 5e-4, 2e-3, 10);
            med[j].push(v[5]);
            min[j] = min[j].min(v[0]);
        }
    }
    for (j, (label, _)) in variants.iter().enumerate() {
        med[j].sort_by(f64::total_cmp);
        println!(
            "{name}/{label:<16} median {:>8.1}  min {:>8.1}",
            med[j][rounds / 2],
            min[j]
        );
    }
}

fn main() {
    use pkm::robots::{delta, h4};
    let deg = std::f64::consts::PI / 180.0;
    let prof: f64 = std::env::var("PROFILE_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let which = std::env::args().nth(1).unwrap_or_default();
    if which != "delta" {
        robot::<h4::Robot, 4, 1>(
            "h4",
            [0.0, 0.0, -0.4, 0.0],
            [0.08, 0.08, 0.04, 25.0 * deg],
            prof,
        );
    }
    if which != "h4" {
        robot::<delta::Robot, 3, 1>("delta", [0.0, 0.0, -0.95], [0.25, 0.25, 0.1], prof);
    }
}
