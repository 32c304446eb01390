//! Certified bump crossings, estimated by sampling: from which starts on the flat before
//! a bump does the sampled loop cross it within the torque, lift-off and slip limits and
//! end inside the flat-ground basin ([`crate::certificate`]) of the same law?
//!
//! On curved ground no quadratic V decreases (lfbc.rs: V1's zero set moves with the
//! slope), so what can be certified is a crossing: a reachability statement about the
//! map from a start (θ0, ẋ0) at the run-up's beginning to the whole run. Each start is
//! simulated (the plant's integrator, the torque held over each 1 ms step, the
//! controller reading the contact angle α the plant reports) until, past the bump's end,
//! its closed-loop state is deep in the basin (V below half its level), or it breaks a
//! limit, or the horizon ends. Its margin g = max(the largest normalized limit value
//! over the run (|T|/T_max − 1, −N/W, (|F_t| − μN)/W, at every step's start), the
//! smallest V/c − 1 after the bump, floored at −1/2) is < 0 exactly when it crosses
//! and enters the basin. As in the certified basins, a cell of the start grid is
//! certified when g at its corners stays below −(L_θ Δθ + L_ẋ Δẋ)/2, with L the largest
//! difference quotients of g on the cell's edges and the edges next to them, doubled: a
//! measured bound, not a proof.

use twr_model::dopri5::Tolerance;
use twr_model::stepper::{StepEnd, Stepper};
use twr_model::terrain::Bump;
use twr_model::{Params, Robot, State};

use crate::certificate::{CONDITIONS, Certificate, LoopController, limit_margins};

/// V/c − 1 at which a crossing run stops: half the basin's level.
const DEEP: f64 = 0.5;
use crate::measurement::Measurement;

/// One crossing experiment.
#[derive(Clone, Debug)]
pub struct Crossing {
    /// The robot.
    pub params: Params,
    /// The bump.
    pub bump: Bump,
    /// Distance on the flat before the bump's foot where the run starts \[m\].
    pub run_up: f64,
    /// Speed reference [m/s].
    pub v_ref: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Torque limit the loop must stay under [N m].
    pub t_max: f64,
    /// Communication step \[s\].
    pub h: f64,
    /// The plant's integrator tolerance.
    pub tol: Tolerance,
    /// Simulated time at most \[s\].
    pub horizon: f64,
}

/// How one start ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossingRun {
    /// g < 0: crossed and entered the basin, within the limits.
    pub margin: f64,
    /// What decided: "crossed", or the limit broken ("|T| < T_max", "N > 0",
    /// "|F_t| < mu N", "ground"), or "horizon" (never entered the basin).
    pub outcome: &'static str,
    /// When it entered the basin or failed \[s\].
    pub time: f64,
    /// Where the wheel was then \[m\].
    pub x: f64,
}

/// The certified start set on a grid of (θ0, ẋ0).
#[derive(Clone, Debug, PartialEq)]
pub struct CrossingSet {
    /// θ0 grid \[rad\].
    pub theta0: Vec<f64>,
    /// ẋ0 grid [m/s].
    pub x_dot0: Vec<f64>,
    /// runs\[i\]\[j\]: the start (theta0\[i\], x_dot0\[j\]).
    pub runs: Vec<Vec<CrossingRun>>,
    /// certified\[i\]\[j\]: the cell \[θ0_i, θ0_(i+1)\] × \[ẋ0_j, ẋ0_(j+1)\] is certified.
    pub certified: Vec<Vec<bool>>,
    /// The largest of the cells' Lipschitz estimates of g in θ0 [1/rad] and ẋ0 [s/m]
    /// (each cell's own: its neighbourhood's difference quotients, doubled).
    pub lipschitz: (f64, f64),
}

impl Crossing {
    /// The run from (θ0, ẋ0) at x = bump start − run-up, θ̇0 = 0, the controller as given
    /// (its integral, if any, as it is: zero for a fresh one).
    pub fn run<C: LoopController>(
        &self,
        controller: &C,
        basin: &Certificate,
        theta0: f64,
        x_dot0: f64,
    ) -> CrossingRun {
        let fail = |outcome, time, x| CrossingRun {
            margin: 1.0,
            outcome,
            time,
            x,
        };
        let (start, end) = match twr_model::Terrain::curved_extent(&self.bump) {
            Some(e) => (e.start, e.end),
            None => (self.bump.center(), self.bump.center()),
        };
        let Ok(robot) = Robot::new(self.params, self.bump) else {
            return fail("ground", 0.0, start - self.run_up);
        };
        let s0 = State {
            x: start - self.run_up,
            x_dot: x_dot0,
            theta: theta0,
            theta_dot: 0.0,
            phi: 0.0,
        };
        let Ok(mut plant) = Stepper::new(robot.clone(), self.tol, s0) else {
            return fail("ground", 0.0, start - self.run_up);
        };
        let mut law = controller.clone();
        let mut worst = f64::NEG_INFINITY;
        let mut closest = f64::INFINITY;
        let mut saved = vec![0.0; C::STATE_LEN];
        let steps = (self.horizon / self.h).ceil() as usize;
        for k in 0..steps {
            let t = k as f64 * self.h;
            let s = plant.state();
            if s.x > end {
                law.save(&mut saved);
                let x = crate::certificate::SampledLoop::<C>::state(
                    &saved,
                    s.x_dot,
                    s.theta,
                    s.theta_dot,
                );
                let v = basin.value(&x[..basin.dim]) / basin.level - 1.0;
                closest = closest.min(v);
                // Deep inside (V below half the level): the margin no longer depends on
                // where the run stops.
                if closest <= -DEEP {
                    return CrossingRun {
                        margin: worst.max(-DEEP),
                        outcome: "crossed",
                        time: t,
                        x: s.x,
                    };
                }
            }
            let m = Measurement {
                x_dot: s.x_dot,
                theta: s.theta,
                theta_dot: s.theta_dot,
                alpha: robot.alpha(&s),
                phi: s.phi,
                v_ref: self.v_ref,
            };
            let torque = law.torque(&m);
            let f = plant.contact_forces(torque);
            let g = limit_margins(&self.params, torque, self.t_max, &f, self.mu);
            for (gi, name) in g.iter().zip(&CONDITIONS[1..]) {
                if gi.is_nan() || *gi >= 0.0 {
                    return CrossingRun {
                        margin: if gi.is_nan() { 1.0 } else { gi.clamp(0.0, 1.0) },
                        outcome: name,
                        time: t,
                        x: s.x,
                    };
                }
                worst = worst.max(*gi);
            }
            if !matches!(plant.step(torque, t, self.h, true), Ok(StepEnd::Complete)) {
                return fail("ground", t, plant.state().x);
            }
            law.advance(&m, self.h);
        }
        // Entered the basin but not deep: crossed, with its margin; never entered: failed.
        CrossingRun {
            margin: worst.max(closest.min(1.0)),
            outcome: if closest < 0.0 { "crossed" } else { "horizon" },
            time: self.horizon,
            x: plant.state().x,
        }
    }
}

impl CrossingSet {
    /// The starts that failed before the bump's foot `foot`, on it (up to `end`), and
    /// after it \[m\].
    pub fn failures_by_place(&self, foot: f64, end: f64) -> (usize, usize, usize) {
        let failed: Vec<&CrossingRun> = self
            .runs
            .iter()
            .flatten()
            .filter(|r| r.margin >= 0.0)
            .collect();
        let before = failed.iter().filter(|r| r.x < foot).count();
        let on = failed.iter().filter(|r| r.x >= foot && r.x <= end).count();
        (before, on, failed.len() - before - on)
    }

    /// The certified cells of the grid θ0 × ẋ0 from the runs of its starts, `runs[i + n j]`
    /// the start (theta0\[i\], x_dot0\[j\]) (n = θ0 points).
    pub fn from_runs(theta0: &[f64], x_dot0: &[f64], flat: &[CrossingRun]) -> CrossingSet {
        let (n, m) = (theta0.len(), x_dot0.len());
        assert_eq!(flat.len(), n * m, "one run per start");
        let runs: Vec<Vec<CrossingRun>> = (0..n)
            .map(|i| (0..m).map(|j| flat[i + n * j]).collect())
            .collect();
        // Difference quotients along each grid edge whose ends both crossed (g is
        // smooth there); 0 where one end failed (such a cell is not certified anyway).
        let quotient = |a: CrossingRun, b: CrossingRun, d: f64| {
            if a.margin < 0.0 && b.margin < 0.0 {
                (a.margin - b.margin).abs() / d
            } else {
                0.0
            }
        };
        let along_theta =
            |i: usize, j: usize| quotient(runs[i][j], runs[i + 1][j], theta0[i + 1] - theta0[i]);
        let along_x =
            |i: usize, j: usize| quotient(runs[i][j], runs[i][j + 1], x_dot0[j + 1] - x_dot0[j]);
        // A cell's constants: the largest quotient on its edges and on the edges next to
        // them (the cell's neighbourhood, as the basins' per-shell estimates), doubled.
        let (mut lt_max, mut lx_max) = (0.0f64, 0.0f64);
        let certified = (0..n.saturating_sub(1))
            .map(|i| {
                (0..m.saturating_sub(1))
                    .map(|j| {
                        let mut lt = 0.0f64;
                        for ii in i.saturating_sub(1)..(i + 2).min(n - 1) {
                            for jj in j..=j + 1 {
                                lt = lt.max(along_theta(ii, jj));
                            }
                        }
                        let mut lx = 0.0f64;
                        for jj in j.saturating_sub(1)..(j + 2).min(m - 1) {
                            for ii in i..=i + 1 {
                                lx = lx.max(along_x(ii, jj));
                            }
                        }
                        let (lt, lx) = (2.0 * lt, 2.0 * lx);
                        lt_max = lt_max.max(lt);
                        lx_max = lx_max.max(lx);
                        // Every point of the cell is within half its sides of a corner.
                        let slack = lt * (theta0[i + 1] - theta0[i]) * 0.5
                            + lx * (x_dot0[j + 1] - x_dot0[j]) * 0.5;
                        [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
                            .iter()
                            .all(|&(a, b)| runs[a][b].margin + slack < 0.0)
                    })
                    .collect()
            })
            .collect();
        let (lt, lx) = (lt_max, lx_max);
        CrossingSet {
            theta0: theta0.to_vec(),
            x_dot0: x_dot0.to_vec(),
            runs,
            certified,
            lipschitz: (lt, lx),
        }
    }

    /// The starts that crossed, of all.
    pub fn crossed(&self) -> (usize, usize) {
        let all = self.runs.iter().flatten();
        let n = all.clone().count();
        (all.filter(|r| r.margin < 0.0).count(), n)
    }

    /// The certified cells, of all.
    pub fn certified_cells(&self) -> (usize, usize) {
        let all = self.certified.iter().flatten();
        let n = all.clone().count();
        (all.filter(|c| **c).count(), n)
    }

    /// The largest interval of θ0 around `theta` covered by certified cells in the row of
    /// cells that holds ẋ0 = `x_dot` (None: that point's cell is not certified).
    pub fn theta_extent(&self, theta: f64, x_dot: f64) -> Option<(f64, f64)> {
        let j = cell(&self.x_dot0, x_dot)?;
        let i = cell(&self.theta0, theta)?;
        let row: Vec<bool> = self.certified.iter().map(|c| c[j]).collect();
        run_around(&row, i).map(|(a, b)| (self.theta0[a], self.theta0[b + 1]))
    }

    /// The largest interval of ẋ0 around `x_dot` covered by certified cells in the
    /// column of cells that holds θ0 = `theta`.
    pub fn x_dot_extent(&self, theta: f64, x_dot: f64) -> Option<(f64, f64)> {
        let i = cell(&self.theta0, theta)?;
        let j = cell(&self.x_dot0, x_dot)?;
        run_around(&self.certified[i], j).map(|(a, b)| (self.x_dot0[a], self.x_dot0[b + 1]))
    }
}

/// The index of the grid cell [g_k, g_(k+1)] holding `v`.
fn cell(grid: &[f64], v: f64) -> Option<usize> {
    (0..grid.len().saturating_sub(1)).find(|&k| grid[k] <= v && v <= grid[k + 1])
}

/// The run of `true` around index `k`.
fn run_around(row: &[bool], k: usize) -> Option<(usize, usize)> {
    if !*row.get(k)? {
        return None;
    }
    let mut a = k;
    while a > 0 && row[a - 1] {
        a -= 1;
    }
    let mut b = k;
    while b + 1 < row.len() && row[b + 1] {
        b += 1;
    }
    Some((a, b))
}
