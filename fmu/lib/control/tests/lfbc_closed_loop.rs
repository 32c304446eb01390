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

/// Why the tangent-plane V1 cannot be kept non-increasing on curved ground by any law
/// (lfbc.rs): at the bump's steepest point (α' = 0, α'' ≠ 0) with z = 0, dV1/dt along the
/// true bump dynamics does not depend on the torque, and it is −k_d θ̇ Δ_n with
/// Δ_n = r α'' ẋ² / (ω² H): the rate measured by finite differences along the plant's own
/// equations (twr-model, independent of the law's algebra) against that value.
#[test]
fn on_the_bump_v1_is_not_a_control_lyapunov_function() {
    use twr_model::Terrain;
    use twr_model::terrain::Bump;
    let params = Params::chapter_4();
    let bump = Bump::thesis();
    let gains = LfbcGains::default();
    let law = LfbcLaw::new(params, gains, 1e9, 0.05).unwrap();
    // The steepest point on the way up: f'' = 0 between 1.0 and 1.5 m.
    let (mut lo, mut hi) = (1.0, 1.5);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if bump.profile(mid).d2f > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let x = 0.5 * (lo + hi);
    let profile = bump.profile(x);
    let alpha = profile.alpha();
    // α = atan f': α' = f''/(1 + f'²), zero here, and α'' = f'''/(1 + f'²) [1/m²].
    let alpha2 = profile.d3f / (1.0 + profile.df * profile.df);
    assert!((alpha.to_degrees() - 21.77).abs() < 0.01 && (alpha2 + 13.358).abs() < 0.001);
    let design = law.design(alpha).unwrap();
    let robot = Robot::new(params, bump).unwrap();
    let v_ref = 0.5;
    let measure = |y: &[f64; STATE_DIM]| Measurement {
        x_dot: y[1],
        theta: y[2],
        theta_dot: y[3],
        alpha: bump.profile(y[0]).alpha(),
        phi: y[4],
        v_ref,
    };
    // V1 with the construction at the local slope, as the tangent-plane law uses it.
    let v1 = |y: &[f64; STATE_DIM]| {
        let m = measure(y);
        law.terms(&law.design(m.alpha).unwrap(), &m).v1
    };
    // H(θ) = (J + M l r cos(θ+α))/D − G', D = r m_eff + M l cos(θ+α), G' = r ln(D/D_max).
    let p = params;
    let h_of = |theta: f64| {
        let c = (theta + alpha).cos();
        let d = p.r * p.m_eff() + p.M * p.l * c;
        let g1 = p.r * (d / (p.r * p.m_eff() + p.M * p.l)).ln();
        (p.J() + p.M * p.l * p.r * c) / d - g1
    };
    let mut measured = Vec::new();
    // Speeds below and above the reference: z = 0 then asks for pitch rates of both signs.
    for x_dot in [0.2, 0.8] {
        let theta = design.theta_e + 0.05;
        // z is affine in θ̇: put it at 0.
        let z_at = |theta_dot: f64| {
            let y = [x, x_dot, theta, theta_dot, 0.0];
            law.terms(&design, &measure(&y)).z
        };
        let theta_dot = -z_at(0.0) / (z_at(1.0) - z_at(0.0));
        let y = [x, x_dot, theta, theta_dot, 0.0];
        assert!(law.terms(&design, &measure(&y)).z.abs() < 1e-12);
        let rates: Vec<f64> = [-50.0, 0.0, 50.0]
            .iter()
            .map(|&torque| {
                let dy = robot.derivative(&y, torque);
                let e = 1e-6;
                let shift = |s: f64| std::array::from_fn(|i| y[i] + s * e * dy[i]);
                (v1(&shift(1.0)) - v1(&shift(-1.0))) / (2.0 * e)
            })
            .collect();
        let scale = rates[1].abs().max(1e-9);
        for r in &rates {
            assert!(
                (r - rates[1]).abs() < 1e-5 * scale + 1e-9,
                "torque moves dV1/dt at z = 0: {rates:?}"
            );
        }
        let w = design.omega;
        let delta_n = p.r * alpha2 * x_dot * x_dot / (w * w * h_of(theta));
        let predicted = -gains.kd * theta_dot * delta_n;
        assert!(
            (rates[1] - predicted).abs() < 1e-6 * predicted.abs(),
            "x_dot = {x_dot}: dV1/dt = {} against -k_d theta_dot Delta_n = {predicted}",
            rates[1]
        );
        measured.push(rates[1]);
    }
    // The values of lfbc.rs's text: it rises at the lower speed, falls at the higher.
    assert!((measured[0] - 0.0201).abs() < 1e-4, "{measured:?}");
    assert!((measured[1] + 0.3223).abs() < 1e-4, "{measured:?}");
}

/// The zero-set argument of lfbc.rs, for any law: V1 vanishes only at the local plane's
/// equilibrium, which moves with the slope, so a robot crossing the bump at v_ref ≠ 0
/// cannot stay on V1 = 0: the equilibrium of one point of the bump has V1 > 0 under the
/// construction of another.
#[test]
fn v1_s_zero_set_moves_with_the_slope() {
    use twr_model::Terrain;
    use twr_model::terrain::Bump;
    let params = Params::chapter_4();
    let bump = Bump::thesis();
    let law = LfbcLaw::new(params, LfbcGains::default(), 1e9, 0.05).unwrap();
    let v_ref = 0.5;
    let design_at = |x: f64| law.design(bump.profile(x).alpha()).unwrap();
    let v1 = |design, theta| {
        let m = Measurement {
            x_dot: v_ref,
            theta,
            theta_dot: 0.0,
            alpha: 0.0,
            phi: 0.0,
            v_ref,
        };
        law.terms(&design, &m).v1
    };
    for (x1, x2) in [(0.5, 1.24), (1.24, 2.0), (2.0, 2.76)] {
        let (d1, d2) = (design_at(x1), design_at(x2));
        let (theta1, theta2) = (d1.theta_e, d2.theta_e);
        assert!(v1(d1, theta1).abs() < 1e-12 && v1(d2, theta2).abs() < 1e-12);
        assert!((theta1 - theta2).abs() > 0.01, "{theta1} {theta2}");
        assert!(v1(d2, theta1) > 1e-4 && v1(d1, theta2) > 1e-4);
    }
}
