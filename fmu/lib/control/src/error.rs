//! Why a controller cannot be built, naming the parameter at fault (the FMUs log these
//! messages as they are).

use std::fmt;

use twr_model::terrain::HollowTooTight;
use twr_model::{NoEquilibrium, Num, ParamError};

use crate::care::CareError;

/// A controller's parameters cannot give a working design.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// A robot parameter is outside its physical range.
    Robot(ParamError),
    /// A controller parameter is outside its range.
    Parameter {
        /// The parameter's name, e.g. `Q1`, `T_max`, `k1`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The gain-schedule grid bounds are not an interval.
    GridBounds {
        /// The smallest grid slope \[rad\].
        alpha_min: f64,
        /// The largest grid slope \[rad\].
        alpha_max: f64,
    },
    /// The slope parameter `parameter` (e.g. `design_slope`) has no equilibrium.
    NoEquilibrium {
        /// The parameter's name.
        parameter: &'static str,
        /// The slope and the limit.
        error: NoEquilibrium,
    },
    /// The Riccati equation of the LQR weights has no stabilizing solution.
    Riccati(CareError),
    /// The robot's linearization admits no LQR design (the message names the robot
    /// parameters and says why).
    Linearization(String),
    /// No slope of the gain-schedule grid has a design; the last failure.
    EmptyGrid(Box<ControlError>),
    /// The known terrain (of the wheel odometry) has a hollow tighter than the wheel.
    Terrain(HollowTooTight),
    /// The known terrain's parameters describe no terrain (the message names them).
    TerrainParameters(String),
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::Robot(e) => e.fmt(f),
            ControlError::Parameter {
                name,
                value,
                requirement,
            } => write!(
                f,
                "parameter `{name}` = {}: must be {requirement}",
                Num(*value)
            ),
            ControlError::GridBounds {
                alpha_min,
                alpha_max,
            } => write!(
                f,
                "parameters `alpha_min` = {}, `alpha_max` = {}: must be finite with alpha_min <= alpha_max",
                Num(*alpha_min),
                Num(*alpha_max)
            ),
            ControlError::NoEquilibrium { parameter, error } => {
                write!(
                    f,
                    "parameter `{parameter}` = {} rad: {error}",
                    Num(error.alpha)
                )
            }
            ControlError::Riccati(e) => write!(
                f,
                "parameters `Q1`..`Q4`, `R`: LQR design failed: Riccati equation: {e}"
            ),
            ControlError::Terrain(e) => e.fmt(f),
            ControlError::Linearization(why) | ControlError::TerrainParameters(why) => {
                f.write_str(why)
            }
            ControlError::EmptyGrid(last) => {
                let why = match last.as_ref() {
                    ControlError::NoEquilibrium { error, .. } => error.to_string(),
                    ControlError::Riccati(e) => format!("Riccati equation: {e}"),
                    other => other.to_string(),
                };
                write!(
                    f,
                    "parameters `alpha_min`, `alpha_max`, `alpha_step`: no feasible design on the grid: {why}"
                )
            }
        }
    }
}

impl std::error::Error for ControlError {}

impl From<ParamError> for ControlError {
    fn from(e: ParamError) -> Self {
        ControlError::Robot(e)
    }
}

/// `value` if it is finite and > 0, else the error naming `name`.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ControlError::Parameter {
            name,
            value,
            requirement: "finite and > 0",
        })
    }
}
