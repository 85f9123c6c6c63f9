//! `pkm` re-exports every public name of `pkm-runtime`'s root by name (a glob would copy the
//! documentation of nalgebra into pkm's): a module or item added to the runtime without its
//! line in `generated/src/lib.rs` fails here, not in a user's build.

use std::collections::BTreeSet;
use std::path::Path;

fn source(path: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path);
    let text = std::fs::read_to_string(&path).expect("read crate root");
    // Comments may hold `pub use` in prose; no statement of a crate root is on a `//` line.
    text.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The names a crate root makes public with `pub use PATH;` whose path starts with `from`:
/// the last segment, or the `as` alias; with an empty `from`, every path and `pub mod NAME;`.
fn public_names(code: &str, from: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for statement in code.split(';') {
        if let Some(i) = statement.find("pub mod ").filter(|_| from.is_empty()) {
            names.insert(statement[i + "pub mod ".len()..].trim().to_string());
        }
        let Some(i) = statement.find("pub use ") else {
            continue;
        };
        let path = statement[i + "pub use ".len()..].trim();
        let Some(rest) = path.strip_prefix(from) else {
            continue;
        };
        let list = match rest.split_once('{') {
            Some((_, list)) => list.trim_end().trim_end_matches('}'),
            None => rest,
        };
        for entry in list.split(',').map(str::trim).filter(|e| !e.is_empty()) {
            let name = match entry.split_once(" as ") {
                Some((_, alias)) => alias,
                None => entry.rsplit("::").next().unwrap_or(entry),
            };
            names.insert(name.trim().to_string());
        }
    }
    names
}

#[test]
fn pkm_reexports_every_public_name_of_the_runtime_root() {
    let runtime = public_names(&source("runtime/src/lib.rs"), "");
    let pkm = public_names(&source("generated/src/lib.rs"), "pkm_runtime::");
    // Names the parser must find, so a broken parser cannot pass.
    for known in [
        "__private",
        "calibration",
        "fkm",
        "nalgebra",
        "rng",
        "ParallelRobot",
    ] {
        assert!(
            runtime.contains(known),
            "`{known}` not found in runtime/src/lib.rs"
        );
    }
    let missing: Vec<_> = runtime.difference(&pkm).collect();
    assert!(
        missing.is_empty(),
        "generated/src/lib.rs does not re-export {missing:?} of pkm-runtime"
    );
}
