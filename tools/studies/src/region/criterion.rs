//! When a point counts as converged, and the verdicts a point can get.

use std::fmt;
use std::str::FromStr;

use anyhow::{Result, anyhow};
use plotters::style::{RGBColor, WHITE};

/// What counts as success.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The pitch settles: |θ − θ_e(α)| and |θ̇| inside their tolerances.
    Pitch,
    /// The pitch settles and the speed too: also |ẋ − v_ref| < tol_speed.
    Full,
    /// Only the certified set counts: the trajectory enters it (a proof with `prove`).
    Certified,
}

impl Kind {
    /// The option words, in order.
    pub const NAMES: [&'static str; 3] = ["pitch", "full", "certified"];

    /// The option word.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Pitch => "pitch",
            Kind::Full => "full",
            Kind::Certified => "certified",
        }
    }
}

impl FromStr for Kind {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> Result<Self> {
        match s {
            "pitch" => Ok(Kind::Pitch),
            "full" => Ok(Kind::Full),
            "certified" => Ok(Kind::Certified),
            _ => Err(anyhow!(
                "unknown criterion \"{s}\": choose one of {}",
                Kind::NAMES.join(", ")
            )),
        }
    }
}

/// The success criterion of a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Criterion {
    /// What counts as success.
    pub kind: Kind,
    /// Simulated time at most \[s\].
    pub horizon: f64,
    /// Pitch-error tolerance |θ − θ_e(α)| \[rad\].
    pub tol_theta: f64,
    /// Pitch-rate tolerance |θ̇| [rad/s].
    pub tol_rate: f64,
    /// Speed tolerance |ẋ − v_ref| [m/s] (criterion `full`).
    pub tol_speed: f64,
    /// How long the tolerances must hold without a break \[s\]; 0: checked once, at the end
    /// of the horizon.
    pub hold: f64,
    /// A point whose trajectory enters the certified set stops there as "certified".
    pub certified_stop: bool,
    /// The certified set is proven by interval arithmetic (`twr_control::proof`, seconds
    /// per set) and only the proven level counts; else the sampled estimate.
    pub prove: bool,
}

/// The criterion as `twr region`'s options give it (the pitch tolerance in degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CriterionOptions {
    /// What counts as success.
    pub kind: Kind,
    /// Horizon \[s\].
    pub horizon: f64,
    /// Pitch tolerance \[deg\].
    pub tol_theta_deg: f64,
    /// Pitch-rate tolerance [rad/s].
    pub tol_rate: f64,
    /// Speed tolerance [m/s] (criterion full).
    pub tol_speed: f64,
    /// Hold time \[s\]; 0 = checked at the end of the horizon.
    pub hold: f64,
    /// The certified early stop.
    pub certified_stop: bool,
    /// Prove the certified set (see [`Criterion::prove`]).
    pub prove: bool,
}

impl CriterionOptions {
    /// The criterion (tolerances in SI units).
    pub fn criterion(&self) -> Criterion {
        Criterion {
            kind: self.kind,
            horizon: self.horizon,
            tol_theta: self.tol_theta_deg.to_radians(),
            tol_rate: self.tol_rate,
            tol_speed: self.tol_speed,
            hold: self.hold,
            certified_stop: self.certified_stop,
            prove: self.prove,
        }
    }
}

impl Default for Criterion {
    /// Pitch, 10 s horizon, 1°, 0.05 rad/s, (0.05 m/s), held 1 s, certified stop on.
    fn default() -> Self {
        Criterion {
            kind: Kind::Pitch,
            horizon: 10.0,
            tol_theta: 1f64.to_radians(),
            tol_rate: 0.05,
            tol_speed: 0.05,
            hold: 1.0,
            certified_stop: true,
            prove: false,
        }
    }
}

impl Criterion {
    /// Whether the tolerance box holds at a sample.
    pub fn in_box(&self, theta_error: f64, theta_dot: f64, speed_error: f64) -> bool {
        theta_error.abs() < self.tol_theta
            && theta_dot.abs() < self.tol_rate
            && (self.kind != Kind::Full || speed_error.abs() < self.tol_speed)
    }

    /// The certified set decides (criterion `certified`, or the early stop).
    pub fn uses_certificate(&self) -> bool {
        self.kind == Kind::Certified || self.certified_stop
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let when = if self.hold > 0.0 {
            format!(
                "held continuously for {} s within {} s",
                self.hold, self.horizon
            )
        } else {
            format!("at the end of the {} s horizon", self.horizon)
        };
        let certified = if self.prove {
            "certified: the trajectory entered the certified set proven by interval arithmetic (convergence within the limits is proven)"
        } else {
            "certified: the trajectory entered the certified set estimated by sampling (convergence as sure as that estimate; twr region --prove for a proof)"
        };
        match self.kind {
            Kind::Certified => write!(
                f,
                "criterion certified: {certified} within {} s; undecided: neither that nor a fall, lift-off or slip within the horizon",
                self.horizon
            ),
            kind => {
                write!(
                    f,
                    "criterion {}: converged: |theta - theta_e(alpha)| < {} deg and |theta_dot| < {} rad/s",
                    kind.as_str(),
                    self.tol_theta.to_degrees(),
                    self.tol_rate
                )?;
                if kind == Kind::Full {
                    write!(f, " and |x_dot - v_ref| < {} m/s", self.tol_speed)?;
                }
                write!(f, " {when}, never fallen, lifted or slipping")?;
                if self.certified_stop {
                    write!(f, "; {certified} (early stop)")?;
                }
                Ok(())
            }
        }
    }
}

/// The outcome of one grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// The criterion held for `hold` seconds.
    Converged,
    /// The trajectory entered the certified set (convergence proven where the set is).
    Certified,
    /// The body reached the ground.
    Fell,
    /// The wheels lifted off (N ≤ 0).
    Lifted,
    /// Friction could not hold (|F_t| > μ N).
    Slipped,
    /// None of the above within the horizon.
    NotConverged,
    /// Criterion `certified`: neither entered the set nor fell within the horizon.
    Undecided,
    /// No equilibrium (slope), or the controller refused the design; not simulated.
    Infeasible,
}

impl Verdict {
    /// All verdicts, in legend order.
    pub const ALL: [Verdict; 8] = [
        Verdict::Certified,
        Verdict::Converged,
        Verdict::Fell,
        Verdict::Lifted,
        Verdict::Slipped,
        Verdict::NotConverged,
        Verdict::Undecided,
        Verdict::Infeasible,
    ];

    /// Converged by the tolerance box or by the certificate.
    pub fn is_converged(self) -> bool {
        matches!(self, Verdict::Converged | Verdict::Certified)
    }

    /// The CSV word.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Converged => "converged",
            Verdict::Certified => "certified",
            Verdict::Fell => "fell",
            Verdict::Lifted => "lifted",
            Verdict::Slipped => "slipped",
            Verdict::NotConverged => "not-converged",
            Verdict::Undecided => "undecided",
            Verdict::Infeasible => "infeasible",
        }
    }

    pub(super) fn color(self) -> RGBColor {
        match self {
            Verdict::Converged => RGBColor(46, 160, 67),
            Verdict::Certified => RGBColor(0, 90, 40),
            Verdict::Fell => RGBColor(214, 39, 40),
            Verdict::Lifted => RGBColor(255, 140, 0),
            Verdict::Slipped => RGBColor(117, 68, 177),
            Verdict::NotConverged => RGBColor(150, 150, 150),
            Verdict::Undecided => RGBColor(205, 205, 205),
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
