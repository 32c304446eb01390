//! `twr reproduce`: the thesis' figure set regenerated with our FMUs — the stability-region
//! maps of Figs 3-5, 5-4..5-7, 5-10 and 5-14, the transient figures of chapters 4-6 — and
//! REPORT.md with a table of the thesis' claims, each checked against our numbers under the
//! same conditions. Every number in the report is computed by this run; nothing is typed in.
//! The claims are data ([`CLAIMS`]: each with its rule and its check), the measures they
//! take of the runs and maps live in `evidence`.

mod claims;
mod evidence;

pub use claims::{CLAIMS, Claim, VariantEvidence};

use std::collections::HashMap;
use std::fmt::{self, Write as _};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};

use crate::region::{
    CertifiedSlice, Criterion, Kind, SweepSpec, Verdict as PointVerdict, plot_map, select_run,
    sweep,
};
use crate::report::{FmuCache, run_scenario, summary_markdown};
use crate::scenario::ScenarioFile;
use evidence::{Evidence, MOTOR_LIMIT, Map};

pub use crate::scenarios::{REGION_RUNS, TRANSIENTS};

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
pub const REGION_FIGURES: [RegionFigure; 12] = [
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
    RegionFigure {
        id: "fig-6-bump-gs",
        figure: "Ch. 6",
        title: "gain-scheduled LQR, chapter-4 body, at rest anywhere on the bump: initial position × pitch",
        run: "bump-gs-chapter-4",
        x: "x0:0:4",
        y: "theta0_deg:-60:60",
    },
    RegionFigure {
        id: "fig-6-bump-lfbc",
        figure: "Ch. 6",
        title: "LFBC, chapter-4 body, at rest anywhere on the bump: initial position × pitch",
        run: "bump-lfbc-chapter-4",
        x: "x0:0:4",
        y: "theta0_deg:-60:60",
    },
];

/// Options of `twr reproduce`.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// Output directory (REPORT.md, `regions/`, `transients/`).
    pub out: PathBuf,
    /// Directory of the packed FMUs.
    pub fmu_dir: PathBuf,
    /// Grid points per axis of the headline maps (made odd, so that 0 is on the grid).
    pub grid: usize,
    /// Region criterion (horizon, hold, tolerances) of the headline maps; its kind is
    /// replaced by each claim's own unless `headline` is set.
    pub criterion: Criterion,
    /// The criterion of every headline verdict, instead of each claim's implied one.
    pub headline: Option<Kind>,
    /// Worker threads of the sweeps.
    pub threads: Option<usize>,
}

/// The thesis' own horizon: "stabilized within 5 s with zero steady-state error", judged
/// at the end of it.
pub const THESIS_HORIZON: f64 = 5.0;

/// How a set of region maps was swept: every region claim is read at two resolutions,
/// two horizons and each criterion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// Points per axis.
    pub grid: usize,
    /// Horizon [s].
    pub horizon: f64,
    /// Hold [s] (0: at the end of the horizon).
    pub hold: f64,
    /// Criterion.
    pub kind: Kind,
    /// Whether entering the certified set counts (it proves convergence, Definition 2's
    /// reading); off when the verdict is judged at the end of the horizon (the thesis'
    /// "stabilized within 5 s": the tolerance box at that instant is the test).
    pub certified_stop: bool,
}

impl Variant {
    /// e.g. "full, 61×61, 10 s held 1 s or certified".
    pub fn label(&self) -> String {
        let when = if self.hold > 0.0 {
            format!("{} s held {} s", self.horizon, self.hold)
        } else {
            format!("at {} s", self.horizon)
        };
        let when = if self.certified_stop {
            format!("{when} or certified")
        } else {
            format!("{when}, box only")
        };
        format!("{}, {g}×{g}, {when}", self.kind.as_str(), g = self.grid)
    }

    /// Its folder under `regions/variants/`.
    pub fn slug(&self) -> String {
        format!(
            "{}-{}-h{}-hold{}{}",
            self.kind.as_str(),
            self.grid,
            self.horizon,
            self.hold,
            if self.certified_stop {
                "-certified"
            } else {
                ""
            }
        )
    }
}

/// The variants of `o`: the headline grid and half of it (both odd), the headline horizon
/// and the thesis' 5 s judged at its end, pitch and full (and the asked-for criterion).
/// The first is the headline variant of the maps drawn.
pub fn variants(o: &ReproduceOptions) -> Vec<Variant> {
    let main = o.grid | 1;
    let mut grids = vec![main];
    if (o.grid / 2) | 1 != main {
        grids.push((o.grid / 2) | 1);
    }
    let mut horizons = vec![(o.criterion.horizon, o.criterion.hold)];
    if (THESIS_HORIZON, 0.0) != horizons[0] {
        horizons.push((THESIS_HORIZON, 0.0));
    }
    let first = o.headline.unwrap_or(Kind::Full);
    let mut kinds = vec![first];
    for k in [Kind::Pitch, Kind::Full] {
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    }
    let mut out = Vec::new();
    for &kind in &kinds {
        for &grid in &grids {
            for &(horizon, hold) in &horizons {
                out.push(Variant {
                    grid,
                    horizon,
                    hold: hold.min(horizon),
                    kind,
                    certified_stop: hold > 0.0 || kind == Kind::Certified,
                });
            }
        }
    }
    out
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
    /// The criterion of the headline verdict and why the sentence implies it.
    pub criterion: String,
    /// Agrees or refuted.
    pub finding: Finding,
    /// Whether every variant agrees, or what the finding depends on.
    pub robust: String,
    /// Why (and the rule applied).
    pub reason: String,
}

fn markdown_claims(rows: &[ClaimRow]) -> String {
    let mut s = String::from(
        "| # | claim (thesis) | where | criterion it implies | ours, same conditions | finding | robust | why |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (i, r) in rows.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | **{}** | {} | {} |",
            i + 1,
            r.claim,
            r.source,
            r.criterion.replace('|', "\\|"),
            r.ours.replace('|', "\\|"),
            r.finding,
            r.robust.replace('|', "\\|"),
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
    let variants = variants(o);
    let steps = TRANSIENTS.len() + variants.len() * REGION_FIGURES.len();
    let mut step = 0;
    let mut counter = || {
        step += 1;
        format!("[{step}/{steps}, {:.0} s]", started.elapsed().as_secs_f64())
    };
    for (stem, text) in TRANSIENTS {
        let file = ScenarioFile::parse_named(text, &format!("tools/scenarios/{stem}.toml"))?;
        twr_common::progress!("{} transients: {stem}", counter());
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
    let mut variant_maps: Vec<HashMap<&'static str, Map>> = Vec::new();
    for (k, variant) in variants.iter().enumerate() {
        let mut maps = HashMap::new();
        let dir = if k == 0 {
            regions_dir.clone()
        } else {
            regions_dir.join("variants").join(variant.slug())
        };
        for fig in REGION_FIGURES {
            let run = select_run(&region_file, Some(fig.run))?;
            fmus.load("TwrPlant")?;
            fmus.load(&run.controller)?;
            let spec = SweepSpec {
                scenario: "thesis-regions.toml".into(),
                plant: fmus.opened("TwrPlant")?,
                controller: fmus.opened(&run.controller)?,
                run,
                x: format!("{}:{}", fig.x, variant.grid).parse()?,
                y: format!("{}:{}", fig.y, variant.grid).parse()?,
                criterion: Criterion {
                    kind: variant.kind,
                    horizon: variant.horizon,
                    hold: variant.hold,
                    certified_stop: variant.certified_stop,
                    ..o.criterion
                },
                shard: (0, 1),
                threads: o.threads,
                progress: true,
                yes: false,
                cancel: None,
            };
            twr_common::progress!(
                "{} regions [{}]: {} ({})",
                counter(),
                variant.label(),
                fig.id,
                fig.title
            );
            let result = sweep(&spec).with_context(|| format!("region {}", fig.id))?;
            result.csv.write(&dir.join(format!("{}.csv", fig.id)))?;
            if k == 0 {
                plot_map(&dir.join(fig.id), &result.csv)?;
            }
            maps.insert(
                fig.id,
                Map {
                    figure: fig,
                    csv: result.csv,
                    seconds: result.stats.wall.as_secs_f64(),
                },
            );
        }
        variant_maps.push(maps);
    }

    let evidence: Vec<VariantEvidence> = variants
        .iter()
        .zip(&variant_maps)
        .map(|(&variant, maps)| VariantEvidence {
            variant,
            evidence: Evidence { runs: &runs, maps },
        })
        .collect();
    let rows = claims::evaluate(&evidence, |c| Variant {
        kind: o
            .headline
            .unwrap_or_else(|| c.criterion.map_or(Kind::Full, |(k, _)| k)),
        ..variants[0]
    })?;
    let report = report_markdown(
        o,
        &variants,
        &evidence[0].evidence,
        &rows,
        &transient_md,
        started.elapsed().as_secs_f64(),
    );
    let path = o.out.join("REPORT.md");
    twr_common::output::write_text(&path, &report)?;
    Ok(Reproduction {
        report,
        claims: rows,
    })
}

fn report_markdown(
    o: &ReproduceOptions,
    variants: &[Variant],
    ev: &Evidence,
    rows: &[ClaimRow],
    transient_md: &str,
    seconds: f64,
) -> String {
    let agrees = rows.iter().filter(|r| r.finding == Finding::Agrees).count();
    let robust = rows
        .iter()
        .filter(|r| r.robust.starts_with("yes") || r.robust.starts_with("**robust"))
        .count();
    let head = variants[0];
    let variant_list: Vec<String> = variants
        .iter()
        .map(|v| format!("`{}`", v.label()))
        .collect();
    let mut s = format!(
        "# Reproduction of the thesis' figures and claims\n\n\
         Generated by `twr reproduce` with the FMUs of `{}` (every number below is computed by \
         that run: corrected physics of MODEL.md, FMI 2.0 co-simulation of TwrPlant with each \
         controller FMU, {} ms communication step). {} region maps in each of {} variants, {} \
         transient scenario files, {:.0} s in all.\n\n\
         Presets: `table-2-1` (M = 43 kg, l = 0.024 m, the thesis' Table 2-1) and `chapter-4` \
         (M = 45 kg, I_p = 1.3 kg m², l = 0.19 m, the taller body the thesis' slope and bump \
         experiments need). Torque is unlimited unless a run says \"motors\" (|T| ≤ {MOTOR_LIMIT:.3} N m: \
         two motors, K_t = 0.1911 N m/A, ±5 A).\n\n\
         ## Claims\n\n{agrees} of {} claims agree; {robust} verdicts are robust. A claim read off \
         region maps is evaluated in every variant ({}); its headline verdict uses the \
         criterion its sentence implies (column 4) at {}×{} points and the {} s horizon, and it \
         is marked robust only if every variant gives the same verdict; otherwise the row says \
         what it depends on.\n\n{}\n",
        o.fmu_dir.display(),
        1e3 * ev.maps.values().next().map_or(1e-3, |m| m.csv.header.step),
        ev.maps.len(),
        variants.len(),
        TRANSIENTS.len(),
        seconds,
        rows.len(),
        variant_list.join(", "),
        head.grid,
        head.grid,
        head.horizon,
        markdown_claims(rows)
    );
    let criterion = Criterion {
        kind: head.kind,
        horizon: head.horizon,
        hold: head.hold,
        certified_stop: head.certified_stop,
        ..o.criterion
    };
    let _ = writeln!(
        s,
        "## Stability regions\n\nThe maps drawn: {}. {criterion}. Colours: dark green certified \
         (entered the certified set: convergence proven), green converged, red fell, orange \
         lifted off or slipped, grey not converged within the horizon, white infeasible (no \
         equilibrium) or starting on the ground; the yellow outline is the certified set's \
         slice through the map, the blue one the LFBC's V1 guaranteed set. The axis pairs are \
         our reading of the thesis' state-pair maps; the other initial states are zero. \
         `twr region` redraws any of them at any resolution and criterion \
         (`tools/scenarios/thesis-regions.toml` holds the base runs); the CSVs of the other \
         variants are in `regions/variants/`.\n",
        head.label()
    );
    s.push_str("| map | thesis | what | certified | converged | fell | other | certified set | sweep time [s] |\n|---|---|---|---|---|---|---|---|---|\n");
    for fig in REGION_FIGURES {
        let Some(m) = ev.maps.get(fig.id) else {
            continue;
        };
        let counts = m.csv.counts();
        let count = |v: PointVerdict| counts.iter().find(|c| c.0 == v).map_or(0, |c| c.1);
        let total = m.csv.points.len();
        let cert = count(PointVerdict::Certified);
        let conv = count(PointVerdict::Converged);
        let fell = count(PointVerdict::Fell);
        let set = match (&m.csv.header.certificate, &m.csv.header.certificate_note) {
            (Some(CertifiedSlice { certificate: c, .. }), _) => {
                let t = c.dim - 2;
                format!(
                    "\\|θ − θ_e\\| ≤ {:.1}° (others at rest: {:.1}°), limited by {}",
                    c.extent(t).to_degrees(),
                    c.axis_extent(t).to_degrees(),
                    c.binding.replace('|', "\\|")
                )
            }
            (None, Some(note)) if cert > 0 => note.replace('|', "\\|"),
            (None, Some(note)) => format!("none: {}", note.replace('|', "\\|")),
            (None, None) => "none".to_owned(),
        };
        let _ = writeln!(
            s,
            "| [{}](regions/{}.csv) | {} | {} | {cert} | {conv} | {fell} | {} | {set} | {:.1} |",
            fig.id,
            fig.id,
            m.figure.figure,
            m.figure.title.replace('|', "\\|"),
            total - cert - conv - fell,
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
