//! The LFBC on the nonlinear plant (twr-model, Table 2-1, flat ground), controller
//! evaluated continuously: from rest at 10, 30, 57 and 85 degrees it brings |θ| below 1°
//! within about 3 s, with the peak torques of MODEL.md §8 (3.9, 11.9, 23.4, 36 N m).

use twr_control::{LfbcGains, LfbcLaw, Measurement};
use twr_model::dopri5::{Dopri5, Tolerance};
use twr_model::terrain::Flat;
use twr_model::{Params, Robot, STATE_DIM, State};

#[test]
fn recovers_from_large_pitch() {
    let p = Params::table_2_1();
    let lfbc = LfbcLaw::new(p, LfbcGains::default(), 1e6, 0.05).unwrap();
    let robot = Robot::new(p, Flat).unwrap();
    for (deg, expected_peak) in [(10.0f64, 3.9), (30.0, 11.9), (57.0, 23.4), (85.0, 36.0)] {
        let control = |y: &[f64; STATE_DIM]| {
            let m = Measurement {
                x_dot: y[1],
                theta: y[2],
                theta_dot: y[3],
                alpha: 0.0,
                phi: y[4],
                v_ref: 0.0,
            };
            lfbc.torque(&m).unwrap()
        };
        let mut f = |_t: f64, y: &[f64; STATE_DIM]| robot.derivative(y, control(y).torque);
        let mut y = State {
            theta: deg.to_radians(),
            ..State::default()
        }
        .to_array();
        let mut solver = Dopri5::new(Tolerance {
            rtol: 1e-10,
            atol: 1e-12,
        })
        .unwrap();
        let (mut peak, mut settle, mut t) = (0f64, f64::NAN, 0.0);
        let mut v1_prev = f64::INFINITY;
        let mut v1_rise = 0f64;
        for k in 1..=10_000 {
            let out = control(&y);
            peak = peak.max(out.torque.abs());
            v1_rise = v1_rise.max(out.terms.v1 - v1_prev);
            v1_prev = out.terms.v1;
            if y[2].abs() < 1f64.to_radians() && settle.is_nan() {
                settle = t;
            }
            if y[2].abs() >= 1f64.to_radians() {
                settle = f64::NAN;
            }
            let t1 = k as f64 * 1e-3;
            y = solver.integrate(&mut f, t, &y, t1).unwrap();
            t = t1;
        }
        println!(
            "theta0 = {deg} deg: peak |T| = {peak:.3} N m, |theta| < 1 deg from t = {settle:.3} s, final x = {:.3} m, x_dot = {:.2e}, max V1 rise between samples {v1_rise:.2e}",
            y[0], y[1]
        );
        assert!(
            (peak - expected_peak).abs() <= 0.02 * expected_peak,
            "peak |T| {peak} vs {expected_peak}"
        );
        assert!(settle <= 3.0, "|theta| < 1 deg only from {settle} s");
        assert!(v1_rise <= 0.0, "V1 rose by {v1_rise}");
    }
}
