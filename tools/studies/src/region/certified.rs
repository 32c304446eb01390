//! The certified set of a sweep: the run's controller as a library type, its sampled loop
//! with the plant on the run's plane, and the certificate of
//! [`twr_control::certificate`], estimated by sampling or (`--prove`) at the level that
//! [`twr_control::proof`] proves by interval arithmetic. A point whose trajectory enters
//! the set converges (verdict "certified": a proof when the level is proven, else as
//! sure as the sampled estimate); the sweep checks at every point's first step that the
//! controller FMU computes the torque this library type does, so the certificate is about
//! the loop that is simulated.

use twr_control::{
    AlphaSource, Baseline, BaselineParams, Certificate, DEFAULT_TORQUE_LIMIT, GainScheduled,
    GainScheduledParams, Lfbc, LfbcGains, LfbcParams, Measurement, ProofBudget, ProvableLaw,
    SampledLoop, Sampling, Weights,
};
use twr_model::dopri5::Tolerance;
use twr_registry::{ControlLaw, RegistryEntry};

use super::axis::Var;
use super::grid::Dimension;
use crate::scenario::{Run, robot_params};
use twr_cosim::signal::Signal;

/// The run's controller, as the library type its FMU wraps.
#[derive(Clone, Debug)]
pub enum Law {
    /// TwrBaseline.
    Baseline(Baseline),
    /// TwrGainScheduled with `alpha_source = input`.
    GainScheduled(GainScheduled),
    /// TwrLfbc.
    Lfbc(Box<Lfbc>),
}

/// A certified set for one sweep (the same loop at every point).
#[derive(Clone, Debug)]
pub struct CertifiedSet {
    /// The certificate.
    pub certificate: Certificate,
    /// The controller.
    pub law: Law,
    /// The constant speed reference [m/s].
    pub v_ref: f64,
    /// The plane's slope \[rad\].
    pub alpha: f64,
    /// The communication step \[s\].
    pub h: f64,
}

/// Robot parameters and the preset: the controller's own robot (they change the law, and
/// the first-step torque check catches any difference).
const ROBOT: [&str; 10] = ["preset", "M", "I_p", "l", "m", "I", "r", "n_w", "g", "b"];

/// Plant start values a plane loop may set; `terrain` must be flat or incline.
const PLANT: [&str; 11] = [
    "T_max",
    "terrain",
    "slope",
    "theta0",
    "theta_dot0",
    "x_dot0",
    "x0",
    "mu",
    "rtol",
    "stop_on_fall",
    "preset",
];

/// Whether a sweep has one certified set for all points, or one per swept slope.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// The axes are initial states: one loop for every point.
    One,
    /// A slope axis: each slope (and its design, for a controller with `design_slope`) is
    /// its own loop.
    PerSlope,
}

/// Which certified sets the grid's dimensions allow, or why none.
pub fn scope(dims: &[Dimension]) -> Result<Scope, String> {
    let mut slope = false;
    for d in dims {
        match d {
            Dimension::Range(a) if a.var == Var::VRef => {
                return Err(format!(
                    "the swept {} changes the loop at every point",
                    a.var.name()
                ));
            }
            Dimension::Range(a) => slope |= a.var == Var::Slope,
            Dimension::Robots(_) => {
                return Err("the sampled robots change the loop at every point".to_owned());
            }
            Dimension::Seeds(_) => {
                return Err(
                    "the certified sets are the ideal loop's, not the loop with the hardware's noise"
                        .to_owned(),
                );
            }
        }
    }
    Ok(if slope { Scope::PerSlope } else { Scope::One })
}

impl CertifiedSet {
    /// The certified set of `run` swept over `dims` (initial states only), or why there
    /// is none; `prove`: only its level proven by interval arithmetic.
    pub fn of_run(run: &Run, dims: &[Dimension], prove: bool) -> Result<Self, String> {
        if scope(dims)? == Scope::PerSlope {
            return Err("the slope is swept: each slope has its own set".to_owned());
        }
        Self::of_plane_run(run, prove)
    }

    /// The certified set of `run` moved onto the incline `slope` \[rad\] (and designed there,
    /// for a controller with `design_slope`), as a slope sweep's point is.
    pub fn of_run_on_slope(run: &Run, slope: f64, prove: bool) -> Result<Self, String> {
        let mut run = run.clone();
        run.plant.push(("terrain".to_owned(), "incline".to_owned()));
        run.plant.push(("slope".to_owned(), format!("{slope:?}")));
        if matches!(
            RegistryEntry::law_of(&run.controller),
            Some(ControlLaw::Baseline | ControlLaw::Lfbc)
        ) {
            run.controller_parameters
                .push(("design_slope".to_owned(), format!("{slope:?}")));
        }
        Self::of_plane_run(&run, prove)
    }

    fn of_plane_run(run: &Run, prove: bool) -> Result<Self, String> {
        let v_ref = match &run.v_ref {
            Signal::Constant(v) => *v,
            _ => return Err("the speed reference changes in time".to_owned()),
        };
        let plant = &run.plant;
        if let Some((name, _)) = plant
            .iter()
            .find(|(n, _)| !PLANT.contains(&n.as_str()) && !ROBOT.contains(&n.as_str()))
        {
            return Err(format!(
                "the plant's `{name}` is not part of the certified model"
            ));
        }
        let terrain = plant
            .iter()
            .rev()
            .find(|(n, _)| n == "terrain")
            .map_or("flat", |(_, v)| v.trim());
        let alpha = match terrain {
            "flat" => 0.0,
            "incline" => run.slope(),
            other => {
                return Err(format!(
                    "terrain {other}: certified sets are computed on planes"
                ));
            }
        };
        let mu = Run::real(plant, "mu").unwrap_or(0.8);
        let rtol = Run::real(plant, "rtol").unwrap_or(1e-8);
        let tol = Tolerance {
            rtol,
            atol: rtol * 1e-3,
        };
        let c = &run.controller_parameters;
        let known = |names: &[&str]| {
            c.iter()
                .find(|(n, _)| !names.contains(&n.as_str()) && !ROBOT.contains(&n.as_str()))
                .map_or(Ok(()), |(n, _)| {
                    Err(format!(
                        "the controller's `{n}` is not part of the certified model"
                    ))
                })
        };
        let real = |name: &str, default: f64| Run::real(c, name).unwrap_or(default);
        let robot = robot_params(c);
        let weights = |d: Weights| Weights {
            q: [
                real("Q1", d.q[0]),
                real("Q2", d.q[1]),
                real("Q3", d.q[2]),
                real("Q4", d.q[3]),
            ],
            r: real("R", d.r),
        };
        // The plant saturates the torque too: the smaller limit is the one to stay under.
        let t_max = real("T_max", DEFAULT_TORQUE_LIMIT)
            .min(Run::real(plant, "T_max").unwrap_or(f64::INFINITY));
        let fail = |e: twr_control::ControlError| e.to_string();
        let h = run.step;
        let certify = |law: Law| -> Result<Self, String> {
            let certificate = match &law {
                Law::Baseline(b) => certify(run, alpha, b.clone(), mu, t_max, v_ref, tol, prove),
                Law::GainScheduled(g) => {
                    certify(run, alpha, g.clone(), mu, t_max, v_ref, tol, prove)
                }
                Law::Lfbc(l) => certify(run, alpha, (**l).clone(), mu, t_max, v_ref, tol, prove),
            }?;
            Ok(CertifiedSet {
                certificate,
                law,
                v_ref,
                alpha,
                h,
            })
        };
        match RegistryEntry::law_of(&run.controller) {
            Some(ControlLaw::Baseline) => {
                known(&["design_slope", "Q1", "Q2", "Q3", "Q4", "R", "T_max"])?;
                let d = BaselineParams::DEFAULT;
                let b = Baseline::new(&BaselineParams {
                    robot,
                    design_slope: real("design_slope", d.design_slope),
                    weights: weights(d.weights),
                    t_max,
                })
                .map_err(fail)?;
                certify(Law::Baseline(b))
            }
            Some(ControlLaw::GainScheduled) => {
                known(&[
                    "alpha_min",
                    "alpha_max",
                    "alpha_step",
                    "Q1",
                    "Q2",
                    "Q3",
                    "Q4",
                    "R",
                    "T_max",
                ])?;
                let d = GainScheduledParams::DEFAULT;
                let g = GainScheduled::new(&GainScheduledParams {
                    robot,
                    alpha_min: real("alpha_min", d.alpha_min),
                    alpha_max: real("alpha_max", d.alpha_max),
                    alpha_step: real("alpha_step", d.alpha_step),
                    weights: weights(d.weights),
                    t_max,
                    alpha_source: AlphaSource::Input,
                })
                .map_err(fail)?;
                certify(Law::GainScheduled(g))
            }
            Some(ControlLaw::Lfbc) => {
                known(&["design_slope", "k1", "kd", "kz", "guard", "T_max"])?;
                let d = LfbcParams::DEFAULT;
                let l = Lfbc::new(&LfbcParams {
                    robot,
                    gains: LfbcGains {
                        k1: real("k1", d.gains.k1),
                        kd: real("kd", d.gains.kd),
                        kz: real("kz", d.gains.kz),
                    },
                    guard: real("guard", d.guard),
                    design_slope: real("design_slope", d.design_slope),
                    t_max,
                })
                .map_err(fail)?;
                certify(Law::Lfbc(Box::new(l)))
            }
            Some(ControlLaw::Pd) | None => Err(format!(
                "{} has no certified set (a law without integral action or one the toolkit does not know)",
                run.controller
            )),
        }
    }

    /// The law has the speed-error integral as its state.
    pub fn has_integral(&self) -> bool {
        !matches!(self.law, Law::Lfbc(_))
    }

    /// The torque of the law at `m` with a zero integral (its state at initialization).
    pub fn torque(&self, m: &Measurement) -> f64 {
        use twr_control::Controller;
        match &self.law {
            Law::Baseline(b) => b.torque(m),
            Law::GainScheduled(g) => g.torque(m),
            Law::Lfbc(l) => l.torque(m),
        }
    }

    /// The closed-loop state the certificate reads.
    pub fn state(&self, integral: f64, x_dot: f64, theta: f64, theta_dot: f64) -> [f64; 4] {
        if self.has_integral() {
            [integral, x_dot, theta, theta_dot]
        } else {
            [x_dot, theta, theta_dot, 0.0]
        }
    }

    /// Whether the state is in the certified set.
    pub fn contains(&self, x: &[f64; 4]) -> bool {
        self.certificate.contains(&x[..self.certificate.dim])
    }
}

/// The sampled certificate of the loop, or (`prove`) the same set at its proven level.
#[allow(clippy::too_many_arguments)]
fn certify<C: ProvableLaw>(
    run: &Run,
    alpha: f64,
    controller: C,
    mu: f64,
    t_max: f64,
    v_ref: f64,
    tol: Tolerance,
    prove: bool,
) -> Result<Certificate, String> {
    let sampled = SampledLoop::new(
        run.params, alpha, controller, mu, t_max, v_ref, run.step, tol,
    )
    .map_err(|e| e.to_string())?;
    let certificate = sampled
        .certify(Sampling::for_dim(sampled.dim()))
        .map_err(|e| e.to_string())?;
    if !prove {
        return Ok(certificate);
    }
    let proof = sampled
        .prove(&certificate, ProofBudget::DEFAULT)
        .map_err(|e| format!("--prove: {e}"))?;
    Ok(certificate.proven(&proof))
}
