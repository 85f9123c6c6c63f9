//! Golden diagnostics: every `tests/diagnostics/<category>/<mistake>.robot` must fail to compile
//! with exactly the message in the `.stderr` beside it. `BLESS=1 cargo test -p pkm-dsl --test
//! diagnostics` rewrites the `.stderr` files after a deliberate change (review the diff).

use std::path::{Path, PathBuf};

fn cases() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/diagnostics");
    let mut out = Vec::new();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("diagnostics dir")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for d in dirs {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&d)
            .expect("category dir")
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "robot"))
            .collect();
        files.sort();
        out.extend(files);
    }
    out
}

fn display_name(p: &Path) -> String {
    let cat = p
        .parent()
        .and_then(|d| d.file_name())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let file = p
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!("{cat}/{file}")
}

#[test]
fn golden_diagnostics() {
    let bless = std::env::var_os("BLESS").is_some();
    let cases = cases();
    assert!(cases.len() >= 40, "only {} golden cases", cases.len());
    let mut failures = Vec::new();
    for path in &cases {
        let src = std::fs::read_to_string(path).expect("read case");
        let name = display_name(path);
        let rendered = match pkm_dsl::compile(&src) {
            Ok(_) => {
                failures.push(format!("{name}: compiled without error"));
                continue;
            }
            Err(d) => {
                for diag in &d.0 {
                    if diag.hint.is_none() {
                        failures.push(format!("{name}: diagnostic `{}` has no hint", diag.message));
                    }
                }
                d.render(&name, &src)
            }
        };
        assert!(
            rendered.contains(&format!("--> {name}:")),
            "{name}: no location in\n{rendered}"
        );
        assert!(rendered.contains('^'), "{name}: no caret in\n{rendered}");
        let golden = path.with_extension("stderr");
        if bless {
            std::fs::write(&golden, &rendered).expect("write golden");
            continue;
        }
        match std::fs::read_to_string(&golden) {
            Ok(expected) if expected == rendered => {}
            Ok(expected) => failures.push(format!("{name}: expected\n{expected}\ngot\n{rendered}")),
            Err(_) => failures.push(format!(
                "{name}: missing {} (run with BLESS=1)\ngot\n{rendered}",
                golden.display()
            )),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} golden cases failed:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

#[test]
fn several_mistakes_are_all_reported() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/diagnostics/several/three_mistakes.robot");
    let src = std::fs::read_to_string(path).expect("read");
    let d = pkm_dsl::compile(&src).expect_err("broken model");
    assert_eq!(d.0.len(), 3, "{}", d.render("three_mistakes.robot", &src));
}
