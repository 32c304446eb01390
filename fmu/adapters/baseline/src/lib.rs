//! TwrBaseline: [`twr_control::Baseline`], the baseline LQR (3.1)-(3.3) with integral of
//! the speed error, as an FMI 2.0 Co-Simulation FMU.

use twr_control::{Baseline, BaselineParams, ControlError, Measurement, Weights};
use twr_fmi_core::{Key, ModelInfo, ParameterRule, Values, Variable};
use twr_fmi2::export_fmi2;
use twr_interface::controller::{
    CLOSED_LOOP_EXPERIMENT, ControllerFmu, ControllerModel, DESIGN_SLOPE_RULES, T_MAX,
    TORQUE_LIMIT_RULES,
};
use twr_interface::measured::{THETA, THETA_DOT, V_REF, X_DOT};
use twr_interface::real_time::REAL_TIME_RULES;
use twr_interface::robot::{self, RobotKeys};
use twr_model::dual::Dual;
use twr_model::params::Requirement;

const FEED: &[&str] = &["x_dot", "theta", "theta_dot", "v_ref"];
const D: BaselineParams = BaselineParams::DEFAULT;

twr_interface::variables! {
    x_dot: f64 => X_DOT,
    theta: f64 => THETA,
    theta_dot: f64 => THETA_DOT,
    v_ref: f64 => V_REF,
    T: f64 => Variable::real_output("N.m", "Motor torque T = T_e - K X, saturated at +-T_max").feedthrough(FEED),
    speed_error_integral: f64 => Variable::real_output("m", "Integral of x_dot - v_ref since initialization (the controller's state)"),
    K1: f64 => Variable::real_calculated_parameter("N.m/m", "LQR gain on the speed-error integral"),
    K2: f64 => Variable::real_calculated_parameter("N.s", "LQR gain on x_dot - v_ref"),
    K3: f64 => Variable::real_calculated_parameter("N.m/rad", "LQR gain on theta - theta_e"),
    K4: f64 => Variable::real_calculated_parameter("N.m.s/rad", "LQR gain on theta_dot"),
    theta_e: f64 => Variable::real_calculated_parameter("rad", "Equilibrium pitch on the design slope"),
    T_e: f64 => Variable::real_calculated_parameter("N.m", "Holding torque on the design slope"),
    design_slope: f64 => Variable::real_parameter(D.design_slope, "rad", "Slope the LQR is designed for (> 0 uphill)").tunable(),
    Q1: f64 => Variable::real_parameter(D.weights.q[0], "1", "Q weight of the speed-error integral").with_min(Requirement::NonNegative.min()).tunable(),
    Q2: f64 => Variable::real_parameter(D.weights.q[1], "1", "Q weight of the speed error").with_min(Requirement::NonNegative.min()).tunable(),
    Q3: f64 => Variable::real_parameter(D.weights.q[2], "1", "Q weight of the pitch error").with_min(Requirement::NonNegative.min()).tunable(),
    Q4: f64 => Variable::real_parameter(D.weights.q[3], "1", "Q weight of the pitch rate").with_min(Requirement::NonNegative.min()).tunable(),
    R: f64 => Variable::real_parameter(D.weights.r, "1", "R weight of the torque").with_min(Requirement::Positive.min()).tunable(),
    T_max: f64 => T_MAX,
    @preset,
    @robot,
    // Last, so that the value references before them stay as they were.
    preset_item: i32 => twr_interface::robot::PRESET_ITEM,
    @real_time,
}

/// The FMU.
pub struct TwrBaseline;

impl ControllerFmu for TwrBaseline {
    type Controller = Baseline;
    const TABLE: &'static [Variable] = &TABLE;

    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrBaseline",
        description: "Baseline LQR with integral of the speed error for the two-wheeled robot",
        documentation: "Full state feedback T = T_e - K X with X = [integral of (x_dot - v_ref), x_dot - v_ref, theta - theta_e, theta_dot], K from the continuous algebraic Riccati equation of the corrected linearization (MODEL.md section 6) about the equilibrium on design_slope, with Q = diag(Q1..Q4) and R. The integral is the controller's state, advanced by doStep with the inputs held.\n\nNegative Q weights and R <= 0 are refused by fmi2SetReal (their min). An infeasible design (no equilibrium on the design slope, a Riccati failure) fails fmi2ExitInitializationMode with the reason.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[
        robot::RULES,
        TORQUE_LIMIT_RULES,
        REAL_TIME_RULES,
        DESIGN_SLOPE_RULES,
        &[ParameterRule {
            parameters: &["Q1", "Q2", "Q3", "Q4", "R"],
            rule: "Q finite and >= 0, R finite and > 0; the Riccati equation must have a stabilizing solution",
        }],
    ];

    fn build(v: &Values) -> Result<Baseline, ControlError> {
        Baseline::new(&BaselineParams {
            robot: ROBOT.read(v)?,
            design_slope: v.design_slope(),
            weights: Weights {
                q: [v.Q1(), v.Q2(), v.Q3(), v.Q4()],
                r: v.R(),
            },
            t_max: v.T_max(),
        })
    }

    fn write_outputs(c: &Baseline, torque: &f64, values: &mut Values) {
        let d = c.design();
        values.set(vr::T, *torque);
        values.set(vr::speed_error_integral, c.integral());
        for (key, k) in [vr::K1, vr::K2, vr::K3, vr::K4].into_iter().zip(d.k) {
            values.set(key, k);
        }
        values.set(vr::theta_e, d.theta_e);
        values.set(vr::T_e, d.torque_e);
    }

    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;

    /// T only: the gains, θ_e, T_e and the integral do not depend on the inputs.
    fn output_derivatives(c: &Baseline, m: &Measurement<Dual>, out: &mut dyn FnMut(Key<f64>, f64)) {
        out(vr::T, c.torque_of(m).d);
    }
}

const ROBOT: RobotKeys = RobotKeys::of(&TABLE);

export_fmi2!(ControllerModel<TwrBaseline>);
twr_fmi3::export_fmi3!(ControllerModel<TwrBaseline>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked =
            twr_fmi_core::conformance::declared_bounds_agree::<ControllerModel<TwrBaseline>>()
                .unwrap();
        assert!(checked > 0);
    }

    /// Every Enumeration parameter has an Integer twin that means the same (for libcosim
    /// and fmpy's SSP parameter sets, which cannot set an Enumeration).
    #[test]
    fn enumeration_twins_mean_the_same_items() {
        let compared =
            twr_fmi_core::conformance::enumeration_twins_agree::<ControllerModel<TwrBaseline>>()
                .unwrap();
        assert_eq!(compared, twr_interface::robot::PRESET.items.len());
    }
}
