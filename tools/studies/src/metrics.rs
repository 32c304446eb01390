//! The thesis' metrics of a closed-loop run, (3.30)-(3.32), and its verdict.

use std::fmt;

use twr_model::Params;

use twr_cosim::trajectory::{EndReason, Trajectory};
use twr_model::NanMax;

/// How a run ended, for the robot.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Balanced to the end, wheels on the ground, no slip.
    Balanced,
    /// The body reached the ground at (x \[m\], t \[s\]).
    Fell {
        /// Contact point \[m\].
        x: f64,
        /// Time \[s\].
        t: f64,
    },
    /// Balanced to the end, but did not cover the distance asked for: it stayed put or
    /// crept (on the bump, a controller that holds the robot at its foot).
    Stalled {
        /// Largest distance from the start reached \[m\].
        travelled: f64,
        /// The distance asked for \[m\].
        distance: f64,
    },
    /// The wheels lifted off (N ≤ 0) first at t \[s\].
    LiftedOff {
        /// Time \[s\].
        t: f64,
    },
    /// Friction could not hold (|F_t| > μN) first at t \[s\].
    Slipped {
        /// Time \[s\].
        t: f64,
    },
    /// Not simulated: the reason (e.g. a slope without equilibrium, with the limit).
    Infeasible(String),
    /// The run failed (an FMU refused a value, the master stopped): the error.
    Failed(String),
}

impl Verdict {
    /// What each verdict word of a summary means: the one definition, printed as the
    /// legend of every summary table (`twr demo`, `twr run`).
    pub const LEGEND: [(&'static str, &'static str); 7] = [
        (
            "balanced",
            "upright to the stop time, wheels on the ground, no slip",
        ),
        (
            "balanced but stalled",
            "balanced, but the wheel centre did not cover the scenario's distance",
        ),
        ("fell", "the body reached the ground (|θ + α| = π/2)"),
        ("lifted off", "the normal force reached zero (N ≤ 0)"),
        (
            "slipped",
            "the friction needed exceeded what the ground gives (|F_t| > μ N)",
        ),
        (
            "infeasible",
            "not simulated, with the reason: a slope steeper than the robot can stand on, or a design the controller refused",
        ),
        (
            "failed",
            "the run did not complete (an FMU refused a value): the error",
        ),
    ];
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Verdict::Balanced => f.write_str("balanced"),
            Verdict::Stalled {
                travelled,
                distance,
            } => write!(
                f,
                "balanced but stalled: {travelled:.3} m of {distance:.3} m travelled"
            ),
            Verdict::Fell { x, t } => write!(f, "fell at x = {x:.3} m, t = {t:.3} s"),
            Verdict::LiftedOff { t } => write!(f, "lifted off at t = {t:.3} s"),
            Verdict::Slipped { t } => write!(f, "slipped at t = {t:.3} s"),
            Verdict::Infeasible(why) => f.write_str(why),
            Verdict::Failed(why) => write!(f, "failed: {}", why.replace('\n', " ")),
        }
    }
}

/// Metrics of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// ISE = ∫(θ − θ_e(α))² dt [rad² s] (3.30).
    pub ise: f64,
    /// Time for the wheel centre to travel the given distance \[s\] (3.31), if reached
    /// without falling.
    pub travel_time: Option<f64>,
    /// ∫ T ω dt with ω = φ̇ − θ̇ \[J\] (3.32).
    pub energy: f64,
    /// ∫ |T ω| dt \[J\].
    pub energy_abs: f64,
    /// max |T| [N m].
    pub peak_torque: f64,
    /// Time from which |θ − θ_e(α)| stays within the tolerance \[s\], if it does.
    pub settling_time: Option<f64>,
    /// The verdict.
    pub verdict: Verdict,
    /// The cumulative ISE at each row (for plots) [rad² s].
    pub ise_curve: Vec<f64>,
}

/// The largest |x − x(0)| of a run [m].
fn travelled(x: &[f64]) -> f64 {
    let x0 = x.first().copied().unwrap_or(0.0);
    x.iter().map(|xi| (xi - x0).abs()).nan_max()
}

/// θ_e at contact angle α: the corrected (2.19), held at ±π/2 beyond the slope limit
/// (there the robot has no equilibrium and any pitch is an error).
pub fn theta_e(params: &Params, alpha: f64) -> f64 {
    match twr_model::equilibrium(params, alpha) {
        Ok(eq) => eq.theta_e,
        Err(_) => std::f64::consts::FRAC_PI_2.copysign(alpha),
    }
}

/// Computes the metrics of a co-simulation trajectory with columns `plant.*` and the
/// torque on the wheels, `drive.T` in a loop with the robot's hardware, else
/// `controller.T` (trapezoidal integrals over the recorded rows).
pub fn metrics(
    tr: &Trajectory,
    params: &Params,
    distance: Option<f64>,
    settle_tolerance: f64,
) -> Metrics {
    let col = |name: &str| tr.column(name).unwrap_or_else(|| vec![0.0; tr.len()]);
    let (t, x, theta, alpha) = (
        col("time"),
        col("plant.x"),
        col("plant.theta"),
        col("plant.alpha"),
    );
    let torque = tr.column("drive.T").unwrap_or_else(|| col("controller.T"));
    let power = col("plant.P_motor");
    let (fallen, lifted, slipping) = (
        col("plant.fallen"),
        col("plant.lifted"),
        col("plant.slipping"),
    );
    let error: Vec<f64> = theta
        .iter()
        .zip(&alpha)
        .map(|(th, a)| th - theta_e(params, *a))
        .collect();
    let (mut ise, mut energy, mut energy_abs) = (0.0, 0.0, 0.0);
    let mut ise_curve = vec![0.0; t.len()];
    for i in 1..t.len() {
        let dt = t[i] - t[i - 1];
        ise += 0.5 * dt * (error[i] * error[i] + error[i - 1] * error[i - 1]);
        energy += 0.5 * dt * (power[i] + power[i - 1]);
        energy_abs += 0.5 * dt * (power[i].abs() + power[i - 1].abs());
        ise_curve[i] = ise;
    }
    // The distance the robot covers is its wheel centre's (a plant without that output:
    // the contact point's, the same on level ground at both ends).
    let robot_x = tr.column("plant.x_w").unwrap_or_else(|| x.clone());
    let travel_time = distance.and_then(|d| {
        let x0 = *robot_x.first()?;
        robot_x
            .iter()
            .position(|xi| (xi - x0).abs() >= d)
            .map(|i| t[i])
    });
    let last_out = error.iter().rposition(|e| e.abs() > settle_tolerance);
    let settling_time = match last_out {
        None => t.first().copied(),
        Some(i) if i + 1 < t.len() => Some(t[i + 1]),
        Some(_) => None,
    };
    let first = |flags: &[f64]| flags.iter().position(|f| *f != 0.0).map(|i| t[i]);
    let end_time = match tr.ended {
        EndReason::Terminated { time } | EndReason::Discarded { time } => Some(time),
        EndReason::StopTime => None,
    };
    let verdict = match (end_time, fallen.iter().position(|f| *f != 0.0)) {
        (None, None) => match (first(&lifted), first(&slipping)) {
            (Some(t), _) => Verdict::LiftedOff { t },
            (None, Some(t)) => Verdict::Slipped { t },
            (None, None) => match distance {
                Some(d) if travel_time.is_none() => Verdict::Stalled {
                    travelled: travelled(&robot_x),
                    distance: d,
                },
                _ => Verdict::Balanced,
            },
        },
        (end, fall) => {
            let i = fall.unwrap_or(t.len().saturating_sub(1));
            Verdict::Fell {
                x: x.get(i).copied().unwrap_or(0.0),
                t: end.unwrap_or_else(|| t.get(i).copied().unwrap_or(0.0)),
            }
        }
    };
    // A run that fell did not arrive, whatever distance it covered on the way down.
    let travel_time = travel_time.filter(|_| !matches!(verdict, Verdict::Fell { .. }));
    Metrics {
        ise,
        travel_time,
        energy,
        energy_abs,
        peak_torque: torque.iter().map(|v| v.abs()).nan_max(),
        settling_time,
        verdict,
        ise_curve,
    }
}

#[cfg(test)]
mod tests {
    use super::Verdict;

    /// Every verdict a summary can print starts with a word the legend defines, and the
    /// legend defines no word that no verdict prints.
    #[test]
    fn the_legend_defines_every_verdict_word() {
        let verdicts = [
            Verdict::Balanced,
            Verdict::Stalled {
                travelled: 0.5,
                distance: 4.0,
            },
            Verdict::Fell { x: 1.0, t: 2.0 },
            Verdict::LiftedOff { t: 1.0 },
            Verdict::Slipped { t: 1.0 },
            Verdict::Infeasible("infeasible: no equilibrium".to_owned()),
            Verdict::Failed("an FMU refused a value".to_owned()),
        ];
        let word_of = |text: &str| {
            Verdict::LEGEND
                .iter()
                .filter(|(word, _)| text.starts_with(word))
                .max_by_key(|(word, _)| word.len())
                .map(|(word, _)| *word)
        };
        let mut used: Vec<&str> = verdicts
            .iter()
            .map(|v| {
                let text = v.to_string();
                word_of(&text).unwrap_or_else(|| panic!("no legend word for {text:?}"))
            })
            .collect();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used.len(), Verdict::LEGEND.len());
    }
}
