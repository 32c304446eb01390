//! The gain schedule: equal to a direct design at grid points, continuous in α, and the
//! linearized closed loop Hurwitz between grid points; grid points without equilibrium
//! are excluded, not extrapolated.

mod strategies;

use nalgebra::{Matrix4, Vector4};
use strategies::check_property;
use twr_control::{GainSchedule, Weights, design};
use twr_model::{Params, linearize, slope_limit};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn schedule(p: &Params) -> GainSchedule {
    GainSchedule::new(p, -30.0 * DEG, 30.0 * DEG, 5.0 * DEG, &Weights::default()).unwrap()
}

#[test]
fn equals_a_direct_design_at_grid_points() {
    let p = Params::chapter_4();
    let s = schedule(&p);
    assert_eq!(
        s.points().len(),
        13,
        "chapter-4 stands on every slope up to 30 deg"
    );
    for point in s.points() {
        let direct = design(&p, point.alpha, &Weights::default()).unwrap();
        let (k, theta_e, torque_e) = s.at(point.alpha);
        assert_eq!(
            (k, theta_e, torque_e),
            (direct.k, direct.theta_e, direct.torque_e)
        );
    }
}

#[test]
fn table_2_1_excludes_the_slopes_it_cannot_stand_on() {
    let p = Params::table_2_1();
    let s = schedule(&p);
    let limit = slope_limit(&p);
    assert!(s.points().iter().all(|d| d.alpha.abs() < limit));
    assert_eq!(s.points().len(), 3, "only -5, 0, 5 deg are below 6.23 deg");
    assert_eq!(s.excluded().len(), 10);
    assert!(
        s.excluded()[0].1.contains("6.227 deg"),
        "{:?}",
        s.excluded()[0]
    );
    // Beyond the last feasible point the gains are held, not extrapolated.
    let last = s.points().last().unwrap().alpha;
    assert_eq!(s.at(20.0 * DEG), s.at(last));
}

#[test]
fn continuous_in_alpha_and_hurwitz_between_grid_points() {
    let p = Params::chapter_4();
    let s = schedule(&p);
    check_property(
        "gain schedule: max real part of closed-loop eigenvalues between grid points [1/s]",
        256,
        -29.9f64..29.9,
        -1e-6,
        |deg| {
            let alpha = deg * DEG;
            // Continuity: a step of 1e-7 rad moves the gains by O(1e-7).
            let (k, _, _) = s.at(alpha);
            let (k2, _, _) = s.at(alpha + 1e-7);
            let jump = k.iter().zip(k2).map(|(a, b)| (a - b).abs()).nan_max();
            let scale = k.iter().map(|v| v.abs()).nan_max();
            prop_assert!(jump <= 1e-5 * scale, "gain jump {jump} at {deg} deg");
            // The interpolated gains stabilize the linearization at α itself.
            let lin = linearize(&p, alpha, 0.0).unwrap();
            let closed: Matrix4<f64> = lin.A - lin.B * Vector4::from(k).transpose();
            let max_re = closed
                .complex_eigenvalues()
                .iter()
                .map(|z| z.re)
                .fold(f64::NEG_INFINITY, f64::max);
            Ok(max_re)
        },
    );
}

use proptest::prop_assert;
use twr_model::NanMax;
