//! Shared by the `abi_*` tests: every registered FMU loaded from its cargo-built library,
//! raw instances driven through `Fmi2Library::functions` with our own callbacks (the
//! importer's C logger shim forwarding into a message list), and the ways to bring an
//! instance into every state of the FMI 2.0 Co-Simulation state machine.
#![allow(dead_code)]

use std::cell::Cell;
use std::ffi::{CStr, CString, c_char, c_int};
use std::sync::Arc;

use twr_fmi2::state_machine::{Function, MachineState};
use twr_fmi2::types::{
    FMI2_FALSE, FMI2_TRUE, Fmi2CallbackFunctions, Fmi2Component, Fmi2EventInfo, Fmi2FmuState,
    Fmi2Status, Fmi2Type, Fmi2TypeRaw,
};
use twr_import::ModelDescription;
use twr_import::model_description::{BaseType, Causality, ScalarVariable};
use twr_import::{Fmi2Functions, Fmi2Library, Fmi2MeFunctions, built_library};
use twr_pack::registry::{REGISTRY, RegistryEntry};

/// `fmi2StatusKind` values as they cross the ABI.
pub const KIND_DO_STEP_STATUS: c_int = 0;
pub const KIND_LAST_SUCCESSFUL_TIME: c_int = 2;
pub const KIND_TERMINATED: c_int = 3;

/// One message the FMU logged.
#[derive(Clone, Debug)]
pub struct Msg {
    pub status: c_int,
    pub category: String,
    pub text: String,
}

/// The messages of one raw instance: twr-import's collector (the importer's own logger
/// shim and sink).
pub struct LogEnv {
    collector: twr_import::LogCollector,
}

impl LogEnv {
    pub fn new() -> Box<LogEnv> {
        Box::new(LogEnv {
            collector: twr_import::LogCollector::new(),
        })
    }
    pub fn take(&self) -> Vec<Msg> {
        self.collector
            .take()
            .into_iter()
            .map(|m| Msg {
                status: m.status_raw,
                category: m.category,
                text: m.message,
            })
            .collect()
    }
    /// The environment pointer the collector's loggers expect (for FMI 3.0's
    /// `instanceEnvironment`, with `twr_import::fmi3::twr_import_log3` as the logger).
    pub fn environment(&self) -> *mut std::ffi::c_void {
        self.collector.callbacks().component_environment
    }
    pub fn texts(&self) -> Vec<String> {
        let messages = self.collector.messages();
        let messages = messages.lock().unwrap();
        messages.iter().map(|m| m.message.clone()).collect()
    }
}

/// Callbacks with the importer's logger and the C allocator, environment `env`.
pub fn callbacks(env: &LogEnv) -> Fmi2CallbackFunctions {
    env.collector.callbacks()
}

/// One registered FMU, loaded.
pub struct Fmu {
    pub entry: RegistryEntry,
    pub lib: Arc<Fmi2Library>,
    pub md: ModelDescription,
}

impl Fmu {
    pub fn id(&self) -> &'static str {
        self.entry.model_identifier
    }
    pub fn f(&self) -> &Fmi2Functions {
        &self.lib.functions
    }

    pub fn is_plant(&self) -> bool {
        self.id() == "TwrPlant"
    }
    pub fn var(&self, name: &str) -> &ScalarVariable {
        self.md
            .find(name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.id()))
    }
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).value_reference
    }
    pub fn vars(&self) -> &[ScalarVariable] {
        &self.md.variables
    }
    /// The first variable of `base` with `causality`, if any.
    pub fn first(&self, base: BaseType, causality: Causality) -> Option<&ScalarVariable> {
        self.vars()
            .iter()
            .find(|v| v.kind.base_type() == base && v.causality == causality)
    }
    /// A Real input (plant: T; controllers: x_dot).
    pub fn real_input(&self) -> u32 {
        self.first(BaseType::Real, Causality::Input)
            .unwrap()
            .value_reference
    }
    /// A Real output (plant: x; controllers: T).
    pub fn real_output(&self) -> u32 {
        self.first(BaseType::Real, Causality::Output)
            .unwrap()
            .value_reference
    }
    /// An unknown value reference (one past the last).
    pub fn unknown_vr(&self) -> u32 {
        self.vars().len() as u32
    }

    /// A new Co-Simulation instance with our logger.
    pub fn instance(&self, name: &str) -> Raw {
        Raw::new(self, name, &self.md.guid).expect("fmi2Instantiate failed")
    }

    /// A new Model Exchange instance (of the plant) brought into `state`; Error only by
    /// restoring a serialized state whose state byte was edited; Fatal never (`None`: no
    /// call leads there and no saved state can hold it).
    pub fn in_model_exchange_state(&self, state: MachineState) -> Option<Raw> {
        let i = Raw::new_model_exchange(self, &format!("{}-me-{}", self.id(), state.name()))
            .expect("fmi2Instantiate (Model Exchange)");
        match state {
            MachineState::Instantiated => {}
            MachineState::InitializationMode => i.init_mode(),
            MachineState::EventMode => i.start(),
            MachineState::ContinuousTimeMode => i.start_continuous(),
            MachineState::Terminated => {
                i.start_continuous();
                assert_eq!(i.terminate(), Fmi2Status::Ok, "{}", i.log_text());
            }
            MachineState::Fatal => {
                i.start_continuous();
                if i.forge_state(MachineState::Fatal) != Fmi2Status::Ok {
                    return None;
                }
            }
            forged => {
                i.start_continuous();
                assert_eq!(i.forge_state(forged), Fmi2Status::Ok, "{}", i.log_text());
            }
        }
        i.take_log();
        Some(i)
    }

    /// A new instance brought into `state`, or `None` if this FMU cannot reach it.
    /// The plant reaches StepFailed with a real fall (stop_on_fall) and Error with a
    /// failing integration; the controllers never end a step early nor fail inside the
    /// model, so those states (and StepCanceled, never entered by a synchronous doStep)
    /// are reached by restoring a serialized FMU state whose state byte was edited
    /// (checksum recomputed): the only door into them.
    pub fn in_state(&self, state: MachineState) -> Option<Raw> {
        let i = self.instance(&format!("{}-{}", self.id(), state.name()));
        match state {
            MachineState::Instantiated => {}
            MachineState::InitializationMode => i.init_mode(),
            MachineState::StepComplete => i.start(),
            MachineState::Terminated => {
                i.start();
                assert_eq!(i.do_step(0.0, 1e-3), Fmi2Status::Ok);
                assert_eq!(i.terminate(), Fmi2Status::Ok);
            }
            MachineState::StepFailed if self.is_plant() => {
                i.set_real(self.vr("theta0"), 1.5);
                i.start();
                assert_eq!(i.do_step(0.0, 2.0), Fmi2Status::Discard, "the plant falls");
            }
            MachineState::Error if self.is_plant() => {
                i.plant_into_error();
            }
            MachineState::Fatal => {
                i.start();
                if i.forge_state(MachineState::Fatal) != Fmi2Status::Ok {
                    return None;
                }
            }
            forged => {
                i.start();
                assert_eq!(i.forge_state(forged), Fmi2Status::Ok, "{}", i.log_text());
            }
        }
        i.take_log();
        Some(i)
    }
}

/// Every registered FMU, from the libraries cargo built.
pub fn fmus() -> Vec<Fmu> {
    REGISTRY
        .iter()
        .map(|entry| {
            let path = built_library(entry.lib_name).unwrap_or_else(|| {
                panic!("build the FMUs first: cargo build -p {}", entry.package())
            });
            let lib = Arc::new(Fmi2Library::load(&path).unwrap());
            let md = lib
                .artifacts(entry.model_identifier)
                .unwrap()
                .model_description;
            Fmu {
                entry: *entry,
                lib,
                md: ModelDescription::parse(&md).unwrap(),
            }
        })
        .collect()
}

/// The status from its C value (a value outside the enum fails the test).
pub fn st(raw: c_int) -> Fmi2Status {
    Fmi2Status::from_raw(raw).unwrap_or_else(|| panic!("status {raw} is not an fmi2Status"))
}

/// A raw instance: every call goes through the library's function pointers and is
/// counted; messages land in `env`. Freed on drop.
pub struct Raw {
    pub lib: Arc<Fmi2Library>,
    pub c: Fmi2Component,
    pub env: Box<LogEnv>,
    _callbacks: Box<Fmi2CallbackFunctions>,
    pub calls: Cell<usize>,
    pub time: Cell<f64>,
    guid: CString,
}

impl Raw {
    /// fmi2Instantiate (Co-Simulation, resource location `file:///tmp`).
    pub fn new(fmu: &Fmu, name: &str, guid: &str) -> Result<Raw, Vec<Msg>> {
        Self::new_as(fmu, name, guid, Fmi2Type::CoSimulation as Fmi2TypeRaw)
    }

    /// fmi2Instantiate for Model Exchange.
    pub fn new_model_exchange(fmu: &Fmu, name: &str) -> Result<Raw, Vec<Msg>> {
        Self::new_as(
            fmu,
            name,
            &fmu.md.guid,
            Fmi2Type::ModelExchange as Fmi2TypeRaw,
        )
    }

    /// fmi2Instantiate with any fmuType.
    pub fn new_as(
        fmu: &Fmu,
        name: &str,
        guid: &str,
        fmu_type: Fmi2TypeRaw,
    ) -> Result<Raw, Vec<Msg>> {
        let env = LogEnv::new();
        let callbacks = Box::new(callbacks(&env));
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            (fmu.f().instantiate)(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                c"file:///tmp".as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        if c.is_null() {
            return Err(env.take());
        }
        Ok(Raw {
            lib: Arc::clone(&fmu.lib),
            c,
            env,
            _callbacks: callbacks,
            calls: Cell::new(1),
            time: Cell::new(0.0),
            guid,
        })
    }

    pub fn f(&self) -> &Fmi2Functions {
        &self.lib.functions
    }

    /// The Model Exchange functions (the plant's library has them).
    pub fn me(&self) -> &Fmi2MeFunctions {
        self.lib
            .model_exchange
            .as_ref()
            .expect("a Model Exchange library")
    }

    /// Runs one raw Model Exchange call and counts it.
    pub fn call_me<R>(&self, body: impl FnOnce(&Fmi2MeFunctions, Fmi2Component) -> R) -> R {
        self.calls.set(self.calls.get() + 1);
        body(self.me(), self.c)
    }

    pub fn enter_event_mode(&self) -> Fmi2Status {
        st(self.call_me(|f, c| unsafe { (f.enter_event_mode)(c) }))
    }
    pub fn enter_continuous_time_mode(&self) -> Fmi2Status {
        st(self.call_me(|f, c| unsafe { (f.enter_continuous_time_mode)(c) }))
    }
    pub fn new_discrete_states(&self) -> (Fmi2Status, Fmi2EventInfo) {
        let mut info = Fmi2EventInfo::default();
        let s = st(self.call_me(|f, c| unsafe { (f.new_discrete_states)(c, &mut info) }));
        (s, info)
    }
    pub fn completed_integrator_step(&self) -> Fmi2Status {
        let (mut e, mut t) = (0, 0);
        st(self
            .call_me(|f, c| unsafe { (f.completed_integrator_step)(c, FMI2_TRUE, &mut e, &mut t) }))
    }
    pub fn set_time(&self, t: f64) -> Fmi2Status {
        st(self.call_me(|f, c| unsafe { (f.set_time)(c, t) }))
    }
    pub fn set_states(&self, x: &[f64]) -> Fmi2Status {
        st(self.call_me(|f, c| unsafe { (f.set_continuous_states)(c, x.as_ptr(), x.len()) }))
    }
    pub fn states(&self, n: usize) -> (Fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = st(self.call_me(|f, c| unsafe { (f.get_continuous_states)(c, x.as_mut_ptr(), n) }));
        (s, x)
    }
    pub fn derivatives(&self, n: usize) -> (Fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = st(self.call_me(|f, c| unsafe { (f.get_derivatives)(c, x.as_mut_ptr(), n) }));
        (s, x)
    }
    pub fn event_indicators(&self, n: usize) -> (Fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = st(self.call_me(|f, c| unsafe { (f.get_event_indicators)(c, x.as_mut_ptr(), n) }));
        (s, x)
    }
    pub fn nominals(&self, n: usize) -> (Fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = st(self.call_me(|f, c| unsafe {
            (f.get_nominals_of_continuous_states)(c, x.as_mut_ptr(), n)
        }));
        (s, x)
    }
    /// fmi2GetDirectionalDerivative of `unknown` along `seed` over `known`.
    pub fn directional(
        &self,
        unknown: &[u32],
        known: &[u32],
        seed: &[f64],
    ) -> (Fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; unknown.len()];
        let s = st(self.call(|f, c| unsafe {
            (f.get_directional_derivative)(
                c,
                unknown.as_ptr(),
                unknown.len(),
                known.as_ptr(),
                known.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        }));
        (s, out)
    }
    /// Model Exchange: initialized, the first event handled, in Continuous-Time Mode.
    pub fn start_continuous(&self) {
        self.start();
        let (s, info) = self.new_discrete_states();
        assert_eq!(s, Fmi2Status::Ok, "{}", self.log_text());
        assert_eq!(info.terminate_simulation, FMI2_FALSE);
        assert_eq!(self.enter_continuous_time_mode(), Fmi2Status::Ok);
    }

    /// The Model Exchange state this instance is in, found by probing with calls that
    /// have no effect, each allowed in a known set of states.
    pub fn probe_model_exchange(&self) -> &'static str {
        let mut vr = 0u32;
        let mut x = 0.0;
        let readable = st(self.call(|f, c| unsafe { (f.get_real)(c, &mut vr, 0, &mut x) }));
        let nominals = self.nominals(5).0;
        let settable =
            st(self.call(|f, c| unsafe { (f.set_real)(c, std::ptr::null(), 0, std::ptr::null()) }));
        let continuous = self.completed_integrator_step();
        self.take_log();
        use Fmi2Status::{Error as E, Ok as K};
        match (readable, nominals, settable, continuous) {
            (E, K, K, E) => "Instantiated",
            (K, E, K, E) => "InitializationMode",
            (K, K, K, E) => "EventMode",
            (K, K, K, K) => "ContinuousTimeMode",
            (K, K, E, E) => "Terminated|Error",
            (E, E, E, E) => "Fatal",
            other => panic!("no Model Exchange state answers {other:?}"),
        }
    }

    /// Runs one raw call and counts it.
    pub fn call<R>(&self, body: impl FnOnce(&Fmi2Functions, Fmi2Component) -> R) -> R {
        self.calls.set(self.calls.get() + 1);
        body(&self.lib.functions, self.c)
    }

    pub fn take_log(&self) -> Vec<Msg> {
        self.env.take()
    }

    pub fn log_text(&self) -> String {
        self.env.texts().join(" | ")
    }

    /// Asserts that `status` is fmi2Error and that exactly the messages logged since the
    /// last check include an error naming `function` and containing every word of `words`
    /// (case-insensitive).
    #[track_caller]
    pub fn refused(&self, status: Fmi2Status, function: &str, words: &[&str]) {
        let log = self.take_log();
        assert_eq!(
            status,
            Fmi2Status::Error,
            "{function} should be refused; log: {log:?}"
        );
        let hit = log.iter().any(|m| {
            let lower = m.text.to_lowercase();
            m.status == Fmi2Status::Error as c_int
                && m.text.contains(function)
                && words.iter().all(|w| lower.contains(&w.to_lowercase()))
        });
        assert!(
            hit,
            "{function}: no error message naming it and containing {words:?}; log: {log:?}"
        );
    }

    /// Asserts fmi2OK and that no error was logged.
    #[track_caller]
    pub fn ok(&self, status: Fmi2Status, what: &str) {
        let log = self.take_log();
        assert_eq!(status, Fmi2Status::Ok, "{what}; log: {log:?}");
        assert!(
            log.iter().all(|m| m.status != Fmi2Status::Error as c_int),
            "{what}: errors logged: {log:?}"
        );
    }

    pub fn setup(&self) -> Fmi2Status {
        st(self
            .call(|f, c| unsafe { (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0) }))
    }
    pub fn enter(&self) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.enter_initialization_mode)(c) }))
    }
    pub fn exit(&self) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.exit_initialization_mode)(c) }))
    }
    pub fn terminate(&self) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.terminate)(c) }))
    }
    pub fn reset(&self) -> Fmi2Status {
        self.time.set(0.0);
        st(self.call(|f, c| unsafe { (f.reset)(c) }))
    }
    /// setupExperiment + enterInitializationMode, asserting fmi2OK.
    pub fn init_mode(&self) {
        assert_eq!(self.setup(), Fmi2Status::Ok, "{}", self.log_text());
        assert_eq!(self.enter(), Fmi2Status::Ok, "{}", self.log_text());
    }
    /// Up to StepComplete at t = 0, asserting fmi2OK.
    pub fn start(&self) {
        self.init_mode();
        assert_eq!(self.exit(), Fmi2Status::Ok, "{}", self.log_text());
        self.time.set(0.0);
    }

    /// fmi2DoStep; the tracked time advances on fmi2OK.
    pub fn do_step(&self, t: f64, h: f64) -> Fmi2Status {
        let s = st(self.call(|f, c| unsafe { (f.do_step)(c, t, h, FMI2_TRUE) }));
        if s == Fmi2Status::Ok {
            self.time.set(t + h);
        }
        s
    }
    /// fmi2DoStep from the tracked time.
    pub fn step(&self, h: f64) -> Fmi2Status {
        self.do_step(self.time.get(), h)
    }

    pub fn set_real(&self, vr: u32, v: f64) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.set_real)(c, &vr, 1, &v) }))
    }
    pub fn get_real(&self, vr: u32) -> (Fmi2Status, f64) {
        let mut v = f64::from_bits(0x7ff8_dead_beef_0001);
        let s = st(self.call(|f, c| unsafe { (f.get_real)(c, &vr, 1, &mut v) }));
        (s, v)
    }
    pub fn set_integer(&self, vr: u32, v: i32) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.set_integer)(c, &vr, 1, &v) }))
    }
    pub fn get_integer(&self, vr: u32) -> (Fmi2Status, i32) {
        let mut v = i32::MIN + 7;
        let s = st(self.call(|f, c| unsafe { (f.get_integer)(c, &vr, 1, &mut v) }));
        (s, v)
    }
    pub fn set_boolean(&self, vr: u32, v: i32) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.set_boolean)(c, &vr, 1, &v) }))
    }
    pub fn get_boolean(&self, vr: u32) -> (Fmi2Status, i32) {
        let mut v = -77;
        let s = st(self.call(|f, c| unsafe { (f.get_boolean)(c, &vr, 1, &mut v) }));
        (s, v)
    }
    pub fn set_string_ptr(&self, vr: u32, p: *const c_char) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.set_string)(c, &vr, 1, &p) }))
    }
    pub fn get_string(&self, vr: u32) -> (Fmi2Status, Option<String>) {
        let mut p: *const c_char = std::ptr::null();
        let s = st(self.call(|f, c| unsafe { (f.get_string)(c, &vr, 1, &mut p) }));
        let v = (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned());
        (s, v)
    }
    pub fn boolean_status(&self, kind: c_int) -> (Fmi2Status, i32) {
        let mut v = -77;
        let s = st(self.call(|f, c| unsafe { (f.get_boolean_status)(c, kind, &mut v) }));
        (s, v)
    }
    pub fn real_status(&self, kind: c_int) -> (Fmi2Status, f64) {
        let mut v = f64::NAN;
        let s = st(self.call(|f, c| unsafe { (f.get_real_status)(c, kind, &mut v) }));
        (s, v)
    }

    /// fmi2GetFMUstate into a new state (NULL slot), or NULL on failure.
    pub fn get_state(&self) -> (Fmi2Status, Fmi2FmuState) {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        let r = st(self.call(|f, c| unsafe { (f.get_fmu_state)(c, &mut s) }));
        (r, s)
    }
    pub fn set_state(&self, s: Fmi2FmuState) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.set_fmu_state)(c, s) }))
    }
    pub fn free_state(&self, s: &mut Fmi2FmuState) -> Fmi2Status {
        st(self.call(|f, c| unsafe { (f.free_fmu_state)(c, s) }))
    }
    /// Size + serialize of `s`, asserting fmi2OK.
    pub fn serialize(&self, s: Fmi2FmuState) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(
            st(self.call(|f, c| unsafe { (f.serialized_fmu_state_size)(c, s, &mut n) })),
            Fmi2Status::Ok,
            "{}",
            self.log_text()
        );
        let mut bytes = vec![0u8; n];
        assert_eq!(
            st(self.call(|f, c| unsafe {
                (f.serialize_fmu_state)(c, s, bytes.as_mut_ptr().cast(), n)
            })),
            Fmi2Status::Ok,
            "{}",
            self.log_text()
        );
        bytes
    }
    /// The current state serialized (the temporary FMU state is freed).
    pub fn state_bytes(&self) -> Vec<u8> {
        let (r, mut s) = self.get_state();
        assert_eq!(r, Fmi2Status::Ok, "{}", self.log_text());
        let bytes = self.serialize(s);
        assert_eq!(self.free_state(&mut s), Fmi2Status::Ok);
        bytes
    }
    /// fmi2DeSerializeFMUstate into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (Fmi2Status, Fmi2FmuState) {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        let r = st(self.call(|f, c| unsafe {
            (f.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut s)
        }));
        (r, s)
    }
    /// Deserializes `bytes` and restores them; frees the FMU state.
    pub fn restore_bytes(&self, bytes: &[u8]) -> Fmi2Status {
        let (r, mut s) = self.deserialize(bytes);
        if r != Fmi2Status::Ok {
            return r;
        }
        let r = self.set_state(s);
        assert_eq!(self.free_state(&mut s), Fmi2Status::Ok);
        r
    }

    /// Restores the current state with its calling-sequence state byte replaced by
    /// `state` (the payload checksum is recomputed).
    pub fn forge_state(&self, state: MachineState) -> Fmi2Status {
        let mut bytes = self.state_bytes();
        // The payload starts with the interface byte, then the state byte.
        let at = payload_start(&bytes) + 1;
        bytes[at] = state as u8;
        reseal(&mut bytes);
        self.restore_bytes(&bytes)
    }

    /// The plant into state Error through a doStep that fails inside the model: a start
    /// speed so large that the integrator's state overflows to non-finite values.
    pub fn plant_into_error(&self) {
        let vr = self
            .lib
            .artifacts("TwrPlant")
            .map(|a| ModelDescription::parse(&a.model_description).unwrap())
            .unwrap();
        let x_dot0 = vr.find("theta_dot0").unwrap().value_reference;
        let stop = vr.find("stop_on_fall").unwrap().value_reference;
        // Finite outputs at the start (1e300 would make E infinite, refused at exit), then
        // an integration that cannot keep up (too many steps).
        assert_eq!(
            self.set_real(x_dot0, 1e150),
            Fmi2Status::Ok,
            "{}",
            self.log_text()
        );
        assert_eq!(self.set_boolean(stop, FMI2_FALSE), Fmi2Status::Ok);
        self.start();
        self.take_log();
        let s = self.do_step(0.0, 1.0);
        let log = self.take_log();
        assert_eq!(s, Fmi2Status::Error, "the integration must fail: {log:?}");
        assert!(log.iter().any(|m| m.text.contains("fmi2DoStep")), "{log:?}");
    }

    /// The state this instance is in, found by probing (each probe is a call allowed in
    /// exactly the states it tests, with no effect).
    pub fn probe(&self) -> &'static str {
        let mut vr = 0u32;
        let mut x = 0.0;
        let readable = st(self.call(|f, c| unsafe { (f.get_real)(c, &mut vr, 0, &mut x) }));
        let status = self.boolean_status(KIND_TERMINATED).0;
        let settable =
            st(self.call(|f, c| unsafe { (f.set_real)(c, std::ptr::null(), 0, std::ptr::null()) }));
        self.take_log();
        match (readable, status, settable) {
            (Fmi2Status::Error, _, Fmi2Status::Ok) => "Instantiated",
            (Fmi2Status::Ok, Fmi2Status::Error, Fmi2Status::Ok) => "InitializationMode",
            (Fmi2Status::Ok, Fmi2Status::Ok, Fmi2Status::Ok) => "StepComplete",
            (Fmi2Status::Ok, Fmi2Status::Ok, Fmi2Status::Error) => "StepFailed|Terminated",
            (Fmi2Status::Ok, Fmi2Status::Error, Fmi2Status::Error) => "Error|StepCanceled",
            (Fmi2Status::Error, Fmi2Status::Error, Fmi2Status::Error) => "Fatal",
            other => panic!("no state answers {other:?}"),
        }
    }

    pub fn guid(&self) -> &CStr {
        &self.guid
    }
}

impl Drop for Raw {
    fn drop(&mut self) {
        // SAFETY: live component, freed once.
        unsafe { (self.lib.functions.free_instance)(self.c) };
    }
}

/// Where the payload starts in serialized state bytes: magic (8), format (4), guid
/// (u64 length + bytes), payload length (8).
pub fn payload_start(bytes: &[u8]) -> usize {
    let guid_len = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
    20 + guid_len + 8
}

/// Recomputes the FNV-1a checksum at the end of serialized state bytes.
pub fn reseal(bytes: &mut [u8]) {
    let start = payload_start(bytes);
    let end = bytes.len() - 8;
    let sum = twr_fmi_core::bytes::fnv1a(twr_fmi_core::bytes::FNV_OFFSET, &bytes[start..end]);
    bytes[end..].copy_from_slice(&sum.to_le_bytes());
}

/// Every function that takes an instance, with the states FMI 2.0 §4.2.4 (table of the
/// Co-Simulation calling sequence) allows it in, written independently of
/// `twr_fmi2::state_machine`. Columns: Instantiated, InitializationMode, StepComplete,
/// StepFailed, StepCanceled, Terminated, Error, Fatal (stepInProgress never exists: doStep
/// is synchronous; start/end has no instance).
pub const SPEC: &[(Function, [u8; 8])] = {
    use Function as F;
    //           Inst Init Comp Fail Canc Term Err  Fatal
    &[
        (F::SetDebugLogging, [1, 1, 1, 1, 1, 1, 1, 0]),
        // The spec allows nothing in Fatal; we accept fmi2FreeInstance (see DEVIATIONS).
        (F::FreeInstance, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::SetupExperiment, [1, 0, 0, 0, 0, 0, 0, 0]),
        (F::EnterInitializationMode, [1, 0, 0, 0, 0, 0, 0, 0]),
        (F::ExitInitializationMode, [0, 1, 0, 0, 0, 0, 0, 0]),
        (F::Terminate, [0, 0, 1, 1, 0, 0, 0, 0]),
        (F::Reset, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::GetReal, [0, 1, 1, 1, 1, 1, 1, 0]),
        (F::GetInteger, [0, 1, 1, 1, 1, 1, 1, 0]),
        (F::GetBoolean, [0, 1, 1, 1, 1, 1, 1, 0]),
        (F::GetString, [0, 1, 1, 1, 1, 1, 1, 0]),
        (F::SetReal, [1, 1, 1, 0, 0, 0, 0, 0]),
        (F::SetInteger, [1, 1, 1, 0, 0, 0, 0, 0]),
        (F::SetBoolean, [1, 1, 1, 0, 0, 0, 0, 0]),
        (F::SetString, [1, 1, 1, 0, 0, 0, 0, 0]),
        (F::GetFmuState, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::SetFmuState, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::FreeFmuState, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::SerializedFmuStateSize, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::SerializeFmuState, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::DeSerializeFmuState, [1, 1, 1, 1, 1, 1, 1, 0]),
        (F::GetDirectionalDerivative, [0, 1, 1, 1, 1, 1, 1, 0]),
        (F::SetRealInputDerivatives, [1, 1, 1, 0, 0, 0, 0, 0]),
        (F::GetRealOutputDerivatives, [0, 0, 1, 1, 1, 1, 1, 0]),
        (F::DoStep, [0, 0, 1, 0, 0, 0, 0, 0]),
        // Only in stepInProgress, which a synchronous doStep never enters.
        (F::CancelStep, [0, 0, 0, 0, 0, 0, 0, 0]),
        (F::GetStatus, [0, 0, 1, 1, 0, 1, 0, 0]),
        (F::GetRealStatus, [0, 0, 1, 1, 0, 1, 0, 0]),
        (F::GetIntegerStatus, [0, 0, 1, 1, 0, 1, 0, 0]),
        (F::GetBooleanStatus, [0, 0, 1, 1, 0, 1, 0, 0]),
        (F::GetStringStatus, [0, 0, 1, 1, 0, 1, 0, 0]),
    ]
};

/// Where our table knowingly differs from the spec: (function, state, why).
pub const DEVIATIONS: &[(Function, MachineState, &str)] = &[(
    Function::FreeInstance,
    MachineState::Fatal,
    "fmi2FreeInstance is accepted in every state so that no instance can leak",
)];

/// Calls `function` on `raw` with valid arguments (so that only the state can make it
/// fail) and returns the status. `FreeInstance` is not callable here.
pub fn call_valid(fmu: &Fmu, raw: &Raw, function: Function) -> Fmi2Status {
    let input = fmu.real_input();
    let output = fmu.real_output();
    let int_vr = fmu
        .first(BaseType::Integer, Causality::Parameter)
        .map(|v| v.value_reference);
    let bool_vr = fmu
        .vars()
        .iter()
        .find(|v| v.kind.base_type() == BaseType::Boolean)
        .map(|v| v.value_reference);
    let string_vr = fmu
        .vars()
        .iter()
        .find(|v| v.kind.base_type() == BaseType::String)
        .map(|v| v.value_reference);
    let order: i32 = 1;
    use Function as F;
    match function {
        F::SetDebugLogging => {
            let cats = [c"logEvents".as_ptr()];
            st(raw.call(|f, c| unsafe { (f.set_debug_logging)(c, FMI2_TRUE, 1, cats.as_ptr()) }))
        }
        F::FreeInstance => panic!("not here"),
        F::SetupExperiment => raw.setup(),
        F::EnterInitializationMode => raw.enter(),
        F::ExitInitializationMode => raw.exit(),
        F::Terminate => raw.terminate(),
        F::Reset => raw.reset(),
        F::GetReal => raw.get_real(output).0,
        F::GetInteger => match int_vr {
            Some(vr) => raw.get_integer(vr).0,
            None => st(raw.call(|f, c| unsafe {
                (f.get_integer)(c, std::ptr::null(), 0, std::ptr::null_mut())
            })),
        },
        F::GetBoolean => match bool_vr {
            Some(vr) => raw.get_boolean(vr).0,
            None => st(raw.call(|f, c| unsafe {
                (f.get_boolean)(c, std::ptr::null(), 0, std::ptr::null_mut())
            })),
        },
        F::GetString => match string_vr {
            Some(vr) => raw.get_string(vr).0,
            None => {
                let mut p: *const c_char = std::ptr::null();
                st(raw.call(|f, c| unsafe { (f.get_string)(c, std::ptr::null(), 0, &mut p) }))
            }
        },
        F::SetReal => raw.set_real(input, 0.0),
        F::SetInteger => match int_vr {
            Some(vr) => raw.set_integer(vr, 1),
            None => st(raw
                .call(|f, c| unsafe { (f.set_integer)(c, std::ptr::null(), 0, std::ptr::null()) })),
        },
        F::SetBoolean => match bool_vr {
            Some(vr) => raw.set_boolean(vr, FMI2_FALSE),
            None => st(raw
                .call(|f, c| unsafe { (f.set_boolean)(c, std::ptr::null(), 0, std::ptr::null()) })),
        },
        F::SetString => match string_vr {
            Some(vr) => raw.set_string_ptr(vr, c"0 0; 1 0".as_ptr()),
            None => st(raw
                .call(|f, c| unsafe { (f.set_string)(c, std::ptr::null(), 0, std::ptr::null()) })),
        },
        F::GetFmuState => {
            let (s, mut p) = raw.get_state();
            if !p.is_null() {
                raw.free_state(&mut p);
            }
            s
        }
        // Allowed in every live state: only called in Fatal, where the state check comes
        // before any argument is looked at.
        F::SetFmuState => raw.set_state(std::ptr::null_mut()),
        F::FreeFmuState => {
            let mut p: Fmi2FmuState = std::ptr::null_mut();
            raw.free_state(&mut p)
        }
        F::SerializedFmuStateSize => {
            let mut n = 0usize;
            st(raw.call(|f, c| unsafe {
                (f.serialized_fmu_state_size)(c, std::ptr::null_mut(), &mut n)
            }))
        }
        F::SerializeFmuState => {
            let mut b = [0u8; 4];
            st(raw.call(|f, c| unsafe {
                (f.serialize_fmu_state)(c, std::ptr::null_mut(), b.as_mut_ptr().cast(), 4)
            }))
        }
        F::DeSerializeFmuState => raw.deserialize(b"TWRFMUST").0,
        F::GetDirectionalDerivative => {
            let (known, unknown, dv) = (input, output, 1.0);
            let mut out = 0.0;
            st(raw.call(|f, c| unsafe {
                (f.get_directional_derivative)(c, &unknown, 1, &known, 1, &dv, &mut out)
            }))
        }
        F::SetRealInputDerivatives => {
            let v = 0.0;
            st(
                raw.call(|f, c| unsafe {
                    (f.set_real_input_derivatives)(c, &input, 1, &order, &v)
                }),
            )
        }
        F::GetRealOutputDerivatives => {
            let mut v = 0.0;
            st(raw.call(|f, c| unsafe {
                (f.get_real_output_derivatives)(c, &output, 1, &order, &mut v)
            }))
        }
        F::DoStep => raw.step(1e-3),
        F::CancelStep => st(raw.call(|f, c| unsafe { (f.cancel_step)(c) })),
        F::GetStatus => {
            let mut v = 0;
            st(raw.call(|f, c| unsafe { (f.get_status)(c, KIND_DO_STEP_STATUS, &mut v) }))
        }
        F::GetRealStatus => raw.real_status(KIND_LAST_SUCCESSFUL_TIME).0,
        F::GetIntegerStatus => {
            let mut v = 0;
            st(raw.call(|f, c| unsafe { (f.get_integer_status)(c, KIND_TERMINATED, &mut v) }))
        }
        F::GetBooleanStatus => raw.boolean_status(KIND_TERMINATED).0,
        F::GetStringStatus => {
            let mut v: *const c_char = std::ptr::null();
            st(raw.call(|f, c| unsafe { (f.get_string_status)(c, KIND_TERMINATED, &mut v) }))
        }
        F::EnterEventMode => raw.enter_event_mode(),
        F::NewDiscreteStates => raw.new_discrete_states().0,
        F::EnterContinuousTimeMode => raw.enter_continuous_time_mode(),
        F::CompletedIntegratorStep => raw.completed_integrator_step(),
        F::SetTime => raw.set_time(0.0),
        F::SetContinuousStates => {
            let (_, x) = raw.states(fmu.md.derivatives.len());
            // Valid values even where the getter was refused (Instantiated).
            let x: Vec<f64> = x
                .iter()
                .map(|v| if v.is_finite() { *v } else { 0.0 })
                .collect();
            raw.take_log();
            raw.set_states(&x)
        }
        F::GetEventIndicators => raw.event_indicators(fmu.md.number_of_event_indicators).0,
        F::GetContinuousStates => raw.states(fmu.md.derivatives.len()).0,
        F::GetDerivatives => raw.derivatives(fmu.md.derivatives.len()).0,
        F::GetNominalsOfContinuousStates => raw.nominals(fmu.md.derivatives.len()).0,
    }
}

/// Every function that takes an instance, with the Model Exchange states FMI 2.0 §3.2.3
/// (table of the Model Exchange calling sequence) allows it in, written independently of
/// `twr_fmi2::state_machine`. Columns: Instantiated, InitializationMode, EventMode,
/// ContinuousTimeMode, Terminated, Error, Fatal. The Co-Simulation-only functions are
/// allowed nowhere.
pub const MODEL_EXCHANGE_SPEC: &[(Function, [u8; 7])] = {
    use Function as F;
    //           Inst Init Evnt Cont Term Err  Fatal
    &[
        (F::SetDebugLogging, [1, 1, 1, 1, 1, 1, 0]),
        (F::FreeInstance, [1, 1, 1, 1, 1, 1, 0]),
        (F::SetupExperiment, [1, 0, 0, 0, 0, 0, 0]),
        (F::EnterInitializationMode, [1, 0, 0, 0, 0, 0, 0]),
        (F::ExitInitializationMode, [0, 1, 0, 0, 0, 0, 0]),
        (F::Terminate, [0, 0, 1, 1, 0, 0, 0]),
        (F::Reset, [1, 1, 1, 1, 1, 1, 0]),
        (F::GetReal, [0, 1, 1, 1, 1, 1, 0]),
        (F::GetInteger, [0, 1, 1, 1, 1, 1, 0]),
        (F::GetBoolean, [0, 1, 1, 1, 1, 1, 0]),
        (F::GetString, [0, 1, 1, 1, 1, 1, 0]),
        (F::SetReal, [1, 1, 1, 1, 0, 0, 0]),
        (F::SetInteger, [1, 1, 1, 0, 0, 0, 0]),
        (F::SetBoolean, [1, 1, 1, 0, 0, 0, 0]),
        (F::SetString, [1, 1, 1, 0, 0, 0, 0]),
        (F::GetFmuState, [1, 1, 1, 1, 1, 1, 0]),
        (F::SetFmuState, [1, 1, 1, 1, 1, 1, 0]),
        (F::FreeFmuState, [1, 1, 1, 1, 1, 1, 0]),
        (F::SerializedFmuStateSize, [1, 1, 1, 1, 1, 1, 0]),
        (F::SerializeFmuState, [1, 1, 1, 1, 1, 1, 0]),
        (F::DeSerializeFmuState, [1, 1, 1, 1, 1, 1, 0]),
        (F::GetDirectionalDerivative, [0, 1, 1, 1, 1, 1, 0]),
        (F::SetRealInputDerivatives, [0, 0, 0, 0, 0, 0, 0]),
        (F::GetRealOutputDerivatives, [0, 0, 0, 0, 0, 0, 0]),
        (F::DoStep, [0, 0, 0, 0, 0, 0, 0]),
        (F::CancelStep, [0, 0, 0, 0, 0, 0, 0]),
        (F::GetStatus, [0, 0, 0, 0, 0, 0, 0]),
        (F::GetRealStatus, [0, 0, 0, 0, 0, 0, 0]),
        (F::GetIntegerStatus, [0, 0, 0, 0, 0, 0, 0]),
        (F::GetBooleanStatus, [0, 0, 0, 0, 0, 0, 0]),
        (F::GetStringStatus, [0, 0, 0, 0, 0, 0, 0]),
        (F::EnterEventMode, [0, 0, 1, 1, 0, 0, 0]),
        (F::NewDiscreteStates, [0, 0, 1, 0, 0, 0, 0]),
        (F::EnterContinuousTimeMode, [0, 0, 1, 0, 0, 0, 0]),
        (F::CompletedIntegratorStep, [0, 0, 0, 1, 0, 0, 0]),
        (F::SetTime, [0, 0, 1, 1, 0, 0, 0]),
        (F::SetContinuousStates, [0, 0, 0, 1, 0, 0, 0]),
        (F::GetEventIndicators, [0, 1, 1, 1, 1, 1, 0]),
        (F::GetContinuousStates, [0, 1, 1, 1, 1, 1, 0]),
        (F::GetDerivatives, [0, 0, 1, 1, 1, 1, 0]),
        (F::GetNominalsOfContinuousStates, [1, 0, 1, 1, 1, 1, 0]),
    ]
};

/// The Model Exchange states, in the columns of [`MODEL_EXCHANGE_SPEC`].
pub const MODEL_EXCHANGE_STATES: [MachineState; 7] = [
    MachineState::Instantiated,
    MachineState::InitializationMode,
    MachineState::EventMode,
    MachineState::ContinuousTimeMode,
    MachineState::Terminated,
    MachineState::Error,
    MachineState::Fatal,
];
