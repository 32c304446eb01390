//! LQR designs about slope equilibria: the baseline (3.1)-(3.3) and the gain schedule
//! (5.1), (6.2).

use crate::care::{CareError, lqr};
use crate::error::ControlError;
use crate::measurement::{Measurement, saturate_of};
use nalgebra::{Complex, DMatrix};
use std::fmt;
use twr_model::dual::Scalar;
use twr_model::{NoEquilibrium, Num, Params, linearize};

/// An LQR design about the equilibrium on one slope: u = −K X with
/// X = [∫(ẋ − v_ref) dt, ẋ − v_ref, θ − θ_e, θ̇] and u = T − T_e.
#[derive(Clone, Debug, PartialEq)]
pub struct LqrDesign {
    /// Design slope α \[rad\].
    pub alpha: f64,
    /// Equilibrium pitch θ_e \[rad\].
    pub theta_e: f64,
    /// Holding torque T_e [N m].
    pub torque_e: f64,
    /// Gains K1..K4 [N m/m, N m s/m, N m/rad, N m s/rad].
    pub k: [f64; 4],
    /// Eigenvalues of A − B K [1/s].
    pub closed_loop: Vec<Complex<f64>>,
}

/// Why an LQR design failed.
#[derive(Clone, Debug, PartialEq)]
pub enum DesignError {
    /// The design slope has no equilibrium.
    NoEquilibrium(NoEquilibrium),
    /// The Riccati equation could not be solved.
    Care(CareError),
    /// The robot's linearization admits no LQR design (not finite, or the torque cannot
    /// reach every state): the robot parameters are at fault, not the weights.
    Robot(String),
    /// A weight is not allowed.
    Weight {
        /// `Q1`..`Q4` or `R`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::NoEquilibrium(e) => e.fmt(f),
            DesignError::Care(e) => write!(f, "Riccati equation: {e}"),
            DesignError::Robot(why) => f.write_str(why),
            DesignError::Weight {
                name,
                value,
                requirement,
            } => write!(
                f,
                "parameter `{name}` = {}: must be {requirement}",
                Num(*value)
            ),
        }
    }
}

impl std::error::Error for DesignError {}

impl DesignError {
    /// The error of a controller whose design slope is the parameter `slope_parameter`.
    pub fn naming(self, slope_parameter: &'static str) -> ControlError {
        match self {
            DesignError::NoEquilibrium(error) => ControlError::NoEquilibrium {
                parameter: slope_parameter,
                error,
            },
            DesignError::Care(e) => ControlError::Riccati(e),
            DesignError::Robot(why) => ControlError::Linearization(why),
            DesignError::Weight {
                name,
                value,
                requirement,
            } => ControlError::Parameter {
                name,
                value,
                requirement,
            },
        }
    }
}

/// LQR weights: Q = diag(q), R = r.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// Diagonal of Q (≥ 0).
    pub q: [f64; 4],
    /// R (> 0).
    pub r: f64,
}

impl Weights {
    /// Q = I, R = 1 (the thesis' baseline, MODEL.md §8).
    pub const IDENTITY: Weights = Weights {
        q: [1.0; 4],
        r: 1.0,
    };
}

impl Default for Weights {
    /// Q = I, R = 1.
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// Below this, the smallest singular value of the column-normalised controllability
/// matrix [B, AB, A²B, A³B] counts as zero: some state is out of the torque's reach.
const UNCONTROLLABLE: f64 = 1e-10;

/// The linearization must be finite and controllable for any weights to work; otherwise
/// the robot parameters are at fault (a Riccati failure would blame the weights).
fn check_linearization(a: &DMatrix<f64>, b: &DMatrix<f64>, alpha: f64) -> Result<(), DesignError> {
    let at = || format!("the robot's linearization at alpha = {} rad", Num(alpha));
    if let Some((i, x)) = a
        .iter()
        .chain(b.iter())
        .enumerate()
        .find(|(_, x)| !x.is_finite())
    {
        let entry = if i < 16 {
            format!("A[{},{}]", i % 4 + 1, i / 4 + 1)
        } else {
            format!("B[{}]", i - 16 + 1)
        };
        return Err(DesignError::Robot(format!(
            "parameters `M`, `I_p`, `l`, `m`, `I`, `r`, `n_w`, `g`, `b`: {} has {entry} = {x}: the values are beyond what the model can compute with",
            at()
        )));
    }
    // The Krylov vectors B, AB, ... each normalised before the next product (the same
    // span, without overflow for the usual magnitudes).
    let n = a.nrows();
    let mut columns = DMatrix::zeros(n, n);
    let mut column = b.clone();
    for j in 0..n {
        let norm = column.norm();
        if norm > 0.0 {
            column /= norm;
        }
        columns.set_column(j, &column.column(0));
        column = a * &column;
    }
    if columns.iter().any(|x| !x.is_finite()) {
        return Err(DesignError::Robot(format!(
            "parameters `M`, `I_p`, `l`, `m`, `I`, `r`, `n_w`, `g`, `b`: {} overflows (entries up to {:e}): the values are beyond what the design can compute with",
            at(),
            a.amax()
        )));
    }
    let sv = columns.singular_values();
    let smallest = sv.iter().copied().fold(f64::INFINITY, f64::min);
    if smallest.is_nan() || smallest < UNCONTROLLABLE {
        return Err(DesignError::Robot(format!(
            "parameters `M`, `I_p`, `l`, `m`, `I`, `r`, `n_w`, `g`, `b`: {} is not controllable (the torque cannot move every state; smallest singular value {smallest:.1e} of the normalised controllability matrix): no LQR weights can stabilize this robot",
            at()
        )));
    }
    Ok(())
}

/// The LQR design about the equilibrium on slope `alpha` \[rad\] (at rest, v_ref = 0).
pub fn design(params: &Params, alpha: f64, weights: &Weights) -> Result<LqrDesign, DesignError> {
    const Q: [&str; 4] = ["Q1", "Q2", "Q3", "Q4"];
    for (name, &q) in Q.into_iter().zip(&weights.q) {
        if !(q.is_finite() && q >= 0.0) {
            return Err(DesignError::Weight {
                name,
                value: q,
                requirement: "finite and >= 0",
            });
        }
    }
    if !(weights.r.is_finite() && weights.r > 0.0) {
        return Err(DesignError::Weight {
            name: "R",
            value: weights.r,
            requirement: "finite and > 0",
        });
    }
    let lin = linearize(params, alpha, 0.0).map_err(DesignError::NoEquilibrium)?;
    let a = DMatrix::from_fn(4, 4, |i, j| lin.A[(i, j)]);
    let b = DMatrix::from_fn(4, 1, |i, _| lin.B[i]);
    check_linearization(&a, &b, alpha)?;
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&weights.q));
    let r = DMatrix::from_element(1, 1, weights.r);
    let solution = lqr(&a, &b, &q, &r).map_err(DesignError::Care)?;
    Ok(LqrDesign {
        alpha,
        theta_e: lin.point.theta_e,
        torque_e: lin.point.torque_e,
        k: [0, 1, 2, 3].map(|j| solution.k[(0, j)]),
        closed_loop: solution.closed_loop_eigenvalues,
    })
}

/// T = T_e − K X for gains `k`, equilibrium (θ_e, T_e), the integral of the speed error
/// `integral` \[m\] and measurement `m`, saturated at ±`t_max`.
pub fn state_feedback(
    k: &[f64; 4],
    theta_e: f64,
    torque_e: f64,
    integral: f64,
    m: &Measurement,
    t_max: f64,
) -> f64 {
    state_feedback_of(k, theta_e, torque_e, integral, m, t_max)
}

/// [`state_feedback`] over any [`Scalar`] (gains, equilibrium and measurement alike):
/// with dual numbers its exact directional derivative.
#[inline]
pub fn state_feedback_of<S: Scalar>(
    k: &[S; 4],
    theta_e: S,
    torque_e: S,
    integral: f64,
    m: &Measurement<S>,
    t_max: f64,
) -> S {
    let x = [
        S::constant(integral),
        m.x_dot - m.v_ref,
        m.theta - theta_e,
        m.theta_dot,
    ];
    // The order of f64's `Sum` (from −0.0), so that f64 results are bit-identical.
    let u = k
        .iter()
        .zip(x)
        .fold(S::constant(-0.0), |acc, (k, x)| acc + *k * x);
    saturate_of(torque_e - u, t_max)
}

/// LQR designs on a grid of slopes, interpolated linearly in α at run time.
#[derive(Clone, Debug, PartialEq)]
pub struct GainSchedule {
    points: Vec<LqrDesign>,
    excluded: Vec<(f64, String)>,
}

impl GainSchedule {
    /// Designs at α = `alpha_min`, `alpha_min + step`, … ≤ `alpha_max` \[rad\]. Grid points
    /// without an equilibrium (or whose design fails) are excluded and reported; at least
    /// one must remain.
    pub fn new(
        params: &Params,
        alpha_min: f64,
        alpha_max: f64,
        step: f64,
        weights: &Weights,
    ) -> Result<Self, ControlError> {
        if !(alpha_min.is_finite() && alpha_max.is_finite() && alpha_min <= alpha_max) {
            return Err(ControlError::GridBounds {
                alpha_min,
                alpha_max,
            });
        }
        if !(step.is_finite() && step > 0.0) || (alpha_max - alpha_min) / step > 10_000.0 {
            return Err(ControlError::Parameter {
                name: "alpha_step",
                value: step,
                requirement: "> 0 (at most 10000 grid points)",
            });
        }
        let n = ((alpha_max - alpha_min) / step + 1e-9).floor() as usize;
        let (mut points, mut excluded) = (Vec::new(), Vec::new());
        let mut last_error = None;
        for i in 0..=n {
            let alpha = alpha_min + step * i as f64;
            match design(params, alpha, weights) {
                Ok(d) => points.push(d),
                // A weight is wrong for every grid point alike: say so directly.
                Err(e @ DesignError::Weight { .. }) => return Err(e.naming("alpha_min")),
                Err(e) => {
                    excluded.push((alpha, e.to_string()));
                    last_error = Some(e);
                }
            }
        }
        match last_error {
            Some(e) if points.is_empty() => {
                Err(ControlError::EmptyGrid(Box::new(e.naming("alpha_min"))))
            }
            _ => Ok(GainSchedule { points, excluded }),
        }
    }

    /// The designs kept, by increasing α.
    pub fn points(&self) -> &[LqrDesign] {
        &self.points
    }

    /// The grid slopes excluded, with the reason.
    pub fn excluded(&self) -> &[(f64, String)] {
        &self.excluded
    }

    /// K, θ_e and T_e at slope `alpha`, interpolated linearly between the two neighbouring
    /// designs; held at the nearest end outside the grid (never extrapolated).
    pub fn at(&self, alpha: f64) -> ([f64; 4], f64, f64) {
        self.at_of(alpha)
    }

    /// [`GainSchedule::at`] over any [`Scalar`]: the derivative in α is the cell's slope
    /// (0 where the schedule is held, the right cell's at a grid point).
    pub fn at_of<S: Scalar>(&self, alpha: S) -> ([S; 4], S, S) {
        let pts = &self.points;
        let held = |d: &LqrDesign| {
            (
                d.k.map(S::constant),
                S::constant(d.theta_e),
                S::constant(d.torque_e),
            )
        };
        let i = pts.partition_point(|d| d.alpha <= alpha.value());
        if i == 0 || pts.len() == 1 {
            return held(&pts[0]);
        }
        if i == pts.len() {
            return held(&pts[pts.len() - 1]);
        }
        let (a, b) = (&pts[i - 1], &pts[i]);
        let w = (alpha - a.alpha) / (b.alpha - a.alpha);
        let lerp = |x: f64, y: f64| w * (y - x) + x;
        (
            [0, 1, 2, 3].map(|j| lerp(a.k[j], b.k[j])),
            lerp(a.theta_e, b.theta_e),
            lerp(a.torque_e, b.torque_e),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Robot parameters that no weights can design for are blamed, not the weights.
    #[test]
    fn a_bad_robot_blames_the_robot_not_the_weights() {
        let w = Weights::IDENTITY;
        let robot = |f: fn(&mut Params)| {
            let mut p = Params::table_2_1();
            f(&mut p);
            design(&p, 0.0, &w).unwrap_err().to_string()
        };
        let tiny_l = robot(|p| p.l = 1e-300);
        assert!(
            tiny_l.contains("`l`") && tiny_l.contains("not controllable"),
            "{tiny_l}"
        );
        assert!(!tiny_l.contains("Q1"), "{tiny_l}");
        let huge_m = robot(|p| p.M = 1e300);
        assert!(huge_m.contains("`M`") && !huge_m.contains("Q1"), "{huge_m}");
        let huge_b = robot(|p| p.b = 1e300);
        assert!(huge_b.contains("`b`") && !huge_b.contains("Q1"), "{huge_b}");
        // Weights at fault are still named.
        let bad_q = design(
            &Params::table_2_1(),
            0.0,
            &Weights {
                q: [1.0, -1.0, 1.0, 1.0],
                r: 1.0,
            },
        )
        .unwrap_err()
        .to_string();
        assert!(bad_q.contains("`Q2` = -1"), "{bad_q}");
        let short = design(
            &Params::table_2_1(),
            0.0,
            &Weights {
                q: [1.0; 4],
                r: -1e300,
            },
        )
        .unwrap_err()
        .to_string();
        assert!(short.contains("`R` = -1e300:"), "{short}");
    }
}
