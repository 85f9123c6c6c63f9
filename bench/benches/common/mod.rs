//! What the criterion benches share: quick mode and criterion's settings.

use std::time::Duration;

use criterion::Criterion;

/// Quick mode (no `--bench`: `cargo test --benches`): every check runs once, nothing is timed.
pub fn quick() -> bool {
    !std::env::args().any(|a| a == "--bench")
}

/// Criterion with the benches' settings: warm-up 0.3 s, measurement 1 s, 20 samples.
#[allow(dead_code)] // each bench binary compiles this module and uses one of the two
pub fn criterion() -> Criterion {
    criterion_for(Duration::from_millis(300), Duration::from_secs(1), 20)
}

/// Criterion with a longer warm-up and measurement, for slower functions; the command line
/// (`--bench`, filters, `--save-baseline`) applies as usual.
pub fn criterion_for(warm_up: Duration, measurement: Duration, samples: usize) -> Criterion {
    Criterion::default()
        .warm_up_time(warm_up)
        .measurement_time(measurement)
        .sample_size(samples)
        .configure_from_args()
}
