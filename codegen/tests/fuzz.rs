//! No panic, ever: mutate every `robots/*.robot` file (deletions, swaps, random bytes,
//! truncations, duplicated lines, replaced numbers) and feed each mutant to the whole compiler.
//! `PKM_FUZZ_CASES` sets the number of inputs (default 4000 for CI; the closing note of issue 7
//! quotes a 100 000-input run: `PKM_FUZZ_CASES=100000 cargo test --release -p pkm-codegen --test fuzz`).

use std::panic::{AssertUnwindSafe, catch_unwind};

use pkm_rng::Rng;

const SNIPPETS: [&str; 18] = [
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ";",
    ",",
    "..",
    "^",
    "-",
    "+",
    "1e308",
    "0",
    "q",
    "theta",
    "\u{e9}",
    "tolerance",
];

fn mutate(src: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut v = src.to_vec();
    let rounds = 1 + rng.below(3);
    for _ in 0..rounds {
        let n = v.len();
        match rng.below(7) {
            0 => {
                // Delete a short run.
                let a = rng.below(n);
                let b = (a + 1 + rng.below(12)).min(n);
                v.drain(a..b);
            }
            1 => {
                // Swap two short runs.
                let a = rng.below(n);
                let b = rng.below(n);
                let (lo, hi) = (a.min(b), a.max(b));
                let len = (1 + rng.below(8)).min(hi - lo).min(n - hi);
                if len > 0 {
                    let first: Vec<u8> = v[lo..lo + len].to_vec();
                    let second: Vec<u8> = v[hi..hi + len].to_vec();
                    v.splice(hi..hi + len, first);
                    v.splice(lo..lo + len, second);
                }
            }
            2 => {
                // Random bytes.
                let a = rng.below(n + 1);
                let bytes: Vec<u8> = (0..1 + rng.below(4))
                    .map(|_| rng.next_u64() as u8)
                    .collect();
                v.splice(a..a, bytes);
            }
            3 => {
                let a = rng.below(n + 1);
                v.truncate(a);
            }
            4 => {
                // Duplicate a line.
                let text = v.clone();
                let lines: Vec<&[u8]> = text.split(|&c| c == b'\n').collect();
                let k = rng.below(lines.len());
                let at = rng.below(lines.len());
                let mut out = Vec::new();
                for (i, l) in lines.iter().enumerate() {
                    if i == at {
                        out.extend_from_slice(lines[k]);
                        out.push(b'\n');
                    }
                    out.extend_from_slice(l);
                    out.push(b'\n');
                }
                v = out;
            }
            5 => {
                // Insert a token.
                let a = rng.below(n + 1);
                let s = SNIPPETS[rng.below(SNIPPETS.len())];
                v.splice(a..a, s.bytes());
            }
            _ => {
                // Replace a digit by another character class.
                if let Some(pos) = (0..8)
                    .map(|_| rng.below(n))
                    .find(|&p| v.get(p).is_some_and(u8::is_ascii_digit))
                {
                    v[pos] = b"0-9.e"[rng.below(5)];
                }
            }
        }
    }
    v
}

#[test]
fn mutated_models_never_panic() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots");
    let mut seeds: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("robots/")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "robot"))
        .map(|p| (p.display().to_string(), std::fs::read(&p).expect("read")))
        .collect();
    seeds.sort();
    assert!(!seeds.is_empty());
    let cases: usize = std::env::var("PKM_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4000);
    let vis: syn::Visibility = syn::parse_quote!(pub);
    let name: syn::Ident = syn::parse_quote!(robot);
    let mut rng = Rng::new(0x5eed);
    let (mut compiled, mut rejected, mut panics) = (0usize, 0usize, Vec::new());
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for k in 0..cases {
        let (_, seed) = &seeds[k % seeds.len()];
        let bytes = mutate(seed, &mut rng);
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let result = catch_unwind(AssertUnwindSafe(|| {
            pkm_codegen::expand::compile_source(&text, "fuzz.robot", &vis, &name, None).is_ok()
        }));
        match result {
            Ok(true) => compiled += 1,
            Ok(false) => rejected += 1,
            Err(_) => panics.push(text),
        }
    }
    std::panic::set_hook(hook);
    println!(
        "fuzz: {cases} inputs from {} models: {compiled} compiled, {rejected} rejected with diagnostics, {} panics",
        seeds.len(),
        panics.len()
    );
    assert!(
        panics.is_empty(),
        "{} inputs panicked; first:\n{}",
        panics.len(),
        panics[0]
    );
}
