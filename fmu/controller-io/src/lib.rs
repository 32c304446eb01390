//! What the four controller FMUs share: the `preset` enumeration, and reading the robot
//! parameters and the measurement from the FMI value store by value reference.

use twr_control::Measurement;
use twr_fmi2::{DefaultExperiment, Enumeration, ParameterRule, Values};
use twr_model::{Params, Preset};

/// The `preset` parameter: `custom` uses the parameters M, I_p, l, m, I, r, n_w, g, b; a
/// named preset replaces them (MODEL.md §10).
pub static PRESET: Enumeration = Enumeration {
    name: "RobotPreset",
    items: &[
        (
            "custom",
            "The parameters M, I_p, l, m, I, r, n_w, g, b as set",
        ),
        (
            "table-2-1",
            "Table 2-1: M = 43 kg, I_p = 0.56 kg m2, l = 0.024 m (b = 0)",
        ),
        (
            "chapter-4",
            "Chapter 4 body: M = 45 kg, I_p = 1.3 kg m2, l = 0.19 m, Table 2-1 wheels (b = 0)",
        ),
    ],
};

/// Value references of the robot parameters of a controller FMU.
#[allow(non_snake_case, missing_docs)]
pub struct RobotVrs {
    pub preset: u32,
    pub M: u32,
    pub I_p: u32,
    pub l: u32,
    pub m: u32,
    pub I: u32,
    pub r: u32,
    pub n_w: u32,
    pub g: u32,
    pub b: u32,
}

/// The robot parameters: the preset's, or the individual ones for `custom`; validated.
pub fn robot_params(values: &Values, vr: &RobotVrs) -> Result<Params, String> {
    let params = match PRESET.item(values.integer(vr.preset)) {
        Some("table-2-1") => Preset::Table2_1.params(),
        Some("chapter-4") => Preset::Chapter4.params(),
        _ => {
            let n_w = values.integer(vr.n_w);
            Params {
                M: values.real(vr.M),
                I_p: values.real(vr.I_p),
                l: values.real(vr.l),
                m: values.real(vr.m),
                I: values.real(vr.I),
                r: values.real(vr.r),
                n_w: u32::try_from(n_w)
                    .map_err(|_| format!("parameter `n_w` = {n_w} must be >= 1"))?,
                g: values.real(vr.g),
                b: values.real(vr.b),
            }
        }
    };
    params.validate().map_err(|e| e.to_string())?;
    Ok(params)
}

/// Value references of the measurement inputs; `alpha` is `None` for a controller that
/// does not read it (α = 0 or its design slope).
#[allow(missing_docs)]
pub struct InputVrs {
    pub x_dot: u32,
    pub theta: u32,
    pub theta_dot: u32,
    pub alpha: Option<u32>,
    pub v_ref: u32,
}

/// The measurement from the inputs; `alpha_default` when there is no alpha input.
pub fn measurement(values: &Values, vr: &InputVrs, alpha_default: f64) -> Measurement {
    Measurement {
        x_dot: values.real(vr.x_dot),
        theta: values.real(vr.theta),
        theta_dot: values.real(vr.theta_dot),
        alpha: vr.alpha.map_or(alpha_default, |a| values.real(a)),
        v_ref: values.real(vr.v_ref),
    }
}

/// The parameter rules every controller enforces (the robot's only with preset `custom`).
pub const ROBOT_RULES: [ParameterRule; 4] = [
    ParameterRule {
        parameters: &["M", "I_p", "l", "m", "I", "r", "g"],
        rule: "finite and > 0 (checked with preset custom)",
    },
    ParameterRule {
        parameters: &["b"],
        rule: "finite and >= 0 (checked with preset custom)",
    },
    ParameterRule {
        parameters: &["n_w"],
        rule: ">= 1 (checked with preset custom)",
    },
    ParameterRule {
        parameters: &["T_max"],
        rule: "finite and > 0",
    },
];

/// The default experiment of the closed-loop controllers: 10 s at 1 ms steps.
pub const CLOSED_LOOP_EXPERIMENT: DefaultExperiment = DefaultExperiment {
    start_time: 0.0,
    stop_time: 10.0,
    tolerance: 1e-8,
    step_size: 1e-3,
};

/// A controller's parameter rules: [`ROBOT_RULES`] followed by its own.
#[macro_export]
macro_rules! controller_rules {
    ($($rule:expr),* $(,)?) => {
        &[
            $crate::ROBOT_RULES[0],
            $crate::ROBOT_RULES[1],
            $crate::ROBOT_RULES[2],
            $crate::ROBOT_RULES[3],
            $($rule),*
        ]
    };
}

/// The rule of a design slope: the robot must have an equilibrium there.
pub const DESIGN_SLOPE_RULE: ParameterRule = ParameterRule {
    parameters: &["design_slope"],
    rule: "an equilibrium exists: |sin(design_slope)| < M l/((M + n_w m) r) (6.227 deg for Table 2-1)",
};

/// An error of the design on `design_slope`, naming the parameter.
pub fn design_slope_error(slope: f64, why: impl std::fmt::Display) -> String {
    format!("parameter `design_slope` = {slope} rad: {why}")
}

/// A positive parameter (e.g. `T_max`), or an error naming it.
pub fn positive(values: &Values, vr: u32, name: &str) -> Result<f64, String> {
    let v = values.real(vr);
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("parameter `{name}` = {v}: must be finite and > 0"))
    }
}

/// Declares a controller FMU's variables (as [`twr_fmi2::declare_variables!`]) followed by
/// the ones every controller has — `T_max`, `preset` and the robot parameters M, I_p, l,
/// m, I, r, n_w, g, b (Table 2-1 defaults) — and the constant `ROBOT` of their value
/// references.
#[macro_export]
macro_rules! declare_controller_variables {
    ($($name:ident => $spec:expr),+ $(,)?) => {
        ::twr_fmi2::declare_variables! {
            $($name => $spec,)+
            T_max => ::twr_fmi2::Variable::real_parameter(10000.0, "N.m", "Torque limit (default not binding)"),
            preset => ::twr_fmi2::Variable::enumeration_parameter(&$crate::PRESET, 1, "Robot parameters: custom (the values below) or a named preset"),
            M => ::twr_fmi2::Variable::real_parameter(43.0, "kg", "Body mass"),
            I_p => ::twr_fmi2::Variable::real_parameter(0.56, "kg.m2", "Body pitch inertia about its centre of mass"),
            l => ::twr_fmi2::Variable::real_parameter(0.024, "m", "Axle to body centre of mass"),
            m => ::twr_fmi2::Variable::real_parameter(2.77, "kg", "Mass of one wheel"),
            I => ::twr_fmi2::Variable::real_parameter(0.0891, "kg.m2", "Spin inertia of one wheel"),
            r => ::twr_fmi2::Variable::real_parameter(0.196, "m", "Wheel radius"),
            n_w => ::twr_fmi2::Variable::integer_parameter(2, "Number of wheels"),
            g => ::twr_fmi2::Variable::real_parameter(9.81, "m/s2", "Gravitational acceleration"),
            b => ::twr_fmi2::Variable::real_parameter(0.0, "N.m.s/rad", "Viscous friction body-wheels (total)"),
        }

        /// Value references of the robot parameters.
        pub const ROBOT: $crate::RobotVrs = $crate::RobotVrs {
            preset: vr::preset,
            M: vr::M,
            I_p: vr::I_p,
            l: vr::l,
            m: vr::m,
            I: vr::I,
            r: vr::r,
            n_w: vr::n_w,
            g: vr::g,
            b: vr::b,
        };
    };
}
