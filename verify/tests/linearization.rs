//! The analytic linearization (MODEL.md §6) against finite differences of the nonlinear
//! model, and the corrected closed form (2.21).

mod strategies;

use nalgebra::{Matrix4, Vector4};
use proptest::prelude::*;
use strategies::{central_difference, check_property, params, params_with_friction};
use twr_model::NanMax;
use twr_model::terrain::Incline;
use twr_model::{Params, Robot, State, horizontal_closed_form, linearize, slope_limit};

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

/// Largest entry error relative to the largest entry of its row, over A and B.
#[allow(non_snake_case)]
fn mismatch(A1: &Matrix4<f64>, B1: &Vector4<f64>, A2: &Matrix4<f64>, B2: &Vector4<f64>) -> f64 {
    let row_error = |a: &[f64], n: &[f64]| {
        let scale = a.iter().map(|v| v.abs()).nan_max().max(1e-300);
        a.iter()
            .zip(n)
            .map(|(a, n)| (a - n).abs() / scale)
            .nan_max()
    };
    let rows = (0..4).map(|i| {
        let a: Vec<f64> = A1.row(i).iter().copied().collect();
        let n: Vec<f64> = A2.row(i).iter().copied().collect();
        row_error(&a, &n)
    });
    rows.fold(row_error(B1.as_slice(), B2.as_slice()), f64::max)
}

/// Analytic A, B equal finite differences of the nonlinear model at random slope
/// equilibria and speeds, with friction; the operating point is a steady roll.
#[test]
#[allow(non_snake_case)]
fn analytic_matches_finite_differences() {
    let inputs = (params_with_friction(), -0.95f64..0.95, -3.0f64..3.0);
    check_property(
        "linearization vs finite differences (row-relative)",
        256,
        inputs,
        1e-6,
        |(p, fraction, v_ref)| {
            let alpha = fraction * slope_limit(&p).min(0.6);
            let lin = linearize(&p, alpha, v_ref).unwrap();
            let robot = Robot::new(p, Incline::new(alpha).unwrap()).unwrap();
            let steady = State {
                x_dot: v_ref,
                theta: lin.point.theta_e,
                ..State::default()
            };
            let a = robot.accelerations(&steady, lin.point.torque_e);
            prop_assert!(
                a.x_ddot.abs() < 1e-10 && a.theta_ddot.abs() < 1e-10,
                "{a:?}"
            );
            let (A, B) = finite_difference(p, alpha, v_ref);
            Ok(mismatch(&lin.A, &lin.B, &A, &B))
        },
    );
}

/// On horizontal ground without friction the linearization is the corrected (2.21).
#[test]
#[allow(non_snake_case)]
fn horizontal_is_corrected_2_21() {
    let inputs = (params(), -3.0f64..3.0);
    check_property(
        "horizontal linearization vs closed form (2.21)",
        256,
        inputs,
        1e-12,
        |(p, v_ref)| {
            let lin = linearize(&p, 0.0, v_ref).unwrap();
            let (A, B) = horizontal_closed_form(&p);
            let (A_fd, B_fd) = finite_difference(p, 0.0, v_ref);
            prop_assert!(mismatch(&A, &B, &A_fd, &B_fd) <= 1e-6);
            Ok(mismatch(&lin.A, &lin.B, &A, &B))
        },
    );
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
