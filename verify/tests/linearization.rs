//! The analytic linearization (MODEL.md §6) against finite differences of the nonlinear
//! model, and the corrected closed form (2.21).

use nalgebra::{Matrix4, Vector4};
use proptest::prelude::*;
use twr_model::terrain::Incline;
use twr_model::{Params, Robot, State, horizontal_closed_form, linearize, slope_limit};
use twr_verify::{central_difference, params, params_with_friction};

/// A and B by finite differences of [ẋ, ẍ, θ̇, θ̈] in (ẋ, θ, θ̇) and T.
#[allow(non_snake_case)]
fn finite_difference(p: Params, alpha: f64, v_ref: f64) -> (Matrix4<f64>, Vector4<f64>) {
    let lin = linearize(&p, alpha, v_ref).unwrap();
    let robot = Robot::new(p, Incline::new(alpha).unwrap()).unwrap();
    let op = State {
        x: 0.3,
        x_dot: v_ref,
        theta: lin.point.theta_e,
        ..State::default()
    };
    let torque = lin.point.torque_e;
    let rhs = |s: State, t: f64| {
        let a = robot.accelerations(&s, t);
        [a.x_ddot, a.theta_ddot]
    };
    let mut A = Matrix4::zeros();
    A[(0, 1)] = 1.0;
    A[(2, 3)] = 1.0;
    let h = 1e-4;
    for (col, perturb) in [
        (
            1,
            (|s: &mut State, d: f64| s.x_dot += d) as fn(&mut State, f64),
        ),
        (2, |s: &mut State, d: f64| s.theta += d),
        (3, |s: &mut State, d: f64| s.theta_dot += d),
    ] {
        for (row, k) in [(1, 0), (3, 1)] {
            A[(row, col)] = central_difference(
                |d| {
                    let mut s = op;
                    perturb(&mut s, d);
                    rhs(s, torque)[k]
                },
                0.0,
                h,
            );
        }
    }
    let b = |k: usize| central_difference(|d| rhs(op, torque + d)[k], 0.0, 1e-2);
    (A, Vector4::new(0.0, b(0), 0.0, b(1)))
}

/// Largest entry error relative to the largest entry of its row.
fn row_relative_error(analytic: &[f64], numeric: &[f64]) -> f64 {
    let scale = analytic
        .iter()
        .fold(0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    analytic
        .iter()
        .zip(numeric)
        .map(|(a, n)| (a - n).abs() / scale)
        .fold(0.0, f64::max)
}

#[allow(non_snake_case)]
fn assert_matches(
    lin_A: &Matrix4<f64>,
    lin_B: &Vector4<f64>,
    A: &Matrix4<f64>,
    B: &Vector4<f64>,
    tol: f64,
) -> Result<(), TestCaseError> {
    for row in 0..4 {
        let a: Vec<f64> = lin_A.row(row).iter().copied().collect();
        let n: Vec<f64> = A.row(row).iter().copied().collect();
        let e = row_relative_error(&a, &n);
        prop_assert!(e <= tol, "row {row}: {a:?} vs {n:?} ({e:e})");
    }
    let e = row_relative_error(lin_B.as_slice(), B.as_slice());
    prop_assert!(e <= tol, "B: {lin_B:?} vs {B:?} ({e:e})");
    Ok(())
}

proptest! {
    /// Analytic A, B equal finite differences of the nonlinear model at random slope
    /// equilibria and speeds, with friction.
    #[test]
    #[allow(non_snake_case)]
    fn analytic_matches_finite_differences(p in params_with_friction(), fraction in -0.95f64..0.95, v_ref in -3.0f64..3.0) {
        let alpha = fraction * slope_limit(&p).min(0.6);
        let lin = linearize(&p, alpha, v_ref).unwrap();
        let (A, B) = finite_difference(p, alpha, v_ref);
        assert_matches(&lin.A, &lin.B, &A, &B, 1e-6)?;
        // The operating point is a steady roll of the nonlinear model.
        let robot = Robot::new(p, Incline::new(alpha).unwrap()).unwrap();
        let a = robot.accelerations(&State { x_dot: v_ref, theta: lin.point.theta_e, ..State::default() }, lin.point.torque_e);
        prop_assert!(a.x_ddot.abs() < 1e-10 && a.theta_ddot.abs() < 1e-10, "{a:?}");
    }

    /// On horizontal ground without friction the linearization is the corrected (2.21).
    #[test]
    #[allow(non_snake_case)]
    fn horizontal_is_corrected_2_21(p in params(), v_ref in -3.0f64..3.0) {
        let lin = linearize(&p, 0.0, v_ref).unwrap();
        let (A, B) = horizontal_closed_form(&p);
        assert_matches(&lin.A, &lin.B, &A, &B, 1e-12)?;
        let (A_fd, B_fd) = finite_difference(p, 0.0, v_ref);
        assert_matches(&A, &B, &A_fd, &B_fd, 1e-6)?;
    }
}

/// The thesis prints A[3,2] = g (c M0 r + M I)/(ab − c²) = 81.52 for Table 2-1; the model's
/// value, by finite differences of the nonlinear equations, is g M l b/(ab − c²) = 17.93.
#[test]
#[allow(non_snake_case)]
fn printed_a32_is_not_the_models() {
    let p = Params::table_2_1();
    let n_w = p.n_w as f64;
    let (a, b, c) = (p.J(), p.M_t() * p.r * p.r + n_w * p.I, p.M * p.l * p.r);
    let printed = p.g * (c * p.M_t() * p.r + p.M * n_w * p.I) / (a * b - c * c);
    assert!(
        (printed - 81.52).abs() < 0.005,
        "printed formula gives {printed}"
    );
    let (A, _) = finite_difference(p, 0.0, 0.0);
    assert!(
        (A[(3, 2)] - 17.926669).abs() < 1e-5,
        "model gives {}",
        A[(3, 2)]
    );
    assert!((A[(3, 2)] - printed).abs() > 60.0);
}
