//! The thread pool the experiments run on (rayon).
//!
//! Every parallel loop of the simulation collects its results in input order, and every random
//! number is drawn either from a per-item seed or sequentially after the parallel part, so a
//! run gives the same numbers whatever the number of threads (`sim/tests/parallel.rs`).

/// The thread pool could not be started.
#[derive(Debug, thiserror::Error)]
#[error("cannot start {threads} threads: {source}")]
pub struct PoolError {
    /// The threads asked for.
    pub threads: usize,
    /// Rayon's error.
    pub source: rayon::ThreadPoolBuildError,
}

/// Runs `f` on a pool of `threads` threads, or on rayon's global pool (one thread per core, or
/// `RAYON_NUM_THREADS`) when `threads` is `None`.
///
/// # Errors
/// [`PoolError`] when the pool cannot be started.
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, PoolError> {
    match threads {
        None => Ok(f()),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|source| PoolError { threads: n, source }),
    }
}
