//! Throughput of the physics core on the thesis' 0.184 m bump: right-hand-side
//! evaluations per second, and RK4 / Dormand-Prince steps per second. A benchmark, not a
//! test: run with `cargo bench -p twr-model`. Each figure is the median of several
//! repetitions, with min and max, all measured in this one run.

use std::hint::black_box;
use std::time::Instant;
use twr_model::dopri5::{Dopri5, Tolerance};
use twr_model::rk4::rk4_step;
use twr_model::terrain::{Bump, Terrain};
use twr_model::{Params, Robot, STATE_DIM, State, TerrainKind};

const REPETITIONS: usize = 7;

/// Runs `work` (which returns how many operations it did) REPETITIONS times and returns
/// (median, min, max) operations per second.
fn rate(mut work: impl FnMut() -> u64) -> (f64, f64, f64) {
    let mut rates: Vec<f64> = (0..REPETITIONS)
        .map(|_| {
            let start = Instant::now();
            let ops = work();
            ops as f64 / start.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    (rates[REPETITIONS / 2], rates[0], rates[REPETITIONS - 1])
}

fn report(what: &str, unit: &str, (median, min, max): (f64, f64, f64)) {
    println!(
        "{what:<58} {:>8.2} M{unit}/s  (min {:.2}, max {:.2})",
        median / 1e6,
        min / 1e6,
        max / 1e6
    );
}

/// States spread over the bump, rolling forward and pitching.
fn states() -> Vec<[f64; STATE_DIM]> {
    (0..1024)
        .map(|i| {
            let u = i as f64 / 1024.0;
            State {
                x: 0.9 + 2.2 * u,
                x_dot: 0.5 + u,
                theta: 0.2 * (u - 0.5),
                theta_dot: 0.3 * (0.5 - u),
                phi: 0.0,
            }
            .to_array()
        })
        .collect()
}

fn evaluations<T: Terrain>(robot: &Robot<T>, states: &[[f64; STATE_DIM]]) -> u64 {
    let mut acc = 0.0;
    for _ in 0..1000 {
        for y in states {
            acc += robot.derivative(black_box(y), black_box(1.5))[3];
        }
    }
    black_box(acc);
    1000 * states.len() as u64
}

/// One second of rolling onto the bump from x = 0.6 m at 1 m/s, T = 0, in 1 ms
/// communication steps (as an FMU's doStep would be called).
const START: State = State {
    x: 0.6,
    x_dot: 1.0,
    theta: 0.0,
    theta_dot: 0.0,
    phi: 0.0,
};
const COMMUNICATION_STEP: f64 = 1e-3;
const STEPS: usize = 1000;

fn main() {
    let params = Params::chapter_4();
    let bump = Robot::new(params, Bump::thesis()).unwrap();
    let dynamic = Robot::new(params, TerrainKind::Bump(Bump::thesis())).unwrap();
    let states = states();

    println!("twr-model physics on the 0.184 m bump (chapter-4 preset), {REPETITIONS} repetitions");
    report(
        "right-hand side (accelerations), static terrain type",
        "eval",
        rate(|| evaluations(&bump, &states)),
    );
    report(
        "right-hand side (accelerations), TerrainKind enum",
        "eval",
        rate(|| evaluations(&dynamic, &states)),
    );

    report(
        "RK4 steps, h = 1 ms",
        "step",
        rate(|| {
            let mut f = |_t: f64, y: &[f64; STATE_DIM]| dynamic.derivative(y, 0.0);
            let mut y = START.to_array();
            for k in 0..STEPS {
                y = rk4_step(
                    &mut f,
                    k as f64 * COMMUNICATION_STEP,
                    &y,
                    COMMUNICATION_STEP,
                );
            }
            black_box(y);
            STEPS as u64
        }),
    );

    for rtol in [1e-6, 1e-9] {
        let tol = Tolerance {
            rtol,
            atol: rtol * 1e-3,
        };
        let mut last = (0, 0, 0);
        let steps = rate(|| {
            let mut solver = Dopri5::new(tol).unwrap();
            let mut f = |_t: f64, y: &[f64; STATE_DIM]| dynamic.derivative(y, 0.0);
            let mut y = START.to_array();
            for k in 0..STEPS {
                let t = k as f64 * COMMUNICATION_STEP;
                y = solver
                    .integrate(&mut f, t, &y, t + COMMUNICATION_STEP)
                    .unwrap();
            }
            black_box(y);
            let s = solver.stats();
            last = (s.accepted, s.rejected, s.evaluations);
            s.accepted
        });
        report(
            &format!("Dormand-Prince 5(4) steps, rtol {rtol:.0e}, 1 ms calls"),
            "step",
            steps,
        );
        let calls_per_second = steps.0 / last.0 as f64 * STEPS as f64;
        println!(
            "    per simulated second: {} accepted, {} rejected steps, {} evaluations; {:.0} doStep-sized calls/s",
            last.0, last.1, last.2, calls_per_second
        );
        // The steps the tolerance itself needs: the same second in one call.
        let mut solver = Dopri5::new(tol).unwrap();
        let mut f = |_t: f64, y: &[f64; STATE_DIM]| dynamic.derivative(y, 0.0);
        solver
            .integrate(&mut f, 0.0, &START.to_array(), 1.0)
            .unwrap();
        let s = solver.stats();
        println!(
            "    one 1 s call: {} accepted, {} rejected steps, {} evaluations",
            s.accepted, s.rejected, s.evaluations
        );
    }
}
