//! TwrLfbc: [`twr_control::Lfbc`], the corrected control-Lyapunov-function controller
//! (MODEL.md §8), as an FMI 2.0 and 3.0 Co-Simulation FMU. The slope the law is built on
//! comes from the `alpha` input, or, as in the thesis' experiments, from the wheel angle
//! on the known terrain ([`twr_control::AlphaFromWheel`]).

use twr_control::{
    AlphaFromWheel, AlphaSource, ControlError, Lfbc, LfbcGains, LfbcOutput, LfbcParams, Measurement,
};
use twr_fmi_core::{Key, ModelInfo, ParameterRule, Values, Variable};
use twr_fmi2::export_fmi2;
use twr_interface::controller::{
    CLOSED_LOOP_EXPERIMENT, ControllerFmu, ControllerModel, DESIGN_SLOPE_RULES, T_MAX,
    TORQUE_LIMIT_RULES,
};
use twr_interface::measured::{
    ALPHA, ALPHA_SOURCE, PHI, THETA, THETA_DOT, V_REF, WHEEL_ANGLE, X_DOT,
};
use twr_interface::real_time::REAL_TIME_RULES;
use twr_interface::robot::{self, RobotKeys};
use twr_interface::terrain::{self, TerrainKeys};
use twr_model::dual::Dual;
use twr_model::params::Requirement;

const FEED: &[&str] = &["x_dot", "theta", "theta_dot", "alpha", "v_ref", "phi"];
const D: LfbcParams = LfbcParams::DEFAULT;

twr_interface::variables! {
    x_dot: f64 => X_DOT,
    theta: f64 => THETA,
    theta_dot: f64 => THETA_DOT,
    alpha: f64 => ALPHA.describe("Measured contact angle (plant output alpha); the law is built on the tangent plane"),
    v_ref: f64 => V_REF,
    T: f64 => Variable::real_output("N.m", "Motor torque from the exact inversion of the CLF law, saturated at +-T_max").feedthrough(FEED),
    V1: f64 => Variable::real_output("1", "Lyapunov function V1 = kd V0 + W^2/2 at the inputs (non-increasing in the domain)").feedthrough(FEED),
    z: f64 => Variable::real_output("1", "z = (kd + k1) b_n theta' + (xi' - xi'_ref): dV1/ds = -kz z^2").feedthrough(FEED),
    guarded: bool => Variable::boolean_output("k1 b_n^2 - 1 fell below `guard`: the fallback law is active").feedthrough(FEED),
    theta_e: f64 => Variable::real_calculated_parameter("rad", "Equilibrium pitch on the design slope"),
    T_e: f64 => Variable::real_calculated_parameter("N.m", "Holding torque on the design slope"),
    omega: f64 => Variable::real_calculated_parameter("1/s", "Time scale sqrt(A'(theta_e)) on the design slope"),
    H0: f64 => Variable::real_calculated_parameter("m", "Length scale H(theta_e) on the design slope"),
    region_theta_min: f64 => Variable::real_calculated_parameter("rad", "Guaranteed region on the design slope: lower pitch bound"),
    region_theta_max: f64 => Variable::real_calculated_parameter("rad", "Guaranteed region on the design slope: upper pitch bound"),
    region_level: f64 => Variable::real_calculated_parameter("1", "Guaranteed region: states with V1 below this level and pitch within the bounds"),
    k1: f64 => Variable::real_parameter(D.gains.k1, "1", "Gain k1 > 1 (law valid where k1 b_n^2 > 1)").with_min(1.0f64.next_up()).tunable(),
    kd: f64 => Variable::real_parameter(D.gains.kd, "1", "Gain kd > 0 (weight of V0)").with_min(Requirement::Positive.min()).tunable(),
    kz: f64 => Variable::real_parameter(D.gains.kz, "1", "Gain kz > 0 (default 1/(3^1.5 sqrt(k1 - 1)) for k1 = 1.5)").with_min(Requirement::Positive.min()).tunable(),
    guard: f64 => Variable::real_parameter(D.guard, "1", "Smallest k1 b_n^2 - 1 used in the law (fallback near the singular set)").with_min(Requirement::Positive.min()).tunable(),
    design_slope: f64 => Variable::real_parameter(D.design_slope, "rad", "Slope at which the design values and the region are reported"),
    T_max: f64 => T_MAX,
    @preset,
    @robot,
    // Last, so that the value references before them stay as they were.
    preset_item: i32 => twr_interface::robot::PRESET_ITEM,
    @real_time,
    phi: f64 => PHI.describe("Wheel angle (plant output phi, or an encoder's), used when alpha_source = wheel_angle"),
    alpha_used: f64 => Variable::real_output("rad", "The contact angle the law is built on").feedthrough(FEED),
    alpha_source: i32 => Variable::enumeration_parameter(&ALPHA_SOURCE, 1, "Where the law's contact angle comes from"),
    @terrain,
    x0: f64 => Variable::real_parameter(0.0, "m", "Contact point at initialization (wheel_angle)"),
    alpha_source_item: i32 => Variable::enumeration_twin("alpha_source", &ALPHA_SOURCE, "Source of the contact angle as an Integer"),
    terrain_item: i32 => twr_interface::terrain::KIND_ITEM,
}

/// The FMU.
pub struct TwrLfbc;

impl ControllerFmu for TwrLfbc {
    type Controller = AlphaFromWheel<Lfbc>;
    const TABLE: &'static [Variable] = &TABLE;

    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrLfbc",
        description: "Corrected control-Lyapunov-function controller (LFBC) for the two-wheeled robot",
        documentation: "The CLF construction of MODEL.md section 8 for the correct model: torque-free coordinate xi = w + G(theta), normalized pitch dynamics theta'' = a_n - b_n v_n, V1 = kd V0 + W^2/2 with dV1/ds = -kz z^2 while k1 b_n^2 > 1; the torque is obtained by inverting xi'' = v exactly. The law is built at the contact angle alpha (the tangent plane; alpha-dot terms left out): the alpha input, or, with alpha_source = wheel_angle, the contact angle of the known terrain (terrain and its parameters) at the contact point tracked from the wheel angle phi (no-slip rolling: dx/dphi = r/sigma(x)), as the thesis' experiments did. Near the singular set k1 b_n^2 = 1 the denominator is held at `guard` and the output `guarded` is true.\n\nThe guaranteed region on design_slope (pitch bounds and V1 level) is reported as calculated parameters. k1 <= 1 and non-positive gains are refused by fmi2SetReal (their min); guard >= k1 - 1 or a design slope without equilibrium fail fmi2ExitInitializationMode with the reason.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[
        robot::RULES,
        TORQUE_LIMIT_RULES,
        REAL_TIME_RULES,
        DESIGN_SLOPE_RULES,
        &[
            ParameterRule {
                parameters: &["k1", "kd", "kz", "guard"],
                rule: "k1 > 1, kd > 0, kz > 0, guard in (0, k1 - 1)",
            },
            ParameterRule {
                parameters: &["alpha_source"],
                rule: "wheel_angle: the terrain parameters must describe a valid terrain (the rules below); with input they are not read",
            },
        ],
        terrain::RULES,
    ];

    fn build(v: &Values) -> Result<AlphaFromWheel<Lfbc>, ControlError> {
        let robot = ROBOT.read(v)?;
        let lfbc = Lfbc::new(&LfbcParams {
            robot,
            gains: LfbcGains {
                k1: v.k1(),
                kd: v.kd(),
                kz: v.kz(),
            },
            guard: v.guard(),
            design_slope: v.design_slope(),
            t_max: v.T_max(),
        })?;
        let alpha_source = match v.alpha_source() {
            WHEEL_ANGLE => AlphaSource::WheelAngle {
                terrain: TERRAIN.read(v).map_err(ControlError::TerrainParameters)?,
                x0: v.x0(),
                phi0: v.phi(),
            },
            _ => AlphaSource::Input,
        };
        AlphaFromWheel::new(lfbc, &alpha_source, robot.r)
    }

    fn write_outputs(c: &AlphaFromWheel<Lfbc>, out: &LfbcOutput, values: &mut Values) {
        let m = MEASURED.read(values);
        values.set(vr::alpha_used, c.measurement_of(&m).alpha);
        let c = c.inner();
        values.set(vr::T, out.torque);
        values.set(vr::V1, out.terms.v1);
        values.set(vr::z, out.terms.z);
        values.set(vr::guarded, out.guarded);
        let (d, region) = (c.design(), c.region());
        for (key, x) in [
            (vr::theta_e, d.theta_e),
            (vr::T_e, d.torque_e),
            (vr::omega, d.omega),
            (vr::H0, d.h0),
            (vr::region_theta_min, region.theta_min),
            (vr::region_theta_max, region.theta_max),
            (vr::region_level, region.level),
        ] {
            values.set(key, x);
        }
    }

    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;

    /// T, V1 and z from the law over dual numbers (the construction moves with alpha;
    /// with the wheel angle, through the odometry).
    fn output_derivatives(
        c: &AlphaFromWheel<Lfbc>,
        m: &Measurement<Dual>,
        out: &mut dyn FnMut(Key<f64>, f64),
    ) {
        let m = c.measurement_of(m);
        out(vr::alpha_used, m.alpha.d);
        let o = c.inner().output_of(&m);
        out(vr::T, o.torque.d);
        out(vr::V1, o.terms.v1.d);
        out(vr::z, o.terms.z.d);
    }
}

const ROBOT: RobotKeys = RobotKeys::of(&TABLE);
const TERRAIN: TerrainKeys = TerrainKeys::of(&TABLE);
const MEASURED: twr_interface::measured::MeasurementKeys =
    twr_interface::measured::MeasurementKeys::of(&TABLE);

export_fmi2!(ControllerModel<TwrLfbc>);
twr_fmi3::export_fmi3!(ControllerModel<TwrLfbc>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked =
            twr_fmi_core::conformance::declared_bounds_agree::<ControllerModel<TwrLfbc>>().unwrap();
        assert!(checked > 0);
    }

    /// Every Enumeration parameter has an Integer twin that means the same (for libcosim
    /// and fmpy's SSP parameter sets, which cannot set an Enumeration).
    #[test]
    fn enumeration_twins_mean_the_same_items() {
        let compared =
            twr_fmi_core::conformance::enumeration_twins_agree::<ControllerModel<TwrLfbc>>()
                .unwrap();
        assert_eq!(
            compared,
            ALPHA_SOURCE.items.len()
                + twr_interface::terrain::TERRAIN.items.len()
                + twr_interface::robot::PRESET.items.len()
        );
    }
}
