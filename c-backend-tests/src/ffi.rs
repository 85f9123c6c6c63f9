//! The C side's types (`NAME_error`, the status) and [`CRobot`], a safe call of every emitted
//! function with output buffers of the declared sizes. Each call pre-fills its outputs with
//! a sentinel, so a failure can be checked to leave them untouched.

#![allow(unsafe_code)]

use core::ffi::c_char;

/// `NAME_status` (a C enum: an `int`).
pub type Status = i32;

/// `NAME_error`, field for field.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct Error {
    /// The status again.
    pub status: Status,
    /// Chain (1-based).
    pub chain: usize,
    /// Unreachable's discriminant.
    pub discriminant: f64,
    /// Singular's condition.
    pub condition: f64,
    /// NonFinite's quantity.
    pub what: *const c_char,
    /// Iterations.
    pub iterations: usize,
    /// NotConverged's residual.
    pub residual: f64,
    /// OutOfRange's variable.
    pub variable: *const c_char,
    /// OutOfRange's value.
    pub value: f64,
    /// OtherAssemblyMode's variable outside its range (NULL when none).
    pub outside_variable: *const c_char,
    /// Its value.
    pub outside_value: f64,
    /// OtherAssemblyMode's joint mismatch.
    pub joint_mismatch: f64,
    /// Underflow's scale.
    pub scale: f64,
}

impl Default for Error {
    fn default() -> Self {
        Error {
            status: -1,
            chain: 0,
            discriminant: 0.0,
            condition: 0.0,
            what: core::ptr::null(),
            iterations: 0,
            residual: 0.0,
            variable: core::ptr::null(),
            value: 0.0,
            outside_variable: core::ptr::null(),
            outside_value: 0.0,
            joint_mismatch: 0.0,
            scale: 0.0,
        }
    }
}

impl Error {
    /// `what` as text ("" when NULL).
    pub fn what(&self) -> String {
        text(self.what)
    }
    /// `variable` as text.
    pub fn variable(&self) -> String {
        text(self.variable)
    }
    /// `outside_variable` as text.
    pub fn outside_variable(&self) -> String {
        text(self.outside_variable)
    }
}

/// A C string of the emitted tables (static, NUL-terminated) or "" for NULL.
fn text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the emitted functions only store pointers to their static string literals.
    unsafe { core::ffi::CStr::from_ptr(p) }
        .to_string_lossy()
        .into_owned()
}

/// The status of `pkm::Error` as the C enum numbers it (`None`: no C counterpart).
pub fn status_of(e: &pkm::Error) -> Option<Status> {
    Some(match e {
        pkm::Error::Unreachable { .. } => 1,
        pkm::Error::Singular { .. } => 2,
        pkm::Error::NonFinite { .. } => 3,
        pkm::Error::NotConverged { .. } => 4,
        pkm::Error::OutOfRange { .. } => 5,
        pkm::Error::OtherAssemblyMode { .. } => 6,
        pkm::Error::Underflow { .. } => 7,
        pkm::Error::BranchCondition { .. } => 8,
        _ => return None,
    })
}

/// A failed call: its error record, and whether every output kept its sentinel.
#[derive(Clone, Copy, Debug)]
pub struct Failure {
    /// The error record.
    pub error: Error,
    /// Whether the outputs were left untouched.
    pub untouched: bool,
}

/// Each output of a call, as vectors in C order (row-major).
pub type Outputs<T> = Vec<Vec<T>>;

/// A converged FKM: the pose, the iterations, the residual.
pub type FkmOutput<T> = (Vec<T>, usize, T);

/// Every emitted function of one robot, safely.
pub trait CRobot {
    /// The scalar type.
    type Real: Copy + PartialEq + core::fmt::Debug;
    /// Pose variables.
    const N: usize;
    /// Sensors.
    const R: usize;
    /// Parameter slots.
    const SLOTS: usize;
    /// `_ikm`: `[q]`.
    fn ikm(p: &[Self::Real], x: &[Self::Real]) -> Result<Outputs<Self::Real>, Failure>;
    /// `_constraints`: `[f]`.
    fn constraints(p: &[Self::Real], x: &[Self::Real], q: &[Self::Real]) -> Outputs<Self::Real>;
    /// `_constraint_jacobians`: `[jx, jq]`.
    fn constraint_jacobians(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
    ) -> Outputs<Self::Real>;
    /// `_jacobians`: `[jx, jq, j]`.
    fn jacobians(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_inverse_jacobian`: `[jinv]`.
    fn inverse_jacobian(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_ikm_constraint_jacobians`: `[q, jx, jq]`.
    fn ikm_constraint_jacobians(
        p: &[Self::Real],
        x: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_rkm`: `[r]`.
    fn rkm(p: &[Self::Real], x: &[Self::Real], q: &[Self::Real]) -> Outputs<Self::Real>;
    /// `_sensor_jacobians`: `[hx, hq]`.
    fn sensor_jacobians(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
    ) -> Outputs<Self::Real>;
    /// `_param_jacobians`: `[df/dp, dh/dp]`.
    fn param_jacobians(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_tej`: `[motor, sensor]`.
    fn tej(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_tej_error`: `[e]`.
    fn tej_error(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
        eq: &[Self::Real],
        er: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_control_step`: `[q, r, e]`.
    fn control_step(
        p: &[Self::Real],
        x: &[Self::Real],
        q_meas: &[Self::Real],
        r_meas: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_fkm` with the default configuration: `[x]`, the iterations, the residual.
    fn fkm(
        p: &[Self::Real],
        q: &[Self::Real],
        start: &[Self::Real],
    ) -> Result<FkmOutput<Self::Real>, Failure>;
}

/// The sentinel the outputs are filled with before a call.
pub const SENTINEL: f64 = -7.25e101;

/// Calls `f` with output buffers of `sizes` (pre-filled with the sentinel) and an error
/// record: the outputs on `OK`, the record and whether the outputs kept the sentinel otherwise.
pub fn call<T: Copy + PartialEq>(
    sentinel: T,
    sizes: &[usize],
    f: impl FnOnce(&mut [Vec<T>], *mut Error) -> Status,
) -> Result<Outputs<T>, Failure> {
    let mut outs: Vec<Vec<T>> = sizes.iter().map(|&n| vec![sentinel; n.max(1)]).collect();
    let mut error = Error::default();
    let status = f(&mut outs, &mut error);
    if status == 0 {
        for (o, &n) in outs.iter_mut().zip(sizes) {
            o.truncate(n);
        }
        Ok(outs)
    } else {
        let untouched = outs.iter().all(|o| o.iter().all(|&v| v == sentinel));
        error.status = status;
        Err(Failure { error, untouched })
    }
}

/// Implements [`CRobot`] for a unit struct `Robot` from the emitted functions (in the order
/// of the trait's methods).
#[macro_export]
macro_rules! c_robot {
    ($prefix:ident, $real:ty, $n:ident, $r:ident, $slots:ident, [
        $ikm:ident, $cons:ident, $cj:ident, $jac:ident, $icj:ident, $rkm:ident, $sj:ident,
        $pj:ident, $tej:ident, $tej_error:ident, $step:ident, $fkm:ident, $ij:ident
    ]) => {
        /// The emitted robot.
        pub struct Robot;
        impl $crate::ffi::CRobot for Robot {
            type Real = $real;
            const N: usize = $n;
            const R: usize = $r;
            const SLOTS: usize = $slots;
            fn ikm(
                p: &[$real],
                x: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(p.len() == $slots && x.len() == $n);
                // SAFETY: every pointer addresses a buffer of the size the prototype declares.
                $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n], |o, e| unsafe {
                    $ikm(p.as_ptr(), x.as_ptr(), o[0].as_mut_ptr(), e)
                })
            }
            fn constraints(p: &[$real], x: &[$real], q: &[$real]) -> $crate::ffi::Outputs<$real> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above; the function always returns OK.
                $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n], |o, _| unsafe {
                    $cons(p.as_ptr(), x.as_ptr(), q.as_ptr(), o[0].as_mut_ptr())
                })
                .unwrap_or_default()
            }
            fn constraint_jacobians(
                p: &[$real],
                x: &[$real],
                q: &[$real],
            ) -> $crate::ffi::Outputs<$real> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call(
                    $crate::ffi::SENTINEL as $real,
                    &[$n * $n, $n * $n],
                    |o, _| unsafe {
                        let (a, b) = o.split_at_mut(1);
                        $cj(
                            p.as_ptr(),
                            x.as_ptr(),
                            q.as_ptr(),
                            a[0].as_mut_ptr(),
                            b[0].as_mut_ptr(),
                        )
                    },
                )
                .unwrap_or_default()
            }
            fn jacobians(
                p: &[$real],
                x: &[$real],
                q: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call(
                    $crate::ffi::SENTINEL as $real,
                    &[$n * $n; 3],
                    |o, e| unsafe {
                        let (a, rest) = o.split_at_mut(1);
                        let (b, c) = rest.split_at_mut(1);
                        $jac(
                            p.as_ptr(),
                            x.as_ptr(),
                            q.as_ptr(),
                            a[0].as_mut_ptr(),
                            b[0].as_mut_ptr(),
                            c[0].as_mut_ptr(),
                            e,
                        )
                    },
                )
            }
            fn inverse_jacobian(
                p: &[$real],
                x: &[$real],
                q: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n * $n], |o, e| unsafe {
                    $ij(p.as_ptr(), x.as_ptr(), q.as_ptr(), o[0].as_mut_ptr(), e)
                })
            }
            fn ikm_constraint_jacobians(
                p: &[$real],
                x: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(p.len() == $slots && x.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call(
                    $crate::ffi::SENTINEL as $real,
                    &[$n, $n * $n, $n * $n],
                    |o, e| unsafe {
                        let (a, rest) = o.split_at_mut(1);
                        let (b, c) = rest.split_at_mut(1);
                        $icj(
                            p.as_ptr(),
                            x.as_ptr(),
                            a[0].as_mut_ptr(),
                            b[0].as_mut_ptr(),
                            c[0].as_mut_ptr(),
                            e,
                        )
                    },
                )
            }
            fn rkm(p: &[$real], x: &[$real], q: &[$real]) -> $crate::ffi::Outputs<$real> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$r], |o, _| unsafe {
                    $rkm(p.as_ptr(), x.as_ptr(), q.as_ptr(), o[0].as_mut_ptr())
                })
                .unwrap_or_default()
            }
            fn sensor_jacobians(
                p: &[$real],
                x: &[$real],
                q: &[$real],
            ) -> $crate::ffi::Outputs<$real> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call(
                    $crate::ffi::SENTINEL as $real,
                    &[$r * $n, $r * $n],
                    |o, _| unsafe {
                        let (a, b) = o.split_at_mut(1);
                        $sj(
                            p.as_ptr(),
                            x.as_ptr(),
                            q.as_ptr(),
                            a[0].as_mut_ptr(),
                            b[0].as_mut_ptr(),
                        )
                    },
                )
                .unwrap_or_default()
            }
            fn param_jacobians(
                p: &[$real],
                x: &[$real],
                q: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call(
                    $crate::ffi::SENTINEL as $real,
                    &[$n * $slots, $r * $slots],
                    |o, e| unsafe {
                        let (a, b) = o.split_at_mut(1);
                        $pj(
                            p.as_ptr(),
                            x.as_ptr(),
                            q.as_ptr(),
                            a[0].as_mut_ptr(),
                            b[0].as_mut_ptr(),
                            e,
                        )
                    },
                )
            }
            fn tej(
                p: &[$real],
                x: &[$real],
                q: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(p.len() == $slots && x.len() == $n && q.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call(
                    $crate::ffi::SENTINEL as $real,
                    &[$n * $n, $n * $r],
                    |o, e| unsafe {
                        let (a, b) = o.split_at_mut(1);
                        $tej(
                            p.as_ptr(),
                            x.as_ptr(),
                            q.as_ptr(),
                            a[0].as_mut_ptr(),
                            b[0].as_mut_ptr(),
                            e,
                        )
                    },
                )
            }
            fn tej_error(
                p: &[$real],
                x: &[$real],
                q: &[$real],
                eq: &[$real],
                er: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(
                    p.len() == $slots
                        && x.len() == $n
                        && q.len() == $n
                        && eq.len() == $n
                        && er.len() == $r
                );
                // SAFETY: as above.
                $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n], |o, e| unsafe {
                    $tej_error(
                        p.as_ptr(),
                        x.as_ptr(),
                        q.as_ptr(),
                        eq.as_ptr(),
                        er.as_ptr(),
                        o[0].as_mut_ptr(),
                        e,
                    )
                })
            }
            fn control_step(
                p: &[$real],
                x: &[$real],
                q_meas: &[$real],
                r_meas: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(
                    p.len() == $slots && x.len() == $n && q_meas.len() == $n && r_meas.len() == $r
                );
                // SAFETY: as above.
                $crate::ffi::call(
                    $crate::ffi::SENTINEL as $real,
                    &[$n, $r, $n],
                    |o, e| unsafe {
                        let (a, rest) = o.split_at_mut(1);
                        let (b, c) = rest.split_at_mut(1);
                        $step(
                            p.as_ptr(),
                            x.as_ptr(),
                            q_meas.as_ptr(),
                            r_meas.as_ptr(),
                            a[0].as_mut_ptr(),
                            b[0].as_mut_ptr(),
                            c[0].as_mut_ptr(),
                            e,
                        )
                    },
                )
            }
            fn fkm(
                p: &[$real],
                q: &[$real],
                start: &[$real],
            ) -> Result<(Vec<$real>, usize, $real), $crate::ffi::Failure> {
                assert!(p.len() == $slots && q.len() == $n && start.len() == $n);
                let mut iterations = 0usize;
                let mut residual: $real = 0.0;
                // SAFETY: as above; the configuration NULL selects the defaults.
                let out =
                    $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n], |o, e| unsafe {
                        $fkm(
                            p.as_ptr(),
                            q.as_ptr(),
                            start.as_ptr(),
                            core::ptr::null(),
                            o[0].as_mut_ptr(),
                            &mut iterations,
                            &mut residual,
                            e,
                        )
                    })?;
                Ok((
                    out.into_iter().next().unwrap_or_default(),
                    iterations,
                    residual,
                ))
            }
        }
    };
}
pub use c_robot;

/// The FKM of a robot whose sensors measure a pose coordinate exactly.
pub trait CMeasuredFkm: CRobot {
    /// `_fkm_measured` with the default configuration: `[x]`, the iterations, the residual.
    fn fkm_measured(
        p: &[Self::Real],
        q: &[Self::Real],
        r: &[Self::Real],
        start: &[Self::Real],
    ) -> Result<FkmOutput<Self::Real>, Failure>;
}

/// Implements [`CMeasuredFkm`] for `$robot` from the emitted `_fkm_measured`.
#[macro_export]
macro_rules! c_measured {
    ($robot:path, $real:ty, $n:ident, $r:ident, $slots:ident, $fkm:ident) => {
        impl $crate::ffi::CMeasuredFkm for $robot {
            fn fkm_measured(
                p: &[$real],
                q: &[$real],
                r: &[$real],
                start: &[$real],
            ) -> Result<(Vec<$real>, usize, $real), $crate::ffi::Failure> {
                assert!(p.len() == $slots && q.len() == $n && r.len() == $r && start.len() == $n);
                let mut iterations = 0usize;
                let mut residual: $real = 0.0;
                // SAFETY: every pointer addresses a buffer of the size the prototype declares;
                // the configuration NULL selects the defaults.
                let out =
                    $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n], |o, e| unsafe {
                        $fkm(
                            p.as_ptr(),
                            q.as_ptr(),
                            r.as_ptr(),
                            start.as_ptr(),
                            core::ptr::null(),
                            o[0].as_mut_ptr(),
                            &mut iterations,
                            &mut residual,
                            e,
                        )
                    })?;
                Ok((
                    out.into_iter().next().unwrap_or_default(),
                    iterations,
                    residual,
                ))
            }
        }
    };
}
pub use c_measured;

/// The dynamics' functions of a robot with inertial data.
pub trait CDynamics: CRobot {
    /// `_mass_matrix`: `[M]`.
    fn mass_matrix(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
    /// `_inverse_dynamics`: `[tau]`.
    fn inverse_dynamics(
        p: &[Self::Real],
        x: &[Self::Real],
        q: &[Self::Real],
        qd: &[Self::Real],
        qdd: &[Self::Real],
    ) -> Result<Outputs<Self::Real>, Failure>;
}

/// Implements [`CDynamics`] for `$robot` from the emitted functions.
#[macro_export]
macro_rules! c_dynamics {
    ($robot:path, $real:ty, $n:ident, $mass:ident, $inverse:ident) => {
        impl $crate::ffi::CDynamics for $robot {
            fn mass_matrix(
                p: &[$real],
                x: &[$real],
                q: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(x.len() == $n && q.len() == $n);
                // SAFETY: every pointer addresses a buffer of the size the prototype declares.
                $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n * $n], |o, e| unsafe {
                    $mass(p.as_ptr(), x.as_ptr(), q.as_ptr(), o[0].as_mut_ptr(), e)
                })
            }
            fn inverse_dynamics(
                p: &[$real],
                x: &[$real],
                q: &[$real],
                qd: &[$real],
                qdd: &[$real],
            ) -> Result<$crate::ffi::Outputs<$real>, $crate::ffi::Failure> {
                assert!(x.len() == $n && q.len() == $n && qd.len() == $n && qdd.len() == $n);
                // SAFETY: as above.
                $crate::ffi::call($crate::ffi::SENTINEL as $real, &[$n], |o, e| unsafe {
                    $inverse(
                        p.as_ptr(),
                        x.as_ptr(),
                        q.as_ptr(),
                        qd.as_ptr(),
                        qdd.as_ptr(),
                        o[0].as_mut_ptr(),
                        e,
                    )
                })
            }
        }
    };
}
pub use c_dynamics;
