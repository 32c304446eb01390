//! Importer of an FMI 2.0 Co-Simulation shared library (feature `import`).
//!
//! [`Fmi2Library`] resolves all 34 common and Co-Simulation functions into raw function
//! pointers (public, so that robustness tests can call any of them with bad arguments);
//! [`Fmi2Instance`] is a safe wrapper over one instance. The variadic logger is a small C
//! shim (`csrc/import_logger.c`) that formats the message and forwards the text to Rust.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crate::types::{
    FMI2_FALSE, FMI2_TRUE, Fmi2Boolean, Fmi2Byte, Fmi2CallbackFunctions, Fmi2CallbackLogger,
    Fmi2Component, Fmi2ComponentEnvironment, Fmi2FmuState, Fmi2Integer, Fmi2Real, Fmi2Status,
    Fmi2StatusKind, Fmi2StatusKindRaw, Fmi2StatusRaw, Fmi2String, Fmi2Type, Fmi2TypeRaw,
    Fmi2ValueReference,
};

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
                write!(f, "{function} returned {}", status.name())?;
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

/// Declares [`Fmi2Functions`] and its loader from one list of (field, symbol, type).
macro_rules! fmi2_functions {
    ($($field:ident: $symbol:literal => $ty:ty,)*) => {
        /// Raw pointers to every common and Co-Simulation FMI 2.0 function of a library.
        /// Calling them is `unsafe`: the arguments are passed to the FMU unchecked.
        #[derive(Clone, Copy, Debug)]
        pub struct Fmi2Functions {
            $(
                #[doc = concat!("`", $symbol, "`")]
                pub $field: $ty,
            )*
        }

        impl Fmi2Functions {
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
                    ($(Some($field),)*) => Ok(Fmi2Functions { $($field,)* }),
                    _ => Err(ImportError::MissingSymbols {
                        path: path.to_path_buf(),
                        symbols: missing,
                    }),
                }
            }
        }
    };
}

fmi2_functions! {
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

/// An opened FMU shared library with all of its functions resolved.
pub struct Fmi2Library {
    /// The raw function pointers; valid while `self` lives.
    pub functions: Fmi2Functions,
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
        // SAFETY: loading runs the library's initialisers; an FMU is trusted code.
        let library: libloading::Library =
            unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
                .map_err(|e| ImportError::Load {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                })?
                .into();
        let functions = Fmi2Functions::resolve(&library, path)?;
        Ok(Fmi2Library {
            functions,
            path: path.to_path_buf(),
            _library: library,
        })
    }

    /// The FMU's own `modelDescription.xml` and documentation, read from the
    /// `twrModelDescription` / `twrDocumentation` symbols that [`crate::export_fmi2!`]
    /// exports; `None` for an FMU not built with twr-fmi2.
    pub fn artifacts(&self, model_identifier: &str) -> Option<crate::FmuArtifacts> {
        type Text = unsafe extern "C" fn() -> *const c_char;
        let read = |symbol: &[u8]| -> Option<String> {
            // SAFETY: the symbol, when present, has the signature of `Text` (see export.rs).
            let f = unsafe { self._library.get::<Text>(symbol) }.ok()?;
            // SAFETY: returns a static NUL-terminated string or NULL (checked).
            unsafe { c_string(f(), "twrModelDescription") }.ok()
        };
        Some(crate::FmuArtifacts {
            model_identifier: model_identifier.to_owned(),
            model_description: read(b"twrModelDescription")?,
            documentation_html: read(b"twrDocumentation")?,
        })
    }

    /// The path the library was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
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
unsafe fn c_string(s: *const c_char, function: &'static str) -> Result<String, ImportError> {
    if s.is_null() {
        return Err(ImportError::BadString { function });
    }
    // SAFETY: non-NULL and NUL-terminated per the caller's contract.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map(str::to_owned)
        .map_err(|_| ImportError::BadString { function })
}

/// One message the FMU sent to the logger callback.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogMessage {
    /// The instance name the FMU passed.
    pub instance_name: String,
    /// The status as the FMU passed it (see [`LogMessage::status`]).
    pub status_raw: Fmi2StatusRaw,
    /// The log category.
    pub category: String,
    /// The formatted message.
    pub message: String,
}

impl LogMessage {
    /// The status, or `None` if the FMU passed a value outside the enum.
    pub fn status(&self) -> Option<Fmi2Status> {
        Fmi2Status::from_raw(self.status_raw)
    }
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let status = self.status().map_or("fmi2Status?", Fmi2Status::name);
        write!(
            f,
            "[{}] {status} {}: {}",
            self.instance_name, self.category, self.message
        )
    }
}

/// The messages of one instance, shared with its logger callback.
pub type LogBuffer = Arc<Mutex<Vec<LogMessage>>>;

/// Signature of the Rust sink the C shim forwards formatted messages to.
type LogSinkFn = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    text: *const c_char,
);

/// The component environment: the C shim reads `sink` (first field) and passes `self` back.
#[repr(C)]
struct LoggerEnv {
    sink: LogSinkFn,
    messages: LogBuffer,
    echo: bool,
    /// Messages received so far (never reset, unlike the buffer, which may be taken):
    /// every wrapped call reads it before calling the FMU, so it must not need the lock.
    received: AtomicUsize,
}

unsafe extern "C" {
    /// The C shim (`csrc/import_logger.c`): formats and forwards to `LoggerEnv::sink`.
    fn twr_fmi2_logger(
        env: Fmi2ComponentEnvironment,
        instance_name: Fmi2String,
        status: c_int,
        category: Fmi2String,
        message: Fmi2String,
        ...
    );
}

/// Lossy copy of a possibly NULL C string.
///
/// # Safety
/// `s` is NULL or NUL-terminated.
unsafe fn lossy(s: *const c_char) -> String {
    if s.is_null() {
        String::new()
    } else {
        // SAFETY: per the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn log_sink(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    text: *const c_char,
) {
    // A panic must not unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the shim passes back the environment we gave fmi2Instantiate, a live
        // `LoggerEnv` owned by the instance; the strings are NULL or NUL-terminated.
        let env = unsafe { &*(env as *const LoggerEnv) };
        let message = LogMessage {
            instance_name: unsafe { lossy(instance_name) },
            status_raw: status,
            category: unsafe { lossy(category) },
            message: unsafe { lossy(text) },
        };
        if env.echo {
            eprintln!("{message}");
        }
        env.messages
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .push(message);
        env.received.fetch_add(1, Ordering::Relaxed);
    });
}

/// How [`Fmi2Instance::instantiate_with`] creates an instance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InstantiateOptions {
    /// `loggingOn` of `fmi2Instantiate`: the FMU logs its debug categories.
    pub logging_on: bool,
    /// `visible` of `fmi2Instantiate`.
    pub visible: bool,
    /// Also print every message to stderr as it arrives.
    pub echo_to_stderr: bool,
}

/// A Co-Simulation instance of an FMU, freed (`fmi2FreeInstance`, not terminate) on drop.
///
/// Every call goes through `&self`: the FMU owns its state, and the raw component
/// pointer makes the type neither `Send` nor `Sync`, so calls never overlap.
pub struct Fmi2Instance {
    library: Arc<Fmi2Library>,
    component: Fmi2Component,
    instance_name: String,
    // Kept alive (at fixed addresses) for as long as the FMU may call the logger.
    _callbacks: Box<Fmi2CallbackFunctions>,
    logger_env: Box<LoggerEnv>,
}

impl fmt::Debug for Fmi2Instance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Fmi2Instance")
            .field("instance_name", &self.instance_name)
            .field("library", &self.library.path())
            .finish_non_exhaustive()
    }
}

fn c_str_arg(s: &str, what: &'static str) -> Result<CString, ImportError> {
    CString::new(s).map_err(|_| ImportError::NulInString { what })
}

fn check_lengths(function: &'static str, vrs: usize, values: usize) -> Result<(), ImportError> {
    if vrs == values {
        Ok(())
    } else {
        Err(ImportError::LengthMismatch {
            function,
            value_references: vrs,
            values,
        })
    }
}

impl Fmi2Instance {
    /// `fmi2Instantiate` as Co-Simulation, not visible, messages collected (not echoed).
    pub fn instantiate(
        library: &Arc<Fmi2Library>,
        instance_name: &str,
        guid: &str,
        resource_location_uri: &str,
        logging_on: bool,
    ) -> Result<Self, ImportError> {
        Self::instantiate_with(
            library,
            instance_name,
            guid,
            resource_location_uri,
            InstantiateOptions {
                logging_on,
                ..InstantiateOptions::default()
            },
        )
    }

    /// `fmi2Instantiate` as Co-Simulation with explicit options.
    pub fn instantiate_with(
        library: &Arc<Fmi2Library>,
        instance_name: &str,
        guid: &str,
        resource_location_uri: &str,
        options: InstantiateOptions,
    ) -> Result<Self, ImportError> {
        let name = c_str_arg(instance_name, "instance name")?;
        let guid = c_str_arg(guid, "guid")?;
        let resources = c_str_arg(resource_location_uri, "resource location")?;
        let logger_env = Box::new(LoggerEnv {
            sink: log_sink,
            messages: LogBuffer::default(),
            echo: options.echo_to_stderr,
            received: AtomicUsize::new(0),
        });
        let logger: Fmi2CallbackLogger = twr_fmi2_logger;
        let callbacks = Box::new(Fmi2CallbackFunctions {
            logger: Some(logger),
            allocate_memory: Some(calloc_callback),
            free_memory: Some(free_callback),
            step_finished: None,
            component_environment: &*logger_env as *const LoggerEnv as *mut c_void,
        });
        // SAFETY: every pointer is valid for the call; the callbacks and the environment
        // are boxed and live as long as the instance.
        let component = unsafe {
            (library.functions.instantiate)(
                name.as_ptr(),
                Fmi2Type::CoSimulation as Fmi2TypeRaw,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                fmi2_bool(options.visible),
                fmi2_bool(options.logging_on),
            )
        };
        if component.is_null() {
            let log = join_messages(&logger_env.messages, usize::MAX);
            return Err(ImportError::InstantiateFailed {
                instance_name: instance_name.to_owned(),
                log,
            });
        }
        Ok(Fmi2Instance {
            library: Arc::clone(library),
            component,
            instance_name: instance_name.to_owned(),
            _callbacks: callbacks,
            logger_env,
        })
    }

    /// The library this instance came from (its raw functions are public).
    pub fn library(&self) -> &Arc<Fmi2Library> {
        &self.library
    }

    /// The raw `fmi2Component`, for calling [`Fmi2Functions`] directly.
    pub fn component(&self) -> Fmi2Component {
        self.component
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &str {
        &self.instance_name
    }

    /// A copy of every message logged so far.
    pub fn log_messages(&self) -> Vec<LogMessage> {
        self.lock_log().clone()
    }

    /// Removes and returns every message logged so far.
    pub fn take_log_messages(&self) -> Vec<LogMessage> {
        std::mem::take(&mut *self.lock_log())
    }

    /// The shared buffer the logger appends to.
    pub fn log_buffer(&self) -> LogBuffer {
        Arc::clone(&self.logger_env.messages)
    }

    fn lock_log(&self) -> std::sync::MutexGuard<'_, Vec<LogMessage>> {
        self.logger_env
            .messages
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The count of messages received so far (to find those a call adds).
    fn log_len(&self) -> usize {
        self.logger_env.received.load(Ordering::Relaxed)
    }

    /// Converts a raw status: `fmi2OK` is `Ok`, anything else an error naming `function`.
    fn check(
        &self,
        function: &'static str,
        raw: Fmi2StatusRaw,
        log_start: usize,
    ) -> Result<(), ImportError> {
        match parse_status(function, raw)? {
            Fmi2Status::Ok => Ok(()),
            status => Err(self.status_error(function, status, log_start)),
        }
    }

    fn status_error(
        &self,
        function: &'static str,
        status: Fmi2Status,
        log_start: usize,
    ) -> ImportError {
        ImportError::Status {
            function,
            status,
            log: join_messages(&self.logger_env.messages, self.log_len() - log_start),
        }
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(
        &self,
        logging_on: bool,
        categories: &[&str],
    ) -> Result<(), ImportError> {
        let owned = categories
            .iter()
            .map(|c| c_str_arg(c, "log category"))
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let start = self.log_len();
        // SAFETY: `pointers` holds `len` valid C strings.
        let raw = unsafe {
            (self.library.functions.set_debug_logging)(
                self.component,
                fmi2_bool(logging_on),
                pointers.len(),
                pointers.as_ptr(),
            )
        };
        self.check("fmi2SetDebugLogging", raw, start)
    }

    /// `fmi2SetupExperiment`: tolerance and stop time are "defined" when `Some`.
    /// Times in s.
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), ImportError> {
        let start = self.log_len();
        // SAFETY: plain values.
        let raw = unsafe {
            (self.library.functions.setup_experiment)(
                self.component,
                fmi2_bool(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                fmi2_bool(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", raw, start)
    }

    fn call0(&self, function: &'static str, f: Fmi2ComponentFn) -> Result<(), ImportError> {
        let start = self.log_len();
        // SAFETY: takes only the live component.
        let raw = unsafe { f(self.component) };
        self.check(function, raw, start)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&self) -> Result<(), ImportError> {
        self.call0(
            "fmi2EnterInitializationMode",
            self.library.functions.enter_initialization_mode,
        )
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&self) -> Result<(), ImportError> {
        self.call0(
            "fmi2ExitInitializationMode",
            self.library.functions.exit_initialization_mode,
        )
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> Result<(), ImportError> {
        self.call0("fmi2Terminate", self.library.functions.terminate)
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> Result<(), ImportError> {
        self.call0("fmi2Reset", self.library.functions.reset)
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&self) -> Result<(), ImportError> {
        self.call0("fmi2CancelStep", self.library.functions.cancel_step)
    }

    /// `fmi2DoStep` from `t` over `h` (s). Returns the status when it is `fmi2OK`,
    /// `fmi2Warning`, `fmi2Discard` or `fmi2Pending`; `fmi2Error` and `fmi2Fatal` are errors.
    pub fn do_step(
        &self,
        t: f64,
        h: f64,
        no_set_fmu_state_prior: bool,
    ) -> Result<Fmi2Status, ImportError> {
        let start = self.log_len();
        // SAFETY: plain values.
        let raw = unsafe {
            (self.library.functions.do_step)(
                self.component,
                t,
                h,
                fmi2_bool(no_set_fmu_state_prior),
            )
        };
        match parse_status("fmi2DoStep", raw)? {
            status @ (Fmi2Status::Error | Fmi2Status::Fatal) => {
                Err(self.status_error("fmi2DoStep", status, start))
            }
            status => Ok(status),
        }
    }

    /// `fmi2GetReal` into `values` (same length as `vrs`).
    pub fn get_real(
        &self,
        vrs: &[Fmi2ValueReference],
        values: &mut [f64],
    ) -> Result<(), ImportError> {
        check_lengths("fmi2GetReal", vrs.len(), values.len())?;
        let start = self.log_len();
        // SAFETY: both slices hold `vrs.len()` elements.
        let raw = unsafe {
            (self.library.functions.get_real)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetReal", raw, start)
    }

    /// `fmi2SetReal`.
    pub fn set_real(&self, vrs: &[Fmi2ValueReference], values: &[f64]) -> Result<(), ImportError> {
        check_lengths("fmi2SetReal", vrs.len(), values.len())?;
        let start = self.log_len();
        // SAFETY: both slices hold `vrs.len()` elements.
        let raw = unsafe {
            (self.library.functions.set_real)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetReal", raw, start)
    }

    /// `fmi2GetInteger` into `values`.
    pub fn get_integer(
        &self,
        vrs: &[Fmi2ValueReference],
        values: &mut [i32],
    ) -> Result<(), ImportError> {
        check_lengths("fmi2GetInteger", vrs.len(), values.len())?;
        let start = self.log_len();
        // SAFETY: both slices hold `vrs.len()` elements (`fmi2Integer` is `c_int` = i32).
        let raw = unsafe {
            (self.library.functions.get_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetInteger", raw, start)
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(
        &self,
        vrs: &[Fmi2ValueReference],
        values: &[i32],
    ) -> Result<(), ImportError> {
        check_lengths("fmi2SetInteger", vrs.len(), values.len())?;
        let start = self.log_len();
        // SAFETY: both slices hold `vrs.len()` elements.
        let raw = unsafe {
            (self.library.functions.set_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetInteger", raw, start)
    }

    /// `fmi2GetBoolean` into `values` (any non-zero `fmi2Boolean` is true).
    pub fn get_boolean(
        &self,
        vrs: &[Fmi2ValueReference],
        values: &mut [bool],
    ) -> Result<(), ImportError> {
        check_lengths("fmi2GetBoolean", vrs.len(), values.len())?;
        let mut raw_values = vec![FMI2_FALSE; vrs.len()];
        let start = self.log_len();
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = unsafe {
            (self.library.functions.get_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetBoolean", raw, start)?;
        for (value, raw_value) in values.iter_mut().zip(raw_values) {
            *value = raw_value != FMI2_FALSE;
        }
        Ok(())
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(
        &self,
        vrs: &[Fmi2ValueReference],
        values: &[bool],
    ) -> Result<(), ImportError> {
        check_lengths("fmi2SetBoolean", vrs.len(), values.len())?;
        let raw_values: Vec<Fmi2Boolean> = values.iter().map(|&v| fmi2_bool(v)).collect();
        let start = self.log_len();
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = unsafe {
            (self.library.functions.set_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_ptr(),
            )
        };
        self.check("fmi2SetBoolean", raw, start)
    }

    /// `fmi2GetString`: the strings are copied before any other call.
    pub fn get_string(&self, vrs: &[Fmi2ValueReference]) -> Result<Vec<String>, ImportError> {
        let mut pointers: Vec<Fmi2String> = vec![std::ptr::null(); vrs.len()];
        let start = self.log_len();
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = unsafe {
            (self.library.functions.get_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_mut_ptr(),
            )
        };
        self.check("fmi2GetString", raw, start)?;
        pointers
            .into_iter()
            // SAFETY: the FMU returned NULL or strings valid until its next call.
            .map(|p| unsafe { c_string(p, "fmi2GetString") })
            .collect()
    }

    /// `fmi2SetString`.
    pub fn set_string(
        &self,
        vrs: &[Fmi2ValueReference],
        values: &[&str],
    ) -> Result<(), ImportError> {
        check_lengths("fmi2SetString", vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| c_str_arg(v, "string value"))
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let start = self.log_len();
        // SAFETY: both buffers hold `vrs.len()` elements; the strings outlive the call.
        let raw = unsafe {
            (self.library.functions.set_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_ptr(),
            )
        };
        self.check("fmi2SetString", raw, start)
    }

    /// `fmi2GetStatus`.
    pub fn get_status(&self, kind: Fmi2StatusKind) -> Result<Fmi2Status, ImportError> {
        let mut value: Fmi2StatusRaw = Fmi2Status::Ok as Fmi2StatusRaw;
        let start = self.log_len();
        // SAFETY: `value` is a valid out pointer.
        let raw = unsafe {
            (self.library.functions.get_status)(
                self.component,
                kind as Fmi2StatusKindRaw,
                &mut value,
            )
        };
        self.check("fmi2GetStatus", raw, start)?;
        Fmi2Status::from_raw(value).ok_or(ImportError::InvalidStatus {
            function: "fmi2GetStatus",
            value,
        })
    }

    /// `fmi2GetRealStatus` (e.g. `LastSuccessfulTime`, s).
    pub fn get_real_status(&self, kind: Fmi2StatusKind) -> Result<f64, ImportError> {
        let mut value = 0.0;
        let start = self.log_len();
        // SAFETY: `value` is a valid out pointer.
        let raw = unsafe {
            (self.library.functions.get_real_status)(
                self.component,
                kind as Fmi2StatusKindRaw,
                &mut value,
            )
        };
        self.check("fmi2GetRealStatus", raw, start)?;
        Ok(value)
    }

    /// `fmi2GetIntegerStatus`.
    pub fn get_integer_status(&self, kind: Fmi2StatusKind) -> Result<i32, ImportError> {
        let mut value = 0;
        let start = self.log_len();
        // SAFETY: `value` is a valid out pointer.
        let raw = unsafe {
            (self.library.functions.get_integer_status)(
                self.component,
                kind as Fmi2StatusKindRaw,
                &mut value,
            )
        };
        self.check("fmi2GetIntegerStatus", raw, start)?;
        Ok(value)
    }

    /// `fmi2GetBooleanStatus` (e.g. `Terminated`).
    pub fn get_boolean_status(&self, kind: Fmi2StatusKind) -> Result<bool, ImportError> {
        let mut value = FMI2_FALSE;
        let start = self.log_len();
        // SAFETY: `value` is a valid out pointer.
        let raw = unsafe {
            (self.library.functions.get_boolean_status)(
                self.component,
                kind as Fmi2StatusKindRaw,
                &mut value,
            )
        };
        self.check("fmi2GetBooleanStatus", raw, start)?;
        Ok(value != FMI2_FALSE)
    }

    /// `fmi2GetStringStatus`.
    pub fn get_string_status(&self, kind: Fmi2StatusKind) -> Result<String, ImportError> {
        let mut value: Fmi2String = std::ptr::null();
        let start = self.log_len();
        // SAFETY: `value` is a valid out pointer.
        let raw = unsafe {
            (self.library.functions.get_string_status)(
                self.component,
                kind as Fmi2StatusKindRaw,
                &mut value,
            )
        };
        self.check("fmi2GetStringStatus", raw, start)?;
        // SAFETY: the FMU returned NULL (checked) or a NUL-terminated string.
        unsafe { c_string(value, "fmi2GetStringStatus") }
    }

    /// `fmi2GetFMUstate`: a new saved state, freed when dropped.
    pub fn get_fmu_state(&self) -> Result<SavedState<'_>, ImportError> {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        let start = self.log_len();
        // SAFETY: `state` is a valid in/out pointer, NULL asks for a new state.
        let raw = unsafe { (self.library.functions.get_fmu_state)(self.component, &mut state) };
        self.check("fmi2GetFMUstate", raw, start)?;
        Ok(SavedState {
            instance: self,
            state,
        })
    }

    /// `fmi2GetFMUstate` into an existing saved state (the FMU overwrites it).
    pub fn update_fmu_state(&self, saved: &mut SavedState<'_>) -> Result<(), ImportError> {
        self.own(saved, "fmi2GetFMUstate")?;
        let start = self.log_len();
        // SAFETY: `saved.state` came from this instance.
        let raw =
            unsafe { (self.library.functions.get_fmu_state)(self.component, &mut saved.state) };
        self.check("fmi2GetFMUstate", raw, start)
    }

    /// `fmi2SetFMUstate`: restores a state this instance saved.
    pub fn set_fmu_state(&self, saved: &SavedState<'_>) -> Result<(), ImportError> {
        self.own(saved, "fmi2SetFMUstate")?;
        let start = self.log_len();
        // SAFETY: `saved.state` came from this instance.
        let raw = unsafe { (self.library.functions.set_fmu_state)(self.component, saved.state) };
        self.check("fmi2SetFMUstate", raw, start)
    }

    /// `fmi2FreeFMUstate`, reporting its status (dropping frees too, ignoring it).
    pub fn free_fmu_state(&self, saved: SavedState<'_>) -> Result<(), ImportError> {
        self.own(&saved, "fmi2FreeFMUstate")?;
        let mut saved = std::mem::ManuallyDrop::new(saved);
        let start = self.log_len();
        // SAFETY: `saved.state` came from this instance and is freed once (no drop).
        let raw =
            unsafe { (self.library.functions.free_fmu_state)(self.component, &mut saved.state) };
        self.check("fmi2FreeFMUstate", raw, start)
    }

    /// `fmi2SerializedFMUstateSize` then `fmi2SerializeFMUstate`.
    pub fn serialize_fmu_state(&self, saved: &SavedState<'_>) -> Result<Vec<u8>, ImportError> {
        self.own(saved, "fmi2SerializeFMUstate")?;
        let mut size = 0usize;
        let start = self.log_len();
        // SAFETY: `saved.state` came from this instance; `size` is a valid out pointer.
        let raw = unsafe {
            (self.library.functions.serialized_fmu_state_size)(
                self.component,
                saved.state,
                &mut size,
            )
        };
        self.check("fmi2SerializedFMUstateSize", raw, start)?;
        let mut bytes = vec![0u8; size];
        let start = self.log_len();
        // SAFETY: `bytes` holds `size` bytes.
        let raw = unsafe {
            (self.library.functions.serialize_fmu_state)(
                self.component,
                saved.state,
                bytes.as_mut_ptr().cast::<Fmi2Byte>(),
                size,
            )
        };
        self.check("fmi2SerializeFMUstate", raw, start)?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate`: a new saved state from bytes.
    pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> Result<SavedState<'_>, ImportError> {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        let start = self.log_len();
        // SAFETY: `bytes` holds `len` bytes; `state` is a valid out pointer.
        let raw = unsafe {
            (self.library.functions.deserialize_fmu_state)(
                self.component,
                bytes.as_ptr().cast::<Fmi2Byte>(),
                bytes.len(),
                &mut state,
            )
        };
        self.check("fmi2DeSerializeFMUstate", raw, start)?;
        Ok(SavedState {
            instance: self,
            state,
        })
    }

    fn own(&self, saved: &SavedState<'_>, function: &'static str) -> Result<(), ImportError> {
        if std::ptr::eq(saved.instance, self) {
            Ok(())
        } else {
            Err(ImportError::ForeignState { function })
        }
    }
}

impl Drop for Fmi2Instance {
    fn drop(&mut self) {
        // SAFETY: the component is live and freed exactly once; saved states borrow
        // `self`, so none outlives it.
        unsafe { (self.library.functions.free_instance)(self.component) };
    }
}

/// An FMU state saved by `fmi2GetFMUstate` or `fmi2DeSerializeFMUstate`; freed on drop.
pub struct SavedState<'i> {
    instance: &'i Fmi2Instance,
    state: Fmi2FmuState,
}

impl SavedState<'_> {
    /// The raw `fmi2FMUstate` pointer.
    pub fn as_ptr(&self) -> Fmi2FmuState {
        self.state
    }
}

impl fmt::Debug for SavedState<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SavedState")
            .field("instance", &self.instance.instance_name)
            .field("state", &self.state)
            .finish()
    }
}

impl Drop for SavedState<'_> {
    fn drop(&mut self) {
        if !self.state.is_null() {
            // SAFETY: the state came from this instance, which is still alive.
            unsafe {
                (self.instance.library.functions.free_fmu_state)(
                    self.instance.component,
                    &mut self.state,
                )
            };
        }
    }
}

fn parse_status(function: &'static str, raw: Fmi2StatusRaw) -> Result<Fmi2Status, ImportError> {
    // A match, not ok_or: an eagerly built error would be dropped on every successful call.
    match Fmi2Status::from_raw(raw) {
        Some(status) => Ok(status),
        None => Err(ImportError::InvalidStatus {
            function,
            value: raw,
        }),
    }
}

fn fmi2_bool(b: bool) -> Fmi2Boolean {
    if b { FMI2_TRUE } else { FMI2_FALSE }
}

/// The last `count` messages of the buffer (all if fewer), joined by "; ".
fn join_messages(buffer: &LogBuffer, count: usize) -> String {
    let messages = buffer
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    messages[messages.len().saturating_sub(count)..]
        .iter()
        .map(|m| m.message.as_str())
        .collect::<Vec<_>>()
        .join("; ")
}

unsafe extern "C" fn calloc_callback(nobj: usize, size: usize) -> *mut c_void {
    unsafe extern "C" {
        fn calloc(nobj: usize, size: usize) -> *mut c_void;
    }
    // SAFETY: libc's calloc.
    unsafe { calloc(nobj, size) }
}

unsafe extern "C" fn free_callback(obj: *mut c_void) {
    unsafe extern "C" {
        fn free(obj: *mut c_void);
    }
    // SAFETY: libc's free, on memory from `calloc_callback` (or NULL).
    unsafe { free(obj) }
}

/// Finds `lib<crate_lib_name>.so` built by cargo for the running executable, trying
/// [`library_candidates`] in order.
pub fn built_library(crate_lib_name: &str) -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    library_candidates(&exe, crate_lib_name)
        .into_iter()
        .find(|p| p.is_file())
}

/// The paths [`built_library`] tries for an executable at `exe`: its own profile
/// directory (`target/<profile>/deps/x` → `target/<profile>/`) and that profile's `deps/`
/// (where cargo leaves the cdylib of a dependency without copying it up; first for test
/// executables, which live there), then `target/release` and `target/debug`.
pub fn library_candidates(exe: &Path, crate_lib_name: &str) -> Vec<PathBuf> {
    let file = format!("lib{crate_lib_name}.so");
    let mut candidates = Vec::new();
    let Some(dir) = exe.parent() else {
        return candidates;
    };
    let in_deps = dir.file_name().and_then(|n| n.to_str()) == Some("deps");
    let in_examples = dir.file_name().and_then(|n| n.to_str()) == Some("examples");
    let profile = match dir.parent() {
        Some(parent) if in_deps || in_examples => parent,
        _ => dir,
    };
    if in_deps {
        candidates.push(dir.join(&file));
        candidates.push(profile.join(&file));
    } else {
        candidates.push(profile.join(&file));
        candidates.push(profile.join("deps").join(&file));
    }
    if let Some(target) = profile.parent() {
        for name in ["release", "debug"] {
            let candidate = target.join(name).join(&file);
            if !candidates.contains(&candidate) {
                candidates.push(candidate);
            }
        }
    }
    candidates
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
        let err = Fmi2Library::load(Path::new("libc.so.6")).unwrap_err();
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

    #[test]
    fn test_executables_look_in_deps_and_their_profile_then_release_then_debug() {
        let c = library_candidates(Path::new("/w/target/debug/deps/plant-1234"), "twr_plant");
        assert_eq!(
            c,
            [
                PathBuf::from("/w/target/debug/deps/libtwr_plant.so"),
                PathBuf::from("/w/target/debug/libtwr_plant.so"),
                PathBuf::from("/w/target/release/libtwr_plant.so"),
            ]
        );
        let c = library_candidates(Path::new("/w/target/release/twr"), "twr_plant");
        assert_eq!(
            c,
            [
                PathBuf::from("/w/target/release/libtwr_plant.so"),
                PathBuf::from("/w/target/release/deps/libtwr_plant.so"),
                PathBuf::from("/w/target/debug/libtwr_plant.so"),
            ]
        );
        let c = library_candidates(Path::new("/w/target/debug/examples/ex"), "a");
        assert_eq!(c[0], PathBuf::from("/w/target/debug/liba.so"));
        let c = library_candidates(
            Path::new("/w/target/x86_64-unknown-linux-gnu/debug/deps/t"),
            "a",
        );
        assert_eq!(
            c[1],
            PathBuf::from("/w/target/x86_64-unknown-linux-gnu/debug/liba.so")
        );
    }

    #[test]
    fn built_library_finds_nothing_for_an_unknown_crate() {
        assert_eq!(built_library("no_such_crate_xyz"), None);
    }

    #[test]
    fn the_c_shim_formats_printf_arguments_and_forwards_them() {
        let env = LoggerEnv {
            sink: log_sink,
            messages: LogBuffer::default(),
            echo: false,
            received: AtomicUsize::new(0),
        };
        let env_ptr = &env as *const LoggerEnv as *mut c_void;
        // SAFETY: valid C strings and matching printf arguments.
        unsafe {
            twr_fmi2_logger(
                env_ptr,
                c"inst".as_ptr(),
                3,
                c"logError".as_ptr(),
                c"%s".as_ptr(),
                c"100% sure".as_ptr(),
            );
            twr_fmi2_logger(
                env_ptr,
                c"inst".as_ptr(),
                0,
                c"logAll".as_ptr(),
                c"x=%d y=%.2f".as_ptr(),
                7 as c_int,
                1.5f64,
            );
        }
        let long = "a".repeat(5000);
        let long_c = CString::new(long.clone()).unwrap();
        // SAFETY: as above.
        unsafe {
            twr_fmi2_logger(
                env_ptr,
                std::ptr::null(),
                1,
                std::ptr::null(),
                c"%s".as_ptr(),
                long_c.as_ptr(),
            );
        }
        let messages = env.messages.lock().unwrap();
        assert_eq!(messages.len(), 3);
        assert_eq!(messages[0].message, "100% sure");
        assert_eq!(messages[0].status(), Some(Fmi2Status::Error));
        assert_eq!(messages[0].category, "logError");
        assert_eq!(messages[0].instance_name, "inst");
        assert_eq!(messages[1].message, "x=7 y=1.50");
        assert_eq!(messages[2].message, long);
        assert_eq!(messages[2].instance_name, "");
        assert_eq!(
            messages[0].to_string(),
            "[inst] fmi2Error logError: 100% sure"
        );
    }
}
