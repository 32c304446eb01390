//! One FMU instance: the calling sequence, value access and FMU states, in safe Rust.
//! The C layer (the skins' `ffi`) converts pointers to slices and `Err` to fmi2Error.
//!
//! A rejected call changes nothing: arguments are checked before anything is written, and
//! the instance stays in its state (so a bad value can be corrected and the call retried).
//! Only a failure inside the model's doStep moves the instance to the Error state.

use crate::bytes::{ByteReader, ByteWriter, FNV_OFFSET, fnv1a};
use crate::logger::Logger;
use crate::model::{Experiment, Model, StepOutcome};
use crate::state::{Interface, MachineState};
use crate::status::Status;
use crate::values::{Value, Values};
use crate::variable::{BaseType, Causality, VarType, Variability, Variable};

use crate::errors;
/// Why a call was rejected: the message (naming the variable and the reason) goes to the
/// logger with the function's name in front.
pub use crate::errors::CallError;

/// A saved FMU state: everything needed to continue from it, pointer-free.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    interface: Interface,
    state: MachineState,
    values: Values,
    experiment: Experiment,
    time: f64,
    last_successful_time: f64,
    terminated: bool,
    /// The model's dynamic state, if it was initialized.
    model: Option<Vec<u8>>,
}

/// Magic bytes in front of every serialized FMU state.
const STATE_MAGIC: &[u8; 8] = b"TWRFMUST";
/// Version of the serialized layout; bump it when the layout changes (2: the interface).
const STATE_FORMAT: u32 = 2;

/// A live instance of model `M`.
pub struct Instance<M: Model> {
    /// The importer's logger and the categories switched on.
    pub logger: Logger,
    state: MachineState,
    values: Values,
    experiment: Experiment,
    model: Option<M>,
    time: f64,
    last_successful_time: f64,
    terminated: bool,
    /// The outputs no longer match the state (a step, a restore, new parameters).
    outputs_stale: bool,
    /// Only the outputs with direct feedthrough are out of date: an input changed since
    /// they were computed. A master sets the inputs every step and reads both kinds; the
    /// others need no recomputation for that.
    feedthrough_stale: bool,
    /// The model built to read outputs during initialization, kept while nothing is set:
    /// fmi2ExitInitializationMode would build the same one again (for some models, e.g.
    /// a controller tabulating its design, that is the most expensive call of a run).
    init_model: Option<M>,
    /// The Real outputs and calculated parameters without direct feedthrough: checked
    /// finite whenever computed, so that a NaN or an infinity is never handed out with
    /// fmi2OK.
    computed_reals: Vec<u32>,
    /// Those with direct feedthrough, checked as they are computed.
    computed_feedthrough_reals: Vec<u32>,
    /// The last fmi2ExitInitializationMode was refused: fmi2Terminate is then accepted in
    /// Initialization Mode (importers such as FMIL call it to end the failed run).
    exit_refused: bool,
    /// The continuous states' value references, in the order of the state derivatives.
    states: Vec<u32>,
    /// How the standard in use names the states in messages (FMI 3.0 says "Step Mode").
    state_name: fn(MachineState) -> &'static str,
    /// Per variable: computed and depending directly on an input.
    feedthrough: Vec<bool>,
}

/// How a communication step ended.
#[derive(Clone, Debug, PartialEq)]
pub enum StepEnd {
    /// At `t + h`.
    Complete,
    /// Inside the step: the run is over (the robot fell, lifted off or slipped).
    Ended {
        /// When \[s\].
        time: f64,
        /// Why, in words.
        reason: String,
    },
}

/// fmi2NewDiscreteStates' answer (`fmi2EventInfo` without the C types).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    /// terminateSimulation.
    pub terminate: bool,
    /// valuesOfContinuousStatesChanged.
    pub states_changed: bool,
}

/// The value references of `M`'s continuous states, in the order of its state
/// derivatives. Panics on a derivative of an unknown variable: a bug in the table, found
/// by the FMU crate's tests.
pub fn continuous_states<M: Model>() -> Vec<u32> {
    let variables = M::variables();
    variables
        .iter()
        .filter_map(|v| v.derivative_of)
        .map(|state| {
            variables
                .iter()
                .find(|v| v.name == state)
                .unwrap_or_else(|| panic!("`der({state})`: no variable `{state}`"))
                .vr
        })
        .collect()
}

impl<M: Model> Instance<M> {
    /// A new instance of `interface` with start values, in state Instantiated.
    pub fn new(logger: Logger, interface: Interface) -> Self {
        Instance {
            logger,
            state: MachineState::Instantiated,
            values: Values::start(M::variables()),
            experiment: Experiment {
                interface,
                ..Experiment::default()
            },
            model: None,
            time: 0.0,
            last_successful_time: 0.0,
            terminated: false,
            outputs_stale: true,
            feedthrough_stale: false,
            init_model: None,
            computed_reals: computed_reals::<M>(false),
            computed_feedthrough_reals: computed_reals::<M>(true),
            exit_refused: false,
            states: continuous_states::<M>(),
            feedthrough: feedthrough_flags(M::variables()),
            state_name: MachineState::name,
        }
    }

    /// Names the states in messages as `name` does (the FMI 3.0 layer's names); kept
    /// across reset.
    pub fn set_state_names(&mut self, name: fn(MachineState) -> &'static str) {
        self.state_name = name;
    }

    /// The interface this instance was created for.
    pub fn interface(&self) -> Interface {
        self.experiment.interface
    }

    /// The first computed Real that is NaN or infinite, as the error naming it.
    fn non_finite_output(&self) -> Result<(), CallError> {
        self.non_finite_in(&self.computed_reals)?;
        self.non_finite_in(&self.computed_feedthrough_reals)
    }

    /// [`Self::non_finite_output`] over `vrs` only.
    fn non_finite_in(&self, vrs: &[u32]) -> Result<(), CallError> {
        for &vr in vrs {
            let x = self.values.read::<f64>(vr).unwrap_or_default();
            if !x.is_finite() {
                return Err(errors::non_finite_output(&M::variables()[vr as usize], x));
            }
        }
        Ok(())
    }

    /// The calling-sequence state.
    pub fn state(&self) -> MachineState {
        self.state
    }

    /// fmi2ExitInitializationMode refused the start (the parameters can still be
    /// corrected): the standards then allow Terminate in Initialization Mode.
    pub fn exit_refused(&self) -> bool {
        self.exit_refused
    }

    /// Marks the instance as failed inside the model.
    pub fn enter_error(&mut self) {
        self.state = MachineState::Error;
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), CallError> {
        if !start_time.is_finite() {
            return Err(errors::bad_argument(
                "startTime",
                errors::Short(start_time),
                "must be finite",
            ));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return Err(errors::bad_argument(
                "tolerance",
                errors::Short(tol),
                "must be finite and > 0",
            ));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return Err(errors::bad_argument(
                "stopTime",
                errors::Short(stop),
                &format!(
                    "must be finite and >= startTime = {}",
                    errors::Short(start_time)
                ),
            ));
        }
        self.experiment = Experiment {
            start_time,
            stop_time,
            tolerance,
            interface: self.interface(),
        };
        self.init_model = None;
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) {
        self.state = MachineState::InitializationMode;
        self.init_model = None;
        self.exit_refused = false;
        self.time = self.experiment.start_time;
        self.last_successful_time = self.time;
    }

    /// fmi2ExitInitializationMode: builds the model from the parameters.
    pub fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        let model = match self.init_model.take() {
            // Built from the same parameters and experiment: nothing was set since.
            Some(model) => model,
            None => {
                crate::model::initialize::<M>(&self.values, &self.experiment).inspect_err(|_| {
                    self.exit_refused = true;
                })?
            }
        };
        update_all(&model, &mut self.values);
        if let Err(e) = self.non_finite_output() {
            // The parameters give no usable start: refused, they can still be corrected.
            self.exit_refused = true;
            self.outputs_stale = true;
            return Err(e);
        }
        self.model = Some(model);
        self.outputs_stale = false;
        self.feedthrough_stale = false;
        self.state = match self.interface() {
            Interface::CoSimulation => MachineState::StepComplete,
            Interface::ModelExchange => MachineState::EventMode,
        };
        self.logger.event(&format!(
            "initialized at t = {} s{}",
            errors::Short(self.time),
            self.experiment.stop_time.map_or(String::new(), |s| format!(
                ", stop time {} s",
                errors::Short(s)
            ))
        ));
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) {
        self.state = MachineState::Terminated;
    }

    /// fmi2Reset: start values, state Instantiated; the logging settings and the
    /// interface are kept.
    pub fn reset(&mut self) {
        let logger = self.logger.clone();
        let state_name = self.state_name;
        *self = Instance::new(logger, self.interface());
        self.state_name = state_name;
    }

    fn variable(&self, vr: u32, base: BaseType) -> Result<&'static Variable, CallError> {
        let variables = M::variables();
        let v = variables
            .get(vr as usize)
            .ok_or_else(|| errors::unknown_value_reference(vr, variables.len()))?;
        if v.ty.base() != base {
            return Err(errors::wrong_type(v, base));
        }
        Ok(v)
    }

    /// Brings outputs up to date before they are read. During initialization the model is
    /// built from the current parameters just for this (it may fail: parameters are
    /// still being set).
    ///
    /// Computed values are checked finite: a NaN or an infinity is an error naming the
    /// variable, and the outputs stay stale, so every read is refused until an input, a
    /// parameter or the state changes (a master can correct an absurd input; a state
    /// that is itself non-finite fails the next doStep).
    fn refresh_outputs(&mut self, feedthrough_read: bool) -> Result<(), CallError> {
        if self.outputs_stale {
            match &self.model {
                Some(model) => model.update_outputs(&mut self.values),
                None if self.state == MachineState::InitializationMode => {
                    let model = crate::model::initialize::<M>(&self.values, &self.experiment)?;
                    model.update_outputs(&mut self.values);
                    self.init_model = Some(model);
                }
                None => return Ok(()),
            }
            // A model that splits its outputs has written the others only.
            self.checked_finite(!M::SPLIT_FEEDTHROUGH, true)?;
            self.outputs_stale = false;
            // A model that splits its outputs has not written the feedthrough ones yet.
            self.feedthrough_stale = M::SPLIT_FEEDTHROUGH;
        }
        if self.feedthrough_stale && feedthrough_read {
            let model = self.model.as_ref().or(self.init_model.as_ref());
            if let Some(model) = model {
                model.update_feedthrough_outputs(&mut self.values);
                self.checked_finite(true, false)?;
                self.feedthrough_stale = false;
            }
        }
        Ok(())
    }

    /// [`Self::non_finite_output`] over the feedthrough outputs, the others or both,
    /// marking the outputs stale when one is found.
    fn checked_finite(&mut self, feedthrough: bool, others: bool) -> Result<(), CallError> {
        let found = if others {
            self.non_finite_in(&self.computed_reals)
        } else {
            Ok(())
        };
        let found = match found {
            Ok(()) if feedthrough => self.non_finite_in(&self.computed_feedthrough_reals),
            other => other,
        };
        found.inspect_err(|_| {
            self.outputs_stale = true;
            self.init_model = None;
        })
    }

    /// Checks that every vr is a variable of `base` and returns them; outputs are
    /// refreshed if any is requested.
    fn readable(&mut self, vrs: &[u32], base: BaseType) -> Result<(), CallError> {
        let (mut needs_outputs, mut feedthrough_read) = (false, false);
        for &vr in vrs {
            let v = self.variable(vr, base)?;
            needs_outputs |= v.is_computed();
            feedthrough_read |= self.feedthrough[vr as usize];
        }
        if needs_outputs {
            self.refresh_outputs(feedthrough_read)?;
        }
        Ok(())
    }

    /// fmi2GetReal.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        self.readable(vrs, BaseType::Real)?;
        for (&vr, o) in vrs.iter().zip(out) {
            *o = self.values.read::<f64>(vr).unwrap_or_default();
        }
        Ok(())
    }

    /// fmi2GetInteger.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), CallError> {
        self.readable(vrs, BaseType::Integer)?;
        for (&vr, o) in vrs.iter().zip(out) {
            *o = self.values.read::<i32>(vr).unwrap_or_default();
        }
        Ok(())
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), CallError> {
        self.get_boolean_as(vrs, out, |b| b)
    }

    /// fmi2GetBoolean into any representation of a Boolean (the C layer's `fmi2Boolean`,
    /// without a temporary buffer).
    pub fn get_boolean_as<B>(
        &mut self,
        vrs: &[u32],
        out: &mut [B],
        convert: impl Fn(bool) -> B,
    ) -> Result<(), CallError> {
        self.readable(vrs, BaseType::Boolean)?;
        for (&vr, o) in vrs.iter().zip(out) {
            *o = convert(self.values.read::<bool>(vr).unwrap_or_default());
        }
        Ok(())
    }

    /// fmi2GetString: the strings, borrowed until the next call on this instance.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<&str>, CallError> {
        self.readable(vrs, BaseType::String)?;
        Ok(vrs
            .iter()
            .map(|&vr| self.values.read::<String>(vr).unwrap_or_default())
            .collect())
    }

    /// Whether `v` may be set now (FMI 2.0 §2.2.7 and the interface's state machine,
    /// which has already admitted the function).
    fn settable(&self, v: &Variable) -> Result<(), CallError> {
        let ok = match (v.causality, self.state) {
            // Between events only continuous inputs may change.
            (Causality::Input, MachineState::ContinuousTimeMode) => {
                v.variability == Variability::Continuous
            }
            (Causality::Input, _) => true,
            (Causality::Parameter, MachineState::Instantiated)
            | (Causality::Parameter, MachineState::InitializationMode) => true,
            (Causality::Parameter, MachineState::StepComplete)
            | (Causality::Parameter, MachineState::EventMode) => {
                v.variability == Variability::Tunable
            }
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(errors::not_settable_in(v, (self.state_name)(self.state)))
        }
    }

    /// Validates all (vr, value) pairs first with `check`, then writes them all with
    /// `value`: nothing is written if any is rejected. Two passes instead of collecting
    /// the checked values, so that a set (every communication step) does not allocate.
    fn set_all(
        &mut self,
        vrs: &[u32],
        base: BaseType,
        mut check: impl FnMut(&Variable, usize) -> Result<(), CallError>,
        mut value: impl FnMut(usize) -> Value,
    ) -> Result<(), CallError> {
        for (i, &vr) in vrs.iter().enumerate() {
            let v = self.variable(vr, base)?;
            self.settable(v)?;
            check(v, i)?;
        }
        if vrs.is_empty() {
            return Ok(());
        }
        // Inputs feed outputs through; parameters change them during initialization.
        let only_inputs = vrs
            .iter()
            .all(|&vr| M::variables()[vr as usize].causality == Causality::Input);
        if !only_inputs && self.model.is_some() {
            // Tunable parameters after initialization (`settable` admitted only those):
            // the model is rebuilt from the new values and continues from its state, as
            // fmi2SetFMUstate does. A refused value leaves values and model as they were.
            let mut values = self.values.clone();
            for (i, &vr) in vrs.iter().enumerate() {
                *values.slot_mut(vr) = value(i);
            }
            let model = self.retuned(&values)?;
            self.values = values;
            self.model = Some(model);
            self.outputs_stale = true;
            return Ok(());
        }
        if only_inputs && self.model.is_some() && M::SPLIT_FEEDTHROUGH {
            self.feedthrough_stale = true;
        } else {
            self.outputs_stale = true;
            self.init_model = None;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            *self.values.slot_mut(vr) = value(i);
        }
        Ok(())
    }

    /// The model built from `values` (tuned parameters) with the current model's dynamic
    /// state carried over.
    fn retuned(&self, values: &Values) -> Result<M, CallError> {
        let current = self.model.as_ref().expect("called with a model");
        let mut saved = ByteWriter::new();
        current.save(&mut saved);
        let saved = saved.into_bytes();
        let mut model = crate::model::initialize::<M>(values, &self.experiment)
            .map_err(|e| errors::retune_refused(&e))?;
        model
            .restore(&mut ByteReader::new(&saved))
            .map_err(|e| errors::retune_refused(&e))?;
        Ok(model)
    }

    /// fmi2SetReal: rejects NaN, ±Inf and values outside [min, max].
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        self.set_all(
            vrs,
            BaseType::Real,
            |v, i| {
                let x = values[i];
                if !x.is_finite() {
                    return Err(errors::not_finite(v, x));
                }
                if let VarType::Real { min, max, .. } = v.ty {
                    if let Some(lo) = min
                        && x < lo
                    {
                        return Err(errors::below_minimum(v, x, lo));
                    }
                    if let Some(hi) = max
                        && x > hi
                    {
                        return Err(errors::above_maximum(v, x, hi));
                    }
                }
                Ok(())
            },
            |i| Value::Real(values[i]),
        )
    }

    /// fmi2SetInteger: enumerations must name an item; bounds are checked.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        self.set_all(
            vrs,
            BaseType::Integer,
            |v, i| {
                let x = values[i];
                match v.ty {
                    VarType::Enumeration(e) if e.item(x).is_none() => {
                        Err(errors::not_an_item(v, x, e))
                    }
                    VarType::Integer { min, max }
                        if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) =>
                    {
                        Err(errors::integer_out_of_range(v, x, min, max))
                    }
                    _ => Ok(()),
                }
            },
            |i| Value::Integer(values[i]),
        )
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        self.set_all(
            vrs,
            BaseType::Boolean,
            |_, _| Ok(()),
            |i| Value::Boolean(values[i]),
        )
    }

    /// fmi2SetString: `values[i]` is `Err` for a NULL or non-UTF-8 string.
    pub fn set_string(
        &mut self,
        vrs: &[u32],
        values: &[Result<&str, &str>],
    ) -> Result<(), CallError> {
        self.set_all(
            vrs,
            BaseType::String,
            |v, i| match &values[i] {
                Ok(_) => Ok(()),
                Err(why) => Err(errors::bad_string(v, why)),
            },
            // Only reached when every value passed the check.
            |i| Value::String(values[i].as_deref().unwrap_or_default().to_owned()),
        )
    }

    /// fmi2DoStep from `t` to `t + h`: fmi2Discard (logged with the reason) when the run
    /// ends inside the step.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Status, CallError> {
        match self.step(t, h)? {
            StepEnd::Complete => Ok(Status::Ok),
            StepEnd::Ended { time, reason } => {
                self.logger.log(
                    Status::Discard,
                    "logStatusDiscard",
                    &format!("fmi2DoStep: run ended at t = {time} s: {reason}"),
                );
                Ok(Status::Discard)
            }
        }
    }

    /// The current time \[s\]: the end of the last step, or the time set last (Model
    /// Exchange).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The number of continuous states.
    pub fn continuous_state_count(&self) -> usize {
        self.states.len()
    }

    /// One communication step from `t` to `t + h`, whatever the standard's way of
    /// reporting it: the run may end inside it (the state is then StepFailed: results can
    /// be read, no step can follow).
    pub fn step(&mut self, t: f64, h: f64) -> Result<StepEnd, CallError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(errors::bad_argument(
                "communicationStepSize",
                errors::Short(h),
                "must be finite and > 0",
            ));
        }
        if !t.is_finite() {
            return Err(errors::bad_argument(
                "currentCommunicationPoint",
                errors::Short(t),
                "must be finite",
            ));
        }
        // The importer's time must continue ours, within rounding of t and a small
        // fraction of the step (not a relative tolerance on t, which grows with time).
        let slack = 1e-6 * h + 16.0 * f64::EPSILON * t.abs().max(self.time.abs());
        if (t - self.time).abs() > slack {
            return Err(errors::time_mismatch(t, self.time));
        }
        if t + h == t {
            return Err(errors::step_does_not_advance(t, h));
        }
        if let Some(stop) = self.experiment.stop_time
            && t + h > stop + slack
        {
            return Err(errors::past_stop_time(t + h, stop));
        }
        let model = self
            .model
            .as_mut()
            .ok_or_else(|| errors::not_allowed(self.state, self.experiment.interface))?;
        match model.do_step(&self.values, t, h) {
            Ok(StepOutcome::Complete) => {
                self.time = t + h;
                self.last_successful_time = self.time;
                // Computed when first read: a master usually sets new inputs first, and
                // outputs with direct feedthrough would be computed twice.
                self.outputs_stale = true;
                Ok(StepEnd::Complete)
            }
            Ok(StepOutcome::Ended { time, reason }) => {
                self.time = time;
                self.last_successful_time = time;
                self.terminated = true;
                update_all(model, &mut self.values);
                self.outputs_stale = false;
                self.feedthrough_stale = false;
                if let Err(e) = self.non_finite_output() {
                    self.state = MachineState::Error;
                    return Err(e);
                }
                self.state = MachineState::StepFailed;
                Ok(StepEnd::Ended { time, reason })
            }
            Err(e) => {
                self.state = MachineState::Error;
                Err(errors::model_failure(&e))
            }
        }
    }

    // ------------------------------------------------------------ Model Exchange

    /// The model to evaluate now: the running one, or during initialization one built
    /// from the current parameters (kept until something is set).
    fn model_now(&mut self) -> Result<&mut M, CallError> {
        if self.model.is_none() && self.init_model.is_none() {
            if self.state != MachineState::InitializationMode {
                return Err(errors::not_allowed(self.state, self.interface()));
            }
            self.init_model = Some(crate::model::initialize::<M>(
                &self.values,
                &self.experiment,
            )?);
        }
        Ok(self
            .model
            .as_mut()
            .or(self.init_model.as_mut())
            .expect("built above"))
    }

    /// The model to evaluate now and the values it reads (see [`Self::model_now`]).
    fn evaluated(&mut self) -> Result<(&M, &Values), CallError> {
        self.model_now()?;
        let model = self.model.as_ref().or(self.init_model.as_ref());
        Ok((model.expect("built by model_now"), &self.values))
    }

    /// Checks a state-vector argument's length against the model's.
    fn state_vector_length(&self, argument: &str, n: usize) -> Result<(), CallError> {
        if n == self.states.len() {
            Ok(())
        } else {
            Err(errors::wrong_length(
                argument,
                n,
                self.states.len(),
                "continuous states",
            ))
        }
    }

    /// fmi2SetTime.
    pub fn set_time(&mut self, time: f64) -> Result<(), CallError> {
        if !time.is_finite() {
            return Err(errors::bad_argument(
                "time",
                errors::Short(time),
                "must be finite",
            ));
        }
        self.time = time;
        self.outputs_stale = true;
        Ok(())
    }

    /// fmi2SetContinuousStates: all finite, as many as the model has.
    pub fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), CallError> {
        self.state_vector_length("nx", states.len())?;
        for (&x, &vr) in states.iter().zip(&self.states) {
            if !x.is_finite() {
                return Err(errors::not_finite(&M::variables()[vr as usize], x));
            }
        }
        self.model_now()?.set_continuous_states(states);
        self.outputs_stale = true;
        Ok(())
    }

    /// fmi2GetContinuousStates.
    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Result<(), CallError> {
        self.state_vector_length("nx", out.len())?;
        self.model_now()?.continuous_states(out);
        Ok(())
    }

    /// fmi2GetNominalsOfContinuousStates: 1 for every state (the states are O(1) in SI).
    pub fn get_nominals(&mut self, out: &mut [f64]) -> Result<(), CallError> {
        self.state_vector_length("nx", out.len())?;
        out.fill(1.0);
        Ok(())
    }

    /// fmi2GetDerivatives: checked finite (a NaN is an error naming the derivative).
    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Result<(), CallError> {
        self.state_vector_length("nx", out.len())?;
        // During initialization (FMI 3.0 allows the call there) from the model built
        // from the current parameters, as the event indicators are.
        let (model, values) = self.evaluated()?;
        model.derivatives(values, out);
        let derivatives = M::variables().iter().filter(|v| v.derivative_of.is_some());
        for (&d, v) in out.iter().zip(derivatives) {
            if !d.is_finite() {
                return Err(errors::non_finite_output(v, d));
            }
        }
        Ok(())
    }

    /// fmi2GetEventIndicators.
    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> Result<(), CallError> {
        if out.len() != M::EVENT_INDICATORS {
            return Err(errors::wrong_length(
                "ni",
                out.len(),
                M::EVENT_INDICATORS,
                "event indicators",
            ));
        }
        let (model, values) = self.evaluated()?;
        model.event_indicators(values, out);
        if let Some(i) = out.iter().position(|z| !z.is_finite()) {
            return Err(errors::non_finite_indicator(i, out[i]));
        }
        Ok(())
    }

    /// fmi2EnterEventMode.
    pub fn enter_event_mode(&mut self) {
        self.state = MachineState::EventMode;
    }

    /// fmi2EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) {
        self.state = MachineState::ContinuousTimeMode;
    }

    /// fmi2CompletedIntegratorStep: (enterEventMode, terminateSimulation). The models have
    /// no step events: both false.
    pub fn completed_integrator_step(&mut self) -> (bool, bool) {
        (false, false)
    }

    /// fmi2NewDiscreteStates: the model's event update at the current time.
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, CallError> {
        let time = self.time;
        let model = self
            .model
            .as_mut()
            .ok_or_else(|| errors::not_allowed(self.state, self.experiment.interface))?;
        let update = model.event_update(&self.values, time);
        self.outputs_stale = true;
        if let Some(reason) = &update.terminate {
            self.terminated = true;
            self.last_successful_time = time;
            self.logger.event(&format!(
                "event update: the run ends at t = {} s: {reason}",
                errors::Short(time)
            ));
        }
        Ok(EventInfo {
            terminate: update.terminate.is_some(),
            states_changed: update.states_changed,
        })
    }

    // ------------------------------------------------------ directional derivatives

    /// fmi2GetDirectionalDerivative: `out[i]` = Σ_j ∂unknown_i/∂known_j · seed_j. Knowns are
    /// Real inputs and continuous states, unknowns Real outputs and state derivatives.
    pub fn directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), CallError> {
        if !M::PROVIDES_DIRECTIONAL_DERIVATIVE {
            return Err(errors::unsupported(errors::NO_DIRECTIONAL_DERIVATIVE));
        }
        let variables = M::variables();
        for &vr in unknown {
            let v = self.variable(vr, BaseType::Real)?;
            if !(v.causality == Causality::Output || v.derivative_of.is_some()) {
                return Err(errors::not_an_unknown(v));
            }
        }
        for (&vr, &s) in known.iter().zip(seed) {
            let v = self.variable(vr, BaseType::Real)?;
            if !(v.causality == Causality::Input || self.states.contains(&vr)) {
                return Err(errors::not_a_known(v));
            }
            if !s.is_finite() {
                return Err(errors::not_finite(v, s));
            }
        }
        let (model, values) = self.evaluated()?;
        model.directional_derivative(values, known, seed, unknown, out);
        if let Some(i) = out.iter().position(|d| !d.is_finite()) {
            return Err(errors::non_finite_output(
                &variables[unknown[i] as usize],
                out[i],
            ));
        }
        Ok(())
    }

    /// The time the last step reached (fmi2LastSuccessfulTime) \[s\].
    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    /// The run ended (fmi2Terminated).
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// fmi2GetFMUstate.
    pub fn snapshot(&self) -> Snapshot {
        let model = self.model.as_ref().map(|m| {
            let mut w = ByteWriter::new();
            m.save(&mut w);
            w.into_bytes()
        });
        Snapshot {
            interface: self.interface(),
            state: self.state,
            values: self.values.clone(),
            experiment: self.experiment,
            time: self.time,
            last_successful_time: self.last_successful_time,
            terminated: self.terminated,
            model,
        }
    }

    /// fmi2SetFMUstate: all or nothing; only a state of this instance's interface.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<(), CallError> {
        if snapshot.interface != self.interface() {
            return Err(errors::state_interface(
                snapshot.interface.name(),
                self.interface().name(),
            ));
        }
        let model = match &snapshot.model {
            Some(bytes) => {
                let mut model =
                    crate::model::initialize::<M>(&snapshot.values, &snapshot.experiment)
                        .map_err(|e| errors::state_parameters(&e))?;
                let mut reader = ByteReader::new(bytes);
                model
                    .restore(&mut reader)
                    .map_err(|e| errors::state_model(&e))?;
                if reader.remaining() != 0 {
                    return Err(errors::state_model("trailing bytes"));
                }
                Some(model)
            }
            None => None,
        };
        self.state = snapshot.state;
        self.values = snapshot.values.clone();
        self.experiment = snapshot.experiment;
        self.time = snapshot.time;
        self.last_successful_time = snapshot.last_successful_time;
        self.terminated = snapshot.terminated;
        self.model = model;
        self.outputs_stale = true;
        self.init_model = None;
        Ok(())
    }

    /// The bytes of a snapshot: magic, format version, guid, payload length, payload,
    /// FNV-1a checksum of the payload.
    pub fn serialize(snapshot: &Snapshot) -> Vec<u8> {
        let mut p = ByteWriter::new();
        p.u8(match snapshot.interface {
            Interface::CoSimulation => 0,
            Interface::ModelExchange => 1,
        });
        p.u8(snapshot.state as u8);
        p.f64(snapshot.experiment.start_time);
        write_option(&mut p, snapshot.experiment.stop_time);
        write_option(&mut p, snapshot.experiment.tolerance);
        p.f64(snapshot.time);
        p.f64(snapshot.last_successful_time);
        p.bool(snapshot.terminated);
        let values = snapshot.values.as_slice();
        p.u64(values.len() as u64);
        for v in values {
            match v {
                Value::Real(x) => p.f64(*x),
                Value::Integer(i) => p.i32(*i),
                Value::Boolean(b) => p.bool(*b),
                Value::String(s) => p.str(s),
            }
        }
        match &snapshot.model {
            Some(m) => {
                p.bool(true);
                p.bytes(m);
            }
            None => p.bool(false),
        }
        let payload = p.into_bytes();
        let mut out = ByteWriter::new();
        for &b in STATE_MAGIC {
            out.u8(b);
        }
        out.u32(STATE_FORMAT);
        out.str(&crate::identity::identity::<M>());
        out.bytes(&payload);
        out.u64(fnv1a(FNV_OFFSET, &payload));
        out.into_bytes()
    }

    /// Reads bytes written by [`Instance::serialize`] for this model; rejects truncated,
    /// corrupted or foreign bytes with the reason.
    pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, CallError> {
        let truncated = |_| errors::bad_state_bytes(errors::STATE_TRUNCATED);
        let mut r = ByteReader::new(bytes);
        let mut magic = [0u8; 8];
        for m in &mut magic {
            *m = r
                .u8()
                .map_err(|_| errors::bad_state_bytes(errors::STATE_TOO_SHORT))?;
        }
        if &magic != STATE_MAGIC {
            return Err(errors::bad_state_bytes(errors::STATE_WRONG_MAGIC));
        }
        let format = r.u32().map_err(truncated)?;
        if format != STATE_FORMAT {
            return Err(errors::state_version(format, STATE_FORMAT));
        }
        let guid = r.str().map_err(truncated)?;
        if guid != crate::identity::identity::<M>() {
            return Err(errors::state_guid(guid, &crate::identity::identity::<M>()));
        }
        let payload = r.bytes().map_err(truncated)?;
        let checksum = r.u64().map_err(truncated)?;
        if r.remaining() != 0 {
            return Err(errors::bad_state_bytes(errors::STATE_TRAILING));
        }
        if checksum != fnv1a(FNV_OFFSET, payload) {
            return Err(errors::bad_state_bytes(errors::STATE_CHECKSUM));
        }
        Self::read_payload(payload).map_err(|_| errors::bad_state_bytes(errors::STATE_MALFORMED))
    }

    fn read_payload(payload: &[u8]) -> Result<Snapshot, crate::bytes::Truncated> {
        use crate::bytes::Truncated;
        let mut r = ByteReader::new(payload);
        let interface = match r.u8()? {
            0 => Interface::CoSimulation,
            1 if M::MODEL_EXCHANGE => Interface::ModelExchange,
            _ => return Err(Truncated),
        };
        // Only a state fmi2GetFMUstate can be called in can have been saved (not Fatal).
        let state = MachineState::from_index(r.u8()?)
            .filter(|s| interface.can_save_in(*s))
            .ok_or(Truncated)?;
        let experiment = Experiment {
            start_time: r.f64()?,
            stop_time: read_option(&mut r)?,
            tolerance: read_option(&mut r)?,
            interface,
        };
        let time = r.f64()?;
        let last_successful_time = r.f64()?;
        let terminated = r.bool()?;
        let n = r.u64()?;
        let variables = M::variables();
        if n != variables.len() as u64 {
            return Err(Truncated);
        }
        let mut values = Values::start(variables);
        for v in variables {
            let value = match v.ty.base() {
                BaseType::Real => Value::Real(r.f64()?),
                BaseType::Integer => Value::Integer(r.i32()?),
                BaseType::Boolean => Value::Boolean(r.bool()?),
                BaseType::String => Value::String(r.str()?.to_owned()),
            };
            *values.slot_mut(v.vr) = value;
        }
        let model = if r.bool()? {
            Some(r.bytes()?.to_vec())
        } else {
            None
        };
        if r.remaining() != 0 {
            return Err(Truncated);
        }
        Ok(Snapshot {
            interface,
            state,
            values,
            experiment,
            time,
            last_successful_time,
            terminated,
            model,
        })
    }
}

fn write_option(w: &mut ByteWriter, v: Option<f64>) {
    match v {
        Some(x) => {
            w.bool(true);
            w.f64(x);
        }
        None => w.bool(false),
    }
}

fn read_option(r: &mut ByteReader) -> Result<Option<f64>, crate::bytes::Truncated> {
    Ok(if r.bool()? { Some(r.f64()?) } else { None })
}

/// Per variable: computed, with an input among its dependencies.
/// The computed Real variables of `M` with (or without) direct feedthrough, whose values
/// are checked finite after each refresh of that part.
fn computed_reals<M: Model>(feedthrough: bool) -> Vec<u32> {
    let flags = feedthrough_flags(M::variables());
    M::variables()
        .iter()
        .filter(|v| v.ty.base() == BaseType::Real && v.is_computed())
        .filter(|v| flags[v.vr as usize] == feedthrough)
        .map(|v| v.vr)
        .collect()
}

fn feedthrough_flags(variables: &[Variable]) -> Vec<bool> {
    let is_input = |name: &str| {
        variables
            .iter()
            .any(|v| v.name == name && v.causality == Causality::Input)
    };
    variables
        .iter()
        .map(|v| v.is_computed() && v.depends_on.iter().any(|d| is_input(d)))
        .collect()
}

/// Every output of `model` (both parts when it splits them).
fn update_all<M: Model>(model: &M, values: &mut Values) {
    model.update_outputs(values);
    if M::SPLIT_FEEDTHROUGH {
        model.update_feedthrough_outputs(values);
    }
}
