//! The closed-form FKM of the translational platforms against a hand-written one, side by side
//! in one process (interleaved rounds, medians): for the Delta and the linear Delta,
//!
//! - `pkm::fkm::fkm`: the generated sphere centres, the trilateration of `pkm::spheres` and the
//!   choice of the root (the nearer one first; declared ranges and the generated working-mode
//!   margins, the IKM only where those do not accept it);
//! - `pkm::fkm::fkm_roots`: the generated centres and the trilateration only (both roots);
//! - by hand, from the literature (R. L. Williams II, "The Delta Parallel Robot: Kinematics
//!   Solutions", 2016, three-spheres intersection: the two plane equations from the sphere
//!   differences give x and y linear in z, then one quadratic in z, the lower root): written
//!   here from the paper's derivation with the model's geometry, no checks, the root below
//!   the centres;
//! - `pkm::fkm::fkm_newton` from the previous pose of the trajectory, for reference.
//!
//! Before timing, hand and pkm agree at every pose of the trajectory (1e-12 m).
//!
//! The H4 with its gripper encoder's theta (`pkm::fkm::fkm_measured`) beside Newton, and the
//! redundant FKM (`pkm::fkm::fkm_redundant`, the Cartesian law's estimator, which starts from
//! `fkm_measured`) on exact readings.
//!
//! Newton's own speed (the Gough-Stewart and the H4, warm: from the previous pose of the
//! trajectory and from 0.1 mm / 0.1 mrad away): `pkm::fkm::fkm` (one program for `f` and `J_x`
//! per iteration, the certified LU) beside the same Newton written here as it was before
//! (`constraints` and `constraint_jacobians` separately, `linalg::solve_checked`: the exact
//! condition number from the explicit inverse), after checking that both give the same
//! iterations and poses (1e-12).
//!
//! `cargo bench -p pkm-bench --bench fkm`; `cargo test --benches` runs the checks once.

use std::hint::black_box;

use nalgebra::SVector;
use nalgebra::Vector3;
use pkm::ParallelRobot;
use pkm::fkm::{FkmConfig, fkm, fkm_newton, fkm_roots};
use pkm::robots::{delta, gough_stewart, h4, linear_delta};
use pkm_bench::{TRAJECTORY_POSES as K, Variant, interleaved};

mod common;

/// Interleaved rounds.
const ROUNDS: usize = 7;

/// The three sphere centres and radii squared of a robot at `q`, written by hand.
type Centres = ([Vector3<f64>; 3], [f64; 3]);

/// Williams' three-spheres intersection, the root with the smaller z. `None` when the centres'
/// projections are collinear or the spheres do not meet.
fn spheres_by_hand((c, r2): &Centres, below: bool) -> Option<Vector3<f64>> {
    let (a2, a3) = (c[1] - c[0], c[2] - c[0]);
    let rhs2 = (c[1].norm_squared() - c[0].norm_squared() - (r2[1] - r2[0])) / 2.0;
    let rhs3 = (c[2].norm_squared() - c[0].norm_squared() - (r2[2] - r2[0])) / 2.0;
    let det = a2.x * a3.y - a2.y * a3.x;
    if det == 0.0 {
        return None;
    }
    // x = e1 + f1 z, y = e2 + f2 z.
    let (e1, f1) = (
        (rhs2 * a3.y - rhs3 * a2.y) / det,
        (a3.z * a2.y - a2.z * a3.y) / det,
    );
    let (e2, f2) = (
        (a2.x * rhs3 - a3.x * rhs2) / det,
        (a3.x * a2.z - a2.x * a3.z) / det,
    );
    let (dx, dy) = (e1 - c[0].x, e2 - c[0].y);
    let a = f1 * f1 + f2 * f2 + 1.0;
    let b = 2.0 * (f1 * dx + f2 * dy - c[0].z);
    let cc = dx * dx + dy * dy + c[0].z * c[0].z - r2[0];
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let z = if below {
        (-b - root) / (2.0 * a)
    } else {
        (-b + root) / (2.0 * a)
    };
    Some(Vector3::new(e1 + f1 * z, e2 + f2 * z, z))
}

/// The Delta's virtual sphere centres: the elbow minus the platform offset along the arm.
fn delta_centres(p: &delta::Params<f64>, q: &Vector3<f64>) -> Centres {
    let (wb, up) = (p.sB / (2.0 * 3f64.sqrt()), p.sP / 3f64.sqrt());
    let h = 3f64.sqrt() / 2.0;
    let dirs = [(0.0, -1.0), (h, 0.5), (-h, 0.5)];
    let mut c = [Vector3::zeros(); 3];
    for i in 0..3 {
        let (s, co) = q[i].sin_cos();
        let reach = wb + p.L[i] * co - up;
        c[i] = Vector3::new(reach * dirs[i].0, reach * dirs[i].1, -p.L[i] * s);
    }
    (c, [0, 1, 2].map(|i| p.l[i] * p.l[i]))
}

/// The linear Delta's: the carriage's rod joint (the nozzle offsets are in the radius).
fn linear_delta_centres(p: &linear_delta::Params<f64>, q: &Vector3<f64>) -> Centres {
    let c = [0, 1, 2].map(|i| {
        let (s, co) = p.angle[i].sin_cos();
        Vector3::new(p.radius[i] * co, p.radius[i] * s, q[i])
    });
    (c, [0, 1, 2].map(|i| p.rod[i] * p.rod[i]))
}

/// A hand-written FKM of a robot's parameters and joints.
type ByHand<'a, P> = &'a dyn Fn(&P, &Vector3<f64>) -> Option<Vector3<f64>>;

/// The rows of one robot, after the agreement check.
fn subject<Rb: ParallelRobot<f64, 3, 1>>(
    name: &str,
    p: &Rb::Params,
    (centre, amplitude): ([f64; 3], [f64; 3]),
    by_hand: ByHand<'_, Rb::Params>,
    quick: bool,
) -> Vec<(String, (f64, f64))> {
    let (xs, qs, _, _) = pkm_bench::trajectory::<Rb, 3, 1>(p, centre, amplitude);
    let cfg = FkmConfig::<f64>::default();
    let prev = |k: usize| (k + K - 1) % K;
    for k in 0..K {
        let pkm = fkm::<Rb, f64, 3, 1>(p, &qs[k], &xs[prev(k)], &cfg).expect("pkm closed form");
        let hand = by_hand(p, &qs[k]).expect("by hand");
        let d = (pkm.pose - hand).amax().max((pkm.pose - xs[k]).amax());
        assert!(d <= 1e-12, "{name}: pose {k}: pkm vs hand {d:e}");
        assert_eq!(pkm.iterations, 0, "{name}: the closed form is taken");
    }
    let mut variants: Vec<Variant<'_>> = vec![
        (
            format!("{name} pkm fkm (closed form, checked)"),
            Box::new(|k| {
                black_box(
                    fkm::<Rb, f64, 3, 1>(black_box(p), black_box(&qs[k]), &xs[prev(k)], &cfg).ok(),
                );
            }),
        ),
        (
            format!("{name} pkm fkm_roots (both roots)"),
            Box::new(|k| {
                black_box(fkm_roots::<Rb, f64, 3, 1>(black_box(p), black_box(&qs[k])).ok());
            }),
        ),
        (
            format!("{name} by hand (Williams)"),
            Box::new(|k| {
                black_box(by_hand(black_box(p), black_box(&qs[k])));
            }),
        ),
        (
            format!("{name} pkm fkm_newton (previous pose)"),
            Box::new(|k| {
                black_box(
                    fkm_newton::<Rb, f64, 3, 1>(
                        black_box(p),
                        black_box(&qs[k]),
                        &xs[prev(k)],
                        &cfg,
                    )
                    .ok(),
                );
            }),
        ),
    ];
    let times = interleaved(quick, ROUNDS, |i| i % K, &mut variants);
    variants.into_iter().map(|(n, _)| n).zip(times).collect()
}

/// Newton as `pkm::fkm::fkm_newton` was before the fused program and the certified LU: the
/// same iteration, stopping rule and checks, `f` and `J_x` apart, the exact solve.
fn newton_before<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    p: &Rb::Params,
    q: &SVector<f64, N>,
    start: &SVector<f64, N>,
    cfg: &FkmConfig<f64>,
) -> Option<(SVector<f64, N>, usize)> {
    let mut x = *start;
    let mut f = Rb::constraints(p, &x, q);
    for k in 1..=cfg.max_iterations {
        let (jx, _) = Rb::constraint_jacobians(p, &x, q);
        let mut dx = pkm::linalg::solve_checked(&jx, &f).ok()?;
        let size = dx.amax();
        if size > cfg.max_step {
            dx *= cfg.max_step / size;
        }
        x -= dx;
        f = Rb::constraints(p, &x, q);
        if dx.amax() <= cfg.step_tolerance * (1.0 + x.amax()) && f.amax() <= cfg.residual_tolerance
        {
            let in_ranges = Rb::POSE_RANGES
                .iter()
                .zip(x.iter())
                .all(|(r, v)| r.is_none_or(|(lo, hi)| (lo..=hi).contains(v)));
            let back = Rb::ikm(p, &x).ok()?;
            return (in_ranges && (back - q).amax() <= cfg.branch_tolerance).then_some((x, k));
        }
    }
    None
}

/// The Newton rows of one robot (previous pose, and 1e-4 away), after the agreement check.
fn newton_subject<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    name: &str,
    (centre, amplitude): ([f64; N], [f64; N]),
    quick: bool,
) -> Vec<(String, (f64, f64))> {
    let p = Rb::nominal();
    let (xs, qs, _, _) = pkm_bench::trajectory::<Rb, N, R>(&p, centre, amplitude);
    let cfg = FkmConfig::<f64>::default();
    let prev = |k: usize| (k + K - 1) % K;
    let near: Vec<SVector<f64, N>> = xs
        .iter()
        .map(|x| x + SVector::from_fn(|j, _| if j % 2 == 0 { 1e-4 } else { -1e-4 }))
        .collect();
    let starts = [("previous pose", xs.clone()), ("1e-4 away", near)];
    let mut rows = Vec::new();
    for (label, start) in &starts {
        let start_of = |k: usize| {
            if *label == "previous pose" {
                start[prev(k)]
            } else {
                start[k]
            }
        };
        for (k, q) in qs.iter().enumerate() {
            let now = fkm::<Rb, f64, N, R>(&p, q, &start_of(k), &cfg).expect("pkm Newton");
            let (x, iterations) =
                newton_before::<Rb, N, R>(&p, q, &start_of(k), &cfg).expect("before");
            assert_eq!(now.iterations, iterations, "{name}: pose {k}: iterations");
            assert!((now.pose - x).amax() <= 1e-12, "{name}: pose {k}");
        }
        let mut variants: Vec<Variant<'_>> = vec![
            (
                format!("{name} fkm, {label} (now)"),
                Box::new(|k| {
                    black_box(
                        fkm::<Rb, f64, N, R>(black_box(&p), black_box(&qs[k]), &start_of(k), &cfg)
                            .ok(),
                    );
                }),
            ),
            (
                format!("{name} fkm, {label} (before)"),
                Box::new(|k| {
                    black_box(newton_before::<Rb, N, R>(
                        black_box(&p),
                        black_box(&qs[k]),
                        &start_of(k),
                        &cfg,
                    ));
                }),
            ),
        ];
        let times = interleaved(quick, ROUNDS, |i| i % K, &mut variants);
        rows.extend(variants.into_iter().map(|(n, _)| n).zip(times));
    }
    rows
}

/// The H4 with the gripper's theta measured (`fkm_measured`: theta from the reading, the
/// translation from three spheres) beside Newton from the previous pose, after checking that
/// the closed form gives the trajectory's poses (1e-12).
fn h4_measured(quick: bool) -> Vec<(String, (f64, f64))> {
    let deg = std::f64::consts::PI / 180.0;
    let p = h4::Robot::nominal();
    let (xs, qs, _, _) = pkm_bench::trajectory::<h4::Robot, 4, 1>(
        &p,
        [0.0, 0.0, -0.4, 0.0],
        [0.08, 0.08, 0.04, 25.0 * deg],
    );
    let rs: Vec<SVector<f64, 1>> = xs
        .iter()
        .zip(&qs)
        .map(|(x, q)| h4::Robot::rkm(&p, x, q))
        .collect();
    let cfg = FkmConfig::<f64>::default();
    let redundant = pkm::fkm::RedundantFkmConfig::quantisation::<h4::Robot>(1e-4);
    let prev = |k: usize| (k + K - 1) % K;
    for k in 0..K {
        let m =
            pkm::fkm::fkm_measured::<h4::Robot, f64, 4, 1>(&p, &qs[k], &rs[k], &xs[prev(k)], &cfg)
                .expect("h4 measured");
        assert_eq!(m.iterations, 0, "h4: the closed form is taken");
        assert!((m.pose - xs[k]).amax() <= 1e-12, "h4: pose {k}");
        let e = pkm::fkm::fkm_redundant::<h4::Robot, f64, 4, 1>(
            &p,
            &qs[k],
            &rs[k],
            &xs[prev(k)],
            &redundant,
        )
        .expect("h4 redundant");
        assert!((e.pose - xs[k]).amax() <= 1e-12, "h4: redundant pose {k}");
    }
    let mut variants: Vec<Variant<'_>> = vec![
        (
            "h4 fkm_measured (theta read, closed form)".to_owned(),
            Box::new(|k| {
                black_box(
                    pkm::fkm::fkm_measured::<h4::Robot, f64, 4, 1>(
                        black_box(&p),
                        black_box(&qs[k]),
                        black_box(&rs[k]),
                        &xs[prev(k)],
                        &cfg,
                    )
                    .ok(),
                );
            }),
        ),
        (
            "h4 fkm_redundant (exact readings, previous pose)".to_owned(),
            Box::new(|k| {
                black_box(
                    pkm::fkm::fkm_redundant::<h4::Robot, f64, 4, 1>(
                        black_box(&p),
                        black_box(&qs[k]),
                        black_box(&rs[k]),
                        &xs[prev(k)],
                        &redundant,
                    )
                    .ok(),
                );
            }),
        ),
        (
            "h4 fkm (Newton, previous pose)".to_owned(),
            Box::new(|k| {
                black_box(
                    fkm::<h4::Robot, f64, 4, 1>(
                        black_box(&p),
                        black_box(&qs[k]),
                        &xs[prev(k)],
                        &cfg,
                    )
                    .ok(),
                );
            }),
        ),
    ];
    let times = interleaved(quick, ROUNDS, |i| i % K, &mut variants);
    variants.into_iter().map(|(n, _)| n).zip(times).collect()
}

fn main() {
    let quick = common::quick();
    let deg = std::f64::consts::PI / 180.0;
    let measured = h4_measured(quick);
    let mut newton = newton_subject::<gough_stewart::Robot, 6, 2>(
        "gough_stewart",
        (
            [0.0, 0.0, 0.7, 0.0, 0.0, 0.0],
            [0.08, 0.08, 0.08, 8.0 * deg, 8.0 * deg, 8.0 * deg],
        ),
        quick,
    );
    newton.extend(newton_subject::<h4::Robot, 4, 1>(
        "h4",
        ([0.0, 0.0, -0.4, 0.0], [0.08, 0.08, 0.04, 25.0 * deg]),
        quick,
    ));
    let mut rows = subject::<delta::Robot>(
        "delta",
        &delta::Robot::nominal(),
        ([0.0, 0.0, -0.95], [0.25, 0.25, 0.1]),
        &|p, q| spheres_by_hand(&delta_centres(p, q), true),
        quick,
    );
    rows.extend(subject::<linear_delta::Robot>(
        "linear_delta",
        &linear_delta::Robot::nominal(),
        ([0.0, 0.0, 0.1], [0.05, 0.05, 0.08]),
        &|p, q| spheres_by_hand(&linear_delta_centres(p, q), true),
        quick,
    ));
    if quick {
        println!("fkm bench: agreement checked (quick mode, nothing timed)");
        return;
    }
    println!("\n{:<52}{:>12}{:>10}", "variant", "median ns", "min ns");
    for (name, (median, min)) in &rows {
        println!("{name:<52}{median:>12.1}{min:>10.1}");
    }
    println!(
        "\n{:<52}{:>12}{:>10}",
        "H4, theta measured", "median ns", "min ns"
    );
    for (name, (median, min)) in &measured {
        println!("{name:<52}{median:>12.1}{min:>10.1}");
    }
    if let [(_, m), _, (_, n)] = measured.as_slice() {
        println!(
            "{:<52}{:>12.2}{:>10.2}",
            "  measured / Newton",
            m.0 / n.0,
            m.1 / n.1
        );
    }
    println!(
        "\n{:<52}{:>12}{:>10}",
        "Newton (warm)", "median ns", "min ns"
    );
    for pair in newton.chunks(2) {
        let [(a, x), (_, y)] = pair else { continue };
        println!("{a:<52}{:>12.1}{:>10.1}", x.0, x.1);
        println!("{:<52}{:>12.1}{:>10.1}", "  before", y.0, y.1);
        println!(
            "{:<52}{:>12.2}{:>10.2}",
            "  now / before",
            x.0 / y.0,
            x.1 / y.1
        );
    }
    println!("\n{:<52}{:>12}{:>10}", "ratio", "median", "min");
    for chunk in rows.chunks(4) {
        let [(checked, c), (roots, r), (hand, h), (newton, n)] = chunk else {
            continue;
        };
        for ((a, x), (b, y)) in [
            ((checked, c), (hand, h)),
            ((roots, r), (hand, h)),
            ((checked, c), (newton, n)),
        ] {
            let label = format!(
                "{} / {}",
                a.split(" pkm ").nth(1).unwrap_or(a),
                b.rsplit(' ').next().unwrap_or(b)
            );
            println!("{label:<52}{:>12.2}{:>10.2}", x.0 / y.0, x.1 / y.1);
        }
    }
}
