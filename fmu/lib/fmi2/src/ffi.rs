//! The FMI 2.0 entry points, generic over the model: every common, Co-Simulation and
//! Model Exchange fmi2 function. [`crate::export_fmi2!`] instantiates them as
//! `#[no_mangle]` symbols for one model type.
//!
//! Each converts its C arguments (pointers through the core's `slice`, `fmi2Boolean`s)
//! and runs the core's guarded call ([`twr_fmi_core::component::guarded_call`]: pointer
//! checks, `catch_unwind`, the message of every fmi2Error) with FMI 2.0's calling-sequence
//! table; what the call does is the core instance's.

use crate::state_machine::{Function, Interface, MachineState};
use crate::types::*;
use std::panic::catch_unwind;
use twr_fmi_core::component::{
    Inner, Instantiation, c_str, display_name, free_component, get_strings, guarded_call,
    instantiate as instantiate_checked, out, set_categories, slice, slice_mut, strings_in,
};
use twr_fmi_core::errors::{self, CallError};
use twr_fmi_core::instance::Instance;
use twr_fmi_core::logger::{LogSink, Logger};
use twr_fmi_core::{Model, Status};

/// FMI 2.0's printf-like logger: the message is always the argument of a fixed `"%s"`, so
/// a `%` in it is never read as a format.
#[derive(Debug)]
struct Fmi2Sink(Fmi2CallbackFunctions);

impl LogSink for Fmi2Sink {
    fn log(
        &self,
        status: Status,
        instance_name: &std::ffi::CStr,
        category: &std::ffi::CStr,
        message: &std::ffi::CStr,
    ) {
        let Some(logger) = self.0.logger else {
            return;
        };
        // SAFETY: the importer's logger is a printf-like C function; every string is
        // NUL-terminated and outlives the call.
        unsafe {
            logger(
                self.0.component_environment,
                instance_name.as_ptr(),
                status as i32,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

fn boolean(b: bool) -> Fmi2Boolean {
    if b { FMI2_TRUE } else { FMI2_FALSE }
}

/// Whether FMI 2.0's calling sequence allows `function` now (and Terminate after a
/// refused fmi2ExitInitializationMode, which leaves Initialization Mode for nothing else).
fn check<M: Model>(instance: &Instance<M>, function: Function) -> Result<(), CallError> {
    let (interface, state) = (instance.interface(), instance.state());
    let ending_a_failed_start = function == Function::Terminate
        && state == MachineState::InitializationMode
        && instance.exit_refused();
    if function.allowed_in(interface, state) || ending_a_failed_start {
        Ok(())
    } else {
        Err(errors::not_allowed(state, interface))
    }
}

/// Runs `body` on the component behind `c` if the calling sequence allows `function`:
/// its status, or fmi2Error with the message logged.
unsafe fn call_status<M: Model>(
    c: Fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Inner<M>) -> Result<Status, CallError>,
) -> Fmi2Status {
    // SAFETY: this function's contract.
    unsafe { guarded_call::<M>(c, function.name(), |i| check(i, function), body) }.into()
}

/// [`call_status`] of a body that is fmi2OK when it succeeds.
unsafe fn call<M: Model>(
    c: Fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Inner<M>) -> Result<(), CallError>,
) -> Fmi2Status {
    // SAFETY: this function's contract.
    unsafe { call_status::<M>(c, function, |comp| body(comp).map(|()| Status::Ok)) }
}

/// fmi2GetTypesPlatform.
pub fn get_types_platform() -> Fmi2String {
    TYPES_PLATFORM.as_ptr()
}

/// fmi2GetVersion.
pub fn get_version() -> Fmi2String {
    VERSION.as_ptr()
}

/// fmi2Instantiate. Returns NULL (after logging why, when a logger is available) for a
/// NULL or logger-less callback struct, a NULL or empty instance name, Model Exchange
/// from a model that does not provide it, or a guid that is not this FMU's.
///
/// # Safety
/// Pointers must be NULL or valid as FMI 2.0 requires.
pub unsafe fn instantiate<M: Model>(
    instance_name: Fmi2String,
    fmu_type: Fmi2TypeRaw,
    guid: Fmi2String,
    _resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let outcome = catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, points to the importer's callback struct; copied.
        let callbacks = unsafe { *functions };
        if callbacks.logger.is_none() {
            return std::ptr::null_mut();
        }
        // SAFETY: NUL-terminated if non-null.
        let name = unsafe { c_str(instance_name) };
        let logger = Logger::new(
            Fmi2Sink(callbacks),
            display_name(name),
            logging_on != FMI2_FALSE,
        );
        let interface = match fmu_type {
            t if t == Fmi2Type::CoSimulation as Fmi2TypeRaw => Ok(Interface::CoSimulation),
            t if t == Fmi2Type::ModelExchange as Fmi2TypeRaw && M::MODEL_EXCHANGE => {
                Ok(Interface::ModelExchange)
            }
            t if t == Fmi2Type::ModelExchange as Fmi2TypeRaw => Err(errors::instantiate_refused(
                "fmuType",
                &errors::co_simulation_only::<M>(t),
            )),
            t => Err(errors::instantiate_refused(
                "fmuType",
                &errors::unknown_fmu_type(t),
            )),
        };
        let expected = crate::guid::<M>();
        let request = Instantiation {
            function: "fmi2Instantiate",
            instance_name: name,
            interface,
            token_argument: "fmuGUID",
            // SAFETY: NUL-terminated if non-null.
            token: unsafe { c_str(guid) },
            expected_token: &expected,
            refused: None,
            state_names: None,
        };
        instantiate_checked::<M>(logger, request)
    });
    outcome.unwrap_or(std::ptr::null_mut())
}

/// fmi2FreeInstance: frees the instance and any FMU states the importer did not free.
///
/// # Safety
/// `c` must be NULL or an instance of this model not yet freed.
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    // SAFETY: this function's contract.
    unsafe { free_component::<M>(c, Function::FreeInstance.name()) }
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `set_categories` each pointer.
    unsafe {
        call::<M>(c, Function::SetDebugLogging, |comp| {
            set_categories(comp, logging_on != FMI2_FALSE, categories, n_categories)
        })
    }
}

/// fmi2SetupExperiment.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    let tolerance = (tolerance_defined != FMI2_FALSE).then_some(tolerance);
    let stop_time = (stop_time_defined != FMI2_FALSE).then_some(stop_time);
    // SAFETY: `call` checks the component.
    unsafe {
        call::<M>(c, Function::SetupExperiment, |comp| {
            comp.instance
                .setup_experiment(tolerance, start_time, stop_time)
        })
    }
}

/// A function that changes the state only (fmi2EnterInitializationMode, fmi2Terminate,
/// fmi2Reset, fmi2EnterEventMode, fmi2EnterContinuousTimeMode) or fails with the model's
/// message (fmi2ExitInitializationMode on impossible parameters, leaving the instance in
/// Initialization Mode).
///
/// # Safety
/// `c` must be NULL or an instance of this model (freed or not).
pub unsafe fn transition<M: Model>(c: Fmi2Component, function: Function) -> Fmi2Status {
    // SAFETY: `call` checks the component.
    unsafe {
        call::<M>(c, function, |comp| {
            let i = &mut comp.instance;
            match function {
                Function::EnterInitializationMode => i.enter_initialization_mode(),
                Function::ExitInitializationMode => i.exit_initialization_mode()?,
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

/// fmi2GetReal.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_real<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::GetReal, |comp| {
            (comp.instance).get_real(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
        })
    }
}

/// fmi2GetInteger.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_integer<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Integer,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::GetInteger, |comp| {
            (comp.instance).get_integer(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
        })
    }
}

/// fmi2GetBoolean.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::GetBoolean, |comp| {
            let (vrs, out) = (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?);
            comp.instance.get_boolean_as(vrs, out, boolean)
        })
    }
}

/// fmi2GetString: the strings stay valid until the next call on this instance.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` the pointers.
    unsafe {
        call::<M>(c, Function::GetString, |comp| {
            get_strings(comp, slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
        })
    }
}

/// fmi2SetReal: rejects NaN, ±Inf and values outside [min, max]; nothing is written if any
/// value is rejected.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_real<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Real,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice` the pointers.
    unsafe {
        call::<M>(c, Function::SetReal, |comp| {
            (comp.instance).set_real(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?)
        })
    }
}

/// fmi2SetInteger.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_integer<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Integer,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice` the pointers.
    unsafe {
        call::<M>(c, Function::SetInteger, |comp| {
            (comp.instance).set_integer(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?)
        })
    }
}

/// fmi2SetBoolean (any nonzero value is true).
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice` the pointers.
    unsafe {
        call::<M>(c, Function::SetBoolean, |comp| {
            let flags: Vec<bool> = slice(value, nvr, "value")?
                .iter()
                .map(|&b| b != FMI2_FALSE)
                .collect();
            comp.instance.set_boolean(slice(vr, nvr, "vr")?, &flags)
        })
    }
}

/// fmi2SetString: NULL and non-UTF-8 strings are rejected.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice`/`strings_in` the pointers.
    unsafe {
        call::<M>(c, Function::SetString, |comp| {
            let strings = strings_in(slice(value, nvr, "value")?);
            comp.instance.set_string(slice(vr, nvr, "vr")?, &strings)
        })
    }
}

/// fmi2GetFMUstate.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: `call` checks the component, the core the slot.
    unsafe { call::<M>(c, Function::GetFmuState, |comp| comp.get_fmu_state(state)) }
}

/// fmi2SetFMUstate: only a state this instance handed out.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    // SAFETY: `call` checks the component; the core admits only its own states.
    unsafe { call::<M>(c, Function::SetFmuState, |comp| comp.set_fmu_state(state)) }
}

/// fmi2FreeFMUstate: frees `*state` and sets it to NULL; NULL is a no-op.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: `call` checks the component, the core the pointer.
    unsafe { call::<M>(c, Function::FreeFmuState, |comp| comp.free_fmu_state(state)) }
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, the core the pointer.
    unsafe {
        call::<M>(c, Function::SerializedFmuStateSize, |comp| {
            comp.serialized_fmu_state_size(state, size)
        })
    }
}

/// fmi2SerializeFMUstate: `size` must be at least the serialized size.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    serialized: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, the core the buffer.
    unsafe {
        call::<M>(c, Function::SerializeFmuState, |comp| {
            comp.serialize_fmu_state(state, serialized.cast::<u8>(), size)
        })
    }
}

/// fmi2DeSerializeFMUstate: rejects truncated, corrupted or foreign bytes.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi2Component,
    serialized: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, the core the bytes and the slot.
    unsafe {
        call::<M>(c, Function::DeSerializeFmuState, |comp| {
            comp.deserialize_fmu_state(serialized.cast::<u8>(), size, state)
        })
    }
}

/// An fmi2 function this FMU does not provide: logs and returns fmi2Error.
///
/// # Safety
/// `c` must be NULL or an instance of this model (freed or not).
pub unsafe fn unsupported<M: Model>(c: Fmi2Component, function: Function, why: &str) -> Fmi2Status {
    // SAFETY: forwarded.
    unsafe { call::<M>(c, function, |_| Err(errors::unsupported(why))) }
}

/// fmi2DoStep: fmi2Discard (logged with the reason) when the run ends inside the step.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: `call_status` checks the component.
    unsafe {
        call_status::<M>(c, Function::DoStep, |comp| {
            comp.instance
                .do_step(current_communication_point, communication_step_size)
        })
    }
}

fn status_kind(raw: Fmi2StatusKindRaw) -> Result<Fmi2StatusKind, CallError> {
    Ok(match raw {
        0 => Fmi2StatusKind::DoStepStatus,
        1 => Fmi2StatusKind::PendingStatus,
        2 => Fmi2StatusKind::LastSuccessfulTime,
        3 => Fmi2StatusKind::Terminated,
        other => return Err(errors::bad_argument("s", other, "is not an fmi2StatusKind")),
    })
}

/// fmi2GetStatus (doStep is synchronous: its status is never pending).
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2StatusRaw,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `out` the pointer.
    unsafe {
        call::<M>(c, Function::GetStatus, |_| {
            status_kind(kind)?;
            out(value, "value")?;
            Err(errors::no_pending_status())
        })
    }
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_real_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `out` the pointer.
    unsafe {
        call::<M>(c, Function::GetRealStatus, |comp| {
            *out(value, "value")? = match status_kind(kind)? {
                Fmi2StatusKind::LastSuccessfulTime => comp.instance.last_successful_time(),
                other => return Err(errors::wrong_status_kind(other.name(), "Real")),
            };
            Ok(())
        })
    }
}

/// fmi2GetBooleanStatus: fmi2Terminated.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_boolean_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `out` the pointer.
    unsafe {
        call::<M>(c, Function::GetBooleanStatus, |comp| {
            *out(value, "value")? = match status_kind(kind)? {
                Fmi2StatusKind::Terminated => boolean(comp.instance.terminated()),
                other => return Err(errors::wrong_status_kind(other.name(), "Boolean")),
            };
            Ok(())
        })
    }
}

// ------------------------------------------------------------------ Model Exchange

/// fmi2NewDiscreteStates.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn new_discrete_states<M: Model>(
    c: Fmi2Component,
    info: *mut Fmi2EventInfo,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `out` the pointer.
    unsafe {
        call::<M>(c, Function::NewDiscreteStates, |comp| {
            let info = out(info, "fmi2eventInfo")?;
            let event = comp.instance.new_discrete_states()?;
            *info = Fmi2EventInfo {
                new_discrete_states_needed: FMI2_FALSE,
                terminate_simulation: boolean(event.terminate),
                nominals_of_continuous_states_changed: FMI2_FALSE,
                values_of_continuous_states_changed: boolean(event.states_changed),
                next_event_time_defined: FMI2_FALSE,
                next_event_time: 0.0,
            };
            Ok(())
        })
    }
}

/// fmi2CompletedIntegratorStep: never asks for an event or the end.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn completed_integrator_step<M: Model>(
    c: Fmi2Component,
    _no_set_fmu_state_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate_simulation: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, the core the pointers.
    unsafe {
        call::<M>(c, Function::CompletedIntegratorStep, |comp| {
            comp.completed_integrator_step(enter_event_mode, terminate_simulation, boolean)
        })
    }
}

/// fmi2SetTime.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_time<M: Model>(c: Fmi2Component, time: Fmi2Real) -> Fmi2Status {
    // SAFETY: `call` checks the component.
    unsafe { call::<M>(c, Function::SetTime, |comp| comp.instance.set_time(time)) }
}

/// fmi2SetContinuousStates.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn set_continuous_states<M: Model>(
    c: Fmi2Component,
    x: *const Fmi2Real,
    nx: usize,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice` the pointer.
    unsafe {
        call::<M>(c, Function::SetContinuousStates, |comp| {
            comp.instance.set_continuous_states(slice(x, nx, "x")?)
        })
    }
}

/// fmi2GetContinuousStates, fmi2GetNominalsOfContinuousStates, fmi2GetDerivatives,
/// fmi2GetEventIndicators: `n` must be the model's count.
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_vector<M: Model>(
    c: Fmi2Component,
    function: Function,
    values: *mut Fmi2Real,
    n: usize,
) -> Fmi2Status {
    // The argument names of FMI 2.0's declarations.
    let argument = match function {
        Function::GetContinuousStates => "x",
        Function::GetNominalsOfContinuousStates => "x_nominal",
        Function::GetDerivatives => "derivatives",
        _ => "eventIndicators",
    };
    // SAFETY: `call` checks the component, `slice_mut` the pointer.
    unsafe {
        call::<M>(c, function, |comp| {
            let out = slice_mut(values, n, argument)?;
            let i = &mut comp.instance;
            match function {
                Function::GetContinuousStates => i.get_continuous_states(out),
                Function::GetNominalsOfContinuousStates => i.get_nominals(out),
                Function::GetDerivatives => i.get_derivatives(out),
                _ => i.get_event_indicators(out),
            }
        })
    }
}

/// fmi2GetDirectionalDerivative (fmi2Error with a message where the model does not
/// provide it).
///
/// # Safety
/// FMI 2.0 pointer rules.
pub unsafe fn get_directional_derivative<M: Model>(
    c: Fmi2Component,
    unknown: *const Fmi2ValueReference,
    n_unknown: usize,
    known: *const Fmi2ValueReference,
    n_known: usize,
    dv_known: *const Fmi2Real,
    dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    // SAFETY: `call` checks the component, `slice`/`slice_mut` each pointer.
    unsafe {
        call::<M>(c, Function::GetDirectionalDerivative, |comp| {
            let unknown = slice(unknown, n_unknown, "vUnknown_ref")?;
            let known = slice(known, n_known, "vKnown_ref")?;
            let seed = slice(dv_known, n_known, "dvKnown")?;
            let out = slice_mut(dv_unknown, n_unknown, "dvUnknown")?;
            comp.instance
                .directional_derivative(unknown, known, seed, out)
        })
    }
}
