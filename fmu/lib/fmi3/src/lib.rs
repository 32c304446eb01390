//! The FMI 3.0 skin of the twr-fmi export core, for the same variable tables and
//! [`twr_fmi_core::Model`] implementations as the FMI 2.0 skin. It knows nothing about
//! robots: [`xml`] writes the FMI 3.0 `modelDescription.xml`, [`ffi`] implements every
//! fmi3 function over the core's instance (the one behind an FMI 2.0 instance too),
//! [`state_machine`] holds FMI 3.0's calling sequences as tables, and [`export_fmi3!`]
//! exports the symbols.
//!
//! Supported: Co-Simulation without event mode (a run that ends inside a step reports
//! `terminateSimulation`), Model Exchange for models that provide it, FMU states with
//! the same serialized format as FMI 2.0, directional derivatives where the model
//! provides them. Not provided (fmi3Error with the reason): clocks, Scheduled
//! Execution, configuration mode, adjoint and output derivatives, intermediate update.
//!
//! ```
//! use twr_example_van_der_pol::VanDerPol;
//! // The same model's FMI 3.0 description, from the same variable table; its crate adds
//! // `twr_fmi3::export_fmi3!(VanDerPol);`.
//! let xml = twr_fmi3::model_description::<VanDerPol>();
//! assert!(xml.contains(r#"fmiVersion="3.0""#) && xml.contains("<Float64"));
//! assert!(xml.contains(&twr_fmi3::instantiation_token::<VanDerPol>()));
//! ```

#![warn(missing_docs, clippy::undocumented_unsafe_blocks)]

mod export;
pub mod ffi;
/// The core, for [`export_fmi3!`].
pub use twr_fmi_core as core;
pub mod state_machine;
pub mod types;
pub mod xml;

pub use xml::{event_indicator_vr, instantiation_token, model_description, time_vr};

/// [`instantiation_token`], computed once per model (it renders the description) and then
/// read from a cache: every fmi3Instantiate* compares it.
pub fn cached_instantiation_token<M: twr_fmi_core::Model>() -> String {
    twr_fmi_core::cached_uuid::<M>(1, instantiation_token::<M>)
}

#[cfg(test)]
mod tests {
    /// The skin makes no error message itself: every message comes from the core's
    /// errors module, which the documentation lists.
    #[test]
    fn every_error_message_is_made_in_the_core() {
        twr_fmi_core::errors::assert_messages_made_here(&[
            ("ffi.rs", include_str!("ffi.rs")),
            ("export.rs", include_str!("export.rs")),
            ("state_machine.rs", include_str!("state_machine.rs")),
            ("xml.rs", include_str!("xml.rs")),
        ]);
    }
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
