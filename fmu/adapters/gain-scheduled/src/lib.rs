//! TwrGainScheduled: [`twr_control::GainScheduled`], LQR designs on a grid of contact
//! angles interpolated in the measured α (5.1), (6.2), as an FMI 2.0 Co-Simulation FMU.
//! α comes from the `alpha` input, or from the wheel angle φ and the known terrain (the
//! thesis' experiments, ch. 7.3 and 7.6).

use twr_control::{
    AlphaSource, ControlError, GainScheduled, GainScheduledParams, Measurement, ScheduledOutput,
    Weights,
};
use twr_fmi_core::{Key, ModelInfo, ParameterRule, Values, Variable};
use twr_fmi2::export_fmi2;
use twr_interface::controller::{
    CLOSED_LOOP_EXPERIMENT, ControllerFmu, ControllerModel, T_MAX, TORQUE_LIMIT_RULES,
};
use twr_interface::measured::{
    ALPHA, ALPHA_SOURCE, PHI, THETA, THETA_DOT, V_REF, WHEEL_ANGLE, X_DOT,
};
use twr_interface::real_time::REAL_TIME_RULES;
use twr_interface::robot::{self, RobotKeys};
use twr_interface::terrain::{self, TerrainKeys};
use twr_model::dual::Dual;
use twr_model::params::Requirement;

const FEED: &[&str] = &["x_dot", "theta", "theta_dot", "alpha", "phi", "v_ref"];
const D: GainScheduledParams = GainScheduledParams::DEFAULT;

twr_interface::variables! {
    x_dot: f64 => X_DOT,
    theta: f64 => THETA,
    theta_dot: f64 => THETA_DOT,
    alpha: f64 => ALPHA.describe("Measured contact angle (plant output alpha), used when alpha_source = input"),
    phi: f64 => PHI.describe("Wheel angle (plant output phi), used when alpha_source = wheel_angle"),
    v_ref: f64 => V_REF,
    T: f64 => Variable::real_output("N.m", "Motor torque T = T_e(alpha) - K(alpha) X, saturated at +-T_max").feedthrough(FEED),
    alpha_used: f64 => Variable::real_output("rad", "The scheduling angle used").feedthrough(FEED),
    K1: f64 => Variable::real_output("N.m/m", "Interpolated gain on the speed-error integral").feedthrough(FEED),
    K2: f64 => Variable::real_output("N.s", "Interpolated gain on x_dot - v_ref").feedthrough(FEED),
    K3: f64 => Variable::real_output("N.m/rad", "Interpolated gain on theta - theta_e").feedthrough(FEED),
    K4: f64 => Variable::real_output("N.m.s/rad", "Interpolated gain on theta_dot").feedthrough(FEED),
    theta_e: f64 => Variable::real_output("rad", "Interpolated equilibrium pitch").feedthrough(FEED),
    T_e: f64 => Variable::real_output("N.m", "Interpolated holding torque").feedthrough(FEED),
    speed_error_integral: f64 => Variable::real_output("m", "Integral of x_dot - v_ref (the controller's state)"),
    grid_points: f64 => Variable::real_calculated_parameter("1", "Number of grid slopes with a design"),
    grid_excluded: f64 => Variable::real_calculated_parameter("1", "Number of grid slopes excluded (no equilibrium); see the log"),
    alpha_min: f64 => Variable::real_parameter(D.alpha_min, "rad", "Smallest grid slope"),
    alpha_max: f64 => Variable::real_parameter(D.alpha_max, "rad", "Largest grid slope"),
    alpha_step: f64 => Variable::real_parameter(D.alpha_step, "rad", "Grid step"),
    Q1: f64 => Variable::real_parameter(D.weights.q[0], "1", "Q weight of the speed-error integral").with_min(Requirement::NonNegative.min()).tunable(),
    Q2: f64 => Variable::real_parameter(D.weights.q[1], "1", "Q weight of the speed error").with_min(Requirement::NonNegative.min()).tunable(),
    Q3: f64 => Variable::real_parameter(D.weights.q[2], "1", "Q weight of the pitch error").with_min(Requirement::NonNegative.min()).tunable(),
    Q4: f64 => Variable::real_parameter(D.weights.q[3], "1", "Q weight of the pitch rate").with_min(Requirement::NonNegative.min()).tunable(),
    R: f64 => Variable::real_parameter(D.weights.r, "1", "R weight of the torque").with_min(Requirement::Positive.min()).tunable(),
    alpha_source: i32 => Variable::enumeration_parameter(&ALPHA_SOURCE, 1, "Where the scheduling angle comes from"),
    @terrain,
    x0: f64 => Variable::real_parameter(0.0, "m", "Contact point at initialization (wheel_angle)"),
    T_max: f64 => T_MAX,
    @preset,
    @robot,
    // Last, so that the value references before them stay as they were.
    alpha_source_item: i32 => Variable::enumeration_twin("alpha_source", &ALPHA_SOURCE, "Source of the scheduling angle as an Integer"),
    terrain_item: i32 => twr_interface::terrain::KIND_ITEM,
    preset_item: i32 => twr_interface::robot::PRESET_ITEM,
    @real_time,
}

/// The FMU.
pub struct TwrGainScheduled;

impl ControllerFmu for TwrGainScheduled {
    type Controller = GainScheduled;
    const TABLE: &'static [Variable] = &TABLE;

    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrGainScheduled",
        description: "Gain-scheduled LQR over the wheel-terrain contact angle for the two-wheeled robot",
        documentation: "LQR designs (Riccati, Q = diag(Q1..Q4), R) on the grid alpha_min, alpha_min + alpha_step, ... <= alpha_max, each about its own equilibrium (theta_e(alpha), T_e(alpha)); K, theta_e and T_e are interpolated linearly in the scheduling angle and held at the grid ends. Grid slopes without an equilibrium are excluded (their number is the calculated parameter grid_excluded; the limit is asin(M l / ((M + n_w m) r))). The scheduling angle is the alpha input, or, with alpha_source = wheel_angle, the contact angle of the known terrain (terrain and its parameters) at the contact point tracked from the wheel angle phi (no-slip rolling: dx/dphi = r/sigma(x)).\n\nA grid without any feasible slope, or a Riccati failure, fails fmi2ExitInitializationMode with the reason.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[
        robot::RULES,
        TORQUE_LIMIT_RULES,
        REAL_TIME_RULES,
        &[
            ParameterRule {
                parameters: &["alpha_min", "alpha_max", "alpha_step"],
                rule: "finite, alpha_min <= alpha_max, 0 < alpha_step, at most 10000 grid points; at least one grid slope with an equilibrium (the others are excluded and listed in grid_excluded)",
            },
            ParameterRule {
                parameters: &["Q1", "Q2", "Q3", "Q4", "R"],
                rule: "Q finite and >= 0, R finite and > 0",
            },
            ParameterRule {
                parameters: &["alpha_source"],
                rule: "wheel_angle: the terrain parameters must describe a valid terrain (the rules below); with input they are not read",
            },
        ],
        terrain::RULES,
    ];

    fn build(v: &Values) -> Result<GainScheduled, ControlError> {
        let alpha_source = match v.alpha_source() {
            WHEEL_ANGLE => AlphaSource::WheelAngle {
                terrain: TERRAIN.read(v).map_err(ControlError::TerrainParameters)?,
                x0: v.x0(),
                phi0: v.phi(),
            },
            _ => AlphaSource::Input,
        };
        GainScheduled::new(&GainScheduledParams {
            robot: ROBOT.read(v)?,
            alpha_min: v.alpha_min(),
            alpha_max: v.alpha_max(),
            alpha_step: v.alpha_step(),
            weights: Weights {
                q: [v.Q1(), v.Q2(), v.Q3(), v.Q4()],
                r: v.R(),
            },
            t_max: v.T_max(),
            alpha_source,
        })
    }

    fn write_outputs(c: &GainScheduled, out: &ScheduledOutput, values: &mut Values) {
        values.set(vr::T, out.torque);
        values.set(vr::alpha_used, out.alpha);
        for (key, k) in [vr::K1, vr::K2, vr::K3, vr::K4].into_iter().zip(out.k) {
            values.set(key, k);
        }
        values.set(vr::theta_e, out.theta_e);
        values.set(vr::T_e, out.torque_e);
        values.set(vr::speed_error_integral, c.integral());
        let schedule = c.schedule();
        values.set(vr::grid_points, schedule.points().len() as f64);
        values.set(vr::grid_excluded, schedule.excluded().len() as f64);
    }

    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;

    /// Every scheduled output, from the law over dual numbers (odometry, interpolation,
    /// saturation included).
    fn output_derivatives(
        c: &GainScheduled,
        m: &Measurement<Dual>,
        out: &mut dyn FnMut(Key<f64>, f64),
    ) {
        let o = c.output_of(m);
        out(vr::T, o.torque.d);
        out(vr::alpha_used, o.alpha.d);
        for (key, k) in [vr::K1, vr::K2, vr::K3, vr::K4].into_iter().zip(o.k) {
            out(key, k.d);
        }
        out(vr::theta_e, o.theta_e.d);
        out(vr::T_e, o.torque_e.d);
    }
}

const ROBOT: RobotKeys = RobotKeys::of(&TABLE);
const TERRAIN: TerrainKeys = TerrainKeys::of(&TABLE);

export_fmi2!(ControllerModel<TwrGainScheduled>);
twr_fmi3::export_fmi3!(ControllerModel<TwrGainScheduled>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked =
            twr_fmi_core::conformance::declared_bounds_agree::<ControllerModel<TwrGainScheduled>>()
                .unwrap();
        assert!(checked > 0);
    }

    /// Every Enumeration parameter has an Integer twin that means the same (for libcosim
    /// and fmpy's SSP parameter sets, which cannot set an Enumeration).
    #[test]
    fn enumeration_twins_mean_the_same_items() {
        let compared = twr_fmi_core::conformance::enumeration_twins_agree::<
            ControllerModel<TwrGainScheduled>,
        >()
        .unwrap();
        assert_eq!(
            compared,
            ALPHA_SOURCE.items.len()
                + twr_interface::terrain::TERRAIN.items.len()
                + twr_interface::robot::PRESET.items.len()
        );
    }
}
