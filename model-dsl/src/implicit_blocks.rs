//! The implicit unknowns grouped by the equations that tie them: two unknowns are in one block
//! when a chain of `constraint` equations connects them. Blocks are solved one after the
//! other (each from the pose alone), so their size, not the model's count, bounds the work.

use crate::ir::Model;

/// Largest block the compiler solves (its derivatives use Cramer's rule).
pub const MAX_BLOCK: usize = 3;

/// One block: its unknowns and the equations that mention them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImplicitBlock {
    /// Indices into [`Model::implicit`], increasing.
    pub unknowns: Vec<usize>,
    /// Indices into [`Model::constraints`], increasing.
    pub equations: Vec<usize>,
}

impl ImplicitBlock {
    /// Whether it has as many equations as unknowns.
    pub fn is_square(&self) -> bool {
        self.unknowns.len() == self.equations.len()
    }
}

/// The blocks of `model`, ordered by their first unknown; an unknown no equation mentions is
/// a block of its own with no equation.
pub fn implicit_blocks(model: &Model) -> Vec<ImplicitBlock> {
    let n = model.implicit.len();
    // Union-find over unknowns, linking those of each equation.
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while let Some(&p) = parent.get(i) {
            if p == i {
                break;
            }
            i = p;
        }
        i
    }
    let mentioned: Vec<Vec<usize>> = model
        .constraints
        .iter()
        .map(|c| c.residual.implicit_unknowns())
        .collect();
    for unknowns in &mentioned {
        if let Some((&first, rest)) = unknowns.split_first() {
            for &u in rest {
                let (a, b) = (root(&mut parent, first), root(&mut parent, u));
                if let Some(slot) = parent.get_mut(a.max(b)) {
                    *slot = a.min(b);
                }
            }
        }
    }
    let mut blocks: Vec<(usize, ImplicitBlock)> = Vec::new();
    for u in 0..n {
        let r = root(&mut parent, u);
        match blocks.iter_mut().find(|(root, _)| *root == r) {
            Some((_, b)) => b.unknowns.push(u),
            None => blocks.push((
                r,
                ImplicitBlock {
                    unknowns: vec![u],
                    equations: Vec::new(),
                },
            )),
        }
    }
    for (e, unknowns) in mentioned.iter().enumerate() {
        if let Some(&first) = unknowns.first() {
            let r = root(&mut parent, first);
            if let Some((_, b)) = blocks.iter_mut().find(|(root, _)| *root == r) {
                b.equations.push(e);
            }
        }
    }
    blocks.into_iter().map(|(_, b)| b).collect()
}
