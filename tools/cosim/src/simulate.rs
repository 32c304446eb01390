//! A fixed-step run of one Co-Simulation FMU with the semantics of `fmpy.simulate_fmu`
//! (fmpy 0.3.32, `simulateCS`), so that both give the same numbers bit for bit:
//!
//! - defaults: start time from DefaultExperiment or 0; stop time from DefaultExperiment or
//!   start + 1 s; tolerance from DefaultExperiment (passed only if known); the communication
//!   step from DefaultExperiment `stepSize`, doubled until there are at most 1000 steps, or
//!   else fmpy's `auto_interval` (500–1000 steps);
//! - instantiate → setupExperiment(tolerance?, start, stop) → start values settable in
//!   Instantiated → enterInitializationMode → remaining start values → inputs at t0 →
//!   exitInitializationMode → outputs recorded at t0;
//! - step n: the communication point `start + (n+1)·h` (computed, not accumulated), cut
//!   to the next input event and to the stop time; inputs set at t; doStep(t, next − t);
//!   outputs recorded at `next`;
//! - fmi2Discard: fmi2GetBooleanStatus(fmi2Terminated), fmi2GetRealStatus(
//!   fmi2LastSuccessfulTime), a last row at that time, stop.

use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail, ensure};
use twr_import::{Fmi2Instance, Fmi2Library, InstantiateOptions, Slave, StepEnd};

use crate::input::{BoundInput, InputTable, isclose};
use crate::trajectory::{EndReason, RowSink, Trajectory};
use twr_common::limits;
use twr_import::OpenedFmu;
use twr_import::model_description::{
    BaseType, Causality, Initial, ModelDescription, ScalarVariable, Variability, VariableKind,
    parse_xml_bool,
};

/// What to simulate; `None` fields take fmpy's defaults (see the module documentation).
#[derive(Clone, Debug, Default)]
pub struct SimulationOptions {
    /// Start time (s).
    pub start_time: Option<f64>,
    /// Stop time (s).
    pub stop_time: Option<f64>,
    /// Communication step size = output interval (s).
    pub step_size: Option<f64>,
    /// Relative tolerance passed to fmi2SetupExperiment.
    pub tolerance: Option<f64>,
    /// Start values as `(name, text)`: Real, Integer, Boolean (`true`/`false`/`1`/`0`),
    /// String, Enumeration (item name or number).
    pub start_values: Vec<(String, String)>,
    /// Input signals.
    pub input: Option<InputTable>,
    /// `loggingOn` of fmi2Instantiate.
    pub logging_on: bool,
    /// Print the FMU's log messages to stderr as they arrive.
    pub echo_log: bool,
    /// Run even when the run is very long (see [`twr_common::limits::confirm_run`]).
    pub yes: bool,
}

/// Start, stop (s), step (s) and tolerance after applying the defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    /// Start time (s).
    pub start_time: f64,
    /// Stop time (s).
    pub stop_time: f64,
    /// Communication step (s).
    pub step_size: f64,
    /// Relative tolerance, if any.
    pub tolerance: Option<f64>,
}

impl Experiment {
    /// Applies fmpy's defaults to the options. The FMU's DefaultExperiment is checked
    /// like the user's values (finite times, a positive step): a value it cannot use is an
    /// error naming it, never a loop or a guess.
    pub fn resolve(md: &ModelDescription, options: &SimulationOptions) -> Result<Self> {
        let de = md.default_experiment;
        let check = |value: Option<f64>, what: &str, positive: bool| -> Result<Option<f64>> {
            if let Some(v) = value {
                ensure!(
                    v.is_finite() && (!positive || v > 0.0),
                    "the FMU's DefaultExperiment {what} = {} is not {}",
                    limits::num(v),
                    if positive {
                        "a positive number"
                    } else {
                        "finite"
                    }
                );
            }
            Ok(value)
        };
        let de_start = check(de.start_time, "startTime", false)?;
        let de_stop = check(de.stop_time, "stopTime", false)?;
        let de_step = check(de.step_size, "stepSize", true)?;
        let de_tolerance = check(de.tolerance, "tolerance", true)?;
        let start_time = options.start_time.or(de_start).unwrap_or(0.0);
        let stop_time = options.stop_time.or(de_stop).unwrap_or(start_time + 1.0);
        ensure!(
            start_time.is_finite() && stop_time.is_finite(),
            "--start/--stop: the times {} s and {} s must be finite",
            limits::num(start_time),
            limits::num(stop_time)
        );
        ensure!(
            stop_time > start_time,
            "the stop time {} s is not after the start time {} s",
            limits::num(stop_time),
            limits::num(start_time)
        );
        let tolerance = options.tolerance.or(de_tolerance);
        if let Some(t) = tolerance {
            ensure!(
                t.is_finite() && t > 0.0,
                "--tolerance {}: must be a positive number",
                limits::num(t)
            );
        }
        let step_size = match options.step_size {
            Some(h) => h,
            None => match de_step {
                Some(mut h) => {
                    while (stop_time - start_time) / h > 1000.0 {
                        h *= 2.0;
                    }
                    h
                }
                None => auto_interval(stop_time - start_time),
            },
        };
        limits::steps(start_time, stop_time, step_size, "--start/--stop/--step")?;
        Ok(Experiment {
            start_time,
            stop_time,
            step_size,
            tolerance,
        })
    }
}

/// fmpy's `auto_interval`: a round interval that divides `t` (s) into 500–1000 steps.
pub fn auto_interval(t: f64) -> f64 {
    let mut h = 10f64.powf(round_half_even(t.log10()) - 3.0);
    let n_samples = t / h;
    if n_samples >= 2500.0 {
        h *= 5.0;
    } else if n_samples >= 2000.0 {
        h *= 4.0;
    } else if n_samples >= 1000.0 {
        h *= 2.0;
    } else if n_samples <= 200.0 {
        h /= 5.0;
    } else if n_samples <= 250.0 {
        h /= 4.0;
    } else if n_samples <= 500.0 {
        h /= 2.0;
    }
    h
}

/// `numpy.round` (ties to even).
fn round_half_even(x: f64) -> f64 {
    let r = x.round();
    if (x - x.trunc()).abs() == 0.5 {
        2.0 * (x / 2.0).round()
    } else {
        r
    }
}

/// A `--set NAME=VALUE` argument as (name, value text); `NAME_deg=VALUE` sets `NAME` to
/// VALUE degrees in radians, as the scenario files do.
pub fn start_value_arg(arg: &str) -> Result<(String, String)> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| anyhow!("--set {arg}: expected NAME=VALUE"))?;
    let name = name.trim();
    match name.strip_suffix("_deg") {
        Some(base) if !base.is_empty() => {
            let degrees: f64 = value
                .trim()
                .parse()
                .map_err(|_| anyhow!("--set {arg}: a value in degrees must be a number"))?;
            let radians = degrees.to_radians();
            if !radians.is_finite() {
                bail!("--set {arg}: {degrees} is not a finite number");
            }
            Ok((base.to_owned(), format!("{radians:?}")))
        }
        _ => Ok((name.to_owned(), value.to_owned())),
    }
}

/// A start value converted to the variable's type.
#[derive(Clone, Debug, PartialEq)]
pub enum StartValue {
    /// For a Real variable.
    Real(f64),
    /// For an Integer or Enumeration variable.
    Integer(i32),
    /// For a Boolean variable.
    Boolean(bool),
    /// For a String variable.
    String(String),
}

impl StartValue {
    /// Parses `text` for `variable`: Boolean takes `true`/`false`/`1`/`0` (any case),
    /// Enumeration an item name or its number.
    pub fn parse(md: &ModelDescription, variable: &ScalarVariable, text: &str) -> Result<Self> {
        let text = text.trim();
        let bad = |what: &str| anyhow!("\"{text}\" is not {what} (variable \"{}\")", variable.name);
        Ok(match &variable.kind {
            VariableKind::Real { .. } => StartValue::Real(text.parse().map_err(|_| bad("a Real"))?),
            VariableKind::Integer { .. } => {
                StartValue::Integer(text.parse().map_err(|_| bad("an Integer"))?)
            }
            VariableKind::Boolean { .. } => StartValue::Boolean(
                parse_xml_bool(&text.to_ascii_lowercase()).ok_or_else(|| bad("a Boolean"))?,
            ),
            VariableKind::String { .. } => StartValue::String(text.to_owned()),
            VariableKind::Enumeration { declared_type, .. } => {
                let items = md.enumeration_items(declared_type).unwrap_or_default();
                match items.iter().find(|item| item.name == text) {
                    Some(item) => StartValue::Integer(item.value),
                    None => StartValue::Integer(text.parse().map_err(|_| {
                        let names: Vec<&str> = items.iter().map(|i| i.name.as_str()).collect();
                        bad(&format!(
                            "an item of {declared_type} ({})",
                            names.join(", ")
                        ))
                    })?),
                }
            }
        })
    }

    /// Sets the value on `instance` (variable `vr`).
    pub fn set(&self, instance: &Slave, vr: u32) -> Result<()> {
        match self {
            StartValue::Real(v) => instance.set_real(&[vr], &[*v])?,
            StartValue::Integer(v) => instance.set_integer(&[vr], &[*v])?,
            StartValue::Boolean(v) => instance.set_boolean(&[vr], &[*v])?,
            StartValue::String(v) => instance.set_string(&[vr], &[v.as_str()])?,
        }
        Ok(())
    }
}

/// fmpy's `settable_in_instantiated`.
pub fn settable_in_instantiated(v: &ScalarVariable) -> bool {
    v.causality == Causality::Input
        || (v.variability != Variability::Constant
            && matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Exact)
            ))
}

/// The variable `name` of `md` if a start value can be set for it (before or in
/// Initialization Mode, as fmpy decides); otherwise an error saying why, with the
/// variables that can be set.
pub fn settable_variable<'a>(md: &'a ModelDescription, name: &str) -> Result<&'a ScalarVariable> {
    let settable =
        |v: &ScalarVariable| settable_in_instantiated(v) || settable_in_initialization_mode(v);
    let choices = || {
        let names: Vec<&str> = md
            .variables
            .iter()
            .filter(|v| settable(v))
            .map(|v| v.name.as_str())
            .collect();
        format!("{} can set: {}", md.model_name, names.join(", "))
    };
    let Some(v) = md.find(name) else {
        let hint =
            twr_common::suggest::did_you_mean(name, md.variables.iter().map(|v| v.name.as_str()));
        bail!("the model has no variable \"{name}\"{hint} ({})", choices());
    };
    if !settable(v) {
        let what = match v.causality {
            Causality::Output => "an output, computed by the FMU",
            Causality::Local => "a local variable, computed by the FMU",
            Causality::CalculatedParameter => {
                "a calculated parameter, computed from the parameters"
            }
            Causality::Independent => "the independent variable (time)",
            _ if v.variability == Variability::Constant => "a constant",
            _ => "calculated by the FMU (initial = \"calculated\")",
        };
        bail!("\"{name}\" cannot be set: it is {what} ({})", choices());
    }
    Ok(v)
}

/// fmpy's `settable_in_initialization_mode`.
pub fn settable_in_initialization_mode(v: &ScalarVariable) -> bool {
    v.causality == Causality::Input
        || (v.causality != Causality::Parameter && v.variability == Variability::Tunable)
        || (v.variability != Variability::Constant && v.effective_initial() == Some(Initial::Exact))
}

/// The recorded outputs, grouped by type for one batched get per type.
pub struct Recorder {
    /// `time`, then the recorded outputs' names.
    pub names: Vec<String>,
    real: (Vec<u32>, Vec<usize>, Vec<f64>),
    integer: (Vec<u32>, Vec<usize>, Vec<i32>),
    boolean: (Vec<u32>, Vec<usize>, Vec<bool>),
    row: Vec<f64>,
}

impl Recorder {
    /// Every output as fmpy's recorder has them: the Reals, then the Integers
    /// (Enumerations among them), then the Booleans, each in model-description order;
    /// String outputs are skipped (as fmpy does).
    pub fn new(md: &ModelDescription) -> Self {
        let mut recorder = Recorder {
            names: vec!["time".to_owned()],
            real: Default::default(),
            integer: Default::default(),
            boolean: Default::default(),
            row: Vec::new(),
        };
        for base in [BaseType::Real, BaseType::Integer, BaseType::Boolean] {
            for v in md
                .output_variables()
                .filter(|v| v.name != "time" && v.kind.base_type() == base)
            {
                let column = recorder.names.len();
                let vr = v.value_reference;
                match base {
                    BaseType::Real => push3(&mut recorder.real, vr, column, 0.0),
                    BaseType::Integer => push3(&mut recorder.integer, vr, column, 0),
                    _ => push3(&mut recorder.boolean, vr, column, false),
                }
                recorder.names.push(v.name.clone());
            }
        }
        recorder
    }

    /// Only the outputs `names` (in that order); an unknown name or a non-output is an error.
    pub fn only(md: &ModelDescription, names: &[String]) -> Result<Self> {
        let mut recorder = Recorder {
            names: vec!["time".to_owned()],
            real: Default::default(),
            integer: Default::default(),
            boolean: Default::default(),
            row: Vec::new(),
        };
        for name in names {
            let v = md
                .find(name)
                .filter(|v| v.causality == Causality::Output)
                .ok_or_else(|| anyhow!("the model has no output \"{name}\""))?;
            let column = recorder.names.len();
            let vr = v.value_reference;
            match v.kind.base_type() {
                BaseType::Real => push3(&mut recorder.real, vr, column, 0.0),
                BaseType::Integer => push3(&mut recorder.integer, vr, column, 0),
                BaseType::Boolean => push3(&mut recorder.boolean, vr, column, false),
                BaseType::String => bail!("String output \"{name}\" cannot be recorded"),
            }
            recorder.names.push(v.name.clone());
        }
        Ok(recorder)
    }

    /// Reads the outputs and hands the row (at `time`) to `sink`.
    fn sample(&mut self, instance: &Slave, time: f64, sink: &mut dyn RowSink) -> Result<()> {
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        row.push(time);
        self.read_into(instance, &mut row)?;
        sink.row(&row)?;
        self.row = row;
        Ok(())
    }

    /// Appends the current outputs (without time) to `row`, one batched get per type and
    /// no allocation beyond `row`'s growth.
    pub fn read_into(&mut self, instance: &Slave, row: &mut Vec<f64>) -> Result<()> {
        self.read_reals_with(|vrs, out| Ok(instance.get_real(vrs, out)?), row)?;
        self.read_others(instance, row)
    }

    /// The Real outputs this recorder reads, in the order [`Recorder::read_reals_with`]
    /// asks for them.
    pub fn real_vrs(&self) -> &[u32] {
        &self.real.0
    }

    /// The first half of [`Recorder::read_into`]: appends this recorder's columns to
    /// `row` with the Real values from `reals` (vrs, out), e.g. a master that has read
    /// them this step already; [`Recorder::read_others`] fills the rest.
    pub fn read_reals_with(
        &mut self,
        reals: impl FnOnce(&[u32], &mut [f64]) -> Result<()>,
        row: &mut Vec<f64>,
    ) -> Result<()> {
        let base = row.len() - 1;
        row.resize(base + self.names.len(), 0.0);
        let (vrs, columns, values) = &mut self.real;
        if !vrs.is_empty() {
            reals(vrs, values)?;
            for (&c, &v) in columns.iter().zip(values.iter()) {
                row[base + c] = v;
            }
        }
        Ok(())
    }

    /// The second half of [`Recorder::read_into`]: the Integer and Boolean outputs into
    /// the columns [`Recorder::read_reals_with`] appended.
    pub fn read_others(&mut self, instance: &Slave, row: &mut [f64]) -> Result<()> {
        let base = row.len() - self.names.len();
        let (vrs, columns, values) = &mut self.integer;
        if !vrs.is_empty() {
            instance.get_integer(vrs, values)?;
            for (&c, &v) in columns.iter().zip(values.iter()) {
                row[base + c] = f64::from(v);
            }
        }
        let (vrs, columns, values) = &mut self.boolean;
        if !vrs.is_empty() {
            instance.get_boolean(vrs, values)?;
            for (&c, &v) in columns.iter().zip(values.iter()) {
                row[base + c] = if v { 1.0 } else { 0.0 };
            }
        }
        Ok(())
    }
}

fn push3<T>(group: &mut (Vec<u32>, Vec<usize>, Vec<T>), vr: u32, column: usize, zero: T) {
    group.0.push(vr);
    group.1.push(column);
    group.2.push(zero);
}

/// How a run ended, for a caller that streamed its rows.
#[derive(Clone, Debug, PartialEq)]
pub struct RunEnd {
    /// Why it ended.
    pub ended: EndReason,
    /// Non-fatal remarks (e.g. an input without a column), as fmpy prints them.
    pub warnings: Vec<String>,
    /// Communication steps completed.
    pub steps: u64,
}

/// Runs an opened FMU (FMI 2.0 or 3.0), its rows in memory.
pub fn simulate(fmu: &OpenedFmu, options: &SimulationOptions) -> Result<Trajectory> {
    let mut trajectory = Trajectory::empty();
    let end = simulate_to(fmu, options, &mut trajectory)?;
    trajectory.ended = end.ended;
    trajectory.warnings = end.warnings;
    Ok(trajectory)
}

/// Runs an opened FMU (FMI 2.0 or 3.0), each row handed to `sink` as it is recorded.
pub fn simulate_to(
    fmu: &OpenedFmu,
    options: &SimulationOptions,
    sink: &mut dyn RowSink,
) -> Result<RunEnd> {
    let md = &fmu.model_description;
    run(md, options, sink, || {
        Ok(Slave::instantiate(
            fmu,
            md.model_identifier()?,
            instantiate_options(options),
        )?)
    })
}

fn instantiate_options(options: &SimulationOptions) -> InstantiateOptions {
    InstantiateOptions {
        logging_on: options.logging_on,
        visible: false,
        echo_to_stderr: options.echo_log,
        model_exchange: false,
    }
}

/// Runs a loaded library described by `md` (for tests that load a cdylib directly).
pub fn simulate_library(
    library: &Arc<Fmi2Library>,
    md: &ModelDescription,
    resource_uri: &str,
    options: &SimulationOptions,
) -> Result<Trajectory> {
    let mut trajectory = Trajectory::empty();
    let end = simulate_library_to(library, md, resource_uri, options, &mut trajectory)?;
    trajectory.ended = end.ended;
    trajectory.warnings = end.warnings;
    Ok(trajectory)
}

/// [`simulate_library`] with the rows handed to `sink`.
pub fn simulate_library_to(
    library: &Arc<Fmi2Library>,
    md: &ModelDescription,
    resource_uri: &str,
    options: &SimulationOptions,
    sink: &mut dyn RowSink,
) -> Result<RunEnd> {
    run(md, options, sink, || {
        Ok(Slave::V2(Fmi2Instance::instantiate_with(
            library,
            md.model_identifier()?,
            &md.guid,
            resource_uri,
            instantiate_options(options),
        )?))
    })
}

/// The run of [`simulate_to`], with the instance from `instantiate` (called once the
/// options are checked).
fn run(
    md: &ModelDescription,
    options: &SimulationOptions,
    sink: &mut dyn RowSink,
    instantiate: impl FnOnce() -> Result<Slave>,
) -> Result<RunEnd> {
    let experiment = Experiment::resolve(md, options)?;
    let id = md.model_identifier()?;
    let cs = md
        .co_simulation
        .as_ref()
        .expect("checked by model_identifier");

    // Convert every start value before touching the FMU.
    let mut pending: Vec<(String, StartValue)> = Vec::new();
    for (name, text) in &options.start_values {
        let variable = settable_variable(md, name)?;
        pending.push((name.clone(), StartValue::parse(md, variable, text)?));
    }

    let mut warnings = Vec::new();
    let mut input = match &options.input {
        Some(table) => {
            let (bound, w) = BoundInput::bind(table, md)?;
            warnings.extend(w);
            Some(bound)
        }
        None => None,
    };

    let instance = instantiate()?;
    let t0 = experiment.start_time;
    let stop = experiment.stop_time;
    instance.setup_experiment(experiment.tolerance, t0, Some(stop))?;
    apply_start_values(&instance, md, &mut pending, settable_in_instantiated)?;
    instance.enter_initialization_mode()?;
    apply_start_values(&instance, md, &mut pending, settable_in_initialization_mode)?;
    if !pending.is_empty() {
        let names: Vec<&str> = pending.iter().map(|(n, _)| n.as_str()).collect();
        bail!(
            "the start values for the following variables could not be set: {}",
            names.join(", ")
        );
    }
    if let Some(input) = &mut input {
        input.apply(&instance, t0, false)?;
    }
    instance.exit_initialization_mode()?;

    let mut recorder = Recorder::new(md);
    let steps = limits::steps(t0, stop, experiment.step_size, "--start/--stop/--step")?;
    limits::confirm_run(steps, recorder.names.len(), options.yes)?;
    sink.columns(&recorder.names)?;
    recorder.sample(&instance, t0, sink)?;

    let variable_step = cs.can_handle_variable_communication_step_size;
    let h = experiment.step_size;
    let mut time = t0;
    let mut n_steps: u64 = 0;
    let mut ended = EndReason::StopTime;
    loop {
        if time > stop || isclose(time, stop) {
            break;
        }
        let next_regular = t0 + (n_steps + 1) as f64 * h;
        let mut next = next_regular;
        let next_event = input.as_ref().map_or(f64::INFINITY, |i| i.next_event(time));
        if variable_step && next > next_event && !isclose(next, next_event) {
            next = next_event;
        }
        if next > stop && !isclose(next, stop) {
            if variable_step {
                next = stop;
            } else {
                break;
            }
        }
        if let Some(input) = &mut input {
            input.apply(&instance, time, true)?;
        }
        match instance
            .do_step(time, next - time)
            .with_context(|| format!("at t = {time} s"))?
        {
            StepEnd::Complete => {
                time = next;
                recorder.sample(&instance, time, sink)?;
            }
            StepEnd::Ended {
                time: last,
                terminated,
            } => {
                let last = limits::last_successful_time(id, last, time, next - time)?;
                recorder.sample(&instance, last, sink)?;
                ended = if terminated {
                    EndReason::Terminated { time: last }
                } else {
                    EndReason::Discarded { time: last }
                };
                break;
            }
        }
        if isclose(time, next_regular) {
            n_steps += 1;
        }
    }
    instance.terminate()?;
    Ok(RunEnd {
        ended,
        warnings,
        steps: n_steps,
    })
}

/// Sets, in model-description order, the pending values whose variables `settable`
/// accepts, and removes them from `pending` (as fmpy's `apply_start_values`).
pub fn apply_start_values(
    instance: &Slave,
    md: &ModelDescription,
    pending: &mut Vec<(String, StartValue)>,
    settable: fn(&ScalarVariable) -> bool,
) -> Result<()> {
    for variable in &md.variables {
        let Some(i) = pending.iter().position(|(n, _)| *n == variable.name) else {
            continue;
        };
        if !settable(variable) {
            continue;
        }
        let (name, value) = pending.remove(i);
        value
            .set(instance, variable.value_reference)
            .with_context(|| format!("setting the start value of \"{name}\""))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_interval_matches_fmpy() {
        // Values printed by fmpy.util.auto_interval.
        assert_eq!(auto_interval(1.0), 0.002);
        assert_eq!(auto_interval(10.0), 0.02);
        assert_eq!(auto_interval(3.0), 0.005);
        assert_eq!(auto_interval(2.0), 0.004);
        assert_eq!(auto_interval(0.7), 0.001);
        assert_eq!(auto_interval(5.0), 0.005);
        assert_eq!(auto_interval(100.0), 0.2);
        assert_eq!(auto_interval(30.0), 0.05);
    }

    #[test]
    fn round_half_even_is_numpys() {
        assert_eq!(round_half_even(0.5), 0.0);
        assert_eq!(round_half_even(1.5), 2.0);
        assert_eq!(round_half_even(2.5), 2.0);
        assert_eq!(round_half_even(-0.5), -0.0);
        assert_eq!(round_half_even(0.49), 0.0);
        assert_eq!(round_half_even(0.51), 1.0);
    }
}
