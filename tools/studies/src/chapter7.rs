//! The thesis' chapter-7 experiments on its Segway-based robot, as data: each observation
//! names its run of `tools/scenarios/ch7-platform.toml` (the five-FMU loop with the
//! fitted platform, preset `segway-p133`), the thesis' words and the outcome they
//! report. [`evaluate`] runs each on the ideal loop (the same run without the hardware)
//! and on the platform over IMU noise seeds, with the success rate's Wilson interval;
//! [`search_baseline`] is stage two of the fit: the flat-ground observations of the
//! baseline as constraints over the two unknowns they turn on.

use anyhow::{Context, Result, anyhow};
use rayon::prelude::*;

use crate::metrics::Verdict;
use crate::region::rates::{Z95, wilson};
use crate::report::{FmuCache, simulate};
use crate::scenario::{Origin, Run, ScenarioFile, Setting};
use crate::scenarios::CHAPTER_7;

/// The scenario file's name in messages.
pub const SCENARIO_NAME: &str = "tools/scenarios/ch7-platform.toml";

/// What the thesis reports a run did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Stayed up to the end (balanced; a stalled run did not do what was asked).
    Balances,
    /// Fell.
    Falls,
    /// The wheels slipped.
    Slips,
    /// Did not complete the run balanced: fell, slipped, lifted off or stalled.
    Fails,
}

impl Outcome {
    /// Whether a run's verdict is this outcome (an infeasible or failed run is none).
    pub fn matches(self, v: &Verdict) -> bool {
        let ran = !matches!(v, Verdict::Infeasible(_) | Verdict::Failed(_));
        match self {
            Outcome::Balances => matches!(v, Verdict::Balanced),
            Outcome::Falls => matches!(v, Verdict::Fell { .. }),
            Outcome::Slips => matches!(v, Verdict::Slipped { .. }),
            Outcome::Fails => ran && !matches!(v, Verdict::Balanced),
        }
    }

    /// Its words.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Balances => "balances",
            Outcome::Falls => "falls",
            Outcome::Slips => "slips",
            Outcome::Fails => "fails",
        }
    }
}

/// One observation of chapter 7.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// The run of `ch7-platform.toml` that repeats it.
    pub run: &'static str,
    /// Figure or table.
    pub source: &'static str,
    /// What the thesis saw, paraphrased.
    pub thesis: &'static str,
    /// The outcome that is.
    pub outcome: Outcome,
    /// How we read it where the words leave room.
    pub reading: &'static str,
}

const fn obs(
    run: &'static str,
    source: &'static str,
    thesis: &'static str,
    outcome: Outcome,
    reading: &'static str,
) -> Observation {
    Observation {
        run,
        source,
        thesis,
        outcome,
        reading,
    }
}

/// Every observation, in the chapter's order.
pub const OBSERVATIONS: [Observation; 16] = [
    obs(
        "ch7-baseline-5deg",
        "Fig. 7-10",
        "baseline LQR recovers from 5° initial pitch (rapid small oscillations)",
        Outcome::Balances,
        "",
    ),
    obs(
        "ch7-baseline-10deg",
        "Fig. 7-10",
        "baseline LQR fails at an initial pitch of more than 5° (10°)",
        Outcome::Falls,
        "",
    ),
    obs(
        "ch7-baseline-0.1mps",
        "Fig. 7-8",
        "baseline LQR settles quickly at v_ref = 0.1 m/s",
        Outcome::Balances,
        "a step to 0.1 m/s at 1 s",
    ),
    obs(
        "ch7-baseline-0.3mps",
        "Fig. 7-9",
        "baseline LQR oscillates at v_ref = 0.3 m/s",
        Outcome::Balances,
        "oscillates and stays up (the settling time shows the oscillation)",
    ),
    obs(
        "ch7-baseline-0.5mps",
        "Fig. 7-9",
        "baseline LQR falls at v_ref = 0.5 m/s",
        Outcome::Falls,
        "",
    ),
    obs(
        "ch7-lfbc-5deg",
        "Fig. 7-11",
        "LFBC recovers from 5° quickly",
        Outcome::Balances,
        "",
    ),
    obs(
        "ch7-lfbc-10deg",
        "Fig. 7-12",
        "LFBC recovers from 10° quickly",
        Outcome::Balances,
        "",
    ),
    obs(
        "ch7-lfbc-60deg",
        "Fig. 7-13",
        "LFBC recovers from disturbances up to 60°",
        Outcome::Balances,
        "the disturbance as an initial pitch of 60°",
    ),
    obs(
        "ch7-lfbc-incline-10deg",
        "Ch. 7, with Figs. 7-11 to 7-13",
        "LFBC on the incline: the gains given did not make the system stable",
        Outcome::Fails,
        "the 10° ramp of Table 7-1, designed for it, current limit raised to 12 A",
    ),
    obs(
        "ch7-gs-ramp-5deg",
        "Table 7-1",
        "gain-scheduled LQR holds on the 5° ramp",
        Outcome::Balances,
        "held at v_ref = 0 (no position loop), 12 A",
    ),
    obs(
        "ch7-gs-ramp-10deg",
        "Table 7-1",
        "gain-scheduled LQR holds on the 10° ramp",
        Outcome::Balances,
        "held at v_ref = 0 (no position loop), 12 A",
    ),
    obs(
        "ch7-gs-ramp-15deg",
        "Table 7-1",
        "on the 15° ramp the wheels would constantly slip",
        Outcome::Slips,
        "mu = 0.22, inside (tan 10°, tan 15°) = (0.176, 0.268); 25 A (enough to hold it but for the slip)",
    ),
    obs(
        "ch7-gs-bump-0.05mps",
        "Fig. 7-20",
        "gain-scheduled LQR over the bump balanced at 0.05 m/s",
        Outcome::Balances,
        "alpha from the encoder; after a 1 m run-up, 3.2 m target; an 0.08 m bump of ch. 6's shape (9.8° at its steepest: ch. 6's 0.184 m one is beyond mu = 0.22); 12 A",
    ),
    obs(
        "ch7-gs-bump-0.4mps",
        "Fig. 7-20",
        "gain-scheduled LQR over the bump balanced at 0.40 m/s",
        Outcome::Balances,
        "as at 0.05 m/s; reaching the 3.2 m target counts (a stalled run does not balance)",
    ),
    obs(
        "ch7-gs-bump-0.7mps",
        "Fig. 7-20",
        "gain-scheduled LQR over the bump deteriorated at 0.7 m/s",
        Outcome::Fails,
        "deteriorated read as: does not complete the run balanced",
    ),
    obs(
        "ch7-baseline-bump-0.4mps",
        "Ch. 7, with Fig. 7-20",
        "the baseline LQR failed on the bump",
        Outcome::Fails,
        "at 0.4 m/s over the bump of the gain-scheduled runs, 12 A",
    ),
];

/// The file's runs, each checked against [`OBSERVATIONS`] (one run per observation, one
/// observation per run).
pub fn runs() -> Result<Vec<Run>> {
    let file = ScenarioFile::parse_named(CHAPTER_7, SCENARIO_NAME)?;
    let runs = file.runs()?;
    for o in &OBSERVATIONS {
        if !runs.iter().any(|r| r.name == o.run) {
            return Err(anyhow!("{SCENARIO_NAME} has no run {}", o.run));
        }
    }
    if let Some(r) = runs
        .iter()
        .find(|r| OBSERVATIONS.iter().all(|o| o.run != r.name))
    {
        return Err(anyhow!("{SCENARIO_NAME}: run {} observes nothing", r.name));
    }
    Ok(runs)
}

/// `run` with IMU seed `seed` (replacing the file's).
pub fn with_seed(run: &Run, seed: u64) -> Run {
    let mut run = run.clone();
    if let Some(hw) = &mut run.hardware {
        hw.imu.retain(|s| s.name != "seed");
        hw.imu.push(Setting {
            key: "seed".into(),
            name: "seed".into(),
            text: seed.to_string(),
            degrees: false,
            origin: Origin {
                file: "twr fit --seeds".into(),
                line: None,
            },
        });
    }
    run
}

/// `run` without the hardware: the ideal loop (exact states, instant torque).
pub fn ideal(run: &Run) -> Run {
    Run {
        hardware: None,
        ..run.clone()
    }
}

/// The verdict of one run (an error becomes [`Verdict::Failed`], as in `twr run`).
fn verdict(run: &Run, fmus: &FmuCache) -> Verdict {
    if let Some(why) = &run.infeasible {
        return Verdict::Infeasible(why.clone());
    }
    match simulate(run, fmus, false) {
        Ok((_, m)) => m.verdict,
        Err(e) => Verdict::Failed(format!("{e:#}")),
    }
}

/// One observation, checked.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The observation.
    pub observation: Observation,
    /// The ideal loop's verdict.
    pub ideal: Verdict,
    /// The platform's verdict with each seed 0, 1, ...
    pub platform: Vec<Verdict>,
}

impl Checked {
    /// Seeds whose run shows the thesis' outcome.
    pub fn agreeing(&self) -> usize {
        self.platform
            .iter()
            .filter(|v| self.observation.outcome.matches(v))
            .count()
    }

    /// The share of seeds showing the thesis' outcome and its 95 % Wilson interval.
    pub fn rate(&self) -> (f64, (f64, f64)) {
        let (k, n) = (self.agreeing(), self.platform.len());
        (k as f64 / n.max(1) as f64, wilson(k, n, Z95))
    }

    /// Whether the ideal loop shows the thesis' outcome.
    pub fn ideal_agrees(&self) -> bool {
        self.observation.outcome.matches(&self.ideal)
    }

    /// Whether the platform shows it in most seeds.
    pub fn platform_agrees(&self) -> bool {
        2 * self.agreeing() > self.platform.len()
    }

    /// Which loops show it, in words (the tables' last column).
    pub fn shown_by(&self) -> &'static str {
        match (self.ideal_agrees(), self.platform_agrees()) {
            (true, true) => "both",
            (false, true) => "**the platform only**",
            (true, false) => "the ideal loop only",
            (false, false) => "neither",
        }
    }

    /// The platform's verdict with seed 0, in words (– without seeds).
    pub fn first_platform_verdict(&self) -> String {
        self.platform
            .first()
            .map_or("–".to_owned(), |v| v.to_string())
    }
}

impl Observation {
    /// Its reading for a table cell (– where the words leave no room).
    pub fn reading_cell(&self) -> &'static str {
        if self.reading.is_empty() {
            "–"
        } else {
            self.reading
        }
    }
}

/// Every observation on the ideal loop and on the platform with `seeds` IMU seeds
/// (0, 1, ...), the runs spread over `threads` workers (rayon's default: one per core).
pub fn evaluate(fmus: &mut FmuCache, seeds: usize, threads: Option<usize>) -> Result<Vec<Checked>> {
    let runs = runs()?;
    for run in &runs {
        fmus.load_run(run)?;
    }
    let fmus = &*fmus;
    let jobs: Vec<(usize, Option<u64>)> = (0..OBSERVATIONS.len())
        .flat_map(|i| {
            std::iter::once((i, None)).chain((0..seeds as u64).map(move |s| (i, Some(s))))
        })
        .collect();
    let run_of = |i: usize| {
        runs.iter()
            .find(|r| r.name == OBSERVATIONS[i].run)
            .expect("checked by runs()")
    };
    let work = || -> Vec<Verdict> {
        jobs.par_iter()
            .map(|&(i, seed)| match seed {
                None => verdict(&ideal(run_of(i)), fmus),
                Some(s) => verdict(&with_seed(run_of(i), s), fmus),
            })
            .collect()
    };
    let verdicts = in_pool(threads, work)?;
    let mut verdicts = verdicts.into_iter();
    Ok(OBSERVATIONS
        .iter()
        .map(|&observation| Checked {
            observation,
            ideal: verdicts.next().expect("one per job"),
            platform: verdicts.by_ref().take(seeds).collect(),
        })
        .collect())
}

/// The baseline observations on flat ground: stage two's constraints.
pub const BASELINE_FLAT: [&str; 5] = [
    "ch7-baseline-5deg",
    "ch7-baseline-10deg",
    "ch7-baseline-0.1mps",
    "ch7-baseline-0.3mps",
    "ch7-baseline-0.5mps",
];

/// One start value of a search point: `element.variable` and its value.
pub type Override = (&'static str, f64);

/// One point of stage two.
#[derive(Clone, Debug)]
pub struct SearchPoint {
    /// Its start values, over the file's.
    pub overrides: Vec<Override>,
    /// The verdicts of [`BASELINE_FLAT`], in order (IMU seed 0).
    pub verdicts: Vec<Verdict>,
}

impl SearchPoint {
    /// Whether each observation's outcome is shown.
    pub fn matched(&self) -> Vec<bool> {
        BASELINE_FLAT
            .iter()
            .zip(&self.verdicts)
            .map(|(run, v)| observation(run).is_some_and(|o| o.outcome.matches(v)))
            .collect()
    }

    /// How many are.
    pub fn count(&self) -> usize {
        self.matched().iter().filter(|&&m| m).count()
    }

    /// Whether every observation is.
    pub fn explains_all(&self) -> bool {
        self.count() == BASELINE_FLAT.len()
    }

    /// The value of `target` at this point, if it sets it.
    pub fn value(&self, target: &str) -> Option<f64> {
        self.overrides
            .iter()
            .find(|(t, _)| *t == target)
            .map(|(_, v)| *v)
    }
}

/// The observation of run `run`.
pub fn observation(run: &str) -> Option<&'static Observation> {
    OBSERVATIONS.iter().find(|o| o.run == run)
}

/// Stage two of the fit: the baseline's flat-ground observations ([`BASELINE_FLAT`]) on
/// the platform at each point of `points` (start values over the file's, IMU seed 0).
pub fn search_baseline(
    fmus: &mut FmuCache,
    points: &[Vec<Override>],
    threads: Option<usize>,
) -> Result<Vec<SearchPoint>> {
    let runs = runs()?;
    let base: Vec<&Run> = BASELINE_FLAT
        .iter()
        .map(|name| {
            runs.iter()
                .find(|r| r.name == *name)
                .expect("checked by runs()")
        })
        .collect();
    for run in &base {
        fmus.load_run(run)?;
    }
    let fmus = &*fmus;
    let work = || -> Vec<SearchPoint> {
        points
            .par_iter()
            .map(|overrides| SearchPoint {
                overrides: overrides.clone(),
                verdicts: base
                    .iter()
                    .map(|run| verdict(&with_overrides(&with_seed(run, 0), overrides), fmus))
                    .collect(),
            })
            .collect()
    };
    in_pool(threads, work)
}

/// `f` on `threads` workers (rayon's default pool without).
fn in_pool<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    Ok(match threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("starting the workers")?
            .install(f),
        None => f(),
    })
}

/// `run` with `overrides` (`drive.…`, `imu.…`, `encoder.…` on the hardware,
/// `controller.…`, `plant.…`) replacing its start values.
pub fn with_overrides(run: &Run, overrides: &[Override]) -> Run {
    let mut run = run.clone();
    for &(target, value) in overrides {
        let Some((element, name)) = target.split_once('.') else {
            continue;
        };
        let text = format!("{value:?}");
        match element {
            "controller" | "plant" => {
                let values = if element == "plant" {
                    &mut run.plant
                } else {
                    &mut run.controller_parameters
                };
                values.retain(|(n, _)| n != name);
                values.push((name.to_owned(), text));
            }
            part => {
                let Some(hw) = &mut run.hardware else {
                    continue;
                };
                let settings = match part {
                    "drive" => &mut hw.drive,
                    "imu" => &mut hw.imu,
                    _ => &mut hw.encoder,
                };
                settings.retain(|s| s.name != name);
                settings.push(Setting {
                    key: name.to_owned(),
                    name: name.to_owned(),
                    text,
                    degrees: false,
                    origin: Origin {
                        file: "twr fit (stage two)".into(),
                        line: None,
                    },
                });
            }
        }
    }
    run
}

/// What `twr fit` does.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// IMU seeds per observation on the platform.
    pub seeds: usize,
    /// Stage two's current limits \[A\].
    pub i_max: Vec<f64>,
    /// Stage two's speed-integral weights.
    pub q1: Vec<f64>,
    /// Stage two's timing values \[s\]: each of the controller's sample period (= its
    /// computation delay), the IMU's latency and the current loop's time constant.
    pub timing: Vec<f64>,
    /// The current limits \[A\] each observation the platform does not show is tried at.
    pub explain_i_max: Vec<f64>,
    /// Worker threads (rayon's default: one per core).
    pub threads: Option<usize>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            seeds: 100,
            i_max: vec![4.0, 5.0, 6.0, 8.0, 10.5, 12.0],
            q1: vec![1.0, 10.0, 100.0, 1000.0],
            timing: vec![0.0, 0.01, 0.02],
            explain_i_max: vec![5.0, 8.0, 12.0, 16.0, 20.0, 25.0],
            threads: None,
        }
    }
}

/// `twr fit`: stage one (Table 7-1 under every reading), stage two (the baseline's
/// flat-ground observations over `o.i_max` × `o.q1`) and every observation on the ideal
/// loop and on the fitted platform, as markdown.
pub fn fit_report(fmus: &mut FmuCache, o: &FitOptions) -> Result<String> {
    use crate::fit::{self, Bounds, TorqueReading};
    use std::fmt::Write as _;
    let deg = |x: f64| x.to_degrees();
    let list = |v: &[f64], digits: usize| -> String {
        v.iter()
            .map(|x| format!("{x:+.digits$}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let b = Bounds::PLAUSIBLE;
    let mut s = String::from("# The chapter-7 platform, fitted\n\n");
    let _ = writeln!(
        s,
        "## Stage one: Table 7-1 by weighted least squares\n\n\
         σ tilt {} °, σ torque {} N m; bounds l ∈ [{}, {}] m, δ ∈ [{:.0}, {:.0}]°, Nη ∈ [{}, {}], \
         M ∈ [{}, {}] kg; the chapter-4 body's mass (45 kg) and the Table 2-1 wheels; the \
         15° torque left out (the thesis: the wheels slipped there) except in the last row.\n\n\
         | tilt | torque | l [m] | δ [°] | Nη or M | tilt residuals 5/10/15° [°] | torque residuals [N m] | χ² | on a bound |\n\
         |---|---|---|---|---|---|---|---|---|",
        fit::TILT_SIGMA_DEG,
        fit::TORQUE_SIGMA,
        b.l.0,
        b.l.1,
        deg(b.delta.0),
        deg(b.delta.1),
        b.gear_efficiency.0,
        b.gear_efficiency.1,
        b.mass.0,
        b.mass.1
    );
    let body = twr_model::Params::CHAPTER_4;
    let mut fits = fit::fit_every_reading(&body, fit::PLATFORM_TORQUE_ROWS, &b);
    fits.push(fit::fit_equilibrium(
        &body,
        &fit::TABLE_7_1,
        fit::PLATFORM_READING,
        [true; 3],
        &b,
    ));
    for f in &fits {
        let chosen = (f.tilt, f.torque) == fit::PLATFORM_READING
            && f.torque_rows == fit::PLATFORM_TORQUE_ROWS;
        let unknown = match (f.torque, f.gear_efficiency) {
            (TorqueReading::Wheels, _) | (_, None) => format!("M = {:.1} kg", f.mass),
            (_, Some(n)) => format!("Nη = {n:.3}"),
        };
        let rows = if f.torque_rows == [true; 3] {
            " (all three torques)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "| {}{} | {}{rows} | {:.4} | {:.3} | {unknown} | {} | {} | {:.3} | {} |",
            if chosen { "**" } else { "" },
            f.tilt.as_str(),
            f.torque.as_str(),
            f.l,
            deg(f.delta),
            list(&f.tilt_residuals_deg, 3),
            list(&f.torque_residuals, 3),
            f.chi2,
            if f.at_bound.is_empty() {
                "–".to_owned()
            } else {
                f.at_bound.join(", ")
            }
        );
    }
    let p = fit::platform_fit();
    let n_eta = p.gear_efficiency.unwrap_or(f64::NAN);
    let k_t = twr_hardware::MotorParams::DEFAULT.k_t;
    let amps = |slope_deg: f64| {
        fit::wheel_torque(&twr_model::Params::SEGWAY_P133, slope_deg.to_radians())
            / (2.0 * n_eta * k_t)
    };
    let _ = writeln!(
        s,
        "\nThe preset (bold row): `segway-p133` = l {:.4} m (M 45 kg, I_p 1.3 kg m²), drive gear × \
         efficiency Nη {n_eta:.3}, with the drive's ±5 A of Table 2-1 (stage two). The tilt \
         readings' offset δ {:.3}° is not put on the IMU: the controllers are taken as calibrated \
         (uncompensated, it starts every run with metres of drift the chapter does not report). \
         Holding Table 7-1's ramps takes {:.1}, {:.1} and {:.1} A per motor (k_t {k_t} N m/A): \
         the 10° row alone rules out ±5 A as the limit of that experiment, so the ramp and bump \
         runs raise it.\n",
        p.l,
        deg(p.delta),
        amps(5.0),
        amps(10.0),
        amps(15.0)
    );

    let points: Vec<Vec<Override>> = o
        .i_max
        .iter()
        .flat_map(|&i| {
            o.q1.iter()
                .map(move |&q| vec![("drive.i_max", i), ("controller.Q1", q)])
        })
        .collect();
    let grid = search_baseline(fmus, &points, o.threads)?;
    let _ = writeln!(
        s,
        "## Stage two: the baseline's flat-ground observations as constraints\n\n\
         The five observations ({}) on the platform (IMU seed 0) at every current limit i_max \
         per motor × weight Q1 of the speed-error integral in the baseline's LQR (the chapter \
         gives neither its gains nor its weights); a cell counts the observations shown, ✓ \
         all five.\n",
        BASELINE_FLAT.join(", ")
    );
    let _ = write!(s, "| i_max [A] \\ Q1 |");
    for q in &o.q1 {
        let _ = write!(s, " {q} |");
    }
    let _ = write!(s, "\n|---|");
    for _ in &o.q1 {
        let _ = write!(s, "---|");
    }
    s.push('\n');
    for &i in &o.i_max {
        let _ = write!(s, "| {i} |");
        for &q in &o.q1 {
            let point = grid
                .iter()
                .find(|g| g.value("drive.i_max") == Some(i) && g.value("controller.Q1") == Some(q));
            let cell = point.map_or("?".to_owned(), |g| {
                let mark = if g.explains_all() { "✓ " } else { "" };
                format!(" {mark}{}/5", g.count())
            });
            let _ = write!(s, "{cell} |");
        }
        s.push('\n');
    }
    let feasible: Vec<String> = grid
        .iter()
        .filter(|g| g.explains_all())
        .map(|g| {
            format!(
                "(i_max {} A, Q1 {})",
                g.value("drive.i_max").unwrap_or(f64::NAN),
                g.value("controller.Q1").unwrap_or(f64::NAN)
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "\nExplaining all five: {}.\n",
        if feasible.is_empty() {
            "none".to_owned()
        } else {
            feasible.join(", ")
        }
    );
    // The timing, at the file's values (the preset's i_max, the file's Q1).
    let timing: Vec<Vec<Override>> = o
        .timing
        .iter()
        .flat_map(|&d| {
            o.timing.iter().flat_map(move |&lat| {
                o.timing.iter().map(move |&tau| {
                    vec![
                        ("controller.sample_period", d),
                        ("controller.computation_delay", d),
                        ("imu.latency", lat),
                        ("drive.current_time_constant", tau),
                    ]
                })
            })
        })
        .collect();
    let timed = search_baseline(fmus, &timing, o.threads)?;
    let _ = writeln!(
        s,
        "The timing at the preset's ±5 A and the file's Q1: the controller's sample period \
         (= its computation delay), the IMU's latency and the current loop's time constant, \
         each over {{{}}} ms ({} points). Explaining all five: {} of {}; the others:\n",
        o.timing
            .iter()
            .map(|t| format!("{}", t * 1e3))
            .collect::<Vec<_>>()
            .join(", "),
        timed.len(),
        timed.iter().filter(|g| g.explains_all()).count(),
        timed.len()
    );
    for g in timed.iter().filter(|g| !g.explains_all()) {
        let missed: Vec<&str> = BASELINE_FLAT
            .iter()
            .zip(g.matched())
            .filter(|(_, m)| !m)
            .map(|(r, _)| *r)
            .collect();
        let _ = writeln!(
            s,
            "- period = delay {} ms, latency {} ms, τ {} ms: misses {}",
            g.value("controller.sample_period").unwrap_or(f64::NAN) * 1e3,
            g.value("imu.latency").unwrap_or(f64::NAN) * 1e3,
            g.value("drive.current_time_constant").unwrap_or(f64::NAN) * 1e3,
            missed.join(", ")
        );
    }
    s.push('\n');

    let checked = evaluate(fmus, o.seeds, o.threads)?;
    let _ = writeln!(
        s,
        "## Every observation: ideal loop and fitted platform\n\n\
         The ideal loop is the same run without the hardware; the platform's rate is the share \
         of {} IMU noise seeds showing the thesis' outcome, with its 95 % Wilson interval.\n\n\
         | # | run | source | thesis | outcome | our reading | ideal loop | platform, seed 0 | rate [95 %] | explained by |\n\
         |---|---|---|---|---|---|---|---|---|---|",
        o.seeds
    );
    for (k, c) in checked.iter().enumerate() {
        let ob = c.observation;
        let (rate, (lo, hi)) = c.rate();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {rate:.2} [{lo:.2}, {hi:.2}] | {} |",
            k + 1,
            ob.run,
            ob.source,
            ob.thesis,
            ob.outcome.as_str(),
            ob.reading_cell(),
            c.ideal,
            c.first_platform_verdict(),
            c.shown_by()
        );
    }
    let runs = runs()?;
    let unexplained: Vec<&Checked> = checked.iter().filter(|c| !c.platform_agrees()).collect();
    if !unexplained.is_empty() {
        let _ = writeln!(
            s,
            "\nWhat would explain the others: each again at every current limit of {{{}}} A \
             (seed 0; the limit the observation shows its outcome at):\n",
            o.explain_i_max
                .iter()
                .map(|i| format!("{i}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for c in unexplained {
        let run = runs
            .iter()
            .find(|r| r.name == c.observation.run)
            .expect("checked by runs()");
        let points: Vec<Vec<Override>> = o
            .explain_i_max
            .iter()
            .map(|&i| vec![("drive.i_max", i)])
            .collect();
        let fmus = &*fmus;
        let shown: Vec<String> = in_pool(o.threads, || {
            points
                .par_iter()
                .filter(|p| {
                    let v = verdict(&with_overrides(&with_seed(run, 0), p), fmus);
                    c.observation.outcome.matches(&v)
                })
                .map(|p| format!("{}", p[0].1))
                .collect()
        })?;
        let _ = writeln!(
            s,
            "- {} ({}): {}",
            c.observation.run,
            c.observation.outcome.as_str(),
            if shown.is_empty() {
                "at none of them: not a matter of current".to_owned()
            } else {
                format!("at {} A", shown.join(", "))
            }
        );
    }
    let explained = checked.iter().filter(|c| c.platform_agrees()).count();
    let ideal = checked.iter().filter(|c| c.ideal_agrees()).count();
    let _ = writeln!(
        s,
        "\n{explained} of {} observations shown by the fitted platform, {ideal} by the ideal loop.",
        checked.len()
    );
    Ok(s)
}
