//! [`Conservative`]: a robot with generated dynamics, without gravity and friction, for the
//! energy check (a conservative system coasts with `T` constant; under gravity a robot without
//! torque falls out of its workspace within the 1 s of the check).
//!
//! Its kinematics are `Rb`'s to the bit; its dynamics are `Rb`'s generated terms with the
//! weight removed (the forces at zero velocity, which are the weight alone: the velocity
//! terms are quadratic in the rates) and zero potential and friction, closed by the same
//! [`pkm::dynamics::Configuration`] as the generated robots.

use nalgebra::{SMatrix, SVector};
use pkm::Error;
use pkm::dynamics::{Configuration, DynamicsTerms};
use std::marker::PhantomData;

/// The robot `Rb` with its gravity and friction removed.
#[derive(Clone, Copy, Debug)]
pub struct Conservative<Rb>(PhantomData<fn() -> Rb>);

crate::delegate_kinematics!(
    Conservative,
    DynamicsTerms<f64, N, R>,
    params = Rb::Params,
    nominal = Rb::nominal(),
    |p| *p
);

crate::dynamics_at!(
    Conservative,
    DynamicsTerms<f64, N, R>,
    at = Configuration::<Self, f64, N, R>::new,
    potential = no_potential
);

impl<Rb, const N: usize, const R: usize> DynamicsTerms<f64, N, R> for Conservative<Rb>
where
    Rb: DynamicsTerms<f64, N, R>,
{
    crate::delegate_to! { Rb, |p| p;
        fn closure_acceleration(
            x: &SVector<f64, N>,
            q: &SVector<f64, N>,
            xd: &SVector<f64, N>,
            qd: &SVector<f64, N>,
        ) -> SVector<f64, N>;
        fn inertia_blocks(x: &SVector<f64, N>, q: &SVector<f64, N>) -> [SMatrix<f64, N, N>; 3];
    }

    fn inertial_forces(
        p: &Self::Params,
        x: &SVector<f64, N>,
        q: &SVector<f64, N>,
        xd: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let rest = SVector::zeros();
        let (hx, hq) = Rb::inertial_forces(p, x, q, xd, qd);
        let (wx, wq) = Rb::inertial_forces(p, x, q, &rest, &rest);
        (hx - wx, hq - wq)
    }

    fn gravity_potential(_: &Self::Params, _: &SVector<f64, N>, _: &SVector<f64, N>) -> f64 {
        0.0
    }

    fn friction_coefficients(_: &Self::Params) -> (SVector<f64, N>, SVector<f64, N>) {
        (SVector::zeros(), SVector::zeros())
    }
}

/// The potential of a robot without gravity: zero at every finite pose.
fn no_potential<P, const N: usize>(
    _: &P,
    x: &SVector<f64, N>,
    q: &SVector<f64, N>,
) -> Result<f64, Error> {
    pkm::linalg::check_finite("pose", x)?;
    pkm::linalg::check_finite("joints", q)?;
    Ok(0.0)
}

/// The check that the weight is all of the forces at rest: `Rb`'s `ParallelRobot` is used
/// only through [`Conservative`]'s delegation.
#[cfg(test)]
mod tests {
    use super::*;
    use pkm::ParallelRobot;
    use pkm::dynamics::RobotDynamics;
    use pkm::robots::h4;

    #[test]
    fn at_rest_a_conservative_robot_needs_no_torque() {
        let p = h4::Params::<f64>::nominal();
        let x = SVector::<f64, 4>::new(0.05, -0.02, -0.45, 0.1);
        let q = <Conservative<h4::Robot> as ParallelRobot<f64, 4, 1>>::ikm(&p, &x).unwrap();
        let rest = SVector::zeros();
        let tau = Conservative::<h4::Robot>::inverse_dynamics(&p, &x, &q, &rest, &rest).unwrap();
        assert!(tau.amax() < 1e-12, "{tau}");
        let weight = h4::Robot::inverse_dynamics(&p, &x, &q, &rest, &rest).unwrap();
        assert!(
            weight.amax() > 0.1,
            "the real robot needs torque against gravity: {weight}"
        );
    }
}
