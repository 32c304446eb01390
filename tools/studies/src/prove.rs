//! `twr prove`: the certified sets of the thesis' plane loops, the sampled estimate
//! ([`twr_control::certificate`]) beside the level proven by interval arithmetic
//! ([`twr_control::proof`]), and what each cost.
//!
//! The loops: the Table 2-1 robot on flat ground and at the gain schedule's design
//! slopes inside its slope limit (6.23°), v_ref = 0, h = 1 ms, μ = 0.8, plant tolerance
//! rtol 1e-8 (the studies' default), each controller with its default gains, without a
//! torque limit and with Table 2-1's motors (|T| ≤ 1.911 N m for both wheels).

use std::fmt::Write as _;
use std::time::Instant;

use rayon::prelude::*;
pub use twr_control::ProofBudget;
use twr_control::{
    AlphaSource, Baseline, BaselineParams, DEFAULT_TORQUE_LIMIT, GainScheduled,
    GainScheduledParams, Lfbc, LfbcParams, ProvableLaw, SampledLoop, Sampling,
};
use twr_model::Params;
use twr_model::dopri5::Tolerance;

/// The plant's tolerance in these library loops: the studies' default (rtol 1e-8, atol
/// rtol · 1e-3, as a region run's certified set takes it).
pub const PLANE_TOLERANCE: Tolerance = Tolerance {
    rtol: 1e-8,
    atol: 1e-11,
};

/// Table 2-1's motors: 0.1911 N m/A × 5 A, two wheels.
pub const MOTOR_LIMIT: f64 = 1.911;

/// One loop's two levels.
#[derive(Clone, Debug)]
pub struct ProofRow {
    /// The controller's FMU id.
    pub controller: &'static str,
    /// The plane's slope \[deg\].
    pub slope_deg: f64,
    /// The torque limit [N m] (None: none).
    pub t_max: Option<f64>,
    /// The sampled level, what bound it, and its time \[s\]; or why there is none.
    pub sampled: Result<(f64, &'static str, f64), String>,
    /// The proven level, contraction factor, boxes, time \[s\], and what failed above;
    /// or why nothing was proven.
    pub proven: Result<(f64, f64, usize, f64, &'static str), String>,
}

fn row<C: ProvableLaw>(
    controller: &'static str,
    law: Result<C, String>,
    slope_deg: f64,
    t_max: Option<f64>,
    budget: ProofBudget,
) -> ProofRow {
    let tol = PLANE_TOLERANCE;
    let limit = t_max.unwrap_or(DEFAULT_TORQUE_LIMIT);
    let mut out = ProofRow {
        controller,
        slope_deg,
        t_max,
        sampled: Err(String::new()),
        proven: Err("no sampled set to start from".to_owned()),
    };
    // A loop whose holding torque the limit cuts has no equilibrium to certify.
    let holding = twr_model::equilibrium(&Params::TABLE_2_1, slope_deg.to_radians())
        .map(|e| e.torque_e)
        .unwrap_or(f64::NAN);
    if holding.abs() >= limit {
        out.sampled = Err(format!(
            "the holding torque {holding:.3} N m is beyond T_max"
        ));
        return out;
    }
    let sampled = law.and_then(|law| {
        SampledLoop::new(
            Params::TABLE_2_1,
            slope_deg.to_radians(),
            law,
            0.8,
            limit,
            0.0,
            1e-3,
            tol,
        )
        .map_err(|e| e.to_string())
    });
    let sampled = match sampled {
        Ok(s) => s,
        Err(e) => {
            out.sampled = Err(e);
            return out;
        }
    };
    let start = Instant::now();
    let cert = match sampled.certify(Sampling::for_dim(sampled.dim())) {
        Ok(c) => c,
        Err(e) => {
            out.sampled = Err(e.to_string());
            return out;
        }
    };
    out.sampled = Ok((cert.level, cert.binding, start.elapsed().as_secs_f64()));
    out.proven = sampled
        .prove(&cert, budget)
        .map(|p| (p.level, p.contraction, p.boxes, p.seconds, p.failed_above))
        .map_err(|e| e.to_string());
    out
}

/// Every row, computed in parallel.
pub fn rows(budget: ProofBudget) -> Vec<ProofRow> {
    let limits = [None, Some(MOTOR_LIMIT)];
    let jobs: Vec<(usize, f64, Option<f64>)> = [(0, 0.0), (1, 0.0), (1, 5.0), (2, 0.0)]
        .into_iter()
        .flat_map(|(law, slope)| limits.map(|t| (law, slope, t)))
        .collect();
    jobs.par_iter()
        .map(|&(law, slope, t_max)| {
            let limit = t_max.unwrap_or(DEFAULT_TORQUE_LIMIT);
            let text = |e: twr_control::ControlError| e.to_string();
            match law {
                0 => row(
                    "TwrBaseline",
                    Baseline::new(&BaselineParams {
                        design_slope: slope.to_radians(),
                        t_max: limit,
                        ..BaselineParams::DEFAULT
                    })
                    .map_err(text),
                    slope,
                    t_max,
                    budget,
                ),
                1 => row(
                    "TwrGainScheduled",
                    GainScheduled::new(&GainScheduledParams {
                        t_max: limit,
                        alpha_source: AlphaSource::Input,
                        ..GainScheduledParams::DEFAULT
                    })
                    .map_err(text),
                    slope,
                    t_max,
                    budget,
                ),
                _ => row(
                    "TwrLfbc",
                    Lfbc::new(&LfbcParams {
                        t_max: limit,
                        ..LfbcParams::DEFAULT
                    })
                    .map_err(text),
                    slope,
                    t_max,
                    budget,
                ),
            }
        })
        .collect()
}

/// The rows as a Markdown table.
pub fn table(rows: &[ProofRow], budget: ProofBudget) -> String {
    let mut s = format!(
        "Certified sets {{V <= c}} of the plane loops (Table 2-1 robot, v_ref 0, h 1 ms, mu 0.8): \
         the sampled estimate and the level proven by interval arithmetic (budget: {} Picard \
         substeps per step, {} boxes per level, sides down to 1/{} of the radius).\n\n\
         | controller | slope [deg] | T_max [N m] | sampled c (binding) | sampled [s] | proven c | proven / sampled | contraction q | boxes | proof [s] | failed above |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        budget.substeps,
        budget.boxes,
        (1.0 / budget.smallest).round()
    );
    for r in rows {
        let t = r.t_max.map_or("none".to_owned(), |t| format!("{t}"));
        let (sampled, seconds, level) = match &r.sampled {
            // A pipe would end the table's cell.
            Ok((c, why, secs)) => (
                format!("{c:.4e} ({})", why.replace('|', "\\|")),
                format!("{secs:.2}"),
                *c,
            ),
            Err(e) => (format!("none: {e}"), "-".to_owned(), f64::NAN),
        };
        let proven = match &r.proven {
            Ok((c, q, boxes, secs, above)) => format!(
                "{c:.4e} | {:.2e} | {q:.9} | {boxes} | {secs:.1} | {above}",
                c / level
            ),
            Err(e) => format!("none: {e} | - | - | - | - | -"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {t} | {sampled} | {seconds} | {proven} |",
            r.controller, r.slope_deg
        );
    }
    s
}
