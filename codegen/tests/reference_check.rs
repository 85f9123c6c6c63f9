//! Golden diagnostics of the build-time stages (`pkm_codegen::passes::reference_check`): every
//! `tests/diagnostics/<category>/<mistake>.robot` passes the front end of `pkm-dsl` and must
//! fail in the code generator with exactly the message in the `.stderr` beside it.
//! `BLESS=1 cargo test -p pkm-codegen --test reference_check` rewrites the `.stderr` files
//! after a deliberate change (review the diff).

use pkm_dsl::golden::{self, display_name};
use std::path::Path;

#[test]
fn golden_build_time_diagnostics() {
    let bless = std::env::var_os("BLESS").is_some();
    let cases = golden::cases(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/diagnostics"));
    assert!(cases.len() >= 6, "only {} golden cases", cases.len());
    let mut failures = Vec::new();
    for path in &cases {
        let src = std::fs::read_to_string(path).expect("read case");
        let name = display_name(path);
        if let Err(d) = pkm_dsl::compile(&src) {
            failures.push(format!(
                "{name}: refused by the front end:\n{}",
                d.render(&name, &src)
            ));
            continue;
        }
        let Err(rendered) = pkm_codegen::pipeline::front_end(&src, &name) else {
            failures.push(format!("{name}: compiled without error"));
            continue;
        };
        assert!(
            rendered.contains(&format!("--> {name}:")) && rendered.contains("= hint:"),
            "{name}: no location or no hint in\n{rendered}"
        );
        if let Err(f) = golden::compare(path, &rendered, bless) {
            failures.push(f);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
