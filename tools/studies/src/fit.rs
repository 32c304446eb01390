//! Identifying the experimental platform from the thesis' chapter 7. Stage one, here:
//! the equilibria on the ramps (Table 7-1) by weighted least squares, under each reading
//! of the table (the tilt from the vertical or from the ramp's normal; the torque at the
//! wheels, at both motor shafts, or at one). The model is MODEL.md §5's equilibrium,
//! exact for the plant:
//!
//! ```text
//! sin θ_e = M_t r sin α / (M l),  T_e = M_t g r sin α   (M_t = M + n_w m)
//! ```
//!
//! read through an IMU mounted δ off the body's axis (tilt = θ_e + δ, or θ_e + α + δ
//! from the normal) and a gearbox of ratio × efficiency Nη (shaft torque T_e / (Nη), or
//! T_e / (2 Nη) per motor).
//!
//! The search: δ enters linearly, so for each centre-of-mass height l it is the weighted
//! mean of the tilt residuals (clamped to its bounds); l is found on a fine logarithmic
//! grid over its bounds, then by golden section in the best cell (a profile of the
//! least-squares objective in one variable: no local minimum is missed at the grid's
//! resolution). The torque's one unknown (Nη, or the mass for the wheel reading) is
//! linear least squares in its inverse. Every estimate that ends on a bound is named.

use twr_model::Params;

/// One row of Table 7-1: the gain-scheduled LQR with a position loop on a ramp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampObservation {
    /// The ramp's slope \[deg\].
    pub slope_deg: f64,
    /// The equilibrium tilt reported \[deg\] (±0.2° in the thesis).
    pub tilt_deg: f64,
    /// The net equilibrium torque reported [N m].
    pub torque: f64,
}

/// Table 7-1: 5°, 10°, 15° ramps.
pub const TABLE_7_1: [RampObservation; 3] = [
    RampObservation {
        slope_deg: 5.0,
        tilt_deg: 8.5,
        torque: 2.0,
    },
    RampObservation {
        slope_deg: 10.0,
        tilt_deg: 14.0,
        torque: 4.0,
    },
    RampObservation {
        slope_deg: 15.0,
        tilt_deg: 19.5,
        torque: 8.0,
    },
];

/// The tilt's uncertainty the thesis states \[deg\].
pub const TILT_SIGMA_DEG: f64 = 0.2;

/// The torque's uncertainty [N m]: the table gives whole newton-metres, so half of one.
pub const TORQUE_SIGMA: f64 = 0.5;

/// What the reported tilt is measured from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TiltReading {
    /// The vertical (our θ).
    Vertical,
    /// The ramp's normal (θ + α).
    RampNormal,
}

/// Where the reported torque acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorqueReading {
    /// On the wheels (our T): no gear; the one unknown is the mass.
    Wheels,
    /// At both motor shafts together, before the gearbox: T / (Nη).
    MotorShafts,
    /// At one motor shaft: T / (2 Nη).
    OneMotorShaft,
}

impl TiltReading {
    /// Both, in order.
    pub const ALL: [TiltReading; 2] = [TiltReading::Vertical, TiltReading::RampNormal];

    /// Its words.
    pub fn as_str(self) -> &'static str {
        match self {
            TiltReading::Vertical => "from the vertical",
            TiltReading::RampNormal => "from the ramp's normal",
        }
    }
}

impl TorqueReading {
    /// All three, in order.
    pub const ALL: [TorqueReading; 3] = [
        TorqueReading::Wheels,
        TorqueReading::MotorShafts,
        TorqueReading::OneMotorShaft,
    ];

    /// Its words.
    pub fn as_str(self) -> &'static str {
        match self {
            TorqueReading::Wheels => "at the wheels",
            TorqueReading::MotorShafts => "at both motor shafts",
            TorqueReading::OneMotorShaft => "at one motor shaft",
        }
    }
}

/// The plausible ranges of the unknowns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Centre-of-mass height l \[m\]: above the axle, below the top of a Segway p133.
    pub l: (f64, f64),
    /// The IMU's mounting offset δ \[rad\].
    pub delta: (f64, f64),
    /// Gear ratio × efficiency Nη \[1\].
    pub gear_efficiency: (f64, f64),
    /// Body mass M \[kg\] (for the wheel reading, where the mass is the unknown).
    pub mass: (f64, f64),
}

impl Bounds {
    /// l in [0.02, 0.6] m, |δ| ≤ 5°, Nη in [1, 40], M in [35, 55] kg.
    pub const PLAUSIBLE: Bounds = Bounds {
        l: (0.02, 0.6),
        delta: (-5.0 * DEG, 5.0 * DEG),
        gear_efficiency: (1.0, 40.0),
        mass: (35.0, 55.0),
    };
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The result of one reading.
#[derive(Clone, Debug, PartialEq)]
pub struct EquilibriumFit {
    /// The tilt's reading.
    pub tilt: TiltReading,
    /// The torque's reading.
    pub torque: TorqueReading,
    /// Centre-of-mass height l \[m\].
    pub l: f64,
    /// Mounting offset δ \[rad\].
    pub delta: f64,
    /// Nη (None for the wheel reading).
    pub gear_efficiency: Option<f64>,
    /// Body mass M \[kg\] (the preset's, or fitted for the wheel reading).
    pub mass: f64,
    /// Model − observation per row \[deg\] (NaN where the model has no equilibrium).
    pub tilt_residuals_deg: [f64; 3],
    /// Model − observation per row [N m].
    pub torque_residuals: [f64; 3],
    /// The rows whose torque entered the fit.
    pub torque_rows: [bool; 3],
    /// Σ (residual / σ)² over the rows fitted.
    pub chi2: f64,
    /// The estimates that ended on a bound.
    pub at_bound: Vec<&'static str>,
}

/// The equilibrium tilt \[rad\] the model gives on slope `alpha` \[rad\] for `p` with
/// centre-of-mass height `l`, read as `reading` through the offset `delta`; None
/// without an equilibrium.
pub fn model_tilt(p: &Params, l: f64, alpha: f64, delta: f64, reading: TiltReading) -> Option<f64> {
    let mt = p.M + f64::from(p.n_w) * p.m;
    let s = mt * p.r * alpha.sin() / (p.M * l);
    if s.abs() >= 1.0 {
        return None;
    }
    let theta = s.asin();
    Some(match reading {
        TiltReading::Vertical => theta + delta,
        TiltReading::RampNormal => theta + alpha + delta,
    })
}

/// The holding torque on the wheels [N m] on slope `alpha` for `p` (any l).
pub fn wheel_torque(p: &Params, alpha: f64) -> f64 {
    (p.M + f64::from(p.n_w) * p.m) * p.g * p.r * alpha.sin()
}

/// The tilt part: (l, δ, Σ (r/σ)², residuals \[deg\]) for `reading`.
fn fit_tilt(
    p: &Params,
    rows: &[RampObservation; 3],
    reading: TiltReading,
    b: &Bounds,
) -> (f64, f64, f64, [f64; 3]) {
    let sigma = TILT_SIGMA_DEG * DEG;
    // For a given l: δ is the mean residual (equal weights), clamped.
    let at = |l: f64| -> (f64, f64) {
        let theta: Vec<Option<f64>> = rows
            .iter()
            .map(|o| model_tilt(p, l, o.slope_deg * DEG, 0.0, reading))
            .collect();
        if theta.iter().any(Option::is_none) {
            return (f64::INFINITY, 0.0);
        }
        let mean = rows
            .iter()
            .zip(&theta)
            .map(|(o, t)| o.tilt_deg * DEG - t.unwrap_or(0.0))
            .sum::<f64>()
            / rows.len() as f64;
        let delta = mean.clamp(b.delta.0, b.delta.1);
        let chi2 = rows
            .iter()
            .zip(&theta)
            .map(|(o, t)| ((t.unwrap_or(0.0) + delta - o.tilt_deg * DEG) / sigma).powi(2))
            .sum();
        (chi2, delta)
    };
    // A logarithmic grid over l, then golden section in the best cell.
    const N: usize = 4000;
    let (lo, hi) = (b.l.0.ln(), b.l.1.ln());
    let l_of = |i: usize| (lo + (hi - lo) * i as f64 / N as f64).exp();
    let best = (0..=N)
        .min_by(|&i, &j| at(l_of(i)).0.total_cmp(&at(l_of(j)).0))
        .expect("a grid");
    let (mut a, mut c) = (l_of(best.saturating_sub(1)), l_of((best + 1).min(N)));
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let (x1, x2) = (c - phi * (c - a), a + phi * (c - a));
        if at(x1).0 <= at(x2).0 {
            c = x2;
        } else {
            a = x1;
        }
    }
    let l = 0.5 * (a + c);
    let (chi2, delta) = at(l);
    let residuals = std::array::from_fn(|i| {
        let o = rows[i];
        model_tilt(p, l, o.slope_deg * DEG, delta, reading)
            .map_or(f64::NAN, |t| (t - o.tilt_deg * DEG) / DEG)
    });
    (l, delta, chi2, residuals)
}

/// Fits Table 7-1 (or `rows`) under the readings `tilt` and `torque`, the torque of
/// the rows `torque_rows` only, for the robot `p` (its mass, wheels and gravity; its l is
/// the unknown), within `b`.
pub fn fit_equilibrium(
    p: &Params,
    rows: &[RampObservation; 3],
    (tilt, torque): (TiltReading, TorqueReading),
    torque_rows: [bool; 3],
    b: &Bounds,
) -> EquilibriumFit {
    let mut at_bound = Vec::new();
    let mut p = *p;
    // The wheel reading's one unknown is the mass: fit it first (the tilt depends on it).
    let mut gear_efficiency = None;
    // The reported torque is the wheels' divided by this.
    let divisor = match torque {
        TorqueReading::Wheels => {
            // T = M_t g r sin α: M_t by least squares, then M = M_t − n_w m.
            let c: Vec<f64> = rows
                .iter()
                .map(|o| p.g * p.r * (o.slope_deg * DEG).sin())
                .collect();
            let (num, den) = fitted(rows, &c, torque_rows);
            let mt = num / den;
            let m = mt - f64::from(p.n_w) * p.m;
            let clamped = m.clamp(b.mass.0, b.mass.1);
            if clamped != m {
                at_bound.push("M");
            }
            p.M = clamped;
            1.0
        }
        TorqueReading::MotorShafts | TorqueReading::OneMotorShaft => {
            let per = if torque == TorqueReading::OneMotorShaft {
                2.0
            } else {
                1.0
            };
            let c: Vec<f64> = rows
                .iter()
                .map(|o| wheel_torque(&p, o.slope_deg * DEG) / per)
                .collect();
            // T_i = c_i u with u = 1 / (Nη).
            let (num, den) = fitted(rows, &c, torque_rows);
            let n = den / num;
            let clamped = n.clamp(b.gear_efficiency.0, b.gear_efficiency.1);
            if clamped != n {
                at_bound.push("N eta");
            }
            gear_efficiency = Some(clamped);
            per * clamped
        }
    };
    let (l, delta, tilt_chi2, tilt_residuals_deg) = fit_tilt(&p, rows, tilt, b);
    for (name, v, (lo, hi)) in [("l", l, b.l), ("delta", delta, b.delta)] {
        if (v - lo).abs() <= 1e-9 * lo.abs().max(1e-9)
            || (v - hi).abs() <= 1e-9 * hi.abs().max(1e-9)
        {
            at_bound.push(name);
        }
    }
    let torque_residuals = std::array::from_fn(|i| {
        wheel_torque(&p, rows[i].slope_deg * DEG) / divisor - rows[i].torque
    });
    let torque_chi2: f64 = torque_residuals
        .iter()
        .zip(torque_rows)
        .filter(|(_, used)| *used)
        .map(|(r, _)| (r / TORQUE_SIGMA).powi(2))
        .sum();
    EquilibriumFit {
        tilt,
        torque,
        l,
        delta,
        gear_efficiency,
        mass: p.M,
        tilt_residuals_deg,
        torque_residuals,
        torque_rows,
        chi2: tilt_chi2 + torque_chi2,
        at_bound,
    }
}

/// The reading the platform's preset takes: the tilt from the vertical (what the IMU
/// measures; from the ramp's normal l ends on its bound), the torque at both motor shafts
/// (one shaft is indistinguishable but for a factor 2 in Nη; at the wheels the mass ends on
/// its bound), the 15° torque left out (the thesis says the wheels slipped there).
pub const PLATFORM_READING: (TiltReading, TorqueReading) =
    (TiltReading::Vertical, TorqueReading::MotorShafts);

/// The torque rows of [`PLATFORM_READING`]: 5° and 10°.
pub const PLATFORM_TORQUE_ROWS: [bool; 3] = [true, true, false];

/// The fit behind the `segway-p133` preset: Table 7-1 under [`PLATFORM_READING`] for the
/// chapter-4 body's mass and the Table 2-1 wheels (Table 7-1 fixes M l and M_t / (Nη),
/// not M: the mass stays the chapter-4 body's 45 kg).
pub fn platform_fit() -> EquilibriumFit {
    fit_equilibrium(
        &Params::CHAPTER_4,
        &TABLE_7_1,
        PLATFORM_READING,
        PLATFORM_TORQUE_ROWS,
        &Bounds::PLAUSIBLE,
    )
}

/// Σ c T and Σ c² over the rows used (the normal equation of T = c u).
fn fitted(rows: &[RampObservation; 3], c: &[f64], used: [bool; 3]) -> (f64, f64) {
    rows.iter()
        .zip(c)
        .zip(used)
        .filter(|(_, u)| *u)
        .fold((0.0, 0.0), |(n, d), ((o, c), _)| {
            (n + c * o.torque, d + c * c)
        })
}

/// Every reading, each fitted: the table of stage one.
pub fn fit_every_reading(p: &Params, torque_rows: [bool; 3], b: &Bounds) -> Vec<EquilibriumFit> {
    TiltReading::ALL
        .iter()
        .flat_map(|&tilt| {
            TorqueReading::ALL
                .iter()
                .map(move |&torque| fit_equilibrium(p, &TABLE_7_1, (tilt, torque), torque_rows, b))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    proptest! {
        /// Observations made by the model itself are fitted back: l, δ and Nη recovered,
        /// every residual 0.
        #[test]
        fn the_fit_recovers_the_parameters_that_made_the_data(
            l in 0.1f64..0.4, delta_deg in -4.0f64..4.0, n in 2.0f64..30.0,
        ) {
            let p = Params::TABLE_2_1;
            let rows: [RampObservation; 3] = std::array::from_fn(|i| {
                let slope_deg = [5.0, 10.0, 15.0][i];
                let alpha = slope_deg * DEG;
                RampObservation {
                    slope_deg,
                    tilt_deg: model_tilt(&p, l, alpha, delta_deg * DEG, TiltReading::Vertical).unwrap() / DEG,
                    torque: wheel_torque(&p, alpha) / n,
                }
            });
            let fit = fit_equilibrium(&p, &rows, (TiltReading::Vertical, TorqueReading::MotorShafts), [true; 3], &Bounds::PLAUSIBLE);
            prop_assert!((fit.l - l).abs() < 1e-6 * l, "l {} vs {l}", fit.l);
            prop_assert!((fit.delta / DEG - delta_deg).abs() < 1e-6);
            prop_assert!((fit.gear_efficiency.unwrap() - n).abs() < 1e-9 * n);
            prop_assert!(fit.chi2 < 1e-6, "chi2 {}", fit.chi2);
            prop_assert!(fit.at_bound.is_empty());
        }
    }

    /// Table 7-1 from the vertical with the shaft torque of both motors: a 3° offset,
    /// l near 0.2 m (the raised centre of gravity), Nη near 4 from the 5° and 10° rows.
    #[test]
    fn table_7_1_read_from_the_vertical_at_the_shafts() {
        let fit = fit_equilibrium(
            &Params::TABLE_2_1,
            &TABLE_7_1,
            (TiltReading::Vertical, TorqueReading::MotorShafts),
            [true, true, false],
            &Bounds::PLAUSIBLE,
        );
        assert!((fit.delta / DEG - 3.0).abs() < 0.3, "{fit:?}");
        assert!((0.17..0.23).contains(&fit.l), "{fit:?}");
        let n = fit.gear_efficiency.unwrap();
        assert!((3.9..4.2).contains(&n), "{fit:?}");
        assert!(
            fit.tilt_residuals_deg.iter().all(|r| r.abs() < 0.2),
            "{fit:?}"
        );
        assert!(fit.at_bound.is_empty(), "{fit:?}");
        // The 15° row, left out: the wheels slipped there.
        assert!(fit.torque_residuals[2] < -1.0, "{fit:?}");
    }

    /// From the ramp's normal the table needs a centre of mass far above any plausible
    /// one; at the wheels a robot of about 12 kg: both end on their bounds.
    #[test]
    fn the_other_readings_end_on_their_bounds() {
        let normal = fit_equilibrium(
            &Params::TABLE_2_1,
            &TABLE_7_1,
            (TiltReading::RampNormal, TorqueReading::MotorShafts),
            [true, true, false],
            &Bounds::PLAUSIBLE,
        );
        assert!(!normal.at_bound.is_empty(), "{normal:?}");
        let wheels = fit_equilibrium(
            &Params::TABLE_2_1,
            &TABLE_7_1,
            (TiltReading::Vertical, TorqueReading::Wheels),
            [true, true, false],
            &Bounds::PLAUSIBLE,
        );
        assert!(wheels.at_bound.contains(&"M"), "{wheels:?}");
    }

    /// The preset and the platform's gear are the fit's, to the digits they are written
    /// with.
    #[test]
    fn the_segway_p133_preset_is_the_fit() {
        let fit = platform_fit();
        assert!((Params::SEGWAY_P133.l - fit.l).abs() < 5e-5, "{fit:?}");
        assert_eq!(Params::SEGWAY_P133.M, fit.mass);
        let hardware = |name: &str| -> f64 {
            crate::platform::SEGWAY_P133
                .iter()
                .find(|(n, _)| *n == name)
                .and_then(|(_, v)| v.parse().ok())
                .unwrap()
        };
        assert!((hardware("drive.gear") - fit.gear_efficiency.unwrap()).abs() < 5e-4);
    }
}
