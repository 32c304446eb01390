//! [`Fmi2Instance`]: a safe wrapper over one Co-Simulation instance. The variadic logger
//! is a small C shim (`csrc/import_logger.c`) that formats the message and forwards the
//! text to Rust.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::fmt;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use twr_fmi2::types::*;

use crate::library::{Fmi2ComponentFn, Fmi2Library, ImportError, c_string};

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

/// The component environment of one instance: where its messages go.
pub(crate) struct LoggerEnv {
    pub(crate) messages: LogBuffer,
    pub(crate) echo: bool,
    /// The instance name, for messages from an FMI 3.0 logger (whose callback gets none).
    pub(crate) name: String,
    /// Messages received so far (never reset, unlike the buffer, which may be taken):
    /// every wrapped call reads it before calling the FMU, so it must not need the lock.
    pub(crate) received: AtomicUsize,
}

unsafe extern "C" {
    /// The C shim (`csrc/import_logger.c`): formats safely and forwards to
    /// [`twr_import_log_sink`].
    fn twr_import_logger(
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

/// The environments of the live instances: the sink dereferences only these, so an FMU
/// that passes a forged or stale environment pointer to the logger gets its message
/// printed to stderr instead of a crash.
static LIVE_ENVS: Mutex<Vec<usize>> = Mutex::new(Vec::new());

/// Registers an environment while it lives.
pub(crate) struct LiveEnv(usize);

impl LiveEnv {
    pub(crate) fn new(env: &LoggerEnv) -> Self {
        let at = env as *const LoggerEnv as usize;
        LIVE_ENVS.lock().unwrap_or_else(|e| e.into_inner()).push(at);
        LiveEnv(at)
    }
}

impl Drop for LiveEnv {
    fn drop(&mut self) {
        LIVE_ENVS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .retain(|&e| e != self.0);
    }
}

/// Where the C shim sends each formatted message (strings copied there: NUL-terminated).
///
/// # Safety
/// The strings are NULL or NUL-terminated; `env` may be anything.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn twr_import_log_sink(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    text: *const c_char,
) {
    // A panic must not unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the shim's own NUL-terminated copies.
        let (instance_name, category, text) =
            unsafe { (lossy(instance_name), lossy(category), lossy(text)) };
        let message = LogMessage {
            instance_name,
            status_raw: status,
            category,
            message: text,
        };
        let live = LIVE_ENVS.lock().unwrap_or_else(|e| e.into_inner());
        if !live.contains(&(env as usize)) {
            eprintln!("(from an FMU with an unknown logger environment) {message}");
            return;
        }
        // SAFETY: a registered environment: a live `LoggerEnv`, unregistered before it is
        // freed, and the registry is locked while it is used.
        let env = unsafe { &*(env as *const LoggerEnv) };
        let mut message = message;
        if message.instance_name.is_empty() {
            message.instance_name = env.name.clone();
        }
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

/// A logger environment of its own, registered as an instance's is: for callers that call
/// an FMU's raw functions themselves (the robustness tests) and want its messages.
pub struct LogCollector {
    env: Box<LoggerEnv>,
    _live: LiveEnv,
}

impl Default for LogCollector {
    fn default() -> Self {
        Self::new()
    }
}

impl LogCollector {
    /// An empty collector.
    pub fn new() -> Self {
        let env = Box::new(LoggerEnv {
            messages: LogBuffer::default(),
            echo: false,
            name: String::new(),
            received: AtomicUsize::new(0),
        });
        let live = LiveEnv::new(&env);
        LogCollector { env, _live: live }
    }

    /// Callbacks that log into this collector (and allocate with calloc/free); valid
    /// while it lives.
    pub fn callbacks(&self) -> Fmi2CallbackFunctions {
        let logger: Fmi2CallbackLogger = twr_import_logger;
        Fmi2CallbackFunctions {
            logger: Some(logger),
            allocate_memory: Some(calloc_callback),
            free_memory: Some(free_callback),
            step_finished: None,
            component_environment: &*self.env as *const LoggerEnv as *mut c_void,
        }
    }

    /// The messages so far, taken out.
    pub fn take(&self) -> Vec<LogMessage> {
        std::mem::take(&mut *self.env.messages.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// The shared message buffer.
    pub fn messages(&self) -> LogBuffer {
        Arc::clone(&self.env.messages)
    }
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
    /// Instantiate for Model Exchange (fmi2ModelExchange) instead of Co-Simulation.
    pub model_exchange: bool,
}

/// What `fmi2NewDiscreteStates` reported.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    /// newDiscreteStatesNeeded.
    pub new_discrete_states_needed: bool,
    /// terminateSimulation.
    pub terminate_simulation: bool,
    /// nominalsOfContinuousStatesChanged.
    pub nominals_changed: bool,
    /// valuesOfContinuousStatesChanged.
    pub states_changed: bool,
    /// nextEventTime, if defined \[s\].
    pub next_event_time: Option<f64>,
}

/// An instance of an FMU (Co-Simulation, or Model Exchange with
/// [`InstantiateOptions::model_exchange`]), freed (`fmi2FreeInstance`, not terminate) on
/// drop.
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
    /// Unregisters the environment when the instance is dropped (after fmi2FreeInstance:
    /// fields drop after `Drop::drop`).
    _live_env: LiveEnv,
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

    /// `fmi2Instantiate` with explicit options (Co-Simulation unless
    /// `options.model_exchange`).
    pub fn instantiate_with(
        library: &Arc<Fmi2Library>,
        instance_name: &str,
        guid: &str,
        resource_location_uri: &str,
        options: InstantiateOptions,
    ) -> Result<Self, ImportError> {
        if options.model_exchange {
            library.model_exchange_functions()?;
        }
        let name = c_str_arg(instance_name, "instance name")?;
        let guid = c_str_arg(guid, "guid")?;
        let resources = c_str_arg(resource_location_uri, "resource location")?;
        let logger_env = Box::new(LoggerEnv {
            messages: LogBuffer::default(),
            echo: options.echo_to_stderr,
            name: instance_name.to_owned(),
            received: AtomicUsize::new(0),
        });
        let live_env = LiveEnv::new(&logger_env);
        let logger: Fmi2CallbackLogger = twr_import_logger;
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
                if options.model_exchange {
                    Fmi2Type::ModelExchange as Fmi2TypeRaw
                } else {
                    Fmi2Type::CoSimulation as Fmi2TypeRaw
                },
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
            _live_env: live_env,
        })
    }

    /// The library this instance came from (its raw functions are public).
    pub fn library(&self) -> &Arc<Fmi2Library> {
        &self.library
    }

    /// The raw `fmi2Component`, for calling [`crate::Fmi2Functions`] directly.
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

    /// `fmi2GetDirectionalDerivative`: the derivatives of the `unknown` variables along
    /// `seed` over the `known` ones (same length as `known`), into `out` (same length as
    /// `unknown`).
    pub fn get_directional_derivative(
        &self,
        unknown: &[Fmi2ValueReference],
        known: &[Fmi2ValueReference],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), ImportError> {
        check_lengths("fmi2GetDirectionalDerivative", known.len(), seed.len())?;
        check_lengths("fmi2GetDirectionalDerivative", unknown.len(), out.len())?;
        let start = self.log_len();
        // SAFETY: every slice holds the length passed with it.
        let raw = unsafe {
            (self.library.functions.get_directional_derivative)(
                self.component,
                unknown.as_ptr(),
                unknown.len(),
                known.as_ptr(),
                known.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        self.check("fmi2GetDirectionalDerivative", raw, start)
    }

    fn me(&self) -> Result<&crate::library::Fmi2MeFunctions, ImportError> {
        self.library.model_exchange_functions()
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&self) -> Result<(), ImportError> {
        self.call0("fmi2EnterEventMode", self.me()?.enter_event_mode)
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&self) -> Result<(), ImportError> {
        self.call0(
            "fmi2EnterContinuousTimeMode",
            self.me()?.enter_continuous_time_mode,
        )
    }

    /// `fmi2NewDiscreteStates`.
    pub fn new_discrete_states(&self) -> Result<EventInfo, ImportError> {
        let f = self.me()?.new_discrete_states;
        let mut info = Fmi2EventInfo::default();
        let start = self.log_len();
        // SAFETY: `info` is a valid fmi2EventInfo.
        let raw = unsafe { f(self.component, &mut info) };
        self.check("fmi2NewDiscreteStates", raw, start)?;
        Ok(EventInfo {
            new_discrete_states_needed: info.new_discrete_states_needed != 0,
            terminate_simulation: info.terminate_simulation != 0,
            nominals_changed: info.nominals_of_continuous_states_changed != 0,
            states_changed: info.values_of_continuous_states_changed != 0,
            next_event_time: (info.next_event_time_defined != 0).then_some(info.next_event_time),
        })
    }

    /// `fmi2CompletedIntegratorStep`: (enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(
        &self,
        no_set_fmu_state_prior: bool,
    ) -> Result<(bool, bool), ImportError> {
        let f = self.me()?.completed_integrator_step;
        let (mut enter, mut terminate) = (0, 0);
        let start = self.log_len();
        // SAFETY: both pointers are valid fmi2Booleans.
        let raw = unsafe {
            f(
                self.component,
                fmi2_bool(no_set_fmu_state_prior),
                &mut enter,
                &mut terminate,
            )
        };
        self.check("fmi2CompletedIntegratorStep", raw, start)?;
        Ok((enter != 0, terminate != 0))
    }

    /// `fmi2SetTime` \[s\].
    pub fn set_time(&self, time: f64) -> Result<(), ImportError> {
        let f = self.me()?.set_time;
        let start = self.log_len();
        // SAFETY: a plain value.
        let raw = unsafe { f(self.component, time) };
        self.check("fmi2SetTime", raw, start)
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<(), ImportError> {
        let f = self.me()?.set_continuous_states;
        let start = self.log_len();
        // SAFETY: `x` holds `x.len()` values.
        let raw = unsafe { f(self.component, x.as_ptr(), x.len()) };
        self.check("fmi2SetContinuousStates", raw, start)
    }

    fn get_vector(
        &self,
        function: &'static str,
        f: crate::library::Fmi2GetVectorFn,
        out: &mut [f64],
    ) -> Result<(), ImportError> {
        let start = self.log_len();
        // SAFETY: `out` holds `out.len()` values.
        let raw = unsafe { f(self.component, out.as_mut_ptr(), out.len()) };
        self.check(function, raw, start)
    }

    /// `fmi2GetContinuousStates` into `out` (the FMU's number of states).
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), ImportError> {
        self.get_vector(
            "fmi2GetContinuousStates",
            self.me()?.get_continuous_states,
            out,
        )
    }

    /// `fmi2GetDerivatives` into `out`.
    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), ImportError> {
        self.get_vector("fmi2GetDerivatives", self.me()?.get_derivatives, out)
    }

    /// `fmi2GetEventIndicators` into `out` (numberOfEventIndicators).
    pub fn get_event_indicators(&self, out: &mut [f64]) -> Result<(), ImportError> {
        self.get_vector(
            "fmi2GetEventIndicators",
            self.me()?.get_event_indicators,
            out,
        )
    }

    /// `fmi2GetNominalsOfContinuousStates` into `out`.
    pub fn get_nominals_of_continuous_states(&self, out: &mut [f64]) -> Result<(), ImportError> {
        self.get_vector(
            "fmi2GetNominalsOfContinuousStates",
            self.me()?.get_nominals_of_continuous_states,
            out,
        )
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
        let mut buffer = BooleanBuffer::new(vrs.len());
        let raw_values = buffer.as_mut();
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
        for (value, raw_value) in values.iter_mut().zip(raw_values.iter()) {
            *value = *raw_value != FMI2_FALSE;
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
        let mut buffer = BooleanBuffer::new(vrs.len());
        let raw_values = buffer.as_mut();
        for (raw, &v) in raw_values.iter_mut().zip(values) {
            *raw = fmi2_bool(v);
        }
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

pub(crate) fn parse_status(
    function: &'static str,
    raw: Fmi2StatusRaw,
) -> Result<Fmi2Status, ImportError> {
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

/// `fmi2Boolean`s for one call: on the stack for the few a master reads each step.
enum BooleanBuffer {
    Stack([Fmi2Boolean; 16], usize),
    Heap(Vec<Fmi2Boolean>),
}

impl BooleanBuffer {
    fn new(n: usize) -> Self {
        if n <= 16 {
            BooleanBuffer::Stack([FMI2_FALSE; 16], n)
        } else {
            BooleanBuffer::Heap(vec![FMI2_FALSE; n])
        }
    }

    fn as_mut(&mut self) -> &mut [Fmi2Boolean] {
        match self {
            BooleanBuffer::Stack(a, n) => &mut a[..*n],
            BooleanBuffer::Heap(v) => v,
        }
    }
}

/// The last `count` messages of the buffer (all if fewer), joined by "; ".
pub(crate) fn join_messages(buffer: &LogBuffer, count: usize) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_c_shim_formats_printf_arguments_and_forwards_them() {
        let env = LoggerEnv {
            messages: LogBuffer::default(),
            echo: false,
            name: String::new(),
            received: AtomicUsize::new(0),
        };
        let _live = LiveEnv::new(&env);
        let env_ptr = &env as *const LoggerEnv as *mut c_void;
        // SAFETY: valid C strings and matching printf arguments.
        unsafe {
            twr_import_logger(
                env_ptr,
                c"inst".as_ptr(),
                3,
                c"logError".as_ptr(),
                c"%s".as_ptr(),
                c"100% sure".as_ptr(),
            );
            twr_import_logger(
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
            twr_import_logger(
                env_ptr,
                std::ptr::null(),
                1,
                std::ptr::null(),
                c"%s".as_ptr(),
                long_c.as_ptr(),
            );
        }
        // Hostile calls: conversions with no arguments, %n, a bad %s pointer, a forged
        // environment. Nothing crashes; %n stays text.
        // SAFETY: deliberately wrong arguments; the shim must not trust them.
        unsafe {
            twr_import_logger(
                env_ptr,
                c"inst".as_ptr(),
                3,
                c"logError".as_ptr(),
                c"%s %n %s%s%s %d %f %p %q %".as_ptr(),
            );
            twr_import_logger(
                env_ptr,
                c"inst".as_ptr(),
                3,
                c"logError".as_ptr(),
                c"[%s]".as_ptr(),
                8usize as *const c_char,
            );
            twr_import_logger(
                0x10 as *mut c_void,
                0x20 as *const c_char,
                3,
                0x30 as *const c_char,
                c"forged %s".as_ptr(),
                0x40usize as *const c_char,
            );
        }
        let messages = env.messages.lock().unwrap();
        assert_eq!(messages.len(), 5, "{:?}", *messages);
        assert!(
            messages[3].message.contains("%n"),
            "{}",
            messages[3].message
        );
        assert!(
            messages[3].message.ends_with("%q %"),
            "{}",
            messages[3].message
        );
        assert_eq!(messages[4].message, "[(bad pointer)]");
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
