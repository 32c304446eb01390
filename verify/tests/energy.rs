//! Energy laws of the nonlinear model (MODEL.md §3), integrated with the adaptive
//! Dormand-Prince integrator over random robots, terrains and states:
//! - with T = b = 0 the mechanical energy E is conserved;
//! - in general dE/dt = T (φ̇ − θ̇) − b (φ̇ − θ̇)² (motor power in, friction loss out);
//! - no slip: the wheel angle advances by Δs/r − Δα (arc length rolled, minus the turn of
//!   the contact normal).

mod strategies;

use proptest::prelude::*;
use strategies::{check_property, params_with_friction, robot, robot_with, state, torque_signal};
use twr_model::dopri5::{Dopri5, Tolerance};
use twr_model::{Robot, STATE_DIM, State, Terrain, TerrainKind};

const HORIZON: f64 = 5.0;

fn tight() -> Dopri5 {
    Dopri5::new(Tolerance {
        rtol: 1e-12,
        atol: 1e-12,
    })
    .unwrap()
}

/// The energy scale that drift is measured against: the largest kinetic energy reached
/// plus the body's pendulum energy M g l (potential energy has an arbitrary zero).
fn energy_scale(robot: &Robot<TerrainKind>, max_kinetic: f64) -> f64 {
    let p = robot.params();
    max_kinetic + p.M * p.g * p.l
}

/// Arc length of the terrain between x0 and x1 by composite Simpson quadrature of
/// √(1 + f'²): independent of the model's σ.
fn arc_length(terrain: &TerrainKind, x0: f64, x1: f64) -> f64 {
    let n = 20_000;
    let h = (x1 - x0) / n as f64;
    let g = |x: f64| {
        let df = terrain.profile(x).df;
        (1.0 + df * df).sqrt()
    };
    let inner: f64 = (1..n)
        .map(|i| g(x0 + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    h / 3.0 * (g(x0) + inner + g(x1))
}

/// With T = b = 0, |E(t) − E(0)| over 5 s stays below 1e-8 of the energy scale.
#[test]
fn energy_is_conserved_without_torque_and_friction() {
    check_property(
        "energy drift, T = b = 0, 5 s",
        256,
        (robot(), state()),
        1e-8,
        |(robot, s0)| {
            let e0 = robot.energy(&s0).total();
            let mut drift = 0f64;
            let mut max_kinetic = robot.energy(&s0).kinetic;
            let mut f = |_t: f64, y: &[f64; STATE_DIM]| robot.derivative(y, 0.0);
            let (t, _) = tight()
                .integrate_observed(
                    &mut f,
                    0.0,
                    &s0.to_array(),
                    HORIZON,
                    |_, _, _, y: &[f64; STATE_DIM], _| {
                        let e = robot.energy(&State::from_array(y));
                        drift = drift.max((e.total() - e0).abs());
                        max_kinetic = max_kinetic.max(e.kinetic);
                        None
                    },
                )
                .unwrap();
            prop_assert_eq!(t, HORIZON);
            Ok(drift / energy_scale(&robot, max_kinetic))
        },
    );
}

/// E(t) − E(0) = ∫ T (φ̇ − θ̇) dt − ∫ b (φ̇ − θ̇)² dt with random smooth torques and b > 0.
#[test]
fn power_balance_with_torque_and_friction() {
    let inputs = (robot_with(params_with_friction()), state(), torque_signal());
    check_property(
        "power balance residual, 5 s",
        256,
        inputs,
        1e-7,
        |(robot, s0, torque)| {
            let b = robot.params().b;
            // Augmented state: [x, ẋ, θ, θ̇, φ, motor work, friction loss].
            let mut f = |t: f64, y: &[f64; 7]| {
                let s: [f64; STATE_DIM] = y[..STATE_DIM].try_into().unwrap();
                let u = torque.at(t);
                let d = robot.derivative(&s, u);
                let relative_rate = d[4] - y[3];
                [
                    d[0],
                    d[1],
                    d[2],
                    d[3],
                    d[4],
                    u * relative_rate,
                    b * relative_rate * relative_rate,
                ]
            };
            let e0 = robot.energy(&s0).total();
            let mut y0 = [0.0; 7];
            y0[..STATE_DIM].copy_from_slice(&s0.to_array());
            let (mut residual, mut scale) = (0f64, robot.energy(&s0).kinetic);
            tight()
                .integrate_observed(&mut f, 0.0, &y0, HORIZON, |_, _, _, y: &[f64; 7], _| {
                    let s = State::from_array(y[..STATE_DIM].try_into().unwrap());
                    let e = robot.energy(&s);
                    residual = residual.max((e.total() - e0 - (y[5] - y[6])).abs());
                    scale = scale.max(e.kinetic).max(y[5].abs()).max(y[6]);
                    None
                })
                .unwrap();
            Ok(residual / energy_scale(&robot, scale))
        },
    );
}

/// φ(t) − φ(0) = (s(x(t)) − s(x(0)))/r − (α(t) − α(0)) along any motion; the thesis'
/// φ = s/r drops the α term.
#[test]
fn wheel_angle_is_rolled_arc_minus_normal_turn() {
    let inputs = (robot(), state(), torque_signal());
    check_property(
        "wheel angle vs arc/r − Δα, 2 s",
        256,
        inputs,
        1e-7,
        |(robot, s0, torque)| {
            let mut f = |t: f64, y: &[f64; STATE_DIM]| robot.derivative(y, torque.at(t));
            let y = tight().integrate(&mut f, 0.0, &s0.to_array(), 2.0).unwrap();
            let s1 = State::from_array(&y);
            let r = robot.params().r;
            let rolled = arc_length(robot.terrain(), s0.x, s1.x) / r;
            let expected = rolled - (robot.alpha(&s1) - robot.alpha(&s0));
            Ok((s1.phi - s0.phi - expected).abs() / (1.0 + expected.abs()))
        },
    );
}
