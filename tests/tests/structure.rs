//! Size and layering limits of every crate of the workspace: no file over 800 lines, no function
//! over 150 lines, and no cycle in the `use` graph among modules with the same parent; and
//! `generated/` (the crate `pkm`) holds only what instantiates the robots.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 800;
const MAX_FN_LINES: usize = 150;

/// One crate of the workspace, and what the scanner must find in it (so a broken scanner cannot
/// pass).
struct Crate {
    /// Its folder in the workspace.
    folder: &'static str,
    /// Its target folders (`benches`, `tests`, `examples`) besides `src/`: every top-level file
    /// there is the root of a module tree of its own.
    targets: &'static [&'static str],
    /// A reference between two sibling modules of `src/`; `None` where there are none (a single
    /// module, or modules that only the root refers to).
    known: Option<(&'static str, &'static str)>,
    /// Fewer functions than this in all its files means the scanner is broken.
    min_functions: usize,
}

const fn krate(
    folder: &'static str,
    targets: &'static [&'static str],
    known: Option<(&'static str, &'static str)>,
    min_functions: usize,
) -> Crate {
    Crate {
        folder,
        targets,
        known,
        min_functions,
    }
}

/// Every crate of the workspace.
const CRATES: [Crate; 11] = [
    krate("model-dsl", &[], Some(("validate", "ir")), 100),
    krate("codegen", &[], Some(("pipeline", "passes")), 100),
    krate("codegen/macros", &[], None, 1),
    krate("runtime", &[], Some(("control", "linalg")), 100),
    krate("rng", &[], None, 5),
    krate(
        "sim",
        &["benches", "tests"],
        Some(("tracking", "scenario")),
        100,
    ),
    krate("cli", &["tests"], Some(("calibrate", "eval")), 50),
    krate("bench", &["benches", "examples"], None, 25),
    krate("tests", &["tests"], None, 100),
    krate("examples/custom-robot", &["tests"], None, 5),
    krate("examples/no-std-controller", &["tests"], None, 4),
];

/// A module tree: the root's text under `""`, every other module's under its path
/// (`lower::scope`).
type Tree = BTreeMap<String, String>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read source dir").flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The `.rs` files under `dir` keyed by module path relative to it (`lib.rs` and `mod.rs` name
/// their folder's module).
fn modules_under(dir: &Path) -> Tree {
    let mut files = Vec::new();
    rust_files(dir, &mut files);
    let mut out = Tree::new();
    for path in files {
        let rel = path
            .strip_prefix(dir)
            .expect("under dir")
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

fn workspace_path(folder: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(folder)
}

/// The module trees of a crate, each with a name for messages: `src/`'s first (where `main.rs`
/// is the module `main`), then one per target file, whose tree also holds the subfolders of its
/// target folder (`common/mod.rs` as `common`).
fn trees(c: &Crate) -> Vec<(String, Tree)> {
    let root = workspace_path(c.folder);
    let mut out = vec![(
        format!("{}/src", c.folder),
        modules_under(&root.join("src")),
    )];
    for folder in c.targets {
        let all = modules_under(&root.join(folder));
        let (targets, shared): (Tree, Tree) = all.into_iter().partition(|(m, _)| {
            !m.contains("::") && root.join(folder).join(format!("{m}.rs")).is_file()
        });
        for (target, text) in targets {
            let mut tree = shared.clone();
            tree.insert(String::new(), text);
            out.push((format!("{}/{folder}/{target}.rs", c.folder), tree));
        }
    }
    out
}

/// Every `.rs` file of a crate (`src/` and its target folders), by path in the workspace.
fn files(c: &Crate) -> BTreeMap<String, String> {
    let root = workspace_path(c.folder);
    let mut paths = Vec::new();
    for folder in std::iter::once(&"src").chain(c.targets) {
        rust_files(&root.join(folder), &mut paths);
    }
    paths
        .into_iter()
        .map(|p| {
            let name = format!(
                "{}/{}",
                c.folder,
                p.strip_prefix(&root).expect("under crate").display()
            );
            (name, std::fs::read_to_string(&p).expect("read source"))
        })
        .collect()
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
            // A declaration without a body; a `;` inside the signature (`[f64; N],`) is not one.
            if !opened && l.trim_end().ends_with(';') && !l.contains('{') {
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
fn the_scanner_measures_signatures_over_several_lines() {
    let text = "trait T {\n    fn f(&self)\n        -> u8;\n}\nfn g(\n    a: [f64; 3],\n) {\n    \"}\";\n}\n";
    assert_eq!(functions(text), [("g".to_string(), 5, 5)]);
}

/// Fails listing every violation, one a line.
fn assert_none(violations: &[String]) {
    assert!(violations.is_empty(), "\n{}", violations.join("\n"));
}

#[test]
fn no_file_is_too_long() {
    let mut long = Vec::new();
    for c in &CRATES {
        for (file, text) in files(c) {
            let n = text.lines().count();
            if n > MAX_FILE_LINES {
                long.push(format!("`{file}` has {n} lines"));
            }
        }
    }
    assert_none(&long);
}

#[test]
fn no_function_is_too_long() {
    let mut long = Vec::new();
    for c in &CRATES {
        let mut seen = 0;
        for (file, text) in files(c) {
            for (name, line, n) in functions(&text) {
                seen += 1;
                if n > MAX_FN_LINES {
                    long.push(format!("`{file}`: `{name}` (line {line}) has {n} lines"));
                }
            }
        }
        assert!(
            seen >= c.min_functions,
            "{}: only {seen} functions found: the scanner is broken",
            c.folder
        );
    }
    assert_none(&long);
}

/// Modules each module refers to by `crate::`, `super::`, `self::` or child-module paths.
fn references(modules: &Tree) -> BTreeSet<(String, String)> {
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
    let mut cycles = Vec::new();
    for c in &CRATES {
        let trees = trees(c);
        if let Some((from, to)) = c.known {
            let (name, src) = &trees[0];
            assert!(
                sibling_graph(src).get(from).is_some_and(|t| t.contains(to)),
                "{name}: the scanner found no `{from} -> {to}` reference: it is broken"
            );
        }
        for (name, tree) in &trees {
            let found = cycles_in(&sibling_graph(tree));
            cycles.extend(found.into_iter().map(|cycle| format!("{name}: {cycle}")));
        }
    }
    assert_none(&cycles);
}

/// The references between sibling modules; a reference into a sibling's descendant counts as
/// one to the sibling.
fn sibling_graph(modules: &Tree) -> BTreeMap<String, BTreeSet<String>> {
    let parent = |m: &str| {
        m.rsplit_once("::")
            .map_or(String::new(), |(p, _)| p.to_string())
    };
    let prefix = |m: &str, depth: usize| m.split("::").take(depth).collect::<Vec<_>>().join("::");
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (a, b) in references(modules) {
        for depth in 1..=a.split("::").count().min(b.split("::").count()) {
            let (pa, pb) = (prefix(&a, depth), prefix(&b, depth));
            if pa != pb && !pa.is_empty() && !pb.is_empty() && parent(&pa) == parent(&pb) {
                graph.entry(pa).or_default().insert(pb);
                break;
            }
        }
    }
    graph
}

/// Every cycle of `graph`, as `a -> b -> a`.
fn cycles_in(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    // Depth-first search; a node on the current path reached again closes a cycle.
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
        cycles: &mut Vec<String>,
    ) {
        if let Some(k) = path.iter().position(|p| p == node) {
            cycles.push(format!("{} -> {node}", path[k..].join(" -> ")));
            return;
        }
        if !done.insert(node.to_string()) {
            return;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            visit(next, graph, path, done, cycles);
        }
        path.pop();
    }
    let (mut done, mut cycles) = (BTreeSet::new(), Vec::new());
    for node in graph.keys() {
        visit(node, graph, &mut Vec::new(), &mut done, &mut cycles);
    }
    cycles
}

/// `generated/src` is the crate root (re-exports) and the robots' instantiation, nothing
/// hand-written beside them: the runtime is `runtime/`.
#[test]
fn generated_holds_only_the_robots() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/src");
    let mut files: Vec<String> = std::fs::read_dir(&src)
        .expect("read generated/src")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["lib.rs", "robots.rs"]);
    let lines: usize = files
        .iter()
        .map(|f| {
            std::fs::read_to_string(src.join(f))
                .expect("read source")
                .lines()
                .count()
        })
        .sum();
    assert!(lines <= 300, "generated/src has {lines} lines");
}
