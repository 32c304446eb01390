//! Equilibrium on a slope, (2.19) corrected: sin θ_e = (M + n_w m) r sin α / (M l),
//! T_e = (M + n_w m) g r sin α, and no equilibrium beyond |α| = asin(M l / ((M + n_w m) r)).

mod strategies;

use proptest::prelude::*;
use strategies::{check_property, params};
use twr_model::terrain::Incline;
use twr_model::{NoEquilibrium, Params, Robot, State, equilibrium, slope_limit};

/// The existence limit written out from MODEL.md §5, independent of the model code.
fn limit_of(p: &Params) -> f64 {
    let ratio = p.M * p.l / ((p.M + p.n_w as f64 * p.m) * p.r);
    ratio.min(1.0).asin()
}

/// At rest at (θ_e, 0, 0) with torque T_e the nonlinear model does not accelerate
/// (|ẍ|, |θ̈| < 1e-10), and θ_e, T_e are the corrected (2.19).
#[test]
fn equilibrium_is_a_fixed_point() {
    let inputs = (params(), -0.999f64..0.999, -5.0f64..5.0);
    check_property(
        "equilibrium: max |acceleration| at (theta_e, T_e)",
        256,
        inputs,
        1e-10,
        |(p, fraction, x)| {
            let alpha = fraction * limit_of(&p).min(1.4);
            let eq = equilibrium(&p, alpha).unwrap();
            let m_t = p.M + p.n_w as f64 * p.m;
            let expected = (m_t * p.r * alpha.sin() / (p.M * p.l)).asin();
            prop_assert!((eq.theta_e - expected).abs() <= 1e-12 * (1.0 + expected.abs()));
            prop_assert!(
                (eq.torque_e - m_t * p.g * p.r * alpha.sin()).abs()
                    <= 1e-12 * (1.0 + eq.torque_e.abs())
            );
            let robot = Robot::new(p, Incline::new(alpha).unwrap()).unwrap();
            let s = State {
                x,
                theta: eq.theta_e,
                ..State::default()
            };
            let a = robot.accelerations(&s, eq.torque_e);
            Ok(a.x_ddot.abs().max(a.theta_ddot.abs()))
        },
    );
}

proptest! {
    /// Beyond the limit there is no equilibrium, and the error says where the limit is.
    #[test]
    fn no_equilibrium_beyond_the_limit(p in params(), fraction in 0.001f64..0.999, sign in prop::bool::ANY) {
        let limit = limit_of(&p);
        prop_assume!(limit < 1.5);
        let magnitude = limit + fraction * (std::f64::consts::FRAC_PI_2 - limit);
        let alpha = if sign { magnitude } else { -magnitude };
        let err = equilibrium(&p, alpha).unwrap_err();
        prop_assert_eq!(err, NoEquilibrium { alpha, limit: slope_limit(&p) });
        prop_assert!((err.limit - limit).abs() < 1e-12);
    }

    /// The thesis' printed (2.19) with M + m instead of M + n_w m is not a fixed point
    /// when the robot has more than one wheel.
    #[test]
    fn thesis_mass_is_not_an_equilibrium(p in params(), fraction in 0.2f64..0.9) {
        prop_assume!(p.n_w >= 2);
        let alpha = fraction * limit_of(&p).min(1.4);
        let printed = ((p.M + p.m) * p.r * alpha.sin() / (p.M * p.l)).asin();
        let eq = equilibrium(&p, alpha).unwrap();
        let robot = Robot::new(p, Incline::new(alpha).unwrap()).unwrap();
        let s = State { theta: printed, ..State::default() };
        let a = robot.accelerations(&s, eq.torque_e);
        prop_assert!(a.theta_ddot.abs() > 1e-6, "{a:?}");
    }
}

#[test]
fn table_2_1_cannot_stand_on_the_thesis_ramps() {
    let p = Params::table_2_1();
    assert!((slope_limit(&p).to_degrees() - 6.23).abs() < 0.005);
    for deg in [10.0, 20.0, 30.0] {
        assert!(equilibrium(&p, f64::to_radians(deg)).is_err());
    }
}
