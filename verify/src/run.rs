//! Runs a case on an instance: Co-Simulation on the communication grid (subdivided, or
//! with variable steps), and Model Exchange point evaluations at chosen states.

use std::cell::Cell;

use twr_import::{InstantiateOptions, Slave, StepEnd};

use crate::case::Case;
use crate::random::{Rng, Setting};
use crate::setup::Setup;

/// What a run recorded at its communication points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// The base-grid index of each point.
    pub points: Vec<usize>,
    /// The recorded values at each point before the inputs of the next step are set.
    pub before: Vec<Vec<f64>>,
    /// The values after they are set (at the last point: as `before`).
    pub at: Vec<Vec<f64>>,
    /// The FMU ended the run inside a step, at this time (s); the last point is then
    /// where it stopped, not on the grid.
    pub ended: Option<f64>,
}

impl Trace {
    /// The points on the grid (all but a last point where the run ended inside a step).
    pub fn complete_points(&self) -> usize {
        self.points.len() - usize::from(self.ended.is_some())
    }
}

/// A Co-Simulation instance running a case.
pub struct Sim<'s> {
    /// The setup.
    pub setup: &'s Setup,
    /// The instance.
    pub slave: Slave,
    /// The current base-grid point.
    pub k: Cell<usize>,
    /// Whether the FMU ended the run.
    pub ended: Cell<bool>,
}

/// An error of the FMU while running a case, as text.
pub fn text(e: impl std::fmt::Display) -> String {
    format!("{e:#}")
}

/// Instantiates one instance (Co-Simulation, or Model Exchange), logging off.
pub fn instantiate(setup: &Setup, name: &str, model_exchange: bool) -> Result<Slave, String> {
    let library = if model_exchange {
        setup
            .model_exchange_library
            .as_ref()
            .ok_or_else(|| "the FMU has no Model Exchange interface".to_owned())?
    } else {
        &setup.library
    };
    library
        .instantiate(
            &setup.fmu,
            name,
            InstantiateOptions {
                model_exchange,
                ..InstantiateOptions::default()
            },
        )
        .map_err(text)
}

/// Sets one value.
pub fn set(slave: &Slave, setup: &Setup, variable: usize, value: Setting) -> Result<(), String> {
    let vr = [setup.md.variables[variable].value_reference];
    match value {
        Setting::Real(v) => slave.set_real(&vr, &[v]),
        Setting::Integer(v) => slave.set_integer(&vr, &[v]),
        Setting::Boolean(v) => slave.set_boolean(&vr, &[v]),
    }
    .map_err(|e| {
        format!(
            "setting {} = {}: {}",
            setup.md.variables[variable].name,
            setup.show(variable, value),
            text(e)
        )
    })
}

/// Reads every recorded variable (booleans as 0/1).
pub fn read(slave: &Slave, setup: &Setup) -> Result<Vec<f64>, String> {
    let r = &setup.recorded;
    let mut values = vec![0.0; r.variables.len()];
    let mut reals = vec![0.0; r.reals.0.len()];
    slave.get_real(&r.reals.0, &mut reals).map_err(text)?;
    for (&pos, v) in r.reals.1.iter().zip(reals) {
        values[pos] = v;
    }
    let mut integers = vec![0; r.integers.0.len()];
    slave
        .get_integer(&r.integers.0, &mut integers)
        .map_err(text)?;
    for (&pos, v) in r.integers.1.iter().zip(integers) {
        values[pos] = f64::from(v);
    }
    let mut booleans = vec![false; r.booleans.0.len()];
    slave
        .get_boolean(&r.booleans.0, &mut booleans)
        .map_err(text)?;
    for (&pos, v) in r.booleans.1.iter().zip(booleans) {
        values[pos] = f64::from(u8::from(v));
    }
    Ok(values)
}

/// Sets a case's parameters and its inputs at step 0 on an instantiated instance.
pub fn set_start(slave: &Slave, setup: &Setup, case: &Case) -> Result<(), String> {
    for &(v, value) in &case.params {
        set(slave, setup, v, value)?;
    }
    for (input, signal) in setup.inputs.iter().zip(&case.inputs) {
        set(slave, setup, input.variable, signal.at(0))?;
    }
    Ok(())
}

impl<'s> Sim<'s> {
    /// A new instance initialized for the case.
    pub fn start(setup: &'s Setup, case: &Case, name: &str) -> Result<Sim<'s>, String> {
        let slave = instantiate(setup, name, false)?;
        let sim = Sim {
            setup,
            slave,
            k: Cell::new(0),
            ended: Cell::new(false),
        };
        sim.initialize(case)?;
        Ok(sim)
    }

    /// Experiment, parameters, inputs at t0, initialization (on a new or reset instance).
    pub fn initialize(&self, case: &Case) -> Result<(), String> {
        let s = &self.slave;
        s.setup_experiment(self.setup.tolerance, self.setup.start_time, None)
            .map_err(text)?;
        set_start(s, self.setup, case)?;
        s.enter_initialization_mode().map_err(text)?;
        s.exit_initialization_mode().map_err(text)?;
        self.k.set(0);
        self.ended.set(false);
        Ok(())
    }

    /// Reads every recorded variable.
    pub fn read(&self) -> Result<Vec<f64>, String> {
        read(&self.slave, self.setup)
    }

    /// Sets the case's inputs of step `k`.
    pub fn set_inputs(&self, case: &Case, k: usize) -> Result<(), String> {
        for (input, signal) in self.setup.inputs.iter().zip(&case.inputs) {
            set(&self.slave, self.setup, input.variable, signal.at(k))?;
        }
        Ok(())
    }

    /// Runs from the current point to base point `to`, each base step cut into `sub`
    /// equal steps, recording every base point into `trace` (the current one included).
    pub fn run(&self, case: &Case, to: usize, sub: usize, trace: &mut Trace) -> Result<(), String> {
        self.run_plan(case, to, trace, |_, _| (1, sub))
    }

    /// Runs to `to` with steps of one or two base steps drawn from `rng` (two only where
    /// the inputs do not change in between), recording the points reached.
    pub fn run_variable(
        &self,
        case: &Case,
        to: usize,
        rng: &mut Rng,
        trace: &mut Trace,
    ) -> Result<(), String> {
        let inputs = &case.inputs;
        self.run_plan(case, to, trace, |k, to| {
            let two = k + 2 <= to && !inputs.iter().any(|s| s.changes_at(k + 1)) && rng.chance(0.5);
            (if two { 2 } else { 1 }, 1)
        })
    }

    /// The loop of [`Self::run`]: `plan(k, to)` gives the next step, (base steps it spans,
    /// equal doSteps it is cut into).
    fn run_plan(
        &self,
        case: &Case,
        to: usize,
        trace: &mut Trace,
        mut plan: impl FnMut(usize, usize) -> (usize, usize),
    ) -> Result<(), String> {
        let setup = self.setup;
        while !self.ended.get() {
            let k = self.k.get();
            let before = self.read()?;
            if k >= to {
                trace.points.push(k);
                trace.at.push(before.clone());
                trace.before.push(before);
                return Ok(());
            }
            self.set_inputs(case, k)?;
            let at = self.read()?;
            trace.points.push(k);
            trace.before.push(before);
            trace.at.push(at);
            // One step of `len` base steps, cut into `sub` equal steps.
            let (len, sub) = plan(k, to);
            let fine = setup.h / sub as f64;
            for j in 0..sub {
                let t = setup.start_time + (k * sub + j * len) as f64 * fine;
                let next = setup.start_time + (k * sub + (j + 1) * len) as f64 * fine;
                match self.slave.do_step(t, next - t).map_err(text)? {
                    StepEnd::Complete => {}
                    StepEnd::Ended { time, .. } => {
                        self.ended.set(true);
                        self.k.set(k + len);
                        let last = self.read()?;
                        trace.points.push(k + len);
                        trace.at.push(last.clone());
                        trace.before.push(last);
                        trace.ended = Some(time);
                        return Ok(());
                    }
                }
            }
            self.k.set(k + len);
        }
        Ok(())
    }
}

/// A Model Exchange instance initialized for a case, in continuous-time mode.
pub struct MeSim<'s> {
    /// The setup.
    pub setup: &'s Setup,
    /// The instance.
    pub slave: Slave,
    /// The continuous states after initialization.
    pub x0: Vec<f64>,
}

/// A Model Exchange evaluation: state derivatives, then the recorded variables.
pub type MeValues = Vec<f64>;

impl<'s> MeSim<'s> {
    /// A new Model Exchange instance initialized for the case.
    pub fn start(setup: &'s Setup, case: &Case, name: &str) -> Result<MeSim<'s>, String> {
        let slave = instantiate(setup, name, true)?;
        let mut sim = MeSim {
            setup,
            slave,
            x0: Vec::new(),
        };
        sim.initialize(case)?;
        Ok(sim)
    }

    /// Initialization, event iteration, continuous-time mode (on a new or reset instance).
    pub fn initialize(&mut self, case: &Case) -> Result<(), String> {
        let i = &self.slave;
        i.setup_experiment(self.setup.tolerance, self.setup.start_time, None)
            .map_err(text)?;
        set_start(i, self.setup, case)?;
        i.enter_initialization_mode().map_err(text)?;
        i.exit_initialization_mode().map_err(text)?;
        for _ in 0..100 {
            let e = i.update_discrete_states().map_err(text)?;
            if e.terminate_simulation {
                return Err(
                    "the FMU asked to terminate during the event iteration at initialization"
                        .to_owned(),
                );
            }
            if !e.new_discrete_states_needed {
                break;
            }
        }
        i.enter_continuous_time_mode().map_err(text)?;
        let mut x0 = vec![0.0; self.setup.md.continuous_states().len()];
        i.get_continuous_states(&mut x0).map_err(text)?;
        self.x0 = x0;
        Ok(())
    }

    /// Point `j` of a case: the states after initialization moved by up to ±10 % (of
    /// 1 + |x|), the inputs of the case at step `j`.
    pub fn point(&self, case: &Case, j: usize) -> (Vec<f64>, usize) {
        let mut rng = Rng::for_case(
            self.setup.seed ^ 0x6d65_5f70_6f69_6e74,
            case.index * 4096 + j,
        );
        let x = if case.index == 0 && j == 0 {
            self.x0.clone()
        } else {
            self.x0
                .iter()
                .map(|&x| x + 0.1 * (1.0 + x.abs()) * (2.0 * rng.unit() - 1.0))
                .collect()
        };
        (x, j * case.steps / me_points(case))
    }

    /// Derivatives and recorded variables at states `x` with the case's inputs of step `k`.
    pub fn eval(&self, case: &Case, x: &[f64], k: usize) -> Result<MeValues, String> {
        let i = &self.slave;
        i.set_time(self.setup.start_time).map_err(text)?;
        i.set_continuous_states(x).map_err(text)?;
        for (input, signal) in self.setup.inputs.iter().zip(&case.inputs) {
            set(&self.slave, self.setup, input.variable, signal.at(k))?;
        }
        self.values()
    }

    /// Derivatives and recorded variables now.
    pub fn values(&self) -> Result<MeValues, String> {
        let mut d = vec![0.0; self.x0.len()];
        self.slave.get_derivatives(&mut d).map_err(text)?;
        d.extend(read(&self.slave, self.setup)?);
        Ok(d)
    }
}

/// Model Exchange points of a case: its steps, at most 4.
pub fn me_points(case: &Case) -> usize {
    case.steps.clamp(1, 4)
}
