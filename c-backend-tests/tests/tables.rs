//! The constant tables of the emitted C against the Rust robots' consts, for every robot and
//! both scalar types: the joint limits (`JOINT_LIMITS`), the joint encoder resolutions
//! (`JOINT_RESOLUTIONS`) and the parameter tolerances (`PARAM_TOLERANCES`), each with its
//! presence flags, to the bit (both are printed from the same IR values).

use std::path::Path;

use c_backend_tests::C_DIR;

/// The values of the table `NAME_suffix` defined in the emitted `prefix.c`, flattened
/// (`{{lo, hi}, ...}` gives lo, hi, ...).
fn table(source: &str, prefix: &str, suffix: &str) -> Vec<String> {
    let start = format!("{prefix}_{suffix}[");
    let line = source
        .lines()
        .find(|l| l.starts_with("const ") && l.contains(&start))
        .unwrap_or_else(|| panic!("{prefix}.c defines no {start}"));
    let (_, values) = line.split_once(" = ").expect("a definition");
    values
        .trim_end_matches(';')
        .replace(['{', '}', '(', ')'], "")
        .split(", ")
        .map(str::to_owned)
        .collect()
}

fn flags(source: &str, prefix: &str, suffix: &str) -> Vec<bool> {
    table(source, prefix, suffix)
        .iter()
        .map(|v| v == "true")
        .collect()
}

fn doubles(source: &str, prefix: &str, suffix: &str) -> Vec<f64> {
    table(source, prefix, suffix)
        .iter()
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{prefix}_{suffix}: {v}"))
        })
        .collect()
}

/// A robot's consts, as the Rust module declares them.
struct Consts {
    name: &'static str,
    limits: &'static [Option<(f64, f64)>],
    resolutions: &'static [Option<f64>],
    tolerances: &'static [Option<(f64, f64)>],
}

macro_rules! consts {
    ($name:literal, $($module:ident)::+) => {
        Consts {
            name: $name,
            limits: &$($module)::+::JOINT_LIMITS,
            resolutions: &$($module)::+::JOINT_RESOLUTIONS,
            tolerances: &$($module)::+::PARAM_TOLERANCES,
        }
    };
}

/// The pairs as the C prints them: (0, 0) where there is none.
fn pairs(v: &[Option<(f64, f64)>]) -> Vec<f64> {
    v.iter()
        .flat_map(|p| {
            let (lo, hi) = p.unwrap_or((0.0, 0.0));
            [lo, hi]
        })
        .collect()
}

#[test]
fn joint_and_parameter_tables_are_the_rust_consts() {
    let robots = [
        consts!("h4", pkm::robots::h4),
        consts!("h4_rich", pkm::robots::h4_rich),
        consts!("delta", pkm::robots::delta),
        consts!("linear_delta", pkm::robots::linear_delta),
        consts!("gough_stewart", pkm::robots::gough_stewart),
        consts!("five_bar", custom_robot::my_robot),
    ];
    for robot in &robots {
        for suffix in ["d", "f"] {
            let prefix = format!("{}_{suffix}", robot.name);
            let path = Path::new(C_DIR).join(format!("{prefix}.c"));
            let c = std::fs::read_to_string(&path).expect("build.rs emitted it");
            let is_some = |v: &[Option<(f64, f64)>]| v.iter().map(Option::is_some).collect();
            let has_limits: Vec<bool> = is_some(robot.limits);
            assert_eq!(
                flags(&c, &prefix, "joint_has_limits"),
                has_limits,
                "{prefix}"
            );
            assert_eq!(
                doubles(&c, &prefix, "joint_limits"),
                pairs(robot.limits),
                "{prefix}"
            );
            let has: Vec<bool> = robot.resolutions.iter().map(Option::is_some).collect();
            assert_eq!(flags(&c, &prefix, "joint_has_resolution"), has, "{prefix}");
            let counts: Vec<f64> = robot.resolutions.iter().map(|r| r.unwrap_or(0.0)).collect();
            assert_eq!(
                doubles(&c, &prefix, "joint_resolutions"),
                counts,
                "{prefix}"
            );
            let has_tolerance: Vec<bool> = is_some(robot.tolerances);
            assert_eq!(
                flags(&c, &prefix, "param_has_tolerance"),
                has_tolerance,
                "{prefix}"
            );
            let tolerances = doubles(&c, &prefix, "param_tolerances");
            assert_eq!(tolerances, pairs(robot.tolerances), "{prefix}");
        }
    }
    // The robots of robots/ declare their encoders (the five-bar example does not).
    assert!(
        robots[..5]
            .iter()
            .all(|r| r.resolutions.iter().all(Option::is_some))
    );
    assert!(robots[5].resolutions.iter().all(Option::is_none));
}
