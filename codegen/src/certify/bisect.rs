//! The branch and bound: breadth-first bisection of the undecided boxes, each level evaluated
//! in parallel and kept in order, so the result does not depend on the number of threads.

use super::verdict::{BoxVerdict, Scratch};
use super::{Certifier, PoseBox};
use rayon::prelude::*;

/// The outcome of [`Certifier::certify`]: the region split into certified, refused and
/// undecided boxes. Volumes are over the coordinates the region sweeps (`hi > lo`), in SI
/// (`m^k rad^j`; 1 for a region that sweeps none), and add up to the region's up to rounding.
#[derive(Clone, Debug, PartialEq)]
pub struct Certification {
    /// Boxes whose every pose is proven reachable and regular, in the order they were decided.
    pub certified: Vec<PoseBox>,
    /// Boxes none of whose poses is reachable.
    pub refused: Vec<PoseBox>,
    /// Boxes left undecided at the depth limit or when the budget ran out.
    pub undecided: Vec<PoseBox>,
    /// The certified boxes' volume.
    pub certified_volume: f64,
    /// The refused boxes' volume.
    pub refused_volume: f64,
    /// The undecided boxes' volume.
    pub undecided_volume: f64,
    /// The region's volume.
    pub region_volume: f64,
    /// Boxes evaluated (the region counts one).
    pub boxes_evaluated: usize,
    /// The deepest level evaluated (0: the region only).
    pub depth: u32,
}

impl Certification {
    /// The certified share of the region's volume (0 for a region of volume 0).
    pub fn certified_fraction(&self) -> f64 {
        fraction(self.certified_volume, self.region_volume)
    }

    /// The refused share of the region's volume.
    pub fn refused_fraction(&self) -> f64 {
        fraction(self.refused_volume, self.region_volume)
    }
}

/// `part / whole`, 0 when `whole` is not positive.
fn fraction(part: f64, whole: f64) -> f64 {
    if whole > 0.0 { part / whole } else { 0.0 }
}

impl Certifier {
    /// Splits `region` into certified, refused and undecided boxes: level 0 is the region,
    /// each undecided box of a level is bisected into the next one (at the midpoint of the
    /// swept coordinate that made most of its Jacobian enclosures' widths, unless that one is
    /// below 1/16 of the widest relative to the region; else, or where the enclosures were not
    /// computed, of its widest swept coordinate, relative to the region's width in it; ties to
    /// the lowest index) until [`CertifyConfig::max_depth`](super::CertifyConfig::max_depth) or the
    /// budget of [`CertifyConfig::max_boxes`](super::CertifyConfig::max_boxes) evaluations
    /// (a box whose children would exceed it stays undecided). Each level is evaluated in
    /// parallel on the current rayon pool; the result is the same for any number of threads.
    /// `progress` receives the number of boxes evaluated so far after each level.
    pub fn certify(&self, region: &PoseBox, progress: &(dyn Fn(usize) + Sync)) -> Certification {
        let swept = region.swept();
        let mut out = Certification {
            certified: Vec::new(),
            refused: Vec::new(),
            undecided: Vec::new(),
            certified_volume: 0.0,
            refused_volume: 0.0,
            undecided_volume: 0.0,
            region_volume: region.volume_over(&swept),
            boxes_evaluated: 0,
            depth: 0,
        };
        // A malformed region is evaluated (undecided) but not bisected: its halves would be too.
        let well_formed = region.lo.len() == self.n
            && region.hi.len() == self.n
            && (region.lo.iter().zip(&region.hi))
                .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo <= hi);
        let max_depth = if well_formed {
            self.config.max_depth
        } else {
            0
        };
        let budget = self.config.max_boxes;
        let mut level = vec![region.clone()];
        if budget == 0 {
            out.undecided = level;
            progress(0);
            return volumes(out, &swept);
        }
        loop {
            let verdicts: Vec<(BoxVerdict, Option<usize>)> = level
                .par_iter()
                .map_init(Scratch::new, |scratch, b| {
                    (self.verdict(b, scratch), scratch.split_hint())
                })
                .collect();
            out.boxes_evaluated += level.len();
            let mut next = Vec::new();
            for (b, (verdict, hint)) in level.into_iter().zip(verdicts) {
                match verdict {
                    BoxVerdict::Certified => out.certified.push(b),
                    BoxVerdict::Refused { .. } => out.refused.push(b),
                    BoxVerdict::Undecided => {
                        let room = out.boxes_evaluated + next.len() + 2 <= budget;
                        let halves = (room && out.depth < max_depth)
                            .then(|| bisect(&b, region, &swept, hint))
                            .flatten();
                        match halves {
                            Some((low, high)) => next.extend([low, high]),
                            None => out.undecided.push(b),
                        }
                    }
                }
            }
            progress(out.boxes_evaluated);
            if next.is_empty() {
                break;
            }
            level = next;
            out.depth += 1;
        }
        volumes(out, &swept)
    }
}

/// Fills in the volumes of the boxes of `out`.
fn volumes(mut out: Certification, swept: &[usize]) -> Certification {
    // From +0: `Iterator::sum` of no `f64` is -0.
    let total = |boxes: &[PoseBox]| (boxes.iter()).fold(0.0, |s, b| s + b.volume_over(swept));
    out.certified_volume = total(&out.certified);
    out.refused_volume = total(&out.refused);
    out.undecided_volume = total(&out.undecided);
    out
}

/// Below this share of the widest relative width, a coordinate is not bisected on a hint.
const HINT_SHARE: f64 = 1.0 / 16.0;

/// The halves of `b` at the midpoint of coordinate `hint` (the one that made most of the
/// Jacobian enclosures' widths) when it is swept and its width relative to `region`'s is at
/// least [`HINT_SHARE`] of the widest, else of its widest coordinate among `swept` (width
/// relative to `region`'s; ties to the lowest index); `None` if that width cannot be halved in
/// `f64`.
fn bisect(
    b: &PoseBox,
    region: &PoseBox,
    swept: &[usize],
    hint: Option<usize>,
) -> Option<(PoseBox, PoseBox)> {
    let relative = |i: usize| -> Option<f64> {
        let width = b.hi.get(i)? - b.lo.get(i)?;
        let full = region.hi.get(i)? - region.lo.get(i)?;
        Some(width / full)
    };
    let mut widest: Option<(usize, f64)> = None;
    for &i in swept {
        let r = relative(i)?;
        // Strictly wider: a tie keeps the lower index.
        if widest.is_none_or(|(_, w)| r > w) {
            widest = Some((i, r));
        }
    }
    let (mut i, w) = widest?;
    if let Some(h) = hint.filter(|h| swept.contains(h))
        && relative(h).is_some_and(|r| r >= HINT_SHARE * w)
    {
        i = h;
    }
    let (lo, hi) = (*b.lo.get(i)?, *b.hi.get(i)?);
    let mid = 0.5 * lo + 0.5 * hi;
    if !(lo < mid && mid < hi) {
        return None;
    }
    let (mut low, mut high) = (b.clone(), b.clone());
    *low.hi.get_mut(i)? = mid;
    *high.lo.get_mut(i)? = mid;
    Some((low, high))
}
