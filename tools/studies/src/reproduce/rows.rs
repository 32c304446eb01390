//! The rows of the claims table.

use std::fmt;

/// Whether our numbers agree with a claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Finding {
    /// Our number under the same conditions supports the claim.
    Agrees,
    /// Our number contradicts it.
    Refuted,
    /// A guarantee the thesis states that cannot be proven as stated (it is false read
    /// strictly); the row gives the reason and the weaker statement that holds.
    NotProvable,
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Finding::Agrees => "agrees",
            Finding::Refuted => "refuted",
            Finding::NotProvable => "not provable as stated",
        })
    }
}

/// One row of the claims table.
#[derive(Clone, Debug)]
pub struct ClaimRow {
    /// The thesis' claim, paraphrased.
    pub claim: &'static str,
    /// Chapter, equation or figure.
    pub source: &'static str,
    /// Our number under the same conditions.
    pub ours: String,
    /// The criterion of the headline verdict and why the sentence implies it.
    pub criterion: String,
    /// Agrees or refuted.
    pub finding: Finding,
    /// Whether every variant agrees, or what the finding depends on.
    pub robust: String,
    /// Why (and the rule applied).
    pub reason: String,
}
