//! The laws every FMU must obey, with no configuration: determinism, reset, FMU state,
//! step-size convergence, variable steps, bounds, ModelStructure, directional derivatives
//! (Co-Simulation, and Model Exchange point evaluations where the FMU has it).

use std::collections::HashMap;

use twr_import::model_description::{BaseType, Causality, Initial, Unknown};

use crate::case::{Case, Outcome};
use crate::random::{Rng, Setting};
use crate::run::{MeSim, Sim, Trace, me_points, read, set, text};
use crate::setup::Setup;

/// A generic law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Generic {
    /// Two instances, same case → the same bits.
    Determinism,
    /// fmi2Reset then the same case → the same bits as the first run.
    Reset,
    /// GetFMUstate mid-run, SetFMUstate later → the continuation repeats bit for bit.
    FmuState,
    /// The state serialized mid-run, deserialized into a second instance → the same.
    SerializedState,
    /// h, h/2, h/4: the differences shrink.
    StepConvergence,
    /// Steps of h and 2h agree with steps of h within the discretisation error.
    VariableSteps,
    /// Outputs finite and within their declared min/max.
    OutputsInBounds,
    /// Outputs declared independent of an input do not move with it.
    Dependencies,
    /// The declared initial unknowns are listed completely and computed.
    InitialUnknowns,
    /// fmi2GetDirectionalDerivative = central differences.
    DirectionalDerivatives,
    /// Model Exchange: two instances, same states → the same derivatives and outputs.
    MeDeterminism,
    /// Model Exchange: after fmi2Reset the same values.
    MeReset,
    /// Model Exchange: a restored FMU state gives the values it had.
    MeFmuState,
    /// Model Exchange: derivatives and outputs move only with their declared dependencies.
    MeDependencies,
    /// Model Exchange: directional derivatives over states and inputs = central differences.
    MeDirectionalDerivatives,
    /// Model Exchange: derivatives and outputs finite, outputs within min/max.
    MeOutputsInBounds,
}

impl Generic {
    /// Every generic law, in report order.
    pub const ALL: [Generic; 16] = [
        Generic::Determinism,
        Generic::Reset,
        Generic::FmuState,
        Generic::SerializedState,
        Generic::StepConvergence,
        Generic::VariableSteps,
        Generic::OutputsInBounds,
        Generic::Dependencies,
        Generic::InitialUnknowns,
        Generic::DirectionalDerivatives,
        Generic::MeDeterminism,
        Generic::MeReset,
        Generic::MeFmuState,
        Generic::MeDependencies,
        Generic::MeDirectionalDerivatives,
        Generic::MeOutputsInBounds,
    ];

    /// Its name in reports and `--only`.
    pub fn name(self) -> &'static str {
        match self {
            Generic::Determinism => "determinism",
            Generic::Reset => "reset",
            Generic::FmuState => "fmu-state",
            Generic::SerializedState => "serialized-state",
            Generic::StepConvergence => "step-convergence",
            Generic::VariableSteps => "variable-steps",
            Generic::OutputsInBounds => "outputs-in-bounds",
            Generic::Dependencies => "dependencies",
            Generic::InitialUnknowns => "initial-unknowns",
            Generic::DirectionalDerivatives => "directional-derivatives",
            Generic::MeDeterminism => "me/determinism",
            Generic::MeReset => "me/reset",
            Generic::MeFmuState => "me/fmu-state",
            Generic::MeDependencies => "me/dependencies",
            Generic::MeDirectionalDerivatives => "me/directional-derivatives",
            Generic::MeOutputsInBounds => "me/outputs-in-bounds",
        }
    }

    /// What it checks, in one sentence.
    pub fn description(self) -> &'static str {
        match self {
            Generic::Determinism => {
                "two instances alive at once, same parameters and inputs: bit-identical outputs"
            }
            Generic::Reset => {
                "after fmi2Reset the same case gives the first run's outputs bit for bit"
            }
            Generic::FmuState => {
                "an FMU state saved mid-run and restored later continues the same trajectory bit for bit"
            }
            Generic::SerializedState => {
                "an FMU state serialized mid-run and deserialized into a second instance continues the same trajectory bit for bit"
            }
            Generic::StepConvergence => {
                "communication steps h, h/2, h/4: the differences of the continuous outputs shrink (order reported)"
            }
            Generic::VariableSteps => {
                "random steps of h and 2h agree with steps of h within the discretisation error"
            }
            Generic::OutputsInBounds => "every output finite and within its declared min/max",
            Generic::Dependencies => {
                "an output whose ModelStructure dependencies exclude an input does not move when only that input moves"
            }
            Generic::InitialUnknowns => {
                "every output and calculated parameter that needs it is an InitialUnknown, and each is computed (finite) in initialization mode"
            }
            Generic::DirectionalDerivatives => {
                "fmi2GetDirectionalDerivative of the outputs over the inputs equals central differences"
            }
            Generic::MeDeterminism => {
                "Model Exchange: two instances at the same states and inputs give bit-identical derivatives and outputs"
            }
            Generic::MeReset => "Model Exchange: after fmi2Reset the same values bit for bit",
            Generic::MeFmuState => {
                "Model Exchange: a saved and restored (and a serialized) FMU state gives the values it had"
            }
            Generic::MeDependencies => {
                "Model Exchange: derivatives and outputs do not move with a state or input their dependencies exclude"
            }
            Generic::MeDirectionalDerivatives => {
                "Model Exchange: directional derivatives of derivatives and outputs over states and inputs equal central differences"
            }
            Generic::MeOutputsInBounds => {
                "Model Exchange: derivatives and outputs finite, outputs within their declared min/max"
            }
        }
    }

    /// A passing result in words: what `worst` (the largest residual, on case
    /// `case`) measures for this law.
    pub fn measure(self, worst: f64, case: usize) -> String {
        match self {
            Generic::StepConvergence => {
                format!("worst |y(h/2) - y(h/4)| {worst:.3e} (scaled, case {case})")
            }
            Generic::VariableSteps => {
                format!("worst |y(h, 2h) - y(h)| {worst:.3e} (scaled, case {case})")
            }
            Generic::OutputsInBounds | Generic::MeOutputsInBounds => {
                "all finite and within min/max".to_owned()
            }
            Generic::InitialUnknowns => "all listed and computed".to_owned(),
            Generic::DirectionalDerivatives | Generic::MeDirectionalDerivatives => {
                format!("worst |dd - fd| {worst:.3e} x its tolerance (case {case})")
            }
            _ => "bit-identical".to_owned(),
        }
    }

    /// Steps a case needs at least.
    pub fn min_steps(self) -> usize {
        match self {
            Generic::FmuState | Generic::SerializedState | Generic::VariableSteps => 2,
            _ => 1,
        }
    }

    /// Why it does not apply to this FMU, if it does not.
    pub fn skip_reason(self, setup: &Setup) -> Option<String> {
        let md = &setup.md;
        let cs = md.co_simulation.as_ref().expect("checked by Setup::new");
        let me = md.model_exchange_identifier.is_some();
        let no = |why: &str| Some(why.to_owned());
        match self {
            Generic::Determinism | Generic::SerializedState | Generic::MeDeterminism
                if cs.can_be_instantiated_only_once_per_process =>
            {
                no("it needs two instances, and the FMU can be instantiated only once per process")
            }
            Generic::FmuState if !cs.can_get_and_set_fmu_state => {
                no("the FMU cannot get and set its state (canGetAndSetFMUstate=\"false\")")
            }
            Generic::SerializedState if !cs.can_serialize_fmu_state => {
                no("the FMU cannot serialize its state (canSerializeFMUstate=\"false\")")
            }
            Generic::VariableSteps if !cs.can_handle_variable_communication_step_size => {
                no("the FMU does not claim variable communication steps")
            }
            Generic::Dependencies if setup.inputs.is_empty() => no("the FMU has no inputs"),
            Generic::DirectionalDerivatives if !cs.provides_directional_derivative => {
                no("the FMU does not provide directional derivatives")
            }
            Generic::DirectionalDerivatives if setup.real_inputs().is_empty() => {
                no("the FMU has no Real inputs")
            }
            Generic::MeDeterminism
            | Generic::MeReset
            | Generic::MeFmuState
            | Generic::MeDependencies
            | Generic::MeDirectionalDerivatives
            | Generic::MeOutputsInBounds
                if !me =>
            {
                no("the FMU has no Model Exchange interface")
            }
            Generic::MeFmuState if !cs.can_get_and_set_fmu_state => {
                no("the FMU cannot get and set its state")
            }
            Generic::MeDirectionalDerivatives
                if !md.model_exchange_provides_directional_derivative =>
            {
                no("the Model Exchange interface does not provide directional derivatives")
            }
            _ => None,
        }
    }

    /// Checks the law on one case.
    pub fn check(self, setup: &Setup, case: &Case) -> Outcome {
        let result = match self {
            Generic::Determinism => determinism(setup, case),
            Generic::Reset => reset(setup, case),
            Generic::FmuState => fmu_state(setup, case, false),
            Generic::SerializedState => fmu_state(setup, case, true),
            Generic::StepConvergence => step_convergence(setup, case).map(|c| c.outcome),
            Generic::VariableSteps => variable_steps(setup, case),
            Generic::OutputsInBounds => outputs_in_bounds(setup, case),
            Generic::Dependencies => dependencies(setup, case),
            Generic::InitialUnknowns => initial_unknowns(setup, case),
            Generic::DirectionalDerivatives => directional_derivatives(setup, case),
            Generic::MeDeterminism => me_determinism(setup, case),
            Generic::MeReset => me_reset(setup, case),
            Generic::MeFmuState => me_fmu_state(setup, case),
            Generic::MeDependencies => me_dependencies(setup, case),
            Generic::MeDirectionalDerivatives => me_directional_derivatives(setup, case),
            Generic::MeOutputsInBounds => me_outputs_in_bounds(setup, case),
        };
        result.unwrap_or_else(Outcome::Reject)
    }
}

impl Setup {
    /// The Real inputs (index into [`Setup::inputs`]).
    pub fn real_inputs(&self) -> Vec<usize> {
        (0..self.inputs.len())
            .filter(|&j| matches!(self.inputs[j].start, Setting::Real(_)))
            .collect()
    }
}

type Checked = Result<Outcome, String>;

/// A full run of a case on a new instance.
pub fn full_run(setup: &Setup, case: &Case, sub: usize) -> Result<Trace, String> {
    let sim = Sim::start(setup, case, "verify")?;
    let mut trace = Trace::default();
    sim.run(case, case.steps, sub, &mut trace)?;
    Ok(trace)
}

/// The first place two traces differ in their outputs' bits, as (|Δ|, message).
fn bit_difference(setup: &Setup, a: &Trace, b: &Trace, what: &str) -> Option<(f64, String)> {
    if a.points != b.points || a.ended != b.ended {
        return Some((
            f64::INFINITY,
            format!(
                "{what}: the runs ended differently ({} points, ended at {:?} s vs {} points, ended at {:?} s)",
                a.points.len(),
                a.ended,
                b.points.len(),
                b.ended
            ),
        ));
    }
    for (i, &k) in a.points.iter().enumerate() {
        for (rows_a, rows_b) in [(&a.before, &b.before), (&a.at, &b.at)] {
            for &o in &setup.outputs {
                let (x, y) = (rows_a[i][o], rows_b[i][o]);
                if x.to_bits() != y.to_bits() {
                    return Some((
                        (x - y).abs(),
                        format!(
                            "{what}: output {} at t = {} s: {x:e} vs {y:e} (Δ = {:.3e})",
                            setup.name_at(o),
                            setup.time_of(k),
                            (x - y).abs()
                        ),
                    ));
                }
            }
        }
    }
    None
}

fn compared(difference: Option<(f64, String)>) -> Outcome {
    match difference {
        None => Outcome::Pass(0.0),
        Some((d, m)) => Outcome::Fail(d, m),
    }
}

fn determinism(setup: &Setup, case: &Case) -> Checked {
    let a = Sim::start(setup, case, "verify-a")?;
    let b = Sim::start(setup, case, "verify-b")?;
    let (mut ta, mut tb) = (Trace::default(), Trace::default());
    a.run(case, case.steps, 1, &mut ta)?;
    b.run(case, case.steps, 1, &mut tb)?;
    Ok(compared(bit_difference(
        setup,
        &ta,
        &tb,
        "instance b differs from instance a",
    )))
}

fn reset(setup: &Setup, case: &Case) -> Checked {
    let a = Sim::start(setup, case, "verify")?;
    let (mut first, mut second) = (Trace::default(), Trace::default());
    a.run(case, case.steps, 1, &mut first)?;
    a.slave
        .reset()
        .map_err(|e| format!("fmi2Reset: {}", text(e)))?;
    a.initialize(case)
        .map_err(|e| format!("after fmi2Reset: {e}"))?;
    a.run(case, case.steps, 1, &mut second)?;
    Ok(compared(bit_difference(
        setup,
        &first,
        &second,
        "the run after reset differs from the first",
    )))
}

fn fmu_state(setup: &Setup, case: &Case, serialized: bool) -> Checked {
    let mid = case.steps / 2;
    let a = Sim::start(setup, case, "verify-a")?;
    a.run(case, mid, 1, &mut Trace::default())?;
    if a.ended.get() {
        return Ok(Outcome::Pass(0.0)); // nothing left to continue
    }
    let (mut first, mut second) = (Trace::default(), Trace::default());
    if serialized {
        let bytes = a.slave.serialized_state().map_err(text)?;
        a.run(case, case.steps, 1, &mut first)?;
        let b = Sim::start(setup, case, "verify-b")?;
        b.slave
            .restore_serialized_state(&bytes)
            .map_err(|e| format!("deserializing into a second instance: {}", text(e)))?;
        b.k.set(mid);
        b.run(case, case.steps, 1, &mut second)?;
        return Ok(compared(bit_difference(
            setup,
            &first,
            &second,
            &format!(
                "continued from the state serialized at t = {} s in a second instance",
                setup.time_of(mid)
            ),
        )));
    }
    match a.slave.as_fmi2() {
        Some(fmi2) => {
            let state = fmi2.get_fmu_state().map_err(text)?;
            a.run(case, case.steps, 1, &mut first)?;
            fmi2.set_fmu_state(&state).map_err(text)?;
            fmi2.free_fmu_state(state).map_err(text)?;
        }
        None => {
            // FMI 3.0 through this importer: get + serialize, restore into the same instance.
            let bytes = a.slave.serialized_state().map_err(text)?;
            a.run(case, case.steps, 1, &mut first)?;
            a.slave.restore_serialized_state(&bytes).map_err(text)?;
        }
    }
    a.k.set(mid);
    a.ended.set(false);
    a.run(case, case.steps, 1, &mut second)?;
    Ok(compared(bit_difference(
        setup,
        &first,
        &second,
        &format!(
            "continued from the state saved at t = {} s",
            setup.time_of(mid)
        ),
    )))
}

/// The largest difference of the continuous Real outputs between two traces at their
/// common complete points, each relative to max(1, the output's largest |value| in `a`):
/// (difference, output position, point).
fn scaled_difference(setup: &Setup, a: &Trace, b: &Trace) -> (f64, usize, usize) {
    let rows_b: HashMap<usize, usize> = b.points[..b.complete_points()]
        .iter()
        .enumerate()
        .map(|(i, &k)| (k, i))
        .collect();
    let mut worst = (0.0, 0, 0);
    for &o in setup
        .outputs
        .iter()
        .filter(|&&o| setup.is_continuous_real(o))
    {
        let scale = a.before[..a.complete_points()]
            .iter()
            .map(|r| r[o].abs())
            .fold(1.0, f64::max);
        for (i, &k) in a.points[..a.complete_points()].iter().enumerate() {
            if let Some(&j) = rows_b.get(&k) {
                let d = (a.before[i][o] - b.before[j][o]).abs() / scale;
                let d = if d.is_nan() { f64::INFINITY } else { d };
                if d > worst.0 {
                    worst = (d, o, k);
                }
            }
        }
    }
    worst
}

/// What step-convergence measured.
struct Convergence {
    outcome: Outcome,
    /// |y(h) − y(h/2)|, scaled.
    coarse: f64,
    /// The observed order, if measurable (above the floor).
    order: Option<f64>,
}

fn step_convergence(setup: &Setup, case: &Case) -> Result<Convergence, String> {
    let cached = |c: &Convergence| (case.clone(), c.coarse, c.order);
    if let Some((_, coarse, order)) = setup
        .convergence
        .lock()
        .unwrap()
        .iter()
        .find(|(c, ..)| c == case)
    {
        // Only passing results are kept: the variable-steps law needs them.
        return Ok(Convergence {
            outcome: Outcome::Pass(0.0),
            coarse: *coarse,
            order: *order,
        });
    }
    let traces = [
        full_run(setup, case, 1)?,
        full_run(setup, case, 2)?,
        full_run(setup, case, 4)?,
    ];
    let (d1, _, _) = scaled_difference(setup, &traces[0], &traces[1]);
    let (d2, o, k) = scaled_difference(setup, &traces[1], &traces[2]);
    let floor = setup.floor;
    let order = (d2 > floor && d1 > 0.0).then(|| (d1 / d2).log2());
    let outcome = if d2 <= floor || d2 < d1 {
        Outcome::Pass(d2)
    } else {
        Outcome::Fail(
            d2,
            format!(
                "the differences do not shrink: |y(h) - y(h/2)| = {d1:.3e}, |y(h/2) - y(h/4)| = {d2:.3e} (scaled; worst: {} at t = {} s; floor {floor:e})",
                setup.name_at(o),
                setup.time_of(k)
            ),
        )
    };
    let result = Convergence {
        outcome,
        coarse: d1,
        order,
    };
    if let Outcome::Pass(_) = result.outcome {
        setup.convergence.lock().unwrap().push(cached(&result));
    }
    Ok(result)
}

/// The observed order of step-convergence on a case already checked, for the report.
pub fn observed_order(setup: &Setup, case: &Case) -> Option<f64> {
    setup
        .convergence
        .lock()
        .unwrap()
        .iter()
        .find(|(c, ..)| c == case)
        .and_then(|&(_, _, order)| order)
}

fn variable_steps(setup: &Setup, case: &Case) -> Checked {
    let convergence = step_convergence(setup, case)?;
    let fixed = full_run(setup, case, 1)?;
    let sim = Sim::start(setup, case, "verify")?;
    let mut varied = Trace::default();
    let mut rng = Rng::for_case(setup.seed ^ 0x7661_7269_6162_6c65, case.index);
    sim.run_variable(case, case.steps, &mut rng, &mut varied)?;
    let (d, o, k) = scaled_difference(setup, &fixed, &varied);
    // An order-p method: the run with steps of h is off by about e = d1 2^p / (2^p - 1);
    // steps of 2h by 2^p e.
    let p = convergence.order.unwrap_or(1.0).clamp(1.0, 8.0);
    let e = convergence.coarse * 2f64.powf(p) / (2f64.powf(p) - 1.0);
    let bound = (2f64.powf(p) + 1.0) * e + setup.floor;
    Ok(if d <= bound {
        Outcome::Pass(d)
    } else {
        Outcome::Fail(
            d,
            format!(
                "steps of h and 2h differ from steps of h by {d:.3e} (scaled; {} at t = {} s), more than the discretisation error allows ({bound:.3e}, order {p:.2})",
                setup.name_at(o),
                setup.time_of(k)
            ),
        )
    })
}

/// The worst violation of finiteness or min/max among `positions` of the rows.
fn bounds_violation<'r>(
    setup: &Setup,
    rows: impl Iterator<Item = (f64, &'r Vec<f64>)>,
    positions: &[usize],
    offset: usize,
) -> Outcome {
    let mut worst = 0.0;
    for (t, row) in rows {
        for &o in positions {
            let v = row[o + offset];
            let (min, max) = setup.bounds(setup.recorded.variables[o]);
            if !v.is_finite() {
                return Outcome::Fail(
                    f64::INFINITY,
                    format!(
                        "output {} = {v} at t = {t} s is not finite",
                        setup.name_at(o)
                    ),
                );
            }
            let excess = (min - v).max(v - max);
            if excess > 0.0 {
                return Outcome::Fail(
                    excess,
                    format!(
                        "output {} = {v} at t = {t} s is outside its declared range [{min}, {max}]",
                        setup.name_at(o)
                    ),
                );
            }
            worst = f64::max(worst, excess.max(0.0));
        }
    }
    Outcome::Pass(worst)
}

fn outputs_in_bounds(setup: &Setup, case: &Case) -> Checked {
    let trace = full_run(setup, case, 1)?;
    let rows = trace
        .points
        .iter()
        .zip(trace.before.iter().zip(&trace.at))
        .flat_map(|(&k, (b, a))| [(setup.time_of(k), b), (setup.time_of(k), a)]);
    Ok(bounds_violation(setup, rows, &setup.outputs, 0))
}

/// A value moved for a dependency or finite-difference probe, within its bounds.
fn moved(setup: &Setup, variable: usize, value: Setting) -> Setting {
    let (min, max) = setup.bounds(variable);
    match value {
        Setting::Real(v) => {
            let d = 0.1 * (1.0 + v.abs());
            Setting::Real(if v + d <= max { v + d } else { v - d })
        }
        Setting::Integer(v) => Setting::Integer(
            if f64::from(v) + 1.0 <= max.max(f64::from(v)) && f64::from(v) < max {
                v + 1
            } else {
                v - 1
            }
            .clamp(
                min.max(i32::MIN as f64) as i32,
                max.min(i32::MAX as f64) as i32,
            ),
        ),
        Setting::Boolean(b) => Setting::Boolean(!b),
    }
}

/// The values `read` gives with input `j` moved from its value at step `k` (then put back).
fn with_input_moved(
    slave: &twr_import::Slave,
    setup: &Setup,
    case: &Case,
    j: usize,
    k: usize,
    read: impl FnOnce() -> Result<Vec<f64>, String>,
) -> Result<Vec<f64>, String> {
    let (input, value) = (&setup.inputs[j], case.inputs[j].at(k));
    set(
        slave,
        setup,
        input.variable,
        moved(setup, input.variable, value),
    )?;
    let after = read();
    set(slave, setup, input.variable, value)?;
    after
}

/// A known of a dependency check: a variable moved alone.
struct Known {
    /// 1-based variable index (as in `dependencies`).
    index1: usize,
    name: String,
}

/// An unknown: where it is in the evaluated values, its declared dependencies.
struct Checkable<'a> {
    slot: usize,
    name: String,
    dependencies: Option<&'a [usize]>,
}

fn checkables<'a>(
    setup: &Setup,
    unknowns: &'a [Unknown],
    offset: usize,
    positions: &HashMap<usize, usize>,
) -> Vec<Checkable<'a>> {
    unknowns
        .iter()
        .filter_map(|u| {
            let v = u.index.checked_sub(1)?;
            Some(Checkable {
                slot: offset + *positions.get(&v)?,
                name: setup.md.variables[v].name.clone(),
                dependencies: u.dependencies.as_deref(),
            })
        })
        .collect()
}

/// Compares `base` with the values after each known moved alone (`probe(j)`): an unknown
/// whose dependencies exclude the known must keep its bits.
fn independence(
    unknowns: &[Checkable],
    knowns: &[Known],
    base: &[f64],
    at: &str,
    mut probe: impl FnMut(usize) -> Result<Vec<f64>, String>,
) -> Result<Option<(f64, String)>, String> {
    for (j, known) in knowns.iter().enumerate() {
        let after = probe(j)?;
        for u in unknowns {
            let Some(deps) = u.dependencies else { continue };
            if deps.contains(&known.index1) {
                continue;
            }
            let (x, y) = (base[u.slot], after[u.slot]);
            if x.to_bits() != y.to_bits() {
                return Ok(Some((
                    (x - y).abs(),
                    format!(
                        "{} moved ({x:e} -> {y:e}) when only {} moved {at}, but its declared dependencies ({}) do not include {}",
                        u.name,
                        known.name,
                        if deps.is_empty() {
                            "none".to_owned()
                        } else {
                            deps.iter()
                                .map(|d| d.to_string())
                                .collect::<Vec<_>>()
                                .join(" ")
                        },
                        known.index1
                    ),
                )));
            }
        }
    }
    Ok(None)
}

fn dependencies(setup: &Setup, case: &Case) -> Checked {
    let unknowns = checkables(setup, &setup.md.outputs, 0, &setup.position);
    let knowns: Vec<Known> = setup
        .inputs
        .iter()
        .map(|i| Known {
            index1: i.variable + 1,
            name: format!("input {}", setup.md.variables[i.variable].name),
        })
        .collect();
    let sim = Sim::start(setup, case, "verify")?;
    for k in [0, case.steps / 2] {
        if k > 0 {
            sim.run(case, k, 1, &mut Trace::default())?;
            if sim.ended.get() {
                break;
            }
        }
        for (input, signal) in setup.inputs.iter().zip(&case.inputs) {
            set(&sim.slave, setup, input.variable, signal.at(k))?;
        }
        let base = sim.read()?;
        let at = format!("at t = {} s", setup.time_of(k));
        let found = independence(&unknowns, &knowns, &base, &at, |j| {
            with_input_moved(&sim.slave, setup, case, j, k, || sim.read())
        })?;
        if let Some((d, m)) = found {
            return Ok(Outcome::Fail(d, m));
        }
    }
    Ok(Outcome::Pass(0.0))
}

fn initial_unknowns(setup: &Setup, case: &Case) -> Checked {
    let md = &setup.md;
    let listed: Vec<usize> = md.initial_unknowns.iter().map(|u| u.index - 1).collect();
    for (i, v) in md.variables.iter().enumerate() {
        let needs = (v.causality == Causality::Output
            && matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            ))
            || v.causality == Causality::CalculatedParameter;
        if needs && !listed.contains(&i) {
            return Ok(Outcome::Fail(
                1.0,
                format!(
                    "{} ({}, initial=\"{}\") is not listed in <InitialUnknowns>",
                    v.name,
                    v.causality.as_str(),
                    v.effective_initial().map_or("", |i| i.as_str())
                ),
            ));
        }
    }
    let slave = crate::run::instantiate(setup, "verify", false)?;
    slave
        .setup_experiment(setup.tolerance, setup.start_time, None)
        .map_err(text)?;
    crate::run::set_start(&slave, setup, case)?;
    slave.enter_initialization_mode().map_err(text)?;
    for &i in &listed {
        let v = &md.variables[i];
        let vr = [v.value_reference];
        let value = match v.kind.base_type() {
            BaseType::Real => {
                let mut out = [0.0];
                slave.get_real(&vr, &mut out).map(|()| out[0])
            }
            BaseType::Integer => {
                let mut out = [0];
                slave.get_integer(&vr, &mut out).map(|()| f64::from(out[0]))
            }
            BaseType::Boolean => {
                let mut out = [false];
                slave.get_boolean(&vr, &mut out).map(|()| 0.0)
            }
            BaseType::String => slave.get_string(&vr).map(|_| 0.0),
        };
        match value {
            Err(e) => {
                // Parameters the FMU refuses (checked when it computes) are not evidence.
                if let Err(refused) = slave.exit_initialization_mode() {
                    return Err(text(refused));
                }
                return Ok(Outcome::Fail(
                    1.0,
                    format!(
                        "initial unknown {} cannot be read in initialization mode (though initialization then succeeds): {}",
                        v.name,
                        text(e)
                    ),
                ));
            }
            Ok(x) if !x.is_finite() => {
                return Ok(Outcome::Fail(
                    f64::INFINITY,
                    format!("initial unknown {} = {x} in initialization mode", v.name),
                ));
            }
            Ok(_) => {}
        }
    }
    slave.exit_initialization_mode().map_err(text)?;
    Ok(Outcome::Pass(0.0))
}

/// Directional derivatives against central differences: `dd(j)` the FMU's derivatives
/// of the unknowns along known `j`, `at(j, v)` the unknowns with known `j` set to `v`.
/// The residual is the worst |dd − fd| over its tolerance 1e-4 max(|dd|, |fd|) +
/// 1e-7 (1 + |y|); above 1 fails, unless dd matches a second-order one-sided difference
/// (a kink).
fn against_differences(
    names: &[String],
    unknown_names: &[String],
    values: &[f64],
    base: &[f64],
    mut dd: impl FnMut(usize) -> Result<Vec<f64>, String>,
    mut at: impl FnMut(usize, f64) -> Result<Vec<f64>, String>,
    when: &str,
) -> Result<Outcome, String> {
    let mut worst = 0.0;
    for (j, &u) in values.iter().enumerate() {
        let exact = dd(j)?;
        let delta = 6e-6 * (1.0 + u.abs());
        let plus = at(j, u + delta)?;
        let minus = at(j, u - delta)?;
        // Two points further out, only where the central difference disagrees; the
        // known is set back to u before the next one.
        let mut further: Option<(Vec<f64>, Vec<f64>)> = None;
        for (i, &d) in exact.iter().enumerate() {
            let fd = (plus[i] - minus[i]) / ((u + delta) - (u - delta));
            let tolerance = |fd: f64| 1e-4 * d.abs().max(fd.abs()) + 1e-7 * (1.0 + base[i].abs());
            let mut ratio = (d - fd).abs() / tolerance(fd);
            if ratio > 1.0 {
                // At a kink (a table node, a saturation) either one-sided derivative is
                // right: second-order one-sided differences, exact for a quadratic.
                if further.is_none() {
                    further = Some((at(j, u + 2.0 * delta)?, at(j, u - 2.0 * delta)?));
                }
                let (plus2, minus2) = further.as_ref().expect("just computed");
                let forward = (-3.0 * base[i] + 4.0 * plus[i] - plus2[i]) / (2.0 * delta);
                let backward = (3.0 * base[i] - 4.0 * minus[i] + minus2[i]) / (2.0 * delta);
                let one_sided = f64::min(
                    (d - forward).abs() / tolerance(forward),
                    (d - backward).abs() / tolerance(backward),
                );
                ratio = ratio.min(one_sided);
            }
            let ratio = if ratio.is_nan() { f64::INFINITY } else { ratio };
            if ratio > 1.0 {
                return Ok(Outcome::Fail(
                    ratio,
                    format!(
                        "d {} / d {} {when}: directional derivative {d:e}, central difference {fd:e} (|Δ| = {:.3e}, {ratio:.3e} x the tolerance)",
                        unknown_names[i],
                        names[j],
                        (d - fd).abs()
                    ),
                ));
            }
            worst = f64::max(worst, ratio);
        }
        at(j, u)?;
    }
    Ok(Outcome::Pass(worst))
}

fn directional_derivatives(setup: &Setup, case: &Case) -> Checked {
    let unknown_pos: Vec<usize> = setup
        .outputs
        .iter()
        .copied()
        .filter(|&o| setup.is_continuous_real(o))
        .collect();
    let unknown_vrs: Vec<u32> = unknown_pos
        .iter()
        .map(|&o| setup.md.variables[setup.recorded.variables[o]].value_reference)
        .collect();
    let unknown_names: Vec<String> = unknown_pos
        .iter()
        .map(|&o| setup.name_at(o).to_owned())
        .collect();
    let real_inputs = setup.real_inputs();
    let names: Vec<String> = real_inputs
        .iter()
        .map(|&j| setup.md.variables[setup.inputs[j].variable].name.clone())
        .collect();
    let sim = Sim::start(setup, case, "verify")?;
    let mut worst: f64 = 0.0;
    for k in [0, case.steps / 2] {
        if k > 0 {
            sim.run(case, k, 1, &mut Trace::default())?;
            if sim.ended.get() {
                break;
            }
        }
        sim.set_inputs(case, k)?;
        let pick = |row: Vec<f64>| unknown_pos.iter().map(|&o| row[o]).collect::<Vec<f64>>();
        let base = pick(sim.read()?);
        let values: Vec<f64> = real_inputs
            .iter()
            .map(|&j| case.inputs[j].at(k).as_f64())
            .collect();
        let outcome = against_differences(
            &names,
            &unknown_names,
            &values,
            &base,
            |j| {
                let mut out = vec![0.0; unknown_vrs.len()];
                let known =
                    [setup.md.variables[setup.inputs[real_inputs[j]].variable].value_reference];
                sim.slave
                    .get_directional_derivative(&unknown_vrs, &known, &[1.0], &mut out)
                    .map_err(text)?;
                Ok(out)
            },
            |j, v| {
                set(
                    &sim.slave,
                    setup,
                    setup.inputs[real_inputs[j]].variable,
                    Setting::Real(v),
                )?;
                Ok(pick(read(&sim.slave, setup)?))
            },
            &format!("at t = {} s", setup.time_of(k)),
        )?;
        match outcome {
            Outcome::Pass(r) => worst = worst.max(r),
            other => return Ok(other),
        }
    }
    Ok(Outcome::Pass(worst))
}

/// Model Exchange values at every point of a case on one instance.
fn me_values(sim: &MeSim, case: &Case) -> Result<Vec<Vec<f64>>, String> {
    (0..me_points(case))
        .map(|j| {
            let (x, k) = sim.point(case, j);
            sim.eval(case, &x, k)
        })
        .collect()
}

fn me_compare(setup: &Setup, a: &[Vec<f64>], b: &[Vec<f64>], what: &str) -> Outcome {
    let n = setup.md.continuous_states().len();
    for (j, (ra, rb)) in a.iter().zip(b).enumerate() {
        for (i, (x, y)) in ra.iter().zip(rb).enumerate() {
            if x.to_bits() != y.to_bits() {
                let name = if i < n {
                    setup.md.variables[setup.md.continuous_states()[i].1]
                        .name
                        .clone()
                } else {
                    setup.name_at(i - n).to_owned()
                };
                return Outcome::Fail(
                    (x - y).abs(),
                    format!("{what}: {name} at point {j}: {x:e} vs {y:e}"),
                );
            }
        }
    }
    Outcome::Pass(0.0)
}

fn me_determinism(setup: &Setup, case: &Case) -> Checked {
    let a = MeSim::start(setup, case, "verify-a")?;
    let b = MeSim::start(setup, case, "verify-b")?;
    let (va, vb) = (me_values(&a, case)?, me_values(&b, case)?);
    Ok(me_compare(
        setup,
        &va,
        &vb,
        "instance b differs from instance a",
    ))
}

fn me_reset(setup: &Setup, case: &Case) -> Checked {
    let mut a = MeSim::start(setup, case, "verify")?;
    let first = me_values(&a, case)?;
    a.slave
        .reset()
        .map_err(|e| format!("fmi2Reset: {}", text(e)))?;
    a.initialize(case)
        .map_err(|e| format!("after fmi2Reset: {e}"))?;
    let second = me_values(&a, case)?;
    Ok(me_compare(
        setup,
        &first,
        &second,
        "the values after reset differ",
    ))
}

fn me_fmu_state(setup: &Setup, case: &Case) -> Checked {
    let a = MeSim::start(setup, case, "verify-a")?;
    let (x, k) = a.point(case, 0);
    let kept = vec![a.eval(case, &x, k)?];
    let others = |a: &MeSim| -> Result<(), String> {
        for j in 1..me_points(case).max(2) {
            let (x, k) = a.point(case, j);
            a.eval(case, &x, k)?;
        }
        Ok(())
    };
    let bytes = a.slave.serialized_state().map_err(text);
    match a.slave.as_fmi2() {
        Some(fmi2) => {
            let state = fmi2.get_fmu_state().map_err(text)?;
            others(&a)?;
            fmi2.set_fmu_state(&state).map_err(text)?;
            fmi2.free_fmu_state(state).map_err(text)?;
        }
        None => {
            // FMI 3.0 through this importer: get + serialize, restore into the same instance.
            others(&a)?;
            a.slave
                .restore_serialized_state(bytes.as_ref()?)
                .map_err(text)?;
        }
    }
    let restored = vec![a.values()?];
    if let Outcome::Fail(d, m) = me_compare(setup, &kept, &restored, "after SetFMUstate") {
        return Ok(Outcome::Fail(d, m));
    }
    if setup.md.co_simulation.as_ref().is_some_and(|cs| {
        cs.can_serialize_fmu_state && !cs.can_be_instantiated_only_once_per_process
    }) {
        let b = MeSim::start(setup, case, "verify-b")?;
        b.slave.restore_serialized_state(&bytes?).map_err(text)?;
        let other = vec![b.values()?];
        return Ok(me_compare(
            setup,
            &kept,
            &other,
            "deserialized into a second instance",
        ));
    }
    Ok(Outcome::Pass(0.0))
}

/// The state derivatives' and outputs' slots in Model Exchange values, and the states.
fn me_unknowns(setup: &Setup) -> (HashMap<usize, usize>, Vec<(usize, usize)>) {
    let states = setup.md.continuous_states();
    let n = states.len();
    let mut slots: HashMap<usize, usize> =
        setup.position.iter().map(|(&v, &p)| (v, p + n)).collect();
    for (i, &(_, derivative)) in states.iter().enumerate() {
        slots.insert(derivative, i);
    }
    (slots, states)
}

fn me_dependencies(setup: &Setup, case: &Case) -> Checked {
    let (slots, states) = me_unknowns(setup);
    let mut unknowns = checkables(setup, &setup.md.derivatives, 0, &slots);
    unknowns.extend(checkables(setup, &setup.md.outputs, 0, &slots));
    let mut knowns: Vec<Known> = states
        .iter()
        .map(|&(s, _)| Known {
            index1: s + 1,
            name: format!("state {}", setup.md.variables[s].name),
        })
        .collect();
    knowns.extend(setup.inputs.iter().map(|i| Known {
        index1: i.variable + 1,
        name: format!("input {}", setup.md.variables[i.variable].name),
    }));
    let sim = MeSim::start(setup, case, "verify")?;
    for j in 0..me_points(case) {
        let (x, k) = sim.point(case, j);
        let base = sim.eval(case, &x, k)?;
        let found = independence(&unknowns, &knowns, &base, &format!("at point {j}"), |q| {
            if q < states.len() {
                let mut y = x.clone();
                y[q] += 0.1 * (1.0 + y[q].abs());
                sim.eval(case, &y, k)
            } else {
                with_input_moved(&sim.slave, setup, case, q - states.len(), k, || {
                    sim.slave.set_continuous_states(&x).map_err(text)?;
                    sim.values()
                })
            }
        })?;
        if let Some((d, m)) = found {
            return Ok(Outcome::Fail(d, m));
        }
    }
    Ok(Outcome::Pass(0.0))
}

fn me_directional_derivatives(setup: &Setup, case: &Case) -> Checked {
    let (slots, states) = me_unknowns(setup);
    let n = states.len();
    let md = &setup.md;
    // Unknowns: the state derivatives and the continuous Real outputs.
    let mut unknown_vars: Vec<usize> = states.iter().map(|&(_, d)| d).collect();
    unknown_vars.extend(
        setup
            .outputs
            .iter()
            .filter(|&&o| setup.is_continuous_real(o))
            .map(|&o| setup.recorded.variables[o]),
    );
    let unknown_vrs: Vec<u32> = unknown_vars
        .iter()
        .map(|&v| md.variables[v].value_reference)
        .collect();
    let unknown_names: Vec<String> = unknown_vars
        .iter()
        .map(|&v| md.variables[v].name.clone())
        .collect();
    let real_inputs = setup.real_inputs();
    let mut known_vars: Vec<usize> = states.iter().map(|&(s, _)| s).collect();
    known_vars.extend(real_inputs.iter().map(|&j| setup.inputs[j].variable));
    let names: Vec<String> = known_vars
        .iter()
        .map(|&v| md.variables[v].name.clone())
        .collect();
    let sim = MeSim::start(setup, case, "verify")?;
    let mut worst: f64 = 0.0;
    for j in 0..me_points(case) {
        let (x, k) = sim.point(case, j);
        let pick = |row: Vec<f64>| {
            unknown_vars
                .iter()
                .map(|v| row[slots[v]])
                .collect::<Vec<f64>>()
        };
        let base = pick(sim.eval(case, &x, k)?);
        let mut values = x.clone();
        values.extend(real_inputs.iter().map(|&q| case.inputs[q].at(k).as_f64()));
        let outcome = against_differences(
            &names,
            &unknown_names,
            &values,
            &base,
            |q| {
                let mut out = vec![0.0; unknown_vrs.len()];
                let known = [md.variables[known_vars[q]].value_reference];
                sim.slave
                    .get_directional_derivative(&unknown_vrs, &known, &[1.0], &mut out)
                    .map_err(text)?;
                Ok(out)
            },
            |q, v| {
                if q < n {
                    let mut y = x.clone();
                    y[q] = v;
                    sim.slave.set_continuous_states(&y).map_err(text)?;
                } else {
                    set(&sim.slave, setup, known_vars[q], Setting::Real(v))?;
                }
                Ok(pick(sim.values()?))
            },
            &format!("at point {j}"),
        )?;
        match outcome {
            Outcome::Pass(r) => worst = worst.max(r),
            other => return Ok(other),
        }
    }
    Ok(Outcome::Pass(worst))
}

fn me_outputs_in_bounds(setup: &Setup, case: &Case) -> Checked {
    let sim = MeSim::start(setup, case, "verify")?;
    let n = setup.md.continuous_states().len();
    let rows = me_values(&sim, case)?;
    for (j, row) in rows.iter().enumerate() {
        if let Some(i) = row[..n].iter().position(|d| !d.is_finite()) {
            let name = &setup.md.variables[setup.md.continuous_states()[i].1].name;
            return Ok(Outcome::Fail(
                f64::INFINITY,
                format!("{name} = {} at point {j} is not finite", row[i]),
            ));
        }
    }
    let timed = rows.iter().map(|r| (setup.start_time, r));
    Ok(bounds_violation(setup, timed, &setup.outputs, n))
}
