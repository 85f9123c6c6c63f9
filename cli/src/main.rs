//! `pkmc`: check, expand, count and evaluate parallel-robot model files.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use pkmc::eval::Evaluator;
use pkmc::model::{Source, summary};
use pkmc::{ops, params};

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
            let fail = |kind: &str, message: String| {
                print(&serde_json::json!({"error": {"kind": kind, "message": message}}));
                ExitCode::FAILURE
            };
            let src = Source::read(&model, None).map_err(|e| fail("io", e))?;
            let (m, kin) = src.compile().map_err(|d| fail("model", d))?;
            let x = params::parse_pose(&m, &pose).map_err(|e| fail("usage", e))?;
            let p = params::parse_params(&m, &spec).map_err(|e| fail("usage", e))?;
            let ev = Evaluator::new(m, kin);
            match ev.evaluate(&p, &x) {
                Ok(e) => print(&ev.to_json(&e)),
                Err(e) => {
                    print(&e.to_json());
                    return Err(ExitCode::FAILURE);
                }
            }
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
