//! Equilibrium on a slope: (2.19), corrected (MODEL.md §5).

use crate::params::Params;
use std::fmt;

/// The robot at rest on a plane of slope α.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium {
    /// The slope α \[rad\] (> 0 uphill toward +x).
    pub alpha: f64,
    /// Equilibrium pitch θ_e \[rad\], the upright branch (|θ_e| < π/2):
    /// sin θ_e = M_t r sin α / (M l).
    pub theta_e: f64,
    /// Holding torque T_e = M_t g r sin α [N m].
    pub torque_e: f64,
}

/// A slope too steep for the robot to stand on: the body cannot lean far enough forward
/// to balance the holding torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoEquilibrium {
    /// The requested slope α \[rad\].
    pub alpha: f64,
    /// The largest |α| with an equilibrium, asin(M l / (M_t r)) \[rad\].
    pub limit: f64,
}

impl fmt::Display for NoEquilibrium {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "no equilibrium on a slope of {:.3} deg: this robot can stand only on slopes with |alpha| < {:.3} deg = asin(M l / ((M + n_w m) r))",
            self.alpha.to_degrees(),
            self.limit.to_degrees()
        )
    }
}

impl std::error::Error for NoEquilibrium {}

/// The steepest slope |α| \[rad\] on which the robot has an equilibrium,
/// asin(M l / (M_t r)), or π/2 if M l ≥ M_t r.
pub fn slope_limit(p: &Params) -> f64 {
    (p.M * p.l / (p.M_t() * p.r)).min(1.0).asin()
}

/// Equilibrium pitch and holding torque at rest on a plane of slope `alpha` \[rad\].
/// (The thesis' (2.19) uses M + m for M + n_w m, and α_thesis = −α.)
pub fn equilibrium(p: &Params, alpha: f64) -> Result<Equilibrium, NoEquilibrium> {
    let limit = slope_limit(p);
    let sin_theta = p.M_t() * p.r * alpha.sin() / (p.M * p.l);
    if !(alpha.abs() < std::f64::consts::FRAC_PI_2 && sin_theta.abs() < 1.0) {
        return Err(NoEquilibrium { alpha, limit });
    }
    Ok(Equilibrium {
        alpha,
        theta_e: sin_theta.asin(),
        torque_e: p.M_t() * p.g * p.r * alpha.sin(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn table_2_1_slope_limit_is_6_23_degrees() {
        assert_relative_eq!(
            slope_limit(&Params::table_2_1()).to_degrees(),
            6.227,
            epsilon = 5e-4
        );
        let e = equilibrium(&Params::table_2_1(), 10f64.to_radians()).unwrap_err();
        assert!(e.to_string().contains("6.227 deg"), "{e}");
    }

    #[test]
    fn chapter_4_stands_on_the_thesis_ramps() {
        let p = Params::chapter_4();
        for deg in [10.0, 20.0, 30.0] {
            let e = equilibrium(&p, f64::to_radians(deg)).unwrap();
            assert!(e.theta_e > 0.0 && e.torque_e > 0.0);
        }
    }
}
