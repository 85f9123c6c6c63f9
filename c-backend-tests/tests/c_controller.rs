//! `examples/c-controller/`: the H4 redundant controller in plain C against pkm's
//! `RedundantPd` over 1000 periods at 1 kHz. The trace (set-point, its rate, the measured
//! motors and gripper of a simulated H4 whose forearm 1 is 5 mm too long, as
//! `examples/no-std-controller` runs it, in f64) is recorded here and must be the committed
//! `trace.txt` (`BLESS=1` rewrites it); the C program built from `pkmc emit-c`'s H4 replays it
//! and its torques must be the Rust controller's within 1e-12.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use nalgebra::{SVector, Vector4};
use pkm::ParallelRobot;
use pkm::control::{PidGains, RedundantPd};
use pkm::fkm::{FkmConfig, fkm};
use pkm::robots::h4;
use pkm_codegen::emit::c::{self, Options, Scalar};

const PERIODS: usize = 1000;
const DT: f64 = 1e-3;
const INERTIA: f64 = 0.02;

fn trajectory(t: f64) -> (Vector4<f64>, Vector4<f64>) {
    let w = 2.0 * core::f64::consts::PI;
    let (s, co) = ((w * t).sin(), (w * t).cos());
    (
        Vector4::new(0.05 + 0.02 * co, -0.05 + 0.02 * s, -0.40, 0.2 + 0.1 * s),
        Vector4::new(-0.02 * w * s, 0.02 * w * co, 0.0, 0.1 * w * co),
    )
}

/// The trace lines (x_d, xd_dot, q, r) and the Rust controller's torques.
fn record() -> (String, Vec<Vector4<f64>>) {
    type H4 = h4::Robot;
    let nominal = h4::Params::<f64>::nominal();
    let mut real = nominal;
    real.L[0] += 0.005;
    let w = 2.0 * core::f64::consts::PI * 10.0;
    let gains = PidGains::uniform(
        3.0 * INERTIA * w * w,
        INERTIA * w * w * w,
        3.0 * INERTIA * w,
    );
    let mut ctl = RedundantPd::<H4, f64, 4, 1>::new(nominal, gains);
    let (x0, _) = trajectory(0.0);
    let mut q = H4::ikm(&nominal, &x0).expect("reachable");
    let mut q_dot = SVector::<f64, 4>::zeros();
    let mut x = x0;
    let mut trace = String::new();
    let mut torques = Vec::new();
    for k in 0..PERIODS {
        let (x_d, xd_dot) = trajectory(k as f64 * DT);
        x = fkm::<H4, f64, 4, 1>(&real, &q, &x, &FkmConfig::default())
            .expect("tracks")
            .pose;
        let r = H4::rkm(&real, &x, &q);
        let values: Vec<String> = x_d
            .iter()
            .chain(&xd_dot)
            .chain(&q)
            .chain(&r)
            .map(|v| format!("{v:e}"))
            .collect();
        trace.push_str(&values.join(" "));
        trace.push('\n');
        let cmd = ctl
            .step(&x_d, &xd_dot, &q, Some(&r), DT)
            .expect("a sound step");
        torques.push(cmd.torque);
        q_dot += cmd.torque * (DT / INERTIA);
        q += q_dot * DT;
    }
    (trace, torques)
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/c-controller")
}

#[test]
fn the_c_controller_prints_the_rust_torques() {
    let (trace, torques) = record();
    let committed = example().join("trace.txt");
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(&committed, &trace).expect("trace.txt writable");
    }
    assert_eq!(
        std::fs::read_to_string(&committed).ok().as_deref(),
        Some(trace.as_str()),
        "trace.txt is stale: BLESS=1"
    );

    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("c-controller");
    std::fs::create_dir_all(&dir).expect("scratch");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("robots/h4.robot")).expect("model");
    let (model, kin) = pkm_codegen::pipeline::front_end(&text, "h4.robot").expect("compiles");
    let plan = pkm_codegen::pipeline::plan(&model, &kin);
    let options = Options {
        prefix: "h4".into(),
        scalar: Scalar::Double,
        source_name: "h4.robot".into(),
    };
    let files = c::emit(&model, &kin, &plan, &options);
    std::fs::write(dir.join("h4.h"), &files.header).expect("scratch");
    std::fs::write(dir.join("h4.c"), &files.source).expect("scratch");
    let exe = dir.join("controller");
    let built = Command::new("cc")
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
            "-I",
        ])
        .arg(&dir)
        .arg(example().join("controller.c"))
        .arg(dir.join("h4.c"))
        .args(["-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("cc runs");
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    let mut child = Command::new(&exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("the controller runs");
    {
        use std::io::Write as _;
        child
            .stdin
            .take()
            .expect("piped")
            .write_all(trace.as_bytes())
            .expect("reads the trace");
    }
    let out = child.wait_with_output().expect("ends");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let printed = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = printed.lines().collect();
    assert_eq!(lines.len(), PERIODS);
    let mut worst = 0.0f64;
    for (line, rust) in lines.iter().zip(&torques) {
        let c: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().expect("a number"))
            .collect();
        assert_eq!(c.len(), 4);
        let diff = c
            .iter()
            .zip(rust.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        worst = worst.max(diff / rust.amax().max(f64::MIN_POSITIVE));
    }
    println!(
        "C controller against RedundantPd over {PERIODS} periods: worst relative torque difference {worst:e}"
    );
    assert!(worst <= 1e-12, "{worst:e}");
}
