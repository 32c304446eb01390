//! What every controller of this crate is: a plain type shaped like
//! `twr_model::stepper::Stepper`, built from its parameters, evaluated on a measurement and
//! advanced over a communication step. The FMUs wrap these types; the benchmarks, the
//! region sweeps and the tests use the same ones, so a law exists once.

use crate::measurement::Measurement;

/// What one evaluation of a controller gives: the motor torque and its diagnostics.
pub trait ControlOutput: Copy {
    /// The motor torque T [N m], saturated at the controller's limit.
    fn torque(&self) -> f64;
}

impl ControlOutput for f64 {
    fn torque(&self) -> f64 {
        *self
    }
}

/// A controller with its design, its dynamic state and its step.
pub trait Controller {
    /// One evaluation's result.
    type Output: ControlOutput;

    /// How many numbers [`Controller::save`] writes (0 for a stateless law).
    const STATE_LEN: usize;

    /// The output at measurement `m`; changes nothing.
    fn output(&self, m: &Measurement) -> Self::Output;

    /// The motor torque at measurement `m` [N m].
    fn torque(&self, m: &Measurement) -> f64 {
        self.output(m).torque()
    }

    /// Advances the dynamic state over `h` \[s\] with `m` held (the inputs of a
    /// communication step).
    fn advance(&mut self, m: &Measurement, h: f64);

    /// Writes the dynamic state into `out` (length [`Controller::STATE_LEN`]).
    fn save(&self, out: &mut [f64]);

    /// Restores a state written by [`Controller::save`] (length [`Controller::STATE_LEN`]).
    fn restore(&mut self, saved: &[f64]);
}

/// The torque limit of every controller unless set: large enough never to bind [N m].
pub const DEFAULT_TORQUE_LIMIT: f64 = 10_000.0;
