//! Size and layering limits of the compiler and runtime crates (model-dsl, codegen, runtime):
//! no file over 800 lines, no function over 150 lines, and no cycle in the `use` graph among
//! modules with the same parent.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 800;
const MAX_FN_LINES: usize = 150;

/// The crates checked, as folders of the workspace, with one reference the scanner must find in
/// each (so a broken scanner cannot pass).
const CRATES: [(&str, (&str, &str)); 3] = [
    ("model-dsl", ("validate", "ir")),
    ("codegen", ("pipeline", "plan")),
    ("runtime", ("control", "linalg")),
];

/// Every `.rs` file under `<crate>/src/`, keyed by module path (`""` for the crate root,
/// `lower::scope`).
fn modules(krate: &str) -> BTreeMap<String, String> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("read src dir").flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(krate)
        .join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    let mut out = BTreeMap::new();
    for path in files {
        let rel = path
            .strip_prefix(&src)
            .expect("under src")
            .with_extension("");
        let mut parts: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if matches!(parts.last().map(String::as_str), Some("lib" | "mod")) {
            parts.pop();
        }
        let text = std::fs::read_to_string(&path).expect("read source");
        out.insert(parts.join("::"), text);
    }
    out
}

/// The source without string and char literals and `//` comments (newlines kept), so braces
/// and paths in them do not count.
fn code_of(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < chars.len() {
        match chars[i] {
            '"' => {
                i += 1;
                while i < chars.len() && chars[i] != '"' {
                    if chars[i] == '\\' {
                        i += 1;
                    }
                    if chars.get(i) == Some(&'\n') {
                        out.push('\n');
                    }
                    i += 1;
                }
                out.push_str("\"\"");
            }
            '\'' if chars.get(i + 1) == Some(&'\\') => {
                // The quote, the backslash and the escaped character, then any `{..}` of `\u`.
                i += 3;
                while i < chars.len() && chars[i] != '\'' {
                    i += 1;
                }
            }
            '\'' if chars.get(i + 2) == Some(&'\'') => i += 2,
            '/' if chars.get(i + 1) == Some(&'/') => {
                while i + 1 < chars.len() && chars[i + 1] != '\n' {
                    i += 1;
                }
            }
            c => out.push(c),
        }
        i += 1;
    }
    out
}

/// (name, first line, length in lines) of every function with a body.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let code = code_of(text);
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(k) = words.iter().position(|w| *w == "fn") else {
            continue;
        };
        if !words[..k]
            .iter()
            .all(|w| w.starts_with("pub") || *w == "const")
        {
            continue;
        }
        let name: String = words.get(k + 1).map_or(String::new(), |w| {
            w.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        });
        let mut depth = 0i64;
        let mut opened = false;
        for (end, l) in lines.iter().enumerate().skip(start) {
            if !opened && l.contains(';') && !l.contains('{') {
                break;
            }
            depth += l.matches('{').count() as i64 - l.matches('}').count() as i64;
            opened |= l.contains('{');
            if opened && depth <= 0 {
                out.push((name.clone(), start + 1, end - start + 1));
                break;
            }
        }
    }
    out
}

#[test]
fn no_file_is_too_long() {
    for (krate, _) in CRATES {
        for (module, text) in modules(krate) {
            let n = text.lines().count();
            assert!(
                n <= MAX_FILE_LINES,
                "{krate}: module `{module}` has {n} lines"
            );
        }
    }
}

#[test]
fn no_function_is_too_long() {
    for (krate, _) in CRATES {
        let mut seen = 0;
        for (module, text) in modules(krate) {
            for (name, line, n) in functions(&text) {
                seen += 1;
                assert!(
                    n <= MAX_FN_LINES,
                    "{krate}: `{module}::{name}` (line {line}) has {n} lines"
                );
            }
        }
        assert!(
            seen > 100,
            "{krate}: only {seen} functions found: the scanner is broken"
        );
    }
}

/// Modules each module refers to by `crate::`, `super::`, `self::` or child-module paths.
fn references(modules: &BTreeMap<String, String>) -> BTreeSet<(String, String)> {
    let resolve = |parts: &[&str]| -> Option<String> {
        (1..=parts.len())
            .rev()
            .map(|k| parts[..k].join("::"))
            .find(|m| modules.contains_key(m))
    };
    let mut edges = BTreeSet::new();
    for (module, text) in modules {
        let here: Vec<&str> = module.split("::").filter(|s| !s.is_empty()).collect();
        let code = code_of(text);
        let children: Vec<&str> = code
            .lines()
            .filter_map(|l| l.trim().strip_prefix("mod ")?.strip_suffix(';'))
            .collect();
        for word in code.split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')) {
            let parts: Vec<&str> = word.split("::").filter(|s| !s.is_empty()).collect();
            let target = match parts.first() {
                Some(&"crate") => resolve(&parts[1..]),
                Some(&"super") => {
                    resolve(&[&here[..here.len().saturating_sub(1)], &parts[1..]].concat())
                }
                Some(&"self") => resolve(&[&here[..], &parts[1..]].concat()),
                Some(first) if parts.len() > 1 && children.contains(first) => {
                    resolve(&[&here[..], &parts[..]].concat())
                }
                _ => None,
            };
            if let Some(t) = target.filter(|t| t != module) {
                edges.insert((module.clone(), t));
            }
        }
    }
    edges
}

#[test]
fn no_import_cycle_between_sibling_modules() {
    for (krate, known) in CRATES {
        no_cycle_in(krate, known);
    }
}

fn no_cycle_in(krate: &str, (from, to): (&str, &str)) {
    let modules = modules(krate);
    let parent = |m: &str| {
        m.rsplit_once("::")
            .map_or(String::new(), |(p, _)| p.to_string())
    };
    let prefix = |m: &str, depth: usize| m.split("::").take(depth).collect::<Vec<_>>().join("::");
    // A reference into a sibling's descendant counts as one to the sibling.
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (a, b) in references(&modules) {
        for depth in 1..=a.split("::").count().min(b.split("::").count()) {
            let (pa, pb) = (prefix(&a, depth), prefix(&b, depth));
            if pa != pb && !pa.is_empty() && !pb.is_empty() && parent(&pa) == parent(&pb) {
                graph.entry(pa).or_default().insert(pb);
                break;
            }
        }
    }
    assert!(
        graph.get(from).is_some_and(|t| t.contains(to)),
        "{krate}: the scanner found no `{from} -> {to}` reference: it is broken"
    );
    // Depth-first search; a node on the current path reached again closes a cycle.
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) {
        if let Some(k) = path.iter().position(|p| p == node) {
            panic!("import cycle: {} -> {node}", path[k..].join(" -> "));
        }
        if !done.insert(node.to_string()) {
            return;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            visit(next, graph, path, done);
        }
        path.pop();
    }
    let mut done = BTreeSet::new();
    for node in graph.keys() {
        visit(node, &graph, &mut Vec::new(), &mut done);
    }
}
