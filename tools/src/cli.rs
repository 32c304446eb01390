//! The clap definitions of `twr`: every subcommand, option and help text. Apart from
//! `main.rs` so that the tests can parse the documentation's command lines with the very
//! same definitions (`tools/tests/docs.rs` includes this file).
// The doc comments here are clap's help text ([s] is a unit there, [experiment] a TOML
// table, <out> a placeholder), not rustdoc.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use twr_import::ArchiveLimits;
use twr_pack::platform_binary::ForeignBinary;

#[derive(Parser)]
#[command(
    name = "twr",
    version,
    about = "Two-wheeled robot FMUs (FMI 2.0 and 3.0): pack, simulate, linearize, co-simulate, stability regions, the thesis' reproduction, benchmarks"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Say less: no progress bars or step-by-step lines (results, warnings and errors only).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Say more: the FMUs opened and the co-simulation's connections.
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// Unpacking an FMU: entries in the archive at most.
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_entries)]
    pub max_entries: usize,
    /// Unpacking an FMU: uncompressed bytes of one entry at most.
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_entry_bytes)]
    pub max_entry_bytes: u64,
    /// Unpacking an FMU: uncompressed bytes in all at most.
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_total_bytes)]
    pub max_total_bytes: u64,
    /// Unpacking an FMU: how many times an entry may expand (beyond its first MiB).
    #[arg(long, global = true, help_heading = "Unpacking limits (every command)", default_value_t = ArchiveLimits::DEFAULT.max_ratio)]
    pub max_ratio: f64,
    /// A call into an FMU (one doStep, one getReal, ...) that has not returned after this
    /// many seconds stops twr with an error naming the call and what it was part of; 0:
    /// wait for ever.
    #[arg(long, global = true, value_name = "SECONDS", default_value_t = 60.0)]
    pub timeout: f64,
}

/// `--scheme`.
#[derive(Clone, Copy, ValueEnum)]
pub enum SchemeArg {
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

/// An FMI standard to pack for.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Fmi {
    /// FMI 2.0: <out>/<id>.fmu.
    #[value(name = "2")]
    V2,
    /// FMI 3.0: <out>/fmi3/<id>.fmu.
    #[value(name = "3")]
    V3,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Profile {
    Release,
    Debug,
}

#[derive(Subcommand)]
pub enum Command {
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
    /// Identify the chapter-7 platform and check every chapter-7 observation on it.
    ///
    /// Stage one: Table 7-1 by weighted least squares under every reading (the preset
    /// segway-p133 is the fit from the vertical, at both motor shafts). Stage two: the
    /// baseline's flat-ground observations as constraints over the current limit, its
    /// speed-integral weight and the timing. Then every observation of
    /// tools/scenarios/ch7-platform.toml on the ideal loop and on the platform over IMU
    /// noise seeds, with success rates and their 95 % intervals.
    #[command(after_help = "Example:\n  twr fit --seeds 100 -o target/fit.md")]
    Fit {
        /// IMU noise seeds per observation on the platform.
        #[arg(long, default_value_t = 100)]
        seeds: usize,
        /// Worker threads [default: the number of cores].
        #[arg(long)]
        threads: Option<usize>,
        /// Use the packed FMUs of this directory instead of building and packing them.
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
        /// Also write the report to this markdown file.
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
        /// IMU noise seeds per chapter-7 observation on the fitted platform.
        #[arg(long, default_value_t = 100)]
        seeds: usize,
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
pub struct RegionArgs {
    #[command(subcommand)]
    pub action: Option<RegionAction>,
    /// The scenario file.
    #[arg(required = true)]
    pub scenario: Option<PathBuf>,
    /// The run of the file [default: the first].
    #[arg(long)]
    pub run: Option<String>,
    /// x axis VAR:MIN:MAX:N, e.g. theta0_deg:-90:90:100.
    #[arg(long, required = true)]
    pub x: Option<String>,
    /// y axis VAR:MIN:MAX:N.
    #[arg(long, required = true)]
    pub y: Option<String>,
    /// Simulated time per point at most [s].
    #[arg(long, default_value_t = 10.0)]
    pub horizon: f64,
    /// Pitch tolerance |theta - theta_e| [deg].
    #[arg(long, default_value_t = 1.0)]
    pub tol_theta_deg: f64,
    /// Pitch-rate tolerance [rad/s].
    #[arg(long, default_value_t = 0.05)]
    pub tol_rate: f64,
    /// What counts as success: pitch (|theta - theta_e| and |theta_dot| inside their
    /// tolerances), full (the speed too: |x_dot - v_ref| < --tol-speed), certified (only
    /// entering the certified set, a proof; otherwise "undecided").
    #[arg(long, default_value = "pitch", value_parser = ["pitch", "full", "certified"])]
    pub criterion: String,
    /// Speed tolerance |x_dot - v_ref| [m/s] of --criterion full.
    #[arg(long, default_value_t = 0.05)]
    pub tol_speed: f64,
    /// How long the tolerances must hold without a break [s]; 0: checked once, at the end
    /// of the horizon (the thesis' "stabilized within 5 s").
    #[arg(long, default_value_t = 1.0)]
    pub hold: f64,
    /// Do not stop a point when it enters the certified set (verdict "certified"): run
    /// every point to its tolerance box or the horizon.
    #[arg(long)]
    pub no_certified_stop: bool,
    /// Prove the certified set by interval arithmetic (twr_control::proof; seconds per
    /// set) and stop points only on the proven level, not on the sampled estimate.
    #[arg(long)]
    pub prove: bool,
    /// Only the points with index % N == I.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Communication step [s] [default: the run's].
    #[arg(long)]
    pub step: Option<f64>,
    /// Worker threads [default: the number of cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Directory of the packed FMUs [default: <target>/fmu].
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
    /// Output directory [default: <target>/region/<run>].
    #[arg(short = 'o', long)]
    pub out: Option<PathBuf>,
    /// Sweep even a grid of more than 10^6 points.
    #[arg(long)]
    pub yes: bool,
}

#[derive(Subcommand)]
pub enum RegionAction {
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

pub fn parse_foreign_binary(arg: &str) -> Result<ForeignBinary> {
    ForeignBinary::parse(arg)
}
