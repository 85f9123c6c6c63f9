//! The stand-in of a model has the model's public shape: for every robot of robots/, the
//! stand-in built from its text compiles and declares the same pose, joints, sensors and
//! parameters as the model itself.

use pkm_codegen::emit::stand_in::{Shape, shape_of, stand_in_source};
use pkm_dsl::ir::Model;

/// The shape the model's generated module exposes, read from its IR.
fn public_shape(m: &Model) -> Shape {
    Shape {
        name: Some(m.name.clone()),
        pose: m
            .pose
            .iter()
            .map(|v| (v.name.clone(), v.kind == pkm_dsl::ir::PoseKind::Angle))
            .collect(),
        dependent: m
            .dependent_coordinates()
            .map(|(_, v)| (v.name.clone(), v.kind == pkm_dsl::ir::PoseKind::Angle))
            .collect(),
        joints: m.chains.iter().map(|c| c.joint_name.clone()).collect(),
        sensors: m.sensors.iter().map(|s| s.name.clone()).collect(),
        params: m.params.iter().map(|p| (p.name.clone(), p.len)).collect(),
        points: m
            .params
            .iter()
            .filter(|p| p.element == pkm_dsl::ir::ParamElement::Point)
            .map(|p| p.name.clone())
            .collect(),
        frame: m.orientation().map(|f| f.body.clone()),
        dynamics: m.inertia.gravity.is_some(),
    }
}

#[test]
fn the_stand_in_of_every_robot_has_its_public_shape() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).expect("robots/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "robot") {
            continue;
        }
        let source = std::fs::read_to_string(&path).expect("model text");
        let real = pkm_dsl::compile(&source).expect("the model compiles");
        let text = stand_in_source(&shape_of(&source)).expect("a pose");
        let stand_in = pkm_dsl::compile(&text).unwrap_or_else(|d| {
            panic!(
                "{}: stand-in\n{text}\n{}",
                path.display(),
                d.render("<stand-in>", &text)
            )
        });
        assert_eq!(
            public_shape(&stand_in),
            public_shape(&real),
            "{}",
            path.display()
        );
        pkm_codegen::pipeline::kinematics(&stand_in).expect("the stand-in's IKM solves");
        seen += 1;
    }
    assert!(seen >= 5, "{seen} robots");
}

#[test]
fn a_model_broken_after_its_declarations_keeps_its_shape() {
    let source = "robot tri;\npose { x: length; y: length; phi: angle; }\nparam L[3] = 1 m;\nchain i in 1..3 {\n    actuator theta revolute;\n    closure distance([0 m, 0 m, 0 m], [x, y, 0 m]) = 1 deg;\n    branch +;\n    sensor elbow in 2 { measures theta; resolution 1 deg; }\n}\n";
    assert!(pkm_dsl::compile(source).is_err());
    let shape = shape_of(source);
    assert_eq!(shape.joints, ["theta1", "theta2", "theta3"]);
    assert_eq!(shape.sensors, ["elbow2"]);
    assert_eq!(shape.params, [("L".to_string(), Some(3))]);
    let text = stand_in_source(&shape).expect("a pose");
    let m = pkm_dsl::compile(&text).expect("the stand-in compiles");
    assert_eq!((m.pose.len(), m.chains.len(), m.sensors.len()), (3, 3, 1));
}

#[test]
fn no_pose_no_stand_in() {
    assert_eq!(stand_in_source(&shape_of("robot r;\nchain 1 { }")), None);
}

/// A parameter written as the name of a constant list has the constant's form: the points of
/// Gough-Stewart's `b[6]` moved into `const B6` still give a stand-in with `b` as points.
#[test]
fn a_point_parameter_through_a_constant_keeps_its_shape() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/gough_stewart.robot");
    let original = std::fs::read_to_string(path).expect("model text");
    let start = original.find("param b[6] = [").expect("b[6] written out");
    // The list, then its tolerance clause up to the `;` (kept on the param).
    let close = start + original[start..].find("\n]").expect("its end") + 2;
    let end = close + original[close..].find(';').expect("its `;`") + 1;
    let list = &original[start + "param b[6] = ".len()..close];
    let clause = &original[close..end - 1];
    let source = format!(
        "{}const B6 = {list};\nparam b[6] = B6{clause};{}",
        &original[..start],
        &original[end..]
    );
    let real = pkm_dsl::compile(&source).expect("the model compiles");
    let shape = shape_of(&source);
    assert!(
        shape.points.contains(&"b".to_string()),
        "{:?}",
        shape.points
    );
    let stand_in = pkm_dsl::compile(&stand_in_source(&shape).expect("a pose")).expect("compiles");
    assert_eq!(public_shape(&stand_in), public_shape(&real));
}
