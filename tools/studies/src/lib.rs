//! Studies of the two-wheeled robot's closed loops, over the co-simulation engine
//! (`twr-cosim`) and the FMUs of the registry: scenario files ([`scenario`], the thesis'
//! own embedded in [`scenarios`]), runs with the thesis' metrics ([`report`],
//! [`metrics`]), stability regions over any grid with certified early stops
//! ([`region`]), the certified sets sampled and proven ([`prove`]), certified bump crossings
//! ([`crossing`]), the reproduction of the thesis' figures and claims ([`reproduce`]),
//! figures ([`plot`]) and the benchmark ([`mod@bench`]).
//!
//! ```no_run
//! use twr_studies::scenario::ScenarioFile;
//! let file = ScenarioFile::parse(twr_studies::scenarios::named("ch4-lfbc").unwrap())?;
//! for run in file.runs()? {
//!     println!("{}: {} on {}", run.name, run.controller, run.preset.name());
//! }
//! # anyhow::Ok(())
//! ```

#![warn(missing_docs)]

pub mod bench;
pub mod chapter7;
pub mod crossing;
pub mod fit;
pub mod metrics;
pub mod platform;
pub mod plot;
pub mod prove;
pub mod region;
pub mod report;
pub mod reproduce;
pub mod scenario;
pub mod scenarios;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
