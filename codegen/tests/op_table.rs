//! Every operation is declared once: no operation variant (`Op::Sin`, ...) is named in more than
//! four source files of the two compiler crates (the table `pkm_dsl::op`, the code generator's
//! rules `graph/op_rules.rs`, and where a rule really is about one operation: the IKM's shape
//! recognition, the fuse rewrite of `sin q` and `cos q`, a built-in function's lowering).

use pkm_dsl::op::Op;
use std::path::{Path, PathBuf};

const MAX_FILES: usize = 4;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read source dir").flatten() {
        let path = entry.path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The text without `//` comments (doc comments may mention any operation).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `Op::Atan2` for `atan2`.
fn variant(op: Op) -> String {
    let name = op.name();
    let mut chars = name.chars();
    chars.next().map_or(String::new(), |c| {
        format!("Op::{}{}", c.to_ascii_uppercase(), chars.as_str())
    })
}

/// Whether `code` names `word` as a whole path: not `Op::Atan` inside `Op::Atan2`, nor the
/// syntax tree's operators (`BinOp::Add`, a different enum that also has `Pow`).
fn names(code: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    code.match_indices(word).any(|(i, _)| {
        !code[..i].chars().next_back().is_some_and(ident)
            && !code[i + word.len()..].chars().next().is_some_and(ident)
    })
}

#[test]
fn no_operation_variant_is_named_in_more_than_four_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for krate in ["model-dsl/src", "codegen/src"] {
        sources(&root.join(krate), &mut files);
    }
    let texts: Vec<(String, String)> = files
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).expect("read source");
            let rel = p.strip_prefix(&root).unwrap_or(p).display().to_string();
            (rel, code(&text))
        })
        .collect();
    let mut report = Vec::new();
    for op in Op::ALL {
        let word = variant(op);
        let named: Vec<&str> = texts
            .iter()
            .filter(|(_, code)| names(code, &word))
            .map(|(path, _)| path.as_str())
            .collect();
        assert!(
            named.iter().any(|p| p.ends_with("op.rs")),
            "{word} not found in the operation table: the scan is broken"
        );
        println!("{word}: {} files: {}", named.len(), named.join(", "));
        if named.len() > MAX_FILES {
            report.push(format!("{word} is named in {}", named.join(", ")));
        }
    }
    assert!(report.is_empty(), "{}", report.join("\n"));
}
