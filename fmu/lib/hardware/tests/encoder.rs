//! The laws of the wheel encoder, over random parameters and motions.

use std::f64::consts::TAU;

use proptest::prelude::*;
use twr_hardware::{Encoder, EncoderInput, EncoderOutput, EncoderParams};

fn params() -> impl Strategy<Value = EncoderParams> {
    (1u32..5000, 1e-3..0.05f64, 0.05..0.5f64).prop_map(|(counts_per_rev, sample_period, r)| {
        EncoderParams {
            counts_per_rev,
            sample_period,
            r,
        }
    })
}

/// An angle or speed, the signed zeros among them.
fn value(range: f64) -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(-0.0), -range..range]
}

fn input() -> impl Strategy<Value = EncoderInput> {
    (value(100.0), value(1.0), value(5.0)).prop_map(|(phi, theta, x_dot)| EncoderInput {
        phi,
        theta,
        x_dot,
    })
}

/// The outputs at t0, t0 + h, ... (each read before the step from it).
fn run(enc: &mut Encoder, t0: f64, h: f64, inputs: &[EncoderInput]) -> Vec<EncoderOutput> {
    let mut out = Vec::with_capacity(inputs.len());
    for (n, input) in inputs.iter().enumerate() {
        let t = t0 + n as f64 * h;
        out.push(enc.output(t, input));
        enc.advance(t, input, h);
    }
    out
}

fn bits(o: &EncoderOutput) -> [u64; 3] {
    [o.phi.to_bits(), o.x_dot.to_bits(), o.s.to_bits()]
}

proptest! {
    /// Exact counting and no period: angle and speed are the inputs bit for bit, -0.0
    /// included, and s = r phi.
    #[test]
    fn with_effects_off_the_outputs_are_the_inputs_bit_for_bit(
        r in 0.05..0.5f64,
        steps in prop::collection::vec((input(), 1e-4..0.1f64), 1..40),
    ) {
        let mut enc = Encoder::new(EncoderParams { r, ..EncoderParams::IDEAL }, 0.0).unwrap();
        let mut t = 0.0;
        for (input, h) in &steps {
            let out = enc.output(t, input);
            prop_assert_eq!(out.phi.to_bits(), input.phi.to_bits());
            prop_assert_eq!(out.x_dot.to_bits(), input.x_dot.to_bits());
            prop_assert_eq!(out.s.to_bits(), (r * input.phi).to_bits());
            enc.advance(t, input, *h);
            t += h;
        }
    }

    /// phi_hat is within one count below the true angle, and phi_hat - theta is a whole
    /// number of counts 2 pi / cpr.
    #[test]
    fn the_angle_is_within_one_count_and_on_the_count_grid(
        p in params(),
        inputs in prop::collection::vec(input(), 1..40),
    ) {
        let count = TAU / f64::from(p.counts_per_rev);
        let out = run(&mut Encoder::new(p, 0.0).unwrap(), 0.0, p.sample_period, &inputs);
        for (o, i) in out.iter().zip(&inputs) {
            let rounding = 1e-12 * (1.0 + i.phi.abs() + i.theta.abs());
            let below = i.phi - o.phi;
            prop_assert!(-rounding <= below && below < count + rounding, "{} below by {}", o.phi, below);
            let counts = (o.phi - i.theta) / count;
            prop_assert!((counts - counts.round()).abs() < 1e-6, "{} counts", counts);
            prop_assert_eq!(o.s, p.r * o.phi);
        }
    }

    /// A constant wheel rate gives a speed within r (2 pi / cpr) / T_s of r * rate, after
    /// the first sample, whatever the pitch does (it is added back exactly).
    #[test]
    fn a_constant_rate_gives_the_speed_within_one_count_per_period(
        p in params(),
        rate in -50.0..50.0f64,
        phi0 in -10.0..10.0f64,
        pitch in (-0.5..0.5f64, -2.0..2.0f64, 0.0..30.0f64),
        sub in 1u32..4,
    ) {
        let h = p.sample_period / f64::from(sub);
        let motion = |t: f64| EncoderInput {
            phi: phi0 + rate * t,
            theta: pitch.0 + pitch.1 * t + 0.1 * (pitch.2 * t).sin(),
            x_dot: 0.0,
        };
        let inputs: Vec<_> = (0..60).map(|n| motion(n as f64 * h)).collect();
        let out = run(&mut Encoder::new(p, 0.0).unwrap(), 0.0, h, &inputs);
        let bound = p.r * (TAU / f64::from(p.counts_per_rev)) / p.sample_period;
        for o in &out[sub as usize..] {
            let error = (o.x_dot - p.r * rate).abs();
            prop_assert!(error <= bound * (1.0 + 1e-6) + 1e-9, "speed {} vs {}: {} > {}", o.x_dot, p.r * rate, error, bound);
        }
        // At t0 the speed is the input's.
        prop_assert_eq!(out[0].x_dot, 0.0);
    }

    /// Between samples all outputs hold, however the input moves.
    #[test]
    fn between_samples_the_output_holds(
        p in prop_oneof![params(), (1e-3..0.05f64).prop_map(|sample_period| EncoderParams { sample_period, ..EncoderParams::IDEAL })],
        sub in 2usize..6,
        inputs in prop::collection::vec(input(), 10..40),
    ) {
        let out = run(&mut Encoder::new(p, 0.0).unwrap(), 0.0, p.sample_period / sub as f64, &inputs);
        for n in 1..out.len() {
            if n % sub != 0 {
                prop_assert_eq!(bits(&out[n]), bits(&out[n - 1]), "changed at step {}", n);
            }
        }
    }

    /// Saved at any step and restored into a new encoder, it continues bit for bit.
    #[test]
    fn save_and_restore_continue_identically(
        p in params(),
        sub in 1u32..4,
        before in prop::collection::vec(input(), 0..30),
        after in prop::collection::vec(input(), 1..30),
    ) {
        let h = p.sample_period / f64::from(sub);
        let mut enc = Encoder::new(p, 1.0).unwrap();
        run(&mut enc, 1.0, h, &before);
        let t = 1.0 + before.len() as f64 * h;
        let mut restored = Encoder::new(p, 1.0).unwrap();
        restored.set_state(&enc.state()).unwrap();
        let a = run(&mut enc, t, h, &after);
        let b = run(&mut restored, t, h, &after);
        prop_assert_eq!(a.iter().map(bits).collect::<Vec<_>>(), b.iter().map(bits).collect::<Vec<_>>());
        prop_assert_eq!(enc.state(), restored.state());
    }
}
