//! TwrPlant's model: the two-wheeled robot on flat, inclined or uneven terrain as an FMU
//! model (the [`Model`] both export layers wrap; the adapter crate `twr-plant` only
//! exports it). The physics and the step are `twr-model`'s [`Stepper`]; the robot and
//! terrain parameters are this crate's groups; this file declares the interface
//! (MODEL.md §12) and forwards.

use crate::robot::{self, RobotKeys};
use crate::terrain::{self, TerrainKeys};
use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::{
    DefaultExperiment, EventUpdate, Experiment, Interface, Model, ModelInfo, ParameterRule,
    StepOutcome, Values, Variable,
};
use twr_model::dopri5::Tolerance;
use twr_model::dual::Dual;
use twr_model::params::Requirement;
use twr_model::stepper::{StepEnd, Stepper};
use twr_model::{Num, Robot, STATE_DIM, State, TerrainKind, fall_margin, slope_limit};

// What each unknown depends on (ModelStructure): the input T and the continuous states.
const STATE_X: &[&str] = &["x"];
const STATE_X_DOT: &[&str] = &["x_dot"];
const STATE_THETA: &[&str] = &["theta"];
const STATE_THETA_DOT: &[&str] = &["theta_dot"];
const STATE_PHI: &[&str] = &["phi"];
const ON_PATH: &[&str] = &["x", "x_dot"];
const ON_POSE: &[&str] = &["x", "theta"];
const ON_MOTION: &[&str] = &["x", "x_dot", "theta", "theta_dot"];
const ON_RELATIVE: &[&str] = &["x", "x_dot", "theta_dot"];
const ON_POWER: &[&str] = &["T", "x", "x_dot", "theta_dot"];
const ON_DYNAMICS: &[&str] = &["T", "x", "x_dot", "theta", "theta_dot"];

crate::variables! {
    T: f64 => Variable::real_input(0.0, "N.m", "Total motor torque on the wheels, > 0 drives forward; the body receives -T; saturated at +-T_max"),
    x: f64 => Variable::real_output("m", "Horizontal position of the wheel-terrain contact point (continuous state)").dependencies(STATE_X),
    x_dot: f64 => Variable::real_output("m/s", "Horizontal speed of the contact point (continuous state); in a hollow the contact point moves faster than the robot: see v_w").dependencies(STATE_X_DOT),
    theta: f64 => Variable::real_output("rad", "Body pitch from vertical, > 0 with the centre of mass ahead of the axle (continuous state)").dependencies(STATE_THETA),
    theta_dot: f64 => Variable::real_output("rad/s", "Pitch rate (continuous state)").dependencies(STATE_THETA_DOT),
    phi: f64 => Variable::real_output("rad", "Wheel angle relative to the world, > 0 rolling forward (continuous state)").dependencies(STATE_PHI),
    phi_dot: f64 => Variable::real_output("rad/s", "Wheel rate sigma x_dot / r (no slip on a curve)").dependencies(ON_PATH),
    alpha: f64 => Variable::real_output("rad", "Contact angle atan f'(x), > 0 uphill toward +x").dependencies(STATE_X),
    alpha_dot: f64 => Variable::real_output("rad/s", "Rate of the contact angle").dependencies(ON_PATH),
    z: f64 => Variable::real_output("m", "Terrain height f(x) at the contact point").dependencies(STATE_X),
    x_w: f64 => Variable::real_output("m", "Horizontal position of the wheel centre (axle) W = C + r n: where the robot is").dependencies(STATE_X),
    z_w: f64 => Variable::real_output("m", "Height of the wheel centre W = C + r n").dependencies(STATE_X),
    v_w: f64 => Variable::real_output("m/s", "Speed of the wheel centre along its path, sigma x_dot = r phi_dot, > 0 forward: the robot's speed (x_dot, the contact point's, runs ahead of it in hollows)").dependencies(ON_PATH),
    E: f64 => Variable::real_output("J", "Mechanical energy K + V, heights from z = 0").dependencies(ON_MOTION),
    P_motor: f64 => Variable::real_output("W", "Motor power T (phi_dot - theta_dot)").dependencies(ON_POWER),
    N: f64 => Variable::real_output("N", "Normal contact force (all wheels), <= 0 means lift-off").dependencies(ON_DYNAMICS),
    F_t: f64 => Variable::real_output("N", "Tangential contact force along the ground, > 0 pushing forward").dependencies(ON_DYNAMICS),
    fallen: bool => Variable::boolean_output("The body has reached the ground: |theta + alpha| >= pi/2 (sticky; under Model Exchange updated at events)").dependencies(ON_POSE),
    lifted: bool => Variable::boolean_output("The wheels lift off: N <= 0 (under Model Exchange updated at events)").dependencies(ON_DYNAMICS),
    slipping: bool => Variable::boolean_output("Friction cannot hold: |F_t| > mu N (under Model Exchange updated at events)").dependencies(ON_DYNAMICS),
    alpha_limit: f64 => Variable::real_calculated_parameter("rad", "Steepest slope with an equilibrium, asin(M l / ((M + n_w m) r))"),
    @robot,
    mu: f64 => Variable::real_parameter(0.8, "1", "Coulomb friction coefficient wheel-ground, for the slipping flag").with_min(Requirement::NonNegative.min()).tunable(),
    T_max: f64 => Variable::real_parameter(1000.0, "N.m", "Motor torque limit: T is saturated at +-T_max").with_min(Requirement::Positive.min()).tunable(),
    @terrain,
    x0: f64 => Variable::real_parameter(0.0, "m", "Initial x"),
    x_dot0: f64 => Variable::real_parameter(0.0, "m/s", "Initial x_dot"),
    theta0: f64 => Variable::real_parameter(0.0, "rad", "Initial pitch, |theta0 + alpha(x0)| < pi/2 (above the local ground)"),
    theta_dot0: f64 => Variable::real_parameter(0.0, "rad/s", "Initial pitch rate"),
    stop_on_fall: bool => Variable::boolean_parameter(true, "End the run at the instant the body reaches the ground (Co-Simulation: fmi2Discard; Model Exchange: terminateSimulation at the event)"),
    rtol: f64 => Variable::real_parameter(1e-8, "1", "Relative tolerance of the adaptive integrator of doStep (the experiment's tolerance, if tighter, wins); unused under Model Exchange").with_min(Tolerance::MIN_RTOL).with_max(1.0f64.next_down()),
    @preset,
    der_x: f64 => Variable::real_derivative("x", "m/s", "Time derivative of x: x_dot").dependencies(STATE_X_DOT),
    der_x_dot: f64 => Variable::real_derivative("x_dot", "m/s2", "Time derivative of x_dot: the contact point's horizontal acceleration").dependencies(ON_DYNAMICS),
    der_theta: f64 => Variable::real_derivative("theta", "rad/s", "Time derivative of theta: theta_dot").dependencies(STATE_THETA_DOT),
    der_theta_dot: f64 => Variable::real_derivative("theta_dot", "rad/s2", "Time derivative of theta_dot: the pitch acceleration").dependencies(ON_DYNAMICS),
    der_phi: f64 => Variable::real_derivative("phi", "rad/s", "Time derivative of phi: sigma x_dot / r").dependencies(ON_PATH),
    // Last, so that the value references before them stay as they were.
    terrain_item: i32 => crate::terrain::KIND_ITEM,
    preset_item: i32 => crate::robot::PRESET_ITEM,
    omega_rel: f64 => Variable::real_output("rad/s", "Wheel rate relative to the body phi_dot - theta_dot: what the motors turn (a drive's wheel speed)").dependencies(ON_RELATIVE),
}

/// The event indicators: the body above the ground, the wheels on it, friction holding.
const EVENT_INDICATORS: usize = 3;

const ROBOT: RobotKeys = RobotKeys::of(&TABLE);
const TERRAIN: TerrainKeys = TerrainKeys::of(&TABLE);

/// The plant: the nonlinear model integrated between communication points by
/// [`Stepper`], the same code an in-process run uses.
#[derive(Clone, Debug)]
pub struct Plant {
    stepper: Stepper<TerrainKind>,
    torque_limit: f64,
    mu: f64,
    stop_on_fall: bool,
    /// `alpha_limit`, a function of the parameters only.
    alpha_limit: f64,
    /// Under Model Exchange: the Boolean outputs, which change only at events.
    at_events: Option<Flags>,
}

/// The plant's Boolean outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Flags {
    fallen: bool,
    lifted: bool,
    slipping: bool,
}

impl Plant {
    fn torque(&self, values: &Values) -> f64 {
        values.T().clamp(-self.torque_limit, self.torque_limit)
    }

    /// d(saturated T)/dT: 1 inside the limits, 0 where the torque saturates.
    fn torque_slope(&self, values: &Values) -> f64 {
        if values.T().abs() <= self.torque_limit {
            1.0
        } else {
            0.0
        }
    }

    /// The flags at the current state: `fallen` from the stepper (sticky), the contact
    /// conditions under `torque`.
    fn flags_now(&self, torque: f64) -> Flags {
        let contact = self.stepper.contact_forces(torque);
        Flags {
            fallen: self.stepper.fallen(),
            lifted: contact.lifted(),
            slipping: contact.slipping(self.mu),
        }
    }
}

/// The integrator's relative tolerance: the parameter `rtol`, or the experiment's
/// tolerance where tighter. Each is checked against the range the integrator accepts,
/// and a message names the one at fault.
fn tolerance(parameter: f64, experiment: Option<f64>) -> Result<f64, String> {
    let accepted = |t: f64| (Tolerance::MIN_RTOL..1.0).contains(&t);
    if !accepted(parameter) {
        return Err(format!(
            "parameter `rtol` = {}: must be in [100 eps, 1) = [2.2e-14, 1)",
            Num(parameter)
        ));
    }
    match experiment {
        Some(t) if t < parameter && !accepted(t) => Err(format!(
            "the experiment's tolerance {t:e} (fmi2SetupExperiment) is below the smallest the integrator accepts, {:e}: set a larger one or none",
            Tolerance::MIN_RTOL
        )),
        Some(t) if t < parameter => Ok(t),
        _ => Ok(parameter),
    }
}

impl Model for Plant {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrPlant",
        description: "Two-wheeled robot (pendulum body on wheels, no slip) on flat, inclined or uneven terrain",
        documentation: "The corrected Lagrangian model of MODEL.md: generalised coordinates x (contact point) and theta (pitch), wheel angle phi from exact no-slip rolling on the curve z = f(x). Input T is the total motor torque on the wheels; m and I are per wheel.\n\n\
            doStep integrates the nonlinear equations with an adaptive Dormand-Prince 5(4) integrator (tolerance rtol) to the next communication point; T is held over the step. With stop_on_fall the step ends at the instant |theta + alpha| reaches pi/2 and returns fmi2Discard, with fmi2Terminated true and fmi2LastSuccessfulTime at that instant.\n\n\
            Non-positive masses or lengths and other values outside a variable's min/max are refused by fmi2SetReal; impossible combinations (a terrain hollow tighter than the wheel, |theta0 + alpha(x0)| >= pi/2) make fmi2ExitInitializationMode fail with a message naming the parameter and the limit. T_max and mu are tunable: set between steps, they apply from the next step.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 5.0,
            tolerance: 1e-8,
            step_size: 1e-3,
        },
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[
        robot::RULES,
        &[
            ParameterRule {
                parameters: &["T_max"],
                rule: "finite and > 0",
            },
            ParameterRule {
                parameters: &["mu"],
                rule: "finite and >= 0",
            },
            ParameterRule {
                parameters: &["rtol"],
                rule: "in [100 eps, 1) = [2.2e-14, 1) (the experiment's tolerance, if smaller, is used instead)",
            },
            ParameterRule {
                parameters: &["theta0", "x0", "terrain"],
                rule: "|theta0 + alpha(x0)| < pi/2: the body starts above the local ground",
            },
        ],
        terrain::RULES,
    ];

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    // P_motor, N, F_t, lifted and slipping (the contact forces need the accelerations)
    // are recomputed alone when T changes, and only when read.
    const SPLIT_FEEDTHROUGH: bool = true;

    fn initialize(v: &Values, experiment: &Experiment) -> Result<Self, String> {
        let params = ROBOT.read(v).map_err(|e| e.to_string())?;
        let robot = Robot::new(params, TERRAIN.read(v)?).map_err(|e| e.to_string())?;
        let (theta0, x0) = (v.theta0(), v.x0());
        // The body must start above the local ground: the ground at the contact point is
        // tilted by α(x0), so the bound is on θ0 + α, not on θ0 (on a 10° ramp θ0 = −95° is
        // a valid state, θ0 = 85° is not).
        let alpha0 = robot.geometry(x0).alpha();
        if !theta0.is_finite() || fall_margin(theta0, alpha0) >= 0.0 {
            return Err(format!(
                "parameter `theta0` = {} rad: |theta0 + alpha(x0)| must be below pi/2 \
                 (alpha(x0) = {} rad: the body starts on or below the ground)",
                Num(theta0),
                Num(alpha0)
            ));
        }
        let mu = v.mu();
        if mu.is_nan() || mu < 0.0 {
            return Err(format!("parameter `mu` = {} must be >= 0", Num(mu)));
        }
        let rtol = tolerance(v.rtol(), experiment.tolerance)?;
        let tol = Tolerance {
            rtol,
            atol: rtol * 1e-3,
        };
        let start = State {
            x: x0,
            x_dot: v.x_dot0(),
            theta: theta0,
            theta_dot: v.theta_dot0(),
            phi: 0.0,
        };
        let alpha_limit = slope_limit(robot.params());
        let stepper = Stepper::new(robot, tol, start).map_err(|e| e.to_string())?;
        let torque_limit = v.T_max();
        if !(torque_limit.is_finite() && torque_limit > 0.0) {
            return Err(format!(
                "parameter `T_max` = {} must be > 0",
                Num(torque_limit)
            ));
        }
        let mut plant = Plant {
            stepper,
            torque_limit,
            mu,
            stop_on_fall: v.stop_on_fall(),
            alpha_limit,
            at_events: None,
        };
        if experiment.interface == Interface::ModelExchange {
            plant.at_events = Some(plant.flags_now(plant.torque(v)));
        }
        Ok(plant)
    }

    fn update_outputs(&self, values: &mut Values) {
        let s = &self.stepper;
        let y = s.y();
        let wheel_centre = s.robot().wheel_centre_of(y[0], &s.kinematics().geometry);
        let outputs = [
            (vr::x, y[0]),
            (vr::x_dot, y[1]),
            (vr::theta, y[2]),
            (vr::theta_dot, y[3]),
            (vr::phi, y[4]),
            (vr::phi_dot, s.wheel_rate()),
            (vr::omega_rel, s.wheel_rate() - y[3]),
            (vr::alpha, s.alpha()),
            (vr::alpha_dot, s.alpha_dot()),
            (vr::z, s.kinematics().geometry.z),
            (vr::x_w, wheel_centre[0]),
            (vr::z_w, wheel_centre[1]),
            (vr::v_w, s.kinematics().geometry.sigma * y[1]),
            (vr::E, s.energy().total()),
            (vr::alpha_limit, self.alpha_limit),
        ];
        for (key, value) in outputs {
            values.set(key, value);
        }
        values.set(
            vr::fallen,
            self.at_events.map_or(s.fallen(), |flags| flags.fallen),
        );
    }

    /// The outputs that depend on T (`P_motor`, `N`, `F_t`, `lifted`, `slipping`, the
    /// state derivatives).
    fn update_feedthrough_outputs(&self, values: &mut Values) {
        let torque = self.torque(values);
        let contact = self.stepper.contact_forces(torque);
        values.set(vr::P_motor, self.stepper.motor_power(torque));
        values.set(vr::N, contact.normal);
        values.set(vr::F_t, contact.tangential);
        let flags = self.at_events.unwrap_or(Flags {
            fallen: false,
            lifted: contact.lifted(),
            slipping: contact.slipping(self.mu),
        });
        values.set(vr::lifted, flags.lifted);
        values.set(vr::slipping, flags.slipping);
        let mut d = [0.0; STATE_DIM];
        self.derivatives(values, &mut d);
        for (key, value) in DERIVATIVES.iter().zip(d) {
            values.set(*key, value);
        }
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepOutcome, String> {
        let torque = self.torque(values);
        match self.stepper.step(torque, t, h, self.stop_on_fall) {
            Ok(StepEnd::Complete) => Ok(StepOutcome::Complete),
            Ok(StepEnd::Fell { time }) => {
                let y = self.stepper.y();
                Ok(StepOutcome::Ended {
                    time,
                    reason: format!(
                        "the body reached the ground (theta = {:.4} rad, x = {:.4} m)",
                        y[2], y[0]
                    ),
                })
            }
            Err(e) => Err(format!("integration from t = {} s failed: {e}", Num(t))),
        }
    }

    fn save(&self, out: &mut ByteWriter) {
        for &v in self.stepper.y() {
            out.f64(v);
        }
        out.bool(self.stepper.fallen());
        let (h, ln_err) = self.stepper.solver().warm_start();
        out.f64(h);
        out.f64(ln_err);
        let flags = self.at_events.unwrap_or_default();
        out.bool(flags.fallen);
        out.bool(flags.lifted);
        out.bool(flags.slipping);
    }

    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        let bad = |_| "the saved plant state is truncated".to_owned();
        let mut y = [0.0; STATE_DIM];
        for v in &mut y {
            *v = input.f64().map_err(bad)?;
        }
        let fallen = input.bool().map_err(bad)?;
        let h = input.f64().map_err(bad)?;
        let ln_err = input.f64().map_err(bad)?;
        self.stepper.restore(y, fallen, (h, ln_err));
        let flags = Flags {
            fallen: input.bool().map_err(bad)?,
            lifted: input.bool().map_err(bad)?,
            slipping: input.bool().map_err(bad)?,
        };
        if let Some(held) = &mut self.at_events {
            *held = flags;
        }
        Ok(())
    }

    const MODEL_EXCHANGE: bool = true;
    const EVENT_INDICATORS: usize = EVENT_INDICATORS;
    const EVENT_INDICATOR_VARIABLES: &'static [(&'static str, &'static str)] = &[
        (
            "indicator_body_above_ground",
            "pi/2 - |theta + alpha| [rad]: positive while the body is above the ground",
        ),
        (
            "indicator_wheels_on_ground",
            "normal force N [N]: positive while the wheels press on the ground",
        ),
        (
            "indicator_friction_holds",
            "mu N - |F_t| [N]: positive while friction holds the wheels (no slip)",
        ),
    ];
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;

    fn continuous_states(&self, out: &mut [f64]) {
        out.copy_from_slice(self.stepper.y());
    }

    fn set_continuous_states(&mut self, states: &[f64]) {
        let mut y = [0.0; STATE_DIM];
        y.copy_from_slice(states);
        self.stepper.set_state(y);
    }

    fn derivatives(&self, values: &Values, out: &mut [f64]) {
        let s = &self.stepper;
        let d = s
            .robot()
            .derivative_with(s.kinematics(), s.y(), self.torque(values));
        out.copy_from_slice(&d);
    }

    /// [π/2 − |θ + α|, N, μN − |F_t|]: each positive while the body is up, the wheels
    /// touch and friction holds.
    fn event_indicators(&self, values: &Values, out: &mut [f64]) {
        let s = &self.stepper;
        let contact = s.contact_forces(self.torque(values));
        out[0] = -fall_margin(s.y()[2], s.alpha());
        out[1] = contact.normal;
        out[2] = self.mu * contact.normal - contact.tangential.abs();
    }

    fn event_update(&mut self, values: &Values, time: f64) -> EventUpdate {
        let contact = self.stepper.contact_forces(self.torque(values));
        let y = *self.stepper.y();
        // The fall is the same test as in doStep (within 1e-9 rad of the ground), sticky.
        let fallen = fall_margin(y[2], self.stepper.alpha()) >= -1e-9;
        let held = self.at_events.get_or_insert_with(Flags::default);
        held.fallen |= fallen;
        held.lifted = contact.lifted();
        held.slipping = contact.slipping(self.mu);
        EventUpdate {
            terminate: (held.fallen && self.stop_on_fall).then(|| {
                format!(
                    "the body reached the ground at t = {} s (theta = {:.4} rad, x = {:.4} m)",
                    Num(time),
                    y[2],
                    y[0]
                )
            }),
            states_changed: false,
        }
    }

    /// Exact, by dual numbers through the equations of motion (`Robot::observables`),
    /// at the current state and saturated torque.
    fn directional_derivative(
        &self,
        values: &Values,
        known: &[u32],
        seed: &[f64],
        unknown: &[u32],
        out: &mut [f64],
    ) {
        let mut dy = [0.0; STATE_DIM];
        let mut d_torque = 0.0;
        for (&k, &s) in known.iter().zip(seed) {
            match STATES.iter().position(|key| key.vr() == k) {
                Some(i) => dy[i] += s,
                None if k == vr::T.vr() => d_torque += s,
                None => {}
            }
        }
        let y = self.stepper.y();
        let seeded: [Dual; STATE_DIM] = std::array::from_fn(|i| Dual::new(y[i], dy[i]));
        let torque = Dual::new(self.torque(values), d_torque * self.torque_slope(values));
        let o = self.stepper.robot().observables(&seeded, torque);
        for (&u, d) in unknown.iter().zip(out.iter_mut()) {
            *d = if let Some(i) = STATES.iter().position(|key| key.vr() == u) {
                dy[i]
            } else if let Some(i) = DERIVATIVES.iter().position(|key| key.vr() == u) {
                o.derivative[i].d
            } else {
                match u {
                    u if u == vr::phi_dot.vr() => o.wheel_rate.d,
                    u if u == vr::omega_rel.vr() => o.wheel_rate.d - dy[3],
                    u if u == vr::alpha.vr() => o.alpha.d,
                    u if u == vr::alpha_dot.vr() => o.alpha_dot.d,
                    u if u == vr::z.vr() => o.z.d,
                    u if u == vr::x_w.vr() => o.wheel_centre[0].d,
                    u if u == vr::z_w.vr() => o.wheel_centre[1].d,
                    u if u == vr::v_w.vr() => o.wheel_speed.d,
                    u if u == vr::E.vr() => o.energy.d,
                    u if u == vr::P_motor.vr() => o.motor_power.d,
                    u if u == vr::N.vr() => o.normal.d,
                    u if u == vr::F_t.vr() => o.tangential.d,
                    _ => 0.0,
                }
            };
        }
    }
}

/// The continuous states, in the order of the state derivatives.
const STATES: [twr_fmi_core::Key<f64>; STATE_DIM] =
    [vr::x, vr::x_dot, vr::theta, vr::theta_dot, vr::phi];
/// The state derivatives.
const DERIVATIVES: [twr_fmi_core::Key<f64>; STATE_DIM] = [
    vr::der_x,
    vr::der_x_dot,
    vr::der_theta,
    vr::der_theta_dot,
    vr::der_phi,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked = twr_fmi_core::conformance::declared_bounds_agree::<Plant>().unwrap();
        assert!(checked > 0);
    }

    /// Every Enumeration parameter has an Integer twin that means the same (for libcosim
    /// and fmpy's SSP parameter sets, which cannot set an Enumeration).
    #[test]
    fn enumeration_twins_mean_the_same_items() {
        let compared = twr_fmi_core::conformance::enumeration_twins_agree::<Plant>().unwrap();
        assert_eq!(
            compared,
            crate::terrain::TERRAIN.items.len() + crate::robot::PRESET.items.len()
        );
    }
}
