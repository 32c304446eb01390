//! A recorded co-simulation: [`crate::master::Master`] over the components, every
//! output (or a chosen list) recorded at every communication point, after the inputs are
//! set and before the step (see [`crate::master`] for the order). The run ends at the
//! stop time, or when a component returns fmi2Discard (e.g. the plant's body reached the
//! ground): the last row is recorded at its last successful time.

use anyhow::{Context, Result, bail};
use twr_import::OpenedFmu;

use crate::master::{Master, parse_start_values};
pub use crate::signal::Signal;
use crate::simulate::Recorder;
use crate::trajectory::{EndReason, Trajectory};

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
    /// Start time [s].
    pub start_time: f64,
    /// Stop time [s].
    pub stop_time: f64,
    /// Communication step [s] (default 1 ms in the CLI).
    pub step: f64,
}

/// Runs the co-simulation; the trajectory's columns are `time`, then each component's
/// recorded outputs as `component.name`.
pub fn cosimulate(spec: &CosimSpec) -> Result<Trajectory> {
    if !(spec.step.is_finite() && spec.step > 0.0) {
        bail!("the communication step {} s must be > 0", spec.step);
    }
    if spec.stop_time.is_nan() || spec.stop_time <= spec.start_time {
        bail!(
            "the stop time {} s must be after the start time {} s",
            spec.stop_time,
            spec.start_time
        );
    }
    let components: Vec<(String, &OpenedFmu)> = spec
        .components
        .iter()
        .map(|c| (c.name.clone(), c.fmu))
        .collect();
    let mut master = Master::new(&components, &spec.connections, &spec.signals)?;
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
    master.initialize(start_values, spec.start_time, spec.stop_time)?;

    let mut names = vec!["time".to_owned()];
    for (c, r) in spec.components.iter().zip(&recorders) {
        names.extend(r.names[1..].iter().map(|n| format!("{}.{n}", c.name)));
    }
    let width = names.len();
    let record = |master: &Master, recorders: &mut [Recorder], t: f64| -> Result<Vec<f64>> {
        let mut row = Vec::with_capacity(width);
        row.push(t);
        for (i, r) in recorders.iter_mut().enumerate() {
            r.read_into(master.instance(i), &mut row)?;
        }
        Ok(row)
    };

    let steps = ((spec.stop_time - spec.start_time) / spec.step - 1e-9).ceil() as u64;
    let mut rows = Vec::with_capacity(steps as usize + 2);
    let mut ended = EndReason::StopTime;
    for k in 0..=steps {
        let t = spec.start_time + k as f64 * spec.step;
        master.propagate(t)?;
        rows.push(record(&master, &mut recorders, t)?);
        if k == steps {
            break;
        }
        if let Some(end) = master.step(t, spec.step)? {
            rows.push(record(&master, &mut recorders, end.time)?);
            ended = if end.terminated {
                EndReason::Terminated { time: end.time }
            } else {
                EndReason::Discarded { time: end.time }
            };
            break;
        }
    }
    master.terminate();
    Ok(Trajectory {
        names,
        rows,
        ended,
        warnings: Vec::new(),
    })
}
