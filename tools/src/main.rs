//! `twr`: the command line of twr-fmi (its clap definitions are in `cli.rs`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::Parser;
use twr_cosim::InputTable;
use twr_cosim::SimulationOptions;
use twr_cosim::trajectory::CsvStream;
use twr_import::ArchiveLimits;
use twr_import::built::target_dir;
use twr_pack::platform_binary::ForeignBinary;
use twr_pack::registry::{
    REGISTRY, Standards, build_and_pack, build_fmus, pack_registered_with, release_first,
};

mod cli;
mod demo;

use cli::{Cli, Command, Fmi, Profile, RegionAction, RegionArgs};

/// Where `twr verify` writes its JUnit report, so that a hanging FMU is reported there too.
static HANG_JUNIT: std::sync::OnceLock<(PathBuf, String)> = std::sync::OnceLock::new();

/// Starts the watchdog of `--timeout`: a call that hangs is reported (also into the JUnit
/// report of `twr verify --junit`), the temporary files are removed, and twr exits 1.
fn watch_calls(seconds: f64) -> Result<()> {
    anyhow::ensure!(
        seconds.is_finite() && seconds >= 0.0,
        "--timeout {seconds}: not a number of seconds (0 waits for ever)"
    );
    if seconds == 0.0 {
        return Ok(());
    }
    let timeout = std::time::Duration::from_secs_f64(seconds.min(1e9));
    twr_import::watchdog::start(timeout, |overrun| {
        let message = format!(
            "{overrun}: the FMU hangs, so twr stops here (raise --timeout, or 0 to wait for ever)"
        );
        eprintln!("twr: error: {message}");
        if let Some((path, fmu)) = HANG_JUNIT.get() {
            match twr_verify::report::write_junit_error(path, fmu, &overrun.context, &message) {
                Ok(()) => eprintln!("twr: wrote {}", path.display()),
                Err(e) => eprintln!("twr: error: {e:#}"),
            }
        }
        twr_import::cleanup::remove_live();
        std::process::exit(1);
    })
    .context("starting the watchdog of --timeout")
}

/// What `twr cosim` runs.
enum CosimSystem {
    /// An SSP archive, with a parameter set chosen instead of the bound ones.
    Ssp {
        path: PathBuf,
        parameter_set: Option<String>,
    },
    /// A plant and a controller FMU wired by name, plus explicit connections.
    Pair {
        plant: PathBuf,
        controller: PathBuf,
        connect: Vec<String>,
    },
}

fn region_command(a: RegionArgs) -> Result<()> {
    if let Some(RegionAction::Merge { parts, out }) = a.action {
        return twr_studies::region::merge_command(&parts, &out);
    }
    let missing = |what: &str| anyhow!("twr region: {what} is required");
    let target = target_dir();
    twr_studies::region::command(&twr_studies::region::RegionOptions {
        scenario: a.scenario.ok_or_else(|| missing("SCENARIO"))?,
        run: a.run,
        x: a.x.ok_or_else(|| missing("--x"))?,
        y: a.y.ok_or_else(|| missing("--y"))?,
        criterion: twr_studies::region::CriterionOptions {
            kind: a.criterion.parse()?,
            horizon: a.horizon,
            tol_theta_deg: a.tol_theta_deg,
            tol_rate: a.tol_rate,
            tol_speed: a.tol_speed,
            hold: a.hold,
            certified_stop: !a.no_certified_stop,
            prove: a.prove,
        },
        shard: a.shard,
        step: a.step,
        fmu_dir: a.fmu_dir.unwrap_or_else(|| target.join("fmu")),
        out: a.out,
        target,
        threads: a
            .threads
            .map(|t| twr_common::limits::threads(t, "--threads"))
            .transpose()?,
        yes: a.yes,
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    twr_common::verbosity::set(match (cli.quiet, cli.verbose) {
        (true, _) => -1,
        (_, true) => 1,
        _ => 0,
    });
    if let Err(e) = twr_import::cleanup::remove_on_signals() {
        eprintln!("twr: warning: {e}");
    }
    twr_import::set_limits(ArchiveLimits {
        max_entries: cli.max_entries,
        max_entry_bytes: cli.max_entry_bytes,
        max_total_bytes: cli.max_total_bytes,
        max_ratio: cli.max_ratio,
    });
    if let Err(e) = watch_calls(cli.timeout) {
        eprintln!("twr: error: {e:#}");
        return ExitCode::FAILURE;
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<LawsFailed>() => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("twr: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// `twr verify` found a law that fails (already reported: exit 1, no error line).
#[derive(Debug)]
struct LawsFailed;

impl std::fmt::Display for LawsFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a law failed")
    }
}

impl std::error::Error for LawsFailed {}

/// `twr pack --add-binary`: each library into the packed FMU it is named after (before
/// the SSP archives, which embed the FMUs, are written).
fn add_foreign_binaries(packed: &[PathBuf], binaries: &[ForeignBinary]) -> Result<()> {
    let id_of = |fmu: &PathBuf| {
        fmu.file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned()
    };
    for b in binaries {
        let id = b.model_identifier()?;
        anyhow::ensure!(
            packed.iter().any(|p| id_of(p) == id),
            "--add-binary {}: no packed FMU has the model identifier `{id}`",
            b.file.display()
        );
    }
    for fmu in packed {
        let mine: Vec<&ForeignBinary> = binaries
            .iter()
            .filter(|b| b.model_identifier().is_ok_and(|m| m == id_of(fmu)))
            .collect();
        if !mine.is_empty() {
            twr_pack::platform_binary::add_to_archive(fmu, &mine)?;
            for b in mine {
                println!("added {} to {}", b.file.display(), fmu.display());
            }
        }
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::List { tsv } => {
            print!("{}", twr_pack::registry::list(tsv));
            Ok(())
        }
        Command::Pack {
            build,
            out,
            profile,
            target_dir: target,
            add_binary,
            fmi,
            library,
        } => {
            let standards = if fmi.is_empty() {
                Standards::BOTH
            } else {
                Standards {
                    fmi2: fmi.contains(&Fmi::V2),
                    fmi3: fmi.contains(&Fmi::V3),
                }
            };
            if !standards.fmi2 && !add_binary.is_empty() {
                anyhow::bail!("--add-binary adds to the FMI 2.0 archives: pack them too (--fmi 2)");
            }
            let target = target.unwrap_or_else(target_dir);
            if !library.is_empty() {
                let out = out.unwrap_or_else(|| target.join("fmu").join("examples"));
                for lib in &library {
                    let report = twr_pack::registry::pack_library(lib, &out, standards)?;
                    for path in report.packed.iter().chain(&report.packed_fmi3) {
                        println!("packed {}", path.display());
                    }
                }
                return Ok(());
            }
            let names: &[&str] = match profile {
                Some(Profile::Release) => &["release"],
                Some(Profile::Debug) => &["debug"],
                None if build => &["release"],
                None => &["release", "debug"],
            };
            let dirs = if build {
                build_fmus(&target, names[0])?
            } else {
                names
                    .iter()
                    .flat_map(|p| release_first(&target, p))
                    .collect()
            };
            let out = out.unwrap_or_else(|| target.join("fmu"));
            let report = pack_registered_with(REGISTRY, &dirs, &out, true, standards)?;
            for note in &report.skipped {
                println!("note: {note}");
            }
            for path in report.packed.iter().chain(&report.packed_fmi3) {
                println!("packed {}", path.display());
            }
            add_foreign_binaries(&report.packed, &add_binary)?;
            for path in twr_pack::registry::pack_closed_loops(&report.packed, &out)? {
                println!("packed {}", path.display());
            }
            Ok(())
        }
        Command::Cosim {
            ssp,
            plant,
            controller,
            parameter_set,
            set,
            connect,
            v_ref,
            scheme,
            stop,
            step,
            out,
            yes,
        } => {
            let system = match (ssp, plant, controller) {
                (Some(ssp), _, _) => CosimSystem::Ssp {
                    path: ssp,
                    parameter_set,
                },
                (None, Some(plant), Some(controller)) => CosimSystem::Pair {
                    plant,
                    controller,
                    connect,
                },
                _ => anyhow::bail!("give SYSTEM.ssp, or --plant and --controller"),
            };
            cosim_command(&system, &set, (v_ref, scheme.into(), stop, step), &out, yes)
        }
        Command::Run {
            scenarios,
            fmu_dir,
            out,
            yes,
        } => {
            let target = target_dir();
            let out = out.unwrap_or_else(|| target.join("runs"));
            let summary = twr_studies::report::run_files(
                &scenarios,
                &fmu_dir.unwrap_or_else(|| target.join("fmu")),
                &out,
                yes,
            )?;
            println!("{}", summary.text);
            println!("wrote CSV, figures and summary.md to {}", out.display());
            anyhow::ensure!(
                summary.failures == 0,
                "{} run(s) or file(s) failed (see the summary)",
                summary.failures
            );
            Ok(())
        }
        Command::Demo { out, fmu_dir } => {
            let target = target_dir();
            let out = out.unwrap_or_else(|| target.join("demo"));
            let summary = demo::run(&target, fmu_dir.as_deref(), &out)?;
            println!("{summary}");
            println!(
                "wrote CSV, figures (PNG, SVG) and summary.md to {}",
                out.display()
            );
            Ok(())
        }
        Command::Region(args) => region_command(args),
        Command::Crossing { v_ref, coarse } => {
            anyhow::ensure!(
                !v_ref.is_empty() && v_ref.iter().all(|v| v.is_finite() && v.abs() <= 3.0),
                "twr crossing: --v-ref takes speeds in [-3, 3] m/s"
            );
            let grid = if coarse {
                twr_studies::crossing::StartGrid::COARSE
            } else {
                twr_studies::crossing::StartGrid::DEFAULT
            };
            let rows = twr_studies::crossing::rows(&v_ref, grid).map_err(|e| anyhow!(e))?;
            print!("{}", twr_studies::crossing::table(&rows, grid));
            Ok(())
        }
        Command::Prove {
            substeps,
            boxes,
            finest,
        } => {
            anyhow::ensure!(
                (1..=4096).contains(&substeps) && boxes >= 1 && (1..=1 << 20).contains(&finest),
                "twr prove: --substeps 1..4096, --boxes >= 1, --finest 1..1048576"
            );
            let budget = twr_studies::prove::ProofBudget {
                substeps,
                boxes,
                smallest: 1.0 / f64::from(finest),
                ..twr_studies::prove::ProofBudget::DEFAULT
            };
            let rows = twr_studies::prove::rows(budget);
            print!("{}", twr_studies::prove::table(&rows, budget));
            Ok(())
        }
        Command::Verify {
            fmu,
            laws,
            cases,
            seed,
            junit,
            only,
            shrink_budget,
        } => {
            use twr_verify::{self as verify, VerifyOptions, report};
            if let Some(path) = &junit {
                let _ = HANG_JUNIT.set((path.clone(), fmu.display().to_string()));
            }
            let cases = cases
                .map(|n| twr_common::limits::count(n, twr_common::limits::MAX_CASES, "--cases"))
                .transpose()?;
            let options = VerifyOptions {
                fmu,
                laws,
                cases,
                seed,
                only,
                shrink_budget,
            };
            let mut heading_printed = false;
            let report = verify::verify(&options, |setup, cases, result| {
                if !heading_printed {
                    println!("{}", report::heading(setup, &options, cases));
                    heading_printed = true;
                }
                println!("{}", report::law_text(setup, &options, cases, result));
            })?;
            println!("{}", report::summary(&report));
            if let Some(path) = junit {
                report::write_junit(&report, &path)?;
            }
            if !report.passed() {
                return Err(LawsFailed.into());
            }
            Ok(())
        }
        Command::Bench {
            repeats,
            duration,
            grid,
            sweep_repeats,
            python,
            no_fmpy,
            fmu_dir,
            plant_laws,
            verify_cases,
            study,
            study_prove,
            out,
        } => {
            let target = target_dir();
            let fmu_dir = fmu_dir_or_packed(fmu_dir, &target)?;
            let python = if no_fmpy {
                None
            } else {
                let found = python.or_else(|| twr_studies::bench::find_python(&target));
                if found.is_none() {
                    eprintln!(
                        "note: no Python with fmpy found (tools/test makes target/venv): c is skipped"
                    );
                }
                found
            };
            let md = twr_studies::bench::run(&twr_studies::bench::BenchOptions {
                fmu_dir,
                repeats,
                duration,
                grid,
                sweep_repeats,
                python,
                plant_laws: Some(plant_laws).filter(|p| p.is_file()),
                verify_cases,
                study,
                study_prove,
            })?;
            println!("\n{md}");
            if let Some(out) = out {
                twr_common::output::write_text(&out, &md)?;
            }
            Ok(())
        }
        Command::Fit {
            seeds,
            threads,
            fmu_dir,
            out,
        } => {
            let target = target_dir();
            let fmu_dir = fmu_dir_or_packed(fmu_dir, &target)?;
            anyhow::ensure!(seeds >= 1, "--seeds {seeds}: at least one");
            let threads = threads
                .map(|t| twr_common::limits::threads(t, "--threads"))
                .transpose()?;
            let mut fmus = twr_studies::report::FmuCache::new(&fmu_dir);
            let md = twr_studies::chapter7::fit_report(
                &mut fmus,
                &twr_studies::chapter7::FitOptions {
                    seeds,
                    threads,
                    ..Default::default()
                },
            )?;
            println!("{md}");
            if let Some(out) = out {
                twr_common::output::write_text(&out, &md)?;
            }
            Ok(())
        }
        Command::Reproduce {
            out,
            grid,
            horizon,
            hold,
            criterion,
            tol_speed,
            seeds,
            threads,
            fmu_dir,
        } => {
            let target = target_dir();
            let fmu_dir = fmu_dir_or_packed(fmu_dir, &target)?;
            let out = out.unwrap_or_else(|| target.join("reproduce"));
            anyhow::ensure!(grid >= 2, "--grid {grid}: at least 2 points per axis");
            let threads = threads
                .map(|t| twr_common::limits::threads(t, "--threads"))
                .transpose()?;
            twr_studies::reproduce::run(&twr_studies::reproduce::ReproduceOptions {
                out: out.clone(),
                fmu_dir,
                grid,
                criterion: twr_studies::region::Criterion {
                    horizon,
                    hold,
                    tol_speed,
                    ..twr_studies::region::Criterion::default()
                },
                headline: criterion.map(|c| c.parse()).transpose()?,
                threads,
                seeds,
            })?;
            println!("wrote {}", out.join("REPORT.md").display());
            Ok(())
        }
        Command::Crosscheck { fmu_dir, out } => {
            let target = target_dir();
            twr_pack::crosscheck::command(
                &fmu_dir.unwrap_or_else(|| target.join("fmu")),
                &out.unwrap_or_else(|| target.join("crosscheck")),
            )
        }
        Command::Linearize {
            fmu,
            set,
            at,
            finite_differences,
            json,
            csv,
        } => {
            let start_values = set
                .iter()
                .map(|s| twr_cosim::simulate::start_value_arg(s))
                .collect::<Result<Vec<_>>>()?;
            let options = twr_cosim::linearize::LinearizeOptions {
                start_values,
                at: at.parse()?,
                finite_differences,
            };
            let opened = twr_import::open(&fmu)?;
            let lin = twr_cosim::linearize::linearize(&opened, &options)
                .with_context(|| format!("linearizing {}", fmu.display()))?;
            print!("{}", lin.to_text());
            for w in &lin.warnings {
                twr_common::warning!("{w}");
            }
            if let Some(path) = json {
                std::fs::write(&path, lin.to_json())
                    .with_context(|| format!("writing {}", path.display()))?;
                println!("wrote {}", path.display());
            }
            if let Some(dir) = csv {
                for path in lin.write_csv(&dir)? {
                    println!("wrote {}", path.display());
                }
            }
            Ok(())
        }
        Command::Simulate {
            fmu,
            start,
            stop,
            step,
            tolerance,
            set,
            input,
            out,
            log,
            yes,
        } => {
            let start_values = set
                .iter()
                .map(|s| twr_cosim::simulate::start_value_arg(s))
                .collect::<Result<Vec<_>>>()?;
            let input = input
                .map(|path| InputTable::from_csv_file(&path))
                .transpose()?;
            let options = SimulationOptions {
                start_time: start,
                stop_time: stop,
                step_size: step,
                tolerance,
                start_values,
                input,
                logging_on: log,
                echo_log: log,
                yes,
            };
            let opened = twr_import::open(&fmu)?;
            let out = out.unwrap_or_else(|| default_out(&fmu));
            let mut csv = CsvStream::create(&out)?;
            let end = twr_cosim::simulate::simulate_to(&opened, &options, &mut csv)
                .with_context(|| format!("simulating {}", fmu.display()))?;
            let last = csv.last_time();
            let rows = csv.finish()?;
            for warning in &end.warnings {
                eprintln!("twr: warning: {warning}");
            }
            println!(
                "{}: {} steps to t = {last} s, {}; wrote {}",
                opened.model_description.model_name,
                rows.saturating_sub(1),
                end.ended,
                out.display()
            );
            Ok(())
        }
    }
}

/// `twr cosim`: the plant and the controller (or the SSP's components) through the
/// master, every output recorded.
fn cosim_command(
    system: &CosimSystem,
    set: &[String],
    (v_ref, scheme, stop, step): (Option<f64>, twr_cosim::master::Scheme, Option<f64>, f64),
    out: &Path,
    yes: bool,
) -> Result<()> {
    use twr_cosim::cosim::{ComponentSpec, CosimSpec, cosimulate_to};
    use twr_cosim::ssp::OpenedSsp;
    use twr_import::OpenedFmu;
    let pair: Vec<OpenedFmu>;
    let ssp: OpenedSsp;
    let mut spec = match system {
        CosimSystem::Pair {
            plant,
            controller,
            connect,
        } => {
            pair = vec![twr_import::open(plant)?, twr_import::open(controller)?];
            let connections = connect
                .iter()
                .map(|c| {
                    c.split_once('=')
                        .map(|(a, b)| (a.to_owned(), b.to_owned()))
                        .ok_or_else(|| anyhow!("--connect {c}: expected FROM=TO"))
                })
                .collect::<Result<Vec<_>>>()?;
            let names = ["plant".to_owned(), "controller".to_owned()];
            let fmus: Vec<&OpenedFmu> = pair.iter().collect();
            CosimSpec {
                components: ComponentSpec::recording_all(&names, &fmus, vec![Vec::new(); 2]),
                connections,
                signals: Vec::new(),
                start_time: 0.0,
                stop_time: 10.0,
                step,
                yes,
                scheme,
                wire_by_name: true,
            }
        }
        CosimSystem::Ssp {
            path,
            parameter_set,
        } => {
            ssp = OpenedSsp::open(path)?;
            ssp.cosim_spec(parameter_set.as_deref(), step)?
        }
    };
    let names: Vec<String> = spec.components.iter().map(|c| c.name.clone()).collect();
    for s in set {
        let (path, value) = s
            .split_once('=')
            .ok_or_else(|| anyhow!("--set {s}: expected COMPONENT.NAME=VALUE"))?;
        let (component, name) = path
            .split_once('.')
            .ok_or_else(|| anyhow!("--set {s}: expected COMPONENT.NAME=VALUE"))?;
        let i = names.iter().position(|n| n == component).ok_or_else(|| {
            anyhow!(
                "--set {s}: unknown component {component} ({})",
                names.join(" or ")
            )
        })?;
        spec.components[i]
            .start_values
            .push(twr_cosim::simulate::start_value_arg(&format!(
                "{name}={value}"
            ))?);
    }
    // A speed reference signal: given, or 0 for a pair (an SSP's set holds its own).
    let by_name = spec.wire_by_name;
    let connected = spec
        .connections
        .iter()
        .any(|(_, to)| to == "controller.v_ref");
    let v_ref = v_ref.or((by_name && !connected).then_some(0.0));
    let fmus: Vec<&OpenedFmu> = spec.components.iter().map(|c| c.fmu).collect();
    spec.signals = twr_cosim::cosim::speed_reference(&names, &fmus, v_ref);
    // --stop wins over the system's stop time (or its 10 s default).
    if let Some(stop) = stop {
        spec.stop_time = stop;
    }
    (spec.step, spec.yes, spec.scheme) = (step, yes, scheme);
    let mut csv = CsvStream::create(out)?;
    let ended = cosimulate_to(&spec, &mut csv)?;
    let rows = csv.finish()?;
    println!(
        "{} steps ({}), {ended}; wrote {}",
        rows.saturating_sub(1),
        scheme.name(),
        out.display()
    );
    Ok(())
}

/// `<fmu stem>_out.csv` in the current directory.
fn default_out(fmu: &Path) -> PathBuf {
    let stem = fmu
        .file_stem()
        .map_or_else(|| "result".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}_out.csv"))
}

/// `--fmu-dir` if given, else the FMUs built and packed in release into `target`.
fn fmu_dir_or_packed(fmu_dir: Option<PathBuf>, target: &Path) -> Result<PathBuf> {
    match fmu_dir {
        Some(dir) => Ok(dir),
        None => build_and_pack(target, "release"),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::Cli;

    /// Every subcommand's help ends with an example, and each example is a valid command
    /// line (a `\` continues it on the next line).
    #[test]
    fn every_subcommand_has_an_example_that_parses() {
        let cli = Cli::command();
        for sub in cli.get_subcommands().filter(|s| s.get_name() != "help") {
            let help = sub
                .get_after_help()
                .map(|h| h.to_string())
                .unwrap_or_default();
            let examples: Vec<String> = help
                .replace("\\\n", " ")
                .lines()
                .map(str::trim)
                .filter(|l| l.starts_with("twr "))
                .map(str::to_owned)
                .collect();
            assert!(
                !examples.is_empty(),
                "twr {} has no example",
                sub.get_name()
            );
            for example in examples {
                let words = example.split_whitespace().take_while(|w| *w != "|");
                if let Err(e) = Cli::command().try_get_matches_from(words) {
                    panic!("`{example}` does not parse: {e}");
                }
            }
        }
    }
}
