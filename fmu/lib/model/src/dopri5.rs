//! Adaptive Dormand-Prince 5(4) integrator with step-size control and dense output.
//!
//! This is the classic seven-stage, first-same-as-last (FSAL) embedded pair of Dormand &
//! Prince (1980), advanced with the fifth-order solution (local extrapolation), with the
//! error-per-step PI controller, automatic initial step and fourth-order continuous
//! extension described by Hairer, Nørsett & Wanner, "Solving Ordinary Differential
//! Equations I", §II.4-II.6.
//!
//! Units are whatever the right-hand side `f(t, y) = dy/dt` uses. States are fixed-size
//! arrays and the right-hand side is generic, so nothing in the step path allocates.

use crate::Num;
use core::fmt;

// Butcher tableau. Row 7 equals the fifth-order weights (FSAL), so `B*` doubles as `A7*`.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19_372.0 / 6_561.0;
const A52: f64 = -25_360.0 / 2_187.0;
const A53: f64 = 64_448.0 / 6_561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9_017.0 / 3_168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46_732.0 / 5_247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5_103.0 / 18_656.0;

const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1_113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2_187.0 / 6_784.0;
const B6: f64 = 11.0 / 84.0;

// Fifth- minus fourth-order weights: the local error estimate.
const E1: f64 = 71.0 / 57_600.0;
const E3: f64 = -71.0 / 16_695.0;
const E4: f64 = 71.0 / 1_920.0;
const E5: f64 = -17_253.0 / 339_200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Dense output (Hairer's continuous extension of order 4).
const D1: f64 = -12_715_105_075.0 / 11_282_082_432.0;
const D3: f64 = 87_487_479_700.0 / 32_700_410_799.0;
const D4: f64 = -10_690_763_975.0 / 1_880_347_072.0;
const D5: f64 = 701_980_252_875.0 / 199_316_789_632.0;
const D6: f64 = -1_453_857_185.0 / 822_651_844.0;
const D7: f64 = 69_997_945.0 / 29_380_423.0;

// PI step-size controller (Hairer's DOPRI5 defaults).
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - 0.75 * BETA;
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// `ln(1e-4)`: lower clamp of the remembered error norm (so one lucky step cannot blow up
/// the PI term), and the PI history of a fresh integrator.
const LN_ERR_PREV_MIN: f64 = -9.210_340_371_976_182;
/// A remaining interval up to this multiple of the step is taken in one (stretched) step.
const STRETCH: f64 = 1.01;

/// Error tolerances: a step is accepted when the RMS over the components of
/// `err_i / (atol + rtol * max(|y_i|, |y_new_i|))` is at most 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance, dimensionless; in [[`Tolerance::MIN_RTOL`], 1).
    pub rtol: f64,
    /// Absolute tolerance, in the units of the state; finite and `>= 0`.
    pub atol: f64,
}

impl Tolerance {
    /// Smallest accepted relative tolerance (`100 * f64::EPSILON`); below it rounding
    /// errors dominate the error estimate and the step size collapses.
    pub const MIN_RTOL: f64 = 100.0 * f64::EPSILON;

    /// Checks that `rtol` is in [MIN_RTOL, 1) (a relative tolerance of 1 or more accepts
    /// any step: no accuracy at all) and that `atol` is finite and `>= 0`.
    pub fn validate(&self) -> Result<(), IntegrationError> {
        let rtol_ok = self.rtol >= Self::MIN_RTOL && self.rtol < 1.0;
        let atol_ok = self.atol.is_finite() && self.atol >= 0.0;
        if rtol_ok && atol_ok {
            Ok(())
        } else {
            Err(IntegrationError::InvalidTolerance {
                rtol: self.rtol,
                atol: self.atol,
            })
        }
    }
}

impl Default for Tolerance {
    /// `rtol = 1e-6`, `atol = 1e-9`.
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

/// Work counters, cumulative since [`Dopri5::new`] or [`Dopri5::reset`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected step attempts (error too large or non-finite values).
    pub rejected: u64,
    /// Evaluations of the right-hand side. Per call that integrates a non-empty interval:
    /// 1 at the start point, 1 more for the automatic initial step (only without a warm
    /// start), 6 per accepted or rejected step (FSAL), and 5 for the final partial step
    /// when an observer stops the integration inside a step.
    pub evaluations: u64,
}

/// Why an integration failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The tolerances do not satisfy [`Tolerance::validate`].
    InvalidTolerance {
        /// The offending relative tolerance.
        rtol: f64,
        /// The offending absolute tolerance.
        atol: f64,
    },
    /// `t0` or `t_end` is not finite, or `t_end < t0`.
    InvalidInterval {
        /// Requested start time.
        t0: f64,
        /// Requested end time.
        t_end: f64,
    },
    /// The step size needed to meet the tolerance became negligible relative to `t`.
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// The step budget of one call was exhausted before reaching `t_end`.
    TooManySteps {
        /// Time reached.
        t: f64,
        /// Step attempts (accepted and rejected) made in the call.
        steps: u64,
    },
    /// The initial state or its derivative is not finite, or non-finite values persisted
    /// while the step size was reduced down to underflow.
    NonFinite {
        /// Time reached.
        t: f64,
    },
}

impl fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidTolerance { rtol, atol } => write!(
                f,
                "invalid tolerance: rtol = {rtol:e} (must be >= {:e} and < 1), \
                 atol = {atol:e} (must be finite and >= 0)",
                Tolerance::MIN_RTOL
            ),
            Self::InvalidInterval { t0, t_end } => write!(
                f,
                "invalid integration interval: t0 = {}, t_end = {} \
                 (both must be finite with t_end >= t0)",
                Num(t0),
                Num(t_end)
            ),
            Self::StepSizeUnderflow { t, h } => write!(
                f,
                "step size underflow at t = {}: step size {h:e} is negligible relative to t",
                Num(t)
            ),
            Self::TooManySteps { t, steps } => {
                write!(
                    f,
                    "too many steps: stopped at t = {} after {steps} step attempts",
                    Num(t)
                )
            }
            Self::NonFinite { t } => write!(f, "non-finite state or derivative at t = {}", Num(t)),
        }
    }
}

impl std::error::Error for IntegrationError {}

/// Continuous fourth-order approximation of the solution over one accepted step
/// `[t_prev, t_new]`, passed to the observer of [`Dopri5::integrate_observed`].
///
/// It borrows the step's stages and forms the interpolation coefficients only when
/// evaluated: most observers look at the step's end state and never interpolate, and
/// building the coefficients for every step cost as much as a right-hand side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseOutput<'a, const N: usize> {
    t_old: f64,
    h: f64,
    y_old: &'a [f64; N],
    y_new: &'a [f64; N],
    /// `[k1, k3, k4, k5, k6, k7]`, the stage derivatives of the step (k2 has zero weight).
    k: [&'a [f64; N]; 6],
}

impl<'a, const N: usize> DenseOutput<'a, N> {
    /// `k = [k1, k3, k4, k5, k6, k7]`, the stage derivatives of the step (k2 has zero weight).
    fn new(
        t_old: f64,
        h: f64,
        y_old: &'a [f64; N],
        y_new: &'a [f64; N],
        k: [&'a [f64; N]; 6],
    ) -> Self {
        Self {
            t_old,
            h,
            y_old,
            y_new,
            k,
        }
    }

    /// Evaluates the interpolant at `t`; intended for `t` in `[t_prev, t_new]` (outside it
    /// extrapolates). Returns `y_prev` at `t_prev` and `y_new` at `t_new` exactly.
    pub fn eval(&self, t: f64) -> [f64; N] {
        let [k1, k3, k4, k5, k6, k7] = self.k;
        let h = self.h;
        let s = (t - self.t_old) / h;
        let s1 = 1.0 - s;
        // Hairer's form y_old + s*(dy + (1-s)*(q0 + s*(q1 + (1-s)*q2))).
        let q = |i: usize| {
            let dy = self.y_new[i] - self.y_old[i];
            let q0 = h * k1[i] - dy;
            let q1 = dy - h * k7[i] - q0;
            let q2 =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
            q0 + s * (q1 + s1 * q2)
        };
        // Anchor at the nearer end so both end values are reproduced without rounding.
        if s <= 0.5 {
            core::array::from_fn(|i| {
                self.y_old[i] + s * ((self.y_new[i] - self.y_old[i]) + s1 * q(i))
            })
        } else {
            core::array::from_fn(|i| {
                self.y_new[i] - s1 * ((self.y_new[i] - self.y_old[i]) - s * q(i))
            })
        }
    }
}

/// The stages of one step that the rest of the step needs, and the fifth-order solution.
struct Stages<const N: usize> {
    k3: [f64; N],
    k4: [f64; N],
    k5: [f64; N],
    k6: [f64; N],
    y_new: [f64; N],
}

/// Evaluates stages 2-6 (5 calls of `f`) from `(t, y)` with `k1 = f(t, y)`.
#[inline]
fn stages<const N: usize, F>(f: &mut F, t: f64, y: &[f64; N], k1: &[f64; N], h: f64) -> Stages<N>
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let k2 = f(
        t + C2 * h,
        &core::array::from_fn(|i| y[i] + h * (A21 * k1[i])),
    );
    let k3 = f(
        t + C3 * h,
        &core::array::from_fn(|i| y[i] + h * (A31 * k1[i] + A32 * k2[i])),
    );
    let k4 = f(
        t + C4 * h,
        &core::array::from_fn(|i| y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])),
    );
    let k5 = f(
        t + C5 * h,
        &core::array::from_fn(|i| {
            y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        }),
    );
    let k6 = f(
        t + h,
        &core::array::from_fn(|i| {
            y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
        }),
    );
    let y_new = core::array::from_fn(|i| {
        y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
    });
    Stages {
        k3,
        k4,
        k5,
        k6,
        y_new,
    }
}

fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The observer used by [`Dopri5::integrate`]: never stops.
fn no_observer<const N: usize>(
    _: f64,
    _: &[f64; N],
    _: f64,
    _: &[f64; N],
    _: &DenseOutput<'_, N>,
) -> Option<f64> {
    None
}

/// Adaptive Dormand-Prince 5(4) integrator.
///
/// Step control: the error norm is Hairer's RMS norm with scale
/// `atol + rtol * max(|y_i|, |y_new_i|)`; an accepted step (norm `<= 1`) is followed by
/// `h * clamp(0.9 * err^-0.17 * err_prev^0.04, 0.2, 10)` (PI control, never growing right
/// after a rejection); a rejected one is retried with `h * max(0.2, 0.9 * err^-0.17)`,
/// and a step producing non-finite values with `0.2 * h`. The step size is capped by
/// [`Dopri5::set_max_step`].
///
/// Landing on `t_end`: a remaining interval of at most `1.01 h` (and at most `h_max`) is
/// taken in one step whose end time is set to `t_end` exactly; a remaining interval below
/// `2 h` is halved, so the last step is never tiny.
///
/// The step size proposed after the last accepted step and the PI history survive
/// between calls (warm start across communication steps); a step shortened to land on
/// `t_end` does not lower the proposal unless its own error asks for that. The derivative
/// at the start is re-evaluated on every call because the caller may have changed the
/// state.
#[derive(Clone, Debug)]
pub struct Dopri5 {
    tol: Tolerance,
    /// Proposed next step size; 0 means "choose automatically".
    h_next: f64,
    /// `ln` of the error norm of the last accepted step (clamped below), for the PI term;
    /// kept as a logarithm so the controller costs one `log` and one `exp` per step.
    ln_err_prev: f64,
    stats: Stats,
    max_steps: u64,
    h_max: f64,
}

impl Default for Dopri5 {
    /// An integrator with [`Tolerance::default`].
    fn default() -> Self {
        Self::with_valid_tolerance(Tolerance::default())
    }
}

impl Dopri5 {
    /// Default budget of step attempts per call.
    pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;

    /// Creates an integrator with no step-size history, a budget of
    /// [`Dopri5::DEFAULT_MAX_STEPS`] step attempts per call and no step-size cap.
    pub fn new(tol: Tolerance) -> Result<Self, IntegrationError> {
        tol.validate()?;
        Ok(Self::with_valid_tolerance(tol))
    }

    fn with_valid_tolerance(tol: Tolerance) -> Self {
        Self {
            tol,
            h_next: 0.0,
            ln_err_prev: LN_ERR_PREV_MIN,
            stats: Stats::default(),
            max_steps: Self::DEFAULT_MAX_STEPS,
            h_max: f64::INFINITY,
        }
    }

    /// The tolerances given to [`Dopri5::new`].
    pub fn tolerance(&self) -> Tolerance {
        self.tol
    }

    /// Work counters, cumulative since [`Dopri5::new`] or the last [`Dopri5::reset`].
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Caps the step size at `h_max` (in the time unit of `f`). A value that is not `> 0`
    /// (including NaN) removes the cap.
    pub fn set_max_step(&mut self, h_max: f64) {
        self.h_max = if h_max > 0.0 { h_max } else { f64::INFINITY };
    }

    /// Sets the budget of step attempts (accepted and rejected) per call; exceeding it
    /// returns [`IntegrationError::TooManySteps`].
    pub fn set_max_steps(&mut self, max_steps: u64) {
        self.max_steps = max_steps;
    }

    /// The step-size history carried from one call to the next: (proposed next step,
    /// ln of the last error norm). Saved with an FMU state so that a restored run
    /// continues bit-identically.
    pub fn warm_start(&self) -> (f64, f64) {
        (self.h_next, self.ln_err_prev)
    }

    /// Restores a history returned by [`Dopri5::warm_start`]; non-finite or negative
    /// values are replaced by a cold start.
    pub fn set_warm_start(&mut self, (h_next, ln_err_prev): (f64, f64)) {
        self.h_next = if h_next.is_finite() && h_next > 0.0 {
            h_next
        } else {
            0.0
        };
        self.ln_err_prev = if ln_err_prev.is_finite() {
            ln_err_prev.max(LN_ERR_PREV_MIN)
        } else {
            LN_ERR_PREV_MIN
        };
    }

    /// Forgets the step-size history and zeroes the stats, so that what follows is
    /// bit-identical to a fresh integrator with the same settings (tolerance, step cap and
    /// step budget are kept).
    pub fn reset(&mut self) {
        self.h_next = 0.0;
        self.ln_err_prev = LN_ERR_PREV_MIN;
        self.stats = Stats::default();
    }

    /// Integrates `y' = f(t, y)` from `(t0, y0)` to exactly `t_end` and returns `y(t_end)`.
    ///
    /// Requires finite `t0 <= t_end`; `t_end == t0` returns `y0` without evaluating `f`.
    /// The first step is the one proposed at the end of the previous call (clipped to the
    /// interval), or Hairer's automatic initial step after `new`/`reset`.
    pub fn integrate<const N: usize, F>(
        &mut self,
        f: &mut F,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
    ) -> Result<[f64; N], IntegrationError>
    where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
    {
        self.drive::<false, N, F, _>(f, t0, y0, t_end, &mut no_observer::<N>)
            .map(|(_, y)| y)
    }

    /// Like [`Dopri5::integrate`], but calls
    /// `observer(t_prev, &y_prev, t_new, &y_new, &dense)` after every accepted step, where
    /// `dense` interpolates the solution on `[t_prev, t_new]` (e.g. to locate an event).
    ///
    /// If the observer returns `Some(t_stop)`, integration stops and returns
    /// `(t_stop, y(t_stop))`, with `y(t_stop)` computed by one extra Runge-Kutta step of
    /// size `t_stop - t_prev` from `(t_prev, y_prev)` (not by interpolation). `t_stop` is
    /// clamped to `[t_prev, t_new]` (at either end the step's own state is returned), and a
    /// NaN is treated as `None`. Without a stop, returns `(t_end, y(t_end))`.
    pub fn integrate_observed<const N: usize, F, O>(
        &mut self,
        f: &mut F,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        mut observer: O,
    ) -> Result<(f64, [f64; N]), IntegrationError>
    where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
        O: FnMut(f64, &[f64; N], f64, &[f64; N], &DenseOutput<'_, N>) -> Option<f64>,
    {
        self.drive::<true, N, F, O>(f, t0, y0, t_end, &mut observer)
    }

    fn drive<const OBSERVE: bool, const N: usize, F, O>(
        &mut self,
        f: &mut F,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        observer: &mut O,
    ) -> Result<(f64, [f64; N]), IntegrationError>
    where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
        O: FnMut(f64, &[f64; N], f64, &[f64; N], &DenseOutput<'_, N>) -> Option<f64>,
    {
        if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
            return Err(IntegrationError::InvalidInterval { t0, t_end });
        }
        if t_end == t0 {
            return Ok((t0, *y0));
        }
        if !all_finite(y0) {
            return Err(IntegrationError::NonFinite { t: t0 });
        }
        let Tolerance { rtol, atol } = self.tol;
        let mut t = t0;
        let mut y = *y0;
        let mut k1 = f(t, &y);
        self.stats.evaluations += 1;
        if !all_finite(&k1) {
            return Err(IntegrationError::NonFinite { t });
        }
        let mut h_ctrl = if self.h_next > 0.0 {
            self.h_next
        } else {
            self.initial_step(f, t, &y, &k1, t_end - t0)
        }
        .min(self.h_max);
        let mut after_reject = false;
        let mut nonfinite = false;
        let mut attempts: u64 = 0;

        loop {
            if attempts >= self.max_steps {
                return Err(IntegrationError::TooManySteps { t, steps: attempts });
            }
            attempts += 1;

            let remaining = t_end - t;
            let (h, t_new) = if remaining <= (STRETCH * h_ctrl).min(self.h_max) {
                (remaining, t_end)
            } else {
                let h = if remaining < 2.0 * h_ctrl {
                    0.5 * remaining
                } else {
                    h_ctrl
                };
                let t_new = t + h;
                // Use the step that is actually representable, so time and state agree.
                let h = t_new - t;
                if h <= (16.0 * f64::EPSILON * t.abs()).max(f64::MIN_POSITIVE) {
                    return Err(if nonfinite {
                        IntegrationError::NonFinite { t }
                    } else {
                        IntegrationError::StepSizeUnderflow { t, h }
                    });
                }
                (h, t_new)
            };

            let st = stages(f, t, &y, &k1, h);
            let k7 = f(t_new, &st.y_new);
            self.stats.evaluations += 6;

            let mut sum = 0.0;
            let mut finite = true;
            for (i, (&yi, &yn)) in y.iter().zip(&st.y_new).enumerate() {
                let e = h
                    * (E1 * k1[i]
                        + E3 * st.k3[i]
                        + E4 * st.k4[i]
                        + E5 * st.k5[i]
                        + E6 * st.k6[i]
                        + E7 * k7[i]);
                finite &= e.is_finite() & yn.is_finite();
                // A zero scale (atol = 0 at y = 0) only tolerates a zero error.
                let sk = (atol + rtol * yi.abs().max(yn.abs())).max(f64::MIN_POSITIVE);
                let r = e / sk;
                sum += r * r;
            }

            if !finite {
                self.stats.rejected += 1;
                nonfinite = true;
                after_reject = true;
                h_ctrl = FAC_MIN * h;
                continue;
            }
            nonfinite = false;
            let err = (sum / N.max(1) as f64).sqrt();
            // err = 0 gives ln = -inf and an infinite factor, clamped below; err = inf
            // (overflowing ratio) gives a zero factor, clamped to FAC_MIN.
            let ln_err = libm::log(err);

            if err > 1.0 {
                self.stats.rejected += 1;
                after_reject = true;
                h_ctrl = h * (SAFETY * libm::exp(-EXPO1 * ln_err)).max(FAC_MIN);
                continue;
            }

            self.stats.accepted += 1;
            let mut fac = (SAFETY * libm::exp(BETA * self.ln_err_prev - EXPO1 * ln_err))
                .clamp(FAC_MIN, FAC_MAX);
            if after_reject {
                fac = fac.min(1.0);
            }
            after_reject = false;
            let mut h_prop = h * fac;
            if h < h_ctrl && fac >= 1.0 {
                // The step was shortened to land on t_end and its error does not ask for a
                // smaller one: keep the longer step for the next call's warm start.
                h_prop = h_prop.max(h_ctrl);
            }
            h_ctrl = h_prop.min(self.h_max);
            self.h_next = h_ctrl;
            self.ln_err_prev = ln_err.max(LN_ERR_PREV_MIN);

            if OBSERVE {
                let dense = DenseOutput::new(
                    t,
                    h,
                    &y,
                    &st.y_new,
                    [&k1, &st.k3, &st.k4, &st.k5, &st.k6, &k7],
                );
                let stop = observer(t, &y, t_new, &st.y_new, &dense).filter(|ts| !ts.is_nan());
                if let Some(t_stop) = stop {
                    if t_stop >= t_new {
                        return Ok((t_new, st.y_new));
                    }
                    if t_stop <= t {
                        return Ok((t, y));
                    }
                    let y_stop = stages(f, t, &y, &k1, t_stop - t).y_new;
                    self.stats.evaluations += 5;
                    if !all_finite(&y_stop) {
                        return Err(IntegrationError::NonFinite { t });
                    }
                    return Ok((t_stop, y_stop));
                }
            }

            if t_new == t_end {
                return Ok((t_end, st.y_new));
            }
            t = t_new;
            y = st.y_new;
            k1 = k7;
        }
    }

    /// Hairer's initial step heuristic (HINIT): the smaller of an estimate from `|y| / |f|`
    /// and one from the second derivative, so that `h^5 * max(|f'|, |f|) ~ 0.01`.
    fn initial_step<const N: usize, F>(
        &mut self,
        f: &mut F,
        t0: f64,
        y0: &[f64; N],
        f0: &[f64; N],
        span: f64,
    ) -> f64
    where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
    {
        let Tolerance { rtol, atol } = self.tol;
        let n = N.max(1) as f64;
        let scale = |i: usize| (atol + rtol * y0[i].abs()).max(f64::MIN_POSITIVE);
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..N {
            let sk = scale(i);
            dnf += (f0[i] / sk) * (f0[i] / sk);
            dny += (y0[i] / sk) * (y0[i] / sk);
        }
        let (dnf, dny) = (dnf / n, dny / n);
        // Hairer's absolute fallback 1e-6 is made relative to the interval (units-agnostic).
        let tiny = 1e-6 * span;
        let h0 = if dnf <= 1e-10 || dny <= 1e-10 {
            tiny
        } else {
            0.01 * (dny / dnf).sqrt()
        }
        .min(self.h_max)
        .min(span);

        let y1: [f64; N] = core::array::from_fn(|i| y0[i] + h0 * f0[i]);
        let f1 = f(t0 + h0, &y1);
        self.stats.evaluations += 1;
        let mut d2 = 0.0;
        for i in 0..N {
            let r = (f1[i] - f0[i]) / scale(i);
            d2 += r * r;
        }
        let der2 = (d2 / n).sqrt() / h0;
        // f64::max ignores a NaN second derivative (f1 non-finite); the step loop copes.
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h0 * 1e-3).max(tiny)
        } else {
            libm::pow(0.01 / der12, 0.2)
        };
        let h = (100.0 * h0).min(h1).min(self.h_max);
        if h.is_finite() && h > 0.0 { h } else { tiny }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NanMax;
    use approx::{assert_abs_diff_eq, assert_relative_eq};
    use core::f64::consts::PI;

    fn oscillator(_t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -y[0]]
    }

    fn tight() -> Tolerance {
        Tolerance {
            rtol: 1e-10,
            atol: 1e-12,
        }
    }

    fn max_abs_diff<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).nan_max()
    }

    #[test]
    fn tableau_is_consistent() {
        let rows: [(f64, &[f64]); 6] = [
            (C2, &[A21]),
            (C3, &[A31, A32]),
            (C4, &[A41, A42, A43]),
            (C5, &[A51, A52, A53, A54]),
            (1.0, &[A61, A62, A63, A64, A65]),
            (1.0, &[B1, 0.0, B3, B4, B5, B6]),
        ];
        for (c, a) in rows {
            assert_abs_diff_eq!(a.iter().sum::<f64>(), c, epsilon = 1e-14);
        }
        assert_abs_diff_eq!(E1 + E3 + E4 + E5 + E6 + E7, 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(D1 + D3 + D4 + D5 + D6 + D7, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(LN_ERR_PREV_MIN, libm::log(1e-4), epsilon = 1e-15);
    }

    #[test]
    fn harmonic_oscillator_ten_periods() {
        let mut ode = Dopri5::new(tight()).unwrap();
        let t_end = 20.0 * PI;
        let y = ode
            .integrate(&mut oscillator, 0.0, &[1.0, 0.0], t_end)
            .unwrap();
        assert_abs_diff_eq!(y[0], libm::cos(t_end), epsilon = 1e-8);
        assert_abs_diff_eq!(y[1], -libm::sin(t_end), epsilon = 1e-8);
    }

    #[test]
    fn global_error_scales_with_tolerance() {
        let error = |rtol: f64| {
            let mut ode = Dopri5::new(Tolerance {
                rtol,
                atol: rtol * 1e-3,
            })
            .unwrap();
            let y = ode
                .integrate(&mut oscillator, 0.0, &[1.0, 0.0], 10.0)
                .unwrap();
            max_abs_diff(&y, &[libm::cos(10.0), -libm::sin(10.0)])
        };
        let (loose, strict) = (error(1e-6), error(1e-9));
        let ratio = loose / strict;
        assert!(
            (100.0..1e4).contains(&ratio),
            "{loose:e} / {strict:e} = {ratio}"
        );
        assert!(loose < 1e-4, "{loose:e}");
    }

    #[test]
    fn exponential_decay() {
        let mut ode = Dopri5::new(Tolerance::default()).unwrap();
        let lambda = [-1.0, -0.1, -5.0];
        let y = ode
            .integrate(
                &mut |_t, y: &[f64; 3]| core::array::from_fn(|i| lambda[i] * y[i]),
                0.0,
                &[1.0, 2.0, 3.0],
                4.0,
            )
            .unwrap();
        for i in 0..3 {
            let exact = (i + 1) as f64 * libm::exp(4.0 * lambda[i]);
            assert_abs_diff_eq!(y[i], exact, epsilon = 1e-5 * exact + 1e-8);
        }
    }

    #[test]
    fn empty_interval_returns_y0_without_evaluation() {
        let mut ode = Dopri5::default();
        let mut calls = 0;
        let mut f = |_t: f64, y: &[f64; 2]| {
            calls += 1;
            *y
        };
        assert_eq!(
            ode.integrate(&mut f, 1.5, &[3.0, -4.0], 1.5),
            Ok([3.0, -4.0])
        );
        let observed = ode.integrate_observed(&mut f, 1.5, &[3.0, -4.0], 1.5, |_, _, _, _, _| {
            panic!("no step, no observer call")
        });
        assert_eq!(observed, Ok((1.5, [3.0, -4.0])));
        assert_eq!(calls, 0);
        assert_eq!(ode.stats(), Stats::default());
    }

    #[test]
    fn invalid_interval() {
        let mut ode = Dopri5::default();
        for (t0, t_end) in [(1.0, 0.5), (0.0, f64::NAN), (f64::NEG_INFINITY, 0.0)] {
            let err = ode
                .integrate(&mut oscillator, t0, &[1.0, 0.0], t_end)
                .unwrap_err();
            assert!(
                matches!(err, IntegrationError::InvalidInterval { .. }),
                "{err}"
            );
        }
        let err = ode
            .integrate(&mut oscillator, 1.0, &[1.0, 0.0], 0.5)
            .unwrap_err();
        assert_eq!(
            err,
            IntegrationError::InvalidInterval {
                t0: 1.0,
                t_end: 0.5
            }
        );
        assert_eq!(ode.stats().evaluations, 0);
    }

    #[test]
    fn invalid_tolerance() {
        assert!(Tolerance::default().validate().is_ok());
        assert!(
            Tolerance {
                rtol: Tolerance::MIN_RTOL,
                atol: 0.0
            }
            .validate()
            .is_ok()
        );
        for (rtol, atol) in [
            (0.0, 1e-9),
            (-1e-6, 1e-9),
            (1e-16, 1e-9),
            (f64::NAN, 1e-9),
            (f64::INFINITY, 1e-9),
            (1e-6, -1e-9),
            (1e-6, f64::NAN),
            (1e-6, f64::INFINITY),
        ] {
            let tol = Tolerance { rtol, atol };
            assert!(tol.validate().is_err(), "{tol:?}");
            match Dopri5::new(tol) {
                Err(IntegrationError::InvalidTolerance { rtol: r, atol: a }) => {
                    assert!(r.to_bits() == rtol.to_bits() && a.to_bits() == atol.to_bits());
                }
                other => panic!("{tol:?} gave {other:?}"),
            }
        }
    }

    #[test]
    fn stats_count_fsal_evaluations() {
        // A derivative jump at t = 1 forces rejections.
        let mut f = |t: f64, y: &[f64; 2]| [y[1], if t < 1.0 { -y[0] } else { 5.0 - y[0] }];
        let mut ode = Dopri5::default();
        ode.integrate(&mut f, 0.0, &[1.0, 0.0], 3.0).unwrap();
        let s = ode.stats();
        assert!(s.accepted > 5 && s.rejected > 0, "{s:?}");
        // Start point + initial-step probe + 6 per attempt.
        assert_eq!(s.evaluations, 2 + 6 * (s.accepted + s.rejected));

        // Warm start: no probe on the second call.
        ode.integrate(&mut f, 3.0, &[1.0, 0.0], 4.0).unwrap();
        let t = ode.stats();
        let attempts = t.accepted + t.rejected - s.accepted - s.rejected;
        assert_eq!(t.evaluations - s.evaluations, 1 + 6 * attempts);
    }

    #[test]
    fn reset_is_bit_identical_to_fresh() {
        let run = |ode: &mut Dopri5| {
            let mut y = [1.0, 0.0];
            let mut out = [[0.0; 2]; 5];
            for (k, o) in out.iter_mut().enumerate() {
                y = ode
                    .integrate(&mut oscillator, k as f64 * 0.7, &y, (k + 1) as f64 * 0.7)
                    .unwrap();
                *o = y;
            }
            (out, ode.stats())
        };
        let fresh = run(&mut Dopri5::default());
        let mut used = Dopri5::default();
        used.integrate(
            &mut |_t, y: &[f64; 2]| [-3.0 * y[0], y[0]],
            0.0,
            &[2.0, 1.0],
            9.0,
        )
        .unwrap();
        used.reset();
        let again = run(&mut used);
        assert_eq!(fresh.1, again.1);
        for (a, b) in fresh.0.iter().flatten().zip(again.0.iter().flatten()) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn warm_start_saves_evaluations() {
        let mut ode = Dopri5::default();
        let y1 = ode
            .integrate(&mut oscillator, 0.0, &[1.0, 0.0], 1.0)
            .unwrap();
        let first = ode.stats().evaluations;
        ode.integrate(&mut oscillator, 1.0, &y1, 2.0).unwrap();
        let second = ode.stats().evaluations - first;

        let mut cold = Dopri5::default();
        cold.integrate(&mut oscillator, 1.0, &y1, 2.0).unwrap();
        assert!(second < first, "{second} vs {first}");
        assert!(
            second < cold.stats().evaluations,
            "{second} vs {:?}",
            cold.stats()
        );

        // Communication intervals much shorter than the learnt step do not erode it.
        let mut ode = Dopri5::default();
        let mut y = ode
            .integrate(&mut oscillator, 0.0, &[1.0, 0.0], 1.0)
            .unwrap();
        let h_learnt = ode.h_next;
        for k in 0..100 {
            let t = 1.0 + k as f64 * 1e-3;
            y = ode.integrate(&mut oscillator, t, &y, t + 1e-3).unwrap();
        }
        assert!(
            h_learnt > 0.1 && ode.h_next >= 0.5 * h_learnt,
            "{} vs {h_learnt}",
            ode.h_next
        );
    }

    #[test]
    fn max_step_and_step_budget() {
        let mut ode = Dopri5::default();
        ode.set_max_step(0.01);
        ode.integrate(&mut oscillator, 0.0, &[1.0, 0.0], 1.0)
            .unwrap();
        assert!(ode.stats().accepted >= 100, "{:?}", ode.stats());

        let mut ode = Dopri5::default();
        ode.set_max_steps(10);
        let err = ode
            .integrate(&mut oscillator, 0.0, &[1.0, 0.0], 1e3)
            .unwrap_err();
        match err {
            IntegrationError::TooManySteps { t, steps } => {
                assert_eq!(steps, 10);
                assert!(t > 0.0 && t < 1e3);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn lands_exactly_on_t_end() {
        let mut ode = Dopri5::default();
        let mut last = 0.0;
        let (t, _) = ode
            .integrate_observed(
                &mut oscillator,
                0.1,
                &[1.0, 0.0],
                7.3,
                |_, _, t_new, _, _| {
                    last = t_new;
                    None
                },
            )
            .unwrap();
        assert_eq!(t, 7.3);
        assert_eq!(last, 7.3);
    }

    #[test]
    fn dense_output_accuracy() {
        let mut ode = Dopri5::default();
        let mut worst: f64 = 0.0;
        let mut steps = 0;
        ode.integrate_observed(
            &mut oscillator,
            0.0,
            &[1.0, 0.0],
            10.0,
            |t0, y0, t1, y1, d| {
                steps += 1;
                assert_eq!(d.eval(t1), *y1);
                assert_eq!(d.eval(t0), *y0);
                // Compare against the exact solution through the step's start state, so only
                // the interpolation error over this step counts.
                for s in [0.25, 0.5, 0.75] {
                    let t = t0 + s * (t1 - t0);
                    let dt = t - t0;
                    let (c, sn) = (libm::cos(dt), libm::sin(dt));
                    let exact = [c * y0[0] + sn * y0[1], -sn * y0[0] + c * y0[1]];
                    worst = worst.max(max_abs_diff(&d.eval(t), &exact));
                }
                None
            },
        )
        .unwrap();
        assert!(steps > 5);
        assert!(worst < 1e-5 && worst > 1e-12, "dense error {worst:e}");
    }

    #[test]
    fn dense_output_exact_for_cubic() {
        // A fourth-order interpolant reproduces y = t^3 (y' = 3t^2) up to rounding.
        let mut ode = Dopri5::default();
        ode.integrate_observed(
            &mut |t, _y: &[f64; 1]| [3.0 * t * t],
            0.0,
            &[0.0],
            2.0,
            |t0, y0, t1, _, d| {
                for s in [0.1, 0.3, 0.5, 0.6, 0.9] {
                    let t = t0 + s * (t1 - t0);
                    let exact = y0[0] + (t * t * t - t0 * t0 * t0);
                    assert_relative_eq!(d.eval(t)[0], exact, max_relative = 1e-13, epsilon = 1e-15);
                }
                None
            },
        )
        .unwrap();
    }

    /// Bisection on the dense output for a downward zero crossing of component 0.
    fn crossing(
        t0: f64,
        y0: &[f64; 2],
        t1: f64,
        y1: &[f64; 2],
        d: &DenseOutput<'_, 2>,
    ) -> Option<f64> {
        if !(y0[0] > 0.0 && y1[0] <= 0.0) {
            return None;
        }
        let (mut lo, mut hi) = (t0, t1);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if d.eval(mid)[0] > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        Some(hi)
    }

    #[test]
    fn observer_locates_zero_crossing() {
        let mut ode = Dopri5::new(tight()).unwrap();
        let before = ode.stats();
        let (t, y) = ode
            .integrate_observed(&mut oscillator, 0.0, &[1.0, 0.0], 5.0, crossing)
            .unwrap();
        assert_abs_diff_eq!(t, PI / 2.0, epsilon = 1e-9);
        assert_abs_diff_eq!(y[0], 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(y[1], -1.0, epsilon = 1e-9);
        let s = ode.stats();
        assert_eq!(
            s.evaluations - before.evaluations,
            2 + 6 * (s.accepted + s.rejected) + 5
        );

        // No crossing before t_end: runs to the end.
        let (t, y) = ode
            .integrate_observed(&mut oscillator, 0.0, &[1.0, 0.0], 1.0, crossing)
            .unwrap();
        assert_eq!(t, 1.0);
        assert_abs_diff_eq!(y[0], libm::cos(1.0), epsilon = 1e-9);
    }

    #[test]
    fn observer_stop_at_step_ends() {
        let mut ode = Dopri5::default();
        let mut end = (0.0, [0.0; 2]);
        let r =
            ode.integrate_observed(&mut oscillator, 0.0, &[1.0, 0.0], 5.0, |_, _, t1, y1, _| {
                end = (t1, *y1);
                Some(t1)
            });
        assert_eq!(r, Ok(end));

        let mut start = (f64::NAN, [0.0; 2]);
        let r =
            ode.integrate_observed(&mut oscillator, 0.5, &[1.0, 0.0], 5.0, |t0, y0, _, _, _| {
                start = (t0, *y0);
                Some(t0 - 1.0)
            });
        assert_eq!(r, Ok((0.5, [1.0, 0.0])));
        assert_eq!(start, (0.5, [1.0, 0.0]));

        let r = ode.integrate_observed(&mut oscillator, 0.0, &[1.0, 0.0], 2.0, |_, _, _, _, _| {
            Some(f64::NAN)
        });
        assert_eq!(r.unwrap().0, 2.0);
    }

    #[test]
    fn non_finite_derivative() {
        let mut ode = Dopri5::default();
        let err = ode
            .integrate(&mut |_t, _y: &[f64; 1]| [f64::NAN], 0.0, &[1.0], 1.0)
            .unwrap_err();
        assert_eq!(err, IntegrationError::NonFinite { t: 0.0 });

        let err = ode
            .integrate(&mut oscillator, 0.0, &[f64::NAN, 0.0], 1.0)
            .unwrap_err();
        assert_eq!(err, IntegrationError::NonFinite { t: 0.0 });

        // NaN beyond t = 0.5: creeps up to it, then gives up.
        let err = ode
            .integrate(
                &mut |t, y: &[f64; 1]| [if t > 0.5 { f64::NAN } else { -y[0] }],
                0.0,
                &[1.0],
                1.0,
            )
            .unwrap_err();
        match err {
            IntegrationError::NonFinite { t } => assert!(t <= 0.5 && t > 0.5 - 1e-9, "{t}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn blow_up_is_reported() {
        // y = exp(1 / (1 - t)) overflows before t = 1.
        let mut ode = Dopri5::default();
        let err = ode
            .integrate(
                &mut |_t, y: &[f64; 1]| {
                    let l = libm::log(y[0]);
                    [y[0] * l * l]
                },
                0.0,
                &[core::f64::consts::E],
                2.0,
            )
            .unwrap_err();
        match err {
            IntegrationError::NonFinite { t } => assert!(t > 0.99 && t < 1.0, "{t}"),
            other => panic!("{other:?}"),
        }

        // y' = 1/(1-t): the step size collapses at the singularity.
        let err = ode
            .integrate(&mut |t, _y: &[f64; 1]| [1.0 / (1.0 - t)], 0.0, &[0.0], 2.0)
            .unwrap_err();
        match err {
            IntegrationError::StepSizeUnderflow { t, .. } | IntegrationError::NonFinite { t } => {
                assert!((t - 1.0).abs() < 1e-6, "{err}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn zero_absolute_tolerance_with_zero_component() {
        let mut ode = Dopri5::new(Tolerance {
            rtol: 1e-8,
            atol: 0.0,
        })
        .unwrap();
        let y = ode
            .integrate(&mut |_t, y: &[f64; 2]| [-y[0], 0.0], 0.0, &[1.0, 0.0], 3.0)
            .unwrap();
        assert_relative_eq!(y[0], libm::exp(-3.0), max_relative = 1e-6);
        assert_eq!(y[1], 0.0);
    }

    #[test]
    fn error_messages_name_values() {
        let msgs = [
            IntegrationError::InvalidTolerance {
                rtol: -1.0,
                atol: 2e-9,
            }
            .to_string(),
            IntegrationError::InvalidInterval {
                t0: 3.0,
                t_end: 1.0,
            }
            .to_string(),
            IntegrationError::StepSizeUnderflow { t: 2.5, h: 1e-20 }.to_string(),
            IntegrationError::TooManySteps { t: 4.5, steps: 77 }.to_string(),
            IntegrationError::NonFinite { t: 0.25 }.to_string(),
        ];
        let expect: [&[&str]; 5] = [
            &["rtol = -1e0", "atol = 2e-9"],
            &["t0 = 3", "t_end = 1"],
            &["t = 2.5", "1e-20"],
            &["t = 4.5", "77"],
            &["t = 0.25"],
        ];
        for (m, e) in msgs.iter().zip(expect) {
            for part in e {
                assert!(m.contains(part), "{m:?} lacks {part:?}");
            }
        }
        let _: &dyn std::error::Error = &IntegrationError::NonFinite { t: 0.0 };
    }
}
