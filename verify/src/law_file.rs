//! The law file of `twr verify` as written: `[experiment]`, `[parameters]`, `[inputs]` and
//! the `[[law]]`s (see tools/README.md, "Law files"). The laws are compiled against an
//! FMU's variables by [`crate::laws`].

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Deserialize;

/// A law file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawFile {
    /// `[experiment]`.
    #[serde(default)]
    pub experiment: ExperimentSection,
    /// `[parameters]`: ranges of the random parameters.
    #[serde(default)]
    pub parameters: BTreeMap<String, [f64; 2]>,
    /// `[inputs]`: ranges of the random inputs.
    #[serde(default)]
    pub inputs: BTreeMap<String, [f64; 2]>,
    /// `[[law]]`s.
    #[serde(default, rename = "law")]
    pub laws: Vec<LawSpec>,
}

/// `[experiment]` of a law file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSection {
    /// Communication step h (s).
    pub step: Option<f64>,
    /// Length of a case (s).
    pub horizon: Option<f64>,
    /// Cases when `--cases` is not given.
    pub cases: Option<usize>,
    /// Pieces of a random input, at most.
    pub segments: Option<usize>,
    /// `"all"` (default): every parameter varies; `"listed"`: those of `[parameters]`.
    pub vary: Option<String>,
    /// Scaled differences below this count as converged (step-convergence,
    /// variable-steps) [default: 10 x the DefaultExperiment tolerance, else 1e-9].
    pub convergence_floor: Option<f64>,
}

/// One `[[law]]`: exactly one of `conserved`, `balance` (+ `rate`), `fixed_point`,
/// `symmetry`, `bound` (+ `min`/`max`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawSpec {
    /// Its name in reports and `--only`.
    pub name: String,
    /// What it states (reports, JUnit).
    pub description: Option<String>,
    /// An expression that stays constant.
    pub conserved: Option<String>,
    /// An expression whose change equals the integral of `rate`.
    pub balance: Option<String>,
    /// The rate of `balance`.
    pub rate: Option<String>,
    /// Variables that stay at their initial values.
    pub fixed_point: Option<Vec<String>>,
    /// Mirrored starts and inputs give mirrored outputs.
    pub symmetry: Option<SymmetrySpec>,
    /// An expression kept within `min`/`max`.
    pub bound: Option<String>,
    /// Lower bound of `bound`.
    pub min: Option<f64>,
    /// Upper bound of `bound`.
    pub max: Option<f64>,
    /// Inputs and parameters held at these values: a number, a Boolean, an enumeration
    /// item's name, or an expression of the parameters.
    #[serde(default)]
    pub when: BTreeMap<String, toml::Value>,
    /// Largest residual that still holds (absolute, in the quantity's unit).
    pub tolerance: f64,
}

/// `symmetry = { negate = [...], odd = [...], even = [...] }`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SymmetrySpec {
    /// Parameters and inputs negated in the mirrored case.
    #[serde(default)]
    pub negate: Vec<String>,
    /// Variables expected to change sign.
    #[serde(default)]
    pub odd: Vec<String>,
    /// Variables expected to stay the same.
    #[serde(default)]
    pub even: Vec<String>,
}

impl LawFile {
    /// Reads and parses a law file.
    pub fn read(path: &Path) -> Result<LawFile> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the law file {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("law file {}", path.display()))
    }

    /// Parses the text of a law file (its laws are compiled later, against an FMU).
    pub fn parse(text: &str) -> Result<LawFile> {
        Ok(toml::from_str(text)?)
    }
}
