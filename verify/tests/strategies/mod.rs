//! Random robots, terrains and states for the property tests of `verify/tests/` (each
//! test file uses the ones it needs).
//!
//! Parameters are a preset scaled by factors in [0.5, 1.5]; terrains are drawn from every
//! kind (flat, incline, bump, wavy, table) with sizes that a wheel of radius r can mostly
//! follow, and those it cannot are filtered out by the model's own validation.

#![allow(dead_code)]

use proptest::prelude::*;
use twr_model::terrain::{Bump, Flat, Incline, Table, Wavy};
use twr_model::{Params, Preset, Robot, State, TerrainKind};

/// A preset with each of M, I_p, l, m, I, r and g scaled by a factor in [0.5, 1.5], n_w in
/// 1..=4, b = 0.
pub fn params() -> impl Strategy<Value = Params> {
    (
        prop::sample::select(Preset::ALL.to_vec()),
        prop::array::uniform7(0.5f64..1.5),
        1u32..=4,
    )
        .prop_map(|(preset, k, n_w)| {
            let p = preset.params();
            Params {
                M: p.M * k[0],
                I_p: p.I_p * k[1],
                l: p.l * k[2],
                m: p.m * k[3],
                I: p.I * k[4],
                r: p.r * k[5],
                g: p.g * k[6],
                n_w,
                b: 0.0,
            }
        })
}

/// As [`params`], with body-wheel friction b in [0.01, 0.5] N m s/rad.
pub fn params_with_friction() -> impl Strategy<Value = Params> {
    (params(), 0.01f64..0.5).prop_map(|(p, b)| Params { b, ..p })
}

/// A terrain of any kind (not yet validated against a wheel).
pub fn terrain() -> impl Strategy<Value = TerrainKind> {
    prop_oneof![
        Just(TerrainKind::Flat(Flat)),
        (-0.5f64..0.5).prop_map(|s| TerrainKind::Incline(Incline::new(s).unwrap())),
        (-0.1f64..0.25, -1.0f64..3.0, 0.8f64..2.0)
            .prop_map(|(h, c, w)| TerrainKind::Bump(Bump::new(h, c, w).unwrap())),
        (0.0f64..0.08, 1.0f64..4.0).prop_map(|(h, l)| TerrainKind::Wavy(Wavy::new(h, l).unwrap())),
        table().prop_map(TerrainKind::Table),
    ]
}

/// A smoothed table of 2 to 7 points 0.4 to 1.5 m apart, heights within ±0.1 m.
pub fn table() -> impl Strategy<Value = Table> {
    (
        prop::collection::vec((0.4f64..1.5, -0.1f64..0.1), 2..=7),
        0.15f64..0.4,
    )
        .prop_map(|(steps, w)| {
            let mut x = -1.0;
            let points: Vec<(f64, f64)> = steps
                .into_iter()
                .map(|(dx, z)| {
                    x += dx;
                    (x, z)
                })
                .collect();
            Table::new(&points, w).unwrap()
        })
}

/// A robot (parameters from `params`) on a random terrain its wheels can follow.
pub fn robot_with(
    params: impl Strategy<Value = Params>,
) -> impl Strategy<Value = Robot<TerrainKind>> {
    (params, terrain()).prop_filter_map("hollow tighter than the wheel", |(p, t)| {
        Robot::new(p, t).ok()
    })
}

/// A robot with random parameters (b = 0) on a random valid terrain.
pub fn robot() -> impl Strategy<Value = Robot<TerrainKind>> {
    robot_with(params())
}

/// A state with x in [−1, 4] m, |ẋ| ≤ 2 m/s, |θ| ≤ 1.2 rad, |θ̇| ≤ 3 rad/s, |φ| ≤ 3 rad.
pub fn state() -> impl Strategy<Value = State> {
    (
        -1.0f64..4.0,
        -2.0f64..2.0,
        -1.2f64..1.2,
        -3.0f64..3.0,
        -3.0f64..3.0,
    )
        .prop_map(|(x, x_dot, theta, theta_dot, phi)| State {
            x,
            x_dot,
            theta,
            theta_dot,
            phi,
        })
}

/// A smooth torque signal T(t) = Σ a_k sin(ω_k t + p_k) [N m], three terms with
/// |a_k| ≤ 4 N m and ω_k in [0.5, 12] rad/s.
#[derive(Clone, Copy, Debug)]
pub struct TorqueSignal {
    terms: [(f64, f64, f64); 3],
}

impl TorqueSignal {
    /// T(t) [N m].
    pub fn at(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|&(a, w, p)| a * (w * t + p).sin())
            .sum()
    }
}

/// A random [`TorqueSignal`].
pub fn torque_signal() -> impl Strategy<Value = TorqueSignal> {
    prop::array::uniform3((-4.0f64..4.0, 0.5f64..12.0, 0.0f64..std::f64::consts::TAU))
        .prop_map(|terms| TorqueSignal { terms })
}

/// Fourth-order central finite difference of `f` at `x` with step `h`.
pub fn central_difference(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (8.0 * (f(x + h) - f(x - h)) - (f(x + 2.0 * h) - f(x - 2.0 * h))) / (12.0 * h)
}

/// Runs a property over `cases` random inputs and reports the worst value of the measured
/// quantity (a drift, a residual, a relative error), failing (with proptest's shrinking)
/// as soon as one case exceeds `bound`. The report, `name: worst … (bound …) over N cases`,
/// shows with `cargo test -- --nocapture`; it is how the team quotes what was measured.
pub fn check_property<S: Strategy>(
    name: &str,
    cases: u32,
    strategy: S,
    bound: f64,
    measure: impl Fn(S::Value) -> Result<f64, TestCaseError>,
) -> f64 {
    use proptest::test_runner::{Config, TestRunner};
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let worst = std::cell::Cell::new(f64::NEG_INFINITY);
    let outcome = runner.run(&strategy, |input| {
        let value = measure(input)?;
        prop_assert!(
            value <= bound,
            "{name}: measured {value:e} exceeds the bound {bound:e}"
        );
        worst.set(worst.get().max(value));
        Ok(())
    });
    if let Err(e) = outcome {
        panic!("property `{name}` failed: {e}");
    }
    println!(
        "{name}: worst {:.3e} (bound {bound:.0e}) over {cases} cases",
        worst.get()
    );
    worst.get()
}
