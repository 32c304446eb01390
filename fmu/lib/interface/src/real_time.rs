//! The real-time loop of every controller FMU (thesis ch. 7.1: an xPC Target loop): the
//! controller samples its inputs every `sample_period`, computes, and its torque reaches
//! the output `computation_delay` later; the output holds in between. Parameters of the
//! controller rather than a sixth FMU in the loop: a sample-and-hold stage between the
//! sensors and the controller could not delay the controller's *output*, and a delay
//! stage after it would need the controller's full output set; as two parameters the
//! loop stays five FMUs and, at 0 and 0, the controller is exactly the continuous one.

use twr_control::{Controller, Measurement};
use twr_fmi_core::ParameterRule;
use twr_fmi_core::variable::Variable;
use twr_fmi_core::{Key, Values};
use twr_model::params::Requirement;

/// `sample_period` \[s\]: 0 samples at every communication point (the continuous law).
pub const SAMPLE_PERIOD: Variable = Variable::real_parameter(
    0.0,
    "s",
    "Real-time loop: period of the controller's samples (0: every communication point); the output holds between samples",
)
.with_min(Requirement::NonNegative.min());

/// `computation_delay` \[s\]: from a sample to its torque on the output.
pub const COMPUTATION_DELAY: Variable = Variable::real_parameter(
    0.0,
    "s",
    "Real-time loop: time from a sample to its torque on the output, <= sample_period (0: at once)",
)
.with_min(Requirement::NonNegative.min());

/// The rules of the two parameters.
pub const REAL_TIME_RULES: &[ParameterRule] = &[ParameterRule {
    parameters: &["sample_period", "computation_delay"],
    rule: "finite, >= 0, computation_delay <= sample_period (a real-time loop finishes its computation within its period)",
}];

/// The `sample_period` and `computation_delay` declarations, spliced by
/// [`crate::variables!`] for `@real_time`.
#[doc(hidden)]
#[macro_export]
macro_rules! __real_time_variables {
    ([$($done:tt)*] $($rest:tt)*) => {
        $crate::__splice_groups!([$($done)*
            sample_period: f64 => $crate::real_time::SAMPLE_PERIOD,
            computation_delay: f64 => $crate::real_time::COMPUTATION_DELAY,
        ] $($rest)*);
    };
}

/// Where a table has the two parameters.
#[derive(Clone, Copy, Debug)]
pub struct RealTimeKeys {
    period: Option<Key<f64>>,
    delay: Option<Key<f64>>,
}

impl RealTimeKeys {
    /// Finds them in `table` by name (an FMU without them is continuous).
    pub const fn of(table: &[Variable]) -> Self {
        RealTimeKeys {
            period: Key::find(table, "sample_period"),
            delay: Key::find(table, "computation_delay"),
        }
    }

    /// The loop of the parameters in `values` from `t0` \[s\], `None` for the continuous
    /// law (both 0), or the broken rule.
    pub fn read<C: Controller>(
        &self,
        values: &Values,
        t0: f64,
    ) -> Result<Option<RealTimeLoop<C>>, String> {
        let get = |k: Option<Key<f64>>| k.map_or(0.0, |k| values.get(k));
        let (period, delay) = (get(self.period), get(self.delay));
        for (name, v) in [("sample_period", period), ("computation_delay", delay)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("parameter `{name}` = {v} must be finite and >= 0"));
            }
        }
        if delay > period {
            return Err(format!(
                "parameter `computation_delay` = {delay} s must be <= sample_period = {period} s (a real-time loop finishes its computation within its period)"
            ));
        }
        if period == 0.0 {
            return Ok(None);
        }
        Ok(Some(RealTimeLoop {
            period,
            delay,
            t0,
            next_sample: 0,
            sampled: Measurement::default(),
            applied: None,
            pending: None,
            spare: Vec::new(),
        }))
    }
}

/// A sample's result: the controller's output at its measurement, with what recomputes
/// it after an FMU state restore.
#[derive(Clone, Debug)]
struct Latched<O> {
    output: O,
    measurement: Measurement,
    /// The controller's state when it was computed.
    state: Vec<f64>,
    /// When it reaches the output \[s\].
    apply_at: f64,
}

/// A controller's real-time loop: which sample is next, what is on the output and what
/// is still being computed.
#[derive(Clone, Debug)]
pub struct RealTimeLoop<C: Controller> {
    period: f64,
    delay: f64,
    t0: f64,
    /// k of the next sample time t0 + k period.
    next_sample: u64,
    /// The last sample's measurement: what the controller's state advances with.
    sampled: Measurement,
    applied: Option<Latched<C::Output>>,
    pending: Option<Latched<C::Output>>,
    /// A state buffer for the next sample.
    spare: Vec<f64>,
}

impl<C: Controller> RealTimeLoop<C> {
    /// Slack for the time grid's rounding \[s\].
    fn slack(&self) -> f64 {
        1e-9 * self.period
    }

    /// Whether a sample is due at `t` \[s\].
    fn due(&self, t: f64) -> bool {
        t >= self.t0 + self.next_sample as f64 * self.period - self.slack()
    }

    /// Whether a sample at `t` reaches the output at once (no computation delay): then the
    /// output depends on the inputs at `t` (direct feedthrough).
    pub fn feeds_through(&self, t: f64) -> bool {
        self.delay == 0.0 && self.due(t)
    }

    /// The output at time `t` with the inputs `m` (pure: getReal may ask many times).
    pub fn output(&self, controller: &C, t: f64, m: &Measurement) -> C::Output {
        if self.feeds_through(t) {
            return controller.output(m);
        }
        match (&self.pending, &self.applied) {
            (Some(p), _) if t >= p.apply_at - self.slack() => p.output,
            (_, Some(a)) => a.output,
            // Not reached: the first sample is taken at t0 and, until it applies, shown.
            (Some(p), None) => p.output,
            (None, None) => controller.output(m),
        }
    }

    /// The step from `t` by `h` with the inputs `m` at `t`: a pending output that is due
    /// applies, a due sample is taken, and the controller's state advances with the last
    /// sample's measurement held (a discrete-time integrator: period × error per sample).
    pub fn advance(&mut self, controller: &mut C, t: f64, m: &Measurement, h: f64) {
        if self
            .pending
            .as_ref()
            .is_some_and(|p| t >= p.apply_at - self.slack())
        {
            let applied = std::mem::replace(&mut self.applied, self.pending.take());
            self.recycle(applied);
        }
        if self.due(t) {
            // The state buffers go round (spare, pending, applied): no allocation per sample.
            let mut state = std::mem::take(&mut self.spare);
            state.resize(C::STATE_LEN, 0.0);
            controller.save(&mut state);
            let latched = Latched {
                output: controller.output(m),
                measurement: *m,
                state,
                apply_at: t + self.delay,
            };
            if self.delay == 0.0 {
                let old = self.applied.replace(latched);
                self.recycle(old);
            } else if self.applied.is_none() {
                // Until the first computation is done, its result is on the output (as
                // if the loop had been running before the start).
                self.applied = Some(latched.clone());
                self.pending = Some(latched);
            } else {
                let old = self.pending.replace(latched);
                self.recycle(old);
            }
            self.sampled = *m;
            let k = ((t - self.t0 + self.slack()) / self.period).floor();
            // Saturating: a time far beyond the grid (t / period past 2^64) stays on its
            // last sample instead of overflowing.
            self.next_sample = (k.max(0.0) as u64).max(self.next_sample).saturating_add(1);
        }
        controller.advance(&self.sampled, h);
    }

    fn recycle(&mut self, old: Option<Latched<C::Output>>) {
        if let Some(old) = old {
            self.spare = old.state;
        }
    }

    /// The loop's state as numbers (after the controller's own).
    pub fn save(&self, out: &mut Vec<f64>) {
        out.push(self.next_sample as f64);
        push_measurement(out, &self.sampled);
        for latched in [&self.applied, &self.pending] {
            match latched {
                None => out.push(0.0),
                Some(l) => {
                    out.push(1.0);
                    out.push(l.apply_at);
                    push_measurement(out, &l.measurement);
                    out.extend_from_slice(&l.state);
                }
            }
        }
    }

    /// Restores a state of [`RealTimeLoop::save`]; `controller` (its own state restored
    /// already) recomputes the latched outputs and is left as it was.
    pub fn restore(
        &mut self,
        controller: &mut C,
        input: &mut dyn FnMut() -> Option<f64>,
    ) -> Option<()> {
        let mut current = vec![0.0; C::STATE_LEN];
        controller.save(&mut current);
        let next_sample = input()?;
        if !(next_sample >= 0.0 && next_sample.fract() == 0.0) {
            return None;
        }
        self.next_sample = next_sample as u64;
        self.sampled = read_measurement(input)?;
        let mut read_latched = |controller: &mut C| -> Option<Option<Latched<C::Output>>> {
            if input()? == 0.0 {
                return Some(None);
            }
            let apply_at = input()?;
            let measurement = read_measurement(input)?;
            let mut state = vec![0.0; C::STATE_LEN];
            for v in &mut state {
                *v = input()?;
            }
            controller.restore(&state);
            Some(Some(Latched {
                output: controller.output(&measurement),
                measurement,
                state,
                apply_at,
            }))
        };
        let applied = read_latched(controller);
        let pending = applied.as_ref().and_then(|_| read_latched(controller));
        controller.restore(&current);
        self.applied = applied?;
        self.pending = pending?;
        Some(())
    }
}

fn push_measurement(out: &mut Vec<f64>, m: &Measurement) {
    out.extend_from_slice(&[m.x_dot, m.theta, m.theta_dot, m.alpha, m.phi, m.v_ref]);
}

fn read_measurement(input: &mut dyn FnMut() -> Option<f64>) -> Option<Measurement> {
    Some(Measurement {
        x_dot: input()?,
        theta: input()?,
        theta_dot: input()?,
        alpha: input()?,
        phi: input()?,
        v_ref: input()?,
    })
}
