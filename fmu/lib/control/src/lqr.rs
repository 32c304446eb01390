//! LQR designs about slope equilibria: the baseline (3.1)-(3.3) and the gain schedule
//! (5.1), (6.2).

use crate::care::{CareError, lqr};
use crate::error::ControlError;
use crate::measurement::{Measurement, saturate};
use nalgebra::{Complex, DMatrix};
use std::fmt;
use twr_model::{NoEquilibrium, Params, linearize};

/// An LQR design about the equilibrium on one slope: u = −K X with
/// X = [∫(ẋ − v_ref) dt, ẋ − v_ref, θ − θ_e, θ̇] and u = T − T_e.
#[derive(Clone, Debug, PartialEq)]
pub struct LqrDesign {
    /// Design slope α [rad].
    pub alpha: f64,
    /// Equilibrium pitch θ_e [rad].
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
            DesignError::Weight {
                name,
                value,
                requirement,
            } => write!(f, "parameter `{name}` = {value}: must be {requirement}"),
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

/// The LQR design about the equilibrium on slope `alpha` [rad] (at rest, v_ref = 0).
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
/// `integral` [m] and measurement `m`, saturated at ±`t_max`.
pub fn state_feedback(
    k: &[f64; 4],
    theta_e: f64,
    torque_e: f64,
    integral: f64,
    m: &Measurement,
    t_max: f64,
) -> f64 {
    let x = [integral, m.x_dot - m.v_ref, m.theta - theta_e, m.theta_dot];
    let u: f64 = k.iter().zip(x).map(|(k, x)| k * x).sum();
    saturate(torque_e - u, t_max)
}

/// LQR designs on a grid of slopes, interpolated linearly in α at run time.
#[derive(Clone, Debug, PartialEq)]
pub struct GainSchedule {
    points: Vec<LqrDesign>,
    excluded: Vec<(f64, String)>,
}

impl GainSchedule {
    /// Designs at α = `alpha_min`, `alpha_min + step`, … ≤ `alpha_max` [rad]. Grid points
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
        let pts = &self.points;
        let i = pts.partition_point(|d| d.alpha <= alpha);
        if i == 0 || pts.len() == 1 {
            let d = &pts[0];
            return (d.k, d.theta_e, d.torque_e);
        }
        if i == pts.len() {
            let d = &pts[pts.len() - 1];
            return (d.k, d.theta_e, d.torque_e);
        }
        let (a, b) = (&pts[i - 1], &pts[i]);
        let w = (alpha - a.alpha) / (b.alpha - a.alpha);
        let lerp = |x: f64, y: f64| x + w * (y - x);
        (
            [0, 1, 2, 3].map(|j| lerp(a.k[j], b.k[j])),
            lerp(a.theta_e, b.theta_e),
            lerp(a.torque_e, b.torque_e),
        )
    }
}
