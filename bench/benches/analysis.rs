//! The workspace maps (`pkm::analysis`) and the certified regions (`pkm_codegen::certify`):
//!
//! - the sampled map of H4 over its whole declared pose space at 32^4 = 1 048 576 poses, on
//!   every core of rayon's pool and on one thread (medians of interleaved runs, seconds, and
//!   poses per second per core); the two maps are checked equal first (the same numbers for
//!   any thread count);
//! - one pose's figures (`pose_figures`) beside the separate calls it is made of: the fused
//!   IKM and constraint Jacobians, the sensor Jacobians, and the figures from them (the SVDs,
//!   the solve for J, the accuracy through J and the TEJ), interleaved, ns per pose;
//! - the certification of H4 and the Delta over their whole declared regions with the default
//!   settings (medians of runs, seconds), with the certified share of the sampled regular
//!   volume.
//!
//! `cargo bench -p pkm-bench --bench analysis`; `cargo test --benches` runs it once in quick
//! mode (a small map checked equal on one and two threads, one small certification).

use std::hint::black_box;
use std::time::Instant;

use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::analysis::{
    FigureConfig, FigureWork, MapModel, PoseJacobians, Summary, Sweep, configuration_figures,
    pose_figures, sample_map,
};
use pkm::calibration::RobotModel;
use pkm::robots::{delta, h4};
use pkm_bench::{Variant, interleaved};
use pkm_codegen::certify::{Certifier, CertifyConfig, PoseBox};

mod common;

/// Interleaved rounds of the per-pose comparison.
const ROUNDS: usize = 7;
/// Runs of each whole map and certification.
const RUNS: usize = 5;

type H4 = RobotModel<h4::Robot, 4, 1>;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// A pool of `threads` threads.
fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}

/// Seconds of each of `RUNS` maps on `pools`, interleaved, and the last maps.
fn time_maps(model: &H4, sweep: &Sweep, pools: &[rayon::ThreadPool]) -> Vec<f64> {
    let config = FigureConfig::default();
    let mut times = vec![Vec::new(); pools.len()];
    for _ in 0..RUNS {
        for (t, p) in times.iter_mut().zip(pools) {
            let started = Instant::now();
            let map = p.install(|| sample_map(model, sweep, &config, &|_| {}));
            t.push(started.elapsed().as_secs_f64());
            black_box(&map);
        }
    }
    times.into_iter().map(median).collect()
}

/// The per-pose comparison on `poses` poses spread over the declared space.
fn per_pose(quick: bool, model: &H4, sweep: &Sweep) -> Vec<(String, (f64, f64))> {
    let robot = model.robot();
    let config = FigureConfig::default();
    let p = h4::Robot::nominal();
    let count = sweep.len().unwrap_or(0);
    // Every 997th pose of the sweep, reachable ones only (the map's common case).
    let mut xs: Vec<SVector<f64, 4>> = Vec::new();
    let mut x = [0.0; 4];
    for i in (0..count).step_by(997) {
        sweep.pose(i, &mut x);
        let v = SVector::from(x);
        if h4::Robot::ikm(&p, &v).is_ok() {
            xs.push(v);
        }
    }
    let mut works: Vec<PoseJacobians> = xs
        .iter()
        .map(|x| {
            let mut w = PoseJacobians::zeros(4, 1);
            let _ = model.linearise_at(x.as_slice(), &mut w);
            w
        })
        .collect();
    let qs: Vec<SVector<f64, 4>> = works
        .iter()
        .map(|w| SVector::from_column_slice(w.q.as_slice()))
        .collect();
    let k = xs.len().max(1);
    let mut work = PoseJacobians::zeros(4, 1);
    let (mut scratch, mut scratch2) = (FigureWork::default(), FigureWork::default());
    let mut variants: Vec<Variant<'_>> = vec![
        (
            "pose_figures (IKM, Jacobians, figures)".into(),
            Box::new(|i| {
                black_box(pose_figures(
                    model,
                    &robot,
                    black_box(xs[i].as_slice()),
                    &config,
                    &mut work,
                    &mut scratch,
                ));
            }),
        ),
        (
            "  ikm_with_constraint_jacobians".into(),
            Box::new(|i| {
                let _ = black_box(h4::Robot::ikm_with_constraint_jacobians(
                    black_box(&p),
                    black_box(&xs[i]),
                ));
            }),
        ),
        (
            "  sensor_jacobians".into(),
            Box::new(|i| {
                black_box(h4::Robot::sensor_jacobians(
                    black_box(&p),
                    black_box(&xs[i]),
                    black_box(&qs[i]),
                ));
            }),
        ),
        (
            "  figures from the Jacobians".into(),
            Box::new(|i| {
                let w = &mut works[i];
                black_box(configuration_figures(
                    &robot,
                    black_box(w),
                    &config,
                    &mut scratch2,
                ));
            }),
        ),
    ];
    let times = interleaved(quick, ROUNDS, |i| i % k, &mut variants);
    variants.into_iter().map(|(n, _)| n).zip(times).collect()
}

/// Median seconds of `RUNS` certifications of `source`'s declared region, and the last one.
fn certify(
    source: &str,
    name: &str,
    runs: usize,
    region: Option<PoseBox>,
) -> (f64, pkm_codegen::certify::Certification) {
    let (model, kin) = pkm_codegen::pipeline::front_end(source, name).expect("model compiles");
    let certifier = Certifier::new(
        &model,
        &kin,
        &model.nominal_slots(),
        &CertifyConfig::default(),
    )
    .expect("a certifier");
    let region = region.unwrap_or_else(|| {
        let (lo, hi) = model
            .pose
            .iter()
            .map(|v| v.range.unwrap_or((0.0, 0.0)))
            .unzip();
        PoseBox::new(lo, hi)
    });
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let started = Instant::now();
        let c = certifier.certify(&region, &|_| {});
        times.push(started.elapsed().as_secs_f64());
        last = Some(c);
    }
    (median(times), last.expect("one run"))
}

fn main() {
    let quick = common::quick();
    let model = H4::new();
    let points = if quick { 6 } else { 32 };
    let sweep = Sweep::new(&model.robot(), &[], &[], points).expect("H4 declares every range");
    let poses = sweep.len().unwrap_or(0);
    let config = FigureConfig::default();
    let (one, all) = (pool(1), pool(rayon::current_num_threads()));
    let a = one.install(|| sample_map(&model, &sweep, &config, &|_| {}));
    let b = all.install(|| sample_map(&model, &sweep, &config, &|_| {}));
    // Bit for bit (NaN figures of refused poses included: their Debug text is equal).
    assert!(
        format!("{:?}", a.poses) == format!("{:?}", b.poses),
        "the map depends on the thread count"
    );
    let rows = per_pose(quick, &model, &sweep);
    if quick {
        let h4_slice = PoseBox::new(vec![-0.05, -0.05, -0.45, 0.0], vec![0.05, 0.05, -0.35, 0.0]);
        let (_, c) = certify(
            include_str!("../../robots/h4.robot"),
            "h4",
            1,
            Some(h4_slice),
        );
        assert!(c.certified_fraction() > 0.5, "{c:?}");
        println!(
            "analysis bench: maps equal on 1 and {} threads, a slice certified (quick mode, nothing timed)",
            all.current_num_threads()
        );
        return;
    }
    let times = time_maps(&model, &sweep, &[one, all]);
    let threads = rayon::current_num_threads();
    let regular = Summary::of(&a).regular_volume;
    println!(
        "\nH4 map, {poses} poses over the declared pose space (median of {RUNS} interleaved runs):"
    );
    println!("{:<40}{:>10}{:>22}", "pool", "seconds", "poses/s per core");
    println!(
        "{:<40}{:>10.3}{:>22.0}",
        "1 thread",
        times[0],
        poses as f64 / times[0]
    );
    println!(
        "{:<40}{:>10.3}{:>22.0}",
        format!("{threads} threads"),
        times[1],
        poses as f64 / times[1] / threads as f64
    );
    println!(
        "\n{:<52}{:>12}{:>10}",
        "one pose (interleaved)", "median ns", "min ns"
    );
    for (name, (median, min)) in &rows {
        println!("{name:<52}{median:>12.1}{min:>10.1}");
    }
    let delta_model = RobotModel::<delta::Robot, 3, 1>::new();
    let delta_sweep = Sweep::new(&delta_model.robot(), &[], &[], 100).expect("declared ranges");
    let delta_regular =
        Summary::of(&sample_map(&delta_model, &delta_sweep, &config, &|_| {})).regular_volume;
    for (name, source, sampled) in [
        ("h4", include_str!("../../robots/h4.robot"), regular),
        (
            "delta",
            include_str!("../../robots/delta.robot"),
            delta_regular,
        ),
    ] {
        let (seconds, c) = certify(source, name, 3, None);
        println!(
            "\ncertified {name} (declared region, default settings, median of 3): {seconds:.2} s, {} boxes, depth {}, certified {:.4} of the region{}",
            c.boxes_evaluated,
            c.depth,
            c.certified_fraction(),
            if sampled.is_finite() {
                format!(
                    ", {:.3} of the sampled regular volume",
                    c.certified_volume / sampled
                )
            } else {
                String::new()
            }
        );
    }
}
