//! Acceptance checks of the main job's calibration section (issue 11, item 5), on a few draws.

use pkm::robots::h4;
use pkm_sim::calibration_study::{StudyConfig, run_h4_study, theta_rms};
use pkm_sim::errors::ErrorDraw;
use pkm_sim::experiment::table2_grid;
use pkm_sim::progress::Progress;
use pkm_sim::rng::Rng;

#[test]
fn tracker_calibration_reaches_a_tenth_of_a_millimetre_on_the_table2_grid() {
    let mut rng = Rng::new(2002);
    let draws: Vec<ErrorDraw> = (0..4)
        .map(|_| ErrorDraw::sample::<h4::Robot, 4, 1>(&mut rng))
        .collect();
    let grid = table2_grid();
    let study = StudyConfig::default();
    let (plan, results) =
        run_h4_study(&draws, &grid, &study, 2002, &Progress::hidden()).expect("pose selection");
    assert_eq!(plan.tracker.len(), 50);
    let (mut norm, mut theta) = (0.0, 0.0);
    for (k, r) in results.iter().enumerate() {
        let cal = r.tracker.as_ref().expect("tracker calibration");
        for (law, t) in cal.tables.iter().enumerate() {
            assert_eq!(
                cal.converged[law],
                grid.len(),
                "draw {k}: every location held"
            );
            norm += t.rows[4].mean;
            theta += theta_rms(t, cal.converged[law]);
        }
        assert!(r.rich.is_ok(), "draw {k}: h4_rich self-calibration");
        assert!(r.gripper.is_ok(), "draw {k}: gripper self-calibration");
    }
    let cases = (2 * results.len()) as f64;
    let (norm, theta) = (norm / cases, theta / cases);
    println!(
        "tracker calibration, {cases} cases: x-y-z norm average {norm:.4} mm, theta rms {theta:.5} deg"
    );
    assert!(norm <= 0.1, "x-y-z norm average {norm} mm");
    assert!(theta <= 0.01, "theta rms {theta} deg");
}
