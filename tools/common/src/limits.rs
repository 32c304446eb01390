//! Every quantity a user or an FMU hands us is checked before work starts: times and
//! steps that are finite and make progress, step counts and grid sizes computed with
//! checked arithmetic, and work large enough to take hours or fill a disk refused unless
//! the user says `--yes` (with an estimate of the time and the output). Work that cannot
//! be done at all (more steps than a float counts exactly, more grid points than fit in
//! memory) is refused even then.

use anyhow::{Result, bail, ensure};

/// Communication steps of one run above which `--yes` is needed (about 10 s of work).
pub const CONFIRM_STEPS: u64 = 10_000_000;
/// Grid points above which `--yes` is needed.
pub const CONFIRM_POINTS: u64 = 1_000_000;
/// Grid points at most, `--yes` or not (their verdicts are kept in memory for the map).
pub const MAX_POINTS: u64 = 10_000_000;
/// Steps at most: beyond 2^53 the communication points t0 + k h are not distinct.
pub const MAX_STEPS: u64 = 1 << 53;
/// Worker threads at most: a pool is sized by it before any work (a larger count is a
/// typo, and more threads than cores only wait).
pub const MAX_THREADS: usize = 1024;
/// Cases of `twr verify` per law at most (each runs the FMU; 10^7 takes days).
pub const MAX_CASES: usize = 10_000_000;

/// `what` and the value as the user wrote them: `--threads 8`, `threads=8` (a keyword
/// argument), `[experiment] cases = 8`.
fn given(what: &str, value: usize) -> String {
    if what.ends_with('=') && !what.contains(' ') {
        format!("{what}{value}")
    } else {
        format!("{what} {value}")
    }
}

/// A requested number of worker threads, checked: at least 1, at most [`MAX_THREADS`].
/// `what` names where it came from (`--threads`, `threads=`).
pub fn threads(requested: usize, what: &str) -> Result<usize> {
    let given = given(what, requested);
    ensure!(requested >= 1, "{given}: at least one thread is needed");
    ensure!(
        requested <= MAX_THREADS,
        "{given}: more than the {MAX_THREADS} worker threads allowed (this machine has {} \
         cores; threads beyond the cores only wait)",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    Ok(requested)
}

/// A count that sizes work up front (cases, segments, repetitions), checked against `max`;
/// `what` names where it came from.
pub fn count(requested: usize, max: usize, what: &str) -> Result<usize> {
    ensure!(
        requested <= max,
        "{}: more than the {max} allowed",
        given(what, requested)
    );
    Ok(requested)
}

/// Rough costs for the estimates, measured on the 2-core machine of the CI: the plant and
/// a controller through the master take about 1 µs per step; a CSV value about 20 bytes.
const SECONDS_PER_STEP: f64 = 1e-6;
const BYTES_PER_VALUE: f64 = 20.0;

/// A number for messages: short, in exponent form when large or small.
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
        format!("{}", (x * 1e6).round() / 1e6)
    } else {
        format!("{x:.3e}")
    }
}

fn duration(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 2.0 * 86400.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.0} days", seconds / 86400.0)
    }
}

fn bytes(b: f64) -> String {
    match b {
        b if b < 1e6 => format!("{:.0} kB", b / 1e3),
        b if b < 1e9 => format!("{:.0} MB", b / 1e6),
        b if b < 1e12 => format!("{:.1} GB", b / 1e9),
        b => format!("{:.1} TB", b / 1e12),
    }
}

/// The number of communication steps from `start` to `stop` \[s\] with `step` \[s\]: every
/// value finite, the step positive and large enough to advance the time, at most
/// [`MAX_STEPS`]. `what` names the source of the values in errors (e.g. "--stop/--step").
pub fn steps(start: f64, stop: f64, step: f64, what: &str) -> Result<u64> {
    ensure!(
        start.is_finite(),
        "{what}: the start time {} s is not finite",
        num(start)
    );
    ensure!(
        stop.is_finite(),
        "{what}: the stop time {} s is not finite",
        num(stop)
    );
    ensure!(
        stop > start,
        "{what}: the stop time {} s is not after the start time {} s",
        num(stop),
        num(start)
    );
    ensure!(
        step.is_finite() && step > 0.0,
        "{what}: the step {} s is not a positive number",
        num(step)
    );
    ensure!(
        start + step > start && stop - step < stop,
        "{what}: the step {} s is too small to advance a time of {} s",
        num(step),
        num(start.abs().max(stop.abs()))
    );
    let n = ((stop - start) / step - 1e-9).ceil();
    ensure!(
        n.is_finite() && n <= MAX_STEPS as f64,
        "{what}: {} steps of {} s: more than the 2^53 a time step count can hold",
        num(n),
        num(step)
    );
    Ok((n as u64).max(1))
}

/// Refuses a run of `steps` communication steps recording `columns` values per step
/// unless it is moderate or `yes`.
pub fn confirm_run(steps: u64, columns: usize, yes: bool) -> Result<()> {
    if steps <= CONFIRM_STEPS || yes {
        return Ok(());
    }
    let n = steps as f64;
    bail!(
        "{} communication steps: about {} of work and {} of CSV; pass --yes to run it anyway, \
         or a larger --step or a smaller --stop",
        num(n),
        duration(n * SECONDS_PER_STEP),
        bytes(n * columns as f64 * BYTES_PER_VALUE)
    )
}

/// The number of points of a grid of `nx` × `ny` (checked), refused beyond
/// [`MAX_POINTS`] and, unless `yes`, beyond [`CONFIRM_POINTS`] (with an estimate for
/// `steps_per_point` steps each on `threads` threads).
pub fn grid_points(
    nx: usize,
    ny: usize,
    steps_per_point: u64,
    threads: usize,
    yes: bool,
) -> Result<u64> {
    let points = (nx as u64)
        .checked_mul(ny as u64)
        .filter(|&p| p <= MAX_POINTS);
    let Some(points) = points else {
        bail!(
            "a grid of {nx} × {ny} points: more than the {} a map can hold (its verdicts are \
             kept in memory); split it with --shard or use fewer points",
            num(MAX_POINTS as f64)
        );
    };
    if points > CONFIRM_POINTS && !yes {
        let work =
            points as f64 * steps_per_point as f64 * SECONDS_PER_STEP / threads.max(1) as f64;
        bail!(
            "a grid of {nx} × {ny} = {} points: up to about {} on {threads} threads (each point \
             up to {} steps, fewer when it ends early); pass --yes to run it anyway",
            num(points as f64),
            duration(work),
            num(steps_per_point as f64)
        );
    }
    Ok(points)
}

/// An FMU's fmi2LastSuccessfulTime after a discarded step from `t` over `h` \[s\]: finite
/// and inside the step.
pub fn last_successful_time(component: &str, last: f64, t: f64, h: f64) -> Result<f64> {
    let slack = 1e-9 * h.max(1e-300) + 16.0 * f64::EPSILON * t.abs();
    ensure!(
        last.is_finite() && last >= t - slack && last <= t + h + slack,
        "{component}: fmi2LastSuccessfulTime = {} s after a step from {} s over {} s: not inside \
         the step, so the FMU's report cannot be used",
        num(last),
        num(t),
        num(h)
    );
    Ok(last.clamp(t, t + h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_checked() {
        assert_eq!(steps(0.0, 1.0, 0.1, "x").unwrap(), 10);
        for (start, stop, step) in [
            (0.0, f64::INFINITY, 0.1),
            (0.0, 1.0, 0.0),
            (0.0, 1.0, -1.0),
            (0.0, 1.0, f64::NAN),
            (0.0, 1.0, 1e-300),
            (1e17, 1e17 + 1e3, 1.0),
            (1.0, 1.0, 0.1),
        ] {
            assert!(
                steps(start, stop, step, "x").is_err(),
                "{start} {stop} {step}"
            );
        }
        let e = steps(0.0, f64::INFINITY, 1e-3, "--stop")
            .unwrap_err()
            .to_string();
        assert!(e.contains("--stop") && e.contains("not finite"), "{e}");
    }

    #[test]
    fn thread_pools_and_counts_are_bounded_with_the_flag_named() {
        assert_eq!(threads(8, "--threads").unwrap(), 8);
        for bad in [0, MAX_THREADS + 1, 100_000, usize::MAX] {
            let e = threads(bad, "--threads").unwrap_err().to_string();
            assert!(e.starts_with(&format!("--threads {bad}:")), "{e}");
        }
        assert!(count(10, 10, "--cases").is_ok());
        let e = count(1_000_000_000, MAX_CASES, "--cases")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--cases 1000000000") && e.contains("allowed"),
            "{e}"
        );
    }

    #[test]
    fn big_work_asks_for_yes_and_impossible_work_is_refused() {
        assert!(confirm_run(1000, 10, false).is_ok());
        let e = confirm_run(10_000_000_000, 17, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--yes") && e.contains("TB"), "{e}");
        assert!(confirm_run(10_000_000_000, 17, true).is_ok());
        assert_eq!(grid_points(100, 100, 10_000, 2, false).unwrap(), 10_000);
        assert!(grid_points(2000, 2000, 10_000, 2, false).is_err());
        assert!(grid_points(2000, 2000, 10_000, 2, true).is_ok());
        assert!(grid_points(usize::MAX, 3, 1, 2, true).is_err());
        assert!(grid_points(100_000, 100_000, 1, 2, true).is_err());
    }

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(num(1e300), "1.000e300");
        assert_eq!(num(0.25), "0.25");
        assert_eq!(num(1.0 / 3.0), "0.333333");
        assert_eq!(num(f64::NAN), "NaN");
    }

    #[test]
    fn a_last_successful_time_outside_the_step_is_refused() {
        assert_eq!(last_successful_time("p", 0.5, 0.0, 1.0).unwrap(), 0.5);
        for bad in [f64::NAN, 1e300, -1e300, 2.0, -0.5] {
            assert!(last_successful_time("p", bad, 0.0, 1.0).is_err(), "{bad}");
        }
    }
}
