//! Linearization about a steady roll on a slope: (2.21), corrected (MODEL.md §6).

use crate::equilibrium::{NoEquilibrium, equilibrium};
use crate::params::Params;
use nalgebra::{Matrix4, Vector4};

/// Where a linearization is taken: rolling at ẋ = v_ref on a plane of slope α, with
/// θ = θ_e and θ̇ = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Slope α \[rad\].
    pub alpha: f64,
    /// Speed ẋ = v_ref [m/s] (horizontal rate of the contact point).
    pub v_ref: f64,
    /// Equilibrium pitch θ_e \[rad\] (independent of speed).
    pub theta_e: f64,
    /// Motor torque that holds the roll, T_e = M_t g r sin α + b σ v_ref / r [N m].
    pub torque_e: f64,
}

/// X' = A X + B u with X = [∫(ẋ − v_ref) dt, ẋ − v_ref, θ − θ_e, θ̇] and u = T − T_e.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearization {
    /// The operating point.
    pub point: OperatingPoint,
    /// State matrix A.
    pub A: Matrix4<f64>,
    /// Input matrix B [per N m].
    pub B: Vector4<f64>,
}

/// Linearizes the nonlinear model of MODEL.md §4 about a steady roll at `v_ref` [m/s] on
/// a plane of slope `alpha` \[rad\], analytically: at the operating point R1 = R2 = 0, so
/// only the derivatives of R1, R2 survive.
#[allow(non_snake_case)]
pub fn linearize(p: &Params, alpha: f64, v_ref: f64) -> Result<Linearization, NoEquilibrium> {
    let eq = equilibrium(p, alpha)?;
    let (M_t, m_eff, J, Ml) = (p.M_t(), p.m_eff(), p.J(), p.M * p.l);
    let sigma = 1.0 / alpha.cos();
    let c = (eq.theta_e + alpha).cos();
    let det = m_eff * J - (Ml * c) * (Ml * c);
    // dẍ = (ẇ-row · dτ − Ml c · M g l cos θ_e dθ)/(σ D), dθ̈ likewise, dτ = du − b dφ̇ + b dθ̇.
    let wheel_gain = (J / p.r + Ml * c) / (sigma * det);
    let pitch_gain = -(m_eff + Ml * c / p.r) / det;
    let gravity = Ml * p.g * eq.theta_e.cos();
    let dtau_dxdot = -p.b * sigma / p.r;
    let dtau_dthetadot = p.b;
    #[rustfmt::skip]
    let A = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        0.0, wheel_gain * dtau_dxdot, -Ml * c * gravity / (sigma * det), wheel_gain * dtau_dthetadot,
        0.0, 0.0, 0.0, 1.0,
        0.0, pitch_gain * dtau_dxdot, m_eff * gravity / det, pitch_gain * dtau_dthetadot,
    );
    Ok(Linearization {
        point: OperatingPoint {
            alpha,
            v_ref,
            theta_e: eq.theta_e,
            torque_e: M_t * p.g * p.r * alpha.sin() + p.b * sigma * v_ref / p.r,
        },
        A,
        B: Vector4::new(0.0, wheel_gain, 0.0, pitch_gain),
    })
}

/// The corrected (2.21) on horizontal ground with b = 0, in the thesis' closed form with
/// wheel totals a = J, b = M_t r² + n_w I, c = M l r. Returns (A, B).
#[allow(non_snake_case)]
pub fn horizontal_closed_form(p: &Params) -> (Matrix4<f64>, Vector4<f64>) {
    let a = p.J();
    let b = p.M_t() * p.r * p.r + p.wheels() * p.I;
    let c = p.M * p.l * p.r;
    let det = a * b - c * c;
    #[rustfmt::skip]
    let A = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, -c * c * p.g / det, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, p.g * p.M * p.l * b / det, 0.0,
    );
    let B = Vector4::new(0.0, p.r * (a + c) / det, 0.0, -(b + c) / det);
    (A, B)
}

#[cfg(test)]
#[allow(non_snake_case)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn table_2_1_numbers_of_model_md() {
        let (A, B) = horizontal_closed_form(&Params::table_2_1());
        assert_abs_diff_eq!(A[(1, 2)], -0.347890, epsilon = 5e-7);
        assert_abs_diff_eq!(A[(3, 2)], 17.926669, epsilon = 5e-7);
        assert_abs_diff_eq!(B[1], 0.133707, epsilon = 5e-7);
        assert_abs_diff_eq!(B[3], -1.946046, epsilon = 5e-7);
        let mut poles: Vec<f64> = A.complex_eigenvalues().iter().map(|z| z.re).collect();
        poles.sort_by(f64::total_cmp);
        assert_abs_diff_eq!(poles[0], -4.2340, epsilon = 5e-5);
        assert_abs_diff_eq!(poles[3], 4.2340, epsilon = 5e-5);
        assert_abs_diff_eq!(poles[1], 0.0, epsilon = 1e-12);
    }

    #[test]
    fn analytic_matches_closed_form_on_flat_ground() {
        let p = Params::table_2_1();
        let lin = linearize(&p, 0.0, 1.0).unwrap();
        let (A, B) = horizontal_closed_form(&p);
        assert_abs_diff_eq!(lin.A, A, epsilon = 1e-12);
        assert_abs_diff_eq!(lin.B, B, epsilon = 1e-12);
    }
}
