//! Every error message of the FMI layer is made here and nowhere else, so that each FMU's
//! documentation lists them all ([`catalog`]) and a test can check that no other file of
//! the crate formats one. A message names its subject (a variable with its value
//! reference, or an argument) and the reason; the C entry point puts the function in
//! front, so a logged line reads `<function>: <subject>: <reason>`.
//!
//! The models' own messages (impossible parameters in fmi2ExitInitializationMode) follow
//! the same shape: `parameter `&lt;name&gt;` = <value>: <reason>`; each FMU lists its rules in
//! [`crate::Model::PARAMETER_RULES`].

use std::fmt::{self, Display};

use crate::categories;
use crate::model::Model;
use crate::state::{Interface, MachineState};
use crate::variable::{BaseType, Causality, Enumeration, VarType, Variable};

/// The reason of a refused call (the function is added by the entry point).
pub type CallError = String;

/// An Integer twin set to a number that is not 0 or an item of its Enumeration (the
/// declared min/max refuse it at fmi2SetInteger; this is the rule behind them).
pub fn twin_not_an_item(twin: &Variable, of: &str, value: i32, items: usize) -> String {
    format!(
        "parameter `{}` = {value}: must be 0 (as `{of}`) or an item number of `{of}`, 1 to {items}",
        twin.name
    )
}

/// A twin whose Enumeration is not in the table (a table's defect, which
/// `conformance::enumeration_twins_agree` reports first).
pub fn twin_of_nothing(twin: &Variable, of: &str) -> String {
    format!(
        "parameter `{}`: the Integer twin of `{of}`, which this FMU does not have",
        twin.name
    )
}

/// An Integer twin and its Enumeration both set, to different items.
pub fn twin_disagrees(twin: &Variable, value: i32, of: &str, item: i32) -> String {
    format!(
        "parameters `{}` = {value} and `{of}` = {item} disagree: set one of them (`{}` = 0 leaves `{of}` in charge)",
        twin.name, twin.name
    )
}

/// A number in a message: the shortest text that reads back to exactly it, in exponent
/// form outside 1e-4 <= |x| < 1e6 (1e300 reads "1e300", not 301 digits). The same rule as
/// `twr_model::Num`; this crate does not depend on the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Short(pub f64);

impl Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

fn var(v: &Variable) -> String {
    format!("variable `{}` (vr {})", v.name, v.vr)
}

/// The call is not allowed in the instance's state (FMI 2.0's names of the states).
pub fn not_allowed(state: MachineState, interface: Interface) -> CallError {
    not_allowed_by("FMI 2.0", state.name(), interface)
}

/// [`not_allowed`] for a `standard` ("FMI 3.0") with the state as it names it.
pub fn not_allowed_by(standard: &str, state: &str, interface: Interface) -> CallError {
    format!(
        "not allowed in state {state} ({standard} {} calling sequence)",
        interface.name()
    )
}

/// An FMU state saved in a state the instance's calling sequence never has (FMI 3.0
/// has no Event Mode in Co-Simulation here): it is not restored.
pub fn state_never_in(standard: &str, state: &str, interface: Interface) -> CallError {
    format!(
        "argument `FMUState`: saved in state {state}, which an {standard} {} instance is never in: not restored",
        interface.name()
    )
}

/// A value reference of a type the function does not read or write (FMI 3.0: the
/// function names its type, `actual` is the variable's, with its article).
pub fn wrong_value_type(name: &str, vr: u32, actual: &str, asked: &str, hint: &str) -> CallError {
    format!("variable `{name}` (vr {vr}): is {actual}, not {asked}{hint}")
}

/// `time` given to a setter: it is the independent variable.
pub fn time_not_settable(vr: u32) -> CallError {
    format!(
        "variable `time` (vr {vr}): is the independent variable: it advances with fmi3DoStep, or is set with fmi3SetTime (Model Exchange)"
    )
}

/// An event indicator given to a setter.
pub fn indicator_not_settable(name: &str, vr: u32) -> CallError {
    format!(
        "variable `{name}` (vr {vr}): is an event indicator, calculated by the FMU: it cannot be set"
    )
}

/// `time` or an event indicator given to the directional derivative.
pub fn no_derivative_of(vr: u32) -> CallError {
    format!("vr {vr}: time and the event indicators have no directional derivatives")
}

/// A flag set to true that asks for what the FMU does not provide (`why`).
pub fn flag_refused(why: &str) -> CallError {
    format!("is true, but {why}")
}

/// A state or indicator vector of the wrong length.
pub fn wrong_length(argument: &str, n: usize, expected: usize, what: &str) -> CallError {
    format!("argument `{argument}` = {n}: this FMU has {expected} {what}")
}

/// The model computed a non-finite event indicator.
pub fn non_finite_indicator(index: usize, z: f64) -> CallError {
    format!(
        "event indicator {index}: the model computed {}: the state is beyond what it can compute with",
        Short(z)
    )
}

/// fmi2GetDirectionalDerivative: the unknown is neither an output nor a state derivative.
pub fn not_an_unknown(v: &Variable) -> CallError {
    format!(
        "{}: causality {}: only Real outputs and state derivatives have directional derivatives",
        var(v),
        v.causality.as_str()
    )
}

/// fmi2GetDirectionalDerivative: the known is neither an input nor a continuous state.
pub fn not_a_known(v: &Variable) -> CallError {
    format!(
        "{}: causality {}: directional derivatives are taken along Real inputs and continuous states only",
        var(v),
        v.causality.as_str()
    )
}

/// fmi2SetFMUstate with a state saved under the other interface.
pub fn state_interface(saved: &str, instance: &str) -> CallError {
    format!("argument `FMUstate`: saved by a {saved} instance, this one is {instance}")
}

/// A NULL array with `n` > 0 values announced.
pub fn null_array(argument: &str, n: usize) -> CallError {
    format!("argument `{argument}` is NULL but {n} values were announced")
}

/// A required pointer argument is NULL.
pub fn null_argument(argument: &str) -> CallError {
    format!("argument `{argument}` is NULL")
}

/// An argument out of its domain.
pub fn bad_argument(argument: &str, value: impl Display, rule: &str) -> CallError {
    format!("argument `{argument}` = {value}: {rule}")
}

/// No variable has this value reference.
pub fn unknown_value_reference(vr: u32, count: usize) -> CallError {
    format!(
        "value reference {vr}: unknown (this FMU's value references are 0..={})",
        count.saturating_sub(1)
    )
}

/// The variable is read or written with the wrong function.
pub fn wrong_type(v: &Variable, asked: BaseType) -> CallError {
    format!(
        "{}: is a {}, not a {}",
        var(v),
        v.ty.base().name(),
        asked.name()
    )
}

/// The variable may not be set in this state (causality, variability).
pub fn not_settable(v: &Variable, state: MachineState) -> CallError {
    not_settable_in(v, state.name())
}

/// [`not_settable`] with the state as the standard names it (FMI 3.0: "Step Mode").
pub fn not_settable_in(v: &Variable, state: &str) -> CallError {
    format!(
        "{}: causality {}, variability {}: cannot be set in state {state}",
        var(v),
        v.causality.as_str(),
        v.variability.as_str(),
    )
}

/// NaN or ±Inf given for a Real.
pub fn not_finite(v: &Variable, x: f64) -> CallError {
    format!("{}: {} is not a finite number", var(v), Short(x))
}

/// The model computed a non-finite output: never handed out as a number.
pub fn non_finite_output(v: &Variable, x: f64) -> CallError {
    format!(
        "{}: the model computed {}: the parameters or the state are beyond what it can compute with (no output of this computation is handed out)",
        var(v),
        Short(x)
    )
}

/// fmi2DoStep with a step too small to change the time.
pub fn step_does_not_advance(t: f64, h: f64) -> CallError {
    bad_argument(
        "communicationStepSize",
        Short(h),
        &format!(
            "too small to advance the time {} s (t + h == t in double precision)",
            Short(t)
        ),
    )
}

/// Below the declared minimum.
pub fn below_minimum(v: &Variable, x: f64, min: f64) -> CallError {
    format!(
        "{}: {} is below its minimum {}",
        var(v),
        Short(x),
        Short(min)
    )
}

/// Above the declared maximum.
pub fn above_maximum(v: &Variable, x: f64, max: f64) -> CallError {
    format!(
        "{}: {} is above its maximum {}",
        var(v),
        Short(x),
        Short(max)
    )
}

/// An Integer for an enumeration that names no item.
pub fn not_an_item(v: &Variable, x: i32, e: &Enumeration) -> CallError {
    format!(
        "{}: {x} is not an item of enumeration {} (1..={})",
        var(v),
        e.name,
        e.items.len()
    )
}

/// An Integer outside its bounds.
pub fn integer_out_of_range(v: &Variable, x: i32, min: Option<i32>, max: Option<i32>) -> CallError {
    format!(
        "{}: {x} is outside [{}, {}]",
        var(v),
        min.map_or("-inf".into(), |m| m.to_string()),
        max.map_or("inf".into(), |m| m.to_string())
    )
}

/// A String value that cannot be stored (`why`: NULL or not UTF-8).
pub fn bad_string(v: &Variable, why: &str) -> CallError {
    format!("{}: {why}", var(v))
}

/// The `why` of [`bad_string`] for a NULL string.
pub const STRING_NULL: &str = "the string is NULL";
/// The `why` of [`bad_string`] for invalid UTF-8.
pub const STRING_NOT_UTF8: &str = "the string is not valid UTF-8";

/// fmi2DoStep's time does not continue the instance's.
pub fn time_mismatch(t: f64, last: f64) -> CallError {
    bad_argument(
        "currentCommunicationPoint",
        Short(t),
        &format!(
            "does not continue the last communication point {}",
            Short(last)
        ),
    )
}

/// fmi2DoStep would pass the stop time.
pub fn past_stop_time(to: f64, stop: f64) -> CallError {
    bad_argument(
        "communicationStepSize",
        format!("(step to {})", Short(to)),
        &format!(
            "passes the stop time {} of the experiment (fmi2SetupExperiment, fmi3EnterInitializationMode)",
            Short(stop)
        ),
    )
}

/// A status kind that the function does not answer.
pub fn wrong_status_kind(kind: impl Display, function_type: &str) -> CallError {
    bad_argument("s", kind, &format!("is not a {function_type} status kind"))
}

/// fmi2GetStatus: there is no asynchronous step.
pub fn no_pending_status() -> CallError {
    "no asynchronous doStep status: fmi2DoStep is synchronous".to_owned()
}

/// An FMU state pointer this instance did not hand out.
pub fn foreign_fmu_state() -> CallError {
    "argument `FMUstate`: was not created by this instance (or was already freed)".to_owned()
}

/// fmi2SerializeFMUstate with a too small buffer.
pub fn buffer_too_small(size: usize, needed: usize) -> CallError {
    bad_argument(
        "size",
        size,
        &format!(
            "smaller than the serialized state ({needed} bytes, see fmi2SerializedFMUstateSize)"
        ),
    )
}

/// fmi2DeSerializeFMUstate: the bytes are refused (`why` is one of the `STATE_*` reasons
/// or names the foreign guid or version).
pub fn bad_state_bytes(why: impl Display) -> CallError {
    format!("argument `serializedState`: {why}")
}

/// Reasons of [`bad_state_bytes`].
pub const STATE_TOO_SHORT: &str = "not an FMU state of twr-fmi (too short)";
/// See [`STATE_TOO_SHORT`].
pub const STATE_WRONG_MAGIC: &str = "not an FMU state of twr-fmi (wrong magic)";
/// See [`STATE_TOO_SHORT`].
pub const STATE_TRUNCATED: &str = "truncated";
/// See [`STATE_TOO_SHORT`].
pub const STATE_TRAILING: &str = "has trailing data";
/// See [`STATE_TOO_SHORT`].
pub const STATE_CHECKSUM: &str = "corrupted (checksum mismatch)";
/// See [`STATE_TOO_SHORT`].
pub const STATE_MALFORMED: &str = "the payload is malformed";

/// A state of another format version.
pub fn state_version(found: u32, supported: u32) -> CallError {
    bad_state_bytes(format!(
        "state format version {found} is not supported (this FMU reads version {supported})"
    ))
}

/// A state of another FMU.
pub fn state_guid(found: &str, ours: &str) -> CallError {
    bad_state_bytes(format!(
        "the state belongs to another FMU (guid {found}, this FMU is {ours})"
    ))
}

/// A tunable parameter's new value does not rebuild the model (`why` from the model).
pub fn retune_refused(why: &str) -> CallError {
    format!("the new parameter value is refused, the old one is kept: {why}")
}

/// The saved parameters no longer initialize the model (`why` from the model).
pub fn state_parameters(why: &str) -> CallError {
    format!("argument `FMUstate`: the saved parameters are invalid: {why}")
}

/// The model could not read its saved dynamic state (`why` from the model).
pub fn state_model(why: &str) -> CallError {
    format!("argument `FMUstate`: the saved model state is invalid: {why}")
}

/// A function this FMU does not provide.
pub fn unsupported(why: &str) -> CallError {
    format!("not supported: {why}")
}

/// Why each unsupported function is refused (the `why` of [`unsupported`]).
pub const NO_DIRECTIONAL_DERIVATIVE: &str = "providesDirectionalDerivative is false";
/// See [`NO_DIRECTIONAL_DERIVATIVE`].
pub const NO_INPUT_DERIVATIVES: &str =
    "canInterpolateInputs is false: inputs are held over each step";
/// See [`NO_DIRECTIONAL_DERIVATIVE`].
pub const NO_OUTPUT_DERIVATIVES: &str = "maxOutputDerivativeOrder is 0";
/// See [`NO_DIRECTIONAL_DERIVATIVE`].
pub const NO_STEP_TO_CANCEL: &str = "fmi2DoStep is synchronous, there is no step in progress";
/// See [`NO_DIRECTIONAL_DERIVATIVE`].
pub const NO_INTEGER_STATUS: &str = "no Integer status is defined for Co-Simulation";
/// See [`NO_DIRECTIONAL_DERIVATIVE`].
pub const NO_STRING_STATUS: &str = "fmi2PendingStatus is never pending: fmi2DoStep is synchronous";

/// fmi2SetDebugLogging with a bad category list.
pub fn bad_category(why: &str) -> CallError {
    format!("argument `categories`: {why}")
}

/// A log category this FMU does not have.
pub fn unknown_category(name: &str, known: &[&str]) -> CallError {
    bad_category(&format!(
        "unknown log category `{name}` (known: {})",
        known.join(", ")
    ))
}

/// The model failed inside a call (`why` from the model); the instance is in state Error
/// if this happened in fmi2DoStep.
pub fn model_failure(why: &str) -> CallError {
    format!("model: {why}")
}

/// Another thread is inside a call on the same instance.
pub fn concurrent_call() -> CallError {
    "refused: another call on this instance is in progress (FMI forbids concurrent calls on one instance; use one instance per thread)".to_owned()
}

/// A panic caught at the C boundary.
pub fn internal(panic: &str) -> CallError {
    format!(
        "internal error (caught panic: {panic}); the instance is in state Error, reset or free it"
    )
}

/// fmi2Instantiate of a CS-only FMU asked for Model Exchange.
pub fn co_simulation_only<M: Model>(fmu_type: i32) -> String {
    format!(
        "{fmu_type}: {} is a Co-Simulation FMU only (Model Exchange is not provided)",
        M::INFO.model_identifier
    )
}

/// fmi2Instantiate with an fmuType outside the enum.
pub fn unknown_fmu_type(fmu_type: i32) -> String {
    format!("{fmu_type}: is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)")
}

/// An instantiate function given the identity of another build.
pub fn foreign_token(given: &str, ours: &str) -> String {
    format!(
        "{given} does not match this binary's {ours}: the modelDescription.xml belongs to another build"
    )
}

/// fmi3InstantiateModelExchange of a Co-Simulation-only model.
pub fn model_exchange_not_provided<M: Model>() -> CallError {
    format!(
        "{} is a Co-Simulation FMU only (its modelDescription has no <ModelExchange>): use fmi3InstantiateCoSimulation",
        M::INFO.model_identifier
    )
}

/// fmi2Instantiate: why no instance was created.
pub fn instantiate_refused(argument: &str, why: &str) -> CallError {
    format!("argument `{argument}`: {why}")
}

/// One documented message.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorDoc {
    /// The functions that can return it.
    pub functions: &'static str,
    /// When.
    pub when: &'static str,
    /// The message as it is logged, with this FMU's own variables where one is named.
    pub example: String,
}

/// Every message of the FMI layer, with an example made by the same function that makes
/// the real one (so the list cannot drift from the code), using `M`'s variables.
pub fn catalog<M: Model>() -> Vec<ErrorDoc> {
    let vars = M::variables();
    let pick = |pred: &dyn Fn(&Variable) -> bool| vars.iter().find(|v| pred(v)).or(vars.first());
    let real = pick(&|v| v.ty.base() == BaseType::Real && v.causality == Causality::Input)
        .or_else(|| pick(&|v| v.ty.base() == BaseType::Real));
    let integer = pick(&|v| v.ty.base() == BaseType::Integer);
    let output = pick(&|v| v.causality == Causality::Output);
    let string = vars.iter().find(|v| v.ty.base() == BaseType::String);
    let enumeration = vars.iter().find_map(|v| match v.ty {
        crate::variable::VarType::Enumeration(e) => Some((v, e)),
        _ => None,
    });
    let mut docs = vec![
        if M::MODEL_EXCHANGE {
            ErrorDoc {
                functions: "fmi2Instantiate",
                when: "NULL or empty instance name, an fmuType that is neither fmi2ModelExchange nor fmi2CoSimulation, NULL or foreign guid (NULL is returned; logged if a logger was given)",
                example: instantiate_refused("fmuType", &unknown_fmu_type(7)),
            }
        } else {
            ErrorDoc {
                functions: "fmi2Instantiate",
                when: "NULL or empty instance name, Model Exchange requested, NULL or foreign guid (NULL is returned; logged if a logger was given)",
                example: instantiate_refused("fmuType", &co_simulation_only::<M>(0)),
            }
        },
        ErrorDoc {
            functions: "every function but fmi2FreeInstance",
            when: "called in a state the FMI 2.0 calling sequence of the instance's interface does not allow",
            example: not_allowed(MachineState::Instantiated, Interface::CoSimulation),
        },
        ErrorDoc {
            functions: "fmi2Get*/fmi2Set*, state and status functions",
            when: "a NULL array or pointer with values announced",
            example: null_array("value", 3),
        },
        ErrorDoc {
            functions: "fmi2Get*/fmi2Set*",
            when: "a value reference no variable has",
            example: unknown_value_reference(vars.len() as u32 + 7, vars.len()),
        },
    ];
    if let Some(v) = integer.or(real) {
        docs.push(ErrorDoc {
            functions: "fmi2Get*/fmi2Set*",
            when: "the variable's type is not the function's",
            example: wrong_type(v, BaseType::Boolean),
        });
    }
    if let Some(v) = output {
        docs.push(ErrorDoc {
            functions: "fmi2Set*",
            when: "causality and variability forbid setting the variable now",
            example: not_settable(v, MachineState::StepComplete),
        });
    }
    if let Some(v) = real {
        docs.push(ErrorDoc {
            functions: "fmi2SetReal",
            when: "NaN or ±Inf",
            example: not_finite(v, f64::NAN),
        });
    }
    // Only variables that have bounds, with their own bounds.
    let bounded_real = vars.iter().find_map(|v| match v.ty {
        VarType::Real { min: Some(min), .. } => Some((v, min)),
        _ => None,
    });
    if let Some((v, min)) = bounded_real {
        docs.push(ErrorDoc {
            functions: "fmi2SetReal",
            when: "outside the variable's min/max",
            example: below_minimum(v, if min > 0.0 { 0.0 } else { min - 1.0 }, min),
        });
    }
    if let Some((v, e)) = enumeration {
        docs.push(ErrorDoc {
            functions: "fmi2SetInteger",
            when: "an integer that is no item of the enumeration",
            example: not_an_item(v, 0, e),
        });
    }
    let bounded_integer = vars.iter().find_map(|v| match v.ty {
        VarType::Integer { min, max } if min.is_some() || max.is_some() => Some((v, min, max)),
        _ => None,
    });
    if let Some((v, min, max)) = bounded_integer {
        let outside = min.map_or_else(
            || max.unwrap_or(0).saturating_add(1),
            |m| m.saturating_sub(1),
        );
        docs.push(ErrorDoc {
            functions: "fmi2SetInteger",
            when: "outside the variable's min/max",
            example: integer_out_of_range(v, outside, min, max),
        });
    }
    if vars
        .iter()
        .any(|v| v.variability == crate::variable::Variability::Tunable)
    {
        docs.push(ErrorDoc {
            functions: "fmi2Set* of a tunable parameter after initialization",
            when: "the new value breaks a parameter rule: the value is not taken, the model continues with the old one",
            example: retune_refused("<the rule's message, as fmi2ExitInitializationMode gives it>"),
        });
    }
    if let Some(v) = string {
        docs.push(ErrorDoc {
            functions: "fmi2SetString",
            when: "a NULL or non-UTF-8 string",
            example: bad_string(v, STRING_NOT_UTF8),
        });
    }
    docs.extend([
        ErrorDoc {
            functions: "fmi2SetupExperiment",
            when: "a non-finite start time, a tolerance ≤ 0, a stop time before the start",
            example: bad_argument("tolerance", -1.0, "must be finite and > 0"),
        },
        ErrorDoc {
            functions: "fmi2DoStep",
            when: "a step size that is not finite and > 0",
            example: bad_argument("communicationStepSize", 0.0, "must be finite and > 0"),
        },
        ErrorDoc {
            functions: "fmi2DoStep",
            when: "a step too small to change the time in double precision",
            example: step_does_not_advance(1e17, 1.0),
        },
        ErrorDoc {
            functions: "fmi2Get*, fmi2ExitInitializationMode",
            when: "the model computed a NaN or infinite output: every read is refused until an input, a parameter or the state changes",
            example: vars
                .iter()
                .find(|v| v.ty.base() == BaseType::Real && v.causality == Causality::Output)
                .map_or_else(String::new, |v| non_finite_output(v, f64::INFINITY)),
        },
        ErrorDoc {
            functions: "fmi2DoStep",
            when: "a communication point that does not continue the last one",
            example: time_mismatch(0.5, 0.25),
        },
        ErrorDoc {
            functions: "fmi2DoStep",
            when: "a step past the stop time of fmi2SetupExperiment",
            example: past_stop_time(10.5, 10.0),
        },
        ErrorDoc {
            functions: "fmi2DoStep",
            when: "the model failed inside the step (the instance goes to state Error)",
            example: model_failure("integration from t = 1 s failed: step size underflow"),
        },
        ErrorDoc {
            functions: "fmi2ExitInitializationMode",
            when: "impossible parameters (see the parameter rules below)",
            example: "parameter `<name>` = <value>: <rule>".to_owned(),
        },
        ErrorDoc {
            functions: "fmi2ExitInitializationMode",
            when: "an Integer twin of an Enumeration parameter set to another item than the Enumeration itself (both set, and they disagree)",
            example: vars
                .iter()
                .find_map(|v| v.twin_of.map(|t| twin_disagrees(v, 2, t.of, 3)))
                .unwrap_or_else(|| "parameters `<name>_item` = 2 and `<name>` = 3 disagree: set one of them".to_owned()),
        },
        ErrorDoc {
            functions: "fmi2GetStatus, fmi2Get*Status",
            when: "a status kind the function does not answer; fmi2GetStatus always (synchronous doStep)",
            example: wrong_status_kind("fmi2Terminated", "Real"),
        },
        ErrorDoc {
            functions: "fmi2SetFMUstate, fmi2FreeFMUstate, fmi2Serialize*",
            when: "an FMU state this instance did not hand out, or freed",
            example: foreign_fmu_state(),
        },
        ErrorDoc {
            functions: "fmi2SerializeFMUstate",
            when: "the buffer is smaller than fmi2SerializedFMUstateSize",
            example: buffer_too_small(16, 2048),
        },
        ErrorDoc {
            functions: "fmi2DeSerializeFMUstate",
            when: "bytes that are too short, not ours, of another version or FMU, truncated, corrupted or with trailing data",
            example: bad_state_bytes(STATE_CHECKSUM),
        },
        ErrorDoc {
            functions: "fmi2SetFMUstate",
            when: "a state saved by an instance of the other interface (Co-Simulation or Model Exchange)",
            example: state_interface("Model Exchange", "Co-Simulation"),
        },
        ErrorDoc {
            functions: "fmi2SetDebugLogging",
            when: "an unknown, NULL or non-UTF-8 category name",
            example: unknown_category("logAll", &categories::names()),
        },
        ErrorDoc {
            functions: if M::PROVIDES_DIRECTIONAL_DERIVATIVE {
                "fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives, fmi2CancelStep, fmi2GetIntegerStatus, fmi2GetStringStatus"
            } else {
                "fmi2GetDirectionalDerivative, fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives, fmi2CancelStep, fmi2GetIntegerStatus, fmi2GetStringStatus"
            },
            when: "functions this FMU does not provide (capability flags false)",
            example: unsupported(NO_OUTPUT_DERIVATIVES),
        },
    ]);
    if M::PROVIDES_DIRECTIONAL_DERIVATIVE
        && let Some(v) = output
    {
        docs.push(ErrorDoc {
            functions: "fmi2GetDirectionalDerivative",
            when: "an unknown that is not a Real output or state derivative, a known that is not a Real input or continuous state, a non-finite seed",
            example: not_a_known(v),
        });
    }
    if M::MODEL_EXCHANGE {
        docs.extend([
            ErrorDoc {
                functions: "fmi2SetContinuousStates, fmi2GetContinuousStates, fmi2GetDerivatives, fmi2GetNominalsOfContinuousStates, fmi2GetEventIndicators",
                when: "a vector length that is not the FMU's number of states or event indicators",
                example: wrong_length("nx", 4, 5, "continuous states"),
            },
            ErrorDoc {
                functions: "fmi2SetTime, fmi2SetContinuousStates",
                when: "a non-finite time or state",
                example: bad_argument("time", Short(f64::NAN), "must be finite"),
            },
            ErrorDoc {
                functions: "fmi2GetDerivatives, fmi2GetEventIndicators",
                when: "the model computed a NaN or infinite value at the given state",
                example: non_finite_indicator(0, f64::NAN),
            },
        ]);
    }
    docs.extend([
        ErrorDoc {
            functions: "every function",
            when: "called while another thread is inside a call on the same instance (nothing is changed)",
            example: concurrent_call(),
        },
        ErrorDoc {
            functions: "every function",
            when: "a bug: a panic is caught at the C boundary (the instance goes to state Error)",
            example: internal("index out of bounds"),
        },
    ]);
    docs
}

/// Source patterns that build an error message outside this module. Every crate of the
/// export layer (this one and its FMI skins) checks its sources against them, so every
/// message the FMUs send is made here, where the documentation lists it.
#[doc(hidden)]
pub const MESSAGE_PATTERNS: [&str; 5] = [
    "Err(format!",
    "Err(\"",
    ".into())",
    "map_err(|_| \"",
    "ok_or(\"",
];

/// The first pattern of [`MESSAGE_PATTERNS`] in the non-test part of a source file.
#[doc(hidden)]
pub fn message_made_outside(source: &str) -> Option<&'static str> {
    let code = source.split("#[cfg(test)]").next().unwrap_or(source);
    MESSAGE_PATTERNS
        .into_iter()
        .find(|pattern| code.contains(pattern))
}

/// Panics naming the first of `sources` (name, text) that makes an error message itself:
/// the check each crate of the export layer runs on its own files.
#[doc(hidden)]
pub fn assert_messages_made_here(sources: &[(&str, &str)]) {
    for (name, text) in sources {
        if let Some(pattern) = message_made_outside(text) {
            panic!(
                "{name} makes an error message itself (`{pattern}`): add it to twr_fmi_core::errors"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    /// No other source file of the crate formats an error message: they all come from
    /// this module, which the documentation lists.
    #[test]
    fn every_error_message_is_made_in_this_module() {
        super::assert_messages_made_here(&[
            ("component.rs", include_str!("component.rs")),
            ("instance.rs", include_str!("instance.rs")),
            ("logger.rs", include_str!("logger.rs")),
            ("values.rs", include_str!("values.rs")),
            ("state.rs", include_str!("state.rs")),
        ]);
    }

    /// The check sees a message built in place.
    #[test]
    fn a_message_made_in_place_is_seen() {
        assert_eq!(
            super::message_made_outside("fn f() -> Result<(), String> { Err(format!(\"x\")) }"),
            Some("Err(format!")
        );
    }
}
