//! An FMI 2.0 shared library with all 34 common and Co-Simulation functions (and the ten
//! Model Exchange ones where present) resolved into raw function pointers (public, so that robustness tests can call any of
//! them with bad arguments), and the errors of loading and calling it.

use std::ffi::{CStr, c_char, c_int};
use std::fmt;
use std::path::{Path, PathBuf};

use twr_fmi2::types::*;

/// Why loading, instantiating or calling an FMU failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ImportError {
    /// The shared library could not be opened.
    Load {
        /// The library's path.
        path: PathBuf,
        /// The dynamic loader's message.
        reason: String,
    },
    /// The library lacks some `fmi2*` functions.
    MissingSymbols {
        /// The library's path.
        path: PathBuf,
        /// Every missing function name.
        symbols: Vec<&'static str>,
    },
    /// `fmi2Instantiate` returned NULL.
    InstantiateFailed {
        /// The instance name passed.
        instance_name: String,
        /// The messages the FMU logged while failing.
        log: String,
    },
    /// A function returned a status that the wrapper treats as failure.
    Status {
        /// The `fmi2*` function called.
        function: &'static str,
        /// The status it returned.
        status: Fmi2Status,
        /// The messages the FMU logged during that call ("" if none).
        log: String,
    },
    /// A function returned an integer outside the `fmi2Status` enum.
    InvalidStatus {
        /// The `fmi2*` function called.
        function: &'static str,
        /// The value returned.
        value: c_int,
    },
    /// A string argument contains a NUL byte and cannot cross the C ABI.
    NulInString {
        /// Which argument.
        what: &'static str,
    },
    /// Value references and values have different lengths.
    LengthMismatch {
        /// The `fmi2*` function that would have been called.
        function: &'static str,
        /// Number of value references.
        value_references: usize,
        /// Number of values.
        values: usize,
    },
    /// A saved state was given to an instance that did not create it.
    ForeignState {
        /// The `fmi2*` function that would have been called.
        function: &'static str,
    },
    /// The FMU returned a NULL or non-UTF-8 string.
    BadString {
        /// The `fmi2*` function called.
        function: &'static str,
    },
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImportError::Load { path, reason } => {
                write!(f, "cannot load FMU library {}: {reason}", path.display())
            }
            ImportError::MissingSymbols { path, symbols } => write!(
                f,
                "FMU library {} lacks {} function(s): {}",
                path.display(),
                symbols.len(),
                symbols.join(", ")
            ),
            ImportError::InstantiateFailed { instance_name, log } => {
                write!(
                    f,
                    "fmi2Instantiate returned NULL for instance \"{instance_name}\""
                )?;
                if !log.is_empty() {
                    write!(f, "; FMU log: {log}")?;
                }
                Ok(())
            }
            ImportError::Status {
                function,
                status,
                log,
            } => {
                // The status names of FMI 3.0 are FMI 2.0's with its prefix.
                let name = status.name();
                let name = match function.strip_prefix("fmi3") {
                    Some(_) => name.replacen("fmi2", "fmi3", 1),
                    None => name.to_owned(),
                };
                write!(f, "{function} returned {name}")?;
                if !log.is_empty() {
                    write!(f, "; FMU log: {log}")?;
                }
                Ok(())
            }
            ImportError::InvalidStatus { function, value } => {
                write!(f, "{function} returned {value}, which is not an fmi2Status")
            }
            ImportError::NulInString { what } => {
                write!(f, "{what} contains a NUL byte")
            }
            ImportError::LengthMismatch {
                function,
                value_references,
                values,
            } => write!(
                f,
                "{function}: {value_references} value reference(s) but {values} value(s)"
            ),
            ImportError::ForeignState { function } => {
                write!(f, "{function}: the FMU state belongs to another instance")
            }
            ImportError::BadString { function } => {
                write!(f, "{function} returned a NULL or non-UTF-8 string")
            }
        }
    }
}

impl std::error::Error for ImportError {}

/// `fmi2GetTypesPlatform`, `fmi2GetVersion`.
pub type Fmi2GetStringFn = unsafe extern "C" fn() -> *const c_char;
/// `fmi2SetDebugLogging`.
pub type Fmi2SetDebugLoggingFn = unsafe extern "C" fn(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Fmi2StatusRaw;
/// `fmi2Instantiate`.
pub type Fmi2InstantiateFn = unsafe extern "C" fn(
    instance_name: Fmi2String,
    fmu_type: Fmi2TypeRaw,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component;
/// `fmi2FreeInstance`.
pub type Fmi2FreeInstanceFn = unsafe extern "C" fn(c: Fmi2Component);
/// `fmi2SetupExperiment`.
pub type Fmi2SetupExperimentFn = unsafe extern "C" fn(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Terminate`,
/// `fmi2Reset`, `fmi2CancelStep`.
pub type Fmi2ComponentFn = unsafe extern "C" fn(c: Fmi2Component) -> Fmi2StatusRaw;
/// `fmi2GetReal`.
pub type Fmi2GetRealFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2GetInteger`.
pub type Fmi2GetIntegerFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Integer,
) -> Fmi2StatusRaw;
/// `fmi2GetBoolean`.
pub type Fmi2GetBooleanFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2StatusRaw;
/// `fmi2GetString`.
pub type Fmi2GetStringsFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2StatusRaw;
/// `fmi2SetReal`.
pub type Fmi2SetRealFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2SetInteger`.
pub type Fmi2SetIntegerFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Integer,
) -> Fmi2StatusRaw;
/// `fmi2SetBoolean`.
pub type Fmi2SetBooleanFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Boolean,
) -> Fmi2StatusRaw;
/// `fmi2SetString`.
pub type Fmi2SetStringFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2StatusRaw;
/// `fmi2GetFMUstate`.
pub type Fmi2GetFmuStateFn =
    unsafe extern "C" fn(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2StatusRaw;
/// `fmi2SetFMUstate`.
pub type Fmi2SetFmuStateFn =
    unsafe extern "C" fn(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2StatusRaw;
/// `fmi2FreeFMUstate`.
pub type Fmi2FreeFmuStateFn =
    unsafe extern "C" fn(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2StatusRaw;
/// `fmi2SerializedFMUstateSize`.
pub type Fmi2SerializedFmuStateSizeFn =
    unsafe extern "C" fn(c: Fmi2Component, state: Fmi2FmuState, size: *mut usize) -> Fmi2StatusRaw;
/// `fmi2SerializeFMUstate`.
pub type Fmi2SerializeFmuStateFn = unsafe extern "C" fn(
    c: Fmi2Component,
    state: Fmi2FmuState,
    serialized_state: *mut Fmi2Byte,
    size: usize,
) -> Fmi2StatusRaw;
/// `fmi2DeSerializeFMUstate`.
pub type Fmi2DeSerializeFmuStateFn = unsafe extern "C" fn(
    c: Fmi2Component,
    serialized_state: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2StatusRaw;
/// `fmi2GetDirectionalDerivative`.
pub type Fmi2GetDirectionalDerivativeFn = unsafe extern "C" fn(
    c: Fmi2Component,
    v_unknown_ref: *const Fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const Fmi2ValueReference,
    n_known: usize,
    dv_known: *const Fmi2Real,
    dv_unknown: *mut Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2SetRealInputDerivatives`.
pub type Fmi2SetRealInputDerivativesFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    order: *const Fmi2Integer,
    value: *const Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2GetRealOutputDerivatives`.
pub type Fmi2GetRealOutputDerivativesFn = unsafe extern "C" fn(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    order: *const Fmi2Integer,
    value: *mut Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2DoStep`.
pub type Fmi2DoStepFn = unsafe extern "C" fn(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
) -> Fmi2StatusRaw;
/// `fmi2GetStatus`.
pub type Fmi2GetStatusFn = unsafe extern "C" fn(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2StatusRaw,
) -> Fmi2StatusRaw;
/// `fmi2GetRealStatus`.
pub type Fmi2GetRealStatusFn = unsafe extern "C" fn(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Real,
) -> Fmi2StatusRaw;
/// `fmi2GetIntegerStatus`.
pub type Fmi2GetIntegerStatusFn = unsafe extern "C" fn(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Integer,
) -> Fmi2StatusRaw;
/// `fmi2GetBooleanStatus`.
pub type Fmi2GetBooleanStatusFn = unsafe extern "C" fn(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Boolean,
) -> Fmi2StatusRaw;
/// `fmi2GetStringStatus`.
pub type Fmi2GetStringStatusFn = unsafe extern "C" fn(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2String,
) -> Fmi2StatusRaw;

/// `fmi2NewDiscreteStates`.
pub type Fmi2NewDiscreteStatesFn =
    unsafe extern "C" fn(c: Fmi2Component, info: *mut Fmi2EventInfo) -> Fmi2StatusRaw;
/// `fmi2CompletedIntegratorStep`.
pub type Fmi2CompletedIntegratorStepFn = unsafe extern "C" fn(
    c: Fmi2Component,
    no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate_simulation: *mut Fmi2Boolean,
) -> Fmi2StatusRaw;
/// `fmi2SetTime`.
pub type Fmi2SetTimeFn = unsafe extern "C" fn(c: Fmi2Component, time: Fmi2Real) -> Fmi2StatusRaw;
/// `fmi2SetContinuousStates`.
pub type Fmi2SetContinuousStatesFn =
    unsafe extern "C" fn(c: Fmi2Component, x: *const Fmi2Real, nx: usize) -> Fmi2StatusRaw;
/// `fmi2GetDerivatives`, `fmi2GetEventIndicators`, `fmi2GetContinuousStates`,
/// `fmi2GetNominalsOfContinuousStates`.
pub type Fmi2GetVectorFn =
    unsafe extern "C" fn(c: Fmi2Component, out: *mut Fmi2Real, n: usize) -> Fmi2StatusRaw;

/// Declares a struct of function pointers and its loader from one list of (field,
/// symbol, type).
macro_rules! fmi2_functions {
    ($(#[$doc:meta])* $name:ident { $($field:ident: $symbol:literal => $ty:ty,)* }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug)]
        pub struct $name {
            $(
                #[doc = concat!("`", $symbol, "`")]
                pub $field: $ty,
            )*
        }

        impl $name {
            /// The names of the functions, in the order of the standard's header.
            pub const SYMBOLS: &'static [&'static str] = &[$($symbol),*];

            /// Resolves every function; collects the names of the missing ones.
            fn resolve(library: &libloading::Library, path: &Path) -> Result<Self, ImportError> {
                let mut missing = Vec::new();
                $(
                    // SAFETY: the type is the one the standard's header declares for it.
                    let $field = match unsafe {
                        library.get::<$ty>(concat!($symbol, "\0").as_bytes())
                    } {
                        Ok(symbol) => Some(*symbol),
                        Err(_) => {
                            missing.push($symbol);
                            None
                        }
                    };
                )*
                match ($($field,)*) {
                    ($(Some($field),)*) => Ok($name { $($field,)* }),
                    _ => Err(ImportError::MissingSymbols {
                        path: path.to_path_buf(),
                        symbols: missing,
                    }),
                }
            }
        }
    };
}

pub(crate) use fmi2_functions as fmi_functions;

fmi2_functions! {
    /// Raw pointers to every common and Co-Simulation FMI 2.0 function of a library.
    /// Calling them is `unsafe`: the arguments are passed to the FMU unchecked.
    Fmi2Functions {
    get_types_platform: "fmi2GetTypesPlatform" => Fmi2GetStringFn,
    get_version: "fmi2GetVersion" => Fmi2GetStringFn,
    set_debug_logging: "fmi2SetDebugLogging" => Fmi2SetDebugLoggingFn,
    instantiate: "fmi2Instantiate" => Fmi2InstantiateFn,
    free_instance: "fmi2FreeInstance" => Fmi2FreeInstanceFn,
    setup_experiment: "fmi2SetupExperiment" => Fmi2SetupExperimentFn,
    enter_initialization_mode: "fmi2EnterInitializationMode" => Fmi2ComponentFn,
    exit_initialization_mode: "fmi2ExitInitializationMode" => Fmi2ComponentFn,
    terminate: "fmi2Terminate" => Fmi2ComponentFn,
    reset: "fmi2Reset" => Fmi2ComponentFn,
    get_real: "fmi2GetReal" => Fmi2GetRealFn,
    get_integer: "fmi2GetInteger" => Fmi2GetIntegerFn,
    get_boolean: "fmi2GetBoolean" => Fmi2GetBooleanFn,
    get_string: "fmi2GetString" => Fmi2GetStringsFn,
    set_real: "fmi2SetReal" => Fmi2SetRealFn,
    set_integer: "fmi2SetInteger" => Fmi2SetIntegerFn,
    set_boolean: "fmi2SetBoolean" => Fmi2SetBooleanFn,
    set_string: "fmi2SetString" => Fmi2SetStringFn,
    get_fmu_state: "fmi2GetFMUstate" => Fmi2GetFmuStateFn,
    set_fmu_state: "fmi2SetFMUstate" => Fmi2SetFmuStateFn,
    free_fmu_state: "fmi2FreeFMUstate" => Fmi2FreeFmuStateFn,
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize" => Fmi2SerializedFmuStateSizeFn,
    serialize_fmu_state: "fmi2SerializeFMUstate" => Fmi2SerializeFmuStateFn,
    deserialize_fmu_state: "fmi2DeSerializeFMUstate" => Fmi2DeSerializeFmuStateFn,
    get_directional_derivative: "fmi2GetDirectionalDerivative" => Fmi2GetDirectionalDerivativeFn,
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" => Fmi2SetRealInputDerivativesFn,
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" => Fmi2GetRealOutputDerivativesFn,
    do_step: "fmi2DoStep" => Fmi2DoStepFn,
    cancel_step: "fmi2CancelStep" => Fmi2ComponentFn,
    get_status: "fmi2GetStatus" => Fmi2GetStatusFn,
    get_real_status: "fmi2GetRealStatus" => Fmi2GetRealStatusFn,
    get_integer_status: "fmi2GetIntegerStatus" => Fmi2GetIntegerStatusFn,
    get_boolean_status: "fmi2GetBooleanStatus" => Fmi2GetBooleanStatusFn,
    get_string_status: "fmi2GetStringStatus" => Fmi2GetStringStatusFn,
    }
}

fmi2_functions! {
    /// Raw pointers to the ten Model Exchange functions, for a library that has them.
    Fmi2MeFunctions {
    enter_event_mode: "fmi2EnterEventMode" => Fmi2ComponentFn,
    new_discrete_states: "fmi2NewDiscreteStates" => Fmi2NewDiscreteStatesFn,
    enter_continuous_time_mode: "fmi2EnterContinuousTimeMode" => Fmi2ComponentFn,
    completed_integrator_step: "fmi2CompletedIntegratorStep" => Fmi2CompletedIntegratorStepFn,
    set_time: "fmi2SetTime" => Fmi2SetTimeFn,
    set_continuous_states: "fmi2SetContinuousStates" => Fmi2SetContinuousStatesFn,
    get_derivatives: "fmi2GetDerivatives" => Fmi2GetVectorFn,
    get_event_indicators: "fmi2GetEventIndicators" => Fmi2GetVectorFn,
    get_continuous_states: "fmi2GetContinuousStates" => Fmi2GetVectorFn,
    get_nominals_of_continuous_states: "fmi2GetNominalsOfContinuousStates" => Fmi2GetVectorFn,
    }
}

/// An opened FMU shared library with all of its functions resolved.
pub struct Fmi2Library {
    /// The raw function pointers; valid while `self` lives.
    pub functions: Fmi2Functions,
    /// The Model Exchange functions, if the library has all ten.
    pub model_exchange: Option<Fmi2MeFunctions>,
    path: PathBuf,
    // Dropped last: the function pointers above point into it.
    _library: libloading::Library,
}

impl fmt::Debug for Fmi2Library {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Fmi2Library")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl Fmi2Library {
    /// Opens the library (`RTLD_NOW | RTLD_LOCAL`) and resolves all 34 functions.
    pub fn load(path: &Path) -> Result<Self, ImportError> {
        use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
        // A truncated or foreign file would crash the dynamic loader (SIGBUS): look first.
        crate::elf::check_loadable(path).map_err(|e| ImportError::Load {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        // SAFETY: loading runs the library's initialisers; an FMU's code is trusted to
        // be code, once its file has been checked to be a whole library.
        let library: libloading::Library =
            unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
                .map_err(|e| ImportError::Load {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                })?
                .into();
        let functions = Fmi2Functions::resolve(&library, path)?;
        let model_exchange = Fmi2MeFunctions::resolve(&library, path).ok();
        Ok(Fmi2Library {
            functions,
            model_exchange,
            path: path.to_path_buf(),
            _library: library,
        })
    }

    /// The FMU's own `modelDescription.xml` and documentation, read from the
    /// `twrModelDescription` / `twrDocumentation` symbols that `twr_fmi2::export_fmi2!`
    /// exports; `None` for an FMU not built with twr-fmi2.
    pub fn artifacts(&self, model_identifier: &str) -> Option<twr_fmi_core::FmuArtifacts> {
        type Text = unsafe extern "C" fn() -> *const c_char;
        let read = |symbol: &[u8]| -> Option<String> {
            // SAFETY: the symbol, when present, has the signature of `Text` (see export.rs).
            let f = unsafe { self._library.get::<Text>(symbol) }.ok()?;
            // SAFETY: returns a static NUL-terminated string or NULL (checked).
            unsafe { c_string(f(), "twrModelDescription") }.ok()
        };
        Some(twr_fmi_core::FmuArtifacts {
            model_identifier: model_identifier.to_owned(),
            model_description: read(b"twrModelDescription")?,
            documentation_html: read(b"twrDocumentation")?,
        })
    }

    /// The FMI 3.0 `modelDescription.xml` a library built with twr-fmi3 exports
    /// (`twrModelDescription3`), if it does.
    pub fn model_description_3(&self) -> Option<String> {
        type Text = unsafe extern "C" fn() -> *const c_char;
        // SAFETY: the symbol, when present, has the signature of `Text` (twr-fmi3's
        // export_fmi3!).
        let f = unsafe { self._library.get::<Text>(b"twrModelDescription3") }.ok()?;
        // SAFETY: returns a static NUL-terminated string or NULL (checked).
        unsafe { c_string(f(), "twrModelDescription3") }.ok()
    }

    /// The path the library was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The Model Exchange functions, or the error naming the missing ones.
    pub fn model_exchange_functions(&self) -> Result<&Fmi2MeFunctions, ImportError> {
        match &self.model_exchange {
            Some(f) => Ok(f),
            None => Err(Fmi2MeFunctions::resolve(&self._library, &self.path)
                .err()
                .unwrap_or(ImportError::MissingSymbols {
                    path: self.path.clone(),
                    symbols: Vec::new(),
                })),
        }
    }

    /// `fmi2GetTypesPlatform` (`"default"` for standard FMUs).
    pub fn types_platform(&self) -> Result<String, ImportError> {
        // SAFETY: takes no argument; returns a static string or NULL (checked).
        let s = unsafe { (self.functions.get_types_platform)() };
        // SAFETY: NULL is checked by the helper.
        unsafe { c_string(s, "fmi2GetTypesPlatform") }
    }

    /// `fmi2GetVersion` (`"2.0"`).
    pub fn version(&self) -> Result<String, ImportError> {
        // SAFETY: as above.
        let s = unsafe { (self.functions.get_version)() };
        // SAFETY: NULL is checked by the helper.
        unsafe { c_string(s, "fmi2GetVersion") }
    }
}

/// Copies a C string returned by the FMU.
///
/// # Safety
/// `s` is NULL or points to a NUL-terminated string valid for the duration of the call.
pub(crate) unsafe fn c_string(
    s: *const c_char,
    function: &'static str,
) -> Result<String, ImportError> {
    if s.is_null() {
        return Err(ImportError::BadString { function });
    }
    // SAFETY: non-NULL and NUL-terminated per the caller's contract.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map(str::to_owned)
        .map_err(|_| ImportError::BadString { function })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symbol_list_has_the_34_functions_once() {
        assert_eq!(Fmi2Functions::SYMBOLS.len(), 34);
        let mut sorted = Fmi2Functions::SYMBOLS.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), 34);
        assert!(Fmi2Functions::SYMBOLS.iter().all(|s| s.starts_with("fmi2")));
    }

    #[test]
    fn missing_library_is_a_load_error_naming_the_path() {
        let err = Fmi2Library::load(Path::new("/nonexistent/libnothing.so")).unwrap_err();
        assert!(matches!(err, ImportError::Load { .. }));
        assert!(
            err.to_string().contains("/nonexistent/libnothing.so"),
            "{err}"
        );
    }

    #[test]
    fn a_library_without_fmi_functions_names_every_missing_symbol() {
        // libc is loaded in every process and exports no fmi2 function.
        let libc = [
            "/lib/x86_64-linux-gnu/libc.so.6",
            "/usr/lib/x86_64-linux-gnu/libc.so.6",
        ]
        .into_iter()
        .map(Path::new)
        .find(|p| p.is_file())
        .expect("libc.so.6");
        let err = Fmi2Library::load(libc).unwrap_err();
        match &err {
            ImportError::MissingSymbols { symbols, .. } => {
                assert_eq!(symbols.as_slice(), Fmi2Functions::SYMBOLS)
            }
            other => panic!("unexpected {other:?}"),
        }
        let text = err.to_string();
        assert!(text.contains("lacks 34 function(s)"), "{text}");
        assert!(text.contains("fmi2DoStep"), "{text}");
    }

    #[test]
    fn status_errors_name_the_function_status_and_log() {
        let err = ImportError::Status {
            function: "fmi2SetReal",
            status: Fmi2Status::Error,
            log: "vr 99 is unknown".into(),
        };
        assert_eq!(
            err.to_string(),
            "fmi2SetReal returned fmi2Error; FMU log: vr 99 is unknown"
        );
        let err = ImportError::InvalidStatus {
            function: "fmi2DoStep",
            value: 42,
        };
        assert_eq!(
            err.to_string(),
            "fmi2DoStep returned 42, which is not an fmi2Status"
        );
        let err = ImportError::LengthMismatch {
            function: "fmi2GetReal",
            value_references: 2,
            values: 3,
        };
        assert_eq!(
            err.to_string(),
            "fmi2GetReal: 2 value reference(s) but 3 value(s)"
        );
    }
}
