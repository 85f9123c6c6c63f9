//! The main command's input handling: bad flags and unknown robots give a clear message and
//! exit code 2, a model without redundant sensors a clear error, never a panic.

use std::process::Command;

fn pkm_sim(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pkm-sim"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_flags_give_a_message_and_usage() {
    for (args, needle) in [
        (vec!["reproduce", "--bogus"], "unknown option `--bogus`"),
        (vec!["reproduce", "--threads", "0"], "--threads: at least 1"),
        (
            vec!["reproduce", "--draws", "many"],
            "--draws: invalid digit",
        ),
        (vec!["reproduce", "--seed"], "--seed needs a value"),
        (
            vec!["reproduce", "--robot", "robots/scara.robot"],
            "`robots/scara.robot` is not a compiled robot",
        ),
        (vec!["fly"], "unknown command `fly`"),
    ] {
        let (code, err) = pkm_sim(&args);
        assert!(code == 2 || code == 1, "{args:?}: exit {code}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

pkm::parallel_robot!(mod lift = "tests/lift.robot");

#[test]
fn a_model_without_redundant_sensors_is_refused_clearly() {
    let dir = std::env::temp_dir().join("pkm-sim-no-sensor");
    let err = pkm_sim::generic::run::<lift::Robot, 1, 0>(&dir, 1, 1, None).expect_err("no sensor");
    assert!(
        matches!(
            err,
            pkm_sim::generic::RunError::NoRedundantSensor { robot: "lift" }
        ),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("declares no redundant sensors"),
        "{err}"
    );
}

#[test]
fn another_robot_runs_end_to_end_with_the_same_numbers_on_one_and_two_threads() {
    let mut csv = Vec::new();
    for threads in ["1", "2"] {
        let dir =
            std::env::temp_dir().join(format!("pkm-sim-delta-{}-{threads}", std::process::id()));
        let (code, err) = pkm_sim(&[
            "reproduce",
            "--robot",
            "robots/delta.robot",
            "--quick",
            "--threads",
            threads,
            "--out",
            &dir.to_string_lossy(),
        ]);
        assert_eq!(code, 0, "{err}");
        // stderr is a pipe here: a few plain progress lines, no `\r` updates.
        assert!(!err.contains('\r'), "{err:?}");
        assert!(err.lines().count() <= 6, "{err}");
        let report = std::fs::read_to_string(dir.join("report.md")).expect("report written");
        assert!(report.contains("| translation norm (mm) |"), "{report}");
        csv.push(std::fs::read(dir.join("delta_accuracy.csv")).expect("csv written"));
    }
    assert_eq!(csv[0], csv[1], "the thread count changed the numbers");
}
