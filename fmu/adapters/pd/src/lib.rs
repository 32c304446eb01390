//! TwrPd: [`twr_control::Pd`], PD control of the pitch about the equilibrium on
//! `design_slope` (the thesis' model validation, Fig. 2-10), as an FMI 2.0 Co-Simulation
//! FMU.

use twr_control::{ControlError, Measurement, Pd, PdParams};
use twr_fmi_core::{DefaultExperiment, Key, ModelInfo, ParameterRule, Values, Variable};
use twr_fmi2::export_fmi2;
use twr_interface::controller::{
    ControllerFmu, ControllerModel, DESIGN_SLOPE_RULES, T_MAX, TORQUE_LIMIT_RULES,
};
use twr_interface::measured::{THETA, THETA_DOT, V_REF, X_DOT};
use twr_interface::real_time::REAL_TIME_RULES;
use twr_interface::robot::{self, RobotKeys};
use twr_model::dual::Dual;

const FEED: &[&str] = &["theta", "theta_dot"];
const D: PdParams = PdParams::DEFAULT;

twr_interface::variables! {
    x_dot: f64 => X_DOT.describe("Measured horizontal speed (not used by the PD; for uniform wiring)"),
    theta: f64 => THETA,
    theta_dot: f64 => THETA_DOT,
    v_ref: f64 => V_REF.describe("Speed reference (not used by the PD; for uniform wiring)"),
    T: f64 => Variable::real_output("N.m", "Motor torque T = T_e + kp (theta - theta_e) + kd theta_dot, saturated at +-T_max").feedthrough(FEED),
    theta_e: f64 => Variable::real_calculated_parameter("rad", "Equilibrium pitch on the design slope"),
    T_e: f64 => Variable::real_calculated_parameter("N.m", "Holding torque on the design slope"),
    kp: f64 => Variable::real_parameter(D.kp, "N.m/rad", "Proportional gain on the pitch error (must exceed the gravity stiffness to balance)").tunable(),
    kd: f64 => Variable::real_parameter(D.kd, "N.m.s/rad", "Derivative gain on the pitch rate").tunable(),
    design_slope: f64 => Variable::real_parameter(D.design_slope, "rad", "Slope whose equilibrium is held (> 0 uphill)").tunable(),
    T_max: f64 => T_MAX,
    @preset,
    @robot,
    // Last, so that the value references before them stay as they were.
    preset_item: i32 => twr_interface::robot::PRESET_ITEM,
    @real_time,
}

/// The FMU.
pub struct TwrPd;

impl ControllerFmu for TwrPd {
    type Controller = Pd;
    const TABLE: &'static [Variable] = &TABLE;

    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrPd",
        description: "PD control of the pitch of the two-wheeled robot (model validation)",
        documentation: "T = T_e + kp (theta - theta_e) + kd theta_dot about the equilibrium (theta_e, T_e) on design_slope. It balances the body when kp exceeds the gravity stiffness of the linearization; the speed drifts (it is not controlled).\n\nA design slope without equilibrium fails fmi2ExitInitializationMode with the slope limit.",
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
        TORQUE_LIMIT_RULES,
        DESIGN_SLOPE_RULES,
        REAL_TIME_RULES,
    ];

    fn build(v: &Values) -> Result<Pd, ControlError> {
        Pd::new(&PdParams {
            robot: ROBOT.read(v)?,
            kp: v.kp(),
            kd: v.kd(),
            design_slope: v.design_slope(),
            t_max: v.T_max(),
        })
    }

    fn write_outputs(c: &Pd, torque: &f64, values: &mut Values) {
        values.set(vr::T, *torque);
        values.set(vr::theta_e, c.theta_e());
        values.set(vr::T_e, c.torque_e());
    }

    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;

    /// T only: θ_e and T_e are fixed by the design.
    fn output_derivatives(c: &Pd, m: &Measurement<Dual>, out: &mut dyn FnMut(Key<f64>, f64)) {
        out(vr::T, c.torque_of(m).d);
    }
}

const ROBOT: RobotKeys = RobotKeys::of(&TABLE);

export_fmi2!(ControllerModel<TwrPd>);
twr_fmi3::export_fmi3!(ControllerModel<TwrPd>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked =
            twr_fmi_core::conformance::declared_bounds_agree::<ControllerModel<TwrPd>>().unwrap();
        assert!(checked > 0);
    }

    /// Every Enumeration parameter has an Integer twin that means the same (for libcosim
    /// and fmpy's SSP parameter sets, which cannot set an Enumeration).
    #[test]
    fn enumeration_twins_mean_the_same_items() {
        let compared =
            twr_fmi_core::conformance::enumeration_twins_agree::<ControllerModel<TwrPd>>().unwrap();
        assert_eq!(compared, twr_interface::robot::PRESET.items.len());
    }
}
