//! The sweep engine: every point of the grid (or of a shard) co-simulated through the
//! FMUs, in parallel, until it converges, falls or reaches the horizon.
//!
//! Speed: every worker thread runs one [`Master`] (one plant and one controller
//! instance) over all its points, with fmi2Reset between them, and reads per step only
//! the plant outputs the verdict needs (pitch, pitch rate, contact angle and the plant's
//! own `fallen`, `lifted` and `slipping` flags) with one batched get of each type; it
//! records no trajectory.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail, ensure};
use twr_control::Measurement;
use twr_import::OpenedFmu;
use twr_import::model_description::{Causality, ModelDescription};
use twr_model::{Params, equilibrium, fall_margin};

use super::axis::{Axis, Var};
use super::certified::{CertifiedSet, Scope, scope};
use super::criterion::{Criterion, Kind, Verdict};
use super::csv::{CertifiedSlice, LfbcSetup, Point, RegionCsv, RegionHeader};
use super::grid::{Dimension, Grid, PointValues, SAMPLED_PARAMETERS};
use crate::metrics::theta_e;
use crate::platform::HardwareFmus;
use crate::scenario::Run;
use twr_common::limits;
use twr_cosim::master::{Master, Propagated, parse_start_values};
use twr_cosim::signal::Signal;
use twr_cosim::simulate::StartValue;

/// Counters of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepStats {
    /// Worker threads.
    pub threads: usize,
    /// Plant instances created (one per thread).
    pub plant_instances: usize,
    /// Controller instances created (one per thread).
    pub controller_instances: usize,
    /// Points simulated (not infeasible, not starting on the ground).
    pub simulated: usize,
    /// Communication steps over all points.
    pub steps: u64,
    /// Wall time of the sweep.
    pub wall: Duration,
}

/// A sweep's set-up.
#[derive(Clone, Debug)]
pub struct SweepSpec<'a> {
    /// Scenario file name (for the header).
    pub scenario: String,
    /// The run swept.
    pub run: Run,
    /// The plant FMU.
    pub plant: &'a OpenedFmu,
    /// The controller FMU.
    pub controller: &'a OpenedFmu,
    /// The robot's hardware, for a run with it ([`Run::hardware`]; required then).
    pub hardware: Option<&'a HardwareFmus>,
    /// x axis.
    pub x: Axis,
    /// y axis.
    pub y: Axis,
    /// Success criterion.
    pub criterion: Criterion,
    /// `(i, n)`: only the points with index % n == i.
    pub shard: (usize, usize),
    /// Worker threads (default: rayon's, the number of cores).
    pub threads: Option<usize>,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
    /// Sweep even a grid above [`twr_common::limits::CONFIRM_POINTS`] points.
    pub yes: bool,
    /// Set from another thread to stop the sweep (it returns an error saying so).
    pub cancel: Option<&'a AtomicBool>,
}

/// The result of a sweep.
#[derive(Clone, Debug)]
pub struct SweepResult {
    /// The map (this shard's points).
    pub csv: RegionCsv,
    /// Counters.
    pub stats: SweepStats,
}

/// The start values of one point (parsed).
struct PointSetup {
    plant: Vec<(String, StartValue)>,
    controller: Vec<(String, StartValue)>,
    /// The hardware's, in the master's order (drive, encoder, imu), with the hardware.
    hardware: Option<[Vec<(String, StartValue)>; 3]>,
    v_ref: f64,
    /// The body starts on the ground (|θ0 + α| ≥ π/2): not simulated.
    on_ground: bool,
    /// The plant's robot (the run's, or a sampled one).
    params: Params,
}

/// The start values of the point with SI values `values`, or `None` if it is infeasible
/// (a slope without equilibrium).
fn point_setup(
    run: &Run,
    pmd: &ModelDescription,
    cmd: &ModelDescription,
    hardware: Option<&HardwareFmus>,
    values: &PointValues,
) -> Result<Option<PointSetup>> {
    let mut params = run.params;
    let mut plant = run.plant.clone();
    let mut controller = run.controller_parameters.clone();
    let mut v_ref = run.v_ref.at(0.0);
    let mut slope_swept = false;
    if let Some(factors) = values.robot {
        // Only the plant's robot changes; the controller keeps its design.
        let nominal = [run.params.M, run.params.I_p, run.params.l];
        let [m, i_p, l] = std::array::from_fn(|j| nominal[j] * factors[j]);
        (params.M, params.I_p, params.l) = (m, i_p, l);
        for (name, v) in SAMPLED_PARAMETERS.iter().zip([m, i_p, l]) {
            plant.push(((*name).to_owned(), format!("{v:?}")));
        }
    }
    for &(var, v) in &values.vars {
        let text = format!("{v:?}");
        match var {
            Var::Theta0 | Var::ThetaDot0 | Var::XDot0 => plant.push((var.name().to_owned(), text)),
            Var::X0 => {
                if cmd.find("x0").is_some() {
                    controller.push(("x0".to_owned(), text.clone()));
                }
                plant.push(("x0".to_owned(), text));
            }
            Var::VRef => v_ref = v,
            Var::Slope => slope_swept = true,
        }
    }
    if let Some(&(_, slope)) = values.vars.iter().find(|(var, _)| *var == Var::Slope) {
        if equilibrium(&params, slope).is_err() {
            return Ok(None);
        }
        let text = format!("{slope:?}");
        plant.push(("terrain".to_owned(), "incline".to_owned()));
        plant.push(("slope".to_owned(), text.clone()));
        if cmd.find("design_slope").is_some() {
            controller.push(("design_slope".to_owned(), text));
        }
    }
    if run.infeasible.is_some() && !slope_swept {
        return Ok(None);
    }
    // Later entries override earlier ones of the same name.
    let dedup = |values: Vec<(String, String)>| {
        let mut out: Vec<(String, String)> = Vec::new();
        for (n, v) in values {
            out.retain(|(m, _)| *m != n);
            out.push((n, v));
        }
        out
    };
    let plant = dedup(plant);
    let incline = plant
        .iter()
        .any(|(n, v)| n == "terrain" && v.trim() == "incline");
    let slope = if incline {
        Run::real(&plant, "slope").unwrap_or(0.0)
    } else {
        0.0
    };
    let theta0 = Run::real(&plant, "theta0").unwrap_or(0.0);
    let hardware = match (&run.hardware, hardware) {
        (Some(settings), Some(fmus)) => {
            let of = |element: &str| -> Result<Vec<(String, StartValue)>> {
                let mut start = settings.start_values(element);
                if element == "imu"
                    && let Some(seed) = values.noise_seed
                {
                    start.push(("seed".to_owned(), seed.to_string()));
                }
                let md = &fmus
                    .of(element)
                    .expect("an element of the hardware")
                    .model_description;
                parse_start_values(md, &dedup(start))
            };
            Some([of("drive")?, of("encoder")?, of("imu")?])
        }
        (Some(_), None) => bail!(
            "run {:?} has the robot's hardware: its FMUs are not open",
            run.name
        ),
        (None, _) => None,
    };
    Ok(Some(PointSetup {
        on_ground: fall_margin(theta0, slope) >= 0.0,
        plant: parse_start_values(pmd, &plant)?,
        controller: parse_start_values(cmd, &dedup(controller))?,
        hardware,
        v_ref,
        params,
    }))
}

/// The plant outputs the verdict reads, resolved once.
struct Probe {
    /// theta, theta_dot, alpha, x_dot.
    reals: [u32; 4],
    /// fallen, lifted, slipping: the plant's own flags.
    flags: [u32; 3],
    /// The controller's torque output (the certified set's first-step check).
    torque: Option<u32>,
}

/// Where one worker finds each of the probe's Reals: in the master's buffers (a
/// controller input fed by it) or at a position of its own fmi2GetReal.
#[derive(Clone, Copy)]
enum RealSource {
    Propagated(Propagated),
    Read(usize),
}

fn output_vr(md: &ModelDescription, name: &str) -> Result<u32> {
    md.find(name)
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.value_reference)
        .ok_or_else(|| anyhow!("{} has no output \"{name}\"", md.model_name))
}

impl Probe {
    fn new(plant: &ModelDescription, controller: &ModelDescription) -> Result<Self> {
        let vr = |name| output_vr(plant, name);
        Ok(Probe {
            reals: [vr("theta")?, vr("theta_dot")?, vr("alpha")?, vr("x_dot")?],
            flags: [vr("fallen")?, vr("lifted")?, vr("slipping")?],
            torque: output_vr(controller, "T").ok(),
        })
    }
}

/// How one point's simulation ended.
struct Outcome {
    verdict: Verdict,
    t_end: f64,
    steps: u64,
}

impl Outcome {
    fn at(verdict: Verdict, t_end: f64, steps: u64) -> Self {
        Outcome {
            verdict,
            t_end,
            steps,
        }
    }
}

/// The input the speed reference drives.
const V_REF: &str = "controller.v_ref";

/// One worker: its master (plant, controller) and what it reads.
struct Worker<'w> {
    master: Master<'w>,
    probe: &'w Probe,
    /// theta, theta_dot, alpha, x_dot.
    sources: [RealSource; 4],
    /// The probe's Reals that no input feeds: read with one fmi2GetReal per step.
    own_reals: Vec<u32>,
    has_v_ref: bool,
    /// The controller's place in the master (after the drive in the loop with the
    /// hardware).
    controller: usize,
}

impl<'w> Worker<'w> {
    fn new(master: Master<'w>, probe: &'w Probe, has_v_ref: bool, controller: usize) -> Self {
        let mut own_reals = Vec::new();
        let sources = probe.reals.map(|vr| match master.propagated(0, vr) {
            Some(p) => RealSource::Propagated(p),
            None => {
                own_reals.push(vr);
                RealSource::Read(own_reals.len() - 1)
            }
        });
        Worker {
            master,
            probe,
            sources,
            own_reals,
            has_v_ref,
            controller,
        }
    }
}

impl Worker<'_> {
    fn simulate(
        &mut self,
        setup: PointSetup,
        c: &Criterion,
        h: f64,
        signal: &Signal,
        swept_v_ref: bool,
        certified: Option<&CertifiedSet>,
    ) -> Result<Outcome> {
        if setup.on_ground {
            return Ok(Outcome::at(Verdict::Fell, 0.0, 0));
        }
        let params = setup.params;
        let v_ref = if swept_v_ref {
            Signal::Constant(setup.v_ref)
        } else {
            signal.clone()
        };
        if self.has_v_ref {
            self.master.set_signal(V_REF, v_ref.clone())?;
        }
        let m = &mut self.master;
        let start = match setup.hardware {
            // The master's order: plant, drive, controller, encoder, imu.
            Some([drive, encoder, imu]) => vec![setup.plant, drive, setup.controller, encoder, imu],
            None => vec![setup.plant, setup.controller],
        };
        m.enter_initialization(start, 0.0, c.horizon)?;
        if m.propagate(0.0)
            .and_then(|()| m.exit_initialization())
            .is_err()
        {
            // The design was refused (e.g. a Riccati failure).
            return Ok(Outcome::at(Verdict::Infeasible, 0.0, 0));
        }
        let steps = (c.horizon / h - 1e-9).ceil() as u64;
        let mut held_since: Option<f64> = None;
        // The controller's speed-error integral, advanced with its own arithmetic.
        let mut integral = 0.0;
        // θ_e(α) costs two asin; α is constant on a plane, so keep the last one.
        let mut theta_e_at = (0.0f64, theta_e(&params, 0.0));
        let (mut own, mut flags) = (vec![0.0; self.own_reals.len()], [false; 3]);
        for k in 0..=steps {
            let t = k as f64 * h;
            self.master.propagate(t)?;
            let plant = self.master.instance(0);
            if !own.is_empty() {
                plant.get_real(&self.own_reals, &mut own)?;
            }
            plant.get_boolean(&self.probe.flags, &mut flags)?;
            let [theta, theta_dot, alpha, x_dot] = self.sources.map(|s| match s {
                RealSource::Propagated(p) => self.master.propagated_value(p),
                RealSource::Read(i) => own[i],
            });
            let [fallen, lifted, slipping] = flags;
            for (flag, verdict) in [
                (fallen, Verdict::Fell),
                (lifted, Verdict::Lifted),
                (slipping, Verdict::Slipped),
            ] {
                if flag {
                    return Ok(Outcome::at(verdict, t, k));
                }
            }
            let v_now = v_ref.at(t);
            if let Some(set) = certified {
                if k == 0 {
                    self.check_torque(set, x_dot, theta, theta_dot, alpha, v_now)?;
                }
                if set.contains(&set.state(integral, x_dot, theta, theta_dot)) {
                    return Ok(Outcome::at(Verdict::Certified, t, k));
                }
            }
            if c.kind != Kind::Certified {
                if alpha.to_bits() != theta_e_at.0.to_bits() {
                    theta_e_at = (alpha, theta_e(&params, alpha));
                }
                let inside = c.in_box(theta - theta_e_at.1, theta_dot, x_dot - v_now);
                if c.hold > 0.0 {
                    if inside {
                        let since = *held_since.get_or_insert(t);
                        if t - since >= c.hold - 1e-9 {
                            return Ok(Outcome::at(Verdict::Converged, t, k));
                        }
                    } else {
                        held_since = None;
                    }
                } else if k == steps && inside {
                    return Ok(Outcome::at(Verdict::Converged, t, k));
                }
            }
            if k == steps {
                break;
            }
            if let Some(end) = self.master.step(t, h)? {
                if end.component != 0 {
                    let name = &self.master.components()[end.component].name;
                    bail!("the {name} ended the run at t = {t} s");
                }
                return Ok(Outcome::at(Verdict::Fell, end.time, k + 1));
            }
            integral += (x_dot - v_now) * h;
        }
        let undecided = if c.kind == Kind::Certified {
            Verdict::Undecided
        } else {
            Verdict::NotConverged
        };
        Ok(Outcome::at(undecided, steps as f64 * h, steps))
    }

    /// The certificate is about the library law: the controller FMU must compute the same
    /// torque at the first step (it would not if a parameter were read differently).
    fn check_torque(
        &self,
        set: &CertifiedSet,
        x_dot: f64,
        theta: f64,
        theta_dot: f64,
        alpha: f64,
        v_ref: f64,
    ) -> Result<()> {
        let Some(vr) = self.probe.torque else {
            bail!("the controller has no output T for the certified set's check");
        };
        let mut fmu = [0.0];
        self.master
            .instance(self.controller)
            .get_real(&[vr], &mut fmu)?;
        let library = set.torque(&Measurement {
            x_dot,
            theta,
            theta_dot,
            alpha,
            phi: 0.0,
            v_ref,
        });
        ensure!(
            (fmu[0] - library).abs() <= 1e-9 * (1.0 + library.abs()),
            "the certified set's controller gives T = {library} N m where the FMU gives {} N m at the first step: the certificate would not describe this loop (run with --no-certified-stop)",
            fmu[0]
        );
        Ok(())
    }
}

/// What every point of a study shares, checked and computed once: the criterion (its
/// certified stop dropped where no set applies) and the certified sets. It owns all it
/// holds, so a caller that computes a study in many pieces keeps one.
pub struct StudySetup {
    criterion: Criterion,
    /// One certified set for every point.
    certified: Option<CertifiedSet>,
    /// Why no set applies, when the criterion would use one.
    certificate_note: Option<String>,
    /// One set per swept slope (computed when a worker first needs it, shared by all).
    per_slope: Option<Mutex<HashMap<u64, Option<Arc<CertifiedSet>>>>>,
    has_v_ref: bool,
    steps_per_point: u64,
}

impl StudySetup {
    fn new(
        run: &Run,
        plant: &OpenedFmu,
        controller: &OpenedFmu,
        hardware: Option<&HardwareFmus>,
        grid: &Grid,
        criterion: Criterion,
    ) -> Result<Self> {
        run.check(&plant.model_description, &controller.model_description)?;
        match (&run.hardware, hardware) {
            (Some(_), None) => bail!(
                "run {:?} has the robot's hardware: open its FMUs (TwrDrive, TwrImu, TwrEncoder) for the study",
                run.name
            ),
            (Some(_), Some(fmus)) => run.check_hardware(&[
                ("drive", &fmus.drive.model_description),
                ("imu", &fmus.imu.model_description),
                ("encoder", &fmus.encoder.model_description),
            ])?,
            (None, _) => ensure!(
                !grid.samples_seeds(),
                "a seeds dimension samples the IMU's noise: run {:?} has no hardware (hardware = true, or an imu table)",
                run.name
            ),
        }
        let mut c = criterion;
        for (name, value) in [
            ("--tol-theta-deg", c.tol_theta),
            ("--tol-rate", c.tol_rate),
            ("--tol-speed", c.tol_speed),
        ] {
            ensure!(
                value.is_finite() && value > 0.0,
                "{name}: {} is not a positive number",
                limits::num(value)
            );
        }
        ensure!(
            c.hold.is_finite() && c.hold >= 0.0,
            "the hold {} s is not a number >= 0",
            limits::num(c.hold)
        );
        let steps_per_point = limits::steps(0.0, c.horizon, run.step, "--horizon/--step")?;
        ensure!(
            c.hold <= c.horizon,
            "--horizon {} s is shorter than the hold of {} s: no point could converge",
            limits::num(c.horizon),
            limits::num(c.hold)
        );
        // Checked here, not first by a worker.
        Probe::new(&plant.model_description, &controller.model_description)?;
        let refuse = |why: String| -> Result<(Option<CertifiedSet>, Option<String>, bool)> {
            if c.kind == Kind::Certified {
                bail!("--criterion certified: this run has no certified set: {why}")
            }
            Ok((None, Some(why), false))
        };
        let (certified, certificate_note, slope_sets) = if c.uses_certificate() {
            match scope(&grid.dims) {
                _ if run.hardware.is_some() => refuse(
                    "the certified sets are the ideal loop's, not the loop with the robot's hardware"
                        .to_owned(),
                )?,
                Ok(Scope::One) => match CertifiedSet::of_run(run, &grid.dims, c.prove) {
                    Ok(set) => (Some(set), None, false),
                    Err(why) => refuse(why)?,
                },
                Ok(Scope::PerSlope) => (
                    None,
                    Some("one certified set per slope (not drawn)".to_owned()),
                    true,
                ),
                Err(why) => refuse(why)?,
            }
        } else {
            (None, None, false)
        };
        if certified.is_none() && !slope_sets {
            c.certified_stop = false;
        }
        let has_v_ref = controller
            .model_description
            .find("v_ref")
            .is_some_and(|v| v.causality == Causality::Input);
        Ok(StudySetup {
            criterion: c,
            certified,
            certificate_note,
            per_slope: slope_sets.then(|| Mutex::new(HashMap::new())),
            has_v_ref,
            steps_per_point,
        })
    }

    /// The criterion as applied (certified stop off where no set applies).
    pub fn criterion(&self) -> Criterion {
        self.criterion
    }

    /// The certified set's level, if one set covers every point.
    pub fn certified_level(&self) -> Option<f64> {
        self.certified.as_ref().map(|s| s.certificate.level)
    }

    /// Why no single set applies, when the criterion would use one.
    pub fn certificate_note(&self) -> Option<&str> {
        self.certificate_note.as_deref()
    }
}

/// A study's set-up with the FMUs that run its points.
struct Engine<'a> {
    run: &'a Run,
    plant: &'a OpenedFmu,
    controller: &'a OpenedFmu,
    hardware: Option<&'a HardwareFmus>,
    grid: &'a Grid,
    setup: &'a StudySetup,
    probe: Probe,
}

/// The outcomes of some points of a grid, by index.
struct Evaluated {
    outcomes: Vec<(u64, Outcome)>,
    plant_instances: usize,
    controller_instances: usize,
    simulated: usize,
    steps: u64,
}

/// How the points are run: threads, progress bar, cancellation.
#[derive(Clone, Copy)]
struct Execution<'a> {
    threads: Option<usize>,
    progress: bool,
    cancel: Option<&'a AtomicBool>,
}

impl<'a> Engine<'a> {
    fn new(
        run: &'a Run,
        (plant, controller, hardware): (&'a OpenedFmu, &'a OpenedFmu, Option<&'a HardwareFmus>),
        grid: &'a Grid,
        setup: &'a StudySetup,
    ) -> Result<Self> {
        Ok(Engine {
            run,
            plant,
            controller,
            hardware: run.hardware.as_ref().and(hardware),
            grid,
            setup,
            probe: Probe::new(&plant.model_description, &controller.model_description)?,
        })
    }

    /// The certified set of a point: the sweep's, or its slope's (None: no set there).
    fn set_of(&self, values: &PointValues) -> Option<Arc<CertifiedSet>> {
        let per_slope = self.setup.per_slope.as_ref()?;
        let &(_, slope) = values.vars.iter().find(|(var, _)| *var == Var::Slope)?;
        let key = slope.to_bits();
        if let Some(found) = per_slope.lock().ok()?.get(&key) {
            return found.clone();
        }
        let set = CertifiedSet::of_run_on_slope(self.run, slope, self.setup.criterion.prove)
            .ok()
            .map(Arc::new);
        per_slope.lock().ok()?.insert(key, set.clone());
        set
    }

    /// Runs the points `indices` on a rayon pool, one plant and one controller instance
    /// per worker thread; the outcomes sorted by index.
    fn evaluate(&self, indices: &[u64], how: Execution) -> Result<Evaluated> {
        let threads = match how.threads {
            Some(t) => limits::threads(t, "threads =")?,
            None => rayon::current_num_threads(),
        }
        // No more threads than points: the others would have nothing to do.
        .min(indices.len().max(1));
        let swept_v_ref = self.grid.axis_of(Var::VRef).is_some();
        let (c, h, spec) = (&self.setup.criterion, self.run.step, self);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .context("building the thread pool")?;
        let bar = if how.progress && !twr_common::verbosity::quiet() {
            indicatif::ProgressBar::new(indices.len() as u64)
        } else {
            indicatif::ProgressBar::hidden()
        };
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} points, {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let next = AtomicUsize::new(0);
        let abort = AtomicBool::new(false);
        let (plant_count, ctrl_count) = (AtomicUsize::new(0), AtomicUsize::new(0));
        type PerThread = (Vec<(u64, Outcome)>, u64, usize);
        let per_thread: Vec<Result<PerThread>> = pool.broadcast(|_| {
            let run = || -> Result<PerThread> {
                let signals = if spec.setup.has_v_ref {
                    vec![(V_REF.to_owned(), spec.run.v_ref.clone())]
                } else {
                    Vec::new()
                };
                let (master, controller_index) = match spec.hardware {
                    None => {
                        let components = [
                            ("plant".to_owned(), spec.plant),
                            ("controller".to_owned(), spec.controller),
                        ];
                        (Master::new(&components, &[], &signals)?, 1)
                    }
                    Some(hw) => {
                        let components: Vec<(String, &OpenedFmu)> =
                            crate::platform::element_fmus(spec.plant, spec.controller, |e| {
                                hw.of(e).context("an element of the hardware")
                            })?
                            .into_iter()
                            .map(|(e, fmu)| (e.to_owned(), fmu))
                            .collect();
                        let connections =
                            crate::platform::connections(&spec.controller.model_description);
                        (
                            Master::wired(&components, &connections, &signals, false)?,
                            crate::platform::CONTROLLER,
                        )
                    }
                };
                plant_count.fetch_add(1, Ordering::Relaxed);
                ctrl_count.fetch_add(1, Ordering::Relaxed);
                let mut worker =
                    Worker::new(master, &spec.probe, spec.setup.has_v_ref, controller_index);
                let (mut outcomes, mut steps, mut simulated) = (Vec::new(), 0, 0);
                while !abort.load(Ordering::Relaxed) {
                    if how.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                        bail!("interrupted");
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&index) = indices.get(k) else { break };
                    if twr_import::watchdog::running() {
                        twr_import::watchdog::set_context(format!(
                            "region point {}",
                            spec.describe(index)
                        ));
                    }
                    let values = spec.grid.values(index);
                    let slope_set = spec.set_of(&values);
                    let setup = point_setup(
                        spec.run,
                        &spec.plant.model_description,
                        &spec.controller.model_description,
                        spec.hardware,
                        &values,
                    )?;
                    let outcome = match setup {
                        None => Outcome::at(Verdict::Infeasible, 0.0, 0),
                        Some(setup) => {
                            simulated += usize::from(!setup.on_ground);
                            worker
                                .simulate(
                                    setup,
                                    c,
                                    h,
                                    &spec.run.v_ref,
                                    swept_v_ref,
                                    spec.setup.certified.as_ref().or(slope_set.as_deref()),
                                )
                                .with_context(|| spec.describe(index))?
                        }
                    };
                    steps += outcome.steps;
                    outcomes.push((index, outcome));
                    bar.inc(1);
                }
                Ok((outcomes, steps, simulated))
            };
            let result = run();
            if result.is_err() {
                abort.store(true, Ordering::Relaxed);
            }
            result
        });
        bar.finish_and_clear();
        let mut all = Evaluated {
            outcomes: Vec::with_capacity(indices.len()),
            plant_instances: plant_count.into_inner(),
            controller_instances: ctrl_count.into_inner(),
            simulated: 0,
            steps: 0,
        };
        // An interruption wins over the errors it caused elsewhere.
        if how.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            bail!("interrupted");
        }
        for r in per_thread {
            let (o, s, n) = r?;
            all.outcomes.extend(o);
            all.steps += s;
            all.simulated += n;
        }
        all.outcomes.sort_by_key(|(i, _)| *i);
        Ok(all)
    }

    /// "at theta0_deg = 3, theta_dot0 = 0.5" for an error at point `index`.
    fn describe(&self, index: u64) -> String {
        let parts: Vec<String> = self
            .grid
            .dims
            .iter()
            .zip(self.grid.coords(index))
            .map(|(d, i)| match d {
                Dimension::Range(a) => format!("{} = {}", a.column(), a.value(i)),
                Dimension::Robots(_) => format!("robot = {i}"),
                Dimension::Seeds(s) => format!("seed = {} (sample {i})", s.seed_of(i)),
            })
            .collect();
        format!("at {}", parts.join(", "))
    }
}

/// Sweeps the grid (this shard's points) on a rayon pool, one plant and one controller
/// instance per worker thread.
pub fn sweep(spec: &SweepSpec) -> Result<SweepResult> {
    let started = Instant::now();
    let (i_shard, n_shard) = spec.shard;
    ensure!(
        n_shard >= 1 && i_shard < n_shard,
        "bad shard {i_shard}/{n_shard}"
    );
    ensure!(
        spec.x.var != spec.y.var,
        "--x and --y sweep the same variable {}: choose two different ones",
        spec.x.var.name()
    );
    let grid = Grid::new(vec![Dimension::Range(spec.x), Dimension::Range(spec.y)])?;
    let setup = StudySetup::new(
        &spec.run,
        spec.plant,
        spec.controller,
        spec.hardware,
        &grid,
        spec.criterion,
    )?;
    let engine = Engine::new(
        &spec.run,
        (spec.plant, spec.controller, spec.hardware),
        &grid,
        &setup,
    )?;
    let threads = match spec.threads {
        Some(t) => limits::threads(t, "threads =")?,
        None => rayon::current_num_threads(),
    };
    let points = limits::grid_points(spec.x.n, spec.y.n, setup.steps_per_point, threads, spec.yes)?;
    let indices: Vec<u64> = (0..points)
        .filter(|i| i % n_shard as u64 == i_shard as u64)
        .collect();
    let done = engine.evaluate(
        &indices,
        Execution {
            threads: Some(threads),
            progress: spec.progress,
            cancel: spec.cancel,
        },
    )?;
    let nx = spec.x.n as u64;
    let points = done
        .outcomes
        .iter()
        .map(|(index, o)| Point {
            index: *index as usize,
            x: spec.x.value((index % nx) as usize),
            y: spec.y.value((index / nx) as usize),
            verdict: o.verdict,
            t_end: o.t_end,
        })
        .collect();
    let lfbc = RegionHeader::is_lfbc_plane(&spec.run.controller, &spec.x, &spec.y)
        .then(|| LfbcSetup::of_run(&spec.run));
    let header = RegionHeader {
        scenario: spec.scenario.clone(),
        run: spec.run.name.clone(),
        controller: spec.run.controller.clone(),
        preset: spec.run.preset.name().to_owned(),
        x: spec.x,
        y: spec.y,
        criterion: setup.criterion,
        step: spec.run.step,
        lfbc,
        certificate: setup.certified.as_ref().map(|s| CertifiedSlice {
            certificate: s.certificate.clone(),
            start: ["x_dot0", "theta0", "theta_dot0"]
                .map(|name| Run::real(&spec.run.plant, name).unwrap_or(0.0)),
        }),
        certificate_note: setup.certificate_note.clone(),
        shard: spec.shard,
    };
    Ok(SweepResult {
        csv: RegionCsv { header, points },
        stats: SweepStats {
            threads,
            plant_instances: done.plant_instances,
            controller_instances: done.controller_instances,
            simulated: done.simulated,
            steps: done.steps,
            wall: started.elapsed(),
        },
    })
}

/// A study: any grid (see [`Grid`]) over one scenario run, computed by index ranges.
#[derive(Clone, Debug)]
pub struct Study<'a> {
    /// The run.
    pub run: Run,
    /// The plant FMU.
    pub plant: &'a OpenedFmu,
    /// The controller FMU.
    pub controller: &'a OpenedFmu,
    /// The robot's hardware, for a run with it ([`Run::hardware`]; required then).
    pub hardware: Option<&'a HardwareFmus>,
    /// The grid.
    pub grid: Grid,
    /// Success criterion (its certified stop applies where [`CertifiedSet`] has a set:
    /// not with a swept speed reference or sampled robots).
    pub criterion: Criterion,
}

/// The outcomes of the points `start..start + verdicts.len()` of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyChunk {
    /// First index.
    pub start: u64,
    /// Each point's verdict.
    pub verdicts: Vec<Verdict>,
    /// Each point's end time \[s\] (its verdict's instant).
    pub t_end: Vec<f64>,
    /// Points simulated (not infeasible, not on the ground).
    pub simulated: usize,
    /// Communication steps over all points.
    pub steps: u64,
}

impl Study<'_> {
    /// Checks the set-up and computes what every point shares (the certified sets): once
    /// per study, however many pieces it is computed in.
    pub fn setup(&self) -> Result<StudySetup> {
        StudySetup::new(
            &self.run,
            self.plant,
            self.controller,
            self.hardware,
            &self.grid,
            self.criterion,
        )
    }

    /// Number of points.
    pub fn points(&self) -> Result<u64> {
        self.grid
            .points()
            .ok_or_else(|| anyhow!("the grid has more than 2^64 points"))
    }

    /// Computes the points `range` with `setup` (from [`Study::setup`] of this study) on
    /// `threads` threads (default: the number of cores); `cancel`, set from another
    /// thread, stops it with an error.
    pub fn evaluate(
        &self,
        setup: &StudySetup,
        range: Range<u64>,
        threads: Option<usize>,
        cancel: Option<&AtomicBool>,
    ) -> Result<StudyChunk> {
        let points = self.points()?;
        ensure!(
            range.start <= range.end && range.end <= points,
            "points {}..{} are not inside the grid's 0..{points}",
            range.start,
            range.end
        );
        ensure!(
            range.end - range.start <= limits::MAX_POINTS,
            "{} points at once: more than the {} a chunk can hold; compute smaller ranges",
            range.end - range.start,
            limits::num(limits::MAX_POINTS as f64)
        );
        let engine = Engine::new(
            &self.run,
            (self.plant, self.controller, self.hardware),
            &self.grid,
            setup,
        )?;
        let indices: Vec<u64> = range.clone().collect();
        let done = engine.evaluate(
            &indices,
            Execution {
                threads,
                progress: false,
                cancel,
            },
        )?;
        Ok(StudyChunk {
            start: range.start,
            verdicts: done.outcomes.iter().map(|(_, o)| o.verdict).collect(),
            t_end: done.outcomes.iter().map(|(_, o)| o.t_end).collect(),
            simulated: done.simulated,
            steps: done.steps,
        })
    }
}
