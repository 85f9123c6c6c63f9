//! Generated kinematics vs a generic run-time baseline, and macro expansion times.
//!
//! `cargo bench -p pkm-bench` runs criterion on every generated function of every robot of
//! `pkm::robots` (ikm, rkm, jacobians, tej and the full redundant control step), on the macro
//! expansion of each model, then times the same functions and the baseline of
//! [`pkm_bench::Baseline`] with a plain harness (10 batches, median per call) and prints the
//! table `name generated_ns baseline_ns ratio tape_ns tape_ratio`. Before any timing it asserts
//! that baseline and generated outputs agree within 1e-6.
//!
//! Without `--bench` (`cargo test --benches`) everything runs once, as a test.
//!
//! FKM (`pkm::fkm::fkm`, Newton from the previous pose of the trajectory) is timed against a
//! baseline Newton on the interpreted constraints with finite-difference `J_x`.

use std::hint::black_box;
use std::time::Instant;

use criterion::Criterion;

mod common;
use nalgebra::{SMatrix, SVector};
use pkm::ParallelRobot;
use pkm::fkm::{FkmConfig, fkm};
use pkm_bench::{Baseline, Interp, opaque_call, opaque_pose_call};

/// Poses per trajectory (a closed Lissajous loop around the centre pose).
const K: usize = pkm_bench::TRAJECTORY_POSES;
/// Timed batches per function in the ratio table.
const BATCHES: usize = 10;
/// Agreement required of the baseline before timing.
const AGREE: f64 = 1e-6;

/// One row of the ratio table.
struct Row {
    name: String,
    generated: f64,
    baseline: Option<f64>,
    tape: Option<f64>,
}

/// Median ns per call of `f(i)` (i = call index): calibrate a batch of about 10 ms, then time
/// `BATCHES` batches. In quick mode, one call.
fn median_ns(quick: bool, mut f: impl FnMut(usize)) -> f64 {
    if quick {
        let t = Instant::now();
        f(0);
        return t.elapsed().as_nanos() as f64;
    }
    let v = pkm_bench::batch_times(f, 2e-3, 0.01, BATCHES);
    (v[BATCHES / 2 - 1] + v[BATCHES / 2]) / 2.0
}

/// `|a - b| <= AGREE * max(1, |b|)` entry by entry.
fn agree(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: sizes");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= AGREE * y.abs().max(1.0),
            "{what}[{i}]: baseline {x} vs generated {y}"
        );
    }
}

/// Row-major entries of a fixed-size matrix (the baseline's DMatrix is compared column-major
/// too, so use nalgebra's storage order on both sides).
fn entries<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<f64> {
    m.as_slice().to_vec()
}

/// The full redundant control step of the generated code: IKM of the set-point, its readings,
/// the Jacobians, the TEJ and the modified joint error `M+ [q - q_meas; (r - r_meas) / ratio]`.
/// `FUSED`: the IKM, Jacobians and TEJ from one `ParallelRobot::ikm_kinematics` call (IKM fused
/// with the constraint Jacobians, one Jacobian solve shared by `J` and the TEJ); else from the
/// separate calls `ikm`, `jacobians` and `tej` (which recomputes the Jacobians), as the step was
/// written before the fused calls existed.
fn step<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize, const FUSED: bool>(
    p: &Rb::Params,
    xd: &SVector<f64, N>,
    q_meas: &SVector<f64, N>,
    r_meas: &SVector<f64, R>,
) -> pkm::Result<SVector<f64, N>> {
    let (q, jac, t) = if FUSED {
        Rb::ikm_kinematics(p, xd)?
    } else {
        let q = Rb::ikm(p, xd)?;
        (q, Rb::jacobians(p, xd, &q)?, Rb::tej(p, xd, &q)?)
    };
    black_box(&jac);
    let r = Rb::rkm(p, xd, &q);
    let er = SVector::<f64, R>::from_fn(|k, _| (r[k] - r_meas[k]) / Rb::SENSORS[k].ratio);
    Ok(t.apply(&(q - q_meas), &er))
}

/// One timed call of a control step `f(p, xs[k], q_meas[k], r_meas[k])` (fused or not, see
/// [`step`]), its inputs and result behind black boxes.
fn opaque_step<P, V, W, T>(
    f: impl Fn(&P, &V, &V, &W) -> T,
    p: &P,
    xs: &[V],
    q_meas: &[V],
    r_meas: &[W],
    k: usize,
) {
    black_box(f(
        black_box(p),
        black_box(&xs[k]),
        black_box(&q_meas[k]),
        black_box(&r_meas[k]),
    ));
}

/// `|a - b| <= 1e-12 * max(1, |b|)` entry by entry: the fused calls against the separate ones.
fn same(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: sizes");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-12 * y.abs().max(1.0),
            "{what}[{i}]: fused {x} vs separate {y}"
        );
    }
}

/// Benchmarks and table rows for one robot.
fn robot<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    c: &mut Criterion,
    rows: &mut Vec<Row>,
    quick: bool,
    name: &str,
    source: &str,
    centre: [f64; N],
    amplitude: [f64; N],
) {
    let s = Subject::<Rb, N, R>::new(name, source, centre, amplitude);
    // The baseline must agree before anything is timed.
    s.check_agreement();
    s.criterion(c);
    s.ratio_rows(rows, quick);
    s.part_rows(rows, quick);
}

/// The previous pose of the closed trajectory.
fn prev(k: usize) -> usize {
    (k + K - 1) % K
}

/// A vector as the baselines take it.
fn sl<const N: usize>(v: &SVector<f64, N>) -> Vec<f64> {
    v.as_slice().to_vec()
}

/// One robot on its trajectory: nominal parameters, poses, joints and readings, and the two
/// baselines (graph and tape interpreters) of its model.
struct Subject<'a, Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> {
    name: &'a str,
    p: Rb::Params,
    xs: Vec<SVector<f64, N>>,
    qs: Vec<SVector<f64, N>>,
    q_meas: Vec<SVector<f64, N>>,
    r_meas: Vec<SVector<f64, R>>,
    base: [Baseline; 2],
    /// The baselines' nominal parameters.
    bp: Vec<f64>,
}

impl<'a, Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> Subject<'a, Rb, N, R> {
    fn new(name: &'a str, source: &str, centre: [f64; N], amplitude: [f64; N]) -> Self {
        let p = Rb::nominal();
        let (xs, qs, q_meas, r_meas) = pkm_bench::trajectory::<Rb, N, R>(&p, centre, amplitude);
        let base = [
            Baseline::new(source, Interp::Graph),
            Baseline::new(source, Interp::Tape),
        ];
        let bp = base[0].nominal().to_vec();
        Self {
            name,
            p,
            xs,
            qs,
            q_meas,
            r_meas,
            base,
            bp,
        }
    }

    /// Both baselines against the generated functions, and the fused calls against the
    /// separate ones, at every pose.
    fn check_agreement(&self) {
        let Self {
            name,
            p,
            xs,
            qs,
            q_meas,
            r_meas,
            bp,
            ..
        } = self;
        for b in &self.base {
            for k in 0..K {
                let (x, q) = (sl(&xs[k]), sl(&qs[k]));
                let bq = b.ikm(bp, &x, &sl(&qs[prev(k)])).expect("Newton converges");
                agree(&format!("{name} ikm"), &bq, &q);
                agree(
                    &format!("{name} rkm"),
                    &b.rkm(bp, &x, &q),
                    Rb::rkm(p, &xs[k], &qs[k]).as_slice(),
                );
                let gj = Rb::jacobians(p, &xs[k], &qs[k]).expect("regular");
                let bj = b.jacobians(bp, &x, &q).expect("regular");
                let gt = Rb::tej(p, &xs[k], &qs[k]).expect("tej");
                let bt = b.tej(bp, &x, &q).expect("tej");
                for (what, baseline, generated) in [
                    ("jx", bj.jx.as_slice(), entries(&gj.jx)),
                    ("jq", bj.jq.as_slice(), entries(&gj.jq)),
                    ("j", bj.j.as_slice(), entries(&gj.j)),
                    (
                        "tej motor",
                        bt.columns(0, N).into_owned().as_slice(),
                        entries(&gt.motor),
                    ),
                    (
                        "tej sensor",
                        bt.columns(N, R).into_owned().as_slice(),
                        entries(&gt.sensor),
                    ),
                ] {
                    agree(&format!("{name} {what}"), baseline, &generated);
                }
                let ge = step::<Rb, N, R, true>(p, &xs[k], &q_meas[k], &r_meas[k]).expect("step");
                let gu = step::<Rb, N, R, false>(p, &xs[k], &q_meas[k], &r_meas[k]).expect("step");
                same(&format!("{name} step"), ge.as_slice(), gu.as_slice());
                let (fq, fj, ft) = Rb::ikm_kinematics(p, &xs[k]).expect("fused");
                for (what, fused, separate) in [
                    ("q", fq.as_slice(), qs[k].as_slice()),
                    ("jx", fj.jx.as_slice(), gj.jx.as_slice()),
                    ("jq", fj.jq.as_slice(), gj.jq.as_slice()),
                    ("j", fj.j.as_slice(), gj.j.as_slice()),
                    ("motor", ft.motor.as_slice(), gt.motor.as_slice()),
                    ("sensor", ft.sensor.as_slice(), gt.sensor.as_slice()),
                ] {
                    same(&format!("{name} fused {what}"), fused, separate);
                }
                let (kj, kt) = Rb::kinematics(p, &xs[k], &qs[k]).expect("kinematics");
                assert_eq!((kj, kt), (gj, gt), "{name} kinematics");
                let (_, be) = b
                    .step(
                        bp,
                        &x,
                        &sl(&qs[prev(k)]),
                        &sl(&q_meas[k]),
                        r_meas[k].as_slice(),
                    )
                    .expect("step");
                agree(&format!("{name} step"), be.as_slice(), ge.as_slice());
                let gf = fkm::<Rb, f64, N, R>(p, &qs[k], &xs[prev(k)], &FkmConfig::default())
                    .expect("FKM converges");
                let (bf, _) = b
                    .fkm(bp, &q, &sl(&xs[prev(k)]))
                    .expect("baseline FKM converges");
                agree(&format!("{name} fkm"), &bf, gf.pose.as_slice());
                agree(&format!("{name} fkm pose"), gf.pose.as_slice(), &x);
            }
        }
    }

    /// Criterion on the generated functions.
    fn criterion(&self, c: &mut Criterion) {
        let Self {
            p,
            xs,
            qs,
            q_meas,
            r_meas,
            ..
        } = self;
        let mut g = c.benchmark_group(self.name);
        let mut k = 0usize;
        let mut next = move || {
            k = (k + 1) % K;
            k
        };
        g.bench_function("ikm", |b| {
            b.iter(|| opaque_pose_call(Rb::ikm, p, xs, next()))
        });
        // The functions of one configuration (x, q), each under its own name.
        macro_rules! bench_configuration_functions {
            ($($func:ident),*) => {$(
                g.bench_function(stringify!($func), |b| {
                    b.iter(|| opaque_call(Rb::$func, p, xs, qs, next()))
                });
            )*};
        }
        bench_configuration_functions!(rkm, jacobians, tej);
        g.bench_function("step", |b| {
            b.iter(|| opaque_step(step::<Rb, N, R, true>, p, xs, q_meas, r_meas, next()))
        });
        let cfg = FkmConfig::default();
        g.bench_function("fkm", |b| {
            b.iter(|| {
                let k = next();
                fkm::<Rb, f64, N, R>(
                    black_box(p),
                    black_box(&qs[k]),
                    black_box(&xs[prev(k)]),
                    &cfg,
                )
            })
        });
        g.finish();
    }

    /// The ratio table's rows: generated, then both baselines, same poses; with the FKM's
    /// Newton iterations from the previous pose and from near the solution.
    fn ratio_rows(&self, rows: &mut Vec<Row>, quick: bool) {
        let Self {
            name,
            p,
            xs,
            qs,
            q_meas,
            r_meas,
            base,
            bp,
        } = self;
        let cfg = FkmConfig::default();
        let iterations: usize = (0..K)
            .map(|k| {
                fkm::<Rb, f64, N, R>(p, &qs[k], &xs[prev(k)], &cfg).map_or(0, |s| s.iterations)
            })
            .sum();
        let step_max = (0..K)
            .map(|k| (xs[k] - xs[prev(k)]).amax())
            .fold(0.0, f64::max);
        println!(
            "{name}: FKM from the previous pose (max-norm distance up to {step_max:.4}): {:.2} Newton iterations on average",
            iterations as f64 / K as f64
        );

        let bx: Vec<Vec<f64>> = xs.iter().map(sl).collect();
        let bq: Vec<Vec<f64>> = qs.iter().map(sl).collect();
        let bqm: Vec<Vec<f64>> = q_meas.iter().map(sl).collect();
        let brm: Vec<Vec<f64>> = r_meas.iter().map(|r| r.as_slice().to_vec()).collect();
        let time_base = |f: &dyn Fn(&Baseline, usize)| -> [f64; 2] {
            [0, 1].map(|m| median_ns(quick, |i| f(&base[m], i % K)))
        };
        let mut push = |func: &str, generated: f64, [graph, tape]: [f64; 2]| {
            rows.push(Row {
                name: format!("{name}/{func}"),
                generated,
                baseline: Some(graph),
                tape: Some(tape),
            });
        };
        push(
            "ikm",
            median_ns(quick, |i| opaque_pose_call(Rb::ikm, p, xs, i % K)),
            time_base(&|b, k| {
                black_box(b.ikm(bp, black_box(&bx[k]), &bq[prev(k)]));
            }),
        );
        // The functions of one configuration (x, q): generated, then the baselines' method of
        // the same name.
        macro_rules! compare_configuration_functions {
            ($($func:ident),*) => {$(
                push(
                    stringify!($func),
                    median_ns(quick, |i| opaque_call(Rb::$func, p, xs, qs, i % K)),
                    time_base(&|b, k| {
                        black_box(b.$func(bp, black_box(&bx[k]), &bq[k]));
                    }),
                );
            )*};
        }
        compare_configuration_functions!(rkm, jacobians, tej);
        push(
            "step",
            median_ns(quick, |i| {
                opaque_step(step::<Rb, N, R, true>, p, xs, q_meas, r_meas, i % K);
            }),
            time_base(&|b, k| {
                black_box(b.step(bp, black_box(&bx[k]), &bq[prev(k)], &bqm[k], &brm[k]));
            }),
        );
        push(
            "fkm",
            median_ns(quick, |i| {
                let k = i % K;
                black_box(
                    fkm::<Rb, f64, N, R>(black_box(p), black_box(&qs[k]), &xs[prev(k)], &cfg).ok(),
                );
            }),
            time_base(&|b, k| {
                black_box(b.fkm(bp, black_box(&bq[k]), &bx[prev(k)]));
            }),
        );
        // FKM while tracking: the start is 0.1 mm / 0.1 mrad from the solution per coordinate
        // (a 1 kHz loop moving at 0.1 m/s).
        let near: Vec<SVector<f64, N>> = xs
            .iter()
            .map(|x| x + SVector::from_fn(|j, _| if j % 2 == 0 { 1e-4 } else { -1e-4 }))
            .collect();
        let bnear: Vec<Vec<f64>> = near.iter().map(sl).collect();
        let tracking: usize = (0..K)
            .map(|k| fkm::<Rb, f64, N, R>(p, &qs[k], &near[k], &cfg).map_or(0, |s| s.iterations))
            .sum();
        println!(
            "{name}: FKM from 1e-4 away: {:.2} Newton iterations on average",
            tracking as f64 / K as f64
        );
        push(
            "fkm_tracking",
            median_ns(quick, |i| {
                let k = i % K;
                black_box(
                    fkm::<Rb, f64, N, R>(black_box(p), black_box(&qs[k]), &near[k], &cfg).ok(),
                );
            }),
            time_base(&|b, k| {
                black_box(b.fkm(bp, black_box(&bq[k]), &bnear[k]));
            }),
        );
    }

    /// Where the time goes: rows for the parts of jacobians and tej, generated only.
    fn part_rows(&self, rows: &mut Vec<Row>, quick: bool) {
        let Self {
            name,
            p,
            xs,
            qs,
            q_meas,
            r_meas,
            ..
        } = self;
        let jac: Vec<_> = (0..K)
            .map(|k| Rb::constraint_jacobians(p, &xs[k], &qs[k]))
            .collect();
        let mut part = |func: &str, f: &mut dyn FnMut(usize)| {
            rows.push(Row {
                name: format!("{name}/{func}"),
                generated: median_ns(quick, |i| f(i % K)),
                baseline: None,
                tape: None,
            });
        };
        // Generated functions of one configuration (x, q), indented under their caller.
        macro_rules! configuration_parts {
            ($($func:ident),*) => {$(
                part(concat!("  ", stringify!($func)), &mut |k| {
                    opaque_call(Rb::$func, p, xs, qs, k);
                });
            )*};
        }
        configuration_parts!(constraints, constraint_jacobians);
        part("  linalg::solve_jacobian", &mut |k| {
            black_box(pkm::linalg::solve_jacobian(black_box(&jac[k].0), black_box(&jac[k].1)).ok());
        });
        part("  step, unfused", &mut |k| {
            opaque_step(step::<Rb, N, R, false>, p, xs, q_meas, r_meas, k);
        });
        part("  ikm_with_constraint_jacobians", &mut |k| {
            opaque_pose_call(Rb::ikm_with_constraint_jacobians, p, xs, k);
        });
        part("  kinematics (J + TEJ)", &mut |k| {
            opaque_call(Rb::kinematics, p, xs, qs, k);
        });
        configuration_parts!(sensor_jacobians);
        part("  sensor_jacobian (H)", &mut |k| {
            opaque_call(Rb::sensor_jacobian, p, xs, qs, k);
        });
    }
}

/// The macro pipeline on each model file.
fn expansion(c: &mut Criterion, rows: &mut Vec<Row>, quick: bool, models: &[(&str, &str)]) {
    let vis: syn::Visibility = syn::parse_quote!(pub);
    let mut g = c.benchmark_group("expand");
    g.sample_size(10);
    for &(name, source) in models {
        let ident = syn::Ident::new(name, proc_macro2::Span::call_site());
        let display = format!("robots/{name}.robot");
        let run = || {
            pkm_codegen::expand::compile_source(source, &display, &vis, &ident, None)
                .expect("model compiles")
        };
        g.bench_function(name, |b| b.iter(|| black_box(run())));
        rows.push(Row {
            name: format!("expand/{name}"),
            generated: median_ns(quick, |_| {
                black_box(run());
            }),
            baseline: None,
            tape: None,
        });
    }
    g.finish();
}

fn main() {
    let quick = common::quick();
    let mut c = common::criterion();
    let mut rows = Vec::new();

    use pkm::robots::{delta, gough_stewart, h4, helical_delta, linear_delta};
    const H4: &str = include_str!("../../robots/h4.robot");
    const DELTA: &str = include_str!("../../robots/delta.robot");
    const LINEAR_DELTA: &str = include_str!("../../robots/linear_delta.robot");
    const GOUGH_STEWART: &str = include_str!("../../robots/gough_stewart.robot");
    const HELICAL_DELTA: &str = include_str!("../../robots/helical_delta.robot");
    let deg = std::f64::consts::PI / 180.0;
    // `PKM_BENCH_ONLY=h4,expand` restricts the run to those robots (and the expansions).
    let only = std::env::var("PKM_BENCH_ONLY").ok();
    let want = |n: &str| only.as_deref().is_none_or(|v| v.split(',').any(|w| w == n));
    // Each robot with its model source, and the centre and half-widths of its pose box.
    macro_rules! bench_robot {
        ($module:ident<$n:literal, $r:literal>: $source:expr; centre $centre:expr; half $half:expr) => {
            if want(stringify!($module)) {
                let name = stringify!($module);
                robot::<$module::Robot, $n, $r>(
                    &mut c, &mut rows, quick, name, $source, $centre, $half,
                );
            }
        };
    }
    bench_robot!(h4<4, 1>: H4; centre [0.0, 0.0, -0.4, 0.0]; half [0.08, 0.08, 0.04, 25.0 * deg]);
    bench_robot!(delta<3, 1>: DELTA; centre [0.0, 0.0, -0.95]; half [0.25, 0.25, 0.1]);
    bench_robot!(linear_delta<3, 1>: LINEAR_DELTA; centre [0.0, 0.0, 0.1]; half [0.05, 0.05, 0.08]);
    bench_robot!(gough_stewart<6, 2>: GOUGH_STEWART; centre [0.0, 0.0, 0.7, 0.0, 0.0, 0.0];
        half [0.08, 0.08, 0.08, 8.0 * deg, 8.0 * deg, 8.0 * deg]);
    // Every chain solved numerically (no closed form): the price of the scan and Newton.
    bench_robot!(helical_delta<3, 1>: HELICAL_DELTA; centre [0.0, 0.0, -0.26]; half [0.02, 0.02, 0.015]);
    if want("expand") {
        expansion(
            &mut c,
            &mut rows,
            quick,
            &[
                ("h4", H4),
                ("delta", DELTA),
                ("linear_delta", LINEAR_DELTA),
                ("gough_stewart", GOUGH_STEWART),
            ],
        );
    }
    c.final_summary();

    println!();
    println!(
        "ratio table: median ns per call over {BATCHES} batches; baseline = pkm_codegen::graph::eval \
         interpreter, tape = pre-scheduled tape interpreter{}",
        if quick {
            " (quick mode: one call each, not a measurement)"
        } else {
            ""
        }
    );
    println!(
        "{:<24} {:>14} {:>14} {:>10} {:>14} {:>10}",
        "name", "generated_ns", "baseline_ns", "ratio", "tape_ns", "tape_ratio"
    );
    for r in &rows {
        let f = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.1}"));
        let ratio =
            |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{:.0}", v / r.generated));
        println!(
            "{:<24} {:>14.1} {:>14} {:>10} {:>14} {:>10}",
            r.name,
            r.generated,
            f(r.baseline),
            ratio(r.baseline),
            f(r.tape),
            ratio(r.tape)
        );
    }
    let (_, after, before) = h4::OP_COUNTS
        .iter()
        .find(|(n, ..)| *n == "constraint_jacobians")
        .copied()
        .expect("listed");
    println!(
        "h4 constraint_jacobians op count: {} after CSE, {} before",
        after.iter().sum::<u64>(),
        before.iter().sum::<u64>()
    );
}
