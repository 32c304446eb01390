//! The robot advanced from one communication point to the next with the torque held: what
//! the TwrPlant FMU does in every fmi2DoStep, as a type of its own so that an in-process
//! run (the benchmarks' reference, any caller without FMI) executes the very same code.

use std::cell::Cell;
use std::f64::consts::FRAC_PI_2;

use crate::dopri5::{Dopri5, IntegrationError, Tolerance};
use crate::robot::{ContactForces, Energy, Kinematics, Robot};
use crate::state::{STATE_DIM, State};
use crate::terrain::Terrain;

/// How a step ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepEnd {
    /// The step reached `t + h`.
    Complete,
    /// The body reached the ground at `time` inside the step (with `stop_on_fall`): the
    /// state is the one at that instant.
    Fell {
        /// The instant of the contact \[s\], located to about 1e-15 s on the dense output.
        time: f64,
    },
}

/// The robot's state, its integrator (warm-started across steps) and the kinematics at the
/// current state, which the outputs and the next step's first stage share.
#[derive(Clone, Debug)]
pub struct Stepper<T: Terrain> {
    robot: Robot<T>,
    solver: Dopri5,
    y: [f64; STATE_DIM],
    kin: Kinematics,
    /// α of a plane terrain (flat, incline), the same at every x: the fall check then
    /// needs no terrain evaluation.
    plane_alpha: Option<f64>,
    fallen: bool,
}

/// `kin` if it was computed at `y`'s x and θ (bitwise), else fresh kinematics of `y`.
#[inline]
fn kinematics_at<T: Terrain>(
    robot: &Robot<T>,
    kin: Kinematics,
    y: &[f64; STATE_DIM],
) -> Kinematics {
    if kin.x.to_bits() == y[0].to_bits() && kin.theta.to_bits() == y[2].to_bits() {
        kin
    } else {
        robot.kinematics(y[0], y[2])
    }
}

/// |θ + α| − π/2: negative while the body is above the local ground (pitch θ, contact
/// angle α \[rad\]), zero when it lies on it. The one definition of "fallen": the plant's
/// flag, its start check and the region sweeps' pre-check use it.
#[inline]
pub fn fall_margin(theta: f64, alpha: f64) -> f64 {
    (theta + alpha).abs() - FRAC_PI_2
}

/// [`fall_margin`] at `y`. `last` is reused when it is at `y`'s x.
#[inline]
fn fall_margin_at<T: Terrain>(
    robot: &Robot<T>,
    plane_alpha: Option<f64>,
    last: &Kinematics,
    y: &[f64; STATE_DIM],
) -> f64 {
    let alpha = plane_alpha.unwrap_or_else(|| {
        if last.x.to_bits() == y[0].to_bits() {
            last.geometry.alpha()
        } else {
            robot.geometry(y[0]).alpha()
        }
    });
    fall_margin(y[2], alpha)
}

impl<T: Terrain> Stepper<T> {
    /// Starts at `start` with an adaptive Dormand-Prince 5(4) of tolerance `tol`.
    pub fn new(robot: Robot<T>, tol: Tolerance, start: State) -> Result<Self, IntegrationError> {
        let solver = Dopri5::new(tol)?;
        let y = start.to_array();
        let plane_alpha = robot
            .terrain()
            .curved_extent()
            .is_none()
            .then(|| robot.geometry(0.0).alpha());
        let kin = robot.kinematics(y[0], y[2]);
        let fallen = fall_margin_at(&robot, plane_alpha, &kin, &y) >= 0.0;
        Ok(Stepper {
            robot,
            solver,
            y,
            kin,
            plane_alpha,
            fallen,
        })
    }

    /// Advances from `t` to `t + h` \[s\] with `torque` [N m] held. With `stop_on_fall` (and
    /// not yet fallen) the step ends at the instant |θ + α| reaches π/2.
    pub fn step(
        &mut self,
        torque: f64,
        t: f64,
        h: f64,
        stop_on_fall: bool,
    ) -> Result<StepEnd, IntegrationError> {
        let robot = &self.robot;
        let plane_alpha = self.plane_alpha;
        // The kinematics of the latest evaluation: the first stage is at the previous
        // step's end state, and every accepted step ends where its last stage was taken.
        let last = Cell::new(self.kin);
        let mut f = |_t: f64, y: &[f64; STATE_DIM]| {
            let k = kinematics_at(robot, last.get(), y);
            last.set(k);
            robot.derivative_with(&k, y, torque)
        };
        let stop_on_fall = stop_on_fall && !self.fallen;
        let margin = |y: &[f64; STATE_DIM]| fall_margin_at(robot, plane_alpha, &last.get(), y);
        let (t_end, y) =
            self.solver
                .integrate_observed(&mut f, t, &self.y, t + h, |t0, _, t1, y1, dense| {
                    if !stop_on_fall || margin(y1) < 0.0 {
                        return None;
                    }
                    // Bisect the dense output for the instant the body touches the ground.
                    let (mut lo, mut hi) = (t0, t1);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if margin(&dense.eval(mid)) < 0.0 {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    Some(hi)
                })?;
        self.y = y;
        self.kin = kinematics_at(robot, last.get(), &y);
        if fall_margin_at(robot, plane_alpha, &self.kin, &y) >= -1e-9 {
            self.fallen = true;
        }
        if stop_on_fall && t_end < t + h {
            self.fallen = true;
            return Ok(StepEnd::Fell { time: t_end });
        }
        Ok(StepEnd::Complete)
    }

    /// The robot.
    pub fn robot(&self) -> &Robot<T> {
        &self.robot
    }

    /// The state vector [x, ẋ, θ, θ̇, φ].
    pub fn y(&self) -> &[f64; STATE_DIM] {
        &self.y
    }

    /// The state.
    pub fn state(&self) -> State {
        State::from_array(&self.y)
    }

    /// The kinematics at the current state.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kin
    }

    /// α at the current state \[rad\].
    pub fn alpha(&self) -> f64 {
        self.plane_alpha
            .unwrap_or_else(|| self.kin.geometry.alpha())
    }

    /// Wheel rate φ̇ = σ ẋ / r at the current state [rad/s].
    pub fn wheel_rate(&self) -> f64 {
        self.robot.wheel_rate_on(&self.kin.geometry, &self.state())
    }

    /// α̇ at the current state [rad/s].
    pub fn alpha_dot(&self) -> f64 {
        self.robot.alpha_dot_on(&self.kin.geometry, &self.state())
    }

    /// The mechanical energy at the current state.
    pub fn energy(&self) -> Energy {
        self.robot.energy_with(&self.kin, &self.state())
    }

    /// The contact forces at the current state with `torque` [N m] applied: the wheels
    /// lift off when [`ContactForces::lifted`], they slip when [`ContactForces::slipping`].
    pub fn contact_forces(&self, torque: f64) -> ContactForces {
        self.robot
            .contact_forces_with(&self.kin, &self.state(), torque)
    }

    /// Motor power T (φ̇ − θ̇) at the current state with `torque` [N m] \[W\].
    pub fn motor_power(&self, torque: f64) -> f64 {
        self.robot
            .motor_power_on(&self.kin.geometry, &self.state(), torque)
    }

    /// The body has reached the ground (sticky).
    pub fn fallen(&self) -> bool {
        self.fallen
    }

    /// The integrator.
    pub fn solver(&self) -> &Dopri5 {
        &self.solver
    }

    /// Moves to state `y` (an importer integrating the model itself: Model Exchange); the
    /// fallen flag and the integrator's warm start are left as they are.
    pub fn set_state(&mut self, y: [f64; STATE_DIM]) {
        self.y = y;
        self.kin = kinematics_at(&self.robot, self.kin, &y);
    }

    /// Restores a state saved from [`Stepper::y`], [`Stepper::fallen`] and the solver's
    /// warm start.
    pub fn restore(&mut self, y: [f64; STATE_DIM], fallen: bool, warm_start: (f64, f64)) {
        self.y = y;
        self.fallen = fallen;
        self.solver.set_warm_start(warm_start);
        self.kin = self.robot.kinematics(y[0], y[2]);
    }
}
