//! What every engine of the twr toolkit shares (co-simulation, verification, studies,
//! packaging, and the fronts over them): the checks of sizes and times before work
//! starts ([`limits`]), output files that appear only complete ([`output`]), "did you
//! mean" suggestions ([`suggest`]), how much to say on stderr ([`verbosity`] and the
//! [`progress!`], [`detail!`], [`warning!`] macros) and quoting for printed command lines
//! and snippets ([`quote`]).
//!
//! ```
//! use twr_common::{limits, quote};
//! assert_eq!(limits::steps(0.0, 1.0, 0.1, "--stop/--step").unwrap(), 10);
//! assert!(limits::threads(100_000, "--threads").is_err());
//! assert_eq!(quote::command(&["twr", "verify", "my fmu.fmu"]), "twr verify 'my fmu.fmu'");
//! ```

#![warn(missing_docs)]

pub mod limits;
pub mod output;
pub mod quote;
pub mod suggest;
pub mod verbosity;
