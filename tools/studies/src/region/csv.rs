//! The region CSV: a header of `# key = value` lines that identifies the map (run,
//! axes, criterion, shard), then one row per point; written, read back and merged.

use std::path::Path;
use std::str::FromStr;
use twr_registry::{ControlLaw, RegistryEntry};

use anyhow::{Context, Result, anyhow, bail, ensure};
use nalgebra::DMatrix;
use twr_control::{CONDITIONS, Certificate, ControlError, Lfbc, LfbcGains, LfbcParams, Method};
use twr_model::{Params, Preset};

use super::axis::{Axis, Var};
use super::criterion::{Criterion, Kind, Verdict};
use crate::scenario::Run;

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
    /// Simulated time at which the point ended \[s\] (0 when infeasible).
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
    /// Communication step \[s\].
    pub step: f64,
    /// For the LFBC guaranteed set: the run's operating point and gains.
    pub lfbc: Option<LfbcSetup>,
    /// The certified set used (criterion `certified` or the early stop).
    pub certificate: Option<CertifiedSlice>,
    /// Why the early stop was off though asked for (no certified set for this run).
    pub certificate_note: Option<String>,
    /// This shard `(i, n)`; `(0, 1)` for everything.
    pub shard: (usize, usize),
}

/// A certified set and the run's start state (ẋ0, θ0, θ̇0) that the axes override: the
/// map draws the set's slice through it.
#[derive(Clone, Debug, PartialEq)]
pub struct CertifiedSlice {
    /// The certificate.
    pub certificate: Certificate,
    /// ẋ0 [m/s], θ0 \[rad\], θ̇0 [rad/s] of the run.
    pub start: [f64; 3],
}

/// A region map: header and points sorted by index.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionCsv {
    /// The header.
    pub header: RegionHeader,
    /// The points, sorted by index.
    pub points: Vec<Point>,
}

/// The operating point and gains of an LFBC run, for its guaranteed set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LfbcSetup {
    /// Initial speed ẋ0 [m/s].
    pub x_dot: f64,
    /// Slope α \[rad\].
    pub alpha: f64,
    /// Speed reference [m/s].
    pub v_ref: f64,
    /// The controller's gains (its start values or the FMU's defaults).
    pub gains: LfbcGains,
    /// The controller's `guard`.
    pub guard: f64,
    /// The plant's friction coefficient μ.
    pub mu: f64,
    /// The torque limit: the smaller of the controller's and the plant's `T_max` [N m].
    pub t_max: f64,
}

impl LfbcSetup {
    /// The run's values; gains the run does not set take TwrLfbc's start values (the
    /// library's defaults).
    pub fn of_run(run: &Run) -> Self {
        let defaults = LfbcParams::DEFAULT;
        let c = &run.controller_parameters;
        let real = |name| Run::real(c, name);
        LfbcSetup {
            x_dot: Run::real(&run.plant, "x_dot0").unwrap_or(0.0),
            alpha: run.slope(),
            v_ref: run.v_ref.at(0.0),
            gains: LfbcGains {
                k1: real("k1").unwrap_or(defaults.gains.k1),
                kd: real("kd").unwrap_or(defaults.gains.kd),
                kz: real("kz").unwrap_or(defaults.gains.kz),
            },
            guard: real("guard").unwrap_or(defaults.guard),
            mu: Run::real(&run.plant, "mu").unwrap_or(0.8),
            t_max: real("T_max")
                .unwrap_or(defaults.t_max)
                .min(Run::real(&run.plant, "T_max").unwrap_or(f64::INFINITY)),
        }
    }

    /// The run's LFBC for robot `params`, designed on the run's slope: its
    /// [`Lfbc::guaranteed_set_with_limits`] at the run's speed, reference and friction is
    /// the set to outline.
    pub fn controller(&self, params: Params) -> Result<Lfbc, ControlError> {
        Lfbc::new(&LfbcParams {
            robot: params,
            gains: self.gains,
            guard: self.guard,
            design_slope: self.alpha,
            t_max: self.t_max,
        })
    }
}

impl RegionHeader {
    /// The LFBC whose guaranteed set the map outlines (TwrLfbc with (theta0, theta_dot0)
    /// axes), with the set's speed and reference.
    pub fn guaranteed_set_controller(&self) -> Option<(Lfbc, LfbcSetup)> {
        let setup = self.lfbc?;
        let preset: Preset = self.preset.parse().ok()?;
        Some((setup.controller(preset.params()).ok()?, setup))
    }

    pub(super) fn is_lfbc_plane(controller: &str, x: &Axis, y: &Axis) -> bool {
        RegistryEntry::law_of(controller) == Some(ControlLaw::Lfbc)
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
            format!("criterion_kind = {}", self.criterion.kind.as_str()),
            format!("tol_speed = {}", self.criterion.tol_speed),
            format!("certified_stop = {}", self.criterion.certified_stop),
            format!("step = {}", self.step),
        ];
        if let Some(CertifiedSlice {
            certificate: c,
            start,
        }) = &self.certificate
        {
            lines.push(format!(
                "certificate_start = {} {} {}",
                start[0], start[1], start[2]
            ));
            let mut numbers = vec![
                c.dim as f64,
                c.level,
                c.h,
                c.spectral_radius,
                c.evaluations as f64,
            ];
            numbers.extend(c.lipschitz.iter().flat_map(|(u, r)| [*u, *r]));
            numbers.extend(&c.equilibrium);
            numbers.extend(c.p.transpose().iter());
            let text: Vec<String> = numbers.iter().map(|v| v.to_string()).collect();
            lines.push(format!("certificate = {}", text.join(" ")));
            lines.push(format!("certificate_binding = {}", c.binding));
            lines.push(match c.method {
                Method::Sampled => "certificate_method = sampled".to_owned(),
                Method::Proven {
                    sampled_level,
                    contraction,
                    boxes,
                } => format!("certificate_method = proven {sampled_level} {contraction} {boxes}"),
            });
            lines.push(format!(
                "certified set: V = (X - X_e)' P (X - X_e) <= {} with X = [{}], {}",
                c.level,
                if c.dim == 4 {
                    "integral of (x_dot - v_ref), x_dot, theta, theta_dot"
                } else {
                    "x_dot, theta, theta_dot"
                },
                c.method_text()
            ));
        }
        if let Some(note) = &self.certificate_note {
            lines.push(format!("certified_stop_off = {note}"));
        }
        if let Some(s) = self.lfbc {
            lines.push(format!(
                "lfbc = {} {} {} {} {} {} {} {} {}",
                s.x_dot,
                s.alpha,
                s.v_ref,
                s.gains.k1,
                s.gains.kd,
                s.gains.kz,
                s.guard,
                s.mu,
                s.t_max
            ));
        }
        lines.push(format!("criterion: {}", self.criterion));
        lines.push(format!("shard = {}/{}", self.shard.0, self.shard.1));
        lines
    }
}

/// The `certificate` header line: dim, level, h, spectral radius, evaluations, 4 × (L_u,
/// L_r), X_e, P row by row.
fn parse_certificate(
    text: &str,
    binding: Option<&str>,
    method: Option<&str>,
) -> Result<Certificate> {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| anyhow!("header \"certificate\" is not a list of numbers"))?;
    let dim = v.first().copied().unwrap_or(0.0);
    ensure!(
        dim == 3.0 || dim == 4.0,
        "header \"certificate\": the dimension must be 3 or 4"
    );
    let n = dim as usize;
    ensure!(
        v.len() == 13 + n + n * n && v.iter().all(|x| x.is_finite()),
        "header \"certificate\": expected {} finite numbers",
        13 + n + n * n
    );
    let binding = CONDITIONS
        .into_iter()
        .chain(["ground"])
        .find(|c| Some(*c) == binding)
        .unwrap_or("ground");
    let lip = |k: usize| (v[5 + 2 * k], v[6 + 2 * k]);
    // Maps written before the proofs: sampled.
    let method = match method.map(str::split_whitespace).map(|mut w| (w.next(), w)) {
        None | Some((Some("sampled"), _)) => Method::Sampled,
        Some((Some("proven"), rest)) => {
            let n: Vec<f64> = rest
                .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0))
                .collect::<Option<_>>()
                .filter(|n: &Vec<f64>| n.len() == 3)
                .ok_or_else(|| {
                    anyhow!("header \"certificate_method\": expected proven and 3 numbers")
                })?;
            Method::Proven {
                sampled_level: n[0],
                contraction: n[1],
                boxes: n[2] as usize,
            }
        }
        Some(_) => bail!("header \"certificate_method\": expected sampled or proven"),
    };
    Ok(Certificate {
        method,
        dim: n,
        level: v[1],
        h: v[2],
        spectral_radius: v[3],
        evaluations: v[4] as usize,
        lipschitz: [lip(0), lip(1), lip(2), lip(3)],
        equilibrium: v[13..13 + n].to_vec(),
        p: DMatrix::from_row_slice(n, n, &v[13 + n..]),
        binding,
    })
}

pub(super) fn parse_shard(s: &str) -> Result<(usize, usize)> {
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
        // The first line that is not a comment names the columns.
        let mut columns: Option<&str> = None;
        for line in text.lines() {
            if let Some(c) = line.strip_prefix("# ") {
                if let Some((k, v)) = c.split_once(" = ") {
                    kv.insert(k.to_owned(), v.to_owned());
                }
            } else if line.trim().is_empty() {
            } else if columns.is_none() {
                columns = Some(line);
            } else {
                rows.push(line.to_owned());
            }
        }
        let columns = columns.ok_or_else(|| anyhow!("no column line (X,Y,verdict,t_end)"))?;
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
                // Maps written before the limits were explicit have 7 numbers.
                ensure!(
                    n.len() == 7 || n.len() == 9,
                    "bad lfbc line: x_dot alpha v_ref k1 kd kz guard [mu T_max] expected"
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
                    mu: n.get(7).copied().unwrap_or(0.8),
                    t_max: n.get(8).copied().unwrap_or(LfbcParams::DEFAULT.t_max),
                })
            }
            None => None,
        };
        // Maps written before the criterion kinds were options: pitch, no certificate.
        let kind: Kind = kv
            .get("criterion_kind")
            .map_or(Ok(Kind::Pitch), |k| k.parse())?;
        let tol_speed = kv.get("tol_speed").map_or(Ok(0.05), |_| num("tol_speed"))?;
        let certified_stop = kv.get("certified_stop").is_some_and(|v| v == "true");
        let certificate = match kv.get("certificate") {
            None => None,
            Some(v) => {
                let certificate = parse_certificate(
                    v,
                    kv.get("certificate_binding").map(String::as_str),
                    kv.get("certificate_method").map(String::as_str),
                )?;
                let start: Vec<f64> = get("certificate_start")?
                    .split_whitespace()
                    .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite()))
                    .collect::<Option<_>>()
                    .filter(|v: &Vec<f64>| v.len() == 3)
                    .ok_or_else(|| anyhow!("header \"certificate_start\": expected 3 numbers"))?;
                Some(CertifiedSlice {
                    certificate,
                    start: [start[0], start[1], start[2]],
                })
            }
        };
        let header = RegionHeader {
            scenario: get("scenario")?,
            run: get("run")?,
            controller: get("controller")?,
            preset: get("preset")?,
            x: get("x")?.parse()?,
            y: get("y")?.parse()?,
            criterion: Criterion {
                kind,
                horizon: num("horizon")?,
                tol_theta: num("tol_theta")?,
                tol_rate: num("tol_rate")?,
                tol_speed,
                hold: num("hold")?,
                certified_stop,
                prove: matches!(
                    certificate.as_ref().map(|c| c.certificate.method),
                    Some(Method::Proven { .. })
                ),
            },
            step: num("step")?,
            lfbc,
            certificate,
            certificate_note: kv.get("certified_stop_off").cloned(),
            shard: parse_shard(&get("shard")?)?,
        };
        // A header may claim any grid: it must be one a sweep could have made.
        let total = twr_common::limits::grid_points(header.x.n, header.y.n, 1, 1, true)?;
        ensure!(
            rows.len() as u64 <= total,
            "{} rows for a grid of {total} points",
            rows.len()
        );
        let h = &header.criterion.horizon;
        for (k, v) in [
            ("horizon", *h),
            ("tol_theta", header.criterion.tol_theta),
            ("tol_rate", header.criterion.tol_rate),
            ("step", header.step),
        ] {
            ensure!(
                v.is_finite() && v > 0.0,
                "header \"{k}\" = {v} is not a positive number"
            );
        }
        // Named after the swept variables (earlier maps: x,y).
        let named = format!("{},{},verdict,t_end", header.x.column(), header.y.column());
        ensure!(
            columns == named || columns == "x,y,verdict,t_end",
            "the column line is \"{columns}\", expected \"{named}\" (the axes of the header)"
        );
        let mut points = Vec::with_capacity(rows.len());
        for (line, row) in rows.iter().enumerate() {
            let bad = || anyhow!("data row {}: \"{row}\"", line + 1);
            let f: Vec<&str> = row.split(',').collect();
            ensure!(f.len() == 4, "{}: expected {named}", bad());
            let number = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite());
            let (x, y) = number(f[0]).zip(number(f[1])).ok_or_else(bad)?;
            let (ix, iy) = header
                .x
                .index_of(x)
                .zip(header.y.index_of(y))
                .ok_or_else(|| anyhow!("{} is not on the grid", bad()))?;
            let t_end = number(f[3])
                .filter(|t| *t >= 0.0)
                .ok_or_else(|| anyhow!("{}: t_end is not a time >= 0", bad()))?;
            points.push(Point {
                index: iy * header.x.n + ix,
                x,
                y,
                verdict: f[2].parse().with_context(bad)?,
                t_end,
            });
        }
        points.sort_by_key(|p| p.index);
        Ok(RegionCsv { header, points })
    }
}

impl RegionCsv {
    /// The CSV text: `# ` header comment lines, then the columns (the swept variables, as
    /// in `theta0_deg,theta_dot0,verdict,t_end`) and one row per point.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        for line in self.header.lines() {
            s.push_str("# ");
            s.push_str(&line);
            s.push('\n');
        }
        s.push_str(&format!(
            "{},{},verdict,t_end\n",
            self.header.x.column(),
            self.header.y.column()
        ));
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
        twr_common::output::write_text(path, &self.to_csv())
    }

    /// Counts per verdict, in [`Verdict::ALL`] order.
    pub fn counts(&self) -> [(Verdict, usize); 8] {
        Verdict::ALL.map(|v| (v, self.points.iter().filter(|p| p.verdict == v).count()))
    }
}

/// Joins shard maps of one grid: same header but for the shard, no duplicate point, every
/// grid point present.
pub fn merge(parts: &[RegionCsv]) -> Result<RegionCsv> {
    let first = parts.first().ok_or_else(|| anyhow!("nothing to merge"))?;
    let mut header = first.header.clone();
    header.shard = (0, 1);
    // Bounded when the header was read.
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
