//! Geometric errors of the "real" robot: per-slot uniform draws in the tolerances the model
//! declares (`ParallelRobot::PARAM_TOLERANCES`: robots/h4.robot states the paper's ranges),
//! applied to the nominal parameters by slot name, so the same draw serves every model of one
//! geometry.

use crate::rng::Rng;
use pkm::ParallelRobot;

/// One draw: an error (m) for each parameter slot, by slot name (`L[1]`, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorDraw {
    /// (slot name, error in m), in draw order.
    pub errors: Vec<(String, f64)>,
}

impl ErrorDraw {
    /// Draw an error for each slot of robot `Rb` with a declared tolerance `(lo, hi)`, uniform
    /// in it, one after the other in `PARAM_NAMES` order; a slot without one is not drawn
    /// (it keeps its nominal value).
    pub fn sample<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
        rng: &mut Rng,
    ) -> Self {
        let mut errors = Vec::new();
        for (name, tolerance) in Rb::PARAM_NAMES.iter().zip(Rb::PARAM_TOLERANCES) {
            if let Some((lo, hi)) = *tolerance {
                errors.push((name.to_string(), rng.uniform(lo, hi)));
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

#[cfg(test)]
mod tests {
    use super::*;
    use pkm::robots::{gough_stewart, h4};

    /// The draw of the tables this replaced (`PAPER_RANGES`: errors by parameter name, drawn in
    /// `PARAM_NAMES` order), so that the model's tolerances keep every number of the reports.
    fn by_name<Rb: ParallelRobot<f64, N, R>, const N: usize, const R: usize>(
        ranges: &[(&str, f64, f64)],
        rng: &mut Rng,
    ) -> Vec<(String, f64)> {
        let mut errors = Vec::new();
        for name in Rb::PARAM_NAMES {
            let base = name.split('[').next().unwrap_or(name);
            if let Some((_, lo, hi)) = ranges.iter().find(|r| r.0 == base) {
                errors.push((name.to_string(), rng.uniform(*lo, *hi)));
            }
        }
        errors
    }

    #[test]
    fn the_draws_from_the_tolerances_are_those_of_the_papers_tables() {
        let paper = [
            ("L", -3e-3, 10e-3),
            ("l", -0.4e-3, 0.6e-3),
            ("R", -0.5e-3, 0.5e-3),
            ("d", -0.1e-3, 0.1e-3),
        ];
        let joints = [("b", -1e-3, 1e-3), ("p", -1e-3, 1e-3), ("l0", -1e-3, 1e-3)];
        for seed in [1, 7, 2002] {
            let (mut a, mut b) = (Rng::new(seed), Rng::new(seed));
            for _ in 0..3 {
                let draw = ErrorDraw::sample::<h4::Robot, 4, 1>(&mut a);
                assert_eq!(draw.errors, by_name::<h4::Robot, 4, 1>(&paper, &mut b));
                assert_eq!(draw.errors.len(), 16, "every slot but h");
            }
            let draw = ErrorDraw::sample::<gough_stewart::Robot, 6, 2>(&mut a);
            let old = by_name::<gough_stewart::Robot, 6, 2>(&joints, &mut b);
            assert_eq!(draw.errors, old);
            assert_eq!(draw.errors.len(), 42);
        }
    }
}
