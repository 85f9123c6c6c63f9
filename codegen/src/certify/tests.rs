use super::*;
use crate::graph::eval;
use crate::graph::expr::Var;
use crate::passes::numeric;
use nalgebra::DMatrix;
use pkm_rng::Rng;
use std::time::Instant;

const DELTA: &str = include_str!("../../../robots/delta.robot");
const H4: &str = include_str!("../../../robots/h4.robot");
const LINEAR_DELTA: &str = include_str!("../../../robots/linear_delta.robot");

/// The linear delta with a declared carriage range (the robot file declares none).
fn linear_delta_with_range() -> String {
    let plain = "actuator q prismatic resolution";
    assert!(LINEAR_DELTA.contains(plain));
    LINEAR_DELTA.replace(plain, "actuator q prismatic in 200 mm .. 400 mm resolution")
}

struct Robot {
    name: &'static str,
    model: Model,
    kin: Kinematics,
    p: Vec<f64>,
    config: CertifyConfig,
    certifier: Certifier,
}

fn robot(text: &str, name: &'static str, config: CertifyConfig) -> Robot {
    let (model, kin) = match crate::pipeline::front_end(text, name) {
        Ok(v) => v,
        Err(e) => panic!("{name}: {e}"),
    };
    let p = model.nominal_slots();
    let certifier = Certifier::new(&model, &kin, &p, &config).unwrap();
    Robot {
        name,
        model,
        kin,
        p,
        config,
        certifier,
    }
}

/// The `f64` figures at one pose, by the definitions of the module docs.
#[derive(Debug)]
struct Figures {
    /// The joints, if every chain has its root.
    joints: Option<Vec<f64>>,
    /// Whether every joint lies in its declared range.
    in_range: bool,
    c_par: f64,
    c_ser: f64,
}

impl Figures {
    fn reachable(&self) -> bool {
        self.joints.is_some() && self.in_range
    }

    fn regular(&self, eps: f64) -> bool {
        self.c_par >= eps && self.c_ser >= eps
    }
}

/// The smallest and the largest singular value of a row-major n x n matrix.
fn singular_values(m: &[f64], n: usize) -> (f64, f64) {
    let sv = DMatrix::from_row_slice(n, n, m).singular_values();
    (sv.min(), sv.max())
}

/// The figures of pose `x` (see the module docs: `S_x`, `S_q`, `D_r`, `A_par`, `A_ser`).
fn figures(r: &Robot, x: &[f64]) -> Figures {
    let (g, n, l) = (&r.kin.graph, r.kin.n, r.config.characteristic_length);
    let q: Result<Vec<f64>, _> = (0..n)
        .map(|k| numeric::solve_chain(g, k, &r.kin.ikm[k], &r.p, x))
        .collect();
    let Ok(q) = q else {
        return Figures {
            joints: None,
            in_range: false,
            c_par: f64::NAN,
            c_ser: f64::NAN,
        };
    };
    let in_range = (r.model.chains.iter().zip(&q))
        .all(|(c, &q)| c.limits.is_none_or(|(lo, hi)| lo <= q && q <= hi));
    let env = |v: Var| match v {
        Var::Pose(i) => x[usize::from(i)],
        Var::Joint(i) => q[usize::from(i)],
        Var::Param(i) => r.p[usize::from(i)],
        Var::Rate(_) | Var::Implicit(_) => f64::NAN,
    };
    let jx = eval::eval(g, &r.kin.jx, &env);
    let jq = eval::eval(g, &r.kin.jq, &env);
    let s: Vec<f64> = (r.model.pose.iter())
        .map(|v| if v.kind == PoseKind::Angle { l } else { 1.0 })
        .collect();
    let t: Vec<f64> = (r.model.chains.iter())
        .map(|c| {
            if c.actuator == ActuatorKind::Revolute {
                l
            } else {
                1.0
            }
        })
        .collect();
    let rows: Vec<f64> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (jx[i * n + j] / s[j]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let a_par: Vec<f64> = (0..n * n).map(|e| jx[e] / s[e % n] / rows[e / n]).collect();
    let a_ser: Vec<f64> = (0..n * n).map(|e| jq[e] / t[e % n] / rows[e / n]).collect();
    let (par_min, par_max) = singular_values(&a_par, n);
    let (ser_min, _) = singular_values(&a_ser, n);
    Figures {
        joints: Some(q),
        in_range,
        c_par: par_min / par_max,
        c_ser: ser_min,
    }
}

fn uniform_in(rng: &mut Rng, b: &PoseBox) -> Vec<f64> {
    (b.lo.iter().zip(&b.hi))
        .map(|(&lo, &hi)| rng.uniform(lo, hi).clamp(lo, hi))
        .collect()
}

fn quiet(_: usize) {}

fn mm(v: f64) -> f64 {
    v * 1e-3
}

/// The delta's region of the soundness tests: the top of its workspace at the centre (the
/// reach ends near z = -0.71 m at x = y = 0).
fn delta_region() -> PoseBox {
    PoseBox::new(
        vec![mm(-50.0), mm(-50.0), -0.9],
        vec![mm(50.0), mm(50.0), -0.65],
    )
}

/// Certified points are reachable and regular, refused ones are not reachable, at random
/// points of the region (in `f64`, at the points of the boxes holding them).
fn check_soundness(r: &Robot, region: &PoseBox, seed: u64, least: (usize, usize)) {
    let c = r.certifier.certify(region, &quiet);
    let eps = r.config.singular_below;
    let mut rng = Rng::new(seed);
    let (mut certified, mut refused) = (0, 0);
    for _ in 0..20_000 {
        let x = uniform_in(&mut rng, region);
        if c.certified.iter().any(|b| b.contains(&x)) {
            let f = figures(r, &x);
            assert!(
                f.reachable() && f.regular(eps),
                "{}: {x:?} certified, {f:?}",
                r.name
            );
            certified += 1;
        }
        if c.refused.iter().any(|b| b.contains(&x)) {
            let f = figures(r, &x);
            assert!(!f.reachable(), "{}: {x:?} refused, {f:?}", r.name);
            refused += 1;
        }
    }
    println!(
        "{}: {certified} certified and {refused} refused points of 20000; boxes {} certified, \
         {} refused, {} undecided, {} evaluated, depth {}; certified {:.3}, refused {:.3}",
        r.name,
        c.certified.len(),
        c.refused.len(),
        c.undecided.len(),
        c.boxes_evaluated,
        c.depth,
        c.certified_fraction(),
        c.refused_fraction()
    );
    assert!(
        certified >= least.0 && refused >= least.1,
        "{}: {certified} {refused}",
        r.name
    );
}

fn small(max_depth: u32) -> CertifyConfig {
    CertifyConfig {
        max_depth,
        ..CertifyConfig::default()
    }
}

#[test]
fn certified_and_refused_boxes_hold_at_their_points() {
    let delta = robot(DELTA, "delta", small(12));
    check_soundness(&delta, &delta_region(), 1, (5000, 500));
    // Refusals by the joint range, at both ends of the carriage's travel.
    let text = linear_delta_with_range();
    let linear = robot(&text, "linear_delta", small(16));
    let region = PoseBox::new(
        vec![mm(-20.0), mm(-20.0), 0.0],
        vec![mm(20.0), mm(20.0), 0.3],
    );
    check_soundness(&linear, &region, 2, (5000, 500));
    // An angle coordinate (scaled by L), near the top of the reach.
    let h4 = robot(H4, "h4", small(12));
    let deg = std::f64::consts::PI / 180.0;
    let region = PoseBox::new(
        vec![mm(-50.0), mm(-50.0), -0.35, -20.0 * deg],
        vec![mm(50.0), mm(50.0), -0.1, 20.0 * deg],
    );
    check_soundness(&h4, &region, 3, (1000, 500));
    let mut scratch = Scratch::new();
    for z in [(0.0, 0.001), (0.29, 0.3)] {
        let b = PoseBox::new(vec![-0.001, -0.001, z.0], vec![0.001, 0.001, z.1]);
        let v = linear.certifier.verdict(&b, &mut scratch);
        assert!(
            matches!(
                v,
                BoxVerdict::Refused {
                    reason: RefusalReason::JointRange,
                    ..
                }
            ),
            "{z:?}: {v:?}"
        );
    }
    let beyond = PoseBox::new(vec![-0.001, -0.001, 0.1], vec![0.001, 0.001, 0.101]);
    assert_eq!(
        linear.certifier.verdict(&beyond, &mut scratch),
        BoxVerdict::Certified
    );
}

/// The sampled area (m^2) of the reachable and regular poses of a 2D slice: `cells^2` cell
/// centres over the swept coordinates `i`, `j` of `region`.
fn sampled_area(r: &Robot, region: &PoseBox, (i, j): (usize, usize), cells: usize) -> f64 {
    let eps = r.config.singular_below;
    let (wi, wj) = (region.hi[i] - region.lo[i], region.hi[j] - region.lo[j]);
    let mut count = 0;
    for a in 0..cells {
        for b in 0..cells {
            let mut x = region.lo.clone();
            x[i] += wi * (a as f64 + 0.5) / cells as f64;
            x[j] += wj * (b as f64 + 0.5) / cells as f64;
            let f = figures(r, &x);
            count += usize::from(f.reachable() && f.regular(eps));
        }
    }
    count as f64 * wi * wj / (cells * cells) as f64
}

/// A 2D slice at the default budget: the certified area and the sampled regular area.
fn slice_progress(r: &Robot, region: &PoseBox) {
    let start = Instant::now();
    let c = r.certifier.certify(region, &quiet);
    let seconds = start.elapsed().as_secs_f64();
    let sampled = sampled_area(r, region, (0, 1), 200);
    println!(
        "{} slice: certified {:.4e} m^2 ({} boxes, {} evaluated, depth {}, {seconds:.2} s), \
         refused {:.4e}, undecided {:.4e}; sampled reachable and regular {sampled:.4e} m^2 of \
         {:.4e}",
        r.name,
        c.certified_volume,
        c.certified.len(),
        c.boxes_evaluated,
        c.depth,
        c.refused_volume,
        c.undecided_volume,
        c.region_volume
    );
    assert!(
        c.certified_volume >= 0.5 * sampled,
        "{}: {} < half {sampled}",
        r.name,
        c.certified_volume
    );
}

#[test]
fn delta_slice_certifies_most_of_its_regular_area() {
    let delta = robot(DELTA, "delta", CertifyConfig::default());
    let region = PoseBox::new(
        vec![mm(-100.0), mm(-100.0), -0.9],
        vec![mm(100.0), mm(100.0), -0.9],
    );
    slice_progress(&delta, &region);
    // Across the top of the reach, where the serial conditioning falls to 0.
    let region = PoseBox::new(
        vec![mm(-300.0), mm(-300.0), -0.7],
        vec![mm(300.0), mm(300.0), -0.7],
    );
    slice_progress(&delta, &region);
}

#[test]
fn h4_slice_certifies_most_of_its_regular_area() {
    let h4 = robot(H4, "h4", CertifyConfig::default());
    let region = PoseBox::new(
        vec![mm(-100.0), mm(-100.0), -0.4, 0.0],
        vec![mm(100.0), mm(100.0), -0.4, 0.0],
    );
    slice_progress(&h4, &region);
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let delta = robot(DELTA, "delta", small(10));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| delta.certifier.certify(&delta_region(), &quiet))
    };
    let (one, two) = (run(1), run(2));
    assert!(!one.certified.is_empty() && !one.refused.is_empty() && !one.undecided.is_empty());
    assert_eq!(one, two);
}

#[test]
fn volumes_add_up_and_progress_is_reported() {
    let delta = robot(DELTA, "delta", small(10));
    let reported = std::sync::Mutex::new(Vec::new());
    let progress = |n: usize| reported.lock().unwrap().push(n);
    let c = delta.certifier.certify(&delta_region(), &progress);
    let sum = c.certified_volume + c.refused_volume + c.undecided_volume;
    let expected = 0.1 * 0.1 * 0.25;
    assert!(
        (c.region_volume - expected).abs() <= 1e-15,
        "{}",
        c.region_volume
    );
    assert!(
        (sum - c.region_volume).abs() <= 1e-12 * c.region_volume,
        "{sum}"
    );
    let reported = reported.into_inner().unwrap();
    // One report per level, increasing, the last one the total.
    assert_eq!(reported.len(), c.depth as usize + 1);
    assert!(reported.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(reported.last(), Some(&c.boxes_evaluated));
    assert_eq!(c.depth, 10);
}

#[test]
fn the_budget_is_kept() {
    let config = CertifyConfig {
        max_boxes: 40,
        ..CertifyConfig::default()
    };
    let delta = robot(DELTA, "delta", config);
    let c = delta.certifier.certify(&delta_region(), &quiet);
    assert!(c.boxes_evaluated <= 40 && c.boxes_evaluated >= 39, "{c:?}");
    let sum = c.certified_volume + c.refused_volume + c.undecided_volume;
    assert!((sum - c.region_volume).abs() <= 1e-12 * c.region_volume);
    let none = CertifyConfig {
        max_boxes: 0,
        ..CertifyConfig::default()
    };
    let delta = robot(DELTA, "delta", none);
    let c = delta.certifier.certify(&delta_region(), &quiet);
    assert_eq!((c.boxes_evaluated, c.undecided.len()), (0, 1));
}

#[test]
fn a_point_box_and_depth_zero() {
    let delta = robot(DELTA, "delta", small(0));
    // Williams' first worked example: reachable and regular.
    let point = PoseBox::point(&[0.0, 0.0, -0.9]);
    let c = delta.certifier.certify(&point, &quiet);
    assert_eq!((c.certified.len(), c.boxes_evaluated, c.depth), (1, 1, 0));
    // The empty product: a point region has volume 1 in no coordinate.
    assert_eq!((c.region_volume, c.certified_volume), (1.0, 1.0));
    assert!(figures(&delta, &point.lo).regular(0.01));
    // Depth 0: the region is evaluated once and stays undecided.
    let c = delta.certifier.certify(&delta_region(), &quiet);
    assert_eq!((c.boxes_evaluated, c.depth, c.undecided.len()), (1, 0, 1));
    assert_eq!(c.undecided_volume, c.region_volume);
}

#[test]
fn a_region_out_of_reach_is_refused_at_once() {
    let delta = robot(DELTA, "delta", CertifyConfig::default());
    // Below the arms' reach (L + l = 1768 mm).
    let region = PoseBox::new(
        vec![mm(-50.0), mm(-50.0), -1.8],
        vec![mm(50.0), mm(50.0), -1.78],
    );
    let c = delta.certifier.certify(&region, &quiet);
    assert!(
        c.depth <= 1 && c.certified.is_empty() && c.undecided.is_empty(),
        "{c:?}"
    );
    assert!((c.refused_volume - c.region_volume).abs() <= 1e-12 * c.region_volume);
    let mut scratch = Scratch::new();
    assert!(matches!(
        delta.certifier.verdict(&region, &mut scratch),
        BoxVerdict::Refused {
            reason: RefusalReason::NoRoot,
            ..
        }
    ));
}

#[test]
fn malformed_boxes_are_undecided_and_bad_settings_refused() {
    let delta = robot(DELTA, "delta", CertifyConfig::default());
    let mut scratch = Scratch::new();
    for b in [
        PoseBox::new(vec![0.0, 0.0], vec![0.0, 0.0]),
        PoseBox::new(vec![0.0, 0.0, -0.8], vec![0.0, 0.0, -0.9]),
        PoseBox::new(vec![0.0, 0.0, f64::NAN], vec![0.0, 0.0, -0.9]),
    ] {
        assert_eq!(
            delta.certifier.verdict(&b, &mut scratch),
            BoxVerdict::Undecided
        );
    }
    // A malformed region: evaluated once, not bisected.
    let inverted = PoseBox::new(vec![0.0, 0.1, -0.8], vec![0.1, 0.0, -0.7]);
    let c = delta.certifier.certify(&inverted, &quiet);
    assert_eq!((c.boxes_evaluated, c.undecided.len()), (1, 1));
    let (model, kin, p) = (&delta.model, &delta.kin, &delta.p);
    let bad = |config: CertifyConfig| Certifier::new(model, kin, p, &config).unwrap_err();
    let base = CertifyConfig::default();
    let error = bad(CertifyConfig {
        characteristic_length: 0.0,
        ..base
    });
    assert_eq!(error, CertifyError::CharacteristicLength(0.0));
    let error = bad(CertifyConfig {
        singular_below: f64::NAN,
        ..base
    });
    assert!(matches!(error, CertifyError::SingularBelow(v) if v.is_nan()));
    let error = Certifier::new(model, kin, &p[1..], &base).unwrap_err();
    assert_eq!(
        error,
        CertifyError::ParamLength {
            expected: p.len(),
            found: p.len() - 1
        }
    );
    assert!(error.to_string().contains("parameter slots"));
    // Shared by the threads.
    fn sync<T: Sync>(_: &T) {}
    sync(&delta.certifier);
}

/// The timings of the default budget on a delta 3D region and the H4 4D region (release:
/// `cargo test -p pkm-codegen --release --lib certify -- --ignored --nocapture`).
#[test]
#[ignore]
fn timings_at_the_default_budget() {
    let delta = robot(DELTA, "delta", CertifyConfig::default());
    let h4 = robot(H4, "h4", CertifyConfig::default());
    let deg = std::f64::consts::PI / 180.0;
    let cases = [
        (
            &delta,
            "x, y +-100 mm, z -1.0..-0.8 m",
            PoseBox::new(
                vec![mm(-100.0), mm(-100.0), -1.0],
                vec![mm(100.0), mm(100.0), -0.8],
            ),
        ),
        (
            &delta,
            "x, y +-50 mm, z -0.9..-0.65 m (reach boundary)",
            delta_region(),
        ),
        (
            &delta,
            "x, y +-500 mm, z -1.5..-0.6 m",
            PoseBox::new(
                vec![mm(-500.0), mm(-500.0), -1.5],
                vec![mm(500.0), mm(500.0), -0.6],
            ),
        ),
        (
            &h4,
            "x, y +-300 mm, z -700..-250 mm, theta +-45 deg",
            PoseBox::new(
                vec![mm(-300.0), mm(-300.0), mm(-700.0), -45.0 * deg],
                vec![mm(300.0), mm(300.0), mm(-250.0), 45.0 * deg],
            ),
        ),
        (
            &h4,
            "x, y +-100 mm, z -450..-350 mm, theta +-30 deg",
            PoseBox::new(
                vec![mm(-100.0), mm(-100.0), mm(-450.0), -30.0 * deg],
                vec![mm(100.0), mm(100.0), mm(-350.0), 30.0 * deg],
            ),
        ),
    ];
    for (r, what, region) in cases {
        let start = Instant::now();
        let c = r.certifier.certify(&region, &quiet);
        let seconds = start.elapsed().as_secs_f64();
        let mut rng = Rng::new(3);
        let eps = r.config.singular_below;
        let sampled = (0..20_000)
            .filter(|_| {
                let f = figures(r, &uniform_in(&mut rng, &region));
                f.reachable() && f.regular(eps)
            })
            .count();
        println!(
            "{} {what}: {} boxes evaluated (depth {}) in {seconds:.2} s; certified {:.4}, \
             refused {:.4}, undecided {:.4} of the region ({} / {} / {} boxes); sampled \
             reachable and regular {:.4}",
            r.name,
            c.boxes_evaluated,
            c.depth,
            c.certified_fraction(),
            c.refused_fraction(),
            c.undecided_volume / c.region_volume,
            c.certified.len(),
            c.refused.len(),
            c.undecided.len(),
            sampled as f64 / 20_000.0
        );
    }
}

/// `J_x` then `J_q` (row-major) at pose `x` and joints `q`, in `f64`.
fn jacobians_at(r: &Robot, x: &[f64], q: &[f64]) -> Vec<f64> {
    let env = |v: Var| match v {
        Var::Pose(i) => x[usize::from(i)],
        Var::Joint(i) => q[usize::from(i)],
        Var::Param(i) => r.p[usize::from(i)],
        Var::Rate(_) | Var::Implicit(_) => f64::NAN,
    };
    eval::eval(&r.kin.graph, &r.kin.constraint_jacobian_outputs(), &env)
}

/// A box around a regular H4 pose (half-widths `h` in the lengths, `5 h` rad in theta).
fn h4_box(h: f64) -> PoseBox {
    let x0 = [0.05, -0.03, -0.5, 0.2];
    let w = [h, h, h, 5.0 * h];
    PoseBox::new(
        (0..4).map(|i| x0[i] - w[i]).collect(),
        (0..4).map(|i| x0[i] + w[i]).collect(),
    )
}

/// Boxes four to eight times wider than the natural enclosures decide (h = 4 mm was their
/// limit around this pose) are certified with the mean-value ones.
#[test]
fn a_mid_size_h4_box_is_certified() {
    let h4 = robot(H4, "h4", CertifyConfig::default());
    assert!(h4.certifier.taylor.diagonal() && h4.certifier.taylor.terms() > 0);
    let mut scratch = Scratch::new();
    for h in [4.0, 16.0, 24.0] {
        let v = h4.certifier.verdict(&h4_box(mm(h)), &mut scratch);
        assert_eq!(v, BoxVerdict::Certified, "h = {h} mm");
    }
}

/// The joint and Jacobian enclosures of [`Certifier::enclose`] hold the `f64` values at the
/// points of a box (to their rounding), and the joints' are near the sampled ranges.
#[test]
fn the_enclosures_hold_at_the_points_of_a_box() {
    let deg = std::f64::consts::PI / 180.0;
    let delta = robot(DELTA, "delta", CertifyConfig::default());
    let h4 = robot(H4, "h4", CertifyConfig::default());
    let cases = [
        (
            &delta,
            PoseBox::new(vec![-0.4, -0.4, -1.2], vec![0.4, 0.4, -0.7]),
        ),
        (
            &h4,
            PoseBox::new(
                vec![-0.3, -0.3, -0.7, -40.0 * deg],
                vec![0.3, 0.3, -0.25, 40.0 * deg],
            ),
        ),
    ];
    let mut rng = Rng::new(7);
    let mut scratch = Scratch::new();
    for (r, region) in cases {
        let (mut checked, mut worst) = (0, 0.0f64);
        for trial in 0..400 {
            // Boxes of 1 to 64 mm (and the region's share of it in an angle).
            let size = mm(2f64.powf(rng.uniform(0.0, 6.0)));
            let centre = uniform_in(&mut rng, &region);
            let half: Vec<f64> = (0..centre.len())
                .map(|i| size * (region.hi[i] - region.lo[i]) / 0.6 / 2.0 * rng.uniform(0.5, 1.0))
                .collect();
            let b = PoseBox::new(
                (0..centre.len()).map(|i| centre[i] - half[i]).collect(),
                (0..centre.len()).map(|i| centre[i] + half[i]).collect(),
            );
            let v = r.certifier.verdict(&b, &mut scratch);
            // The mean-value forms were computed (the hint is their by-product).
            if scratch.taylor.smear.is_empty() {
                continue;
            }
            checked += 1;
            let n = r.kin.n;
            let (mut lo, mut hi) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n]);
            for _ in 0..100 {
                let x = uniform_in(&mut rng, &b);
                let Some(q) = figures(r, &x).joints else {
                    assert_ne!(v, BoxVerdict::Certified, "{}: {x:?} of {b:?}", r.name);
                    continue;
                };
                let tol = |v: f64| 1e-9 * (1.0 + v.abs());
                for (k, (&qk, e)) in q.iter().zip(&scratch.joints).enumerate() {
                    assert!(
                        e.is_undefined() || (e.lo - tol(qk) <= qk && qk <= e.hi + tol(qk)),
                        "{} trial {trial}: joint {k} {qk} outside {e:?} at {x:?}",
                        r.name
                    );
                    lo[k] = lo[k].min(qk);
                    hi[k] = hi[k].max(qk);
                }
                for (i, (&a, e)) in jacobians_at(r, &x, &q)
                    .iter()
                    .zip(&scratch.jacobians)
                    .enumerate()
                {
                    assert!(
                        e.is_undefined() || (e.lo - tol(a) <= a && a <= e.hi + tol(a)),
                        "{} trial {trial}: entry {i} {a} outside {e:?} at {x:?}",
                        r.name
                    );
                }
            }
            for (k, e) in scratch.joints.iter().enumerate() {
                if !e.is_undefined() && hi[k] > lo[k] {
                    worst = worst.max(e.width() / (hi[k] - lo[k]));
                }
            }
        }
        println!(
            "{}: {checked} boxes checked, widest joint enclosure {worst:.2} x the sampled range",
            r.name
        );
        assert!(checked >= 100, "{}: {checked}", r.name);
    }
}

/// Soundness over larger regions, the H4's with its whole turn of the nacelle, the delta's
/// whole declared region, at a reduced budget.
#[test]
fn larger_regions_hold_at_their_points() {
    let config = CertifyConfig {
        max_boxes: 100_000,
        ..CertifyConfig::default()
    };
    let deg = std::f64::consts::PI / 180.0;
    let h4 = robot(H4, "h4", config);
    let region = PoseBox::new(
        vec![mm(-300.0), mm(-300.0), mm(-700.0), -45.0 * deg],
        vec![mm(300.0), mm(300.0), mm(-250.0), 45.0 * deg],
    );
    check_soundness(&h4, &region, 4, (10_000, 20));
    let delta = robot(DELTA, "delta", config);
    let region = PoseBox::new(vec![-1.2, -1.2, -1.8], vec![1.2, 1.2, 0.0]);
    check_soundness(&delta, &region, 5, (5000, 5000));
}
