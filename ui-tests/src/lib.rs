//! End-to-end tests of `pkm::parallel_robot!` through rustc: see `tests/ui.rs`.
