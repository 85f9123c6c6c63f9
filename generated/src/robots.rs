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

crate::parallel_robot!(pub mod h4 = "robots/h4.robot");
crate::parallel_robot!(pub mod delta = "robots/delta.robot");
crate::parallel_robot!(pub mod linear_delta = "robots/linear_delta.robot");
crate::parallel_robot!(pub mod gough_stewart = "robots/gough_stewart.robot");
crate::parallel_robot!(pub mod h4_rich = "robots/h4_rich.robot");
