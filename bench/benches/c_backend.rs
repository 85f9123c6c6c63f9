//! The emitted C (`pkmc emit-c`, gcc -O2 through the `c-backend-tests` crate's build) against
//! the Rust functions of the same robots, side by side in this process: the fused control step,
//! the IKM and the FKM (Newton from the previous pose of the trajectory, the way a machine
//! controller calls it every period), for H4, Delta, linear Delta and Gough-Stewart.
//!
//! `cargo bench -p pkm-bench --bench c_backend` first asserts that C and Rust agree on every
//! pose (1e-12 relative), then times every variant with the plain harness of
//! `pkm_bench::interleaved`: `ROUNDS` rounds, each timing every variant once, and prints
//! per variant the median of the round medians and the minimum batch, and the ratio C / Rust.
//! The CasADi peer of the H4 step is in `benches/control_step.rs`. Without `--bench` the
//! checks run once.

#![allow(unsafe_code)] // the calls into the emitted C, with buffers of the declared sizes

use std::hint::black_box;

mod common;
use c_backend_tests::ffi::Error as CError;
use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::fkm::FkmConfig;
use pkm_bench::{Variant, relative_diff};

/// Poses per trajectory.
const K: usize = pkm_bench::TRAJECTORY_POSES;
/// Interleaved rounds of the plain harness.
const ROUNDS: usize = 7;

/// The emitted C functions of one robot (the `double` build), as raw pointers.
struct CFunctions {
    ikm: unsafe extern "C" fn(*const f64, *const f64, *mut f64, *mut CError) -> i32,
    step: unsafe extern "C" fn(
        *const f64,
        *const f64,
        *const f64,
        *const f64,
        *mut f64,
        *mut f64,
        *mut f64,
        *mut CError,
    ) -> i32,
    fkm: unsafe extern "C" fn(
        *const f64,
        *const f64,
        *const f64,
        *const core::ffi::c_void,
        *mut f64,
        *mut usize,
        *mut f64,
        *mut CError,
    ) -> i32,
}

/// The `double` build's IKM, control step and FKM of robot module `m`.
macro_rules! c_functions {
    ($m:ident: $ikm:ident, $step:ident, $fkm:ident) => {{
        use c_backend_tests::robots::$m as m;
        CFunctions {
            ikm: m::$ikm,
            step: m::$step,
            fkm: m::$fkm,
        }
    }};
}

/// One robot's trajectory with the C functions beside the Rust ones.
struct Subject<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> {
    name: &'static str,
    p: Rb::Params,
    slots: Vec<f64>,
    xs: Vec<SVector<f64, N>>,
    qs: Vec<SVector<f64, N>>,
    q_meas: Vec<SVector<f64, N>>,
    r_meas: Vec<SVector<f64, R>>,
    c: CFunctions,
}

impl<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> Subject<Rb, N, R> {
    fn new(name: &'static str, c: CFunctions, (centre, amplitude): ([f64; N], [f64; N])) -> Self {
        let p = Rb::nominal();
        let (xs, qs, q_meas, r_meas) = pkm_bench::trajectory::<Rb, N, R>(&p, centre, amplitude);
        let slots = (0..Rb::PARAM_NAMES.len())
            .map(|k| Rb::param(&p, k).unwrap_or(f64::NAN))
            .collect();
        Self {
            name,
            p,
            slots,
            xs,
            qs,
            q_meas,
            r_meas,
            c,
        }
    }

    fn c_ikm(&self, k: usize) -> (i32, SVector<f64, N>) {
        let mut q = SVector::<f64, N>::zeros();
        let mut err = CError::default();
        // SAFETY: slots, x and q have the sizes the prototype declares (PARAM_SLOTS, N, N).
        let status = unsafe {
            (self.c.ikm)(
                self.slots.as_ptr(),
                self.xs[k].as_ptr(),
                q.as_mut_ptr(),
                &mut err,
            )
        };
        (status, q)
    }

    fn c_step(&self, k: usize) -> (i32, [SVector<f64, N>; 2], SVector<f64, R>) {
        let (mut q, mut e, mut r) = (
            SVector::<f64, N>::zeros(),
            SVector::<f64, N>::zeros(),
            SVector::<f64, R>::zeros(),
        );
        let mut err = CError::default();
        // SAFETY: every buffer has its declared size (N, N, R; outputs N, R, N).
        let status = unsafe {
            (self.c.step)(
                self.slots.as_ptr(),
                self.xs[k].as_ptr(),
                self.q_meas[k].as_ptr(),
                self.r_meas[k].as_ptr(),
                q.as_mut_ptr(),
                r.as_mut_ptr(),
                e.as_mut_ptr(),
                &mut err,
            )
        };
        (status, [q, e], r)
    }

    /// The C FKM at pose `k`'s joints from pose `k - 1` (default configuration).
    fn c_fkm(&self, k: usize) -> (i32, SVector<f64, N>, usize) {
        let mut x = SVector::<f64, N>::zeros();
        let (mut iterations, mut residual) = (0usize, 0.0f64);
        let mut err = CError::default();
        // SAFETY: buffers of N values; a null configuration selects the defaults.
        let status = unsafe {
            (self.c.fkm)(
                self.slots.as_ptr(),
                self.qs[k].as_ptr(),
                self.xs[k - 1].as_ptr(),
                core::ptr::null(),
                x.as_mut_ptr(),
                &mut iterations,
                &mut residual,
                &mut err,
            )
        };
        (status, x, iterations)
    }

    // The same algorithm as the C: the closed form of the translational platforms, else Newton.
    fn rust_fkm(&self, k: usize) -> pkm::Result<pkm::FkmSolution<f64, N>> {
        pkm::fkm::<Rb, f64, N, R>(&self.p, &self.qs[k], &self.xs[k - 1], &FkmConfig::default())
    }

    /// Asserts C = Rust at every pose (status, outputs, FKM iterations).
    fn check_agreement(&self) {
        let mut worst = 0.0f64;
        for k in 0..K {
            let q = Rb::ikm(&self.p, &self.xs[k]).expect("reachable");
            let (status, cq) = self.c_ikm(k);
            assert_eq!(status, 0, "{}: C ikm at pose {k}", self.name);
            worst = worst.max(relative_diff(cq.as_slice(), q.as_slice()));
            let s = Rb::control_step(&self.p, &self.xs[k], &self.q_meas[k], &self.r_meas[k])
                .expect("step");
            let (status, [cq, ce], cr) = self.c_step(k);
            assert_eq!(status, 0, "{}: C step at pose {k}", self.name);
            worst = worst
                .max(relative_diff(cq.as_slice(), s.q.as_slice()))
                .max(relative_diff(ce.as_slice(), s.e.as_slice()))
                .max(relative_diff(cr.as_slice(), s.r.as_slice()));
            if k > 0 {
                let f = self.rust_fkm(k).expect("fkm");
                let (status, cx, iterations) = self.c_fkm(k);
                assert_eq!(status, 0, "{}: C fkm at pose {k}", self.name);
                assert_eq!(iterations, f.iterations, "{}: FKM iterations", self.name);
                worst = worst.max(relative_diff(cx.as_slice(), f.pose.as_slice()));
            }
        }
        assert!(worst <= 1e-12, "{}: C vs Rust {worst:e}", self.name);
        println!(
            "{}: emitted C vs Rust at {K} poses (ikm, control step, fkm): worst {worst:.2e}",
            self.name
        );
    }

    /// Rust and C of each function, alternating, as (label, median, min) rows.
    fn rows(&self, quick: bool) -> Vec<(String, f64, f64)> {
        let mut variants: Vec<Variant<'_>> = vec![
            (
                "control_step, Rust".into(),
                Box::new(|k| {
                    black_box(
                        Rb::control_step(
                            black_box(&self.p),
                            black_box(&self.xs[k]),
                            black_box(&self.q_meas[k]),
                            black_box(&self.r_meas[k]),
                        )
                        .ok(),
                    );
                }),
            ),
            (
                "control_step, C".into(),
                Box::new(|k| {
                    black_box(self.c_step(black_box(k)));
                }),
            ),
            (
                "ikm, Rust".into(),
                Box::new(|k| {
                    black_box(Rb::ikm(black_box(&self.p), black_box(&self.xs[k])).ok());
                }),
            ),
            (
                "ikm, C".into(),
                Box::new(|k| {
                    black_box(self.c_ikm(black_box(k)));
                }),
            ),
            (
                "fkm from the previous pose, Rust".into(),
                Box::new(|k| {
                    black_box(self.rust_fkm(black_box(k)).ok());
                }),
            ),
            (
                "fkm from the previous pose, C".into(),
                Box::new(|k| {
                    black_box(self.c_fkm(black_box(k)));
                }),
            ),
        ];
        let times = pkm_bench::interleaved(quick, ROUNDS, |i| 1 + i % (K - 1), &mut variants);
        variants
            .iter()
            .zip(times)
            .map(|((label, _), (median, min))| (format!("{} {label}", self.name), median, min))
            .collect()
    }
}

fn main() {
    let quick = common::quick();
    use pkm::robots::{delta, gough_stewart, h4, linear_delta};
    let deg = std::f64::consts::PI / 180.0;
    let mut rows = Vec::new();
    let h4 = Subject::<h4::Robot, 4, 1>::new(
        "h4",
        c_functions!(h4_d: h4_d_ikm, h4_d_control_step, h4_d_fkm),
        ([0.0, 0.0, -0.4, 0.0], [0.08, 0.08, 0.04, 25.0 * deg]),
    );
    h4.check_agreement();
    rows.extend(h4.rows(quick));
    let delta = Subject::<delta::Robot, 3, 1>::new(
        "delta",
        c_functions!(delta_d: delta_d_ikm, delta_d_control_step, delta_d_fkm),
        ([0.0, 0.0, -0.95], [0.25, 0.25, 0.1]),
    );
    delta.check_agreement();
    rows.extend(delta.rows(quick));
    let linear = Subject::<linear_delta::Robot, 3, 1>::new(
        "linear_delta",
        c_functions!(linear_delta_d: linear_delta_d_ikm, linear_delta_d_control_step, linear_delta_d_fkm),
        ([0.0, 0.0, 0.1], [0.05, 0.05, 0.08]),
    );
    linear.check_agreement();
    rows.extend(linear.rows(quick));
    let gs = Subject::<gough_stewart::Robot, 6, 2>::new(
        "gough_stewart",
        c_functions!(gough_stewart_d: gough_stewart_d_ikm, gough_stewart_d_control_step, gough_stewart_d_fkm),
        (
            [0.0, 0.0, 0.7, 0.0, 0.0, 0.0],
            [0.08, 0.08, 0.08, 8.0 * deg, 8.0 * deg, 8.0 * deg],
        ),
    );
    gs.check_agreement();
    rows.extend(gs.rows(quick));
    if quick {
        return;
    }
    println!(
        "\n{:<52} {:>10} {:>10} {:>12}",
        "variant", "median ns", "min ns", "C / Rust"
    );
    for pair in rows.chunks(2) {
        let [(rust, rm, rn), (c, cm, cn)] = pair else {
            continue;
        };
        println!("{rust:<52} {rm:>10.1} {rn:>10.1}");
        println!(
            "{c:<52} {cm:>10.1} {cn:>10.1} {:>5.2} ({:.2} by minima)",
            cm / rm,
            cn / rn
        );
    }
}
