//! Geometric errors of the "real" robot: per-slot uniform draws in stated ranges, applied to
//! the nominal parameters by slot name, so the same draw serves every model of one geometry.

use crate::rng::Rng;
use pkm::ParallelRobot;

/// A uniform error range for every parameter slot whose name starts with `name` + `[` (the
/// elements of an array, and every coordinate of an array of points: `b[1].x`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorRange {
    /// Parameter name (the slots `name[1]`, `name[2]`, ... are drawn independently).
    pub name: &'static str,
    /// Lower bound (m).
    pub lo: f64,
    /// Upper bound (m).
    pub hi: f64,
    /// What the paper calls it.
    pub paper_name: &'static str,
}

/// The paper's simulation ranges (section 4), in this project's names. The paper calls the
/// 550 mm parallelogram links "arms" (L_i) and the 300 mm motor links "fore arms" (l_i), the
/// reverse of the usual names (docs/h4.md section 2.7, item 7); the ranges follow the paper's
/// links.
pub const PAPER_RANGES: [ErrorRange; 4] = [
    ErrorRange {
        name: "L",
        lo: -3e-3,
        hi: 10e-3,
        paper_name: "arms L_i (the 550 mm parallelograms)",
    },
    ErrorRange {
        name: "l",
        lo: -0.4e-3,
        hi: 0.6e-3,
        paper_name: "fore arms l_i (the 300 mm motor links)",
    },
    ErrorRange {
        name: "R",
        lo: -0.5e-3,
        hi: 0.5e-3,
        paper_name: "radius R_i (motor positions)",
    },
    ErrorRange {
        name: "d",
        lo: -0.1e-3,
        hi: 0.1e-3,
        paper_name: "nacelle sizes d_i",
    },
];

/// Joint errors of a Gough-Stewart platform (robots/gough_stewart.robot): every coordinate of
/// its base joints `b[i]` and platform joints `p[i]`, and every leg offset `l0[i]`, off by up
/// to 1 mm.
pub const JOINT_RANGES: [ErrorRange; 3] = [
    ErrorRange {
        name: "b",
        lo: -1e-3,
        hi: 1e-3,
        paper_name: "base joint coordinates b[i].x, .y, .z",
    },
    ErrorRange {
        name: "p",
        lo: -1e-3,
        hi: 1e-3,
        paper_name: "platform joint coordinates p[i].x, .y, .z",
    },
    ErrorRange {
        name: "l0",
        lo: -1e-3,
        hi: 1e-3,
        paper_name: "leg offsets l0[i]",
    },
];

/// One draw: an error (m) for each parameter slot, by slot name (`L[1]`, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorDraw {
    /// (slot name, error in m), in draw order.
    pub errors: Vec<(String, f64)>,
}

impl ErrorDraw {
    /// Draw the errors of `ranges` for the slots of robot `Rb`.
    pub fn sample<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
        ranges: &[ErrorRange],
        rng: &mut Rng,
    ) -> Self {
        let mut errors = Vec::new();
        for name in Rb::PARAM_NAMES {
            let base = name.split('[').next().unwrap_or(name);
            if let Some(r) = ranges.iter().find(|r| r.name == base) {
                errors.push((name.to_string(), rng.uniform(r.lo, r.hi)));
            }
        }
        ErrorDraw { errors }
    }

    /// Nominal parameters of `Rb` plus these errors (slots missing in `Rb` are ignored).
    pub fn apply<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
        &self,
        nominal: &Rb::Params,
    ) -> Rb::Params {
        let mut p = nominal.clone();
        for (name, e) in &self.errors {
            if let Some(slot) = Rb::PARAM_NAMES.iter().position(|n| n == name)
                && let Some(v) = Rb::param(&p, slot)
            {
                Rb::set_param(&mut p, slot, v + e);
            }
        }
        p
    }

    /// One line per slot, for the report: `L[1] = +4.213 mm`.
    pub fn describe(&self) -> Vec<String> {
        self.errors
            .iter()
            .map(|(n, e)| format!("{n} {:+.3} mm", e * 1e3))
            .collect()
    }
}
