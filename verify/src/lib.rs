//! `twr verify`: property-based verification of any FMI 2.0 or 3.0 FMU. Generic laws
//! (determinism, reset, FMU state, step-size convergence, variable steps, bounds,
//! ModelStructure, directional derivatives; Co-Simulation, and Model Exchange where
//! present) and the laws of a TOML file, each checked on random cases that are pure
//! functions of (seed, case number); a failure is shrunk to a minimal case and printed
//! with a one-line reproduction; a JUnit report for CI.
//!
//! ```no_run
//! use twr_verify::{VerifyOptions, verify};
//! let options = VerifyOptions {
//!     fmu: "target/fmu/TwrPlant.fmu".into(),
//!     laws: Some("modelDescription/laws/TwrPlant.toml".into()),
//!     cases: Some(16),
//!     seed: 1,
//!     only: Vec::new(),
//!     shrink_budget: 200,
//! };
//! let report = verify(&options, |_, _, r| println!("{}: {:?}", r.law.name(), r.verdict))?;
//! assert!(report.passed());
//! # anyhow::Ok(())
//! ```

pub mod case;
pub mod generic;
pub mod law_file;
pub mod laws;
pub mod random;
pub mod report;
pub mod run;
pub mod setup;
pub mod shrink;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, bail};

use case::{Case, Outcome, Shrunk};
use generic::Generic;
use law_file::LawFile;
use laws::UserLaw;
use setup::Setup;
use shrink::shrink;

/// What to verify and how.
#[derive(Clone, Debug)]
pub struct VerifyOptions {
    /// The FMU (archive or unpacked directory).
    pub fmu: PathBuf,
    /// A law file.
    pub laws: Option<PathBuf>,
    /// Cases [default: the law file's, else [`DEFAULT_CASES`]].
    pub cases: Option<usize>,
    /// Seed of the random cases.
    pub seed: u64,
    /// Only the laws of these names (all when empty).
    pub only: Vec<String>,
    /// Candidate cases tried while shrinking one failure, at most.
    pub shrink_budget: usize,
}

/// Cases when neither `--cases` nor the law file says.
pub const DEFAULT_CASES: usize = 32;

/// A law to check: generic or from the law file.
#[derive(Clone, Debug)]
pub enum Law {
    /// Built in.
    Generic(Generic),
    /// From the law file.
    User(UserLaw),
}

impl Law {
    /// Its name.
    pub fn name(&self) -> &str {
        match self {
            Law::Generic(g) => g.name(),
            Law::User(u) => &u.name,
        }
    }

    /// What it states.
    pub fn description(&self) -> &str {
        match self {
            Law::Generic(g) => g.description(),
            Law::User(u) => &u.description,
        }
    }

    fn min_steps(&self) -> usize {
        match self {
            Law::Generic(g) => g.min_steps(),
            Law::User(u) => u.min_steps(),
        }
    }

    fn check(&self, setup: &Setup, case: &Case) -> Outcome {
        match self {
            Law::Generic(g) => g.check(setup, case),
            Law::User(u) => u.check(setup, case),
        }
    }

    /// The case as the law runs it (a user law's `when` applied).
    pub fn condition(&self, setup: &Setup, case: &Case) -> Case {
        match self {
            Law::Generic(_) => case.clone(),
            Law::User(u) => u.condition(setup, case),
        }
    }

    /// Whether it compares bits (its residual is a difference that must be 0).
    pub fn is_bitwise(&self) -> bool {
        matches!(
            self,
            Law::Generic(
                Generic::Determinism
                    | Generic::Reset
                    | Generic::FmuState
                    | Generic::SerializedState
                    | Generic::Dependencies
                    | Generic::MeDeterminism
                    | Generic::MeReset
                    | Generic::MeFmuState
                    | Generic::MeDependencies
            )
        )
    }

    /// Whether its cases run on the Co-Simulation interface (`twr simulate` reproduces them).
    pub fn is_co_simulation(&self) -> bool {
        !self.name().starts_with("me/")
    }
}

/// How one law came out.
#[derive(Clone, Debug)]
pub enum Verdict {
    /// Held on every accepted case.
    Pass {
        /// The largest residual seen.
        worst: f64,
        /// The case where it was seen.
        worst_case: usize,
        /// A remark (e.g. the observed order of convergence).
        note: Option<String>,
    },
    /// Failed: the first failing case and its shrunk form.
    Fail {
        /// The case number that failed first.
        case: usize,
        /// The shrunk case (conditioned as the law runs it).
        shrunk: Shrunk,
    },
    /// Does not apply to this FMU.
    Skip(String),
    /// The FMU refused every case: nothing was verified.
    NoCase(String),
}

/// One law's result.
#[derive(Clone, Debug)]
pub struct LawResult {
    /// The law.
    pub law: Law,
    /// Its verdict.
    pub verdict: Verdict,
    /// Cases it was checked on (accepted by the FMU).
    pub checked: usize,
    /// Cases the FMU refused (impossible parameter combinations), and the first reason.
    pub rejected: (usize, Option<String>),
    /// Time spent (s).
    pub seconds: f64,
}

/// The result of a verification.
pub struct Report {
    /// The setup (FMU, grid, variables).
    pub setup: Setup,
    /// The options.
    pub options: VerifyOptions,
    /// Cases per law.
    pub cases: usize,
    /// Each law's result, in order.
    pub results: Vec<LawResult>,
    /// Total time (s).
    pub seconds: f64,
}

impl Report {
    /// Whether every law held (skipped ones aside).
    pub fn passed(&self) -> bool {
        self.results
            .iter()
            .all(|r| matches!(r.verdict, Verdict::Pass { .. } | Verdict::Skip(_)))
    }
}

/// The laws to check: the generic ones, then the law file's, filtered by `only`.
pub fn laws_of(setup: &Setup, file: &LawFile, only: &[String]) -> Result<Vec<Law>> {
    let mut laws: Vec<Law> = Generic::ALL.iter().map(|&g| Law::Generic(g)).collect();
    for spec in &file.laws {
        let law = UserLaw::compile(spec, setup.scope())?;
        if laws.iter().any(|l| l.name() == law.name) {
            bail!(
                "law `{}` is defined twice (or shadows a generic law)",
                law.name
            );
        }
        laws.push(Law::User(law));
    }
    for name in only {
        if !laws.iter().any(|l| l.name() == name) {
            let known: Vec<&str> = laws.iter().map(Law::name).collect();
            bail!("--only {name}: no such law (known: {})", known.join(", "));
        }
    }
    if !only.is_empty() {
        laws.retain(|l| only.iter().any(|n| n == l.name()));
    }
    Ok(laws)
}

/// Opens the FMU and verifies it; `progress` hears of each law as it finishes.
pub fn verify(
    options: &VerifyOptions,
    mut progress: impl FnMut(&Setup, usize, &LawResult),
) -> Result<Report> {
    let started = Instant::now();
    let file = match &options.laws {
        Some(path) => LawFile::read(path)?,
        None => LawFile::default(),
    };
    let fmu = twr_import::open(&options.fmu)?;
    twr_import::watchdog::set_context("loading the FMU and reading its defaults");
    let setup = Setup::new(fmu, &file, options.seed)?;
    let laws = laws_of(&setup, &file, &options.only)?;
    let cases = match options.cases {
        Some(n) => twr_common::limits::count(n, twr_common::limits::MAX_CASES, "--cases")?,
        None => match file.experiment.cases {
            Some(n) => {
                twr_common::limits::count(n, twr_common::limits::MAX_CASES, "[experiment] cases =")?
            }
            None => DEFAULT_CASES,
        },
    }
    .max(1);
    let mut results = Vec::new();
    for law in laws {
        // Each case is drawn when it runs (a pure function of seed and number): nothing
        // is sized by the number of cases.
        let all = (0..cases).map(|i| setup.case(options.seed, i));
        let result = check_law(&setup, law, all, options.shrink_budget);
        progress(&setup, cases, &result);
        results.push(result);
    }
    Ok(Report {
        setup,
        options: options.clone(),
        cases,
        results,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// One law on every case: the first failure is shrunk.
pub fn check_law(
    setup: &Setup,
    law: Law,
    cases: impl IntoIterator<Item = Case>,
    budget: usize,
) -> LawResult {
    let started = Instant::now();
    let mut result = LawResult {
        verdict: Verdict::Skip(String::new()),
        checked: 0,
        rejected: (0, None),
        seconds: 0.0,
        law,
    };
    if let Law::Generic(g) = &result.law
        && let Some(reason) = g.skip_reason(setup)
    {
        result.verdict = Verdict::Skip(reason);
        return result;
    }
    let law = &result.law;
    let (mut worst, mut worst_case) = (0.0f64, 0);
    let mut orders = Vec::new();
    let mut verdict = None;
    for case in cases {
        let case = &case.with_steps(case.steps.max(law.min_steps()));
        twr_import::watchdog::set_context(format!("law `{}`, case {}", law.name(), case.index));
        match law.check(setup, case) {
            Outcome::Pass(r) => {
                result.checked += 1;
                if r > worst || result.checked == 1 {
                    (worst, worst_case) = (r.max(worst), case.index);
                }
                if matches!(law, Law::Generic(Generic::StepConvergence))
                    && let Some(p) = generic::observed_order(setup, case)
                {
                    orders.push(p);
                }
            }
            Outcome::Reject(why) => {
                result.rejected.0 += 1;
                result.rejected.1.get_or_insert(why);
            }
            Outcome::Fail(residual, message) => {
                result.checked += 1;
                twr_import::watchdog::set_context(format!(
                    "law `{}`, shrinking the failure of case {}",
                    law.name(),
                    case.index
                ));
                let mut shrunk = shrink(
                    setup,
                    case.clone(),
                    residual,
                    message,
                    law.min_steps(),
                    budget,
                    |c| law.check(setup, c),
                );
                shrunk.case = law.condition(setup, &shrunk.case);
                verdict = Some(Verdict::Fail {
                    case: case.index,
                    shrunk,
                });
                break;
            }
        }
    }
    result.verdict = verdict.unwrap_or_else(|| {
        if result.checked == 0 {
            Verdict::NoCase(result.rejected.1.clone().unwrap_or_default())
        } else {
            orders.sort_by(f64::total_cmp);
            Verdict::Pass {
                worst,
                worst_case,
                note: if !orders.is_empty() {
                    Some(format!(
                        "observed order {:.2} (median of {} cases above the floor)",
                        orders[orders.len() / 2],
                        orders.len()
                    ))
                } else if matches!(law, Law::Generic(Generic::StepConvergence)) {
                    Some(format!(
                        "every difference below the floor {:e}: converged, no order to measure",
                        setup.floor
                    ))
                } else {
                    None
                },
            }
        }
    });
    result.seconds = started.elapsed().as_secs_f64();
    result
}

/// The path as the user wrote it, as one shell word (quoted where needed).
pub fn shown(path: &Path) -> String {
    twr_common::quote::shell(&path.display().to_string()).into_owned()
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
