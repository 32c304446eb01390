//! Importer of FMI 2.0 and FMI 3.0 Co-Simulation FMUs, for masters, tools and tests: opens a `.fmu`
//! archive ([`open`]), reads any `modelDescription.xml` ([`ModelDescription`]), resolves a
//! shared library's functions ([`Fmi2Library`]) and wraps an instance in safe Rust
//! ([`Fmi2Instance`]; FMI 3.0: [`Fmi3Library`], [`Fmi3Instance`]; either behind one
//! interface for masters: [`Slave`]). It knows nothing about robots; the C types are `twr_fmi2::types`.
//!
//! ```no_run
//! use twr_import::{InstantiateOptions, Slave};
//! let fmu = twr_import::open("target/fmu/TwrPlant.fmu".as_ref())?;
//! let plant = Slave::instantiate(&fmu, "plant", InstantiateOptions::default())?;
//! plant.setup_experiment(None, 0.0, None)?;
//! plant.enter_initialization_mode()?;
//! plant.exit_initialization_mode()?;
//! for k in 0..1000 {
//!     plant.do_step(k as f64 * 1e-3, 1e-3)?;
//! }
//! let theta = fmu.model_description.find("theta").unwrap().value_reference;
//! let mut pitch = [0.0];
//! plant.get_real(&[theta], &mut pitch)?;
//! # anyhow::Ok(())
//! ```

#![warn(missing_docs, clippy::undocumented_unsafe_blocks)]

pub mod archive;
pub mod built;
pub mod cleanup;
pub mod elf;
pub mod fmi3;
pub mod instance;
pub mod library;
pub mod model_description;
pub mod slave;
pub mod watchdog;

pub use archive::{
    ArchiveLimits, OpenedFmu, PLATFORM, PLATFORM_3, Unpacked, file_uri, open, open_counted,
    open_with, set_limits,
};
pub use built::{built_library, target_dir};
pub use fmi3::{Fmi3Instance, Fmi3Library, StepOutcome};
pub use instance::{
    EventInfo, Fmi2Instance, InstantiateOptions, LogBuffer, LogCollector, LogMessage, SavedState,
};
pub use library::{Fmi2Functions, Fmi2Library, Fmi2MeFunctions, ImportError};
pub use model_description::ModelDescription;
pub use slave::{Slave, SlaveLibrary, StepEnd};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
