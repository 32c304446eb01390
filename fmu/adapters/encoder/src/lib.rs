//! TwrEncoder: [`twr_hardware::Encoder`], the robot's wheel angle and speed as its wheel
//! encoder gives them (thesis ch. 7.1: position from the counts, speed by differencing
//! at the sample rate), as an FMI 2.0 and 3.0 Co-Simulation FMU.

use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::{ModelInfo, ParameterRule, Values, Variable};
use twr_fmi2::export_fmi2;
use twr_hardware::encoder::{Encoder, EncoderInput, EncoderOutput, EncoderParams, EncoderState};
use twr_interface::controller::CLOSED_LOOP_EXPERIMENT;
use twr_interface::hardware::{HardwareFmu, HardwareModel};
use twr_model::params::Requirement;

const FEED: &[&str] = &["phi", "theta", "x_dot"];
const D: EncoderParams = EncoderParams::DEFAULT;

twr_interface::variables! {
    phi: f64 => Variable::real_input(0.0, "rad", "True wheel angle relative to the world (plant output phi)"),
    theta: f64 => Variable::real_input(0.0, "rad", "True body pitch (plant output theta): the encoder on the body counts phi - theta"),
    x_dot: f64 => Variable::real_input(0.0, "m/s", "True speed (plant output x_dot): the speed before the first difference, and the exact encoder's"),
    phi_measured: f64 => Variable::real_output("rad", "Wheel angle from the counts, the pitch added back (held between samples)").discrete().feedthrough(FEED),
    x_dot_measured: f64 => Variable::real_output("m/s", "Speed by differencing: r (phi_k - phi_k-1) / (t_k - t_k-1), the speed rolled along the path (held between samples)").discrete().feedthrough(FEED),
    s_measured: f64 => Variable::real_output("m", "Distance rolled r phi_measured").discrete().feedthrough(FEED),
    counts_per_rev: i32 => Variable::integer_parameter(D.counts_per_rev as i32, "Counts per revolution of the wheel relative to the body (0: exact, the plant's phi and x_dot)").with_min(0.0),
    sample_period: f64 => Variable::real_parameter(D.sample_period, "s", "Time between samples (0: every communication point)").with_min(0.0),
    r: f64 => Variable::real_parameter(D.r, "m", "Wheel radius the speed is computed with").with_min(Requirement::Positive.min()).tunable(),
}

const RULES: &[ParameterRule] = &[
    ParameterRule {
        parameters: &["counts_per_rev", "sample_period"],
        rule: ">= 0 (finite)",
    },
    ParameterRule {
        parameters: &["r"],
        rule: "finite and > 0",
    },
];

/// The FMU.
pub struct TwrEncoder;

fn input(v: &Values) -> EncoderInput {
    EncoderInput {
        phi: v.phi(),
        theta: v.theta(),
        x_dot: v.x_dot(),
    }
}

impl HardwareFmu for TwrEncoder {
    type Part = Encoder;
    const TABLE: &'static [Variable] = &TABLE;

    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrEncoder",
        description: "Wheel angle and speed of the two-wheeled robot as a wheel encoder measures them (counts, differencing at the sample rate)",
        documentation: "Every sample_period the encoder counts the wheel's rotation relative to the body, floor((phi - theta) counts_per_rev / 2 pi), and the robot's software adds the pitch back (the true pitch here: the IMU's error in that sum is left out) to give phi_measured; the speed is the difference of two samples over their time, r (phi_k - phi_k-1) / (t_k - t_k-1), held until the next. At the first sample the speed is the input x_dot (the software starts from the known initial speed).\n\ncounts_per_rev = 0 is the exact encoder: phi_measured = phi and x_dot_measured = x_dot, sampled and held; with sample_period 0 too the outputs are the inputs bit for bit.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[RULES];

    fn build(v: &Values, t0: f64) -> Result<Encoder, String> {
        let counts = v.counts_per_rev();
        if counts < 0 {
            return Err(format!(
                "parameter `counts_per_rev` = {counts} must be >= 0"
            ));
        }
        let params = EncoderParams {
            counts_per_rev: counts as u32,
            sample_period: v.sample_period(),
            r: v.r(),
        };
        Encoder::new(params, t0).map_err(|e| e.to_string())
    }

    fn write_outputs(encoder: &Encoder, t: f64, values: &mut Values) {
        let o = encoder.output(t, &input(values));
        values.set(vr::phi_measured, o.phi);
        values.set(vr::x_dot_measured, o.x_dot);
        values.set(vr::s_measured, o.s);
    }

    fn advance(encoder: &mut Encoder, t: f64, values: &Values, h: f64) {
        encoder.advance(t, &input(values), h);
    }

    fn save(encoder: &Encoder, out: &mut ByteWriter) {
        write_state(&encoder.state(), out);
    }

    fn restore(encoder: &mut Encoder, input: &mut ByteReader) -> Result<(), String> {
        let state = read_state(input).map_err(|_| "truncated encoder state".to_owned())?;
        encoder.set_state(&state).map_err(|e| e.to_string())
    }
}

fn write_state(s: &EncoderState, out: &mut ByteWriter) {
    out.u64(s.next_sample);
    out.f64(s.last_sample_time);
    out.bool(s.held.is_some());
    let held = s.held.unwrap_or(EncoderOutput {
        phi: 0.0,
        x_dot: 0.0,
        s: 0.0,
    });
    for v in [held.phi, held.x_dot, held.s] {
        out.f64(v);
    }
}

fn read_state(input: &mut ByteReader) -> Result<EncoderState, twr_fmi_core::bytes::Truncated> {
    let next_sample = input.u64()?;
    let last_sample_time = input.f64()?;
    let has_held = input.bool()?;
    let held = EncoderOutput {
        phi: input.f64()?,
        x_dot: input.f64()?,
        s: input.f64()?,
    };
    Ok(EncoderState {
        next_sample,
        last_sample_time,
        held: has_held.then_some(held),
    })
}
export_fmi2!(HardwareModel<TwrEncoder>);
twr_fmi3::export_fmi3!(HardwareModel<TwrEncoder>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked =
            twr_fmi_core::conformance::declared_bounds_agree::<HardwareModel<TwrEncoder>>()
                .unwrap();
        assert!(checked > 0);
    }
}
