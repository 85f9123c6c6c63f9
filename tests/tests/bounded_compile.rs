//! Issue 16, items 1-3: the compiler survives any input in bounded time, depth and memory.
//! Each reproducer of the issue is generated here and compiled through the entry point of
//! `pkmc check` and the macro (`compile_source`); each must give a diagnostic or a module, in
//! well under the bound, on a thread whose stack is the default of a spawned thread (2 MiB),
//! smaller than the main thread of `pkmc` or of rustc.

use pkm::rng::Rng;
use std::time::{Duration, Instant};

/// Wall-clock bound per reproducer (the test profile, on a shared machine); release `pkmc
/// check` takes at most 60 ms on each.
const BOUND: Duration = Duration::from_secs(5);

/// Stack of the thread each compilation runs on.
const STACK: usize = 2 << 20;

/// Compile `text` as `pkmc check` does, on a thread with a [`STACK`]-byte stack: the rendered
/// diagnostics or `Ok`, and how long it took.
fn compile(text: String) -> (Result<(), String>, Duration) {
    std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(move || {
            let vis: syn::Visibility = syn::parse_quote!(pub);
            let name: syn::Ident = syn::parse_quote!(robot);
            let start = Instant::now();
            let out = pkm_codegen::pipeline::compile_source(&text, "r.robot", &vis, &name, None)
                .map(|_| ());
            (out, start.elapsed())
        })
        .expect("spawn")
        .join()
        .expect("the compiler panicked or overflowed its stack")
}

/// Refused with `message`, within [`BOUND`].
fn refused(what: &str, text: String, message: &str) -> String {
    let (out, took) = compile(text);
    let err = match out {
        Err(e) => e,
        Ok(()) => panic!("{what}: compiled"),
    };
    assert!(err.contains(message), "{what}: no `{message}` in\n{err}");
    assert!(took < BOUND, "{what}: took {took:?}");
    err
}

fn repeat(unit: &str, n: usize) -> String {
    unit.repeat(n)
}

#[test]
fn deep_index_chains_are_refused() {
    for n in [8_000, 10_000] {
        let text = format!("const v = [1, 2, 3]; const zz = v{};", repeat("[1]", n));
        refused("index chain", text, "expression nested too deeply");
    }
}

#[test]
fn nested_chain_blocks_are_refused() {
    refused(
        "nested chains",
        repeat("chain 1 {", 6_000),
        "blocks nested too deeply",
    );
}

#[test]
fn deep_field_power_minus_paren_list_and_call_chains_are_refused() {
    let cases = [
        (
            "field chain",
            format!("const a = ex{};", repeat(".x", 30_000)),
        ),
        (
            "power chain",
            format!("const a = 1{};", repeat("^1", 30_000)),
        ),
        (
            "short power chain",
            format!("const a = 1{};", repeat("^1", 8_000)),
        ),
        (
            "minus chain",
            format!("const a = {}1;", repeat("-", 30_000)),
        ),
        (
            "parentheses",
            format!("const a = {}1{};", repeat("(", 30_000), repeat(")", 30_000)),
        ),
        (
            "lists",
            format!("const a = {}1{};", repeat("[", 30_000), repeat("]", 30_000)),
        ),
        (
            "calls",
            format!(
                "const a = {}1{};",
                repeat("sin(", 30_000),
                repeat(")", 30_000)
            ),
        ),
    ];
    for (what, text) in cases {
        refused(what, text, "expression nested too deeply");
    }
    // A long flat sum is a deep tree too (each term is one level).
    let sum = format!("const a = 1{};", repeat(" + 1", 30_000));
    refused("long sum", sum, "expression too long");
}

/// The model: 3 chains, each closing on `eN` where `e_k = e_{k-1} * e_{k-1} / L[i]`,
/// a DAG of 2N nodes that is a tree of 2^N.
fn doubling_lets(n: usize) -> String {
    let mut s = String::from(
        "robot r;\npose { x: length; y: length; z: length; }\nparam L[3] = 300 mm;\n\
         param ang[3] = [0 deg, 120 deg, 240 deg];\nlet P = [x, y, z];\n\
         chain i in 1..3 {\n    actuator q prismatic;\n    let e0 = L[i];\n",
    );
    for k in 1..=n {
        s += &format!("    let e{k} = e{} * e{} / L[i];\n", k - 1, k - 1);
    }
    s += &format!(
        "    closure distance(P, [cos(ang[i]) * 100 mm, sin(ang[i]) * 100 mm, q]) = e{n};\n    branch max;\n}}\n"
    );
    s
}

#[test]
fn shared_lets_compile_in_time_linear_in_the_dag() {
    for n in [20, 22, 24, 26, 30, 60] {
        let (out, took) = compile(doubling_lets(n));
        assert!(out.is_ok(), "N = {n}: {out:?}");
        assert!(took < BOUND, "N = {n}: took {took:?}");
    }
    // Past the depth limit the IR (lets substituted) is refused, still in time.
    refused(
        "150 doubling lets",
        doubling_lets(150),
        "expression nested too deeply",
    );
}

#[test]
fn the_size_budget_refuses_a_runaway_template() {
    // 64 chains of 6 000 shallow lets each: about 1.5 million distinct IR nodes from 245 KB.
    let mut s = String::from(
        "robot r;\npose { x: length; y: length; z: length; }\nparam L[64] = 300 mm;\n\
         chain i in 1..64 {\n    actuator q prismatic;\n    let e0 = L[i];\n",
    );
    for k in 1..=6_000 {
        s += &format!("    let e{k} = e{} * x / L[i] + e{};\n", k / 2, k / 3);
    }
    s += "    closure distance([x, y, z], [0 mm, 0 mm, q]) = e6000;\n    branch max;\n}\n";
    let err = refused("runaway template", s, "the model is too large");
    assert_eq!(err.matches("the model is too large").count(), 1, "{err}");
}

#[test]
fn many_errors_are_capped_and_rendered_in_linear_time() {
    let cases = [
        ("64 000 braces", repeat("}", 64_000)),
        ("16 000 braces", repeat("}", 16_000)),
        ("64 000 bad statements", repeat("garbage ;\n", 64_000)),
        (
            "16 000 unknown names",
            (0..16_000)
                .map(|k| format!("const k{k} = unknown{k};\n"))
                .collect(),
        ),
    ];
    for (what, text) in cases {
        let err = refused(what, text, "too many errors");
        // 50 diagnostics of at most a 120-character window each, plus the summary.
        assert!(
            err.len() < 40_000,
            "{what}: {} bytes of diagnostics",
            err.len()
        );
        assert!(err.contains("aborting due to 51 previous errors"), "{what}");
    }
}

/// A random model shaped as a DAG: each chain binds `lets` lengths, each built from earlier
/// ones (picked uniformly, so they are shared) through a random construct: products,
/// quotients, sums, unary minus, powers, parentheses, list indexing and field access.
fn random_dag_model(rng: &mut Rng, lets: usize) -> String {
    let mut s = String::from(
        "robot r;\npose { x: length; y: length; z: length; }\nparam L[3] = 300 mm;\n\
         param ang[3] = [0 deg, 120 deg, 240 deg];\nlet P = [x, y, z];\n\
         chain i in 1..3 {\n    actuator q prismatic;\n    let e0 = L[i];\n",
    );
    for k in 1..=lets {
        let mut pick = || format!("e{}", rng.below(k));
        let (a, b, c) = (pick(), pick(), pick());
        let value = match rng.below(8) {
            0 => format!("{a} * {b} / L[i]"),
            1 => format!("({a} + {b}) / 3 + {c} / 3"),
            2 => format!("-(-({a}))"),
            3 => format!("({a} / L[i])^2 * {b}"),
            4 => format!("[{a}, {b}, {c}][{}]", 1 + rng.below(3)),
            5 => format!("[{a}, {b}, {c}].y"),
            6 => format!("sqrt({a} * {b} + 1 mm * 1 mm)"),
            _ => format!("(cos(ang[i]) * {a})^2 / L[i] + sin(ang[i])^2 * {b}"),
        };
        s += &format!("    let e{k} = {value};\n");
    }
    let last = format!("e{lets}");
    s += &format!(
        "    closure distance(P, [cos(ang[i]) * 100 mm, sin(ang[i]) * 100 mm, q]) = 300 mm + 0.001 * {last};\n    branch max;\n}}\n"
    );
    s
}

/// The fastest of three compilations of `text`, and whether it compiled.
fn fastest(text: &str) -> (Duration, bool) {
    let runs = (0..3).map(|_| compile(text.to_string()));
    let (out, took) = runs.min_by_key(|(_, took)| *took).expect("three runs");
    if let Err(e) = &out {
        println!("refused: {}", e.lines().next().unwrap_or_default());
    }
    (took, out.is_ok())
}

#[test]
fn random_dag_models_compile_in_linear_time() {
    let (small, large) = (40, 320);
    let mut rng = Rng::new(0xb0_0d);
    let (mut t_small, mut t_large) = (Duration::ZERO, Duration::ZERO);
    let (mut bytes_small, mut bytes_large) = (0, 0);
    let mut compiled = 0;
    for _ in 0..4 {
        let a = random_dag_model(&mut rng, small);
        let b = random_dag_model(&mut rng, large);
        let (ta, oka) = fastest(&a);
        let (tb, okb) = fastest(&b);
        compiled += usize::from(oka) + usize::from(okb);
        (t_small, t_large) = (t_small + ta, t_large + tb);
        (bytes_small, bytes_large) = (bytes_small + a.len(), bytes_large + b.len());
    }
    let ratio = t_large.as_secs_f64() / t_small.as_secs_f64().max(1e-9);
    let size_ratio = bytes_large as f64 / bytes_small as f64;
    println!(
        "random DAG models: {compiled} of 8 compiled; {bytes_small} B in {t_small:?}, {bytes_large} B in {t_large:?}: \
         {:.1} us/KB small, {:.1} us/KB large, time ratio {ratio:.2} for size ratio {size_ratio:.2}",
        t_small.as_secs_f64() * 1e6 / (bytes_small as f64 / 1024.0),
        t_large.as_secs_f64() * 1e6 / (bytes_large as f64 / 1024.0),
    );
    assert!(
        compiled > 0,
        "no random model compiled: the test exercises nothing"
    );
    // Linear would be the size ratio (about 8); quadratic would be its square (64).
    assert!(
        ratio < 3.0 * size_ratio,
        "time grew {ratio:.1}x for {size_ratio:.1}x the input"
    );
}

/// The 30 KB model that overflowed rustc's stack through `parallel_robot!` (also the model of
/// the trybuild case `ui-tests/ui/deep_index.rs`).
fn deep_index_model() -> String {
    format!(
        "const v = [1, 2, 3]; const zz = v{};\n",
        repeat("[1]", 10_000)
    )
}

#[test]
fn the_ui_case_holds_the_deep_index_model() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../ui-tests/ui/deep_index.robot"
    );
    let file = std::fs::read_to_string(path).expect("ui-tests/ui/deep_index.robot");
    assert!(
        file == deep_index_model(),
        "regenerate {path} from deep_index_model()"
    );
}

#[test]
fn the_macro_gives_a_diagnostic_for_a_deep_model() {
    let model = deep_index_model();
    let out = std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(move || {
            let input: proc_macro2::TokenStream =
                format!("mod r = inline {model:?}").parse().expect("tokens");
            pkm_codegen::expand(input, None).to_string()
        })
        .expect("spawn")
        .join()
        .expect("the macro panicked or overflowed its stack");
    assert!(
        out.contains("compile_error"),
        "{}",
        &out[..out.len().min(400)]
    );
    assert!(
        out.contains("expression nested too deeply"),
        "{}",
        &out[..out.len().min(400)]
    );
}
