//! FMI 3.0 export glue for the twr-fmi FMUs, from the same variable tables and
//! [`twr_fmi2::Model`] implementations as their FMI 2.0 export. It knows nothing about
//! robots. This first part generates the FMI 3.0 `modelDescription.xml` ([`xml`]) and
//! exports it from each FMU's binary ([`export_fmi3!`]) so that the packer and the
//! checked-in descriptions take it from the very library they describe; the fmi3 C
//! functions follow.

#![warn(missing_docs)]

pub mod xml;

pub use xml::{event_indicator_vr, instantiation_token, model_description, time_vr};

/// Exports `twrModelDescription3` for `$model`: its FMI 3.0 `modelDescription.xml` as a
/// static C string (NULL if generating it panics: never unwind into C). Use it once per
/// cdylib, beside `twr_fmi2::export_fmi2!`.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        mod __fmi3_exports {
            #![allow(non_snake_case)]
            use super::*;

            #[unsafe(no_mangle)]
            pub extern "C" fn twrModelDescription3() -> *const std::ffi::c_char {
                static XML: std::sync::OnceLock<Option<std::ffi::CString>> =
                    std::sync::OnceLock::new();
                XML.get_or_init(|| {
                    std::panic::catch_unwind($crate::model_description::<$model>)
                        .ok()
                        .and_then(|x| std::ffi::CString::new(x).ok())
                })
                .as_ref()
                .map_or(std::ptr::null(), |s| s.as_ptr())
            }
        }
    };
}
