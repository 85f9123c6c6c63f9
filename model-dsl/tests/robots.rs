//! Every model file in robots/ compiles.

#[test]
fn h4_compiles() {
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/h4.robot"))
        .expect("read h4.robot");
    match pkm_dsl::compile(&src) {
        Ok(m) => {
            assert_eq!(m.name, "h4");
            assert_eq!(m.pose.len(), 4);
            assert_eq!(m.chains.len(), 4);
            assert_eq!(m.param_slots, 17);
            assert_eq!(m.sensors.len(), 1);
            assert_eq!(m.sensors[0].ratio, 4.0);
            assert!((m.sensors[0].resolution - 2.0 * std::f64::consts::PI / 14400.0).abs() < 1e-18);
        }
        Err(d) => panic!("{}", d.render("h4.robot", &src)),
    }
}

#[test]
fn trailing_doc_comments_and_semicolons_after_blocks_are_accepted() {
    let src = "robot r;\npose { z: length; };\nchain 1 {\n    actuator q prismatic;\n    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = 0.5 m;\n    branch max;\n    /// nothing follows this comment in the chain\n};\n/// nor this one\n";
    if let Err(d) = pkm_dsl::compile(src) {
        panic!("{}", d.render("r.robot", src));
    }
}
