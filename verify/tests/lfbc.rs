//! The corrected LFBC (MODEL.md §8) on the nonlinear plant: along closed-loop trajectories
//! from random initial states in the guaranteed region, V1 never increases (beyond
//! round-off) while the state is in the law's domain; and the region is invariant.

mod strategies;

use proptest::prelude::*;
use strategies::check_property;
use twr_control::{LfbcGains, LfbcLaw, Measurement};
use twr_model::dopri5::{Dopri5, Tolerance};
use twr_model::terrain::Incline;
use twr_model::{Params, Robot, STATE_DIM, State};

fn measurement(y: &[f64; STATE_DIM], alpha: f64) -> Measurement {
    Measurement {
        x_dot: y[1],
        theta: y[2],
        theta_dot: y[3],
        alpha,
        phi: y[4],
        v_ref: 0.0,
    }
}

/// Integrates the closed loop (controller inside the right-hand side: continuous time)
/// for 4 s and returns the largest increase of V1 between accepted steps, relative to V1(0).
fn largest_v1_rise(
    params: Params,
    alpha: f64,
    theta: f64,
    theta_dot: f64,
    x_dot: f64,
) -> Result<f64, TestCaseError> {
    let lfbc = LfbcLaw::new(params, LfbcGains::default(), 1e9, 1e-3).unwrap();
    let region = lfbc.region(alpha).unwrap();
    let design = lfbc.design(alpha).unwrap();
    let robot = Robot::new(params, Incline::new(alpha).unwrap()).unwrap();
    let y0 = State {
        x_dot,
        theta: design.theta_e + theta,
        theta_dot,
        ..State::default()
    }
    .to_array();
    let v1_0 = lfbc.torque_with(&design, &measurement(&y0, alpha)).terms.v1;
    // Only states inside the guaranteed region are drawn.
    prop_assume!(v1_0 < region.level);
    let mut f = |_t: f64, y: &[f64; STATE_DIM]| {
        robot.derivative(y, lfbc.torque_with(&design, &measurement(y, alpha)).torque)
    };
    let mut solver = Dopri5::new(Tolerance {
        rtol: 1e-11,
        atol: 1e-13,
    })
    .unwrap();
    let (mut prev, mut rise) = (v1_0, 0f64);
    let mut inside = true;
    solver
        .integrate_observed(&mut f, 0.0, &y0, 4.0, |_, _, _, y: &[f64; STATE_DIM], _| {
            let out = lfbc.torque_with(&design, &measurement(y, alpha));
            inside &= out.terms.margin > 0.0 && y[2] > region.theta_min && y[2] < region.theta_max;
            rise = rise.max(out.terms.v1 - prev);
            prev = out.terms.v1;
            None
        })
        .unwrap();
    prop_assert!(inside, "the trajectory left the guaranteed region");
    Ok(rise / v1_0.max(1e-12))
}

#[test]
fn v1_never_increases_on_flat_ground_table_2_1() {
    let inputs = (-1.4f64..1.4, -2.0f64..2.0, -1.0f64..1.0);
    check_property(
        "LFBC V1 rise, flat, Table 2-1 (relative to V1(0))",
        64,
        inputs,
        1e-9,
        |(theta, theta_dot, x_dot)| {
            largest_v1_rise(Params::table_2_1(), 0.0, theta, theta_dot, x_dot)
        },
    );
}

#[test]
fn v1_never_increases_on_a_10_degree_slope_chapter_4() {
    let inputs = (-0.8f64..0.8, -2.0f64..2.0, -1.0f64..1.0);
    check_property(
        "LFBC V1 rise, 10 deg slope, chapter-4 (relative to V1(0))",
        64,
        inputs,
        1e-9,
        |(theta, theta_dot, x_dot)| {
            largest_v1_rise(
                Params::chapter_4(),
                10f64.to_radians(),
                theta,
                theta_dot,
                x_dot,
            )
        },
    );
}

#[test]
fn guaranteed_regions() {
    for (name, p, alpha) in [
        ("Table 2-1, flat", Params::table_2_1(), 0.0),
        ("chapter-4, 10 deg", Params::chapter_4(), 10f64.to_radians()),
    ] {
        let lfbc = LfbcLaw::new(p, LfbcGains::default(), 1e9, 1e-3).unwrap();
        let r = lfbc.region(alpha).unwrap();
        println!(
            "{name}: theta in ({:.4}, {:.4}) rad, V1 < {:.4}",
            r.theta_min, r.theta_max, r.level
        );
        assert!(r.theta_min < 0.0 && r.theta_max > 0.0 && r.level > 0.0);
    }
}

/// k1 ≤ 1 is refused: the law's domain k1 b_n² > 1 would not contain the equilibrium.
#[test]
fn k1_at_most_one_is_refused() {
    let gains = LfbcGains {
        k1: 1.0,
        ..LfbcGains::default()
    };
    let err = LfbcLaw::new(Params::table_2_1(), gains, 1e9, 1e-3).unwrap_err();
    assert!(err.to_string().contains("k1"), "{err}");
}
