//! What a controller reads, named like the plant outputs.

/// One sample of the plant outputs a controller uses, and the speed reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement {
    /// Horizontal speed of the contact point ẋ [m/s].
    pub x_dot: f64,
    /// Body pitch θ [rad], > 0 leaning forward.
    pub theta: f64,
    /// Pitch rate θ̇ [rad/s].
    pub theta_dot: f64,
    /// Contact angle α [rad], > 0 uphill (0 on flat ground).
    pub alpha: f64,
    /// Wheel angle φ [rad], > 0 rolling forward (the encoder; the gain schedule's
    /// odometry reads it).
    pub phi: f64,
    /// Speed reference v_ref [m/s].
    pub v_ref: f64,
}

/// Saturates a torque at ±`t_max` [N m].
pub fn saturate(torque: f64, t_max: f64) -> f64 {
    torque.clamp(-t_max, t_max)
}
