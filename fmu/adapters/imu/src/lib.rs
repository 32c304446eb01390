//! TwrImu: [`twr_hardware::Imu`], the robot's pitch and pitch rate as an IMU of the
//! VN-100's kind reports them (thesis ch. 7.1), as an FMI 2.0 and 3.0 Co-Simulation FMU:
//! samples at its output rate, delivered after its latency, with white noise, a bias that
//! walks, quantization and the tilt of its mounting. The noise is drawn from `seed`:
//! the same seed gives the same run, and the generator is part of the FMU state.

use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::{ModelInfo, ParameterRule, Values, Variable};
use twr_fmi2::export_fmi2;
use twr_hardware::imu::{Imu, ImuChannel, ImuInput, ImuParams, ImuState, Sample};
use twr_interface::controller::CLOSED_LOOP_EXPERIMENT;
use twr_interface::hardware::{HardwareFmu, HardwareModel};

const FEED: &[&str] = &["theta", "theta_dot"];
const D: ImuParams = ImuParams::VN100;

twr_interface::variables! {
    theta: f64 => Variable::real_input(0.0, "rad", "True body pitch (plant output theta)"),
    theta_dot: f64 => Variable::real_input(0.0, "rad/s", "True pitch rate (plant output theta_dot)"),
    theta_measured: f64 => Variable::real_output("rad", "Pitch as the IMU reports it (held between samples)").discrete().feedthrough(FEED),
    theta_dot_measured: f64 => Variable::real_output("rad/s", "Pitch rate as the IMU reports it (held between samples)").discrete().feedthrough(FEED),
    pitch_bias_now: f64 => Variable::real_output("rad", "The pitch channel's bias the next sample adds (it walks after each sample)").discrete(),
    rate_bias_now: f64 => Variable::real_output("rad/s", "The rate channel's bias the next sample adds (it walks after each sample)").discrete(),
    sample_period: f64 => Variable::real_parameter(D.sample_period, "s", "Time between samples, 1/output rate (0: every communication point)").with_min(0.0),
    latency: f64 => Variable::real_parameter(D.latency, "s", "Time from a sample to its delivery on the outputs").with_min(0.0),
    mounting_offset: f64 => Variable::real_parameter(D.mounting_offset, "rad", "Tilt of the IMU's axis on the body, added to the pitch").tunable(),
    pitch_noise_density: f64 => Variable::real_parameter(D.pitch.noise_density, "rad/sqrt(Hz)", "White-noise density of the pitch (a sample's noise: density / sqrt(sample_period))").with_min(0.0).tunable(),
    pitch_bias: f64 => Variable::real_parameter(D.pitch.bias, "rad", "Bias of the pitch at the start"),
    pitch_bias_walk: f64 => Variable::real_parameter(D.pitch.bias_walk, "rad/sqrt(s)", "Random-walk density of the pitch bias").with_min(0.0),
    pitch_resolution: f64 => Variable::real_parameter(D.pitch.resolution, "rad", "Quantization step of the pitch (0: none)").with_min(0.0).tunable(),
    rate_noise_density: f64 => Variable::real_parameter(D.rate.noise_density, "rad/s/sqrt(Hz)", "White-noise density of the pitch rate (a sample's noise: density / sqrt(sample_period))").with_min(0.0).tunable(),
    rate_bias: f64 => Variable::real_parameter(D.rate.bias, "rad/s", "Bias of the pitch rate at the start"),
    rate_bias_walk: f64 => Variable::real_parameter(D.rate.bias_walk, "rad/s/sqrt(s)", "Random-walk density of the rate bias").with_min(0.0),
    rate_resolution: f64 => Variable::real_parameter(D.rate.resolution, "rad/s", "Quantization step of the pitch rate (0: none)").with_min(0.0).tunable(),
    seed: i32 => Variable::integer_parameter(D.seed as i32, "Seed of the noise: the same seed, the same noise; give each IMU instance its own"),
}

const RULES: &[ParameterRule] = &[
    ParameterRule {
        parameters: &[
            "sample_period",
            "latency",
            "pitch_noise_density",
            "pitch_bias_walk",
            "pitch_resolution",
            "rate_noise_density",
            "rate_bias_walk",
            "rate_resolution",
        ],
        rule: "finite and >= 0",
    },
    ParameterRule {
        parameters: &["mounting_offset", "pitch_bias", "rate_bias"],
        rule: "finite",
    },
    ParameterRule {
        parameters: &["pitch_noise_density", "rate_noise_density", "sample_period"],
        rule: "a noise density > 0 needs sample_period > 0 (a sample's noise is density / sqrt(sample_period))",
    },
];

/// The FMU.
pub struct TwrImu;

fn input(v: &Values) -> ImuInput {
    ImuInput {
        theta: v.theta(),
        theta_dot: v.theta_dot(),
    }
}

impl HardwareFmu for TwrImu {
    type Part = Imu;
    const TABLE: &'static [Variable] = &TABLE;

    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrImu",
        description: "Pitch and pitch rate of the two-wheeled robot as an IMU measures them (rate, latency, noise, bias, quantization, mounting offset)",
        documentation: "Samples theta and theta_dot every sample_period (at the first communication point at or after each sample time), adds the mounting offset (pitch), the channel's bias (it walks: bias += bias_walk sqrt(dt) N(0,1) after each sample) and white noise (density / sqrt(sample_period) N(0,1)), quantizes, and delivers the sample latency later; the outputs hold the newest delivered sample. Before the first delivery the outputs show the first sample (the IMU was running before the start).\n\nThe noise comes from seed through four independent xoshiro256++ streams (pitch noise, rate noise, and the two bias walks); the FMU state saves them. With every effect 0 the outputs are the inputs bit for bit.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[RULES];

    fn build(v: &Values, t0: f64) -> Result<Imu, String> {
        let params = ImuParams {
            sample_period: v.sample_period(),
            latency: v.latency(),
            mounting_offset: v.mounting_offset(),
            pitch: ImuChannel {
                noise_density: v.pitch_noise_density(),
                bias: v.pitch_bias(),
                bias_walk: v.pitch_bias_walk(),
                resolution: v.pitch_resolution(),
            },
            rate: ImuChannel {
                noise_density: v.rate_noise_density(),
                bias: v.rate_bias(),
                bias_walk: v.rate_bias_walk(),
                resolution: v.rate_resolution(),
            },
            // Every i32 its own seed (as u32: -1 and 4294967295 are one seed).
            seed: u64::from(v.seed() as u32),
        };
        Imu::new(params, t0).map_err(|e| e.to_string())
    }

    fn write_outputs(imu: &Imu, t: f64, values: &mut Values) {
        let o = imu.output(t, &input(values));
        values.set(vr::theta_measured, o.theta);
        values.set(vr::theta_dot_measured, o.theta_dot);
        let bias = imu.bias();
        values.set(vr::pitch_bias_now, bias[0]);
        values.set(vr::rate_bias_now, bias[1]);
    }

    fn advance(imu: &mut Imu, t: f64, values: &Values, h: f64) {
        imu.advance(t, &input(values), h);
    }

    fn save(imu: &Imu, out: &mut ByteWriter) {
        let s = imu.state();
        for stream in s.streams {
            for word in stream {
                out.u64(word);
            }
        }
        out.f64(s.bias[0]);
        out.f64(s.bias[1]);
        out.u64(s.next_sample);
        out.f64(s.last_sample_time);
        let samples = s.delivered.iter().chain(&s.pending);
        out.u8(u8::from(s.delivered.is_some()));
        out.u64(s.pending.len() as u64);
        for sample in samples {
            out.f64(sample.time);
            out.f64(sample.theta);
            out.f64(sample.theta_dot);
        }
    }

    fn restore(imu: &mut Imu, input: &mut ByteReader) -> Result<(), String> {
        let truncated = |_| "truncated IMU state".to_owned();
        let mut streams = [[0u64; 4]; 4];
        for stream in &mut streams {
            for word in stream {
                *word = input.u64().map_err(truncated)?;
            }
        }
        let bias = [
            input.f64().map_err(truncated)?,
            input.f64().map_err(truncated)?,
        ];
        let next_sample = input.u64().map_err(truncated)?;
        let last_sample_time = input.f64().map_err(truncated)?;
        let has_delivered = input.u8().map_err(truncated)? != 0;
        let pending_len = input.u64().map_err(truncated)?;
        // Each sample is 24 bytes: a length beyond what is left is a corrupt state.
        if pending_len > (input.remaining() / 24) as u64 {
            return Err("corrupt IMU state: more samples than bytes".to_owned());
        }
        let mut sample = || -> Result<Sample, String> {
            Ok(Sample {
                time: input.f64().map_err(truncated)?,
                theta: input.f64().map_err(truncated)?,
                theta_dot: input.f64().map_err(truncated)?,
            })
        };
        let delivered = if has_delivered { Some(sample()?) } else { None };
        let pending = (0..pending_len)
            .map(|_| sample())
            .collect::<Result<_, _>>()?;
        imu.set_state(&ImuState {
            streams,
            bias,
            next_sample,
            last_sample_time,
            delivered,
            pending,
        })
        .map_err(|e| e.to_string())
    }
}

export_fmi2!(HardwareModel<TwrImu>);
twr_fmi3::export_fmi3!(HardwareModel<TwrImu>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked =
            twr_fmi_core::conformance::declared_bounds_agree::<HardwareModel<TwrImu>>().unwrap();
        assert!(checked > 0);
    }
}
