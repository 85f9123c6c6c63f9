//! The fused redundant-sensor control step (`ParallelRobot::control_step`, generated per
//! robot) against the separate calls it replaces, and, for H4, against CasADi-generated C of
//! the same step (`bench/casadi/gen_h4_step.py`, compiled by `bench/build.rs` when present).
//!
//! `cargo bench -p pkm-bench --bench control_step` asserts agreement on every pose of each
//! robot's trajectory (fused vs separate to 1e-12; CasADi vs pkm to 1e-10), runs criterion on
//! `control_step` and the separate step, then times every variant with a plain harness,
//! interleaved: `ROUNDS` rounds, each timing every variant once (10 batches of ~2 ms, median
//! per call), and prints per variant the median of the round medians and the minimum batch,
//! plus the ratio pkm / CasADi for each CasADi variant. Without `--bench` the checks run once.

use std::hint::black_box;

use criterion::Criterion;

mod common;
use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm_bench::{Variant, relative_diff};

/// Poses per trajectory.
const K: usize = pkm_bench::TRAJECTORY_POSES;
/// Interleaved rounds of the plain harness.
const ROUNDS: usize = 7;

/// One step's inputs: poses, measured joints and readings.
struct Inputs<const N: usize, const R: usize> {
    xs: Vec<SVector<f64, N>>,
    q_meas: Vec<SVector<f64, N>>,
    r_meas: Vec<SVector<f64, R>>,
}

/// The step written with the separate calls (`ikm_kinematics`, `rkm`, `Tej::apply`).
fn separate<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    x: &SVector<f64, N>,
    q_meas: &SVector<f64, N>,
    r_meas: &SVector<f64, R>,
) -> pkm::Result<pkm::ControlStep<f64, N, R>> {
    let (q, jac, t) = Rb::ikm_kinematics(p, x)?;
    black_box(&jac);
    let r = Rb::rkm(p, x, &q);
    let ratio = SVector::<f64, R>::from_fn(|k, _| Rb::SENSORS[k].ratio);
    let e = t.apply(&(q - q_meas), &(r - r_meas).component_div(&ratio));
    Ok(pkm::ControlStep { q, r, e })
}

fn robot<Rb, const N: usize, const R: usize>(
    c: &mut Criterion,
    quick: bool,
    name: &str,
    (centre, amplitude): ([f64; N], [f64; N]),
) -> Vec<(String, f64, f64)>
where
    Rb: ParallelRobot<f64, N, R> + ParallelRobot<f32, N, R>,
{
    let p = <Rb as ParallelRobot<f64, N, R>>::nominal();
    let (xs, _, q_meas, r_meas) = pkm_bench::trajectory::<Rb, N, R>(&p, centre, amplitude);
    let inputs = Inputs { xs, q_meas, r_meas };
    let fused = |k: usize| {
        <Rb as ParallelRobot<f64, N, R>>::control_step(
            black_box(&p),
            black_box(&inputs.xs[k]),
            black_box(&inputs.q_meas[k]),
            black_box(&inputs.r_meas[k]),
        )
    };
    let old = |k: usize| {
        separate::<Rb, N, R>(
            black_box(&p),
            black_box(&inputs.xs[k]),
            black_box(&inputs.q_meas[k]),
            black_box(&inputs.r_meas[k]),
        )
    };
    let mut worst = 0.0f64;
    for k in 0..K {
        let (a, b) = (
            fused(k).expect("fused step"),
            old(k).expect("separate step"),
        );
        worst = worst
            .max(relative_diff(a.q.as_slice(), b.q.as_slice()))
            .max(relative_diff(a.r.as_slice(), b.r.as_slice()))
            .max(relative_diff(a.e.as_slice(), b.e.as_slice()));
    }
    assert!(worst <= 1e-12, "{name}: fused vs separate {worst:e}");
    println!("{name}: fused step vs separate calls at {K} poses: worst {worst:.2e}");
    let p32 = <Rb as ParallelRobot<f32, N, R>>::nominal();
    let cast = |v: &[f64]| -> Vec<f32> { v.iter().map(|&x| x as f32).collect() };
    let xs32: Vec<SVector<f32, N>> = inputs
        .xs
        .iter()
        .map(|x| SVector::from_iterator(cast(x.as_slice())))
        .collect();
    let qm32: Vec<SVector<f32, N>> = inputs
        .q_meas
        .iter()
        .map(|x| SVector::from_iterator(cast(x.as_slice())))
        .collect();
    let rm32: Vec<SVector<f32, R>> = inputs
        .r_meas
        .iter()
        .map(|x| SVector::from_iterator(cast(x.as_slice())))
        .collect();
    if !quick {
        c.bench_function(&format!("{name}/control_step"), |b| {
            let mut k = 0;
            b.iter(|| {
                k = (k + 1) % K;
                black_box(fused(k).ok())
            })
        });
        c.bench_function(&format!("{name}/step_separate"), |b| {
            let mut k = 0;
            b.iter(|| {
                k = (k + 1) % K;
                black_box(old(k).ok())
            })
        });
    }
    let mut variants: Vec<Variant<'_>> = vec![
        (
            "control_step (fused)".into(),
            Box::new(|k| {
                black_box(fused(k).ok());
            }),
        ),
        (
            "step, separate calls".into(),
            Box::new(|k| {
                black_box(old(k).ok());
            }),
        ),
        (
            "control_step f32".into(),
            Box::new(|k| {
                let s = <Rb as ParallelRobot<f32, N, R>>::control_step(
                    black_box(&p32),
                    black_box(&xs32[k]),
                    black_box(&qm32[k]),
                    black_box(&rm32[k]),
                );
                black_box(s.ok());
            }),
        ),
    ];
    if name == "h4" {
        emitted_c::variant(&mut variants, &inputs);
    }
    #[cfg(casadi_peer)]
    if name == "h4" {
        let flat = |k: usize| {
            let s = fused(k).ok()?;
            Some(
                s.q.iter()
                    .chain(s.r.iter())
                    .chain(s.e.iter())
                    .copied()
                    .collect(),
            )
        };
        casadi::variants(&mut variants, &inputs, flat);
    }
    let times = pkm_bench::interleaved(quick, ROUNDS, |i| i % K, &mut variants);
    variants
        .iter()
        .zip(times)
        .map(|((label, _), (median, min))| (format!("{name} {label}"), median, min))
        .collect()
}

/// The H4 step in the C that `pkmc emit-c` prints (gcc -O2, built by `c-backend-tests`), beside
/// the CasADi peer (`benches/c_backend.rs` has the other robots and the IKM and FKM).
#[allow(unsafe_code)] // the C function's calling convention
mod emitted_c {
    use super::{Inputs, Variant, black_box};
    use c_backend_tests::ffi::Error;
    use c_backend_tests::robots::h4_d;
    use pkm::ParallelRobot;
    use pkm::robots::h4;

    /// Adds the emitted-C step of H4 (N = 4, R = 1; other robots are skipped).
    pub fn variant<'a, const N: usize, const R: usize>(
        variants: &mut Vec<Variant<'a>>,
        inputs: &'a Inputs<N, R>,
    ) {
        if (N, R) != (h4_d::N, h4_d::R) {
            return;
        }
        let p = h4::Robot::nominal();
        let slots: Vec<f64> = (0..h4_d::SLOTS)
            .map(|k| h4::Robot::param(&p, k).unwrap_or(f64::NAN))
            .collect();
        variants.push((
            "emitted C step (gcc -O2)".into(),
            Box::new(move |k| {
                let (mut q, mut r, mut e) = ([0.0; 4], [0.0; 1], [0.0; 4]);
                let mut err = Error::default();
                // SAFETY: slots has SLOTS values, the pose and joints N = 4, the reading R = 1,
                // and the outputs the sizes the prototype declares.
                let status = unsafe {
                    h4_d::h4_d_control_step(
                        slots.as_ptr(),
                        black_box(inputs.xs[k].as_ptr()),
                        inputs.q_meas[k].as_ptr(),
                        inputs.r_meas[k].as_ptr(),
                        q.as_mut_ptr(),
                        r.as_mut_ptr(),
                        e.as_mut_ptr(),
                        &mut err,
                    )
                };
                black_box((status, q, r, e));
            }),
        ));
    }
}

/// The CasADi-generated C of the H4 step, called in this process on the same poses.
#[cfg(casadi_peer)]
#[allow(unsafe_code)] // the C functions' calling convention
mod casadi {
    use super::{Inputs, K, Variant, black_box, relative_diff};

    type Int = i64; // casadi_int = long long int
    type Eval =
        unsafe extern "C" fn(*const *const f64, *const *mut f64, *mut Int, *mut f64, i32) -> i32;
    type Work = unsafe extern "C" fn(*mut Int, *mut Int, *mut Int, *mut Int) -> i32;

    /// Declares each generated function and its `_work` (sizes of its work arrays).
    macro_rules! casadi_functions {
        ($($eval:ident, $work:ident;)*) => {
            unsafe extern "C" {
                $(
                    fn $eval(arg: *const *const f64, res: *const *mut f64, iw: *mut Int, w: *mut f64, mem: i32) -> i32;
                    fn $work(a: *mut Int, r: *mut Int, iw: *mut Int, w: *mut Int) -> i32;
                )*
            }
        };
    }
    casadi_functions! {
        h4_step_full, h4_step_full_work;
        h4_step_transposed, h4_step_transposed_work;
        h4_step_minor, h4_step_minor_work;
    }

    /// One generated function with its work arrays (allocated once, before timing).
    struct Peer {
        eval: Eval,
        arg: Vec<*const f64>,
        res: Vec<*mut f64>,
        iw: Vec<Int>,
        w: Vec<f64>,
    }

    impl Peer {
        fn new(eval: Eval, work: Work) -> Self {
            let (mut a, mut r, mut i, mut w) = (0, 0, 0, 0);
            // SAFETY: the sizes are written to the four locals.
            unsafe { work(&mut a, &mut r, &mut i, &mut w) };
            Peer {
                eval,
                arg: vec![std::ptr::null(); a.max(3) as usize],
                res: vec![std::ptr::null_mut(); r.max(3) as usize],
                iw: vec![0; i.max(1) as usize],
                w: vec![0.0; w.max(1) as usize],
            }
        }

        /// (q, r, e) of the step at x with the measured joints and reading.
        fn call(&mut self, x: &[f64], qm: &[f64], rm: &[f64]) -> [f64; 9] {
            let mut out = [0.0; 9];
            let (q, rest) = out.split_at_mut(4);
            let (r, e) = rest.split_at_mut(1);
            self.arg[..3].copy_from_slice(&[x.as_ptr(), qm.as_ptr(), rm.as_ptr()]);
            self.res[..3].copy_from_slice(&[q.as_mut_ptr(), r.as_mut_ptr(), e.as_mut_ptr()]);
            // SAFETY: arg / res hold at least sz_arg / sz_res pointers to buffers of the
            // function's input and output sizes (4, 4, 1 / 4, 1, 4), iw and w their work sizes.
            unsafe {
                (self.eval)(
                    self.arg.as_ptr(),
                    self.res.as_ptr(),
                    self.iw.as_mut_ptr(),
                    self.w.as_mut_ptr(),
                    0,
                )
            };
            out
        }
    }

    /// Adds the three CasADi variants, after asserting that each agrees with pkm (`pkm(k)`:
    /// q, r, e of the fused step at pose k) to 1e-10 at every pose.
    pub fn variants<'a, const N: usize, const R: usize>(
        variants: &mut Vec<Variant<'a>>,
        inputs: &'a Inputs<N, R>,
        pkm: impl Fn(usize) -> Option<Vec<f64>>,
    ) {
        // The C functions are H4's: 4 pose variables, 1 sensor.
        if (N, R) != (4, 1) {
            return;
        }
        let peers: [(&str, Eval, Work); 3] = [
            ("CasADi C, full solve", h4_step_full, h4_step_full_work),
            (
                "CasADi C, transposed solve",
                h4_step_transposed,
                h4_step_transposed_work,
            ),
            (
                "CasADi C, inverse by minors",
                h4_step_minor,
                h4_step_minor_work,
            ),
        ];
        for (label, eval, work) in peers {
            let mut peer = Peer::new(eval, work);
            let mut worst = 0.0f64;
            for k in 0..K {
                let got = peer.call(
                    inputs.xs[k].as_slice(),
                    inputs.q_meas[k].as_slice(),
                    inputs.r_meas[k].as_slice(),
                );
                let want = pkm(k).expect("pkm step");
                worst = worst.max(relative_diff(&got, &want));
            }
            assert!(worst <= 1e-10, "{label}: differs from pkm by {worst:e}");
            println!("h4: {label} vs pkm at {K} poses: worst {worst:.2e}");
            variants.push((
                label.to_string(),
                Box::new(move |k| {
                    let x = black_box(&inputs.xs[k]);
                    black_box(peer.call(
                        x.as_slice(),
                        inputs.q_meas[k].as_slice(),
                        inputs.r_meas[k].as_slice(),
                    ));
                }),
            ));
        }
    }
}

fn main() {
    let quick = common::quick();
    let mut c = common::criterion();
    use pkm::robots::{delta, gough_stewart, h4, linear_delta};
    let deg = std::f64::consts::PI / 180.0;
    let only = std::env::var("PKM_BENCH_ONLY").ok();
    let want = |n: &str| only.as_deref().is_none_or(|v| v.split(',').any(|w| w == n));
    let mut rows = Vec::new();
    if want("h4") {
        let h4 = ([0.0, 0.0, -0.4, 0.0], [0.08, 0.08, 0.04, 25.0 * deg]);
        rows.extend(robot::<h4::Robot, 4, 1>(&mut c, quick, "h4", h4));
    }
    if want("delta") {
        let d = ([0.0, 0.0, -0.95], [0.25, 0.25, 0.1]);
        rows.extend(robot::<delta::Robot, 3, 1>(&mut c, quick, "delta", d));
    }
    if want("linear_delta") {
        let d = ([0.0, 0.0, 0.1], [0.05, 0.05, 0.08]);
        rows.extend(robot::<linear_delta::Robot, 3, 1>(
            &mut c,
            quick,
            "linear_delta",
            d,
        ));
    }
    if want("gough_stewart") {
        let g = (
            [0.0, 0.0, 0.7, 0.0, 0.0, 0.0],
            [0.08, 0.08, 0.08, 8.0 * deg, 8.0 * deg, 8.0 * deg],
        );
        rows.extend(robot::<gough_stewart::Robot, 6, 2>(
            &mut c,
            quick,
            "gough_stewart",
            g,
        ));
    }
    if quick {
        return;
    }
    println!("\n{:<44} {:>12} {:>12}", "variant", "median ns", "min ns");
    for (label, median, min) in &rows {
        println!("{label:<44} {median:>12.1} {min:>12.1}");
    }
    let fused = rows.iter().find(|r| r.0 == "h4 control_step (fused)");
    let peers: Vec<_> = rows
        .iter()
        .filter(|r| r.0.starts_with("h4 CasADi"))
        .collect();
    if let (Some(f), false) = (fused, peers.is_empty()) {
        println!(
            "\n{:<44} {:>14} {:>14}",
            "pkm / CasADi", "median ratio", "min ratio"
        );
        for p in &peers {
            println!("{:<44} {:>14.2} {:>14.2}", p.0, f.1 / p.1, f.2 / p.2);
        }
        if let Some(c) = rows.iter().find(|r| r.0 == "h4 emitted C step (gcc -O2)") {
            println!(
                "\n{:<44} {:>14} {:>14}",
                "emitted C / ...", "median ratio", "min ratio"
            );
            println!(
                "{:<44} {:>14.2} {:>14.2}",
                "pkm control_step (Rust)",
                c.1 / f.1,
                c.2 / f.2
            );
            for p in &peers {
                println!("{:<44} {:>14.2} {:>14.2}", p.0, c.1 / p.1, c.2 / p.2);
            }
        }
        let best = peers
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|p| p.0.as_str());
        println!("best CasADi variant (median): {}", best.unwrap_or("-"));
    }
}
