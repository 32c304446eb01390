//! The co-simulation master: any number of FMI 2.0 Co-Simulation FMUs, inputs wired to
//! outputs of the same name (explicit connections override), external time signals for
//! inputs nobody drives, fixed communication steps. [`crate::cosim`] records a run with
//! it; a region sweep (`twr-studies`) reuses one per worker thread over many runs (fmi2Reset between
//! them). It knows nothing about robots.
//!
//! The order at each communication point t_k = t_0 + k h (computed, not accumulated):
//! 1. external signals are applied at t_k;
//! 2. for each component in *propagation order* (the reverse of the list: the controller
//!    before the plant for `[plant, controller]`), its connected inputs are set from the
//!    current outputs of their sources, so a controller's direct-feedthrough output is
//!    fresh when the plant reads it ([`Master::propagate`]);
//! 3. the caller reads what it needs (records a row, checks a criterion);
//! 4. every component does fmi2DoStep(t_k, h), in list order ([`Master::step`]).
//!
//! That is the Gauss-Seidel scheme ([`Scheme::GaussSeidel`], the default). With
//! [`Scheme::Jacobi`] every input is set from the outputs as they were after the last
//! step, all read before any is set (no input sees a value set in the same exchange), and
//! before the first step the inputs keep their start values: the scheme of fmpy's SSP
//! master (`fmpy.ssp.simulation.simulate_ssp`), whose connectors start at 0.0, the start
//! value of every connected input of our FMUs. [`Scheme::Libcosim`] is the order of
//! libcosim's fixed-step algorithm: one exchange in propagation order after
//! initialization (every input sees the initial outputs, a feedthrough output computed
//! from inputs set just before), then Jacobi, with libcosim's time points (whole
//! nanoseconds); [`Scheme::FmuContainer`] the same order on the grid t_0 + k h, as a
//! container FMU of fmu-manipulation-toolbox steps its FMUs. Each was measured
//! bit-identical to its peer on the packed closed loops (tests/test_peers.py).

use std::collections::{HashMap, HashSet};

use anyhow::{Context, Result, anyhow, bail};
use twr_import::model_description::{BaseType, Causality, ModelDescription};
use twr_import::{InstantiateOptions, OpenedFmu, Slave, StepEnd};

use crate::cache::{Invalidation, ReadPlan, RealCache};
use crate::signal::Signal;
use crate::simulate::{
    StartValue, apply_start_values, settable_in_initialization_mode, settable_in_instantiated,
};
use twr_common::limits;

/// The order in which outputs reach inputs at a communication point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scheme {
    /// In propagation order: a component's inputs are set from outputs that may depend
    /// on inputs set just before (a direct-feedthrough torque computed from this step's
    /// measurement).
    #[default]
    GaussSeidel,
    /// All outputs read, then all inputs set; none before the first step.
    Jacobi,
    /// libcosim's order: the first exchange (before the first step) Gauss-Seidel, every
    /// later one Jacobi; on libcosim's time grid of whole nanoseconds.
    Libcosim,
    /// The order of an fmu-manipulation-toolbox container FMU (`fmucontainer`), the
    /// same as libcosim's, on the grid t_0 + k h.
    FmuContainer,
}

impl Scheme {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::GaussSeidel => "gauss-seidel",
            Scheme::Jacobi => "jacobi",
            Scheme::Libcosim => "libcosim",
            Scheme::FmuContainer => "fmucontainer",
        }
    }

    /// Refuses a start or step that the scheme's time grid cannot hold: libcosim's time
    /// points are whole nanoseconds, so a step such as 2^-10 s would silently become
    /// another one.
    pub fn check_grid(self, start: f64, step: f64) -> Result<()> {
        if self != Scheme::Libcosim {
            return Ok(());
        }
        for (what, x) in [("start time", start), ("step", step)] {
            let ns = x * 1e9;
            if (ns - ns.round()).abs() > 1e-6 || ns.abs() > 9e15 {
                bail!(
                    "--scheme libcosim: the {what} {x} s is not a whole number of nanoseconds (libcosim's time points are integers), e.g. 0.001 is"
                );
            }
        }
        Ok(())
    }

    /// The communication point t_k and the step to it from `start` by `step`: t_0 + k h
    /// (computed, not accumulated), or with [`Scheme::Libcosim`] on libcosim's grid of
    /// whole nanoseconds (its time points are integers, converted to seconds as
    /// `ns / 1e9` when an FMU is called, the step as the difference of two such points),
    /// so that every doStep gets the same doubles as under libcosim.
    pub fn communication_point(self, start: f64, step: f64, k: u64) -> (f64, f64) {
        match self {
            Scheme::Libcosim => {
                let (t0, h) = ((start * 1e9).round() as i64, (step * 1e9).round() as i64);
                let t = t0 + k as i64 * h;
                // The step as libcosim passes it: the difference of the two points in
                // seconds (measured: bit-identical runs; h_ns / 1e9 is not).
                let seconds = |ns: i64| ns as f64 / 1e9;
                (seconds(t), seconds(t + h) - seconds(t))
            }
            _ => (start + k as f64 * step, step),
        }
    }
}

/// Where an input's value comes from.
enum Source {
    Output {
        component: usize,
        vr: u32,
        base: BaseType,
    },
    /// An external signal, for the input named `"component.input"`.
    Signal(String, Signal),
}

struct Wire {
    component: usize,
    vr: u32,
    base: BaseType,
    source: Source,
}

/// `from -> to` of a wire, by component and variable names (for `twr -v`).
fn describe(components: &[(String, &OpenedFmu)], w: &Wire) -> String {
    let name = |c: usize, vr: u32, causality: Causality| {
        let (component, fmu) = &components[c];
        let variable = fmu
            .model_description
            .variables
            .iter()
            .find(|v| v.value_reference == vr && v.causality == causality)
            .map_or("?", |v| v.name.as_str());
        format!("{component}.{variable}")
    };
    let from = match &w.source {
        Source::Output { component, vr, .. } => name(*component, *vr, Causality::Output),
        // A constant or a time signal (--v-ref, a scenario's v_ref).
        Source::Signal(..) => "signal".to_owned(),
    };
    format!("{from} -> {}", name(w.component, w.vr, Causality::Input))
}

/// The wires into one component from one source, read with one batched call per step
/// (one get instead of one per variable); the Real batches into one target are set
/// together ([`SetGroup`]).
struct Batch {
    target: usize,
    /// A Real batch's group and where its values start in the group's buffer.
    group: Option<(usize, usize)>,
    from: BatchSource,
    /// The target's input value references.
    vrs: Vec<u32>,
    /// What setting them makes stale in the target's cache.
    invalidates: Invalidation,
}

enum BatchSource {
    /// Real outputs of a component, in the order of `vrs`.
    Reals {
        component: usize,
        vrs: Vec<u32>,
        buffer: Vec<f64>,
        /// Where they sit in the source's cache.
        plan: ReadPlan,
    },
    /// One wire of another type.
    Other {
        component: usize,
        vr: u32,
        base: BaseType,
        /// The value read (Booleans as 0/1), for the Jacobi scheme's second phase.
        held: i32,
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

/// A signal input's name and its place: (batch, position in the batch).
type SignalSlot = (String, usize, usize);

/// Groups wires (already in propagation order) into batches, keeping each target's
/// inputs together and in that order; returns them and where each signal sits.
fn batches(wires: Vec<Wire>) -> Result<(Vec<Batch>, Vec<SignalSlot>)> {
    let mut out: Vec<Batch> = Vec::new();
    let mut slots = Vec::new();
    for w in wires {
        if let Source::Signal(name, _) = &w.source {
            let (b, k) = match out.last() {
                Some(b)
                    if b.target == w.component && matches!(b.from, BatchSource::Signals { .. }) =>
                {
                    (out.len() - 1, b.vrs.len())
                }
                _ => (out.len(), 0),
            };
            slots.push((name.clone(), b, k));
        }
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
                    Source::Signal(_, s),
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
                        ..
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
                    Source::Signal(_, s) => BatchSource::Signals {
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
                        plan: ReadPlan::default(),
                    },
                    Source::Output {
                        component,
                        vr,
                        base,
                    } => BatchSource::Other {
                        component,
                        vr,
                        base,
                        held: 0,
                    },
                };
                out.push(Batch {
                    target: w.component,
                    group: None,
                    from,
                    vrs: vec![w.vr],
                    invalidates: Invalidation::default(),
                });
            }
        }
    }
    Ok((out, slots))
}

/// Groups the consecutive Real batches of each target whose sources are other
/// components (a self-connection keeps its own set: its source may read its target's
/// inputs).
fn set_groups(batches: &mut [Batch]) -> Vec<SetGroup> {
    let mut groups: Vec<SetGroup> = Vec::new();
    for (b, batch) in batches.iter_mut().enumerate() {
        let BatchSource::Reals { component, .. } = &batch.from else {
            continue;
        };
        if *component == batch.target {
            continue;
        }
        let joins = groups
            .last()
            .is_some_and(|g| g.target == batch.target && g.last + 1 == b);
        if !joins {
            groups.push(SetGroup {
                target: batch.target,
                last: b,
                vrs: Vec::new(),
                values: Vec::new(),
            });
        }
        let index = groups.len() - 1;
        let g = &mut groups[index];
        batch.group = Some((index, g.vrs.len()));
        g.last = b;
        g.vrs.extend_from_slice(&batch.vrs);
        g.values.resize(g.vrs.len(), 0.0);
    }
    groups
}

fn split(path: &str) -> Result<(&str, &str)> {
    path.split_once('.')
        .ok_or_else(|| anyhow!("\"{path}\" is not COMPONENT.VARIABLE"))
}

/// A variable of a component: (component index, value reference).
type Port = (usize, u32);

/// The warnings of a wiring: outputs connected to their own component's inputs, and the
/// algebraic loops: cycles through connections (output -> input) and direct feedthrough
/// inside a component (input -> output, from ModelStructure: an output without a
/// `dependencies` attribute depends on every input).
fn loop_warnings(components: &[(String, &OpenedFmu)], wires: &[Wire]) -> Vec<String> {
    let mut warnings = Vec::new();
    let name = |c: usize, vr: u32, causality: Causality| {
        let md = &components[c].1.model_description;
        md.variables
            .iter()
            .find(|v| v.value_reference == vr && v.causality == causality)
            .map_or_else(
                || "?".to_owned(),
                |v| format!("{}.{}", components[c].0, v.name),
            )
    };
    // Connections out of each (component, output vr): the inputs they feed.
    let mut feeds: HashMap<Port, Vec<Port>> = HashMap::new();
    for w in wires {
        if let Source::Output { component, vr, .. } = w.source {
            if component == w.component {
                warnings.push(format!(
                    "{} is connected to {}, an input of its own component",
                    name(component, vr, Causality::Output),
                    name(w.component, w.vr, Causality::Input)
                ));
            }
            feeds
                .entry((component, vr))
                .or_default()
                .push((w.component, w.vr));
        }
    }
    // The outputs of component c that depend directly on its input `vr`.
    let feedthrough = |c: usize, vr: u32| -> Vec<u32> {
        let md = &components[c].1.model_description;
        let Some(input) = md
            .variables
            .iter()
            .position(|v| v.value_reference == vr && v.causality == Causality::Input)
        else {
            return Vec::new();
        };
        md.outputs
            .iter()
            .filter(|u| {
                u.dependencies
                    .as_ref()
                    .is_none_or(|d| d.contains(&(input + 1)))
            })
            .filter_map(|u| md.variables.get(u.index - 1))
            .map(|v| v.value_reference)
            .collect()
    };
    // Depth-first search over inputs; a path that comes back to an input on the stack is
    // a loop, reported once (by its smallest input).
    let inputs: Vec<Port> = {
        let mut v: Vec<Port> = feeds.values().flatten().copied().collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let mut reported: HashSet<Vec<Port>> = HashSet::new();
    for &start in &inputs {
        // Paths from `start`, each ending at the input it reached.
        let mut stack: Vec<Vec<Port>> = vec![vec![start]];
        let mut seen: HashSet<Port> = HashSet::new();
        while let Some(path) = stack.pop() {
            let at = *path.last().expect("a path is never empty");
            for out in feedthrough(at.0, at.1) {
                for &next in feeds.get(&(at.0, out)).into_iter().flatten() {
                    if next == start {
                        let mut key = path.clone();
                        key.sort_unstable();
                        if reported.insert(key) {
                            let mut text: Vec<String> = path
                                .iter()
                                .map(|&(c, vr)| name(c, vr, Causality::Input))
                                .collect();
                            text.push(name(start.0, start.1, Causality::Input));
                            warnings.push(format!(
                                "an algebraic loop: {} (each input reaches the next through a direct feedthrough and a connection); the master does not iterate it, so one value in it lags one communication step",
                                text.join(" -> ")
                            ));
                        }
                    } else if !path.contains(&next) && seen.insert(next) {
                        let mut longer = path.clone();
                        longer.push(next);
                        stack.push(longer);
                    }
                }
            }
        }
    }
    warnings
}

/// One component of a [`Master`].
pub struct Component<'a> {
    /// Instance name (`plant`, `controller`).
    pub name: String,
    /// The FMU it is an instance of.
    pub fmu: &'a OpenedFmu,
    /// The live instance.
    pub instance: Slave,
    /// What the master has read of its Real variables since they last changed.
    reals: RealCache,
}

/// How a step of the master ended early: a component returned fmi2Discard.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ended {
    /// Index of the component.
    pub component: usize,
    /// Its fmi2LastSuccessfulTime \[s\].
    pub time: f64,
    /// Its fmi2Terminated.
    pub terminated: bool,
}

/// A propagated output's place in the master's buffers (see [`Master::propagated`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Propagated {
    batch: usize,
    index: usize,
}

/// The consecutive Real batches into one target from other components: one fmi2SetReal
/// of all their inputs per exchange (a controller fed by two sensors and the plant gets
/// one call, not three).
struct SetGroup {
    target: usize,
    /// The last batch of the group: its values are set after it is read.
    last: usize,
    vrs: Vec<u32>,
    values: Vec<f64>,
}

/// Instances of the components, wired.
pub struct Master<'a> {
    components: Vec<Component<'a>>,
    batches: Vec<Batch>,
    groups: Vec<SetGroup>,
    /// Where each signal input's value sits: (batch, position), by "component.input".
    signal_slots: Vec<(String, usize, usize)>,
    /// What the wiring does that a user should know (algebraic loops, self-connections).
    warnings: Vec<String>,
    /// The instances have been initialized since they were created (a new run resets).
    used: bool,
    scheme: Scheme,
    /// A step was taken since the run started (Jacobi: exchanges begin after it).
    stepped: bool,
}

impl<'a> Master<'a> {
    /// Instantiates `components` (name, FMU) in list order and wires them: explicit
    /// `connections` (`from "component.output"`, `to "component.input"`), then `signals`
    /// for `"component.input"`, then every input fed by an output of the same name and
    /// type of another component.
    pub fn new(
        components: &[(String, &'a OpenedFmu)],
        connections: &[(String, String)],
        signals: &[(String, Signal)],
    ) -> Result<Self> {
        Self::wired(components, connections, signals, true)
    }

    /// [`Master::new`], with the by-name wiring only if `by_name` (a system description
    /// such as an SSP lists every connection: an input it does not connect keeps its
    /// start value).
    pub fn wired(
        components: &[(String, &'a OpenedFmu)],
        connections: &[(String, String)],
        signals: &[(String, Signal)],
        by_name: bool,
    ) -> Result<Self> {
        let index: HashMap<&str, usize> = components
            .iter()
            .enumerate()
            .map(|(i, (name, _))| (name.as_str(), i))
            .collect();
        let md_of = |i: usize| &components[i].1.model_description;

        for (i, (name, _)) in components.iter().enumerate() {
            if components[..i].iter().any(|(n, _)| n == name) {
                bail!("two components are named \"{name}\": component names must be unique");
            }
        }
        let mut wires: Vec<Wire> = Vec::new();
        let mut wired: HashSet<(usize, u32)> = HashSet::new();
        // Who drives each input explicitly (a connection or a signal), for the refusal of
        // a second driver.
        let mut drivers: HashMap<(usize, u32), String> = HashMap::new();
        let mut add =
            |wires: &mut Vec<Wire>, component: usize, input: &str, source: Source| -> Result<()> {
                let v = md_of(component)
                    .find(input)
                    .filter(|v| v.causality == Causality::Input)
                    .ok_or_else(|| {
                        let md = md_of(component);
                        let inputs = md
                            .variables
                            .iter()
                            .filter(|v| v.causality == Causality::Input)
                            .map(|v| v.name.as_str());
                        anyhow!(
                            "{} has no input \"{input}\"{}",
                            components[component].0,
                            twr_common::suggest::did_you_mean(input, inputs)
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
        let component = |name: &str| {
            index.get(name).copied().ok_or_else(|| {
                let names = components.iter().map(|(n, _)| n.as_str());
                anyhow!(
                    "no component \"{name}\"{}",
                    twr_common::suggest::did_you_mean(name, names)
                )
            })
        };
        let mut explicit = |t: usize, input: &str, driver: String| -> Result<()> {
            let vr = md_of(t)
                .find(input)
                .filter(|v| v.causality == Causality::Input)
                .map(|v| v.value_reference);
            if let Some(vr) = vr
                && let Some(first) = drivers.insert((t, vr), driver.clone())
            {
                bail!(
                    "input {}.{input} is driven twice (by {first} and by {driver}): an input has one source",
                    components[t].0
                );
            }
            Ok(())
        };
        for (from, to) in connections {
            let (fc, fv) = split(from)?;
            let (tc, tv) = split(to)?;
            let (f, t) = (component(fc)?, component(tc)?);
            explicit(t, tv, format!("the connection from {from}"))?;
            let out = md_of(f)
                .find(fv)
                .filter(|v| v.causality == Causality::Output)
                .ok_or_else(|| {
                    let outputs = md_of(f)
                        .variables
                        .iter()
                        .filter(|v| v.causality == Causality::Output)
                        .map(|v| v.name.as_str());
                    anyhow!(
                        "{fc} has no output \"{fv}\"{}",
                        twr_common::suggest::did_you_mean(fv, outputs)
                    )
                })?;
            // Values pass unconverted: a connection between different units is refused.
            if let Some(input) = md_of(t)
                .find(tv)
                .filter(|v| v.causality == Causality::Input)
            {
                let unit = |i: usize, v| md_of(i).unit_of(v).filter(|u| !u.is_empty());
                if let (Some(a), Some(b)) = (unit(f, out), unit(t, input))
                    && a != b
                {
                    bail!(
                        "the connection {from} -> {to} joins an output in {a} to an input in {b}: \
                         the master passes values unconverted, so the units must be the same"
                    );
                }
            }
            let source = Source::Output {
                component: f,
                vr: out.value_reference,
                base: out.kind.base_type(),
            };
            add(&mut wires, t, tv, source)?;
        }
        for (to, signal) in signals {
            let (tc, tv) = split(to)?;
            explicit(component(tc)?, tv, "a signal".to_owned())?;
            add(
                &mut wires,
                component(tc)?,
                tv,
                Source::Signal(to.clone(), signal.clone()),
            )?;
        }
        for t in (0..components.len()).filter(|_| by_name) {
            for input in md_of(t)
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Input)
            {
                let source = (0..components.len()).filter(|&f| f != t).find_map(|f| {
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
                Source::Signal(..) => 0,
                Source::Output { component, .. } => 1 + component,
            };
            (std::cmp::Reverse(w.component), source)
        });
        if twr_common::verbosity::verbose() {
            for w in &wires {
                twr_common::detail!("twr: connection {}", describe(components, w));
            }
        }
        let warnings = loop_warnings(components, &wires);
        let (mut batches, signal_slots) = batches(wires)?;
        let groups = set_groups(&mut batches);

        let mut live = Vec::new();
        for (name, fmu) in components {
            let instance = Slave::instantiate(fmu, name, InstantiateOptions::default())
                .with_context(|| format!("instantiating {name}"))?;
            live.push(Component {
                name: name.clone(),
                fmu,
                instance,
                reals: RealCache::new(&fmu.model_description),
            });
        }
        let mut master = Master {
            components: live,
            batches,
            groups,
            signal_slots,
            warnings,
            used: false,
            scheme: Scheme::GaussSeidel,
            stepped: false,
        };
        for batch in &mut master.batches {
            if let BatchSource::Reals {
                component,
                vrs,
                plan,
                ..
            } = &mut batch.from
            {
                *plan = master.components[*component].reals.plan(vrs);
            }
        }
        master.plan_invalidations();
        Ok(master)
    }

    /// What the wiring does that a user should know: each algebraic loop (a cycle of
    /// connections and direct feedthroughs, which this master does not iterate) and each
    /// output connected to an input of its own component.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Uses `scheme` from the next run on.
    pub fn set_scheme(&mut self, scheme: Scheme) {
        self.scheme = scheme;
    }

    /// The components, in list order.
    pub fn components(&self) -> &[Component<'a>] {
        &self.components
    }

    /// The instance of component `i`. A caller that sets its inputs or state directly
    /// calls [`Master::invalidate`] after.
    pub fn instance(&self, i: usize) -> &Slave {
        &self.components[i].instance
    }

    /// Where the Real variables `vrs` of component `i` are kept, for
    /// [`Master::read_reals`]: a reader (the recorder) plans what it reads once, before
    /// the run, and each communication step then reads every planned value of a
    /// component with one fmi2GetReal.
    pub fn plan_reals(&mut self, i: usize, vrs: &[u32]) -> ReadPlan {
        let plan = self.components[i].reals.plan(vrs);
        self.plan_invalidations();
        plan
    }

    /// The values of `plan` (from [`Master::plan_reals`]) of component `i` now: what the
    /// FMU returns, read again only where an input set or a step since made them stale.
    pub fn read_reals(&mut self, i: usize, plan: &ReadPlan, out: &mut [f64]) -> Result<()> {
        let c = &mut self.components[i];
        c.reals.read(&c.instance, plan, out)
    }

    /// Forgets what was read of component `i` (its inputs or state were changed through
    /// [`Master::instance`]).
    pub fn invalidate(&mut self, i: usize) {
        self.components[i].reals.clear();
    }

    /// What each batch's set makes stale, over every entry planned so far.
    fn plan_invalidations(&mut self) {
        for batch in &mut self.batches {
            batch.invalidates = self.components[batch.target].reals.invalidation(&batch.vrs);
        }
    }

    fn invalidate_all(&mut self) {
        for c in &mut self.components {
            c.reals.clear();
        }
    }

    /// Where the value of the Real output `vr` of component `source` is kept after each
    /// [`Master::propagate`], if some input is fed by it (so a caller reads it without
    /// another fmi2GetReal).
    pub fn propagated(&self, source: usize, vr: u32) -> Option<Propagated> {
        self.batches
            .iter()
            .enumerate()
            .find_map(|(b, batch)| match &batch.from {
                BatchSource::Reals { component, vrs, .. } if *component == source => vrs
                    .iter()
                    .position(|&v| v == vr)
                    .map(|index| Propagated { batch: b, index }),
                _ => None,
            })
    }

    /// The value at `p` from the last [`Master::propagate`].
    #[inline]
    pub fn propagated_value(&self, p: Propagated) -> f64 {
        match &self.batches[p.batch].from {
            BatchSource::Reals { buffer, .. } => buffer[p.index],
            _ => f64::NAN,
        }
    }

    /// Replaces the signal of input `"component.input"` (e.g. a swept speed reference).
    pub fn set_signal(&mut self, input: &str, signal: Signal) -> Result<()> {
        let &(_, b, k) = self
            .signal_slots
            .iter()
            .find(|(name, _, _)| name == input)
            .ok_or_else(|| anyhow!("no signal drives \"{input}\""))?;
        if let BatchSource::Signals { signals, last, .. } = &mut self.batches[b].from {
            signals[k] = signal;
            *last = None;
        }
        Ok(())
    }

    /// Starts a run as fmpy does for each component: fmi2Reset if the instances ran
    /// before, setupExperiment(start, stop), `start_values[i]` (names parsed against each
    /// model description) in Instantiated and in initialization mode, the inputs
    /// propagated at `start`, fmi2ExitInitializationMode.
    pub fn initialize(
        &mut self,
        start_values: Vec<Vec<(String, StartValue)>>,
        start: f64,
        stop: f64,
    ) -> Result<()> {
        self.enter_initialization(start_values, start, stop)?;
        self.propagate(start)?;
        self.exit_initialization()
    }

    /// The first part of [`Master::initialize`]: up to initialization mode, with the
    /// start values set (an error here is the caller's: a value the FMU refuses).
    pub fn enter_initialization(
        &mut self,
        start_values: Vec<Vec<(String, StartValue)>>,
        start: f64,
        stop: f64,
    ) -> Result<()> {
        let reset = std::mem::replace(&mut self.used, true);
        self.stepped = false;
        self.invalidate_all();
        for batch in &mut self.batches {
            if let BatchSource::Signals { last, .. } = &mut batch.from {
                *last = None;
            }
        }
        for (c, mut pending) in self.components.iter().zip(start_values) {
            let (inst, md) = (&c.instance, &c.fmu.model_description);
            if reset {
                inst.reset()?;
            }
            inst.setup_experiment(None, start, Some(stop))?;
            apply_start_values(inst, md, &mut pending, settable_in_instantiated)?;
            inst.enter_initialization_mode()?;
            apply_start_values(inst, md, &mut pending, settable_in_initialization_mode)?;
            if let Some((name, _)) = pending.first() {
                bail!("{}: the start value of \"{name}\" could not be set", c.name);
            }
        }
        Ok(())
    }

    /// The last part of [`Master::initialize`]: fmi2ExitInitializationMode of every
    /// component (an error here is the model's: it refuses its parameters).
    pub fn exit_initialization(&mut self) -> Result<()> {
        // The models are built from their parameters now: what was read before is stale.
        self.invalidate_all();
        for c in &self.components {
            c.instance
                .exit_initialization_mode()
                .with_context(|| format!("initializing {}", c.name))?;
        }
        Ok(())
    }

    /// Sets every connected input from its source at time `t`: in propagation order
    /// (Gauss-Seidel), or all outputs read first and none before the first step (Jacobi).
    pub fn propagate(&mut self, t: f64) -> Result<()> {
        let live = &mut self.components;
        let jacobi = match self.scheme {
            Scheme::GaussSeidel => false,
            Scheme::Jacobi => true,
            // Gauss-Seidel once, at the initial communication point.
            Scheme::Libcosim | Scheme::FmuContainer => self.stepped,
        };
        if jacobi {
            // Phase 1: every output as the last step left it.
            for batch in self.batches.iter_mut().filter(|_| self.stepped) {
                match &mut batch.from {
                    BatchSource::Reals {
                        component,
                        buffer,
                        plan,
                        ..
                    } => {
                        let c = &mut live[*component];
                        c.reals.read(&c.instance, plan, buffer)?;
                    }
                    BatchSource::Other {
                        component,
                        vr,
                        base,
                        held,
                    } => *held = read_other(&live[*component].instance, *vr, *base)?,
                    BatchSource::Signals { .. } => {}
                }
            }
        }
        for (b, batch) in self.batches.iter_mut().enumerate() {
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
                    if same {
                        continue;
                    }
                    live[batch.target].instance.set_real(&batch.vrs, buffer)?;
                    match last {
                        Some(l) => l.copy_from_slice(buffer),
                        None => *last = Some(buffer.clone()),
                    }
                }
                // Jacobi: the inputs keep their start values until the first step.
                _ if jacobi && !self.stepped => continue,
                BatchSource::Reals {
                    component,
                    buffer,
                    plan,
                    ..
                } => {
                    if !jacobi {
                        let c = &mut live[*component];
                        c.reals.read(&c.instance, plan, buffer)?;
                    }
                    match batch.group {
                        None => live[batch.target].instance.set_real(&batch.vrs, buffer)?,
                        Some((g, at)) => {
                            let group = &mut self.groups[g];
                            group.values[at..at + buffer.len()].copy_from_slice(buffer);
                            if group.last == b {
                                live[group.target]
                                    .instance
                                    .set_real(&group.vrs, &group.values)?;
                            }
                        }
                    }
                }
                BatchSource::Other {
                    component,
                    vr,
                    base,
                    held,
                } => {
                    if !jacobi {
                        *held = read_other(&live[*component].instance, *vr, *base)?;
                    }
                    let target = &live[batch.target].instance;
                    match base {
                        BaseType::Boolean => target.set_boolean(&batch.vrs, &[*held != 0])?,
                        _ => target.set_integer(&batch.vrs, &[*held])?,
                    }
                }
            }
            live[batch.target].reals.inputs_set(&batch.invalidates);
        }
        Ok(())
    }

    /// fmi2DoStep(t, h) of every component in list order. `Some` if one returned
    /// fmi2Discard (the others after it are not stepped): the run ends there.
    pub fn step(&mut self, t: f64, h: f64) -> Result<Option<Ended>> {
        self.stepped = true;
        for (i, c) in self.components.iter_mut().enumerate() {
            c.reals.clear();
            let end = c
                .instance
                .do_step(t, h)
                .with_context(|| format!("{} at t = {t} s", c.name))?;
            if let StepEnd::Ended { time, terminated } = end {
                return Ok(Some(Ended {
                    component: i,
                    time: limits::last_successful_time(&c.name, time, t, h)?,
                    terminated,
                }));
            }
        }
        Ok(None)
    }

    /// fmi2Terminate of every component (a component that ended the run may refuse it in
    /// its state; that is fine).
    pub fn terminate(&self) {
        for c in &self.components {
            let _ = c.instance.terminate();
        }
    }

    /// The model description of component `i`.
    pub fn model_description(&self, i: usize) -> &ModelDescription {
        &self.components[i].fmu.model_description
    }
}

/// A Boolean (as 0/1) or Integer output of `source`.
fn read_other(source: &Slave, vr: u32, base: BaseType) -> Result<i32> {
    Ok(match base {
        BaseType::Boolean => {
            let mut v = [false];
            source.get_boolean(&[vr], &mut v)?;
            i32::from(v[0])
        }
        BaseType::Integer => {
            let mut v = [0];
            source.get_integer(&[vr], &mut v)?;
            v[0]
        }
        other => bail!("cannot connect a {other:?} output"),
    })
}

/// Parses start values `(name, text)` against `md`.
pub fn parse_start_values(
    md: &ModelDescription,
    values: &[(String, String)],
) -> Result<Vec<(String, StartValue)>> {
    values
        .iter()
        .map(|(name, text)| {
            let v = crate::simulate::settable_variable(md, name)
                .with_context(|| md.model_name.clone())?;
            Ok((name.clone(), StartValue::parse(md, v, text)?))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// libcosim's time points are whole nanoseconds and its step the difference of two
    /// of them in seconds; the other schemes use t_0 + k h and h itself.
    #[test]
    fn each_scheme_calls_do_step_with_its_master_s_doubles() {
        for k in [0u64, 1, 131, 1999, 1_000_000] {
            let (t, h) = Scheme::Libcosim.communication_point(0.5, 1e-3, k);
            let ns = 500_000_000 + k as i64 * 1_000_000;
            assert_eq!(t, ns as f64 / 1e9);
            assert_eq!(h, (ns + 1_000_000) as f64 / 1e9 - ns as f64 / 1e9);
            for scheme in [Scheme::GaussSeidel, Scheme::Jacobi, Scheme::FmuContainer] {
                assert_eq!(
                    scheme.communication_point(0.5, 1e-3, k),
                    (0.5 + k as f64 * 1e-3, 1e-3)
                );
            }
        }
        // The two grids differ (that was the last 1e-15 to libcosim's run).
        let differs = (0..2000).any(|k| {
            Scheme::Libcosim.communication_point(0.0, 1e-3, k)
                != Scheme::Jacobi.communication_point(0.0, 1e-3, k)
        });
        assert!(differs);
    }

    #[test]
    fn libcosim_s_grid_refuses_a_step_that_is_no_whole_number_of_nanoseconds() {
        let e = Scheme::Libcosim
            .check_grid(0.0, 2f64.powi(-10))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a whole number of nanoseconds"), "{e}");
        assert!(Scheme::Libcosim.check_grid(0.0, 1e-3).is_ok());
        assert!(Scheme::Libcosim.check_grid(1e-10, 1e-3).is_err());
        assert!(Scheme::Jacobi.check_grid(0.0, 2f64.powi(-10)).is_ok());
    }
}
