//! The C types of FMI 3.0 (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`), written by hand.
//!
//! `fmi3Boolean` is C's `bool`. It crosses the ABI here as a byte ([`Fmi3Boolean`] = `u8`,
//! the same size and calling convention): an importer may pass any byte, and a Rust
//! `bool` holding anything but 0 or 1 would be undefined behaviour. Enumerations cross as
//! plain ints for the same reason.

use std::ffi::{c_char, c_int, c_void};

/// An FMU instance as the importer sees it (`fmi3Instance`).
pub type Fmi3Instance = *mut c_void;
/// The importer's own pointer, passed back to its callbacks (`fmi3InstanceEnvironment`).
pub type Fmi3InstanceEnvironment = *mut c_void;
/// A saved FMU state (`fmi3FMUState`).
pub type Fmi3FmuState = *mut c_void;
/// `fmi3ValueReference`.
pub type Fmi3ValueReference = u32;
/// `fmi3Boolean` as it crosses the ABI (0 false, anything else true).
pub type Fmi3Boolean = u8;
/// `fmi3String`: a NUL-terminated C string.
pub type Fmi3String = *const c_char;
/// `fmi3Byte`.
pub type Fmi3Byte = u8;
/// `fmi3Binary`: a pointer to bytes (their count travels separately).
pub type Fmi3Binary = *const u8;
/// `fmi3Clock` (a Boolean).
pub type Fmi3Clock = u8;
/// `fmi3DependencyKind` as it crosses the ABI.
pub type Fmi3DependencyKind = c_int;
/// `fmi3IntervalQualifier` as it crosses the ABI.
pub type Fmi3IntervalQualifier = c_int;

/// `fmi3True`.
pub const FMI3_TRUE: Fmi3Boolean = 1;
/// `fmi3False`.
pub const FMI3_FALSE: Fmi3Boolean = 0;

/// The version string `fmi3GetVersion` returns.
pub const VERSION: &std::ffi::CStr = c"3.0";

/// `fmi3Status` (the same numbers as `fmi2Status`, without Pending).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Fmi3Status {
    /// All well.
    Ok = 0,
    /// Things are not quite right, but the computation can continue.
    Warning = 1,
    /// The call could not be completed as asked; the simulation may go on differently.
    Discard = 2,
    /// The call failed; the instance may be reset or freed.
    Error = 3,
    /// The instance is corrupt; nothing but freeing it is possible.
    Fatal = 4,
}

impl From<twr_fmi_core::Status> for Fmi3Status {
    fn from(s: twr_fmi_core::Status) -> Self {
        use twr_fmi_core::Status as S;
        match s {
            S::Ok => Fmi3Status::Ok,
            S::Warning => Fmi3Status::Warning,
            S::Discard => Fmi3Status::Discard,
            S::Error => Fmi3Status::Error,
            S::Fatal => Fmi3Status::Fatal,
        }
    }
}

/// `fmi3LogMessageCallback`.
pub type Fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(Fmi3InstanceEnvironment, c_int, *const c_char, *const c_char)>;

/// `fmi3IntermediateUpdateCallback` (never called: the FMUs provide no intermediate
/// update).
pub type Fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        Fmi3InstanceEnvironment,
        f64,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        *mut Fmi3Boolean,
        *mut f64,
    ),
>;

/// `fmi3ClockUpdateCallback` (Scheduled Execution, not provided).
pub type Fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(Fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution, not provided).
pub type Fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution, not provided).
pub type Fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;
