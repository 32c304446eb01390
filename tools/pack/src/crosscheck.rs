//! `twr crosscheck`: the FMI cross-check files (rules v4.1) of every packed FMU, under
//! `<out>/fmus/2.0/cs/linux64/twr-fmi/<version>/<Model>/`: the FMU, a reference result
//! (`_ref.csv`), its options (`_ref.opt`), the input signals (`_in.csv`) and a `ReadMe.md`.
//!
//! The reference is a `twr_cosim::simulate()` run (fmpy's `simulate_fmu` semantics, bit for
//! bit) with the FMU's default start values and the input table written to `_in.csv`:
//!
//! - start and stop time from the DefaultExperiment (else 0 and 10 s); the communication
//!   step from its `stepSize` (else 0.01 s), coarsened by decades until there are at most
//!   [`MAX_STEPS`] steps, so that every CSV stays far below [`MAX_CSV_BYTES`];
//! - the tolerance passed to `fmi2SetupExperiment` is the DefaultExperiment's (else 1e-4)
//!   and is written as `RelTol`;
//! - the rules require the reference to reach the stop time: when the FMU ends the run
//!   early (the open-loop plant falls), the stop time is cut to a round time before the end
//!   ([`stop_before`]) and the reference is computed again.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use quick_xml::Reader;
use quick_xml::events::Event;

use crate::registry::RegistryEntry;
use twr_cosim::input::{InputTable, isclose};
use twr_cosim::simulate::{SimulationOptions, simulate};
use twr_cosim::trajectory::{EndReason, Trajectory, format_number};
use twr_import::OpenedFmu;
use twr_import::model_description::{BaseType, Causality, ModelDescription};

/// `{Tool_Name}` of the directory layout.
pub const TOOL_NAME: &str = "twr-fmi";
/// The largest CSV the rules allow ("1 Megabyte", read as 10^6 bytes to be safe).
pub const MAX_CSV_BYTES: u64 = 1_000_000;
/// The largest FMU the rules allow (10 MB).
pub const MAX_FMU_BYTES: u64 = 10_000_000;
/// The most columns of `_ref.csv`, time included.
pub const MAX_COLUMNS: usize = 10;
/// The most communication steps of a reference.
pub const MAX_STEPS: f64 = 1000.0;
/// Stop time (s) when the DefaultExperiment has none.
pub const DEFAULT_STOP: f64 = 10.0;
/// Communication step (s) when the DefaultExperiment has none.
pub const DEFAULT_STEP: f64 = 0.01;
/// Relative tolerance when the DefaultExperiment has none (the rules' example).
pub const DEFAULT_REL_TOL: f64 = 1e-4;

/// The `_ref.opt` values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefOptions {
    /// `StartTime` (s).
    pub start_time: f64,
    /// `StopTime` (s).
    pub stop_time: f64,
    /// `StepSize` (s): the communication step.
    pub step_size: f64,
    /// `RelTol`: passed to `fmi2SetupExperiment`.
    pub rel_tol: f64,
}

impl RefOptions {
    /// The text of `_ref.opt` (numbers in their shortest round-trip form).
    pub fn to_opt(&self) -> String {
        format!(
            "StartTime, {:?}\nStopTime, {:?}\nStepSize, {:?}\nRelTol, {:?}\n",
            self.start_time, self.stop_time, self.step_size, self.rel_tol
        )
    }
}

/// A run that ended before the nominal stop time, and so was shortened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shortened {
    /// The stop time first tried (s).
    pub nominal_stop: f64,
    /// Why and when (s) that run ended.
    pub ended: EndReason,
}

/// What [`export_fmu`] wrote for one FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Exported {
    /// `modelName`.
    pub model_name: String,
    /// `{Tool_Version}`: the FMU's `version` attribute, else twr-tools' version.
    pub version: String,
    /// The model directory.
    pub dir: PathBuf,
    /// The experiment of the reference.
    pub options: RefOptions,
    /// The `_ref.csv` header: `time`, then the outputs.
    pub columns: Vec<String>,
    /// The `_in.csv` signals (the FMU's inputs), empty when it has none.
    pub inputs: Vec<String>,
    /// Data rows of `_ref.csv`.
    pub rows: usize,
    /// Set when the nominal experiment ended early.
    pub shortened: Option<Shortened>,
}

/// An input signal: name, formula for the ReadMe, value at t [s].
type Signal = (&'static str, &'static str, fn(f64) -> f64);

/// The deterministic input signals by input name. Any other input (`alpha`, `phi`, `v_ref`, ...) is 0.
const SIGNALS: [Signal; 4] = [
    ("T", "2 sin(3 t)", |t| 2.0 * (3.0 * t).sin()),
    ("theta", "0.1 cos(2 t)", |t| 0.1 * (2.0 * t).cos()),
    ("theta_dot", "-0.2 sin(2 t)", |t| -0.2 * (2.0 * t).sin()),
    ("x_dot", "0.2 sin(t)", |t| 0.2 * t.sin()),
];

/// The deterministic input signal of an input called `name` at `t` (s): `T` = 2 sin 3t
/// N m (the plant), `theta` = 0.1 cos 2t rad, `theta_dot` its derivative, `x_dot` =
/// 0.2 sin t m/s (the controllers); any other input is 0.
pub fn input_signal(name: &str, t: f64) -> f64 {
    SIGNALS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map_or(0.0, |(_, _, f)| f(t))
}

/// The communication points `start + k·step` (computed, not accumulated) up to `stop`,
/// ending exactly at `stop`.
pub fn time_grid(options: &RefOptions) -> Vec<f64> {
    let RefOptions {
        start_time,
        stop_time,
        step_size,
        ..
    } = *options;
    let mut times = Vec::new();
    for k in 0u64.. {
        let t = start_time + k as f64 * step_size;
        if t >= stop_time || isclose(t, stop_time) {
            break;
        }
        times.push(t);
    }
    times.push(stop_time);
    times
}

/// The input table of every input of `md` (model-description order) sampled on the
/// communication grid, or `None` for an FMU without inputs.
pub fn input_table(md: &ModelDescription, options: &RefOptions) -> Result<Option<InputTable>> {
    let mut names = Vec::new();
    for v in md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
    {
        ensure!(
            v.kind.base_type() != BaseType::String,
            "input \"{}\" is a String: CSV inputs are numbers",
            v.name
        );
        names.push(v.name.clone());
    }
    if names.is_empty() {
        return Ok(None);
    }
    let time = time_grid(options);
    let columns = names
        .iter()
        .map(|name| time.iter().map(|&t| input_signal(name, t)).collect())
        .collect();
    InputTable::new(time, names, columns).map(Some)
}

/// The outputs recorded in `_ref.csv`, in model-description order: the registry's
/// choice for the model (TwrPlant: x, x_dot, theta, theta_dot, phi, alpha, E, P_motor,
/// N), else the first numeric outputs, at most [`MAX_COLUMNS`] − 1.
pub fn reference_outputs(md: &ModelDescription) -> Vec<String> {
    let chosen = RegistryEntry::find(&md.model_name)
        .map(|e| e.crosscheck_outputs)
        .filter(|names| !names.is_empty());
    md.output_variables()
        .filter(|v| v.name != "time" && v.kind.base_type() != BaseType::String)
        .filter(|v| chosen.is_none_or(|names| names.contains(&v.name.as_str())))
        .map(|v| v.name.clone())
        .take(MAX_COLUMNS - 1)
        .collect()
}

/// The experiment before any shortening: DefaultExperiment, else 0 to 10 s with steps of
/// 0.01 s and RelTol 1e-4; the step is multiplied by 10 while there are more than
/// [`MAX_STEPS`] steps.
pub fn nominal_options(md: &ModelDescription) -> RefOptions {
    let de = md.default_experiment;
    let start_time = de.start_time.unwrap_or(0.0);
    let stop_time = de.stop_time.unwrap_or(start_time + DEFAULT_STOP);
    RefOptions {
        start_time,
        stop_time,
        step_size: coarse_step(de.step_size.unwrap_or(DEFAULT_STEP), stop_time - start_time),
        rel_tol: de.tolerance.unwrap_or(DEFAULT_REL_TOL),
    }
}

/// `step` (s) times the smallest power of 10 that leaves at most [`MAX_STEPS`] steps in
/// `span` (s).
fn coarse_step(step: f64, span: f64) -> f64 {
    let mut h = step;
    while span / h > MAX_STEPS * (1.0 + 1e-9) {
        h *= 10.0;
    }
    h
}

/// A round stop time strictly inside `(start, end)`: `start` plus the largest multiple
/// of the highest power of ten not above `end − start` that stays below `end`, or of a
/// smaller power when there is none (0.8369 s → 0.8 s, 3.7 s → 3 s, 2 s → 1 s).
pub fn stop_before(start: f64, end: f64) -> Option<f64> {
    let span = end - start;
    if !(span > 0.0 && span.is_finite()) {
        return None;
    }
    let mut delta = 10f64.powf(span.log10().floor());
    for _ in 0..20 {
        let mut multiple = (span / delta).ceil() - 1.0;
        while multiple >= 1.0 && start + multiple * delta >= end {
            multiple -= 1.0;
        }
        if multiple >= 1.0 {
            return Some(start + multiple * delta);
        }
        delta /= 10.0;
    }
    None
}

/// The `version` attribute of `<fmiModelDescription>`.
pub fn model_version(xml: &str) -> Result<Option<String>> {
    let mut reader = Reader::from_str(xml);
    loop {
        match reader
            .read_event()
            .context("invalid modelDescription.xml")?
        {
            Event::Start(e) | Event::Empty(e) => {
                ensure!(
                    e.local_name().as_ref() == b"fmiModelDescription",
                    "the root element is not <fmiModelDescription>"
                );
                let Some(attribute) = e.try_get_attribute("version")? else {
                    return Ok(None);
                };
                return Ok(Some(attribute.unescape_value()?.into_owned()));
            }
            Event::Eof => bail!("modelDescription.xml has no <fmiModelDescription>"),
            _ => {}
        }
    }
}

/// `out/fmus/2.0/cs/linux64/twr-fmi/<version>/<model>`.
pub fn model_dir(out: &Path, version: &str, model: &str) -> PathBuf {
    out.join("fmus")
        .join("2.0")
        .join("cs")
        .join(twr_import::PLATFORM)
        .join(TOOL_NAME)
        .join(version)
        .join(model)
}

/// A version or model name usable as one path component.
fn path_component(text: &str) -> String {
    let cleaned: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if cleaned.is_empty() || cleaned.chars().all(|c| c == '.') {
        "_".to_owned()
    } else {
        cleaned
    }
}

/// Simulates `fmu` over `options` with its input table.
fn run_reference(
    fmu: &OpenedFmu,
    options: &RefOptions,
) -> Result<(Trajectory, Option<InputTable>)> {
    let input = input_table(&fmu.model_description, options)?;
    let simulation = SimulationOptions {
        start_time: Some(options.start_time),
        stop_time: Some(options.stop_time),
        step_size: Some(options.step_size),
        tolerance: Some(options.rel_tol),
        input: input.clone(),
        ..SimulationOptions::default()
    };
    let trajectory = simulate(fmu, &simulation)?;
    ensure!(
        trajectory.warnings.is_empty(),
        "the reference run warned: {}",
        trajectory.warnings.join("; ")
    );
    Ok((trajectory, input))
}

/// Writes the cross-check files of one `.fmu` under `out` (see the module documentation).
pub fn export_fmu(fmu_path: &Path, out: &Path) -> Result<Exported> {
    let fmu_bytes = fs::metadata(fmu_path)
        .with_context(|| format!("cannot read {}", fmu_path.display()))?
        .len();
    ensure!(
        fmu_bytes <= MAX_FMU_BYTES,
        "{} has {fmu_bytes} bytes, more than the {MAX_FMU_BYTES} the rules allow",
        fmu_path.display()
    );
    let fmu = twr_import::open(fmu_path)?;
    let md = &fmu.model_description;
    let xml_path = fmu.root.join("modelDescription.xml");
    let xml = fs::read_to_string(&xml_path)
        .with_context(|| format!("cannot read {}", xml_path.display()))?;
    let version = model_version(&xml)?.unwrap_or_else(|| env!("CARGO_PKG_VERSION").to_owned());
    let model = md.model_name.clone();

    let mut options = nominal_options(md);
    let (mut trajectory, mut input) = run_reference(&fmu, &options)?;
    let mut shortened = None;
    if trajectory.ended != EndReason::StopTime {
        let end = match trajectory.ended {
            EndReason::Terminated { time } | EndReason::Discarded { time } => time,
            EndReason::StopTime => unreachable!(),
        };
        let Some(stop) = stop_before(options.start_time, end) else {
            bail!("{model}: {} at once; no reference", trajectory.ended);
        };
        shortened = Some(Shortened {
            nominal_stop: options.stop_time,
            ended: trajectory.ended,
        });
        options.stop_time = stop;
        options.step_size = coarse_step(
            md.default_experiment.step_size.unwrap_or(DEFAULT_STEP),
            stop - options.start_time,
        );
        (trajectory, input) = run_reference(&fmu, &options)?;
        ensure!(
            trajectory.ended == EndReason::StopTime,
            "{model}: the run to {stop} s still ends early: {}",
            trajectory.ended
        );
    }
    let last = trajectory.last_row().map_or(f64::NAN, |r| r[0]);
    ensure!(
        isclose(last, options.stop_time),
        "{model}: the reference ends at {last} s, not at the stop time {} s",
        options.stop_time
    );

    // The reference columns, in the trajectory's (model-description) order.
    let outputs = reference_outputs(md);
    let mut indices = vec![0];
    indices.extend(
        trajectory
            .names
            .iter()
            .enumerate()
            .filter(|(_, n)| outputs.contains(n))
            .map(|(i, _)| i),
    );
    let rows: Vec<Vec<f64>> = trajectory
        .rows()
        .map(|row| indices.iter().map(|&i| row[i]).collect())
        .collect();
    let reference = Trajectory::from_rows(
        indices
            .iter()
            .map(|&i| trajectory.names[i].clone())
            .collect(),
        &rows,
        trajectory.ended,
        Vec::new(),
    );

    let dir = model_dir(out, &path_component(&version), &path_component(&model));
    fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    fs::copy(fmu_path, dir.join(format!("{model}.fmu")))
        .with_context(|| format!("cannot copy {} into {}", fmu_path.display(), dir.display()))?;
    let ref_csv = dir.join(format!("{model}_ref.csv"));
    reference.write_csv_file(&ref_csv)?;
    check_csv_size(&ref_csv)?;
    write_file(&dir.join(format!("{model}_ref.opt")), &options.to_opt())?;
    let in_csv = dir.join(format!("{model}_in.csv"));
    let inputs = match &input {
        Some(table) => {
            write_file(&in_csv, &input_csv(table))?;
            check_csv_size(&in_csv)?;
            table.names.clone()
        }
        None => {
            // A stale file from an FMU version that had inputs would be read as this one's.
            if in_csv.exists() {
                fs::remove_file(&in_csv)
                    .with_context(|| format!("cannot remove {}", in_csv.display()))?;
            }
            Vec::new()
        }
    };
    let exported = Exported {
        model_name: model,
        version,
        dir,
        options,
        rows: reference.len(),
        columns: reference.names,
        inputs,
        shortened,
    };
    write_file(
        &exported.dir.join("ReadMe.md"),
        &readme(&exported, md, fmu_path),
    )?;
    Ok(exported)
}

/// Exports every `*.fmu` of `fmu_dir` (sorted by name); fails when there is none.
pub fn export_dir(fmu_dir: &Path, out: &Path) -> Result<Vec<Exported>> {
    let entries = fs::read_dir(fmu_dir).with_context(|| {
        format!(
            "cannot read the FMU directory {} (pack the FMUs first: twr pack)",
            fmu_dir.display()
        )
    })?;
    let mut fmus = Vec::new();
    for entry in entries {
        let path = entry?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "fmu") {
            fmus.push(path);
        }
    }
    fmus.sort();
    ensure!(
        !fmus.is_empty(),
        "no .fmu in {} (build and pack them: cargo build --release -p twr-tools -p twr-plant \
         -p twr-baseline -p twr-gain-scheduled -p twr-lfbc -p twr-pd && target/release/twr pack)",
        fmu_dir.display()
    );
    fmus.iter()
        .map(|fmu| {
            export_fmu(fmu, out).with_context(|| format!("cross-check of {}", fmu.display()))
        })
        .collect()
}

/// `twr crosscheck`: exports every FMU of `fmu_dir` under `out` and prints one line each.
pub fn command(fmu_dir: &Path, out: &Path) -> Result<()> {
    for e in export_dir(fmu_dir, out)? {
        let note = match e.shortened {
            Some(s) => format!(" (shortened from {} s: {})", s.nominal_stop, s.ended),
            None => String::new(),
        };
        println!(
            "{}: {} rows to {} s, step {} s{note}; wrote {}",
            e.model_name,
            e.rows,
            e.options.stop_time,
            e.options.step_size,
            e.dir.display()
        );
    }
    Ok(())
}

/// The CSV of an input table: quoted header, shortest round-trip numbers.
fn input_csv(table: &InputTable) -> String {
    let mut text = String::from("\"time\"");
    for name in &table.names {
        write!(text, ",\"{}\"", name.replace('"', "\"\"")).unwrap();
    }
    text.push('\n');
    for (k, &t) in table.time.iter().enumerate() {
        text.push_str(&format_number(t));
        for column in &table.columns {
            text.push(',');
            text.push_str(&format_number(column[k]));
        }
        text.push('\n');
    }
    text
}

fn check_csv_size(path: &Path) -> Result<()> {
    let bytes = fs::metadata(path)?.len();
    ensure!(
        bytes <= MAX_CSV_BYTES,
        "{} has {bytes} bytes, more than the {MAX_CSV_BYTES} the rules allow",
        path.display()
    );
    Ok(())
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    twr_common::output::write_text(path, text)
}

/// How an input signal is defined, for the ReadMe.
fn signal_formula(name: &str) -> &'static str {
    SIGNALS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map_or("0", |(_, formula, _)| formula)
}

/// `text` ending with a full stop (empty stays empty).
fn sentence(text: &str) -> String {
    let text = text.trim();
    if text.is_empty() || text.ends_with(['.', '!', '?']) {
        text.to_owned()
    } else {
        format!("{text}.")
    }
}

/// `ReadMe.md`: what the reference is and how it was produced.
fn readme(e: &Exported, md: &ModelDescription, fmu_path: &Path) -> String {
    let m = &e.model_name;
    let o = &e.options;
    let described = |name: &str| {
        let v = md.find(name);
        let unit = v.and_then(|v| md.unit_of(v)).unwrap_or("1");
        let description = v.and_then(|v| v.description.as_deref()).unwrap_or("");
        format!("- `{name}` [{unit}]: {description}\n")
    };
    let mut t = String::new();
    writeln!(t, "# {m}: FMI 2.0 Co-Simulation cross-check reference\n").unwrap();
    writeln!(
        t,
        "`{m}.fmu` (linux64, model version {}) is exported by {TOOL_NAME} ({}). {}\n",
        e.version,
        md.generation_tool.as_deref().unwrap_or("twr-fmi2"),
        sentence(md.description.as_deref().unwrap_or(""))
    )
    .unwrap();
    writeln!(t, "## Reference (`{m}_ref.csv`, `{m}_ref.opt`)\n").unwrap();
    writeln!(
        t,
        "{} rows from t = {:?} s to {:?} s, one per communication point (step {:?} s), of:\n",
        e.rows, o.start_time, o.stop_time, o.step_size
    )
    .unwrap();
    for name in e.columns.iter().skip(1) {
        t.push_str(&described(name));
    }
    writeln!(
        t,
        "\nThe FMU runs with its default start values, fmi2SetupExperiment(tolerance = RelTol = \
         {:?}, startTime, stopTime), fixed communication steps t_n = StartTime + n·StepSize \
         (computed, not accumulated); inputs are set at the start of each step and held over \
         it, outputs are read at its end (the semantics of `fmpy.simulate_fmu`). Booleans are \
         0/1.\n",
        o.rel_tol
    )
    .unwrap();
    if let Some(s) = e.shortened {
        writeln!(
            t,
            "The nominal experiment (stop at {:?} s) ends early with these inputs: {}. The \
             rules ask for a reference that reaches StopTime, so StopTime is cut to {:?} s.\n",
            s.nominal_stop, s.ended, o.stop_time
        )
        .unwrap();
    }
    if !e.inputs.is_empty() {
        writeln!(t, "## Inputs (`{m}_in.csv`)\n").unwrap();
        writeln!(
            t,
            "Every input, sampled at the communication points (linear interpolation between \
             rows), t in s:\n"
        )
        .unwrap();
        for name in &e.inputs {
            let v = md.find(name);
            let unit = v.and_then(|v| md.unit_of(v)).unwrap_or("1");
            writeln!(t, "- `{name}`(t) = {} {unit}", signal_formula(name)).unwrap();
        }
        t.push('\n');
    }
    writeln!(t, "## How it was produced\n").unwrap();
    writeln!(
        t,
        "By `twr crosscheck` of twr-tools {} (the twr-fmi workspace), from `{}`:\n",
        env!("CARGO_PKG_VERSION"),
        fmu_path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    )
    .unwrap();
    t.push_str(
        "```sh\ncargo build --release -p twr-tools -p twr-plant -p twr-baseline \
         -p twr-gain-scheduled -p twr-lfbc -p twr-pd\ntarget/release/twr pack\n\
         target/release/twr crosscheck --fmu-dir target/fmu --out target/crosscheck\n```\n\n",
    );
    // Names from the model description, as Python string literals (a quote in one must
    // not end the string of the snippet a user runs).
    let input_arg = if e.inputs.is_empty() {
        String::new()
    } else {
        format!(
            ", input=read_csv({})",
            twr_common::quote::python(&format!("{m}_in.csv"))
        )
    };
    let outputs: Vec<String> = e.columns[1..]
        .iter()
        .map(|n| twr_common::quote::python(n))
        .collect();
    let fmu_file = twr_common::quote::python(&format!("{m}.fmu"));
    writeln!(
        t,
        "fmpy 0.3.32 reproduces it (`tests/test_crosscheck.py` checks this with \
         `fmpy.util.validate_result`):\n\n```python\nfrom fmpy import simulate_fmu\n\
         from fmpy.util import read_csv\nresult = simulate_fmu({fmu_file}, start_time={:?}, \
         stop_time={:?}, output_interval={:?}, relative_tolerance={:?}{input_arg}, \
         output=[{}])\n```",
        o.start_time,
        o.stop_time,
        o.step_size,
        o.rel_tol,
        outputs.join(", ")
    )
    .unwrap();
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stop_before_rounds_down_strictly() {
        assert_eq!(stop_before(0.0, 0.836913289697579), Some(0.8));
        assert_eq!(stop_before(0.0, 3.7), Some(3.0));
        assert_eq!(stop_before(0.0, 2.0), Some(1.0));
        assert_eq!(stop_before(1.0, 1.05), Some(1.0 + 0.04));
        assert_eq!(stop_before(0.0, 0.05), Some(0.04));
        assert_eq!(stop_before(0.0, 0.0), None);
        assert_eq!(stop_before(0.0, f64::NAN), None);
    }

    #[test]
    fn steps_are_coarsened_by_decades() {
        assert_eq!(coarse_step(0.001, 10.0), 0.01);
        assert_eq!(coarse_step(0.001, 5.0), 0.01);
        assert_eq!(coarse_step(0.001, 1.0), 0.001);
        assert_eq!(coarse_step(0.001, 0.8), 0.001);
        assert_eq!(coarse_step(0.01, 10.0), 0.01);
    }

    #[test]
    fn the_grid_ends_at_the_stop_time() {
        let options = RefOptions {
            start_time: 0.0,
            stop_time: 0.8,
            step_size: 0.001,
            rel_tol: 1e-8,
        };
        let grid = time_grid(&options);
        assert_eq!(grid.len(), 801);
        assert_eq!(grid[1], 0.001);
        assert_eq!(grid[799], 799.0 * 0.001);
        assert_eq!(*grid.last().unwrap(), 0.8);
        assert_eq!(
            options.to_opt(),
            "StartTime, 0.0\nStopTime, 0.8\nStepSize, 0.001\nRelTol, 1e-8\n"
        );
    }

    #[test]
    fn version_is_read_from_the_root_element() {
        let xml = r#"<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" version="1.2&amp;3"><x/></fmiModelDescription>"#;
        assert_eq!(model_version(xml).unwrap().as_deref(), Some("1.2&3"));
        assert_eq!(
            model_version(r#"<fmiModelDescription fmiVersion="2.0"/>"#).unwrap(),
            None
        );
        assert!(model_version("<other/>").is_err());
        assert_eq!(path_component("1.2&3"), "1.2_3");
        assert_eq!(path_component(".."), "_");
    }
}
