//! Arithmetic operation counts: the cost unit of the operation table ([`crate::graph::op_rules`]),
//! of the scheduled programs ([`crate::graph::schedule`]) and of the closed forms, and the counts
//! of one generated function ([`FunctionOps`](crate::graph::op_count::FunctionOps)).

use std::fmt;
use std::ops::{Add, AddAssign};

/// Arithmetic operation counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions, subtractions and negations.
    pub adds: u64,
    /// Multiplications.
    pub muls: u64,
    /// Divisions.
    pub divs: u64,
    /// Function calls: sqrt, sin, cos, tan, asin, acos, atan2.
    pub calls: u64,
}

impl OpCount {
    /// All operations together (saturating).
    pub fn total(&self) -> u64 {
        self.adds
            .saturating_add(self.muls)
            .saturating_add(self.divs)
            .saturating_add(self.calls)
    }
}

impl Add for OpCount {
    type Output = Self;

    /// Field-wise saturating sum (tree counts can grow exponentially).
    fn add(self, o: Self) -> Self {
        Self {
            adds: self.adds.saturating_add(o.adds),
            muls: self.muls.saturating_add(o.muls),
            divs: self.divs.saturating_add(o.divs),
            calls: self.calls.saturating_add(o.calls),
        }
    }
}

impl AddAssign for OpCount {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl fmt::Display for OpCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} add, {} mul, {} div, {} call",
            self.adds, self.muls, self.divs, self.calls
        )
    }
}

/// The counts of one generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FunctionOps {
    /// Name as in `OP_COUNTS`.
    pub name: &'static str,
    /// Each scheduled operation once (the emitted straight-line code).
    pub after: OpCount,
    /// The outputs expanded as trees (every shared subterm counted once per use).
    pub before: OpCount,
}

impl FunctionOps {
    /// `[adds, muls, divs, calls]` after and before CSE, the layout of `OP_COUNTS`.
    pub fn arrays(&self) -> ([u64; 4], [u64; 4]) {
        let a = |c: &OpCount| [c.adds, c.muls, c.divs, c.calls];
        (a(&self.after), a(&self.before))
    }
}
