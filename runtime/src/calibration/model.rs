//! The robot as calibration sees it: dynamic sizes, `f64`, the parameters as a slot vector in
//! `PARAM_NAMES` order. [`RobotModel`] adapts every generated [`ParallelRobot`].

use core::marker::PhantomData;

use nalgebra::{DMatrix, DVector, SVector};

use crate::error::Error;
use crate::fkm::{FkmConfig, fkm};
use crate::linalg;
use crate::robot::ParallelRobot;

/// One redundant sensor, as calibration needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSpec {
    /// Name in the model file.
    pub name: String,
    /// `reading = ratio * h(x, q)`.
    pub ratio: f64,
    /// Smallest reading increment (reading units).
    pub resolution: f64,
    /// Unit of the measured quantity `h` (`"m"`, `"rad"` or `""`).
    pub unit: String,
}

/// The closure, the sensor models and all their first derivatives at one `(p, x, q)`
/// (`N` pose coordinates and joints, `R` sensors, `P` parameter slots).
#[derive(Clone, Debug, PartialEq)]
pub struct Linearisation {
    /// Closure residuals `f(x, q; p)` (`N`).
    pub f: DVector<f64>,
    /// `df/dx` (`N x N`).
    pub jx: DMatrix<f64>,
    /// `-df/dq` (`N x N`).
    pub jq: DMatrix<f64>,
    /// `df/dp` (`N x P`).
    pub fp: DMatrix<f64>,
    /// Measured quantities `h(x, q; p)` (`R`, reading / ratio).
    pub h: DVector<f64>,
    /// `dh/dx` (`R x N`).
    pub hx: DMatrix<f64>,
    /// `dh/dq` (`R x N`).
    pub hq: DMatrix<f64>,
    /// `dh/dp` (`R x P`).
    pub hp: DMatrix<f64>,
}

/// A robot model for calibration: names, nominal slots, IKM, FKM and the linearisation.
/// Vectors are checked for length; every failure is an [`Error`].
pub trait CalibrationModel {
    /// Robot name.
    fn name(&self) -> String;
    /// The `N` pose coordinate names.
    fn pose_names(&self) -> Vec<String>;
    /// The `N` joint names.
    fn joint_names(&self) -> Vec<String>;
    /// The `P` parameter slot names (`l[1]`, ...).
    fn param_names(&self) -> Vec<String>;
    /// Which pose coordinates are rotations (rad).
    fn pose_is_angle(&self) -> Vec<bool>;
    /// The `R` redundant sensors.
    fn sensors(&self) -> Vec<SensorSpec>;
    /// The nominal parameter slots (`P`).
    fn nominal(&self) -> Vec<f64>;
    /// The declared tolerance of each slot (`P`, SI offsets `(lo, hi)` from the nominal
    /// value, `None` where undeclared), or empty when the model declares none.
    fn tolerances(&self) -> Vec<Option<(f64, f64)>> {
        Vec::new()
    }
    /// `q = IKM(x; p)`.
    ///
    /// # Errors
    /// [`Error::Length`] for wrong lengths, then the model's IKM errors.
    fn ikm(&self, p: &[f64], x: &[f64]) -> Result<Vec<f64>, Error>;
    /// Everything at `(p, x, q)`, see [`Linearisation`].
    ///
    /// # Errors
    /// [`Error::Length`] for wrong lengths, [`Error::NonFinite`] for non-finite inputs or
    /// derivatives.
    fn linearise(&self, p: &[f64], x: &[f64], q: &[f64]) -> Result<Linearisation, Error>;

    /// `x = FKM(q; p)` from `start` (`N`), by Newton's method on [`linearise`](Self::linearise)
    /// (`x <- x - J_x^-1 f`, at most 50 iterations, until `|dx|_inf <= 1e-13 (1 + |x|_inf)`).
    /// [`RobotModel`] overrides it with [`fkm`](crate::fkm()), which also checks the working mode.
    ///
    /// # Errors
    /// Those of `linearise`, [`Error::Singular`] at a parallel singularity,
    /// [`Error::NotConverged`].
    fn fkm(&self, p: &[f64], q: &[f64], start: &[f64]) -> Result<Vec<f64>, Error> {
        const MAX_ITERATIONS: usize = 50;
        let mut x = DVector::from_column_slice(start);
        let mut residual = f64::INFINITY;
        for _ in 0..MAX_ITERATIONS {
            let lin = self.linearise(p, x.as_slice(), q)?;
            if lin.f.len() != x.len() || lin.jx.shape() != (x.len(), x.len()) {
                return Err(Error::Length {
                    what: "linearisation",
                    expected: x.len(),
                    found: lin.f.len(),
                });
            }
            residual = lin.f.amax();
            let lu = lin.jx.clone().full_piv_lu();
            let dx = lu.solve(&lin.f).ok_or(Error::Singular {
                condition: f64::INFINITY,
            })?;
            if !dx.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite { what: "result" });
            }
            x -= &dx;
            if dx.amax() <= 1e-13 * (1.0 + x.amax()) {
                return Ok(x.as_slice().to_vec());
            }
        }
        Err(Error::NotConverged {
            iterations: MAX_ITERATIONS,
            residual,
        })
    }
}

/// Every generated robot `Rb` as a [`CalibrationModel`] (through [`ParallelRobot`]).
pub struct RobotModel<Rb, const N: usize, const R: usize>(PhantomData<fn() -> Rb>);

impl<Rb, const N: usize, const R: usize> RobotModel<Rb, N, R> {
    /// The adapter (it holds no data).
    pub fn new() -> Self {
        Self(PhantomData)
    }
}

impl<Rb, const N: usize, const R: usize> Default for RobotModel<Rb, N, R> {
    fn default() -> Self {
        Self::new()
    }
}

impl<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> RobotModel<Rb, N, R> {
    /// The robot's parameters from a slot vector (`P`, in `PARAM_NAMES` order).
    ///
    /// # Errors
    /// [`Error::Length`] unless `p` has `P` entries, [`Error::NonFinite`] `"params"`.
    pub fn params(p: &[f64]) -> Result<Rb::Params, Error> {
        let slots = Rb::PARAM_NAMES.len();
        if p.len() != slots {
            return Err(Error::Length {
                what: "params",
                expected: slots,
                found: p.len(),
            });
        }
        if !p.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "params" });
        }
        let mut params = Rb::nominal();
        for (s, v) in p.iter().enumerate() {
            Rb::set_param(&mut params, s, *v);
        }
        Ok(params)
    }

    /// The slot vector (`P`) of the robot's parameters.
    pub fn slots(p: &Rb::Params) -> Vec<f64> {
        (0..Rb::PARAM_NAMES.len())
            .map(|s| Rb::param(p, s).unwrap_or(f64::NAN))
            .collect()
    }
}

/// A fixed-size vector from a slice of length `N`.
fn fixed<const N: usize>(v: &[f64], what: &'static str) -> Result<SVector<f64, N>, Error> {
    if v.len() != N {
        return Err(Error::Length {
            what,
            expected: N,
            found: v.len(),
        });
    }
    if !v.iter().all(|e| e.is_finite()) {
        return Err(Error::NonFinite { what });
    }
    Ok(SVector::from_column_slice(v))
}

impl<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize> CalibrationModel
    for RobotModel<Rb, N, R>
{
    fn name(&self) -> String {
        Rb::NAME.to_string()
    }

    fn pose_names(&self) -> Vec<String> {
        Rb::POSE_NAMES.iter().map(|s| s.to_string()).collect()
    }

    fn joint_names(&self) -> Vec<String> {
        Rb::JOINT_NAMES.iter().map(|s| s.to_string()).collect()
    }

    fn param_names(&self) -> Vec<String> {
        Rb::PARAM_NAMES.iter().map(|s| s.to_string()).collect()
    }

    fn pose_is_angle(&self) -> Vec<bool> {
        Rb::POSE_IS_ANGLE.to_vec()
    }

    fn sensors(&self) -> Vec<SensorSpec> {
        Rb::SENSORS
            .iter()
            .map(|s| SensorSpec {
                name: s.name.to_string(),
                ratio: s.ratio,
                resolution: s.resolution,
                unit: s.unit.to_string(),
            })
            .collect()
    }

    fn nominal(&self) -> Vec<f64> {
        Self::slots(&Rb::nominal())
    }

    fn tolerances(&self) -> Vec<Option<(f64, f64)>> {
        Rb::PARAM_TOLERANCES.to_vec()
    }

    fn ikm(&self, p: &[f64], x: &[f64]) -> Result<Vec<f64>, Error> {
        let params = Self::params(p)?;
        let x = fixed::<N>(x, "pose")?;
        Ok(Rb::ikm(&params, &x)?.as_slice().to_vec())
    }

    fn linearise(&self, p: &[f64], x: &[f64], q: &[f64]) -> Result<Linearisation, Error> {
        let params = Self::params(p)?;
        let x = fixed::<N>(x, "pose")?;
        let q = fixed::<N>(q, "joints")?;
        let slots = Rb::PARAM_NAMES.len();
        let f = Rb::constraints(&params, &x, &q);
        let (jx, jq) = Rb::constraint_jacobians(&params, &x, &q);
        let readings = Rb::rkm(&params, &x, &q);
        let (hx, hq) = Rb::sensor_jacobians(&params, &x, &q);
        let mut fp = DMatrix::zeros(N, slots);
        let mut hp = DMatrix::zeros(R, slots);
        Rb::param_jacobians_into(&params, &x, &q, fp.as_mut_slice(), hp.as_mut_slice())?;
        let h = DVector::from_fn(R, |k, _| {
            readings[k] / Rb::SENSORS.get(k).map_or(1.0, |s| s.ratio)
        });
        let finite = linalg::all_finite(&f)
            && linalg::all_finite(&jx)
            && linalg::all_finite(&jq)
            && linalg::all_finite(&hx)
            && linalg::all_finite(&hq)
            && h.iter().all(|v| v.is_finite());
        if !finite {
            return Err(Error::NonFinite { what: "result" });
        }
        Ok(Linearisation {
            f: DVector::from_column_slice(f.as_slice()),
            jx: DMatrix::from_column_slice(N, N, jx.as_slice()),
            jq: DMatrix::from_column_slice(N, N, jq.as_slice()),
            fp,
            h,
            hx: DMatrix::from_column_slice(R, N, hx.as_slice()),
            hq: DMatrix::from_column_slice(R, N, hq.as_slice()),
            hp,
        })
    }

    fn fkm(&self, p: &[f64], q: &[f64], start: &[f64]) -> Result<Vec<f64>, Error> {
        let params = Self::params(p)?;
        let q = fixed::<N>(q, "joints")?;
        let start = fixed::<N>(start, "pose")?;
        let config = FkmConfig::default();
        let solution = fkm::<Rb, f64, N, R>(&params, &q, &start, &config)?;
        Ok(solution.pose.as_slice().to_vec())
    }
}
