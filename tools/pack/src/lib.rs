//! Packaging the FMUs of the registry: the `.fmu` archives (FMI 2.0 and 3.0) built from the
//! very binaries they describe ([`fmu_archive`], with each FMU's documentation:
//! [`fmu_docs`]), binaries for other platforms added to them ([`platform_binary`]), the
//! portable release build ([`portable`]: glibc 2.17, stripped), the closed loops as SSP
//! archives ([`closed_loops`]), the FMI cross-check files ([`crosscheck`]) and building
//! and packing every registered FMU ([`registry`]).
//!
//! ```no_run
//! use twr_pack::registry::{Standards, pack_registered_with, release_first};
//! let target = twr_import::built::target_dir();
//! let report = pack_registered_with(
//!     twr_pack::registry::REGISTRY,
//!     &release_first(&target, "release"),
//!     &target.join("fmu"),
//!     false,
//!     Standards::BOTH,
//! )?;
//! println!("{} archives", report.packed.len() + report.packed_fmi3.len());
//! # anyhow::Ok(())
//! ```

#![warn(missing_docs)]

pub mod closed_loops;
pub mod crosscheck;
pub mod fmu_archive;
pub mod fmu_docs;
pub mod platform_binary;
pub mod portable;
pub mod registry;

pub use fmu_archive::pack;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
