//! The emitted files under the C and C++ compilers: for every robot of `robots/` and the
//! custom-robot example, in `double` and `float`,
//! - the emission is deterministic: emitted twice here, identical, and identical to the
//!   files `build.rs` emitted in its own process;
//! - `cc -std=c99 -Wall -Wextra -Wpedantic -Werror -O2` and
//!   `c++ -std=c++17 -Wall -Wextra -Werror` compile them;
//! - the object calls nothing but libm (no heap symbol) and defines no writable data;
//! - a driver calling every function on workspace poses and on NaN, inf, huge and subnormal
//!   inputs runs clean under `-fsanitize=address,undefined`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use c_backend_tests::robots::EMITTED;
use c_backend_tests::{C_DIR, ROBOTS, ROOT};
use pkm_codegen::emit::c::{self, Options, Scalar};
use pkm_tests::Rng;

/// A scratch directory for this test's objects.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).expect("the target directory is writable");
    dir
}

/// Runs `cmd`; panics with its output unless it succeeds silently (`quiet`) or at all.
fn run(cmd: &mut Command, quiet: bool) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{cmd:?} failed:\n{stderr}");
    assert!(!quiet || stderr.is_empty(), "{cmd:?} printed:\n{stderr}");
    stdout
}

fn source(prefix: &str) -> PathBuf {
    Path::new(C_DIR).join(format!("{prefix}.c"))
}

#[test]
fn every_robot_is_emitted_in_both_scalars() {
    assert_eq!(EMITTED.len(), 2 * ROBOTS.len());
}

#[test]
fn emission_is_deterministic() {
    for (name, file) in ROBOTS {
        let text = std::fs::read_to_string(Path::new(ROOT).join(file)).expect("model file");
        for (scalar, suffix) in [(Scalar::Double, "d"), (Scalar::Float, "f")] {
            let prefix = format!("{name}_{suffix}");
            let options = Options {
                prefix: prefix.clone(),
                scalar,
                source_name: Path::new(file)
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            };
            let emit = || {
                let (model, kin) = pkm_codegen::pipeline::front_end(&text, file).expect("compiles");
                let plan = pkm_codegen::pipeline::plan(&model, &kin);
                c::emit(&model, &kin, &plan, &options)
            };
            let (first, second) = (emit(), emit());
            assert_eq!(first, second, "{prefix}: two emissions differ");
            let header = std::fs::read_to_string(Path::new(C_DIR).join(format!("{prefix}.h")));
            let built = std::fs::read_to_string(source(&prefix));
            assert_eq!(
                header.ok().as_ref(),
                Some(&first.header),
                "{prefix}.h differs from build.rs's"
            );
            assert_eq!(
                built.ok().as_ref(),
                Some(&first.source),
                "{prefix}.c differs from build.rs's"
            );
        }
    }
}

/// libm's functions (double and float), the only symbols an object may import.
const LIBM: [&str; 9] = [
    "sqrt", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "fabs",
];

fn allowed_import(symbol: &str) -> bool {
    let base = symbol
        .strip_suffix('f')
        .filter(|b| LIBM.contains(b) || *b == "sincos");
    LIBM.contains(&symbol) || symbol == "sincos" || base.is_some()
}

#[test]
fn strict_c99_and_cxx17_compile_no_heap_no_mutable_globals() {
    let dir = scratch("strict");
    for (prefix, ..) in EMITTED {
        let (c_obj, cxx_obj) = (
            dir.join(format!("{prefix}.o")),
            dir.join(format!("{prefix}.cxx.o")),
        );
        run(
            Command::new("cc")
                .args([
                    "-std=c99",
                    "-Wall",
                    "-Wextra",
                    "-Wpedantic",
                    "-Werror",
                    "-O2",
                    "-c",
                ])
                .arg(source(prefix))
                .arg("-o")
                .arg(&c_obj),
            true,
        );
        run(
            Command::new("c++")
                .args([
                    "-std=c++17",
                    "-Wall",
                    "-Wextra",
                    "-Werror",
                    "-x",
                    "c++",
                    "-c",
                ])
                .arg(source(prefix))
                .arg("-o")
                .arg(&cxx_obj),
            true,
        );
        let imports = run(Command::new("nm").args(["-u"]).arg(&c_obj), false);
        for symbol in imports.split_whitespace().filter(|s| *s != "U") {
            assert!(allowed_import(symbol), "{prefix}: imports `{symbol}`");
        }
        // Writable data (.data, .bss; not .data.rel.ro, the const tables of pointers a
        // position-independent object relocates once at load): mutable global state.
        let symbols = run(
            Command::new("nm")
                .args(["-f", "sysv", "--defined-only"])
                .arg(&c_obj),
            false,
        );
        for line in symbols.lines() {
            let fields: Vec<&str> = line.split('|').map(str::trim).collect();
            if let [symbol, _, _, _, _, _, section] = fields.as_slice() {
                let writable = *section == ".data"
                    || *section == ".bss"
                    || section.starts_with(".data.") && !section.starts_with(".data.rel.ro")
                    || section.starts_with(".bss.");
                assert!(
                    !writable,
                    "{prefix}: writable symbol `{symbol}` in {section}"
                );
            }
        }
    }
}

/// Workspace poses of `robot`, then each of its slots NaN, inf, huge and subnormal.
fn inputs(robot: &str, n: usize) -> String {
    let mut rng = Rng::new(0x5a7);
    let mut lines = Vec::new();
    for _ in 0..40 {
        let x: Vec<f64> = match robot {
            "h4" | "h4_rich" => (pkm_tests::registry::H4.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            "delta" => (pkm_tests::registry::DELTA.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            "linear_delta" => (pkm_tests::registry::LINEAR_DELTA.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            "gough_stewart" => (pkm_tests::registry::GOUGH_STEWART.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            "helical_delta" => (pkm_tests::registry::HELICAL_DELTA.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            "elbow_3rrr" => (pkm_tests::registry::ELBOW_3RRR.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            "tricept" => (pkm_tests::registry::TRICEPT.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            "three_prs" => (pkm_tests::registry::THREE_PRS.sample)(&mut rng)
                .as_slice()
                .to_vec(),
            _ => vec![rng.uniform(-0.05, 0.05), rng.uniform(0.12, 0.2)],
        };
        assert_eq!(x.len(), n);
        lines.push(x.clone());
        for k in 0..n {
            for v in [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                1e300,
                -1e300,
                1e-310,
                0.0,
            ] {
                let mut y = x.clone();
                y[k] = v;
                lines.push(y);
            }
        }
    }
    lines
        .iter()
        .map(|l| {
            l.iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect()
}

#[test]
fn every_function_runs_clean_under_address_and_undefined_sanitizers() {
    let dir = scratch("sanitized");
    let driver = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/driver.c");
    for (prefix, robot, n, r, slots, dynamics) in EMITTED {
        let exe = dir.join(prefix);
        run(
            Command::new("cc")
                .args([
                    "-std=c99",
                    // -O0: the sanitizers check every access at any level, and gcc takes
                    // 8x longer at -O1 on these files (12 s against 1.5 s for h4_d.c).
                    "-O0",
                    "-g",
                    "-fsanitize=address,undefined",
                    "-fno-sanitize-recover=all",
                ])
                .arg(format!("-DHEADER=\"{prefix}.h\""))
                .arg(format!("-DPREFIX={prefix}"))
                .arg(format!("-DN_={n}"))
                .arg(format!("-DR_={r}"))
                .arg(format!("-DS_={slots}"))
                .arg(format!("-DDYN_={}", u8::from(dynamics)))
                .arg("-I")
                .arg(C_DIR)
                .arg(&driver)
                .arg(source(prefix))
                .arg("-lm")
                .arg("-o")
                .arg(&exe),
            true,
        );
        let input = inputs(robot, n);
        let mut child = Command::new(&exe)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the driver runs");
        {
            use std::io::Write as _;
            let mut stdin = child.stdin.take().expect("piped");
            stdin
                .write_all(input.as_bytes())
                .expect("the driver reads its input");
        }
        let out = child.wait_with_output().expect("the driver ends");
        let (stdout, stderr) = (
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
        );
        assert!(
            out.status.success() && stderr.is_empty(),
            "{prefix}: {stderr}"
        );
        let poses = input.lines().count();
        assert!(
            stdout.ends_with(&format!("{poses} poses\n")),
            "{prefix}: {stdout}"
        );
        // The inputs reach both the successes and the refusals.
        assert!(
            stdout.lines().any(|l| l.ends_with(" OK")),
            "{prefix}: no pose succeeded"
        );
        assert!(
            stdout.lines().any(|l| l.ends_with(" NON_FINITE")),
            "{prefix}: no non-finite refusal"
        );
        println!("{prefix}: {poses} poses clean");
    }
}
