//! Golden diagnostics of the build-time stages (`pkm_codegen::reference_check`): every
//! `tests/diagnostics/<category>/<mistake>.robot` passes the front end of `pkm-dsl` and must
//! fail in the code generator with exactly the message in the `.stderr` beside it.
//! `BLESS=1 cargo test -p pkm-codegen --test reference_check` rewrites the `.stderr` files
//! after a deliberate change (review the diff).

use std::path::{Path, PathBuf};

fn cases() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/diagnostics");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("diagnostics dir")
        .flatten()
        .filter(|e| e.path().is_dir())
        .flat_map(|d| std::fs::read_dir(d.path()).expect("category dir").flatten())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "robot"))
        .collect();
    out.sort();
    out
}

#[test]
fn golden_build_time_diagnostics() {
    let bless = std::env::var_os("BLESS").is_some();
    let cases = cases();
    assert!(cases.len() >= 6, "only {} golden cases", cases.len());
    let mut failures = Vec::new();
    for path in &cases {
        let src = std::fs::read_to_string(path).expect("read case");
        let name = path
            .strip_prefix(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/diagnostics"))
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        if let Err(d) = pkm_dsl::compile(&src) {
            failures.push(format!(
                "{name}: refused by the front end:\n{}",
                d.render(&name, &src)
            ));
            continue;
        }
        let rendered = match pkm_codegen::pipeline::front_end(&src, &name) {
            Ok(_) => {
                failures.push(format!("{name}: compiled without error"));
                continue;
            }
            Err(rendered) => rendered,
        };
        assert!(
            rendered.contains(&format!("--> {name}:")),
            "{name}: no location in\n{rendered}"
        );
        assert!(
            rendered.contains("= hint:"),
            "{name}: no hint in\n{rendered}"
        );
        let golden = path.with_extension("stderr");
        if bless {
            std::fs::write(&golden, &rendered).expect("write golden");
            continue;
        }
        match std::fs::read_to_string(&golden) {
            Ok(expected) if expected == rendered => {}
            Ok(expected) => failures.push(format!("{name}: expected\n{expected}\ngot\n{rendered}")),
            Err(_) => failures.push(format!(
                "{name}: missing golden (run with BLESS=1)\ngot\n{rendered}"
            )),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
