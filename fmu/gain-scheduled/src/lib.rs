//! TwrGainScheduled: LQR designs on a grid of contact angles, each about its own
//! equilibrium, with K, θ_e and T_e interpolated linearly in the measured α (5.1), (6.2).
//! α comes from the `alpha` input, or from the wheel angle φ and the known terrain
//! (the thesis' experiments, ch. 7.3 and 7.6).

use twr_control::{DesignError, GainSchedule, Measurement, Weights, WheelOdometry, state_feedback};
use twr_controller_io::{
    CLOSED_LOOP_EXPERIMENT, InputVrs, controller_rules, declare_controller_variables, measurement,
    positive, robot_params,
};
use twr_fmi2::bytes::{ByteReader, ByteWriter};
use twr_fmi2::{
    Enumeration, Experiment, Model, ModelInfo, ParameterRule, StepOutcome, Values, Variable,
    export_fmi2,
};
use twr_model::TerrainKind;
use twr_model::terrain::TerrainSpec;

/// Where the scheduling angle comes from.
pub static ALPHA_SOURCE: Enumeration = Enumeration {
    name: "AlphaSource",
    items: &[
        ("input", "The alpha input (e.g. the plant output alpha)"),
        (
            "wheel_angle",
            "The phi input and the terrain parameters: x from dx/dphi = r/sigma(x), alpha = atan f'(x)",
        ),
    ],
};

/// The terrain kinds for `wheel_angle` (as the plant's).
pub static TERRAIN: Enumeration = Enumeration {
    name: "TerrainKind",
    items: &[
        ("flat", "Horizontal ground"),
        ("incline", "Plane of slope `slope`"),
        ("bump", "Corrected (6.1) bump"),
        ("wavy", "Periodic footpath"),
        ("table", "Smoothed table of points"),
    ],
};

const FEED: &[&str] = &["x_dot", "theta", "theta_dot", "alpha", "phi", "v_ref"];
const DEG: f64 = std::f64::consts::PI / 180.0;

declare_controller_variables! {
    x_dot => Variable::real_input(0.0, "m/s", "Measured horizontal speed (plant output x_dot)"),
    theta => Variable::real_input(0.0, "rad", "Measured pitch (plant output theta)"),
    theta_dot => Variable::real_input(0.0, "rad/s", "Measured pitch rate (plant output theta_dot)"),
    alpha => Variable::real_input(0.0, "rad", "Measured contact angle (plant output alpha), used when alpha_source = input"),
    phi => Variable::real_input(0.0, "rad", "Wheel angle (plant output phi), used when alpha_source = wheel_angle"),
    v_ref => Variable::real_input(0.0, "m/s", "Speed reference"),
    T => Variable::real_output("N.m", "Motor torque T = T_e(alpha) - K(alpha) X, saturated at +-T_max").feedthrough(FEED),
    alpha_used => Variable::real_output("rad", "The scheduling angle used").feedthrough(FEED),
    K1 => Variable::real_output("N.m/m", "Interpolated gain on the speed-error integral").feedthrough(FEED),
    K2 => Variable::real_output("N.s", "Interpolated gain on x_dot - v_ref").feedthrough(FEED),
    K3 => Variable::real_output("N.m/rad", "Interpolated gain on theta - theta_e").feedthrough(FEED),
    K4 => Variable::real_output("N.m.s/rad", "Interpolated gain on theta_dot").feedthrough(FEED),
    theta_e => Variable::real_output("rad", "Interpolated equilibrium pitch").feedthrough(FEED),
    T_e => Variable::real_output("N.m", "Interpolated holding torque").feedthrough(FEED),
    speed_error_integral => Variable::real_output("m", "Integral of x_dot - v_ref (the controller's state)"),
    grid_points => Variable::real_calculated_parameter("1", "Number of grid slopes with a design"),
    grid_excluded => Variable::real_calculated_parameter("1", "Number of grid slopes excluded (no equilibrium); see the log"),
    alpha_min => Variable::real_parameter(-30.0 * DEG, "rad", "Smallest grid slope"),
    alpha_max => Variable::real_parameter(30.0 * DEG, "rad", "Largest grid slope"),
    alpha_step => Variable::real_parameter(5.0 * DEG, "rad", "Grid step"),
    Q1 => Variable::real_parameter(1.0, "1", "Q weight of the speed-error integral"),
    Q2 => Variable::real_parameter(1.0, "1", "Q weight of the speed error"),
    Q3 => Variable::real_parameter(1.0, "1", "Q weight of the pitch error"),
    Q4 => Variable::real_parameter(1.0, "1", "Q weight of the pitch rate"),
    R => Variable::real_parameter(1.0, "1", "R weight of the torque"),
    alpha_source => Variable::enumeration_parameter(&ALPHA_SOURCE, 1, "Where the scheduling angle comes from"),
    terrain => Variable::enumeration_parameter(&TERRAIN, 1, "Known terrain for alpha_source = wheel_angle"),
    slope => Variable::real_parameter(0.0, "rad", "Incline slope"),
    bump_height => Variable::real_parameter(0.184, "m", "Bump crest height"),
    bump_center => Variable::real_parameter(2.0, "m", "Bump centre"),
    bump_half_width => Variable::real_parameter(1.0, "m", "Bump half-width"),
    wave_height => Variable::real_parameter(0.05, "m", "Wavy crest-to-trough height"),
    wavelength => Variable::real_parameter(2.0, "m", "Wavy wavelength"),
    table_points => Variable::string_parameter("0 0; 1 0; 1.5 0.05; 2.5 0.05; 3 0", "Table points 'x z; ...' [m]"),
    table_smoothing => Variable::real_parameter(0.1, "m", "Table smoothing width"),
    x0 => Variable::real_parameter(0.0, "m", "Contact point at initialization (wheel_angle)"),
}

const INPUTS: InputVrs = InputVrs {
    x_dot: vr::x_dot,
    theta: vr::theta,
    theta_dot: vr::theta_dot,
    alpha: Some(vr::alpha),
    v_ref: vr::v_ref,
};

/// The gain-scheduled controller: its designs, the speed-error integral and, with
/// `wheel_angle`, the odometry.
pub struct Scheduled {
    schedule: GainSchedule,
    odometry: Option<WheelOdometry<TerrainKind>>,
    t_max: f64,
    integral: f64,
}

impl Scheduled {
    fn measurement(&self, values: &Values) -> Measurement {
        let mut m = measurement(values, &INPUTS, 0.0);
        if let Some(odometry) = &self.odometry {
            m.alpha = odometry.alpha_at(values.real(vr::phi));
        }
        m
    }
}

impl Model for Scheduled {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrGainScheduled",
        description: "Gain-scheduled LQR over the wheel-terrain contact angle for the two-wheeled robot",
        documentation: "LQR designs (Riccati, Q = diag(Q1..Q4), R) on the grid alpha_min, alpha_min + alpha_step, ... <= alpha_max, each about its own equilibrium (theta_e(alpha), T_e(alpha)); K, theta_e and T_e are interpolated linearly in the scheduling angle and held at the grid ends. Grid slopes without an equilibrium are excluded (their number is the calculated parameter grid_excluded; the limit is asin(M l / ((M + n_w m) r))). The scheduling angle is the alpha input, or, with alpha_source = wheel_angle, the contact angle of the known terrain at the contact point tracked from the wheel angle phi (no-slip rolling: dx/dphi = r/sigma(x)).\n\nA grid without any feasible slope, or a Riccati failure, fails fmi2ExitInitializationMode with the reason.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [ParameterRule] = controller_rules![
        ParameterRule {
            parameters: &["alpha_min", "alpha_max", "alpha_step"],
            rule: "finite, alpha_min <= alpha_max, 0 < alpha_step, at most 10000 grid points; at least one grid slope with an equilibrium (the others are excluded and listed in grid_excluded)",
        },
        ParameterRule {
            parameters: &["Q1", "Q2", "Q3", "Q4", "R"],
            rule: "Q finite and >= 0, R finite and > 0",
        },
        ParameterRule {
            parameters: &[
                "terrain",
                "slope",
                "bump_height",
                "bump_center",
                "bump_half_width",
                "wave_height",
                "wavelength",
                "table_points",
                "table_smoothing",
                "x0",
            ],
            rule: "with alpha_source = wheel_angle: a valid terrain, as for TwrPlant",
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
        let schedule = GainSchedule::new(
            &params,
            values.real(vr::alpha_min),
            values.real(vr::alpha_max),
            values.real(vr::alpha_step),
            &weights,
        )
        .map_err(|e| match e {
            DesignError::Weight(why) => why,
            e => format!(
                "parameters `alpha_min`, `alpha_max`, `alpha_step`: no feasible design on the grid: {e}"
            ),
        })?;
        let odometry = match ALPHA_SOURCE.item(values.integer(vr::alpha_source)) {
            Some("wheel_angle") => {
                let terrain = TerrainSpec {
                    kind: TERRAIN.item(values.integer(vr::terrain)).unwrap_or("?"),
                    slope: values.real(vr::slope),
                    bump_height: values.real(vr::bump_height),
                    bump_center: values.real(vr::bump_center),
                    bump_half_width: values.real(vr::bump_half_width),
                    wave_height: values.real(vr::wave_height),
                    wavelength: values.real(vr::wavelength),
                    table_points: values.string(vr::table_points),
                    table_smoothing: values.real(vr::table_smoothing),
                }
                .build()?;
                twr_model::terrain::validate_terrain(&terrain, params.r)
                    .map_err(|e| e.to_string())?;
                Some(WheelOdometry::new(
                    terrain,
                    params.r,
                    values.real(vr::x0),
                    values.real(vr::phi),
                ))
            }
            _ => None,
        };
        Ok(Scheduled {
            schedule,
            odometry,
            t_max: positive(values, vr::T_max, "T_max")?,
            integral: 0.0,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        let m = self.measurement(values);
        let (k, theta_e, torque_e) = self.schedule.at(m.alpha);
        let torque = state_feedback(&k, theta_e, torque_e, self.integral, &m, self.t_max);
        values.set_real(vr::T, torque);
        values.set_real(vr::alpha_used, m.alpha);
        for (v, x) in [vr::K1, vr::K2, vr::K3, vr::K4].into_iter().zip(k) {
            values.set_real(v, x);
        }
        values.set_real(vr::theta_e, theta_e);
        values.set_real(vr::T_e, torque_e);
        values.set_real(vr::speed_error_integral, self.integral);
        values.set_real(vr::grid_points, self.schedule.points().len() as f64);
        values.set_real(vr::grid_excluded, self.schedule.excluded().len() as f64);
    }

    fn do_step(&mut self, values: &Values, _: f64, h: f64) -> Result<StepOutcome, String> {
        self.integral += (values.real(vr::x_dot) - values.real(vr::v_ref)) * h;
        if let Some(odometry) = &mut self.odometry {
            odometry.update(values.real(vr::phi));
        }
        Ok(StepOutcome::Complete)
    }

    fn save(&self, out: &mut ByteWriter) {
        out.f64(self.integral);
        let (x, phi) = self.odometry.as_ref().map_or((0.0, 0.0), |o| o.estimate());
        out.f64(x);
        out.f64(phi);
    }

    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        let bad = |_| "truncated controller state".to_owned();
        self.integral = input.f64().map_err(bad)?;
        let estimate = (input.f64().map_err(bad)?, input.f64().map_err(bad)?);
        if let Some(odometry) = &mut self.odometry {
            odometry.set_estimate(estimate);
        }
        Ok(())
    }
}

export_fmi2!(Scheduled);
