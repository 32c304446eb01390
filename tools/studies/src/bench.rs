//! `twr bench`: the closed loop's speed measured side by side in one run, because this
//! machine is shared and noisy and only ratios mean something.
//!
//! For each case (flat ground and the bump, baseline LQR and LFBC):
//! - a. in process: [`twr_model::stepper::Stepper`] (the plant FMU's own doStep code) and
//!   the `twr-control` law called directly, no FFI;
//! - b. the same FMUs through the `twr` co-simulation master ([`twr_cosim::cosim`]), recording
//!   the plant's state and the torque (what a yields);
//! - c. the same FMUs driven by a Python loop over fmpy's `FMU2Slave`, and fmpy's
//!   `simulate_fmu` of the plant alone (next to `twr simulate` of the plant alone);
//! - d. a region sweep (default 100×100, 10 s horizon) on flat ground.
//!
//! Each figure is the median of several repetitions with min and max; a and b must end in
//! the same state (checked), so they did the same work.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail, ensure};
use twr_control::{Baseline, BaselineParams, Controller, Lfbc, LfbcParams, Measurement};
use twr_model::dopri5::Tolerance;
use twr_model::stepper::{StepEnd, Stepper};
use twr_model::terrain::{Kind, TerrainSpec};
use twr_model::{NanMax, Preset, Robot, State, TerrainKind};

use crate::platform::HardwareFmus;
use crate::region::{Criterion, SweepSpec, Verdict, select_run, sweep};
use crate::scenario::ScenarioFile;
use twr_common::limits;
use twr_cosim::cosim::{ComponentSpec, CosimSpec, Signal, cosimulate_to};
use twr_cosim::simulate::{SimulationOptions, simulate};
use twr_cosim::trajectory::{RowSink, Trajectory};
use twr_import::{OpenedFmu, open};
use twr_registry::{ControlLaw, RegistryEntry};

/// The Python side of c (fmpy), run with the venv's interpreter.
const FMPY_SCRIPT: &str = include_str!("../bench/fmpy_loop.py");

/// Communication step of every case \[s\].
pub const STEP: f64 = 1e-3;

/// The plant's torque limit (TwrPlant's start value of `T_max`).
const PLANT_T_MAX: f64 = 1000.0;

/// One closed loop.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// Row label.
    pub name: &'static str,
    /// Robot parameters.
    pub preset: Preset,
    /// Flat or the bump (the terrain defaults: 0.184 m at 2 m, half-width 1 m).
    pub terrain: Kind,
    /// The controller's law (baseline or LFBC): its FMU comes from the registry.
    pub law: ControlLaw,
    /// Initial pitch \[rad\].
    pub theta0: f64,
    /// Speed reference [m/s].
    pub v_ref: f64,
}

impl Case {
    /// The modelIdentifier of the case's controller FMU.
    pub fn controller(&self) -> &'static str {
        RegistryEntry::of_law(self.law).model_identifier
    }
}

/// The four cases of the issue.
pub const CASES: [Case; 4] = [
    Case {
        name: "flat, baseline",
        preset: Preset::Table2_1,
        terrain: Kind::Flat,
        law: ControlLaw::Baseline,
        theta0: 5.0 * std::f64::consts::PI / 180.0,
        v_ref: 0.0,
    },
    Case {
        name: "flat, LFBC",
        preset: Preset::Table2_1,
        terrain: Kind::Flat,
        law: ControlLaw::Lfbc,
        theta0: 5.0 * std::f64::consts::PI / 180.0,
        v_ref: 0.0,
    },
    Case {
        name: "bump, baseline",
        preset: Preset::Chapter4,
        terrain: Kind::Bump,
        law: ControlLaw::Baseline,
        theta0: 0.0,
        v_ref: 0.5,
    },
    Case {
        name: "bump, LFBC",
        preset: Preset::Chapter4,
        terrain: Kind::Bump,
        law: ControlLaw::Lfbc,
        theta0: 0.0,
        v_ref: 0.5,
    },
];

/// Options of `twr bench`.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Directory of the packed FMUs.
    pub fmu_dir: PathBuf,
    /// Repetitions of a, b and c (the median is reported).
    pub repeats: usize,
    /// Simulated time of each closed-loop run \[s\].
    pub duration: f64,
    /// Grid points per axis of the sweep (0: no sweep).
    pub grid: usize,
    /// Repetitions of the sweep.
    pub sweep_repeats: usize,
    /// Python with fmpy (None: c is skipped).
    pub python: Option<PathBuf>,
    /// TwrPlant's law file, for the speed of `twr verify` (None: skipped).
    pub plant_laws: Option<PathBuf>,
    /// Cases of that verification.
    pub verify_cases: usize,
    /// Points of the four-dimensional study (θ0 × θ̇0 × ẋ0 × slope; 0: no study).
    pub study: u64,
    /// The study's certified stop on the proven sets, not the sampled estimates.
    pub study_prove: bool,
}

/// Median, min and max of samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    /// Median.
    pub median: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

impl Stat {
    /// Of non-empty samples.
    pub fn of(samples: &[f64]) -> Stat {
        let mut s = samples.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        Stat {
            median,
            min: s[0],
            max: s[n - 1],
        }
    }

    fn show(&self, unit_scale: f64) -> String {
        format!(
            "{:.3} ({:.3}-{:.3})",
            self.median / unit_scale,
            self.min / unit_scale,
            self.max / unit_scale
        )
    }
}

/// a: `steps` communication steps in process; returns the final state.
pub fn in_process(case: &Case, steps: u64) -> Result<[f64; 5]> {
    let robot = robot_of(case)?;
    let tol = Tolerance {
        rtol: 1e-8,
        atol: 1e-11,
    };
    run_in_process(case, robot, tol, steps, |_, _| {})
}

/// The case's robot on its terrain, as TwrPlant builds it from its start values.
fn robot_of(case: &Case) -> Result<Robot<TerrainKind>> {
    let terrain = TerrainSpec::of(case.terrain)
        .build()
        .map_err(|e| anyhow!("{e}"))?;
    Robot::new(case.preset.params(), terrain).map_err(|e| anyhow!("{e}"))
}

/// The case's controller with its FMU's defaults, in process.
fn run_in_process(
    case: &Case,
    robot: Robot<TerrainKind>,
    tol: Tolerance,
    steps: u64,
    observe: impl FnMut(u64, &[f64; 5]),
) -> Result<[f64; 5]> {
    let params = *robot.params();
    match case.law {
        ControlLaw::Baseline => {
            let baseline = Baseline::new(&BaselineParams {
                robot: params,
                ..BaselineParams::DEFAULT
            })?;
            closed_loop(case, baseline, robot, tol, steps, observe)
        }
        ControlLaw::Lfbc => {
            let lfbc = Lfbc::new(&LfbcParams {
                robot: params,
                ..LfbcParams::DEFAULT
            })?;
            closed_loop(case, lfbc, robot, tol, steps, observe)
        }
        other => bail!("no in-process loop of the benchmark for the {other:?} law"),
    }
}

/// The master's loop without FMI: the controller reads the plant's state, its torque is
/// held over the step, then both advance.
fn closed_loop<C: Controller>(
    case: &Case,
    mut controller: C,
    robot: Robot<TerrainKind>,
    tol: Tolerance,
    steps: u64,
    mut observe: impl FnMut(u64, &[f64; 5]),
) -> Result<[f64; 5]> {
    let start = State {
        x: 0.0,
        x_dot: 0.0,
        theta: case.theta0,
        theta_dot: 0.0,
        phi: 0.0,
    };
    let mut plant = Stepper::new(robot, tol, start).map_err(|e| anyhow!("{e}"))?;
    for k in 0..steps {
        let t = k as f64 * STEP;
        let y = *plant.y();
        observe(k, &y);
        let m = Measurement {
            x_dot: y[1],
            theta: y[2],
            theta_dot: y[3],
            alpha: plant.alpha(),
            phi: y[4],
            v_ref: case.v_ref,
        };
        let torque = controller.torque(&m).clamp(-PLANT_T_MAX, PLANT_T_MAX);
        let end = plant
            .step(torque, t, STEP, true)
            .map_err(|e| anyhow!("{e}"))?;
        controller.advance(&m, STEP);
        if let StepEnd::Fell { .. } = end {
            break;
        }
    }
    observe(steps, plant.y());
    Ok(*plant.y())
}

fn plant_start_values(case: &Case) -> Vec<(String, String)> {
    vec![
        ("preset".into(), case.preset.name().into()),
        ("theta0".into(), format!("{:?}", case.theta0)),
        ("terrain".into(), case.terrain.name().into()),
    ]
}

/// One co-simulation of b or e, its communication-step loop timed.
#[derive(Clone, Copy, Debug)]
pub struct LoopRun {
    /// The plant's state at the end: x, ẋ, θ, θ̇, φ.
    pub end: [f64; 5],
    /// Communication steps done (fewer than asked when the robot falls and the plant
    /// ends the run).
    pub steps: usize,
    /// Wall time of the steps \[s\]: from the first recorded row (the initialized
    /// loop) until the master has returned (terminated and freed every FMU). Outside it
    /// are the instantiation and initialization, whose fixed cost would otherwise be
    /// spread over fewer steps in a run that ends early.
    pub loop_seconds: f64,
}

impl LoopRun {
    fn of(spec: &CosimSpec) -> Result<LoopRun> {
        let mut sink = ClockedTrajectory {
            trajectory: Trajectory::empty(),
            first_row: None,
        };
        sink.trajectory.ended = cosimulate_to(spec, &mut sink)?;
        let done = Instant::now();
        let first = sink
            .first_row
            .context("the co-simulation recorded no row")?;
        Ok(LoopRun {
            end: final_state(&sink.trajectory)?,
            steps: sink.trajectory.steps(),
            loop_seconds: (done - first).as_secs_f64(),
        })
    }

    /// Communication steps per second of the step loop.
    pub fn steps_per_second(&self) -> f64 {
        self.steps as f64 / self.loop_seconds
    }
}

/// A trajectory that notes when its first row (the initialized state) arrived.
struct ClockedTrajectory {
    trajectory: Trajectory,
    first_row: Option<Instant>,
}

impl RowSink for ClockedTrajectory {
    fn columns(&mut self, names: &[String]) -> Result<()> {
        RowSink::columns(&mut self.trajectory, names)
    }
    fn row(&mut self, row: &[f64]) -> Result<()> {
        if self.first_row.is_none() {
            self.first_row = Some(Instant::now());
        }
        RowSink::row(&mut self.trajectory, row)
    }
}

/// b: the FMUs through the `twr` master.
pub fn through_fmus(
    case: &Case,
    plant: &OpenedFmu,
    controller: &OpenedFmu,
    duration: f64,
) -> Result<LoopRun> {
    let components = vec![
        component(case, "plant", plant, Vec::new()),
        component(case, "controller", controller, Vec::new()),
    ];
    run_loop(case, components, None, duration)
}

/// The element `name` of b or e with its start values (the case's, then `more`) and what
/// it records: the plant its state (what the in-process run yields), the controller T,
/// the hardware nothing.
fn component<'a>(
    case: &Case,
    name: &str,
    fmu: &'a OpenedFmu,
    mut more: Vec<(String, String)>,
) -> ComponentSpec<'a> {
    let (mut start_values, record) = match name {
        "plant" => (plant_start_values(case), recorded_state()),
        "controller" => (
            vec![("preset".into(), case.preset.name().into())],
            vec!["T".into()],
        ),
        _ => (Vec::new(), Vec::new()),
    };
    start_values.append(&mut more);
    ComponentSpec {
        name: name.to_owned(),
        fmu,
        start_values,
        record: Some(record),
    }
}

/// Runs `components` over the case for `duration`, wired by `connections` (`None`: by
/// name, as the two-FMU loop is).
fn run_loop(
    case: &Case,
    components: Vec<ComponentSpec<'_>>,
    connections: Option<Vec<(String, String)>>,
    duration: f64,
) -> Result<LoopRun> {
    let wire_by_name = connections.is_none();
    LoopRun::of(&CosimSpec {
        components,
        connections: connections.unwrap_or_default(),
        signals: vec![("controller.v_ref".into(), Signal::Constant(case.v_ref))],
        start_time: 0.0,
        stop_time: duration,
        step: STEP,
        yes: false,
        scheme: Default::default(),
        wire_by_name,
    })
}

/// What the plant records in b and e: its state (the torque is the controller's).
fn recorded_state() -> Vec<String> {
    ["x", "x_dot", "theta", "theta_dot", "phi"]
        .map(String::from)
        .to_vec()
}

/// The plant's state at the end of `trajectory`: x, ẋ, θ, θ̇, φ.
fn final_state(trajectory: &Trajectory) -> Result<[f64; 5]> {
    let last = |name: &str| -> Result<f64> {
        trajectory
            .column(name)
            .and_then(|c| c.last().copied())
            .ok_or_else(|| anyhow!("no {name}"))
    };
    Ok([
        last("plant.x")?,
        last("plant.x_dot")?,
        last("plant.theta")?,
        last("plant.theta_dot")?,
        last("plant.phi")?,
    ])
}

/// e: the loop with the robot's hardware ([`crate::platform`]) through the `twr` master,
/// the hardware at its FMUs' start values or, with `ideal`, every effect off (then it is
/// b bit for bit); records what b records.
pub fn through_platform(
    case: &Case,
    plant: &OpenedFmu,
    controller: &OpenedFmu,
    hardware: &HardwareFmus,
    duration: f64,
    ideal: bool,
) -> Result<LoopRun> {
    let fmus = crate::platform::element_fmus(plant, controller, |e| {
        hardware.of(e).context("an element of the hardware")
    })?;
    let components = fmus
        .into_iter()
        .map(|(name, fmu)| {
            let ideal_values = crate::platform::IDEAL
                .iter()
                .filter(|_| ideal)
                .filter_map(|(n, value)| {
                    let (element, variable) = n.split_once('.')?;
                    (element == name).then(|| (variable.to_owned(), (*value).to_owned()))
                })
                .collect();
            component(case, name, fmu, ideal_values)
        })
        .collect();
    let connections = crate::platform::connections(&controller.model_description);
    run_loop(case, components, Some(connections), duration)
}

/// The rows of e against b, measured in one loop (b, e with the hardware, e ideal in
/// every repetition), or a line saying why they are missing.
fn platform_rows(
    o: &BenchOptions,
    plant: &OpenedFmu,
    fmu: &dyn Fn(&str) -> Result<OpenedFmu>,
) -> Result<String> {
    use twr_registry::Part;
    let part = |p: Part| fmu(RegistryEntry::of_part(p).model_identifier);
    let hardware = match (part(Part::Drive), part(Part::Imu), part(Part::Encoder)) {
        (Ok(drive), Ok(imu), Ok(encoder)) => HardwareFmus {
            drive,
            imu,
            encoder,
        },
        (Err(e), ..) | (_, Err(e), _) | (.., Err(e)) => {
            return Ok(format!("\nThe loop with the hardware: skipped ({e:#}).\n"));
        }
    };
    let mut md = String::from(
        "\nThe loop with the robot's hardware (e: plant, drive, controller, encoder, IMU through the twr master, recording what b records) beside b, in one loop per repetition: steps per second × 10⁶ of the step loop (first recorded row to the master's return; the instantiation and initialization are outside it). With every effect off e is b's loop (the same steps, checked: end states identical). With the hardware the robot may fall and the plant end the run early: that e is compared with b over the same steps (b run again for as long), since the steps of a run differ in cost along the motion (on the bump the plant's steps cost more).\n\n\
         | case | b two FMUs [M/s] | e five FMUs, every effect off [M/s] | e/b effects off | e effects off, b end states | e steps with the hardware | e five FMUs, hardware [M/s] | b over those steps [M/s] | e/b hardware |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for case in &CASES {
        let controller = fmu(case.controller())?;
        let (mut b, mut on, mut b_on, mut off) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut end_b, mut end_off, mut steps_on, mut steps) = ([0.0f64; 5], [0.0f64; 5], 0, 0);
        for _ in 0..o.repeats {
            let two = through_fmus(case, plant, &controller, o.duration)?;
            let ideal = through_platform(case, plant, &controller, &hardware, o.duration, true)?;
            let with = through_platform(case, plant, &controller, &hardware, o.duration, false)?;
            let two_as_long = if with.steps < two.steps {
                through_fmus(case, plant, &controller, with.steps.max(1) as f64 * STEP)?
            } else {
                two
            };
            b.push(two.steps_per_second());
            off.push(ideal.steps_per_second());
            on.push(with.steps_per_second());
            b_on.push(two_as_long.steps_per_second());
            (end_b, end_off, steps_on, steps) = (two.end, ideal.end, with.steps, two.steps);
        }
        let (b, on, b_on, off) = (Stat::of(&b), Stat::of(&on), Stat::of(&b_on), Stat::of(&off));
        let same = end_b
            .iter()
            .zip(&end_off)
            .all(|(p, q)| p.to_bits() == q.to_bits());
        let row = format!(
            "| {} | {} | {} | {:.2} | {} | {} | {} | {} | {:.2} |",
            case.name,
            b.show(1e6),
            off.show(1e6),
            off.median / b.median,
            if same { "identical" } else { "differ" },
            if steps_on < steps {
                format!("{steps_on} of {steps} (fell)")
            } else {
                format!("{steps_on}")
            },
            on.show(1e6),
            b_on.show(1e6),
            on.median / b_on.median,
        );
        twr_common::progress!("{row}");
        md.push_str(&row);
        md.push('\n');
    }
    Ok(md)
}

fn timed<T>(f: impl FnOnce() -> Result<T>) -> Result<(f64, T)> {
    let start = Instant::now();
    let out = f()?;
    Ok((start.elapsed().as_secs_f64(), out))
}

/// What the Python side measured for a case, one sample per repetition (steps/s).
struct PythonRates {
    /// c: the loop over fmpy's FMU2Slave.
    cosim: Vec<f64>,
    /// fmpy's simulate_fmu of the plant alone.
    simulate: Vec<f64>,
    /// d: the loop in libcosim (None without libcosimpy).
    libcosim: Option<Vec<f64>>,
}

/// c and d: fmpy's and libcosim's numbers for a case.
fn fmpy(
    python: &Path,
    case: &Case,
    plant: &Path,
    controller: &Path,
    o: &BenchOptions,
) -> Result<PythonRates> {
    let dir = tempfile::tempdir()?;
    let script = dir.path().join("fmpy_loop.py");
    std::fs::write(&script, FMPY_SCRIPT)?;
    let starts: Vec<String> = plant_start_values(case)
        .into_iter()
        .map(|(n, v)| format!("{n}={v}"))
        .collect();
    let output = Command::new(python)
        .arg(&script)
        .args(["--plant".as_ref(), plant.as_os_str()])
        .args(["--controller".as_ref(), controller.as_os_str()])
        .args(["--preset", case.preset.name()])
        .args(["--v-ref", &case.v_ref.to_string()])
        .args(["--duration", &o.duration.to_string()])
        .args(["--step", &STEP.to_string()])
        .args(["--repeats", &o.repeats.to_string()])
        .args(["--plant-start", &starts.join(",")])
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    ensure!(
        output.status.success(),
        "fmpy benchmark failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8_lossy(&output.stdout);
    let parse = |key: &str| -> Result<Vec<f64>> {
        let line = text
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .ok_or_else(|| anyhow!("fmpy benchmark printed no {key}: {text}"))?;
        line.split_whitespace()
            .map(|t| t.parse().map_err(|_| anyhow!("bad number {t} in {line}")))
            .collect()
    };
    let libcosim = if text.lines().any(|l| l == "libcosim -") {
        None
    } else {
        Some(parse("libcosim ")?)
    };
    Ok(PythonRates {
        cosim: parse("cosim ")?,
        simulate: parse("simulate_fmu ")?,
        libcosim,
    })
}

/// The first Python that has fmpy: `TWR_PYTHON`, the test venv, `python3`.
pub fn find_python(target: &Path) -> Option<PathBuf> {
    let candidates = std::env::var_os("TWR_PYTHON")
        .map(PathBuf::from)
        .into_iter()
        .chain([target.join("venv/bin/python"), PathBuf::from("python3")]);
    candidates.into_iter().find(|p| {
        Command::new(p)
            .args(["-c", "import fmpy"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// The plant at its default tolerance against an ultra-tight run, closed loop over the
/// bump with the LFBC: the largest difference of x \[m\] and θ \[rad\] at any step.
pub fn tolerance_check(duration: f64) -> Result<(f64, f64)> {
    let case = &CASES[3];
    let steps = (duration / STEP).round() as u64;
    let run = |rtol: f64| -> Result<Vec<[f64; 5]>> {
        let robot = robot_of(case)?;
        let mut states = Vec::with_capacity(steps as usize + 1);
        run_in_process(
            case,
            robot,
            Tolerance {
                rtol,
                atol: rtol * 1e-3,
            },
            steps,
            |_, y| states.push(*y),
        )?;
        Ok(states)
    };
    let (default, tight) = (run(1e-8)?, run(1e-13)?);
    let mut worst = (0.0f64, 0.0f64);
    for (a, b) in default.iter().zip(&tight) {
        worst.0 = worst.0.max((a[0] - b[0]).abs());
        worst.1 = worst.1.max((a[2] - b[2]).abs());
    }
    Ok(worst)
}

/// The sweep's scenario: the baseline and the LFBC on flat ground, Table 2-1.
fn sweep_runs() -> String {
    format!(
        "title = \"twr bench sweep: Table 2-1, flat\"\npreset = \"table-2-1\"\nstop_time = 10.0\n\
         [[run]]\nname = \"baseline\"\ncontroller = \"{}\"\n[[run]]\nname = \"lfbc\"\ncontroller = \"{}\"\n",
        RegistryEntry::of_law(ControlLaw::Baseline).model_identifier,
        RegistryEntry::of_law(ControlLaw::Lfbc).model_identifier
    )
}

/// `twr bench`: prints the tables and returns them as markdown.
pub fn run(o: &BenchOptions) -> Result<String> {
    ensure!(o.repeats >= 1, "--repeats must be >= 1");
    ensure!(
        o.duration.is_finite() && o.duration > STEP,
        "--duration must be > {STEP} s"
    );
    // Counts that size work (and, for the tolerance check, a trajectory in memory) before
    // it starts: bounded, the flag named.
    let steps = limits::steps(0.0, o.duration, STEP, "--duration")?;
    ensure!(
        steps <= limits::CONFIRM_STEPS,
        "--duration {}: {steps} steps of {STEP} s per run, more than the {} a benchmark run takes",
        o.duration,
        limits::CONFIRM_STEPS
    );
    limits::count(o.repeats, 1000, "--repeats")?;
    limits::count(o.sweep_repeats, 1000, "--sweep-repeats")?;
    limits::count(o.verify_cases, limits::MAX_CASES, "--verify-cases")?;
    limits::count(o.grid, 3162, "--grid")?;
    ensure!(
        o.study <= 100_000_000,
        "--study {} points: at most 10^8",
        o.study
    );
    let fmu = |id: &str| {
        let path = o.fmu_dir.join(format!("{id}.fmu"));
        open(&path).with_context(|| format!("opening {} (run twr pack)", path.display()))
    };
    let plant = fmu(RegistryEntry::plant().model_identifier)?;
    let steps = (o.duration / STEP).round() as u64;
    let mut md = format!(
        "# twr bench\n\n{} s closed loops at {} ms steps ({steps} steps), median (min-max) of {} \
         repetitions, in steps per second × 10⁶ (M/s). a: in process (no FFI); b: FMUs through \
         the twr master (recording the state and T); c: the FMUs in an fmpy Python loop; d: the same loop in libcosim \
         (libcosimpy: its own stepping, the state and T observed); a/b, b/c and b/d are ratios of speeds.\n\n\
         | case | a in process [M/s] | b twr master [M/s] | c fmpy loop [M/s] | d libcosim [M/s] | a/b | b/c | b/d | a, b end states |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        o.duration,
        STEP * 1e3,
        o.repeats
    );
    // Progress on stderr; the table goes to stdout once, at the end (main prints it).
    twr_common::progress!("{}", md.lines().next().unwrap_or(""));
    let mut ratios = Vec::new();
    for case in &CASES {
        let controller = fmu(case.controller())?;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let (mut end_a, mut end_b) = ([0.0; 5], [0.0; 5]);
        for _ in 0..o.repeats {
            let (ta, ya) = timed(|| in_process(case, steps))?;
            let (tb, yb) = timed(|| through_fmus(case, &plant, &controller, o.duration))?;
            let yb = yb.end;
            a.push(steps as f64 / ta);
            b.push(steps as f64 / tb);
            (end_a, end_b) = (ya, yb);
        }
        let same = end_a
            .iter()
            .zip(&end_b)
            .map(|(p, q)| (p - q).abs())
            .nan_max();
        let c = match &o.python {
            Some(py) => Some(fmpy(
                py,
                case,
                &o.fmu_dir.join("TwrPlant.fmu"),
                &o.fmu_dir.join(format!("{}.fmu", case.controller())),
                o,
            )?),
            None => None,
        };
        let (a, b) = (Stat::of(&a), Stat::of(&b));
        let c_cosim = c.as_ref().map(|r| Stat::of(&r.cosim));
        let d = c.as_ref().and_then(|r| r.libcosim.as_deref()).map(Stat::of);
        let row = format!(
            "| {} | {} | {} | {} | {} | {:.2} | {} | {} | {} |",
            case.name,
            a.show(1e6),
            b.show(1e6),
            c_cosim.map_or("skipped (no fmpy)".into(), |c| c.show(1e6)),
            d.map_or("skipped (no libcosimpy)".into(), |d| d.show(1e6)),
            a.median / b.median,
            c_cosim.map_or("–".into(), |c| format!("{:.0}", b.median / c.median)),
            d.map_or("–".into(), |d| format!("{:.0}", b.median / d.median)),
            if same == 0.0 {
                "identical".to_owned()
            } else {
                format!("differ by {same:.1e}")
            }
        );
        twr_common::progress!("{row}");
        md.push_str(&row);
        md.push('\n');
        ratios.push((
            a.median / b.median,
            c_cosim.map(|c| b.median / c.median),
            c.map(|r| Stat::of(&r.simulate)),
        ));
    }

    // The plant alone: twr simulate against fmpy's simulate_fmu (T = 0: it falls and
    // stops early, so steps are counted from the rows).
    let mut alone = Vec::new();
    for _ in 0..o.repeats {
        let (t, trajectory) = timed(|| {
            simulate(
                &plant,
                &SimulationOptions {
                    stop_time: Some(o.duration),
                    step_size: Some(STEP),
                    start_values: plant_start_values(&CASES[0]),
                    ..SimulationOptions::default()
                },
            )
        })?;
        alone.push(trajectory.steps() as f64 / t);
    }
    let alone = Stat::of(&alone);
    let _ = write!(
        md,
        "\nThe plant alone ({}, T = 0, until it falls), steps per second × 10⁶: \
         twr simulate {}",
        CASES[0].name,
        alone.show(1e6)
    );
    if let Some((_, _, Some(s))) = ratios.first() {
        let _ = write!(
            md,
            ", fmpy simulate_fmu {} (ratio {:.0})",
            s.show(1e6),
            alone.median / s.median
        );
    }
    md.push_str(".\n");

    md.push_str(&platform_rows(o, &plant, &fmu)?);

    if let Some(laws) = &o.plant_laws {
        md.push_str(&verify_speed(
            &o.fmu_dir.join("TwrPlant.fmu"),
            laws,
            o.verify_cases,
            o.repeats,
        )?);
    }

    let (dx, dtheta) = tolerance_check(o.duration)?;
    let _ = writeln!(
        md,
        "\nAccuracy: the plant at its default rtol = 1e-8 against rtol = 1e-13, closed loop \
         over the bump with the LFBC for {} s: max |Δx| = {dx:.2e} m, max |Δθ| = {dtheta:.2e} rad \
         (target 1e-6: {}).",
        o.duration,
        if dx.max(dtheta) <= 1e-6 {
            "met"
        } else {
            "missed"
        }
    );

    if o.grid > 0 {
        let file = ScenarioFile::parse(&sweep_runs())?;
        let _ = writeln!(
            md,
            "\n| sweep {g}×{g}, 10 s horizon, flat, Table 2-1, θ0 ∈ ±90°, θ̇0 ∈ ±5 rad/s | stop | wall [s] | steps | µs per step per core |\n|---|---|---|---|---|",
            g = o.grid
        );
        let mut differences = Vec::new();
        for name in ["baseline", "lfbc"] {
            let run = select_run(&file, Some(name))?;
            let controller = fmu(&run.controller)?;
            let mut maps = Vec::new();
            for certified_stop in [false, true] {
                let mut walls = Vec::new();
                let (mut steps_done, mut threads, mut map) = (0, 1, None);
                for _ in 0..o.sweep_repeats.max(1) {
                    let r = sweep(&SweepSpec {
                        scenario: "bench".into(),
                        run: run.clone(),
                        plant: &plant,
                        controller: &controller,
                        hardware: None,
                        x: format!("theta0_deg:-90:90:{}", o.grid).parse()?,
                        y: format!("theta_dot0:-5:5:{}", o.grid).parse()?,
                        criterion: Criterion {
                            certified_stop,
                            ..Criterion::default()
                        },
                        shard: (0, 1),
                        threads: None,
                        progress: false,
                        yes: false,
                        cancel: None,
                    })?;
                    walls.push(r.stats.wall.as_secs_f64());
                    steps_done = r.stats.steps;
                    threads = r.stats.threads;
                    map = Some(r.csv);
                }
                let w = Stat::of(&walls);
                let row = format!(
                    "| {} | {} | {} | {steps_done} | {:.3} |",
                    run.controller,
                    if certified_stop {
                        "certified set"
                    } else {
                        "full horizon"
                    },
                    w.show(1.0),
                    w.median * threads as f64 / steps_done.max(1) as f64 * 1e6
                );
                twr_common::progress!("{row}");
                md.push_str(&row);
                md.push('\n');
                maps.extend(map);
            }
            if let [plain, fast] = &maps[..] {
                let (mut certified, mut changed) = (0, Vec::new());
                for (a, b) in plain.points.iter().zip(&fast.points) {
                    if b.verdict == Verdict::Certified {
                        certified += 1;
                        if !a.verdict.is_converged() {
                            changed.push(format!(
                                "({:.1}°, {:.2} rad/s) {} → certified",
                                a.x,
                                a.y,
                                a.verdict.as_str()
                            ));
                        }
                    } else if a.verdict != b.verdict {
                        changed.push(format!(
                            "({:.1}°, {:.2} rad/s) {} → {}",
                            a.x,
                            a.y,
                            a.verdict.as_str(),
                            b.verdict.as_str()
                        ));
                    }
                }
                differences.push(format!(
                    "{}: {certified} points certified; verdicts that differ from the full-horizon run: {}",
                    run.controller,
                    if changed.is_empty() {
                        "none".to_owned()
                    } else {
                        changed.join(", ")
                    }
                ));
            }
        }
        for d in differences {
            twr_common::progress!("{d}");
            let _ = writeln!(md, "\n{d}.");
        }
    }

    if o.study > 0 {
        md.push_str(&study_rows(&plant, o.study, o.study_prove, &fmu)?);
    }

    md.push_str("\nTargets (benchmarks, not tests): b at least 50 × c; a/b ≤ 1.5; e/b ≥ 0.5; the sweep under 2 s on 2 cores; the plant within 1e-6 of the tight run.\n");
    Ok(md)
}

/// The four-dimensional study of each controller (θ0 ±60°, θ̇0 ±3 rad/s, ẋ0 ±1 m/s,
/// slope ±6° (inside Table 2-1's 6.23°); 10 s horizon, 1 ms, the certified stop with one
/// set per slope, computed once), all points on every core, and a 1 % sample (every
/// 100th point) run again to the full horizon: `| id | study | points | wall s | steps |
/// verdicts that differ |`.
fn study_rows(
    plant: &OpenedFmu,
    points: u64,
    prove: bool,
    fmu: &dyn Fn(&str) -> Result<OpenedFmu>,
) -> Result<String> {
    use crate::region::{Dimension, Grid, Study};
    let per_axis = ((points as f64).powf(0.25).round() as usize).max(2);
    let axes = [
        format!("theta0_deg:-60:60:{per_axis}"),
        format!("theta_dot0:-3:3:{per_axis}"),
        format!("x_dot0:-1:1:{per_axis}"),
        format!("slope_deg:-6:6:{per_axis}"),
    ];
    let grid = Grid::new(
        axes.iter()
            .map(|a| a.parse().map(Dimension::Range))
            .collect::<Result<Vec<_>>>()?,
    )?;
    let file = ScenarioFile::parse(&sweep_runs())?;
    let mut md = format!(
        "\n| study: {} ({per_axis}^4 points), 10 s, 1 ms, certified stop on the {} sets | kind | points | wall [s] | steps | verdicts that differ from the full horizon on a 1 % sample |\n|---|---|---|---|---|---|\n",
        axes.join(" × "),
        if prove { "proven" } else { "sampled" }
    );
    for name in ["baseline", "lfbc"] {
        let run = select_run(&file, Some(name))?;
        let controller = fmu(&run.controller)?;
        let study = |certified_stop: bool| Study {
            run: run.clone(),
            plant,
            controller: &controller,
            hardware: None,
            grid: grid.clone(),
            criterion: Criterion {
                certified_stop,
                prove,
                ..Criterion::default()
            },
        };
        let fast = study(true);
        let total = fast.points()?;
        let started = Instant::now();
        let setup = fast.setup()?;
        let chunk = fast.evaluate(&setup, 0..total, None, None)?;
        let wall = started.elapsed().as_secs_f64();
        // The sample, one point in 100, to the full horizon.
        let full = study(false);
        let full_setup = full.setup()?;
        // A certified point the horizon was too short for: run again 6 times as long.
        let long = Study {
            criterion: Criterion {
                horizon: 6.0 * Criterion::default().horizon,
                ..full.criterion
            },
            ..full.clone()
        };
        let long_setup = long.setup()?;
        let (mut sampled, mut differ, mut late) = (0, 0, 0);
        let mut kinds: std::collections::BTreeMap<String, usize> = Default::default();
        for k in (0..total).step_by(100) {
            let a = full
                .evaluate(&full_setup, k..k + 1, Some(1), None)?
                .verdicts[0];
            let b = chunk.verdicts[k as usize];
            sampled += 1;
            let same = a == b || (b == Verdict::Certified && a.is_converged());
            if !same && b == Verdict::Certified {
                let c = long
                    .evaluate(&long_setup, k..k + 1, Some(1), None)?
                    .verdicts[0];
                if c.is_converged() {
                    late += 1;
                }
            }
            if !same {
                differ += 1;
                *kinds
                    .entry(format!("{} → {}", a.as_str(), b.as_str()))
                    .or_default() += 1;
            }
        }
        let kinds: Vec<String> = kinds.iter().map(|(k, n)| format!("{n} {k}")).collect();
        let row = format!(
            "| {} | study | {total} | {wall:.1} | {} | {differ} of {sampled}{} |",
            run.controller,
            chunk.steps,
            if kinds.is_empty() {
                String::new()
            } else {
                format!(
                    " ({}; of the certified ones {late} converge within 60 s)",
                    kinds.join(", ")
                )
            }
        );
        twr_common::progress!("{row}");
        md.push_str(&row);
        md.push('\n');
    }
    Ok(md)
}

/// `twr verify` of TwrPlant with its law file: cases per second (every law on every
/// case), and what one case costs in plain runs of its horizon (`twr simulate` of the
/// default case, side by side in the same process).
fn verify_speed(fmu: &Path, laws: &Path, cases: usize, repeats: usize) -> Result<String> {
    use twr_verify::{self as verify, VerifyOptions};
    let options = VerifyOptions {
        fmu: fmu.to_owned(),
        laws: Some(laws.to_owned()),
        cases: Some(cases),
        seed: 1,
        only: Vec::new(),
        shrink_budget: 200,
    };
    let (mut rates, mut plain) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let report = verify::verify(&options, |_, _, _| {})?;
        ensure!(
            report.passed(),
            "TwrPlant fails its law file:\n{}",
            verify::report::text(&report)
        );
        rates.push(cases as f64 / report.seconds);
        let (setup, horizon) = (&report.setup, report.setup.steps as f64 * report.setup.h);
        let (t, _) = timed(|| {
            simulate(
                &setup.fmu,
                &SimulationOptions {
                    stop_time: Some(setup.start_time + horizon),
                    step_size: Some(setup.h),
                    ..SimulationOptions::default()
                },
            )
        })?;
        plain.push(t);
        last = Some((
            report.results.len(),
            report
                .results
                .iter()
                .filter(|r| matches!(r.verdict, verify::Verdict::Pass { .. }))
                .count(),
        ));
    }
    let (rate, run) = (Stat::of(&rates), Stat::of(&plain));
    let (laws_n, checked) = last.unwrap_or_default();
    Ok(format!(
        "\n`twr verify` TwrPlant with {} ({cases} cases, {checked} of {laws_n} laws apply): {} cases per second \
         ({:.0} plain runs of the same horizon per case: one run {:.2} ms).\n",
        laws.display(),
        rate.show(1.0),
        run.median.recip() / rate.median,
        run.median * 1e3
    ))
}
