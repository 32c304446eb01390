//! When a point counts as converged, and the verdicts a point can get.

use std::fmt;
use std::str::FromStr;

use anyhow::{Result, anyhow};
use plotters::style::{RGBColor, WHITE};

/// The success criterion of a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Criterion {
    /// Simulated time at most [s].
    pub horizon: f64,
    /// Pitch-error tolerance |θ − θ_e(α)| [rad].
    pub tol_theta: f64,
    /// Pitch-rate tolerance |θ̇| [rad/s].
    pub tol_rate: f64,
    /// How long both must hold without a break [s].
    pub hold: f64,
}

impl Default for Criterion {
    /// 10 s horizon, 1°, 0.05 rad/s, held 1 s.
    fn default() -> Self {
        Criterion {
            horizon: 10.0,
            tol_theta: 1f64.to_radians(),
            tol_rate: 0.05,
            hold: 1.0,
        }
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "converged: within {} s, |theta - theta_e(alpha)| < {} deg and |theta_dot| < {} rad/s \
             held continuously for {} s, never fallen, lifted or slipping",
            self.horizon,
            self.tol_theta.to_degrees(),
            self.tol_rate,
            self.hold
        )
    }
}

/// The outcome of one grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// The criterion held for `hold` seconds.
    Converged,
    /// The body reached the ground.
    Fell,
    /// The wheels lifted off (N ≤ 0).
    Lifted,
    /// Friction could not hold (|F_t| > μ N).
    Slipped,
    /// None of the above within the horizon.
    NotConverged,
    /// No equilibrium (slope), or the controller refused the design; not simulated.
    Infeasible,
}

impl Verdict {
    /// All verdicts, in legend order.
    pub const ALL: [Verdict; 6] = [
        Verdict::Converged,
        Verdict::Fell,
        Verdict::Lifted,
        Verdict::Slipped,
        Verdict::NotConverged,
        Verdict::Infeasible,
    ];

    /// The CSV word.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Converged => "converged",
            Verdict::Fell => "fell",
            Verdict::Lifted => "lifted",
            Verdict::Slipped => "slipped",
            Verdict::NotConverged => "not-converged",
            Verdict::Infeasible => "infeasible",
        }
    }

    pub(super) fn color(self) -> RGBColor {
        match self {
            Verdict::Converged => RGBColor(46, 160, 67),
            Verdict::Fell => RGBColor(214, 39, 40),
            Verdict::Lifted | Verdict::Slipped => RGBColor(255, 140, 0),
            Verdict::NotConverged => RGBColor(150, 150, 150),
            Verdict::Infeasible => WHITE,
        }
    }
}

impl FromStr for Verdict {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> Result<Self> {
        Verdict::ALL
            .into_iter()
            .find(|v| v.as_str() == s)
            .ok_or_else(|| anyhow!("unknown verdict \"{s}\""))
    }
}
