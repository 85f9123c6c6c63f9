//! Emits the C of every robot in `robots/` and of the custom-robot example, in `double` and
//! `float` (prefixes `NAME_d`, `NAME_f`), compiles them once with the `cc` crate into one
//! static library, and writes the Rust declarations of their functions (`ffi.rs`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use pkm_codegen::emit::c::{self, Options, Scalar};

include!("src/robot_list.rs");

fn main() {
    let root =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it")).join("..");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
    let c_dir = out.join("c");
    std::fs::create_dir_all(&c_dir).expect("OUT_DIR is writable");
    let mut ffi = String::new();
    let mut emitted: Vec<String> = Vec::new();
    let mut build = cc::Build::new();
    build
        .std("c99")
        .opt_level(2)
        .flag("-ffp-contract=off")
        .warnings_into_errors(true);
    for (name, file) in ROBOTS {
        let path = root.join(file);
        println!("cargo:rerun-if-changed={}", path.display());
        let text = std::fs::read_to_string(&path).expect("the model file exists");
        let (model, kin) = pkm_codegen::pipeline::front_end(&text, file)
            .unwrap_or_else(|d| panic!("{file} does not compile:\n{d}"));
        let plan = pkm_codegen::pipeline::plan(&model, &kin);
        for (scalar, suffix, real) in [(Scalar::Double, "d", "f64"), (Scalar::Float, "f", "f32")] {
            let prefix = format!("{name}_{suffix}");
            let options = Options {
                prefix: prefix.clone(),
                scalar,
                source_name: Path::new(file)
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            };
            let files = c::emit(&model, &kin, &plan, &options);
            std::fs::write(c_dir.join(format!("{prefix}.h")), &files.header).expect("writable");
            let source = c_dir.join(format!("{prefix}.c"));
            std::fs::write(&source, &files.source).expect("writable");
            build.file(&source);
            assert!(
                kin.r > 0 && model.param_slots > 0,
                "{name}: the tests expect sensors and parameters"
            );
            declarations(
                &mut ffi,
                &prefix,
                real,
                (kin.n, kin.r, model.param_slots),
                file,
            );
            if kin.spheres.as_ref().is_some_and(|s| !s.measured.is_empty()) {
                measured(&mut ffi, &prefix);
            }
            if plan.has_dynamics {
                dynamics(&mut ffi, &prefix);
            }
            let d = model.dependent_coordinates().count();
            if d > 0 {
                dependent(&mut ffi, &prefix, d);
            }
            emitted.push(format!(
                "(\"{prefix}\", \"{name}\", {}, {}, {}, {})",
                kin.n, kin.r, model.param_slots, plan.has_dynamics
            ));
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=../codegen/src");
    let _ = write!(
        ffi,
        "\n/// Every emitted file: (prefix, robot, N, R, parameter slots, dynamics).\npub const EMITTED: [(&str, &str, usize, usize, usize, bool); {}] = [{}];\n",
        emitted.len(),
        emitted.join(", ")
    );
    build.include(&c_dir).compile("pkm_c_robots");
    std::fs::write(out.join("ffi.rs"), ffi).expect("writable");
}

/// The `extern "C"` block of one emitted robot and its [`CRobot`] impl.
fn declarations(
    s: &mut String,
    prefix: &str,
    real: &str,
    (n, r, slots): (usize, usize, usize),
    file: &str,
) {
    let _ = write!(
        s,
        r#"
/// The C functions of `{prefix}` (`{file}`, `{real}`).
pub mod {prefix} {{
    use crate::ffi::{{Error, Status}};
    /// The scalar type.
    pub type Real = {real};
    /// Pose variables.
    pub const N: usize = {n};
    /// Sensors.
    pub const R: usize = {r};
    /// Parameter slots.
    pub const SLOTS: usize = {slots};
    unsafe extern "C" {{
        pub fn {prefix}_ikm(p: *const Real, x: *const Real, q: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_constraints(p: *const Real, x: *const Real, q: *const Real, f: *mut Real) -> Status;
        pub fn {prefix}_constraint_jacobians(p: *const Real, x: *const Real, q: *const Real, jx: *mut Real, jq: *mut Real) -> Status;
        pub fn {prefix}_jacobians(p: *const Real, x: *const Real, q: *const Real, jx: *mut Real, jq: *mut Real, j: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_inverse_jacobian(p: *const Real, x: *const Real, q: *const Real, jinv: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_ikm_constraint_jacobians(p: *const Real, x: *const Real, q: *mut Real, jx: *mut Real, jq: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_rkm(p: *const Real, x: *const Real, q: *const Real, r: *mut Real) -> Status;
        pub fn {prefix}_sensor_jacobians(p: *const Real, x: *const Real, q: *const Real, hx: *mut Real, hq: *mut Real) -> Status;
        pub fn {prefix}_param_jacobians(p: *const Real, x: *const Real, q: *const Real, df: *mut Real, dh: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_tej(p: *const Real, x: *const Real, q: *const Real, motor: *mut Real, sensor: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_tej_error(p: *const Real, x: *const Real, q: *const Real, eq: *const Real, er: *const Real, e: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_control_step(p: *const Real, x: *const Real, q_meas: *const Real, r_meas: *const Real, q: *mut Real, r: *mut Real, e: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_fkm(p: *const Real, q: *const Real, start: *const Real, config: *const core::ffi::c_void, x: *mut Real, iterations: *mut usize, residual: *mut Real, err: *mut Error) -> Status;
    }}
    crate::ffi::c_robot!({prefix}, Real, N, R, SLOTS, [
        {prefix}_ikm, {prefix}_constraints, {prefix}_constraint_jacobians, {prefix}_jacobians,
        {prefix}_ikm_constraint_jacobians, {prefix}_rkm, {prefix}_sensor_jacobians,
        {prefix}_param_jacobians, {prefix}_tej, {prefix}_tej_error, {prefix}_control_step,
        {prefix}_fkm, {prefix}_inverse_jacobian
    ]);
}}
"#
    );
}

/// `NAME_fkm_measured` of `prefix` (a pose coordinate measured by a sensor) and its
/// `CMeasuredFkm` impl.
fn measured(s: &mut String, prefix: &str) {
    let _ = write!(
        s,
        r#"
/// The measured-coordinate FKM of `{prefix}`.
pub mod {prefix}_measured {{
    use crate::ffi::{{Error, Status}};
    use super::{prefix}::{{Real, N, R, SLOTS}};
    unsafe extern "C" {{
        pub fn {prefix}_fkm_measured(p: *const Real, q: *const Real, r: *const Real, start: *const Real, config: *const core::ffi::c_void, x: *mut Real, iterations: *mut usize, residual: *mut Real, err: *mut Error) -> Status;
    }}
    crate::ffi::c_measured!(super::{prefix}::Robot, Real, N, R, SLOTS, {prefix}_fkm_measured);
}}
"#
    );
}

/// The dynamics' functions of `prefix` (a model with inertial data) and its `CDynamics` impl.
fn dynamics(s: &mut String, prefix: &str) {
    let _ = write!(
        s,
        r#"
/// The dynamics' C functions of `{prefix}`.
pub mod {prefix}_dynamics {{
    use crate::ffi::{{Error, Status}};
    use super::{prefix}::{{Real, N}};
    unsafe extern "C" {{
        pub fn {prefix}_mass_matrix(p: *const Real, x: *const Real, q: *const Real, m: *mut Real, err: *mut Error) -> Status;
        pub fn {prefix}_inverse_dynamics(p: *const Real, x: *const Real, q: *const Real, qd: *const Real, qdd: *const Real, tau: *mut Real, err: *mut Error) -> Status;
    }}
    crate::ffi::c_dynamics!(super::{prefix}::Robot, Real, N, {prefix}_mass_matrix, {prefix}_inverse_dynamics);
}}
"#
    );
}

/// `NAME_dependent_coordinates` of `prefix` (a model with `depends { }`) and its safe call.
fn dependent(s: &mut String, prefix: &str, d: usize) {
    let _ = write!(
        s,
        r#"
/// The dependent coordinates of `{prefix}`.
pub mod {prefix}_dependent {{
    use crate::ffi::{{Error, Status}};
    use super::{prefix}::{{Real, N, SLOTS}};
    /// Dependent coordinates.
    pub const D: usize = {d};
    unsafe extern "C" {{
        pub fn {prefix}_dependent_coordinates(p: *const Real, x: *const Real, d: *mut Real, err: *mut Error) -> Status;
    }}
    /// The status, the coordinates and the error record at `x`.
    pub fn dependent_coordinates(p: &[Real; SLOTS], x: &[Real; N]) -> (Status, [Real; D], Error) {{
        let mut d = [0.0 as Real; D];
        let mut err = Error::default();
        // The buffers have the sizes of the emitted prototype.
        let status = unsafe {{ {prefix}_dependent_coordinates(p.as_ptr(), x.as_ptr(), d.as_mut_ptr(), &mut err) }};
        (status, d, err)
    }}
}}
"#
    );
}
