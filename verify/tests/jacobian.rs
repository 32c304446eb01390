//! The exact Jacobian (dual numbers through the one copy of the equations of motion)
//! against finite differences, at any state on any terrain, and the f64 evaluation of
//! the generic code against the model's own functions.

mod strategies;

use proptest::prelude::*;
use strategies::{check_property, params_with_friction, robot_with, state};
use twr_model::NanMax;
use twr_model::dual::Dual;
use twr_model::{Observables, Robot, STATE_DIM, Terrain, TerrainKind};

/// The quantities of [`Observables`] as a list, in a fixed order.
fn listed<S: Copy>(o: &Observables<S>) -> [S; 13] {
    let d = o.derivative;
    [
        d[0],
        d[1],
        d[2],
        d[3],
        d[4],
        o.wheel_rate,
        o.alpha,
        o.alpha_dot,
        o.z,
        o.energy,
        o.motor_power,
        o.normal,
        o.tangential,
    ]
}

/// A random direction in (x, ẋ, θ, θ̇, φ, T).
fn direction() -> impl Strategy<Value = [f64; STATE_DIM + 1]> {
    prop::array::uniform6(-1.0f64..1.0)
}

/// The robot's observables at `y + ε dy`, `T + ε dT`.
fn along(robot: &Robot<TerrainKind>, y: &[f64; 5], t: f64, dir: &[f64; 6], e: f64) -> [f64; 13] {
    let mut z = *y;
    for (zi, di) in z.iter_mut().zip(dir) {
        *zi += e * di;
    }
    listed(&robot.observables(&z, t + e * dir[5]))
}

/// The directional derivative of every observable equals the Richardson-extrapolated
/// central difference along a random direction, relative to the derivative's size (or,
/// where it nearly vanishes, to 1 % of the largest derivative at that point), beyond the
/// difference quotient's own error estimate.
#[test]
fn directional_derivatives_equal_finite_differences() {
    check_property(
        "exact directional derivative vs extrapolated central differences (relative)",
        768,
        (
            robot_with(params_with_friction()),
            state(),
            -5.0f64..5.0,
            direction(),
        ),
        1e-9,
        |(robot, s, torque, dir)| {
            let y = s.to_array();
            // Skip states below the ground.
            let alpha = robot.geometry(s.x).alpha();
            prop_assume!((s.theta + alpha).abs() < 1.5);
            let seeded: [Dual; 5] = std::array::from_fn(|i| Dual::new(y[i], dir[i]));
            let exact = listed(&robot.observables(&seeded, Dual::new(torque, dir[5])));
            // Step well below the terrain's features; two steps, Richardson.
            let feature = robot
                .terrain()
                .curved_extent()
                .map_or(1.0, |e| e.resolution * 2000.0);
            let h = 2e-3 * feature.min(1.0);
            let cd = |h: f64| -> [f64; 13] {
                let (p, m) = (
                    along(&robot, &y, torque, &dir, h),
                    along(&robot, &y, torque, &dir, -h),
                );
                std::array::from_fn(|i| (p[i] - m[i]) / (2.0 * h))
            };
            // Richardson at steps h/4^k; per quantity, the estimate where two successive
            // ones agree best (truncation falls with h, rounding grows: Ridders' rule).
            let estimates: Vec<[f64; 13]> = (0..7)
                .map(|k| {
                    let hk = h / 4f64.powi(k);
                    let (c1, c2) = (cd(hk), cd(hk / 2.0));
                    std::array::from_fn(|i| (4.0 * c2[i] - c1[i]) / 3.0)
                })
                .collect();
            // (estimate, its error estimate) per quantity: the larger gap on either side
            // of the best pair (one small gap can be luck) and the rounding of the value
            // over the step (eps |f| / h).
            let values = listed(&robot.observables(&y, torque));
            let numeric: [(f64, f64); 13] = std::array::from_fn(|i| {
                let gap = |k: usize| (estimates[k][i] - estimates[k + 1][i]).abs();
                let last = estimates.len() - 2;
                let best = (0..=last)
                    .min_by(|&a, &b| gap(a).total_cmp(&gap(b)))
                    .unwrap_or(0);
                let around = gap(best.saturating_sub(1)).max(gap((best + 1).min(last)));
                let step = h / 4f64.powi(best as i32 + 1) / 2.0;
                let rounding = 8.0 * f64::EPSILON * values[i].abs() / step;
                (estimates[best + 1][i], around + rounding)
            });
            let scale = exact.iter().map(|d| d.d.abs()).nan_max().max(1e-12);
            // What the difference quotient cannot resolve (its own error estimate, e.g.
            // rounding of a large value over a small step) is not held against the exact
            // derivative.
            if std::env::var("JAC_DEBUG").is_ok() {
                for (i, (e, n)) in exact.iter().zip(&numeric).enumerate() {
                    eprintln!(
                        "{i}: exact {:e} numeric {:e} gap {:e} value {:e}",
                        e.d, n.0, n.1, e.v
                    );
                }
            }
            Ok(exact
                .iter()
                .zip(&numeric)
                .map(|(e, &(n, uncertainty))| {
                    ((e.d - n).abs() - uncertainty).max(0.0) / e.d.abs().max(1e-2 * scale)
                })
                .nan_max())
        },
    );
}

proptest! {
    /// The generic equations evaluated in f64 are the model: derivative, energy and
    /// contact forces bit-identical to the functions the integrator and the FMUs call.
    #[test]
    fn generic_equations_in_f64_are_the_model(
        robot in robot_with(params_with_friction()),
        s in state(),
        torque in -5.0f64..5.0,
    ) {
        let o = robot.observables(&s.to_array(), torque);
        let y = s.to_array();
        prop_assert_eq!(o.derivative, robot.derivative(&y, torque));
        prop_assert_eq!(o.energy, robot.energy(&s).total());
        let c = robot.contact_forces(&s, torque);
        prop_assert_eq!((o.normal, o.tangential), (c.normal, c.tangential));
        prop_assert_eq!(o.motor_power, robot.motor_power(&s, torque));
        prop_assert_eq!(o.alpha_dot, robot.alpha_dot(&s));
        prop_assert_eq!(o.alpha, robot.alpha(&s));
    }
}
