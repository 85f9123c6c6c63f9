//! `pkmc`: check, expand, count, evaluate, solve the forward kinematics of, calibrate and map
//! the workspace of parallel-robot model files.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use pkm::fkm::FkmConfig;
use pkmc::eval::{Evaluator, error_json};
use pkmc::fkm::RedundantConfig;
use pkmc::model::{Source, implicit_notes, numeric_chain_notes, summary};
use pkmc::param_table::{joint_lines, parameter_lines};
use pkmc::{calibrate, emit_c, fkm, ops, params, workspace};

/// The pkm compiler's command line: the same pipeline as `pkm::parallel_robot!`.
#[derive(Parser, Debug)]
#[command(name = "pkmc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Compile a model and report its diagnostics exactly as the macro does (exit code 1 on
    /// error), or a one-line summary and one line per parameter (nominal value, tolerance).
    Check {
        /// The model file (`.robot`).
        model: PathBuf,
    },
    /// Print the Rust module the macro generates for a model, formatted (prettyplease).
    Expand {
        /// The model file (`.robot`).
        model: PathBuf,
        /// Write to this file instead of standard output.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Module name (default: the file stem).
        #[arg(long)]
        name: Option<String>,
    },
    /// Operation counts of each generated function, after and before common-subexpression
    /// elimination (the generated `OP_COUNTS`).
    Ops {
        /// The model file (`.robot`).
        model: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate a model at a pose by interpreting its expression graph, and print JSON: q, the
    /// Jacobians J_x, J_q, J, the readings, H and the TEJ. Errors (an unreachable pose, a
    /// singular Jacobian) are printed as a JSON error object, with exit code 1; when the IKM
    /// succeeded (a singular Jacobian), with the joints `q` beside it.
    Eval {
        /// The model file (`.robot`).
        model: PathBuf,
        /// Pose values, comma-separated, in SI units (m, rad), in the model's pose order.
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// `nominal`, optionally followed by overrides `NAME=VALUE` (`l[2]=0.31`, or `l=0.31`
        /// for every element), all parameter slots as plain numbers, or a parameter file
        /// (`FILE.toml`, as `pkmc calibrate --out` writes).
        #[arg(long, default_value = "nominal", allow_hyphen_values = true)]
        params: String,
        /// Print JSON on one line.
        #[arg(long)]
        compact: bool,
    },
    /// Solve the forward kinematics of a model by interpreting its expression graph, as
    /// `pkm::fkm`: the closed form where the model has one (the translational platforms: three
    /// spheres intersected, the root that is the model's pose, both roots printed), else
    /// Newton on the closures; with `--readings`, the redundant estimate of
    /// `pkm::fkm::fkm_redundant`. Prints JSON: the pose with its names and SI units, the
    /// method, the iterations, the residual and the assembly-mode verdict. Errors (no pose
    /// reached, another assembly mode, a singular Jacobian, bad input) are printed as a JSON
    /// error object, with exit code 1.
    Fkm(FkmArgs),
    /// Identify a model's parameters from measurements (CSV, header by joint, pose and sensor
    /// names, optional `sigma_NAME` columns, SI units) and print the identifiability report,
    /// the parameter table and the residuals before and after. On any error: a message (with
    /// the data file's line for a bad row), exit code 2, and nothing written.
    Calibrate {
        /// The model file (`.robot`).
        model: PathBuf,
        /// The measurements (CSV).
        #[arg(long)]
        data: PathBuf,
        /// Write the identified parameters to this file (TOML, the `pkm::params_file` format).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Start from these parameters (a `pkm::params_file` TOML file) instead of the nominal
        /// ones.
        #[arg(long)]
        start: Option<PathBuf>,
        /// Parameter slots held at their starting values, comma-separated (`h,L[1]`).
        #[arg(long, value_delimiter = ',')]
        fixed: Vec<String>,
        /// Distances measured between observations (CSV: `a,b,distance[,sigma]`, the
        /// observations by the data file's `id` column or 1-based row number; m).
        #[arg(long)]
        distances: Option<PathBuf>,
        /// Folds of the held-out check (cross-validation); a fit that does not predict the
        /// held-out measurements better than the start is refused. 0: no check.
        #[arg(long, default_value_t = 10)]
        folds: usize,
        /// Ignore the model's declared tolerances (no priors: plain weighted least squares).
        #[arg(long)]
        no_priors: bool,
    },
    /// Print a model as C99 (`NAME.h`, `NAME.c`: the same derivation as the Rust, a second
    /// printer, and a small C runtime), into DIR. A broken model: `check`'s diagnostics, exit
    /// code 1, nothing written.
    EmitC {
        /// The model file (`.robot`).
        model: PathBuf,
        /// The output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// `double` or `float`.
        #[arg(long, default_value = "double")]
        scalar: String,
        /// The prefix of every C name and of the files (default: the robot's name).
        #[arg(long)]
        prefix: Option<String>,
    },
    /// Workspace, singularity and accuracy maps over the declared pose ranges (or a slice):
    /// each sampled pose classified (regular, near a parallel or serial singularity,
    /// unreachable, a joint out of range) and measured (conditioning, dexterity, velocity
    /// amplification, tool error per encoder count with and without the redundant sensors);
    /// with `--certify`, boxes proven regular or unreachable by interval arithmetic. Writes
    /// `map.csv`, `boxes.csv`, `summary.md` and, for two swept coordinates, SVG heat maps into
    /// DIR, and prints the summary. A bad option: one line naming it, exit code 2, nothing
    /// written.
    Workspace(WorkspaceCli),
}

/// The arguments of `pkmc workspace`.
#[derive(clap::Args, Debug)]
struct WorkspaceCli {
    /// The model file (`.robot`).
    model: PathBuf,
    /// The output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Coordinates held fixed (`z=-400mm`) or swept over a sub-range (`x=-100mm..100mm`),
    /// comma-separated, with units (mm, m, deg, rad; a bare number is SI). The others are
    /// swept over their declared ranges.
    #[arg(long, allow_hyphen_values = true)]
    slice: Option<String>,
    /// Cells per swept coordinate (default: about 250 000 poses in all).
    #[arg(long)]
    resolution: Option<usize>,
    /// Also prove boxes regular or unreachable (interval branch and bound).
    #[arg(long)]
    certify: bool,
    /// The characteristic length that weighs rotations against translations (a rotation of
    /// 1 rad counts as this translation).
    #[arg(long, default_value = "100mm", allow_hyphen_values = true)]
    length: String,
    /// A conditioning below this is near a singularity.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    singular_below: f64,
    /// As for `pkmc eval`: `nominal`, overrides `NAME=VALUE`, all slots, or `FILE.toml`.
    #[arg(long, default_value = "nominal", allow_hyphen_values = true)]
    params: String,
    /// With `--certify`: the budget of box evaluations.
    #[arg(long, default_value_t = 2_000_000)]
    max_boxes: usize,
}

/// The arguments of `pkmc fkm`.
#[derive(clap::Args, Debug)]
struct FkmArgs {
    /// The model file (`.robot`).
    model: PathBuf,
    /// Joint values, comma-separated, in SI units (rad, m), in the model's chain order.
    #[arg(long, allow_hyphen_values = true)]
    joints: String,
    /// Redundant sensor readings, comma-separated, in reading units (SI), in the model's
    /// sensor order: the estimate from the motors and these (weighted Gauss-Newton).
    #[arg(long, allow_hyphen_values = true)]
    readings: Option<String>,
    /// The start pose, comma-separated, SI units (m, rad). Default: the centre of each declared
    /// pose range, else that coordinate of the model's first `check ikm` pose, else 0.
    #[arg(long, allow_hyphen_values = true)]
    start: Option<String>,
    /// As for `pkmc eval`: `nominal`, overrides `NAME=VALUE`, all slots, or `FILE.toml`.
    #[arg(long, default_value = "nominal", allow_hyphen_values = true)]
    params: String,
    /// With `--readings`: the standard deviation of every motor (rad or m); the sensors'
    /// is their quantisation noise, `resolution / |ratio| / sqrt(12)`.
    #[arg(long, default_value_t = 1e-4, requires = "readings")]
    motor_sigma: f64,
    /// With `--readings`: no chi-square gate (the estimate must still be a pose whose IKM
    /// exists); by default an estimate whose readings are more than the noise allows away
    /// from the model is refused (`inconsistent`).
    #[arg(long, requires = "readings")]
    no_gate: bool,
    /// Newton from the start pose even where the model has a closed form, to compare the two
    /// (the redundant estimate of `--readings` always starts from Newton).
    #[arg(long, conflicts_with = "readings")]
    newton: bool,
    /// Print JSON on one line.
    #[arg(long)]
    compact: bool,
}

/// Exit code of `pkmc calibrate` and `pkmc workspace` on any error (as for a usage error:
/// nothing was done).
const CALIBRATE_FAILURE: u8 = 2;

/// Write `text` to `path` through a temporary file in the same directory, so that a failed
/// write leaves no partial file.
fn write_whole(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })
}

fn load(path: &std::path::Path, name: Option<&str>) -> Result<Source, ExitCode> {
    Source::read(path, name).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    })
}

fn run(cli: Cli) -> Result<(), ExitCode> {
    match cli.command {
        Command::Check { model } => {
            let src = load(&model, None)?;
            // The macro's own pipeline, then the IR again for the summary.
            if let Err(diagnostics) = src.tokens() {
                // The macro's text, with the "error: " that rustc puts before it.
                eprintln!("error: {diagnostics}");
                return Err(ExitCode::FAILURE);
            }
            let (m, kin) = src.compile().map_err(|d| {
                eprintln!("{d}");
                ExitCode::FAILURE
            })?;
            let mut text = format!("{}\n", summary(&src, &m, &kin));
            for line in numeric_chain_notes(&m, &kin)
                .into_iter()
                .chain(implicit_notes(&kin))
            {
                text.push_str(&format!("{line}\n"));
            }
            for line in joint_lines(&m).into_iter().chain(parameter_lines(&m)) {
                text.push_str(&format!("  {line}\n"));
            }
            print_out(&text);
        }
        Command::Expand {
            model,
            output,
            name,
        } => {
            let src = load(&model, name.as_deref())?;
            let code = src.expand().map_err(|d| {
                eprintln!("{d}");
                ExitCode::FAILURE
            })?;
            match output {
                Some(path) => std::fs::write(&path, code).map_err(|e| {
                    eprintln!("error: cannot write `{}`: {e}", path.display());
                    ExitCode::FAILURE
                })?,
                None => print_out(&code.to_string()),
            }
        }
        Command::Ops { model, json } => {
            let src = load(&model, None)?;
            let (m, kin) = src.compile().map_err(|d| {
                eprintln!("{d}");
                ExitCode::FAILURE
            })?;
            let counts = ops::op_counts(&m, &kin);
            if json {
                print_out(&format!("{:#}\n", ops::json(&m.name, &counts)));
            } else {
                print_out(&ops::table(&m.name, &counts).to_string());
            }
        }
        Command::Eval {
            model,
            pose,
            params: spec,
            compact,
        } => eval(&model, &pose, &spec, compact)?,
        Command::Fkm(args) => run_fkm(&args)?,
        Command::Calibrate {
            model,
            data,
            out,
            start,
            fixed,
            distances,
            folds,
            no_priors,
        } => {
            let failed = |message: &dyn std::fmt::Display| {
                eprintln!("error: {message}");
                ExitCode::from(CALIBRATE_FAILURE)
            };
            let request = calibrate::Request {
                model,
                data,
                out,
                start,
                fixed,
                distances,
                folds,
                no_priors,
            };
            let (report, output) = calibrate::run(&request).map_err(|e| failed(&e))?;
            // Written before anything is printed, so that a failed write prints only its error.
            if let Some((path, text)) = &output {
                write_whole(path, text)
                    .map_err(|e| failed(&format!("cannot write `{}`: {e}", path.display())))?;
            }
            print_out(&report.to_string());
            if let Some((path, _)) = output {
                print_out(&format!("wrote {}\n", path.display()));
            }
        }
        Command::EmitC {
            model,
            out,
            scalar,
            prefix,
        } => {
            let fail = |e: emit_c::EmitCError| {
                eprintln!("{e}");
                ExitCode::FAILURE
            };
            let scalar = emit_c::parse_scalar(&scalar).map_err(fail)?;
            let src = load(&model, None)?;
            let (prefix, files) = emit_c::emit(&src, scalar, prefix.as_deref()).map_err(fail)?;
            let [h, c] = emit_c::write(&out, &prefix, &files).map_err(fail)?;
            print_out(&format!("wrote {} and {}\n", h.display(), c.display()));
        }
        Command::Workspace(w) => {
            let args = workspace::WorkspaceArgs {
                model: w.model,
                out: w.out,
                slice: w.slice,
                resolution: w.resolution,
                certify: w.certify,
                length: w.length,
                singular_below: w.singular_below,
                params: w.params,
                max_boxes: w.max_boxes,
            };
            let fail = |e: String| {
                eprintln!("{e}");
                ExitCode::from(CALIBRATE_FAILURE)
            };
            let plan = workspace::plan(&args).map_err(fail)?;
            let (study, files) = workspace::execute(&plan).map_err(fail)?;
            let summary = pkm_sim::workspace_study::summary_markdown(&study, 1);
            print_out(&format!(
                "{summary}\nwrote {} into {}\n",
                workspace::shown(&files, &args.out),
                args.out.display()
            ));
        }
    }
    Ok(())
}

/// `text` on standard output. A reader that closed the pipe (`pkmc expand ... | head`) ends the
/// program quietly with exit code 0 instead of `print!`'s panic; another write error is one
/// line on standard error and exit code 1.
fn print_out(text: &str) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

/// Print `v` as `pkmc eval` and `pkmc fkm` print their JSON.
fn print_json(v: &serde_json::Value, compact: bool) {
    if compact {
        print_out(&format!("{v}\n"));
    } else {
        print_out(&format!("{v:#}\n"));
    }
}

/// Print the error object `{"error": {"kind", "message"}}`; exit code 1.
fn json_failure(kind: &str, message: &dyn std::fmt::Display, compact: bool) -> ExitCode {
    let message = message.to_string();
    let error = serde_json::json!({"error": {"kind": kind, "message": message}});
    print_json(&error, compact);
    ExitCode::FAILURE
}

/// Read and compile a model for `pkmc eval` / `pkmc fkm`, failures as their JSON errors.
fn compile_json(model: &std::path::Path, compact: bool) -> Result<Evaluator, ExitCode> {
    let src = Source::read(model, None).map_err(|e| json_failure("io", &e, compact))?;
    let (m, kin) = src
        .compile()
        .map_err(|d| json_failure("model", &d, compact))?;
    Ok(Evaluator::new(m, kin))
}

/// `pkmc eval`.
fn eval(model: &std::path::Path, pose: &str, spec: &str, compact: bool) -> Result<(), ExitCode> {
    let usage = |e: params::ParamsError| json_failure("usage", &e, compact);
    let ev = compile_json(model, compact)?;
    let x = params::parse_pose(ev.model(), pose).map_err(usage)?;
    let p = params::load_params(ev.model(), spec).map_err(usage)?;
    match ev.evaluate(&p, &x) {
        Ok(e) => print_json(&ev.to_json(&e), compact),
        Err(e) => {
            let mut out = error_json(&e);
            // A failure after the IKM (a singular J): the joints are known, print them too.
            if let (Ok(q), Some(obj)) = (ev.ikm(&p, &x), out.as_object_mut()) {
                let names: Vec<&str> = ev
                    .model()
                    .chains
                    .iter()
                    .map(|c| c.joint_name.as_str())
                    .collect();
                obj.insert("joint_names".to_owned(), serde_json::json!(names));
                obj.insert("q".to_owned(), serde_json::json!(q));
            }
            print_json(&out, compact);
            return Err(ExitCode::FAILURE);
        }
    }
    Ok(())
}

/// `pkmc fkm`.
fn run_fkm(a: &FkmArgs) -> Result<(), ExitCode> {
    let usage = |e: params::ParamsError| json_failure("usage", &e, a.compact);
    let ev = compile_json(&a.model, a.compact)?;
    let m = ev.model();
    let q = params::parse_joints(m, &a.joints).map_err(usage)?;
    let readings = match &a.readings {
        Some(r) => Some(params::parse_readings(m, r).map_err(usage)?),
        None => None,
    };
    let start = match &a.start {
        Some(s) => params::parse_start(m, s).map_err(usage)?,
        None => fkm::default_start(m),
    };
    let p = params::load_params(m, &a.params).map_err(usage)?;
    let closed = readings.is_none() && !a.newton && ev.kinematics().spheres.is_some();
    let config = FkmConfig::default();
    let solved = match &readings {
        None if closed => fkm::closed_form(&ev, &p, &q, &start, &config)
            .unwrap_or_else(|| fkm::newton(&ev, &p, &q, &start, &config)),
        None => fkm::newton(&ev, &p, &q, &start, &config),
        Some(r) => {
            let config = RedundantConfig::quantisation(m, a.motor_sigma);
            let config = if a.no_gate {
                config.without_chi2_gate()
            } else {
                config
            };
            fkm::redundant(&ev, &p, &q, r, &start, &config)
        }
    };
    match solved {
        Ok(s) => print_json(&fkm::json(&ev, &q, readings.as_deref(), &s), a.compact),
        Err(e) => {
            let mut v = error_json(&e);
            // Neither root is the model's: both still shown, as for a solution.
            if closed
                && matches!(e, pkm::Error::OtherAssemblyMode { .. })
                && let Some(Ok(roots)) = fkm::roots(&ev, &p, &q)
            {
                v["error"]["roots"] = serde_json::json!(roots);
            }
            print_json(&v, a.compact);
            return Err(ExitCode::FAILURE);
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}
