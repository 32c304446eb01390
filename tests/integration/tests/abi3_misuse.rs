//! Misuse of the FMI 3.0 C ABI of every registered FMU (the plant also as Model Exchange),
//! through the raw function pointers of `Fmi3Library` (and `Fmi3Library::symbol` for the
//! functions the importer does not bind): calls in every reachable state where FMI 3.0's
//! calling sequences forbid them (the tables below, written from the standard and compared
//! with `twr_fmi3::state_machine`, deviations listed with their reason), NULL instances
//! and arrays, `nValues` that differ from `nValueReferences`, unknown value references,
//! wrong types, non-finite and out-of-range values, writes to `time` and the event
//! indicators, bad fmi3DoStep and fmi3EnterInitializationMode arguments, refused
//! instantiations, FMU-state misuse, and every function the FMUs do not provide.
//!
//! Every refused call must return fmi3Error (never crash), log an error naming the fmi3
//! function, the variable or argument and the reason (and no FMI 2.0 name), change
//! nothing (the serialized FMU state is the same byte for byte, and a run goes on as an
//! untouched twin's), and leave an instance that fmi3Reset makes usable again.
//!
//! FMI 3.0 (§2.3.1) moves an instance whose call returned fmi3Error to Terminated; ours
//! refuse a bad call without changing anything (as under FMI 2.0), so an importer that
//! handles the error can go on. Their state Error is the one a failure inside the model
//! leads to: it allows what Terminated allows (reads, FMU states, fmi3Reset, free).
//!
//! No concurrency check here: the fmi3 functions run in the FMI 2.0 layer's component
//! (`twr_fmi2::ffi::guarded_call`: busy flag, live tag), shared by both standards and
//! covered by tools/tests/abi_threads.rs.

mod abi_support;

use std::cell::Cell;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::Arc;

use abi_support::{LogEnv, Msg, payload_start, reseal};
use twr_fmi2::state_machine::{Interface, MachineState};
use twr_fmi3::ffi::why;
use twr_fmi3::state_machine::{Function, ValueType, state_name, states};
use twr_import::built_library;
use twr_import::fmi3::{Fmi3Functions, Fmi3Library, Fmi3LogMessageFn, twr_import_log3};
use twr_import::model_description::{Causality, ModelDescription, ScalarVariable, VariableKind};
use twr_pack::registry::REGISTRY;

use Function as F;
use MachineState as S;
use ValueType as T;

const CS: Interface = Interface::CoSimulation;
const ME: Interface = Interface::ModelExchange;
/// fmi3OK and fmi3Error as they cross the ABI.
const OK: c_int = 0;
const ERROR: c_int = 3;

fn report(test: &str, fmu: &Fmu, calls: usize) {
    eprintln!("{test}: {} made {calls} checked fmi3 calls", fmu.id);
}

// ---------------------------------------------------------------- the standard's tables

/// The states of an FMI 3.0 instance of `interface`, in the columns of [`standard`].
fn columns(interface: Interface) -> [MachineState; 7] {
    match interface {
        CS => [
            S::Instantiated,
            S::InitializationMode,
            S::StepComplete,
            S::StepFailed,
            S::Terminated,
            S::Error,
            S::Fatal,
        ],
        ME => [
            S::Instantiated,
            S::InitializationMode,
            S::EventMode,
            S::ContinuousTimeMode,
            S::Terminated,
            S::Error,
            S::Fatal,
        ],
    }
}

/// Where FMI 3.0 allows each function the FMUs provide, written from the standard
/// independently of `twr_fmi3::state_machine`: §2.3 (super states FMU State Setable and
/// Initialized; Instantiated, Initialization Mode, Event Mode, Terminated), §3.2
/// (Continuous-Time Mode), §4.2 (Step Mode), for Co-Simulation without event mode
/// (`eventModeUsed = false`, `hasEventMode = false`) and Model Exchange.
///
/// Columns, Co-Simulation: Instantiated, Initialization Mode, Step Mode, Step Mode after
/// `terminateSimulation` (still Step Mode for the standard), Terminated, Error (Terminated
/// entered by a failure), Fatal. Model Exchange: Instantiated, Initialization Mode, Event
/// Mode, Continuous-Time Mode, Terminated, Error, Fatal. No function may be called after
/// fmi3Fatal.
fn standard(function: Function, interface: Interface) -> [u8; 7] {
    const NOWHERE: [u8; 7] = [0; 7];
    let cs = interface == CS;
    // Model Exchange only ("can only be called in Model Exchange").
    let me = |row: [u8; 7]| if cs { NOWHERE } else { row };
    match function {
        // FMU State Setable: every state until Fatal.
        F::SetDebugLogging
        | F::FreeInstance
        | F::Reset
        | F::GetFmuState
        | F::SetFmuState
        | F::FreeFmuState
        | F::SerializedFmuStateSize
        | F::SerializeFmuState
        | F::DeserializeFmuState => [1, 1, 1, 1, 1, 1, 0],
        F::EnterInitializationMode => [1, 0, 0, 0, 0, 0, 0],
        F::ExitInitializationMode => [0, 1, 0, 0, 0, 0, 0],
        // Initialized: Step Mode, Event Mode, Continuous-Time Mode.
        F::Terminate => [0, 0, 1, 1, 0, 0, 0],
        // Clocks exist in Event Mode only (never entered by these Co-Simulation instances).
        F::Get(T::Clock) | F::Set(T::Clock) => me([0, 0, 1, 0, 0, 0, 0]),
        F::Get(_) | F::GetDirectionalDerivative => [0, 1, 1, 1, 1, 1, 0],
        // Continuous-Time Mode: continuous inputs and states only.
        F::Set(T::Float64 | T::Float32) if !cs => [1, 1, 1, 1, 0, 0, 0],
        F::Set(_) if !cs => [1, 1, 1, 0, 0, 0, 0],
        F::Set(_) => [1, 1, 1, 1, 0, 0, 0],
        F::DoStep if cs => [0, 0, 1, 1, 0, 0, 0],
        F::DoStep => NOWHERE,
        // `eventModeUsed = false`: never in Co-Simulation.
        F::EnterEventMode => me([0, 0, 0, 1, 0, 0, 0]),
        F::UpdateDiscreteStates | F::EnterContinuousTimeMode => me([0, 0, 1, 0, 0, 0, 0]),
        F::CompletedIntegratorStep | F::SetTime | F::SetContinuousStates => {
            me([0, 0, 0, 1, 0, 0, 0])
        }
        F::GetContinuousStateDerivatives
        | F::GetEventIndicators
        | F::GetContinuousStates
        | F::GetNominalsOfContinuousStates => me([0, 1, 1, 1, 1, 1, 0]),
        F::GetNumberOfEventIndicators | F::GetNumberOfContinuousStates => me([1, 0, 1, 0, 0, 0, 0]),
        other => unreachable!("{} is not provided", other.name()),
    }
}

/// Where `twr_fmi3::state_machine` knowingly differs from [`standard`], and why.
fn deviation(
    function: Function,
    interface: Interface,
    state: MachineState,
) -> Option<&'static str> {
    let clock = matches!(function, F::Get(T::Clock) | F::Set(T::Clock));
    match (function, interface, state) {
        (F::FreeInstance, _, S::Fatal) => {
            Some("fmi3FreeInstance is accepted in every state, so that no instance can leak")
        }
        (F::DoStep | F::Set(_), CS, S::StepFailed) if !clock => Some(
            "a run that ended inside a step (terminateSimulation) cannot go on: fmi3Terminate, reads, FMU states and fmi3Reset remain",
        ),
        (F::Get(T::Clock), CS, s) if s != S::Instantiated && s != S::Fatal => Some(
            "no clock exists: fmi3GetClock follows the value-type rules (empty: fmi3OK; any value reference is refused by its type)",
        ),
        (F::Set(T::Clock), CS, S::Instantiated | S::InitializationMode | S::StepComplete) => {
            Some("no clock exists: fmi3SetClock follows the value-type rules")
        }
        (
            F::Get(T::Clock),
            ME,
            S::InitializationMode | S::ContinuousTimeMode | S::Terminated | S::Error,
        )
        | (F::Set(T::Clock), ME, S::Instantiated | S::InitializationMode) => {
            Some("no clock exists: fmi3Get/SetClock follow the value-type rules")
        }
        (F::SetTime, ME, S::EventMode) => Some("kept from FMI 2.0: fmi3SetTime also in Event Mode"),
        (F::GetNominalsOfContinuousStates, ME, S::Instantiated) => {
            Some("kept from FMI 2.0: the nominals are constants (1), known from instantiation on")
        }
        (
            F::GetNumberOfEventIndicators | F::GetNumberOfContinuousStates,
            ME,
            S::InitializationMode | S::ContinuousTimeMode | S::Terminated | S::Error,
        ) => Some("constants of the model: answered in every live state"),
        _ => None,
    }
}

#[test]
fn the_state_tables_are_fmi3s_but_for_the_listed_deviations() {
    let mut deviations = 0;
    for interface in [CS, ME] {
        assert_eq!(states(interface), columns(interface), "{interface:?}");
        for function in Function::all().into_iter().filter(|f| f.provided()) {
            let row = standard(function, interface);
            for (state, &allowed) in columns(interface).iter().zip(&row) {
                let ours = function.allowed_in(interface, *state);
                let why = deviation(function, interface, *state);
                assert_eq!(
                    ours != (allowed == 1),
                    why.is_some(),
                    "{} in {} ({interface:?}): twr_fmi3::state_machine says {ours}, FMI 3.0 {allowed}, listed deviation {why:?}",
                    function.name(),
                    state_name(*state)
                );
                deviations += usize::from(why.is_some());
            }
        }
    }
    eprintln!("calling sequences: {deviations} listed deviations from FMI 3.0");
}

/// Why each function the FMUs do not provide is refused (the words its message holds).
fn reason(function: Function) -> &'static str {
    match function {
        F::GetNumberOfVariableDependencies | F::GetVariableDependencies => why::NO_DEPENDENCIES,
        F::GetAdjointDerivative => why::NO_ADJOINT,
        F::EnterConfigurationMode | F::ExitConfigurationMode => why::NO_STRUCTURAL_PARAMETERS,
        F::GetIntervalDecimal
        | F::GetIntervalFraction
        | F::GetShiftDecimal
        | F::GetShiftFraction
        | F::SetIntervalDecimal
        | F::SetIntervalFraction
        | F::SetShiftDecimal
        | F::SetShiftFraction => why::NO_CLOCKS,
        F::EvaluateDiscreteStates => why::NO_DISCRETE_STATES,
        F::EnterStepMode => why::NO_EVENT_MODE,
        F::GetOutputDerivatives => why::NO_OUTPUT_DERIVATIVES,
        F::ActivateModelPartition => why::NO_SCHEDULED_EXECUTION,
        other => unreachable!("{} is provided", other.name()),
    }
}

// ---------------------------------------------------------------- the FMUs, raw

/// One registered FMU's library and FMI 3.0 model description.
struct Fmu {
    id: &'static str,
    lib: Arc<Fmi3Library>,
    md: ModelDescription,
    token: CString,
}

fn fmus() -> Vec<Fmu> {
    REGISTRY
        .iter()
        .map(|entry| {
            let path = built_library(entry.lib_name).unwrap_or_else(|| {
                panic!("build the FMUs first: cargo build -p {}", entry.package())
            });
            let lib = Arc::new(Fmi3Library::load(&path).unwrap());
            type Text = unsafe extern "C" fn() -> *const c_char;
            // SAFETY: export_fmi3!'s signature of twrModelDescription3.
            let text = unsafe { lib.symbol::<Text>("twrModelDescription3") }.unwrap();
            // SAFETY: a static NUL-terminated string or NULL (checked).
            let xml = unsafe {
                let p = text();
                assert!(
                    !p.is_null(),
                    "{}: no FMI 3.0 description",
                    entry.model_identifier
                );
                CStr::from_ptr(p)
            };
            let md = ModelDescription::parse(xml.to_str().unwrap()).unwrap();
            assert_eq!(md.fmi_version, "3.0");
            Fmu {
                id: entry.model_identifier,
                lib,
                token: CString::new(md.guid.clone()).unwrap(),
                md,
            }
        })
        .collect()
}

/// The FMI 3.0 type a variable is read and written with.
fn value_type(v: &ScalarVariable) -> ValueType {
    match v.kind {
        VariableKind::Real { .. } => T::Float64,
        VariableKind::Integer { .. } => T::Int32,
        VariableKind::Enumeration { .. } => T::Int64,
        VariableKind::Boolean { .. } => T::Boolean,
        VariableKind::String { .. } => T::String,
    }
}

fn writable(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Parameter | Causality::Input)
}

impl Fmu {
    fn is_plant(&self) -> bool {
        self.id == "TwrPlant"
    }
    fn model_exchange(&self) -> bool {
        self.md.model_exchange_identifier.is_some()
    }
    fn interfaces(&self) -> &'static [Interface] {
        if self.model_exchange() {
            &[CS, ME]
        } else {
            &[CS]
        }
    }
    fn var(&self, name: &str) -> &ScalarVariable {
        self.md
            .find(name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.id))
    }
    fn vr(&self, name: &str) -> u32 {
        self.var(name).value_reference
    }
    /// `time`: the value reference after the FMI 2.0 variables.
    fn time_vr(&self) -> u32 {
        let time = self.var("time");
        assert_eq!(time.causality, Causality::Independent);
        time.value_reference
    }
    /// The event indicators' value references (after `time`).
    fn indicator_vrs(&self) -> Vec<u32> {
        let n = self.md.number_of_event_indicators as u32;
        (1..=n).map(|i| self.time_vr() + i).collect()
    }
    fn continuous_states(&self) -> usize {
        self.md.derivatives.len()
    }
    fn unknown_vr(&self) -> u32 {
        self.md
            .variables
            .iter()
            .map(|v| v.value_reference)
            .max()
            .unwrap()
            + 1
    }
    fn first(&self, ty: ValueType, causality: Causality) -> Option<u32> {
        self.md
            .variables
            .iter()
            .find(|v| value_type(v) == ty && v.causality == causality)
            .map(|v| v.value_reference)
    }
    /// A variable of type `ty`, if the FMU has one.
    fn of_type(&self, ty: ValueType) -> Option<u32> {
        self.md
            .variables
            .iter()
            .find(|v| value_type(v) == ty)
            .map(|v| v.value_reference)
    }
    /// A parameter or input of type `ty`, if the FMU has one.
    fn settable(&self, ty: ValueType) -> Option<u32> {
        self.md
            .variables
            .iter()
            .find(|v| value_type(v) == ty && writable(v))
            .map(|v| v.value_reference)
    }
    /// A Float64 input (plant: T; controllers: x_dot).
    fn real_input(&self) -> u32 {
        self.first(T::Float64, Causality::Input).unwrap()
    }
    /// A Float64 output (plant: x; controllers: T).
    fn real_output(&self) -> u32 {
        self.first(T::Float64, Causality::Output).unwrap()
    }

    fn instance(&self, name: &str) -> Raw {
        Raw::new(self, name, CS)
    }

    /// A new instance of `interface` brought into `state`, or `None` where no call and no
    /// saved state leads (Fatal). The plant reaches Step Mode after terminateSimulation
    /// with a real fall and Error with a failing integration; the controllers never end a
    /// step early nor fail inside the model, so those states (like the Error of Model
    /// Exchange) are reached by restoring serialized FMU-state bytes whose state byte was
    /// edited (checksum recomputed).
    fn in_state(&self, interface: Interface, state: MachineState) -> Option<Raw> {
        let raw = Raw::new(self, &format!("{}-{}", self.id, state.name()), interface);
        match (interface, state) {
            (_, S::Instantiated) => {}
            (_, S::InitializationMode) => raw.init_mode(),
            (CS, S::StepComplete) | (ME, S::EventMode) => raw.start(),
            (ME, S::ContinuousTimeMode) => raw.start_continuous(),
            (CS, S::Terminated) => {
                raw.start();
                raw.ok(raw.step(1e-3), "doStep");
                raw.ok(raw.terminate(), "fmi3Terminate");
            }
            (ME, S::Terminated) => {
                raw.start_continuous();
                raw.ok(raw.terminate(), "fmi3Terminate");
            }
            (CS, S::StepFailed) if self.is_plant() => {
                raw.ok(raw.set_f64(self.vr("theta0"), 1.5), "theta0");
                raw.start();
                let (s, terminate) = raw.do_step(0.0, 2.0);
                raw.ok(s, "the falling step");
                assert!(terminate, "the plant falls: terminateSimulation");
            }
            (CS, S::Error) if self.is_plant() => raw.plant_into_error(self),
            (_, forged) => {
                raw.start();
                let s = raw.forge_state(forged);
                if forged == S::Fatal && s != OK {
                    return None;
                }
                raw.ok(s, "restoring a forged state");
            }
        }
        raw.take_log();
        Some(raw)
    }
}

type GetFn = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut c_void, usize) -> c_int;
type SetFn = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const c_void, usize) -> c_int;
type GetBinaryFn = unsafe extern "C" fn(
    *mut c_void,
    *const u32,
    usize,
    *mut usize,
    *mut *const u8,
    usize,
) -> c_int;
type SetBinaryFn = unsafe extern "C" fn(
    *mut c_void,
    *const u32,
    usize,
    *const usize,
    *const *const u8,
    usize,
) -> c_int;
type ClockFn = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut u8) -> c_int;
type InstanceFn = unsafe extern "C" fn(*mut c_void) -> c_int;
type ScheduledFn = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    u8,
    u8,
    *mut c_void,
    Option<Fmi3LogMessageFn>,
    *const c_void,
    *const c_void,
    *const c_void,
) -> *mut c_void;

/// fmi3InstantiateCoSimulation (with `eventModeUsed`) or fmi3InstantiateModelExchange,
/// with twr-import's logger into `env` (or no logger at all).
fn instantiate(
    fmu: &Fmu,
    interface: Interface,
    name: *const c_char,
    token: *const c_char,
    event_mode_used: u8,
    env: *mut c_void,
    logger: bool,
) -> *mut c_void {
    let log: Fmi3LogMessageFn = twr_import_log3;
    let log = logger.then_some(log);
    let resources = c"/tmp/resources/".as_ptr();
    // SAFETY: NULL or valid strings; the environment outlives the instance.
    unsafe {
        match interface {
            CS => (fmu.lib.functions.instantiate_co_simulation)(
                name,
                token,
                resources,
                0,
                0,
                event_mode_used,
                0,
                null(),
                0,
                env,
                log,
                null(),
            ),
            ME => (fmu
                .lib
                .model_exchange
                .as_ref()
                .unwrap()
                .instantiate_model_exchange)(
                name, token, resources, 0, 0, env, log
            ),
        }
    }
}

/// A raw instance: every call goes through the library's function pointers, is counted
/// and its status checked to be an fmi3Status; messages land in `env`. Freed on drop.
struct Raw {
    lib: Arc<Fmi3Library>,
    c: *mut c_void,
    env: Box<LogEnv>,
    calls: Cell<usize>,
    /// The communication point the next fmi3DoStep starts at.
    time: Cell<f64>,
}

impl Raw {
    fn new(fmu: &Fmu, name: &str, interface: Interface) -> Raw {
        let env = LogEnv::new();
        let name = CString::new(name).unwrap();
        let c = instantiate(
            fmu,
            interface,
            name.as_ptr(),
            fmu.token.as_ptr(),
            0,
            env.environment(),
            true,
        );
        assert!(
            !c.is_null(),
            "{}: instantiation failed: {:?}",
            fmu.id,
            env.take()
        );
        Raw {
            lib: Arc::clone(&fmu.lib),
            c,
            env,
            calls: Cell::new(1),
            time: Cell::new(0.0),
        }
    }

    /// NULL as the instance (freeing NULL on drop is a no-op).
    fn null(fmu: &Fmu) -> Raw {
        Raw {
            lib: Arc::clone(&fmu.lib),
            c: null_mut(),
            env: LogEnv::new(),
            calls: Cell::new(0),
            time: Cell::new(0.0),
        }
    }

    /// Runs one raw call, counts it and checks its status.
    fn call(&self, body: impl FnOnce(&Fmi3Functions, *mut c_void) -> c_int) -> c_int {
        self.calls.set(self.calls.get() + 1);
        let status = body(&self.lib.functions, self.c);
        assert!((0..=4).contains(&status), "{status} is not an fmi3Status");
        status
    }

    /// An fmi3 function by name.
    ///
    /// # Safety
    /// `G` must be the type FMI 3.0's header declares for `name`.
    unsafe fn sym<G: Copy>(&self, name: &str) -> G {
        // SAFETY: the caller's contract.
        unsafe { self.lib.symbol::<G>(name) }.unwrap_or_else(|| panic!("no symbol {name}"))
    }

    fn me(&self) -> &twr_import::fmi3::Fmi3MeFunctions {
        self.lib
            .model_exchange
            .as_ref()
            .expect("Model Exchange functions")
    }

    fn take_log(&self) -> Vec<Msg> {
        self.env.take()
    }

    /// Asserts fmi3Error and that the messages logged since the last check include an
    /// error naming `function` and holding every word of `words` (case-insensitive), and
    /// no FMI 2.0 name.
    #[track_caller]
    fn refused(&self, status: c_int, function: &str, words: &[&str]) {
        let log = self.take_log();
        assert_eq!(status, ERROR, "{function} should be refused; log: {log:?}");
        let hit = log.iter().any(|m| {
            let lower = m.text.to_lowercase();
            m.status == ERROR
                && m.text.contains(function)
                && words.iter().all(|w| lower.contains(&w.to_lowercase()))
        });
        assert!(
            hit,
            "{function}: no error naming it with {words:?}; log: {log:?}"
        );
        assert!(
            log.iter()
                .all(|m| !m.text.contains("fmi2") && !m.text.contains("FMI 2.0")),
            "{function}: an FMI 2.0 name in an FMI 3.0 message: {log:?}"
        );
    }

    /// Asserts fmi3OK and that no error was logged.
    #[track_caller]
    fn ok(&self, status: c_int, what: &str) {
        let log = self.take_log();
        assert_eq!(status, OK, "{what}; log: {log:?}");
        assert!(
            log.iter().all(|m| m.status != ERROR),
            "{what}: errors logged: {log:?}"
        );
    }

    // ------------------------------------------------ life cycle

    fn enter_init_with(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> c_int {
        self.call(|f, c| unsafe {
            (f.enter_initialization_mode)(
                c,
                u8::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                u8::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        })
    }
    fn enter_init(&self) -> c_int {
        self.enter_init_with(None, 0.0, None)
    }
    fn exit(&self) -> c_int {
        self.call(|f, c| unsafe { (f.exit_initialization_mode)(c) })
    }
    fn terminate(&self) -> c_int {
        self.call(|f, c| unsafe { (f.terminate)(c) })
    }
    fn reset(&self) -> c_int {
        self.time.set(0.0);
        self.call(|f, c| unsafe { (f.reset)(c) })
    }
    fn init_mode(&self) {
        self.ok(self.enter_init(), "fmi3EnterInitializationMode");
    }
    /// Initialized at t = 0 (Step Mode, or Event Mode for Model Exchange).
    fn start(&self) {
        self.init_mode();
        self.ok(self.exit(), "fmi3ExitInitializationMode");
        self.time.set(0.0);
    }
    /// fmi3DoStep with the four out-pointers, each NULL when its bit of `nulls` is set.
    fn do_step_with(&self, t: f64, h: f64, nulls: u8) -> (c_int, bool, f64) {
        let (mut event, mut terminate, mut early, mut last) = (7u8, 7u8, 7u8, f64::NAN);
        let pick = |bit: u8, p: *mut u8| if nulls & bit != 0 { null_mut() } else { p };
        let s = self.call(|f, c| unsafe {
            (f.do_step)(
                c,
                t,
                h,
                1,
                pick(1, &mut event),
                pick(2, &mut terminate),
                pick(4, &mut early),
                if nulls & 8 != 0 {
                    null_mut()
                } else {
                    &mut last
                },
            )
        });
        if s == OK {
            assert_eq!((event, early), (0, 0), "no events, no early return");
            assert!(terminate <= 1 && last.is_finite(), "{terminate} {last}");
            self.time.set(last);
        }
        (s, terminate == 1, last)
    }
    /// fmi3DoStep; the tracked time advances on fmi3OK. Returns terminateSimulation.
    fn do_step(&self, t: f64, h: f64) -> (c_int, bool) {
        let (s, terminate, _) = self.do_step_with(t, h, 0);
        (s, terminate)
    }
    fn step(&self, h: f64) -> c_int {
        self.do_step(self.time.get(), h).0
    }

    // ------------------------------------------------ Model Exchange

    fn update_discrete_states(&self) -> (c_int, bool) {
        let (mut again, mut terminate, mut nominals, mut values, mut defined) = (7u8, 7, 7, 7, 7);
        let mut next = f64::NAN;
        let s = self.call(|_, c| unsafe {
            (self.me().update_discrete_states)(
                c,
                &mut again,
                &mut terminate,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next,
            )
        });
        (s, terminate == 1)
    }
    fn enter_continuous_time_mode(&self) -> c_int {
        self.call(|_, c| unsafe { (self.me().enter_continuous_time_mode)(c) })
    }
    fn enter_event_mode(&self) -> c_int {
        self.call(|f, c| unsafe { (f.enter_event_mode)(c) })
    }
    fn completed_integrator_step(&self) -> c_int {
        let (mut enter, mut terminate) = (7u8, 7u8);
        self.call(|_, c| unsafe {
            (self.me().completed_integrator_step)(c, 1, &mut enter, &mut terminate)
        })
    }
    /// Model Exchange: initialized, the first event handled, in Continuous-Time Mode.
    fn start_continuous(&self) {
        self.start();
        let (s, terminate) = self.update_discrete_states();
        self.ok(s, "fmi3UpdateDiscreteStates");
        assert!(!terminate);
        self.ok(
            self.enter_continuous_time_mode(),
            "fmi3EnterContinuousTimeMode",
        );
    }
    /// One of the four vector getters of Model Exchange, into `n` values (or NULL).
    fn vector(&self, function: Function, n: usize, null_out: bool) -> (c_int, Vec<f64>) {
        let mut x = vec![f64::NAN; n.max(1)];
        let out = if null_out { null_mut() } else { x.as_mut_ptr() };
        let me = self.me();
        let g = match function {
            F::GetContinuousStates => me.get_continuous_states,
            F::GetContinuousStateDerivatives => me.get_continuous_state_derivatives,
            F::GetEventIndicators => me.get_event_indicators,
            F::GetNominalsOfContinuousStates => me.get_nominals_of_continuous_states,
            other => unreachable!("{}", other.name()),
        };
        let s = self.call(|_, c| unsafe { g(c, out, n) });
        x.truncate(n);
        (s, x)
    }

    // ------------------------------------------------ values

    fn get_f64(&self, vr: u32) -> (c_int, f64) {
        let mut v = f64::from_bits(0x7ff8_dead_beef_0003);
        let s = self.call(|f, c| unsafe { (f.get_float64)(c, &vr, 1, &mut v, 1) });
        (s, v)
    }
    fn set_f64(&self, vr: u32, v: f64) -> c_int {
        self.call(|f, c| unsafe { (f.set_float64)(c, &vr, 1, &v, 1) })
    }
    fn set_i32(&self, vr: u32, v: i32) -> c_int {
        self.call(|f, c| unsafe { (f.set_int32)(c, &vr, 1, &v, 1) })
    }
    fn set_i64(&self, vr: u32, v: i64) -> c_int {
        self.call(|f, c| unsafe { (f.set_int64)(c, &vr, 1, &v, 1) })
    }
    fn get_bool(&self, vr: u32) -> (c_int, u8) {
        let mut v = 77;
        let s = self.call(|f, c| unsafe { (f.get_boolean)(c, &vr, 1, &mut v, 1) });
        (s, v)
    }
    fn set_bool(&self, vr: u32, v: u8) -> c_int {
        self.call(|f, c| unsafe { (f.set_boolean)(c, &vr, 1, &v, 1) })
    }

    /// fmi3Get<ty>(vrs, nvr, values, nValues) into a buffer of any type large enough for
    /// `max(nvr, nValues)` values, or NULL values (and sizes, for Binary).
    fn get_raw(
        &self,
        ty: ValueType,
        vrs: *const u32,
        nvr: usize,
        n_values: usize,
        null_values: bool,
    ) -> c_int {
        let n = nvr.max(n_values).max(1);
        let mut buffer = vec![0u64; n];
        let mut sizes = vec![0usize; n];
        let values = if null_values {
            null_mut()
        } else {
            buffer.as_mut_ptr().cast::<c_void>()
        };
        let sizes = if null_values {
            null_mut()
        } else {
            sizes.as_mut_ptr()
        };
        let name = Function::Get(ty).name();
        // SAFETY: each symbol with its header type; buffers as long as announced.
        self.call(|_, c| unsafe {
            match ty {
                T::Binary => {
                    self.sym::<GetBinaryFn>(name)(c, vrs, nvr, sizes, values.cast(), n_values)
                }
                T::Clock => self.sym::<ClockFn>(name)(c, vrs, nvr, values.cast()),
                _ => self.sym::<GetFn>(name)(c, vrs, nvr, values, n_values),
            }
        })
    }

    /// fmi3Set<ty> with valid values (0.0, 1, false, a terrain table, empty binaries), or
    /// NULL values.
    fn set_raw(
        &self,
        ty: ValueType,
        vrs: *const u32,
        nvr: usize,
        n_values: usize,
        null_values: bool,
    ) -> c_int {
        let n = nvr.max(n_values).max(1);
        let zeros = vec![0u64; n];
        let ones_i32 = vec![1i32; n];
        let ones_i64 = vec![1i64; n];
        let strings = vec![c"0 0; 1 0".as_ptr(); n];
        let sizes = vec![0usize; n];
        let binaries = vec![null::<u8>(); n];
        let values: *const c_void = match ty {
            _ if null_values => null(),
            T::Int32 => ones_i32.as_ptr().cast(),
            T::Int64 => ones_i64.as_ptr().cast(),
            T::String => strings.as_ptr().cast(),
            T::Binary => binaries.as_ptr().cast(),
            _ => zeros.as_ptr().cast(),
        };
        let sizes = if null_values { null() } else { sizes.as_ptr() };
        let name = Function::Set(ty).name();
        // SAFETY: each symbol with its header type; buffers as long as announced.
        self.call(|_, c| unsafe {
            match ty {
                T::Binary => {
                    self.sym::<SetBinaryFn>(name)(c, vrs, nvr, sizes, values.cast(), n_values)
                }
                T::Clock => self.sym::<ClockFn>(name)(c, vrs, nvr, values as *mut u8),
                _ => self.sym::<SetFn>(name)(c, vrs, nvr, values, n_values),
            }
        })
    }

    // ------------------------------------------------ FMU states

    fn get_state(&self) -> (c_int, *mut c_void) {
        let mut s = null_mut();
        let r = self.call(|f, c| unsafe { (f.get_fmu_state)(c, &mut s) });
        (r, s)
    }
    fn set_state(&self, s: *mut c_void) -> c_int {
        self.call(|f, c| unsafe { (f.set_fmu_state)(c, s) })
    }
    fn free_state(&self, s: &mut *mut c_void) -> c_int {
        self.call(|f, c| unsafe { (f.free_fmu_state)(c, s) })
    }
    /// Size + serialize of `s`, asserting fmi3OK.
    fn serialize(&self, s: *mut c_void) -> Vec<u8> {
        let mut n = 0usize;
        let r = self.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, s, &mut n) });
        assert_eq!(r, OK, "{:?}", self.env.texts());
        let mut bytes = vec![0u8; n];
        let r = self.call(|f, c| unsafe { (f.serialize_fmu_state)(c, s, bytes.as_mut_ptr(), n) });
        assert_eq!(r, OK, "{:?}", self.env.texts());
        bytes
    }
    /// The instance's state as bytes (the temporary FMU state is freed): what a refused
    /// call must leave unchanged.
    fn state_bytes(&self) -> Vec<u8> {
        let (r, mut s) = self.get_state();
        assert_eq!(r, OK, "{:?}", self.env.texts());
        let bytes = self.serialize(s);
        assert_eq!(self.free_state(&mut s), OK);
        bytes
    }
    fn deserialize(&self, bytes: &[u8]) -> (c_int, *mut c_void) {
        let mut s = null_mut();
        let r = self.call(|f, c| unsafe {
            (f.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut s)
        });
        (r, s)
    }
    /// Deserializes `bytes` and restores them; frees the FMU state.
    fn restore_bytes(&self, bytes: &[u8]) -> c_int {
        let (r, mut s) = self.deserialize(bytes);
        if r != OK {
            assert!(s.is_null(), "a refused deserialization handed out a state");
            return r;
        }
        let r = self.set_state(s);
        assert_eq!(self.free_state(&mut s), OK);
        r
    }
    /// Restores the current state with its calling-sequence state byte replaced.
    fn forge_state(&self, state: MachineState) -> c_int {
        let mut bytes = self.state_bytes();
        // The payload starts with the interface byte, then the state byte.
        let at = payload_start(&bytes) + 1;
        bytes[at] = state as u8;
        reseal(&mut bytes);
        self.restore_bytes(&bytes)
    }

    /// The plant into Error through a step that fails inside the model (a start speed so
    /// large that the integration cannot keep up).
    fn plant_into_error(&self, fmu: &Fmu) {
        self.ok(self.set_f64(fmu.vr("theta_dot0"), 1e150), "theta_dot0");
        self.ok(self.set_bool(fmu.vr("stop_on_fall"), 0), "stop_on_fall");
        self.start();
        let s = self.step(1.0);
        let log = self.take_log();
        assert_eq!(s, ERROR, "the integration must fail: {log:?}");
        assert!(log.iter().any(|m| m.text.contains("fmi3DoStep")), "{log:?}");
    }
}

impl Drop for Raw {
    fn drop(&mut self) {
        // SAFETY: a live instance (or NULL), freed once.
        unsafe { (self.lib.functions.free_instance)(self.c) };
    }
}

/// Calls `function` on `raw` with valid arguments (so that only the state can make it
/// fail) and returns the status. `FreeInstance` is not callable here.
fn call_valid(fmu: &Fmu, raw: &Raw, function: Function) -> c_int {
    let (input, output) = (fmu.real_input(), fmu.real_output());
    let nx = fmu.continuous_states();
    let ni = fmu.md.number_of_event_indicators;
    let vr_list = [output];
    let vrs = vr_list.as_ptr();
    let (mut x, mut y, mut k, mut q) = (0.0f64, 0.0f64, 0u64, 0u64);
    let mut qualifier: c_int = 0;
    let mut n = 0usize;
    let seed = 1.0;
    let order = 1i32;
    macro_rules! sym {
        ($name:literal, $ty:ty, |$c:ident, $g:ident| $body:expr) => {
            // SAFETY: the header's type for the name; valid pointers.
            raw.call(|_, $c| unsafe {
                let $g = raw.sym::<$ty>($name);
                $body
            })
        };
    }
    type IntervalDecimal =
        unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, *mut c_int) -> c_int;
    type IntervalFraction = unsafe extern "C" fn(
        *mut c_void,
        *const u32,
        usize,
        *mut u64,
        *mut u64,
        *mut c_int,
    ) -> c_int;
    type ShiftDecimal = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64) -> c_int;
    type Fraction =
        unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut u64, *mut u64) -> c_int;
    type Derivative = unsafe extern "C" fn(
        *mut c_void,
        *const u32,
        usize,
        *const u32,
        usize,
        *const f64,
        usize,
        *mut f64,
        usize,
    ) -> c_int;
    match function {
        F::SetDebugLogging => {
            let cats = [c"logEvents".as_ptr()];
            raw.call(|f, c| unsafe { (f.set_debug_logging)(c, 1, 1, cats.as_ptr()) })
        }
        F::FreeInstance => unreachable!("freed on drop"),
        F::EnterInitializationMode => raw.enter_init(),
        F::ExitInitializationMode => raw.exit(),
        F::EnterEventMode => raw.enter_event_mode(),
        F::Terminate => raw.terminate(),
        F::Reset => raw.reset(),
        F::Get(ty) => match fmu.of_type(ty) {
            Some(vr) => raw.get_raw(ty, &vr, 1, 1, false),
            None => raw.get_raw(ty, null(), 0, 0, true),
        },
        F::Set(ty) => match fmu.settable(ty) {
            Some(_) if ty == T::Float64 => raw.set_f64(input, 0.0),
            Some(vr) => raw.set_raw(ty, &vr, 1, 1, false),
            None => raw.set_raw(ty, null(), 0, 0, true),
        },
        F::GetNumberOfVariableDependencies => sym!(
            "fmi3GetNumberOfVariableDependencies",
            unsafe extern "C" fn(*mut c_void, u32, *mut usize) -> c_int,
            |c, g| g(c, output, &mut n)
        ),
        F::GetVariableDependencies => {
            let (mut e, mut i, mut ei, mut kind) = (0usize, 0u32, 0usize, 0 as c_int);
            type Dependencies = unsafe extern "C" fn(
                *mut c_void,
                u32,
                *mut usize,
                *mut u32,
                *mut usize,
                *mut c_int,
                usize,
            ) -> c_int;
            sym!("fmi3GetVariableDependencies", Dependencies, |c, g| g(
                c, output, &mut e, &mut i, &mut ei, &mut kind, 1
            ))
        }
        F::GetFmuState => {
            let (s, mut p) = raw.get_state();
            if !p.is_null() {
                raw.free_state(&mut p);
            }
            s
        }
        // Allowed in every live state: only called in Fatal, where the state check comes
        // before any argument is looked at.
        F::SetFmuState => raw.set_state(null_mut()),
        F::FreeFmuState => {
            let mut p = null_mut();
            raw.free_state(&mut p)
        }
        F::SerializedFmuStateSize => {
            raw.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, null_mut(), &mut n) })
        }
        F::SerializeFmuState => {
            let mut b = [0u8; 4];
            raw.call(|f, c| unsafe { (f.serialize_fmu_state)(c, null_mut(), b.as_mut_ptr(), 4) })
        }
        F::DeserializeFmuState => raw.deserialize(b"TWRFMUST").0,
        F::GetDirectionalDerivative => raw.call(|f, c| unsafe {
            (f.get_directional_derivative)(c, &output, 1, &input, 1, &seed, 1, &mut x, 1)
        }),
        F::GetAdjointDerivative => sym!("fmi3GetAdjointDerivative", Derivative, |c, g| g(
            c, &output, 1, &input, 1, &seed, 1, &mut x, 1
        )),
        F::EnterConfigurationMode => sym!("fmi3EnterConfigurationMode", InstanceFn, |c, g| g(c)),
        F::ExitConfigurationMode => sym!("fmi3ExitConfigurationMode", InstanceFn, |c, g| g(c)),
        F::GetIntervalDecimal => sym!("fmi3GetIntervalDecimal", IntervalDecimal, |c, g| g(
            c,
            vrs,
            1,
            &mut x,
            &mut qualifier
        )),
        F::GetIntervalFraction => sym!("fmi3GetIntervalFraction", IntervalFraction, |c, g| g(
            c,
            vrs,
            1,
            &mut k,
            &mut q,
            &mut qualifier
        )),
        F::GetShiftDecimal => sym!("fmi3GetShiftDecimal", ShiftDecimal, |c, g| g(
            c, vrs, 1, &mut x
        )),
        F::GetShiftFraction => sym!("fmi3GetShiftFraction", Fraction, |c, g| g(
            c, vrs, 1, &mut k, &mut q
        )),
        F::SetIntervalDecimal => sym!("fmi3SetIntervalDecimal", ShiftDecimal, |c, g| g(
            c, vrs, 1, &mut x
        )),
        F::SetIntervalFraction => sym!("fmi3SetIntervalFraction", Fraction, |c, g| g(
            c, vrs, 1, &mut k, &mut q
        )),
        F::SetShiftDecimal => sym!("fmi3SetShiftDecimal", ShiftDecimal, |c, g| g(
            c, vrs, 1, &mut x
        )),
        F::SetShiftFraction => sym!("fmi3SetShiftFraction", Fraction, |c, g| g(
            c, vrs, 1, &mut k, &mut q
        )),
        F::EvaluateDiscreteStates => sym!("fmi3EvaluateDiscreteStates", InstanceFn, |c, g| g(c)),
        F::UpdateDiscreteStates => raw.update_discrete_states().0,
        F::EnterContinuousTimeMode => raw.enter_continuous_time_mode(),
        F::CompletedIntegratorStep => raw.completed_integrator_step(),
        F::SetTime => raw.call(|_, c| unsafe { (raw.me().set_time)(c, raw.time.get()) }),
        F::SetContinuousStates => {
            let states = vec![0.0; nx];
            raw.call(|_, c| unsafe { (raw.me().set_continuous_states)(c, states.as_ptr(), nx) })
        }
        F::GetContinuousStateDerivatives
        | F::GetContinuousStates
        | F::GetNominalsOfContinuousStates => raw.vector(function, nx, false).0,
        F::GetEventIndicators => raw.vector(function, ni, false).0,
        F::GetNumberOfEventIndicators => {
            raw.call(|_, c| unsafe { (raw.me().get_number_of_event_indicators)(c, &mut n) })
        }
        F::GetNumberOfContinuousStates => {
            raw.call(|_, c| unsafe { (raw.me().get_number_of_continuous_states)(c, &mut n) })
        }
        F::EnterStepMode => raw.call(|f, c| unsafe { (f.enter_step_mode)(c) }),
        F::GetOutputDerivatives => {
            type OutputDerivatives = unsafe extern "C" fn(
                *mut c_void,
                *const u32,
                usize,
                *const i32,
                *mut f64,
                usize,
            ) -> c_int;
            sym!("fmi3GetOutputDerivatives", OutputDerivatives, |c, g| g(
                c, vrs, 1, &order, &mut y, 1
            ))
        }
        F::DoStep => raw.step(1e-3),
        F::ActivateModelPartition => sym!(
            "fmi3ActivateModelPartition",
            unsafe extern "C" fn(*mut c_void, u32, f64) -> c_int,
            |c, g| g(c, 0, 0.0)
        ),
    }
}

// ---------------------------------------------------------------- calling sequences

/// Every function in every reachable state where our table refuses it (where FMI 3.0
/// forbids it, but for the deviations), and every function the FMUs do not provide in
/// every reachable state: refused with the state or the reason, nothing changed; then what
/// the state allows works, and fmi3Reset starts a new run.
#[test]
fn every_function_is_refused_in_every_state_the_standard_forbids() {
    for fmu in fmus() {
        let mut calls = 0;
        for &interface in fmu.interfaces() {
            for &state in states(interface) {
                let Some(raw) = fmu.in_state(interface, state) else {
                    assert_eq!(state, S::Fatal, "{} cannot reach {state:?}", fmu.id);
                    continue;
                };
                let before = raw.state_bytes();
                for function in Function::all() {
                    let allowed = function.provided() && function.allowed_in(interface, state);
                    if function == F::FreeInstance || allowed {
                        continue;
                    }
                    let status = call_valid(&fmu, &raw, function);
                    if function.provided() {
                        raw.refused(status, function.name(), &["not allowed", state_name(state)]);
                    } else {
                        raw.refused(
                            status,
                            function.name(),
                            &["not supported", reason(function)],
                        );
                    }
                    assert!(
                        raw.state_bytes() == before,
                        "{} in {}: the refused {} changed the instance",
                        fmu.id,
                        state_name(state),
                        function.name()
                    );
                }
                check_still_usable(&fmu, &raw, interface, state);
                calls += raw.calls.get();
            }
        }
        report("calling sequences", &fmu, calls);
    }
}

/// What `state` allows works after the refusals (a run in Step Mode goes on as an untouched
/// twin's), and fmi3Reset makes the instance start a new run.
fn check_still_usable(fmu: &Fmu, raw: &Raw, interface: Interface, state: MachineState) {
    let output = fmu.real_output();
    match (interface, state) {
        (_, S::Instantiated) => raw.init_mode(),
        (CS, S::InitializationMode) => raw.ok(raw.exit(), "fmi3ExitInitializationMode"),
        (CS, S::StepComplete) => {
            let twin = fmu.in_state(CS, S::StepComplete).unwrap();
            for _ in 0..3 {
                raw.ok(raw.step(1e-3), "fmi3DoStep after the refusals");
                twin.ok(twin.step(1e-3), "the twin's fmi3DoStep");
            }
            assert!(
                raw.state_bytes() == twin.state_bytes(),
                "{}: the run differs from its twin's",
                fmu.id
            );
        }
        (CS, S::StepFailed) => raw.ok(raw.terminate(), "fmi3Terminate after terminateSimulation"),
        (ME, S::InitializationMode) => {
            raw.ok(raw.exit(), "fmi3ExitInitializationMode");
            raw.ok(raw.update_discrete_states().0, "fmi3UpdateDiscreteStates");
        }
        (ME, S::EventMode) => {
            raw.ok(raw.update_discrete_states().0, "fmi3UpdateDiscreteStates");
            raw.ok(
                raw.enter_continuous_time_mode(),
                "fmi3EnterContinuousTimeMode",
            );
        }
        (ME, S::ContinuousTimeMode) => {
            raw.ok(
                raw.completed_integrator_step(),
                "fmi3CompletedIntegratorStep",
            );
            raw.ok(raw.enter_event_mode(), "fmi3EnterEventMode");
        }
        (_, S::Terminated | S::Error) => raw.ok(raw.get_f64(output).0, "results readable"),
        other => unreachable!("{other:?}"),
    }
    raw.ok(raw.reset(), "fmi3Reset");
    match interface {
        CS => {
            raw.start();
            raw.ok(raw.step(1e-3), "a new run after fmi3Reset");
        }
        ME => raw.start_continuous(),
    }
    raw.ok(raw.terminate(), "fmi3Terminate");
}

#[test]
fn every_function_refuses_a_null_instance() {
    for fmu in fmus() {
        let raw = Raw::null(&fmu);
        for function in Function::all() {
            if function == F::FreeInstance {
                continue;
            }
            assert_eq!(
                call_valid(&fmu, &raw, function),
                ERROR,
                "{}: {}",
                fmu.id,
                function.name()
            );
        }
        // SAFETY: NULL is a no-op (FMI 3.0 §2.3.1).
        unsafe { (fmu.lib.functions.free_instance)(null_mut()) };
        report("NULL instance", &fmu, raw.calls.get() + 1);
    }
}

// ---------------------------------------------------------------- value arguments

#[test]
fn null_arrays_counts_and_unknown_references_are_refused_and_change_nothing() {
    for fmu in fmus() {
        let raw = fmu.in_state(CS, S::InitializationMode).unwrap();
        let before = raw.state_bytes();
        let none = null::<u32>();
        for ty in ValueType::ALL {
            let (get, set) = (Function::Get(ty).name(), Function::Set(ty).name());
            // No value references, NULL arrays: nothing to do.
            raw.ok(raw.get_raw(ty, none, 0, 0, true), get);
            raw.ok(raw.set_raw(ty, none, 0, 0, true), set);
            raw.refused(
                raw.get_raw(ty, none, 2, 2, false),
                get,
                &["valueReferences", "NULL"],
            );
            raw.refused(
                raw.set_raw(ty, none, 2, 2, false),
                set,
                &["valueReferences", "NULL"],
            );
            if ty != T::Clock {
                // nValues must equal nValueReferences: every variable is a scalar.
                let vr = fmu.of_type(ty).unwrap_or(0);
                raw.refused(raw.get_raw(ty, &vr, 1, 2, false), get, &["nValues", "2"]);
                raw.refused(raw.set_raw(ty, &vr, 1, 0, false), set, &["nValues", "0"]);
                raw.refused(raw.get_raw(ty, none, 0, 3, false), get, &["nValues", "3"]);
                raw.refused(raw.set_raw(ty, none, 0, 3, false), set, &["nValues", "3"]);
            }
            if let Some(vr) = fmu.of_type(ty) {
                raw.refused(raw.get_raw(ty, &vr, 1, 1, true), get, &["values", "NULL"]);
            }
            if let Some(vr) = fmu.settable(ty) {
                raw.refused(raw.set_raw(ty, &vr, 1, 1, true), set, &["values", "NULL"]);
            }
            for unknown in [fmu.unknown_vr(), fmu.unknown_vr() + 1000, u32::MAX] {
                let text = unknown.to_string();
                raw.refused(
                    raw.get_raw(ty, &unknown, 1, 1, false),
                    get,
                    &["unknown", &text],
                );
                raw.refused(
                    raw.set_raw(ty, &unknown, 1, 1, false),
                    set,
                    &["unknown", &text],
                );
                if let Some(vr) = fmu.settable(ty) {
                    // A good reference before the unknown one: nothing is written.
                    let pair = [vr, unknown];
                    raw.refused(
                        raw.set_raw(ty, pair.as_ptr(), 2, 2, false),
                        set,
                        &["unknown", &text],
                    );
                }
            }
        }
        assert!(
            raw.state_bytes() == before,
            "{}: a refused call changed the instance",
            fmu.id
        );
        raw.ok(raw.exit(), "fmi3ExitInitializationMode after the refusals");
        raw.ok(raw.step(1e-3), "fmi3DoStep after the refusals");
        report(
            "NULL arrays, counts, unknown references",
            &fmu,
            raw.calls.get(),
        );
    }
}

/// Every variable (also `time` and the event indicators) read and written as every other
/// type, including the ones no variable has: refused, naming the variable and both types;
/// an enumeration read as Int32 says to use Int64.
#[test]
fn every_variable_refuses_every_other_type() {
    for fmu in fmus() {
        let raw = fmu.in_state(CS, S::InitializationMode).unwrap();
        let before = raw.state_bytes();
        for v in &fmu.md.variables {
            let (own, vr) = (value_type(v), v.value_reference);
            let text = format!("vr {vr}");
            for ty in ValueType::ALL.into_iter().filter(|&t| t != own) {
                let mut words = vec![v.name.as_str(), &text, own.name(), ty.name()];
                if own == T::Int64 && ty == T::Int32 {
                    words.extend(["Enumeration", "fmi3GetInt64"]);
                }
                raw.refused(
                    raw.get_raw(ty, &vr, 1, 1, false),
                    Function::Get(ty).name(),
                    &words,
                );
                raw.refused(
                    raw.set_raw(ty, &vr, 1, 1, false),
                    Function::Set(ty).name(),
                    &words,
                );
            }
        }
        assert!(
            raw.state_bytes() == before,
            "{}: a refused call changed the instance",
            fmu.id
        );
        raw.ok(raw.exit(), "fmi3ExitInitializationMode after the refusals");
        raw.ok(raw.step(1e-3), "fmi3DoStep after the refusals");
        report("wrong types", &fmu, raw.calls.get());
    }
}

/// `time` (the value reference after the FMI 2.0 variables) and the event indicators are
/// read with fmi3GetFloat64 and never written.
#[test]
fn time_and_the_event_indicators_are_read_but_never_set() {
    for fmu in fmus() {
        let time = fmu.time_vr();
        let n2 = fmu.md.variables.len() - 1 - fmu.md.number_of_event_indicators;
        assert_eq!(
            time as usize, n2,
            "{}: time follows the FMI 2.0 variables",
            fmu.id
        );
        let raw = fmu.in_state(CS, S::StepComplete).unwrap();
        raw.ok(raw.step(0.01), "fmi3DoStep");
        let (s, t) = raw.get_f64(time);
        raw.ok(s, "fmi3GetFloat64(time)");
        assert_eq!(
            t,
            raw.time.get(),
            "{}: time is the communication point",
            fmu.id
        );
        let before = raw.state_bytes();
        for x in [t, 0.0, 5.0] {
            raw.refused(
                raw.set_f64(time, x),
                "fmi3SetFloat64",
                &["`time`", &time.to_string(), "independent"],
            );
        }
        for vr in fmu.indicator_vrs() {
            let name = fmu
                .md
                .variables
                .iter()
                .find(|v| v.value_reference == vr)
                .unwrap()
                .name
                .clone();
            let (s, z) = raw.get_f64(vr);
            raw.ok(s, "fmi3GetFloat64(event indicator)");
            assert!(z.is_finite(), "{name} = {z}");
            raw.refused(
                raw.set_f64(vr, z),
                "fmi3SetFloat64",
                &[&name, "event indicator", "cannot be set"],
            );
        }
        assert!(
            raw.state_bytes() == before,
            "{}: a refused set changed the instance",
            fmu.id
        );
        raw.ok(raw.step(0.01), "fmi3DoStep after the refusals");
        report("time and event indicators", &fmu, raw.calls.get());
    }
}

#[test]
fn non_finite_and_out_of_range_values_are_refused_and_change_nothing() {
    for fmu in fmus() {
        let raw = fmu.in_state(CS, S::InitializationMode).unwrap();
        let before = raw.state_bytes();
        for v in fmu.md.variables.iter().filter(|v| writable(v)) {
            let (vr, name) = (v.value_reference, v.name.as_str());
            match &v.kind {
                VariableKind::Real { min, max, .. } => {
                    let mut bad = vec![f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
                    bad.extend(min.map(|m| m - 1.0 - m.abs()));
                    bad.extend(max.map(|m| m + 1.0 + m.abs()));
                    for x in bad {
                        raw.refused(
                            raw.set_f64(vr, x),
                            "fmi3SetFloat64",
                            &[name, &vr.to_string()],
                        );
                    }
                }
                VariableKind::Enumeration { .. } => {
                    for x in [0, -1, 99, 1 << 40, i64::MIN, i64::MAX] {
                        raw.refused(raw.set_i64(vr, x), "fmi3SetInt64", &[name, &x.to_string()]);
                    }
                }
                VariableKind::Integer { min, max, .. } => {
                    let bad = min
                        .and_then(|m| m.checked_sub(1))
                        .into_iter()
                        .chain(max.and_then(|m| m.checked_add(1)));
                    for x in bad {
                        raw.refused(raw.set_i32(vr, x), "fmi3SetInt32", &[name, &x.to_string()]);
                    }
                }
                VariableKind::Boolean { .. } => {
                    // Any byte but 0 is true (C's bool as it crosses the ABI); read back as 1.
                    let (_, start) = raw.get_bool(vr);
                    for (x, read) in [(2u8, 1u8), (255, 1), (0, 0)] {
                        raw.ok(raw.set_bool(vr, x), "fmi3SetBoolean");
                        assert_eq!(raw.get_bool(vr), (OK, read), "{}: {name}", fmu.id);
                    }
                    raw.ok(
                        raw.set_bool(vr, start),
                        "fmi3SetBoolean: the start value again",
                    );
                }
                VariableKind::String { .. } => {
                    let invalid = [0xff_u8, 0xfe, b'a', 0];
                    let p: *const c_char = invalid.as_ptr().cast();
                    let s = raw.call(|f, c| unsafe { (f.set_string)(c, &vr, 1, &p, 1) });
                    raw.refused(s, "fmi3SetString", &[name, "UTF-8"]);
                    let pair = [vr, vr];
                    let values = [c"0 0; 2 0".as_ptr(), null()];
                    let s = raw.call(|f, c| unsafe {
                        (f.set_string)(c, pair.as_ptr(), 2, values.as_ptr(), 2)
                    });
                    raw.refused(s, "fmi3SetString", &[name, "NULL"]);
                }
            }
        }
        assert!(
            raw.state_bytes() == before,
            "{}: a refused value changed the instance",
            fmu.id
        );
        raw.ok(raw.exit(), "fmi3ExitInitializationMode after the refusals");
        // Inputs during the run: the same refusals; the step still works.
        let input = fmu.real_input();
        let before = raw.state_bytes();
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            raw.refused(
                raw.set_f64(input, x),
                "fmi3SetFloat64",
                &[&input.to_string(), "finite"],
            );
        }
        assert!(
            raw.state_bytes() == before,
            "{}: a refused input changed the instance",
            fmu.id
        );
        raw.ok(raw.step(1e-3), "fmi3DoStep after the refused inputs");
        report("non-finite and out-of-range values", &fmu, raw.calls.get());
    }
}

// ---------------------------------------------------------------- steps and experiments

#[test]
fn bad_steps_are_refused_and_the_run_goes_on() {
    for fmu in fmus() {
        let raw = fmu.in_state(CS, S::StepComplete).unwrap();
        raw.ok(raw.step(1e-3), "the first step");
        let t = raw.time.get();
        let before = raw.state_bytes();
        for h in [0.0, -0.0, -1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            raw.refused(
                raw.do_step(t, h).0,
                "fmi3DoStep",
                &["communicationStepSize"],
            );
        }
        for t_bad in [
            t + 1e-3,
            t - 1e-3,
            0.0,
            -1.0,
            1e300,
            f64::NAN,
            f64::INFINITY,
        ] {
            raw.refused(
                raw.do_step(t_bad, 1e-3).0,
                "fmi3DoStep",
                &["currentCommunicationPoint"],
            );
        }
        for (bit, argument) in [
            (1, "eventHandlingNeeded"),
            (2, "terminateSimulation"),
            (4, "earlyReturn"),
            (8, "lastSuccessfulTime"),
        ] {
            raw.refused(
                raw.do_step_with(t, 1e-3, bit).0,
                "fmi3DoStep",
                &[argument, "NULL"],
            );
        }
        assert!(
            raw.state_bytes() == before,
            "{}: a refused step changed the instance",
            fmu.id
        );
        assert_eq!(
            raw.get_f64(fmu.time_vr()).1,
            t,
            "{}: the time moved",
            fmu.id
        );
        raw.take_log();
        raw.ok(raw.step(1e-3), "a good step after the refused ones");
        // A stop time: a step past it is refused, one up to it is fine.
        raw.ok(raw.reset(), "fmi3Reset");
        raw.ok(raw.enter_init_with(None, 0.0, Some(0.01)), "a stop time");
        raw.ok(raw.exit(), "fmi3ExitInitializationMode");
        raw.refused(raw.do_step(0.0, 0.02).0, "fmi3DoStep", &["stop time"]);
        raw.ok(raw.do_step(0.0, 0.01).0, "a step to the stop time");
        report("bad steps", &fmu, raw.calls.get());
    }
}

#[test]
fn bad_experiments_and_log_categories_are_refused() {
    for fmu in fmus() {
        let raw = fmu.instance("experiment");
        let before = raw.state_bytes();
        let enter = "fmi3EnterInitializationMode";
        for tolerance in [f64::NAN, 0.0, -1e-6, f64::INFINITY] {
            raw.refused(
                raw.enter_init_with(Some(tolerance), 0.0, None),
                enter,
                &["tolerance"],
            );
        }
        for start in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            raw.refused(
                raw.enter_init_with(None, start, None),
                enter,
                &["startTime"],
            );
        }
        for (start, stop) in [
            (0.0, -1.0),
            (5.0, 1.0),
            (0.0, f64::NAN),
            (0.0, f64::INFINITY),
        ] {
            raw.refused(
                raw.enter_init_with(None, start, Some(stop)),
                enter,
                &["stopTime"],
            );
        }
        let logging = |n: usize, categories: *const *const c_char| {
            raw.call(|f, c| unsafe { (f.set_debug_logging)(c, 1, n, categories) })
        };
        let debug = "fmi3SetDebugLogging";
        raw.refused(logging(2, null()), debug, &["categories", "NULL"]);
        let unknown = [c"logEvents".as_ptr(), c"logNoSuchThing".as_ptr()];
        raw.refused(logging(2, unknown.as_ptr()), debug, &["logNoSuchThing"]);
        raw.refused(logging(1, [null()].as_ptr()), debug, &["NULL"]);
        raw.refused(
            logging(1, [[0xffu8, 0].as_ptr().cast::<c_char>()].as_ptr()),
            debug,
            &["UTF-8"],
        );
        // Still Instantiated, unchanged: a good experiment starts the run.
        assert!(
            raw.state_bytes() == before,
            "{}: a refused call changed the instance",
            fmu.id
        );
        raw.ok(logging(0, null()), "every category");
        raw.start();
        raw.ok(raw.step(1e-3), "fmi3DoStep");
        report("experiments and log categories", &fmu, raw.calls.get());
    }
}

#[test]
fn bad_directional_derivative_arguments_are_refused() {
    type Derivative = twr_import::fmi3::Fmi3DirectionalDerivativeFn;
    for fmu in fmus() {
        let raw = fmu.in_state(CS, S::StepComplete).unwrap();
        let dd = |unknowns: *const u32,
                  nu: usize,
                  knowns: *const u32,
                  nk: usize,
                  seed: *const f64,
                  ns: usize,
                  out: *mut f64,
                  no: usize| {
            let g: Derivative = raw.lib.functions.get_directional_derivative;
            raw.call(|_, c| unsafe { g(c, unknowns, nu, knowns, nk, seed, ns, out, no) })
        };
        let (u, k) = (fmu.real_output(), fmu.real_input());
        let (seed, mut out) = ([1.0, 1.0], [f64::NAN; 2]);
        let function = "fmi3GetDirectionalDerivative";
        let provides = fmu
            .md
            .co_simulation
            .as_ref()
            .is_some_and(|c| c.provides_directional_derivative);
        if !provides {
            // Not declared (the hardware's sample-and-hold parts): refused, saying why.
            let before = raw.state_bytes();
            raw.refused(
                dd(&u, 1, &k, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1),
                function,
                &["not supported", "providesDirectionalDerivative"],
            );
            assert!(raw.state_bytes() == before, "{}", fmu.id);
            raw.ok(raw.step(1e-3), "fmi3DoStep");
            continue;
        }
        raw.ok(
            dd(&u, 1, &k, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1),
            "a good call",
        );
        assert!(out[0].is_finite());
        let before = raw.state_bytes();
        raw.refused(
            dd(&u, 1, &k, 1, seed.as_ptr(), 2, out.as_mut_ptr(), 1),
            function,
            &["nSeed", "nKnowns"],
        );
        raw.refused(
            dd(&u, 1, &k, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 2),
            function,
            &["nSensitivity", "nUnknowns"],
        );
        raw.refused(
            dd(null(), 1, &k, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1),
            function,
            &["unknowns", "NULL"],
        );
        raw.refused(
            dd(&u, 1, null(), 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1),
            function,
            &["knowns", "NULL"],
        );
        raw.refused(
            dd(&u, 1, &k, 1, null(), 1, out.as_mut_ptr(), 1),
            function,
            &["seed", "NULL"],
        );
        raw.refused(
            dd(&u, 1, &k, 1, seed.as_ptr(), 1, null_mut(), 1),
            function,
            &["sensitivity", "NULL"],
        );
        let time = fmu.time_vr();
        raw.refused(
            dd(&u, 1, &time, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1),
            function,
            &[&time.to_string(), "time"],
        );
        let unknown = fmu.unknown_vr();
        raw.refused(
            dd(&unknown, 1, &k, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1),
            function,
            &["unknown", &unknown.to_string()],
        );
        assert!(
            raw.state_bytes() == before,
            "{}: a refused call changed the instance",
            fmu.id
        );
        raw.ok(raw.step(1e-3), "fmi3DoStep");
        report("directional derivatives", &fmu, raw.calls.get());
    }
}

/// The plant's Model Exchange vectors and out-pointers: wrong lengths, NULL arrays and
/// flags, non-finite states and times.
#[test]
fn model_exchange_vectors_and_out_pointers_are_checked() {
    let fmus = fmus();
    let fmu = fmus
        .iter()
        .find(|f| f.model_exchange())
        .expect("a Model Exchange FMU");
    let raw = fmu.in_state(ME, S::ContinuousTimeMode).unwrap();
    let (nx, ni) = (fmu.continuous_states(), fmu.md.number_of_event_indicators);
    let before = raw.state_bytes();
    for (function, right, argument) in [
        (F::GetContinuousStates, nx, "nContinuousStates"),
        (F::GetContinuousStateDerivatives, nx, "nContinuousStates"),
        (F::GetNominalsOfContinuousStates, nx, "nContinuousStates"),
        (F::GetEventIndicators, ni, "nEventIndicators"),
    ] {
        for n in [0, right - 1, right + 1] {
            raw.refused(
                raw.vector(function, n, false).0,
                function.name(),
                &[argument, &n.to_string()],
            );
        }
        raw.refused(
            raw.vector(function, right, true).0,
            function.name(),
            &["NULL"],
        );
        let (s, x) = raw.vector(function, right, false);
        raw.ok(s, function.name());
        assert!(
            x.iter().all(|v| v.is_finite()),
            "{}: {x:?}",
            function.name()
        );
    }
    let (_, x) = raw.vector(F::GetContinuousStates, nx, false);
    let set = |x: &[f64], n: usize| {
        raw.call(|_, c| unsafe { (raw.me().set_continuous_states)(c, x.as_ptr(), n) })
    };
    let name = "fmi3SetContinuousStates";
    let longer: Vec<f64> = x.iter().copied().chain([0.0]).collect();
    raw.refused(set(&longer, nx + 1), name, &["nContinuousStates"]);
    raw.refused(set(&x, nx - 1), name, &["nContinuousStates"]);
    raw.refused(
        raw.call(|_, c| unsafe { (raw.me().set_continuous_states)(c, null(), nx) }),
        name,
        &["NULL"],
    );
    for bad in [f64::NAN, f64::INFINITY] {
        let mut y = x.clone();
        y[1] = bad;
        raw.refused(set(&y, nx), name, &["finite"]);
    }
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        raw.refused(
            raw.call(|_, c| unsafe { (raw.me().set_time)(c, t) }),
            "fmi3SetTime",
            &["time", "finite"],
        );
    }
    for (function, g) in [
        (
            "fmi3GetNumberOfContinuousStates",
            raw.me().get_number_of_continuous_states,
        ),
        (
            "fmi3GetNumberOfEventIndicators",
            raw.me().get_number_of_event_indicators,
        ),
    ] {
        raw.refused(
            raw.call(|_, c| unsafe { g(c, null_mut()) }),
            function,
            &["NULL"],
        );
    }
    let mut flag = 7u8;
    let completed = |enter: *mut u8, terminate: *mut u8| {
        raw.call(|_, c| unsafe { (raw.me().completed_integrator_step)(c, 1, enter, terminate) })
    };
    raw.refused(
        completed(null_mut(), &mut flag),
        "fmi3CompletedIntegratorStep",
        &["enterEventMode", "NULL"],
    );
    raw.refused(
        completed(&mut flag, null_mut()),
        "fmi3CompletedIntegratorStep",
        &["terminateSimulation", "NULL"],
    );
    assert!(
        raw.state_bytes() == before,
        "a refused call changed the instance"
    );
    raw.ok(raw.enter_event_mode(), "fmi3EnterEventMode");
    let before = raw.state_bytes();
    for (k, argument) in [
        "discreteStatesNeedUpdate",
        "terminateSimulation",
        "nominalsOfContinuousStatesChanged",
        "valuesOfContinuousStatesChanged",
        "nextEventTimeDefined",
        "nextEventTime",
    ]
    .into_iter()
    .enumerate()
    {
        let mut flags = [7u8; 5];
        let mut next = f64::NAN;
        let p: Vec<*mut u8> = flags
            .iter_mut()
            .enumerate()
            .map(|(i, f)| if i == k { null_mut() } else { f as *mut u8 })
            .collect();
        let next_ptr = if k == 5 {
            null_mut()
        } else {
            &mut next as *mut f64
        };
        let s = raw.call(|_, c| unsafe {
            (raw.me().update_discrete_states)(c, p[0], p[1], p[2], p[3], p[4], next_ptr)
        });
        raw.refused(s, "fmi3UpdateDiscreteStates", &[argument, "NULL"]);
    }
    assert!(
        raw.state_bytes() == before,
        "a refused event update changed the instance"
    );
    raw.ok(raw.update_discrete_states().0, "fmi3UpdateDiscreteStates");
    raw.ok(
        raw.enter_continuous_time_mode(),
        "fmi3EnterContinuousTimeMode",
    );
    raw.ok(
        raw.completed_integrator_step(),
        "fmi3CompletedIntegratorStep",
    );
    report("Model Exchange arguments", fmu, raw.calls.get());
}

// ---------------------------------------------------------------- instantiation

#[test]
fn instantiation_is_refused_with_the_reason() {
    let all = fmus();
    for (k, fmu) in all.iter().enumerate() {
        let env = LogEnv::new();
        let other = &all[(k + 1) % all.len()].token;
        let (name, token) = (c"x".as_ptr(), fmu.token.as_ptr());
        let mut calls = 0;
        let mut expect_null =
            |interface: Interface, name, token, event_mode_used, words: &[&str]| {
                let c = instantiate(
                    fmu,
                    interface,
                    name,
                    token,
                    event_mode_used,
                    env.environment(),
                    true,
                );
                calls += 1;
                assert!(c.is_null(), "{}: instantiated despite {words:?}", fmu.id);
                let function = match interface {
                    CS => "fmi3InstantiateCoSimulation",
                    ME => "fmi3InstantiateModelExchange",
                };
                let log = env.take();
                assert!(
                    log.iter().any(|m| m.status == ERROR
                        && m.text.contains(function)
                        && words
                            .iter()
                            .all(|w| m.text.to_lowercase().contains(&w.to_lowercase()))),
                    "{}: {words:?} not in {log:?}",
                    fmu.id
                );
            };
        for interface in fmu.interfaces().iter().copied() {
            expect_null(interface, null(), token, 0, &["instanceName", "NULL"]);
            expect_null(
                interface,
                c"".as_ptr(),
                token,
                0,
                &["instanceName", "empty"],
            );
            expect_null(interface, name, null(), 0, &["instantiationToken", "NULL"]);
            expect_null(
                interface,
                name,
                other.as_ptr(),
                0,
                &["instantiationToken", "does not match"],
            );
            expect_null(
                interface,
                name,
                c"".as_ptr(),
                0,
                &["instantiationToken", "does not match"],
            );
        }
        for event_mode_used in [1, 2, 255] {
            expect_null(
                CS,
                name,
                token,
                event_mode_used,
                &["eventModeUsed", "hasEventMode"],
            );
        }
        if !fmu.model_exchange() {
            expect_null(ME, name, token, 0, &[fmu.id, "Co-Simulation FMU only"]);
        }
        // SAFETY: export_fmi3!'s signature; valid strings, NULL callbacks.
        let c = unsafe {
            let se: ScheduledFn = fmu.lib.symbol("fmi3InstantiateScheduledExecution").unwrap();
            let log: Fmi3LogMessageFn = twr_import_log3;
            se(
                name,
                token,
                null(),
                0,
                0,
                env.environment(),
                Some(log),
                null(),
                null(),
                null(),
            )
        };
        assert!(c.is_null());
        let log = env.take();
        assert!(
            log.iter().any(|m| m.status == ERROR
                && m.text.contains("fmi3InstantiateScheduledExecution")
                && m.text.contains("not Scheduled Execution")),
            "{}: {log:?}",
            fmu.id
        );
        // Valid arguments without a logger and without an environment: an instance that
        // refuses a bad call silently and runs.
        let c = instantiate(fmu, CS, name, token, 0, null_mut(), false);
        assert!(!c.is_null(), "{}: no logger is allowed", fmu.id);
        let f = &fmu.lib.functions;
        let (mut e, mut t, mut r, mut last) = (0u8, 0u8, 0u8, 0.0);
        // SAFETY: a live instance, valid out-pointers; freed once.
        unsafe {
            assert_eq!(
                (f.exit_initialization_mode)(c),
                ERROR,
                "refused without a logger"
            );
            assert_eq!((f.enter_initialization_mode)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!((f.exit_initialization_mode)(c), OK);
            assert_eq!(
                (f.do_step)(c, 0.0, 1e-3, 1, &mut e, &mut t, &mut r, &mut last),
                OK
            );
            assert_eq!((f.terminate)(c), OK);
            (f.free_instance)(c);
        }
        assert!(env.take().is_empty());
        report("instantiation", fmu, calls + 7);
    }
}

// ---------------------------------------------------------------- FMU states

#[test]
fn fmu_state_misuse_is_refused_and_changes_nothing() {
    let all = fmus();
    for (k, fmu) in all.iter().enumerate() {
        let raw = fmu.in_state(CS, S::StepComplete).unwrap();
        raw.ok(raw.step(1e-3), "a step");
        let other = all[(k + 1) % all.len()]
            .in_state(CS, S::StepComplete)
            .unwrap();
        let twin = fmu.in_state(CS, S::StepComplete).unwrap();
        twin.ok(twin.step(1e-3), "the twin's step");
        let before = raw.state_bytes();
        let (s, mut own) = raw.get_state();
        raw.ok(s, "fmi3GetFMUState");
        // Pointers this instance did not hand out: a local, another FMU's, a twin's, a
        // freed one. None is dereferenced.
        let mut local = 0u64;
        let (_, mut foreign) = other.get_state();
        let (_, mut twins) = twin.get_state();
        let (_, mut freed) = raw.get_state();
        let stale = freed;
        raw.ok(raw.free_state(&mut freed), "fmi3FreeFMUState");
        assert!(freed.is_null(), "fmi3FreeFMUState sets the pointer to NULL");
        let local_ptr = (&mut local as *mut u64).cast::<c_void>();
        for (what, p) in [
            ("a local", local_ptr),
            ("another FMU's", foreign),
            ("a twin's", twins),
            ("a freed one", stale),
        ] {
            let words = ["FMUState", "not created by this instance"];
            raw.refused(raw.set_state(p), "fmi3SetFMUState", &words);
            let mut n = 0usize;
            let s = raw.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, p, &mut n) });
            raw.refused(s, "fmi3SerializedFMUStateSize", &words);
            let mut b = vec![0u8; 4096];
            let s =
                raw.call(|f, c| unsafe { (f.serialize_fmu_state)(c, p, b.as_mut_ptr(), b.len()) });
            raw.refused(s, "fmi3SerializeFMUState", &words);
            let mut q = p;
            raw.refused(raw.free_state(&mut q), "fmi3FreeFMUState", &words);
            assert_eq!(q, p, "{what}: a refused free changed the pointer");
        }
        assert_eq!(local, 0, "a foreign pointer was written through");
        // Out-pointers and buffers.
        raw.refused(
            raw.call(|f, c| unsafe { (f.get_fmu_state)(c, null_mut()) }),
            "fmi3GetFMUState",
            &["FMUState", "NULL"],
        );
        let mut size = 0usize;
        raw.ok(
            raw.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, own, &mut size) }),
            "size",
        );
        raw.refused(
            raw.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, own, null_mut()) }),
            "fmi3SerializedFMUStateSize",
            &["size", "NULL"],
        );
        let mut buffer = vec![0u8; size];
        let serialize = |p: *mut u8, n: usize| {
            raw.call(|f, c| unsafe { (f.serialize_fmu_state)(c, own, p, n) })
        };
        raw.refused(
            serialize(buffer.as_mut_ptr(), size - 1),
            "fmi3SerializeFMUState",
            &[
                "size",
                &(size - 1).to_string(),
                "fmi3SerializedFMUStateSize",
            ],
        );
        raw.refused(
            serialize(buffer.as_mut_ptr(), 0),
            "fmi3SerializeFMUState",
            &["size", "0"],
        );
        raw.refused(
            serialize(null_mut(), size),
            "fmi3SerializeFMUState",
            &["serializedState", "NULL"],
        );
        raw.ok(
            serialize(buffer.as_mut_ptr(), size),
            "fmi3SerializeFMUState",
        );
        assert!(
            buffer == before,
            "{}: the saved state serializes as the instance did",
            fmu.id
        );
        // Bytes: truncated, corrupted, another FMU's, NULL.
        let function = "fmi3DeserializeFMUState";
        for n in [0, 7, 8, 12, 20, payload_start(&buffer), size - 8, size - 1] {
            raw.refused(
                raw.deserialize(&buffer[..n]).0,
                function,
                &["serializedState"],
            );
        }
        let mut longer = buffer.clone();
        longer.push(0);
        raw.refused(raw.deserialize(&longer).0, function, &["serializedState"]);
        for at in [0, 9, payload_start(&buffer) + 3, size - 1] {
            let mut corrupted = buffer.clone();
            corrupted[at] ^= 0x20;
            raw.refused(raw.deserialize(&corrupted).0, function, &[]);
        }
        let foreign_bytes = other.state_bytes();
        raw.refused(raw.deserialize(&foreign_bytes).0, function, &["another"]);
        raw.refused(
            raw.call(|f, c| unsafe { (f.deserialize_fmu_state)(c, null(), size, &mut freed) }),
            function,
            &["serializedState", "NULL"],
        );
        raw.refused(
            raw.call(|f, c| unsafe {
                (f.deserialize_fmu_state)(c, buffer.as_ptr(), size, null_mut())
            }),
            function,
            &["FMUState", "NULL"],
        );
        // A state whose calling-sequence state FMI 3.0 does not have, sealed correctly.
        let mut canceled = buffer.clone();
        let at = payload_start(&canceled) + 1;
        canceled[at] = S::StepCanceled as u8;
        reseal(&mut canceled);
        let s = raw.restore_bytes(&canceled);
        let log = raw.take_log();
        assert_eq!(
            s, ERROR,
            "{}: restored a state FMI 3.0 has no name for; log: {log:?}",
            fmu.id
        );
        assert!(
            log.iter()
                .any(|m| m.status == ERROR && m.text.starts_with("fmi3")),
            "{log:?}"
        );
        if fmu.model_exchange() {
            // A Co-Simulation state into a Model Exchange instance.
            let me = fmu.in_state(ME, S::EventMode).unwrap();
            let s = me.restore_bytes(&buffer);
            me.refused(s, "fmi3SetFMUState", &["Co-Simulation", "Model Exchange"]);
            raw.calls.set(raw.calls.get() + me.calls.get());
        }
        assert!(
            raw.state_bytes() == before,
            "{}: a refused FMU-state call changed the instance",
            fmu.id
        );
        // NULL and a pointer to NULL: nothing to free.
        raw.ok(
            raw.call(|f, c| unsafe { (f.free_fmu_state)(c, null_mut()) }),
            "fmi3FreeFMUState(NULL)",
        );
        raw.ok(raw.free_state(&mut freed), "fmi3FreeFMUState(&NULL)");
        // The good state still restores, and the run goes on as the twin's.
        raw.ok(raw.step(1e-3), "a step");
        raw.ok(raw.set_state(own), "fmi3SetFMUState");
        raw.time.set(1e-3);
        assert!(
            raw.state_bytes() == before,
            "{}: the restored state differs",
            fmu.id
        );
        raw.ok(raw.free_state(&mut own), "fmi3FreeFMUState");
        twin.ok(twin.step(1e-3), "the twin's step");
        raw.ok(raw.step(1e-3), "a step after the restore");
        assert!(
            raw.state_bytes() == twin.state_bytes(),
            "{}: the run differs from its twin's",
            fmu.id
        );
        other.ok(other.free_state(&mut foreign), "free");
        twin.ok(twin.free_state(&mut twins), "free");
        report(
            "FMU states",
            fmu,
            raw.calls.get() + other.calls.get() + twin.calls.get(),
        );
    }
}
