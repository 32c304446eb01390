//! TwrLfbc: the corrected control-Lyapunov-function controller (MODEL.md §8), evaluated at
//! the measured contact angle, with exact torque inversion and dV1/dt = −k_z ω z² in its
//! domain k1 b_n² > 1.

use twr_control::{Lfbc, LfbcGains};
use twr_controller_io::{
    CLOSED_LOOP_EXPERIMENT, DESIGN_SLOPE_RULE, InputVrs, controller_rules,
    declare_controller_variables, design_slope_error, measurement, positive, robot_params,
};
use twr_fmi2::bytes::{ByteReader, ByteWriter};
use twr_fmi2::{
    Experiment, Model, ModelInfo, ParameterRule, StepOutcome, Values, Variable, export_fmi2,
};

const FEED: &[&str] = &["x_dot", "theta", "theta_dot", "alpha", "v_ref"];

declare_controller_variables! {
    x_dot => Variable::real_input(0.0, "m/s", "Measured horizontal speed (plant output x_dot)"),
    theta => Variable::real_input(0.0, "rad", "Measured pitch (plant output theta)"),
    theta_dot => Variable::real_input(0.0, "rad/s", "Measured pitch rate (plant output theta_dot)"),
    alpha => Variable::real_input(0.0, "rad", "Measured contact angle (plant output alpha); the law is built on the tangent plane"),
    v_ref => Variable::real_input(0.0, "m/s", "Speed reference"),
    T => Variable::real_output("N.m", "Motor torque from the exact inversion of the CLF law, saturated at +-T_max").feedthrough(FEED),
    V1 => Variable::real_output("1", "Lyapunov function V1 = kd V0 + W^2/2 at the inputs (non-increasing in the domain)").feedthrough(FEED),
    z => Variable::real_output("1", "z = (kd + k1) b_n theta' + (xi' - xi'_ref): dV1/ds = -kz z^2").feedthrough(FEED),
    guarded => Variable::boolean_output("k1 b_n^2 - 1 fell below `guard`: the fallback law is active").feedthrough(FEED),
    theta_e => Variable::real_calculated_parameter("rad", "Equilibrium pitch on the design slope"),
    T_e => Variable::real_calculated_parameter("N.m", "Holding torque on the design slope"),
    omega => Variable::real_calculated_parameter("rad/s", "Time scale sqrt(A'(theta_e)) on the design slope [1/s]"),
    H0 => Variable::real_calculated_parameter("m", "Length scale H(theta_e) on the design slope"),
    region_theta_min => Variable::real_calculated_parameter("rad", "Guaranteed region on the design slope: lower pitch bound"),
    region_theta_max => Variable::real_calculated_parameter("rad", "Guaranteed region on the design slope: upper pitch bound"),
    region_level => Variable::real_calculated_parameter("1", "Guaranteed region: states with V1 below this level and pitch within the bounds"),
    k1 => Variable::real_parameter(1.5, "1", "Gain k1 > 1 (law valid where k1 b_n^2 > 1)"),
    kd => Variable::real_parameter(4.0, "1", "Gain kd > 0 (weight of V0)"),
    kz => Variable::real_parameter(0.2721655269759087, "1", "Gain kz > 0 (default 1/(3^1.5 sqrt(k1 - 1)) for k1 = 1.5)"),
    guard => Variable::real_parameter(0.05, "1", "Smallest k1 b_n^2 - 1 used in the law (fallback near the singular set)"),
    design_slope => Variable::real_parameter(0.0, "rad", "Slope at which the design values and the region are reported"),
}

const INPUTS: InputVrs = InputVrs {
    x_dot: vr::x_dot,
    theta: vr::theta,
    theta_dot: vr::theta_dot,
    alpha: Some(vr::alpha),
    v_ref: vr::v_ref,
};

/// The LFBC (stateless) and its design values on the design slope.
pub struct LfbcFmu {
    lfbc: Lfbc,
    design: twr_control::LfbcDesign,
    region: twr_control::LfbcRegion,
}

impl Model for LfbcFmu {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrLfbc",
        description: "Corrected control-Lyapunov-function controller (LFBC) for the two-wheeled robot",
        documentation: "The CLF construction of MODEL.md section 8 for the correct model: torque-free coordinate xi = w + G(theta), normalized pitch dynamics theta'' = a_n - b_n v_n, V1 = kd V0 + W^2/2 with dV1/ds = -kz z^2 while k1 b_n^2 > 1; the torque is obtained by inverting xi'' = v exactly. The law is built at the measured contact angle alpha (the tangent plane; alpha-dot terms left out). Near the singular set k1 b_n^2 = 1 the denominator is held at `guard` and the output `guarded` is true.\n\nThe guaranteed region on design_slope (pitch bounds and V1 level) is reported as calculated parameters. k1 <= 1, non-positive gains or a design slope without equilibrium fail fmi2ExitInitializationMode with the reason.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [ParameterRule] = controller_rules![
        DESIGN_SLOPE_RULE,
        ParameterRule {
            parameters: &["k1", "kd", "kz", "guard"],
            rule: "k1 > 1, kd > 0, kz > 0, guard in (0, k1 - 1)",
        },
    ];

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn initialize(values: &Values, _: &Experiment) -> Result<Self, String> {
        let params = robot_params(values, &ROBOT)?;
        let gains = LfbcGains {
            k1: values.real(vr::k1),
            kd: values.real(vr::kd),
            kz: values.real(vr::kz),
        };
        let t_max = positive(values, vr::T_max, "T_max")?;
        let mut lfbc =
            Lfbc::new(params, gains, t_max, values.real(vr::guard)).map_err(|e| e.to_string())?;
        let slope = values.real(vr::design_slope);
        let at_slope = |e: twr_model::NoEquilibrium| design_slope_error(slope, e);
        lfbc.tabulate(slope).map_err(at_slope)?;
        let design = lfbc.design(slope).map_err(at_slope)?;
        let region = lfbc.region(slope).map_err(at_slope)?;
        Ok(LfbcFmu {
            lfbc,
            design,
            region,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        let m = measurement(values, &INPUTS, 0.0);
        // Beyond the slope limit there is no equilibrium to steer to: hold the design's.
        let out = match self.lfbc.torque(&m) {
            Ok(out) => out,
            Err(_) => self.lfbc.torque_with(&self.design, &m),
        };
        values.set_real(vr::T, out.torque);
        values.set_real(vr::V1, out.terms.v1);
        values.set_real(vr::z, out.terms.z);
        values.set_boolean(vr::guarded, out.guarded);
        let d = &self.design;
        for (v, x) in [
            (vr::theta_e, d.theta_e),
            (vr::T_e, d.torque_e),
            (vr::omega, d.omega),
            (vr::H0, d.h0),
            (vr::region_theta_min, self.region.theta_min),
            (vr::region_theta_max, self.region.theta_max),
            (vr::region_level, self.region.level),
        ] {
            values.set_real(v, x);
        }
    }

    fn do_step(&mut self, _: &Values, _: f64, _: f64) -> Result<StepOutcome, String> {
        Ok(StepOutcome::Complete)
    }

    fn save(&self, _: &mut ByteWriter) {}

    fn restore(&mut self, _: &mut ByteReader) -> Result<(), String> {
        Ok(())
    }
}

export_fmi2!(LfbcFmu);
