//! The height of IR expressions, the measure [`crate::limits::MAX_DEPTH`] applies to after
//! lowering, memoised by node so that shared subtrees are measured once.

use crate::ir::{Expr, ExprRef};
use std::collections::HashMap;
use std::rc::Rc;

/// The height of IR expressions (a leaf is 1), memoised by node so that shared subtrees are
/// measured once: the cost is linear in the DAG, not in the expanded tree.
#[derive(Debug, Default)]
pub struct Heights {
    // Keyed by address; the stored `Rc` keeps the node alive so the address is not reused.
    height_of: HashMap<*const Expr, (ExprRef, usize)>,
}

impl Heights {
    /// An empty memo.
    pub fn new() -> Self {
        Self::default()
    }

    /// Distinct nodes measured so far.
    pub fn nodes(&self) -> usize {
        self.height_of.len()
    }

    fn get(&self, e: &ExprRef) -> Option<usize> {
        self.height_of.get(&Rc::as_ptr(e)).map(|(_, h)| *h)
    }

    /// The height of `e`, with an explicit stack (the measured tree may be too deep to recurse).
    pub fn of(&mut self, e: &ExprRef) -> usize {
        if let Some(h) = self.get(e) {
            return h;
        }
        let mut stack: Vec<ExprRef> = vec![e.clone()];
        while let Some(cur) = stack.last().cloned() {
            if self.get(&cur).is_some() {
                stack.pop();
                continue;
            }
            let args = cur.operation().map_or([None, None], |(_, a)| a);
            let depth = stack.len();
            for a in args.into_iter().flatten() {
                if self.get(a).is_none() {
                    stack.push(a.clone());
                }
            }
            if stack.len() > depth {
                continue;
            }
            let below = args.into_iter().flatten().filter_map(|a| self.get(a)).max();
            stack.pop();
            let h = below.unwrap_or(0) + 1;
            self.height_of.insert(Rc::as_ptr(&cur), (cur, h));
        }
        self.get(e).unwrap_or(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_chains_are_measured_once() {
        let mut e = Rc::new(Expr::Param(0));
        for _ in 0..2_000 {
            e = crate::fold::mul(&e, &e);
        }
        let mut h = Heights::new();
        assert_eq!(h.of(&e), 2_001);
        assert_eq!(h.nodes(), 2_001);
        assert_eq!(h.of(&Rc::new(Expr::Num(1.0))), 1);
    }
}
