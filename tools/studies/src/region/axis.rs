//! Grid axes: the swept variable and its points.

use std::fmt;
use std::str::FromStr;

use anyhow::{Result, anyhow, bail, ensure};

/// A swept variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    /// Plant start value `theta0` \[rad\].
    Theta0,
    /// Plant start value `theta_dot0` [rad/s].
    ThetaDot0,
    /// Plant start value `x_dot0` [m/s].
    XDot0,
    /// Plant start value `x0`: the initial contact point \[m\] (and the controller's `x0`,
    /// its odometry's start, if it has one).
    X0,
    /// Constant speed reference `v_ref` [m/s].
    VRef,
    /// The plant's incline `slope` and the controller's `design_slope` (if it has one) \[rad\].
    Slope,
}

impl Var {
    /// The name as written in an axis and in start values.
    pub fn name(self) -> &'static str {
        match self {
            Var::Theta0 => "theta0",
            Var::ThetaDot0 => "theta_dot0",
            Var::XDot0 => "x_dot0",
            Var::X0 => "x0",
            Var::VRef => "v_ref",
            Var::Slope => "slope",
        }
    }

    fn symbol(self) -> &'static str {
        match self {
            Var::Theta0 => "initial pitch θ0",
            Var::ThetaDot0 => "initial pitch rate θ̇0",
            Var::XDot0 => "initial speed ẋ0",
            Var::X0 => "initial position x0",
            Var::VRef => "speed reference v_ref",
            Var::Slope => "slope α (plant and design)",
        }
    }

    fn si_unit(self) -> &'static str {
        match self {
            Var::Theta0 | Var::Slope => "rad",
            Var::ThetaDot0 => "rad/s",
            Var::XDot0 | Var::VRef => "m/s",
            Var::X0 => "m",
        }
    }
}

/// One grid axis: `VAR[_deg]:MIN:MAX:N`, N points from MIN to MAX inclusive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// The variable.
    pub var: Var,
    /// MIN, MAX and the CSV values are in degrees (`theta0_deg`), else SI.
    pub deg: bool,
    /// First value (axis units).
    pub min: f64,
    /// Last value (axis units).
    pub max: f64,
    /// Number of points (≥ 1).
    pub n: usize,
}

impl FromStr for Axis {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> Result<Self> {
        let parts: Vec<&str> = s.split(':').collect();
        let [name, min, max, n] = parts[..] else {
            bail!("axis \"{s}\": expected VAR:MIN:MAX:N");
        };
        let (base, deg) = match name.strip_suffix("_deg") {
            Some(base) => (base, true),
            None => (name, false),
        };
        let var = match base {
            "theta0" => Var::Theta0,
            "theta_dot0" => Var::ThetaDot0,
            "x_dot0" => Var::XDot0,
            "x0" => Var::X0,
            "v_ref" => Var::VRef,
            "slope" => Var::Slope,
            other => bail!(
                "axis \"{s}\": unknown variable {other}{} (theta0, theta_dot0, x_dot0, x0, v_ref, \
                 slope, optionally with _deg)",
                twr_common::suggest::did_you_mean(
                    other,
                    ["theta0", "theta_dot0", "x_dot0", "x0", "v_ref", "slope"]
                )
            ),
        };
        ensure!(
            !deg || matches!(var, Var::Theta0 | Var::ThetaDot0 | Var::Slope),
            "axis \"{s}\": {base} is not an angle"
        );
        let num = |t: &str| -> Result<f64> {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| anyhow!("axis \"{s}\": \"{t}\" is not a finite number"))
        };
        let (min, max) = (num(min)?, num(max)?);
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| anyhow!("axis \"{s}\": N = \"{n}\" is not a count"))?;
        ensure!(n >= 1, "axis \"{s}\": N must be ≥ 1");
        ensure!(n == 1 || min < max, "axis \"{s}\": MIN must be below MAX");
        // Every grid value is MIN + (MAX - MIN) i / (N - 1): the span must be a number.
        ensure!(
            (max - min).is_finite(),
            "axis \"{s}\": MAX - MIN = {} is not a finite number, so the grid values cannot be computed",
            max - min
        );
        Ok(Axis {
            var,
            deg,
            min,
            max,
            n,
        })
    }
}

impl Axis {
    /// The CSV column of the axis: the variable, `_deg` when in degrees (`theta0_deg`).
    pub fn column(&self) -> String {
        format!("{}{}", self.var.name(), if self.deg { "_deg" } else { "" })
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let suffix = if self.deg { "_deg" } else { "" };
        write!(
            f,
            "{}{suffix}:{}:{}:{}",
            self.var.name(),
            self.min,
            self.max,
            self.n
        )
    }
}

impl Axis {
    /// The i-th grid value in axis units.
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 {
            self.min
        } else {
            self.min + (self.max - self.min) * i as f64 / (self.n - 1) as f64
        }
    }

    /// The i-th grid value in SI units.
    pub fn si(&self, i: usize) -> f64 {
        self.si_of(self.value(i))
    }

    pub(super) fn si_of(&self, v: f64) -> f64 {
        if self.deg { v.to_radians() } else { v }
    }

    /// The unit of the axis values.
    pub fn unit(&self) -> &'static str {
        match (self.deg, self.var) {
            (true, Var::ThetaDot0) => "deg/s",
            (true, _) => "deg",
            (false, v) => v.si_unit(),
        }
    }

    /// Axis label with unit.
    pub fn label(&self) -> String {
        format!("{} [{}]", self.var.symbol(), self.unit())
    }

    /// The grid index of value `v` (exactly a grid value), if any.
    pub(super) fn index_of(&self, v: f64) -> Option<usize> {
        let i = if self.n == 1 {
            0.0
        } else {
            ((v - self.min) / (self.max - self.min) * (self.n - 1) as f64).round()
        };
        (i >= 0.0 && (i as usize) < self.n && self.value(i as usize) == v).then_some(i as usize)
    }

    /// Cell width (axis units).
    pub(super) fn cell(&self) -> f64 {
        if self.n == 1 {
            1.0_f64.max(self.min.abs() * 0.1)
        } else {
            (self.max - self.min) / (self.n - 1) as f64
        }
    }
}
