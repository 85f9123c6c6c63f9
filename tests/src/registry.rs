//! The test registry: every robot of `pkm::robots` listed once, in
//! [`for_every_robot!`](crate::for_every_robot), with its test workspace and the settings of the
//! shared tests (its [`Entry`] constant). The battery (tests/tests/battery.rs), robustness, FKM
//! and control tests iterate over it, so a robot added here gets every one of them; its
//! reference tests (published values, independent geometry) stay in its own test file.

use nalgebra::{SVector, Vector3, Vector4, Vector6};

use crate::{DirectQ, Rng};

/// Poses per battery item ([`crate::draw`]).
pub const BATTERY_POSES: usize = 2000;
/// Finite-difference step of the battery (m for translations, rad for rotations and joints).
pub const BATTERY_STEP: f64 = 1e-6;

/// Offsets of the battery items from [`Entry::battery_seed`]: item `k` draws its poses from
/// the seed `battery_seed + k` (offset 1 is the closure test of the robot's own file).
pub mod seed_offset {
    /// The closure test against the robot's independent model (in the robot's test file).
    pub const CLOSURE: u64 = 1;
    /// `J^-1` against central differences of the IKM.
    pub const INVERSE_JACOBIAN: u64 = 2;
    /// The sensor models: against the independent model (robot file) and central differences.
    pub const SENSORS: u64 = 3;
    /// The TEJ against the pseudo-inverse of `[I; H]`.
    pub const TEJ: u64 = 4;
    /// The f32 instantiation against the f64 one.
    pub const F32: u64 = 5;
}

/// The settings of one robot in the shared tests.
#[derive(Clone, Copy, Debug)]
pub struct Entry<const N: usize> {
    /// A pose uniform in the robot's test workspace (every pose of it is reachable).
    pub sample: fn(&mut Rng) -> SVector<f64, N>,
    /// The poses of the exact-readings redundant FKM test (tests/tests/fkm.rs): the workspace,
    /// or a box inside it.
    pub redundant_fkm_sample: fn(&mut Rng) -> SVector<f64, N>,
    /// Base seed of the battery items ([`seed_offset`]).
    pub battery_seed: u64,
    /// Seed of the FKM round trip.
    pub fkm_seed: u64,
    /// Seed of the exact-readings redundant FKM test.
    pub redundant_fkm_seed: u64,
    /// Whether the measured quantities depend on the motors directly.
    pub direct_q: DirectQ,
    /// Unit of the joints, as printed.
    pub joint_unit: &'static str,
}

impl<const N: usize> Entry<N> {
    /// The [`BATTERY_POSES`] poses of the battery item at `offset` ([`seed_offset`]).
    pub fn battery_poses(&self, offset: u64) -> impl Iterator<Item = SVector<f64, N>> + use<N> {
        crate::draw(self.battery_seed + offset, BATTERY_POSES, self.sample)
    }
}

/// H4: the ICRA 2002 paper's robot (robots/h4.robot).
pub const H4: Entry<4> = Entry {
    sample: h4_pose,
    redundant_fkm_sample: h4_pose,
    battery_seed: 30,
    fkm_seed: 0x4_f4b,
    redundant_fkm_seed: 1,
    direct_q: DirectQ::Independent("the gripper reads theta only"),
    joint_unit: "rad",
};

/// H4 with the gripper encoder and three telemeters (robots/h4_rich.robot).
pub const H4_RICH: Entry<4> = Entry {
    sample: h4_pose,
    redundant_fkm_sample: h4_pose,
    battery_seed: 40,
    fkm_seed: 0x4_71c4,
    redundant_fkm_seed: 5,
    direct_q: DirectQ::Independent("the gripper and the telemeters read the nacelle pose only"),
    joint_unit: "rad",
};

/// Rotary Delta (robots/delta.robot).
pub const DELTA: Entry<3> = Entry {
    sample: delta_pose,
    redundant_fkm_sample: delta_inner_pose,
    battery_seed: 0,
    fkm_seed: 0xde17a,
    redundant_fkm_seed: 2,
    direct_q: DirectQ::Depends,
    joint_unit: "rad",
};

/// Linear delta (robots/linear_delta.robot).
pub const LINEAR_DELTA: Entry<3> = Entry {
    sample: linear_delta_pose,
    redundant_fkm_sample: linear_delta_inner_pose,
    battery_seed: 10,
    fkm_seed: 0x11d,
    redundant_fkm_seed: 3,
    direct_q: DirectQ::Independent("the wire does not depend on the carriages directly"),
    joint_unit: "m",
};

/// Gough-Stewart platform (robots/gough_stewart.robot).
pub const GOUGH_STEWART: Entry<6> = Entry {
    sample: gough_stewart_pose,
    redundant_fkm_sample: gough_stewart_pose,
    battery_seed: 20,
    fkm_seed: 0x6057,
    redundant_fkm_seed: 4,
    direct_q: DirectQ::Independent("the telemeters do not depend on the legs directly"),
    joint_unit: "m",
};

/// The helical Delta: cranks on lead screws, every chain solved numerically
/// (robots/helical_delta.robot).
pub const HELICAL_DELTA: Entry<3> = Entry {
    sample: helical_delta_pose,
    redundant_fkm_sample: helical_delta_pose,
    battery_seed: 50,
    fkm_seed: 0x4e11,
    redundant_fkm_seed: 6,
    direct_q: DirectQ::Independent("the wire does not depend on the cranks directly"),
    joint_unit: "rad",
};

/// The elbow-actuated planar 3-RRR, its closure written with the law of cosines
/// (robots/elbow_3rrr.robot).
pub const ELBOW_3RRR: Entry<3> = Entry {
    sample: elbow_3rrr_pose,
    redundant_fkm_sample: elbow_3rrr_pose,
    battery_seed: 60,
    fkm_seed: 0x3_3a,
    redundant_fkm_seed: 7,
    direct_q: DirectQ::Independent("the base encoder reads the pose only"),
    joint_unit: "rad",
};

/// The Tricept-like robot: three UPS legs and a passive centre leg whose unknowns the
/// constraints solve (robots/tricept.robot).
pub const TRICEPT: Entry<3> = Entry {
    sample: tricept_pose,
    redundant_fkm_sample: tricept_pose,
    battery_seed: 70,
    fkm_seed: 0x7_1ce,
    redundant_fkm_seed: 8,
    direct_q: DirectQ::Independent("the centre leg's scale reads the pose only"),
    joint_unit: "m",
};

/// The 3-PRS head, its parasitic x, y, psi declared as dependent coordinates
/// (robots/three_prs.robot).
pub const THREE_PRS: Entry<3> = Entry {
    sample: three_prs_pose,
    redundant_fkm_sample: three_prs_pose,
    battery_seed: 80,
    fkm_seed: 0x3_9e5,
    redundant_fkm_seed: 9,
    direct_q: DirectQ::Depends,
    joint_unit: "m",
};

/// Calls `$tests!(name, module, N, R, entry)` once per robot of `pkm::robots`: `name` an
/// identifier for the generated test module, `module` the robot's path (its `Robot`, `Pose`,
/// `Joints`, `tej`, ...), `N` and `R` its pose and sensor counts, `entry` its [`Entry`].
///
/// To add a robot, add its [`Entry`] above and one line here (docs/architecture.md, "Tests").
#[macro_export]
macro_rules! for_every_robot {
    ($tests:ident) => {
        $tests! { h4, pkm::robots::h4, 4, 1, $crate::registry::H4 }
        $tests! { h4_rich, pkm::robots::h4_rich, 4, 4, $crate::registry::H4_RICH }
        $tests! { delta, pkm::robots::delta, 3, 1, $crate::registry::DELTA }
        $tests! { linear_delta, pkm::robots::linear_delta, 3, 1, $crate::registry::LINEAR_DELTA }
        $tests! { gough_stewart, pkm::robots::gough_stewart, 6, 2, $crate::registry::GOUGH_STEWART }
        $tests! { helical_delta, pkm::robots::helical_delta, 3, 1, $crate::registry::HELICAL_DELTA }
        $tests! { elbow_3rrr, pkm::robots::elbow_3rrr, 3, 1, $crate::registry::ELBOW_3RRR }
        $tests! { tricept, pkm::robots::tricept, 3, 1, $crate::registry::TRICEPT }
        $tests! { three_prs, pkm::robots::three_prs, 3, 1, $crate::registry::THREE_PRS }
    };
}

// ---------------------------------------------------------------------------------------------
// Test workspaces.

/// H4 (and h4_rich, same geometry): the Table 2 box of the ICRA 2002 paper ([`Rng::h4_pose`]).
pub fn h4_pose(rng: &mut Rng) -> Vector4<f64> {
    Vector4::from(rng.h4_pose())
}

/// Rotary Delta: the cylinder x^2 + y^2 <= (0.4 m)^2, z in [-1.2, -0.8] m (inside the
/// IRB 360's 1130 mm working diameter).
pub fn delta_pose(rng: &mut Rng) -> Vector3<f64> {
    in_cylinder(rng, 0.4, (-1.2, -0.8))
}

/// Rotary Delta, the box x, y in [-0.25, 0.25] m, z in [-1.2, -0.8] m inside its cylinder.
pub fn delta_inner_pose(rng: &mut Rng) -> Vector3<f64> {
    in_box(rng, 0.25, (-1.2, -0.8))
}

/// Linear delta: the print cylinder x^2 + y^2 <= (90 mm)^2, z in [0, 250] mm.
pub fn linear_delta_pose(rng: &mut Rng) -> Vector3<f64> {
    in_cylinder(rng, 0.09, (0.0, 0.25))
}

/// Linear delta, the box x, y in [-60, 60] mm, z in [5, 250] mm inside its cylinder: 5 mm
/// above the declared floor `z in 0 mm ..`, so a noisy estimate of an inner pose is not refused
/// as below it.
pub fn linear_delta_inner_pose(rng: &mut Rng) -> Vector3<f64> {
    in_box(rng, 0.06, (0.005, 0.25))
}

/// The helical Delta's test workspace: a cylinder of 30 mm radius, z from -280 to -240 mm
/// (each chain has two roots in its joint range there, the highest between 53 and 147 deg).
pub fn helical_delta_pose(rng: &mut Rng) -> Vector3<f64> {
    in_cylinder(rng, 0.03, (-0.28, -0.24))
}

/// The elbow-actuated 3-RRR's test workspace: the platform centre within 30 mm of the axis,
/// phi within 10 deg (the elbows between 78 and 115 deg).
pub fn elbow_3rrr_pose(rng: &mut Rng) -> Vector3<f64> {
    let disc = in_cylinder(rng, 0.03, (-1.0, 1.0));
    Vector3::new(disc[0], disc[1], 10f64.to_radians() * disc[2])
}

/// The Tricept's test workspace: the cylinder of 150 mm radius, z from 650 to 950 mm (the
/// centre leg tilted at most 13 deg).
pub fn tricept_pose(rng: &mut Rng) -> Vector3<f64> {
    in_cylinder(rng, 0.15, (0.65, 0.95))
}

/// The 3-PRS head's test workspace: z within 80 mm of the base plane's reference, both tilts
/// within 20 deg.
pub fn three_prs_pose(rng: &mut Rng) -> Vector3<f64> {
    let tilt = 20f64.to_radians();
    Vector3::new(
        rng.uniform(-0.08, 0.08),
        rng.uniform(-tilt, tilt),
        rng.uniform(-tilt, tilt),
    )
}

/// Gough-Stewart: [`Rng::gough_stewart_pose`].
pub fn gough_stewart_pose(rng: &mut Rng) -> Vector6<f64> {
    Vector6::from(rng.gough_stewart_pose())
}

/// Uniform in the vertical cylinder of radius `radius` (m) about the z axis, `z` in `[lo, hi)`
/// (rejection from the enclosing box).
fn in_cylinder(rng: &mut Rng, radius: f64, (lo, hi): (f64, f64)) -> Vector3<f64> {
    loop {
        let (x, y) = (rng.uniform(-radius, radius), rng.uniform(-radius, radius));
        if x * x + y * y <= radius * radius {
            return Vector3::new(x, y, rng.uniform(lo, hi));
        }
    }
}

/// Uniform in the box x, y in `[-half, half)`, z in `[lo, hi)`.
fn in_box(rng: &mut Rng, half: f64, (lo, hi): (f64, f64)) -> Vector3<f64> {
    Vector3::new(
        rng.uniform(-half, half),
        rng.uniform(-half, half),
        rng.uniform(lo, hi),
    )
}
