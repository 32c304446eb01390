//! The FMI 2.0 skin of the twr-fmi export core (Co-Simulation, and Model Exchange where a
//! model provides it): the C types ([`types`]), the calling-sequence tables
//! ([`state_machine`]), the entry points ([`ffi`], exported as `#[no_mangle]` symbols by
//! [`export_fmi2!`]) and the FMI 2.0 `modelDescription.xml` ([`model_description`]). The
//! model, its instance, values, errors, FMU-state format and documentation are the core's
//! ([`twr_fmi_core`]); this crate knows nothing about robots. (Loading FMUs is the job of
//! `twr-import`.)
//!
//! ```
//! use twr_example_van_der_pol::VanDerPol;
//! // A model of the core (here the repository's example) has an FMI 2.0 description whose
//! // guid is a hash of its interface; its crate exports the fmi2 functions with one line,
//! // `twr_fmi2::export_fmi2!(VanDerPol, model_exchange);`.
//! let xml = twr_fmi2::model_description::<VanDerPol>();
//! assert!(xml.contains(r#"fmiVersion="2.0""#) && xml.contains("<ModelExchange"));
//! assert!(xml.contains(&twr_fmi2::guid::<VanDerPol>()));
//! ```

#![warn(missing_docs, clippy::undocumented_unsafe_blocks)]

mod export;
pub mod ffi;
pub mod state_machine;
pub mod types;
mod xml;

/// The core, for [`export_fmi2!`] and for FMU crates that name one crate only.
pub use twr_fmi_core as core;
use twr_fmi_core::{FmuArtifacts, Model, cached_uuid, uuid_of};
pub use xml::model_description;

/// The guid of model `M`: a hash of its whole FMI 2.0 interface (the modelDescription with
/// the guid left out), formatted as a UUID. Any change of a variable, unit, default or flag
/// changes it, and fmi2Instantiate rejects a modelDescription of another build. Computed
/// once per model (it renders the XML) and then read from a cache: fmi2Instantiate needs
/// it.
pub fn guid<M: Model>() -> String {
    cached_uuid::<M>(0, || uuid_of(&xml::interface_text::<M>()))
}

/// The artifacts of model `M` for packing: its FMI 2.0 modelDescription and its
/// documentation page.
pub fn artifacts<M: Model>() -> FmuArtifacts {
    FmuArtifacts {
        model_identifier: M::INFO.model_identifier.to_owned(),
        model_description: model_description::<M>(),
        documentation_html: twr_fmi_core::documentation_html::<M>(&guid::<M>()),
    }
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
