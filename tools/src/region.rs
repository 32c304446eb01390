//! Regions of attraction: a grid sweep over two initial-condition or scenario variables of
//! one scenario run, each point co-simulated (plant + controller FMU) until it converges,
//! falls or reaches the horizon; the verdicts as CSV and as a colored map.
//!
//! Speed: every worker thread instantiates its plant and controller once and between
//! points calls fmi2Reset, sets the start values again and re-initializes; the loop reads
//! the few plant outputs it needs with one batched fmi2GetReal per step, allocates nothing
//! per step and records no trajectory. Step order as in [`crate::cosim`]: controller
//! inputs from the plant outputs, the controller's `T` to the plant, then fmi2DoStep of
//! the plant and of the controller.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail, ensure};
use plotters::coord::Shift;
use plotters::prelude::*;
use twr_control::{Lfbc, LfbcDesign, LfbcGains, LfbcRegion, Measurement};
use twr_fmi2::import::{Fmi2Instance, Fmi2Library, InstantiateOptions};
use twr_fmi2::types::{Fmi2Status, Fmi2StatusKind};
use twr_model::{Params, equilibrium};

use crate::cosim::Signal;
use crate::fmu_archive::OpenedFmu;
use crate::metrics::theta_e;
use crate::modeldescription::{Causality, ModelDescription};
use crate::scenario::{Run, ScenarioFile};
use crate::simulate::{
    StartValue, apply_start_values, settable_in_initialization_mode, settable_in_instantiated,
};

/// A swept variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    /// Plant start value `theta0` [rad].
    Theta0,
    /// Plant start value `theta_dot0` [rad/s].
    ThetaDot0,
    /// Plant start value `x_dot0` [m/s].
    XDot0,
    /// Constant speed reference `v_ref` [m/s].
    VRef,
    /// The plant's incline `slope` and the controller's `design_slope` (if it has one) [rad].
    Slope,
}

impl Var {
    fn name(self) -> &'static str {
        match self {
            Var::Theta0 => "theta0",
            Var::ThetaDot0 => "theta_dot0",
            Var::XDot0 => "x_dot0",
            Var::VRef => "v_ref",
            Var::Slope => "slope",
        }
    }

    fn symbol(self) -> &'static str {
        match self {
            Var::Theta0 => "initial pitch θ0",
            Var::ThetaDot0 => "initial pitch rate θ̇0",
            Var::XDot0 => "initial speed ẋ0",
            Var::VRef => "speed reference v_ref",
            Var::Slope => "slope α (plant and design)",
        }
    }

    fn si_unit(self) -> &'static str {
        match self {
            Var::Theta0 | Var::Slope => "rad",
            Var::ThetaDot0 => "rad/s",
            Var::XDot0 | Var::VRef => "m/s",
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
            "v_ref" => Var::VRef,
            "slope" => Var::Slope,
            other => bail!(
                "axis \"{s}\": unknown variable {other} (theta0, theta_dot0, x_dot0, v_ref, slope, \
                 optionally with _deg)"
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
        Ok(Axis {
            var,
            deg,
            min,
            max,
            n,
        })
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

    fn si_of(&self, v: f64) -> f64 {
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
    fn index_of(&self, v: f64) -> Option<usize> {
        let i = if self.n == 1 {
            0.0
        } else {
            ((v - self.min) / (self.max - self.min) * (self.n - 1) as f64).round()
        };
        (i >= 0.0 && (i as usize) < self.n && self.value(i as usize) == v).then_some(i as usize)
    }

    /// Cell width (axis units).
    fn cell(&self) -> f64 {
        if self.n == 1 {
            1.0_f64.max(self.min.abs() * 0.1)
        } else {
            (self.max - self.min) / (self.n - 1) as f64
        }
    }
}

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

    fn color(self) -> RGBColor {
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

/// One grid point's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Row-major index over the grid: `iy * nx + ix`.
    pub index: usize,
    /// x value (axis units).
    pub x: f64,
    /// y value (axis units).
    pub y: f64,
    /// The verdict.
    pub verdict: Verdict,
    /// Simulated time at which the point ended [s] (0 when infeasible).
    pub t_end: f64,
}

/// What identifies a region map: the CSV's header comment.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionHeader {
    /// Scenario file.
    pub scenario: String,
    /// Run name.
    pub run: String,
    /// Controller model identifier.
    pub controller: String,
    /// Preset name.
    pub preset: String,
    /// x axis.
    pub x: Axis,
    /// y axis.
    pub y: Axis,
    /// The success criterion.
    pub criterion: Criterion,
    /// Communication step [s].
    pub step: f64,
    /// For the LFBC guaranteed set: the run's operating point and gains.
    pub lfbc: Option<LfbcSetup>,
    /// This shard `(i, n)`; `(0, 1)` for everything.
    pub shard: (usize, usize),
}

/// A region map: header and points sorted by index.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionCsv {
    /// The header.
    pub header: RegionHeader,
    /// The points, sorted by index.
    pub points: Vec<Point>,
}

/// Counters of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepStats {
    /// Worker threads.
    pub threads: usize,
    /// Plant instances created (one per thread).
    pub plant_instances: usize,
    /// Controller instances created (one per thread).
    pub controller_instances: usize,
    /// Points simulated (not infeasible, not starting on the ground).
    pub simulated: usize,
    /// Communication steps over all points.
    pub steps: u64,
    /// Wall time of the sweep.
    pub wall: Duration,
}

/// A sweep's set-up.
#[derive(Clone, Debug)]
pub struct SweepSpec<'a> {
    /// Scenario file name (for the header).
    pub scenario: String,
    /// The run swept.
    pub run: Run,
    /// The plant FMU.
    pub plant: &'a OpenedFmu,
    /// The controller FMU.
    pub controller: &'a OpenedFmu,
    /// x axis.
    pub x: Axis,
    /// y axis.
    pub y: Axis,
    /// Success criterion.
    pub criterion: Criterion,
    /// `(i, n)`: only the points with index % n == i.
    pub shard: (usize, usize),
    /// Worker threads (default: rayon's, the number of cores).
    pub threads: Option<usize>,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// The result of a sweep.
#[derive(Clone, Debug)]
pub struct SweepResult {
    /// The map (this shard's points).
    pub csv: RegionCsv,
    /// Counters.
    pub stats: SweepStats,
}

/// The value of a start value text, if it is a number.
fn real(values: &[(String, String)], name: &str) -> Option<f64> {
    values
        .iter()
        .rev()
        .find(|(n, _)| n == name)
        .and_then(|(_, v)| v.trim().parse().ok())
}

fn is_incline(run: &Run) -> bool {
    run.plant
        .iter()
        .rev()
        .find(|(n, _)| n == "terrain")
        .is_some_and(|(_, v)| v.trim() == "incline")
}

/// The run's slope [rad] (0 unless the plant is on an incline).
fn run_slope(run: &Run) -> f64 {
    if is_incline(run) {
        real(&run.plant, "slope").unwrap_or(0.0)
    } else {
        0.0
    }
}

fn constant_v_ref(run: &Run) -> f64 {
    run.v_ref.at(0.0)
}

/// The operating point and gains of an LFBC run, for its guaranteed set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LfbcSetup {
    /// Initial speed ẋ0 [m/s].
    pub x_dot: f64,
    /// Slope α [rad].
    pub alpha: f64,
    /// Speed reference [m/s].
    pub v_ref: f64,
    /// The controller's gains (its start values or the FMU's defaults).
    pub gains: LfbcGains,
    /// The controller's `guard`.
    pub guard: f64,
}

impl LfbcSetup {
    /// The run's values; gains the run does not set take TwrLfbc's start values.
    pub fn of_run(run: &Run) -> Self {
        let defaults = LfbcGains::default();
        let c = &run.controller_parameters;
        LfbcSetup {
            x_dot: real(&run.plant, "x_dot0").unwrap_or(0.0),
            alpha: run_slope(run),
            v_ref: constant_v_ref(run),
            gains: LfbcGains {
                k1: real(c, "k1").unwrap_or(defaults.k1),
                kd: real(c, "kd").unwrap_or(defaults.kd),
                kz: real(c, "kz").unwrap_or(defaults.kz),
            },
            guard: real(c, "guard").unwrap_or(0.05),
        }
    }
}

/// The LFBC's guaranteed set in the (θ, θ̇) plane at a fixed ẋ, α and v_ref:
/// {V1 < level} with θ in (theta_min, theta_max), for the run's gains.
#[derive(Clone, Debug)]
pub struct GuaranteedSet {
    lfbc: Lfbc,
    design: LfbcDesign,
    /// The region bounds and level.
    pub region: LfbcRegion,
    x_dot: f64,
    v_ref: f64,
}

impl GuaranteedSet {
    /// Builds the set for robot `params` at the run's operating point, with its gains.
    pub fn new(params: Params, setup: &LfbcSetup) -> Result<Self> {
        let LfbcSetup {
            x_dot,
            alpha,
            v_ref,
            gains,
            guard,
        } = *setup;
        let mut lfbc =
            Lfbc::new(params, gains, 1e9, guard).map_err(|e| anyhow!("building the LFBC: {e}"))?;
        // The outline evaluates V1 on a fine grid: interpolate Φ instead of a quadrature each.
        lfbc.tabulate(alpha).map_err(|e| anyhow!("{e}"))?;
        let design = lfbc.design(alpha).map_err(|e| anyhow!("{e}"))?;
        let region = lfbc.region(alpha).map_err(|e| anyhow!("{e}"))?;
        Ok(GuaranteedSet {
            lfbc,
            design,
            region,
            x_dot,
            v_ref,
        })
    }

    /// V1 at (θ, θ̇) [rad, rad/s].
    pub fn v1(&self, theta: f64, theta_dot: f64) -> f64 {
        let m = Measurement {
            x_dot: self.x_dot,
            theta,
            theta_dot,
            alpha: self.design.alpha,
            v_ref: self.v_ref,
        };
        self.lfbc.terms(&self.design, &m).v1
    }

    /// Whether (θ, θ̇) [rad, rad/s] is in the guaranteed set.
    pub fn contains(&self, theta: f64, theta_dot: f64) -> bool {
        theta > self.region.theta_min
            && theta < self.region.theta_max
            && self.v1(theta, theta_dot) < self.region.level
    }

    /// Negative inside, positive outside (for contouring).
    fn field(&self, theta: f64, theta_dot: f64) -> f64 {
        if theta > self.region.theta_min && theta < self.region.theta_max {
            self.v1(theta, theta_dot) - self.region.level
        } else {
            self.region.level.abs().max(1.0)
        }
    }
}

impl RegionHeader {
    /// The guaranteed set to outline: TwrLfbc with (theta0, theta_dot0) axes.
    pub fn guaranteed_set(&self) -> Option<GuaranteedSet> {
        let setup = self.lfbc?;
        let preset: twr_model::Preset = self.preset.parse().ok()?;
        GuaranteedSet::new(preset.params(), &setup).ok()
    }

    fn is_lfbc_plane(controller: &str, x: &Axis, y: &Axis) -> bool {
        controller == "TwrLfbc"
            && matches!(
                (x.var, y.var),
                (Var::Theta0, Var::ThetaDot0) | (Var::ThetaDot0, Var::Theta0)
            )
    }

    /// The lines of the header comment (without `# `), shard last.
    fn lines(&self) -> Vec<String> {
        let mut lines = vec![
            "twr region map".to_owned(),
            format!("scenario = {}", self.scenario),
            format!("run = {}", self.run),
            format!("controller = {}", self.controller),
            format!("preset = {}", self.preset),
            format!("x = {}", self.x),
            format!("y = {}", self.y),
            format!("horizon = {}", self.criterion.horizon),
            format!("tol_theta = {}", self.criterion.tol_theta),
            format!("tol_rate = {}", self.criterion.tol_rate),
            format!("hold = {}", self.criterion.hold),
            format!("step = {}", self.step),
        ];
        if let Some(s) = self.lfbc {
            lines.push(format!(
                "lfbc = {} {} {} {} {} {} {}",
                s.x_dot, s.alpha, s.v_ref, s.gains.k1, s.gains.kd, s.gains.kz, s.guard
            ));
        }
        lines.push(format!("criterion: {}", self.criterion));
        lines.push(format!("shard = {}/{}", self.shard.0, self.shard.1));
        lines
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| anyhow!("shard \"{s}\": expected I/N"))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| anyhow!("shard \"{s}\": bad I"))?,
        n.trim()
            .parse()
            .map_err(|_| anyhow!("shard \"{s}\": bad N"))?,
    );
    ensure!(n >= 1 && i < n, "shard \"{s}\": need 0 ≤ I < N");
    Ok((i, n))
}

impl FromStr for RegionCsv {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> Result<Self> {
        let mut kv = std::collections::HashMap::new();
        let mut rows = Vec::new();
        let mut seen_columns = false;
        for line in text.lines() {
            if let Some(c) = line.strip_prefix("# ") {
                if let Some((k, v)) = c.split_once(" = ") {
                    kv.insert(k.to_owned(), v.to_owned());
                }
            } else if line == "x,y,verdict,t_end" {
                seen_columns = true;
            } else if !line.trim().is_empty() {
                ensure!(seen_columns, "no x,y,verdict,t_end header line");
                rows.push(line.to_owned());
            }
        }
        let get = |k: &str| {
            kv.get(k)
                .cloned()
                .ok_or_else(|| anyhow!("header has no \"{k}\""))
        };
        let num = |k: &str| -> Result<f64> {
            get(k)?
                .parse()
                .map_err(|_| anyhow!("header \"{k}\" is not a number"))
        };
        let lfbc = match kv.get("lfbc") {
            Some(v) => {
                let n: Vec<f64> = v
                    .split_whitespace()
                    .map(|t| t.parse())
                    .collect::<std::result::Result<_, _>>()?;
                ensure!(
                    n.len() == 7,
                    "bad lfbc line: x_dot alpha v_ref k1 kd kz guard expected"
                );
                Some(LfbcSetup {
                    x_dot: n[0],
                    alpha: n[1],
                    v_ref: n[2],
                    gains: LfbcGains {
                        k1: n[3],
                        kd: n[4],
                        kz: n[5],
                    },
                    guard: n[6],
                })
            }
            None => None,
        };
        let header = RegionHeader {
            scenario: get("scenario")?,
            run: get("run")?,
            controller: get("controller")?,
            preset: get("preset")?,
            x: get("x")?.parse()?,
            y: get("y")?.parse()?,
            criterion: Criterion {
                horizon: num("horizon")?,
                tol_theta: num("tol_theta")?,
                tol_rate: num("tol_rate")?,
                hold: num("hold")?,
            },
            step: num("step")?,
            lfbc,
            shard: parse_shard(&get("shard")?)?,
        };
        let mut points = Vec::with_capacity(rows.len());
        for row in rows {
            let f: Vec<&str> = row.split(',').collect();
            ensure!(f.len() == 4, "bad row \"{row}\"");
            let (x, y): (f64, f64) = (f[0].parse()?, f[1].parse()?);
            let (ix, iy) = header
                .x
                .index_of(x)
                .zip(header.y.index_of(y))
                .ok_or_else(|| anyhow!("row \"{row}\" is not on the grid"))?;
            points.push(Point {
                index: iy * header.x.n + ix,
                x,
                y,
                verdict: f[2].parse()?,
                t_end: f[3].parse()?,
            });
        }
        points.sort_by_key(|p| p.index);
        Ok(RegionCsv { header, points })
    }
}

impl RegionCsv {
    /// The CSV text: `# ` header comment lines, then `x,y,verdict,t_end`.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        for line in self.header.lines() {
            s.push_str("# ");
            s.push_str(&line);
            s.push('\n');
        }
        s.push_str("x,y,verdict,t_end\n");
        for p in &self.points {
            s.push_str(&format!(
                "{},{},{},{}\n",
                p.x,
                p.y,
                p.verdict.as_str(),
                p.t_end
            ));
        }
        s
    }

    /// Reads a region CSV.
    pub fn from_file(path: &Path) -> Result<Self> {
        std::fs::read_to_string(path)
            .with_context(|| format!("reading {}", path.display()))?
            .parse()
            .with_context(|| format!("in {}", path.display()))
    }

    /// Writes the CSV.
    pub fn write(&self, path: &Path) -> Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        std::fs::write(path, self.to_csv()).with_context(|| format!("writing {}", path.display()))
    }

    /// Counts per verdict, in [`Verdict::ALL`] order.
    pub fn counts(&self) -> [(Verdict, usize); 6] {
        Verdict::ALL.map(|v| (v, self.points.iter().filter(|p| p.verdict == v).count()))
    }
}

/// Joins shard maps of one grid: same header but for the shard, no duplicate point, every
/// grid point present.
pub fn merge(parts: &[RegionCsv]) -> Result<RegionCsv> {
    let first = parts.first().ok_or_else(|| anyhow!("nothing to merge"))?;
    let mut header = first.header.clone();
    header.shard = (0, 1);
    let total = header.x.n * header.y.n;
    let mut slots: Vec<Option<Point>> = vec![None; total];
    for (k, part) in parts.iter().enumerate() {
        let mut h = part.header.clone();
        h.shard = (0, 1);
        ensure!(
            h == header,
            "part {} is from another grid or run than part 1",
            k + 1
        );
        for p in &part.points {
            let slot = &mut slots[p.index];
            ensure!(
                slot.is_none(),
                "point ({}, {}) appears twice (part {})",
                p.x,
                p.y,
                k + 1
            );
            *slot = Some(*p);
        }
    }
    let missing = slots.iter().filter(|s| s.is_none()).count();
    ensure!(
        missing == 0,
        "{missing} of {total} grid points are missing (merge every shard)"
    );
    Ok(RegionCsv {
        header,
        points: slots.into_iter().flatten().collect(),
    })
}

/// Value references and wiring of the sweep loop, resolved once.
struct Wiring {
    /// Plant Real outputs read each step.
    plant_out: Vec<u32>,
    /// Indices into `plant_out`.
    theta: usize,
    theta_dot: usize,
    alpha: usize,
    /// `N` and `F_t`, read after `T` is set (they depend on it).
    forces: [u32; 2],
    /// Controller Real inputs and where each comes from (`None`: v_ref).
    ctrl_in: Vec<u32>,
    ctrl_src: Vec<Option<usize>>,
    ctrl_t: u32,
    plant_t: u32,
    plant_mu: u32,
}

fn vr_of(md: &ModelDescription, name: &str, causality: Causality) -> Result<u32> {
    md.find(name)
        .filter(|v| v.causality == causality)
        .map(|v| v.value_reference)
        .ok_or_else(|| anyhow!("{} has no {causality:?} \"{name}\"", md.model_name))
}

impl Wiring {
    fn new(plant: &ModelDescription, ctrl: &ModelDescription) -> Result<Self> {
        let mut plant_out = Vec::new();
        let mut slot = |name: &str| -> Result<usize> {
            let vr = vr_of(plant, name, Causality::Output)?;
            Ok(plant_out.iter().position(|v| *v == vr).unwrap_or_else(|| {
                plant_out.push(vr);
                plant_out.len() - 1
            }))
        };
        let (theta, theta_dot, alpha) = (slot("theta")?, slot("theta_dot")?, slot("alpha")?);
        let (mut ctrl_in, mut ctrl_src) = (Vec::new(), Vec::new());
        for v in ctrl
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
        {
            ctrl_in.push(v.value_reference);
            ctrl_src.push(if v.name == "v_ref" {
                None
            } else {
                Some(
                    slot(&v.name)
                        .with_context(|| format!("wiring the controller input \"{}\"", v.name))?,
                )
            });
        }
        Ok(Wiring {
            plant_out,
            theta,
            theta_dot,
            alpha,
            forces: [
                vr_of(plant, "N", Causality::Output)?,
                vr_of(plant, "F_t", Causality::Output)?,
            ],
            ctrl_in,
            ctrl_src,
            ctrl_t: vr_of(ctrl, "T", Causality::Output)?,
            plant_t: vr_of(plant, "T", Causality::Input)?,
            plant_mu: vr_of(plant, "mu", Causality::Parameter)?,
        })
    }
}

/// The start values of one point (parsed), or `None` if it is infeasible.
struct PointSetup {
    plant: Vec<(String, StartValue)>,
    controller: Vec<(String, StartValue)>,
    v_ref: f64,
    /// |θ0 + α| ≥ π/2: the body starts on the ground.
    on_ground: bool,
}

fn parse_values(
    md: &ModelDescription,
    values: &[(String, String)],
) -> Result<Vec<(String, StartValue)>> {
    values
        .iter()
        .map(|(name, text)| {
            let v = md
                .find(name)
                .ok_or_else(|| anyhow!("{} has no variable \"{name}\"", md.model_name))?;
            Ok((name.clone(), StartValue::parse(md, v, text)?))
        })
        .collect()
}

/// Builds the start values of the point with SI values `(vx, vy)`.
fn point_setup(spec: &SweepSpec, params: &Params, vx: f64, vy: f64) -> Result<Option<PointSetup>> {
    let (pmd, cmd) = (
        &spec.plant.model_description,
        &spec.controller.model_description,
    );
    let mut plant = spec.run.plant.clone();
    let mut controller = spec.run.controller_parameters.clone();
    let mut v_ref = constant_v_ref(&spec.run);
    let mut slope_swept = false;
    for (axis, v) in [(&spec.x, vx), (&spec.y, vy)] {
        let text = format!("{v:?}");
        match axis.var {
            Var::Theta0 | Var::ThetaDot0 | Var::XDot0 => {
                plant.push((axis.var.name().to_owned(), text))
            }
            Var::VRef => v_ref = v,
            Var::Slope => {
                slope_swept = true;
                if equilibrium(params, v).is_err() {
                    return Ok(None);
                }
                plant.push(("terrain".to_owned(), "incline".to_owned()));
                plant.push(("slope".to_owned(), text.clone()));
                if cmd.find("design_slope").is_some() {
                    controller.push(("design_slope".to_owned(), text));
                }
            }
        }
    }
    if spec.run.infeasible.is_some() && !slope_swept {
        return Ok(None);
    }
    // Later entries override earlier ones of the same name.
    let dedup = |values: Vec<(String, String)>| {
        let mut out: Vec<(String, String)> = Vec::new();
        for (n, v) in values {
            out.retain(|(m, _)| *m != n);
            out.push((n, v));
        }
        out
    };
    let plant = dedup(plant);
    let incline = plant
        .iter()
        .any(|(n, v)| n == "terrain" && v.trim() == "incline");
    let slope = if incline {
        real(&plant, "slope").unwrap_or(0.0)
    } else {
        0.0
    };
    let on_ground =
        (real(&plant, "theta0").unwrap_or(0.0) + slope).abs() >= std::f64::consts::FRAC_PI_2;
    Ok(Some(PointSetup {
        on_ground,
        plant: parse_values(pmd, &plant)?,
        controller: parse_values(cmd, &dedup(controller))?,
        v_ref,
    }))
}

/// One worker's instances and buffers.
struct Worker<'w> {
    plant: Fmi2Instance,
    ctrl: Fmi2Instance,
    wiring: &'w Wiring,
    plant_md: &'w ModelDescription,
    ctrl_md: &'w ModelDescription,
    params: Params,
    out: Vec<f64>,
    input: Vec<f64>,
}

/// How one point's simulation ended.
struct Outcome {
    verdict: Verdict,
    t_end: f64,
    steps: u64,
}

fn init_instance(
    inst: &Fmi2Instance,
    md: &ModelDescription,
    mut pending: Vec<(String, StartValue)>,
    stop: f64,
) -> Result<()> {
    inst.reset()?;
    inst.setup_experiment(None, 0.0, Some(stop))?;
    apply_start_values(inst, md, &mut pending, settable_in_instantiated)?;
    inst.enter_initialization_mode()?;
    apply_start_values(inst, md, &mut pending, settable_in_initialization_mode)?;
    if let Some((name, _)) = pending.first() {
        bail!(
            "{}: the start value of \"{name}\" could not be set",
            md.model_name
        );
    }
    Ok(())
}

impl Worker<'_> {
    /// Controller inputs from the plant outputs, then the controller's T to the plant.
    fn propagate(&mut self, v_ref: f64) -> Result<()> {
        let w = self.wiring;
        self.plant.get_real(&w.plant_out, &mut self.out)?;
        for (dst, src) in self.input.iter_mut().zip(&w.ctrl_src) {
            *dst = src.map_or(v_ref, |i| self.out[i]);
        }
        self.ctrl.set_real(&w.ctrl_in, &self.input)?;
        let mut torque = [0.0];
        self.ctrl.get_real(&[w.ctrl_t], &mut torque)?;
        self.plant.set_real(&[w.plant_t], &torque)?;
        Ok(())
    }

    fn simulate(
        &mut self,
        setup: PointSetup,
        c: &Criterion,
        h: f64,
        signal: &Signal,
        swept_v_ref: bool,
    ) -> Result<Outcome> {
        let v_ref_at = |t: f64| {
            if swept_v_ref {
                setup.v_ref
            } else {
                signal.at(t)
            }
        };
        if setup.on_ground {
            return Ok(Outcome {
                verdict: Verdict::Fell,
                t_end: 0.0,
                steps: 0,
            });
        }
        init_instance(&self.plant, self.plant_md, setup.plant, c.horizon)?;
        init_instance(&self.ctrl, self.ctrl_md, setup.controller, c.horizon)?;
        let initialized = self
            .propagate(v_ref_at(0.0))
            .and_then(|()| Ok(self.plant.exit_initialization_mode()?))
            .and_then(|()| Ok(self.ctrl.exit_initialization_mode()?));
        if initialized.is_err() {
            // A start value or the design was refused (e.g. a Riccati failure).
            return Ok(Outcome {
                verdict: Verdict::Infeasible,
                t_end: 0.0,
                steps: 0,
            });
        }
        let mut mu = [0.0];
        self.plant.get_real(&[self.wiring.plant_mu], &mut mu)?;
        let mu = mu[0];
        let w = self.wiring;
        let steps = (c.horizon / h - 1e-9).ceil() as u64;
        let mut held_since: Option<f64> = None;
        // θ_e(α) costs two asin; α is constant on a plane, so keep the last one.
        let mut theta_e_at = (0.0f64, theta_e(&self.params, 0.0));
        let ended = |verdict, t_end, k| {
            Ok(Outcome {
                verdict,
                t_end,
                steps: k,
            })
        };
        for k in 0..=steps {
            let t = k as f64 * h;
            self.propagate(v_ref_at(t))?;
            let mut forces = [0.0; 2];
            self.plant.get_real(&w.forces, &mut forces)?;
            let [n_force, f_t] = forces;
            let o = &self.out;
            let (theta, alpha) = (o[w.theta], o[w.alpha]);
            // The plant's flags, from the outputs they are defined by.
            if (theta + alpha).abs() >= std::f64::consts::FRAC_PI_2 {
                return ended(Verdict::Fell, t, k);
            }
            if n_force <= 0.0 {
                return ended(Verdict::Lifted, t, k);
            }
            if f_t.abs() > mu * n_force {
                return ended(Verdict::Slipped, t, k);
            }
            if alpha.to_bits() != theta_e_at.0.to_bits() {
                theta_e_at = (alpha, theta_e(&self.params, alpha));
            }
            let ok =
                (theta - theta_e_at.1).abs() < c.tol_theta && o[w.theta_dot].abs() < c.tol_rate;
            if ok {
                let since = *held_since.get_or_insert(t);
                if t - since >= c.hold - 1e-9 {
                    return ended(Verdict::Converged, t, k);
                }
            } else {
                held_since = None;
            }
            if k == steps {
                break;
            }
            match self.plant.do_step(t, h, true)? {
                Fmi2Status::Ok | Fmi2Status::Warning => {}
                Fmi2Status::Discard => {
                    let last = self
                        .plant
                        .get_real_status(Fmi2StatusKind::LastSuccessfulTime)?;
                    return ended(Verdict::Fell, last, k + 1);
                }
                other => bail!(
                    "the plant's fmi2DoStep returned {} at t = {t} s",
                    other.name()
                ),
            }
            match self.ctrl.do_step(t, h, true)? {
                Fmi2Status::Ok | Fmi2Status::Warning => {}
                other => bail!(
                    "the controller's fmi2DoStep returned {} at t = {t} s",
                    other.name()
                ),
            }
        }
        ended(Verdict::NotConverged, steps as f64 * h, steps)
    }
}

/// Sweeps the grid (this shard's points) on a rayon pool, one plant and one controller
/// instance per worker thread.
pub fn sweep(spec: &SweepSpec) -> Result<SweepResult> {
    let started = Instant::now();
    let (i_shard, n_shard) = spec.shard;
    ensure!(
        n_shard >= 1 && i_shard < n_shard,
        "bad shard {i_shard}/{n_shard}"
    );
    let c = spec.criterion;
    ensure!(
        c.horizon > 0.0 && c.tol_theta > 0.0 && c.tol_rate > 0.0,
        "the horizon and the tolerances must be > 0"
    );
    let h = spec.run.step;
    ensure!(
        h.is_finite() && h > 0.0,
        "the communication step {h} s must be > 0"
    );
    let params = spec.run.preset.params();
    let (pmd, cmd) = (
        &spec.plant.model_description,
        &spec.controller.model_description,
    );
    let wiring = Wiring::new(pmd, cmd)?;
    let nx = spec.x.n;
    let indices: Vec<usize> = (0..nx * spec.y.n)
        .filter(|i| i % n_shard == i_shard)
        .collect();
    let swept_v_ref = spec.x.var == Var::VRef || spec.y.var == Var::VRef;

    let threads = spec
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    let libraries =
        [spec.plant, spec.controller].map(|f| Fmi2Library::load(&f.library_path).map(Arc::new));
    let [plant_lib, ctrl_lib] = libraries;
    let (plant_lib, ctrl_lib) = (plant_lib?, ctrl_lib?);

    let bar = if spec.progress {
        indicatif::ProgressBar::new(indices.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} points, {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let next = AtomicUsize::new(0);
    let abort = AtomicBool::new(false);
    let (plant_count, ctrl_count) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let per_thread: Vec<Result<(Vec<Point>, u64, usize)>> = pool.broadcast(|ctx| {
        let instantiate = |lib: &Arc<Fmi2Library>, fmu: &OpenedFmu, name: &str| {
            Fmi2Instance::instantiate_with(
                lib,
                &format!("{name}{}", ctx.index()),
                &fmu.model_description.guid,
                &fmu.resource_uri,
                InstantiateOptions::default(),
            )
            .with_context(|| format!("instantiating {name}"))
        };
        let run = || -> Result<(Vec<Point>, u64, usize)> {
            let plant = instantiate(&plant_lib, spec.plant, "plant")?;
            plant_count.fetch_add(1, Ordering::Relaxed);
            let ctrl = instantiate(&ctrl_lib, spec.controller, "controller")?;
            ctrl_count.fetch_add(1, Ordering::Relaxed);
            let mut worker = Worker {
                plant,
                ctrl,
                wiring: &wiring,
                plant_md: pmd,
                ctrl_md: cmd,
                params,
                out: vec![0.0; wiring.plant_out.len()],
                input: vec![0.0; wiring.ctrl_in.len()],
            };
            let (mut points, mut steps, mut simulated) = (Vec::new(), 0, 0);
            while !abort.load(Ordering::Relaxed) {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&index) = indices.get(k) else { break };
                let (ix, iy) = (index % nx, index / nx);
                let (x, y) = (spec.x.value(ix), spec.y.value(iy));
                let outcome = match point_setup(spec, &params, spec.x.si(ix), spec.y.si(iy))? {
                    None => Outcome {
                        verdict: Verdict::Infeasible,
                        t_end: 0.0,
                        steps: 0,
                    },
                    Some(setup) => {
                        simulated += usize::from(!setup.on_ground);
                        worker
                            .simulate(setup, &c, h, &spec.run.v_ref, swept_v_ref)
                            .with_context(|| format!("at x = {x}, y = {y}"))?
                    }
                };
                steps += outcome.steps;
                points.push(Point {
                    index,
                    x,
                    y,
                    verdict: outcome.verdict,
                    t_end: outcome.t_end,
                });
                bar.inc(1);
            }
            Ok((points, steps, simulated))
        };
        let result = run();
        if result.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        result
    });
    bar.finish_and_clear();
    let (mut points, mut steps, mut simulated) = (Vec::new(), 0, 0);
    for r in per_thread {
        let (p, s, n) = r?;
        points.extend(p);
        steps += s;
        simulated += n;
    }
    points.sort_by_key(|p| p.index);
    let lfbc = RegionHeader::is_lfbc_plane(&spec.run.controller, &spec.x, &spec.y)
        .then(|| LfbcSetup::of_run(&spec.run));
    let header = RegionHeader {
        scenario: spec.scenario.clone(),
        run: spec.run.name.clone(),
        controller: spec.run.controller.clone(),
        preset: spec.run.preset.name().to_owned(),
        x: spec.x,
        y: spec.y,
        criterion: c,
        step: h,
        lfbc,
        shard: spec.shard,
    };
    Ok(SweepResult {
        csv: RegionCsv { header, points },
        stats: SweepStats {
            threads,
            plant_instances: plant_count.into_inner(),
            controller_instances: ctrl_count.into_inner(),
            simulated,
            steps,
            wall: started.elapsed(),
        },
    })
}

/// Segments of the zero level of `f` sampled on a grid (`f[j][i]` at `(xs[i], ys[j])`),
/// by marching squares.
fn contour(xs: &[f64], ys: &[f64], f: &[Vec<f64>]) -> Vec<[(f64, f64); 2]> {
    let mut segments = Vec::new();
    for j in 0..ys.len().saturating_sub(1) {
        for i in 0..xs.len().saturating_sub(1) {
            // Corners counter-clockwise, and the edges between them.
            let corners = [
                (xs[i], ys[j], f[j][i]),
                (xs[i + 1], ys[j], f[j][i + 1]),
                (xs[i + 1], ys[j + 1], f[j + 1][i + 1]),
                (xs[i], ys[j + 1], f[j + 1][i]),
            ];
            let mut crossings = [(0.0, 0.0); 4];
            let mut n = 0;
            for e in 0..4 {
                let (a, b) = (corners[e], corners[(e + 1) % 4]);
                if (a.2 < 0.0) != (b.2 < 0.0) {
                    let s = a.2 / (a.2 - b.2);
                    crossings[n] = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
                    n += 1;
                }
            }
            if n >= 2 {
                segments.push([crossings[0], crossings[1]]);
            }
            if n == 4 {
                segments.push([crossings[2], crossings[3]]);
            }
        }
    }
    segments
}

/// The LFBC guaranteed set's outline in axis units.
fn guaranteed_outline(header: &RegionHeader, set: &GuaranteedSet) -> Vec<[(f64, f64); 2]> {
    const N: usize = 300;
    let (x, y) = (&header.x, &header.y);
    let span = |a: &Axis| {
        let half = a.cell() / 2.0;
        let (lo, hi) = (a.min - half, a.max + half);
        (0..N)
            .map(|k| lo + (hi - lo) * k as f64 / (N - 1) as f64)
            .collect::<Vec<f64>>()
    };
    let (xs, ys) = (span(x), span(y));
    let f: Vec<Vec<f64>> = ys
        .iter()
        .map(|&yv| {
            xs.iter()
                .map(|&xv| {
                    let (a, b) = (x.si_of(xv), y.si_of(yv));
                    let (theta, rate) = if x.var == Var::Theta0 { (a, b) } else { (b, a) };
                    set.field(theta, rate)
                })
                .collect()
        })
        .collect();
    contour(&xs, &ys, &f)
}

/// Draws the map: one cell per point, the legend, and the LFBC guaranteed set if any.
fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    csv: &RegionCsv,
    outline: &[[(f64, f64); 2]],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let h = &csv.header;
    root.fill(&WHITE)?;
    let (map, legend) = root.split_horizontally(root.dim_in_pixel().0 as i32 - 260);
    let (cx, cy) = (h.x.cell(), h.y.cell());
    let xr = (h.x.min - cx / 2.0)..(h.x.max + cx / 2.0);
    let yr = (h.y.min - cy / 2.0)..(h.y.max + cy / 2.0);
    let title = format!("Region of attraction: {} ({})", h.run, h.controller);
    let mut chart = ChartBuilder::on(&map)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(56)
        .y_label_area_size(80)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(h.x.label())
        .y_desc(h.y.label())
        .axis_desc_style(("sans-serif", 19))
        .label_style(("sans-serif", 15))
        .draw()?;
    for p in &csv.points {
        let (x0, y0) = (p.x - cx / 2.0, p.y - cy / 2.0);
        let (x1, y1) = (p.x + cx / 2.0, p.y + cy / 2.0);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y0), (x1, y1)],
            p.verdict.color().filled(),
        )))?;
        if p.verdict == Verdict::Infeasible {
            // Hatched: one diagonal per cell.
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x0, y0), (x1, y1)],
                RGBColor(170, 170, 170),
            )))?;
        }
    }
    let lfbc = BLUE.stroke_width(3);
    for s in outline {
        chart.draw_series(std::iter::once(PathElement::new(s.to_vec(), lfbc)))?;
    }

    // Legend panel.
    let font = ("sans-serif", 17).into_font();
    let mut row = 70;
    for v in Verdict::ALL {
        let n = csv.points.iter().filter(|p| p.verdict == v).count();
        legend.draw(&Rectangle::new(
            [(10, row - 9), (34, row + 9)],
            v.color().filled(),
        ))?;
        legend.draw(&Rectangle::new([(10, row - 9), (34, row + 9)], BLACK))?;
        legend.draw(&Text::new(
            format!("{} ({n})", v.as_str()),
            (44, row - 9),
            font.clone(),
        ))?;
        row += 30;
    }
    if !outline.is_empty() {
        legend.draw(&PathElement::new(vec![(10, row), (34, row)], lfbc))?;
        legend.draw(&Text::new(
            "LFBC guaranteed set",
            (44, row - 9),
            font.clone(),
        ))?;
        row += 30;
    }
    let small = ("sans-serif", 13).into_font();
    for line in [
        format!(
            "converged: |θ−θe| < {:.3}°,",
            h.criterion.tol_theta.to_degrees()
        ),
        format!(
            "|θ̇| < {} rad/s for {} s",
            h.criterion.tol_rate, h.criterion.hold
        ),
        format!("within {} s; never fell,", h.criterion.horizon),
        "lifted or slipped".to_owned(),
    ] {
        legend.draw(&Text::new(line, (10, row), small.clone()))?;
        row += 18;
    }
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg` of the map.
pub fn plot_map(stem: &Path, csv: &RegionCsv) -> Result<(PathBuf, PathBuf)> {
    crate::plot::register_embedded_font()?;
    let outline = csv
        .header
        .guaranteed_set()
        .map(|set| guaranteed_outline(&csv.header, &set))
        .unwrap_or_default();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let size = (1160, 860);
    let root = BitMapBackend::new(&png, size).into_drawing_area();
    draw_map(&root, csv, &outline)
        .and_then(|()| root.present())
        .map_err(|e| anyhow!("drawing {}: {e}", png.display()))?;
    drop(root);
    let root = SVGBackend::new(&svg, size).into_drawing_area();
    draw_map(&root, csv, &outline)
        .and_then(|()| root.present())
        .map_err(|e| anyhow!("drawing {}: {e}", svg.display()))?;
    drop(root);
    Ok((png, svg))
}

/// Picks the run `name` of a scenario file (the first if `None`).
pub fn select_run(file: &ScenarioFile, name: Option<&str>) -> Result<Run> {
    let runs = file.runs()?;
    match name {
        None => runs
            .into_iter()
            .next()
            .ok_or_else(|| anyhow!("the scenario has no run")),
        Some(name) => {
            let names: Vec<String> = runs.iter().map(|r| r.name.clone()).collect();
            runs.into_iter()
                .find(|r| r.name == name)
                .ok_or_else(|| anyhow!("no run \"{name}\" (runs: {})", names.join(", ")))
        }
    }
}

/// Options of `twr region`.
#[derive(Clone, Debug)]
pub struct RegionOptions {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Run name (default the first).
    pub run: Option<String>,
    /// x axis text `VAR:MIN:MAX:N`.
    pub x: String,
    /// y axis text.
    pub y: String,
    /// Horizon [s].
    pub horizon: f64,
    /// Pitch tolerance [deg].
    pub tol_theta_deg: f64,
    /// Pitch-rate tolerance [rad/s].
    pub tol_rate: f64,
    /// Shard `I/N`.
    pub shard: Option<String>,
    /// Communication step override [s] (default: the run's).
    pub step: Option<f64>,
    /// FMU directory.
    pub fmu_dir: PathBuf,
    /// Output directory (default `<target>/region/<run>`).
    pub out: Option<PathBuf>,
    /// Target directory for the default output.
    pub target: PathBuf,
    /// Worker threads (default: the number of cores).
    pub threads: Option<usize>,
}

fn print_summary(csv: &RegionCsv) {
    println!("{}", csv.header.criterion);
    let counts: Vec<String> = csv
        .counts()
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(v, n)| format!("{} {n}", v.as_str()))
        .collect();
    println!("{} points: {}", csv.points.len(), counts.join(", "));
}

/// `twr region`: sweeps, writes `<out>/region.csv` (or `region-shard-I-of-N.csv`) and,
/// for a complete grid, the map.
pub fn command(o: &RegionOptions) -> Result<()> {
    let file = ScenarioFile::from_file(&o.scenario)?;
    let mut run = select_run(&file, o.run.as_deref())?;
    if let Some(step) = o.step {
        ensure!(step.is_finite() && step > 0.0, "--step {step}: must be > 0");
        run.step = step;
    }
    let open = |id: &str| {
        let path = o.fmu_dir.join(format!("{id}.fmu"));
        crate::open(&path).with_context(|| {
            format!(
                "opening {} (build and pack the FMUs: twr pack)",
                path.display()
            )
        })
    };
    let (plant, controller) = (open("TwrPlant")?, open(&run.controller)?);
    let shard = o.shard.as_deref().map_or(Ok((0, 1)), parse_shard)?;
    let out = o
        .out
        .clone()
        .unwrap_or_else(|| o.target.join("region").join(&run.name));
    let spec = SweepSpec {
        scenario: o.scenario.display().to_string(),
        run,
        plant: &plant,
        controller: &controller,
        x: o.x.parse()?,
        y: o.y.parse()?,
        criterion: Criterion {
            horizon: o.horizon,
            tol_theta: o.tol_theta_deg.to_radians(),
            tol_rate: o.tol_rate,
            hold: 1.0,
        },
        shard,
        threads: o.threads,
        progress: true,
    };
    let result = sweep(&spec)?;
    let s = result.stats;
    print_summary(&result.csv);
    println!(
        "{} simulated, {} steps, {:.3} s on {} threads ({} plant + {} controller instances)",
        s.simulated,
        s.steps,
        s.wall.as_secs_f64(),
        s.threads,
        s.plant_instances,
        s.controller_instances
    );
    let csv_path = if shard.1 == 1 {
        out.join("region.csv")
    } else {
        out.join(format!("region-shard-{}-of-{}.csv", shard.0, shard.1))
    };
    result.csv.write(&csv_path)?;
    println!("wrote {}", csv_path.display());
    if shard.1 == 1 {
        let (png, svg) = plot_map(&out.join("region"), &result.csv)?;
        println!("wrote {} and {}", png.display(), svg.display());
    }
    Ok(())
}

/// `twr region merge`: joins shard CSVs into `out` and draws the map beside it.
pub fn merge_command(parts: &[PathBuf], out: &Path) -> Result<()> {
    let parts = parts
        .iter()
        .map(|p| RegionCsv::from_file(p))
        .collect::<Result<Vec<_>>>()?;
    let merged = merge(&parts)?;
    merged.write(out)?;
    print_summary(&merged);
    let (png, svg) = plot_map(&out.with_extension(""), &merged)?;
    println!(
        "wrote {}, {} and {}",
        out.display(),
        png.display(),
        svg.display()
    );
    Ok(())
}
