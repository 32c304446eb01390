//! The sweep engine: every point of the grid (or of a shard) co-simulated through the
//! FMUs, in parallel, until it converges, falls or reaches the horizon.
//!
//! Speed: every worker thread runs one [`Master`] (one plant and one controller
//! instance) over all its points, with fmi2Reset between them, and reads per step only
//! the plant outputs the verdict needs (pitch, pitch rate, contact angle and the plant's
//! own `fallen`, `lifted` and `slipping` flags) with one batched get of each type; it
//! records no trajectory.

use std::collections::HashMap;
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
use crate::limits;
use crate::master::{Master, Propagated, parse_start_values};
use crate::metrics::theta_e;
use crate::scenario::Run;
use crate::signal::Signal;
use crate::simulate::StartValue;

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
    /// Sweep even a grid above [`crate::limits::CONFIRM_POINTS`] points.
    pub yes: bool,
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
    v_ref: f64,
    /// The body starts on the ground (|θ0 + α| ≥ π/2): not simulated.
    on_ground: bool,
}

/// The start values of the point with SI values `(vx, vy)`, or `None` if it is
/// infeasible (a slope without equilibrium).
fn point_setup(spec: &SweepSpec, params: &Params, vx: f64, vy: f64) -> Result<Option<PointSetup>> {
    let (pmd, cmd) = (
        &spec.plant.model_description,
        &spec.controller.model_description,
    );
    let mut plant = spec.run.plant.clone();
    let mut controller = spec.run.controller_parameters.clone();
    let mut v_ref = spec.run.v_ref.at(0.0);
    let mut slope_swept = false;
    for (axis, v) in [(&spec.x, vx), (&spec.y, vy)] {
        let text = format!("{v:?}");
        match axis.var {
            Var::Theta0 | Var::ThetaDot0 | Var::XDot0 => {
                plant.push((axis.var.name().to_owned(), text))
            }
            Var::X0 => {
                if cmd.find("x0").is_some() {
                    controller.push(("x0".to_owned(), text.clone()));
                }
                plant.push(("x0".to_owned(), text));
            }
            Var::VRef => v_ref = v,
            Var::Slope => {
                slope_swept = true;
                if equilibrium(params, v).is_err() {
                    return Ok(None);
                }
                plant.push(("terrain".to_owned(), "incline".to_owned()));
                plant.push(("slope".to_owned(), text.clone()));
                if cmd.find("design_slope").is_some() {
                    controller.push(("design_slope".to_owned(), text));
                }
            }
        }
    }
    if spec.run.infeasible.is_some() && !slope_swept {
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
    Ok(Some(PointSetup {
        on_ground: fall_margin(theta0, slope) >= 0.0,
        plant: parse_start_values(pmd, &plant)?,
        controller: parse_start_values(cmd, &dedup(controller))?,
        v_ref,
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
    params: Params,
}

impl<'w> Worker<'w> {
    fn new(master: Master<'w>, probe: &'w Probe, has_v_ref: bool, params: Params) -> Self {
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
            params,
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
        let v_ref = if swept_v_ref {
            Signal::Constant(setup.v_ref)
        } else {
            signal.clone()
        };
        if self.has_v_ref {
            self.master.set_signal(V_REF, v_ref.clone())?;
        }
        let m = &mut self.master;
        m.enter_initialization(vec![setup.plant, setup.controller], 0.0, c.horizon)?;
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
        let mut theta_e_at = (0.0f64, theta_e(&self.params, 0.0));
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
                    theta_e_at = (alpha, theta_e(&self.params, alpha));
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
                    bail!("the controller ended the run at t = {t} s");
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
        self.master.instance(1).get_real(&[vr], &mut fmu)?;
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

/// Sweeps the grid (this shard's points) on a rayon pool, one plant and one controller
/// instance per worker thread.
pub fn sweep(spec: &SweepSpec) -> Result<SweepResult> {
    let started = Instant::now();
    let (i_shard, n_shard) = spec.shard;
    ensure!(
        n_shard >= 1 && i_shard < n_shard,
        "bad shard {i_shard}/{n_shard}"
    );
    spec.run.check(
        &spec.plant.model_description,
        &spec.controller.model_description,
    )?;
    let c = spec.criterion;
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
    let h = spec.run.step;
    let steps_per_point = limits::steps(0.0, c.horizon, h, "--horizon/--step")?;
    ensure!(
        c.hold <= c.horizon,
        "--horizon {} s is shorter than the hold of {} s: no point could converge",
        limits::num(c.horizon),
        limits::num(c.hold)
    );
    ensure!(
        spec.x.var != spec.y.var,
        "--x and --y sweep the same variable {}: choose two different ones",
        spec.x.var.name()
    );
    let params = spec.run.params;
    let probe = Probe::new(
        &spec.plant.model_description,
        &spec.controller.model_description,
    )?;
    let mut c = c;
    // One certified set for the sweep, or one per swept slope (computed when a worker
    // first needs it, shared by all).
    let per_slope: Mutex<HashMap<u64, Option<Arc<CertifiedSet>>>> = Mutex::new(HashMap::new());
    let refuse = |why: String| -> Result<(Option<CertifiedSet>, Option<String>, bool)> {
        if c.kind == Kind::Certified {
            bail!("--criterion certified: this run has no certified set: {why}")
        }
        Ok((None, Some(why), false))
    };
    let (certified, certificate_note, slope_sets) = if c.uses_certificate() {
        match scope(&spec.x, &spec.y) {
            Ok(Scope::One) => match CertifiedSet::of_run(&spec.run, &spec.x, &spec.y) {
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
    let slope_axis = if spec.x.var == Var::Slope {
        Some(&spec.x)
    } else if spec.y.var == Var::Slope {
        Some(&spec.y)
    } else {
        None
    };
    // The set of a point: the sweep's, or its slope's (None: no set for that slope).
    let set_of = |ix: usize, iy: usize| -> Option<Arc<CertifiedSet>> {
        if !slope_sets {
            return None;
        }
        let axis = slope_axis?;
        let slope = axis.si(if axis.var == spec.x.var { ix } else { iy });
        let key = slope.to_bits();
        if let Some(found) = per_slope.lock().ok()?.get(&key) {
            return found.clone();
        }
        let set = CertifiedSet::of_run_on_slope(&spec.run, slope)
            .ok()
            .map(Arc::new);
        per_slope.lock().ok()?.insert(key, set.clone());
        set
    };

    let has_v_ref = spec
        .controller
        .model_description
        .find("v_ref")
        .is_some_and(|v| v.causality == Causality::Input);
    let nx = spec.x.n;
    let threads = spec
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .max(1);
    let points = limits::grid_points(nx, spec.y.n, steps_per_point, threads, spec.yes)?;
    let indices: Vec<usize> = (0..points as usize)
        .filter(|i| i % n_shard == i_shard)
        .collect();
    let swept_v_ref = spec.x.var == Var::VRef || spec.y.var == Var::VRef;

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    let bar = if spec.progress && !crate::verbosity::quiet() {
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
    let per_thread: Vec<Result<(Vec<Point>, u64, usize)>> = pool.broadcast(|_| {
        let run = || -> Result<(Vec<Point>, u64, usize)> {
            let components = [
                ("plant".to_owned(), spec.plant),
                ("controller".to_owned(), spec.controller),
            ];
            let signals = if has_v_ref {
                vec![(V_REF.to_owned(), spec.run.v_ref.clone())]
            } else {
                Vec::new()
            };
            let master = Master::new(&components, &[], &signals)?;
            plant_count.fetch_add(1, Ordering::Relaxed);
            ctrl_count.fetch_add(1, Ordering::Relaxed);
            let mut worker = Worker::new(master, &probe, has_v_ref, params);
            let (mut points, mut steps, mut simulated) = (Vec::new(), 0, 0);
            while !abort.load(Ordering::Relaxed) {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&index) = indices.get(k) else { break };
                let (ix, iy) = (index % nx, index / nx);
                let (x, y) = (spec.x.value(ix), spec.y.value(iy));
                let slope_set = set_of(ix, iy);
                let outcome = match point_setup(spec, &params, spec.x.si(ix), spec.y.si(iy))? {
                    None => Outcome {
                        verdict: Verdict::Infeasible,
                        t_end: 0.0,
                        steps: 0,
                    },
                    Some(setup) => {
                        simulated += usize::from(!setup.on_ground);
                        worker
                            .simulate(
                                setup,
                                &c,
                                h,
                                &spec.run.v_ref,
                                swept_v_ref,
                                certified.as_ref().or(slope_set.as_deref()),
                            )
                            .with_context(|| format!("at x = {x}, y = {y}"))?
                    }
                };
                steps += outcome.steps;
                points.push(Point {
                    index,
                    x,
                    y,
                    verdict: outcome.verdict,
                    t_end: outcome.t_end,
                });
                bar.inc(1);
            }
            Ok((points, steps, simulated))
        };
        let result = run();
        if result.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        result
    });
    bar.finish_and_clear();
    let (mut points, mut steps, mut simulated) = (Vec::new(), 0, 0);
    for r in per_thread {
        let (p, s, n) = r?;
        points.extend(p);
        steps += s;
        simulated += n;
    }
    points.sort_by_key(|p| p.index);
    let lfbc = RegionHeader::is_lfbc_plane(&spec.run.controller, &spec.x, &spec.y)
        .then(|| LfbcSetup::of_run(&spec.run));
    let header = RegionHeader {
        scenario: spec.scenario.clone(),
        run: spec.run.name.clone(),
        controller: spec.run.controller.clone(),
        preset: spec.run.preset.name().to_owned(),
        x: spec.x,
        y: spec.y,
        criterion: c,
        step: h,
        lfbc,
        certificate: certified.map(|s| CertifiedSlice {
            certificate: s.certificate,
            start: ["x_dot0", "theta0", "theta_dot0"]
                .map(|name| Run::real(&spec.run.plant, name).unwrap_or(0.0)),
        }),
        certificate_note,
        shard: spec.shard,
    };
    Ok(SweepResult {
        csv: RegionCsv { header, points },
        stats: SweepStats {
            threads,
            plant_instances: plant_count.into_inner(),
            controller_instances: ctrl_count.into_inner(),
            simulated,
            steps,
            wall: started.elapsed(),
        },
    })
}
