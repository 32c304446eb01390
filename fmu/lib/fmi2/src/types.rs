//! The C types of FMI 2.0 (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), written by hand.

use std::ffi::{c_char, c_int, c_uint, c_void};

/// An FMU instance as the importer sees it (`fmi2Component`).
pub type Fmi2Component = *mut c_void;
/// The importer's own pointer, passed back to its callbacks (`fmi2ComponentEnvironment`).
pub type Fmi2ComponentEnvironment = *mut c_void;
/// A saved FMU state (`fmi2FMUstate`).
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean` (0 false, anything else true).
pub type Fmi2Boolean = c_int;
/// `fmi2Char`.
pub type Fmi2Char = c_char;
/// `fmi2String`: a NUL-terminated C string.
pub type Fmi2String = *const c_char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;

/// The platform string `fmi2GetTypesPlatform` returns.
pub const TYPES_PLATFORM: &std::ffi::CStr = c"default";
/// The version string `fmi2GetVersion` returns.
pub const VERSION: &std::ffi::CStr = c"2.0";

/// `fmi2Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Fmi2Status {
    /// All well.
    Ok = 0,
    /// Things are not quite right, but the computation can continue.
    Warning = 1,
    /// The step could not be completed; the simulation may go on with a shorter step or stop.
    Discard = 2,
    /// The call failed; the instance may be reset or freed.
    Error = 3,
    /// The instance is corrupt; nothing but freeing it is possible.
    Fatal = 4,
    /// An asynchronous doStep is still running.
    Pending = 5,
}

impl From<twr_fmi_core::Status> for Fmi2Status {
    fn from(s: twr_fmi_core::Status) -> Self {
        use twr_fmi_core::Status as S;
        match s {
            S::Ok => Fmi2Status::Ok,
            S::Warning => Fmi2Status::Warning,
            S::Discard => Fmi2Status::Discard,
            S::Error => Fmi2Status::Error,
            S::Fatal => Fmi2Status::Fatal,
        }
    }
}

impl Fmi2Status {
    /// The status from its C value, or `None` for a value outside the enum.
    pub fn from_raw(value: c_int) -> Option<Self> {
        Some(match value {
            0 => Fmi2Status::Ok,
            1 => Fmi2Status::Warning,
            2 => Fmi2Status::Discard,
            3 => Fmi2Status::Error,
            4 => Fmi2Status::Fatal,
            5 => Fmi2Status::Pending,
            _ => return None,
        })
    }

    /// The name FMI uses in logs (`fmi2OK`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Fmi2Status::Ok => "fmi2OK",
            Fmi2Status::Warning => "fmi2Warning",
            Fmi2Status::Discard => "fmi2Discard",
            Fmi2Status::Error => "fmi2Error",
            Fmi2Status::Fatal => "fmi2Fatal",
            Fmi2Status::Pending => "fmi2Pending",
        }
    }
}

/// `fmi2Type`: what `fmi2Instantiate` is asked to create.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi2Type {
    /// Model Exchange.
    ModelExchange = 0,
    /// Co-Simulation.
    CoSimulation = 1,
}

/// `fmi2StatusKind`: what `fmi2Get*Status` is asked for.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi2StatusKind {
    /// Status of an asynchronous doStep.
    DoStepStatus = 0,
    /// Why a doStep is pending.
    PendingStatus = 1,
    /// The time up to which the last doStep succeeded.
    LastSuccessfulTime = 2,
    /// Whether the slave wants the simulation to end.
    Terminated = 3,
}

impl Fmi2StatusKind {
    /// The C enumerator's name.
    pub fn name(self) -> &'static str {
        match self {
            Fmi2StatusKind::DoStepStatus => "fmi2DoStepStatus",
            Fmi2StatusKind::PendingStatus => "fmi2PendingStatus",
            Fmi2StatusKind::LastSuccessfulTime => "fmi2LastSuccessfulTime",
            Fmi2StatusKind::Terminated => "fmi2Terminated",
        }
    }
}

/// The importer's logger: `printf`-like, so messages are always passed as the argument of
/// a fixed `"%s"` format.
pub type Fmi2CallbackLogger = unsafe extern "C" fn(
    component_environment: Fmi2ComponentEnvironment,
    instance_name: Fmi2String,
    status: c_int,
    category: Fmi2String,
    message: Fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`.
pub type Fmi2CallbackAllocateMemory = unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type Fmi2CallbackFreeMemory = unsafe extern "C" fn(obj: *mut c_void);
/// `fmi2StepFinished`.
pub type Fmi2StepFinished =
    unsafe extern "C" fn(component_environment: Fmi2ComponentEnvironment, status: c_int);

/// `fmi2CallbackFunctions`. Every member may be NULL from a careless importer.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct Fmi2CallbackFunctions {
    /// The logger (required by the standard, checked anyway).
    pub logger: Option<Fmi2CallbackLogger>,
    /// Memory allocation (unused: the FMU declares canNotUseMemoryManagementFunctions).
    pub allocate_memory: Option<Fmi2CallbackAllocateMemory>,
    /// Memory release (unused).
    pub free_memory: Option<Fmi2CallbackFreeMemory>,
    /// Asynchronous doStep completion (unused: doStep is synchronous).
    pub step_finished: Option<Fmi2StepFinished>,
    /// Passed back to the callbacks.
    pub component_environment: Fmi2ComponentEnvironment,
}

// Status and enum arguments cross the ABI as plain ints: an importer may pass any value,
// and a Rust enum holding an undeclared discriminant would be undefined behaviour.
/// `fmi2Type` as it crosses the ABI.
pub type Fmi2TypeRaw = c_int;
/// `fmi2StatusKind` as it crosses the ABI.
pub type Fmi2StatusKindRaw = c_int;
/// `fmi2Status` as it crosses the ABI.
pub type Fmi2StatusRaw = c_int;

/// `fmi2EventInfo`: what fmi2NewDiscreteStates reports (Model Exchange).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fmi2EventInfo {
    /// Another event iteration is needed.
    pub new_discrete_states_needed: Fmi2Boolean,
    /// The model asks to end the simulation.
    pub terminate_simulation: Fmi2Boolean,
    /// The nominal values of the states changed.
    pub nominals_of_continuous_states_changed: Fmi2Boolean,
    /// The continuous states were changed by the event.
    pub values_of_continuous_states_changed: Fmi2Boolean,
    /// A time event is scheduled at `next_event_time`.
    pub next_event_time_defined: Fmi2Boolean,
    /// The next time event \[s\], if defined.
    pub next_event_time: Fmi2Real,
}
