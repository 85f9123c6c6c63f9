//! `pkmc workspace`: a slice of the Delta with its certified boxes (files written, summary,
//! no sample contradicting a box), and every bad input as one line naming the option, exit
//! code 2 and nothing written.

mod common;

use common::{pkmc, robot_path, scratch_dir as scratch, text};

#[test]
fn a_delta_slice_is_mapped_certified_and_drawn() {
    let dir = scratch("workspace_delta");
    let d = dir.to_string_lossy().into_owned();
    let out = pkmc(&[
        "workspace",
        &robot_path("delta"),
        "--out",
        &d,
        "--slice",
        "z=-900mm,x=-1000mm..1000mm",
        "--resolution",
        "60",
        "--certify",
    ]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    for file in [
        "map.csv",
        "boxes.csv",
        "summary.md",
        "classes.svg",
        "dexterity.svg",
    ] {
        assert!(dir.join(file).is_file(), "{file} missing: {stdout}");
    }
    assert!(
        stdout
            .contains("x -1000 .. 1000 mm (60 cells), y -1200 .. 1200 mm (60 cells), z = -900 mm"),
        "{stdout}"
    );
    // 60 x 60 samples; none in a certified box is singular or unreachable.
    assert!(stdout.contains("3600 poses sampled"), "{stdout}");
    assert!(stdout.contains("and 0 of them are not regular"), "{stdout}");
    assert!(stdout.contains("and 0 of them are reachable"), "{stdout}");
    let csv = std::fs::read_to_string(dir.join("map.csv")).expect("map.csv");
    assert_eq!(csv.lines().count(), 3601);
    assert!(
        csv.starts_with("x_mm,y_mm,z_mm,class,chain,"),
        "{}",
        &csv[..80]
    );
}

/// Runs `pkmc workspace` with `args` after the model; it must fail with one line containing
/// `needle` and write nothing.
fn refused(model: &str, args: &[&str], needle: &str) {
    let dir = scratch(&format!("workspace_bad_{}", needle.len()));
    let d = dir.to_string_lossy().into_owned();
    let path = robot_path(model);
    let mut all = vec!["workspace", path.as_str(), "--out", d.as_str()];
    all.extend_from_slice(args);
    let out = pkmc(&all);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.contains(needle), "{args:?}: {stderr}");
    assert!(!dir.exists(), "{args:?}: wrote {}", dir.display());
}

#[test]
fn bad_inputs_are_one_line_naming_the_option_and_write_nothing() {
    refused("delta", &["--slice", ""], "--slice: empty");
    refused(
        "delta",
        &["--slice", "x=100mm..-100mm"],
        "--slice: the range of `x` is empty or reversed",
    );
    refused(
        "delta",
        &["--slice", "x=1mm..1mm"],
        "--slice: the range of `x` is empty or reversed",
    );
    refused(
        "delta",
        &["--slice", "theta=0deg"],
        "--slice: the model has no pose coordinate `theta`",
    );
    refused(
        "delta",
        &["--slice", "z=5m"],
        "--slice: `z` is asked outside its declared range",
    );
    refused(
        "delta",
        &["--slice", "z=3deg"],
        "--slice: `3deg` is rad but a m is expected",
    );
    // The Gough-Stewart declares no range for x and y.
    refused(
        "gough_stewart",
        &[],
        "--slice: pose coordinate `x` has no declared range",
    );
    refused("delta", &["--resolution", "0"], "--resolution");
    refused("delta", &["--length", "-3mm"], "--length: must be positive");
    refused("delta", &["--singular-below", "2"], "--singular-below");
    refused("delta", &["--params", "nosuch=1"], "--params");
}
