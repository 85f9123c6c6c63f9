//! `examples/linuxcnc-kins/`: the LinuxCNC kinematics modules of the Gough-Stewart platform and
//! the Delta, compiled against LinuxCNC's real headers (Debian's `linuxcnc-uspace-dev`, fetched
//! by the example's `fetch-headers.sh`: `apt-get download` + `dpkg -x`, so it needs the
//! package archive) and driven as the motion controller does: every period
//! `kinematicsInverse`, then `kinematicsForward` from the previous pose, along a 10 000-period
//! path through the workspace, in LinuxCNC's units (mm, degrees). The joints and the forward
//! pose must be pkm's (IKM, FKM from the same start) within 1e-12.
//!
//! Ignored by default (the fetch needs the network):
//! `cargo test -p c-backend-tests --test linuxcnc -- --ignored`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use nalgebra::SVector;
use pkm::ParallelRobot;
use pkm::fkm::{FkmConfig, fkm};
use pkm_codegen::emit::c::{self, Options, Scalar};
use pkm_tests::Rng;

const PERIODS: usize = 10_000;
const MM_PER_M: f64 = 1000.0;
const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/linuxcnc-kins")
}

/// The include directory of the fetched headers.
fn headers() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("linuxcnc");
    let out = Command::new(example().join("fetch-headers.sh"))
        .arg(&dir)
        .output()
        .expect("fetch-headers.sh runs");
    assert!(
        out.status.success(),
        "fetching the headers failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
}

/// Builds the motion-controller driver on the module of `robot`.
fn build(robot: &str, define: &str, axes: usize) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("linuxcnc-{robot}"));
    std::fs::create_dir_all(&dir).expect("scratch");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join(format!("robots/{robot}.robot"))).expect("model");
    let (model, kin) = pkm_codegen::pipeline::front_end(&text, robot).expect("compiles");
    let plan = pkm_codegen::pipeline::plan(&model, &kin);
    let options = Options {
        prefix: robot.into(),
        scalar: Scalar::Double,
        source_name: format!("{robot}.robot"),
    };
    let files = c::emit(&model, &kin, &plan, &options);
    std::fs::write(dir.join(format!("{robot}.h")), &files.header).expect("scratch");
    std::fs::write(dir.join(format!("{robot}.c")), &files.source).expect("scratch");
    let exe = dir.join("motion");
    let out = Command::new("cc")
        .args([
            "-std=gnu99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Wno-unused-parameter",
            "-Werror",
        ])
        .args([
            "-DRTAPI",
            "-DUSPACE",
            "-D_GNU_SOURCE",
            define,
            &format!("-DAXES={axes}"),
        ])
        .arg("-I")
        .arg(headers())
        .arg("-I")
        .arg(&dir)
        .arg(example().join("pkmkins.c"))
        .arg(example().join("motion.c"))
        .arg(dir.join(format!("{robot}.c")))
        .args(["-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("cc runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}

/// The module's output lines for the world poses `path` (LinuxCNC units).
fn drive(exe: &Path, path: &[Vec<f64>]) -> Vec<String> {
    let input: String = path
        .iter()
        .map(|w| {
            w.iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect();
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("runs");
    // Written from another thread: the driver's output fills its pipe while it reads.
    let mut stdin = child.stdin.take().expect("piped");
    let writer = std::thread::spawn(move || {
        use std::io::Write as _;
        stdin.write_all(input.as_bytes()).expect("reads");
    });
    let out = child.wait_with_output().expect("ends");
    writer.join().expect("the input is written");
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_owned)
        .collect()
}

/// A path of `PERIODS` poses: straight segments between waypoints drawn by `sample`.
fn path<const N: usize>(
    sample: fn(&mut pkm_tests::Rng) -> SVector<f64, N>,
) -> Vec<SVector<f64, N>> {
    let mut rng = Rng::new(0x11c);
    let steps = 100;
    let mut from = sample(&mut rng);
    let mut out = Vec::with_capacity(PERIODS);
    while out.len() < PERIODS {
        let to = sample(&mut rng);
        for k in 0..steps {
            out.push(from + (to - from) * (k as f64 / steps as f64));
        }
        from = to;
    }
    out
}

/// World coordinates (mm, deg) of a pose, and the pose LinuxCNC's values give back (as the
/// module converts them).
fn to_world<const N: usize>(x: &SVector<f64, N>) -> Vec<f64> {
    x.iter()
        .enumerate()
        .map(|(k, v)| if k < 3 { v * MM_PER_M } else { v * DEG_PER_RAD })
        .collect()
}
fn from_world<const N: usize>(w: &[f64]) -> SVector<f64, N> {
    SVector::from_fn(|k, _| {
        if k < 3 {
            w[k] / MM_PER_M
        } else {
            w[k] / DEG_PER_RAD
        }
    })
}

fn check<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
    robot: &str,
    exe: &Path,
    poses: &[SVector<f64, N>],
    joint_scale: f64,
) {
    let p = Rb::nominal();
    let world: Vec<Vec<f64>> = poses.iter().map(to_world).collect();
    let lines = drive(exe, &world);
    assert_eq!(lines.len(), world.len());
    let mut previous = from_world::<N>(&world[0]);
    let (mut worst_q, mut worst_x, mut refused) = (0.0f64, 0.0f64, 0);
    for (w, line) in world.iter().zip(&lines) {
        let x = from_world::<N>(w);
        let rust = Rb::ikm(&p, &x).and_then(|q| {
            fkm::<Rb, f64, N, R>(&p, &q, &previous, &FkmConfig::default()).map(|s| (q, s.pose))
        });
        match rust {
            Err(_) => {
                assert_eq!(
                    line, "refused",
                    "{robot}: pkm refuses {x:?}, the module does not"
                );
                refused += 1;
            }
            Ok((q, pose)) => {
                let v: Vec<f64> = line
                    .split_whitespace()
                    .map(|s| s.parse().expect("number"))
                    .collect();
                assert_eq!(v.len(), N + 6, "{robot}: {line}");
                let rel = |a: &[f64], b: &[f64]| {
                    let d = a
                        .iter()
                        .zip(b)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    let s = b.iter().map(|b| b.abs()).fold(0.0, f64::max);
                    if d == 0.0 { 0.0 } else { d / s }
                };
                let q_units: Vec<f64> = q.iter().map(|v| v * joint_scale).collect();
                worst_q = worst_q.max(rel(&v[..N], &q_units));
                let pose_world = to_world(&pose);
                let module_pose: Vec<f64> = v[N..2 * N].to_vec();
                worst_x = worst_x.max(rel(&module_pose, &pose_world));
                previous = from_world::<N>(&module_pose);
            }
        }
    }
    println!(
        "{robot}: {} periods, {refused} refused, worst joints {worst_q:e}, worst forward pose {worst_x:e} (relative)",
        world.len()
    );
    assert!(
        refused < world.len() / 100,
        "{robot}: the path should be in the workspace"
    );
    assert!(worst_q <= 1e-12 && worst_x <= 1e-12);
}

#[test]
#[ignore = "fetches linuxcnc-uspace-dev with apt-get download: run with --ignored"]
fn gough_stewart_module_agrees_with_pkm_in_linuxcnc_units() {
    let exe = build("gough_stewart", "-DPKM_GOUGH_STEWART", 6);
    let poses = path(pkm_tests::registry::GOUGH_STEWART.sample);
    check::<pkm::robots::gough_stewart::Robot, 6, 2>("gough_stewart", &exe, &poses, MM_PER_M);
}

#[test]
#[ignore = "fetches linuxcnc-uspace-dev with apt-get download: run with --ignored"]
fn delta_module_agrees_with_pkm_in_linuxcnc_units() {
    let exe = build("delta", "-DPKM_DELTA", 3);
    let poses = path(pkm_tests::registry::DELTA.sample);
    check::<pkm::robots::delta::Robot, 3, 1>("delta", &exe, &poses, DEG_PER_RAD);
}
