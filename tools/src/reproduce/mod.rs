//! `twr reproduce`: the thesis' figure set regenerated with our FMUs — the stability-region
//! maps of Figs 3-5, 5-4..5-7, 5-10 and 5-14, the transient figures of chapters 4-6 — and
//! REPORT.md with a table of the thesis' claims, each checked against our numbers under the
//! same conditions. Every number in the report is computed by this run; nothing is typed in.
//! The claims are data ([`CLAIMS`]: each with its rule and its check), the measures they
//! take of the runs and maps live in `evidence`.

mod claims;
mod evidence;

pub use claims::{CLAIMS, Claim};

use std::collections::HashMap;
use std::fmt::{self, Write as _};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};

use crate::region::{Criterion, SweepSpec, Verdict as PointVerdict, plot_map, select_run, sweep};
use crate::report::{FmuCache, run_scenario, summary_markdown};
use crate::scenario::ScenarioFile;
use evidence::{Evidence, MOTOR_LIMIT, Map};

/// The transient figures: the scenario files of chapters 4-6 (embedded, so the command
/// works from any directory).
pub const TRANSIENTS: [(&str, &str); 8] = [
    (
        "ch4-baseline",
        include_str!("../../scenarios/ch4-baseline.toml"),
    ),
    ("ch4-lfbc", include_str!("../../scenarios/ch4-lfbc.toml")),
    (
        "ch4-comparison",
        include_str!("../../scenarios/ch4-comparison.toml"),
    ),
    (
        "ch5-baseline-slopes",
        include_str!("../../scenarios/ch5-baseline-slopes.toml"),
    ),
    (
        "ch5-baseline-speeds",
        include_str!("../../scenarios/ch5-baseline-speeds.toml"),
    ),
    (
        "ch5-gain-scheduled",
        include_str!("../../scenarios/ch5-gain-scheduled.toml"),
    ),
    ("ch5-lfbc", include_str!("../../scenarios/ch5-lfbc.toml")),
    ("ch6-bump", include_str!("../../scenarios/ch6-bump.toml")),
];

/// The base runs of the region maps.
pub const REGION_RUNS: &str = include_str!("../../scenarios/thesis-regions.toml");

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
        let file = ScenarioFile::parse_named(text, &format!("tools/scenarios/{stem}.toml"))?;
        eprintln!("transients: {stem}");
        let results = run_scenario(&file, stem, &mut fmus, &transients_dir, false)?;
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

    let region_file =
        ScenarioFile::parse_named(REGION_RUNS, "tools/scenarios/thesis-regions.toml")?;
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
            yes: false,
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
    let rows = claims::evaluate(&evidence)?;
    let report = report_markdown(
        o,
        &evidence,
        &rows,
        &transient_md,
        started.elapsed().as_secs_f64(),
    );
    let path = o.out.join("REPORT.md");
    crate::output::write_text(&path, &report)?;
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
