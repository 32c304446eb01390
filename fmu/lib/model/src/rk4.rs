//! Classical fourth-order Runge-Kutta method with a fixed step size.
//!
//! The integrators are agnostic of units: `t` and `h` are in whatever time unit the
//! right-hand side `f(t, y) = dy/dt` uses, and the state is returned in the units of `y`.
//! Nothing here allocates.

/// Advances `y' = f(t, y)` by one classical fourth-order Runge-Kutta step of size `h`
/// from `(t, y)` and returns the state at `t + h`.
///
/// Costs four evaluations of `f`. The local error is `O(h^5)`; for a right-hand side that
/// depends only on `t`, the step is Simpson's rule and therefore exact (up to rounding) for
/// solutions that are polynomials of degree at most 4 in `t`. A negative `h` steps
/// backward.
#[inline]
pub fn rk4_step<const N: usize, F>(f: &mut F, t: f64, y: &[f64; N], h: f64) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let half = 0.5 * h;
    let k1 = f(t, y);
    let k2 = f(t + half, &core::array::from_fn(|i| y[i] + half * k1[i]));
    let k3 = f(t + half, &core::array::from_fn(|i| y[i] + half * k2[i]));
    let k4 = f(t + h, &core::array::from_fn(|i| y[i] + h * k3[i]));
    let sixth = h / 6.0;
    core::array::from_fn(|i| y[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

/// Integrates `y' = f(t, y)` from `(t0, y0)` to `t_end` with `steps` equal RK4 steps of
/// size `h = (t_end - t0) / steps` and returns the final state.
///
/// Step `k` starts at `t0 + k * h` (computed, not accumulated, so rounding does not drift).
/// `steps == 0` returns `y0` unchanged without evaluating `f`; `t_end < t0` integrates
/// backward. Costs `4 * steps` evaluations of `f`.
pub fn rk4_integrate<const N: usize, F>(
    f: &mut F,
    t0: f64,
    y0: &[f64; N],
    t_end: f64,
    steps: usize,
) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    if steps == 0 {
        return *y0;
    }
    let h = (t_end - t0) / steps as f64;
    let mut y = *y0;
    for k in 0..steps {
        y = rk4_step(f, t0 + k as f64 * h, &y, h);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn oscillator(_t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -y[0]]
    }

    fn oscillator_error(steps: usize) -> f64 {
        let t_end = 10.0;
        let y = rk4_integrate(&mut oscillator, 0.0, &[1.0, 0.0], t_end, steps);
        (y[0] - libm::cos(t_end))
            .abs()
            .max((y[1] + libm::sin(t_end)).abs())
    }

    #[test]
    fn single_step_matches_hand_computation() {
        // y' = y from y = 1: one step gives the degree-4 Taylor polynomial of e^h.
        let h = 0.1;
        let y = rk4_step(&mut |_t, y: &[f64; 1]| [y[0]], 0.0, &[1.0], h);
        let taylor = 1.0 + h + h * h / 2.0 + h * h * h / 6.0 + h * h * h * h / 24.0;
        assert_relative_eq!(y[0], taylor, max_relative = 1e-15);
    }

    #[test]
    fn exact_for_cubic_and_quartic_in_t() {
        // y' = 3 t^2 -> y = t^3 and y' = 4 t^3 -> y = t^4, from non-zero start values.
        let mut f = |t: f64, _y: &[f64; 2]| [3.0 * t * t, 4.0 * t * t * t];
        let (t0, t_end) = (-0.5, 2.0);
        let y0 = [t0 * t0 * t0, t0 * t0 * t0 * t0];
        for steps in [1, 3, 7] {
            let y = rk4_integrate(&mut f, t0, &y0, t_end, steps);
            assert_relative_eq!(y[0], 8.0, max_relative = 1e-14);
            assert_relative_eq!(y[1], 16.0, max_relative = 1e-14);
        }
    }

    #[test]
    fn harmonic_oscillator_is_fourth_order() {
        let coarse = oscillator_error(100);
        let fine = oscillator_error(200);
        let ratio = coarse / fine;
        assert!((14.0..18.0).contains(&ratio), "error ratio {ratio}");
        assert!(fine < 1e-5, "error {fine}");
    }

    #[test]
    fn exponential_decay() {
        let lambda = -3.0;
        let y = rk4_integrate(
            &mut |_t, y: &[f64; 1]| [lambda * y[0]],
            0.0,
            &[2.0],
            2.0,
            400,
        );
        assert_relative_eq!(y[0], 2.0 * libm::exp(2.0 * lambda), max_relative = 1e-8);
    }

    #[test]
    fn backward_integration_and_zero_steps() {
        let mut f = |_t: f64, y: &[f64; 1]| [-y[0]];
        let y = rk4_integrate(&mut f, 1.0, &[libm::exp(-1.0)], 0.0, 200);
        assert_relative_eq!(y[0], 1.0, max_relative = 1e-10);

        let mut calls = 0;
        let y = rk4_integrate(
            &mut |_t, y: &[f64; 1]| {
                calls += 1;
                [y[0]]
            },
            0.0,
            &[5.0],
            1.0,
            0,
        );
        assert_eq!(y, [5.0]);
        assert_eq!(calls, 0);
    }

    #[test]
    fn evaluates_four_times_per_step_at_computed_times() {
        let mut times = [0.0; 12];
        let mut n = 0;
        rk4_integrate(
            &mut |t, _y: &[f64; 1]| {
                times[n] = t;
                n += 1;
                [0.0]
            },
            1.0,
            &[0.0],
            1.3,
            3,
        );
        assert_eq!(n, 12);
        let h = 0.3 / 3.0;
        for k in 0..3 {
            assert_eq!(times[4 * k], 1.0 + k as f64 * h);
        }
    }
}
