//! What an FMU crate implements: its description and its behaviour over a [`Values`] store.

use crate::bytes::{ByteReader, ByteWriter};
use crate::errors;
use crate::state::Interface;
use crate::units::Unit;
use crate::values::{Value, Values};
use crate::variable::{Start, Twin, Variable};

/// `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// startTime \[s\].
    pub start_time: f64,
    /// stopTime \[s\].
    pub stop_time: f64,
    /// Relative tolerance.
    pub tolerance: f64,
    /// Communication step size \[s\].
    pub step_size: f64,
}

/// The FMU's identity and summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelInfo {
    /// modelIdentifier and modelName.
    pub model_identifier: &'static str,
    /// One-line description (the `description` attribute).
    pub description: &'static str,
    /// Longer summary for `documentation/index.html` (paragraphs separated by blank lines).
    pub documentation: &'static str,
    /// The FMU's version.
    pub version: &'static str,
    /// The default experiment.
    pub default_experiment: DefaultExperiment,
}

/// The experiment set up by the importer (fmi2SetupExperiment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    /// Start time \[s\].
    pub start_time: f64,
    /// Stop time \[s\], if defined.
    pub stop_time: Option<f64>,
    /// Relative tolerance, if defined.
    pub tolerance: Option<f64>,
    /// The interface the instance was created for: under Model Exchange the importer
    /// integrates, and discrete variables change only at events.
    pub interface: Interface,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            interface: Interface::CoSimulation,
        }
    }
}

/// What an event (fmi2NewDiscreteStates) did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// The model ends the run here, for this reason (terminateSimulation).
    pub terminate: Option<String>,
    /// The event changed the continuous states (valuesOfContinuousStatesChanged).
    pub states_changed: bool,
}

/// How a doStep ended.
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step reached the next communication point.
    Complete,
    /// The model ended the run at `time` (inside the step): doStep returns fmi2Discard,
    /// fmi2Terminated becomes true and fmi2LastSuccessfulTime is `time`.
    Ended {
        /// When the run ended \[s\].
        time: f64,
        /// Why, for the log.
        reason: String,
    },
}

/// A documented reason for fmi2ExitInitializationMode to refuse the parameters: the
/// message is `parameter `&lt;name&gt;` = <value>: <rule>` (or names the parameters together).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParameterRule {
    /// The parameters the rule is about (variable names).
    pub parameters: &'static [&'static str],
    /// The rule they must satisfy.
    pub rule: &'static str,
}

/// A Co-Simulation model over the value store: the only code an FMU crate writes besides
/// its variable table. Errors are messages naming the variable and the limit.
pub trait Model: Sized + 'static {
    /// Identity and summary.
    const INFO: ModelInfo;

    /// The variable table (from [`crate::declare_variables!`]).
    fn variables() -> &'static [Variable];

    /// Units the table uses beyond [`crate::units::UNITS`] (a model of one's own brings
    /// its own, with their SI base units), looked up first.
    const UNITS: &'static [Unit] = &[];

    /// The rules `initialize` enforces beyond the variables' min/max, in groups (e.g. the
    /// robot's, shared by every FMU that has the robot parameters, then the FMU's own),
    /// listed in the documentation with the message each breach gives.
    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[];

    /// Checks the parameters in `values` and builds the model at the experiment's start
    /// (fmi2ExitInitializationMode, and whenever outputs are read during initialization).
    fn initialize(values: &Values, experiment: &Experiment) -> Result<Self, String>;

    /// Writes the outputs and calculated parameters from the model's state and the
    /// current inputs in `values` (only those without direct feedthrough with
    /// [`Model::SPLIT_FEEDTHROUGH`]).
    fn update_outputs(&self, values: &mut Values);

    /// Whether the model writes its outputs in two parts: [`Model::update_outputs`] those
    /// without direct feedthrough, [`Model::update_feedthrough_outputs`] those declared
    /// with [`Variable::feedthrough`]. Then an input change recomputes only the latter,
    /// and reading only the former after a step skips the latter.
    const SPLIT_FEEDTHROUGH: bool = false;

    /// With [`Model::SPLIT_FEEDTHROUGH`]: writes the outputs with direct feedthrough.
    fn update_feedthrough_outputs(&self, _values: &mut Values) {}

    /// Advances from `t` to `t + h` \[s\] with the inputs in `values`.
    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepOutcome, String>;

    /// Appends the model's dynamic state (what `initialize` does not rebuild).
    fn save(&self, out: &mut ByteWriter);

    /// Restores the dynamic state written by [`Model::save`] into a freshly initialized
    /// model.
    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String>;

    /// Model Exchange is provided: the table declares the state derivatives
    /// ([`Variable::real_derivative`]), in the order of [`Model::continuous_states`], and
    /// the model implements the functions below. The CS path (`do_step`) and the ME path
    /// share the model's state and equations.
    const MODEL_EXCHANGE: bool = false;

    /// Model Exchange: the number of event indicators.
    const EVENT_INDICATORS: usize = 0;

    /// Model Exchange: a name and a description (with its sign: positive while all is
    /// well) for each event indicator, in order. FMI 3.0 declares them as variables;
    /// as many as [`Model::EVENT_INDICATORS`].
    const EVENT_INDICATOR_VARIABLES: &'static [(&'static str, &'static str)] = &[];

    /// [`Model::directional_derivative`] is implemented and exact
    /// (providesDirectionalDerivative).
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = false;

    /// Model Exchange: the continuous states (as many as the table's state derivatives).
    fn continuous_states(&self, _out: &mut [f64]) {}

    /// Model Exchange: sets the continuous states (finite: checked by the glue).
    fn set_continuous_states(&mut self, _states: &[f64]) {}

    /// Model Exchange: the state derivatives at the current states with the inputs in
    /// `values`.
    fn derivatives(&self, _values: &Values, _out: &mut [f64]) {}

    /// Model Exchange: the event indicators (an event where one changes sign).
    fn event_indicators(&self, _values: &Values, _out: &mut [f64]) {}

    /// Model Exchange: an event at `time` (fmi2NewDiscreteStates, also right after
    /// initialization): the discrete variables take their new values.
    fn event_update(&mut self, _values: &Values, _time: f64) -> EventUpdate {
        EventUpdate::default()
    }

    /// With [`Model::PROVIDES_DIRECTIONAL_DERIVATIVE`]: for each value reference in
    /// `unknown` (Real outputs and state derivatives), the derivative along `seed` over
    /// the `known` ones (Real inputs and continuous states), at the current state and
    /// inputs: Σ_j ∂unknown/∂known_j · seed_j. The references are checked by the glue.
    fn directional_derivative(
        &self,
        _values: &Values,
        _known: &[u32],
        _seed: &[f64],
        _unknown: &[u32],
        _out: &mut [f64],
    ) {
    }
}

/// Builds the model from `values` as every caller must: the Integer twins of the
/// Enumeration parameters resolved first (a twin k > 0 selects item k of its
/// Enumeration, which must then be at its start value or already k), then
/// [`Model::initialize`]. The values as set are kept; the model sees the resolved ones.
pub fn initialize<M: Model>(values: &Values, experiment: &Experiment) -> Result<M, String> {
    match resolve_twins(M::variables(), values)? {
        Some(resolved) => M::initialize(&resolved, experiment),
        None => M::initialize(values, experiment),
    }
}

/// `values` with every twin other than 0 written into its Enumeration, or `None` when
/// no twin is set (nothing to copy).
fn resolve_twins(table: &[Variable], values: &Values) -> Result<Option<Values>, String> {
    let mut resolved: Option<Values> = None;
    for twin in table {
        let Some(Twin { of, ty }) = twin.twin_of else {
            continue;
        };
        let value = values.read::<i32>(twin.vr).unwrap_or_default();
        if value == 0 {
            continue;
        }
        if ty.item(value).is_none() {
            return Err(errors::twin_not_an_item(twin, of, value, ty.items.len()));
        }
        // A table whose twin names nothing (the conformance test catches it) is refused,
        // not a panic inside an importer's call.
        let target = table
            .iter()
            .find(|v| v.name == of)
            .ok_or_else(|| errors::twin_of_nothing(twin, of))?;
        let item = values.read::<i32>(target.vr).unwrap_or_default();
        let start = match target.start {
            Some(Start::Integer(s)) => s,
            _ => item,
        };
        if item != start && item != value {
            return Err(errors::twin_disagrees(twin, value, of, item));
        }
        resolved
            .get_or_insert_with(|| values.clone())
            .slot_mut(target.vr)
            .clone_from(&Value::Integer(value));
    }
    Ok(resolved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variable::Enumeration;

    static KIND: Enumeration = Enumeration {
        name: "Kind",
        items: &[("a", ""), ("b", ""), ("c", "")],
    };

    crate::declare_variables! {
        kind: i32 => Variable::enumeration_parameter(&KIND, 1, "Kind"),
        kind_item: i32 => Variable::enumeration_twin("kind", &KIND, "Kind as an Integer"),
        lost_item: i32 => Variable::enumeration_twin("lost", &KIND, "A twin of nothing"),
    }

    fn with(kind: i32, twin: i32) -> Values {
        let mut values = Values::start(&VARIABLES);
        values.set(vr::kind, kind);
        values.set(vr::kind_item, twin);
        values
    }

    #[test]
    fn a_twin_selects_its_item_or_is_refused_by_name() {
        let table = &VARIABLES[..2];
        let kind_of = |v: &Values| v.get(vr::kind);
        assert_eq!(resolve_twins(table, &with(1, 0)).unwrap(), None);
        // The twin decides while the Enumeration is at its start, or agrees with it.
        for kind in [1, 2] {
            let resolved = resolve_twins(table, &with(kind, 2)).unwrap().unwrap();
            assert_eq!(kind_of(&resolved), 2);
        }
        let e = resolve_twins(table, &with(3, 2)).unwrap_err();
        assert!(
            e.contains("`kind_item` = 2") && e.contains("`kind` = 3"),
            "{e}"
        );
        let e = resolve_twins(table, &with(1, 4)).unwrap_err();
        assert!(e.contains("1 to 3"), "{e}");
        // A twin of a variable the table lacks: an error, not a panic.
        let mut values = with(1, 0);
        values.set(vr::lost_item, 1);
        let e = resolve_twins(&VARIABLES, &values).unwrap_err();
        assert!(e.contains("does not have"), "{e}");
    }
}
