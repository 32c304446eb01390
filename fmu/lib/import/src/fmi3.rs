//! FMI 3.0 import: a shared library's fmi3 functions as raw pointers ([`Fmi3Library`],
//! public so that robustness tests can call any of them with bad arguments) and a
//! Co-Simulation or Model Exchange instance in safe Rust ([`Fmi3Instance`]), with the
//! same logging and error reporting as the FMI 2.0 side ([`crate::Fmi2Instance`]).
//!
//! The C types are FMI 3.0's: `fmi3Boolean` is C's `bool` (passed and read here as a
//! byte), statuses are plain ints, values come in arrays with their count.

use std::ffi::{CString, c_char, c_int, c_void};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use twr_fmi2::types::Fmi2Status;

use crate::instance::{
    EventInfo, InstantiateOptions, LiveEnv, LogBuffer, LogMessage, LoggerEnv, join_messages,
    parse_status, twr_import_log_sink,
};
use crate::library::{ImportError, c_string, fmi_functions};

/// `fmi3Instance`.
pub type Fmi3Instance_ = *mut c_void;
/// `fmi3ValueReference`.
pub type Fmi3ValueReference = u32;
/// `fmi3Boolean` as it crosses the ABI (C `bool`: one byte).
pub type Fmi3Boolean = u8;
/// `fmi3Status` as it crosses the ABI.
pub type Fmi3StatusRaw = c_int;
/// `fmi3String`.
pub type Fmi3String = *const c_char;
/// `fmi3LogMessageCallback`.
pub type Fmi3LogMessageFn = unsafe extern "C" fn(*mut c_void, c_int, Fmi3String, Fmi3String);

/// `fmi3GetVersion`.
pub type Fmi3GetVersionFn = unsafe extern "C" fn() -> *const c_char;
/// `fmi3SetDebugLogging`.
pub type Fmi3SetDebugLoggingFn =
    unsafe extern "C" fn(Fmi3Instance_, Fmi3Boolean, usize, *const Fmi3String) -> Fmi3StatusRaw;
/// `fmi3InstantiateCoSimulation`.
pub type Fmi3InstantiateCoSimulationFn = unsafe extern "C" fn(
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    early_return_allowed: Fmi3Boolean,
    required_intermediate_variables: *const Fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessageFn>,
    intermediate_update: *const c_void,
) -> Fmi3Instance_;
/// `fmi3InstantiateModelExchange`.
pub type Fmi3InstantiateModelExchangeFn = unsafe extern "C" fn(
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessageFn>,
) -> Fmi3Instance_;
/// `fmi3FreeInstance`.
pub type Fmi3FreeInstanceFn = unsafe extern "C" fn(Fmi3Instance_);
/// A function of the instance alone (`fmi3Terminate`, `fmi3Reset`, ...).
pub type Fmi3InstanceFn = unsafe extern "C" fn(Fmi3Instance_) -> Fmi3StatusRaw;
/// `fmi3EnterInitializationMode`.
pub type Fmi3EnterInitializationModeFn =
    unsafe extern "C" fn(Fmi3Instance_, Fmi3Boolean, f64, f64, Fmi3Boolean, f64) -> Fmi3StatusRaw;
/// `fmi3Get<Type>` of a scalar type `T`.
pub type Fmi3GetFn<T> = unsafe extern "C" fn(
    Fmi3Instance_,
    *const Fmi3ValueReference,
    usize,
    *mut T,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3Set<Type>` of a scalar type `T`.
pub type Fmi3SetFn<T> = unsafe extern "C" fn(
    Fmi3Instance_,
    *const Fmi3ValueReference,
    usize,
    *const T,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3GetFMUState`, `fmi3FreeFMUState`.
pub type Fmi3StatePtrFn = unsafe extern "C" fn(Fmi3Instance_, *mut *mut c_void) -> Fmi3StatusRaw;
/// `fmi3SetFMUState`.
pub type Fmi3SetFmuStateFn = unsafe extern "C" fn(Fmi3Instance_, *mut c_void) -> Fmi3StatusRaw;
/// `fmi3SerializedFMUStateSize`.
pub type Fmi3SerializedSizeFn =
    unsafe extern "C" fn(Fmi3Instance_, *mut c_void, *mut usize) -> Fmi3StatusRaw;
/// `fmi3SerializeFMUState`.
pub type Fmi3SerializeFn =
    unsafe extern "C" fn(Fmi3Instance_, *mut c_void, *mut u8, usize) -> Fmi3StatusRaw;
/// `fmi3DeserializeFMUState`.
pub type Fmi3DeserializeFn =
    unsafe extern "C" fn(Fmi3Instance_, *const u8, usize, *mut *mut c_void) -> Fmi3StatusRaw;
/// `fmi3GetDirectionalDerivative`.
pub type Fmi3DirectionalDerivativeFn = unsafe extern "C" fn(
    Fmi3Instance_,
    *const Fmi3ValueReference,
    usize,
    *const Fmi3ValueReference,
    usize,
    *const f64,
    usize,
    *mut f64,
    usize,
) -> Fmi3StatusRaw;
/// `fmi3DoStep`.
pub type Fmi3DoStepFn = unsafe extern "C" fn(
    Fmi3Instance_,
    f64,
    f64,
    Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut f64,
) -> Fmi3StatusRaw;
/// `fmi3UpdateDiscreteStates`.
pub type Fmi3UpdateDiscreteStatesFn = unsafe extern "C" fn(
    Fmi3Instance_,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut f64,
) -> Fmi3StatusRaw;
/// `fmi3CompletedIntegratorStep`.
pub type Fmi3CompletedIntegratorStepFn = unsafe extern "C" fn(
    Fmi3Instance_,
    Fmi3Boolean,
    *mut Fmi3Boolean,
    *mut Fmi3Boolean,
) -> Fmi3StatusRaw;
/// `fmi3SetTime`.
pub type Fmi3SetTimeFn = unsafe extern "C" fn(Fmi3Instance_, f64) -> Fmi3StatusRaw;
/// `fmi3SetContinuousStates`.
pub type Fmi3SetVectorFn = unsafe extern "C" fn(Fmi3Instance_, *const f64, usize) -> Fmi3StatusRaw;
/// `fmi3GetContinuousStates`, `fmi3GetContinuousStateDerivatives`, ...
pub type Fmi3GetVectorFn = unsafe extern "C" fn(Fmi3Instance_, *mut f64, usize) -> Fmi3StatusRaw;
/// `fmi3GetNumberOfContinuousStates`, `fmi3GetNumberOfEventIndicators`.
pub type Fmi3GetCountFn = unsafe extern "C" fn(Fmi3Instance_, *mut usize) -> Fmi3StatusRaw;

fmi_functions! {
    /// Raw pointers to the common and Co-Simulation FMI 3.0 functions an importer of
    /// Float64, Int32, Int64 (enumerations), Boolean and String variables calls.
    Fmi3Functions {
    get_version: "fmi3GetVersion" => Fmi3GetVersionFn,
    set_debug_logging: "fmi3SetDebugLogging" => Fmi3SetDebugLoggingFn,
    instantiate_co_simulation: "fmi3InstantiateCoSimulation" => Fmi3InstantiateCoSimulationFn,
    free_instance: "fmi3FreeInstance" => Fmi3FreeInstanceFn,
    enter_initialization_mode: "fmi3EnterInitializationMode" => Fmi3EnterInitializationModeFn,
    exit_initialization_mode: "fmi3ExitInitializationMode" => Fmi3InstanceFn,
    terminate: "fmi3Terminate" => Fmi3InstanceFn,
    reset: "fmi3Reset" => Fmi3InstanceFn,
    get_float64: "fmi3GetFloat64" => Fmi3GetFn<f64>,
    get_int32: "fmi3GetInt32" => Fmi3GetFn<i32>,
    get_int64: "fmi3GetInt64" => Fmi3GetFn<i64>,
    get_boolean: "fmi3GetBoolean" => Fmi3GetFn<Fmi3Boolean>,
    get_string: "fmi3GetString" => Fmi3GetFn<Fmi3String>,
    set_float64: "fmi3SetFloat64" => Fmi3SetFn<f64>,
    set_int32: "fmi3SetInt32" => Fmi3SetFn<i32>,
    set_int64: "fmi3SetInt64" => Fmi3SetFn<i64>,
    set_boolean: "fmi3SetBoolean" => Fmi3SetFn<Fmi3Boolean>,
    set_string: "fmi3SetString" => Fmi3SetFn<Fmi3String>,
    get_fmu_state: "fmi3GetFMUState" => Fmi3StatePtrFn,
    set_fmu_state: "fmi3SetFMUState" => Fmi3SetFmuStateFn,
    free_fmu_state: "fmi3FreeFMUState" => Fmi3StatePtrFn,
    serialized_fmu_state_size: "fmi3SerializedFMUStateSize" => Fmi3SerializedSizeFn,
    serialize_fmu_state: "fmi3SerializeFMUState" => Fmi3SerializeFn,
    deserialize_fmu_state: "fmi3DeserializeFMUState" => Fmi3DeserializeFn,
    get_directional_derivative: "fmi3GetDirectionalDerivative" => Fmi3DirectionalDerivativeFn,
    enter_event_mode: "fmi3EnterEventMode" => Fmi3InstanceFn,
    enter_step_mode: "fmi3EnterStepMode" => Fmi3InstanceFn,
    do_step: "fmi3DoStep" => Fmi3DoStepFn,
    }
}

fmi_functions! {
    /// Raw pointers to the FMI 3.0 Model Exchange functions, for a library that has them.
    Fmi3MeFunctions {
    instantiate_model_exchange: "fmi3InstantiateModelExchange" => Fmi3InstantiateModelExchangeFn,
    enter_continuous_time_mode: "fmi3EnterContinuousTimeMode" => Fmi3InstanceFn,
    update_discrete_states: "fmi3UpdateDiscreteStates" => Fmi3UpdateDiscreteStatesFn,
    completed_integrator_step: "fmi3CompletedIntegratorStep" => Fmi3CompletedIntegratorStepFn,
    set_time: "fmi3SetTime" => Fmi3SetTimeFn,
    set_continuous_states: "fmi3SetContinuousStates" => Fmi3SetVectorFn,
    get_continuous_state_derivatives: "fmi3GetContinuousStateDerivatives" => Fmi3GetVectorFn,
    get_event_indicators: "fmi3GetEventIndicators" => Fmi3GetVectorFn,
    get_continuous_states: "fmi3GetContinuousStates" => Fmi3GetVectorFn,
    get_nominals_of_continuous_states: "fmi3GetNominalsOfContinuousStates" => Fmi3GetVectorFn,
    get_number_of_event_indicators: "fmi3GetNumberOfEventIndicators" => Fmi3GetCountFn,
    get_number_of_continuous_states: "fmi3GetNumberOfContinuousStates" => Fmi3GetCountFn,
    }
}

/// An opened FMI 3.0 shared library with its functions resolved.
pub struct Fmi3Library {
    /// The raw function pointers; valid while `self` lives.
    pub functions: Fmi3Functions,
    /// The Model Exchange functions, if the library has them all.
    pub model_exchange: Option<Fmi3MeFunctions>,
    path: PathBuf,
    // Dropped last: the function pointers above point into it.
    library: libloading::Library,
}

impl fmt::Debug for Fmi3Library {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Fmi3Library")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl Fmi3Library {
    /// Opens the library (`RTLD_NOW | RTLD_LOCAL`, after checking it is a whole ELF file)
    /// and resolves its fmi3 functions.
    pub fn load(path: &Path) -> Result<Self, ImportError> {
        use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
        let load_error = |reason: String| ImportError::Load {
            path: path.to_path_buf(),
            reason,
        };
        crate::elf::check_loadable(path).map_err(|e| load_error(e.to_string()))?;
        // SAFETY: loading runs the library's initialisers; an FMU's code is trusted to
        // be code, once its file has been checked to be a whole library.
        let library: libloading::Library =
            unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
                .map_err(|e| load_error(e.to_string()))?
                .into();
        let functions = Fmi3Functions::resolve(&library, path)?;
        let model_exchange = Fmi3MeFunctions::resolve(&library, path).ok();
        Ok(Fmi3Library {
            functions,
            model_exchange,
            path: path.to_path_buf(),
            library,
        })
    }

    /// The path the library was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `fmi3GetVersion` (`"3.0"`).
    pub fn version(&self) -> Result<String, ImportError> {
        // SAFETY: takes no argument; returns a static string or NULL (checked).
        let s = unsafe { (self.functions.get_version)() };
        // SAFETY: NULL is checked by the helper.
        unsafe { c_string(s, "fmi3GetVersion") }
    }

    /// Any other function of the library by name, for tests that call the ones this
    /// importer does not (clocks, adjoint derivatives, ...).
    ///
    /// # Safety
    /// `T` must be the function type the FMI 3.0 header declares for `name`.
    pub unsafe fn symbol<T: Copy>(&self, name: &str) -> Option<T> {
        let name = CString::new(name).ok()?;
        // SAFETY: the caller's contract on `T`.
        unsafe { self.library.get::<T>(name.as_bytes_with_nul()) }
            .ok()
            .map(|s| *s)
    }

    fn model_exchange_functions(&self) -> Result<&Fmi3MeFunctions, ImportError> {
        match &self.model_exchange {
            Some(f) => Ok(f),
            None => Err(Fmi3MeFunctions::resolve(&self.library, &self.path)
                .err()
                .unwrap_or(ImportError::MissingSymbols {
                    path: self.path.clone(),
                    symbols: Vec::new(),
                })),
        }
    }
}

/// The FMI 3.0 logger: forwards to the same sink as the FMI 2.0 shim (no formatting:
/// the message is complete).
///
/// # Safety
/// The strings are NULL or NUL-terminated; `env` may be anything (the sink checks it).
pub unsafe extern "C" fn twr_import_log3(
    env: *mut c_void,
    status: c_int,
    category: Fmi3String,
    message: Fmi3String,
) {
    // SAFETY: forwarded; the sink copies NULL-safe and checks `env`.
    unsafe { twr_import_log_sink(env, c"".as_ptr(), status, category, message) }
}

/// How an fmi3DoStep ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// The FMU asks to end the simulation (terminateSimulation).
    pub terminate: bool,
    /// It returned before the end of the step (earlyReturn).
    pub early_return: bool,
    /// It asks for event handling (eventHandlingNeeded).
    pub event_handling_needed: bool,
    /// The time it reached \[s\] (lastSuccessfulTime).
    pub last_successful_time: f64,
}

/// An FMI 3.0 instance (Co-Simulation, or Model Exchange with
/// [`InstantiateOptions::model_exchange`]), freed (`fmi3FreeInstance`) on drop.
pub struct Fmi3Instance {
    library: Arc<Fmi3Library>,
    instance: Fmi3Instance_,
    instance_name: String,
    logger_env: Box<LoggerEnv>,
    /// Unregisters the environment after fmi3FreeInstance (fields drop after `drop`).
    _live_env: LiveEnv,
}

impl fmt::Debug for Fmi3Instance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Fmi3Instance")
            .field("instance_name", &self.instance_name)
            .field("library", &self.library.path())
            .finish_non_exhaustive()
    }
}

fn c_arg(s: &str, what: &'static str) -> Result<CString, ImportError> {
    CString::new(s).map_err(|_| ImportError::NulInString { what })
}

fn flag(b: bool) -> Fmi3Boolean {
    u8::from(b)
}

impl Fmi3Instance {
    /// `fmi3InstantiateCoSimulation` (no event mode, no early return, no intermediate
    /// update) or, with `options.model_exchange`, `fmi3InstantiateModelExchange`.
    /// `resource_path` is the absolute path of the FMU's `resources/` with a trailing
    /// separator (FMI 3.0 passes a path, not a URI).
    pub fn instantiate(
        library: &Arc<Fmi3Library>,
        instance_name: &str,
        instantiation_token: &str,
        resource_path: &str,
        options: InstantiateOptions,
    ) -> Result<Self, ImportError> {
        let name = c_arg(instance_name, "instance name")?;
        let token = c_arg(instantiation_token, "instantiation token")?;
        let resources = c_arg(resource_path, "resource path")?;
        let logger_env = Box::new(LoggerEnv {
            messages: LogBuffer::default(),
            echo: options.echo_to_stderr,
            name: instance_name.to_owned(),
            received: AtomicUsize::new(0),
        });
        let live_env = LiveEnv::new(&logger_env);
        let env = &*logger_env as *const LoggerEnv as *mut c_void;
        let log: Fmi3LogMessageFn = twr_import_log3;
        let instance = if options.model_exchange {
            let me = library.model_exchange_functions()?;
            // SAFETY: valid strings; the environment lives as long as the instance.
            unsafe {
                (me.instantiate_model_exchange)(
                    name.as_ptr(),
                    token.as_ptr(),
                    resources.as_ptr(),
                    flag(options.visible),
                    flag(options.logging_on),
                    env,
                    Some(log),
                )
            }
        } else {
            // SAFETY: as above; no intermediate variables, no intermediate update.
            unsafe {
                (library.functions.instantiate_co_simulation)(
                    name.as_ptr(),
                    token.as_ptr(),
                    resources.as_ptr(),
                    flag(options.visible),
                    flag(options.logging_on),
                    0,
                    0,
                    std::ptr::null(),
                    0,
                    env,
                    Some(log),
                    std::ptr::null(),
                )
            }
        };
        if instance.is_null() {
            return Err(ImportError::InstantiateFailed {
                instance_name: instance_name.to_owned(),
                log: join_messages(&logger_env.messages, usize::MAX),
            });
        }
        Ok(Fmi3Instance {
            library: Arc::clone(library),
            instance,
            instance_name: instance_name.to_owned(),
            logger_env,
            _live_env: live_env,
        })
    }

    /// The library this instance came from (its raw functions are public).
    pub fn library(&self) -> &Arc<Fmi3Library> {
        &self.library
    }

    /// The raw `fmi3Instance`, for calling [`Fmi3Functions`] directly.
    pub fn raw(&self) -> Fmi3Instance_ {
        self.instance
    }

    /// The instance name.
    pub fn instance_name(&self) -> &str {
        &self.instance_name
    }

    /// A copy of every message logged so far.
    pub fn log_messages(&self) -> Vec<LogMessage> {
        self.logger_env
            .messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Removes and returns every message logged so far.
    pub fn take_log_messages(&self) -> Vec<LogMessage> {
        std::mem::take(
            &mut *self
                .logger_env
                .messages
                .lock()
                .unwrap_or_else(|e| e.into_inner()),
        )
    }

    fn log_len(&self) -> usize {
        self.logger_env.received.load(Ordering::Relaxed)
    }

    /// Runs `call` and turns anything but fmi3OK into an error naming `function`, with
    /// the messages the FMU logged meanwhile.
    fn checked(
        &self,
        function: &'static str,
        call: impl FnOnce() -> Fmi3StatusRaw,
    ) -> Result<(), ImportError> {
        let start = self.log_len();
        match parse_status(function, call())? {
            Fmi2Status::Ok => Ok(()),
            status => Err(ImportError::Status {
                function,
                status,
                log: join_messages(&self.logger_env.messages, self.log_len() - start),
            }),
        }
    }

    fn call0(&self, function: &'static str, f: Fmi3InstanceFn) -> Result<(), ImportError> {
        // SAFETY: takes only the live instance.
        self.checked(function, || unsafe { f(self.instance) })
    }

    /// `fmi3SetDebugLogging`.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Result<(), ImportError> {
        let owned = categories
            .iter()
            .map(|c| c_arg(c, "log category"))
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<Fmi3String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `pointers` holds `len` valid C strings.
        self.checked("fmi3SetDebugLogging", || unsafe {
            (self.library.functions.set_debug_logging)(
                self.instance,
                flag(on),
                pointers.len(),
                pointers.as_ptr(),
            )
        })
    }

    /// `fmi3EnterInitializationMode` with the experiment (tolerance and stop time are
    /// "defined" when `Some`; times in s).
    pub fn enter_initialization_mode(
        &self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), ImportError> {
        // SAFETY: plain values.
        self.checked("fmi3EnterInitializationMode", || unsafe {
            (self.library.functions.enter_initialization_mode)(
                self.instance,
                flag(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                flag(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        })
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization_mode(&self) -> Result<(), ImportError> {
        self.call0(
            "fmi3ExitInitializationMode",
            self.library.functions.exit_initialization_mode,
        )
    }

    /// `fmi3Terminate`.
    pub fn terminate(&self) -> Result<(), ImportError> {
        self.call0("fmi3Terminate", self.library.functions.terminate)
    }

    /// `fmi3Reset`.
    pub fn reset(&self) -> Result<(), ImportError> {
        self.call0("fmi3Reset", self.library.functions.reset)
    }

    /// `fmi3DoStep` from `t` over `h` (s): fmi3OK and fmi3Warning give the outcome, other
    /// statuses are errors.
    pub fn do_step(&self, t: f64, h: f64) -> Result<StepOutcome, ImportError> {
        let (mut event, mut terminate, mut early, mut last) = (0, 0, 0, t);
        let start = self.log_len();
        // SAFETY: plain values and four valid out-pointers.
        let raw = unsafe {
            (self.library.functions.do_step)(
                self.instance,
                t,
                h,
                1,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        match parse_status("fmi3DoStep", raw)? {
            Fmi2Status::Ok | Fmi2Status::Warning => Ok(StepOutcome {
                terminate: terminate != 0,
                early_return: early != 0,
                event_handling_needed: event != 0,
                last_successful_time: last,
            }),
            status => Err(ImportError::Status {
                function: "fmi3DoStep",
                status,
                log: join_messages(&self.logger_env.messages, self.log_len() - start),
            }),
        }
    }

    fn get<T: Copy>(
        &self,
        function: &'static str,
        f: Fmi3GetFn<T>,
        vrs: &[u32],
        out: &mut [T],
    ) -> Result<(), ImportError> {
        if vrs.len() != out.len() {
            return Err(ImportError::LengthMismatch {
                function,
                value_references: vrs.len(),
                values: out.len(),
            });
        }
        // SAFETY: both slices hold the lengths passed.
        self.checked(function, || unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        })
    }

    fn set<T: Copy>(
        &self,
        function: &'static str,
        f: Fmi3SetFn<T>,
        vrs: &[u32],
        values: &[T],
    ) -> Result<(), ImportError> {
        if vrs.len() != values.len() {
            return Err(ImportError::LengthMismatch {
                function,
                value_references: vrs.len(),
                values: values.len(),
            });
        }
        // SAFETY: both slices hold the lengths passed.
        self.checked(function, || unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        })
    }

    /// `fmi3EnterContinuousTimeMode` (Model Exchange).
    pub fn enter_continuous_time_mode(&self) -> Result<(), ImportError> {
        let f = self
            .library
            .model_exchange_functions()?
            .enter_continuous_time_mode;
        self.call0("fmi3EnterContinuousTimeMode", f)
    }

    /// `fmi3UpdateDiscreteStates` (Model Exchange, in event mode): the same facts as
    /// FMI 2.0's fmi2NewDiscreteStates.
    pub fn update_discrete_states(&self) -> Result<EventInfo, ImportError> {
        let f = self
            .library
            .model_exchange_functions()?
            .update_discrete_states;
        let (mut needed, mut terminate, mut nominals, mut values, mut defined) = (0, 0, 0, 0, 0);
        let mut next = 0.0;
        // SAFETY: six valid out-pointers.
        self.checked("fmi3UpdateDiscreteStates", || unsafe {
            f(
                self.instance,
                &mut needed,
                &mut terminate,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next,
            )
        })?;
        Ok(EventInfo {
            new_discrete_states_needed: needed != 0,
            terminate_simulation: terminate != 0,
            nominals_changed: nominals != 0,
            states_changed: values != 0,
            next_event_time: (defined != 0).then_some(next),
        })
    }

    /// `fmi3SetTime` (Model Exchange).
    pub fn set_time(&self, time: f64) -> Result<(), ImportError> {
        let f = self.library.model_exchange_functions()?.set_time;
        // SAFETY: a plain value.
        self.checked("fmi3SetTime", || unsafe { f(self.instance, time) })
    }

    /// `fmi3SetContinuousStates` (Model Exchange).
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<(), ImportError> {
        let f = self
            .library
            .model_exchange_functions()?
            .set_continuous_states;
        // SAFETY: the slice and its length.
        self.checked("fmi3SetContinuousStates", || unsafe {
            f(self.instance, x.as_ptr(), x.len())
        })
    }

    /// `fmi3GetContinuousStates` (Model Exchange).
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), ImportError> {
        let f = self
            .library
            .model_exchange_functions()?
            .get_continuous_states;
        self.get_vector("fmi3GetContinuousStates", f, out)
    }

    /// `fmi3GetContinuousStateDerivatives` (Model Exchange).
    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), ImportError> {
        let f = self
            .library
            .model_exchange_functions()?
            .get_continuous_state_derivatives;
        self.get_vector("fmi3GetContinuousStateDerivatives", f, out)
    }

    /// A Model Exchange getter of a Float64 vector into `out`.
    fn get_vector(
        &self,
        function: &'static str,
        f: Fmi3GetVectorFn,
        out: &mut [f64],
    ) -> Result<(), ImportError> {
        // SAFETY: the slice and its length.
        self.checked(function, || unsafe {
            f(self.instance, out.as_mut_ptr(), out.len())
        })
    }

    /// `fmi3GetDirectionalDerivative`: the derivatives of the `unknown` variables along
    /// `seed` over the `known` ones (same length as `known`), into `out` (same length as
    /// `unknown`; scalar variables only).
    pub fn get_directional_derivative(
        &self,
        unknown: &[u32],
        known: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), ImportError> {
        if known.len() != seed.len() || unknown.len() != out.len() {
            return Err(ImportError::Status {
                function: "fmi3GetDirectionalDerivative",
                status: Fmi2Status::Error,
                log: format!(
                    "{} knowns with {} seeds, {} unknowns with {} outputs",
                    known.len(),
                    seed.len(),
                    unknown.len(),
                    out.len()
                ),
            });
        }
        let f = self.library.functions.get_directional_derivative;
        // SAFETY: every slice holds the length passed with it.
        self.checked("fmi3GetDirectionalDerivative", || unsafe {
            f(
                self.instance,
                unknown.as_ptr(),
                unknown.len(),
                known.as_ptr(),
                known.len(),
                seed.as_ptr(),
                seed.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        })
    }

    /// `fmi3GetFloat64`.
    pub fn get_float64(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), ImportError> {
        self.get(
            "fmi3GetFloat64",
            self.library.functions.get_float64,
            vrs,
            out,
        )
    }

    /// `fmi3SetFloat64`.
    pub fn set_float64(&self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        self.set(
            "fmi3SetFloat64",
            self.library.functions.set_float64,
            vrs,
            values,
        )
    }

    /// `fmi3GetInt32`.
    pub fn get_int32(&self, vrs: &[u32], out: &mut [i32]) -> Result<(), ImportError> {
        self.get("fmi3GetInt32", self.library.functions.get_int32, vrs, out)
    }

    /// `fmi3SetInt32`.
    pub fn set_int32(&self, vrs: &[u32], values: &[i32]) -> Result<(), ImportError> {
        self.set(
            "fmi3SetInt32",
            self.library.functions.set_int32,
            vrs,
            values,
        )
    }

    /// `fmi3GetInt64` (enumerations are read with it).
    pub fn get_int64(&self, vrs: &[u32], out: &mut [i64]) -> Result<(), ImportError> {
        self.get("fmi3GetInt64", self.library.functions.get_int64, vrs, out)
    }

    /// `fmi3SetInt64` (enumerations are written with it).
    pub fn set_int64(&self, vrs: &[u32], values: &[i64]) -> Result<(), ImportError> {
        self.set(
            "fmi3SetInt64",
            self.library.functions.set_int64,
            vrs,
            values,
        )
    }

    /// `fmi3GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Result<(), ImportError> {
        let mut raw = vec![0u8; out.len()];
        self.get(
            "fmi3GetBoolean",
            self.library.functions.get_boolean,
            vrs,
            &mut raw,
        )?;
        for (o, r) in out.iter_mut().zip(raw) {
            *o = r != 0;
        }
        Ok(())
    }

    /// `fmi3SetBoolean`.
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<(), ImportError> {
        let raw: Vec<u8> = values.iter().map(|&b| flag(b)).collect();
        self.set(
            "fmi3SetBoolean",
            self.library.functions.set_boolean,
            vrs,
            &raw,
        )
    }

    /// `fmi3GetString`: copies of the strings.
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>, ImportError> {
        let mut raw = vec![std::ptr::null(); vrs.len()];
        self.get(
            "fmi3GetString",
            self.library.functions.get_string,
            vrs,
            &mut raw,
        )?;
        raw.into_iter()
            // SAFETY: the FMU returned NUL-terminated strings valid until its next call.
            .map(|p| unsafe { c_string(p, "fmi3GetString") })
            .collect()
    }

    /// `fmi3SetString`.
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Result<(), ImportError> {
        let owned = values
            .iter()
            .map(|s| c_arg(s, "string value"))
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<Fmi3String> = owned.iter().map(|c| c.as_ptr()).collect();
        self.set(
            "fmi3SetString",
            self.library.functions.set_string,
            vrs,
            &pointers,
        )
    }

    /// `fmi3GetFMUState` + `fmi3SerializedFMUStateSize` + `fmi3SerializeFMUState` +
    /// `fmi3FreeFMUState`: the instance's state as bytes.
    pub fn serialized_state(&self) -> Result<Vec<u8>, ImportError> {
        let f = &self.library.functions;
        let mut state = std::ptr::null_mut();
        // SAFETY: a valid out-pointer.
        self.checked("fmi3GetFMUState", || unsafe {
            (f.get_fmu_state)(self.instance, &mut state)
        })?;
        let mut size = 0;
        // SAFETY: the state just handed out, a valid out-pointer.
        let sized = self.checked("fmi3SerializedFMUStateSize", || unsafe {
            (f.serialized_fmu_state_size)(self.instance, state, &mut size)
        });
        let mut bytes = vec![0u8; size];
        let serialized = sized.and_then(|()| {
            // SAFETY: a buffer of the size the FMU asked for.
            self.checked("fmi3SerializeFMUState", || unsafe {
                (f.serialize_fmu_state)(self.instance, state, bytes.as_mut_ptr(), bytes.len())
            })
        });
        // SAFETY: the state handed out above, freed once.
        let freed = self.checked("fmi3FreeFMUState", || unsafe {
            (f.free_fmu_state)(self.instance, &mut state)
        });
        serialized.and(freed).map(|()| bytes)
    }

    /// `fmi3DeserializeFMUState` + `fmi3SetFMUState` + `fmi3FreeFMUState`: continues from
    /// `bytes` (written by [`Self::serialized_state`], or by the FMI 2.0 interface of the
    /// same binary: our FMUs share the format).
    pub fn restore_serialized_state(&self, bytes: &[u8]) -> Result<(), ImportError> {
        let f = &self.library.functions;
        let mut state = std::ptr::null_mut();
        // SAFETY: the bytes and their length, a valid out-pointer.
        self.checked("fmi3DeserializeFMUState", || unsafe {
            (f.deserialize_fmu_state)(self.instance, bytes.as_ptr(), bytes.len(), &mut state)
        })?;
        // SAFETY: the state just handed out.
        let set = self.checked("fmi3SetFMUState", || unsafe {
            (f.set_fmu_state)(self.instance, state)
        });
        // SAFETY: freed once.
        let freed = self.checked("fmi3FreeFMUState", || unsafe {
            (f.free_fmu_state)(self.instance, &mut state)
        });
        set.and(freed)
    }
}

impl Drop for Fmi3Instance {
    fn drop(&mut self) {
        // SAFETY: the live instance, freed exactly once.
        unsafe { (self.library.functions.free_instance)(self.instance) }
    }
}
