//! Co-simulation of FMI 2.0 and 3.0 FMUs, over `twr-import`'s [`Slave`](twr_import::Slave),
//! knowing nothing about robots. The roles are libcosim's:
//!
//! - the algorithm: [`master::Master`] wires any number of components (explicit
//!   connections, then inputs fed by the output of the same name, then external
//!   [`signal::Signal`]s) and steps them with fixed communication steps in one of its
//!   [`master::Scheme`]s;
//! - observers: [`cosim::cosimulate`] records every (or a chosen) output at every
//!   communication point into a [`trajectory::Trajectory`] or streams it as CSV
//!   ([`trajectory::CsvStream`]);
//! - manipulators: [`signal::Signal`]s and [`input::InputTable`]s set inputs during a run;
//! - a single FMU run as fmpy's `simulate_fmu` does it ([`simulate::simulate`]), and its
//!   linear model ([`linearize::linearize`]);
//! - SSP 1.0 read and write ([`ssp`]).
//!
//! ```no_run
//! use twr_cosim::cosim::{ComponentSpec, CosimSpec, Scheme, cosimulate};
//! let plant = twr_import::open("target/fmu/TwrPlant.fmu".as_ref())?;
//! let controller = twr_import::open("target/fmu/TwrLfbc.fmu".as_ref())?;
//! let names = ["plant".to_owned(), "controller".to_owned()];
//! let start = vec![vec![("theta0".to_owned(), "0.2".to_owned())], Vec::new()];
//! let run = cosimulate(&CosimSpec {
//!     components: ComponentSpec::recording_all(&names, &[&plant, &controller], start),
//!     connections: Vec::new(),
//!     signals: Vec::new(),
//!     start_time: 0.0,
//!     stop_time: 5.0,
//!     step: 1e-3,
//!     yes: false,
//!     scheme: Scheme::GaussSeidel,
//!     wire_by_name: true,
//! })?;
//! println!("{} rows, pitch at the end {:?}", run.len(), run.column("plant.theta"));
//! # anyhow::Ok(())
//! ```

#![warn(missing_docs)]

pub mod cache;
pub mod cosim;
pub mod input;
pub mod linearize;
pub mod master;
pub mod signal;
pub mod simulate;
pub mod ssp;
pub mod trajectory;

pub use input::InputTable;
pub use simulate::{SimulationOptions, simulate};
pub use trajectory::{EndReason, Trajectory};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
