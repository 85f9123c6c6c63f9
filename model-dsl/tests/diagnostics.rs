//! Golden diagnostics: every `tests/diagnostics/<category>/<mistake>.robot` must fail to compile
//! with exactly the message in the `.stderr` beside it. `BLESS=1 cargo test -p pkm-dsl --test
//! diagnostics` rewrites the `.stderr` files after a deliberate change (review the diff).

use pkm_dsl::golden::{self, display_name};
use std::path::Path;

fn cases() -> Vec<std::path::PathBuf> {
    golden::cases(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/diagnostics"))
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
        if let Err(f) = golden::compare(path, &rendered, bless) {
            failures.push(f);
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
