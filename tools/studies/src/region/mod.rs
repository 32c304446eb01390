//! Regions of attraction: a grid sweep over two initial-condition or scenario variables of
//! one scenario run, each point co-simulated (plant + controller FMU) until it converges,
//! falls or reaches the horizon; the verdicts as CSV and as a colored map.
//!
//! The parts: [`axis`] (the swept variables), [`criterion`] (when a point converged, its
//! verdicts), [`mod@sweep`] (the engine, over [`twr_cosim::master::Master`]), [`csv`] (the file
//! format, shards and their merge) and [`map`] (the figure); this module is the command.

pub mod axis;
pub mod certified;
pub mod criterion;
pub mod csv;
pub mod grid;
pub mod map;
pub mod rates;
pub mod sweep;

pub use axis::{Axis, Var};
pub use certified::CertifiedSet;
pub use criterion::{Criterion, CriterionOptions, Kind, Verdict};
pub use csv::{CertifiedSlice, LfbcSetup, Point, RegionCsv, RegionHeader, merge};
pub use grid::{Dimension, Grid, NoiseSeeds, RobotSamples};
pub use map::plot_map;
pub use rates::{SuccessRate, Z95, success_rates, wilson};
pub use sweep::{Study, StudyChunk, StudySetup, SweepResult, SweepSpec, SweepStats, sweep};

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use twr_registry::RegistryEntry;

use anyhow::{Context, Result, anyhow, ensure};

use twr_import::OpenedFmu;

use crate::scenario::{Run, ScenarioFile};
use csv::parse_shard;

/// Picks the run `name` of a scenario file (the first if `None`).
pub fn select_run(file: &ScenarioFile, name: Option<&str>) -> Result<Run> {
    let runs = file.runs()?;
    match name {
        None => runs
            .into_iter()
            .next()
            .ok_or_else(|| anyhow!("the scenario has no run")),
        Some(name) => {
            let names: Vec<String> = runs.iter().map(|r| r.name.clone()).collect();
            let hint = twr_common::suggest::did_you_mean(name, names.iter().map(String::as_str));
            runs.into_iter()
                .find(|r| r.name == name)
                .ok_or_else(|| anyhow!("no run \"{name}\"{hint} (runs: {})", names.join(", ")))
        }
    }
}

/// Options of `twr region`.
#[derive(Clone, Debug)]
pub struct RegionOptions {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Run name (default the first).
    pub run: Option<String>,
    /// x axis text `VAR:MIN:MAX:N`.
    pub x: String,
    /// y axis text.
    pub y: String,
    /// When a point counts as converged.
    pub criterion: CriterionOptions,
    /// Shard `I/N`.
    pub shard: Option<String>,
    /// Communication step override \[s\] (default: the run's).
    pub step: Option<f64>,
    /// FMU directory.
    pub fmu_dir: PathBuf,
    /// Output directory (default `<target>/region/<run>`).
    pub out: Option<PathBuf>,
    /// Target directory for the default output.
    pub target: PathBuf,
    /// Worker threads (default: the number of cores).
    pub threads: Option<usize>,
    /// Sweep even a very large grid.
    pub yes: bool,
}

fn print_summary(csv: &RegionCsv) {
    println!("{}", csv.header.criterion);
    if let Some(CertifiedSlice { certificate: c, .. }) = &csv.header.certificate {
        let how = match c.method {
            twr_control::Method::Sampled => "estimated by sampling",
            twr_control::Method::Proven { .. } => "proven by interval arithmetic",
        };
        println!(
            "certified set: V <= {:.4} ({how}; {}-D, sampled limit {}, {} map evaluations)",
            c.level, c.dim, c.binding, c.evaluations
        );
    }
    if let Some(note) = &csv.header.certificate_note {
        println!("certified stop off: {note}");
    }
    let counts: Vec<String> = csv
        .counts()
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(v, n)| format!("{} {n}", v.as_str()))
        .collect();
    println!("{} points: {}", csv.points.len(), counts.join(", "));
}

/// The run `name` of `file` (the first if `None`), its communication step replaced by
/// `step` if given.
pub fn run_of(file: &ScenarioFile, name: Option<&str>, step: Option<f64>) -> Result<Run> {
    let mut run = select_run(file, name)?;
    if let Some(step) = step {
        ensure!(step.is_finite() && step > 0.0, "--step {step}: must be > 0");
        run.step = step;
    }
    Ok(run)
}

/// The plant and controller FMUs of `run`, opened from `fmu_dir`.
pub fn open_fmus(run: &Run, fmu_dir: &Path) -> Result<(OpenedFmu, OpenedFmu)> {
    let open = |id: &str| {
        let path = fmu_dir.join(format!("{id}.fmu"));
        twr_import::open(&path).with_context(|| {
            format!(
                "opening {} (build and pack the FMUs: twr pack)",
                path.display()
            )
        })
    };
    Ok((
        open(RegistryEntry::plant().model_identifier)?,
        open(&run.controller)?,
    ))
}

/// The hardware FMUs of `run`, opened from `fmu_dir`, if it has the robot's hardware.
pub fn open_hardware(run: &Run, fmu_dir: &Path) -> Result<Option<crate::platform::HardwareFmus>> {
    run.hardware
        .as_ref()
        .map(|_| crate::platform::HardwareFmus::open(fmu_dir))
        .transpose()
}

/// The sweep of `o` over `run` with FMUs opened from `o.fmu_dir`; `cancel`, set from
/// another thread, stops it with an error.
pub fn sweep_run(
    o: &RegionOptions,
    run: Run,
    progress: bool,
    cancel: Option<&AtomicBool>,
) -> Result<SweepResult> {
    let shard = o.shard.as_deref().map_or(Ok((0, 1)), parse_shard)?;
    let (plant, controller) = open_fmus(&run, &o.fmu_dir)?;
    let hardware = open_hardware(&run, &o.fmu_dir)?;
    sweep(&SweepSpec {
        scenario: o.scenario.display().to_string(),
        run,
        plant: &plant,
        controller: &controller,
        hardware: hardware.as_ref(),
        x: o.x.parse()?,
        y: o.y.parse()?,
        criterion: o.criterion.criterion(),
        shard,
        threads: o.threads,
        progress,
        yes: o.yes,
        cancel,
    })
}

/// `twr region`: sweeps, writes `<out>/region.csv` (or `region-shard-I-of-N.csv`) and,
/// for a complete grid, the map.
pub fn command(o: &RegionOptions) -> Result<()> {
    let file = ScenarioFile::from_file(&o.scenario)?;
    let run = run_of(&file, o.run.as_deref(), o.step)?;
    let shard = o.shard.as_deref().map_or(Ok((0, 1)), parse_shard)?;
    let out = match &o.out {
        Some(out) => out.clone(),
        None => o
            .target
            .join("region")
            .join(twr_common::output::plain_name(&run.name)?),
    };
    // Before hours of work, not after.
    twr_common::output::OutputDir::create(&out)?;
    let result = sweep_run(o, run, true, None)?;
    let s = result.stats;
    print_summary(&result.csv);
    println!(
        "{} simulated, {} steps, {:.3} s on {} threads ({} plant + {} controller instances)",
        s.simulated,
        s.steps,
        s.wall.as_secs_f64(),
        s.threads,
        s.plant_instances,
        s.controller_instances
    );
    let csv_path = if shard.1 == 1 {
        out.join("region.csv")
    } else {
        out.join(format!("region-shard-{}-of-{}.csv", shard.0, shard.1))
    };
    result.csv.write(&csv_path)?;
    println!("wrote {}", csv_path.display());
    if shard.1 == 1 {
        let (png, svg) = plot_map(&out.join("region"), &result.csv)?;
        println!("wrote {} and {}", png.display(), svg.display());
    }
    Ok(())
}

/// `twr region merge`: joins shard CSVs into `out` and draws the map beside it.
pub fn merge_command(parts: &[PathBuf], out: &Path) -> Result<()> {
    let parts = parts
        .iter()
        .map(|p| RegionCsv::from_file(p))
        .collect::<Result<Vec<_>>>()?;
    let merged = merge(&parts)?;
    merged.write(out)?;
    print_summary(&merged);
    let (png, svg) = plot_map(&out.with_extension(""), &merged)?;
    println!(
        "wrote {}, {} and {}",
        out.display(),
        png.display(),
        svg.display()
    );
    Ok(())
}
