//! No-slip kinematics on a curve (MODEL.md §2): φ̇ = σ ẋ / r = ṡ/r − α̇, and the wheel
//! centre moves at r |φ̇|. Checked against the geometry itself (finite differences of the
//! contact point, the contact angle and the wheel-centre position), not the σ formula.

use proptest::prelude::*;
use twr_model::Terrain;
use twr_verify::{central_difference, robot, state};

const H: f64 = 1e-4;

proptest! {
    #[test]
    fn wheel_rate_is_arc_rate_minus_contact_angle_rate(robot in robot(), s in state()) {
        let r = robot.params().r;
        let terrain = robot.terrain();
        let height = |x: f64| terrain.profile(x).f;
        // ṡ = |dC/dx| ẋ with C = (x, f(x)); α̇ = dα/dx ẋ with α = atan f'.
        let dz = central_difference(height, s.x, H);
        let s_dot = (1.0 + dz * dz).sqrt() * s.x_dot;
        let alpha_dot = central_difference(|x| terrain.profile(x).df.atan(), s.x, H) * s.x_dot;
        let expected = s_dot / r - alpha_dot;
        let phi_dot = robot.wheel_rate(&s);
        prop_assert!((phi_dot - expected).abs() <= 1e-6 * (1.0 + expected.abs()), "{phi_dot} vs {expected}");
        prop_assert!((robot.alpha_dot(&s) - alpha_dot).abs() <= 1e-6 * (1.0 + alpha_dot.abs()));
    }

    #[test]
    fn wheel_centre_speed_is_r_times_wheel_rate(robot in robot(), s in state()) {
        let r = robot.params().r;
        let vx = central_difference(|x| robot.wheel_centre(x)[0], s.x, H) * s.x_dot;
        let vz = central_difference(|x| robot.wheel_centre(x)[1], s.x, H) * s.x_dot;
        let speed = vx.hypot(vz);
        let expected = r * robot.wheel_rate(&s).abs();
        prop_assert!((speed - expected).abs() <= 1e-6 * (1.0 + expected), "{speed} vs {expected}");
        // The wheel centre stays at distance r from the contact point, along the normal.
        let p = robot.terrain().profile(s.x);
        let w = robot.wheel_centre(s.x);
        prop_assert!(((w[0] - s.x).hypot(w[1] - p.f) - r).abs() < 1e-12);
        prop_assert!(((w[0] - s.x) + p.df * (w[1] - p.f)).abs() < 1e-12);
    }
}
