//! The FMI 3.0 driver of the `fmi3_<fmu>` fuzz targets: a fuzz input decodes into a
//! sequence of calls of the linked FMU's fmi3 functions (Co-Simulation; Model Exchange on
//! an FMU that has it; the Scheduled Execution instantiation and every function the FMUs
//! do not provide), in any order, on up to [`SLOTS`] instances, with random arguments:
//! value references of every type, of other types, `time`, the event indicators and
//! unknown ones; `nValues` that differ from `nValueReferences`; NaN, Inf, huge values,
//! out-of-range enumerations, invalid UTF-8; NULL arrays and out-pointers; random
//! communication points and steps; FMU-state bytes random, mutated or resealed.
//!
//! Invariants (a violation panics, which libFuzzer reports as a crash):
//! - every status is one of fmi3OK..fmi3Fatal; a function the FMUs do not provide answers
//!   fmi3Error, and so does every call on a NULL instance;
//! - an instance comes back iff the instantiation arguments are valid (Scheduled Execution
//!   never);
//! - every logger call has our environment, a known category, a valid status and a UTF-8
//!   message; an error message names the fmi3 function (that it names no fmi2 one is
//!   checked by tools/tests/abi3_misuse.rs: a message here may echo fuzzed strings);
//! - after fmi3OK: every Float64 read (variables, `time`, event indicators, states,
//!   derivatives) is finite, the nominals are positive, Booleans are 0 or 1, strings are
//!   non-NULL, a type no variable has was read or written with no value reference, the
//!   counts are the model's; fmi3DoStep's flags are 0 or 1 (no event handling, no early
//!   return) and lastSuccessfulTime is finite;
//! - a state serialized with its announced size deserializes again and serializes to the
//!   same bytes; the version is "3.0".
//!
//! The driver never passes a length larger than a buffer it owns, nor a freed instance;
//! stale and foreign FMU-state pointers are passed (the FMU only dereferences its own).
//! At exit it prints `twr-fuzz: N fmi3 calls in M inputs (...)`.

pub use crate::choose::SLOTS;
use crate::choose::{Blobs, Choices, Ops, States, Stats, drive};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;
use std::sync::atomic::Ordering;
use twr_fmi3::state_machine::ValueType;

use super::{CATEGORIES, atexit, attr};

/// A fuzz target for the FMU crate `$fmu` (its lib name): links it and runs [`run`] on
/// its fmi3 symbols. `fuzz_fmu3!(crate, model_exchange)`: the FMU also instantiates for
/// Model Exchange (every FMU exports the Model Exchange symbols; only these accept it).
#[macro_export]
macro_rules! fuzz_fmu3 {
    ($fmu:ident) => {
        // Links the FMU: its #[no_mangle] fmi3* symbols are the ones the driver declares.
        use $fmu as _;

        ::libfuzzer_sys::fuzz_target!(|data: &[u8]| $crate::fmi3::run(data, false));
    };
    ($fmu:ident, model_exchange) => {
        use $fmu as _;

        ::libfuzzer_sys::fuzz_target!(|data: &[u8]| $crate::fmi3::run(data, true));
    };
}

/// The linked FMU's fmi3 functions, with raw int statuses (the driver checks them) and the
/// values of the scalar getters and setters as untyped pointers.
#[allow(non_snake_case)]
mod abi {
    use std::ffi::{c_char, c_int, c_void};
    pub type I = *mut c_void;
    pub type Log = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
    pub type Get = unsafe extern "C" fn(I, *const u32, usize, *mut c_void, usize) -> c_int;
    pub type Set = unsafe extern "C" fn(I, *const u32, usize, *const c_void, usize) -> c_int;
    unsafe extern "C" {
        pub fn twrModelDescription3() -> *const c_char;
        pub fn fmi3GetVersion() -> *const c_char;
        pub fn fmi3SetDebugLogging(
            c: I,
            on: u8,
            n: usize,
            categories: *const *const c_char,
        ) -> c_int;
        pub fn fmi3InstantiateCoSimulation(
            name: *const c_char,
            token: *const c_char,
            resources: *const c_char,
            visible: u8,
            logging_on: u8,
            event_mode_used: u8,
            early_return_allowed: u8,
            required: *const u32,
            n_required: usize,
            env: *mut c_void,
            log: Option<Log>,
            intermediate_update: *const c_void,
        ) -> I;
        pub fn fmi3InstantiateModelExchange(
            name: *const c_char,
            token: *const c_char,
            resources: *const c_char,
            visible: u8,
            logging_on: u8,
            env: *mut c_void,
            log: Option<Log>,
        ) -> I;
        pub fn fmi3InstantiateScheduledExecution(
            name: *const c_char,
            token: *const c_char,
            resources: *const c_char,
            visible: u8,
            logging_on: u8,
            env: *mut c_void,
            log: Option<Log>,
            clock_update: *const c_void,
            lock: *const c_void,
            unlock: *const c_void,
        ) -> I;
        pub fn fmi3FreeInstance(c: I);
        pub fn fmi3EnterInitializationMode(
            c: I,
            tol_defined: u8,
            tol: f64,
            start: f64,
            stop_defined: u8,
            stop: f64,
        ) -> c_int;
        pub fn fmi3ExitInitializationMode(c: I) -> c_int;
        pub fn fmi3EnterEventMode(c: I) -> c_int;
        pub fn fmi3Terminate(c: I) -> c_int;
        pub fn fmi3Reset(c: I) -> c_int;
        pub fn fmi3GetBinary(
            c: I,
            vr: *const u32,
            nvr: usize,
            sizes: *mut usize,
            v: *mut *const u8,
            n: usize,
        ) -> c_int;
        pub fn fmi3GetClock(c: I, vr: *const u32, nvr: usize, v: *mut u8) -> c_int;
        pub fn fmi3SetBinary(
            c: I,
            vr: *const u32,
            nvr: usize,
            sizes: *const usize,
            v: *const *const u8,
            n: usize,
        ) -> c_int;
        pub fn fmi3SetClock(c: I, vr: *const u32, nvr: usize, v: *const u8) -> c_int;
        pub fn fmi3GetFMUState(c: I, s: *mut *mut c_void) -> c_int;
        pub fn fmi3SetFMUState(c: I, s: *mut c_void) -> c_int;
        pub fn fmi3FreeFMUState(c: I, s: *mut *mut c_void) -> c_int;
        pub fn fmi3SerializedFMUStateSize(c: I, s: *mut c_void, size: *mut usize) -> c_int;
        pub fn fmi3SerializeFMUState(c: I, s: *mut c_void, bytes: *mut u8, size: usize) -> c_int;
        pub fn fmi3DeserializeFMUState(
            c: I,
            bytes: *const u8,
            size: usize,
            s: *mut *mut c_void,
        ) -> c_int;
        pub fn fmi3GetDirectionalDerivative(
            c: I,
            unknowns: *const u32,
            n_unknowns: usize,
            knowns: *const u32,
            n_knowns: usize,
            seed: *const f64,
            n_seed: usize,
            sensitivity: *mut f64,
            n_sensitivity: usize,
        ) -> c_int;
        pub fn fmi3GetAdjointDerivative(
            c: I,
            unknowns: *const u32,
            n_unknowns: usize,
            knowns: *const u32,
            n_knowns: usize,
            seed: *const f64,
            n_seed: usize,
            sensitivity: *mut f64,
            n_sensitivity: usize,
        ) -> c_int;
        pub fn fmi3EnterConfigurationMode(c: I) -> c_int;
        pub fn fmi3ExitConfigurationMode(c: I) -> c_int;
        pub fn fmi3GetIntervalDecimal(
            c: I,
            vr: *const u32,
            n: usize,
            v: *mut f64,
            q: *mut c_int,
        ) -> c_int;
        pub fn fmi3GetIntervalFraction(
            c: I,
            vr: *const u32,
            n: usize,
            k: *mut u64,
            r: *mut u64,
            q: *mut c_int,
        ) -> c_int;
        pub fn fmi3GetShiftDecimal(c: I, vr: *const u32, n: usize, v: *mut f64) -> c_int;
        pub fn fmi3GetShiftFraction(
            c: I,
            vr: *const u32,
            n: usize,
            k: *mut u64,
            r: *mut u64,
        ) -> c_int;
        pub fn fmi3SetIntervalDecimal(c: I, vr: *const u32, n: usize, v: *const f64) -> c_int;
        pub fn fmi3SetIntervalFraction(
            c: I,
            vr: *const u32,
            n: usize,
            k: *const u64,
            r: *const u64,
        ) -> c_int;
        pub fn fmi3SetShiftDecimal(c: I, vr: *const u32, n: usize, v: *const f64) -> c_int;
        pub fn fmi3SetShiftFraction(
            c: I,
            vr: *const u32,
            n: usize,
            k: *const u64,
            r: *const u64,
        ) -> c_int;
        pub fn fmi3EvaluateDiscreteStates(c: I) -> c_int;
        pub fn fmi3UpdateDiscreteStates(
            c: I,
            again: *mut u8,
            terminate: *mut u8,
            nominals_changed: *mut u8,
            values_changed: *mut u8,
            next_defined: *mut u8,
            next: *mut f64,
        ) -> c_int;
        pub fn fmi3EnterContinuousTimeMode(c: I) -> c_int;
        pub fn fmi3CompletedIntegratorStep(
            c: I,
            no_prior: u8,
            enter: *mut u8,
            terminate: *mut u8,
        ) -> c_int;
        pub fn fmi3SetTime(c: I, t: f64) -> c_int;
        pub fn fmi3SetContinuousStates(c: I, x: *const f64, n: usize) -> c_int;
        pub fn fmi3GetContinuousStateDerivatives(c: I, x: *mut f64, n: usize) -> c_int;
        pub fn fmi3GetEventIndicators(c: I, x: *mut f64, n: usize) -> c_int;
        pub fn fmi3GetContinuousStates(c: I, x: *mut f64, n: usize) -> c_int;
        pub fn fmi3GetNominalsOfContinuousStates(c: I, x: *mut f64, n: usize) -> c_int;
        pub fn fmi3GetNumberOfEventIndicators(c: I, n: *mut usize) -> c_int;
        pub fn fmi3GetNumberOfContinuousStates(c: I, n: *mut usize) -> c_int;
        pub fn fmi3EnterStepMode(c: I) -> c_int;
        pub fn fmi3GetOutputDerivatives(
            c: I,
            vr: *const u32,
            n: usize,
            orders: *const c_int,
            v: *mut f64,
            nv: usize,
        ) -> c_int;
        pub fn fmi3DoStep(
            c: I,
            t: f64,
            h: f64,
            no_prior: u8,
            event_handling_needed: *mut u8,
            terminate: *mut u8,
            early_return: *mut u8,
            last_successful_time: *mut f64,
        ) -> c_int;
        pub fn fmi3ActivateModelPartition(c: I, clock: u32, t: f64) -> c_int;
        pub fn fmi3GetNumberOfVariableDependencies(c: I, vr: u32, n: *mut usize) -> c_int;
        pub fn fmi3GetVariableDependencies(
            c: I,
            dependent: u32,
            element_of_dependent: *mut usize,
            independents: *mut u32,
            element_of_independents: *mut usize,
            kinds: *mut c_int,
            n: usize,
        ) -> c_int;
    }

    /// Declares the scalar getters and setters (the values as untyped pointers) and lists
    /// them by `ValueType as usize` (Binary and Clock apart).
    macro_rules! scalar {
        ($($get:ident $set:ident),*) => {
            unsafe extern "C" {
                $(
                    pub fn $get(c: I, vr: *const u32, nvr: usize, v: *mut c_void, n: usize) -> c_int;
                    pub fn $set(c: I, vr: *const u32, nvr: usize, v: *const c_void, n: usize) -> c_int;
                )*
            }
            pub const GET: [Get; 12] = [$($get),*];
            pub const SET: [Set; 12] = [$($set),*];
        };
    }
    scalar!(
        fmi3GetFloat32 fmi3SetFloat32,
        fmi3GetFloat64 fmi3SetFloat64,
        fmi3GetInt8 fmi3SetInt8,
        fmi3GetUInt8 fmi3SetUInt8,
        fmi3GetInt16 fmi3SetInt16,
        fmi3GetUInt16 fmi3SetUInt16,
        fmi3GetInt32 fmi3SetInt32,
        fmi3GetUInt32 fmi3SetUInt32,
        fmi3GetInt64 fmi3SetInt64,
        fmi3GetUInt64 fmi3SetUInt64,
        fmi3GetBoolean fmi3SetBoolean,
        fmi3GetString fmi3SetString
    );
}

static STATS: Stats = Stats::new();

extern "C" fn print_counts() {
    STATS.print("fmi3");
}

/// What the driver knows of the FMU, from its FMI 3.0 modelDescription.
struct Fmu {
    token: CString,
    model_exchange: bool,
    indicators: usize,
    states: usize,
    /// Value references by `ValueType as usize` (enumerations under Int64).
    by_type: [Vec<u32>; 14],
    time_vr: u32,
    max_vr: u32,
}

fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        // SAFETY: returns a static NUL-terminated string or NULL (checked).
        let xml = unsafe { abi::twrModelDescription3() };
        assert!(!xml.is_null(), "twrModelDescription3 returned NULL");
        // SAFETY: non-NULL static string.
        let xml = unsafe { CStr::from_ptr(xml) }.to_str().expect("UTF-8 XML");
        let token = attr(xml, "instantiationToken").expect("instantiationToken");
        let mut fmu = Fmu {
            token: CString::new(token).unwrap(),
            model_exchange: xml.contains("<ModelExchange"),
            indicators: xml.matches("<EventIndicator ").count(),
            states: xml.matches("<ContinuousStateDerivative ").count(),
            by_type: Default::default(),
            time_vr: u32::MAX,
            max_vr: 0,
        };
        let start = xml.find("<ModelVariables>").expect("<ModelVariables>");
        let end = xml.find("</ModelVariables>").expect("</ModelVariables>");
        for element in xml[start..end].split('<').skip(2) {
            let ty = [
                ("Float64 ", ValueType::Float64),
                ("Int32 ", ValueType::Int32),
                ("Enumeration ", ValueType::Int64),
                ("Boolean ", ValueType::Boolean),
                ("String ", ValueType::String),
            ]
            .iter()
            .find(|(tag, _)| element.starts_with(tag));
            let Some(&(_, ty)) = ty else { continue };
            let vr: u32 = attr(element, "valueReference")
                .and_then(|v| v.parse().ok())
                .expect("valueReference");
            fmu.max_vr = fmu.max_vr.max(vr);
            fmu.by_type[ty as usize].push(vr);
            if attr(element, "causality") == Some("independent") {
                fmu.time_vr = vr;
            }
        }
        assert_ne!(fmu.time_vr, u32::MAX, "no independent variable");
        assert!(!fmu.by_type[ValueType::Float64 as usize].is_empty());
        // SAFETY: registers a plain function.
        unsafe { atexit(print_counts) };
        fmu
    })
}

/// The environment of one instance: the logger checks it is ours.
#[repr(C)]
struct Env {
    magic: u64,
}
const ENV_MAGIC: u64 = 0x7477_7233_6675_7a7a;

/// The importer's logger: checks every argument of every message.
unsafe extern "C" fn logger(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    STATS.log_messages.fetch_add(1, Ordering::Relaxed);
    assert!(!env.is_null(), "logMessage: NULL instance environment");
    // SAFETY: the FMU must pass back the environment we gave it (checked by the magic).
    assert_eq!(
        unsafe { (*(env as *const Env)).magic },
        ENV_MAGIC,
        "logMessage: foreign environment"
    );
    assert!(
        (0..=4).contains(&status),
        "logMessage: status {status} is not an fmi3Status"
    );
    assert!(!category.is_null(), "logMessage: NULL category");
    // SAFETY: non-NULL, NUL-terminated (ASan checks the read).
    let category = unsafe { CStr::from_ptr(category) }
        .to_str()
        .expect("logMessage: category is not UTF-8");
    assert!(
        CATEGORIES.contains(&category),
        "logMessage: unknown category {category}"
    );
    assert!(!message.is_null(), "logMessage: NULL message");
    // SAFETY: non-NULL, NUL-terminated.
    let text = unsafe { CStr::from_ptr(message) };
    let text = match text.to_str() {
        Ok(t) => t,
        Err(e) => panic!("logMessage: message is not UTF-8 ({e}): {text:?}"),
    };
    if std::env::var_os("TWR_FUZZ_ECHO").is_some() {
        eprintln!("[{status} {category}] {text}");
    }
    if status == 3 {
        assert!(
            text.starts_with("fmi3"),
            "logMessage: an error message must name the function: {text}"
        );
    }
}

/// Counts and checks a returned status.
fn check(function: &str, raw: c_int) -> c_int {
    assert!(
        (0..=4).contains(&raw),
        "{function} returned {raw}, not an fmi3Status"
    );
    STATS.statuses[raw as usize].fetch_add(1, Ordering::Relaxed);
    raw
}

/// Calls an fmi3 function: counts it and checks the status it returns.
macro_rules! fmi {
    ($f:ident($($arg:expr),* $(,)?)) => {{
        STATS.call(1);
        // SAFETY: every pointer argument is NULL or valid for the length passed with it;
        // the instance is NULL or live.
        let raw = unsafe { abi::$f($($arg),*) };
        check(stringify!($f), raw)
    }};
}

/// One live instance and what the driver keeps for it.
struct Instance {
    c: abi::I,
    /// Read by the logger until the instance is freed.
    _env: Box<Env>,
    /// The time the next fmi3DoStep should start at (best guess).
    t: f64,
}

struct Driver<'a> {
    u: Choices<'a>,
    fmu: &'static Fmu,
    me: bool,
    slots: [Option<Instance>; SLOTS],
    states: States,
    blobs: Blobs,
}

const SPECIAL_INT64S: [i64; 10] = [0, 1, 2, 3, 4, -1, 99, 1 << 40, i64::MAX, i64::MIN];

impl<'a> Driver<'a> {
    fn int64(&mut self) -> i64 {
        if self.u.chance(80) {
            SPECIAL_INT64S[self.u.below(SPECIAL_INT64S.len())]
        } else {
            self.u.any()
        }
    }

    /// A C bool as it may cross the ABI: mostly 0 or 1, now and then any byte.
    fn boolean(&mut self) -> u8 {
        match self.u.byte() % 8 {
            0..=3 => 0,
            4..=6 => 1,
            _ => self.u.byte(),
        }
    }

    /// A value type: mostly one the FMU has variables of.
    fn value_type(&mut self) -> ValueType {
        const PRESENT: [ValueType; 5] = [
            ValueType::Float64,
            ValueType::Int32,
            ValueType::Int64,
            ValueType::Boolean,
            ValueType::String,
        ];
        if self.u.chance(75) {
            PRESENT[self.u.below(PRESENT.len())]
        } else {
            ValueType::ALL[self.u.below(ValueType::ALL.len())]
        }
    }

    fn vr_of(&mut self, ty: ValueType) -> u32 {
        let fmu = self.fmu;
        match self.u.byte() % 16 {
            0 => fmu.max_vr + 1 + self.u.below(4) as u32,
            1 => u32::MAX - self.u.below(2) as u32,
            2 => self.u.any(),
            3 => self.u.below(fmu.max_vr as usize + 1) as u32,
            4 => fmu.time_vr + self.u.below(fmu.indicators + 1) as u32,
            _ if fmu.by_type[ty as usize].is_empty() => {
                self.u.below(fmu.max_vr as usize + 1) as u32
            }
            _ => fmu.by_type[ty as usize][self.u.below(fmu.by_type[ty as usize].len())],
        }
    }

    /// A value-reference array of `n` (or NULL).
    fn vrs(&mut self, ty: ValueType, n: usize) -> Option<Box<[u32]>> {
        if self.u.chance(4) {
            return None;
        }
        Some((0..n).map(|_| self.vr_of(ty)).collect())
    }

    /// `nValues` for `n` value references: mostly `n`.
    fn n_values(&mut self, n: usize) -> usize {
        if self.u.chance(90) { n } else { self.u.count() }
    }

    /// The instance of a slot: NULL now and then, or when the slot is empty.
    fn instance(&mut self) -> (usize, abi::I) {
        let i = self.u.slot();
        let null = self.u.chance(2);
        let c = match &self.slots[i] {
            Some(inst) if !null => inst.c,
            _ => null_mut(),
        };
        (i, c)
    }

    fn instantiate(&mut self) {
        let Some(i) = (0..SLOTS).find(|&i| self.slots[i].is_none()) else {
            return;
        };
        let name = match self.u.byte() % 8 {
            0 => None,
            1 | 2 => Some(self.u.string()),
            _ => Some(CString::new(format!("inst{i}")).unwrap()),
        };
        let token = match self.u.byte() % 16 {
            0 => None,
            1 => Some(self.u.string()),
            2 => {
                let mut g = self.fmu.token.as_bytes().to_vec();
                let k = self.u.below(g.len());
                g[k] = g[k].wrapping_add(1).max(1);
                Some(CString::new(g).unwrap())
            }
            _ => Some(self.fmu.token.clone()),
        };
        let resources = match self.u.byte() % 4 {
            0 => None,
            1 => Some(self.u.string()),
            _ => Some(c"/tmp/resources/".to_owned()),
        };
        let env = Box::new(Env { magic: ENV_MAGIC });
        let env_ptr = &*env as *const Env as *mut c_void;
        let log: Option<abi::Log> = if self.u.chance(5) { None } else { Some(logger) };
        let ptr = |s: &Option<CString>| s.as_ref().map_or(null(), |s| s.as_ptr());
        let (visible, logging_on) = (self.boolean(), self.boolean());
        let names_ok =
            name.as_ref().is_some_and(|n| !n.is_empty()) && token.as_ref() == Some(&self.fmu.token);
        STATS.call(1);
        let (c, valid) = match self.u.byte() % 16 {
            0 => {
                // SAFETY: NULL or valid strings; NULL callbacks.
                let c = unsafe {
                    abi::fmi3InstantiateScheduledExecution(
                        ptr(&name),
                        ptr(&token),
                        ptr(&resources),
                        visible,
                        logging_on,
                        env_ptr,
                        log,
                        null(),
                        null(),
                        null(),
                    )
                };
                (c, false)
            }
            1..=5 if self.me || self.u.chance(20) => {
                // SAFETY: NULL or valid strings; the environment outlives the instance.
                let c = unsafe {
                    abi::fmi3InstantiateModelExchange(
                        ptr(&name),
                        ptr(&token),
                        ptr(&resources),
                        visible,
                        logging_on,
                        env_ptr,
                        log,
                    )
                };
                (c, names_ok && self.me)
            }
            _ => {
                let event_mode_used = if self.u.chance(10) { self.boolean() } else { 0 };
                let required = [self.vr_of(ValueType::Float64); 2];
                let n_required = if self.u.chance(10) {
                    self.u.below(3)
                } else {
                    0
                };
                // SAFETY: NULL or valid strings, an array of `n_required` <= 2; the
                // environment outlives the instance.
                let c = unsafe {
                    abi::fmi3InstantiateCoSimulation(
                        ptr(&name),
                        ptr(&token),
                        ptr(&resources),
                        visible,
                        logging_on,
                        event_mode_used,
                        self.boolean(),
                        if self.u.chance(5) {
                            null()
                        } else {
                            required.as_ptr()
                        },
                        n_required,
                        env_ptr,
                        log,
                        null(),
                    )
                };
                (c, names_ok && event_mode_used == 0)
            }
        };
        assert_eq!(
            !c.is_null(),
            valid,
            "fmi3Instantiate*: an instance iff the arguments are valid"
        );
        if !c.is_null() {
            self.slots[i] = Some(Instance {
                c,
                _env: env,
                t: 0.0,
            });
        }
    }

    fn free(&mut self, i: usize) {
        if let Some(inst) = self.slots[i].take() {
            STATS.call(1);
            // SAFETY: a live instance, freed once.
            unsafe { abi::fmi3FreeInstance(inst.c) };
        }
    }

    fn set_debug_logging(&mut self) {
        let (_, c) = self.instance();
        let n = self.u.below(6);
        let names: Vec<CString> = (0..n)
            .map(|_| {
                if self.u.chance(70) {
                    CString::new(CATEGORIES[self.u.below(CATEGORIES.len())]).unwrap()
                } else {
                    self.u.string()
                }
            })
            .collect();
        let mut ptrs: Box<[*const c_char]> = names.iter().map(|s| s.as_ptr()).collect();
        if n > 0 && self.u.chance(5) {
            ptrs[self.u.below(n)] = null();
        }
        let p = if self.u.chance(5) {
            null()
        } else {
            ptrs.as_ptr()
        };
        fmi!(fmi3SetDebugLogging(c, self.boolean(), n, p));
    }

    fn enter_initialization_mode(&mut self, i: usize, c: abi::I, good: bool) {
        let (tol_defined, tol, start, stop_defined, stop) = if good {
            let start = if self.u.chance(80) {
                0.0
            } else {
                self.u.real()
            };
            (
                self.boolean(),
                1e-6,
                start,
                self.boolean(),
                start + 1.0 + self.u.below(100) as f64,
            )
        } else {
            (
                self.boolean(),
                self.u.real(),
                self.u.real(),
                self.boolean(),
                self.u.real(),
            )
        };
        let s = fmi!(fmi3EnterInitializationMode(
            c,
            tol_defined,
            tol,
            start,
            stop_defined,
            stop
        ));
        if s == 0
            && let Some(inst) = &mut self.slots[i]
        {
            inst.t = start;
        }
    }

    fn do_step(&mut self, i: usize, c: abi::I) {
        let current = self.slots[i].as_ref().map_or(0.0, |s| s.t);
        // A zero byte (also what an exhausted input gives) picks the common case.
        let t = match self.u.byte() % 10 {
            9 => self.u.real(),
            8 => current + 1e-9,
            _ => current,
        };
        let h = match self.u.byte() % 10 {
            9 => self.u.real(),
            8 => f64::from(self.u.byte()) * 1e-3 + 1e-4,
            7 => 0.001,
            5 | 6 => 0.02,
            _ => 0.01,
        };
        let (mut event, mut terminate, mut early, mut last) = (7u8, 7u8, 7u8, f64::NAN);
        let nulls = if self.u.chance(5) {
            1 << self.u.below(4)
        } else {
            0
        };
        let pick = |bit: u8, p: *mut u8| if nulls & bit != 0 { null_mut() } else { p };
        let last_ptr = if nulls & 8 != 0 {
            null_mut()
        } else {
            &mut last as *mut f64
        };
        let s = fmi!(fmi3DoStep(
            c,
            t,
            h,
            self.boolean(),
            pick(1, &mut event),
            pick(2, &mut terminate),
            pick(4, &mut early),
            last_ptr
        ));
        if s == 0 {
            assert_eq!(nulls, 0, "fmi3DoStep: OK with a NULL out-pointer");
            assert_eq!(
                (event, early),
                (0, 0),
                "fmi3DoStep: no event mode, no early return"
            );
            assert!(
                terminate <= 1,
                "fmi3DoStep: terminateSimulation = {terminate}"
            );
            assert!(last.is_finite(), "fmi3DoStep: lastSuccessfulTime = {last}");
            if let Some(inst) = &mut self.slots[i] {
                inst.t = last;
            }
        }
    }

    fn get_values(&mut self) {
        let (_, c) = self.instance();
        let ty = self.value_type();
        let n = self.u.count();
        let n_values = self.n_values(n);
        let vrs = self.vrs(ty, n);
        let vr = vrs.as_ref().map_or(null(), |v| v.as_ptr());
        let cap = n.max(n_values).max(1);
        let mut buffer = vec![0u64; cap].into_boxed_slice();
        let mut sizes = vec![0usize; cap].into_boxed_slice();
        let null_out = self.u.chance(4);
        let out = if null_out {
            null_mut()
        } else {
            buffer.as_mut_ptr().cast::<c_void>()
        };
        let s = match ty {
            ValueType::Binary => {
                let sz = if null_out {
                    null_mut()
                } else {
                    sizes.as_mut_ptr()
                };
                fmi!(fmi3GetBinary(c, vr, n, sz, out.cast(), n_values))
            }
            ValueType::Clock => fmi!(fmi3GetClock(c, vr, n, out.cast())),
            _ => {
                STATS.call(1);
                // SAFETY: arrays of `n` references and `cap` >= nValues values (or NULL).
                check(ty.name(), unsafe {
                    abi::GET[ty as usize](c, vr, n, out, n_values)
                })
            }
        };
        if s != 0 {
            return;
        }
        assert!(
            n == 0 || !self.fmu.by_type[ty as usize].is_empty(),
            "fmi3Get{}: OK for {n} values of a type no variable has",
            ty.name()
        );
        if null_out {
            return;
        }
        match ty {
            ValueType::Float64 => {
                for (k, &bits) in buffer[..n].iter().enumerate() {
                    let x = f64::from_bits(bits);
                    assert!(
                        x.is_finite(),
                        "fmi3GetFloat64: vr {} = {x} with fmi3OK",
                        vrs.as_ref().unwrap()[k]
                    );
                }
            }
            ValueType::Boolean => {
                // SAFETY: the buffer holds at least n bytes.
                let flags = unsafe { std::slice::from_raw_parts(buffer.as_ptr().cast::<u8>(), n) };
                assert!(flags.iter().all(|&b| b <= 1), "fmi3GetBoolean: {flags:?}");
            }
            ValueType::String => {
                for &p in &buffer[..n] {
                    let p = p as usize as *const c_char;
                    assert!(!p.is_null(), "fmi3GetString: NULL string");
                    // SAFETY: returned by the FMU, valid until its next call (ASan checks).
                    let _ = unsafe { CStr::from_ptr(p) }.to_bytes().len();
                }
            }
            _ => {}
        }
    }

    fn set_values(&mut self) {
        let (_, c) = self.instance();
        let ty = self.value_type();
        let n = self.u.count();
        let n_values = self.n_values(n);
        let vrs = self.vrs(ty, n);
        let vr = vrs.as_ref().map_or(null(), |v| v.as_ptr());
        let cap = n.max(n_values).max(1);
        let strings: Vec<Option<CString>> = if ty == ValueType::String {
            (0..cap)
                .map(|_| (!self.u.chance(5)).then(|| self.u.string()))
                .collect()
        } else {
            Vec::new()
        };
        let blobs: Vec<Vec<u8>> = if ty == ValueType::Binary {
            (0..cap)
                .map(|_| (0..self.u.below(8)).map(|_| self.u.byte()).collect())
                .collect()
        } else {
            Vec::new()
        };
        let values: Box<[u64]> = (0..cap)
            .map(|k| match ty {
                ValueType::Float64 => self.u.real().to_bits(),
                ValueType::Int32 => self.u.int32() as u32 as u64,
                ValueType::Int64 => self.int64() as u64,
                ValueType::Boolean => u64::from(self.boolean()),
                ValueType::String => strings[k]
                    .as_ref()
                    .map_or(0, |s| s.as_ptr() as usize as u64),
                ValueType::Binary => blobs[k].as_ptr() as usize as u64,
                _ => self.u.any(),
            })
            .collect();
        let sizes: Box<[usize]> = (0..cap).map(|k| blobs.get(k).map_or(0, Vec::len)).collect();
        // Values of types narrower than 8 bytes are read packed: for those the buffer
        // holds more than enough random bytes; Boolean and Int32 are packed here.
        let packed: Vec<u8> = match ty {
            ValueType::Boolean => values.iter().map(|&v| v as u8).collect(),
            ValueType::Int32 => values
                .iter()
                .flat_map(|&v| (v as u32).to_le_bytes())
                .collect(),
            _ => Vec::new(),
        };
        let null_in = self.u.chance(4);
        let p: *const c_void = match ty {
            _ if null_in => null(),
            ValueType::Boolean | ValueType::Int32 => packed.as_ptr().cast(),
            _ => values.as_ptr().cast(),
        };
        let s = match ty {
            ValueType::Binary => {
                let sz = if null_in { null() } else { sizes.as_ptr() };
                fmi!(fmi3SetBinary(c, vr, n, sz, p.cast(), n_values))
            }
            ValueType::Clock => fmi!(fmi3SetClock(c, vr, n, p.cast())),
            _ => {
                STATS.call(1);
                // SAFETY: arrays of `n` references and `cap` >= nValues values (or NULL).
                check(ty.name(), unsafe {
                    abi::SET[ty as usize](c, vr, n, p, n_values)
                })
            }
        };
        if s == 0 {
            assert!(
                n == 0 || !self.fmu.by_type[ty as usize].is_empty(),
                "fmi3Set{}: OK for {n} values of a type no variable has",
                ty.name()
            );
        }
    }

    fn get_fmu_state(&mut self) {
        let (_, c) = self.instance();
        let mut slot = if self.u.chance(30) {
            self.states.pick(&mut self.u)
        } else {
            null_mut()
        };
        let p = if self.u.chance(3) {
            null_mut()
        } else {
            &mut slot as *mut *mut c_void
        };
        if fmi!(fmi3GetFMUState(c, p)) == 0 {
            assert!(!slot.is_null(), "fmi3GetFMUState: OK but no state");
            self.states.remember(slot);
        }
    }

    fn free_fmu_state(&mut self) {
        let (_, c) = self.instance();
        let mut slot = self.states.pick(&mut self.u);
        let p = if self.u.chance(5) {
            null_mut()
        } else {
            &mut slot as *mut *mut c_void
        };
        if fmi!(fmi3FreeFMUState(c, p)) == 0 && !p.is_null() {
            assert!(
                slot.is_null(),
                "fmi3FreeFMUState: OK but the state is not NULL"
            );
        }
    }

    /// Serializes a state into a buffer of the announced, a smaller or a larger size.
    fn serialize(&mut self) {
        let (_, c) = self.instance();
        let state = self.states.pick(&mut self.u);
        let mut size = 0usize;
        let size_ptr = if self.u.chance(4) {
            null_mut()
        } else {
            &mut size as *mut usize
        };
        let s = fmi!(fmi3SerializedFMUStateSize(c, state, size_ptr));
        if s == 0 {
            assert!(size > 0, "fmi3SerializedFMUStateSize: OK with size 0");
        }
        let announced = if s == 0 { size } else { self.u.below(300) };
        let len = match self.u.byte() % 8 {
            0 => announced.saturating_sub(1 + self.u.below(16)),
            1 => announced + self.u.below(16),
            2 => self.u.below(64),
            _ => announced,
        };
        let mut buf = vec![0u8; len].into_boxed_slice();
        let pass = if len > 0 && self.u.chance(30) {
            self.u.below(len + 1)
        } else {
            len
        };
        let p = if self.u.chance(4) {
            null_mut()
        } else {
            buf.as_mut_ptr()
        };
        let s2 = fmi!(fmi3SerializeFMUState(c, state, p, pass));
        if s2 == 0 && !p.is_null() && s == 0 && pass >= size {
            let bytes = buf[..size].to_vec();
            self.roundtrip(c, &bytes);
            self.blobs.remember(bytes);
        }
    }

    /// Bytes serialized with the announced size deserialize, and serialize the same again.
    fn roundtrip(&mut self, c: abi::I, bytes: &[u8]) {
        let mut state = null_mut();
        let s = fmi!(fmi3DeserializeFMUState(
            c,
            bytes.as_ptr(),
            bytes.len(),
            &mut state
        ));
        assert_eq!(s, 0, "fmi3DeserializeFMUState rejects its own bytes");
        let mut size = 0usize;
        fmi!(fmi3SerializedFMUStateSize(c, state, &mut size));
        assert_eq!(size, bytes.len(), "serialized size changed by a roundtrip");
        let mut again = vec![0u8; size];
        fmi!(fmi3SerializeFMUState(c, state, again.as_mut_ptr(), size));
        assert_eq!(again, bytes, "serialize . deserialize is not the identity");
        if self.u.chance(50) {
            fmi!(fmi3FreeFMUState(c, &mut state));
        } else {
            self.states.remember(state);
        }
    }

    fn deserialize(&mut self) {
        let (_, c) = self.instance();
        let bytes = self.blobs.pick(&mut self.u).into_boxed_slice();
        let pass = if self.u.chance(90) {
            bytes.len()
        } else {
            self.u.below(bytes.len() + 1)
        };
        let p = if self.u.chance(3) {
            null()
        } else {
            bytes.as_ptr()
        };
        let mut state = if self.u.chance(20) {
            self.states.pick(&mut self.u)
        } else {
            null_mut()
        };
        let sp = if self.u.chance(3) {
            null_mut()
        } else {
            &mut state as *mut *mut c_void
        };
        if fmi!(fmi3DeserializeFMUState(c, p, pass, sp)) == 0 && !sp.is_null() {
            assert!(!state.is_null(), "fmi3DeserializeFMUState: OK but no state");
            self.states.remember(state);
            if self.u.chance(50) {
                fmi!(fmi3SetFMUState(c, state));
            }
        }
    }

    fn directional_derivative(&mut self) {
        let (_, c) = self.instance();
        let (nu, nk) = (self.u.count(), self.u.count());
        let unknowns = self.vrs(ValueType::Float64, nu);
        let knowns = self.vrs(ValueType::Float64, nk);
        let ns = if self.u.chance(90) {
            nk
        } else {
            self.u.count()
        };
        let nsens = if self.u.chance(90) {
            nu
        } else {
            self.u.count()
        };
        let seed: Box<[f64]> = (0..ns.max(nk)).map(|_| self.u.real()).collect();
        let mut out = vec![f64::NAN; nsens.max(nu)].into_boxed_slice();
        let ptr = |v: &Option<Box<[u32]>>| v.as_ref().map_or(null(), |v| v.as_ptr());
        fmi!(fmi3GetDirectionalDerivative(
            c,
            ptr(&unknowns),
            nu,
            ptr(&knowns),
            nk,
            seed.as_ptr(),
            ns,
            out.as_mut_ptr(),
            nsens
        ));
    }

    /// A function the FMUs do not provide: fmi3Error, always.
    fn unsupported(&mut self) {
        let (_, c) = self.instance();
        let vr = [self.vr_of(ValueType::Float64)];
        let n = self.u.below(2);
        let (mut x, mut k, mut r, mut q, mut count) =
            ([0.0f64; 2], [0u64; 2], [0u64; 2], [0 as c_int; 2], 0usize);
        let which = self.u.byte() % 18;
        let s = match which {
            0 => fmi!(fmi3GetAdjointDerivative(
                c,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                x.as_ptr(),
                1,
                x.as_mut_ptr(),
                1
            )),
            1 => fmi!(fmi3EnterConfigurationMode(c)),
            2 => fmi!(fmi3ExitConfigurationMode(c)),
            3 => fmi!(fmi3GetIntervalDecimal(
                c,
                vr.as_ptr(),
                n,
                x.as_mut_ptr(),
                q.as_mut_ptr()
            )),
            4 => fmi!(fmi3GetIntervalFraction(
                c,
                vr.as_ptr(),
                n,
                k.as_mut_ptr(),
                r.as_mut_ptr(),
                q.as_mut_ptr()
            )),
            5 => fmi!(fmi3GetShiftDecimal(c, vr.as_ptr(), n, x.as_mut_ptr())),
            6 => fmi!(fmi3GetShiftFraction(
                c,
                vr.as_ptr(),
                n,
                k.as_mut_ptr(),
                r.as_mut_ptr()
            )),
            7 => fmi!(fmi3SetIntervalDecimal(c, vr.as_ptr(), n, x.as_ptr())),
            8 => fmi!(fmi3SetIntervalFraction(
                c,
                vr.as_ptr(),
                n,
                k.as_ptr(),
                r.as_ptr()
            )),
            9 => fmi!(fmi3SetShiftDecimal(c, vr.as_ptr(), n, x.as_ptr())),
            10 => fmi!(fmi3SetShiftFraction(
                c,
                vr.as_ptr(),
                n,
                k.as_ptr(),
                r.as_ptr()
            )),
            11 => fmi!(fmi3EvaluateDiscreteStates(c)),
            12 => fmi!(fmi3EnterStepMode(c)),
            13 => {
                let orders = [1 as c_int; 2];
                fmi!(fmi3GetOutputDerivatives(
                    c,
                    vr.as_ptr(),
                    n,
                    orders.as_ptr(),
                    x.as_mut_ptr(),
                    n
                ))
            }
            14 => fmi!(fmi3GetNumberOfVariableDependencies(c, vr[0], &mut count)),
            15 => {
                let (mut e, mut i, mut ei, mut kind) = (0usize, 0u32, 0usize, 0 as c_int);
                fmi!(fmi3GetVariableDependencies(
                    c, vr[0], &mut e, &mut i, &mut ei, &mut kind, n
                ))
            }
            _ => fmi!(fmi3ActivateModelPartition(c, vr[0], self.u.real())),
        };
        assert_eq!(
            s, 3,
            "a function the FMU does not provide answered {s} (case {which})"
        );
    }

    /// A Model Exchange call with random arguments (lengths: the right one, off by a
    /// little, or 0; NULL arrays now and then; states from the FMU, perturbed or junk).
    fn model_exchange(&mut self, which: u8) {
        let (_, c) = self.instance();
        let right = if which == 4 {
            self.fmu.indicators
        } else {
            self.fmu.states
        };
        let n = match self.u.byte() % 8 {
            0 => 0,
            1 => right + 1 + self.u.below(3),
            2 => right.saturating_sub(1),
            _ => right,
        };
        let null_array = self.u.chance(3);
        let mut buffer = vec![f64::NAN; n.max(1)];
        let out = if null_array {
            null_mut()
        } else {
            buffer.as_mut_ptr()
        };
        let finite_if_ok = |s: c_int, what: &str, x: &[f64]| {
            if s == 0 && !null_array {
                assert!(x.iter().all(|v| v.is_finite()), "{what}: {x:?} with fmi3OK");
            }
        };
        match which {
            0 => {
                fmi!(fmi3EnterEventMode(c));
            }
            1 => {
                let mut flags = [7u8; 5];
                let mut next = f64::NAN;
                let k = if null_array { self.u.below(6) } else { 6 };
                let p: Vec<*mut u8> = flags
                    .iter_mut()
                    .enumerate()
                    .map(|(i, f)| if i == k { null_mut() } else { f as *mut u8 })
                    .collect();
                let np = if k == 5 {
                    null_mut()
                } else {
                    &mut next as *mut f64
                };
                if fmi!(fmi3UpdateDiscreteStates(
                    c, p[0], p[1], p[2], p[3], p[4], np
                )) == 0
                {
                    assert!(
                        flags.iter().all(|&f| f <= 1),
                        "fmi3UpdateDiscreteStates: {flags:?}"
                    );
                }
            }
            2 => {
                fmi!(fmi3EnterContinuousTimeMode(c));
            }
            3 => {
                let (mut e, mut t) = (7u8, 7u8);
                let pe = if null_array {
                    null_mut()
                } else {
                    &mut e as *mut u8
                };
                if fmi!(fmi3CompletedIntegratorStep(c, self.boolean(), pe, &mut t)) == 0 {
                    assert!(e <= 1 && t <= 1, "fmi3CompletedIntegratorStep: {e} {t}");
                }
            }
            4 => {
                let s = fmi!(fmi3GetEventIndicators(c, out, n));
                finite_if_ok(s, "fmi3GetEventIndicators", &buffer[..n]);
            }
            5 => {
                let s = fmi!(fmi3GetContinuousStateDerivatives(c, out, n));
                finite_if_ok(s, "fmi3GetContinuousStateDerivatives", &buffer[..n]);
            }
            6 => {
                let s = fmi!(fmi3GetContinuousStates(c, out, n));
                finite_if_ok(s, "fmi3GetContinuousStates", &buffer[..n]);
                if fmi!(fmi3GetNominalsOfContinuousStates(c, out, n)) == 0 && !null_array {
                    assert!(buffer[..n].iter().all(|&v| v > 0.0), "nominals {buffer:?}");
                }
            }
            7 => {
                let mut count = usize::MAX;
                let p = if null_array {
                    null_mut()
                } else {
                    &mut count as *mut usize
                };
                if fmi!(fmi3GetNumberOfContinuousStates(c, p)) == 0 {
                    assert_eq!(count, self.fmu.states, "fmi3GetNumberOfContinuousStates");
                }
                let mut count = usize::MAX;
                if fmi!(fmi3GetNumberOfEventIndicators(c, &mut count)) == 0 {
                    assert_eq!(count, self.fmu.indicators, "fmi3GetNumberOfEventIndicators");
                }
            }
            _ => {
                if self.u.chance(50) {
                    fmi!(fmi3SetTime(c, self.u.real()));
                } else {
                    fmi!(fmi3GetContinuousStates(c, buffer.as_mut_ptr(), n));
                    for x in buffer.iter_mut() {
                        if x.is_nan() || self.u.chance(30) {
                            *x = self.u.real();
                        }
                    }
                    let p = if null_array { null() } else { buffer.as_ptr() };
                    fmi!(fmi3SetContinuousStates(c, p, n));
                }
            }
        }
    }

    /// A valid start: initialization with a few start values, and some steps.
    fn good_run(&mut self) {
        let (i, c) = self.instance();
        if c.is_null() {
            return;
        }
        self.enter_initialization_mode(i, c, true);
        for _ in 0..self.u.below(3) {
            self.set_values();
        }
        fmi!(fmi3ExitInitializationMode(c));
        for _ in 0..self.u.below(20) {
            self.set_values();
            self.do_step(i, c);
            self.get_values();
        }
    }

    /// A valid Model Exchange run: initialization, the first event, then explicit Euler
    /// steps through the Model Exchange functions, directional derivatives and events along
    /// the way (on a Co-Simulation instance every Model Exchange call is refused).
    fn good_model_exchange_run(&mut self) {
        let (i, c) = self.instance();
        if c.is_null() {
            return;
        }
        self.enter_initialization_mode(i, c, true);
        self.set_values();
        fmi!(fmi3ExitInitializationMode(c));
        let (n, ni) = (self.fmu.states, self.fmu.indicators);
        let (mut x, mut dx, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; ni.max(1)]);
        let mut t = self.slots[i].as_ref().map_or(0.0, |s| s.t);
        let h = 1e-3 * (1 + self.u.below(20)) as f64;
        let mut flags = [0u8; 5];
        let mut next = 0.0;
        let [a, b, c2, d, e] = flags.each_mut().map(|f| f as *mut u8);
        fmi!(fmi3UpdateDiscreteStates(c, a, b, c2, d, e, &mut next));
        fmi!(fmi3EnterContinuousTimeMode(c));
        for _ in 0..self.u.below(30) {
            let s = fmi!(fmi3GetContinuousStates(c, x.as_mut_ptr(), n));
            if s == 0 {
                assert!(
                    x.iter().all(|v| v.is_finite()),
                    "fmi3GetContinuousStates: {x:?}"
                );
            }
            if fmi!(fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), n)) == 0 {
                assert!(
                    dx.iter().all(|v| v.is_finite()),
                    "fmi3GetContinuousStateDerivatives: {dx:?}"
                );
            }
            for (xi, di) in x.iter_mut().zip(&dx) {
                *xi += h * di;
            }
            t += h;
            fmi!(fmi3SetTime(c, t));
            fmi!(fmi3SetContinuousStates(c, x.as_ptr(), n));
            if fmi!(fmi3GetEventIndicators(c, z.as_mut_ptr(), ni)) == 0 {
                assert!(
                    z[..ni].iter().all(|v| v.is_finite()),
                    "fmi3GetEventIndicators: {z:?}"
                );
            }
            let (mut enter, mut terminate) = (0u8, 0u8);
            fmi!(fmi3CompletedIntegratorStep(
                c,
                1,
                &mut enter,
                &mut terminate
            ));
            if self.u.chance(20) {
                self.directional_derivative();
            }
            if self.u.chance(20) {
                self.get_values();
            }
            if self.u.chance(10) {
                fmi!(fmi3EnterEventMode(c));
                let [a, b, c2, d, e] = flags.each_mut().map(|f| f as *mut u8);
                fmi!(fmi3UpdateDiscreteStates(c, a, b, c2, d, e, &mut next));
                if flags[1] == 1 {
                    break;
                }
                fmi!(fmi3EnterContinuousTimeMode(c));
            }
        }
    }

    fn op(&mut self) {
        match self.u.byte() % 48 {
            0 | 1 => self.instantiate(),
            2 => {
                let i = self.u.slot();
                self.free(i);
            }
            3 => self.set_debug_logging(),
            4 => {
                let (i, c) = self.instance();
                let good = self.u.chance(60);
                self.enter_initialization_mode(i, c, good);
            }
            5 => {
                let (_, c) = self.instance();
                fmi!(fmi3ExitInitializationMode(c));
            }
            6 => {
                let (_, c) = self.instance();
                fmi!(fmi3Terminate(c));
            }
            7 => {
                let (i, c) = self.instance();
                if fmi!(fmi3Reset(c)) == 0
                    && let Some(inst) = &mut self.slots[i]
                {
                    inst.t = 0.0;
                }
            }
            8..=13 => self.get_values(),
            14..=19 => self.set_values(),
            20 => self.get_fmu_state(),
            21 => {
                let (_, c) = self.instance();
                let s = self.states.pick(&mut self.u);
                fmi!(fmi3SetFMUState(c, s));
            }
            22 => self.free_fmu_state(),
            23 | 24 => self.serialize(),
            25 | 26 => self.deserialize(),
            27 => self.directional_derivative(),
            28..=31 => {
                let (i, c) = self.instance();
                self.do_step(i, c);
            }
            k @ 32..=40 => self.model_exchange(k - 32),
            41 => self.good_model_exchange_run(),
            42 => self.unsupported(),
            43 => {
                STATS.call(1);
                // SAFETY: no arguments; a static string.
                let v = unsafe { abi::fmi3GetVersion() };
                assert!(!v.is_null());
                // SAFETY: non-NULL static string.
                assert_eq!(unsafe { CStr::from_ptr(v) }, c"3.0");
            }
            _ => self.good_run(),
        }
    }
}

impl<'a> Ops<'a> for Driver<'a> {
    fn choices(&mut self) -> &mut Choices<'a> {
        &mut self.u
    }
    fn instantiate(&mut self) {
        Driver::instantiate(self);
    }
    fn op(&mut self) {
        Driver::op(self);
    }
    fn free(&mut self, i: usize) {
        Driver::free(self, i);
    }
}

/// Runs one fuzz input; `model_exchange`: the FMU accepts Model Exchange instances.
pub fn run(data: &[u8], model_exchange: bool) {
    let fmu = fmu();
    assert_eq!(
        fmu.model_exchange, model_exchange,
        "the target's Model Exchange flag and the modelDescription disagree"
    );
    STATS.inputs.fetch_add(1, Ordering::Relaxed);
    let mut d = Driver {
        u: Choices::new(data),
        fmu,
        me: model_exchange,
        slots: [const { None }; SLOTS],
        states: States::default(),
        blobs: Blobs::default(),
    };
    drive(&mut d);
}
