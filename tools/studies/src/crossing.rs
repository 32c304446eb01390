//! `twr crossing`: certified crossings of the thesis' bump ([`twr_control::crossing`],
//! estimated by sampling) for the gain-scheduled LQR and the LFBC (tangent-plane law),
//! the chapter-4 body, over a range of v_ref: from which starts (θ0, ẋ0) on the flat
//! 1 m before the bump's foot (θ̇0 = 0, the integral 0) the loop crosses within the
//! limits and ends inside its flat-ground basin.

use std::fmt::Write as _;
use std::time::Instant;

use rayon::prelude::*;
use twr_control::{
    AlphaSource, Crossing, CrossingRun, CrossingSet, GainScheduled, GainScheduledParams, Lfbc,
    LfbcParams, LoopController, SampledLoop, Sampling,
};
use twr_model::Params;
use twr_model::dopri5::Tolerance;
use twr_model::terrain::Bump;

/// The start grid: θ0 from −max to +max \[deg\] in `theta_step`, ẋ0 in [lo, hi] [m/s] in
/// `x_dot_step`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartGrid {
    /// Largest |θ0| \[deg\].
    pub theta_max_deg: f64,
    /// θ0 step \[deg\].
    pub theta_step_deg: f64,
    /// ẋ0 range [m/s].
    pub x_dot: (f64, f64),
    /// ẋ0 step [m/s].
    pub x_dot_step: f64,
}

impl StartGrid {
    /// ±80° in 5°, ẋ0 from −1 to 3 m/s in 0.25: 561 starts.
    pub const DEFAULT: StartGrid = StartGrid {
        theta_max_deg: 80.0,
        theta_step_deg: 5.0,
        x_dot: (-1.0, 3.0),
        x_dot_step: 0.25,
    };

    /// ±80° in 10°, ẋ0 from −1 to 3 m/s in 0.5: 153 starts (the reproduction's).
    pub const COARSE: StartGrid = StartGrid {
        theta_max_deg: 80.0,
        theta_step_deg: 10.0,
        x_dot: (-1.0, 3.0),
        x_dot_step: 0.5,
    };

    fn axis(lo: f64, hi: f64, step: f64) -> Vec<f64> {
        let n = ((hi - lo) / step).round() as usize;
        (0..=n).map(|k| lo + k as f64 * step).collect()
    }

    fn theta0(&self) -> Vec<f64> {
        let m = self.theta_max_deg;
        Self::axis(-m, m, self.theta_step_deg)
            .into_iter()
            .map(f64::to_radians)
            .collect()
    }

    fn x_dot0(&self) -> Vec<f64> {
        Self::axis(self.x_dot.0, self.x_dot.1, self.x_dot_step)
    }
}

/// One controller at one v_ref.
#[derive(Clone, Debug)]
pub struct CrossingRow {
    /// The controller's FMU id.
    pub controller: &'static str,
    /// v_ref [m/s].
    pub v_ref: f64,
    /// The set, or why there is none (no basin on flat ground).
    pub set: Result<CrossingSet, String>,
    /// Wall time \[s\].
    pub seconds: f64,
}

const TOL: Tolerance = crate::prove::PLANE_TOLERANCE;

fn row<C: LoopController + Sync>(
    controller: &'static str,
    law: C,
    v_ref: f64,
    grid: StartGrid,
) -> CrossingRow {
    let start = Instant::now();
    let params = Params::CHAPTER_4;
    let (mu, t_max, h) = (0.8, twr_control::DEFAULT_TORQUE_LIMIT, 1e-3);
    let set = SampledLoop::new(params, 0.0, law.clone(), mu, t_max, v_ref, h, TOL)
        .and_then(|l| l.certify(Sampling::for_dim(l.dim())))
        .map_err(|e| format!("no flat-ground basin: {e}"))
        .map(|basin| {
            let crossing = Crossing {
                params,
                bump: Bump::THESIS,
                run_up: 1.0,
                v_ref,
                mu,
                t_max,
                h,
                tol: TOL,
                // The run-up, the bump and as far again, at v_ref, and 10 s to settle.
                horizon: 5.0 / v_ref.abs().max(0.05) + 10.0,
            };
            let (theta0, x_dot0) = (grid.theta0(), grid.x_dot0());
            let n = theta0.len();
            let runs: Vec<CrossingRun> = (0..n * x_dot0.len())
                .into_par_iter()
                .map(|k| crossing.run(&law, &basin, theta0[k % n], x_dot0[k / n]))
                .collect();
            CrossingSet::from_runs(&theta0, &x_dot0, &runs)
        });
    CrossingRow {
        controller,
        v_ref,
        set,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// The gain-scheduled LQR's and the LFBC's rows at each v_ref.
pub fn rows(v_refs: &[f64], grid: StartGrid) -> Result<Vec<CrossingRow>, String> {
    let text = |e: twr_control::ControlError| e.to_string();
    let gs = GainScheduled::new(&GainScheduledParams {
        robot: Params::CHAPTER_4,
        alpha_source: AlphaSource::Input,
        ..GainScheduledParams::DEFAULT
    })
    .map_err(text)?;
    let lfbc = Lfbc::new(&LfbcParams {
        robot: Params::CHAPTER_4,
        ..LfbcParams::DEFAULT
    })
    .map_err(text)?;
    let mut out = Vec::new();
    for &v in v_refs {
        out.push(row("TwrGainScheduled", gs.clone(), v, grid));
        out.push(row("TwrLfbc", lfbc.clone(), v, grid));
    }
    Ok(out)
}

/// "[a, b]" \[deg or m/s\], "≥" marks a bound at the grid's edge (the set may go on).
fn extent(e: Option<(f64, f64)>, grid: (f64, f64), scale: f64, unit: &str) -> String {
    match e {
        None => "none".to_owned(),
        Some((a, b)) => {
            let edge = |v: f64, g: f64| {
                if (v - g).abs() < 1e-9 {
                    "(grid edge)"
                } else {
                    ""
                }
            };
            format!(
                "[{:.2}{}, {:.2}{}] {unit}",
                a * scale,
                edge(a, grid.0),
                b * scale,
                edge(b, grid.1)
            )
        }
    }
}

/// The rows as a Markdown table.
pub fn table(rows: &[CrossingRow], grid: StartGrid) -> String {
    let mut s = format!(
        "Certified crossings of the thesis' bump (0.184 m, x = 1-3 m), chapter-4 body, \
         estimated by sampling: starts on the flat 1 m before the bump (theta0 +-{}° in {}°, \
         x_dot0 {} to {} m/s in {}; theta_dot0 0), crossed within the torque, lift-off and \
         slip limits and ending inside the law's flat-ground basin.\n\n\
         | controller | v_ref [m/s] | starts crossed | cells certified | theta0 extent at x_dot0 = v_ref | x_dot0 extent at theta0 = 0 | L_theta [1/rad], L_x_dot [s/m] | wall [s] |\n\
         |---|---|---|---|---|---|---|---|\n",
        grid.theta_max_deg, grid.theta_step_deg, grid.x_dot.0, grid.x_dot.1, grid.x_dot_step
    );
    for r in rows {
        match &r.set {
            Ok(set) => {
                let (c, n) = set.crossed();
                let (k, m) = set.certified_cells();
                let th = (set.theta0[0], *set.theta0.last().unwrap_or(&0.0));
                let xd = (set.x_dot0[0], *set.x_dot0.last().unwrap_or(&0.0));
                let _ = writeln!(
                    s,
                    "| {} | {} | {c} of {n} | {k} of {m} | {} | {} | {:.2}, {:.2} | {:.1} |",
                    r.controller,
                    r.v_ref,
                    extent(
                        set.theta_extent(0.0, r.v_ref),
                        th,
                        180.0 / std::f64::consts::PI,
                        "deg"
                    ),
                    extent(set.x_dot_extent(0.0, r.v_ref), xd, 1.0, "m/s"),
                    set.lipschitz.0,
                    set.lipschitz.1,
                    r.seconds
                );
            }
            Err(e) => {
                let _ = writeln!(
                    s,
                    "| {} | {} | none: {e} | | | | | {:.1} |",
                    r.controller, r.v_ref, r.seconds
                );
            }
        }
    }
    s
}
