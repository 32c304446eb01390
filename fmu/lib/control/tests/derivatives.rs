//! The controllers' exact directional derivatives (each law written once over a
//! `Scalar`, evaluated with dual numbers) against Richardson-extrapolated central
//! differences of the f64 law, to 1e-9 relative beyond the differences' own error
//! estimate, over random robots, measurements and directions; and the f64 evaluation of
//! the generic laws is the law the FMUs run, bit for bit.

use proptest::prelude::*;
use twr_control::{
    AlphaSource, Baseline, BaselineParams, Controller, GainScheduled, GainScheduledParams, Lfbc,
    LfbcParams, Measurement, Pd, PdParams,
};
use twr_model::NanMax;
use twr_model::dual::Dual;
use twr_model::terrain::Bump;
use twr_model::{Params, TerrainKind};

/// A preset with M, I_p, l scaled by [0.8, 1.2] (the wheels as they are).
fn robot() -> impl Strategy<Value = Params> {
    (prop::bool::ANY, 0.8f64..1.2, 0.8f64..1.2, 0.8f64..1.2).prop_map(|(tall, a, b, c)| {
        let p = if tall {
            Params::chapter_4()
        } else {
            Params::table_2_1()
        };
        Params {
            M: p.M * a,
            I_p: p.I_p * b,
            l: p.l * c,
            ..p
        }
    })
}

/// A measurement; alpha within 3 deg (inside every robot's slope limit and one cell of
/// the 5 deg gain schedule), phi within one odometry substep of its start.
fn measurement() -> impl Strategy<Value = [f64; 6]> {
    (
        -1.0f64..1.0,
        -0.4f64..0.4,
        -1.5f64..1.5,
        0.002f64..0.05,
        -0.018f64..0.018,
        -1.0f64..1.0,
    )
        .prop_map(|(a, b, c, d, e, f)| [a, b, c, d, e, f])
}

fn direction() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(-1.0f64..1.0)
}

fn at(m: &[f64; 6]) -> Measurement {
    Measurement {
        x_dot: m[0],
        theta: m[1],
        theta_dot: m[2],
        alpha: m[3],
        phi: m[4],
        v_ref: m[5],
    }
}

fn seeded(m: &[f64; 6], d: &[f64; 6]) -> Measurement<Dual> {
    let x = |i: usize| Dual::new(m[i], d[i]);
    Measurement {
        x_dot: x(0),
        theta: x(1),
        theta_dot: x(2),
        alpha: x(3),
        phi: x(4),
        v_ref: x(5),
    }
}

/// Richardson-extrapolated central differences of `f` along `d` at `m` at steps h/2^k;
/// per output the estimate where two successive ones agree best, with the larger of the
/// gaps on either side as its uncertainty (Ridders' rule), plus the rounding of the
/// values over the step.
fn along(f: &dyn Fn(&Measurement) -> Vec<f64>, m: &[f64; 6], d: &[f64; 6]) -> Vec<(f64, f64)> {
    let cd = |h: f64| {
        let shift = |s: f64| {
            let x: [f64; 6] = std::array::from_fn(|i| m[i] + s * d[i]);
            f(&at(&x))
        };
        let (p, q) = (shift(h), shift(-h));
        p.iter()
            .zip(&q)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect::<Vec<_>>()
    };
    let steps: Vec<Vec<f64>> = (0..8).map(|k| cd(2e-3 / 2f64.powi(k))).collect();
    // Two Richardson levels (4th, then 6th order) at each step.
    let estimates: Vec<Vec<f64>> = (0..steps.len() - 2)
        .map(|k| {
            (0..steps[k].len())
                .map(|i| {
                    let r1 = (4.0 * steps[k + 1][i] - steps[k][i]) / 3.0;
                    let r2 = (4.0 * steps[k + 2][i] - steps[k + 1][i]) / 3.0;
                    (16.0 * r2 - r1) / 15.0
                })
                .collect()
        })
        .collect();
    let values = f(&at(m));
    (0..estimates[0].len())
        .map(|i| {
            let gap = |k: usize| (estimates[k][i] - estimates[k + 1][i]).abs();
            let last = estimates.len() - 2;
            let best = (0..=last)
                .min_by(|&a, &b| gap(a).total_cmp(&gap(b)))
                .unwrap_or(0);
            let around = gap(best.saturating_sub(1)).max(gap((best + 1).min(last)));
            let h = 2e-3 / 2f64.powi(best as i32 + 3);
            let rounding = 8.0 * f64::EPSILON * values[i].abs() / h;
            (estimates[best + 1][i], around + rounding)
        })
        .collect()
}

/// The exact derivative's error beyond the difference quotient's own uncertainty,
/// relative to its size (or 1e-5 of the value where it nearly vanishes).
fn relative(exact: &[f64], numeric: &[(f64, f64)], values: &[f64]) -> f64 {
    exact
        .iter()
        .zip(numeric)
        .zip(values)
        .map(|((e, (n, uncertainty)), v)| {
            ((e - n).abs() - uncertainty).max(0.0) / e.abs().max(1e-5 * v.abs().max(1.0))
        })
        .nan_max()
}

const BOUND: f64 = 1e-9;

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn baseline_and_pd(p in robot(), m in measurement(), d in direction()) {
        let baseline = Baseline::new(&BaselineParams { robot: p, ..BaselineParams::DEFAULT }).unwrap();
        let pd = Pd::new(&PdParams { robot: p, ..PdParams::DEFAULT }).unwrap();
        let f = |x: &Measurement| vec![baseline.torque(x), pd.torque(x)];
        let exact = [baseline.torque_of(&seeded(&m, &d)).d, pd.torque_of(&seeded(&m, &d)).d];
        let err = relative(&exact, &along(&f, &m, &d), &f(&at(&m)));
        prop_assert!(err < BOUND, "{err:e}");
        // The generic law in f64 is the law.
        prop_assert_eq!(baseline.torque_of(&at(&m)), baseline.torque(&at(&m)));
        prop_assert_eq!(pd.torque_of(&at(&m)), pd.torque(&at(&m)));
    }

    #[test]
    fn gain_schedule_with_the_measured_and_the_odometry_alpha(
        p in robot(), m in measurement(), d in direction(), x0 in 1.2f64..2.8,
    ) {
        for source in [
            AlphaSource::Input,
            AlphaSource::WheelAngle { terrain: TerrainKind::Bump(Bump::thesis()), x0, phi0: 0.0 },
        ] {
            let gs = GainScheduled::new(&GainScheduledParams {
                robot: p,
                alpha_source: source,
                ..GainScheduledParams::DEFAULT
            })
            .unwrap();
            let f = |x: &Measurement| {
                let o = gs.output(x);
                vec![o.torque, o.alpha, o.k[0], o.k[2], o.theta_e, o.torque_e]
            };
            let o = gs.output_of(&seeded(&m, &d));
            let exact = [o.torque.d, o.alpha.d, o.k[0].d, o.k[2].d, o.theta_e.d, o.torque_e.d];
            let err = relative(&exact, &along(&f, &m, &d), &f(&at(&m)));
            prop_assert!(err < BOUND, "{err:e}");
            prop_assert_eq!(gs.output_of(&at(&m)), gs.output(&at(&m)));
        }
    }

    #[test]
    fn lfbc_with_its_construction_moving_with_alpha(p in robot(), m in measurement(), d in direction()) {
        let lfbc = Lfbc::new(&LfbcParams { robot: p, ..LfbcParams::DEFAULT }).unwrap();
        let f = |x: &Measurement| {
            let o = lfbc.output(x);
            vec![o.torque, o.terms.v1, o.terms.z]
        };
        let o = lfbc.output_of(&seeded(&m, &d));
        let exact = [o.torque.d, o.terms.v1.d, o.terms.z.d];
        let err = relative(&exact, &along(&f, &m, &d), &f(&at(&m)));
        prop_assert!(err < BOUND, "{err:e}");
        // Along the pitch only, on the design slope (the tabulated potential).
        let flat = [m[0], m[1], m[2], 0.0, 0.0, m[5]];
        let pitch = [0.0, 1.0, 0.5, 0.0, 0.0, 0.0];
        let o = lfbc.output_of(&seeded(&flat, &pitch));
        let exact = [o.torque.d, o.terms.v1.d, o.terms.z.d];
        let err = relative(&exact, &along(&f, &flat, &pitch), &f(&at(&flat)));
        prop_assert!(err < BOUND, "on the design slope: {err:e}");
    }
}
