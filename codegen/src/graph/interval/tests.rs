use super::*;
use crate::graph::eval;
use crate::graph::expr::Terms;
use pkm_rng::Rng;

/// A random interval around a point of `[-range, range] + offset`, of a width drawn
/// log-uniformly between 1e-14 and `max_width`.
fn random_interval(rng: &mut Rng, offset: f64, range: f64, max_width: f64) -> Interval {
    let c = offset + rng.uniform(-range, range);
    let w = 10f64.powf(rng.uniform(-14.0, max_width.log10()));
    Interval::new(c - 0.5 * w, c + 0.5 * w)
}

/// Points of `i`: its bounds, then uniform draws.
fn points(rng: &mut Rng, i: Interval, n: usize) -> Vec<f64> {
    let mut v = vec![i.lo, i.hi];
    v.extend((0..n).map(|_| rng.uniform(i.lo, i.hi).clamp(i.lo, i.hi)));
    v
}

/// The operand domain of each operation's random intervals: (offset, range, max width) of
/// the first operand and of the second.
fn domain(op: Op) -> [(f64, f64, f64); 2] {
    let plain = (0.0, 10.0, 10.0);
    // By name: the table `pkm_dsl::op` is the one place naming the variants.
    match op.name() {
        "sqrt" => [(4.0, 5.0, 10.0), plain],
        "sin" | "cos" | "tan" => [(0.0, 20.0, 8.0), plain],
        "asin" | "acos" => [(0.0, 1.2, 2.0), plain],
        "atan" => [(0.0, 100.0, 50.0), plain],
        "atan2" => [(0.0, 5.0, 5.0), (0.0, 5.0, 5.0)],
        _ => [plain, plain],
    }
}

#[test]
fn every_op_contains_its_values_at_points_inside() {
    let mut rng = Rng::new(0x1a7e_5ca1);
    for op in Op::ALL {
        let [da, db] = domain(op);
        let mut defined = 0;
        let trials = 3000;
        for _ in 0..trials {
            let a = random_interval(&mut rng, da.0, da.1, da.2);
            let b = random_interval(&mut rng, db.0, db.1, db.2);
            let r = Interval::apply(op, a, b);
            if r.is_undefined() {
                continue;
            }
            defined += 1;
            let (pa, pb) = (points(&mut rng, a, 8), points(&mut rng, b, 8));
            for &x in &pa {
                for &y in &pb {
                    let v = op.eval(x, y);
                    assert!(
                        r.contains(v),
                        "{op:?}({a:?}, {b:?}) = {r:?} misses {v} at ({x}, {y})"
                    );
                }
            }
        }
        // Most of the draws are in the domain: the test must not pass by refusing them.
        assert!(defined * 3 > trials, "{op:?}: only {defined} defined");
    }
}

#[test]
fn narrow_intervals_near_the_critical_points() {
    let mut rng = Rng::new(0xc417);
    // Around the extrema of sin and cos and the poles of tan, a few ulps to 1e-6 wide.
    for k in -8..=8 {
        let centre = f64::from(k) * FRAC_PI_2;
        for _ in 0..200 {
            let lo = centre + rng.uniform(-1e-6, 1e-6);
            let hi = up(lo, rng.below(8) as u32) + rng.uniform(0.0, 1e-6);
            let a = Interval::new(lo, hi);
            let trig = Op::ALL
                .into_iter()
                .filter(|o| ["sin", "cos", "tan"].contains(&o.name()));
            for op in trig {
                let r = Interval::apply(op, a, a);
                if r.is_undefined() {
                    assert_eq!(op.name(), "tan", "{op:?} of {a:?}");
                    continue;
                }
                for x in points(&mut rng, a, 16) {
                    let v = op.eval(x, x);
                    assert!(r.contains(v), "{op:?}({a:?}) = {r:?} misses {v} at {x}");
                }
            }
        }
    }
    // The true pi/2 lies between FRAC_PI_2 and the next float: the maximum is included.
    let around = Interval::new(FRAC_PI_2, FRAC_PI_2.next_up());
    assert_eq!(around.sin().hi, 1.0);
    assert!(around.tan().is_undefined());
    assert!(Interval::point(FRAC_PI_2).tan().is_undefined());
    assert_eq!(Interval::new(PI.next_down(), PI.next_up()).cos().lo, -1.0);
}

#[test]
fn exactly_representable_cases() {
    let p = Interval::point;
    assert!((p(1.0) + p(2.0)).contains(3.0));
    assert!((p(2.0) - p(5.0)).contains(-3.0));
    assert!((p(2.0) * p(3.0)).contains(6.0));
    assert!((p(1.0) / p(4.0)).contains(0.25));
    assert!(p(4.0).sqrt().contains(2.0));
    assert_eq!(-Interval::new(1.0, 2.0), Interval::new(-2.0, -1.0));
    // 1/3 is not representable: the result holds both neighbours of the real value.
    let third = p(1.0) / p(3.0);
    assert!(third.lo < 1.0 / 3.0 && 1.0 / 3.0 < third.hi);
    let s = Interval::new(0.0, 4.0).sin();
    assert_eq!(s.hi, 1.0);
    assert!(s.contains(4f64.sin()) && s.contains(0.0));
    assert!(s.lo > -0.76 && s.lo <= 4f64.sin());
    let c = Interval::new(3.0, 3.3).cos();
    assert_eq!(c.lo, -1.0);
    assert!(c.hi >= 3f64.cos().max(3.3f64.cos()) && c.hi < -0.98);
    assert_eq!(Interval::new(-100.0, 100.0).sin(), Interval::new(-1.0, 1.0));
    let t = Interval::new(-1.0, 1.0).tan();
    assert!(t.contains(1f64.tan()) && t.contains(-(1f64.tan())));
    assert!(Interval::new(0.5, 1.0).asin().contains(FRAC_PI_2));
    assert!(Interval::new(-1.0, 0.5).acos().contains(PI));
    // Across the y axis in the upper half plane: atan2 is continuous there.
    let a = Interval::new(1.0, 2.0).atan2(Interval::new(-1.0, 1.0));
    assert!(a.contains(3.0 * PI / 4.0) && a.contains(PI / 4.0) && a.contains(FRAC_PI_2));
    // A box on x > 0 straddling the x axis.
    let a = Interval::new(-1.0, 1.0).atan2(Interval::new(1.0, 2.0));
    assert!(a.contains(-PI / 4.0) && a.contains(PI / 4.0));
}

#[test]
fn undefined_rules() {
    let i = Interval::new;
    assert!(Interval::point(f64::NAN).is_undefined());
    assert!(Interval::point(f64::INFINITY).is_undefined());
    assert!(i(2.0, 1.0).is_undefined());
    assert!(i(-1e-300, 1.0).sqrt().is_undefined());
    assert_eq!(i(0.0, 4.0).sqrt().lo, 0.0);
    assert!((i(1.0, 2.0) / i(-1.0, 1.0)).is_undefined());
    assert!((i(1.0, 2.0) / i(0.0, 1.0)).is_undefined());
    assert!(i(0.5, 1.0 + 1e-15).asin().is_undefined());
    assert!(i(-1.1, 0.0).acos().is_undefined());
    assert!(i(1.5, 1.6).tan().is_undefined());
    assert!(i(0.0, 4.0).tan().is_undefined());
    // atan2: the origin, the branch cut, and a box touching the cut at y = 0.
    let atan2 = |y: Interval, x: Interval| y.atan2(x);
    assert!(atan2(i(-1.0, 1.0), i(-1.0, 1.0)).is_undefined());
    assert!(atan2(i(-1.0, 1.0), i(-2.0, -1.0)).is_undefined());
    assert!(atan2(i(0.0, 1.0), i(-2.0, -1.0)).is_undefined());
    assert!(atan2(i(0.0, 1.0), i(0.0, 1.0)).is_undefined());
    // Overflow is not a finite bound.
    assert!((Interval::point(1e300) * Interval::point(1e300)).is_undefined());
    // Any undefined operand gives an undefined result.
    let one = Interval::point(1.0);
    let half = Interval::point(0.5);
    for op in Op::ALL {
        let defined = if op.name() == "atan2" { one } else { half };
        assert!(
            Interval::apply(op, Interval::UNDEFINED, defined).is_undefined(),
            "{op:?}"
        );
        if op.arity() == 2 {
            assert!(
                Interval::apply(op, defined, Interval::UNDEFINED).is_undefined(),
                "{op:?}"
            );
        }
        assert!(!Interval::apply(op, half, one).is_undefined(), "{op:?}");
    }
    assert!(Interval::UNDEFINED.sqr().is_undefined());
    assert!(!Interval::UNDEFINED.contains(0.0));
    assert!(Interval::UNDEFINED.hull(one).is_undefined());
}

#[test]
fn helpers() {
    let a = Interval::new(-1.0, 3.0);
    assert_eq!((a.width(), a.mid()), (4.0, 1.0));
    assert!(a.contains(-1.0) && a.contains(3.0) && !a.contains(3.5));
    assert_eq!(a.hull(Interval::point(5.0)), Interval::new(-1.0, 5.0));
    assert_eq!(
        a.intersect(Interval::new(0.0, 9.0)),
        Interval::new(0.0, 3.0)
    );
    assert!(a.intersect(Interval::new(4.0, 9.0)).is_undefined());
    assert_eq!((a.mig(), a.mag()), (0.0, 3.0));
    assert_eq!(Interval::new(-3.0, -2.0).mig(), 2.0);
    assert!(a.encloses(Interval::point(0.0)) && !a.encloses(Interval::new(0.0, 4.0)));
    assert!(Interval::new(f64::MAX, f64::MAX).mid().is_finite());
    // The square of one value is never negative; the product of two is.
    assert_eq!(a.sqr().lo, 0.0);
    assert!(a.sqr().contains(9.0) && (a * a).lo < 0.0);
    assert!(Interval::default().is_undefined());
    assert!(Interval::UNDEFINED.mid().is_nan() && Interval::UNDEFINED.width().is_nan());
}

/// `x*x - 2*x + sin(x)`, `sqrt(x*x + 1)`, `atan2(y, x*x + 1) * cos(y)` and `tan(x / 4) / y`.
fn small_graph() -> (Graph, Vec<NodeId>) {
    let mut g = Graph::new();
    let x = g.var(Var::Pose(0));
    let y = g.var(Var::Joint(1));
    let two = g.constant(2.0);
    let one = g.one();
    let xx = g.mul(x, x);
    let two_x = g.mul(two, x);
    let d = g.sub(xx, two_x);
    let s = g.sin(x);
    let f = g.add(d, s);
    let xx1 = g.add(xx, one);
    let r = g.sqrt(xx1);
    let a = g.atan2(y, xx1);
    let cy = g.cos(y);
    let h = g.mul(a, cy);
    let four = g.constant(4.0);
    let q = g.div(x, four);
    let t = g.tan(q);
    let u = g.div(t, y);
    (g, vec![f, r, h, u])
}

#[test]
fn graph_evaluation_contains_samples() {
    let (g, outputs) = small_graph();
    let program = IntervalProgram::new(&g, &outputs);
    assert_eq!(program.outputs_len(), outputs.len());
    let mut rng = Rng::new(0x9a4f);
    let (mut scratch, mut out) = (Vec::new(), vec![Interval::UNDEFINED; outputs.len()]);
    let mut defined = [0; 4];
    for _ in 0..2000 {
        let bx = random_interval(&mut rng, 0.0, 3.0, 2.0);
        let by = random_interval(&mut rng, 0.0, 3.0, 2.0);
        let env = |v: Var| match v {
            Var::Pose(0) => bx,
            Var::Joint(1) => by,
            _ => Interval::UNDEFINED,
        };
        let once = eval_interval(&g, &outputs, &env);
        program.run(&env, &mut scratch, &mut out);
        let inputs = Inputs {
            params: &[],
            pose: &[bx],
            joints: &[Interval::UNDEFINED, by],
        };
        let mut by_inputs = vec![Interval::UNDEFINED; outputs.len()];
        program.run_inputs(&inputs, &mut scratch, &mut by_inputs);
        for ((a, b), c) in once.iter().zip(&out).zip(&by_inputs) {
            let bits = |i: &Interval| (i.lo.to_bits(), i.hi.to_bits());
            assert!(
                bits(a) == bits(b) && bits(b) == bits(c),
                "{a:?} {b:?} {c:?}"
            );
        }
        for (n, r) in defined.iter_mut().zip(&out) {
            *n += usize::from(!r.is_undefined());
        }
        for _ in 0..50 {
            let (x, y) = (rng.uniform(bx.lo, bx.hi), rng.uniform(by.lo, by.hi));
            let values = eval::eval(&g, &outputs, &|v| match v {
                Var::Pose(0) => x,
                Var::Joint(1) => y,
                _ => f64::NAN,
            });
            for (r, v) in out.iter().zip(values) {
                assert!(
                    r.is_undefined() || r.contains(v),
                    "{r:?} misses {v} at ({x}, {y})"
                );
            }
        }
    }
    // The polynomial, the square root (of a square plus one) and the angle (on x > 0) are
    // always defined; the quotient by y only when y keeps its sign.
    assert_eq!(defined[..3], [2000; 3]);
    assert!(defined[3] > 200, "{defined:?}");
}

#[test]
fn program_of_unknown_ids_and_short_outputs() {
    let (g, outputs) = small_graph();
    let program = IntervalProgram::new(&g, &[outputs[1], NodeId(9999)]);
    assert!(!program.is_empty() && program.len() < g.len());
    let env = |_| Interval::new(-1.0, 1.0);
    let out = program.eval(&env);
    assert!(out[0].contains(1.0) && out[0].contains(2f64.sqrt()));
    assert!(out[1].is_undefined());
    // A shorter output slice gets the first outputs only.
    let mut one = [Interval::UNDEFINED];
    program.run(&env, &mut Vec::new(), &mut one);
    assert!(one[0].contains(1.0));
}
