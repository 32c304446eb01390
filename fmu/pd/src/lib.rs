//! TwrPd: PD control of the pitch about the equilibrium on `design_slope`, as the thesis
//! uses to validate the model (Fig. 2-10): T = T_e + kp (θ − θ_e) + kd θ̇. Speed and
//! position are not controlled.

use twr_control::pd;
use twr_controller_io::{
    DESIGN_SLOPE_RULE, InputVrs, controller_rules, declare_controller_variables,
    design_slope_error, measurement, positive, robot_params,
};
use twr_fmi2::bytes::{ByteReader, ByteWriter};
use twr_fmi2::{
    DefaultExperiment, Experiment, Model, ModelInfo, ParameterRule, StepOutcome, Values, Variable,
    export_fmi2,
};
use twr_model::equilibrium;

const FEED: &[&str] = &["theta", "theta_dot"];

declare_controller_variables! {
    x_dot => Variable::real_input(0.0, "m/s", "Measured horizontal speed (not used by the PD; for uniform wiring)"),
    theta => Variable::real_input(0.0, "rad", "Measured pitch (plant output theta)"),
    theta_dot => Variable::real_input(0.0, "rad/s", "Measured pitch rate (plant output theta_dot)"),
    v_ref => Variable::real_input(0.0, "m/s", "Speed reference (not used by the PD; for uniform wiring)"),
    T => Variable::real_output("N.m", "Motor torque T = T_e + kp (theta - theta_e) + kd theta_dot, saturated at +-T_max").feedthrough(FEED),
    theta_e => Variable::real_calculated_parameter("rad", "Equilibrium pitch on the design slope"),
    T_e => Variable::real_calculated_parameter("N.m", "Holding torque on the design slope"),
    kp => Variable::real_parameter(30.0, "N.m/rad", "Proportional gain on the pitch error (must exceed the gravity stiffness to balance)"),
    kd => Variable::real_parameter(5.0, "N.m.s/rad", "Derivative gain on the pitch rate"),
    design_slope => Variable::real_parameter(0.0, "rad", "Slope whose equilibrium is held (> 0 uphill)"),
}

const INPUTS: InputVrs = InputVrs {
    x_dot: vr::x_dot,
    theta: vr::theta,
    theta_dot: vr::theta_dot,
    alpha: None,
    v_ref: vr::v_ref,
};

/// The PD controller (stateless).
pub struct Pd {
    kp: f64,
    kd: f64,
    theta_e: f64,
    torque_e: f64,
    t_max: f64,
}

impl Model for Pd {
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

    const PARAMETER_RULES: &'static [ParameterRule] = controller_rules![DESIGN_SLOPE_RULE,];

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn initialize(values: &Values, _: &Experiment) -> Result<Self, String> {
        let params = robot_params(values, &ROBOT)?;
        let slope = values.real(vr::design_slope);
        let eq = equilibrium(&params, slope).map_err(|e| design_slope_error(slope, e))?;
        Ok(Pd {
            kp: values.real(vr::kp),
            kd: values.real(vr::kd),
            theta_e: eq.theta_e,
            torque_e: eq.torque_e,
            t_max: positive(values, vr::T_max, "T_max")?,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        let m = measurement(values, &INPUTS, 0.0);
        let torque = pd(
            self.kp,
            self.kd,
            self.theta_e,
            self.torque_e,
            &m,
            self.t_max,
        );
        values.set_real(vr::T, torque);
        values.set_real(vr::theta_e, self.theta_e);
        values.set_real(vr::T_e, self.torque_e);
    }

    fn do_step(&mut self, _: &Values, _: f64, _: f64) -> Result<StepOutcome, String> {
        Ok(StepOutcome::Complete)
    }

    fn save(&self, _: &mut ByteWriter) {}

    fn restore(&mut self, _: &mut ByteReader) -> Result<(), String> {
        Ok(())
    }
}

export_fmi2!(Pd);
