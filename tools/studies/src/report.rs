//! Running scenario files: co-simulations, metrics, CSV per run, a figure per file and a
//! summary table (markdown, also printed).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use twr_registry::RegistryEntry;

use anyhow::{Context, Result, anyhow};

use crate::metrics::{Metrics, Verdict, metrics};
use crate::plot::{DEGREES, Panel, RunSeries, plot_runs};
use crate::scenario::{Run, ScenarioFile};
use twr_common::output::{OutputDir, unique_names, write_text};
use twr_cosim::cosim::{ComponentSpec, CosimSpec, cosimulate};
use twr_cosim::trajectory::Trajectory;
use twr_import::{OpenedFmu, open};

/// One run's outcome.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The run as resolved from the file.
    pub run: Run,
    /// The recorded signals (none if infeasible).
    pub trajectory: Option<Trajectory>,
    /// The metrics (none if infeasible).
    pub metrics: Option<Metrics>,
    /// The verdict.
    pub verdict: Verdict,
    /// The CSV written.
    pub csv: Option<PathBuf>,
}

/// Opened FMUs by model identifier, unpacked once.
pub struct FmuCache {
    dir: PathBuf,
    opened: HashMap<String, OpenedFmu>,
}

impl FmuCache {
    /// FMUs are `<dir>/<id>.fmu`.
    pub fn new(dir: &Path) -> Self {
        FmuCache {
            dir: dir.to_path_buf(),
            opened: HashMap::new(),
        }
    }

    /// The directory the FMUs come from.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Opens `<dir>/<id>.fmu` unless it is open.
    pub fn load(&mut self, id: &str) -> Result<()> {
        if !self.opened.contains_key(id) {
            let path = self.dir.join(format!("{id}.fmu"));
            if !path.is_file() {
                // A misspelt controller (or plant) name in a scenario, most likely.
                let packed: Vec<String> = std::fs::read_dir(&self.dir)
                    .into_iter()
                    .flatten()
                    .flatten()
                    .filter_map(|e| {
                        let name = e.file_name().into_string().ok()?;
                        name.strip_suffix(".fmu").map(str::to_owned)
                    })
                    .collect();
                let hint = twr_common::suggest::did_you_mean(id, packed.iter().map(String::as_str));
                anyhow::bail!(
                    "no FMU \"{id}\"{hint}: {} is missing (the packed FMUs there: {}; build and pack them: twr pack --build)",
                    path.display(),
                    if packed.is_empty() {
                        "none".to_owned()
                    } else {
                        packed.join(", ")
                    }
                );
            }
            let fmu = open(&path).with_context(|| format!("opening {}", path.display()))?;
            twr_common::detail!(
                "twr: opened {} (guid {})",
                path.display(),
                fmu.model_description.guid
            );
            self.opened.insert(id.to_owned(), fmu);
        }
        Ok(())
    }

    /// Loads every FMU `run` needs: the plant, its controller and, if it has the
    /// hardware, the drive, IMU and encoder.
    pub fn load_run(&mut self, run: &Run) -> Result<()> {
        self.load(RegistryEntry::plant().model_identifier)?;
        self.load(&run.controller)?;
        if run.hardware.is_some() {
            for part in ["drive", "imu", "encoder"] {
                self.load(part_id(part))?;
            }
        }
        Ok(())
    }

    /// An FMU opened by [`FmuCache::load`].
    pub fn opened(&self, id: &str) -> Result<&OpenedFmu> {
        self.opened
            .get(id)
            .ok_or_else(|| anyhow!("FMU {id} is not loaded"))
    }
}

/// The panels of the thesis-style transient figures.
/// The last is the ISE, computed from the metrics; the others are recorded signals.
/// Position and speed are the wheel centre's (the robot's), not the contact point's x
/// and ẋ: in the bump's hollows the contact point runs ahead of the wheel (ẋ = 6 m/s
/// while the robot rolls at 0.5 m/s).
pub const PANELS: [Panel<'static>; 6] = [
    Panel {
        signal: "plant.theta",
        label: "pitch θ [deg]",
        scale: DEGREES,
    },
    Panel {
        signal: "plant.theta_dot",
        label: "pitch rate θ̇ [deg/s]",
        scale: DEGREES,
    },
    Panel {
        signal: "plant.x_w",
        label: "position x_w [m]",
        scale: 1.0,
    },
    Panel {
        signal: "plant.v_w",
        label: "speed v_w [m/s]",
        scale: 1.0,
    },
    Panel {
        signal: "controller.T",
        label: "torque T [N m]",
        scale: 1.0,
    },
    Panel {
        signal: "ISE",
        label: "ISE [rad² s]",
        scale: 1.0,
    },
];

/// Runs every run of `file` with the FMUs of `fmus`, writing `<out>/<run>.csv` and the
/// figure `<out>/<stem>.png|svg` (names checked: plain, see [`twr_common::output::plain_name`]).
/// A run that fails is reported with its error ([`Verdict::Failed`]) and the others
/// still run.
pub fn run_scenario(
    file: &ScenarioFile,
    stem: &str,
    fmus: &mut FmuCache,
    out: &Path,
    yes: bool,
) -> Result<Vec<RunResult>> {
    let out = OutputDir::create(out)?;
    let figure = out.file(stem, "png")?.with_extension("");
    let runs = file.runs()?;
    unique_names(runs.iter().map(|r| r.name.as_str()), "run")?;
    let mut results = Vec::new();
    for run in runs {
        if let Some(why) = &run.infeasible {
            results.push(RunResult {
                verdict: Verdict::Infeasible(why.clone()),
                run,
                trajectory: None,
                metrics: None,
                csv: None,
            });
            continue;
        }
        let csv = out.file(&run.name, "csv")?;
        let result = simulate_run(&run, fmus, &csv, yes);
        results.push(match result {
            Ok((trajectory, m)) => RunResult {
                verdict: m.verdict.clone(),
                run,
                trajectory: Some(trajectory),
                metrics: Some(m),
                csv: Some(csv),
            },
            Err(e) => RunResult {
                verdict: Verdict::Failed(format!("{e:#}")),
                run,
                trajectory: None,
                metrics: None,
                csv: None,
            },
        });
    }
    let columns: Vec<_> = results
        .iter()
        .filter_map(|r| {
            let t = r.trajectory.as_ref()?;
            Some((
                r,
                t.column("time")?,
                PANELS[..PANELS.len() - 1]
                    .iter()
                    .map(|p| t.column(p.signal).unwrap_or_default())
                    .collect::<Vec<_>>(),
            ))
        })
        .collect();
    if !columns.is_empty() {
        let series: Vec<RunSeries> = columns
            .iter()
            .map(|(r, time, signals)| {
                let mut s: Vec<(&str, &[f64])> = PANELS[..PANELS.len() - 1]
                    .iter()
                    .zip(signals)
                    .map(|(p, v)| (p.signal, v.as_slice()))
                    .collect();
                s.push((
                    "ISE",
                    r.metrics
                        .as_ref()
                        .map_or(&[][..], |m| m.ise_curve.as_slice()),
                ));
                RunSeries {
                    label: &r.run.name,
                    time,
                    signals: s,
                }
            })
            .collect();
        plot_runs(&figure, &file.title, &PANELS, &series)?;
    }
    Ok(results)
}

/// The modelIdentifier of the hardware element `element` (`drive`, `imu`, `encoder`).
fn part_id(element: &str) -> &'static str {
    use twr_registry::Part;
    let part = match element {
        "drive" => Part::Drive,
        "imu" => Part::Imu,
        _ => Part::Encoder,
    };
    RegistryEntry::of_part(part).model_identifier
}

/// One run through the FMUs (with the robot's hardware if the run has it): its
/// trajectory (also written to `csv`) and metrics.
fn simulate_run(
    run: &Run,
    fmus: &mut FmuCache,
    csv: &Path,
    yes: bool,
) -> Result<(Trajectory, Metrics)> {
    fmus.load_run(run)?;
    let (trajectory, m) = simulate(run, fmus, yes)?;
    trajectory.write_csv_file(csv)?;
    Ok((trajectory, m))
}

/// One run through the FMUs of `fmus` (loaded for it: [`FmuCache::load_run`]), with
/// the robot's hardware if the run has it: its trajectory and metrics, nothing written.
pub fn simulate(run: &Run, fmus: &FmuCache, yes: bool) -> Result<(Trajectory, Metrics)> {
    let (plant, controller) = (
        fmus.opened(RegistryEntry::plant().model_identifier)?,
        fmus.opened(&run.controller)?,
    );
    run.check(&plant.model_description, &controller.model_description)?;
    let signals = if controller.model_description.find("v_ref").is_some() {
        vec![("controller.v_ref".into(), run.v_ref.clone())]
    } else {
        Vec::new()
    };
    let (components, connections, by_name) = match &run.hardware {
        None => (
            vec![
                ComponentSpec {
                    name: "plant".into(),
                    fmu: plant,
                    start_values: run.plant.clone(),
                    record: None,
                },
                ComponentSpec {
                    name: "controller".into(),
                    fmu: controller,
                    start_values: run.controller_parameters.clone(),
                    record: None,
                },
            ],
            Vec::new(),
            true,
        ),
        Some(hardware) => {
            let elements: Vec<ComponentSpec> =
                crate::platform::element_fmus(plant, controller, |part| {
                    fmus.opened(part_id(part))
                })?
                .into_iter()
                .map(|(element, fmu)| ComponentSpec {
                    name: element.to_owned(),
                    fmu,
                    start_values: match element {
                        "plant" => run.plant.clone(),
                        "controller" => run.controller_parameters.clone(),
                        part => hardware.start_values(part),
                    },
                    record: None,
                })
                .collect();
            let mds: Vec<(&str, &twr_import::model_description::ModelDescription)> = elements
                .iter()
                .map(|c| (c.name.as_str(), &c.fmu.model_description))
                .collect();
            run.check_hardware(&mds)?;
            (
                elements,
                crate::platform::connections(&controller.model_description),
                false,
            )
        }
    };
    let spec = CosimSpec {
        components,
        connections,
        signals,
        start_time: 0.0,
        stop_time: run.stop_time,
        step: run.step,
        yes,
        scheme: Default::default(),
        wire_by_name: by_name,
    };
    let trajectory = cosimulate(&spec).with_context(|| format!("run {}", run.name))?;
    let m = metrics(&trajectory, &run.params, run.distance, run.settle_tolerance);
    Ok((trajectory, m))
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_owned(), |x| format!("{x:.digits$}"))
}

/// The summary table of a set of results, as markdown, under the scenario's title and
/// description.
pub fn summary_markdown(title: &str, description: &str, results: &[RunResult]) -> String {
    let mut s = format!("### {title}\n\n");
    if !description.trim().is_empty() {
        let _ = write!(s, "{}\n\n", description.trim());
    }
    s.push_str(
        "| run | controller | preset | verdict | ISE [rad² s] | travel time [s] | ∫Tω [J] | ∫\\|Tω\\| [J] | peak \\|T\\| [N m] | settling [s] |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let m = r.metrics.as_ref();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.run.name,
            r.run.controller,
            r.run.preset,
            r.verdict,
            opt(m.map(|m| m.ise), 5),
            opt(m.and_then(|m| m.travel_time), 3),
            opt(m.map(|m| m.energy), 3),
            opt(m.map(|m| m.energy_abs), 3),
            opt(m.map(|m| m.peak_torque), 2),
            opt(m.and_then(|m| m.settling_time), 3),
        );
    }
    s
}

/// The summary tables' columns with their units and the verdict words
/// ([`Verdict::LEGEND`]), as markdown: the closing section of every summary.md.
pub fn summary_legend() -> String {
    let mut s = String::from(
        "### Legend

Columns:

",
    );
    for (column, meaning) in [
        (
            "run",
            "the run's name in its scenario file (also its CSV file)",
        ),
        ("controller", "the controller FMU (modelIdentifier)"),
        (
            "preset",
            "the robot's parameter preset (Table 2-1 or the chapter-4 body)",
        ),
        ("verdict", "what happened, in the words below"),
        (
            "ISE [rad² s]",
            "∫(θ − θ_e(α))² dt: the pitch error against the equilibrium pitch of the ground under the wheel (thesis 3.30)",
        ),
        (
            "travel time [s]",
            "when the wheel centre had covered the scenario's distance (3.31); – if it did not, or none is set",
        ),
        (
            "∫Tω [J]",
            "net work of the wheel torque, ω = φ̇ − θ̇ the wheel's speed relative to the body (3.32); negative: energy recovered",
        ),
        (
            "∫|Tω| [J]",
            "the same work without signs: what the motors did in all",
        ),
        (
            "peak |T| [N m]",
            "the largest wheel torque the controller commanded",
        ),
        (
            "settling [s]",
            "from when |θ − θ_e(α)| stays within the scenario's tolerance (1° unless set) to the end; – if it never does",
        ),
    ] {
        let _ = writeln!(s, "- **{column}**: {meaning}");
    }
    s.push_str(
        "
Verdicts:

",
    );
    for (word, meaning) in Verdict::LEGEND {
        let _ = writeln!(s, "- **{word}**: {meaning}");
    }
    s
}

/// What `twr run` did: the summary (also in `<out>/summary.md`) and how many runs or
/// files failed.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The markdown summary.
    pub text: String,
    /// Runs that failed, and scenario files that could not be read.
    pub failures: usize,
}

/// Runs scenario files into `out` (checked first), writes `<out>/summary.md` and returns
/// it. A file that cannot be read, or a run that fails, is reported there and in
/// [`Summary::failures`]; the others still run.
pub fn run_files(files: &[PathBuf], fmu_dir: &Path, out: &Path, yes: bool) -> Result<Summary> {
    let dir = OutputDir::create(out)?;
    let mut fmus = FmuCache::new(fmu_dir);
    let mut text = String::from("# twr run summary\n\n");
    let mut failures = 0;
    let mut names: Vec<String> = Vec::new();
    for path in files {
        let outcome = (|| -> Result<String> {
            let file = ScenarioFile::from_file(path)?;
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .ok_or_else(|| anyhow!("bad file name {}", path.display()))?;
            // Files of one --out must not overwrite each other's runs or figures.
            let runs = file.runs()?;
            names.push(format!("{stem}.png"));
            names.extend(runs.iter().map(|r| format!("{}.csv", r.name)));
            unique_names(names.iter().map(String::as_str), "output file")?;
            let results = run_scenario(&file, stem, &mut fmus, dir.path(), yes)?;
            failures += results
                .iter()
                .filter(|r| matches!(r.verdict, Verdict::Failed(_)))
                .count();
            Ok(summary_markdown(&file.title, &file.description, &results))
        })();
        match outcome {
            Ok(table) => text.push_str(&table),
            Err(e) => {
                failures += 1;
                let _ = writeln!(text, "### {}\n\nfailed: {e:#}", path.display());
            }
        }
        text.push('\n');
    }
    text.push_str(&summary_legend());
    write_text(&dir.path().join("summary.md"), &text)?;
    Ok(Summary { text, failures })
}
