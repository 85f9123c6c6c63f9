//! Compiles the CasADi peer of the H4 control step (`bench/casadi/generated/h4_step.c`,
//! written by `bench/casadi/gen_h4_step.py`, git-ignored) with the system C compiler when it
//! is present, and sets `cfg(casadi_peer)` for `benches/control_step.rs`. Without the file the
//! bench runs without the peer. `-O3`, plus `-march=native` when `PKM_CASADI_NATIVE=1`.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(casadi_peer)");
    println!("cargo::rerun-if-changed=casadi/generated/h4_step.c");
    println!("cargo::rerun-if-env-changed=PKM_CASADI_NATIVE");
    let source = std::path::Path::new("casadi/generated/h4_step.c");
    if !source.exists() {
        return;
    }
    let mut build = cc::Build::new();
    build.file(source).opt_level(3).warnings(false);
    if std::env::var("PKM_CASADI_NATIVE").is_ok_and(|v| v == "1") {
        build.flag("-march=native");
    }
    build.compile("casadi_h4_step");
    println!("cargo::rustc-cfg=casadi_peer");
}
