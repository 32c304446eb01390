//! TwrPlant: the two-wheeled robot on flat, inclined or uneven terrain as an FMI 2.0
//! Co-Simulation FMU. The physics is `twr-model`; the FMI glue is `twr-fmi2`; this file only
//! declares the interface (MODEL.md §12) and maps doStep onto the model.

use std::f64::consts::FRAC_PI_2;
use twr_fmi2::bytes::{ByteReader, ByteWriter};
use twr_fmi2::{
    DefaultExperiment, Enumeration, Experiment, Model, ModelInfo, ParameterRule, StepOutcome,
    Values, Variable, declare_variables, export_fmi2,
};
use twr_model::dopri5::Tolerance;
use twr_model::stepper::{StepEnd, Stepper};
use twr_model::terrain::TerrainSpec;
use twr_model::{Params, Robot, STATE_DIM, State, TerrainKind, slope_limit};

/// The `terrain` parameter's enumeration.
pub static TERRAIN: Enumeration = Enumeration {
    name: "TerrainKind",
    items: &[
        ("flat", "Horizontal ground z = 0"),
        ("incline", "Plane of slope `slope` through the origin"),
        (
            "bump",
            "Corrected (6.1) bump: bump_height, bump_center, bump_half_width",
        ),
        (
            "wavy",
            "Footpath z = wave_height/2 (1 - cos(2 pi x / wavelength))",
        ),
        (
            "table",
            "Points `table_points` smoothed by a Gaussian of width table_smoothing",
        ),
    ],
};

const T_FEED: &[&str] = &["T"];

declare_variables! {
    T => Variable::real_input(0.0, "N.m", "Total motor torque on the wheels, > 0 drives forward; the body receives -T; saturated at +-T_max"),
    x => Variable::real_output("m", "Horizontal position of the wheel-terrain contact point"),
    x_dot => Variable::real_output("m/s", "Horizontal speed of the contact point"),
    theta => Variable::real_output("rad", "Body pitch from vertical, > 0 with the centre of mass ahead of the axle"),
    theta_dot => Variable::real_output("rad/s", "Pitch rate"),
    phi => Variable::real_output("rad", "Wheel angle relative to the world, > 0 rolling forward"),
    phi_dot => Variable::real_output("rad/s", "Wheel rate sigma x_dot / r (no slip on a curve)"),
    alpha => Variable::real_output("rad", "Contact angle atan f'(x), > 0 uphill toward +x"),
    alpha_dot => Variable::real_output("rad/s", "Rate of the contact angle"),
    z => Variable::real_output("m", "Terrain height f(x) at the contact point"),
    E => Variable::real_output("J", "Mechanical energy K + V, heights from z = 0"),
    P_motor => Variable::real_output("W", "Motor power T (phi_dot - theta_dot)").feedthrough(T_FEED),
    N => Variable::real_output("N", "Normal contact force (all wheels), <= 0 means lift-off").feedthrough(T_FEED),
    F_t => Variable::real_output("N", "Tangential contact force along the ground, > 0 pushing forward").feedthrough(T_FEED),
    fallen => Variable::boolean_output("The body has reached the ground: |theta + alpha| >= pi/2 (sticky)"),
    lifted => Variable::boolean_output("The wheels lift off: N <= 0").feedthrough(T_FEED),
    slipping => Variable::boolean_output("Friction cannot hold: |F_t| > mu N").feedthrough(T_FEED),
    alpha_limit => Variable::real_calculated_parameter("rad", "Steepest slope with an equilibrium, asin(M l / ((M + n_w m) r))"),
    M => Variable::real_parameter(43.0, "kg", "Body mass (Table 2-1)"),
    I_p => Variable::real_parameter(0.56, "kg.m2", "Body pitch inertia about its centre of mass"),
    l => Variable::real_parameter(0.024, "m", "Axle to body centre of mass"),
    m => Variable::real_parameter(2.77, "kg", "Mass of one wheel"),
    I => Variable::real_parameter(0.0891, "kg.m2", "Spin inertia of one wheel"),
    r => Variable::real_parameter(0.196, "m", "Wheel radius"),
    n_w => Variable::integer_parameter(2, "Number of wheels"),
    g => Variable::real_parameter(9.81, "m/s2", "Gravitational acceleration"),
    b => Variable::real_parameter(0.0, "N.m.s/rad", "Viscous friction between body and wheels (total); the Table 2-1 motors have 0.0584"),
    mu => Variable::real_parameter(0.8, "1", "Coulomb friction coefficient wheel-ground, for the slipping flag"),
    T_max => Variable::real_parameter(1000.0, "N.m", "Motor torque limit: T is saturated at +-T_max"),
    terrain => Variable::enumeration_parameter(&TERRAIN, 1, "Terrain kind"),
    slope => Variable::real_parameter(0.0, "rad", "Slope of the incline, > 0 uphill toward +x"),
    bump_height => Variable::real_parameter(0.184, "m", "Crest height of the bump"),
    bump_center => Variable::real_parameter(2.0, "m", "Centre of the bump"),
    bump_half_width => Variable::real_parameter(1.0, "m", "Half-width of the bump"),
    wave_height => Variable::real_parameter(0.05, "m", "Crest-to-trough height of the wavy footpath"),
    wavelength => Variable::real_parameter(2.0, "m", "Wavelength of the wavy footpath"),
    table_points => Variable::string_parameter("0 0; 1 0; 1.5 0.05; 2.5 0.05; 3 0", "Terrain points 'x z; x z; ...' [m], x increasing, flat outside"),
    table_smoothing => Variable::real_parameter(0.1, "m", "Gaussian smoothing width of the table terrain"),
    x0 => Variable::real_parameter(0.0, "m", "Initial x"),
    x_dot0 => Variable::real_parameter(0.0, "m/s", "Initial x_dot"),
    theta0 => Variable::real_parameter(0.0, "rad", "Initial pitch, |theta0 + alpha(x0)| < pi/2 (above the local ground)"),
    theta_dot0 => Variable::real_parameter(0.0, "rad/s", "Initial pitch rate"),
    stop_on_fall => Variable::boolean_parameter(true, "End the run (fmi2Discard) at the instant the body reaches the ground"),
    rtol => Variable::real_parameter(1e-8, "1", "Relative tolerance of the adaptive integrator (the experiment's tolerance, if tighter, wins)"),
}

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
}

fn finite_positive(values: &Values, vr: u32, name: &str) -> Result<f64, String> {
    let v = values.real(vr);
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("parameter `{name}` = {v} must be > 0"))
    }
}

fn terrain(values: &Values) -> Result<TerrainKind, String> {
    TerrainSpec {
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
    .build()
}

impl Plant {
    /// φ̇ = σ ẋ / r (no slip on the curve).
    fn phi_dot(&self) -> f64 {
        self.stepper.kinematics().geometry.sigma * self.stepper.y()[1]
            / self.stepper.robot().params().r
    }

    fn torque(&self, values: &Values) -> f64 {
        values
            .real(vr::T)
            .clamp(-self.torque_limit, self.torque_limit)
    }
}

impl Model for Plant {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrPlant",
        description: "Two-wheeled robot (pendulum body on wheels, no slip) on flat, inclined or uneven terrain",
        documentation: "The corrected Lagrangian model of MODEL.md: generalised coordinates x (contact point) and theta (pitch), wheel angle phi from exact no-slip rolling on the curve z = f(x). Input T is the total motor torque on the wheels; m and I are per wheel.\n\n\
            doStep integrates the nonlinear equations with an adaptive Dormand-Prince 5(4) integrator (tolerance rtol) to the next communication point; T is held over the step. With stop_on_fall the step ends at the instant |theta + alpha| reaches pi/2 and returns fmi2Discard, with fmi2Terminated true and fmi2LastSuccessfulTime at that instant.\n\n\
            Impossible parameters (non-positive masses or lengths, a terrain hollow tighter than the wheel, |theta0 + alpha(x0)| >= pi/2) make fmi2ExitInitializationMode fail with a message naming the parameter and the limit.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 5.0,
            tolerance: 1e-8,
            step_size: 1e-3,
        },
    };

    const PARAMETER_RULES: &'static [ParameterRule] = &[
        ParameterRule {
            parameters: &["M", "I_p", "l", "m", "I", "r", "g", "T_max"],
            rule: "finite and > 0",
        },
        ParameterRule {
            parameters: &["b", "mu"],
            rule: "finite and >= 0",
        },
        ParameterRule {
            parameters: &["n_w"],
            rule: ">= 1",
        },
        ParameterRule {
            parameters: &["rtol"],
            rule: "in [100 eps = 2.2e-14, 1) (the experiment's tolerance, if smaller, is used instead)",
        },
        ParameterRule {
            parameters: &["theta0", "x0", "terrain"],
            rule: "|theta0 + alpha(x0)| < pi/2: the body starts above the local ground",
        },
        ParameterRule {
            parameters: &["slope"],
            rule: "finite with |slope| < pi/2 (terrain incline)",
        },
        ParameterRule {
            parameters: &[
                "bump_height",
                "bump_center",
                "bump_half_width",
                "wave_height",
                "wavelength",
            ],
            rule: "finite; half-width and wavelength > 0",
        },
        ParameterRule {
            parameters: &["table_points", "table_smoothing"],
            rule: "at least 2 points `x z; x z; ...` with finite coordinates and strictly increasing x; smoothing > 0",
        },
        ParameterRule {
            parameters: &["terrain", "r"],
            rule: "every hollow of the terrain has a curvature radius > r (one contact point): the message gives the worst x and radius",
        },
    ];

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    // P_motor, N, F_t, lifted and slipping (the contact forces need the accelerations)
    // are recomputed alone when T changes, and only when read.
    const SPLIT_FEEDTHROUGH: bool = true;

    fn initialize(values: &Values, experiment: &Experiment) -> Result<Self, String> {
        let n_w = values.integer(vr::n_w);
        let params = Params {
            M: values.real(vr::M),
            I_p: values.real(vr::I_p),
            l: values.real(vr::l),
            m: values.real(vr::m),
            I: values.real(vr::I),
            r: values.real(vr::r),
            n_w: u32::try_from(n_w).map_err(|_| format!("parameter `n_w` = {n_w} must be >= 1"))?,
            g: values.real(vr::g),
            b: values.real(vr::b),
        };
        let robot = Robot::new(params, terrain(values)?).map_err(|e| e.to_string())?;
        let (theta0, x0) = (values.real(vr::theta0), values.real(vr::x0));
        // The body must start above the local ground: the ground at the contact point is
        // tilted by α(x0), so the bound is on θ0 + α, not on θ0 (on a 10° ramp θ0 = −95° is
        // a valid state, θ0 = 85° is not).
        let alpha0 = robot.geometry(x0).alpha();
        if !theta0.is_finite() || (theta0 + alpha0).abs() >= FRAC_PI_2 {
            return Err(format!(
                "parameter `theta0` = {theta0} rad: |theta0 + alpha(x0)| must be below pi/2 \
                 (alpha(x0) = {alpha0} rad: the body starts on or below the ground)"
            ));
        }
        let mu = values.real(vr::mu);
        if mu.is_nan() || mu < 0.0 {
            return Err(format!("parameter `mu` = {mu} must be >= 0"));
        }
        let rtol = values.real(vr::rtol);
        let rtol = experiment.tolerance.map_or(rtol, |t| t.min(rtol));
        let tol = Tolerance {
            rtol,
            atol: rtol * 1e-3,
        };
        let start = State {
            x: x0,
            x_dot: values.real(vr::x_dot0),
            theta: theta0,
            theta_dot: values.real(vr::theta_dot0),
            phi: 0.0,
        };
        let alpha_limit = slope_limit(robot.params());
        let stepper = Stepper::new(robot, tol, start).map_err(|e| {
            format!(
                "parameter `rtol` = {rtol}: {e} (must be in [{:e}, 1))",
                Tolerance::MIN_RTOL
            )
        })?;
        Ok(Plant {
            stepper,
            torque_limit: finite_positive(values, vr::T_max, "T_max")?,
            mu,
            stop_on_fall: values.boolean(vr::stop_on_fall),
            alpha_limit,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        let s = self.stepper.state();
        let robot = self.stepper.robot();
        let k = self.stepper.kinematics();
        let geometry = &k.geometry;
        let outputs = [
            (vr::x, s.x),
            (vr::x_dot, s.x_dot),
            (vr::theta, s.theta),
            (vr::theta_dot, s.theta_dot),
            (vr::phi, s.phi),
            (vr::phi_dot, self.phi_dot()),
            (vr::alpha, self.stepper.alpha()),
            (vr::alpha_dot, geometry.dalpha_dx * s.x_dot),
            (vr::z, geometry.z),
            (vr::E, robot.energy_with(k, &s).total()),
            (vr::alpha_limit, self.alpha_limit),
        ];
        for (vr, value) in outputs {
            values.set_real(vr, value);
        }
        values.set_boolean(vr::fallen, self.stepper.fallen());
    }

    /// The outputs that depend on T (`P_motor`, `N`, `F_t`, `lifted`, `slipping`).
    fn update_feedthrough_outputs(&self, values: &mut Values) {
        let s = self.stepper.state();
        let torque = self.torque(values);
        let contact =
            self.stepper
                .robot()
                .contact_forces_with(self.stepper.kinematics(), &s, torque);
        values.set_real(vr::P_motor, torque * (self.phi_dot() - s.theta_dot));
        values.set_real(vr::N, contact.normal);
        values.set_real(vr::F_t, contact.tangential);
        values.set_boolean(vr::lifted, contact.lifted());
        values.set_boolean(vr::slipping, contact.slipping(self.mu));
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
            Err(e) => Err(format!("integration from t = {t} s failed: {e}")),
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
        Ok(())
    }
}

export_fmi2!(Plant);

/// The artifacts `twr pack` puts in `TwrPlant.fmu`.
pub fn artifacts() -> twr_fmi2::FmuArtifacts {
    twr_fmi2::artifacts::<Plant>()
}
