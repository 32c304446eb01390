//! The FMI 3.0 C ABI, generic over the model: every fmi3 function of Co-Simulation and
//! Model Exchange. [`crate::export_fmi3!`] instantiates them as `#[no_mangle]` symbols.
//!
//! The instance behind an `fmi3Instance` is the core's ([`twr_fmi_core::instance::Instance`],
//! in the core's busy-flagged component), as behind an `fmi2Component`, so both
//! standards compute the same numbers from the same code. What this layer adds is FMI
//! 3.0's: its calling-sequence table ([`crate::state_machine`]), its C types (arrays of
//! values with `nValues`, `bool` flags, out-parameters of fmi3DoStep), `time` and the
//! event indicators as variables, and enumerations read through fmi3GetInt64.
//!
//! Every entry checks its pointers before touching them, runs inside `catch_unwind`
//! (in the core's `guarded_call`), checks the calling sequence, and logs the reason of
//! every fmi3Error as `<function>: <variable or argument>: <reason>`.

use crate::state_machine::{Function, ValueType, state_name};
use crate::types::*;
use std::ffi::{CStr, c_char};
use twr_fmi_core::component::{
    Inner, Instantiation, c_str, display_name, free_component, get_strings, guarded_call,
    instantiate as instantiate_checked, out, set_categories, slice, slice_mut, strings_in,
};
use twr_fmi_core::errors::{self, CallError};
use twr_fmi_core::instance::{Instance, StepEnd};
use twr_fmi_core::logger::{LogSink, Logger};
use twr_fmi_core::state::Interface;
use twr_fmi_core::variable::{VarType, Variable};
use twr_fmi_core::{Model, Status};

/// FMI 3.0's message callback (environment, status, category, message): the message is
/// passed as it is, there is no format string; no instance name either (the importer's
/// environment pointer tells its instances apart).
#[derive(Debug)]
struct Fmi3Sink {
    environment: Fmi3InstanceEnvironment,
    log: Fmi3LogMessageCallback,
}

impl LogSink for Fmi3Sink {
    fn log(&self, status: Status, _instance_name: &CStr, category: &CStr, message: &CStr) {
        let Some(log) = self.log else {
            return;
        };
        // SAFETY: the importer's fmi3LogMessageCallback, with NUL-terminated strings that
        // outlive the call.
        unsafe {
            log(
                self.environment,
                status as i32,
                category.as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

fn boolean(b: bool) -> Fmi3Boolean {
    if b { FMI3_TRUE } else { FMI3_FALSE }
}

/// Runs `body` on the instance behind `c` if FMI 3.0's calling sequence allows `function`:
/// fmi3OK, or fmi3Error with the message logged.
unsafe fn call<M: Model>(
    c: Fmi3Instance,
    function: Function,
    body: impl FnOnce(&mut Inner<M>) -> Result<(), CallError>,
) -> Fmi3Status {
    let check = |instance: &Instance<M>| {
        let (interface, state) = (instance.interface(), instance.state());
        if function.allowed_in(interface, state) {
            Ok(())
        } else {
            Err(errors::not_allowed_by(
                "FMI 3.0",
                state_name(state),
                interface,
            ))
        }
    };
    // The shared instance words some reasons in FMI 2.0's terms: given in FMI 3.0's.
    let body = |comp: &mut Inner<M>| {
        body(comp)
            .map(|()| Status::Ok)
            .map_err(|e| in_fmi3_words(&e))
    };
    // SAFETY: this function's contract: `c` is NULL or an instance we returned.
    unsafe { guarded_call::<M>(c, function.name(), check, body) }.into()
}

/// A reason from the shared instance in FMI 3.0's words: its FMI 2.0 argument and
/// function names replaced by the FMI 3.0 ones.
fn in_fmi3_words(reason: &str) -> String {
    const WORDS: [(&str, &str); 6] = [
        ("argument `nx`", "argument `nContinuousStates`"),
        ("argument `ni`", "argument `nEventIndicators`"),
        ("argument `FMUstate`", "argument `FMUState`"),
        (
            "fmi2SetupExperiment, fmi3EnterInitializationMode",
            "fmi3EnterInitializationMode",
        ),
        ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
        ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ];
    WORDS
        .iter()
        .fold(reason.to_owned(), |r, (two, three)| r.replace(two, three))
}

/// A function the FMUs do not provide: fmi3Error with `why`.
///
/// # Safety
/// `c` must be NULL or an instance of this model (freed or not).
pub unsafe fn unsupported<M: Model>(c: Fmi3Instance, function: Function, why: &str) -> Fmi3Status {
    // SAFETY: forwarded.
    unsafe { call::<M>(c, function, |_| Err(errors::unsupported(why))) }
}

/// Why each function the FMUs do not provide is refused.
pub mod why {
    /// Clocks and their intervals and shifts.
    pub const NO_CLOCKS: &str = "this FMU declares no clocks";
    /// Configuration mode.
    pub const NO_STRUCTURAL_PARAMETERS: &str =
        "this FMU has no structural parameters: there is no configuration mode";
    /// fmi3GetAdjointDerivative.
    pub const NO_ADJOINT: &str = "providesAdjointDerivatives is false";
    /// fmi3GetOutputDerivatives.
    pub const NO_OUTPUT_DERIVATIVES: &str =
        "maxOutputDerivativeOrder is 0: outputs are held over each step";
    /// fmi3EnterStepMode, fmi3EnterEventMode in Co-Simulation.
    pub const NO_EVENT_MODE: &str = "hasEventMode is false: Co-Simulation without event mode \
         (the plant ends the step at a fall and reports terminateSimulation)";
    /// fmi3EvaluateDiscreteStates.
    pub const NO_DISCRETE_STATES: &str = "this FMU has no discrete states or clocks";
    /// Per-element dependencies.
    pub const NO_DEPENDENCIES: &str =
        "providesPerElementDependencies is false: the dependencies are in the modelDescription";
    /// Scheduled Execution.
    pub const NO_SCHEDULED_EXECUTION: &str =
        "this FMU provides Co-Simulation and Model Exchange, not Scheduled Execution";
}

/// fmi3GetVersion.
pub fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

/// The interface the instantiate functions create.
fn instantiate_common<M: Model>(
    instance_name: Fmi3String,
    token: Fmi3String,
    logging_on: Fmi3Boolean,
    environment: Fmi3InstanceEnvironment,
    log: Fmi3LogMessageCallback,
    interface: Interface,
    refused: Option<(&'static str, String)>,
) -> Fmi3Instance {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: NUL-terminated if non-null (FMI 3.0).
        let name = unsafe { c_str(instance_name) };
        let logger = Logger::new(
            Fmi3Sink { environment, log },
            display_name(name),
            logging_on != FMI3_FALSE,
        );
        let (function, interface) = match interface {
            Interface::CoSimulation => ("fmi3InstantiateCoSimulation", Ok(interface)),
            Interface::ModelExchange if M::MODEL_EXCHANGE => {
                ("fmi3InstantiateModelExchange", Ok(interface))
            }
            Interface::ModelExchange => (
                "fmi3InstantiateModelExchange",
                Err(errors::model_exchange_not_provided::<M>()),
            ),
        };
        let expected = crate::cached_instantiation_token::<M>();
        let request = Instantiation {
            function,
            instance_name: name,
            interface,
            token_argument: "instantiationToken",
            // SAFETY: NUL-terminated if non-null.
            token: unsafe { c_str(token) },
            expected_token: &expected,
            refused,
            state_names: Some(state_name),
        };
        instantiate_checked::<M>(logger, request)
    }));
    outcome.unwrap_or(std::ptr::null_mut())
}

/// fmi3InstantiateCoSimulation. NULL (after logging why, when a logger is given) for a
/// NULL or empty instance name, a foreign instantiation token, or `eventModeUsed`
/// (this FMU has no event mode). `earlyReturnAllowed` is accepted: the FMU never returns
/// early. The intermediate-update callback is never called (no intermediate update).
///
/// # Safety
/// Pointers must be NULL or valid as FMI 3.0 requires.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: Fmi3String,
    token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean,
    _required_intermediate: *const Fmi3ValueReference,
    _n_required_intermediate: usize,
    environment: Fmi3InstanceEnvironment,
    log: Fmi3LogMessageCallback,
    _intermediate_update: Fmi3IntermediateUpdateCallback,
) -> Fmi3Instance {
    instantiate_common::<M>(
        instance_name,
        token,
        logging_on,
        environment,
        log,
        Interface::CoSimulation,
        (event_mode_used != FMI3_FALSE)
            .then(|| ("eventModeUsed", errors::flag_refused(why::NO_EVENT_MODE))),
    )
}

/// fmi3InstantiateModelExchange: NULL (after logging why) for a model without Model
/// Exchange, and as fmi3InstantiateCoSimulation.
///
/// # Safety
/// Pointers must be NULL or valid as FMI 3.0 requires.
pub unsafe fn instantiate_model_exchange<M: Model>(
    instance_name: Fmi3String,
    token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    environment: Fmi3InstanceEnvironment,
    log: Fmi3LogMessageCallback,
) -> Fmi3Instance {
    instantiate_common::<M>(
        instance_name,
        token,
        logging_on,
        environment,
        log,
        Interface::ModelExchange,
        None,
    )
}

/// fmi3InstantiateScheduledExecution: NULL, logged (not provided).
///
/// # Safety
/// Pointers must be NULL or valid as FMI 3.0 requires.
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    instance_name: Fmi3String,
    environment: Fmi3InstanceEnvironment,
    log: Fmi3LogMessageCallback,
) -> Fmi3Instance {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: NUL-terminated if non-null.
        let name = unsafe { c_str(instance_name) }
            .map(|n| n.to_owned())
            .unwrap_or_else(|| c"?".to_owned());
        Logger::new(Fmi3Sink { environment, log }, name, false).error(&format!(
            "fmi3InstantiateScheduledExecution: {}",
            errors::unsupported(why::NO_SCHEDULED_EXECUTION)
        ));
    });
    std::ptr::null_mut()
}

/// fmi3FreeInstance: frees the instance and any FMU states the importer did not free.
///
/// # Safety
/// `c` must be NULL or an instance of this model not yet freed.
pub unsafe fn free_instance<M: Model>(c: Fmi3Instance) {
    // SAFETY: forwarded.
    unsafe { free_component::<M>(c, Function::FreeInstance.name()) }
}

/// fmi3SetDebugLogging.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n_categories: usize,
    categories: *const Fmi3String,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice`/`c_str` each pointer.
    unsafe {
        call::<M>(c, Function::SetDebugLogging, |comp| {
            set_categories(comp, logging_on != FMI3_FALSE, categories, n_categories)?;
            Ok(())
        })
    }
}

/// fmi3EnterInitializationMode: the experiment (FMI 2.0's fmi2SetupExperiment) and the
/// change of state in one call; a refused experiment leaves the instance Instantiated.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: Fmi3Instance,
    tolerance_defined: Fmi3Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi3Boolean,
    stop_time: f64,
) -> Fmi3Status {
    // SAFETY: `call` checks the component.
    unsafe {
        call::<M>(c, Function::EnterInitializationMode, |comp| {
            comp.instance.setup_experiment(
                (tolerance_defined != FMI3_FALSE).then_some(tolerance),
                start_time,
                (stop_time_defined != FMI3_FALSE).then_some(stop_time),
            )?;
            comp.instance.enter_initialization_mode();
            Ok(())
        })
    }
}

/// fmi3ExitInitializationMode: fails with the model's message on impossible parameters,
/// leaving the instance in Initialization Mode.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn exit_initialization_mode<M: Model>(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: `call` checks the component.
    unsafe {
        call::<M>(c, Function::ExitInitializationMode, |comp| {
            comp.instance.exit_initialization_mode()?;
            Ok(())
        })
    }
}

/// A function that only changes the state (fmi3Terminate, fmi3Reset, mode changes).
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn transition<M: Model>(c: Fmi3Instance, function: Function) -> Fmi3Status {
    // SAFETY: `call` checks the component.
    unsafe {
        call::<M>(c, function, |comp| {
            let i = &mut comp.instance;
            match function {
                Function::Terminate => i.terminate(),
                Function::Reset => i.reset(),
                Function::EnterEventMode => i.enter_event_mode(),
                Function::EnterContinuousTimeMode => i.enter_continuous_time_mode(),
                other => unreachable!("{} is not a transition", other.name()),
            }
            Ok(())
        })
    }
}

// ------------------------------------------------------------------ variables

/// What a value reference names in FMI 3.0: a variable of the table, `time`, or an event
/// indicator.
enum Target {
    Table(&'static Variable),
    Time,
    Indicator(usize),
}

fn target<M: Model>(vr: u32) -> Result<Target, CallError> {
    let variables = M::variables();
    let time = crate::time_vr::<M>();
    if let Some(v) = variables.get(vr as usize) {
        Ok(Target::Table(v))
    } else if vr == time {
        Ok(Target::Time)
    } else if vr > time && ((vr - time - 1) as usize) < M::EVENT_INDICATORS {
        Ok(Target::Indicator((vr - time - 1) as usize))
    } else {
        Err(errors::unknown_value_reference(
            vr,
            variables.len() + 1 + M::EVENT_INDICATORS,
        ))
    }
}

/// A variable's FMI 3.0 type, as its get/set functions name it.
fn type_of(t: &Target) -> ValueType {
    match t {
        Target::Time | Target::Indicator(_) => ValueType::Float64,
        Target::Table(v) => match v.ty {
            VarType::Real { .. } => ValueType::Float64,
            VarType::Integer { .. } => ValueType::Int32,
            // FMI 3.0 reads and writes enumerations as Int64.
            VarType::Enumeration(_) => ValueType::Int64,
            VarType::Boolean => ValueType::Boolean,
            VarType::String => ValueType::String,
        },
    }
}

fn name_of<M: Model>(t: &Target) -> String {
    match t {
        Target::Table(v) => v.name.to_owned(),
        Target::Time => "time".to_owned(),
        Target::Indicator(i) => M::EVENT_INDICATOR_VARIABLES
            .get(*i)
            .map_or_else(|| format!("event indicator {i}"), |(n, _)| (*n).to_owned()),
    }
}

/// Checks that every vr names a variable of type `ty` (no arrays: `nValues` must equal
/// `nValueReferences`); returns whether any is `time` or an event indicator.
fn typed<M: Model>(vrs: &[u32], n_values: usize, ty: ValueType) -> Result<bool, CallError> {
    if n_values != vrs.len() {
        return Err(errors::bad_argument(
            "nValues",
            n_values,
            &format!(
                "must equal nValueReferences = {}: every variable of this FMU is a scalar",
                vrs.len()
            ),
        ));
    }
    let mut extra = false;
    for &vr in vrs {
        let t = target::<M>(vr)?;
        let actual = type_of(&t);
        if actual != ty {
            let hint = match (actual, ty) {
                (ValueType::Int64, ValueType::Int32) => {
                    " (FMI 3.0 reads and writes enumerations with fmi3GetInt64/fmi3SetInt64)"
                }
                _ => "",
            };
            let actual = if matches!(actual, ValueType::Int64) {
                "an Enumeration (Int64)".to_owned()
            } else {
                ["a ", actual.name()].concat()
            };
            return Err(errors::wrong_value_type(
                &name_of::<M>(&t),
                vr,
                &actual,
                ty.name(),
                hint,
            ));
        }
        extra |= !matches!(t, Target::Table(_));
    }
    Ok(extra)
}

/// fmi3GetFloat64: the table's Real variables, `time` and the event indicators.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn get_float64<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::Get(ValueType::Float64), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            let extra = typed::<M>(vrs, n_values, ValueType::Float64)?;
            let out = slice_mut(values, nvr, "values")?;
            if !extra {
                comp.instance.get_real(vrs, out)?;
                return Ok(());
            }
            let mut indicators = vec![0.0; M::EVENT_INDICATORS];
            let mut indicators_read = false;
            for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
                match target::<M>(vr)? {
                    Target::Table(_) => comp.instance.get_real(&[vr], std::slice::from_mut(o))?,
                    Target::Time => *o = comp.instance.time(),
                    Target::Indicator(i) => {
                        if !indicators_read {
                            comp.instance.get_event_indicators(&mut indicators)?;
                            indicators_read = true;
                        }
                        *o = indicators[i];
                    }
                }
            }
            Ok(())
        })
    }
}

/// The vrs to set must be the table's (time and event indicators are not settable).
fn settable_targets<M: Model>(vrs: &[u32]) -> Result<(), CallError> {
    for &vr in vrs {
        match target::<M>(vr)? {
            Target::Table(_) => {}
            Target::Time => {
                return Err(errors::time_not_settable(vr));
            }
            t @ Target::Indicator(_) => {
                return Err(errors::indicator_not_settable(&name_of::<M>(&t), vr));
            }
        }
    }
    Ok(())
}

/// fmi3SetFloat64: rejects NaN, ±Inf and values outside [min, max]; nothing is written
/// if any value is rejected.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_float64<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice` the pointers.
    unsafe {
        call::<M>(c, Function::Set(ValueType::Float64), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values, ValueType::Float64)?;
            settable_targets::<M>(vrs)?;
            comp.instance.set_real(vrs, slice(values, nvr, "values")?)?;
            Ok(())
        })
    }
}

/// fmi3GetInt32 (Integer variables) and fmi3GetInt64 (enumerations).
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn get_integers<M: Model, T: From<i32>>(
    c: Fmi3Instance,
    ty: ValueType,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut T,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::Get(ty), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values, ty)?;
            let out = slice_mut(values, nvr, "values")?;
            for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
                let mut x = 0;
                comp.instance
                    .get_integer(&[vr], std::slice::from_mut(&mut x))?;
                *o = T::from(x);
            }
            Ok(())
        })
    }
}

/// fmi3SetInt32 (Integer variables) and fmi3SetInt64 (enumerations: the item's value).
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_integers<M: Model, T: Copy + Into<i64>>(
    c: Fmi3Instance,
    ty: ValueType,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const T,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice` the pointers.
    unsafe {
        call::<M>(c, Function::Set(ty), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values, ty)?;
            let raw = slice(values, nvr, "values")?;
            let mut narrowed = Vec::with_capacity(raw.len());
            for (&vr, &x) in vrs.iter().zip(raw) {
                let x: i64 = x.into();
                let v = &M::variables()[vr as usize];
                narrowed.push(i32::try_from(x).map_err(|_| {
                    format!(
                        "variable `{}` (vr {vr}): {x} is not one of its values (they fit in 32 bits)",
                        v.name
                    )
                })?);
            }
            comp.instance.set_integer(vrs, &narrowed)?;
            Ok(())
        })
    }
}

/// fmi3GetBoolean.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn get_boolean<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3Boolean,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::Get(ValueType::Boolean), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values, ValueType::Boolean)?;
            let out = slice_mut(values, nvr, "values")?;
            comp.instance.get_boolean_as(vrs, out, boolean)?;
            Ok(())
        })
    }
}

/// fmi3SetBoolean (any nonzero byte is true).
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_boolean<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3Boolean,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice` the pointers.
    unsafe {
        call::<M>(c, Function::Set(ValueType::Boolean), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values, ValueType::Boolean)?;
            let flags: Vec<bool> = slice(values, nvr, "values")?
                .iter()
                .map(|&b| b != FMI3_FALSE)
                .collect();
            comp.instance.set_boolean(vrs, &flags)?;
            Ok(())
        })
    }
}

/// fmi3GetString: the strings stay valid until the next call on this instance.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn get_string<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3String,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::Get(ValueType::String), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values, ValueType::String)?;
            get_strings(comp, vrs, slice_mut(values, nvr, "values")?)?;
            Ok(())
        })
    }
}

/// fmi3SetString: NULL and non-UTF-8 strings are rejected.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_string<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3String,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice`/`c_str` the pointers.
    unsafe {
        call::<M>(c, Function::Set(ValueType::String), |comp| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values, ValueType::String)?;
            let strings = strings_in(slice(values, nvr, "values")?);
            comp.instance.set_string(vrs, &strings)?;
            Ok(())
        })
    }
}

/// A get or set of a type no variable of this FMU has (Float32, the small and unsigned
/// integers, Binary, Clock): fmi3OK for no value references (and `nValues` 0), otherwise
/// fmi3Error naming the count or the first variable and its type. `n_values` is `None`
/// for the clock functions, which have no `nValues`.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn absent_type<M: Model>(
    c: Fmi3Instance,
    function: Function,
    ty: ValueType,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    n_values: Option<usize>,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice` the pointer.
    unsafe {
        call::<M>(c, function, |_| {
            let vrs = slice(vr, nvr, "valueReferences")?;
            typed::<M>(vrs, n_values.unwrap_or(vrs.len()), ty)?;
            Ok(())
        })
    }
}

// ------------------------------------------------------------------ FMU states

/// fmi3GetFMUState.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn get_fmu_state<M: Model>(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    // SAFETY: `call` checks the component, the core the slot.
    unsafe { call::<M>(c, Function::GetFmuState, |comp| comp.get_fmu_state(state)) }
}

/// fmi3SetFMUState: only a state of this instance's interface, in a state FMI 3.0 has
/// (deserialized bytes may hold FMI 2.0's StepCanceled, from which no fmi3 function but
/// fmi3FreeInstance would lead out): otherwise refused, the instance unchanged.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
    // SAFETY: `call` checks the component; `saved` admits only our own states.
    unsafe {
        call::<M>(c, Function::SetFmuState, |comp| {
            let before = comp.instance.snapshot();
            comp.set_fmu_state(state)?;
            let (interface, restored) = (comp.instance.interface(), comp.instance.state());
            if !crate::state_machine::states(interface).contains(&restored) {
                comp.instance.restore(&before)?;
                return Err(errors::state_never_in(
                    "FMI 3.0",
                    state_name(restored),
                    interface,
                ));
            }
            Ok(())
        })
    }
}

/// fmi3FreeFMUState: frees `*state` and sets it to NULL; NULL is a no-op.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    // SAFETY: `call` checks the component, `release` the pointer.
    unsafe { call::<M>(c, Function::FreeFmuState, |comp| comp.free_fmu_state(state)) }
}

/// fmi3SerializedFMUStateSize.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    size: *mut usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice_mut` the pointer.
    unsafe {
        call::<M>(c, Function::SerializedFmuStateSize, |comp| {
            comp.serialized_fmu_state_size(state, size)
        })
    }
}

/// fmi3SerializeFMUState: the same bytes as fmi2SerializeFMUstate (magic, format, the
/// model's guid, payload, checksum), so a state saved through either standard restores
/// through the other.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    serialized: *mut Fmi3Byte,
    size: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice_mut` the buffer.
    unsafe {
        call::<M>(c, Function::SerializeFmuState, |comp| {
            comp.serialize_fmu_state(state, serialized, size)
        })
    }
}

/// fmi3DeserializeFMUState: rejects truncated, corrupted or foreign bytes.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi3Instance,
    serialized: *const Fmi3Byte,
    size: usize,
    state: *mut Fmi3FmuState,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, the core the bytes and the slot.
    unsafe {
        call::<M>(c, Function::DeserializeFmuState, |comp| {
            comp.deserialize_fmu_state(serialized, size, state)
        })
    }
}

// ------------------------------------------------------------------ Co-Simulation

/// fmi3DoStep. A run that ends inside the step (the robot fell, lifted off or slipped)
/// returns fmi3OK with `terminateSimulation` and `lastSuccessfulTime` the moment it ended
/// (logged under logEvents); the importer then calls fmi3Terminate. `eventHandlingNeeded`
/// and `earlyReturn` are always false.
///
/// # Safety
/// FMI 3.0 pointer rules.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: Fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice_mut` each out-pointer before the step.
    unsafe {
        call::<M>(c, Function::DoStep, |comp| {
            let event = out(event_handling_needed, "eventHandlingNeeded")?;
            let terminate = out(terminate_simulation, "terminateSimulation")?;
            let early = out(early_return, "earlyReturn")?;
            let last = out(last_successful_time, "lastSuccessfulTime")?;
            let end = comp
                .instance
                .step(current_communication_point, communication_step_size)?;
            *event = FMI3_FALSE;
            *early = FMI3_FALSE;
            *last = comp.instance.time();
            *terminate = match end {
                StepEnd::Complete => FMI3_FALSE,
                StepEnd::Ended { time, reason } => {
                    comp.instance.logger.event(&format!(
                        "fmi3DoStep: the run ends at t = {time} s (terminateSimulation): {reason}"
                    ));
                    FMI3_TRUE
                }
            };
            Ok(())
        })
    }
}

// ------------------------------------------------------------------ Model Exchange

/// fmi3GetContinuousStateDerivatives, fmi3GetEventIndicators, fmi3GetContinuousStates,
/// fmi3GetNominalsOfContinuousStates: `n` must be the model's count.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn get_vector<M: Model>(
    c: Fmi3Instance,
    function: Function,
    values: *mut f64,
    n: usize,
) -> Fmi3Status {
    let argument = match function {
        Function::GetContinuousStateDerivatives => "derivatives",
        Function::GetEventIndicators => "eventIndicators",
        Function::GetContinuousStates => "continuousStates",
        _ => "nominals",
    };
    // SAFETY: `call` checks the component, `slice_mut` the pointer.
    unsafe {
        call::<M>(c, function, |comp| {
            let out = slice_mut(values, n, argument)?;
            let i = &mut comp.instance;
            match function {
                Function::GetContinuousStateDerivatives => i.get_derivatives(out),
                Function::GetEventIndicators => i.get_event_indicators(out),
                Function::GetContinuousStates => i.get_continuous_states(out),
                _ => i.get_nominals(out),
            }
        })
    }
}

/// fmi3GetNumberOfEventIndicators and fmi3GetNumberOfContinuousStates.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn get_count<M: Model>(
    c: Fmi3Instance,
    function: Function,
    n: *mut usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice_mut` the pointer.
    unsafe {
        call::<M>(c, function, |comp| {
            let out = out(n, "n")?;
            *out = match function {
                Function::GetNumberOfEventIndicators => M::EVENT_INDICATORS,
                _ => comp.instance.continuous_state_count(),
            };
            Ok(())
        })
    }
}

/// fmi3SetTime.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_time<M: Model>(c: Fmi3Instance, time: f64) -> Fmi3Status {
    // SAFETY: `call` checks the component.
    unsafe { call::<M>(c, Function::SetTime, |comp| comp.instance.set_time(time)) }
}

/// fmi3SetContinuousStates.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn set_continuous_states<M: Model>(
    c: Fmi3Instance,
    x: *const f64,
    nx: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice` the pointer.
    unsafe {
        call::<M>(c, Function::SetContinuousStates, |comp| {
            (comp.instance).set_continuous_states(slice(x, nx, "continuousStates")?)
        })
    }
}

/// fmi3CompletedIntegratorStep: never asks for an event or the end.
///
/// # Safety
/// FMI 3.0 pointer rules.
pub unsafe fn completed_integrator_step<M: Model>(
    c: Fmi3Instance,
    _no_set_fmu_state_prior: Fmi3Boolean,
    enter_event_mode: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::CompletedIntegratorStep, |comp| {
            comp.completed_integrator_step(enter_event_mode, terminate_simulation, boolean)
        })
    }
}

/// fmi3UpdateDiscreteStates: the model's event update (no time events, no further
/// iteration).
///
/// # Safety
/// FMI 3.0 pointer rules.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    c: Fmi3Instance,
    discrete_states_need_update: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    nominals_changed: *mut Fmi3Boolean,
    values_changed: *mut Fmi3Boolean,
    next_event_time_defined: *mut Fmi3Boolean,
    next_event_time: *mut f64,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice_mut` each pointer before the update.
    unsafe {
        call::<M>(c, Function::UpdateDiscreteStates, |comp| {
            let again = out(discrete_states_need_update, "discreteStatesNeedUpdate")?;
            let terminate = out(terminate_simulation, "terminateSimulation")?;
            let nominals = out(nominals_changed, "nominalsOfContinuousStatesChanged")?;
            let values = out(values_changed, "valuesOfContinuousStatesChanged")?;
            let defined = out(next_event_time_defined, "nextEventTimeDefined")?;
            let next = out(next_event_time, "nextEventTime")?;
            let event = comp.instance.new_discrete_states()?;
            *again = FMI3_FALSE;
            *terminate = boolean(event.terminate);
            *nominals = FMI3_FALSE;
            *values = boolean(event.states_changed);
            *defined = FMI3_FALSE;
            *next = 0.0;
            Ok(())
        })
    }
}

/// fmi3GetDirectionalDerivative: `nSeed` must equal `nKnowns`, `nSensitivity` `nUnknowns`.
///
/// # Safety
/// FMI 3.0 pointer rules.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Model>(
    c: Fmi3Instance,
    unknowns: *const Fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const Fmi3ValueReference,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> Fmi3Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` each pointer.
    unsafe {
        call::<M>(c, Function::GetDirectionalDerivative, |comp| {
            if n_seed != n_knowns {
                return Err(errors::bad_argument(
                    "nSeed",
                    n_seed,
                    &format!("must equal nKnowns = {n_knowns}: the variables are scalars"),
                ));
            }
            if n_sensitivity != n_unknowns {
                return Err(errors::bad_argument(
                    "nSensitivity",
                    n_sensitivity,
                    &format!("must equal nUnknowns = {n_unknowns}: the variables are scalars"),
                ));
            }
            let unknown = slice(unknowns, n_unknowns, "unknowns")?;
            let known = slice(knowns, n_knowns, "knowns")?;
            for &vr in unknown.iter().chain(known) {
                if !matches!(target::<M>(vr)?, Target::Table(_)) {
                    return Err(errors::no_derivative_of(vr));
                }
            }
            let seed = slice(seed, n_knowns, "seed")?;
            let out = slice_mut(sensitivity, n_unknowns, "sensitivity")?;
            comp.instance
                .directional_derivative(unknown, known, seed, out)?;
            Ok(())
        })
    }
}
