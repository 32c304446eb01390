//! What a controller reads, named like the plant outputs.

use twr_model::dual::Scalar;

/// One sample of the plant outputs a controller uses, and the speed reference. Over
/// [`Dual`](twr_model::dual::Dual) numbers it also carries a direction, so that a law
/// written over [`Scalar`] gives its exact directional derivative.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement<S = f64> {
    /// Horizontal speed of the contact point ẋ [m/s].
    pub x_dot: S,
    /// Body pitch θ \[rad\], > 0 leaning forward.
    pub theta: S,
    /// Pitch rate θ̇ [rad/s].
    pub theta_dot: S,
    /// Contact angle α \[rad\], > 0 uphill (0 on flat ground).
    pub alpha: S,
    /// Wheel angle φ \[rad\], > 0 rolling forward (the encoder; the gain schedule's
    /// odometry reads it).
    pub phi: S,
    /// Speed reference v_ref [m/s].
    pub v_ref: S,
}

/// Saturates a torque at ±`t_max` [N m].
pub fn saturate(torque: f64, t_max: f64) -> f64 {
    torque.clamp(-t_max, t_max)
}

/// [`saturate`] over any [`Scalar`]: where the torque saturates its derivative is 0
/// (bit-identical to [`saturate`] in f64).
#[inline]
pub fn saturate_of<S: Scalar>(torque: S, t_max: f64) -> S {
    let v = torque.value();
    if v > t_max {
        S::constant(t_max)
    } else if v < -t_max {
        S::constant(-t_max)
    } else {
        torque
    }
}
