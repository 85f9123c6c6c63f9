//! The certified regions against 10^6 samples per robot, over the whole declared pose space
//! at the default settings: no sample in a certified box is unreachable, out of range or near a
//! singularity (and none in a refused box is reachable), and the certified volume is at least
//! half of the sampled regular volume, for H4 and the Delta.
//!
//! `cargo test -p pkm-tests --test certified_maps -- --nocapture` prints the figures.

use pkm::analysis::{FigureConfig, MapModel, Summary, Sweep, sample_map};
use pkm::calibration::RobotModel;
use pkm::robots::{delta, h4};
use pkm_codegen::certify::{Certifier, CertifyConfig, PoseBox};
use pkm_sim::workspace_study::check_boxes;

fn check(model: &dyn MapModel, source: &str, name: &str, points: usize) {
    let config = FigureConfig::default();
    let sweep = Sweep::new(&model.robot(), &[], &[], points).expect("declared ranges");
    let map = sample_map(model, &sweep, &config, &|_| {});
    let summary = Summary::of(&map);
    let (m, kin) = pkm_codegen::pipeline::front_end(source, name).expect("model compiles");
    let certifier = Certifier::new(&m, &kin, &m.nominal_slots(), &CertifyConfig::default())
        .expect("a certifier");
    let (lo, hi) = sweep.region();
    let c = certifier.certify(&PoseBox::new(lo, hi), &|_| {});
    let boxes = check_boxes(&map, &c);
    let share = c.certified_volume / summary.regular_volume;
    println!(
        "{name}: {} samples, regular {:.4} of the region; certified {:.4} of the region ({share:.3} of the sampled regular volume) in {} boxes to depth {}; {} samples in certified boxes, {} not regular; {} in refused boxes, {} reachable",
        summary.samples,
        summary.regular_volume / summary.region_volume,
        c.certified_fraction(),
        c.boxes_evaluated,
        c.depth,
        boxes.in_certified,
        boxes.certified_contradicted,
        boxes.in_refused,
        boxes.refused_contradicted
    );
    assert!(summary.samples >= 1_000_000);
    assert!(boxes.in_certified > 0 && boxes.in_refused > 0, "{boxes:?}");
    assert_eq!(boxes.certified_contradicted, 0, "{boxes:?}");
    assert_eq!(boxes.refused_contradicted, 0, "{boxes:?}");
    assert!(
        share >= 0.5,
        "{name}: certified {share:.3} of the sampled regular volume"
    );
}

#[test]
fn h4_certified_boxes_hold_at_a_million_samples() {
    check(
        &RobotModel::<h4::Robot, 4, 1>::new(),
        include_str!("../../robots/h4.robot"),
        "h4",
        32,
    );
}

#[test]
fn delta_certified_boxes_hold_at_a_million_samples() {
    check(
        &RobotModel::<delta::Robot, 3, 1>::new(),
        include_str!("../../robots/delta.robot"),
        "delta",
        100,
    );
}
