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

/// A point parameter and an array of points: one slot per coordinate, named as in
/// `PARAM_NAMES`, their nominal values in SI, and each coordinate a leaf of the closures.
#[test]
fn point_parameters_have_one_slot_per_coordinate() {
    use pkm_dsl::ir::{Expr, ParamElement};
    let src = "robot r;\npose { x: length; z: length; }\nparam l = 200 mm;\nparam c = [1 mm, 2 mm, 3 mm];\nparam b[2] = [[-150 mm, 0 mm, 0 mm], [150 mm, 0 mm, 5 mm]];\nchain i in 1..2 {\n    actuator q revolute;\n    let B = b[i] + c.x * ex + l * [cos(q), 0, -sin(q)];\n    closure distance([x, 0 mm, z], B) = 400 mm + b[i].z;\n    branch +;\n}\n";
    let m = pkm_dsl::compile(src).unwrap_or_else(|d| panic!("{}", d.render("r.robot", src)));
    assert_eq!(m.param_slots, 10);
    let names: Vec<String> = m
        .params
        .iter()
        .flat_map(|p| (0..p.nominal.len()).map(|k| p.slot_name(k)))
        .collect();
    assert_eq!(
        names,
        [
            "l", "c.x", "c.y", "c.z", "b[1].x", "b[1].y", "b[1].z", "b[2].x", "b[2].y", "b[2].z"
        ]
    );
    let elements: Vec<ParamElement> = m.params.iter().map(|p| p.element).collect();
    assert_eq!(
        elements,
        [
            ParamElement::Scalar,
            ParamElement::Point,
            ParamElement::Point
        ]
    );
    assert_eq!(m.params[2].nominal, [-0.15, 0.0, 0.0, 0.15, 0.0, 0.005]);
    assert_eq!(m.params[2].slot_position(4), (Some(1), Some(1)));
    // Chain 2's elbow reads l, c.x and b[2] (its x and z), its closure length b[2].z.
    let slots = |e: &Expr| {
        let mut found = Vec::new();
        e.for_each_leaf(&mut |leaf| {
            if let Expr::Param(k) = leaf {
                found.push(*k);
            }
        });
        found.sort_unstable();
        found
    };
    let chain = &m.chains[1];
    let elbow: Vec<Vec<usize>> = chain.closure_b.iter().map(|e| slots(e)).collect();
    assert_eq!(elbow, [vec![0, 1, 7], vec![8], vec![0, 9]]);
    assert_eq!(slots(&chain.closure_length), [9]);
}
