//! What the claims are checked against: the transient runs and the region maps of one
//! `twr reproduce`, and the measures taken of them.

use std::collections::HashMap;

use anyhow::{Result, anyhow};
use twr_model::Params;

use super::figures::RegionFigure;
use crate::region::{RegionCsv, Var, Verdict as PointVerdict};
use crate::report::RunResult;

/// A region map computed for the report.
pub struct Map {
    pub figure: RegionFigure,
    pub csv: RegionCsv,
    pub seconds: f64,
}

/// What the claims are checked against: the runs and one variant's maps.
pub struct Evidence<'a> {
    pub runs: &'a HashMap<String, RunResult>,
    pub maps: &'a HashMap<&'static str, Map>,
}

impl Evidence<'_> {
    pub fn run(&self, name: &str) -> Result<&RunResult> {
        self.runs
            .get(name)
            .ok_or_else(|| anyhow!("run {name} is missing"))
    }

    pub fn map(&self, id: &str) -> Result<&RegionCsv> {
        self.maps
            .get(id)
            .map(|m| &m.csv)
            .ok_or_else(|| anyhow!("map {id} is missing"))
    }
}

/// Share of the simulated points of a map (not infeasible) that converged.
pub fn converged_share(map: &RegionCsv) -> f64 {
    let simulated = map
        .points
        .iter()
        .filter(|p| p.verdict != PointVerdict::Infeasible)
        .count();
    let converged = map
        .points
        .iter()
        .filter(|p| p.verdict.is_converged())
        .count();
    if simulated == 0 {
        0.0
    } else {
        converged as f64 / simulated as f64
    }
}

/// The converged points of the grid row at exactly `y` (axis units): their x range and
/// how many there are, or `Err` if the grid has no such row (maps of `twr reproduce` have
/// odd sizes, so 0 is a grid value).
pub fn converged_x_range(map: &RegionCsv, y: f64) -> Result<Option<(f64, f64, usize)>> {
    let row: Vec<&crate::region::Point> = map.points.iter().filter(|p| p.y == y).collect();
    if row.is_empty() {
        return Err(anyhow!(
            "the map {} × {} has no row at {} = {y}",
            map.header.x,
            map.header.y,
            map.header.y.var.name()
        ));
    }
    let xs: Vec<f64> = row
        .iter()
        .filter(|p| p.verdict.is_converged())
        .map(|p| p.x)
        .collect();
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok((lo <= hi).then_some((lo, hi, xs.len())))
}

/// Per grid column (x value, axis units): the number of converged points.
pub fn converged_per_column(map: &RegionCsv) -> Vec<(f64, usize)> {
    let n = map.header.x.n;
    let mut columns: Vec<(f64, usize)> = (0..n).map(|i| (map.header.x.value(i), 0)).collect();
    for p in &map.points {
        if p.verdict.is_converged() {
            columns[p.index % n].1 += 1;
        }
    }
    columns
}

pub fn settled(r: &RunResult) -> Option<(f64, f64)> {
    let m = r.metrics.as_ref()?;
    Some((m.settling_time?, m.peak_torque))
}

pub fn percent(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// The torque limit of Table 2-1's motors: two motors, K_t = 0.1911 N m/A at 5 A.
pub const MOTOR_LIMIT: f64 = 2.0 * 0.1911 * 5.0;

/// θ̈ of the robot at rest on a plane of slope `alpha`, pitch `theta`, torque `torque`.
pub fn pitch_acceleration_at_rest(p: &Params, alpha: f64, theta: f64, torque: f64) -> Result<f64> {
    let terrain = twr_model::terrain::Incline::new(alpha).map_err(|e| anyhow!("{e}"))?;
    let robot = twr_model::Robot::new(*p, terrain).map_err(|e| anyhow!("{e}"))?;
    let state = twr_model::State {
        x: 0.0,
        x_dot: 0.0,
        theta,
        theta_dot: 0.0,
        phi: 0.0,
    };
    Ok(robot.accelerations(&state, torque).theta_ddot)
}

/// The first x in [a, b] (to 1 µm) where `pred` holds, by scanning then bisection.
pub fn first_x_where(a: f64, b: f64, pred: impl Fn(f64) -> bool) -> f64 {
    let n = 20_000;
    let mut prev = a;
    for i in 1..=n {
        let x = a + (b - a) * i as f64 / n as f64;
        if pred(x) {
            let (mut lo, mut hi) = (prev, x);
            while hi - lo > 1e-6 {
                let mid = 0.5 * (lo + hi);
                if pred(mid) { hi = mid } else { lo = mid }
            }
            return hi;
        }
        prev = x;
    }
    f64::NAN
}

/// (points inside the LFBC guaranteed set, how many of them converged), if the map has one.
pub fn guaranteed_points_converged(map: &RegionCsv) -> Option<(usize, usize)> {
    let (lfbc, setup) = map.header.guaranteed_set_controller()?;
    let set = lfbc
        .guaranteed_set_with_limits(setup.x_dot, setup.v_ref, setup.mu)
        .0;
    let (x, y) = (map.header.x, map.header.y);
    let (mut inside, mut ok) = (0, 0);
    for p in &map.points {
        let (ix, iy) = (p.index % x.n, p.index / x.n);
        let (a, b) = (x.si(ix), y.si(iy));
        let (theta, theta_dot) = match x.var {
            Var::Theta0 => (a, b),
            _ => (b, a),
        };
        if set.contains(theta, theta_dot) {
            inside += 1;
            ok += usize::from(p.verdict.is_converged());
        }
    }
    Some((inside, ok))
}
