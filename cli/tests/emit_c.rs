//! `pkmc emit-c`: the files it writes, a broken model (the diagnostics of `check`, exit 1,
//! nothing written), an unwritable `--out` (one line) and a bad `--scalar` or `--prefix`.

mod common;

use common::{pkmc, robot_path, robot_source, scratch_dir as scratch, text};

#[test]
fn writes_the_header_and_the_source_with_the_prefix_and_scalar() {
    let dir = scratch("emit_c_ok");
    let d = dir.to_string_lossy().into_owned();
    let out = pkmc(&[
        "emit-c",
        &robot_path("h4"),
        "--out",
        &d,
        "--scalar",
        "float",
        "--prefix",
        "arm",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let header = std::fs::read_to_string(dir.join("arm.h")).expect("arm.h written");
    let source = std::fs::read_to_string(dir.join("arm.c")).expect("arm.c written");
    assert!(header.contains("typedef float arm_real;"));
    assert!(header.contains("arm_status arm_control_step("));
    assert!(source.contains("#include \"arm.h\""));
    // The declared tolerances (SI offsets), beside the slot names: L[1] is -3 mm .. 10 mm, h
    // (the last slot) has none.
    assert!(header.contains("extern const double arm_param_tolerances[ARM_PARAM_SLOTS][2];"));
    assert!(source.contains("const bool arm_param_has_tolerance[17] = {true, "));
    assert!(source.contains(", false};\nconst double arm_param_tolerances[17][2] = {"));
    assert!(source.contains("{(-0.003), 0.01}, {(-0.0005), 0.0005}"));
    // The declared encoder resolutions (one count, SI), beside the joint limits: 2^20 counts
    // per turn on each of the four motors.
    assert!(header.contains("extern const double arm_joint_resolutions[ARM_N];"));
    assert!(source.contains("const bool arm_joint_has_resolution[4] = {true, true, true, true};"));
    let count = format!("{:?}", std::f64::consts::TAU / 1048576.0);
    assert!(
        source.contains(&format!(
            "const double arm_joint_resolutions[4] = {{{count}, {count}, {count}, {count}}};"
        )),
        "{source}"
    );
    assert!(text(&out.stdout).starts_with("wrote "));
    // The default prefix is the robot's name; the same model gives the same bytes.
    let again = scratch("emit_c_again");
    let a = again.to_string_lossy().into_owned();
    for _ in 0..2 {
        assert_eq!(
            pkmc(&["emit-c", &robot_path("h4"), "--out", &a])
                .status
                .code(),
            Some(0)
        );
    }
    let first = std::fs::read(again.join("h4.c")).expect("h4.c written");
    assert_eq!(
        pkmc(&["emit-c", &robot_path("h4"), "--out", &d])
            .status
            .code(),
        Some(0)
    );
    assert_eq!(
        std::fs::read(dir.join("h4.c")).expect("h4.c written"),
        first
    );
}

#[test]
fn a_broken_model_prints_checks_diagnostics_exits_1_and_writes_nothing() {
    let path = format!("{}/emit_c_broken.robot", env!("CARGO_TARGET_TMPDIR"));
    let source = robot_source("h4").replacen("param h = 60 mm;", "param h = 60 deg;", 1);
    std::fs::write(&path, source).expect("scratch model");
    let dir = scratch("emit_c_broken");
    let d = dir.to_string_lossy().into_owned();
    let check = pkmc(&["check", &path]);
    let emit = pkmc(&["emit-c", &path, "--out", &d]);
    assert_eq!(emit.status.code(), Some(1));
    assert_eq!(text(&emit.stderr), text(&check.stderr));
    assert!(text(&emit.stderr).starts_with("error: "));
    assert!(emit.stdout.is_empty());
    assert!(!dir.exists(), "nothing written");
}

#[test]
fn an_unwritable_out_is_a_one_line_error() {
    // A regular file where the directory should be.
    let file = format!("{}/emit_c_not_a_dir", env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(&file, "x").expect("scratch file");
    let out = pkmc(&[
        "emit-c",
        &robot_path("delta"),
        "--out",
        &format!("{file}/sub"),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: cannot create"), "{err}");
    for (args, want) in [
        (["--scalar", "half"], "--scalar must be"),
        (["--prefix", "1abc"], "is not a C identifier prefix"),
    ] {
        let dir = scratch("emit_c_bad_arg");
        let d = dir.to_string_lossy().into_owned();
        let mut all = vec!["emit-c", "--out", &d];
        all.extend(args);
        let model = robot_path("delta");
        all.push(&model);
        let out = pkmc(&all);
        assert_eq!(out.status.code(), Some(1));
        assert!(text(&out.stderr).contains(want), "{}", text(&out.stderr));
        assert!(!dir.exists());
    }
}

/// A robot without redundant sensors (the 3-UPU of the tests, whose FKM is the closed form)
/// compiles warning-free as C99 and C++17 in both scalars: the sensors' runtime is left out
/// (with R = 0 its loops would compare an unsigned index with 0).
#[test]
fn a_robot_without_sensors_compiles_strictly() {
    let model = format!(
        "{}/../tests/models/three_upu.robot",
        env!("CARGO_MANIFEST_DIR")
    );
    for scalar in ["double", "float"] {
        let dir = scratch(&format!("emit_c_no_sensors_{scalar}"));
        let d = dir.to_string_lossy().into_owned();
        let out = pkmc(&["emit-c", &model, "--out", &d, "--scalar", scalar]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let source = dir.join("three_upu.c");
        let source = source.to_string_lossy();
        for (compiler, flags) in [
            (
                "cc",
                [
                    "-std=c99",
                    "-Wall",
                    "-Wextra",
                    "-Wpedantic",
                    "-Werror",
                    "-O2",
                    "-c",
                ]
                .as_slice(),
            ),
            (
                "c++",
                [
                    "-std=c++17",
                    "-Wall",
                    "-Wextra",
                    "-Werror",
                    "-x",
                    "c++",
                    "-c",
                ]
                .as_slice(),
            ),
        ] {
            let object = dir.join(format!("three_upu_{compiler}.o"));
            let result = std::process::Command::new(compiler)
                .args(flags)
                .arg(source.as_ref())
                .arg("-o")
                .arg(&object)
                .output()
                .expect("a C and a C++ compiler are installed");
            assert!(
                result.status.success(),
                "{compiler} {scalar}: {}",
                text(&result.stderr)
            );
            // The closed-form FKM is there.
            let c = std::fs::read_to_string(dir.join("three_upu.c")).unwrap_or_default();
            assert!(c.contains("three_upu_fkm_roots(") && c.contains("pkm_intersect_spheres(sph"));
        }
    }
}
