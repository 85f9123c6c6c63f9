//! What the criterion benches share: quick mode and criterion's settings.

use std::time::Duration;

use criterion::Criterion;

/// Quick mode (no `--bench`: `cargo test --benches`): every check runs once, nothing is timed.
pub fn quick() -> bool {
    !std::env::args().any(|a| a == "--bench")
}

/// Criterion with the benches' settings: warm-up 0.3 s, measurement 1 s, 20 samples.
pub fn criterion() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
        .configure_from_args()
}
