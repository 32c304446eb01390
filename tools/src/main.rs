//! `twr`: the command line of twr-fmi.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::{Parser, Subcommand, ValueEnum};
use twr_tools::registry::{REGISTRY, pack_registered};
use twr_tools::{InputTable, SimulationOptions};

#[derive(Parser)]
#[command(
    name = "twr",
    version,
    about = "Two-wheeled robot FMUs: pack, simulate"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Profile {
    Release,
    Debug,
}

#[derive(Subcommand)]
enum Command {
    /// Pack every built FMU crate into <out>/<modelIdentifier>.fmu.
    Pack {
        /// Output directory [default: <target>/fmu].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Take the libraries from this profile only [default: release, then debug].
        #[arg(long, value_enum)]
        profile: Option<Profile>,
        /// Cargo's target directory [default: $CARGO_TARGET_DIR, else the one holding
        /// this executable, else ./target].
        #[arg(long)]
        target_dir: Option<PathBuf>,
    },
    /// Run one Co-Simulation FMU with fixed communication steps (fmpy's semantics).
    Simulate {
        /// The .fmu archive (or an unpacked FMU directory).
        fmu: PathBuf,
        /// Start time in s [default: DefaultExperiment, else 0].
        #[arg(long)]
        start: Option<f64>,
        /// Stop time in s [default: DefaultExperiment, else start + 1].
        #[arg(long)]
        stop: Option<f64>,
        /// Communication step in s [default: DefaultExperiment stepSize (at most 1000
        /// steps), else 500-1000 steps].
        #[arg(long)]
        step: Option<f64>,
        /// Relative tolerance [default: DefaultExperiment, else not passed].
        #[arg(long)]
        tolerance: Option<f64>,
        /// A start value, NAME=VALUE (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Input signals: CSV with a time column first, then one column per input.
        #[arg(long)]
        input: Option<PathBuf>,
        /// Result CSV [default: <fmu name>_out.csv].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Turn the FMU's debug logging on and print its messages to stderr.
        #[arg(long)]
        log: bool,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("twr: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Pack {
            out,
            profile,
            target_dir,
        } => {
            let target = target_dir.unwrap_or_else(default_target_dir);
            let names: &[&str] = match profile {
                Some(Profile::Release) => &["release"],
                Some(Profile::Debug) => &["debug"],
                None => &["release", "debug"],
            };
            // `deps/` holds the cdylib when it was built only as a dependency of twr-tools.
            let profiles: Vec<PathBuf> = names
                .iter()
                .flat_map(|n| [target.join(n), target.join(n).join("deps")])
                .collect();
            let out = out.unwrap_or_else(|| target.join("fmu"));
            let report = pack_registered(REGISTRY, &profiles, &out)?;
            for note in &report.skipped {
                println!("note: {note}");
            }
            for path in &report.packed {
                println!("packed {}", path.display());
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
        } => {
            let start_values = set
                .iter()
                .map(|s| {
                    s.split_once('=')
                        .map(|(n, v)| (n.trim().to_owned(), v.to_owned()))
                        .ok_or_else(|| anyhow!("--set {s}: expected NAME=VALUE"))
                })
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
            };
            let opened = twr_tools::open(&fmu)?;
            let trajectory = twr_tools::simulate(&opened, &options)
                .with_context(|| format!("simulating {}", fmu.display()))?;
            for warning in &trajectory.warnings {
                eprintln!("twr: warning: {warning}");
            }
            let out = out.unwrap_or_else(|| default_out(&fmu));
            trajectory.write_csv_file(&out)?;
            let last = trajectory.rows.last().map_or(f64::NAN, |r| r[0]);
            println!(
                "{}: {} steps to t = {last} s, {}; wrote {}",
                opened.model_description.model_name,
                trajectory.steps(),
                trajectory.ended,
                out.display()
            );
            Ok(())
        }
    }
}

/// `$CARGO_TARGET_DIR`, else the target directory holding this executable
/// (`<target>/<profile>/twr`), else `./target`.
fn default_target_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(dir);
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            let profile = exe.parent()?;
            let name = profile.file_name()?.to_str()?;
            matches!(name, "release" | "debug").then(|| profile.parent().map(Path::to_path_buf))?
        })
        .unwrap_or_else(|| PathBuf::from("target"))
}

/// `<fmu stem>_out.csv` in the current directory.
fn default_out(fmu: &Path) -> PathBuf {
    let stem = fmu
        .file_stem()
        .map_or_else(|| "result".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}_out.csv"))
}
