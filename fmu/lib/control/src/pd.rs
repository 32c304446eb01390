//! PD control of the pitch about the equilibrium on a design slope, as the thesis uses to
//! validate the model (Fig. 2-10): T = T_e + kp (θ − θ_e) + kd θ̇. Speed and position are
//! not controlled.

use twr_model::{Params, equilibrium};

use crate::controller::{Controller, DEFAULT_TORQUE_LIMIT};
use crate::error::{ControlError, positive};
use crate::measurement::{Measurement, saturate_of};
use twr_model::dual::Scalar;

/// What a [`Pd`] is built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdParams {
    /// The robot (its equilibrium on the design slope is held).
    pub robot: Params,
    /// Proportional gain on θ − θ_e [N m/rad] (default 30: above the Table 2-1 gravity
    /// stiffness).
    pub kp: f64,
    /// Derivative gain on θ̇ [N m s/rad] (default 5).
    pub kd: f64,
    /// The slope whose equilibrium is held \[rad\] (default 0).
    pub design_slope: f64,
    /// Torque limit [N m] (default [`DEFAULT_TORQUE_LIMIT`]).
    pub t_max: f64,
}

impl PdParams {
    /// Table 2-1 robot, kp = 30, kd = 5, flat.
    pub const DEFAULT: PdParams = PdParams {
        robot: Params::TABLE_2_1,
        kp: 30.0,
        kd: 5.0,
        design_slope: 0.0,
        t_max: DEFAULT_TORQUE_LIMIT,
    };
}

impl Default for PdParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The PD controller (stateless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pd {
    kp: f64,
    kd: f64,
    theta_e: f64,
    torque_e: f64,
    t_max: f64,
}

impl Pd {
    /// The controller about the equilibrium on `design_slope`; the error names the
    /// parameter at fault.
    pub fn new(p: &PdParams) -> Result<Self, ControlError> {
        p.robot.validate()?;
        let eq =
            equilibrium(&p.robot, p.design_slope).map_err(|error| ControlError::NoEquilibrium {
                parameter: "design_slope",
                error,
            })?;
        Ok(Pd {
            kp: p.kp,
            kd: p.kd,
            theta_e: eq.theta_e,
            torque_e: eq.torque_e,
            t_max: positive("T_max", p.t_max)?,
        })
    }

    /// The equilibrium pitch held \[rad\].
    pub fn theta_e(&self) -> f64 {
        self.theta_e
    }

    /// The holding torque [N m].
    pub fn torque_e(&self) -> f64 {
        self.torque_e
    }

    /// The torque over any [`Scalar`] (bit-identical to [`Controller::output`] in f64).
    pub fn torque_of<S: Scalar>(&self, m: &Measurement<S>) -> S {
        saturate_of(
            // T_e + kp (θ − θ_e) + kd θ̇, in that order of additions.
            ((m.theta - self.theta_e) * self.kp + self.torque_e) + m.theta_dot * self.kd,
            self.t_max,
        )
    }
}

impl Controller for Pd {
    type Output = f64;
    const STATE_LEN: usize = 0;

    fn output(&self, m: &Measurement) -> f64 {
        self.torque_of(m)
    }

    fn advance(&mut self, _: &Measurement, _: f64) {}

    fn save(&self, _: &mut [f64]) {}

    fn restore(&mut self, _: &[f64]) {}
}
