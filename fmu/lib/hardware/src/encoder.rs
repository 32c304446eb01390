//! The wheel encoder (thesis section 7.1): it sits on the body and counts the wheel's
//! rotation relative to it; the robot's software adds the pitch back and takes the speed
//! by differencing at the sample rate.

use std::f64::consts::TAU;

use crate::clock::Clock;
use crate::error::{HardwareError, Range, check};

/// What an [`Encoder`] is built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncoderParams {
    /// Counts per revolution of the wheel relative to the body \[1\] (0: exact angle and
    /// speed, no counting).
    pub counts_per_rev: u32,
    /// Sample period T_s \[s\], >= 0 (0: a sample at every communication point).
    pub sample_period: f64,
    /// Wheel radius r \[m\], > 0 (Table 2-1: 0.196).
    pub r: f64,
}

impl EncoderParams {
    /// Exact and sampled at every communication point, Table 2-1's wheel.
    pub const IDEAL: EncoderParams = EncoderParams {
        counts_per_rev: 0,
        sample_period: 0.0,
        r: 0.196,
    };

    /// A nominal encoder (the FMU's defaults): 2048 counts per revolution (a 512-line
    /// quadrature encoder) read every millisecond (a 1 kHz real-time loop), Table 2-1's
    /// wheel. Assumed: the thesis names a digital wheel encoder but gives no figures.
    pub const DEFAULT: EncoderParams = EncoderParams {
        counts_per_rev: 2048,
        sample_period: 1e-3,
        r: 0.196,
    };
}

impl Default for EncoderParams {
    /// [`EncoderParams::DEFAULT`].
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The robot's true motion at a communication time.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct EncoderInput {
    /// Wheel angle phi \[rad\], > 0 rolling forward.
    pub phi: f64,
    /// Body pitch theta \[rad\], > 0 leaning forward.
    pub theta: f64,
    /// Speed of the robot along its path x_dot \[m/s\] (the first sample's speed, and
    /// every sample's when counts_per_rev = 0).
    pub x_dot: f64,
}

/// What the robot's software makes of the counts.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct EncoderOutput {
    /// The wheel angle phi_hat = psi_q + theta \[rad\], > 0 rolled forward (psi_q the
    /// counted angle relative to the body).
    pub phi: f64,
    /// The speed r (phi_hat_k - phi_hat_{k-1}) / (t_k - t_{k-1}) [m/s], > 0 forward,
    /// held between samples.
    pub x_dot: f64,
    /// The distance rolled r phi_hat \[m\], > 0 forward.
    pub s: f64,
}

/// The encoder's state: with the parameters it determines every later output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncoderState {
    /// Index k of the next sample instant t0 + k T_s (with T_s = 0, the samples taken).
    pub next_sample: u64,
    /// When the last sample was taken \[s\] (-inf before the first).
    pub last_sample_time: f64,
    /// The last sample, held (None before the first); its `phi` is the phi_hat_{k-1} of
    /// the next difference.
    pub held: Option<EncoderOutput>,
}

/// The wheel encoder. Sampled like the IMU (crate documentation). At a sample:
/// psi = phi - theta, count = floor(psi cpr / (2 pi)), psi_q = count 2 pi / cpr,
/// phi_hat = psi_q + theta. The true pitch is added back (the robot adds its IMU's pitch:
/// that error is left out here, a simplification). The speed is the difference of phi_hat
/// over the time between samples times r, the speed rolled along the path that the robot
/// takes for x_dot; at the first sample (t0) it is the input x_dot, as the software starts
/// from the known initial speed. With counts_per_rev = 0 phi_hat = phi and the speed is
/// the input x_dot, still sampled and held.
///
/// ```
/// use twr_hardware::{Encoder, EncoderInput, EncoderParams};
/// let params = EncoderParams { counts_per_rev: 4, sample_period: 0.1, r: 0.2 };
/// let mut enc = Encoder::new(params, 0.0)?;
/// let rolling = |t: f64| EncoderInput { phi: 10.0 * t, theta: 0.0, x_dot: 2.0 };
/// enc.advance(0.0, &rolling(0.0), 0.1);
/// // 1 rad at 4 counts per revolution: 0 counts (a count is pi/2 rad).
/// let out = enc.output(0.1, &rolling(0.1));
/// assert_eq!(out.phi, 0.0);
/// assert_eq!(out.x_dot, 0.0);
/// enc.advance(0.1, &rolling(0.1), 0.1);
/// // 2 rad: one count.
/// let out = enc.output(0.2, &rolling(0.2));
/// assert!((out.phi - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// assert!((out.x_dot - 0.2 * std::f64::consts::FRAC_PI_2 / 0.1).abs() < 1e-12);
/// # Ok::<(), twr_hardware::HardwareError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Encoder {
    params: EncoderParams,
    clock: Clock,
    next_sample: u64,
    last_sample_time: f64,
    held: Option<EncoderOutput>,
}

impl Encoder {
    /// The encoder at `t0` \[s\], no sample taken yet; the error names the first
    /// parameter out of range.
    pub fn new(params: EncoderParams, t0: f64) -> Result<Encoder, HardwareError> {
        check("t0", t0, Range::Finite)?;
        let period = check("sample_period", params.sample_period, Range::NonNegative)?;
        check("r", params.r, Range::Positive)?;
        Ok(Encoder {
            params,
            clock: Clock::new(t0, period),
            next_sample: 0,
            last_sample_time: f64::NEG_INFINITY,
            held: None,
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &EncoderParams {
        &self.params
    }

    fn due(&self, t: f64) -> bool {
        self.clock.due(self.next_sample, self.last_sample_time, t)
    }

    /// The sample of `input` at `t`, differenced against the held one.
    fn measure(&self, t: f64, input: &EncoderInput) -> EncoderOutput {
        let r = self.params.r;
        let cpr = self.params.counts_per_rev;
        if cpr == 0 {
            return EncoderOutput {
                phi: input.phi,
                x_dot: input.x_dot,
                s: r * input.phi,
            };
        }
        let cpr = f64::from(cpr);
        let count = ((input.phi - input.theta) * cpr / TAU).floor();
        let phi_hat = count * TAU / cpr + input.theta;
        let x_dot = match self.held {
            None => input.x_dot,
            Some(prev) => {
                let dt = t - self.last_sample_time;
                // Only a restored state or a step back in time gives dt <= 0: hold.
                if dt > 0.0 {
                    r * (phi_hat - prev.phi) / dt
                } else {
                    prev.x_dot
                }
            }
        };
        EncoderOutput {
            phi: phi_hat,
            x_dot,
            s: r * phi_hat,
        }
    }

    /// The wheel angle, speed and distance at `t` \[s\] with `input` (pure): the sample
    /// due now as [`Encoder::advance`] will take it, else the held one.
    pub fn output(&self, t: f64, input: &EncoderInput) -> EncoderOutput {
        match self.held {
            Some(held) if !self.due(t) => held,
            // Before any sample (before t0) it shows the sample it would take.
            _ => self.measure(t, input),
        }
    }

    /// The communication step from `t` to `t + h` \[s\] with `input` held: takes the
    /// sample due at `t`, if any (`h` does not enter).
    pub fn advance(&mut self, t: f64, input: &EncoderInput, _h: f64) {
        if self.due(t) {
            self.held = Some(self.measure(t, input));
            self.next_sample = self.clock.next_after(self.next_sample, t);
            self.last_sample_time = t;
        }
    }

    /// Whether the input reaches the output within the same call: always (at the sample
    /// instants; between them the output holds).
    pub fn direct_feedthrough(&self) -> bool {
        true
    }

    /// The state (with the parameters it determines everything that follows).
    pub fn state(&self) -> EncoderState {
        EncoderState {
            next_sample: self.next_sample,
            last_sample_time: self.last_sample_time,
            held: self.held,
        }
    }

    /// Restores a state given by [`Encoder::state`]; the error names a field that no run
    /// could have given, and leaves the encoder as it was.
    pub fn set_state(&mut self, state: &EncoderState) -> Result<(), HardwareError> {
        let last = state.last_sample_time;
        let ok = match state.held {
            None => last == f64::NEG_INFINITY,
            Some(_) => last.is_finite(),
        };
        if !ok {
            return Err(HardwareError::new(format!(
                "state `last_sample_time` = {last} must be finite with a held sample, -inf without"
            )));
        }
        self.next_sample = state.next_sample;
        self.last_sample_time = last;
        self.held = state.held;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parameters_are_checked_by_name() {
        let err = |p: EncoderParams| Encoder::new(p, 0.0).unwrap_err().to_string();
        assert_eq!(
            err(EncoderParams {
                r: 0.0,
                ..EncoderParams::IDEAL
            }),
            "parameter `r` = 0 must be > 0"
        );
        assert!(
            err(EncoderParams {
                sample_period: -0.1,
                ..EncoderParams::IDEAL
            })
            .contains("`sample_period`")
        );
        assert!(Encoder::new(EncoderParams::IDEAL, f64::INFINITY).is_err());
    }

    #[test]
    fn a_state_no_run_gives_is_refused() {
        let mut enc = Encoder::new(EncoderParams::IDEAL, 0.0).unwrap();
        let held = EncoderState {
            next_sample: 1,
            last_sample_time: f64::NEG_INFINITY,
            held: Some(EncoderOutput::default()),
        };
        assert!(enc.set_state(&held).is_err());
        assert_eq!(enc.state().held, None);
    }
}
