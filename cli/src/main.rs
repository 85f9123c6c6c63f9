//! `pkmc`: check, expand, count, evaluate and calibrate parallel-robot model files.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use pkmc::eval::{Evaluator, error_json};
use pkmc::model::{Source, summary};
use pkmc::{calibrate, emit_c, ops, params};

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
    /// error), or a one-line summary.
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
    /// singular Jacobian) are printed as a JSON error object, with exit code 1.
    Eval {
        /// The model file (`.robot`).
        model: PathBuf,
        /// Pose values, comma-separated, in SI units (m, rad), in the model's pose order.
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// `nominal`, optionally followed by overrides `NAME=VALUE` (`l[2]=0.31`, or `l=0.31`
        /// for every element), or all parameter slots as plain numbers.
        #[arg(long, default_value = "nominal", allow_hyphen_values = true)]
        params: String,
        /// Print JSON on one line.
        #[arg(long)]
        compact: bool,
    },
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
}

/// Exit code of `pkmc calibrate` on any error (as for a usage error: nothing was done).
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
            println!("{}", summary(&src, &m, &kin));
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
                None => print!("{code}"),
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
                println!("{:#}", ops::json(&m.name, &counts));
            } else {
                print!("{}", ops::table(&m.name, &counts));
            }
        }
        Command::Eval {
            model,
            pose,
            params: spec,
            compact,
        } => {
            let print = |v: &serde_json::Value| {
                if compact {
                    println!("{v}");
                } else {
                    println!("{v:#}");
                }
            };
            let fail = |kind: &str, message: &dyn std::fmt::Display| {
                let message = message.to_string();
                print(&serde_json::json!({"error": {"kind": kind, "message": message}}));
                ExitCode::FAILURE
            };
            let src = Source::read(&model, None).map_err(|e| fail("io", &e))?;
            let (m, kin) = src.compile().map_err(|d| fail("model", &d))?;
            let x = params::parse_pose(&m, &pose).map_err(|e| fail("usage", &e))?;
            let p = params::parse_params(&m, &spec).map_err(|e| fail("usage", &e))?;
            let ev = Evaluator::new(m, kin);
            match ev.evaluate(&p, &x) {
                Ok(e) => print(&ev.to_json(&e)),
                Err(e) => {
                    print(&error_json(&e));
                    return Err(ExitCode::FAILURE);
                }
            }
        }
        Command::Calibrate {
            model,
            data,
            out,
            start,
            fixed,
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
            };
            let (report, output) = calibrate::run(&request).map_err(|e| failed(&e))?;
            // Written before anything is printed, so that a failed write prints only its error.
            if let Some((path, text)) = &output {
                write_whole(path, text)
                    .map_err(|e| failed(&format!("cannot write `{}`: {e}", path.display())))?;
            }
            print!("{report}");
            if let Some((path, _)) = output {
                println!("wrote {}", path.display());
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
            println!("wrote {} and {}", h.display(), c.display());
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
