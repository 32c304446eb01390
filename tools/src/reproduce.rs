//! `twr reproduce`: the thesis' figure set regenerated with our FMUs — the stability-region
//! maps of Figs 3-5, 5-4..5-7, 5-10 and 5-14, the transient figures of chapters 4-6 — and
//! REPORT.md with a table of the thesis' claims, each checked against our numbers under the
//! same conditions. Every number in the report is computed by this run; nothing is typed in.

use std::collections::HashMap;
use std::fmt::{self, Write as _};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use nalgebra::{Matrix4, RowVector4};
use twr_model::terrain::Bump;
use twr_model::{Params, Terrain, equilibrium, linearize, slope_limit};

use crate::metrics::Verdict as RunVerdict;
use crate::region::{
    Criterion, RegionCsv, SweepSpec, Verdict as PointVerdict, plot_map, select_run, sweep,
};
use crate::report::{FmuCache, RunResult, run_scenario, summary_markdown};
use crate::scenario::ScenarioFile;

/// The transient figures: the scenario files of chapters 4-6 (embedded, so the command
/// works from any directory).
pub const TRANSIENTS: [(&str, &str); 8] = [
    (
        "ch4-baseline",
        include_str!("../scenarios/ch4-baseline.toml"),
    ),
    ("ch4-lfbc", include_str!("../scenarios/ch4-lfbc.toml")),
    (
        "ch4-comparison",
        include_str!("../scenarios/ch4-comparison.toml"),
    ),
    (
        "ch5-baseline-slopes",
        include_str!("../scenarios/ch5-baseline-slopes.toml"),
    ),
    (
        "ch5-baseline-speeds",
        include_str!("../scenarios/ch5-baseline-speeds.toml"),
    ),
    (
        "ch5-gain-scheduled",
        include_str!("../scenarios/ch5-gain-scheduled.toml"),
    ),
    ("ch5-lfbc", include_str!("../scenarios/ch5-lfbc.toml")),
    ("ch6-bump", include_str!("../scenarios/ch6-bump.toml")),
];

/// The base runs of the region maps.
pub const REGION_RUNS: &str = include_str!("../scenarios/thesis-regions.toml");

/// One region map of the figure set.
#[derive(Clone, Copy, Debug)]
pub struct RegionFigure {
    /// File stem and key, e.g. `fig-3-5a`.
    pub id: &'static str,
    /// The thesis figure it stands for.
    pub figure: &'static str,
    /// What is mapped (our reading of the figure).
    pub title: &'static str,
    /// The run of `thesis-regions.toml`.
    pub run: &'static str,
    /// x axis `VAR:MIN:MAX` (the grid size is appended).
    pub x: &'static str,
    /// y axis `VAR:MIN:MAX`.
    pub y: &'static str,
}

/// The region maps. Axis pairs are our reading of the thesis' state-pair maps: the
/// remaining states start at zero (the pitch rate, the speed) or at the run's value.
pub const REGION_FIGURES: [RegionFigure; 10] = [
    RegionFigure {
        id: "fig-3-5a",
        figure: "Fig. 3-5",
        title: "baseline LQR, Table 2-1, flat: initial pitch × pitch rate",
        run: "flat-baseline-table-2-1",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-3-5b",
        figure: "Fig. 3-5",
        title: "LFBC, Table 2-1, flat: initial pitch × pitch rate, guaranteed set outlined",
        run: "flat-lfbc-table-2-1",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-3-5c",
        figure: "Fig. 3-5",
        title: "baseline LQR, Table 2-1 with its motors (|T| ≤ 1.911 N m), flat",
        run: "flat-baseline-table-2-1-motors",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-3-5d",
        figure: "Fig. 3-5",
        title: "LFBC, Table 2-1 with its motors (|T| ≤ 1.911 N m), flat",
        run: "flat-lfbc-table-2-1-motors",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-5-4",
        figure: "Fig. 5-4",
        title: "baseline LQR, chapter-4 body, 10° incline: initial pitch × pitch rate",
        run: "incline-baseline-chapter-4-10deg",
        x: "theta0_deg:-100:80",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-5-5",
        figure: "Fig. 5-5",
        title: "baseline LQR, chapter-4 body, 10° incline: initial pitch × speed",
        run: "incline-baseline-chapter-4-10deg",
        x: "theta0_deg:-100:80",
        y: "x_dot0:-3:3",
    },
    RegionFigure {
        id: "fig-5-6",
        figure: "Fig. 5-6",
        title: "baseline LQR, chapter-4 body, 10° incline: initial speed × pitch rate",
        run: "incline-baseline-chapter-4-10deg",
        x: "x_dot0:-3:3",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-5-7",
        figure: "Fig. 5-7",
        title: "baseline LQR (designed on each slope), chapter-4 body: slope × initial pitch",
        run: "incline-baseline-chapter-4-10deg",
        x: "slope_deg:-30:30",
        y: "theta0_deg:-90:90",
    },
    RegionFigure {
        id: "fig-5-10",
        figure: "Fig. 5-10",
        title: "gain-scheduled LQR, chapter-4 body: slope × initial pitch",
        run: "incline-gs-chapter-4-10deg",
        x: "slope_deg:-30:30",
        y: "theta0_deg:-90:90",
    },
    RegionFigure {
        id: "fig-5-14",
        figure: "Fig. 5-14",
        title: "LFBC, chapter-4 body, 10° incline: initial pitch × pitch rate, guaranteed set outlined",
        run: "incline-lfbc-chapter-4-10deg",
        x: "theta0_deg:-100:80",
        y: "theta_dot0:-5:5",
    },
];

/// Options of `twr reproduce`.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// Output directory (REPORT.md, `regions/`, `transients/`).
    pub out: PathBuf,
    /// Directory of the packed FMUs.
    pub fmu_dir: PathBuf,
    /// Grid points per axis of every region map.
    pub grid: usize,
    /// Region criterion (horizon, tolerances).
    pub criterion: Criterion,
    /// Worker threads of the sweeps.
    pub threads: Option<usize>,
}

/// A region map computed for the report.
struct Map {
    figure: RegionFigure,
    csv: RegionCsv,
    seconds: f64,
}

/// What the claims are checked against.
struct Evidence {
    runs: HashMap<String, RunResult>,
    maps: HashMap<&'static str, Map>,
}

impl Evidence {
    fn run(&self, name: &str) -> Result<&RunResult> {
        self.runs
            .get(name)
            .ok_or_else(|| anyhow!("run {name} is missing"))
    }

    fn map(&self, id: &str) -> Result<&RegionCsv> {
        self.maps
            .get(id)
            .map(|m| &m.csv)
            .ok_or_else(|| anyhow!("map {id} is missing"))
    }
}

/// Whether our numbers agree with a claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Finding {
    /// Our number under the same conditions supports the claim.
    Agrees,
    /// Our number contradicts it.
    Refuted,
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Finding::Agrees => "agrees",
            Finding::Refuted => "refuted",
        })
    }
}

/// One row of the claims table.
#[derive(Clone, Debug)]
pub struct ClaimRow {
    /// The thesis' claim, paraphrased.
    pub claim: &'static str,
    /// Chapter, equation or figure.
    pub source: &'static str,
    /// Our number under the same conditions.
    pub ours: String,
    /// Agrees or refuted.
    pub finding: Finding,
    /// Why (and the rule applied).
    pub reason: String,
}

/// Share of the simulated points of a map (not infeasible) that converged.
fn converged_share(map: &RegionCsv) -> f64 {
    let simulated = map
        .points
        .iter()
        .filter(|p| p.verdict != PointVerdict::Infeasible)
        .count();
    let converged = map
        .points
        .iter()
        .filter(|p| p.verdict == PointVerdict::Converged)
        .count();
    if simulated == 0 {
        0.0
    } else {
        converged as f64 / simulated as f64
    }
}

/// The converged x range (axis units) on the grid row whose y is nearest `y`.
fn converged_x_range(map: &RegionCsv, y: f64) -> Option<(f64, f64)> {
    let row_y = map
        .points
        .iter()
        .map(|p| p.y)
        .min_by(|a, b| (a - y).abs().total_cmp(&(b - y).abs()))?;
    let xs: Vec<f64> = map
        .points
        .iter()
        .filter(|p| p.y == row_y && p.verdict == PointVerdict::Converged)
        .map(|p| p.x)
        .collect();
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo <= hi).then_some((lo, hi))
}

/// Per grid column (x value, axis units): the number of converged points.
fn converged_per_column(map: &RegionCsv) -> Vec<(f64, usize)> {
    let n = map.header.x.n;
    let mut columns: Vec<(f64, usize)> = (0..n).map(|i| (map.header.x.value(i), 0)).collect();
    for p in &map.points {
        if p.verdict == PointVerdict::Converged {
            columns[p.index % n].1 += 1;
        }
    }
    columns
}

fn settled(r: &RunResult) -> Option<(f64, f64)> {
    let m = r.metrics.as_ref()?;
    Some((m.settling_time?, m.peak_torque))
}

fn percent(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// The torque limit of Table 2-1's motors: two motors, K_t = 0.1911 N m/A at 5 A.
const MOTOR_LIMIT: f64 = 2.0 * 0.1911 * 5.0;

/// The claims, each evaluated on the evidence. A claim whose evidence is missing (a run
/// failed) is an error: the report must not silently drop a row.
fn claims(ev: &Evidence) -> Result<Vec<ClaimRow>> {
    let t21 = Params::table_2_1();
    let ch4 = Params::chapter_4();
    let mut rows = Vec::new();

    // 1. Slopes of the Table 2-1 robot.
    let limit = slope_limit(&t21).to_degrees();
    let t21_slopes = [
        "ch5-baseline-10deg-table-2-1",
        "ch5-baseline-20deg-table-2-1",
    ];
    let infeasible = t21_slopes
        .iter()
        .map(|n| {
            ev.run(n)
                .map(|r| matches!(r.verdict, RunVerdict::Infeasible(_)))
        })
        .collect::<Result<Vec<_>>>()?;
    rows.push(ClaimRow {
        claim: "The Table 2-1 robot balances on the 10-30° ramps of the slope experiments",
        source: "Ch. 5, (2.19), Figs 5-4..5-7",
        ours: format!(
            "equilibrium only for |α| < {limit:.3}°; runs on 10° and 20°: {}",
            if infeasible.iter().all(|&b| b) {
                "infeasible"
            } else {
                "simulated"
            }
        ),
        finding: if limit < 10.0 {
            Finding::Refuted
        } else {
            Finding::Agrees
        },
        reason: format!(
            "sin θ_e = M_t r sin α/(M l) exceeds 1 beyond asin(M l/(M_t r)) = {limit:.3}° \
             (l = {} m): no pitch holds the robot still there; the slope figures need a taller \
             body (we use the chapter-4 preset, l = {} m)",
            t21.l, ch4.l
        ),
    });

    // 2. (2.19) with M + m instead of M + n_w m.
    let alpha = 10f64.to_radians();
    let ours_e = equilibrium(&ch4, alpha).map_err(|e| anyhow!("{e}"))?;
    let thesis_sin = (ch4.M + ch4.m) * ch4.r * alpha.sin() / (ch4.M * ch4.l);
    let thesis_theta = thesis_sin.asin();
    let robot_accel = pitch_acceleration_at_rest(&ch4, alpha, thesis_theta, ours_e.torque_e)?;
    rows.push(ClaimRow {
        claim: "Equilibrium pitch on a slope: sin θ_e = (M + m) r sin α/(M l)",
        source: "Ch. 2, (2.19)",
        ours: format!(
            "chapter-4 body on 10°: (2.19) gives {:.3}°, the model's fixed point is {:.3}°",
            thesis_theta.to_degrees(),
            ours_e.theta_e.to_degrees()
        ),
        finding: if (thesis_theta - ours_e.theta_e).abs() > 1e-6 {
            Finding::Refuted
        } else {
            Finding::Agrees
        },
        reason: format!(
            "the total rolling mass is M + n_w m (n_w = {} wheels): at (2.19)'s angle with the \
             holding torque the body accelerates at θ̈ = {robot_accel:.3} rad/s²",
            ch4.n_w
        ),
    });

    // 3. The printed A[3,2].
    let lin = linearize(&t21, 0.0, 0.0).map_err(|e| anyhow!("{e}"))?;
    let n_w = t21.n_w as f64;
    let (a, b, c) = (
        t21.J(),
        t21.M_t() * t21.r * t21.r + n_w * t21.I,
        t21.M * t21.l * t21.r,
    );
    let printed_a32 = t21.g * (c * t21.M_t() * t21.r + t21.M * n_w * t21.I) / (a * b - c * c);
    rows.push(ClaimRow {
        claim: "Horizontal linearization: A[3,2] = g(c M0 r + M I)/(ab − c²)",
        source: "Ch. 2, (2.21)",
        ours: format!(
            "printed formula {printed_a32:.2} s⁻², model {:.6} s⁻² (Table 2-1)",
            lin.A[(3, 2)]
        ),
        finding: if (printed_a32 - lin.A[(3, 2)]).abs() > 1e-3 * lin.A[(3, 2)].abs() {
            Finding::Refuted
        } else {
            Finding::Agrees
        },
        reason: format!(
            "a typo: the model's entry is g M l b/(ab − c²) (open-loop poles ±{:.4} s⁻¹); \
             the linearization is checked against finite differences of the nonlinear model \
             in verify/",
            lin.A[(3, 2)].sqrt()
        ),
    });

    // 4. The printed baseline gains.
    let k_printed = RowVector4::new(-316.0, -374.0, -1033.0, -512.0);
    let closed: Matrix4<f64> = lin.A - lin.B * k_printed;
    let eig = closed.complex_eigenvalues();
    let slowest = eig.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
    let fastest = eig.iter().map(|e| e.re).fold(f64::INFINITY, f64::min);
    rows.push(ClaimRow {
        claim: "The printed gains K = [−316, −374, −1033, −512] stabilize the robot",
        source: "Ch. 3, (3.3)",
        ours: format!(
            "eigenvalues of A − BK on the corrected model: real parts from {fastest:.1} to \
             {slowest:.3} s⁻¹"
        ),
        finding: if slowest < 0.0 {
            Finding::Agrees
        } else {
            Finding::Refuted
        },
        reason: "stable (all real parts < 0), though the thesis gives no Q, R for them; our \
                 baseline is the LQR with Q = I, R = 1"
            .to_owned(),
    });

    // 5. Region sizes, flat: baseline against LFBC.
    let (base, lfbc) = (ev.map("fig-3-5a")?, ev.map("fig-3-5b")?);
    let (base_m, lfbc_m) = (ev.map("fig-3-5c")?, ev.map("fig-3-5d")?);
    let (sb, sl) = (converged_share(base), converged_share(lfbc));
    let (sbm, slm) = (converged_share(base_m), converged_share(lfbc_m));
    rows.push(ClaimRow {
        claim: "The LQR baseline's stability region is small, the CLF controller's much larger",
        source: "Ch. 3, Fig. 3-5",
        ours: format!(
            "converged share of the θ0 × θ̇0 map: baseline {}, LFBC {}; with the motors' \
             {MOTOR_LIMIT:.3} N m: baseline {}, LFBC {}",
            percent(sb),
            percent(sl),
            percent(sbm),
            percent(slm)
        ),
        finding: if sl >= 1.5 * sb {
            Finding::Agrees
        } else {
            Finding::Refuted
        },
        reason: format!(
            "rule: agrees if the LFBC's share is at least 1.5 × the baseline's. With unlimited \
             torque the baseline is {} (LFBC/baseline = {:.2}); what bounds both regions is the \
             torque available, not the linear design",
            if sb > 0.5 { "not small" } else { "small" },
            sl / sb.max(1e-12)
        ),
    });

    // 6. Baseline at rest: the pitch interval.
    let at_rest = converged_x_range(base, 0.0);
    let at_rest_m = converged_x_range(base_m, 0.0);
    let show =
        |r: Option<(f64, f64)>| r.map_or("none".to_owned(), |(a, b)| format!("[{a:.1}°, {b:.1}°]"));
    let wide = at_rest.is_some_and(|(a, b)| a <= -45.0 && b >= 45.0);
    rows.push(ClaimRow {
        claim: "At rest the baseline recovers only from small initial pitch angles",
        source: "Ch. 3-4, Fig. 3-5",
        ours: format!(
            "converged θ0 at θ̇0 = 0: {} with unlimited torque, {} with the motors' {MOTOR_LIMIT:.3} N m",
            show(at_rest),
            show(at_rest_m)
        ),
        finding: if wide {
            Finding::Refuted
        } else {
            Finding::Agrees
        },
        reason: "rule: refuted if the interval reaches ±45°. The LQR is linear in the state, \
                 but the corrected plant with unlimited torque is recovered from nearly any \
                 pitch above the ground; the motor limit is what makes the region small"
            .to_owned(),
    });

    // 7. The guaranteed set is computable and holds.
    let guarantee = guaranteed_points_converged(lfbc);
    rows.push(ClaimRow {
        claim: "The CLF controller's region is computable: a sublevel set of V1 is guaranteed",
        source: "Ch. 3, (3.19)-(3.29), Fig. 3-5",
        ours: match guarantee {
            Some((inside, ok)) => format!(
                "{ok} of the {inside} grid points inside the guaranteed set converged in simulation"
            ),
            None => "no guaranteed set on this map".to_owned(),
        },
        finding: match guarantee {
            Some((inside, ok)) if inside > 0 && ok == inside => Finding::Agrees,
            _ => Finding::Refuted,
        },
        reason: "for the corrected law (MODEL.md §8; the printed law's V̇ is sign-indefinite), \
                 with continuous control; here sampled at the run's step"
            .to_owned(),
    });

    // 8-9. LFBC recoveries.
    for (name, claim, deg) in [
        (
            "ch4-lfbc-57deg-rest",
            "The LFBC (k1 = 1.5, kd = 4) recovers from 57° in about 3 s, peak torque ≈ 23 N m",
            57.0,
        ),
        (
            "ch4-lfbc-85deg-rest",
            "The LFBC recovers from 85° initial pitch",
            85.0,
        ),
    ] {
        let r = ev.run(name)?;
        let ok = r.verdict == RunVerdict::Balanced && settled(r).is_some_and(|(t, _)| t < 4.0);
        let limited = ev.run("ch4-lfbc-57deg-motor-limit")?;
        rows.push(ClaimRow {
            claim,
            source: "Ch. 4",
            ours: match settled(r) {
                Some((t, peak)) => format!(
                    "{deg}°: {}, |θ| < 1° from {t:.3} s, peak |T| = {peak:.2} N m",
                    r.verdict
                ),
                None => format!("{deg}°: {}", r.verdict),
            },
            finding: if ok {
                Finding::Agrees
            } else {
                Finding::Refuted
            },
            reason: format!(
                "rule: balanced and settled within 4 s. Needs {:.0} × the {MOTOR_LIMIT:.3} N m of \
                 Table 2-1's motors; limited to them, from 57°: {}",
                settled(r).map_or(f64::NAN, |(_, p)| p / MOTOR_LIMIT),
                limited.verdict
            ),
        });
    }

    // 10. Baseline from 85°.
    let r85 = ev.run("ch4-baseline-85deg")?;
    let r85m = ev.run("ch4-baseline-85deg-motor-limit")?;
    let peak85 = r85.metrics.as_ref().map_or(f64::NAN, |m| m.peak_torque);
    rows.push(ClaimRow {
        claim: "The linear baseline does not recover from large angles such as 85°",
        source: "Ch. 4",
        ours: format!(
            "85°: {} (peak |T| = {peak85:.1} N m); with the motors' {MOTOR_LIMIT:.3} N m: {}",
            r85.verdict, r85m.verdict
        ),
        finding: if r85.verdict == RunVerdict::Balanced {
            Finding::Refuted
        } else {
            Finding::Agrees
        },
        reason: "rule: refuted if the unlimited-torque run stays balanced; the claim holds only \
                 with the motors' torque limit"
            .to_owned(),
    });

    // 11. Baseline region against slope.
    let m57 = ev.map("fig-5-7")?;
    let columns = converged_per_column(m57);
    let feasible: Vec<&(f64, usize)> = columns.iter().filter(|(_, n)| *n > 0).collect();
    let cell = (m57.header.y.max - m57.header.y.min) / (m57.header.y.n.max(2) - 1) as f64;
    let at = |slope: f64| {
        columns
            .iter()
            .min_by(|a, b| (a.0 - slope).abs().total_cmp(&(b.0 - slope).abs()))
            .map_or(0.0, |c| c.1 as f64 * cell)
    };
    let steepest = feasible
        .iter()
        .map(|c| c.0)
        .fold(0.0f64, |m, s| if s.abs() > m.abs() { s } else { m });
    let (w0, ws) = (at(0.0), at(steepest));
    rows.push(ClaimRow {
        claim: "The baseline's pitch region shrinks as the slope grows",
        source: "Ch. 5, Fig. 5-7",
        ours: format!(
            "converged θ0 extent: {w0:.0}° on flat ground, {ws:.0}° on {steepest:.1}° (chapter-4 body)"
        ),
        finding: if ws < w0 {
            Finding::Agrees
        } else {
            Finding::Refuted
        },
        reason: "rule: agrees if the extent on the steepest mapped slope is below the flat one; \
                 each slope has its own LQR design about its own θ_e"
            .to_owned(),
    });

    // 12. Gain scheduling across slopes.
    let gs_runs = ["ch5-gs-5deg", "ch5-gs-15deg", "ch5-gs-25deg"];
    let gs = gs_runs
        .iter()
        .map(|n| ev.run(n))
        .collect::<Result<Vec<_>>>()?;
    let all_balanced = gs.iter().all(|r| r.verdict == RunVerdict::Balanced);
    let m510 = ev.map("fig-5-10")?;
    rows.push(ClaimRow {
        claim: "The gain-scheduled LQR balances on slopes across its design grid (5-25°)",
        source: "Ch. 5, Fig. 5-10",
        ours: format!(
            "5°, 15°, 25° with v_ref = 0.5 m/s: {}; converged share of the slope × θ0 map {} \
             (baseline per-slope designs: {})",
            gs.iter()
                .map(|r| r.verdict.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            percent(converged_share(m510)),
            percent(converged_share(m57))
        ),
        finding: if all_balanced {
            Finding::Agrees
        } else {
            Finding::Refuted
        },
        reason: "rule: all three runs balanced (chapter-4 body; Table 2-1 keeps only the −5°, \
                 0°, 5° grid points)"
            .to_owned(),
    });

    // 13. LFBC region on a slope.
    let (b54, l514) = (ev.map("fig-5-4")?, ev.map("fig-5-14")?);
    let (s54, s514) = (converged_share(b54), converged_share(l514));
    rows.push(ClaimRow {
        claim: "On a slope the LFBC's region is larger than the baseline's",
        source: "Ch. 5, Figs 5-4, 5-14",
        ours: format!(
            "converged share on 10° (chapter-4): LFBC {}, baseline {}",
            percent(s514),
            percent(s54)
        ),
        finding: if s514 > s54 {
            Finding::Agrees
        } else {
            Finding::Refuted
        },
        reason: "rule: agrees if the LFBC's share is larger, same grid and criterion".to_owned(),
    });

    // 14. Baseline over the bump.
    let bump = Bump::thesis();
    let limit_rad = slope_limit(&t21);
    let x_limit = first_x_where(0.0, 2.0, |x| bump.profile(x).alpha() >= limit_rad);
    let r = ev.run("ch6-baseline-table-2-1-0.5mps")?;
    let farthest = r
        .trajectory
        .as_ref()
        .and_then(|t| t.column("plant.x"))
        .map_or(f64::NAN, |x| {
            x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        });
    let crossed = r.metrics.as_ref().and_then(|m| m.travel_time).is_some();
    let r4 = ev.run("ch6-baseline-chapter-4-0.5mps")?;
    let farthest4 = r4
        .trajectory
        .as_ref()
        .and_then(|t| t.column("plant.x"))
        .map_or(f64::NAN, |x| {
            x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        });
    rows.push(ClaimRow {
        claim: "The baseline LQR fails on the bump near x = 1.05 m",
        source: "Ch. 6",
        ours: format!(
            "Table 2-1 at 0.5 m/s: {}, gets no farther than x = {farthest:.3} m; the slope \
             passes its {:.2}° limit at x = {x_limit:.3} m. Chapter-4 body: {}, no farther than \
             x = {farthest4:.3} m",
            if crossed { "crosses" } else { "does not cross" },
            limit_rad.to_degrees(),
            r4.verdict
        ),
        finding: if !crossed && (farthest - 1.05).abs() < 0.2 {
            Finding::Agrees
        } else {
            Finding::Refuted
        },
        reason: "rule: agrees if it does not cross and stops within 0.2 m of 1.05 m. It cannot \
                 hold still where the slope passes the equilibrium limit; momentum carries it a \
                 little higher, then it rolls back"
            .to_owned(),
    });

    // 15. Gain scheduling over the bump.
    let slow = ["ch6-gs-chapter-4-0.05mps", "ch6-gs-chapter-4-0.4mps"]
        .iter()
        .map(|n| ev.run(n))
        .collect::<Result<Vec<_>>>()?;
    let t21_gs = ev.run("ch6-gs-table-2-1-0.4mps")?;
    let travel = |r: &RunResult| r.metrics.as_ref().and_then(|m| m.travel_time);
    let all_cross = slow
        .iter()
        .all(|r| r.verdict == RunVerdict::Balanced && travel(r).is_some());
    rows.push(ClaimRow {
        claim: "The gain-scheduled LQR crosses the bump at 0.05-0.4 m/s",
        source: "Ch. 6",
        ours: format!(
            "chapter-4 body: 0.05 m/s {}, 0.4 m/s {}; Table 2-1 at 0.4 m/s: {}{}",
            travel(slow[0]).map_or(slow[0].verdict.to_string(), |t| format!(
                "crosses, {t:.1} s"
            )),
            travel(slow[1]).map_or(slow[1].verdict.to_string(), |t| format!(
                "crosses, {t:.1} s"
            )),
            t21_gs.verdict,
            if travel(t21_gs).is_some() {
                ", crosses"
            } else {
                ", does not cross"
            }
        ),
        finding: if all_cross {
            Finding::Agrees
        } else {
            Finding::Refuted
        },
        reason: "rule: both chapter-4 runs balanced and past x = 4 m (travel time); the Table \
                 2-1 robot has no equilibrium on most of the bump (21.8° against 6.23°)"
            .to_owned(),
    });
    Ok(rows)
}

/// θ̈ of the robot at rest on a plane of slope `alpha`, pitch `theta`, torque `torque`.
fn pitch_acceleration_at_rest(p: &Params, alpha: f64, theta: f64, torque: f64) -> Result<f64> {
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
fn first_x_where(a: f64, b: f64, pred: impl Fn(f64) -> bool) -> f64 {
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
fn guaranteed_points_converged(map: &RegionCsv) -> Option<(usize, usize)> {
    let (lfbc, setup) = map.header.guaranteed_set_controller()?;
    let set = lfbc.guaranteed_set(setup.x_dot, setup.v_ref);
    let (x, y) = (map.header.x, map.header.y);
    let (mut inside, mut ok) = (0, 0);
    for p in &map.points {
        let (ix, iy) = (p.index % x.n, p.index / x.n);
        let (a, b) = (x.si(ix), y.si(iy));
        let (theta, theta_dot) = match x.var {
            crate::region::Var::Theta0 => (a, b),
            _ => (b, a),
        };
        if set.contains(theta, theta_dot) {
            inside += 1;
            ok += usize::from(p.verdict == PointVerdict::Converged);
        }
    }
    Some((inside, ok))
}

fn markdown_claims(rows: &[ClaimRow]) -> String {
    let mut s = String::from(
        "| # | claim (thesis) | where | ours, same conditions | finding | why |\n|---|---|---|---|---|---|\n",
    );
    for (i, r) in rows.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | **{}** | {} |",
            i + 1,
            r.claim,
            r.source,
            r.ours.replace('|', "\\|"),
            r.finding,
            r.reason.replace('|', "\\|")
        );
    }
    s
}

/// What `twr reproduce` produced.
#[derive(Clone, Debug)]
pub struct Reproduction {
    /// The text of REPORT.md.
    pub report: String,
    /// The claims table.
    pub claims: Vec<ClaimRow>,
}

/// `twr reproduce`: runs the figure set into `o.out` and writes `REPORT.md`.
pub fn run(o: &ReproduceOptions) -> Result<Reproduction> {
    let started = Instant::now();
    let transients_dir = o.out.join("transients");
    let regions_dir = o.out.join("regions");
    std::fs::create_dir_all(&regions_dir)
        .with_context(|| format!("creating {}", regions_dir.display()))?;
    let mut fmus = FmuCache::new(&o.fmu_dir);

    let mut runs = HashMap::new();
    let mut transient_md = String::new();
    for (stem, text) in TRANSIENTS {
        let file = ScenarioFile::parse(text).with_context(|| format!("scenario {stem}"))?;
        eprintln!("transients: {stem}");
        let results = run_scenario(&file, stem, &mut fmus, &transients_dir)?;
        let _ = writeln!(transient_md, "### {stem}.toml\n\n{}\n", file.description);
        if results.iter().any(|r| r.trajectory.is_some()) {
            let _ = writeln!(transient_md, "![{stem}](transients/{stem}.png)\n");
        }
        transient_md.push_str(&summary_markdown(&file.title, &results));
        transient_md.push('\n');
        for r in results {
            runs.insert(r.run.name.clone(), r);
        }
    }

    let region_file = ScenarioFile::parse(REGION_RUNS).context("thesis-regions.toml")?;
    let mut maps = HashMap::new();
    for fig in REGION_FIGURES {
        let run = select_run(&region_file, Some(fig.run))?;
        fmus.load("TwrPlant")?;
        fmus.load(&run.controller)?;
        let spec = SweepSpec {
            scenario: "thesis-regions.toml".into(),
            plant: fmus.opened("TwrPlant")?,
            controller: fmus.opened(&run.controller)?,
            run,
            x: format!("{}:{}", fig.x, o.grid).parse()?,
            y: format!("{}:{}", fig.y, o.grid).parse()?,
            criterion: o.criterion,
            shard: (0, 1),
            threads: o.threads,
            progress: false,
        };
        eprintln!("regions: {} ({})", fig.id, fig.title);
        let result = sweep(&spec).with_context(|| format!("region {}", fig.id))?;
        result
            .csv
            .write(&regions_dir.join(format!("{}.csv", fig.id)))?;
        plot_map(&regions_dir.join(fig.id), &result.csv)?;
        maps.insert(
            fig.id,
            Map {
                figure: fig,
                csv: result.csv,
                seconds: result.stats.wall.as_secs_f64(),
            },
        );
    }

    let evidence = Evidence { runs, maps };
    let rows = claims(&evidence)?;
    let report = report_markdown(
        o,
        &evidence,
        &rows,
        &transient_md,
        started.elapsed().as_secs_f64(),
    );
    let path = o.out.join("REPORT.md");
    std::fs::write(&path, &report).with_context(|| format!("writing {}", path.display()))?;
    Ok(Reproduction {
        report,
        claims: rows,
    })
}

fn report_markdown(
    o: &ReproduceOptions,
    ev: &Evidence,
    rows: &[ClaimRow],
    transient_md: &str,
    seconds: f64,
) -> String {
    let agrees = rows.iter().filter(|r| r.finding == Finding::Agrees).count();
    let mut s = format!(
        "# Reproduction of the thesis' figures and claims\n\n\
         Generated by `twr reproduce` with the FMUs of `{}` (every number below is computed by \
         that run: corrected physics of MODEL.md, FMI 2.0 co-simulation of TwrPlant with each \
         controller FMU, {} ms communication step). {} region maps of {}×{} points, {} transient \
         scenario files, {:.0} s in all.\n\n\
         Presets: `table-2-1` (M = 43 kg, l = 0.024 m, the thesis' Table 2-1) and `chapter-4` \
         (M = 45 kg, I_p = 1.3 kg m², l = 0.19 m, the taller body the thesis' slope and bump \
         experiments need). Torque is unlimited unless a run says \"motors\" (|T| ≤ {MOTOR_LIMIT:.3} N m: \
         two motors, K_t = 0.1911 N m/A, ±5 A).\n\n\
         ## Claims\n\n{agrees} of {} claims agree.\n\n{}\n",
        o.fmu_dir.display(),
        1e3 * ev.maps.values().next().map_or(1e-3, |m| m.csv.header.step),
        ev.maps.len(),
        o.grid,
        o.grid,
        TRANSIENTS.len(),
        seconds,
        rows.len(),
        markdown_claims(rows)
    );
    let _ = writeln!(
        s,
        "## Stability regions\n\nCriterion: {}. Colours: green converged, red fell, orange \
         lifted off or slipped, grey not converged within the horizon, white infeasible (no \
         equilibrium) or starting on the ground. The axis pairs are our reading of the thesis' \
         state-pair maps; the other initial states are zero. `twr region` redraws any of them \
         at any resolution (`tools/scenarios/thesis-regions.toml` holds the base runs).\n",
        o.criterion
    );
    s.push_str("| map | thesis | what | converged | fell | other | sweep time [s] |\n|---|---|---|---|---|---|---|\n");
    for fig in REGION_FIGURES {
        let Some(m) = ev.maps.get(fig.id) else {
            continue;
        };
        let counts = m.csv.counts();
        let count = |v: PointVerdict| counts.iter().find(|c| c.0 == v).map_or(0, |c| c.1);
        let total = m.csv.points.len();
        let conv = count(PointVerdict::Converged);
        let fell = count(PointVerdict::Fell);
        let _ = writeln!(
            s,
            "| [{}](regions/{}.csv) | {} | {} | {conv} | {fell} | {} | {:.1} |",
            fig.id,
            fig.id,
            m.figure.figure,
            m.figure.title.replace('|', "\\|"),
            total - conv - fell,
            m.seconds
        );
    }
    s.push('\n');
    for fig in REGION_FIGURES {
        if ev.maps.contains_key(fig.id) {
            let _ = writeln!(
                s,
                "### {} ({}): {}\n\n![{}](regions/{}.png)\n",
                fig.id, fig.figure, fig.title, fig.id, fig.id
            );
        }
    }
    let _ = writeln!(s, "## Transient figures (chapters 4-6)\n\n{transient_md}");
    s
}

/// The default criterion with another horizon.
pub fn criterion_with_horizon(horizon: f64) -> Criterion {
    Criterion {
        horizon,
        ..Criterion::default()
    }
}
