//! No-slip kinematics on a curve (MODEL.md §2): φ̇ = σ ẋ / r = ṡ/r − α̇, and the wheel
//! centre moves at r |φ̇|. Checked against the geometry itself (finite differences of the
//! contact point, the contact angle and the wheel-centre position), not the σ formula.

mod strategies;

use proptest::prelude::*;
use strategies::{central_difference, check_property, robot, state};
use twr_model::Terrain;

const H: f64 = 1e-4;

#[test]
fn wheel_rate_is_arc_rate_minus_contact_angle_rate() {
    check_property(
        "phi_dot vs s_dot/r − alpha_dot (relative)",
        256,
        (robot(), state()),
        1e-6,
        |(robot, s)| {
            let r = robot.params().r;
            let terrain = robot.terrain();
            // ṡ = |dC/dx| ẋ with C = (x, f(x)); α̇ = dα/dx ẋ with α = atan f'.
            let dz = central_difference(|x| terrain.profile(x).f, s.x, H);
            let s_dot = (1.0 + dz * dz).sqrt() * s.x_dot;
            let alpha_dot = central_difference(|x| terrain.profile(x).df.atan(), s.x, H) * s.x_dot;
            let expected = s_dot / r - alpha_dot;
            prop_assert!((robot.alpha_dot(&s) - alpha_dot).abs() <= 1e-6 * (1.0 + alpha_dot.abs()));
            Ok((robot.wheel_rate(&s) - expected).abs() / (1.0 + expected.abs()))
        },
    );
}

#[test]
fn wheel_centre_speed_is_r_times_wheel_rate() {
    check_property(
        "wheel-centre speed vs r |phi_dot| (relative)",
        256,
        (robot(), state()),
        1e-6,
        |(robot, s)| {
            let r = robot.params().r;
            // The wheel centre stays at distance r from the contact point, along the normal.
            let p = robot.terrain().profile(s.x);
            let w = robot.wheel_centre(s.x);
            prop_assert!(((w[0] - s.x).hypot(w[1] - p.f) - r).abs() < 1e-12);
            prop_assert!(((w[0] - s.x) + p.df * (w[1] - p.f)).abs() < 1e-12);
            let vx = central_difference(|x| robot.wheel_centre(x)[0], s.x, H) * s.x_dot;
            let vz = central_difference(|x| robot.wheel_centre(x)[1], s.x, H) * s.x_dot;
            let expected = r * robot.wheel_rate(&s).abs();
            Ok((vx.hypot(vz) - expected).abs() / (1.0 + expected))
        },
    );
}
