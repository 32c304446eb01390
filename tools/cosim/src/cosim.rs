//! A recorded co-simulation: [`crate::master::Master`] over the components, every
//! output (or a chosen list) recorded at every communication point, after the inputs are
//! set and before the step (see [`crate::master`] for the order). The run ends at the
//! stop time, or when a component returns fmi2Discard (e.g. the plant's body reached the
//! ground): the last row is recorded at its last successful time.

use anyhow::{Context, Result};
use twr_import::OpenedFmu;

pub use crate::master::Scheme;
use crate::master::{Master, parse_start_values};
pub use crate::signal::Signal;
use crate::simulate::Recorder;
use crate::trajectory::{EndReason, RowSink, Trajectory};
use twr_common::limits;

/// One FMU of a co-simulation.
#[derive(Clone, Debug)]
pub struct ComponentSpec<'a> {
    /// Instance name (prefix of its columns: `plant.x`).
    pub name: String,
    /// The opened FMU.
    pub fmu: &'a OpenedFmu,
    /// Start values NAME → text (typed by the model description).
    pub start_values: Vec<(String, String)>,
    /// The outputs to record (None: all).
    pub record: Option<Vec<String>>,
}

/// A co-simulation set-up.
#[derive(Clone, Debug)]
pub struct CosimSpec<'a> {
    /// The components, plant first (see the module doc for the order).
    pub components: Vec<ComponentSpec<'a>>,
    /// Explicit connections `(from "component.output", to "component.input")`; they
    /// replace the by-name wiring of that input.
    pub connections: Vec<(String, String)>,
    /// External signals for inputs `"component.input"`.
    pub signals: Vec<(String, Signal)>,
    /// Start time \[s\].
    pub start_time: f64,
    /// Stop time \[s\].
    pub stop_time: f64,
    /// Communication step \[s\] (default 1 ms in the CLI).
    pub step: f64,
    /// Run even when the run is very long (see [`twr_common::limits::confirm_run`]).
    pub yes: bool,
    /// How outputs reach inputs (see [`crate::master`]).
    pub scheme: Scheme,
    /// Also wire every input to the output of the same name of another component (off
    /// for an SSP, whose connections are all listed).
    pub wire_by_name: bool,
}

impl<'a> ComponentSpec<'a> {
    /// The components named `names`, each with its FMU and start values, every output
    /// recorded.
    pub fn recording_all(
        names: &[String],
        fmus: &[&'a OpenedFmu],
        start_values: Vec<Vec<(String, String)>>,
    ) -> Vec<Self> {
        names
            .iter()
            .zip(fmus)
            .zip(start_values)
            .map(|((name, fmu), start_values)| ComponentSpec {
                name: name.clone(),
                fmu,
                start_values,
                record: None,
            })
            .collect()
    }
}

/// The signal `twr cosim` drives the `controller.v_ref` input with: the constant `v_ref`,
/// if it is given and the component named `controller` has that input.
pub fn speed_reference(
    names: &[String],
    fmus: &[&OpenedFmu],
    v_ref: Option<f64>,
) -> Vec<(String, Signal)> {
    match (v_ref, names.iter().position(|n| n == "controller")) {
        (Some(v), Some(c)) if fmus[c].model_description.find("v_ref").is_some() => {
            vec![("controller.v_ref".to_owned(), Signal::Constant(v))]
        }
        _ => Vec::new(),
    }
}

/// Runs the co-simulation; the trajectory's columns are `time`, then each component's
/// recorded outputs as `component.name`.
pub fn cosimulate(spec: &CosimSpec) -> Result<Trajectory> {
    let mut trajectory = Trajectory::empty();
    trajectory.ended = cosimulate_to(spec, &mut trajectory)?;
    Ok(trajectory)
}

/// [`cosimulate`] with each row handed to `sink` as it is recorded; returns why it ended.
pub fn cosimulate_to(spec: &CosimSpec, sink: &mut dyn RowSink) -> Result<EndReason> {
    let steps = limits::steps(spec.start_time, spec.stop_time, spec.step, "--stop/--step")?;
    let components: Vec<(String, &OpenedFmu)> = spec
        .components
        .iter()
        .map(|c| (c.name.clone(), c.fmu))
        .collect();
    let mut master = Master::wired(
        &components,
        &spec.connections,
        &spec.signals,
        spec.wire_by_name,
    )?;
    spec.scheme.check_grid(spec.start_time, spec.step)?;
    master.set_scheme(spec.scheme);
    for w in master.warnings() {
        twr_common::warning!("{w}");
    }
    let mut start_values = Vec::new();
    let mut recorders = Vec::new();
    for c in &spec.components {
        let md = &c.fmu.model_description;
        start_values.push(parse_start_values(md, &c.start_values).with_context(|| c.name.clone())?);
        recorders.push(match &c.record {
            None => Recorder::new(md),
            Some(names) => {
                Recorder::only(md, names).with_context(|| format!("recording {}", c.name))?
            }
        });
    }
    let width = 1 + recorders.iter().map(|r| r.names.len() - 1).sum::<usize>();
    limits::confirm_run(steps, width, spec.yes)?;
    master.initialize(start_values, spec.start_time, spec.stop_time)?;

    let mut names = vec!["time".to_owned()];
    for (c, r) in spec.components.iter().zip(&recorders) {
        names.extend(r.names[1..].iter().map(|n| format!("{}.{n}", c.name)));
    }
    sink.columns(&names)?;
    // The recorders read through the master: one fmi2GetReal per component and step
    // serves the connections and the row.
    let plans: Vec<_> = recorders
        .iter()
        .enumerate()
        .map(|(i, r)| master.plan_reals(i, r.real_vrs()))
        .collect();
    let mut row = Vec::with_capacity(width);
    let mut record = |master: &mut Master, recorders: &mut [Recorder], t: f64| -> Result<()> {
        row.clear();
        row.push(t);
        for (i, r) in recorders.iter_mut().enumerate() {
            r.read_reals_with(|_, out| master.read_reals(i, &plans[i], out), &mut row)?;
            r.read_others(master.instance(i), &mut row)?;
        }
        sink.row(&row)
    };

    let mut ended = EndReason::StopTime;
    twr_import::watchdog::set_context("the co-simulation run");
    for k in 0..=steps {
        let (t, h) = spec
            .scheme
            .communication_point(spec.start_time, spec.step, k);
        master.propagate(t)?;
        record(&mut master, &mut recorders, t)?;
        if k == steps {
            break;
        }
        if let Some(end) = master.step(t, h)? {
            record(&mut master, &mut recorders, end.time)?;
            ended = if end.terminated {
                EndReason::Terminated { time: end.time }
            } else {
                EndReason::Discarded { time: end.time }
            };
            break;
        }
    }
    master.terminate();
    Ok(ended)
}
