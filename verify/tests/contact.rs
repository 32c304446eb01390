//! Contact forces: Newton's law for the whole robot, checked against the rate of change
//! of its momentum and against the wheels' spin balance.

mod strategies;

use proptest::prelude::*;
use strategies::{
    central_difference, check_property, params_with_friction, robot, robot_with, state,
};
use twr_model::{State, Terrain};

/// N n + F_t t − M_t g ẑ = dp/dt, with dp/dt the directional derivative of the momentum
/// along the motion (finite differences of p(y + ε ẏ)).
#[test]
fn contact_force_is_momentum_rate_plus_weight() {
    let inputs = (robot_with(params_with_friction()), state(), -20.0f64..20.0);
    check_property(
        "contact force vs momentum rate + weight (relative)",
        256,
        inputs,
        1e-6,
        |(robot, s, torque)| {
            let p = *robot.params();
            let y = s.to_array();
            let y_dot = robot.derivative(&y, torque);
            let momentum_at = |eps: f64, k: usize| {
                let z: [f64; 5] = std::array::from_fn(|i| y[i] + eps * y_dot[i]);
                robot.momentum(&State::from_array(&z))[k]
            };
            let dp = [0, 1].map(|k| central_difference(|e| momentum_at(e, k), 0.0, 1e-4));
            let weight = p.M_t() * p.g;
            let force = [dp[0], dp[1] + weight];
            let df = robot.terrain().profile(s.x).df;
            let (cos_a, sin_a) = (1.0 / (1.0 + df * df).sqrt(), df / (1.0 + df * df).sqrt());
            let normal = -sin_a * force[0] + cos_a * force[1];
            let tangential = cos_a * force[0] + sin_a * force[1];
            let c = robot.contact_forces(&s, torque);
            let scale = weight + force[0].hypot(force[1]);
            Ok((c.normal - normal)
                .abs()
                .max((c.tangential - tangential).abs())
                / scale)
        },
    );
}

/// The wheels' spin: n_w I φ̈ = τ − r F_t, with φ̈ = ẅ / r.
#[test]
fn tangential_force_balances_wheel_spin() {
    let inputs = (robot_with(params_with_friction()), state(), -20.0f64..20.0);
    check_property(
        "F_t vs wheel spin balance (relative)",
        256,
        inputs,
        1e-9,
        |(robot, s, torque)| {
            let p = *robot.params();
            let tau = torque - p.b * (robot.wheel_rate(&s) - s.theta_dot);
            let phi_ddot = robot.accelerations(&s, torque).w_ddot / p.r;
            let expected = (tau - p.n_w as f64 * p.I * phi_ddot) / p.r;
            let f_t = robot.contact_forces(&s, torque).tangential;
            Ok((f_t - expected).abs() / (1.0 + expected.abs()))
        },
    );
}

proptest! {
    /// At rest on flat ground or an incline the robot presses with its weight's normal
    /// component, and a robot at rest never lifts off.
    #[test]
    fn static_normal_force(robot in robot(), x in -1.0f64..4.0) {
        let p = *robot.params();
        let df = robot.terrain().profile(x).df;
        prop_assume!(robot.terrain().profile(x).d2f == 0.0);
        let s = State { x, theta: 0.0, ..State::default() };
        // Hold the body still: pick the torque that cancels the pitch acceleration.
        let free = robot.accelerations(&s, 0.0).theta_ddot;
        let unit = robot.accelerations(&s, 1.0).theta_ddot - free;
        let c = robot.contact_forces(&s, -free / unit);
        let cos_a = 1.0 / (1.0 + df * df).sqrt();
        prop_assert!(!c.lifted());
        prop_assert!(c.normal > 0.0 && c.normal <= p.M_t() * p.g * cos_a * (1.0 + 1e-12) + 1e-9);
    }
}
