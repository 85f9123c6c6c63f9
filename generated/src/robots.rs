//! The robots of `robots/`, compiled by [`parallel_robot!`](crate::parallel_robot) at build time.
//!
//! ```
//! use pkm::robots::h4;
//!
//! let p = h4::Params::<f64>::nominal();            // calibratable geometry, SI units
//! let x = h4::Pose::new(0.1, -0.1, -0.4, 0.2);     // m, m, m, rad
//! let q = h4::ikm(&p, &x)?;                        // Joints: q1..q4 in rad
//! let r = h4::rkm(&p, &x, &q);                     // Readings: gripper = 4 theta
//! let jac = h4::jacobians(&p, &x, &q)?;            // jx, jq and j = jx^-1 jq
//! let tej = h4::tej(&p, &x, &q)?;                  // M+ (4 x 5)
//! assert!((r.gripper - 0.8).abs() < 1e-12);
//! assert!((q.q2.to_degrees() - 36.8090).abs() < 1e-4);
//! assert!((jac.j[(3, 2)] - 2.9898).abs() < 1e-4);
//! assert_eq!(tej.ncols(), 5);
//! # Ok::<(), pkm::Error>(())
//! ```
//!
//! # Forward kinematics of the H4
//!
//! [`fkm`](crate::fkm::fkm) by Newton from a start pose, back to the pose the motors came from:
//!
//! ```
//! use pkm::fkm::{fkm, FkmConfig};
//! use pkm::robots::h4;
//! use pkm::ParallelRobot;
//!
//! let p = h4::Params::<f64>::nominal();
//! let x = h4::Pose::new(0.05, -0.02, -0.41, 0.3).to_vector();
//! let q = <h4::Robot as ParallelRobot<f64, 4, 1>>::ikm(&p, &x)?;
//! let start = h4::Pose::new(0.0, 0.0, -0.4, 0.0).to_vector();
//! let sol = fkm::<h4::Robot, f64, 4, 1>(&p, &q, &start, &FkmConfig::default())?;
//! assert!((sol.pose - x).amax() < 1e-12);
//! assert!(sol.iterations <= 8);
//! # Ok::<(), pkm::Error>(())
//! ```
//!
//! # Control: the H4 with the redundant controller
//!
//! A quasi-static "real" H4 whose forearm 1 is 5 mm too long, driven by the
//! redundant controller built on the nominal model. The plant is a unit
//! inertia per joint, integrated at 1 kHz; the real pose is the FKM of the
//! real geometry, the gripper reading its RKM.
//!
//! ```
//! use pkm::control::{Mode, PidGains, RedundantPd};
//! use pkm::fkm::{fkm, FkmConfig};
//! use pkm::nalgebra::SVector;
//! use pkm::robots::h4;
//! use pkm::ParallelRobot;
//!
//! type H4 = h4::Robot;
//! let nominal = h4::Params::<f64>::nominal();
//! let mut real = nominal;
//! real.L[0] += 0.005;
//!
//! // Triple closed-loop pole at 10 Hz for a joint inertia of 0.02 kg m^2.
//! let (inertia, w) = (0.02, 2.0 * std::f64::consts::PI * 10.0);
//! let gains = PidGains::uniform(3.0 * inertia * w * w, inertia * w.powi(3), 3.0 * inertia * w);
//! let mut ctl = RedundantPd::<H4, f64, 4, 1>::new(nominal, gains);
//!
//! let x_d = h4::Pose::new(0.05, -0.05, -0.40, 0.2).to_vector();
//! let still = SVector::<f64, 4>::zeros();
//! let mut q = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&nominal, &x_d)?;
//! let mut q_dot = SVector::<f64, 4>::zeros();
//! let mut x = x_d;
//! let dt = 1e-3;
//! for _ in 0..3000 {
//!     x = fkm::<H4, f64, 4, 1>(&real, &q, &x, &FkmConfig::default())?.pose;
//!     let r = <H4 as ParallelRobot<f64, 4, 1>>::rkm(&real, &x, &q);
//!     let cmd = ctl.step(&x_d, &still, &q, Some(&r), dt)?;
//!     assert_eq!(cmd.status.mode, Mode::Redundant);
//!     q_dot += cmd.torque * (dt / inertia);
//!     q += q_dot * dt;
//! }
//! // Joint control would leave the nacelle at FKM_real(IKM_nominal(x_d)).
//! let q_d = <H4 as ParallelRobot<f64, 4, 1>>::ikm(&nominal, &x_d)?;
//! let x_joint = fkm::<H4, f64, 4, 1>(&real, &q_d, &x_d, &FkmConfig::default())?.pose;
//! let (e_joint, e_red) = ((x_joint[3] - x_d[3]).abs(), (x[3] - x_d[3]).abs());
//! assert!(e_red < 0.3 * e_joint, "theta error {e_red} vs joint control {e_joint}");
//! # Ok::<(), pkm::Error>(())
//! ```

crate::parallel_robot!(pub mod h4 = "robots/h4.robot");
crate::parallel_robot!(pub mod delta = "robots/delta.robot");
crate::parallel_robot!(pub mod linear_delta = "robots/linear_delta.robot");
crate::parallel_robot!(pub mod gough_stewart = "robots/gough_stewart.robot");
crate::parallel_robot!(pub mod h4_rich = "robots/h4_rich.robot");
crate::parallel_robot!(pub mod helical_delta = "robots/helical_delta.robot");
crate::parallel_robot!(pub mod elbow_3rrr = "robots/elbow_3rrr.robot");
crate::parallel_robot!(pub mod tricept = "robots/tricept.robot");
crate::parallel_robot!(pub mod three_prs = "robots/three_prs.robot");
