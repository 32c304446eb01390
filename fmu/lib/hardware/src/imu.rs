//! An inertial measurement unit giving the body's pitch and pitch rate, VN-100-like:
//! sampled and held, delayed, with white noise, a constant bias and a random-walk bias,
//! quantized, mounted at a tilt.

use std::collections::VecDeque;
use std::f64::consts::PI;

use crate::clock::{Clock, GRID_TOLERANCE};
use crate::error::{HardwareError, Range, check};
use crate::noise::NoiseStream;

/// One degree \[rad\].
const DEG: f64 = PI / 180.0;

/// The streams of [`NoiseStream::new`]`(seed, i)`: white noise of the pitch and the rate,
/// bias walk of the pitch and the rate.
const PITCH_NOISE: usize = 0;
const RATE_NOISE: usize = 1;
const PITCH_WALK: usize = 2;
const RATE_WALK: usize = 3;

/// The errors of one measured quantity. Units are those of the quantity: for the pitch
/// channel rad, for the rate channel rad/s (written \[u\] below).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuChannel {
    /// White-noise density [u/sqrt(Hz)], >= 0 (off: 0): a sample's noise is
    /// N(0, 1) * noise_density / sqrt(sample_period), so a noise needs a sample period.
    pub noise_density: f64,
    /// Bias at t0 \[u\], finite (off: 0).
    pub bias: f64,
    /// Random-walk density of the bias [u/sqrt(s)], >= 0 (off: 0): after each sample
    /// the bias gains bias_walk * sqrt(dt) * N(0, 1), dt being the time the sample stands
    /// for (see [`Imu`]).
    pub bias_walk: f64,
    /// Quantization step \[u\], >= 0 (off: 0): y = (y / q).round() * q.
    pub resolution: f64,
}

impl ImuChannel {
    /// Every effect off.
    pub const IDEAL: ImuChannel = ImuChannel {
        noise_density: 0.0,
        bias: 0.0,
        bias_walk: 0.0,
        resolution: 0.0,
    };

    fn validate(&self, channel: &str, sample_period: f64) -> Result<(), HardwareError> {
        // Named as the FMU names them: pitch_noise_density, rate_bias, ...
        let name = |field: &str| format!("{channel}_{field}");
        check(
            &name("noise_density"),
            self.noise_density,
            Range::NonNegative,
        )?;
        check(&name("bias"), self.bias, Range::Finite)?;
        check(&name("bias_walk"), self.bias_walk, Range::NonNegative)?;
        check(&name("resolution"), self.resolution, Range::NonNegative)?;
        if self.noise_density > 0.0 && sample_period == 0.0 {
            return Err(HardwareError::new(format!(
                "parameter `{}` = {} needs `sample_period` > 0: the noise of a sample is \
                 the density / sqrt(sample_period)",
                name("noise_density"),
                self.noise_density
            )));
        }
        Ok(())
    }

    /// The standard deviation of a sample's white noise \[u\] (0 when off).
    fn sigma(&self, sample_period: f64) -> f64 {
        if self.noise_density > 0.0 {
            self.noise_density / sample_period.sqrt()
        } else {
            0.0
        }
    }
}

impl Default for ImuChannel {
    fn default() -> Self {
        Self::IDEAL
    }
}

/// What an [`Imu`] is built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuParams {
    /// Sample period T_s \[s\], >= 0 (0: a sample at every communication point).
    pub sample_period: f64,
    /// Delay from a sample to its delivery \[s\], >= 0.
    pub latency: f64,
    /// Tilt of the IMU's axis on the body \[rad\], finite, added to the pitch (> 0: it
    /// reads the body leaning forward by this much more).
    pub mounting_offset: f64,
    /// The pitch's errors (rad, rad/sqrt(Hz), rad/sqrt(s)).
    pub pitch: ImuChannel,
    /// The pitch rate's errors (rad/s, rad/s/sqrt(Hz), rad/s/sqrt(s)).
    pub rate: ImuChannel,
    /// Seed of the four noise streams ([`NoiseStream::new`]`(seed, 0..4)`).
    pub seed: u64,
}

impl ImuParams {
    /// Every effect off: the output is the input, bit for bit, at every communication
    /// point.
    pub const IDEAL: ImuParams = ImuParams {
        sample_period: 0.0,
        latency: 0.0,
        mounting_offset: 0.0,
        pitch: ImuChannel::IDEAL,
        rate: ImuChannel::IDEAL,
        seed: 0,
    };

    /// A VectorNav VN-100-like unit; the values are assumed from its datasheet's kind of
    /// figures, not measured:
    /// - sample period 1/400 s (its attitude output rate), no latency, no tilt;
    /// - rate: noise density 0.0035 deg/s/sqrt(Hz) = 6.11e-5 rad/s/sqrt(Hz), bias 0,
    ///   bias walk from an in-run bias stability of 10 deg/h read as the bias's 1-sigma
    ///   drift over one hour: 10 deg/h = 4.85e-5 rad/s, / sqrt(3600 s) =
    ///   8.08e-7 rad/s/sqrt(s);
    /// - pitch: noise density chosen so that the 1-sigma pitch error of a sample at
    ///   400 Hz is its static accuracy 0.1 deg: 0.1 deg * sqrt(1/400 s) =
    ///   8.73e-5 rad/sqrt(Hz); no bias nor bias walk (the unit's filter holds its pitch
    ///   to gravity);
    /// - no quantization (it sends floats); seed 0.
    pub const VN100: ImuParams = ImuParams {
        sample_period: 1.0 / 400.0,
        latency: 0.0,
        mounting_offset: 0.0,
        pitch: ImuChannel {
            // sqrt(1/400 s) = 0.05 sqrt(s).
            noise_density: 0.1 * DEG * 0.05,
            ..ImuChannel::IDEAL
        },
        rate: ImuChannel {
            noise_density: 0.0035 * DEG,
            // sqrt(3600 s) = 60 sqrt(s).
            bias_walk: 10.0 * DEG / 3600.0 / 60.0,
            ..ImuChannel::IDEAL
        },
        seed: 0,
    };
}

impl Default for ImuParams {
    /// [`ImuParams::IDEAL`].
    fn default() -> Self {
        Self::IDEAL
    }
}

/// The body's true motion at a communication time.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ImuInput {
    /// Body pitch theta \[rad\], > 0 leaning forward.
    pub theta: f64,
    /// Pitch rate theta_dot \[rad/s\], > 0 pitching forward.
    pub theta_dot: f64,
}

/// What the IMU reports (signs as [`ImuInput`]'s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ImuOutput {
    /// Measured pitch \[rad\], > 0 leaning forward.
    pub theta: f64,
    /// Measured pitch rate \[rad/s\], > 0 pitching forward.
    pub theta_dot: f64,
}

/// One measurement as taken, before its delivery.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sample {
    /// The communication time it was taken at \[s\].
    pub time: f64,
    /// Measured pitch \[rad\], > 0 leaning forward.
    pub theta: f64,
    /// Measured pitch rate \[rad/s\], > 0 pitching forward.
    pub theta_dot: f64,
}

/// The IMU's state: with the parameters it determines every later output.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuState {
    /// The four noise streams' words ([`NoiseStream::state`]): pitch noise, rate noise,
    /// pitch bias walk, rate bias walk.
    pub streams: [[u64; 4]; 4],
    /// The current biases: pitch \[rad\], rate \[rad/s\].
    pub bias: [f64; 2],
    /// Index k of the next sample instant t0 + k T_s (with T_s = 0, the samples taken).
    pub next_sample: u64,
    /// When the last sample was taken \[s\] (-inf before the first).
    pub last_sample_time: f64,
    /// The newest delivered sample (None before the first delivery).
    pub delivered: Option<Sample>,
    /// The samples taken and not delivered yet, oldest first.
    pub pending: Vec<Sample>,
}

/// The IMU. A sample is due at t0 + k T_s (or at every communication point when T_s = 0,
/// see the crate documentation); taken at a communication time t it measures
/// pitch = theta + mounting_offset + bias + noise and rate = theta_dot + bias + noise,
/// each addition skipped when its term is 0 so that with every effect off the output is
/// the input bit for bit, then quantized. After each sample each bias walks by
/// bias_walk * sqrt(dt) * N(0, 1), dt the time the sample stands for: T_s times the
/// number of sample instants it covers (T_s unless a step spans several), or the step h
/// when T_s = 0.
///
/// Noise is drawn only for the effects that are on, each from its own stream, so
/// switching one effect on does not change another's numbers.
///
/// A sample taken at t_k is delivered at the first communication time
/// t >= t_k + latency - 1e-9 max(latency, T_s); the output is the newest delivered sample,
/// held. Before the first delivery it is the first sample, taken at t0: the IMU has been
/// running at rest before the start.
///
/// ```
/// use twr_hardware::{Imu, ImuInput, ImuParams};
/// let params = ImuParams { sample_period: 0.01, latency: 0.02, ..ImuParams::IDEAL };
/// let mut imu = Imu::new(params, 0.0)?;
/// let h = 0.005;
/// let mut shown = Vec::new();
/// for n in 0..10 {
///     let t = n as f64 * h;
///     let truth = ImuInput { theta: t, theta_dot: 1.0 };
///     shown.push(imu.output(t, &truth).theta);
///     imu.advance(t, &truth, h);
/// }
/// // Sampled every 0.01 s and delivered 0.02 s later; the t0 sample until then.
/// assert_eq!(shown, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01, 0.02, 0.02]);
/// # Ok::<(), twr_hardware::HardwareError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Imu {
    params: ImuParams,
    clock: Clock,
    /// Per-sample white-noise standard deviation: pitch \[rad\], rate \[rad/s\].
    sigma: [f64; 2],
    /// How early a delivery may come by rounding \[s\].
    delivery_tolerance: f64,
    streams: [NoiseStream; 4],
    bias: [f64; 2],
    next_sample: u64,
    last_sample_time: f64,
    delivered: Option<Sample>,
    pending: VecDeque<Sample>,
}

/// `y + x`, or `y` itself when the term is 0 (keeps the sign of a zero `y`).
fn add(y: f64, x: f64) -> f64 {
    if x == 0.0 { y } else { y + x }
}

/// `y` on the grid of step `q` (none when `q` = 0).
fn quantize(y: f64, q: f64) -> f64 {
    if q > 0.0 { (y / q).round() * q } else { y }
}

impl Imu {
    /// The IMU at `t0` \[s\], no sample taken yet; the error names the first parameter
    /// out of range.
    pub fn new(params: ImuParams, t0: f64) -> Result<Imu, HardwareError> {
        check("t0", t0, Range::Finite)?;
        let period = check("sample_period", params.sample_period, Range::NonNegative)?;
        let latency = check("latency", params.latency, Range::NonNegative)?;
        check("mounting_offset", params.mounting_offset, Range::Finite)?;
        params.pitch.validate("pitch", period)?;
        params.rate.validate("rate", period)?;
        // Samples live for the latency: at most ceil(L / T_s) + 1 of them, one more for
        // the rounding. Without a period the step sets the count, unknown here.
        let capacity = if period > 0.0 {
            (latency / period).ceil().min(1e6) as usize + 2
        } else {
            16
        };
        let stream = |i: usize| NoiseStream::new(params.seed, i as u64);
        Ok(Imu {
            params,
            clock: Clock::new(t0, period),
            sigma: [params.pitch.sigma(period), params.rate.sigma(period)],
            delivery_tolerance: GRID_TOLERANCE * latency.max(period),
            streams: [stream(0), stream(1), stream(2), stream(3)],
            bias: [params.pitch.bias, params.rate.bias],
            next_sample: 0,
            last_sample_time: f64::NEG_INFINITY,
            delivered: None,
            pending: VecDeque::with_capacity(capacity),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &ImuParams {
        &self.params
    }

    /// Whether a sample is due at `t` and not taken yet.
    fn due(&self, t: f64) -> bool {
        self.clock.due(self.next_sample, self.last_sample_time, t)
    }

    /// Whether `s` has been delivered by the communication time `t`.
    fn arrived(&self, s: &Sample, t: f64) -> bool {
        t >= s.time + self.params.latency - self.delivery_tolerance
    }

    /// The sample of `input` at `t`, its noise drawn from `streams`.
    fn measure(&self, t: f64, input: &ImuInput, streams: &mut [NoiseStream; 4]) -> Sample {
        let mut theta = add(input.theta, self.params.mounting_offset);
        theta = add(theta, self.bias[0]);
        if self.sigma[0] > 0.0 {
            theta += streams[PITCH_NOISE].normal() * self.sigma[0];
        }
        let mut theta_dot = add(input.theta_dot, self.bias[1]);
        if self.sigma[1] > 0.0 {
            theta_dot += streams[RATE_NOISE].normal() * self.sigma[1];
        }
        Sample {
            time: t,
            theta: quantize(theta, self.params.pitch.resolution),
            theta_dot: quantize(theta_dot, self.params.rate.resolution),
        }
    }

    /// The measured pitch and rate at `t` \[s\] with `input` (pure). When a sample is
    /// due it shows it as [`Imu::advance`] will take it, with the same noise numbers
    /// (drawn from copies of the streams).
    pub fn output(&self, t: f64, input: &ImuInput) -> ImuOutput {
        // With no sample at all (before t0, or before the t0 sample is taken) it shows
        // the sample it would take.
        let fresh = (self.due(t) || (self.delivered.is_none() && self.pending.is_empty()))
            .then(|| self.measure(t, input, &mut self.streams.clone()));
        let mut shown = self.delivered;
        // Oldest first, so the delivered ones lead.
        for s in self.pending.iter().chain(fresh.iter()) {
            if !self.arrived(s, t) {
                break;
            }
            shown = Some(*s);
        }
        let s = shown
            .or_else(|| self.pending.front().copied())
            .or(fresh)
            .unwrap_or_default();
        ImuOutput {
            theta: s.theta,
            theta_dot: s.theta_dot,
        }
    }

    /// The communication step from `t` to `t + h` \[s\] with `input` held: takes the
    /// sample due at `t` (if any), walks the biases, delivers what has arrived by `t`.
    pub fn advance(&mut self, t: f64, input: &ImuInput, h: f64) {
        if self.due(t) {
            let mut streams = self.streams.clone();
            let sample = self.measure(t, input, &mut streams);
            self.pending.push_back(sample);
            let k = self.next_sample;
            self.next_sample = self.clock.next_after(k, t);
            let dt = if self.clock.period() > 0.0 {
                (self.next_sample - k) as f64 * self.clock.period()
            } else {
                h.max(0.0)
            };
            let walks = [
                (self.params.pitch.bias_walk, PITCH_WALK),
                (self.params.rate.bias_walk, RATE_WALK),
            ];
            for (i, (walk, stream)) in walks.into_iter().enumerate() {
                if walk > 0.0 {
                    self.bias[i] += walk * dt.sqrt() * streams[stream].normal();
                }
            }
            self.streams = streams;
            self.last_sample_time = t;
        }
        while let Some(s) = self.pending.front() {
            if !self.arrived(s, t) {
                break;
            }
            self.delivered = self.pending.pop_front();
        }
    }

    /// Whether the input reaches the output within the same call: the latency is 0 (at
    /// the sample instants; between them the output holds).
    pub fn direct_feedthrough(&self) -> bool {
        self.params.latency == 0.0
    }

    /// The biases (pitch \[rad\], rate [rad/s]) the next sample adds: they walk after
    /// each sample.
    pub fn bias(&self) -> [f64; 2] {
        self.bias
    }

    /// The state (with the parameters it determines everything that follows).
    pub fn state(&self) -> ImuState {
        ImuState {
            streams: self.streams.each_ref().map(NoiseStream::state),
            bias: self.bias,
            next_sample: self.next_sample,
            last_sample_time: self.last_sample_time,
            delivered: self.delivered,
            pending: self.pending.iter().copied().collect(),
        }
    }

    /// Restores a state given by [`Imu::state`]; the error names a field that no run
    /// could have given (a NaN bias or time, all-zero stream words, pending samples out
    /// of order), and leaves the IMU as it was.
    pub fn set_state(&mut self, state: &ImuState) -> Result<(), HardwareError> {
        for (i, words) in state.streams.iter().enumerate() {
            if *words == [0; 4] {
                return Err(HardwareError::new(format!(
                    "state `streams[{i}]` = [0, 0, 0, 0]: xoshiro256++ cannot leave the zero state"
                )));
            }
        }
        for (i, b) in state.bias.iter().enumerate() {
            if !b.is_finite() {
                return Err(HardwareError::new(format!(
                    "state `bias[{i}]` = {b} must be finite"
                )));
            }
        }
        if state.last_sample_time.is_nan() || state.last_sample_time == f64::INFINITY {
            return Err(HardwareError::new(format!(
                "state `last_sample_time` = {} must be finite or -inf",
                state.last_sample_time
            )));
        }
        let times = state.delivered.iter().chain(&state.pending).map(|s| s.time);
        let mut previous = f64::NEG_INFINITY;
        for (i, time) in times.enumerate() {
            if !(time.is_finite() && time >= previous) {
                return Err(HardwareError::new(format!(
                    "state: sample {i} (delivered first, then pending) has time {time}: \
                     times must be finite and in order"
                )));
            }
            previous = time;
        }
        self.streams = state.streams.map(NoiseStream::from_state);
        self.bias = state.bias;
        self.next_sample = state.next_sample;
        self.last_sample_time = state.last_sample_time;
        self.delivered = state.delivered;
        self.pending.clear();
        self.pending.extend(state.pending.iter().copied());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parameters_are_checked_by_name() {
        let err = |p: ImuParams| Imu::new(p, 0.0).unwrap_err().to_string();
        let noisy = ImuParams {
            rate: ImuChannel {
                noise_density: 1e-3,
                ..ImuChannel::IDEAL
            },
            ..ImuParams::IDEAL
        };
        assert!(err(noisy).contains("`rate_noise_density` = 0.001 needs `sample_period` > 0"));
        assert!(
            err(ImuParams {
                latency: -1.0,
                ..ImuParams::IDEAL
            })
            .contains("`latency` = -1")
        );
        assert!(
            err(ImuParams {
                sample_period: f64::NAN,
                ..ImuParams::IDEAL
            })
            .contains("`sample_period`")
        );
        assert!(
            err(ImuParams {
                mounting_offset: f64::INFINITY,
                ..ImuParams::IDEAL
            })
            .contains("`mounting_offset`")
        );
        let tilted = |c: ImuChannel| ImuParams {
            sample_period: 0.01,
            pitch: c,
            ..ImuParams::IDEAL
        };
        assert!(
            err(tilted(ImuChannel {
                bias: f64::NAN,
                ..ImuChannel::IDEAL
            }))
            .contains("`pitch_bias`")
        );
        assert!(
            err(tilted(ImuChannel {
                bias_walk: -1.0,
                ..ImuChannel::IDEAL
            }))
            .contains("`pitch_bias_walk`")
        );
        assert!(
            err(tilted(ImuChannel {
                resolution: -1.0,
                ..ImuChannel::IDEAL
            }))
            .contains("`pitch_resolution`")
        );
        assert!(Imu::new(ImuParams::VN100, 0.0).is_ok());
        assert!(Imu::new(ImuParams::IDEAL, f64::NAN).is_err());
    }

    #[test]
    fn the_vn100_values_are_the_documented_conversions() {
        let p = ImuParams::VN100;
        // 1-sigma pitch error per sample at 400 Hz: 0.1 deg.
        assert!((p.pitch.sigma(p.sample_period) / DEG - 0.1).abs() < 1e-12);
        assert!((p.rate.noise_density - 6.1087e-5).abs() < 1e-9);
        assert!((p.rate.bias_walk - 8.0802e-7).abs() < 1e-10);
    }

    #[test]
    fn a_state_no_run_gives_is_refused_and_changes_nothing() {
        let mut imu = Imu::new(ImuParams::VN100, 0.0).unwrap();
        let good = imu.state();
        let mut bad = good.clone();
        bad.streams[2] = [0; 4];
        assert!(
            imu.set_state(&bad)
                .unwrap_err()
                .to_string()
                .contains("`streams[2]`")
        );
        let mut bad = good.clone();
        bad.bias[1] = f64::NAN;
        assert!(
            imu.set_state(&bad)
                .unwrap_err()
                .to_string()
                .contains("`bias[1]`")
        );
        let mut bad = good.clone();
        bad.pending = vec![
            Sample {
                time: 1.0,
                ..Sample::default()
            },
            Sample {
                time: 0.5,
                ..Sample::default()
            },
        ];
        assert!(imu.set_state(&bad).is_err());
        assert_eq!(imu.state(), good);
    }
}
