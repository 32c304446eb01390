//! The driver shared by the fuzz targets: a fuzz input decodes into a sequence of calls of
//! any of the 34 common and Co-Simulation fmi2 functions (and the ten Model Exchange ones
//! of an FMU that has them, with ME instances), in any order, on up to
//! [`SLOTS`] instances at once, with random arguments (unknown value references, NaN, Inf,
//! huge values, invalid UTF-8, NULL arrays, random FMU-state bytes, ...). Every instance is
//! freed at the end of the input.
//!
//! The functions are declared here and resolved at link time by the one FMU rlib the
//! target links (all FMUs export the same symbols), so the FMU code is instrumented.
//!
//! Invariants checked (a violation panics, which libFuzzer reports as a crash):
//! - every returned status is one of fmi2OK..fmi2Fatal (never an undeclared value, never
//!   fmi2Pending: doStep is synchronous);
//! - every logger call has our environment, a NUL-terminated instance name, a known
//!   category, a valid status, the fixed format `"%s"` and a valid UTF-8 message; error
//!   messages name the fmi2 function;
//! - the platform and version strings; a saved state is non-NULL; a state serialized with
//!   its announced size deserializes again and serializes to the same bytes.
//!
//! The driver itself never passes a length larger than a buffer it owns, nor a freed
//! component (FMI forbids both and an FMU cannot detect them); stale or foreign FMU-state
//! pointers are passed, since the FMU only dereferences states it has registered.
//!
//! At exit it prints the number of fmi2 calls made (`twr-fuzz: ... fmi2 calls`).
//!
//! A target is one line, `twr_fuzz::fuzz_fmu!(<lib name>);`, generated with the crate's
//! manifest from the FMU registry. The FMI 3.0 driver is [`fmi3`] (targets
//! `twr_fuzz::fuzz_fmu3!(<lib name>);`, generated beside these); both draw their choices, values, FMU
//! states and statistics from [`choose`].
#![feature(c_variadic)]
#![allow(clippy::missing_safety_doc)]

pub mod choose;
pub mod fmi3;

pub use choose::SLOTS;
use choose::{Blobs, Choices, Ops, States, Stats, drive};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::OnceLock;
use std::sync::atomic::Ordering;
use twr_fmi2::types::*;

/// A fuzz target for the FMU crate `$fmu` (its lib name): links it and runs [`run`].
/// `fuzz_fmu!(crate, model_exchange)` also declares the ten Model Exchange functions
/// (only a Model Exchange FMU exports them) and hands them to the driver.
#[macro_export]
macro_rules! fuzz_fmu {
    ($fmu:ident) => {
        // Links the FMU: its #[no_mangle] fmi2* symbols are the ones the driver declares.
        use $fmu as _;

        ::libfuzzer_sys::fuzz_target!(|data: &[u8]| $crate::run(data));
    };
    ($fmu:ident, model_exchange) => {
        use $fmu as _;

        mod model_exchange {
            use ::twr_fmi2::types::*;
            unsafe extern "C" {
                pub fn fmi2EnterEventMode(c: Fmi2Component) -> Fmi2StatusRaw;
                pub fn fmi2NewDiscreteStates(
                    c: Fmi2Component,
                    i: *mut Fmi2EventInfo,
                ) -> Fmi2StatusRaw;
                pub fn fmi2EnterContinuousTimeMode(c: Fmi2Component) -> Fmi2StatusRaw;
                pub fn fmi2CompletedIntegratorStep(
                    c: Fmi2Component,
                    no_prior: Fmi2Boolean,
                    enter: *mut Fmi2Boolean,
                    terminate: *mut Fmi2Boolean,
                ) -> Fmi2StatusRaw;
                pub fn fmi2SetTime(c: Fmi2Component, t: Fmi2Real) -> Fmi2StatusRaw;
                pub fn fmi2SetContinuousStates(
                    c: Fmi2Component,
                    x: *const Fmi2Real,
                    n: usize,
                ) -> Fmi2StatusRaw;
                pub fn fmi2GetDerivatives(
                    c: Fmi2Component,
                    x: *mut Fmi2Real,
                    n: usize,
                ) -> Fmi2StatusRaw;
                pub fn fmi2GetEventIndicators(
                    c: Fmi2Component,
                    x: *mut Fmi2Real,
                    n: usize,
                ) -> Fmi2StatusRaw;
                pub fn fmi2GetContinuousStates(
                    c: Fmi2Component,
                    x: *mut Fmi2Real,
                    n: usize,
                ) -> Fmi2StatusRaw;
                pub fn fmi2GetNominalsOfContinuousStates(
                    c: Fmi2Component,
                    x: *mut Fmi2Real,
                    n: usize,
                ) -> Fmi2StatusRaw;
            }
            pub static FUNCTIONS: $crate::MeFunctions = $crate::MeFunctions {
                enter_event_mode: fmi2EnterEventMode,
                new_discrete_states: fmi2NewDiscreteStates,
                enter_continuous_time_mode: fmi2EnterContinuousTimeMode,
                completed_integrator_step: fmi2CompletedIntegratorStep,
                set_time: fmi2SetTime,
                set_continuous_states: fmi2SetContinuousStates,
                get_derivatives: fmi2GetDerivatives,
                get_event_indicators: fmi2GetEventIndicators,
                get_continuous_states: fmi2GetContinuousStates,
                get_nominals: fmi2GetNominalsOfContinuousStates,
            };
        }

        ::libfuzzer_sys::fuzz_target!(|data: &[u8]| $crate::run_with(
            data,
            Some(&model_exchange::FUNCTIONS)
        ));
    };
}

type Vector = unsafe extern "C" fn(Fmi2Component, *mut Fmi2Real, usize) -> Fmi2StatusRaw;

/// The Model Exchange functions of the linked FMU, for a target that has them.
pub struct MeFunctions {
    /// fmi2EnterEventMode.
    pub enter_event_mode: unsafe extern "C" fn(Fmi2Component) -> Fmi2StatusRaw,
    /// fmi2NewDiscreteStates.
    pub new_discrete_states:
        unsafe extern "C" fn(Fmi2Component, *mut Fmi2EventInfo) -> Fmi2StatusRaw,
    /// fmi2EnterContinuousTimeMode.
    pub enter_continuous_time_mode: unsafe extern "C" fn(Fmi2Component) -> Fmi2StatusRaw,
    /// fmi2CompletedIntegratorStep.
    pub completed_integrator_step: unsafe extern "C" fn(
        Fmi2Component,
        Fmi2Boolean,
        *mut Fmi2Boolean,
        *mut Fmi2Boolean,
    ) -> Fmi2StatusRaw,
    /// fmi2SetTime.
    pub set_time: unsafe extern "C" fn(Fmi2Component, Fmi2Real) -> Fmi2StatusRaw,
    /// fmi2SetContinuousStates.
    pub set_continuous_states:
        unsafe extern "C" fn(Fmi2Component, *const Fmi2Real, usize) -> Fmi2StatusRaw,
    /// fmi2GetDerivatives.
    pub get_derivatives: Vector,
    /// fmi2GetEventIndicators.
    pub get_event_indicators: Vector,
    /// fmi2GetContinuousStates.
    pub get_continuous_states: Vector,
    /// fmi2GetNominalsOfContinuousStates.
    pub get_nominals: Vector,
}

/// The functions of the linked FMU (declared with raw int statuses: an FMU might return
/// any value, and the driver checks it).
mod abi {
    use twr_fmi2::types::*;
    unsafe extern "C" {
        pub fn twrModelDescription() -> Fmi2String;
        pub fn fmi2GetTypesPlatform() -> Fmi2String;
        pub fn fmi2GetVersion() -> Fmi2String;
        pub fn fmi2SetDebugLogging(
            c: Fmi2Component,
            on: Fmi2Boolean,
            n: usize,
            categories: *const Fmi2String,
        ) -> Fmi2StatusRaw;
        pub fn fmi2Instantiate(
            name: Fmi2String,
            ty: Fmi2TypeRaw,
            guid: Fmi2String,
            resources: Fmi2String,
            functions: *const Fmi2CallbackFunctions,
            visible: Fmi2Boolean,
            logging_on: Fmi2Boolean,
        ) -> Fmi2Component;
        pub fn fmi2FreeInstance(c: Fmi2Component);
        pub fn fmi2SetupExperiment(
            c: Fmi2Component,
            tol_defined: Fmi2Boolean,
            tol: Fmi2Real,
            start: Fmi2Real,
            stop_defined: Fmi2Boolean,
            stop: Fmi2Real,
        ) -> Fmi2StatusRaw;
        pub fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2StatusRaw;
        pub fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2StatusRaw;
        pub fn fmi2Terminate(c: Fmi2Component) -> Fmi2StatusRaw;
        pub fn fmi2Reset(c: Fmi2Component) -> Fmi2StatusRaw;
        pub fn fmi2GetReal(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *mut Fmi2Real,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetInteger(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *mut Fmi2Integer,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetBoolean(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *mut Fmi2Boolean,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetString(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *mut Fmi2String,
        ) -> Fmi2StatusRaw;
        pub fn fmi2SetReal(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *const Fmi2Real,
        ) -> Fmi2StatusRaw;
        pub fn fmi2SetInteger(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *const Fmi2Integer,
        ) -> Fmi2StatusRaw;
        pub fn fmi2SetBoolean(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *const Fmi2Boolean,
        ) -> Fmi2StatusRaw;
        pub fn fmi2SetString(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            v: *const Fmi2String,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetFMUstate(c: Fmi2Component, s: *mut Fmi2FmuState) -> Fmi2StatusRaw;
        pub fn fmi2SetFMUstate(c: Fmi2Component, s: Fmi2FmuState) -> Fmi2StatusRaw;
        pub fn fmi2FreeFMUstate(c: Fmi2Component, s: *mut Fmi2FmuState) -> Fmi2StatusRaw;
        pub fn fmi2SerializedFMUstateSize(
            c: Fmi2Component,
            s: Fmi2FmuState,
            size: *mut usize,
        ) -> Fmi2StatusRaw;
        pub fn fmi2SerializeFMUstate(
            c: Fmi2Component,
            s: Fmi2FmuState,
            bytes: *mut Fmi2Byte,
            size: usize,
        ) -> Fmi2StatusRaw;
        pub fn fmi2DeSerializeFMUstate(
            c: Fmi2Component,
            bytes: *const Fmi2Byte,
            size: usize,
            s: *mut Fmi2FmuState,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetDirectionalDerivative(
            c: Fmi2Component,
            unknown: *const Fmi2ValueReference,
            n_unknown: usize,
            known: *const Fmi2ValueReference,
            n_known: usize,
            dv_known: *const Fmi2Real,
            dv_unknown: *mut Fmi2Real,
        ) -> Fmi2StatusRaw;
        pub fn fmi2SetRealInputDerivatives(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            order: *const Fmi2Integer,
            v: *const Fmi2Real,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetRealOutputDerivatives(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            order: *const Fmi2Integer,
            v: *mut Fmi2Real,
        ) -> Fmi2StatusRaw;
        pub fn fmi2DoStep(
            c: Fmi2Component,
            t: Fmi2Real,
            h: Fmi2Real,
            no_prior: Fmi2Boolean,
        ) -> Fmi2StatusRaw;
        pub fn fmi2CancelStep(c: Fmi2Component) -> Fmi2StatusRaw;
        pub fn fmi2GetStatus(
            c: Fmi2Component,
            kind: Fmi2StatusKindRaw,
            v: *mut Fmi2StatusRaw,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetRealStatus(
            c: Fmi2Component,
            kind: Fmi2StatusKindRaw,
            v: *mut Fmi2Real,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetIntegerStatus(
            c: Fmi2Component,
            kind: Fmi2StatusKindRaw,
            v: *mut Fmi2Integer,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetBooleanStatus(
            c: Fmi2Component,
            kind: Fmi2StatusKindRaw,
            v: *mut Fmi2Boolean,
        ) -> Fmi2StatusRaw;
        pub fn fmi2GetStringStatus(
            c: Fmi2Component,
            kind: Fmi2StatusKindRaw,
            v: *mut Fmi2String,
        ) -> Fmi2StatusRaw;
    }
}

static STATS: Stats = Stats::new();

/// fmi2 calls made so far in this process.
pub fn calls() -> u64 {
    STATS.calls.load(Ordering::Relaxed)
}

extern "C" fn print_counts() {
    STATS.print("fmi2");
}

unsafe extern "C" {
    fn atexit(f: extern "C" fn()) -> c_int;
}

/// What the driver knows of the FMU: its guid and its value references by type.
struct Fmu {
    guid: CString,
    /// numberOfEventIndicators, and the number of state derivatives.
    indicators: usize,
    states: usize,
    real: Vec<u32>,
    integer: Vec<u32>,
    boolean: Vec<u32>,
    string: Vec<u32>,
    /// The largest value reference, for "just unknown" references.
    max_vr: u32,
}

fn attr<'a>(text: &'a str, name: &str) -> Option<&'a str> {
    let start = text.find(&format!("{name}=\""))? + name.len() + 2;
    let len = text[start..].find('"')?;
    Some(&text[start..start + len])
}

fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        // SAFETY: returns a static NUL-terminated string or NULL.
        let xml = unsafe { abi::twrModelDescription() };
        assert!(!xml.is_null(), "twrModelDescription returned NULL");
        // SAFETY: non-NULL static string.
        let xml = unsafe { CStr::from_ptr(xml) }.to_str().expect("UTF-8 XML");
        let guid = attr(xml, "guid").expect("guid in modelDescription");
        let mut fmu = Fmu {
            guid: CString::new(guid).unwrap(),
            indicators: attr(xml, "numberOfEventIndicators")
                .and_then(|n| n.parse().ok())
                .unwrap_or(0),
            states: xml.matches(" derivative=\"").count(),
            real: Vec::new(),
            integer: Vec::new(),
            boolean: Vec::new(),
            string: Vec::new(),
            max_vr: 0,
        };
        for var in xml.split("<ScalarVariable").skip(1) {
            let vr: u32 = attr(var, "valueReference")
                .and_then(|v| v.parse().ok())
                .expect("valueReference");
            fmu.max_vr = fmu.max_vr.max(vr);
            let kind = ["<Real", "<Integer", "<Enumeration", "<Boolean", "<String"]
                .iter()
                .filter_map(|k| var.find(k).map(|i| (i, *k)))
                .min()
                .map(|(_, k)| k);
            match kind {
                Some("<Real") => fmu.real.push(vr),
                Some("<Integer" | "<Enumeration") => fmu.integer.push(vr),
                Some("<Boolean") => fmu.boolean.push(vr),
                Some("<String") => fmu.string.push(vr),
                _ => panic!("variable {vr} without a type"),
            }
        }
        assert!(!fmu.real.is_empty());
        // SAFETY: registers a plain function.
        unsafe { atexit(print_counts) };
        fmu
    })
}

/// The component environment of one instance: the logger checks it is ours.
#[repr(C)]
struct Env {
    magic: u64,
}
const ENV_MAGIC: u64 = 0x7477_725f_6675_7a7a;

const CATEGORIES: [&str; 4] = [
    "logEvents",
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
];

/// The importer's logger: checks every argument of every message.
unsafe extern "C" fn logger(
    env: Fmi2ComponentEnvironment,
    instance_name: Fmi2String,
    status: c_int,
    category: Fmi2String,
    message: Fmi2String,
    mut args: ...
) {
    STATS.log_messages.fetch_add(1, Ordering::Relaxed);
    assert!(!env.is_null(), "logger: NULL component environment");
    // SAFETY: the FMU must pass back the environment we gave it (checked by the magic).
    assert_eq!(
        unsafe { (*(env as *const Env)).magic },
        ENV_MAGIC,
        "logger: foreign environment"
    );
    assert!(!instance_name.is_null(), "logger: NULL instance name");
    // SAFETY: non-NULL; must be NUL-terminated (ASan checks the read).
    let _ = unsafe { CStr::from_ptr(instance_name) };
    assert!(
        (0..=4).contains(&status),
        "logger: status {status} is not a valid fmi2Status"
    );
    assert!(!category.is_null(), "logger: NULL category");
    // SAFETY: non-NULL, NUL-terminated.
    let category = unsafe { CStr::from_ptr(category) };
    let category = category.to_str().expect("logger: category is not UTF-8");
    assert!(
        CATEGORIES.contains(&category),
        "logger: unknown category {category}"
    );
    assert!(!message.is_null(), "logger: NULL format");
    // SAFETY: non-NULL, NUL-terminated.
    let format = unsafe { CStr::from_ptr(message) };
    assert_eq!(
        format.to_bytes(),
        b"%s",
        "logger: the format must be the fixed \"%s\""
    );
    // SAFETY: the format "%s" announces one C string argument.
    let text = unsafe { args.arg::<*const c_char>() };
    assert!(!text.is_null(), "logger: NULL message argument");
    // SAFETY: non-NULL, NUL-terminated.
    let text = unsafe { CStr::from_ptr(text) };
    let text = match text.to_str() {
        Ok(t) => t,
        Err(e) => panic!("logger: message is not UTF-8 ({e}): {text:?}"),
    };
    if std::env::var_os("TWR_FUZZ_ECHO").is_some() {
        eprintln!("[{status} {category}] {text}");
    }
    if status == Fmi2Status::Error as c_int {
        assert!(
            text.starts_with("fmi2"),
            "logger: an error message must name the function: {text}"
        );
    }
}

/// Counts and checks a returned status.
fn check(function: &str, raw: Fmi2StatusRaw) -> Fmi2StatusRaw {
    match Fmi2Status::from_raw(raw) {
        Some(Fmi2Status::Pending) => panic!("{function} returned fmi2Pending"),
        Some(s) => {
            STATS.statuses[s as usize].fetch_add(1, Ordering::Relaxed);
            raw
        }
        None => panic!("{function} returned {raw}, not an fmi2Status"),
    }
}

/// Calls an fmi2 function: counts it and checks the status it returns.
macro_rules! fmi {
    ($f:ident($($arg:expr),* $(,)?)) => {{
        STATS.call(1);
        // SAFETY: every pointer argument is NULL or valid for the length passed with it.
        let raw = unsafe { abi::$f($($arg),*) };
        check(stringify!($f), raw)
    }};
}

/// One live instance and what the driver keeps for it.
struct Instance {
    c: Fmi2Component,
    /// Read by the logger until the instance is freed.
    _env: Box<Env>,
    /// The time the next doStep should start at (best guess).
    t: f64,
}

struct Driver<'a> {
    u: Choices<'a>,
    fmu: &'static Fmu,
    me: Option<&'static MeFunctions>,
    slots: [Option<Instance>; SLOTS],
    states: States,
    blobs: Blobs,
}

impl<'a> Driver<'a> {
    fn boolean(&mut self) -> Fmi2Boolean {
        match self.u.byte() % 8 {
            0..=3 => FMI2_FALSE,
            4..=6 => FMI2_TRUE,
            _ => self.u.any(),
        }
    }

    fn vr_of(&mut self, known: &[u32]) -> u32 {
        match self.u.byte() % 16 {
            0 => self.fmu.max_vr + 1 + self.u.below(4) as u32,
            1 => u32::MAX - self.u.below(2) as u32,
            2 => self.u.any(),
            3 => self.u.below(self.fmu.max_vr as usize + 1) as u32,
            _ if known.is_empty() => self.u.below(self.fmu.max_vr as usize + 1) as u32,
            _ => known[self.u.below(known.len())],
        }
    }

    /// A value-reference array (exactly `n` long) or None for NULL.
    fn vrs(&mut self, known: &[u32], n: usize) -> Option<Box<[u32]>> {
        if self.u.chance(4) {
            return None;
        }
        Some((0..n).map(|_| self.vr_of(known)).collect())
    }

    /// The component of a slot: NULL now and then, or when the slot is empty.
    fn component(&mut self) -> (usize, Fmi2Component) {
        let i = self.u.slot();
        let null = self.u.chance(2);
        let c = match &self.slots[i] {
            Some(inst) if !null => inst.c,
            _ => std::ptr::null_mut(),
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
        let ty = match self.u.byte() % 10 {
            0 => self.u.int32(),
            1..=4 if self.me.is_some() => 0,
            _ => 1,
        };
        let guid = match self.u.byte() % 16 {
            0 => None,
            1 => Some(self.u.string()),
            2 => {
                let mut g = self.fmu.guid.as_bytes().to_vec();
                let k = self.u.below(g.len());
                g[k] = g[k].wrapping_add(1).max(1);
                Some(CString::new(g).unwrap())
            }
            _ => Some(self.fmu.guid.clone()),
        };
        let resources = match self.u.byte() % 4 {
            0 => None,
            1 => Some(self.u.string()),
            _ => Some(c"file:///tmp/resources".to_owned()),
        };
        let env = Box::new(Env { magic: ENV_MAGIC });
        let mut callbacks = Fmi2CallbackFunctions {
            logger: Some(logger),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*env as *const Env as *mut c_void,
        };
        let which = self.u.byte() % 32;
        if which == 0 {
            callbacks.logger = None;
        }
        let ptr = |s: &Option<CString>| s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr());
        let functions: *const Fmi2CallbackFunctions = if which == 1 {
            std::ptr::null()
        } else {
            &callbacks
        };
        let visible = self.boolean();
        let logging_on = self.boolean();
        STATS.call(1);
        // SAFETY: NULL or valid strings and callbacks; the environment outlives the instance.
        let c = unsafe {
            abi::fmi2Instantiate(
                ptr(&name),
                ty,
                ptr(&guid),
                ptr(&resources),
                functions,
                visible,
                logging_on,
            )
        };
        let valid = name.as_ref().is_some_and(|n| !n.is_empty())
            && (ty == 1 || (ty == 0 && self.me.is_some()))
            && guid.as_ref() == Some(&self.fmu.guid)
            && which > 1;
        assert_eq!(
            !c.is_null(),
            valid,
            "fmi2Instantiate: a component iff the arguments are valid"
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
            // SAFETY: a live component, freed once.
            unsafe { abi::fmi2FreeInstance(inst.c) };
        }
    }

    fn setup(&mut self, i: usize, c: Fmi2Component, good: bool) {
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
        let s = fmi!(fmi2SetupExperiment(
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

    fn do_step(&mut self, i: usize, c: Fmi2Component) {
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
        let s = fmi!(fmi2DoStep(c, t, h, self.boolean()));
        if s == 0
            && let Some(inst) = &mut self.slots[i]
        {
            inst.t = t + h;
        }
    }

    fn get_values(&mut self, kind: u8) {
        let (_, c) = self.component();
        let n = self.u.count();
        let fmu = self.fmu;
        let known: &[u32] = match kind {
            0 => &fmu.real,
            1 => &fmu.integer,
            2 => &fmu.boolean,
            _ => &fmu.string,
        };
        let vrs = self.vrs(known, n);
        let vr_ptr = vrs.as_ref().map_or(std::ptr::null(), |v| v.as_ptr());
        let null_out = self.u.chance(4);
        match kind {
            0 => {
                let mut out = vec![0.0f64; n].into_boxed_slice();
                let p = if null_out {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                fmi!(fmi2GetReal(c, vr_ptr, n, p));
            }
            1 => {
                let mut out = vec![0i32; n].into_boxed_slice();
                let p = if null_out {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                fmi!(fmi2GetInteger(c, vr_ptr, n, p));
            }
            2 => {
                let mut out = vec![0i32; n].into_boxed_slice();
                let p = if null_out {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let s = fmi!(fmi2GetBoolean(c, vr_ptr, n, p));
                if s == 0 && !null_out {
                    assert!(
                        out.iter().all(|&b| b == FMI2_FALSE || b == FMI2_TRUE),
                        "fmi2GetBoolean: a value is neither fmi2False nor fmi2True"
                    );
                }
            }
            _ => {
                let mut out = vec![std::ptr::null::<c_char>(); n].into_boxed_slice();
                let p = if null_out {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let s = fmi!(fmi2GetString(c, vr_ptr, n, p));
                if s == 0 && !null_out {
                    for &p in out.iter() {
                        assert!(!p.is_null(), "fmi2GetString: NULL string");
                        // SAFETY: the FMU returned it; valid until the next call (ASan checks).
                        let _ = unsafe { CStr::from_ptr(p) }.to_bytes().len();
                    }
                }
            }
        }
    }

    fn set_values(&mut self, kind: u8) {
        let (_, c) = self.component();
        let n = self.u.count();
        let fmu = self.fmu;
        let known: &[u32] = match kind {
            0 => &fmu.real,
            1 => &fmu.integer,
            2 => &fmu.boolean,
            _ => &fmu.string,
        };
        let vrs = self.vrs(known, n);
        let vr_ptr = vrs.as_ref().map_or(std::ptr::null(), |v| v.as_ptr());
        let null_in = self.u.chance(4);
        match kind {
            0 => {
                let v: Box<[f64]> = (0..n).map(|_| self.u.real()).collect();
                let p = if null_in {
                    std::ptr::null()
                } else {
                    v.as_ptr()
                };
                fmi!(fmi2SetReal(c, vr_ptr, n, p));
            }
            1 => {
                let v: Box<[i32]> = (0..n).map(|_| self.u.int32()).collect();
                let p = if null_in {
                    std::ptr::null()
                } else {
                    v.as_ptr()
                };
                fmi!(fmi2SetInteger(c, vr_ptr, n, p));
            }
            2 => {
                let v: Box<[i32]> = (0..n).map(|_| self.boolean()).collect();
                let p = if null_in {
                    std::ptr::null()
                } else {
                    v.as_ptr()
                };
                fmi!(fmi2SetBoolean(c, vr_ptr, n, p));
            }
            _ => {
                let strings: Vec<Option<CString>> = (0..n)
                    .map(|_| (!self.u.chance(5)).then(|| self.u.string()))
                    .collect();
                let v: Box<[Fmi2String]> = strings
                    .iter()
                    .map(|s| s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr()))
                    .collect();
                let p = if null_in {
                    std::ptr::null()
                } else {
                    v.as_ptr()
                };
                fmi!(fmi2SetString(c, vr_ptr, n, p));
            }
        }
    }

    fn set_debug_logging(&mut self) {
        let (_, c) = self.component();
        let n = self.u.below(6);
        let names: Vec<CString> = (0..n)
            .map(|_| {
                if self.u.chance(70) {
                    CString::new(CATEGORIES[self.u.below(4)]).unwrap()
                } else {
                    self.u.string()
                }
            })
            .collect();
        let mut ptrs: Box<[Fmi2String]> = names.iter().map(|s| s.as_ptr()).collect();
        if n > 0 && self.u.chance(5) {
            ptrs[self.u.below(n)] = std::ptr::null();
        }
        let p = if self.u.chance(5) {
            std::ptr::null()
        } else {
            ptrs.as_ptr()
        };
        fmi!(fmi2SetDebugLogging(c, self.boolean(), n, p));
    }

    fn get_fmu_state(&mut self) {
        let (_, c) = self.component();
        let mut slot: Fmi2FmuState = if self.u.chance(30) {
            self.states.pick(&mut self.u)
        } else {
            std::ptr::null_mut()
        };
        let p = if self.u.chance(3) {
            std::ptr::null_mut()
        } else {
            &mut slot as *mut Fmi2FmuState
        };
        let s = fmi!(fmi2GetFMUstate(c, p));
        if s == 0 {
            assert!(!slot.is_null(), "fmi2GetFMUstate: OK but no state");
            self.states.remember(slot);
        }
    }

    fn free_fmu_state(&mut self) {
        let (_, c) = self.component();
        let mut slot = self.states.pick(&mut self.u);
        let p = if self.u.chance(5) {
            std::ptr::null_mut()
        } else {
            &mut slot as *mut Fmi2FmuState
        };
        let s = fmi!(fmi2FreeFMUstate(c, p));
        if s == 0 && !p.is_null() {
            assert!(
                slot.is_null(),
                "fmi2FreeFMUstate: OK but the state is not NULL"
            );
        }
    }

    /// Serializes a state into a buffer of the announced, a smaller or a larger size.
    fn serialize(&mut self) {
        let (_, c) = self.component();
        let state = self.states.pick(&mut self.u);
        let mut size = 0usize;
        let size_ptr = if self.u.chance(4) {
            std::ptr::null_mut()
        } else {
            &mut size as *mut usize
        };
        let s = fmi!(fmi2SerializedFMUstateSize(c, state, size_ptr));
        if s == 0 {
            assert!(size > 0, "fmi2SerializedFMUstateSize: OK with size 0");
        }
        let announced = if s == 0 { size } else { self.u.below(300) };
        let len = match self.u.byte() % 8 {
            0 => announced.saturating_sub(1 + self.u.below(16)),
            1 => announced + self.u.below(16),
            2 => self.u.below(64),
            _ => announced,
        };
        let mut buf = vec![0u8; len].into_boxed_slice();
        let pass = if len > 0 { self.u.below(len + 1) } else { 0 };
        let pass = if self.u.chance(70) { len } else { pass };
        let p = if self.u.chance(4) {
            std::ptr::null_mut()
        } else {
            buf.as_mut_ptr().cast::<Fmi2Byte>()
        };
        let s2 = fmi!(fmi2SerializeFMUstate(c, state, p, pass));
        if s2 == 0 && !p.is_null() && s == 0 && pass >= size {
            let bytes = buf[..size].to_vec();
            self.roundtrip(c, &bytes);
            self.blobs.remember(bytes);
        }
    }

    /// Bytes serialized with the announced size deserialize, and serialize the same again.
    fn roundtrip(&mut self, c: Fmi2Component, bytes: &[u8]) {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        let s = fmi!(fmi2DeSerializeFMUstate(
            c,
            bytes.as_ptr().cast(),
            bytes.len(),
            &mut state
        ));
        assert_eq!(s, 0, "fmi2DeSerializeFMUstate rejects its own bytes");
        let mut size = 0usize;
        fmi!(fmi2SerializedFMUstateSize(c, state, &mut size));
        assert_eq!(size, bytes.len(), "serialized size changed by a roundtrip");
        let mut again = vec![0u8; size];
        fmi!(fmi2SerializeFMUstate(
            c,
            state,
            again.as_mut_ptr().cast(),
            size
        ));
        assert_eq!(again, bytes, "serialize . deserialize is not the identity");
        if self.u.chance(50) {
            fmi!(fmi2FreeFMUstate(c, &mut state));
        } else {
            self.states.remember(state);
        }
    }

    fn deserialize(&mut self) {
        let (_, c) = self.component();
        let bytes = self.blobs.pick(&mut self.u).into_boxed_slice();
        let pass = if self.u.chance(90) {
            bytes.len()
        } else {
            self.u.below(bytes.len() + 1)
        };
        let p = if self.u.chance(3) {
            std::ptr::null()
        } else {
            bytes.as_ptr().cast::<Fmi2Byte>()
        };
        let mut state: Fmi2FmuState = if self.u.chance(20) {
            self.states.pick(&mut self.u)
        } else {
            std::ptr::null_mut()
        };
        let sp = if self.u.chance(3) {
            std::ptr::null_mut()
        } else {
            &mut state as *mut Fmi2FmuState
        };
        let s = fmi!(fmi2DeSerializeFMUstate(c, p, pass, sp));
        if s == 0 && !sp.is_null() {
            assert!(!state.is_null(), "fmi2DeSerializeFMUstate: OK but no state");
            self.states.remember(state);
            if self.u.chance(50) {
                fmi!(fmi2SetFMUstate(c, state));
            }
        }
    }

    fn status_kind(&mut self) -> Fmi2StatusKindRaw {
        if self.u.chance(90) {
            self.u.below(4) as c_int
        } else {
            self.u.int32()
        }
    }

    fn get_status(&mut self, which: u8) {
        let (i, c) = self.component();
        let kind = self.status_kind();
        let null = self.u.chance(5);
        match which {
            0 => {
                let mut v: Fmi2StatusRaw = -1;
                let p = if null { std::ptr::null_mut() } else { &mut v };
                let s = fmi!(fmi2GetStatus(c, kind, p));
                if s == 0 && !null {
                    check("fmi2GetStatus value", v);
                }
            }
            1 => {
                let mut v = f64::NAN;
                let p = if null { std::ptr::null_mut() } else { &mut v };
                let s = fmi!(fmi2GetRealStatus(c, kind, p));
                // Continue from the last successful time now and then.
                if s == 0
                    && !null
                    && v.is_finite()
                    && self.u.chance(50)
                    && let Some(inst) = &mut self.slots[i]
                {
                    inst.t = v;
                }
            }
            2 => {
                let mut v = 0;
                let p = if null { std::ptr::null_mut() } else { &mut v };
                fmi!(fmi2GetIntegerStatus(c, kind, p));
            }
            3 => {
                let mut v = -1;
                let p = if null { std::ptr::null_mut() } else { &mut v };
                let s = fmi!(fmi2GetBooleanStatus(c, kind, p));
                if s == 0 && !null {
                    assert!(v == FMI2_FALSE || v == FMI2_TRUE);
                }
            }
            _ => {
                let mut v: Fmi2String = std::ptr::null();
                let p = if null { std::ptr::null_mut() } else { &mut v };
                let s = fmi!(fmi2GetStringStatus(c, kind, p));
                if s == 0 && !null {
                    assert!(!v.is_null());
                    // SAFETY: returned by the FMU.
                    let _ = unsafe { CStr::from_ptr(v) };
                }
            }
        }
    }

    fn derivatives(&mut self, which: u8) {
        let (_, c) = self.component();
        let n = self.u.count();
        let vrs = self.vrs(&self.fmu.real, n);
        let vr = vrs.as_ref().map_or(std::ptr::null(), |v| v.as_ptr());
        let mut values = vec![1.0f64; n].into_boxed_slice();
        let order: Box<[i32]> = (0..n).map(|_| self.u.int32()).collect();
        match which {
            0 => {
                let m = self.u.count();
                let known = self.vrs(&self.fmu.real, m);
                let known_ptr = known.as_ref().map_or(std::ptr::null(), |v| v.as_ptr());
                let dv_known = vec![1.0f64; m].into_boxed_slice();
                fmi!(fmi2GetDirectionalDerivative(
                    c,
                    vr,
                    n,
                    known_ptr,
                    m,
                    dv_known.as_ptr(),
                    values.as_mut_ptr()
                ));
            }
            1 => {
                fmi!(fmi2SetRealInputDerivatives(
                    c,
                    vr,
                    n,
                    order.as_ptr(),
                    values.as_ptr()
                ));
            }
            _ => {
                fmi!(fmi2GetRealOutputDerivatives(
                    c,
                    vr,
                    n,
                    order.as_ptr(),
                    values.as_mut_ptr()
                ));
            }
        }
    }

    /// A valid start: setup, initialization with a few start values, and some steps.
    fn good_run(&mut self) {
        let (i, c) = self.component();
        if c.is_null() {
            return;
        }
        self.setup(i, c, true);
        fmi!(fmi2EnterInitializationMode(c));
        for _ in 0..self.u.below(3) {
            self.set_values(0);
        }
        fmi!(fmi2ExitInitializationMode(c));
        for _ in 0..self.u.below(20) {
            self.set_values(0);
            self.do_step(i, c);
            self.get_values(0);
        }
    }

    /// A Model Exchange call with random arguments (lengths: the right one, off by a
    /// little, or 0; NULL arrays now and then; states from the FMU, perturbed or junk).
    fn model_exchange(&mut self, which: u8) {
        let Some(me) = self.me else {
            return self.good_run();
        };
        let (_, c) = self.component();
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
        let null = self.u.chance(3);
        let mut buffer = vec![0.0f64; n.max(1)];
        let out = if null {
            std::ptr::null_mut()
        } else {
            buffer.as_mut_ptr()
        };
        STATS.call(1);
        // SAFETY: NULL or a buffer of at least n values; the component is NULL or live.
        let raw = unsafe {
            match which {
                0 => (me.enter_event_mode)(c),
                1 => {
                    let mut info = Fmi2EventInfo::default();
                    let p = if null {
                        std::ptr::null_mut()
                    } else {
                        &mut info as *mut _
                    };
                    (me.new_discrete_states)(c, p)
                }
                2 => (me.enter_continuous_time_mode)(c),
                3 => {
                    let (mut e, mut t) = (0, 0);
                    let pe = if null {
                        std::ptr::null_mut()
                    } else {
                        &mut e as *mut _
                    };
                    (me.completed_integrator_step)(c, self.boolean(), pe, &mut t)
                }
                4 => (me.get_event_indicators)(c, out, n),
                5 => (me.get_derivatives)(c, out, n),
                6 => {
                    let s = (me.get_continuous_states)(c, out, n);
                    let _ = (me.get_nominals)(c, out, n);
                    STATS.call(1);
                    s
                }
                _ => {
                    if self.u.chance(50) {
                        (me.set_time)(c, self.u.real())
                    } else {
                        let _ = (me.get_continuous_states)(c, buffer.as_mut_ptr(), n);
                        for x in buffer.iter_mut() {
                            if self.u.chance(30) {
                                *x = self.u.real();
                            }
                        }
                        let p = if null {
                            std::ptr::null()
                        } else {
                            buffer.as_ptr()
                        };
                        STATS.call(1);
                        (me.set_continuous_states)(c, p, n)
                    }
                }
            }
        };
        check("Model Exchange function", raw);
    }

    /// A valid Model Exchange run: initialization, the first event, then explicit Euler
    /// steps through the ME functions and directional derivatives along the way.
    fn good_model_exchange_run(&mut self) {
        let Some(me) = self.me else {
            return self.good_run();
        };
        let (i, c) = self.component();
        if c.is_null() {
            return;
        }
        self.setup(i, c, true);
        fmi!(fmi2EnterInitializationMode(c));
        self.set_values(0);
        fmi!(fmi2ExitInitializationMode(c));
        let n = self.fmu.states;
        let mut x = vec![0.0; n];
        let mut dx = vec![0.0; n];
        let mut z = vec![0.0; self.fmu.indicators.max(1)];
        let mut t = self.slots[i].as_ref().map_or(0.0, |s| s.t);
        let mut info = Fmi2EventInfo::default();
        let h = 1e-3 * (1 + self.u.below(20)) as f64;
        // SAFETY: buffers of the announced lengths; a live component.
        unsafe {
            check(
                "fmi2NewDiscreteStates",
                (me.new_discrete_states)(c, &mut info),
            );
            check(
                "fmi2EnterContinuousTimeMode",
                (me.enter_continuous_time_mode)(c),
            );
            for _ in 0..self.u.below(30) {
                check(
                    "fmi2GetContinuousStates",
                    (me.get_continuous_states)(c, x.as_mut_ptr(), n),
                );
                check(
                    "fmi2GetDerivatives",
                    (me.get_derivatives)(c, dx.as_mut_ptr(), n),
                );
                for (xi, di) in x.iter_mut().zip(&dx) {
                    *xi += h * di;
                }
                t += h;
                check("fmi2SetTime", (me.set_time)(c, t));
                check(
                    "fmi2SetContinuousStates",
                    (me.set_continuous_states)(c, x.as_ptr(), n),
                );
                check(
                    "fmi2GetEventIndicators",
                    (me.get_event_indicators)(c, z.as_mut_ptr(), self.fmu.indicators),
                );
                let (mut e, mut term) = (0, 0);
                check(
                    "fmi2CompletedIntegratorStep",
                    (me.completed_integrator_step)(c, 1, &mut e, &mut term),
                );
                STATS.call(6);
                if self.u.chance(20) {
                    self.derivatives(0);
                }
                if self.u.chance(10) {
                    check("fmi2EnterEventMode", (me.enter_event_mode)(c));
                    check(
                        "fmi2NewDiscreteStates",
                        (me.new_discrete_states)(c, &mut info),
                    );
                    if info.terminate_simulation != 0 {
                        break;
                    }
                    check(
                        "fmi2EnterContinuousTimeMode",
                        (me.enter_continuous_time_mode)(c),
                    );
                    STATS.call(3);
                }
            }
        }
    }

    fn op(&mut self) {
        match self.u.byte() % 50 {
            k @ 40..=47 => self.model_exchange(k - 40),
            48 => self.good_model_exchange_run(),
            0 | 1 => self.instantiate(),
            2 => {
                let i = self.u.slot();
                self.free(i);
            }
            3 => self.set_debug_logging(),
            4 => {
                let (i, c) = self.component();
                let good = self.u.chance(60);
                self.setup(i, c, good);
            }
            5 => {
                let (_, c) = self.component();
                fmi!(fmi2EnterInitializationMode(c));
            }
            6 => {
                let (_, c) = self.component();
                fmi!(fmi2ExitInitializationMode(c));
            }
            7 => {
                let (_, c) = self.component();
                fmi!(fmi2Terminate(c));
            }
            8 => {
                let (i, c) = self.component();
                if fmi!(fmi2Reset(c)) == 0
                    && let Some(inst) = &mut self.slots[i]
                {
                    inst.t = 0.0;
                }
            }
            k @ 9..=12 => self.get_values(k - 9),
            k @ 13..=16 => self.set_values(k - 13),
            17 => self.get_fmu_state(),
            18 => {
                let (_, c) = self.component();
                let s = self.states.pick(&mut self.u);
                fmi!(fmi2SetFMUstate(c, s));
            }
            19 => self.free_fmu_state(),
            20 | 21 => self.serialize(),
            22 | 23 => self.deserialize(),
            k @ 24..=26 => self.derivatives(k - 24),
            27..=30 => {
                let (i, c) = self.component();
                self.do_step(i, c);
            }
            31 => {
                let (_, c) = self.component();
                fmi!(fmi2CancelStep(c));
            }
            k @ 32..=36 => self.get_status(k - 32),
            37 => {
                STATS.call(2);
                // SAFETY: no arguments; static strings.
                let (p, v) = unsafe { (abi::fmi2GetTypesPlatform(), abi::fmi2GetVersion()) };
                // SAFETY: non-NULL static strings (asserted first).
                assert!(!p.is_null() && !v.is_null());
                assert_eq!(unsafe { CStr::from_ptr(p) }, c"default");
                assert_eq!(unsafe { CStr::from_ptr(v) }, c"2.0");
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

/// Runs one fuzz input (a Co-Simulation-only FMU).
pub fn run(data: &[u8]) {
    run_with(data, None)
}

/// Runs one fuzz input, with the FMU's Model Exchange functions if it has them.
pub fn run_with(data: &[u8], me: Option<&'static MeFunctions>) {
    let fmu = fmu();
    STATS.inputs.fetch_add(1, Ordering::Relaxed);
    let mut d = Driver {
        u: Choices::new(data),
        fmu,
        me,
        slots: [const { None }; SLOTS],
        states: States::default(),
        blobs: Blobs::default(),
    };
    drive(&mut d);
}
