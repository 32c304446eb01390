//! Shrinking a failing case toward the smallest case that still fails.

use crate::case::{Case, Outcome, Shrunk, Signal};
use crate::setup::Setup;

/// Shrinks a failing case: fewest parameters changed from their defaults, then the
/// shortest input signals (constant at the start value, fewer pieces, pieces at the start
/// value), then the shortest horizon (at least `min_steps`), repeated while any helps;
/// at most `budget` candidates.
pub fn shrink(
    setup: &Setup,
    case: Case,
    residual: f64,
    message: String,
    min_steps: usize,
    budget: usize,
    mut check: impl FnMut(&Case) -> Outcome,
) -> Shrunk {
    let mut best = Shrunk {
        case,
        residual,
        message,
        tries: 0,
    };
    let mut attempt = |best: &mut Shrunk, candidate: Case| -> bool {
        if best.tries >= budget || candidate == best.case {
            return false;
        }
        best.tries += 1;
        match check(&candidate) {
            Outcome::Fail(r, m) => {
                *best = Shrunk {
                    case: candidate,
                    residual: r,
                    message: m,
                    tries: best.tries,
                };
                true
            }
            _ => false,
        }
    };
    loop {
        let mut progress = false;
        for i in (0..best.case.params.len()).rev() {
            let mut c = best.case.clone();
            c.params.remove(i);
            progress |= attempt(&mut best, c);
        }
        for (j, input) in setup.inputs.iter().enumerate() {
            let constant = Signal::constant(input.start);
            if best.case.inputs[j] != constant {
                let mut c = best.case.clone();
                c.inputs[j] = constant;
                if attempt(&mut best, c) {
                    progress = true;
                    continue;
                }
            }
            for p in (1..best.case.inputs[j].pieces.len()).rev() {
                let mut c = best.case.clone();
                c.inputs[j].pieces.remove(p);
                progress |= attempt(&mut best, c);
            }
            for p in 0..best.case.inputs[j].pieces.len() {
                if best.case.inputs[j].pieces[p].1 != input.start {
                    let mut c = best.case.clone();
                    c.inputs[j].pieces[p].1 = input.start;
                    progress |= attempt(&mut best, c);
                }
            }
        }
        // The shortest horizon, by bisection (a law that fails at n steps mostly fails
        // at every longer horizon).
        let (mut lo, mut hi) = (min_steps.max(1) - 1, best.case.steps);
        while hi - lo > 1 && best.tries < budget {
            let mid = lo + (hi - lo) / 2;
            let candidate = best.case.with_steps(mid);
            if attempt(&mut best, candidate) {
                hi = mid;
                progress = true;
            } else {
                lo = mid;
            }
        }
        if !progress || best.tries >= budget {
            return best;
        }
    }
}
