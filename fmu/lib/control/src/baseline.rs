//! The baseline LQR (3.1)-(3.3) with integral of the speed error, designed by the
//! continuous algebraic Riccati equation about the equilibrium on a design slope:
//! T = T_e − K X, X = [∫(ẋ − v_ref) dt, ẋ − v_ref, θ − θ_e, θ̇].

use twr_model::Params;

use crate::controller::{Controller, DEFAULT_TORQUE_LIMIT};
use crate::error::{ControlError, positive};
use crate::lqr::{LqrDesign, Weights, design, state_feedback, state_feedback_of};
use crate::measurement::Measurement;
use twr_model::dual::Scalar;

/// What a [`Baseline`] is built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaselineParams {
    /// The robot the LQR is designed for.
    pub robot: Params,
    /// The slope of the design's equilibrium \[rad\], > 0 uphill (default 0).
    pub design_slope: f64,
    /// Q = diag(q), R (default Q = I, R = 1).
    pub weights: Weights,
    /// Torque limit [N m] (default [`DEFAULT_TORQUE_LIMIT`], not binding).
    pub t_max: f64,
}

impl BaselineParams {
    /// Table 2-1 robot, flat design, Q = I, R = 1, no binding torque limit.
    pub const DEFAULT: BaselineParams = BaselineParams {
        robot: Params::TABLE_2_1,
        design_slope: 0.0,
        weights: Weights::IDENTITY,
        t_max: DEFAULT_TORQUE_LIMIT,
    };
}

impl Default for BaselineParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The baseline controller: its design and the integral of the speed error \[m\].
#[derive(Clone, Debug, PartialEq)]
pub struct Baseline {
    design: LqrDesign,
    t_max: f64,
    integral: f64,
}

impl Baseline {
    /// Designs the LQR; the error names the parameter at fault (a robot parameter, a
    /// weight, `design_slope` without equilibrium, the Riccati equation, `T_max`).
    pub fn new(p: &BaselineParams) -> Result<Self, ControlError> {
        p.robot.validate()?;
        let design =
            design(&p.robot, p.design_slope, &p.weights).map_err(|e| e.naming("design_slope"))?;
        Ok(Baseline {
            design,
            t_max: positive("T_max", p.t_max)?,
            integral: 0.0,
        })
    }

    /// The design: gains, equilibrium, closed-loop eigenvalues.
    pub fn design(&self) -> &LqrDesign {
        &self.design
    }

    /// The torque saturation T_max [N m].
    pub fn torque_limit(&self) -> f64 {
        self.t_max
    }

    /// The integral of ẋ − v_ref since construction \[m\] (the controller's state).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The torque over any [`Scalar`]: with a dual measurement, its exact directional
    /// derivative (−K X is linear; 0 where the torque saturates).
    pub fn torque_of<S: Scalar>(&self, m: &Measurement<S>) -> S {
        let d = &self.design;
        state_feedback_of(
            &d.k.map(S::constant),
            S::constant(d.theta_e),
            S::constant(d.torque_e),
            self.integral,
            m,
            self.t_max,
        )
    }
}

impl Controller for Baseline {
    type Output = f64;
    const STATE_LEN: usize = 1;

    fn output(&self, m: &Measurement) -> f64 {
        let d = &self.design;
        state_feedback(&d.k, d.theta_e, d.torque_e, self.integral, m, self.t_max)
    }

    fn advance(&mut self, m: &Measurement, h: f64) {
        self.integral += (m.x_dot - m.v_ref) * h;
    }

    fn save(&self, out: &mut [f64]) {
        out[0] = self.integral;
    }

    fn restore(&mut self, saved: &[f64]) {
        self.integral = saved[0];
    }
}
