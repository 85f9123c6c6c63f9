//! `pkm-sim`: the main command. For now it prints the compiled H4 model's summary and evaluates
//! it at the poses of the paper's simulated move (Marquet et al., ICRA 2002, section 4).

use pkm::robots::h4;
use std::process::ExitCode;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), pkm::Error> {
    let p = h4::Params::<f64>::nominal();
    println!("pkm: compiled model `h4` (robots/h4.robot)");
    println!("  pose ({} dof): {}", h4::N, h4::POSE_NAMES.join(", "));
    println!("  joints: {}", h4::JOINT_NAMES.join(", "));
    for s in &h4::SENSORS {
        println!(
            "  sensor `{}`: reading = {} x measured, resolution {:.6e} {} ({:.1} counts/rev), weight {}",
            s.name,
            s.ratio,
            s.resolution,
            s.unit,
            std::f64::consts::TAU / s.resolution,
            s.weight
        );
    }
    println!("  calibratable parameters ({} slots):", h4::PARAM_SLOTS);
    for (name, v) in h4::PARAM_NAMES.iter().zip(p.to_array()) {
        println!("    {name:<6} = {:>8.3} mm", v * 1e3);
    }
    println!("  generated functions (op counts after CSE | before CSE; add, mul, div, call):");
    for (name, after, before) in h4::OP_COUNTS {
        println!("    {name:<22} {after:?} | {before:?}");
    }

    let poses = [
        ("home", h4::Pose::new(0.0, 0.0, -0.400, 0.0)),
        ("x_i (move start)", h4::Pose::new(0.0, 0.0, -0.500, 0.0)),
        ("x_f (move end)", h4::Pose::new(0.100, -0.100, -0.400, 0.2)),
    ];
    for (label, x) in poses {
        let q = h4::ikm(&p, &x)?;
        let r = h4::rkm(&p, &x, &q);
        let jac = h4::jacobians(&p, &x, &q)?;
        let tej = h4::tej(&p, &x, &q)?;
        let qd = q.to_vector().map(f64::to_degrees);
        println!(
            "\n{label}: x = ({:.3} m, {:.3} m, {:.3} m, {:.3} rad)",
            x.x, x.y, x.z, x.theta
        );
        println!(
            "  q (deg)          = [{:.4}, {:.4}, {:.4}, {:.4}]",
            qd[0], qd[1], qd[2], qd[3]
        );
        println!("  gripper reading  = {:.6} rad (= 4 theta)", r.gripper);
        let j = jac.j;
        println!(
            "  dtheta/dq        = [{:.4}, {:.4}, {:.4}, {:.4}]",
            j[(3, 0)],
            j[(3, 1)],
            j[(3, 2)],
            j[(3, 3)]
        );
        println!("  TEJ = M+ (4 x 5):");
        for i in 0..4 {
            let row: Vec<String> = (0..5).map(|k| format!("{:>8.4}", tej[(i, k)])).collect();
            println!("    [{}]", row.join(" "));
        }
    }
    Ok(())
}
