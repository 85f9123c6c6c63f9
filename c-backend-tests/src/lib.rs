//! The C back end under test: the C of every robot (emitted by `build.rs` with
//! `pkm_codegen::emit::c`, compiled once by the `cc` crate) behind a safe interface,
//! [`ffi::CRobot`], so that `tests/` can compare it with the Rust robots.
//!
//! `ffi` is the only module with `unsafe`: the calls into C, each with buffers of the sizes
//! the emitted prototypes declare.

pub mod ffi;
mod robot_list;
pub use robot_list::ROBOTS;

/// The emitted robots' declarations and their [`ffi::CRobot`] impls (written by `build.rs`).
#[allow(unsafe_code, missing_docs)]
pub mod robots {
    include!(concat!(env!("OUT_DIR"), "/ffi.rs"));
}

/// The workspace root (the model files of [`ROBOTS`] are relative to it).
pub const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// Where `build.rs` wrote the emitted `NAME.h` / `NAME.c` (for the compiler-flag tests).
pub const C_DIR: &str = concat!(env!("OUT_DIR"), "/c");
