//! The laws of the IMU, over random parameters, seeds and inputs.

use proptest::prelude::*;
use twr_hardware::{Imu, ImuChannel, ImuInput, ImuOutput, ImuParams};

/// A channel with every effect possibly on (units of the pitch; the rate's are alike).
fn channel() -> impl Strategy<Value = ImuChannel> {
    (
        prop_oneof![Just(0.0), 1e-5..1e-2f64],
        prop_oneof![Just(0.0), -0.05..0.05f64],
        prop_oneof![Just(0.0), 1e-5..1e-2f64],
        prop_oneof![Just(0.0), 1e-5..1e-2f64],
    )
        .prop_map(|(noise_density, bias, bias_walk, resolution)| ImuChannel {
            noise_density,
            bias,
            bias_walk,
            resolution,
        })
}

/// Parameters with a sample period, everything else possibly on.
fn noisy() -> impl Strategy<Value = ImuParams> {
    (
        1e-3..0.02f64,
        prop_oneof![Just(0.0), 0.0..0.05f64],
        -0.1..0.1f64,
        channel(),
        channel(),
        any::<u64>(),
    )
        .prop_map(
            |(sample_period, latency, mounting_offset, pitch, rate, seed)| ImuParams {
                sample_period,
                latency,
                mounting_offset,
                pitch,
                rate,
                seed,
            },
        )
}

/// A pitch or rate, the signed zeros among them.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(-0.0), -1.0..1.0f64]
}

fn input() -> impl Strategy<Value = ImuInput> {
    (value(), value()).prop_map(|(theta, theta_dot)| ImuInput { theta, theta_dot })
}

/// The outputs at t0, t0 + h, ... (each read before the step from it).
fn run(imu: &mut Imu, t0: f64, h: f64, inputs: &[ImuInput]) -> Vec<ImuOutput> {
    let mut out = Vec::with_capacity(inputs.len());
    for (n, input) in inputs.iter().enumerate() {
        let t = t0 + n as f64 * h;
        out.push(imu.output(t, input));
        imu.advance(t, input, h);
    }
    out
}

fn bits(o: &ImuOutput) -> (u64, u64) {
    (o.theta.to_bits(), o.theta_dot.to_bits())
}

proptest! {
    /// With every effect off the output is the input bit for bit at every communication
    /// point, -0.0 included, however it is asked and stepped.
    #[test]
    fn with_effects_off_the_output_is_the_input_bit_for_bit(
        t0 in -10.0..10.0f64,
        steps in prop::collection::vec((input(), 1e-4..0.1f64), 1..40),
    ) {
        let mut imu = Imu::new(ImuParams::IDEAL, t0).unwrap();
        let mut t = t0;
        for (input, h) in &steps {
            let out = imu.output(t, input);
            prop_assert_eq!(bits(&out), (input.theta.to_bits(), input.theta_dot.to_bits()));
            prop_assert_eq!(out, imu.output(t, input));
            imu.advance(t, input, *h);
            t += h;
        }
    }

    /// The mounting offset and the constant biases add to the truth (no noise, no walk).
    #[test]
    fn offset_and_bias_add_to_the_truth(
        offset in -0.1..0.1f64,
        bias in (-0.05..0.05f64, -0.05..0.05f64),
        inputs in prop::collection::vec(input(), 1..20),
    ) {
        let params = ImuParams {
            mounting_offset: offset,
            pitch: ImuChannel { bias: bias.0, ..ImuChannel::IDEAL },
            rate: ImuChannel { bias: bias.1, ..ImuChannel::IDEAL },
            ..ImuParams::IDEAL
        };
        let mut imu = Imu::new(params, 0.0).unwrap();
        let out = run(&mut imu, 0.0, 0.01, &inputs);
        for (o, i) in out.iter().zip(&inputs) {
            prop_assert!((o.theta - (i.theta + offset + bias.0)).abs() < 1e-15);
            prop_assert!((o.theta_dot - (i.theta_dot + bias.1)).abs() < 1e-15);
        }
    }

    /// Same parameters, seed and inputs: the same outputs bit for bit; another seed
    /// (noise on): other outputs.
    #[test]
    fn the_noise_is_determined_by_the_seed(
        params in noisy(),
        other_seed: u64,
        density in 1e-4..1e-2f64,
        inputs in prop::collection::vec(input(), 20..40),
    ) {
        prop_assume!(other_seed != params.seed);
        let params = ImuParams {
            // Not quantized: a step coarser than the noise could hide it.
            pitch: ImuChannel { noise_density: density, resolution: 0.0, ..params.pitch },
            ..params
        };
        let h = params.sample_period;
        let a = run(&mut Imu::new(params, 0.0).unwrap(), 0.0, h, &inputs);
        let b = run(&mut Imu::new(params, 0.0).unwrap(), 0.0, h, &inputs);
        prop_assert_eq!(a.iter().map(bits).collect::<Vec<_>>(), b.iter().map(bits).collect::<Vec<_>>());
        let other = ImuParams { seed: other_seed, ..params };
        let c = run(&mut Imu::new(other, 0.0).unwrap(), 0.0, h, &inputs);
        prop_assert!(a.iter().zip(&c).any(|(a, c)| a.theta != c.theta));
    }

    /// Saved at any step and restored into a new IMU, it continues bit for bit: the
    /// state and the parameters determine everything.
    #[test]
    fn save_and_restore_continue_identically(
        params in noisy(),
        sub in 1u32..4,
        before in prop::collection::vec(input(), 0..30),
        after in prop::collection::vec(input(), 1..30),
    ) {
        let h = params.sample_period / f64::from(sub);
        let mut imu = Imu::new(params, 0.5).unwrap();
        run(&mut imu, 0.5, h, &before);
        let t = 0.5 + before.len() as f64 * h;
        let saved = imu.state();
        let mut restored = Imu::new(params, 0.5).unwrap();
        restored.set_state(&saved).unwrap();
        let a = run(&mut imu, t, h, &after);
        let b = run(&mut restored, t, h, &after);
        prop_assert_eq!(a.iter().map(bits).collect::<Vec<_>>(), b.iter().map(bits).collect::<Vec<_>>());
        prop_assert_eq!(imu.state(), restored.state());
    }

    /// Between samples the output holds, however the input moves; the sample shown at a
    /// due time (before advance) is the one advance takes.
    #[test]
    fn between_samples_the_output_holds(
        params in noisy(),
        sub in 2u32..6,
        inputs in prop::collection::vec(input(), 10..40),
    ) {
        let params = ImuParams { latency: 0.0, ..params };
        let sub = sub as usize;
        let h = params.sample_period / sub as f64;
        let out = run(&mut Imu::new(params, 0.0).unwrap(), 0.0, h, &inputs);
        for n in 1..out.len() {
            if n % sub != 0 {
                prop_assert_eq!(bits(&out[n]), bits(&out[n - 1]), "changed at step {}", n);
            }
        }
    }

    /// Steps longer than the sample period take one sample each: every communication
    /// point shows the input there.
    #[test]
    fn a_step_over_several_sample_instants_takes_one_sample(
        period in 1e-3..0.01f64,
        steps in prop::collection::vec((input(), 1.01..5.0f64), 1..30),
    ) {
        let params = ImuParams { sample_period: period, ..ImuParams::IDEAL };
        let mut imu = Imu::new(params, 0.0).unwrap();
        let mut t = 0.0;
        for (input, ratio) in &steps {
            let shown = imu.output(t, input);
            prop_assert_eq!((shown.theta, shown.theta_dot), (input.theta, input.theta_dot));
            imu.advance(t, input, ratio * period);
            t += ratio * period;
        }
    }

    /// With latency L and a ramp input, the output at t is the noise-free sample taken
    /// at the last sample time <= t - L (the first sample before any is delivered).
    /// The latency is (j + f) communication steps and the sample period m steps, so the
    /// expected sample follows from integers.
    #[test]
    fn the_output_is_the_sample_taken_latency_ago(
        t0 in -1.0..1.0f64,
        h in 1e-4..1e-2f64,
        m in 1usize..5,
        j in 0usize..12,
        f in prop_oneof![Just(0.0), 0.01..0.99f64],
        slope in -2.0..2.0f64,
    ) {
        let latency = (j as f64 + f) * h;
        let delay = j + usize::from(f > 0.0);
        let params = ImuParams { sample_period: m as f64 * h, latency, ..ImuParams::IDEAL };
        let mut imu = Imu::new(params, t0).unwrap();
        let ramp = |n: usize| {
            let t = t0 + n as f64 * h;
            (t, ImuInput { theta: slope * t, theta_dot: slope })
        };
        for n in 0..60 {
            let (t, input) = ramp(n);
            // Samples at the steps that are multiples of m; the newest one delivered.
            let newest = n.checked_sub(delay).map(|d| d - d % m).unwrap_or(0);
            let expected = ramp(newest).1;
            let out = imu.output(t, &input);
            prop_assert_eq!(out.theta.to_bits(), expected.theta.to_bits(), "step {}", n);
            imu.advance(t, &input, h);
        }
    }

    /// The white noise's standard deviation over 10^4 samples is within 10 % of
    /// density / sqrt(T_s), in both channels.
    #[test]
    fn the_noise_has_the_density_s_standard_deviation(
        period in 1e-3..0.02f64,
        density in (1e-5..1e-2f64, 1e-5..1e-2f64),
        seed: u64,
    ) {
        let params = ImuParams {
            sample_period: period,
            pitch: ImuChannel { noise_density: density.0, ..ImuChannel::IDEAL },
            rate: ImuChannel { noise_density: density.1, ..ImuChannel::IDEAL },
            seed,
            ..ImuParams::IDEAL
        };
        let mut imu = Imu::new(params, 0.0).unwrap();
        let n = 10_000;
        let mut sums = [[0.0; 2]; 2];
        for k in 0..n {
            let t = k as f64 * period;
            let truth = ImuInput { theta: (3.0 * t).sin(), theta_dot: 3.0 * (3.0 * t).cos() };
            let out = imu.output(t, &truth);
            let errors = [out.theta - truth.theta, out.theta_dot - truth.theta_dot];
            for (s, e) in sums.iter_mut().zip(errors) {
                s[0] += e;
                s[1] += e * e;
            }
            imu.advance(t, &truth, period);
        }
        for (s, d) in sums.iter().zip([density.0, density.1]) {
            let mean = s[0] / n as f64;
            let std = (s[1] / n as f64 - mean * mean).sqrt();
            let expected = d / period.sqrt();
            prop_assert!((std / expected - 1.0).abs() < 0.1, "std {} vs {}", std, expected);
        }
    }

    /// With a resolution q every output is a multiple of q, whatever else is on.
    #[test]
    fn the_output_is_a_multiple_of_the_resolution(
        params in noisy(),
        q in (1e-4..0.05f64, 1e-4..0.05f64),
        inputs in prop::collection::vec(input(), 1..40),
    ) {
        let params = ImuParams {
            pitch: ImuChannel { resolution: q.0, ..params.pitch },
            rate: ImuChannel { resolution: q.1, ..params.rate },
            ..params
        };
        let out = run(&mut Imu::new(params, 0.0).unwrap(), 0.0, params.sample_period / 2.0, &inputs);
        for o in &out {
            for (y, q) in [(o.theta, q.0), (o.theta_dot, q.1)] {
                let steps = y / q;
                prop_assert!((steps - steps.round()).abs() < 1e-9, "{} is {} steps of {}", y, steps, q);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// The bias walk's variance grows linearly with time: over 1000 seeds the variance
    /// of the bias after n samples is within 30 % of walk^2 n T_s, at two times (the
    /// estimate's own spread is 4.5 %).
    #[test]
    fn the_bias_walk_s_variance_grows_linearly(
        period in 1e-3..0.02f64,
        walk in 1e-4..1e-1f64,
        base_seed: u64,
    ) {
        let params = ImuParams {
            sample_period: period,
            rate: ImuChannel { bias_walk: walk, ..ImuChannel::IDEAL },
            ..ImuParams::IDEAL
        };
        let (seeds, early, late) = (1000u64, 50usize, 200usize);
        let mut sum_sq = [0.0; 2];
        for s in 0..seeds {
            let mut imu = Imu::new(ImuParams { seed: base_seed.wrapping_add(s), ..params }, 0.0).unwrap();
            let at_rest = ImuInput::default();
            for n in 0..=late {
                let t = n as f64 * period;
                let bias = imu.output(t, &at_rest).theta_dot;
                if n == early {
                    sum_sq[0] += bias * bias;
                }
                if n == late {
                    sum_sq[1] += bias * bias;
                }
                imu.advance(t, &at_rest, period);
            }
        }
        for (sq, n) in sum_sq.iter().zip([early, late]) {
            let variance = sq / seeds as f64;
            let expected = walk * walk * n as f64 * period;
            prop_assert!((variance / expected - 1.0).abs() < 0.3, "{} vs {} after {} samples", variance, expected, n);
        }
    }
}
