//! `twr`: the command line of twr-fmi.
// The doc comments of the command-line types are clap's help text ([s] is a unit there,
// [experiment] a TOML table, <out> a placeholder), not rustdoc.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::{Parser, Subcommand, ValueEnum};
use twr_cosim::InputTable;
use twr_cosim::SimulationOptions;
use twr_cosim::trajectory::CsvStream;
use twr_import::ArchiveLimits;
use twr_import::built::target_dir;
use twr_pack::platform_binary::ForeignBinary;
use twr_pack::registry::{
    REGISTRY, Standards, build_and_pack, build_fmus, pack_registered_with, release_first,
};

mod demo;

#[derive(Parser)]
#[command(
    name = "twr",
    version,
    about = "Two-wheeled robot FMUs (FMI 2.0 and 3.0): pack, simulate, linearize, co-simulate, stability regions, the thesis' reproduction, benchmarks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Say less: no progress bars or step-by-step lines (results, warnings and errors only).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Say more: the FMUs opened and the co-simulation's connections.
    #[arg(short, long, global = true)]
    verbose: bool,
    /// Unpacking an FMU: entries in the archive at most.
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_entries)]
    max_entries: usize,
    /// Unpacking an FMU: uncompressed bytes of one entry at most.
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_entry_bytes)]
    max_entry_bytes: u64,
    /// Unpacking an FMU: uncompressed bytes in all at most.
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_total_bytes)]
    max_total_bytes: u64,
    /// Unpacking an FMU: how many times an entry may expand (beyond its first MiB).
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_ratio)]
    max_ratio: f64,
    /// A call into an FMU (one doStep, one getReal, ...) that has not returned after this
    /// many seconds stops twr with an error naming the call and what it was part of; 0:
    /// wait for ever.
    #[arg(long, global = true, value_name = "SECONDS", default_value_t = 60.0)]
    timeout: f64,
}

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

/// `--scheme`.
#[derive(Clone, Copy, ValueEnum)]
enum SchemeArg {
    GaussSeidel,
    Jacobi,
    Libcosim,
    Fmucontainer,
}

impl From<SchemeArg> for twr_cosim::master::Scheme {
    fn from(s: SchemeArg) -> Self {
        match s {
            SchemeArg::GaussSeidel => twr_cosim::master::Scheme::GaussSeidel,
            SchemeArg::Jacobi => twr_cosim::master::Scheme::Jacobi,
            SchemeArg::Libcosim => twr_cosim::master::Scheme::Libcosim,
            SchemeArg::Fmucontainer => twr_cosim::master::Scheme::FmuContainer,
        }
    }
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

/// An FMI standard to pack for.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Fmi {
    /// FMI 2.0: <out>/<id>.fmu.
    #[value(name = "2")]
    V2,
    /// FMI 3.0: <out>/fmi3/<id>.fmu.
    #[value(name = "3")]
    V3,
}

#[derive(Clone, Copy, ValueEnum)]
enum Profile {
    Release,
    Debug,
}

#[derive(Subcommand)]
enum Command {
    /// List the FMUs of this toolkit (id, crate, kind, description).
    #[command(after_help = "Example:\n  twr list --tsv | cut -f1")]
    List {
        /// Tab-separated `id crate lib kind description`, no header (for scripts).
        #[arg(long)]
        tsv: bool,
    },
    /// Pack the FMUs into .fmu archives, and the closed loops into .ssp archives.
    ///
    /// Every built FMU crate goes into <out>/<modelIdentifier>.fmu (FMI 2.0:
    /// modelDescription, binaries/linux64, documentation, licences) and into
    /// <out>/fmi3/<modelIdentifier>.fmu (FMI 3.0: binaries/x86_64-linux, the same
    /// binary); one SSP per plant + controller pair (FMI 2.0) goes beside them. Release
    /// builds are portable (glibc 2.17 via cargo-zigbuild when installed) and stripped,
    /// with the debug information in <out>/<id>.so.debug.
    #[command(
        after_help = "Examples:\n  twr pack --build\n  twr pack --fmi 3 -o build/fmi3-only\n  twr pack --library target/release/libtwr_example_van_der_pol.so\n  twr pack --add-binary win64=build/TwrPlant.dll \\\n      --add-binary darwin64=build/TwrPlant.dylib"
    )]
    Pack {
        /// Build them first (cargo build of every registered FMU, in the chosen profile;
        /// from a source tree).
        #[arg(long)]
        build: bool,
        /// Output directory [default: <target>/fmu].
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
        /// Take the libraries from this profile only [default: release, then debug].
        #[arg(long, value_enum)]
        profile: Option<Profile>,
        /// Cargo's target directory [default: $CARGO_TARGET_DIR, else the one holding
        /// this executable, else ./target].
        #[arg(long)]
        target_dir: Option<PathBuf>,
        /// Add a library built elsewhere to its FMU, PLATFORM=FILE (repeatable): PLATFORM
        /// one of FMI 2.0's folders (win32, win64, linux32, darwin32, darwin64), FILE named
        /// <modelIdentifier>.dll|.so|.dylib, exporting every fmi2 function the FMU needs.
        #[arg(long = "add-binary", value_name = "PLATFORM=FILE", value_parser = parse_foreign_binary)]
        add_binary: Vec<ForeignBinary>,
        /// The standards to pack for (repeatable) [default: both]. --add-binary and the
        /// SSP archives need FMI 2.0.
        #[arg(long, value_enum)]
        fmi: Vec<Fmi>,
        /// Pack the FMU of this library instead of the registered ones (repeatable): a
        /// model of one's own exported with twr-fmi2 (and twr-fmi3), such as the
        /// example fmu/examples/van-der-pol; FMI 3.0 goes into <out>/fmi3.
        #[arg(long, value_name = "FILE", conflicts_with_all = ["build", "add_binary"])]
        library: Vec<PathBuf>,
    },
    /// Write the FMI cross-check files (rules v4.1) of every .fmu in a directory.
    #[command(after_help = "Example:\n  twr crosscheck -o target/crosscheck")]
    Crosscheck {
        /// Directory of the .fmu archives [default: <target>/fmu].
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
        /// Output root: <out>/fmus/2.0/cs/linux64/twr-fmi/<version>/<Model>/ [default:
        /// <target>/crosscheck].
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
    },
    /// Co-simulate a plant with a controller, or a closed loop packed as SSP.
    ///
    /// Inputs are wired to outputs of the same name (plus --connect), across FMI 2.0 and
    /// 3.0 FMUs alike; fixed communication step. Per step (Gauss-Seidel): controller inputs from the plant, the controller's T
    /// to the plant, record, then step the plant and the controller; --scheme jacobi steps
    /// both first and exchanges after (fmpy's SSP master); --scheme libcosim and
    /// fmucontainer are those masters' orders. An .ssp (`twr pack` writes one
    /// per controller) brings its FMUs, connections and parameter sets.
    #[command(
        after_help = "Examples:\n  twr cosim --plant target/fmu/TwrPlant.fmu --controller target/fmu/TwrLfbc.fmu \\\n      --set plant.theta0_deg=10 --stop 5 -o target/lfbc.csv\n  twr cosim --plant target/fmu/fmi3/TwrPlant.fmu --controller target/fmu/TwrLfbc.fmu --stop 5\n  twr cosim target/fmu/TwrPlant-TwrLfbc.ssp --parameter-set bump-lfbc -o target/bump.csv"
    )]
    Cosim {
        /// A closed loop as an SSP 1.0 archive, instead of --plant and --controller.
        #[arg(value_name = "SYSTEM.ssp", conflicts_with_all = ["plant", "controller", "connect"], required_unless_present_all = ["plant", "controller"])]
        ssp: Option<PathBuf>,
        /// The plant .fmu.
        #[arg(long, requires = "controller")]
        plant: Option<PathBuf>,
        /// The controller .fmu.
        #[arg(long, requires = "plant")]
        controller: Option<PathBuf>,
        /// With an SSP: the parameter set NAME of the archive (resources/NAME.ssv) or a
        /// .ssv file, instead of the sets its system binds.
        #[arg(long, value_name = "NAME|FILE.ssv", requires = "ssp")]
        parameter_set: Option<String>,
        /// A start value, COMPONENT.NAME=VALUE (COMPONENT: plant or controller, or an
        /// element of the SSP; repeatable; NAME_deg=VALUE in degrees for an angle NAME);
        /// applied after the parameter set.
        #[arg(long = "set", value_name = "COMPONENT.NAME=VALUE")]
        set: Vec<String>,
        /// Explicit connection FROM=TO, e.g. plant.theta=controller.theta (repeatable).
        #[arg(long = "connect", value_name = "FROM=TO")]
        connect: Vec<String>,
        /// Constant speed reference for controller.v_ref [m/s] [default: 0; with an SSP:
        /// the parameter set's start value].
        #[arg(long)]
        v_ref: Option<f64>,
        /// How outputs reach inputs at a communication point: gauss-seidel (the
        /// controller's torque from this step's measurement) or jacobi (every output of
        /// the last step at once; inputs at their start values before the first step, as
        /// fmpy's SSP master), libcosim (libcosim's order: one gauss-seidel exchange
        /// before the first step, jacobi after, on its grid of whole nanoseconds) or
        /// fmucontainer (the same order on the grid t0 + k h, as a container FMU of
        /// fmu-manipulation-toolbox).
        #[arg(long, value_enum, default_value_t = SchemeArg::GaussSeidel)]
        scheme: SchemeArg,
        /// Stop time [s] [default: 10 s after the start; with an SSP: its
        /// DefaultExperiment's stopTime, and the run starts at its startTime].
        #[arg(long)]
        stop: Option<f64>,
        /// Communication step [s].
        #[arg(long, default_value_t = 1e-3)]
        step: f64,
        /// Result CSV (time, then plant.* and controller.* outputs).
        #[arg(short = 'o', long, default_value = "cosim.csv")]
        out: PathBuf,
        /// Run even if it is very long (more than 10^7 steps).
        #[arg(long)]
        yes: bool,
    },
    /// Run scenario files: co-simulations, metrics, CSV, figures and a summary table.
    ///
    /// A scenario file (TOML, see tools/scenarios/README.md) names the controller, the
    /// terrain, start values and the runs to compare.
    #[command(after_help = "Example:\n  twr run tools/scenarios/ch4-baseline.toml -o target/runs")]
    Run {
        /// Scenario files.
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        /// Directory of the packed FMUs [default: <target>/fmu].
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
        /// Output directory [default: <target>/runs].
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
        /// Run even runs that are very long (more than 10^7 steps).
        #[arg(long)]
        yes: bool,
    },
    /// The demo: every controller on flat ground, on a slope and over the bump.
    ///
    /// Builds and packs the FMUs if needed, prints the summary table, writes CSV and
    /// figures.
    #[command(after_help = "Example:\n  twr demo -o target/demo")]
    Demo {
        /// Output directory [default: <target>/demo].
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
        /// Use the FMUs in this directory instead of building and packing them.
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
    },
    /// Run one Co-Simulation FMU (FMI 2.0 or 3.0) with fixed communication steps (fmpy's semantics).
    #[command(
        after_help = "Example:\n  twr simulate target/fmu/TwrPlant.fmu --set theta0_deg=5 --stop 1 -o target/plant.csv"
    )]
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
        /// A start value, NAME=VALUE (repeatable; NAME_deg=VALUE in degrees for an angle NAME).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Input signals: CSV with a time column first, then one column per input.
        #[arg(long)]
        input: Option<PathBuf>,
        /// Result CSV [default: <fmu name>_out.csv].
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
        /// Turn the FMU's debug logging on and print its messages to stderr.
        #[arg(long)]
        log: bool,
        /// Run even if it is very long (more than 10^7 steps).
        #[arg(long)]
        yes: bool,
    },
    /// Linearize any FMI 2.0 FMU at an operating point (A, B, C, D).
    ///
    /// x' = A x + B u, y = C x + D u: Model Exchange states, Real inputs, continuous Real
    /// outputs; from fmi2GetDirectionalDerivative where provided, else central
    /// differences. A Co-Simulation-only FMU gives D only.
    #[command(after_help = "Example:\n  twr linearize target/fmu/TwrPlant.fmu --set theta0=0")]
    Linearize {
        /// The .fmu archive (or an unpacked FMU directory).
        fmu: PathBuf,
        /// A start value, NAME=VALUE: parameters, start values, inputs (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// The operating point: `start` (after initialization), `equilibrium` (Newton
        /// from the start: derivatives zero, least change of states and inputs), or
        /// states `NAME=VALUE[,NAME=VALUE…]` replacing the start's.
        #[arg(long, default_value = "start")]
        at: String,
        /// Central differences even where directional derivatives are provided.
        #[arg(long)]
        finite_differences: bool,
        /// Write the linearization as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write A.csv, B.csv, C.csv, D.csv into this directory.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Region of attraction: sweep two start values of a scenario run, map the outcomes.
    ///
    /// The axes are theta0, theta_dot0, x_dot0, x0, v_ref or slope (`_deg` for degrees);
    /// each point is a closed-loop run classified converged / fell / slipped / lifted /
    /// stalled / ... `twr region merge PARTS -o CSV` joins the CSVs of `--shard` runs.
    #[command(
        after_help = "Examples:\n  twr region tools/scenarios/ch4-baseline.toml --x theta0_deg:-60:60:41 \\\n      --y theta_dot0:-3:3:41 -o target/region\n  twr region tools/scenarios/ch4-baseline.toml --x theta0_deg:-60:60:41 \\\n      --y theta_dot0:-3:3:41 --shard 0/2 -o target/part0"
    )]
    Region(RegionArgs),
    /// Certified sets of the plane loops: the sampled estimate beside the level proven by
    /// interval arithmetic, and what each cost.
    ///
    /// For the baseline, the gain schedule at its design slopes inside the slope limit
    /// and the LFBC (Table 2-1 robot, v_ref 0, h 1 ms), without a torque limit and with
    /// Table 2-1's motors. What is proven: every start in {V <= c} stays there within the
    /// torque, lift-off, slip and ground limits over every whole step, and converges to
    /// the flow's equilibrium (the step map contracts the set).
    #[command(after_help = "Examples:\n  twr prove\n  twr prove --boxes 200000 --substeps 64")]
    Prove {
        /// Picard substeps per 1 ms step (the enclosure's width falls as 1/N).
        #[arg(long, default_value_t = twr_studies::prove::ProofBudget::DEFAULT.substeps)]
        substeps: usize,
        /// Boxes per level tried before it is given up.
        #[arg(long, default_value_t = twr_studies::prove::ProofBudget::DEFAULT.boxes)]
        boxes: usize,
        /// Smallest box side as 1/N of the set's radius.
        #[arg(long, default_value_t = 64)]
        finest: u32,
    },
    /// Certified bump crossings: from which starts the gain-scheduled LQR and the LFBC
    /// cross the thesis' bump within the limits and end in their flat-ground basin.
    ///
    /// The chapter-4 body; starts (theta0, x_dot0) on the flat 1 m before the bump's foot,
    /// theta_dot0 0; each start simulated with the library laws (1 ms hold, the plant's
    /// contact angle read by the law) and certified cell by cell with Lipschitz margins
    /// from the grid: an estimate by sampling, not a proof (docs/certified-sets.md).
    #[command(after_help = "Examples:\n  twr crossing\n  twr crossing --v-ref 0.5 --coarse")]
    Crossing {
        /// Speed references [m/s], comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "0.2,0.35,0.5,0.7")]
        v_ref: Vec<f64>,
        /// The coarse start grid (10° by 0.5 m/s, 153 starts) instead of 5° by 0.25 m/s.
        #[arg(long)]
        coarse: bool,
    },
    /// Verify any FMU's behaviour: generic laws and the laws of a TOML file, on random cases.
    ///
    /// Generic laws need no configuration: determinism (two instances), reset, FMU state
    /// save/restore and serialization, step-size convergence (h, h/2, h/4; order
    /// reported), variable communication steps, outputs finite and within min/max,
    /// ModelStructure dependencies, initial unknowns, directional derivatives
    /// (Co-Simulation; Model Exchange too where the FMU has it). A law file adds physics in
    /// the FMU's variable names (conserved, balance, fixed_point, symmetry, bound). A
    /// failure is shrunk to a minimal case and printed with the command that reproduces
    /// it. Exit code 0 when every law holds, 1 otherwise.
    #[command(
        after_help = "Examples:\n  twr verify target/fmu/TwrPlant.fmu --laws modelDescription/laws/TwrPlant.toml\n  twr verify my.fmu --cases 20 --seed 7 --junit target/verify.xml\n  twr verify my.fmu --only determinism --only reset"
    )]
    Verify {
        /// The .fmu archive (or an unpacked FMU directory), FMI 2.0 or 3.0.
        fmu: PathBuf,
        /// A law file (TOML): [experiment], [parameters], [inputs], [[law]]s.
        #[arg(long)]
        laws: Option<PathBuf>,
        /// Random cases per law [default: the law file's [experiment] cases, else 32].
        #[arg(long)]
        cases: Option<usize>,
        /// Seed of the random cases (a case is a function of seed and number).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Also write a JUnit XML report here.
        #[arg(long, value_name = "OUT.xml")]
        junit: Option<PathBuf>,
        /// Check only this law (repeatable).
        #[arg(long, value_name = "LAW")]
        only: Vec<String>,
        /// Candidate cases tried to shrink one failure, at most.
        #[arg(long, default_value_t = 200)]
        shrink_budget: usize,
    },
    /// Benchmark: the closed loop in process, through the FMUs, in fmpy; a sweep; accuracy.
    ///
    /// Speeds side by side in one run (ratios, not absolute times): the closed loop in
    /// process, through the FMUs with the twr master, in an fmpy loop; a region sweep;
    /// the plant's accuracy against a fine reference.
    #[command(after_help = "Example:\n  twr bench -o target/bench.md")]
    Bench {
        /// Repetitions of each closed-loop figure (median, min, max).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Simulated time of each closed-loop run [s].
        #[arg(long, default_value_t = 10.0)]
        duration: f64,
        /// Grid points per axis of the sweep (0: no sweep).
        #[arg(long, default_value_t = 100)]
        grid: usize,
        /// Repetitions of the sweep.
        #[arg(long, default_value_t = 1)]
        sweep_repeats: usize,
        /// Python with fmpy [default: $TWR_PYTHON, <target>/venv/bin/python, python3].
        #[arg(long)]
        python: Option<PathBuf>,
        /// Skip fmpy (c).
        #[arg(long)]
        no_fmpy: bool,
        /// Use the packed FMUs of this directory instead of building and packing them.
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
        /// TwrPlant's law file, for the speed of `twr verify` (skipped where it is not a file).
        #[arg(long, default_value = "modelDescription/laws/TwrPlant.toml")]
        plant_laws: PathBuf,
        /// Cases of that `twr verify` run.
        #[arg(long, default_value_t = 16)]
        verify_cases: usize,
        /// Points of the four-dimensional study row (theta0 x theta_dot0 x x_dot0 x slope,
        /// baseline and LFBC; 0: none; e.g. 1000000).
        #[arg(long, default_value_t = 0)]
        study: u64,
        /// The study's certified stop on the proven sets (twr region --prove).
        #[arg(long)]
        study_prove: bool,
        /// Also write the tables to this markdown file.
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
    },
    /// Regenerate the thesis' figures and REPORT.md with its claims table.
    ///
    /// Region maps of Figs 3-5, 5-4..5-7, 5-10, 5-14 and the transients of chapters 4-6;
    /// each claim of the thesis checked against them (held, failed, not comparable).
    #[command(after_help = "Example:\n  twr reproduce --grid 12 -o target/reproduce")]
    Reproduce {
        /// Output directory [default: <target>/reproduce].
        #[arg(short = 'o', long)]
        out: Option<PathBuf>,
        /// Grid points per axis of each region map.
        #[arg(long, default_value_t = 60)]
        grid: usize,
        /// Simulated time per region point at most [s] of the headline maps (every region
        /// claim is also read at the thesis' 5 s, judged at its end).
        #[arg(long, default_value_t = 10.0)]
        horizon: f64,
        /// Hold time of the headline maps [s]; 0: judged at the end of the horizon.
        #[arg(long, default_value_t = 1.0)]
        hold: f64,
        /// The criterion of every headline verdict: pitch, full or certified [default: the
        /// one each claim's sentence implies]. Every region claim is read with pitch and full.
        #[arg(long, value_parser = ["pitch", "full", "certified"])]
        criterion: Option<String>,
        /// Speed tolerance |x_dot - v_ref| [m/s] of the full criterion.
        #[arg(long, default_value_t = 0.05)]
        tol_speed: f64,
        /// Worker threads [default: the number of cores].
        #[arg(long)]
        threads: Option<usize>,
        /// Use the packed FMUs of this directory instead of building and packing them.
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct RegionArgs {
    #[command(subcommand)]
    action: Option<RegionAction>,
    /// The scenario file.
    #[arg(required = true)]
    scenario: Option<PathBuf>,
    /// The run of the file [default: the first].
    #[arg(long)]
    run: Option<String>,
    /// x axis VAR:MIN:MAX:N, e.g. theta0_deg:-90:90:100.
    #[arg(long, required = true)]
    x: Option<String>,
    /// y axis VAR:MIN:MAX:N.
    #[arg(long, required = true)]
    y: Option<String>,
    /// Simulated time per point at most [s].
    #[arg(long, default_value_t = 10.0)]
    horizon: f64,
    /// Pitch tolerance |theta - theta_e| [deg].
    #[arg(long, default_value_t = 1.0)]
    tol_theta_deg: f64,
    /// Pitch-rate tolerance [rad/s].
    #[arg(long, default_value_t = 0.05)]
    tol_rate: f64,
    /// What counts as success: pitch (|theta - theta_e| and |theta_dot| inside their
    /// tolerances), full (the speed too: |x_dot - v_ref| < --tol-speed), certified (only
    /// entering the certified set, a proof; otherwise "undecided").
    #[arg(long, default_value = "pitch", value_parser = ["pitch", "full", "certified"])]
    criterion: String,
    /// Speed tolerance |x_dot - v_ref| [m/s] of --criterion full.
    #[arg(long, default_value_t = 0.05)]
    tol_speed: f64,
    /// How long the tolerances must hold without a break [s]; 0: checked once, at the end
    /// of the horizon (the thesis' "stabilized within 5 s").
    #[arg(long, default_value_t = 1.0)]
    hold: f64,
    /// Do not stop a point when it enters the certified set (verdict "certified"): run
    /// every point to its tolerance box or the horizon.
    #[arg(long)]
    no_certified_stop: bool,
    /// Prove the certified set by interval arithmetic (twr_control::proof; seconds per
    /// set) and stop points only on the proven level, not on the sampled estimate.
    #[arg(long)]
    prove: bool,
    /// Only the points with index % N == I.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Communication step [s] [default: the run's].
    #[arg(long)]
    step: Option<f64>,
    /// Worker threads [default: the number of cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Directory of the packed FMUs [default: <target>/fmu].
    #[arg(long)]
    fmu_dir: Option<PathBuf>,
    /// Output directory [default: <target>/region/<run>].
    #[arg(short = 'o', long)]
    out: Option<PathBuf>,
    /// Sweep even a grid of more than 10^6 points.
    #[arg(long)]
    yes: bool,
}

#[derive(Subcommand)]
enum RegionAction {
    /// Merge the shard CSVs of `twr region --shard` into one CSV and map.
    Merge {
        /// The shard CSVs.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Merged CSV (the map is written beside it).
        #[arg(short = 'o', long)]
        out: PathBuf,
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

fn parse_foreign_binary(arg: &str) -> Result<ForeignBinary> {
    ForeignBinary::parse(arg)
}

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
            let fmu_dir = match fmu_dir {
                Some(dir) => dir,
                None => build_and_pack(&target, "release")?,
            };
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
        Command::Reproduce {
            out,
            grid,
            horizon,
            hold,
            criterion,
            tol_speed,
            threads,
            fmu_dir,
        } => {
            let target = target_dir();
            let fmu_dir = match fmu_dir {
                Some(dir) => dir,
                None => build_and_pack(&target, "release")?,
            };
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
    // The components (name, FMU), their start values, connections, stop time.
    let pair: Vec<OpenedFmu>;
    let ssp: OpenedSsp;
    let (names, fmus, mut start, connections, start_time, default_stop, by_name) = match system {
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
            (
                vec!["plant".into(), "controller".into()],
                pair.iter().collect::<Vec<&OpenedFmu>>(),
                vec![Vec::<(String, String)>::new(), Vec::new()],
                connections,
                0.0,
                None,
                true,
            )
        }
        CosimSystem::Ssp {
            path,
            parameter_set,
        } => {
            ssp = OpenedSsp::open(path)?;
            let sets = match parameter_set {
                Some(name) => vec![ssp.parameter_set(name)?],
                None => ssp.bound_sets()?,
            };
            (
                ssp.system
                    .components
                    .iter()
                    .map(|c| c.name.clone())
                    .collect(),
                ssp.component_fmus(),
                ssp.start_values(&sets)?,
                ssp.connections(),
                ssp.system.start_time.unwrap_or(0.0),
                ssp.system.stop_time,
                false,
            )
        }
    };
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
        start[i].push(twr_cosim::simulate::start_value_arg(&format!(
            "{name}={value}"
        ))?);
    }
    // A speed reference signal: given, or 0 for a pair (an SSP's set holds its own).
    let connected = connections.iter().any(|(_, to)| to == "controller.v_ref");
    let v_ref = v_ref.or((by_name && !connected).then_some(0.0));
    let signals = twr_cosim::cosim::speed_reference(&names, &fmus, v_ref);
    let spec = CosimSpec {
        components: ComponentSpec::recording_all(&names, &fmus, start),
        connections,
        signals,
        start_time,
        // The system's stop time, else 10 s of simulated time from its start.
        stop_time: stop.or(default_stop).unwrap_or(start_time + 10.0),
        step,
        yes,
        scheme,
        wire_by_name: by_name,
    };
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
