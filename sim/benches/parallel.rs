//! The Monte Carlo of the main job on one thread and on every core, side by side.
//!
//! `cargo bench -p pkm-sim --bench parallel` runs, for 1 thread and for all threads (rayon's
//! default: one per core), `monte_carlo` of H4 over 4 error draws on the 625-location Table 2
//! grid: first criterion on both, then a plain harness that alternates the two, 7 repetitions
//! each, and prints the median seconds of each and their ratio. Without `--bench`
//! (`cargo test --benches`) it runs one draw on a part of the grid on each pool and checks
//! that both give the same numbers.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use pkm::robots::h4;
use pkm_sim::errors::ErrorDraw;
use pkm_sim::experiment::{Measurement, MonteCarlo, h4_estimators, monte_carlo, table2_grid};
use pkm_sim::progress::Progress;
use pkm_sim::rng::Rng;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    let mut rng = Rng::new(2002);
    let draws: Vec<ErrorDraw> = (0..if quick { 1 } else { 4 })
        .map(|_| ErrorDraw::sample::<h4::Robot, 4, 1>(&mut rng))
        .collect();
    let grid = table2_grid();
    let grid = if quick { &grid[..50] } else { &grid[..] };
    let (est, _) = h4_estimators();
    let m = Measurement::default();
    let run = || -> MonteCarlo {
        monte_carlo::<h4::Robot, 1>(black_box(&draws), grid, &est, &m, 2002, &Progress::hidden())
    };
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (one, every) = (pool(1), pool(all));
    let (a, b) = (one.install(run), every.install(run));
    assert_eq!(a, b, "1 and {all} threads give different numbers");
    if quick {
        return;
    }
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(10))
        .sample_size(10)
        .configure_from_args();
    c.bench_function("monte_carlo/h4_4_draws/1_thread", |bench| {
        bench.iter(|| one.install(run))
    });
    c.bench_function(&format!("monte_carlo/h4_4_draws/{all}_threads"), |bench| {
        bench.iter(|| every.install(run))
    });
    c.final_summary();
    let (mut t1, mut tn) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        let s = Instant::now();
        black_box(one.install(run));
        t1.push(s.elapsed().as_secs_f64());
        let s = Instant::now();
        black_box(every.install(run));
        tn.push(s.elapsed().as_secs_f64());
    }
    let (m1, mn) = (median(t1), median(tn));
    println!(
        "monte carlo, 4 draws x 3 laws x 625 locations, alternated 7 times: 1 thread {m1:.3} s, {all} threads {mn:.3} s (medians), speed-up {:.2}x",
        m1 / mn
    );
}
