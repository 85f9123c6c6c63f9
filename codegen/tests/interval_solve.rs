//! The closed-form solves on intervals (`pkm_codegen::passes::interval_solve`) against the
//! `f64` solves at the points of their boxes, on delta, h4 and a model whose roots are chosen at
//! run time.

use pkm_codegen::graph::eval;
use pkm_codegen::graph::expr::NodeId;
use pkm_codegen::graph::expr::Var;
use pkm_codegen::graph::interval::*;
use pkm_codegen::passes::closed_form::F64;
use pkm_codegen::passes::closed_form::{self, Backend};
use pkm_codegen::passes::differentiate::Kinematics;
use pkm_codegen::passes::ikm::ChainSolution;
use pkm_codegen::passes::interval_solve::*;
use pkm_codegen::passes::numeric::{self, ChainError};
use pkm_dsl::ir::Branch;
use pkm_dsl::ir::Model;
use pkm_rng::Rng;

const DELTA: &str = include_str!("../../robots/delta.robot");
const H4: &str = include_str!("../../robots/h4.robot");
/// A planar robot whose roots are selected at run time (`branch where`).
const PLANAR: &str = include_str!("../../tests/models/planar_selected.robot");

/// Points of a box checked per verdict.
const POINTS: usize = 200;

struct Robot {
    model: Model,
    kin: Kinematics,
    p: Vec<f64>,
    solvers: Vec<ChainIntervalSolver>,
}

fn robot(text: &str, name: &str) -> Robot {
    let (model, kin) = match pkm_codegen::pipeline::front_end(text, name) {
        Ok(v) => v,
        Err(e) => panic!("{name}: {e}"),
    };
    let solvers = (kin.ikm.iter().enumerate())
        .map(|(k, s)| ChainIntervalSolver::new(&kin.graph, k, s))
        .collect();
    let p = model.nominal_slots();
    Robot {
        model,
        kin,
        p,
        solvers,
    }
}

impl Robot {
    fn f64_joint(&self, k: usize, x: &[f64]) -> Result<f64, ChainError> {
        let solution = self.kin.ikm.get(k).copied();
        let solution = solution.unwrap_or(ChainSolution::Linear {
            k1: NodeId(u32::MAX),
            k0: NodeId(u32::MAX),
        });
        numeric::solve_chain(&self.kin.graph, k, &solution, &self.p, x)
    }

    /// Whether every chain solves at `x` in `f64`.
    fn reachable(&self, x: &[f64]) -> bool {
        (0..self.kin.n).all(|k| self.f64_joint(k, x).is_ok())
    }

    fn verdict(&self, k: usize, b: &[Interval]) -> ChainVerdict {
        let verdict = self.solvers[k].solve(&self.p, b, &mut Vec::new());
        let once = solve_chain_interval(&self.kin.graph, k, &self.kin.ikm[k], &self.p, b);
        assert_eq!(format!("{verdict:?}"), format!("{once:?}"));
        verdict
    }

    /// The verdict of chain `k` over box `b`, checked at its corners and random points.
    fn checked_verdict(&self, rng: &mut Rng, k: usize, b: &[Interval]) -> ChainVerdict {
        let verdict = self.verdict(k, b);
        if verdict == ChainVerdict::Undecided {
            return verdict;
        }
        for x in box_points(rng, b) {
            match (verdict, self.f64_joint(k, &x)) {
                (ChainVerdict::Joint(i), Ok(q)) => {
                    assert!(
                        i.contains(q),
                        "chain {k}: {q} not in {i:?} at {x:?}, box {b:?}"
                    );
                }
                (ChainVerdict::Unreachable, Err(_)) => {}
                (v, f) => panic!("chain {k}: {v:?} but {f:?} at {x:?}, box {b:?}"),
            }
        }
        verdict
    }

    fn sample(&self, rng: &mut Rng) -> Vec<f64> {
        self.model.sample_pose(&mut |lo, hi| rng.uniform(lo, hi))
    }

    /// A pose every chain reaches in `f64` (the last draw after many misses).
    fn reachable_sample(&self, rng: &mut Rng) -> Vec<f64> {
        let mut x = self.sample(rng);
        for _ in 0..1000 {
            if self.reachable(&x) {
                break;
            }
            x = self.sample(rng);
        }
        x
    }
}

/// The box of half-width `half` (in m or rad) around `x`.
fn boxed(x: &[f64], half: f64) -> Vec<Interval> {
    x.iter()
        .map(|&v| Interval::new(v - half, v + half))
        .collect()
}

/// The lowest and the highest corner of `b`, its centre and random points inside.
fn box_points(rng: &mut Rng, b: &[Interval]) -> Vec<Vec<f64>> {
    let mut points = vec![
        b.iter().map(|i| i.lo).collect(),
        b.iter().map(|i| i.hi).collect(),
        b.iter().map(|i| i.mid()).collect(),
    ];
    for _ in 0..POINTS {
        points.push(
            b.iter()
                .map(|i| rng.uniform(i.lo, i.hi).clamp(i.lo, i.hi))
                .collect(),
        );
    }
    points
}

/// Counts of each verdict: joint, unreachable, undecided.
fn tally(counts: &mut [usize; 3], v: ChainVerdict) {
    let i = match v {
        ChainVerdict::Joint(_) => 0,
        ChainVerdict::Unreachable => 1,
        ChainVerdict::Undecided => 2,
    };
    counts[i] += 1;
}

/// Every verdict holds at the points of its box: boxes of 1e-9 to 1e-2 around poses of the
/// declared ranges (reachable or not).
fn verdicts_hold(robot: &Robot, seed: u64) -> [[usize; 3]; 4] {
    let mut rng = Rng::new(seed);
    let halves = [1e-9, 1e-6, 1e-4, 1e-2];
    let mut counts = [[0; 3]; 4];
    for _ in 0..40 {
        let x = robot.sample(&mut rng);
        for (half, counts) in halves.iter().zip(&mut counts) {
            let b = boxed(&x, *half);
            for k in 0..robot.kin.n {
                tally(counts, robot.checked_verdict(&mut rng, k, &b));
            }
        }
    }
    counts
}

#[test]
fn verdicts_hold_at_the_points_of_their_boxes() {
    for (text, name, seed) in [(DELTA, "delta", 1), (H4, "h4", 2), (PLANAR, "planar", 3)] {
        let robot = robot(text, name);
        let counts = verdicts_hold(&robot, seed);
        // Poses of the declared ranges: many reachable, some not, decided in small boxes.
        let [joint, unreachable, _] = counts[1];
        assert!(joint > 0 && unreachable > 0, "{name}: {counts:?}");
    }
}

#[test]
fn point_and_tiny_boxes_of_reachable_poses_are_decided() {
    for (text, name, seed) in [(DELTA, "delta", 4), (H4, "h4", 5), (PLANAR, "planar", 6)] {
        let robot = robot(text, name);
        let mut rng = Rng::new(seed);
        let (mut decided, mut total) = (0, 0);
        for _ in 0..100 {
            let x = robot.reachable_sample(&mut rng);
            for k in 0..robot.kin.n {
                let Ok(q) = robot.f64_joint(k, &x) else {
                    continue;
                };
                let point: Vec<Interval> = x.iter().map(|&v| Interval::point(v)).collect();
                match robot.verdict(k, &point) {
                    ChainVerdict::Joint(i) => assert!(i.contains(q), "{name} {k}: {q} {i:?}"),
                    ChainVerdict::Unreachable => panic!("{name} {k}: {q} refused at {x:?}"),
                    ChainVerdict::Undecided => {}
                }
                total += 1;
                let tiny = robot.checked_verdict(&mut rng, k, &boxed(&x, 1e-9));
                decided += usize::from(matches!(tiny, ChainVerdict::Joint(_)));
            }
        }
        assert!(
            total >= 100 && decided * 10 >= total * 9,
            "{name}: {decided} of {total}"
        );
    }
}

#[test]
fn run_time_roots_are_followed() {
    let robot = robot(PLANAR, "planar");
    let mut rng = Rng::new(7);
    let (mut fallback, mut neither) = (0, 0);
    for _ in 0..400 {
        let x = robot.sample(&mut rng);
        for (k, solution) in robot.kin.ikm.iter().enumerate() {
            let Some((first, Some(_))) = solution.branch() else {
                panic!("chain {k}: the root is not selected at run time");
            };
            let verdict = robot.checked_verdict(&mut rng, k, &boxed(&x, 1e-9));
            let g = &robot.kin.graph;
            let first_root = numeric::solve_root(g, k, solution, Some(first), &robot.p, &x);
            match (robot.f64_joint(k, &x), verdict) {
                (Ok(q), ChainVerdict::Joint(_)) if first_root != Ok(q) => fallback += 1,
                (Err(ChainError::BranchCondition { .. }), ChainVerdict::Unreachable) => {
                    neither += 1;
                }
                _ => {}
            }
        }
    }
    assert!(fallback > 10 && neither > 10, "{fallback} {neither}");
}

#[test]
fn jacobian_intervals_contain_the_f64_jacobian() {
    for (text, name, seed) in [(DELTA, "delta", 8), (H4, "h4", 9)] {
        let robot = robot(text, name);
        let (g, n) = (&robot.kin.graph, robot.kin.n);
        let program = IntervalProgram::new(g, &robot.kin.jx);
        let mut rng = Rng::new(seed);
        let (mut defined, mut boxes) = (0, 0);
        for half in [1e-6, 1e-4] {
            for _ in 0..20 {
                let b = boxed(&robot.reachable_sample(&mut rng), half);
                let joints: Vec<Interval> = (0..n)
                    .filter_map(|k| match robot.verdict(k, &b) {
                        ChainVerdict::Joint(i) => Some(i),
                        _ => None,
                    })
                    .collect();
                if joints.len() < n {
                    continue;
                }
                boxes += 1;
                let inputs = pkm_codegen::graph::interval::Inputs {
                    params: &robot.p,
                    pose: &b,
                    joints: &joints,
                };
                let mut jx = vec![Interval::UNDEFINED; robot.kin.jx.len()];
                program.run_inputs(&inputs, &mut Vec::new(), &mut jx);
                defined += jx.iter().filter(|i| !i.is_undefined()).count();
                for x in box_points(&mut rng, &b) {
                    let q: Vec<f64> = (0..n)
                        .map(|k| robot.f64_joint(k, &x).unwrap_or(f64::NAN))
                        .collect();
                    let env = |v: Var| match v {
                        Var::Pose(i) => x[usize::from(i)],
                        Var::Joint(i) => q[usize::from(i)],
                        Var::Param(i) => robot.p[usize::from(i)],
                        Var::Rate(_) | Var::Implicit(_) => f64::NAN,
                    };
                    for (i, v) in jx.iter().zip(eval::eval(g, &robot.kin.jx, &env)) {
                        assert!(i.is_undefined() || i.contains(v), "{name}: {v} {i:?}");
                    }
                }
            }
        }
        // Nearly every entry of nearly every box is decided.
        assert!(
            boxes >= 30 && defined * 10 >= boxes * n * n * 9,
            "{name}: {defined} {boxes}"
        );
    }
}

fn revolute(branch: Branch) -> ChainSolution {
    let id = NodeId(0);
    ChainSolution::Revolute {
        a: id,
        b: id,
        c: id,
        branch,
        condition: None,
    }
}

fn quadratic(branch: Branch) -> ChainSolution {
    let id = NodeId(0);
    ChainSolution::Quadratic {
        k2: id,
        k1: id,
        k0: id,
        branch,
        condition: None,
    }
}

/// Every closed form on random coefficient boxes: a joint interval holds the `f64` solve
/// at every point, `Unreachable` is refused at every point.
#[test]
fn closed_forms_contain_the_f64_solves() {
    let shapes = [
        revolute(Branch::Plus),
        revolute(Branch::Minus),
        quadratic(Branch::Max),
        quadratic(Branch::Min),
        ChainSolution::Linear {
            k1: NodeId(0),
            k0: NodeId(0),
        },
    ];
    let mut rng = Rng::new(10);
    for shape in shapes {
        let mut counts = [0; 3];
        for _ in 0..3000 {
            let half = 10f64.powf(rng.uniform(-12.0, -1.0));
            let c: Vec<Interval> = (0..3)
                .map(|_| {
                    let v = rng.uniform(-1.0, 1.0);
                    Interval::new(v - half, v + half)
                })
                .collect();
            let mut next = c.iter().copied();
            let solved = closed_form::solve(
                &mut IntervalBackend,
                1,
                &shape,
                || next.next().unwrap_or(Interval::UNDEFINED),
                "q",
            );
            let verdict = match solved {
                Ok(s) if !s.q.is_undefined() => ChainVerdict::Joint(s.q),
                Err(IntervalSolveError::Unreachable) => ChainVerdict::Unreachable,
                _ => ChainVerdict::Undecided,
            };
            tally(&mut counts, verdict);
            if verdict == ChainVerdict::Undecided {
                continue;
            }
            for point in box_points(&mut rng, &c) {
                let mut next = point.iter().copied();
                let f = closed_form::solve(
                    &mut F64,
                    1,
                    &shape,
                    || next.next().unwrap_or(f64::NAN),
                    "q",
                );
                match (verdict, f) {
                    (ChainVerdict::Joint(i), Ok(s)) => {
                        assert!(i.contains(s.q), "{shape:?}: {} {i:?}", s.q)
                    }
                    (ChainVerdict::Unreachable, Err(_)) => {}
                    (v, f) => panic!("{shape:?}: {v:?} but {f:?} at {point:?}"),
                }
            }
        }
        let [joint, unreachable, undecided] = counts;
        let unreachable_expected = !matches!(shape, ChainSolution::Linear { .. });
        assert!(
            joint > 1000 && (unreachable > 300) == unreachable_expected,
            "{shape:?}: {counts:?}"
        );
        assert!(undecided < 1000, "{shape:?}: {counts:?}");
    }
}

#[test]
fn backend_decisions() {
    let (i, p) = (Interval::new, Interval::point);
    let mut b = IntervalBackend;
    let s = b.sqrt_discriminant(1, i(5.0, 6.0), i(1.0, 2.0));
    assert!(s.is_ok_and(|s| s.contains(2.0) && s.contains(5f64.sqrt())));
    let refused = b.sqrt_discriminant(1, i(1.0, 2.0), i(3.0, 4.0));
    assert_eq!(refused, Err(IntervalSolveError::Unreachable));
    let straddles = b.sqrt_discriminant(1, i(1.0, 3.0), i(2.0, 2.5));
    assert_eq!(straddles, Err(IntervalSolveError::Undecided));
    // Terms below the normal range: `f64` reports an underflow at some pose.
    let tiny = b.sqrt_discriminant(1, i(0.0, 1e-309), p(0.0));
    assert_eq!(tiny, Err(IntervalSolveError::Undecided));
    let undefined = b.sqrt_discriminant(1, Interval::UNDEFINED, p(0.0));
    assert_eq!(undefined, Err(IntervalSolveError::Undecided));
    assert_eq!(b.sign(i(1e-300, 1.0)), p(1.0));
    assert_eq!(b.sign(i(-1.0, 0.0)), p(-1.0));
    assert!(b.sign(i(-1.0, 1.0)).is_undefined());
    // The angle on both sides of x = 0 (y > 0), and across the cut (x < 0, y reaching 0).
    let angle = |y: f64, x: f64| F64.revolute_angle(y, x, y.hypot(x));
    let near_half_turn = revolute_angle(i(0.99, 1.0), i(-0.1, 0.1), i(0.99, 1.01));
    assert!(
        near_half_turn.contains(angle(0.995, -0.05)) && near_half_turn.contains(angle(0.995, 0.05))
    );
    assert!(revolute_angle(i(-0.01, 0.01), i(-1.0, -0.99), p(1.0)).is_undefined());
    assert!(revolute_angle(p(0.5), p(0.5), i(-0.1, 1.0)).is_undefined());
    for (y, x) in [
        (0.6, 0.8),
        (-0.6, 0.8),
        (0.6, -0.8),
        (-0.6, -0.8),
        (0.0, 1.0),
        (1.0, 0.0),
    ] {
        let r = 1.0;
        let a = revolute_angle(p(y), p(x), p(r));
        assert!(a.contains(F64.revolute_angle(y, x, r)), "({y}, {x}): {a:?}");
        assert!(a.contains(f64::atan2(y, x)), "({y}, {x}): {a:?}");
    }
}
