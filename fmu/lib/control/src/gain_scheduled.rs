//! The gain-scheduled LQR (5.1), (6.2): LQR designs on a grid of contact angles, each
//! about its own equilibrium, with K, θ_e and T_e interpolated linearly in the scheduling
//! angle, which is measured or derived from the wheel angle φ and the known terrain (the
//! thesis' experiments, ch. 7.3 and 7.6).

use twr_model::terrain::validate_terrain;
use twr_model::{Params, TerrainKind};

use crate::controller::{ControlOutput, Controller, DEFAULT_TORQUE_LIMIT};
use crate::error::{ControlError, positive};
use crate::lqr::{GainSchedule, Weights, state_feedback_of};
use crate::measurement::Measurement;
use crate::odometry::WheelOdometry;
use twr_model::dual::Scalar;

/// Where the scheduling angle comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum AlphaSource {
    /// The measured contact angle ([`Measurement::alpha`]).
    Input,
    /// The known `terrain` at the contact point tracked from the wheel angle
    /// ([`Measurement::phi`]), starting at contact point `x0` \[m\] with wheel angle `phi0`
    /// \[rad\].
    WheelAngle {
        /// The terrain the robot drives on.
        terrain: TerrainKind,
        /// Contact point at construction \[m\].
        x0: f64,
        /// Wheel angle at construction \[rad\].
        phi0: f64,
    },
}

/// What a [`GainScheduled`] is built from.
#[derive(Clone, Debug, PartialEq)]
pub struct GainScheduledParams {
    /// The robot.
    pub robot: Params,
    /// Smallest grid slope \[rad\] (default −30°).
    pub alpha_min: f64,
    /// Largest grid slope \[rad\] (default 30°).
    pub alpha_max: f64,
    /// Grid step \[rad\] (default 5°).
    pub alpha_step: f64,
    /// LQR weights of every design (default Q = I, R = 1).
    pub weights: Weights,
    /// Torque limit [N m] (default [`DEFAULT_TORQUE_LIMIT`]).
    pub t_max: f64,
    /// Where the scheduling angle comes from (default the measured α).
    pub alpha_source: AlphaSource,
}

const DEG: f64 = std::f64::consts::PI / 180.0;

impl GainScheduledParams {
    /// Table 2-1 robot, grid −30°..30° in 5° steps, Q = I, R = 1, α measured.
    pub const DEFAULT: GainScheduledParams = GainScheduledParams {
        robot: Params::TABLE_2_1,
        alpha_min: -30.0 * DEG,
        alpha_max: 30.0 * DEG,
        alpha_step: 5.0 * DEG,
        weights: Weights::IDENTITY,
        t_max: DEFAULT_TORQUE_LIMIT,
        alpha_source: AlphaSource::Input,
    };
}

impl Default for GainScheduledParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One evaluation of the gain schedule (over dual numbers: with its derivatives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScheduledOutput<S = f64> {
    /// Motor torque T = T_e(α) − K(α) X [N m], saturated.
    pub torque: S,
    /// The scheduling angle used \[rad\].
    pub alpha: S,
    /// The interpolated gains K1..K4.
    pub k: [S; 4],
    /// The interpolated equilibrium pitch \[rad\].
    pub theta_e: S,
    /// The interpolated holding torque [N m].
    pub torque_e: S,
}

impl ControlOutput for ScheduledOutput {
    fn torque(&self) -> f64 {
        self.torque
    }
}

/// The gain-scheduled controller: its designs, the speed-error integral and, with
/// [`AlphaSource::WheelAngle`], the odometry.
#[derive(Clone, Debug, PartialEq)]
pub struct GainScheduled {
    schedule: GainSchedule,
    odometry: Option<WheelOdometry<TerrainKind>>,
    t_max: f64,
    integral: f64,
}

impl GainScheduled {
    /// Designs the grid (slopes without equilibrium are excluded and listed); the error
    /// names the parameter at fault.
    pub fn new(p: &GainScheduledParams) -> Result<Self, ControlError> {
        p.robot.validate()?;
        let schedule =
            GainSchedule::new(&p.robot, p.alpha_min, p.alpha_max, p.alpha_step, &p.weights)?;
        let odometry = match &p.alpha_source {
            AlphaSource::Input => None,
            AlphaSource::WheelAngle { terrain, x0, phi0 } => {
                validate_terrain(terrain, p.robot.r).map_err(ControlError::Terrain)?;
                Some(WheelOdometry::new(terrain.clone(), p.robot.r, *x0, *phi0))
            }
        };
        Ok(GainScheduled {
            schedule,
            odometry,
            t_max: positive("T_max", p.t_max)?,
            integral: 0.0,
        })
    }

    /// The designs and the excluded grid slopes.
    pub fn schedule(&self) -> &GainSchedule {
        &self.schedule
    }

    /// The torque saturation T_max [N m].
    pub fn torque_limit(&self) -> f64 {
        self.t_max
    }

    /// The integral of ẋ − v_ref since construction \[m\].
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// [`Controller::output`] over any [`Scalar`]: with a dual measurement, the exact
    /// directional derivative of every output (through the odometry's RK4 map, the
    /// interpolation and the saturation).
    pub fn output_of<S: Scalar>(&self, m: &Measurement<S>) -> ScheduledOutput<S> {
        let alpha = match &self.odometry {
            Some(odometry) => odometry.alpha_at_of(m.phi),
            None => m.alpha,
        };
        let (k, theta_e, torque_e) = self.schedule.at_of(alpha);
        ScheduledOutput {
            torque: state_feedback_of(&k, theta_e, torque_e, self.integral, m, self.t_max),
            alpha,
            k,
            theta_e,
            torque_e,
        }
    }
}

impl Controller for GainScheduled {
    type Output = ScheduledOutput;
    /// The integral, then the odometry's contact point and wheel angle (0, 0 without).
    const STATE_LEN: usize = 3;

    fn output(&self, m: &Measurement) -> ScheduledOutput {
        self.output_of(m)
    }

    fn advance(&mut self, m: &Measurement, h: f64) {
        self.integral += (m.x_dot - m.v_ref) * h;
        if let Some(odometry) = &mut self.odometry {
            odometry.update(m.phi);
        }
    }

    fn save(&self, out: &mut [f64]) {
        let (x, phi) = self.odometry.as_ref().map_or((0.0, 0.0), |o| o.estimate());
        out.copy_from_slice(&[self.integral, x, phi]);
    }

    fn restore(&mut self, saved: &[f64]) {
        self.integral = saved[0];
        if let Some(odometry) = &mut self.odometry {
            odometry.set_estimate((saved[1], saved[2]));
        }
    }
}
