//! `pkm-sim`: the main command.
//!
//! `pkm-sim reproduce [--out DIR] [--seed N] [--draws N] [--quick] [--threads N]` reproduces the paper's
//! simulation (Figures 11-13) and accuracy experiment (Tables 2-3) on the compiled H4 model,
//! adds the Cartesian controller, a Monte Carlo over error draws and a richer sensor set, and
//! writes a markdown report with CSV and SVG files. `pkm-sim summary` prints the compiled model.
//! `pkm-sim campaign` writes a simulated calibration data set ([`pkm_sim::campaign`]).

use nalgebra::SVector;
use pkm::fkm::RedundantFkmConfig;
use pkm::robots::{h4, h4_rich};
use pkm_sim::calibration_report;
use pkm_sim::calibration_study::{StudyConfig, StudyError, run_h4_study};
use pkm_sim::equilibrium::Law;
use pkm_sim::errors::ErrorDraw;
use pkm_sim::experiment::{
    LawAccuracy, Measurement, MonteCarlo, accuracy, h4_estimators, monte_carlo, table2_grid,
};
use pkm_sim::generic::{RunError, run};
use pkm_sim::parallel::PoolError;
use pkm_sim::parameters::length_parameter_lines;
use pkm_sim::plant::SensorModel;
use pkm_sim::progress::Progress;
use pkm_sim::report::{
    Csv, Report, WriteError, error_line, law_row, run_csv, run_figure, spread, table3_csv,
    table3_markdown,
};
use pkm_sim::rng::Rng;
use pkm_sim::scenario::{Move, Timing, simulate};
use pkm_sim::stats::{ROWS, Table3};
use pkm_sim::svg::FigureError;
use pkm_sim::tracking::{self, TrackingError};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

struct Options {
    out: PathBuf,
    seed: u64,
    draws: usize,
    robot: String,
    /// Worker threads of the experiments (`None`: one per core).
    threads: Option<usize>,
}

const USAGE: &str = "usage: pkm-sim reproduce [--robot NAME|robots/NAME.robot] [--out DIR] [--seed N] [--draws N] [--quick] [--threads N]\n       pkm-sim summary\n       pkm-sim campaign [--robot h4|gough_stewart] [--seed N] [--poses K] [--out FILE.csv]\n\nrobots: h4 (default: the paper's experiment), h4_rich, delta, linear_delta, gough_stewart";

/// The robots compiled into `pkm::robots`, by the stem of their model file.
const ROBOTS: [&str; 5] = ["h4", "h4_rich", "delta", "linear_delta", "gough_stewart"];

/// A bad command line: printed before the usage, exit code 2.
#[derive(Debug, thiserror::Error)]
enum UsageError {
    #[error("{0} needs a value")]
    MissingValue(&'static str),
    #[error("{option}: {source}")]
    NotANumber {
        option: &'static str,
        source: std::num::ParseIntError,
    },
    #[error("--threads: at least 1")]
    NoThreads,
    #[error(
        "`{0}` is not a compiled robot; the robots of robots/ are {robots}. A new model is added with one `parallel_robot!` line in generated/src/robots.rs",
        robots = ROBOTS.join(", ")
    )]
    NotARobot(String),
    #[error("unknown option `{0}`")]
    UnknownOption(String),
}

/// Why a command failed: printed as `error: ...`, exit code 1.
#[derive(Debug, thiserror::Error)]
enum Error {
    #[error("unknown command `{0}`\n{USAGE}")]
    UnknownCommand(String),
    #[error("no experiment for `{0}`")]
    NoExperiment(String),
    /// A run of scenario 1 (`title` names it).
    #[error("{title}: {source}")]
    Scenario {
        title: &'static str,
        source: pkm::Error,
    },
    #[error("{title}: {source}")]
    ScenarioFigure {
        title: &'static str,
        source: FigureError,
    },
    #[error("calibration: {0}")]
    CalibrationFigure(#[source] FigureError),
    #[error("workspace maps: {0}")]
    Workspace(#[from] pkm_sim::workspace_report::SectionError),
    #[error(transparent)]
    Summary(#[from] pkm::Error),
    #[error(transparent)]
    Pool(#[from] PoolError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Tracking(#[from] TrackingError),
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The command and its options; `None` for `--help`.
fn parse(args: &[String]) -> Result<Option<(String, Options)>, UsageError> {
    let mut it = args.iter();
    let cmd = it.next().cloned().unwrap_or_else(|| "reproduce".into());
    let mut o = Options {
        out: PathBuf::from("report"),
        seed: 2002,
        draws: 100,
        robot: "h4".into(),
        threads: None,
    };
    while let Some(a) = it.next() {
        let mut value = |name| it.next().cloned().ok_or(UsageError::MissingValue(name));
        let number = |option| move |source| UsageError::NotANumber { option, source };
        match a.as_str() {
            "--out" => o.out = PathBuf::from(value("--out")?),
            "--seed" => o.seed = value("--seed")?.parse().map_err(number("--seed"))?,
            "--draws" => o.draws = value("--draws")?.parse().map_err(number("--draws"))?,
            "--quick" => o.draws = 4,
            "--threads" => {
                let n: usize = value("--threads")?.parse().map_err(number("--threads"))?;
                if n == 0 {
                    return Err(UsageError::NoThreads);
                }
                o.threads = Some(n);
            }
            "--robot" => {
                let v = value("--robot")?;
                // `robots/delta.robot`, `delta.robot` or `delta`.
                let stem = std::path::Path::new(&v)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                if !ROBOTS.contains(&stem.as_str()) {
                    return Err(UsageError::NotARobot(v));
                }
                o.robot = stem;
            }
            "-h" | "--help" => return Ok(None),
            other => return Err(UsageError::UnknownOption(other.to_owned())),
        }
    }
    Ok(Some((cmd, o)))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("campaign") {
        return match pkm_sim::campaign::main(&args[1..]) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        };
    }
    let (cmd, opts) = match parse(&args) {
        Ok(Some(v)) => v,
        Ok(None) => {
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("error: {e}");
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    let result = match cmd.as_str() {
        "reproduce" => pkm_sim::parallel::with_threads(opts.threads, || reproduce_robot(&opts))
            .map_err(Error::from)
            .and_then(|r| r),
        "summary" => summary().map_err(Error::from),
        other => Err(Error::UnknownCommand(other.to_owned())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `pkm-sim reproduce` for the chosen robot.
fn reproduce_robot(opts: &Options) -> Result<(), Error> {
    let generic = match opts.robot.as_str() {
        "h4" | "h4_rich" => return reproduce(opts),
        // The dynamic simulation (Figure 11's move, computed torque against the PID laws) on
        // each robot's generated dynamics.
        "delta" => run::<pkm::robots::delta::Robot, 3, 1>(
            &opts.out,
            opts.seed,
            opts.draws,
            Some(tracking::section::<pkm::robots::delta::Robot, 3, 1>),
        ),
        "linear_delta" => run::<pkm::robots::linear_delta::Robot, 3, 1>(
            &opts.out,
            opts.seed,
            opts.draws,
            Some(tracking::section::<pkm::robots::linear_delta::Robot, 3, 1>),
        ),
        "gough_stewart" => run::<pkm::robots::gough_stewart::Robot, 6, 2>(
            &opts.out,
            opts.seed,
            opts.draws,
            Some(tracking::section::<pkm::robots::gough_stewart::Robot, 6, 2>),
        ),
        other => return Err(Error::NoExperiment(other.to_owned())),
    };
    Ok(generic?)
}

fn summary() -> Result<(), pkm::Error> {
    let p = h4::Params::<f64>::nominal();
    println!(
        "compiled model `h4` (robots/h4.robot): {} dof ({}), joints {}",
        h4::N,
        h4::POSE_NAMES.join(", "),
        h4::JOINT_NAMES.join(", ")
    );
    for s in &h4::SENSORS {
        println!(
            "  sensor `{}`: reading = {} x measured, resolution {:.4e} {}",
            s.name, s.ratio, s.resolution, s.unit
        );
    }
    // H4's parameters are all lengths (robots/h4.robot).
    for line in length_parameter_lines::<h4::Robot, 4, 1>() {
        println!("  {line}");
    }
    for (name, after, before) in h4::OP_COUNTS {
        println!("  {name:<22} ops after CSE {after:?}, before {before:?} (add, mul, div, call)");
    }
    let x = h4::Pose::new(0.1, -0.1, -0.4, 0.2);
    let q = h4::ikm(&p, &x)?;
    println!(
        "  ikm(0.1, -0.1, -0.4, 0.2) = {:?} deg",
        q.to_vector().map(f64::to_degrees).as_slice()
    );
    Ok(())
}

/// What every section of the H4 report shares: the models, the plant, the estimators, the
/// error draws and the Table 2 grid.
struct H4Setup {
    seed: u64,
    nominal: h4::Params<f64>,
    /// The erroneous robot of scenarios 1 and 2 (draw 1).
    real: h4::Params<f64>,
    timing: Timing,
    measurement: Measurement,
    est: RedundantFkmConfig<f64, 4, 1>,
    est_rich: RedundantFkmConfig<f64, 4, 4>,
    draws: Vec<ErrorDraw>,
    grid: Vec<SVector<f64, 4>>,
}

/// The H4 of the dynamic simulations: the generated dynamics from robots/h4.robot's inertial
/// data (the figures of docs/h4.md section 5; `pkm_sim::lumped` is their hand-written
/// reference).
type H4Dynamic = h4::Robot;

impl H4Setup {
    /// The parameters of the plant and of the controllers' model for `geometry` (the inertial
    /// data are the model file's constants).
    fn dynamic(&self, geometry: &h4::Params<f64>) -> h4::Params<f64> {
        *geometry
    }
}

impl H4Setup {
    fn new(o: &Options) -> Self {
        let nominal = h4::Params::<f64>::nominal();
        let (est, est_rich) = h4_estimators();
        let mut rng = Rng::new(o.seed);
        let draws: Vec<ErrorDraw> = (0..o.draws.max(1))
            .map(|_| ErrorDraw::sample::<h4::Robot, 4, 1>(&mut rng))
            .collect();
        let real = draws[0].apply::<h4::Robot, 4, 1>(&nominal);
        Self {
            seed: o.seed,
            nominal,
            real,
            timing: Timing::default(),
            measurement: Measurement::default(),
            est,
            est_rich,
            draws,
            grid: table2_grid(),
        }
    }
}

/// The workspace maps of H4 and the Delta (`pkm_sim::workspace_report`).
fn workspace_section(rep: &mut Report) -> Result<(), Error> {
    let (text, mut files) = pkm_sim::workspace_report::section(&rep.dir)?;
    rep.md(&text);
    rep.files.append(&mut files);
    Ok(())
}

/// The H4 report, one section after the other.
fn reproduce(o: &Options) -> Result<(), Error> {
    let started = Instant::now();
    let mut rep = Report::new(&o.out)?;
    let setup = H4Setup::new(o);
    println!(
        "pkm-sim reproduce: H4 (robots/h4.robot), seed {}, {} error draws, output {}",
        o.seed,
        setup.draws.len(),
        o.out.display()
    );
    rep.md("# Redundant sensors on H4: reproduction of Marquet et al., ICRA 2002\n");
    run_parameters(&mut rep, &setup);
    scenario1(&mut rep, &setup)?;
    computed_torque_section(&mut rep, &setup)?;
    let acc = scenario2(&mut rep, &setup)?;
    let (mc, mc_rich) = monte_carlo_section(&mut rep, &setup)?;
    sensor_sets(&mut rep, &mc, &mc_rich);
    calibration_section(&mut rep, &setup, &mc)?;
    workspace_section(&mut rep)?;
    comparison_with_the_paper(&mut rep, &acc);
    rep.md(DISCUSSION);
    let _ = writeln!(
        rep.markdown,
        "\nRun time: {:.1} s. Files: {}.",
        started.elapsed().as_secs_f64(),
        rep.files.join(", ")
    );
    rep.finish_and_announce(started)?;
    Ok(())
}

/// What the paper calls H4's parameters with a tolerance, in the order of its section 4. It
/// calls the 550 mm parallelogram links "arms" (L_i) and the 300 mm motor links "fore arms"
/// (l_i), the reverse of the usual names (docs/h4.md section 2.7, item 7); the ranges follow
/// the paper's links.
const PAPER_NAMES: [(&str, &str); 4] = [
    ("L", "arms L_i (the 550 mm parallelograms)"),
    ("l", "fore arms l_i (the 300 mm motor links)"),
    ("R", "radius R_i (motor positions)"),
    ("d", "nacelle sizes d_i"),
];

/// Run parameters: seed, timing, error ranges, dynamics, sensors and measurement noise.
fn run_parameters(rep: &mut Report, s: &H4Setup) {
    let H4Setup {
        seed,
        timing,
        measurement,
        draws,
        ..
    } = s;
    // The model file's inertial data in the lumped form of docs/h4.md section 5 (the generated
    // mass matrix and torques equal that form's: tests/tests/dynamics.rs).
    let dynamics = &pkm_sim::lumped::Dynamics::h4();
    let mut params = String::new();
    let _ = writeln!(
        params,
        "Generated by `pkm-sim reproduce --seed {} --draws {}` (robots/h4.robot, robots/h4_rich.robot).\n",
        *seed,
        draws.len()
    );
    let _ = writeln!(params, "## Run parameters\n");
    let _ = writeln!(
        params,
        "- seed {}; Monte Carlo draws N = {}",
        *seed,
        draws.len()
    );
    let _ = writeln!(
        params,
        "- control period {} ms, plant integration step {} ms (RK4), joint loop bandwidth {:.0} Hz (PID: kp = m w^2, kd = 2 m w, ki = kp w / 10 on the nominal joint inertia)",
        timing.control_period * 1e3,
        timing.sim_step * 1e3,
        timing.bandwidth / std::f64::consts::TAU
    );
    let _ = writeln!(
        params,
        "- geometric errors, uniform per chain (the paper's ranges, section 4):"
    );
    for (name, paper_name) in PAPER_NAMES {
        // The ranges are robots/h4.robot's tolerances, the same for every chain.
        let first = format!("{name}[1]");
        let tolerance = h4::PARAM_NAMES
            .iter()
            .position(|n| *n == first)
            .and_then(|slot| h4::PARAM_TOLERANCES.get(slot).copied().flatten());
        if let Some((lo, hi)) = tolerance {
            let _ = writeln!(
                params,
                "  - `{name}[i]` {:+.1} .. {:+.1} mm: the paper's {paper_name}",
                lo * 1e3,
                hi * 1e3,
            );
        }
    }
    let _ = writeln!(
        params,
        "- the erroneous robot of scenarios 1 and 2 (draw 1): {}",
        draws[0].describe().join(", ")
    );
    let _ = writeln!(
        params,
        "- dynamics (robots/h4.robot inertial data, the placeholders of docs/h4.md section 5, in its lumped form): arm inertia {:.4} kg m^2, arm gravity {:.3} N m, nacelle mass {:.2} kg, nacelle rotational inertia {:.2e} kg m^2, viscous friction {} N m s/rad",
        dynamics.arm_inertia[0],
        dynamics.arm_gravity[0],
        dynamics.platform_inertia[0],
        dynamics.platform_inertia[3],
        dynamics.viscous[0]
    );
    let _ = writeln!(
        params,
        "- sensors: motor encoders {} counts/rev when quantised; gripper encoder 14 400 counts/rev on the tool axis (4 theta); telemeters (rich set) 1 um",
        (std::f64::consts::TAU / SensorModel::QUANTISED.motor_resolution).round()
    );
    let _ = writeln!(
        params,
        "- external measurement noise (scenario 2): {} mm on x, y, z, {} deg on theta (Gaussian)",
        measurement.position_sigma * 1e3,
        measurement.angle_sigma.to_degrees()
    );
    rep.md(&format!("\n{params}"));
}

/// Scenario 1: the move of Figures 11-13 under each law, exact and quantised sensors.
fn scenario1(rep: &mut Report, s: &H4Setup) -> Result<(), Error> {
    let H4Setup { timing, est, .. } = s;
    println!("scenario 1: the 0.2 s move of Figures 11-13 ...");
    let mv = figure11_move();
    let (nominal, real) = (&s.dynamic(&s.nominal), &s.dynamic(&s.real));
    let cases: [(&str, &str, Law, bool); 4] = [
        (
            "fig11_joint_ideal",
            "Joint PD, ideal robot (paper Figure 11)",
            Law::Joint,
            false,
        ),
        (
            "fig12_joint_erroneous",
            "Joint PD, robot with geometric errors (paper Figure 12)",
            Law::Joint,
            true,
        ),
        (
            "fig13_redundant_erroneous",
            "Redundant-sensor control, robot with errors (paper Figure 13)",
            Law::Redundant,
            true,
        ),
        (
            "cartesian_erroneous",
            "Cartesian control on the redundant FKM, robot with errors (beyond the paper)",
            Law::Cartesian,
            true,
        ),
    ];
    let mut s1 = String::from(
        "## Scenario 1: the move of Figures 11-13\n\nThe 0.2 s fifth-degree move from (0, 0, -500 mm, 0) to (100, -100, -400 mm, 0.2 rad), then a 1.0 s hold; the plant is the dynamic model above, started at rest where each law holds the start pose. Errors are true pose minus desired pose.\n\n| case | static error at 1.2 s, exact sensors | static error at 1.2 s, quantised sensors | fallbacks |\n|---|---|---|---|\n",
    );
    let mut runs_csv = Csv::new(&["case", "ex_m", "ey_m", "ez_m", "etheta_rad"]);
    for (file, title, law, erroneous) in cases {
        let robot = if erroneous { real } else { nominal };
        let simulate_with = |sensors| {
            simulate::<H4Dynamic, 4, 1>(law, nominal, robot, sensors, timing, &mv, est)
                .map_err(|source| Error::Scenario { title, source })
        };
        let exact = simulate_with(SensorModel::IDEAL)?;
        let quant = simulate_with(SensorModel::QUANTISED)?;
        let svg =
            run_figure(title, &exact).map_err(|source| Error::ScenarioFigure { title, source })?;
        rep.write(&format!("{file}.svg"), &svg)?;
        rep.write(&format!("{file}.csv"), &run_csv(&exact))?;
        let _ = writeln!(
            s1,
            "| {title} ([svg]({file}.svg), [csv]({file}.csv)) | {} | {} | {} |",
            error_line(&exact.final_error()),
            error_line(&quant.final_error()),
            exact.fallbacks + quant.fallbacks
        );
        let errors = exact.final_error().map(|v| format!("{v:e}"));
        runs_csv.row(std::iter::once(file.to_string()).chain(errors.iter().cloned()));
        println!("  {title}: {}", error_line(&exact.final_error()));
    }
    rep.write("scenario1_static_errors.csv", &runs_csv.finish())?;
    s1.push_str("\nAs in the paper: without geometric errors the joint PD has no static error (Figure 11); with them a millimetre-level static error remains while the joints are on target (Figure 12); the redundant-sensor control lowers the theta error and leaves x, y, z nearly unchanged (Figure 13). Quantised sensors leave the static errors within a few counts of the exact-sensor figures.\n");
    rep.md(&format!("\n{s1}"));
    Ok(())
}

/// The move of Figures 11-13: 0.2 s from (0, 0, -500 mm, 0) to (100, -100, -400 mm, 0.2 rad),
/// then a 1 s hold.
fn figure11_move() -> Move<4> {
    Move {
        from: SVector::<f64, 4>::new(0.0, 0.0, -0.5, 0.0),
        to: SVector::<f64, 4>::new(0.1, -0.1, -0.4, 0.2),
        duration: 0.2,
        hold: 1.0,
    }
}

/// Beyond the paper: computed-torque control against the PID laws on the move of Figure 11.
fn computed_torque_section(rep: &mut Report, s: &H4Setup) -> Result<(), Error> {
    println!("computed torque: the move of Figure 11 ...");
    let started = Instant::now();
    let body = tracking::section::<H4Dynamic, 4, 1>(
        rep,
        "computed_torque",
        &s.dynamic(&s.nominal),
        &s.dynamic(&s.real),
        &s.timing,
        &figure11_move(),
        &s.est,
    )?;
    println!("  (6 runs in {:.1} s)", started.elapsed().as_secs_f64());
    rep.md(&format!(
        "\n## Beyond the paper: computed-torque control\n\nThe move of Figure 11 under each PID law alone and with the computed-torque feed-forward `tau_ff = ID(q_d, qd_d, qdd_d)` along the desired trajectory (`pkm::control::ComputedTorque`; inverse dynamics of the controller's model, the dynamics generated from robots/h4.robot's inertial data, with the nominal geometry), exact sensors. Peak errors are the largest translation-error norm and the largest |theta error| during the 0.2 s move; static errors are at the end of the 1 s hold. On the erroneous robot (draw 1) the feed-forward comes from the nominal geometry.\n\n{body}"
    ));
    Ok(())
}

/// Scenario 2: Tables 2 and 3 on the erroneous robot; the per-law accuracy, for the comparison.
fn scenario2(rep: &mut Report, s: &H4Setup) -> Result<Vec<LawAccuracy>, Error> {
    let H4Setup {
        seed,
        nominal,
        real,
        measurement,
        est,
        grid,
        ..
    } = s;
    println!("scenario 2: the 625 locations of Table 2 ...");
    let mut mrng = Rng::new(*seed ^ 0x7ab1e3);
    let acc = accuracy::<h4::Robot, 1>(nominal, real, grid, &Law::ALL, est, measurement, &mut mrng);
    let tables: Vec<(Law, Table3)> = acc.iter().map(|a| (a.law, a.table)).collect();
    let mut s2 = String::from(
        "## Scenario 2: the accuracy experiment of Tables 2 and 3\n\nEach of the 625 locations of Table 2 (theta = nacelle angle -30..+30 deg, step 15) is reached and held by each controller on the erroneous robot (draw 1); the resting pose is the controller's quasi-static equilibrium (validated against the dynamic simulation by `cargo test -p pkm-sim`), measured with the noise above. Statistics as in Table 3; the paper's experimental values beside ours.\n",
    );
    s2.push_str(&table3_markdown(&tables));
    let failures: usize = acc.iter().map(|a| a.failures).sum();
    let _ = writeln!(
        s2,
        "\nEquilibria that failed to converge: {failures} of {}.",
        grid.len() * acc.len()
    );
    let mut per_loc = Csv::new(&[
        "law",
        "x_mm",
        "y_mm",
        "z_mm",
        "theta_deg",
        "ex_mm",
        "ey_mm",
        "ez_mm",
        "etheta_deg",
    ]);
    // Millimetres and degrees: location to 0.1, error to 1e-6.
    let display = |v: [f64; 4], digits: usize| {
        let d = [v[0] * 1e3, v[1] * 1e3, v[2] * 1e3, v[3].to_degrees()];
        d.map(|c| format!("{c:.digits$}"))
    };
    for a in &acc {
        for (x, e) in grid.iter().zip(&a.errors) {
            let name = a.law.name().to_string();
            per_loc.row(
                std::iter::once(name)
                    .chain(display((*x).into(), 1))
                    .chain(display(*e, 6)),
            );
        }
    }
    rep.write("scenario2_locations.csv", &per_loc.finish())?;
    rep.write(
        "scenario2_table3.csv",
        &table3_csv(
            &tables
                .iter()
                .map(|(l, t)| (l.name().to_string(), *t))
                .collect::<Vec<_>>(),
        ),
    )?;
    rep.md(&format!("\n{s2}"));
    Ok(acc)
}

/// The Monte Carlo over the error draws, with both sensor sets.
fn monte_carlo_section(rep: &mut Report, s: &H4Setup) -> Result<(MonteCarlo, MonteCarlo), Error> {
    let H4Setup {
        seed,
        measurement,
        est,
        est_rich,
        draws,
        grid,
        ..
    } = s;
    let progress = Progress::new("monte carlo", 2 * draws.len());
    let mc = monte_carlo::<h4::Robot, 1>(draws, grid, est, measurement, *seed, &progress);
    let mc_rich =
        monte_carlo::<h4_rich::Robot, 4>(draws, grid, est_rich, measurement, *seed, &progress);
    drop(progress);
    let mut s3 = format!(
        "## Monte Carlo: {} robots with independent error draws\n\nMean ± standard deviation over the draws of each Table 3 statistic (625 locations each).\n\n",
        draws.len()
    );
    let mut csv = Csv::new(&["sensor_set", "law", "row", "statistic", "mean", "std"]);
    for (set, m) in [
        ("h4 (gripper encoder, as the paper)", &mc),
        ("h4_rich (gripper + 3 telemeters)", &mc_rich),
    ] {
        let _ = writeln!(
            s3,
            "**{set}**\n\n| | statistic | joint | redundant | cartesian |\n|---|---|---:|---:|---:|"
        );
        for (r, row) in ROWS.iter().enumerate() {
            for (c, col) in [(0, "average"), (2, "sum of squares")] {
                let line = law_row(&format!("{row} | {col}"), |l| {
                    let tabs: Vec<Table3> = m.tables.iter().map(|t| t[l]).collect();
                    let sp = spread(&tabs, r, c);
                    let set = set.split(' ').next().unwrap_or(set);
                    let (mean, std) = (sp.0.to_string(), sp.1.to_string());
                    csv.row([set, Law::ALL[l].name(), row, col, &mean, &std]);
                    sp
                });
                let _ = writeln!(s3, "{line}");
            }
        }
        let _ = writeln!(s3, "\nEquilibria that failed: {}.\n", m.failures);
    }
    rep.write("montecarlo.csv", &csv.finish())?;
    rep.md(&format!("\n{s3}"));
    Ok((mc, mc_rich))
}

/// Beyond the paper: what the richer sensor set buys, law by law.
fn sensor_sets(rep: &mut Report, mc: &MonteCarlo, mc_rich: &MonteCarlo) {
    let norm_mean = |m: &MonteCarlo, l: usize| {
        spread(&m.tables.iter().map(|t| t[l]).collect::<Vec<_>>(), 4, 0).0
    };
    let theta_ss = |m: &MonteCarlo, l: usize| {
        spread(&m.tables.iter().map(|t| t[l]).collect::<Vec<_>>(), 3, 2).0
    };
    let mut s4 = String::from(
        "## Beyond the paper: a richer sensor set\n\nThe paper concludes that more sensors on the passive joints would raise accuracy on all axes. `robots/h4_rich.robot` is the same geometry with three base-mounted telemeters to the nacelle centre in addition to the gripper encoder (weight 100 in the error mapping). Mean over the draws:\n\n| law | x-y-z norm, average (mm): h4 | h4_rich | change | theta sum of squares (deg^2): h4 | h4_rich |\n|---|---:|---:|---:|---:|---:|\n",
    );
    for (l, law) in Law::ALL.iter().enumerate() {
        let (a, b) = (norm_mean(mc, l), norm_mean(mc_rich, l));
        let _ = writeln!(
            s4,
            "| {} | {:.3} | {:.3} | {:+.1} % | {:.2} | {:.2} |",
            law.name(),
            a,
            b,
            100.0 * (b - a) / a,
            theta_ss(mc, l),
            theta_ss(mc_rich, l)
        );
    }
    rep.md(&format!("\n{s4}"));
}

/// Beyond the paper: calibration, and the accuracy with the identified parameters.
fn calibration_section(rep: &mut Report, s: &H4Setup, mc: &MonteCarlo) -> Result<(), Error> {
    let H4Setup {
        seed, draws, grid, ..
    } = s;
    let study = StudyConfig::default();
    let progress = Progress::new("calibration", draws.len());
    let (_, calibrations) = run_h4_study(draws, grid, &study, *seed, &progress)?;
    drop(progress);
    let section = calibration_report::render(&study, grid.len(), mc, &calibrations);
    let svg = section
        .svg
        .as_ref()
        .map_err(|e| Error::CalibrationFigure(e.clone()))?;
    rep.write("calibration.svg", svg)?;
    rep.write("calibration.csv", &section.csv)?;
    rep.md(&format!(
        "\n{}\n![Accuracy before and after calibration](calibration.svg)\n",
        section.markdown
    ));
    Ok(())
}

/// The figures of scenario 2 that the discussion quotes, measured in this run.
fn comparison_with_the_paper(rep: &mut Report, acc: &[LawAccuracy]) {
    let (j, r) = (&acc[0].table, &acc[1].table);
    let ss_cut = 100.0 * (1.0 - r.rows[3].sum_sq / j.rows[3].sum_sq);
    let mut worst_xyz: f64 = 0.0;
    for row in 0..3 {
        for col in 0..4 {
            let (a, b) = (j.rows[row].get(col), r.rows[row].get(col));
            worst_xyz = worst_xyz.max((b - a).abs() / a.abs().max(1e-12));
        }
    }
    let _ = writeln!(
        rep.markdown,
        "\n## Comparison with the paper\n\nIn this run (scenario 2, draw 1) the redundant-sensor control cuts the theta sum of squares by {ss_cut:.1} % (the paper's experiment: 44.6 %, 231 -> 128 deg^2), moves the theta bias from {:.3} to {:.3} deg (paper: -0.32 -> 0.02 deg), and changes every x, y, z statistic by at most {:.1} % (the paper: 'no change for the others dof').\n",
        j.rows[3].mean,
        r.rows[3].mean,
        100.0 * worst_xyz
    );
}

const DISCUSSION: &str = "\
- **What matches.** Joint control of the ideal robot has no static error; with geometric errors the joints reach their targets while the nacelle does not (millimetres); the redundant-sensor control removes most of the theta error (bias and sum of squares) while x, y and z stay close to joint control (the figures above), which is the paper's claim for Figure 13 and Table 3.\n\
- **Why the numbers differ.** The paper's Table 3 is an experiment on the real prototype: its errors are the prototype's actual (unknown) geometric errors plus elasticity, backlash and the vision system's own calibration error, and its x, y, z statistics may include offsets of the measurement system's own calibration (the paper reports a -6.4 mm mean on y). Here the errors are drawn in the ranges of the paper's *simulation* (section 4), the model is rigid and the measurement noise is small and unbiased, so our x, y, z errors are set by the drawn link errors alone (mostly z, through the 550 mm parallelograms) and our theta improvement is larger than the experiment's: at equilibrium the residual theta error is about e_joint / (1 + |j|^2), with |j|^2 between about 10 and 20 on this geometry (row theta of J), whereas on the prototype the unmodelled errors the encoder cannot see remain.\n\
- **Geometry.** The prototype's dimensions are not published; the geometry is docs/h4.md section 3.2 (proposed), so absolute figures are illustrative.\n\
- **Cartesian control** (the paper's conclusion) also corrects x, y and z as far as the sensors observe them; with the gripper alone it mainly improves theta, with the telemeters all axes.\n";
