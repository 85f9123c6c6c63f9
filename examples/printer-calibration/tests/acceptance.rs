//! Issue 24's acceptance on 20 simulated printers (seeds 1..=20): the full 10-slot model with
//! its tolerances as priors, probe noise 0.01 mm, caliper noise 0.02 mm, judged by the true
//! nozzle position at 500 targets over the print volume (z 0..100 mm).

use printer_calibration::scenarios::{Campaign, Outcome, run};
use printer_calibration::{Printer, mean_error_unrotated, targets, tolerance};

const SEEDS: std::ops::RangeInclusive<u64> = 1..=20;

fn campaigns() -> Vec<Campaign> {
    SEEDS
        .map(|seed| run(seed).unwrap_or_else(|e| panic!("seed {seed}: simulation failed: {e}")))
        .collect()
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The best six-slot subset's mean error over the seeds (which tower's angle is held).
fn best_six(campaigns: &[Campaign], six: fn(&Campaign) -> [f64; 3]) -> f64 {
    (0..3)
        .map(|k| mean(campaigns.iter().map(|c| six(c)[k])))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_printer_campaigns_meet_the_acceptance() {
    let campaigns = campaigns();
    let mm = 1e3;
    println!(
        "seed  nominal   7-map   7-six(best)  37-map  37-six(best)  7+dist  37+dist (mean 3-D error, mm)"
    );
    for (seed, c) in SEEDS.zip(&campaigns) {
        let min = |v: [f64; 3]| v.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{seed:>4} {:>8.4} {:>7.4} {:>12.4} {:>7.4} {:>13.4} {:>7.4} {:>8.4}",
            c.nominal * mm,
            c.seven.error * mm,
            min(c.seven_six) * mm,
            c.thirty_seven.error * mm,
            min(c.thirty_seven_six) * mm,
            c.seven_distances.error * mm,
            c.thirty_seven_distances.error * mm,
        );
    }
    let nominal = mean(campaigns.iter().map(|c| c.nominal));
    let seven = mean(campaigns.iter().map(|c| c.seven.error));
    let seven_six = best_six(&campaigns, |c| c.seven_six);
    let thirty_seven = mean(campaigns.iter().map(|c| c.thirty_seven.error));
    let thirty_seven_six = best_six(&campaigns, |c| c.thirty_seven_six);
    let seven_d = mean(campaigns.iter().map(|c| c.seven_distances.error));
    let thirty_seven_d = mean(campaigns.iter().map(|c| c.thirty_seven_distances.error));
    println!(
        "mean {:>8.4} {:>7.4} {:>12.4} {:>7.4} {:>13.4} {:>7.4} {:>8.4}",
        nominal * mm,
        seven * mm,
        seven_six * mm,
        thirty_seven * mm,
        thirty_seven_six * mm,
        seven_d * mm,
        thirty_seven_d * mm
    );
    // What remains is mostly the frame's rotation about z, which no measurement here sees.
    let unrotated = |outcome: fn(&Campaign) -> &Outcome| {
        mean(SEEDS.zip(&campaigns).map(|(seed, c)| {
            let fit = outcome(c).fit.as_ref().expect("calibrated");
            mean_error_unrotated(&c.printer, &fit.params, &targets(seed)).expect("reachable")
        }))
    };
    println!(
        "without the rotation about z no measurement sees: 7 points {:.4} mm, 37 points {:.4} mm, 37 + distances {:.4} mm",
        unrotated(|c| &c.seven) * mm,
        unrotated(|c| &c.thirty_seven) * mm,
        unrotated(|c| &c.thirty_seven_distances) * mm
    );
    let seven = seven * mm;
    let seven_six = seven_six * mm;
    let (thirty_seven, thirty_seven_six) = (thirty_seven * mm, thirty_seven_six * mm);
    for (seed, c) in SEEDS.zip(&campaigns) {
        assert!(
            c.seven.fit.is_ok(),
            "seed {seed}: 7 points refused: {:?}",
            c.seven.fit
        );
        assert!(
            c.seven.error < c.nominal,
            "seed {seed}: 7 points no better than nominal"
        );
        assert!(
            c.thirty_seven.error <= c.nominal,
            "seed {seed}: 37 points worse than nominal"
        );
    }
    assert!(
        seven <= seven_six,
        "7 points: {seven} mm against the six-slot fit's {seven_six} mm"
    );
    assert!(
        thirty_seven <= thirty_seven_six,
        "37 points: {thirty_seven} mm against the six-slot fit's {thirty_seven_six} mm"
    );
    let names = printer_calibration::printer::PARAM_NAMES;
    let mut worst_rod = 0.0f64;
    for (seed, c) in SEEDS.zip(&campaigns) {
        for outcome in [&c.seven_distances, &c.thirty_seven_distances] {
            let fit = outcome
                .fit
                .as_ref()
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            for i in 1..=3 {
                let name = format!("rod[{i}]");
                let s = names.iter().position(|n| *n == name).expect("rod slot");
                let (lo, hi) = tolerance(&name).expect("rods have a tolerance");
                let off = fit.params[s] - c.printer.truth[s];
                worst_rod = worst_rod.max(off.abs());
                assert!(
                    off.abs() <= 0.5 * (hi - lo),
                    "seed {seed}: {name} off by {:.4} mm",
                    off * mm
                );
            }
        }
    }
    println!("worst rod error with distances: {:.4} mm", worst_rod * mm);
    let _ = Printer::nominal();
}
