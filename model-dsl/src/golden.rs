//! Golden files of rendered diagnostics, for the test harnesses of `pkm-dsl` (front-end
//! mistakes) and `pkm-codegen` (build-time mistakes): each case
//! `<root>/<category>/<mistake>.robot` must render exactly the `.stderr` file beside it, and
//! blessing (`BLESS=1`) rewrites that file instead.

use std::path::{Path, PathBuf};

/// Every `<category>/<mistake>.robot` below `root`, sorted (unreadable folders are skipped:
/// the harness then finds fewer cases than it expects).
pub fn cases(root: &Path) -> Vec<PathBuf> {
    let entries = |dir: &Path| -> Vec<PathBuf> {
        std::fs::read_dir(dir)
            .map(|r| r.flatten().map(|e| e.path()).collect())
            .unwrap_or_default()
    };
    let mut out: Vec<PathBuf> = entries(root)
        .into_iter()
        .filter(|p| p.is_dir())
        .flat_map(|d| entries(&d))
        .filter(|p| p.extension().is_some_and(|e| e == "robot"))
        .collect();
    out.sort();
    out
}

/// `category/mistake.robot`: the name a case's diagnostics are rendered against.
pub fn display_name(case: &Path) -> String {
    let name = |p: Option<&Path>| {
        p.and_then(Path::file_name)
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    format!("{}/{}", name(case.parent()), name(Some(case)))
}

/// Compare `rendered` with the case's `.stderr`, or write it there when `bless` is set.
///
/// # Errors
/// What differs (expected and rendered text), or why the file could not be read or written.
pub fn compare(case: &Path, rendered: &str, bless: bool) -> Result<(), String> {
    let golden = case.with_extension("stderr");
    let name = display_name(case);
    if bless {
        return std::fs::write(&golden, rendered)
            .map_err(|e| format!("{name}: cannot write {}: {e}", golden.display()));
    }
    match std::fs::read_to_string(&golden) {
        Ok(expected) if expected == rendered => Ok(()),
        Ok(expected) => Err(format!("{name}: expected\n{expected}\ngot\n{rendered}")),
        Err(_) => Err(format!(
            "{name}: missing {} (run with BLESS=1)\ngot\n{rendered}",
            golden.display()
        )),
    }
}
