//! Shared helpers of the pkmc tests.
#![allow(dead_code)]

/// Runs the `pkmc` binary of this build with `args`.
pub fn pkmc(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_pkmc"))
        .args(args)
        .output()
        .expect("pkmc runs")
}

/// An empty scratch directory path `name` in the target's temporary folder (removed if left
/// by an earlier run; not created).
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A process's output as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).expect("UTF-8")
}

/// A path relative to the repository root.
pub fn repo(path: &str) -> String {
    format!("{}/../{path}", env!("CARGO_MANIFEST_DIR"))
}

/// The repository's model file `robots/NAME.robot`.
pub fn robot_path(name: &str) -> String {
    repo(&format!("robots/{name}.robot"))
}

/// The text of `robots/NAME.robot`.
pub fn robot_source(name: &str) -> String {
    std::fs::read_to_string(robot_path(name)).expect("model file readable")
}

/// The workspace's seeded generator; not every test binary draws numbers.
#[allow(unused_imports)]
pub use pkm::rng::Rng;

/// A point uniform in the box `bounds` (`(lo, hi)` per coordinate), drawn in coordinate order.
pub fn uniform_in<const N: usize>(rng: &mut Rng, bounds: [(f64, f64); N]) -> [f64; N] {
    bounds.map(|(lo, hi)| rng.uniform(lo, hi))
}

/// `|a - b| <= tol * max(1, |b|)` for every entry; panics with the worst entry otherwise.
pub fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * y.abs().max(1.0),
            "{what}[{i}]: {x} vs {y} (difference {:e})",
            (x - y).abs()
        );
    }
}
