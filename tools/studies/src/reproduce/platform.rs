//! REPORT.md's chapter-7 section: every observation of [`crate::chapter7`] as a claim row
//! (the ideal loop's verdict, the fitted platform's, its rate over IMU seeds), figures in
//! the style of Figs 7-8 to 7-20 (platform and ideal loop side by side), and the region
//! maps of chapter 4 (initial pitch × pitch rate) on the fitted platform beside the ideal
//! loop's.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use twr_registry::RegistryEntry;

use crate::chapter7::{Checked, evaluate, ideal, runs, with_seed};
use crate::plot::{DEGREES, Panel, RunSeries, plot_runs_against};
use crate::region::{Criterion, SweepSpec, Verdict as PointVerdict, plot_map, sweep};
use crate::report::{FmuCache, simulate};
use crate::scenario::Run;

/// One figure: file stem, title, its runs, whether against the position.
struct Figure {
    stem: &'static str,
    title: &'static str,
    runs: &'static [&'static str],
    against_position: bool,
}

const FIGURES: [Figure; 5] = [
    Figure {
        stem: "fig-7-8-9",
        title: "Figs 7-8, 7-9: baseline LQR, speed steps to 0.1, 0.3, 0.5 m/s",
        runs: &[
            "ch7-baseline-0.1mps",
            "ch7-baseline-0.3mps",
            "ch7-baseline-0.5mps",
        ],
        against_position: false,
    },
    Figure {
        stem: "fig-7-10",
        title: "Fig. 7-10: baseline LQR from 5° and 10° initial pitch",
        runs: &["ch7-baseline-5deg", "ch7-baseline-10deg"],
        against_position: false,
    },
    Figure {
        stem: "fig-7-11-13",
        title: "Figs 7-11 to 7-13: LFBC from 5°, 10° and 60°",
        runs: &["ch7-lfbc-5deg", "ch7-lfbc-10deg", "ch7-lfbc-60deg"],
        against_position: false,
    },
    Figure {
        stem: "table-7-1",
        title: "Table 7-1: gain-scheduled LQR on the 5°, 10° and 15° ramps",
        runs: &["ch7-gs-ramp-5deg", "ch7-gs-ramp-10deg", "ch7-gs-ramp-15deg"],
        against_position: false,
    },
    Figure {
        stem: "fig-7-20",
        title: "Fig. 7-20: over the bump, against the wheel centre's position",
        runs: &[
            "ch7-gs-bump-0.05mps",
            "ch7-gs-bump-0.4mps",
            "ch7-gs-bump-0.7mps",
            "ch7-baseline-bump-0.4mps",
        ],
        against_position: true,
    },
];

const PANELS: [Panel<'static>; 3] = [
    Panel {
        signal: "theta",
        label: "pitch θ [deg]",
        scale: DEGREES,
    },
    Panel {
        signal: "T",
        label: "wheel torque T [N m]",
        scale: 1.0,
    },
    Panel {
        signal: "v_w",
        label: "speed v_w [m/s]",
        scale: 1.0,
    },
];

/// The chapter-4 maps on the platform: (file stem, controller, run of the file).
const MAPS: [(&str, &str, &str); 2] = [
    ("ch7-region-baseline", "baseline LQR", "ch7-baseline-5deg"),
    ("ch7-region-lfbc", "LFBC", "ch7-lfbc-5deg"),
];

/// What the section found.
pub struct PlatformSection {
    /// Its markdown.
    pub markdown: String,
    /// Every observation, checked.
    pub checked: Vec<Checked>,
}

/// One loop's recorded signals under the figure's names (the torque at the wheels: the
/// drive's on the platform, the controller's on the ideal loop).
struct Recorded {
    label: String,
    abscissa: Vec<f64>,
    theta: Vec<f64>,
    torque: Vec<f64>,
    speed: Vec<f64>,
}

fn record(run: &Run, label: String, fmus: &FmuCache, against_position: bool) -> Result<Recorded> {
    let (t, _) = simulate(run, fmus, false).with_context(|| format!("run {label}"))?;
    let column = |name: &str| t.column(name).unwrap_or_default();
    let torque = if run.hardware.is_some() {
        column("drive.T")
    } else {
        column("controller.T")
    };
    Ok(Recorded {
        abscissa: column(if against_position {
            "plant.x_w"
        } else {
            "time"
        }),
        theta: column("plant.theta"),
        torque,
        speed: column("plant.v_w"),
        label,
    })
}

/// Runs the section into `out` (`transients/`, `regions/`) and returns its markdown.
pub fn section(
    out: &Path,
    fmus: &mut FmuCache,
    seeds: usize,
    grid: usize,
    criterion: &Criterion,
    threads: Option<usize>,
) -> Result<PlatformSection> {
    let checked = evaluate(fmus, seeds, threads)?;
    let all = runs()?;
    let run = |name: &str| {
        all.iter()
            .find(|r| r.name == name)
            .expect("checked by runs()")
    };
    let mut s = String::from(
        "## Chapter 7: the experimental platform\n\n\
         Every observation of the thesis' chapter 7 as a run of \
         `tools/scenarios/ch7-platform.toml`: the five-FMU loop (plant, drive, controller, \
         encoder, IMU) with the platform as `twr fit` identified it (preset `segway-p133`: the \
         chapter-4 body with Table 7-1's l = 0.2008 m, drive Nη = 4.222 and ±5 A, VN-100 noise; \
         [docs/platform.md](../../docs/platform.md) has the fit). The ideal loop is the same run \
         without the hardware. The rate is the share of IMU noise seeds showing the thesis' \
         outcome, with its 95 % Wilson interval.\n\n",
    );
    let _ = writeln!(
        s,
        "| # | observation (thesis) | where | outcome | our reading | ideal loop | fitted platform, seed 0 | rate over {seeds} seeds [95 %] | shown by |\n|---|---|---|---|---|---|---|---|---|"
    );
    for (k, c) in checked.iter().enumerate() {
        let o = c.observation;
        let (rate, (lo, hi)) = c.rate();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {rate:.2} [{lo:.2}, {hi:.2}] | {} |",
            k + 1,
            o.thesis,
            o.source,
            o.outcome.as_str(),
            o.reading_cell(),
            c.ideal,
            c.first_platform_verdict(),
            c.shown_by()
        );
    }
    let shown = checked.iter().filter(|c| c.platform_agrees()).count();
    let ideal_shown = checked.iter().filter(|c| c.ideal_agrees()).count();
    let _ = writeln!(
        s,
        "\n{shown} of {} observations are shown by the fitted platform, {ideal_shown} by the \
         ideal loop. `twr fit` lists, for each the platform does not show, the current limits \
         at which it would.\n",
        checked.len()
    );

    let dir = out.join("transients");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for fig in &FIGURES {
        let mut recorded = Vec::new();
        for name in fig.runs {
            let platform = with_seed(run(name), 0);
            recorded.push(record(
                &platform,
                (*name).to_owned(),
                fmus,
                fig.against_position,
            )?);
            recorded.push(record(
                &ideal(&platform),
                format!("{name} (ideal)"),
                fmus,
                fig.against_position,
            )?);
        }
        let series: Vec<RunSeries> = recorded
            .iter()
            .map(|r| RunSeries {
                label: &r.label,
                time: &r.abscissa,
                signals: vec![("theta", &r.theta), ("T", &r.torque), ("v_w", &r.speed)],
            })
            .collect();
        let x_label = if fig.against_position {
            "wheel centre x_w [m]"
        } else {
            "time t [s]"
        };
        plot_runs_against(&dir.join(fig.stem), fig.title, x_label, &PANELS, &series)?;
        let _ = writeln!(
            s,
            "### {}\n\n![{}](transients/{}.png)\n",
            fig.title, fig.stem, fig.stem
        );
    }

    let regions = out.join("regions");
    std::fs::create_dir_all(&regions).with_context(|| format!("creating {}", regions.display()))?;
    let hardware = crate::platform::HardwareFmus::open(fmus.dir())?;
    let grid = grid | 1;
    let criterion = Criterion {
        certified_stop: false,
        ..*criterion
    };
    let _ = writeln!(
        s,
        "### The chapter-4 maps on the fitted platform\n\n\
         Initial pitch × pitch rate as in Fig. 3-5, {grid}×{grid} points, {criterion}; the \
         certified stop is off in both (the certificates are the ideal loop's). Each cell's \
         hardware noise is IMU seed 0 of the run.\n\n\
         | map | loop | converged | fell | other | sweep time [s] |\n|---|---|---|---|---|---|"
    );
    let mut images = String::new();
    for (stem, controller, name) in MAPS {
        let base = run(name);
        for (loop_name, r, hw) in [
            ("ideal", ideal(base), None),
            ("platform", with_seed(base, 0), Some(&hardware)),
        ] {
            fmus.load_run(&r)?;
            let spec = SweepSpec {
                scenario: "ch7-platform.toml".into(),
                plant: fmus.opened(RegistryEntry::plant().model_identifier)?,
                controller: fmus.opened(&r.controller)?,
                hardware: hw,
                run: r.clone(),
                x: format!("theta0_deg:-90:90:{grid}").parse()?,
                y: format!("theta_dot0:-5:5:{grid}").parse()?,
                criterion,
                shard: (0, 1),
                threads,
                progress: true,
                yes: false,
                cancel: None,
            };
            twr_common::progress!("chapter 7 regions: {controller}, {loop_name}");
            let result = sweep(&spec).with_context(|| format!("region {stem} ({loop_name})"))?;
            let file = format!("{stem}-{loop_name}");
            result.csv.write(&regions.join(format!("{file}.csv")))?;
            plot_map(&regions.join(&file), &result.csv)?;
            let counts = result.csv.counts();
            let count = |v: PointVerdict| counts.iter().find(|c| c.0 == v).map_or(0, |c| c.1);
            let (conv, fell) = (
                count(PointVerdict::Converged) + count(PointVerdict::Certified),
                count(PointVerdict::Fell),
            );
            let total = result.csv.points.len();
            let _ = writeln!(
                s,
                "| [{file}](regions/{file}.csv) | {controller}, {loop_name} | {conv} | {fell} | {} | {:.1} |",
                total - conv - fell,
                result.stats.wall.as_secs_f64()
            );
            let _ = write!(images, "![{file}](regions/{file}.png) ");
        }
        images.push_str("\n\n");
    }
    let _ = writeln!(s, "\n{images}");
    Ok(PlatformSection {
        markdown: s,
        checked,
    })
}
