//! The co-simulation master: any number of FMI 2.0 Co-Simulation FMUs, inputs wired to
//! outputs of the same name (explicit connections override), external time signals for
//! inputs nobody drives, fixed communication steps, every output recorded at every step.
//!
//! The order at each communication point t_k = t_0 + k h (computed, not accumulated):
//! 1. external signals are applied at t_k;
//! 2. for each component in *propagation order* (the reverse of the list: the controller
//!    before the plant for `[plant, controller]`), its connected inputs are set from the
//!    current outputs of their sources, so a controller's direct-feedthrough output is
//!    fresh when the plant reads it;
//! 3. every output of every component is recorded at t_k (after all inputs are set);
//! 4. every component does fmi2DoStep(t_k, h), in list order.
//!
//! The run ends at the stop time, or when a component returns fmi2Discard (e.g. the
//! plant's body reached the ground): the last row is recorded at its last successful time.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use twr_fmi2::import::{Fmi2Instance, Fmi2Library, InstantiateOptions};
use twr_fmi2::types::{Fmi2Status, Fmi2StatusKind};

use crate::fmu_archive::OpenedFmu;
use crate::modeldescription::{BaseType, Causality};
use crate::simulate::{
    Recorder, StartValue, apply_start_values, settable_in_initialization_mode,
    settable_in_instantiated,
};
use crate::trajectory::{EndReason, Trajectory};

/// A time signal for an input: constant, steps (held), or a ramp.
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// The same value at all times.
    Constant(f64),
    /// `(t_i, v_i)` sorted by time: v_i from t_i on (v_0 before t_0).
    Steps(Vec<(f64, f64)>),
    /// v0 until t0, linear to v1 at t1, v1 after.
    Ramp {
        /// Ramp start [s].
        t0: f64,
        /// Ramp end [s].
        t1: f64,
        /// Value before t0.
        v0: f64,
        /// Value after t1.
        v1: f64,
    },
}

impl Signal {
    /// The value at time `t` [s].
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Steps(steps) => {
                let i = steps.partition_point(|(ti, _)| *ti <= t);
                steps[i.saturating_sub(1)].1
            }
            Signal::Ramp { t0, t1, v0, v1 } => {
                if t <= *t0 {
                    *v0
                } else if t >= *t1 {
                    *v1
                } else {
                    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                }
            }
        }
    }
}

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

struct Live {
    name: String,
    instance: Fmi2Instance,
    recorder: Recorder,
}

/// Where an input's value comes from.
enum Source {
    Output {
        component: usize,
        vr: u32,
        base: BaseType,
    },
    Signal(Signal),
}

struct Wire {
    component: usize,
    vr: u32,
    base: BaseType,
    source: Source,
}

/// The wires into one component from one source, set with one batched call per step
/// (one get and one set instead of one pair per variable).
struct Batch {
    target: usize,
    from: BatchSource,
    /// The target's input value references.
    vrs: Vec<u32>,
}

enum BatchSource {
    /// Real outputs of a component, in the order of `vrs`.
    Reals {
        component: usize,
        vrs: Vec<u32>,
        buffer: Vec<f64>,
    },
    /// One wire of another type.
    Other {
        component: usize,
        vr: u32,
        base: BaseType,
    },
    /// External signals, in the order of `vrs`.
    Signals {
        signals: Vec<Signal>,
        buffer: Vec<f64>,
        /// The values set last (inputs hold their value: an unchanged signal, such as a
        /// constant speed reference, is not set again).
        last: Option<Vec<f64>>,
    },
}

/// Groups wires (already in propagation order) into batches, keeping each target's
/// inputs together and in that order.
fn batches(wires: Vec<Wire>) -> Result<Vec<Batch>> {
    let mut out: Vec<Batch> = Vec::new();
    for w in wires {
        if let Source::Output { base, .. } = &w.source
            && *base != w.base
        {
            bail!("cannot connect a {base:?} output to a {:?} input", w.base);
        }
        let joined = out
            .last_mut()
            .filter(|b| b.target == w.component)
            .and_then(|b| match (&mut b.from, &w.source) {
                (
                    BatchSource::Signals {
                        signals, buffer, ..
                    },
                    Source::Signal(s),
                ) => {
                    signals.push(s.clone());
                    buffer.push(0.0);
                    Some(b)
                }
                (
                    BatchSource::Reals {
                        component,
                        vrs,
                        buffer,
                    },
                    Source::Output {
                        component: c,
                        vr,
                        base: BaseType::Real,
                    },
                ) if component == c && w.base == BaseType::Real => {
                    vrs.push(*vr);
                    buffer.push(0.0);
                    Some(b)
                }
                _ => None,
            });
        match joined {
            Some(b) => b.vrs.push(w.vr),
            None => {
                let from = match w.source {
                    Source::Signal(s) => BatchSource::Signals {
                        signals: vec![s],
                        buffer: vec![0.0],
                        last: None,
                    },
                    Source::Output {
                        component,
                        vr,
                        base: BaseType::Real,
                    } if w.base == BaseType::Real => BatchSource::Reals {
                        component,
                        vrs: vec![vr],
                        buffer: vec![0.0],
                    },
                    Source::Output {
                        component,
                        vr,
                        base,
                    } => BatchSource::Other {
                        component,
                        vr,
                        base,
                    },
                };
                out.push(Batch {
                    target: w.component,
                    from,
                    vrs: vec![w.vr],
                });
            }
        }
    }
    Ok(out)
}

fn split(path: &str) -> Result<(&str, &str)> {
    path.split_once('.')
        .ok_or_else(|| anyhow!("\"{path}\" is not COMPONENT.VARIABLE"))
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
    let index: HashMap<&str, usize> = spec
        .components
        .iter()
        .enumerate()
        .map(|(i, c)| (c.name.as_str(), i))
        .collect();
    let md_of = |i: usize| &spec.components[i].fmu.model_description;

    // Wiring: explicit connections, then signals, then outputs of the same name.
    let mut wires: Vec<Wire> = Vec::new();
    let mut wired: HashSet<(usize, u32)> = HashSet::new();
    let mut add =
        |wires: &mut Vec<Wire>, component: usize, input: &str, source: Source| -> Result<()> {
            let v = md_of(component)
                .find(input)
                .filter(|v| v.causality == Causality::Input)
                .ok_or_else(|| {
                    anyhow!(
                        "{} has no input \"{input}\"",
                        spec.components[component].name
                    )
                })?;
            if wired.insert((component, v.value_reference)) {
                wires.push(Wire {
                    component,
                    vr: v.value_reference,
                    base: v.kind.base_type(),
                    source,
                });
            }
            Ok(())
        };
    for (from, to) in &spec.connections {
        let (fc, fv) = split(from)?;
        let (tc, tv) = split(to)?;
        let f = *index
            .get(fc)
            .ok_or_else(|| anyhow!("no component \"{fc}\""))?;
        let t = *index
            .get(tc)
            .ok_or_else(|| anyhow!("no component \"{tc}\""))?;
        let out = md_of(f)
            .find(fv)
            .filter(|v| v.causality == Causality::Output)
            .ok_or_else(|| anyhow!("{fc} has no output \"{fv}\""))?;
        let source = Source::Output {
            component: f,
            vr: out.value_reference,
            base: out.kind.base_type(),
        };
        add(&mut wires, t, tv, source)?;
    }
    for (to, signal) in &spec.signals {
        let (tc, tv) = split(to)?;
        let t = *index
            .get(tc)
            .ok_or_else(|| anyhow!("no component \"{tc}\""))?;
        add(&mut wires, t, tv, Source::Signal(signal.clone()))?;
    }
    for (t, _) in spec.components.iter().enumerate() {
        for input in md_of(t)
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
        {
            let source = (0..spec.components.len())
                .filter(|&f| f != t)
                .find_map(|f| {
                    md_of(f)
                        .find(&input.name)
                        .filter(|v| {
                            v.causality == Causality::Output
                                && v.kind.base_type() == input.kind.base_type()
                        })
                        .map(|v| Source::Output {
                            component: f,
                            vr: v.value_reference,
                            base: v.kind.base_type(),
                        })
                });
            if let Some(source) = source {
                add(&mut wires, t, &input.name, source)?;
            }
        }
    }
    // Propagation order: the reverse of the component list; signals, then outputs by
    // source, so that each target's inputs form few batches.
    wires.sort_by_key(|w| {
        let source = match &w.source {
            Source::Signal(_) => 0,
            Source::Output { component, .. } => 1 + component,
        };
        (std::cmp::Reverse(w.component), source)
    });
    let mut batches = batches(wires)?;

    // Instantiate and initialize, as fmpy does for each component.
    let mut live = Vec::new();
    for c in &spec.components {
        let md = &c.fmu.model_description;
        let library = Arc::new(Fmi2Library::load(&c.fmu.library_path)?);
        let instance = Fmi2Instance::instantiate_with(
            &library,
            &c.name,
            &md.guid,
            &c.fmu.resource_uri,
            InstantiateOptions::default(),
        )
        .with_context(|| format!("instantiating {}", c.name))?;
        let mut pending = Vec::new();
        for (name, text) in &c.start_values {
            let v = md
                .find(name)
                .ok_or_else(|| anyhow!("{} has no variable \"{name}\"", c.name))?;
            pending.push((name.clone(), StartValue::parse(md, v, text)?));
        }
        instance.setup_experiment(None, spec.start_time, Some(spec.stop_time))?;
        apply_start_values(&instance, md, &mut pending, settable_in_instantiated)?;
        instance.enter_initialization_mode()?;
        apply_start_values(&instance, md, &mut pending, settable_in_initialization_mode)?;
        if let Some((name, _)) = pending.first() {
            bail!("{}: the start value of \"{name}\" could not be set", c.name);
        }
        live.push(Live {
            name: c.name.clone(),
            instance,
            recorder: match &c.record {
                None => Recorder::new(md),
                Some(names) => {
                    Recorder::only(md, names).with_context(|| format!("recording {}", c.name))?
                }
            },
        });
    }
    let propagate = |batches: &mut [Batch], live: &[Live], t: f64| -> Result<()> {
        for batch in batches {
            let target = &live[batch.target].instance;
            match &mut batch.from {
                BatchSource::Signals {
                    signals,
                    buffer,
                    last,
                } => {
                    for (v, s) in buffer.iter_mut().zip(signals.iter()) {
                        *v = s.at(t);
                    }
                    // Bitwise: a signal that returns to a value is set again only if it
                    // changed in between.
                    let same = last.as_ref().is_some_and(|l| {
                        l.iter()
                            .zip(buffer.iter())
                            .all(|(a, b)| a.to_bits() == b.to_bits())
                    });
                    if !same {
                        target.set_real(&batch.vrs, buffer)?;
                        match last {
                            Some(l) => l.copy_from_slice(buffer),
                            None => *last = Some(buffer.clone()),
                        }
                    }
                }
                BatchSource::Reals {
                    component,
                    vrs,
                    buffer,
                } => {
                    live[*component].instance.get_real(vrs, buffer)?;
                    target.set_real(&batch.vrs, buffer)?;
                }
                BatchSource::Other {
                    component,
                    vr,
                    base,
                } => {
                    let source = &live[*component].instance;
                    match base {
                        BaseType::Boolean => {
                            let mut v = [false];
                            source.get_boolean(&[*vr], &mut v)?;
                            target.set_boolean(&batch.vrs, &v)?;
                        }
                        BaseType::Integer => {
                            let mut v = [0];
                            source.get_integer(&[*vr], &mut v)?;
                            target.set_integer(&batch.vrs, &v)?;
                        }
                        other => bail!("cannot connect a {other:?} output"),
                    }
                }
            }
        }
        Ok(())
    };
    propagate(&mut batches, &live, spec.start_time)?;
    for l in &live {
        l.instance
            .exit_initialization_mode()
            .with_context(|| format!("initializing {}", l.name))?;
    }

    let mut names = vec!["time".to_owned()];
    for l in &live {
        names.extend(
            l.recorder.names[1..]
                .iter()
                .map(|n| format!("{}.{n}", l.name)),
        );
    }
    let width = names.len();
    let record = |live: &mut [Live], t: f64| -> Result<Vec<f64>> {
        let mut row = Vec::with_capacity(width);
        row.push(t);
        for l in live.iter_mut() {
            l.recorder.read_into(&l.instance, &mut row)?;
        }
        Ok(row)
    };

    let steps = ((spec.stop_time - spec.start_time) / spec.step - 1e-9).ceil() as u64;
    let mut rows = Vec::with_capacity(steps as usize + 2);
    let mut ended = EndReason::StopTime;
    'run: for k in 0..=steps {
        let t = spec.start_time + k as f64 * spec.step;
        propagate(&mut batches, &live, t)?;
        rows.push(record(&mut live, t)?);
        if k == steps {
            break;
        }
        for i in 0..live.len() {
            let status = live[i]
                .instance
                .do_step(t, spec.step, true)
                .with_context(|| format!("{} at t = {t} s", live[i].name))?;
            match status {
                Fmi2Status::Ok | Fmi2Status::Warning => {}
                Fmi2Status::Discard => {
                    let l = &live[i];
                    let terminated = l.instance.get_boolean_status(Fmi2StatusKind::Terminated)?;
                    let last = l
                        .instance
                        .get_real_status(Fmi2StatusKind::LastSuccessfulTime)?;
                    rows.push(record(&mut live, last)?);
                    ended = if terminated {
                        EndReason::Terminated { time: last }
                    } else {
                        EndReason::Discarded { time: last }
                    };
                    break 'run;
                }
                other => bail!(
                    "{}: fmi2DoStep returned {} at t = {t} s",
                    live[i].name,
                    other.name()
                ),
            }
        }
    }
    for l in &live {
        // A component that ended the run may refuse terminate in its state; that is fine.
        let _ = l.instance.terminate();
    }
    Ok(Trajectory {
        names,
        rows,
        ended,
        warnings: Vec::new(),
    })
}
