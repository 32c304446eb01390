//! A case of `twr verify`: parameters changed from their defaults, piecewise-constant
//! inputs and a horizon (drawn by [`crate::setup::Setup::case`], a pure function of (seed,
//! case number), and made smaller by [`mod@crate::shrink`]); what a check found.

use crate::random::Setting;

/// A piecewise-constant signal on the communication grid: `(first step, value)` pieces,
/// the first at step 0, starts increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// The pieces.
    pub pieces: Vec<(usize, Setting)>,
}

impl Signal {
    /// A constant signal.
    pub fn constant(value: Setting) -> Signal {
        Signal {
            pieces: vec![(0, value)],
        }
    }

    /// The value over communication step `k`.
    pub fn at(&self, k: usize) -> Setting {
        let i = self.pieces.partition_point(|&(start, _)| start <= k);
        self.pieces[i.saturating_sub(1)].1
    }

    /// Whether the value changes at the start of step `k` (k > 0).
    pub fn changes_at(&self, k: usize) -> bool {
        self.pieces.iter().any(|&(start, _)| start == k && k > 0)
    }
}

/// One case: what differs from the FMU's defaults, and for how long it runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Case number (0 = every parameter at its default, inputs at their start values).
    pub index: usize,
    /// Parameters set to other values than their start values: (variable index, value).
    pub params: Vec<(usize, Setting)>,
    /// One signal per input of [`crate::setup::Setup::inputs`], in that order.
    pub inputs: Vec<Signal>,
    /// Communication steps of the base step size.
    pub steps: usize,
}

impl Case {
    /// The value of a parameter in this case, if changed.
    pub fn param(&self, variable: usize) -> Option<Setting> {
        self.params
            .iter()
            .find(|(v, _)| *v == variable)
            .map(|&(_, s)| s)
    }

    /// Sets (or changes) a parameter.
    pub fn set_param(&mut self, variable: usize, value: Setting) {
        match self.params.iter_mut().find(|(v, _)| *v == variable) {
            Some(p) => p.1 = value,
            None => self.params.push((variable, value)),
        }
    }

    /// The case cut to `steps` steps (pieces starting later dropped).
    pub fn with_steps(&self, steps: usize) -> Case {
        let mut c = self.clone();
        c.steps = steps;
        for s in &mut c.inputs {
            s.pieces.retain(|&(start, _)| start == 0 || start < steps);
        }
        c
    }
}

/// What a check of one law on one case found.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The law holds; its residual (how far from failing, in the law's own measure).
    Pass(f64),
    /// The law fails: the residual and what was seen.
    Fail(f64, String),
    /// The FMU refused the case (an impossible parameter combination): not evidence.
    Reject(String),
}

/// The smallest failing case found from a failing one, and how.
#[derive(Clone, Debug)]
pub struct Shrunk {
    /// The case.
    pub case: Case,
    /// Its residual and message.
    pub residual: f64,
    /// What was seen.
    pub message: String,
    /// Candidate cases tried.
    pub tries: usize,
}
