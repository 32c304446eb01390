//! TwrBaseline: the baseline LQR (3.1)-(3.3) with integral of the speed error, designed by
//! the continuous algebraic Riccati equation about the equilibrium on `design_slope`:
//! T = T_e − K X, X = [∫(ẋ − v_ref) dt, ẋ − v_ref, θ − θ_e, θ̇].

use twr_control::{DesignError, Weights, design, state_feedback};
use twr_controller_io::{
    CLOSED_LOOP_EXPERIMENT, DESIGN_SLOPE_RULE, InputVrs, controller_rules,
    declare_controller_variables, design_slope_error, measurement, positive, robot_params,
};
use twr_fmi2::bytes::{ByteReader, ByteWriter};
use twr_fmi2::{
    Experiment, Model, ModelInfo, ParameterRule, StepOutcome, Values, Variable, export_fmi2,
};

const FEED: &[&str] = &["x_dot", "theta", "theta_dot", "v_ref"];

declare_controller_variables! {
    x_dot => Variable::real_input(0.0, "m/s", "Measured horizontal speed (plant output x_dot)"),
    theta => Variable::real_input(0.0, "rad", "Measured pitch (plant output theta)"),
    theta_dot => Variable::real_input(0.0, "rad/s", "Measured pitch rate (plant output theta_dot)"),
    v_ref => Variable::real_input(0.0, "m/s", "Speed reference"),
    T => Variable::real_output("N.m", "Motor torque T = T_e - K X, saturated at +-T_max").feedthrough(FEED),
    speed_error_integral => Variable::real_output("m", "Integral of x_dot - v_ref since initialization (the controller's state)"),
    K1 => Variable::real_calculated_parameter("N.m/m", "LQR gain on the speed-error integral"),
    K2 => Variable::real_calculated_parameter("N.s", "LQR gain on x_dot - v_ref"),
    K3 => Variable::real_calculated_parameter("N.m/rad", "LQR gain on theta - theta_e"),
    K4 => Variable::real_calculated_parameter("N.m.s/rad", "LQR gain on theta_dot"),
    theta_e => Variable::real_calculated_parameter("rad", "Equilibrium pitch on the design slope"),
    T_e => Variable::real_calculated_parameter("N.m", "Holding torque on the design slope"),
    design_slope => Variable::real_parameter(0.0, "rad", "Slope the LQR is designed for (> 0 uphill)"),
    Q1 => Variable::real_parameter(1.0, "1", "Q weight of the speed-error integral"),
    Q2 => Variable::real_parameter(1.0, "1", "Q weight of the speed error"),
    Q3 => Variable::real_parameter(1.0, "1", "Q weight of the pitch error"),
    Q4 => Variable::real_parameter(1.0, "1", "Q weight of the pitch rate"),
    R => Variable::real_parameter(1.0, "1", "R weight of the torque"),
}

const INPUTS: InputVrs = InputVrs {
    x_dot: vr::x_dot,
    theta: vr::theta,
    theta_dot: vr::theta_dot,
    alpha: None,
    v_ref: vr::v_ref,
};

/// The baseline controller: its design and the integral of the speed error.
pub struct Baseline {
    design: twr_control::LqrDesign,
    t_max: f64,
    integral: f64,
}

impl Model for Baseline {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrBaseline",
        description: "Baseline LQR with integral of the speed error for the two-wheeled robot",
        documentation: "Full state feedback T = T_e - K X with X = [integral of (x_dot - v_ref), x_dot - v_ref, theta - theta_e, theta_dot], K from the continuous algebraic Riccati equation of the corrected linearization (MODEL.md section 6) about the equilibrium on design_slope, with Q = diag(Q1..Q4) and R. The integral is the controller's state, advanced by doStep with the inputs held.\n\nAn infeasible design (no equilibrium on the design slope, a Riccati failure, invalid weights) fails fmi2ExitInitializationMode with the reason.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [ParameterRule] = controller_rules![
        DESIGN_SLOPE_RULE,
        ParameterRule {
            parameters: &["Q1", "Q2", "Q3", "Q4", "R"],
            rule: "Q finite and >= 0, R finite and > 0; the Riccati equation must have a stabilizing solution",
        },
    ];

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn initialize(values: &Values, _: &Experiment) -> Result<Self, String> {
        let params = robot_params(values, &ROBOT)?;
        let weights = Weights {
            q: [vr::Q1, vr::Q2, vr::Q3, vr::Q4].map(|v| values.real(v)),
            r: values.real(vr::R),
        };
        let slope = values.real(vr::design_slope);
        let design = design(&params, slope, &weights).map_err(|e| match e {
            DesignError::NoEquilibrium(_) => design_slope_error(slope, e),
            DesignError::Weight(why) => why,
            DesignError::Care(_) => format!("parameters `Q1`..`Q4`, `R`: LQR design failed: {e}"),
        })?;
        Ok(Baseline {
            design,
            t_max: positive(values, vr::T_max, "T_max")?,
            integral: 0.0,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        let d = &self.design;
        let m = measurement(values, &INPUTS, d.alpha);
        let torque = state_feedback(&d.k, d.theta_e, d.torque_e, self.integral, &m, self.t_max);
        values.set_real(vr::T, torque);
        values.set_real(vr::speed_error_integral, self.integral);
        for (v, k) in [vr::K1, vr::K2, vr::K3, vr::K4].into_iter().zip(d.k) {
            values.set_real(v, k);
        }
        values.set_real(vr::theta_e, d.theta_e);
        values.set_real(vr::T_e, d.torque_e);
    }

    fn do_step(&mut self, values: &Values, _: f64, h: f64) -> Result<StepOutcome, String> {
        self.integral += (values.real(vr::x_dot) - values.real(vr::v_ref)) * h;
        Ok(StepOutcome::Complete)
    }

    fn save(&self, out: &mut ByteWriter) {
        out.f64(self.integral);
    }

    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        self.integral = input
            .f64()
            .map_err(|_| "truncated controller state".to_owned())?;
        Ok(())
    }
}

export_fmi2!(Baseline);
