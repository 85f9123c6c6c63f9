//! The closed-form joint solves, written once as a generic description run against a
//! [`Backend`](crate::passes::closed_form::Backend): the token emitter (the generated IKM, `emit::ikm`), the `f64` evaluator
//! ([`F64`](crate::passes::closed_form::F64), used by `pkmc eval`) and the operation counter ([`Counter`](crate::passes::closed_form::Counter), the figures of
//! `OP_COUNTS`), so the three cannot disagree.
//!
//! - revolute `a cos q + b sin q = c`: `n2 = a^2 + b^2`, `s = sqrt(n2 - c^2)`,
//!   `(y, x) = (b c +- a s, a c -+ b s)`, `q = atan2(y, x)` through the half-angle form
//!   `2 atan(y / (n2 + x))` (the radius of that atan2 is `n2`, so no second square root);
//! - quadratic `k2 q^2 + k1 q + k0 = 0`: `s = sqrt(k1^2 - 4 k2 k0)`,
//!   `q = (-k1 +- sign(k2) s) / (2 k2)` (the larger root for `+`);
//! - linear `k1 q + k0 = 0`: `q = -k0 / k1`.
//!
//! The sign of a discriminant is only judged when its terms are normal numbers: terms that
//! underflowed (a geometry scaled towards the float limits) give a typed error, not the
//! false solution `d = 0 - 0` would.

use crate::graph::schedule::OpCount;
use crate::passes::ikm::ChainSolution;
use pkm_dsl::ir::Branch;

/// The operations a closed-form solve is made of.
pub trait Backend {
    /// A scalar value (tokens, a number, nothing).
    type Value: Clone;
    /// Why a solve fails (an unreachable pose).
    type Error;
    /// A constant.
    fn lit(&mut self, v: f64) -> Self::Value;
    /// `-a`.
    fn neg(&mut self, a: Self::Value) -> Self::Value;
    /// `a + b`.
    fn add(&mut self, a: Self::Value, b: Self::Value) -> Self::Value;
    /// `a - b`.
    fn sub(&mut self, a: Self::Value, b: Self::Value) -> Self::Value;
    /// `a * b`.
    fn mul(&mut self, a: Self::Value, b: Self::Value) -> Self::Value;
    /// `a / b`.
    fn div(&mut self, a: Self::Value, b: Self::Value) -> Self::Value;
    /// Names the values (`typed`: with their scalar type spelled out) and returns the names.
    fn bind<const K: usize>(
        &mut self,
        names: [&str; K],
        values: [Self::Value; K],
        typed: bool,
    ) -> [Self::Value; K];
    /// `sqrt(d)` of chain `chain`'s discriminant `d = plus - minus`, or the error of an
    /// unreachable pose. The terms give the scale `max(|plus|, |minus|)` the sign of `d` is
    /// judged at: below the normal range they have underflowed, and `d` (often exactly 0)
    /// says nothing.
    ///
    /// # Errors
    /// A non-finite discriminant, terms below the normal range, a negative discriminant.
    fn sqrt_discriminant(
        &mut self,
        chain: usize,
        plus: Self::Value,
        minus: Self::Value,
    ) -> Result<Self::Value, Self::Error>;
    /// `atan2(y, x)` given `r = sqrt(x^2 + y^2)`.
    fn revolute_angle(&mut self, y: Self::Value, x: Self::Value, r: Self::Value) -> Self::Value;
    /// Binds the joint `name` to [`revolute_angle`](Self::revolute_angle) of `(y, x, r)`. A
    /// backend may place this binding later than the solve's other statements (the angle is
    /// pure and only the IKM's result reads it).
    fn bind_angle(
        &mut self,
        name: &str,
        y: Self::Value,
        x: Self::Value,
        r: Self::Value,
    ) -> Self::Value {
        let q = self.revolute_angle(y, x, r);
        let [q] = self.bind([name], [q], false);
        q
    }
    /// `1` if `v > 0`, else `-1`.
    fn sign(&mut self, v: Self::Value) -> Self::Value;
}

/// The intermediate values of a revolute solve: `(sin q, cos q) = (y, x) / r`.
#[derive(Clone, Debug, PartialEq)]
pub struct HalfAngle<V> {
    /// `b c +- a s`.
    pub y: V,
    /// `a c -+ b s`.
    pub x: V,
    /// `a^2 + b^2 = sqrt(x^2 + y^2)`.
    pub r: V,
}

/// The result of one chain's solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Solved<V> {
    /// The joint value.
    pub q: V,
    /// For a revolute chain, the values that give its sine and cosine.
    pub half_angle: Option<HalfAngle<V>>,
}

/// Solves chain `chain` (1-based) of shape `solution`, whose coefficient values come from
/// `coefficient` in [`ChainSolution::coefficients`] order; `q_name` names the result.
///
/// # Errors
/// The backend's error for a negative or non-finite discriminant.
pub fn solve<B: Backend>(
    b: &mut B,
    chain: usize,
    solution: &ChainSolution,
    mut coefficient: impl FnMut() -> B::Value,
    q_name: &str,
) -> Result<Solved<B::Value>, B::Error> {
    match *solution {
        ChainSolution::Revolute { branch, .. } => {
            let [a, bb, c] = b.bind(
                ["a", "b", "c"],
                [coefficient(), coefficient(), coefficient()],
                true,
            );
            let (a2, b2) = (b.mul(a.clone(), a.clone()), b.mul(bb.clone(), bb.clone()));
            let r = b.add(a2, b2);
            let [r] = b.bind(["n2"], [r], false);
            let c2 = b.mul(c.clone(), c.clone());
            let s = b.sqrt_discriminant(chain, r.clone(), c2)?;
            let [s] = b.bind(["s"], [s], false);
            let bc = b.mul(bb.clone(), c.clone());
            let a_s = b.mul(a.clone(), s.clone());
            let ac = b.mul(a, c);
            let b_s = b.mul(bb, s);
            let (y, x) = if branch == Branch::Plus {
                (b.add(bc, a_s), b.sub(ac, b_s))
            } else {
                (b.sub(bc, a_s), b.add(ac, b_s))
            };
            let [y, x] = b.bind(["y", "x_"], [y, x], false);
            let q = b.bind_angle(q_name, y.clone(), x.clone(), r.clone());
            Ok(Solved {
                q,
                half_angle: Some(HalfAngle { y, x, r }),
            })
        }
        // Solved by `numeric::solve_root` and the emitters' own numeric solves before they
        // reach here: no closed form, so no value (NaN, never a plausible joint).
        ChainSolution::Numeric { .. } => {
            let nan = b.lit(f64::NAN);
            let [q] = b.bind([q_name], [nan], false);
            Ok(Solved {
                q,
                half_angle: None,
            })
        }
        ChainSolution::Quadratic { branch, .. } => {
            let [k2, k1, k0] = b.bind(
                ["k2", "k1", "k0"],
                [coefficient(), coefficient(), coefficient()],
                true,
            );
            let k1k1 = b.mul(k1.clone(), k1.clone());
            let four = b.lit(4.0);
            let four_k2 = b.mul(four, k2.clone());
            let four_k2_k0 = b.mul(four_k2, k0);
            let s = b.sqrt_discriminant(chain, k1k1, four_k2_k0)?;
            let [s] = b.bind(["s"], [s], false);
            // The larger root is (-k1 + sign(k2) s) / (2 k2).
            let sg = b.sign(k2.clone());
            let [sg] = b.bind(["sg"], [sg], false);
            let minus_k1 = b.neg(k1);
            let sg_s = b.mul(sg, s);
            let num = if branch == Branch::Max {
                b.add(minus_k1, sg_s)
            } else {
                b.sub(minus_k1, sg_s)
            };
            let two = b.lit(2.0);
            let den = b.mul(two, k2);
            let q = b.div(num, den);
            let [q] = b.bind([q_name], [q], false);
            Ok(Solved {
                q,
                half_angle: None,
            })
        }
        ChainSolution::Linear { .. } => {
            let k1 = coefficient();
            let k0 = coefficient();
            let minus_k0 = b.neg(k0);
            let q = b.div(minus_k0, k1);
            let [q] = b.bind([q_name], [q], true);
            Ok(Solved {
                q,
                half_angle: None,
            })
        }
    }
}

/// The operation counter: every arithmetic operation and call of the solve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counter {
    /// The operations counted so far.
    pub count: OpCount,
}

impl Backend for Counter {
    type Value = ();
    type Error = std::convert::Infallible;
    fn lit(&mut self, _: f64) {}
    fn neg(&mut self, _: ()) {
        self.count.adds += 1;
    }
    fn add(&mut self, _: (), _: ()) {
        self.count.adds += 1;
    }
    fn sub(&mut self, _: (), _: ()) {
        self.count.adds += 1;
    }
    fn mul(&mut self, _: (), _: ()) {
        self.count.muls += 1;
    }
    fn div(&mut self, _: (), _: ()) {
        self.count.divs += 1;
    }
    fn bind<const K: usize>(&mut self, _: [&str; K], values: [(); K], _: bool) -> [(); K] {
        values
    }
    /// `plus - minus` and the square root (the scale test is a comparison, not counted).
    fn sqrt_discriminant(&mut self, _: usize, _: (), _: ()) -> Result<(), Self::Error> {
        self.count.adds += 1;
        self.count.calls += 1;
        Ok(())
    }
    /// `2 atan(y / (r + x))`: one add, one mul, one div, one call.
    fn revolute_angle(&mut self, _: (), _: (), _: ()) {
        self.count += OpCount {
            adds: 1,
            muls: 1,
            divs: 1,
            calls: 1,
        };
    }
    /// A comparison, not counted.
    fn sign(&mut self, _: ()) {}
}

/// The cost of one chain's solve, counted on its description.
pub fn cost(solution: &ChainSolution) -> OpCount {
    let mut counter = Counter::default();
    let solved = solve(&mut counter, 0, solution, || (), "q");
    match solved {
        Ok(_) => counter.count,
        Err(never) => match never {},
    }
}

/// Why an `f64` solve failed, as the generated code reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolveError {
    /// Chain `chain` (1-based) cannot reach the pose: its discriminant is negative.
    Unreachable {
        /// 1-based chain number.
        chain: usize,
        /// The negative discriminant.
        discriminant: f64,
    },
    /// The discriminant is NaN or infinite.
    NonFiniteDiscriminant,
    /// The discriminant's terms of chain `chain` are zero or below the normal range.
    Underflow {
        /// 1-based chain number.
        chain: usize,
        /// The larger term, `max(|plus|, |minus|)`.
        scale: f64,
    },
    /// The numeric solve of a chain without a closed form did not converge (a residual
    /// that is not finite inside the bracket).
    NotConverged {
        /// 1-based chain number.
        chain: usize,
        /// Refinement steps taken.
        iterations: usize,
        /// `|f|` at the last iterate.
        residual: f64,
    },
}

/// The `f64` evaluator, with the generated code's arithmetic (`pkm::__private`).
#[derive(Clone, Copy, Debug, Default)]
pub struct F64;

impl Backend for F64 {
    type Value = f64;
    type Error = SolveError;
    fn lit(&mut self, v: f64) -> f64 {
        v
    }
    fn neg(&mut self, a: f64) -> f64 {
        -a
    }
    fn add(&mut self, a: f64, b: f64) -> f64 {
        a + b
    }
    fn sub(&mut self, a: f64, b: f64) -> f64 {
        a - b
    }
    fn mul(&mut self, a: f64, b: f64) -> f64 {
        a * b
    }
    fn div(&mut self, a: f64, b: f64) -> f64 {
        a / b
    }
    fn bind<const K: usize>(&mut self, _: [&str; K], values: [f64; K], _: bool) -> [f64; K] {
        values
    }
    /// As `pkm::__private::sqrt_discriminant`.
    fn sqrt_discriminant(
        &mut self,
        chain: usize,
        plus: f64,
        minus: f64,
    ) -> Result<f64, SolveError> {
        let d = plus - minus;
        if !d.is_finite() {
            return Err(SolveError::NonFiniteDiscriminant);
        }
        let scale = plus.abs().max(minus.abs());
        if scale < f64::MIN_POSITIVE {
            return Err(SolveError::Underflow { chain, scale });
        }
        if d < 0.0 {
            return Err(SolveError::Unreachable {
                chain,
                discriminant: d,
            });
        }
        Ok(d.sqrt())
    }
    /// As `pkm::__private::revolute_angle`: the half-angle form away from the branch cut,
    /// `atan2` where it is not regular.
    fn revolute_angle(&mut self, y: f64, x: f64, r: f64) -> f64 {
        let regular = r > 0.0 && x.is_finite() && y.is_finite() && r.is_finite();
        if !regular {
            y.atan2(x)
        } else if x >= 0.0 {
            2.0 * (y / (r + x)).atan()
        } else {
            2.0 * ((r - x) / y).atan()
        }
    }
    fn sign(&mut self, v: f64) -> f64 {
        if v > 0.0 { 1.0 } else { -1.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::expr::NodeId;

    fn revolute(branch: Branch) -> ChainSolution {
        let id = NodeId(0);
        ChainSolution::Revolute {
            a: id,
            b: id,
            c: id,
            branch,
            condition: None,
        }
    }

    #[test]
    fn costs_are_counted_from_the_description() {
        let id = NodeId(0);
        let quadratic = ChainSolution::Quadratic {
            k2: id,
            k1: id,
            k0: id,
            branch: Branch::Max,
            condition: None,
        };
        let linear = ChainSolution::Linear { k1: id, k0: id };
        assert_eq!(
            cost(&revolute(Branch::Plus)).to_string(),
            "5 add, 8 mul, 1 div, 2 call"
        );
        assert_eq!(cost(&quadratic).to_string(), "3 add, 5 mul, 1 div, 1 call");
        assert_eq!(cost(&linear).to_string(), "1 add, 0 mul, 1 div, 0 call");
    }

    #[test]
    fn f64_solve_satisfies_the_equation() {
        // 0.3 cos q + 0.4 sin q = 0.2, both branches.
        for branch in [Branch::Plus, Branch::Minus] {
            let mut coefficients = [0.3, 0.4, 0.2].into_iter();
            let solved = solve(
                &mut F64,
                1,
                &revolute(branch),
                || coefficients.next().unwrap_or(f64::NAN),
                "q",
            );
            let q = solved.map(|s| s.q).unwrap_or(f64::NAN);
            assert!((0.3 * q.cos() + 0.4 * q.sin() - 0.2).abs() < 1e-15, "{q}");
        }
        let solve_at = |chain, abc: [f64; 3]| {
            let mut coefficients = abc.into_iter();
            let revolute = revolute(Branch::Plus);
            solve(
                &mut F64,
                chain,
                &revolute,
                || coefficients.next().unwrap_or(f64::NAN),
                "q",
            )
            .map(|s| s.q)
        };
        assert_eq!(
            solve_at(2, [1.0, 0.0, 2.0]),
            Err(SolveError::Unreachable {
                chain: 2,
                discriminant: -3.0
            })
        );
        // An unreachable (a, b, c) of a geometry scaled by 1e-85 (lengths squared, 1e-170):
        // every square underflows to 0, so d = 0 - 0.
        assert_eq!(
            solve_at(3, [1e-170, 0.0, 2e-170]),
            Err(SolveError::Underflow {
                chain: 3,
                scale: 0.0
            })
        );
    }
}
