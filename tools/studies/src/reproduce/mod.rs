//! `twr reproduce`: the thesis' figure set regenerated with our FMUs — the stability-region
//! maps of Figs 3-5, 5-4..5-7, 5-10 and 5-14, the transient figures of chapters 4-6 — and
//! REPORT.md with a table of the thesis' claims, each checked against our numbers under the
//! same conditions. Every number in the report is computed by this run; nothing is typed in.
//! The claims are data ([`CLAIMS`]: each with its rule and its check), the measures they
//! take of the runs and maps live in `evidence`.

mod claims;
mod evidence;
mod figures;
mod platform;
mod rows;

pub use claims::{CLAIMS, Claim, VariantEvidence};
pub use figures::{REGION_FIGURES, RegionFigure, Variant};
pub use rows::{ClaimRow, Finding};

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use twr_registry::RegistryEntry;

use anyhow::{Context, Result};

use crate::region::{
    CertifiedSlice, Criterion, Kind, SweepSpec, Verdict as PointVerdict, plot_map, select_run,
    sweep,
};
use crate::report::{FmuCache, run_scenario, summary_markdown};
use crate::scenario::ScenarioFile;
use evidence::{Evidence, MOTOR_LIMIT, Map};

pub use crate::scenarios::{REGION_RUNS, TRANSIENTS};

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
    /// IMU noise seeds per chapter-7 observation on the fitted platform.
    pub seeds: usize,
}

/// The thesis' own horizon: "stabilized within 5 s with zero steady-state error", judged
/// at the end of it.
pub const THESIS_HORIZON: f64 = 5.0;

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
    /// The chapter-7 observations, checked on the ideal loop and the fitted platform.
    pub chapter7: Vec<crate::chapter7::Checked>,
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
    let steps = TRANSIENTS.len() + variants.len() * REGION_FIGURES.len() + 1;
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
        transient_md.push_str(&summary_markdown(&file.title, &file.description, &results));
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
            fmus.load(RegistryEntry::plant().model_identifier)?;
            fmus.load(&run.controller)?;
            let spec = SweepSpec {
                scenario: "thesis-regions.toml".into(),
                plant: fmus.opened(RegistryEntry::plant().model_identifier)?,
                controller: fmus.opened(&run.controller)?,
                hardware: None,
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

    twr_common::progress!(
        "{} chapter 7: {} observations × {} seeds, figures, regions",
        counter(),
        crate::chapter7::OBSERVATIONS.len(),
        o.seeds
    );
    let chapter7 = platform::section(
        &o.out,
        &mut fmus,
        o.seeds,
        o.grid,
        &Criterion {
            kind: variants[0].kind,
            horizon: variants[0].horizon,
            hold: variants[0].hold,
            ..o.criterion
        },
        o.threads,
    )?;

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
        &chapter7.markdown,
        started.elapsed().as_secs_f64(),
    );
    let path = o.out.join("REPORT.md");
    twr_common::output::write_text(&path, &report)?;
    Ok(Reproduction {
        report,
        claims: rows,
        chapter7: chapter7.checked,
    })
}

fn report_markdown(
    o: &ReproduceOptions,
    variants: &[Variant],
    ev: &Evidence,
    rows: &[ClaimRow],
    transient_md: &str,
    chapter7_md: &str,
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
         (entered the certified set, here the sampled estimate: see each map's header; \
         `twr region --prove` stops on the proven set, `twr prove` lists both levels), green converged, red fell, orange \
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
    s.push_str(chapter7_md);
    s
}

/// The default criterion with another horizon.
pub fn criterion_with_horizon(horizon: f64) -> Criterion {
    Criterion {
        horizon,
        ..Criterion::default()
    }
}
