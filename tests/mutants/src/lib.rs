//! TwrPlantMutant: the TwrPlant FMU with one deliberate fault, so that
//! `tools/tests/verify/mutants.rs` can show that `twr verify` catches what it claims to.
//!
//! The model wraps [`twr_interface::plant::Plant`] (the library type behind TwrPlant) and
//! delegates everything, with the plant's own
//! variable table: TwrPlant's law file applies unchanged. The fault is chosen when an
//! instance initializes, by the environment variable `TWR_MUTANT` ([`Mutation`]); unset or
//! `none` gives exactly the plant. A fifth fault, a ModelStructure that hides a
//! dependency, is no code at all: the test edits the packed modelDescription.xml.
//!
//! Test-only: the crate is not under `fmu/adapters/` and not in the registry of
//! `tools/registry/src/lib.rs`, so `twr pack`, `twr list` and the release never see it.

use std::sync::atomic::{AtomicU64, Ordering};

use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::{
    EventUpdate, Experiment, Key, Model, ModelInfo, ParameterRule, StepOutcome, Values, Variable,
};
use twr_fmi2::export_fmi2;
use twr_interface::plant::Plant;
use twr_interface::robot::RobotKeys;
use twr_interface::terrain::TerrainKeys;
use twr_model::dopri5::{Dopri5, Tolerance};
use twr_model::{Num, Robot, STATE_DIM, State, TerrainKind, fall_margin};

/// The environment variable that selects the fault.
pub const MUTANT_VARIABLE: &str = "TWR_MUTANT";

/// The fault of an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mutation {
    /// None: exactly TwrPlant.
    None,
    /// doStep runs the dynamics with the viscous friction torque of the wrong sign,
    /// τ = T + b (φ̇ − θ̇) instead of T − b (φ̇ − θ̇); `b` and every output still say b
    /// (law: energy balance with b > 0). Co-Simulation only: under Model Exchange the
    /// importer integrates the plant's own derivatives.
    Sign,
    /// Every initialization after the first in the process starts with θ0 shifted by
    /// n·1e-12 rad, n the number of earlier ones: two instances with the same
    /// parameters differ (law: determinism).
    Counter,
    /// Restoring an FMU state drops the saved warm start of the integrator (the
    /// freshly initialized model's cold start is kept): the continued run takes other
    /// steps (laws: fmu-state, serialized-state).
    Restore,
    /// fmi2GetDirectionalDerivative returns 1.5 times the true derivative of `N`
    /// (law: directional derivatives).
    Derivative,
}

impl Mutation {
    /// Every fault with its `TWR_MUTANT` value.
    pub const ALL: [(&'static str, Mutation); 5] = [
        ("none", Mutation::None),
        ("sign", Mutation::Sign),
        ("counter", Mutation::Counter),
        ("restore", Mutation::Restore),
        ("derivative", Mutation::Derivative),
    ];

    /// The fault `TWR_MUTANT` names (unset or empty: none).
    pub fn from_env() -> Result<Self, String> {
        match std::env::var(MUTANT_VARIABLE) {
            Ok(name) if !name.is_empty() => Self::parse(&name),
            Ok(_) | Err(std::env::VarError::NotPresent) => Ok(Mutation::None),
            Err(std::env::VarError::NotUnicode(_)) => {
                Err(format!("{MUTANT_VARIABLE} is not valid UTF-8"))
            }
        }
    }

    /// The fault of a `TWR_MUTANT` value.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == name)
            .map(|&(_, m)| m)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|(n, _)| *n).collect();
                format!(
                    "{MUTANT_VARIABLE}={name}: expected one of {}",
                    names.join(", ")
                )
            })
    }
}

/// Initializations so far of `counter` instances, in this process.
static INITIALIZED: AtomicU64 = AtomicU64::new(0);

/// The shift of θ0 per earlier initialization with the `counter` fault \[rad\].
pub const COUNTER_SHIFT: f64 = 1e-12;

/// The factor on ∂N of the `derivative` fault.
pub const DERIVATIVE_FACTOR: f64 = 1.5;

/// The key of the plant's variable `name`.
fn key<T: twr_fmi_core::ValueType>(name: &str) -> Key<T> {
    Key::named(Plant::variables(), name)
}

/// TwrPlant with the fault of [`Mutation`].
#[derive(Clone, Debug)]
pub struct Mutant {
    plant: Plant,
    mutation: Mutation,
    /// With [`Mutation::Sign`] and b > 0: the dynamics doStep integrates instead.
    anti_friction: Option<AntiFriction>,
}

impl Model for Mutant {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrPlantMutant",
        description: "TwrPlant with one deliberate fault chosen by the environment variable TWR_MUTANT (test-only)",
        documentation: "TwrPlant (the same variables and equations) with one fault chosen at initialization by the environment variable TWR_MUTANT: none, sign (doStep with the friction torque of the wrong sign), counter (each initialization shifts theta0 by 1e-12 rad more), restore (a restored FMU state loses the integrator's warm start), derivative (the directional derivative of N times 1.5). Built for the tests of twr verify; never packed or shipped.",
        ..Plant::INFO
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = Plant::PARAMETER_RULES;

    fn variables() -> &'static [Variable] {
        Plant::variables()
    }

    const SPLIT_FEEDTHROUGH: bool = Plant::SPLIT_FEEDTHROUGH;

    fn initialize(values: &Values, experiment: &Experiment) -> Result<Self, String> {
        let mutation = Mutation::from_env()?;
        let plant = if mutation == Mutation::Counter {
            let earlier = INITIALIZED.fetch_add(1, Ordering::Relaxed);
            let theta0 = key::<f64>("theta0");
            let mut shifted = values.clone();
            shifted.set(theta0, values.get(theta0) + earlier as f64 * COUNTER_SHIFT);
            Plant::initialize(&shifted, experiment)?
        } else {
            Plant::initialize(values, experiment)?
        };
        let anti_friction = match mutation {
            Mutation::Sign => AntiFriction::new(values, experiment)?,
            _ => None,
        };
        Ok(Mutant {
            plant,
            mutation,
            anti_friction,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        self.plant.update_outputs(values);
    }

    fn update_feedthrough_outputs(&self, values: &mut Values) {
        self.plant.update_feedthrough_outputs(values);
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepOutcome, String> {
        match &self.anti_friction {
            Some(anti) => anti.step(&mut self.plant, values, t, h),
            None => self.plant.do_step(values, t, h),
        }
    }

    fn save(&self, out: &mut ByteWriter) {
        self.plant.save(out);
    }

    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        if self.mutation != Mutation::Restore {
            return self.plant.restore(input);
        }
        let mut saved = Saved::read(input)?;
        // The model was just initialized: its warm start is the cold one.
        saved.warm_start = Saved::of(&self.plant)?.warm_start;
        saved.restore_into(&mut self.plant)
    }

    const MODEL_EXCHANGE: bool = Plant::MODEL_EXCHANGE;
    const EVENT_INDICATORS: usize = Plant::EVENT_INDICATORS;
    const EVENT_INDICATOR_VARIABLES: &'static [(&'static str, &'static str)] =
        Plant::EVENT_INDICATOR_VARIABLES;
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = Plant::PROVIDES_DIRECTIONAL_DERIVATIVE;

    fn continuous_states(&self, out: &mut [f64]) {
        self.plant.continuous_states(out);
    }

    fn set_continuous_states(&mut self, states: &[f64]) {
        self.plant.set_continuous_states(states);
    }

    fn derivatives(&self, values: &Values, out: &mut [f64]) {
        self.plant.derivatives(values, out);
    }

    fn event_indicators(&self, values: &Values, out: &mut [f64]) {
        self.plant.event_indicators(values, out);
    }

    fn event_update(&mut self, values: &Values, time: f64) -> EventUpdate {
        self.plant.event_update(values, time)
    }

    fn directional_derivative(
        &self,
        values: &Values,
        known: &[u32],
        seed: &[f64],
        unknown: &[u32],
        out: &mut [f64],
    ) {
        self.plant
            .directional_derivative(values, known, seed, unknown, out);
        if self.mutation == Mutation::Derivative {
            let normal = key::<f64>("N").vr();
            for (d, _) in out.iter_mut().zip(unknown).filter(|(_, u)| **u == normal) {
                *d *= DERIVATIVE_FACTOR;
            }
        }
    }
}

/// The `sign` fault. twr-model refuses b < 0 (`Params::validate`, and b has min 0 in
/// the modelDescription), so the plant cannot simply be built with −b. Instead doStep
/// integrates, like the plant's `Stepper` (same integrator, tolerance, warm start and
/// fall detection), a copy of the robot without friction driven by T + b (φ̇ − θ̇): the
/// equations of motion of −b. The end state goes back into the plant, which computes
/// every output with the true b.
#[derive(Clone, Debug)]
struct AntiFriction {
    /// The robot of the parameters, with b = 0.
    frictionless: Robot<TerrainKind>,
    /// The friction b [N m s/rad] (> 0).
    b: f64,
    tol: Tolerance,
    stop_on_fall: bool,
    torque: Key<f64>,
    torque_limit: Key<f64>,
}

impl AntiFriction {
    /// `None` when b = 0 (the sign of nothing: exactly the plant). Called after
    /// `Plant::initialize` accepted `values`.
    fn new(values: &Values, experiment: &Experiment) -> Result<Option<Self>, String> {
        let table = Plant::variables();
        let mut params = RobotKeys::of(table)
            .read(values)
            .map_err(|e| e.to_string())?;
        let b = params.b;
        if b == 0.0 {
            return Ok(None);
        }
        params.b = 0.0;
        let terrain = TerrainKeys::of(table).read(values)?;
        let frictionless = Robot::new(params, terrain).map_err(|e| e.to_string())?;
        // The plant's tolerance: the parameter rtol, or the experiment's where tighter.
        let rtol = values.get(key::<f64>("rtol"));
        let rtol = experiment.tolerance.map_or(rtol, |t| t.min(rtol));
        Ok(Some(AntiFriction {
            frictionless,
            b,
            tol: Tolerance {
                rtol,
                atol: rtol * 1e-3,
            },
            stop_on_fall: values.get(key::<bool>("stop_on_fall")),
            torque: key("T"),
            torque_limit: key("T_max"),
        }))
    }

    /// The plant's doStep with the friction of the wrong sign.
    fn step(
        &self,
        plant: &mut Plant,
        values: &Values,
        t: f64,
        h: f64,
    ) -> Result<StepOutcome, String> {
        let mut saved = Saved::of(plant)?;
        let mut solver = Dopri5::new(self.tol).map_err(|e| e.to_string())?;
        solver.set_warm_start(saved.warm_start);
        let limit = values.get(self.torque_limit);
        let torque = values.get(self.torque).clamp(-limit, limit);
        let robot = &self.frictionless;
        let mut f = |_t: f64, y: &[f64; STATE_DIM]| {
            let relative_rate = robot.wheel_rate(&State::from_array(y)) - y[3];
            robot.derivative(y, torque + self.b * relative_rate)
        };
        let margin = |y: &[f64; STATE_DIM]| fall_margin(y[2], robot.geometry(y[0]).alpha());
        let stop_on_fall = self.stop_on_fall && !saved.fallen;
        let (t_end, y) = solver
            .integrate_observed(&mut f, t, &saved.y, t + h, |t0, _, t1, y1, dense| {
                if !stop_on_fall || margin(y1) < 0.0 {
                    return None;
                }
                let (mut lo, mut hi) = (t0, t1);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if margin(&dense.eval(mid)) < 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                Some(hi)
            })
            .map_err(|e| format!("integration from t = {} s failed: {e}", Num(t)))?;
        let fell = stop_on_fall && t_end < t + h;
        saved.y = y;
        saved.fallen |= fell || margin(&y) >= -1e-9;
        saved.warm_start = solver.warm_start();
        saved.restore_into(plant)?;
        Ok(if fell {
            StepOutcome::Ended {
                time: t_end,
                reason: format!(
                    "the body reached the ground (theta = {:.4} rad, x = {:.4} m)",
                    y[2], y[0]
                ),
            }
        } else {
            StepOutcome::Complete
        })
    }
}

/// The dynamic state as `Plant::save` writes it (the state vector, fallen, the
/// integrator's warm start, the three flags held under Model Exchange), for the faults
/// that edit it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Saved {
    y: [f64; STATE_DIM],
    fallen: bool,
    warm_start: (f64, f64),
    flags: [bool; 3],
}

impl Saved {
    fn read(input: &mut ByteReader) -> Result<Self, String> {
        let bad = |_| "the saved plant state is truncated".to_owned();
        let mut y = [0.0; STATE_DIM];
        for v in &mut y {
            *v = input.f64().map_err(bad)?;
        }
        let fallen = input.bool().map_err(bad)?;
        let warm_start = (input.f64().map_err(bad)?, input.f64().map_err(bad)?);
        let mut flags = [false; 3];
        for f in &mut flags {
            *f = input.bool().map_err(bad)?;
        }
        Ok(Saved {
            y,
            fallen,
            warm_start,
            flags,
        })
    }

    fn write(&self, out: &mut ByteWriter) {
        for &v in &self.y {
            out.f64(v);
        }
        out.bool(self.fallen);
        out.f64(self.warm_start.0);
        out.f64(self.warm_start.1);
        for &f in &self.flags {
            out.bool(f);
        }
    }

    /// The plant's state now.
    fn of(plant: &Plant) -> Result<Self, String> {
        let mut out = ByteWriter::new();
        plant.save(&mut out);
        let bytes = out.into_bytes();
        let mut input = ByteReader::new(&bytes);
        let saved = Self::read(&mut input)?;
        if input.remaining() != 0 {
            return Err("the plant saves more than this mutant knows of".to_owned());
        }
        Ok(saved)
    }

    fn restore_into(&self, plant: &mut Plant) -> Result<(), String> {
        let mut out = ByteWriter::new();
        self.write(&mut out);
        plant.restore(&mut ByteReader::new(&out.into_bytes()))
    }
}

export_fmi2!(Mutant, model_exchange);

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> Plant {
        let values = Values::start(Plant::variables());
        Plant::initialize(&values, &Experiment::default()).unwrap()
    }

    /// [`Saved`] reads and writes exactly what the plant saves: a change of the
    /// plant's format fails here, not silently in a mutant.
    #[test]
    fn saved_is_the_plant_format() {
        let mut plant = plant();
        let values = Values::start(Plant::variables());
        plant.do_step(&values, 0.0, 0.01).unwrap();
        let mut out = ByteWriter::new();
        plant.save(&mut out);
        let bytes = out.into_bytes();
        let saved = Saved::of(&plant).unwrap();
        let mut again = ByteWriter::new();
        saved.write(&mut again);
        assert_eq!(again.into_bytes(), bytes);
        assert!(saved.warm_start.0 > 0.0, "a step leaves a warm start");
    }

    #[test]
    fn every_name_parses_and_others_are_refused() {
        for (name, m) in Mutation::ALL {
            assert_eq!(Mutation::parse(name), Ok(m));
        }
        let e = Mutation::parse("sing").unwrap_err();
        assert!(
            e.contains("none, sign, counter, restore, derivative"),
            "{e}"
        );
    }
}
