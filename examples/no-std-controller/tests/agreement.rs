//! The no_std f32 path gives the std f32 results.
//!
//! Two comparisons per period of the H4 trajectory: the closed loop of [`run`] (real pose
//! and torques), and the open-loop kinematics at the desired pose (the nominal IKM `q_d`
//! and RKM `r_d`), which isolate what one evaluation of the math functions changes.
//!
//! `std_f32_trace.txt` is the f32 trace of [`run`] built with std (`pkm/std`: `f32::sin`
//! and the other functions of the platform's libm), written by
//! `BLESS=1 cargo test -p no-std-controller --features std --test agreement`.
//! `cargo test -p no-std-controller` builds `pkm` without std (the `libm` crate's math)
//! and compares its trace with that file; CI runs both builds.
//!
//! The two math libraries may round a `sin`, `cos`, `atan2` or `acos` differently in the
//! last place, and the closed loop carries such a difference to the later steps, so the
//! traces need not be bit-identical. The yardstick is f32's own error: channel by channel,
//! the largest difference between the two f32 paths must be at most a fraction of the
//! largest difference between the f32 and the f64 run (the same code in f64):
//! [`OPEN_LOOP`] for the kinematics, [`CLOSED_LOOP`] for the loop, where each path's
//! rounding feeds back into its next steps. Measured (Linux, glibc): 7216 of the 13000
//! values differ; the open-loop ratios are at most 0.75 (at most 1.2e-7 absolute), the
//! closed-loop ones at most 1.55 (torque of motor 2).

use std::cmp::Ordering;
use std::path::Path;

use no_std_controller::{DT, Sample, h4, run, trajectory};
use pkm::ParallelRobot;
use pkm::nalgebra::{self, RealField};

/// Control periods compared (1 s at 1 kHz: a full circle of the trajectory).
const STEPS: usize = 1000;

/// Largest accepted max|no_std f32 - std f32| / max|f32 - f64| of the open-loop channels.
const OPEN_LOOP: f64 = 1.0;

/// The same for the closed-loop channels: the two paths are two f32 roundings of one
/// loop, each about as far from f64 as the other, so up to twice that distance apart.
const CLOSED_LOOP: f64 = 2.0;

/// Channels of a period: pose (4), torque (4), then the open-loop `q_d` (4) and `r_d` (1).
const CHANNELS: usize = 13;
/// The first `LOOP_CHANNELS` channels come from the closed loop.
const LOOP_CHANNELS: usize = 8;

/// The channels of every period of the trajectory, in `T`.
fn rows<T: RealField + Copy + Default>() -> Vec<[T; CHANNELS]> {
    let mut trace = vec![Sample::<T>::default(); STEPS];
    run(&mut trace).expect("the run succeeds");
    let p = h4::Params::<T>::nominal();
    trace
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let (x_d, _) = trajectory(nalgebra::convert::<f64, T>(k as f64 * DT));
            let q_d = <h4::Robot as ParallelRobot<T, 4, 1>>::ikm(&p, &x_d).expect("reachable");
            let r_d = <h4::Robot as ParallelRobot<T, 4, 1>>::rkm(&p, &x_d, &q_d);
            let open = q_d.iter().chain(r_d.iter());
            let mut row = [T::zero(); CHANNELS];
            for (slot, v) in row.iter_mut().zip(s.x.iter().chain(&s.torque).chain(open)) {
                *slot = *v;
            }
            row
        })
        .collect()
}

/// One line per period: the channels as f32 bit patterns in hex (exact).
fn render(rows: &[[f32; CHANNELS]]) -> String {
    let lines: Vec<String> = rows
        .iter()
        .map(|r| r.map(|v| format!("{:08x}", v.to_bits())).join(" "))
        .collect();
    lines.join("\n") + "\n"
}

fn parse(text: &str) -> Vec<[f32; CHANNELS]> {
    text.lines()
        .map(|line| {
            let words: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(words.len(), CHANNELS, "a reference line: {line}");
            std::array::from_fn(|c| {
                f32::from_bits(u32::from_str_radix(words[c], 16).expect("hex f32 bits"))
            })
        })
        .collect()
}

/// Largest absolute difference per channel between two runs (NaN if any is NaN).
fn max_difference(a: &[[f64; CHANNELS]], b: &[[f64; CHANNELS]]) -> [f64; CHANNELS] {
    let mut worst = [0.0f64; CHANNELS];
    for (ra, rb) in a.iter().zip(b) {
        for c in 0..CHANNELS {
            let d = (ra[c] - rb[c]).abs();
            worst[c] = if d.is_nan() { d } else { worst[c].max(d) };
        }
    }
    worst
}

fn widen(rows: &[[f32; CHANNELS]]) -> Vec<[f64; CHANNELS]> {
    rows.iter().map(|r| r.map(f64::from)).collect()
}

#[test]
fn no_std_f32_trace_matches_the_std_f32_trace() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/std_f32_trace.txt");
    let ours = rows::<f32>();
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(&path, render(&ours)).unwrap();
    }
    let reference = parse(&std::fs::read_to_string(&path).expect("the reference trace"));
    assert_eq!(reference.len(), STEPS);
    let differing = ours
        .iter()
        .flatten()
        .zip(reference.iter().flatten())
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    let (ours, reference) = (widen(&ours), widen(&reference));
    let paths = max_difference(&ours, &reference);
    let f32_error = max_difference(&reference, &rows::<f64>());
    let mut failed = Vec::new();
    println!(
        "{differing} of {} values differ in their bits",
        STEPS * CHANNELS
    );
    for c in 0..CHANNELS {
        let fraction = if c < LOOP_CHANNELS {
            CLOSED_LOOP
        } else {
            OPEN_LOOP
        };
        let ratio = paths[c] / f32_error[c];
        println!(
            "channel {c:2}: |this - std f32| {:.3e}, |std f32 - f64| {:.3e}, ratio {ratio:.3} (at most {fraction})",
            paths[c], f32_error[c]
        );
        // A NaN on either side is incomparable, hence a failure.
        let within = paths[c].partial_cmp(&(fraction * f32_error[c]));
        if !matches!(within, Some(Ordering::Less | Ordering::Equal)) {
            failed.push(c);
        }
    }
    assert!(
        failed.is_empty(),
        "channels {failed:?} differ by more than their bound"
    );
}
