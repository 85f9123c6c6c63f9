//! The worked example: one simulated printer calibrated from 7 and 37 probe points, with and
//! without the distances of a printed hexagon; the result as a Klipper configuration excerpt.
//!
//! ```text
//! cargo run --release -p printer-calibration -- [--seed N] [--out DIR]
//! ```
//!
//! `--out DIR` also writes the 37-point campaign with the hexagon as files for `pkmc
//! calibrate` (`probes.csv`, `distances.csv`) and the printer's true geometry (`truth.toml`).

use std::path::PathBuf;
use std::process::ExitCode;

use pkm::calibration::Observation;
use pkm::calibration::data::distances::write_distances;
use pkm::calibration::data::{Columns, write_observations};
use pkm::params_file::format_slots;
use printer_calibration::scenarios::{Outcome, run};
use printer_calibration::{
    Model, Pattern, Printer, klipper_config, printed_distances, printer, probe,
};

/// The firmware's nominal endstop position (m) in the printed configuration.
const POSITION_ENDSTOP: f64 = 0.3;

fn main() -> ExitCode {
    match main_inner() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn main_inner() -> Result<(), String> {
    let mut seed = 7u64;
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--seed" => {
                let v = args.next().ok_or("--seed needs a value")?;
                seed = v
                    .parse()
                    .map_err(|_| format!("--seed: `{v}` is not a whole number"))?;
            }
            "--out" => out = Some(args.next().ok_or("--out needs a directory")?.into()),
            other => {
                return Err(format!(
                    "unknown argument `{other}` (use --seed N, --out DIR)"
                ));
            }
        }
    }
    let campaign = run(seed).map_err(|e| format!("simulation failed: {e}"))?;
    let mm = 1e3;
    println!("printer {seed}: true geometry (change from nominal):");
    for (s, name) in printer::PARAM_NAMES.iter().enumerate() {
        let (unit, k) = display(name);
        let change = campaign.printer.truth[s] - Printer::nominal()[s];
        println!("  {name:<10} {:+9.4} {unit}", change * k);
    }
    println!(
        "\nmean 3-D nozzle error over {} targets (print volume r 75 mm, z 0..100 mm):",
        printer_calibration::TARGETS
    );
    println!(
        "  nominal geometry                  {:.4} mm",
        campaign.nominal * mm
    );
    let line = |label: &str, o: &Outcome| match &o.fit {
        Ok(_) => println!("  {label:<33} {:.4} mm", o.error * mm),
        Err(e) => println!("  {label:<33} refused: {e}"),
    };
    line("7 points, 10 slots with priors", &campaign.seven);
    let best = |v: [f64; 3]| v.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "  7 points, firmware's six slots    {:.4} mm (best held angle)",
        best(campaign.seven_six) * mm
    );
    line("37 points, 10 slots with priors", &campaign.thirty_seven);
    println!(
        "  37 points, firmware's six slots   {:.4} mm",
        best(campaign.thirty_seven_six) * mm
    );
    line("7 points + 15 distances", &campaign.seven_distances);
    line("37 points + 15 distances", &campaign.thirty_seven_distances);
    if let Ok(fit) = &campaign.seven.fit {
        println!("\nthe 7-point fit's report:");
        println!(
            "{}",
            fit.calibration.identifiability.render(&|s| {
                let (u, k) = display(s);
                (u.to_owned(), k)
            })
        );
    }
    if let Ok(fit) = &campaign.thirty_seven_distances.fit {
        println!(
            "\nheld-out check of the 37 points + distances: weighted rms {:.3} fitted, {:.3} nominal ({} folds)",
            fit.check.fitted_rms, fit.check.start_rms, fit.check.folds
        );
        println!(
            "\nto copy into printer.cfg (from 37 points and the distances; nominal position_endstop {} mm):\n",
            POSITION_ENDSTOP * mm
        );
        print!("{}", klipper_config(&fit.params, POSITION_ENDSTOP));
    }
    if let Some(dir) = out {
        write_files(&campaign.printer, seed, &dir)?;
    }
    Ok(())
}

/// A slot's display unit: degrees for the tower angles, millimetres for the rest.
fn display(name: &str) -> (&'static str, f64) {
    if name.starts_with("angle") {
        ("deg", 180.0 / std::f64::consts::PI)
    } else {
        ("mm", 1e3)
    }
}

/// The 37-point campaign with the hexagon, as `pkmc calibrate` reads it.
fn write_files(printer: &Printer, seed: u64, dir: &std::path::Path) -> Result<(), String> {
    let sim = |e: pkm::Error| format!("simulation failed: {e}");
    let mut observations: Vec<Observation> =
        probe(printer, Pattern::ThirtySeven, seed).map_err(sim)?;
    let (marks, distances) = printed_distances(printer, observations.len(), seed).map_err(sim)?;
    observations.extend(marks);
    let ids: Vec<String> = (1..=observations.len()).map(|i| i.to_string()).collect();
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create `{}`: {e}", dir.display()))?;
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("cannot write `{}`: {e}", path.display()))
    };
    let comment = format!(
        "printer-calibration --seed {seed}: rows 1-37 the firmware's carriage heights (m) where\n\
         the probe touched the bed (z = 0, sigma 0.01 mm), rows 38-44 the corners and the centre\n\
         of a printed hexagon (nothing measured: distances.csv measures them)"
    );
    write(
        "probes.csv",
        write_observations(&Columns::of(&Model::new()), &observations, &comment),
    )?;
    write(
        "distances.csv",
        write_distances(
            &distances,
            &ids,
            "calipers on the printed hexagon (m): 3 diameters, 6 sides, 6 centre to corner; a, b: rows of probes.csv",
        ),
    )?;
    let truth = format_slots(
        <printer::Robot as pkm::ParallelRobot<f64, 3, 0>>::NAME,
        &printer::PARAM_NAMES,
        &printer.truth,
        &format!("The true geometry of simulated printer {seed} (SI units: m, rad)."),
    )
    .map_err(|e| format!("cannot write the true parameters: {e}"))?;
    write("truth.toml", truth)?;
    println!(
        "\nwrote {}/probes.csv, distances.csv and truth.toml",
        dir.display()
    );
    Ok(())
}
