//! The robot's state.

/// Number of integrated state components: [x, ẋ, θ, θ̇, φ].
pub const STATE_DIM: usize = 5;

/// The state of the robot. The dynamics depend on (x, ẋ, θ, θ̇); the wheel angle φ is
/// carried along because encoders (and the thesis' gain schedule) measure it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    /// Horizontal position of the wheel-terrain contact point x \[m\].
    pub x: f64,
    /// Its rate ẋ [m/s].
    pub x_dot: f64,
    /// Body pitch from vertical θ \[rad\], > 0 with the body's centre of mass ahead of the axle.
    pub theta: f64,
    /// Pitch rate θ̇ [rad/s].
    pub theta_dot: f64,
    /// Wheel rotation angle φ \[rad\] relative to the world, > 0 rolling forward.
    pub phi: f64,
}

impl State {
    /// The state as the integrators' vector [x, ẋ, θ, θ̇, φ].
    #[inline]
    pub fn to_array(&self) -> [f64; STATE_DIM] {
        [self.x, self.x_dot, self.theta, self.theta_dot, self.phi]
    }

    /// The state from the vector [x, ẋ, θ, θ̇, φ].
    #[inline]
    pub fn from_array(y: &[f64; STATE_DIM]) -> Self {
        State {
            x: y[0],
            x_dot: y[1],
            theta: y[2],
            theta_dot: y[3],
            phi: y[4],
        }
    }

    /// True if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}
