//! The `twr` tools as a library: pack `.fmu` archives, read model descriptions, and run
//! an FMU with fmpy's fixed-step semantics.

#![warn(missing_docs)]

pub mod bench;
pub mod cosim;
pub mod crosscheck;
pub mod demo;
pub mod fmu_archive;
pub mod fmu_docs;
pub mod input;
pub mod limits;
pub mod linearize;
pub mod master;
pub mod metrics;
pub mod output;
pub mod platform_binary;
pub mod plot;
pub mod portable;
pub mod quote;
pub mod region;
pub mod registry;
pub mod report;
pub mod reproduce;
pub mod scenario;
pub mod signal;
pub mod simulate;
pub mod ssp;
pub mod suggest;
pub mod trajectory;
pub mod verbosity;
pub mod verify;

pub use fmu_archive::pack;
pub use input::InputTable;
pub use simulate::{SimulationOptions, simulate};
pub use trajectory::{EndReason, Trajectory};
