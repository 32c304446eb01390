//! The laws of the wheel drive, over random parameters and inputs.

use approx::relative_eq;
use proptest::prelude::*;
use twr_hardware::{Drive, DriveInput, DriveParams, MotorParams};

/// A motor with every parameter drawn from its range, all effects possibly on.
fn motor() -> impl Strategy<Value = MotorParams> {
    (
        (0.01..1.0f64, 0.0..0.1f64, 0.5..20.0f64, 0.2..50.0f64),
        (0.3..=1.0f64, prop_oneof![Just(0.0), 1e-4..0.1f64]),
        (0.0..1.0f64, 0.05..5.0f64, 5.0..100.0f64),
    )
        .prop_map(
            |((k_t, friction, i_max, gear), (efficiency, tau), (k_e, resistance, v_supply))| {
                MotorParams {
                    k_t,
                    friction,
                    i_max,
                    gear,
                    efficiency,
                    current_time_constant: tau,
                    k_e,
                    resistance,
                    v_supply,
                }
            },
        )
}

/// `motor()` with an instant current loop.
fn instant_motor() -> impl Strategy<Value = MotorParams> {
    motor().prop_map(|m| MotorParams {
        current_time_constant: 0.0,
        ..m
    })
}

/// A command or a speed, with the signed zeros among them.
fn value(range: f64) -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(-0.0), -range..range]
}

fn input() -> impl Strategy<Value = DriveInput> {
    ([value(20.0), value(20.0)], [value(50.0), value(50.0)]).prop_map(
        |(torque_command, wheel_speed)| DriveInput {
            torque_command,
            wheel_speed,
        },
    )
}

/// Wheel torque per ampere as the model defines it.
fn c(m: &MotorParams) -> f64 {
    m.efficiency * m.gear * m.k_t
}

proptest! {
    /// With friction 0, limits not binding, time constant 0, gear 1 and efficiency 1 the
    /// wheel torque is the command bit for bit, at every call and after steps.
    #[test]
    fn with_effects_off_the_torque_is_the_command_bit_for_bit(
        k_t in 0.05..1.0f64,
        k_e in 0.0..1.0f64,
        resistance in 0.1..2.0f64,
        steps in prop::collection::vec((input(), 1e-4..0.1f64), 1..20),
    ) {
        let off = MotorParams {
            k_t,
            friction: 0.0,
            i_max: 1e4,
            gear: 1.0,
            efficiency: 1.0,
            current_time_constant: 0.0,
            k_e,
            resistance,
            v_supply: 1e4,
        };
        let mut drive = Drive::new(DriveParams::symmetric(off), 0.0).unwrap();
        let mut t = 0.0;
        for (input, h) in &steps {
            let out = drive.output(t, input);
            for i in 0..2 {
                prop_assert_eq!(out.wheel_torque[i].to_bits(), input.torque_command[i].to_bits());
            }
            drive.advance(t, input, *h);
            t += h;
        }
    }

    /// For a constant command and speed the lagging torque moves toward its target with
    /// every step and never passes it (first order), however long the steps.
    #[test]
    fn the_current_loop_approaches_the_command_monotonically(
        m in motor(),
        tau in 1e-4..0.1f64,
        start in -20.0..20.0f64,
        command in value(20.0),
        w in value(50.0),
        steps in prop::collection::vec(0.0..0.05f64, 1..50),
    ) {
        let m = MotorParams { current_time_constant: tau, ..m };
        let mut drive = Drive::new(DriveParams::symmetric(m), 0.0).unwrap();
        let limit = c(&m) * m.i_max;
        let mut state = drive.state();
        state.tau = [start.clamp(-limit, limit); 2];
        drive.set_state(state);
        let input = DriveInput { torque_command: [command; 2], wheel_speed: [w; 2] };
        // The settled torque: where a very long step ends.
        let mut settled = drive.clone();
        settled.advance(0.0, &input, 1e3 * tau);
        let target = settled.output(0.0, &input).wheel_torque[0];
        let mut t = 0.0;
        let mut before = drive.output(t, &input).wheel_torque[0];
        for h in steps {
            drive.advance(t, &input, h);
            t += h;
            let now = drive.output(t, &input).wheel_torque[0];
            // Between the previous value and the target, both ends allowed.
            let (lo, hi) = if before <= target { (before, target) } else { (target, before) };
            prop_assert!(lo <= now && now <= hi, "{} -> {} toward {}", before, now, target);
            before = now;
        }
    }

    /// The delivered torque (before friction, tau = c i) never exceeds c i_max in
    /// magnitude, whatever the command, the speed, the loop and the steps.
    #[test]
    fn the_delivered_torque_never_exceeds_the_current_limit(
        left in motor(),
        right in motor(),
        steps in prop::collection::vec((input(), 0.0..0.05f64), 1..30),
    ) {
        let mut drive = Drive::new(DriveParams { left, right }, 0.0).unwrap();
        let mut t = 0.0;
        for (input, h) in &steps {
            let out = drive.output(t, input);
            drive.advance(t, input, *h);
            t += h;
            for (i, m) in [left, right].iter().enumerate() {
                prop_assert!(drive.state().tau[i].abs() <= c(m) * m.i_max);
                prop_assert!(out.current[i].abs() <= m.i_max * (1.0 + 1e-12));
            }
        }
    }

    /// With the loop instant the terminal voltage never exceeds the supply in magnitude
    /// (up to rounding), for back-EMFs up to v_supply + R i_max (beyond, the current
    /// limit wins and the drive brakes at full current).
    #[test]
    fn the_voltage_never_exceeds_the_supply(
        m in instant_motor(),
        command in value(50.0),
        speed_fraction in -1.0..1.0f64,
    ) {
        let drive = Drive::new(DriveParams::symmetric(m), 0.0).unwrap();
        let max_emf = m.v_supply + m.resistance * m.i_max;
        // Speeds whose back-EMF k_e gear w spans the whole range.
        let w = if m.k_e > 0.0 { speed_fraction * max_emf / (m.k_e * m.gear) } else { 1e3 * speed_fraction };
        let input = DriveInput { torque_command: [command, -command], wheel_speed: [w, -w] };
        let out = drive.output(0.0, &input);
        for v in out.voltage {
            let rounding = 1e-12 * (m.v_supply + m.k_e * m.gear * w.abs());
            prop_assert!(v.abs() <= m.v_supply + rounding, "{} V > {} V", v, m.v_supply);
        }
    }

    /// Power is the sum of V i over the motors, V = R i + k_e gear w, and the energy is
    /// the rectangle-rule integral of the power over the steps.
    #[test]
    fn power_is_v_times_i_and_energy_its_integral(
        left in motor(),
        right in motor(),
        steps in prop::collection::vec((input(), 0.0..0.05f64), 1..30),
    ) {
        let mut drive = Drive::new(DriveParams { left, right }, 0.0).unwrap();
        let (mut t, mut energy, mut scale) = (0.0, 0.0, 0.0);
        for (input, h) in &steps {
            let out = drive.output(t, input);
            for (i, m) in [left, right].iter().enumerate() {
                let v = m.resistance * out.current[i] + m.k_e * m.gear * input.wheel_speed[i];
                prop_assert!(relative_eq!(out.voltage[i], v, epsilon = 1e-12, max_relative = 1e-12));
            }
            let power = out.voltage[0] * out.current[0] + out.voltage[1] * out.current[1];
            prop_assert_eq!(out.power, power);
            prop_assert!((out.energy - energy).abs() <= 1e-12 * (1.0 + scale));
            energy += power * h;
            scale += (power * h).abs();
            drive.advance(t, input, *h);
            t += h;
        }
        prop_assert!((drive.output(t, &steps[0].0).energy - energy).abs() <= 1e-12 * (1.0 + scale));
    }

    /// The sides are independent: whatever the right side is given, the left side's
    /// outputs are the same, bit for bit, step after step.
    #[test]
    fn left_and_right_are_independent(
        left in motor(),
        right in motor(),
        steps in prop::collection::vec(
            (input(), value(20.0), value(50.0), 0.0..0.05f64), 1..30),
    ) {
        let params = DriveParams { left, right };
        let mut a = Drive::new(params, 0.0).unwrap();
        let mut b = Drive::new(params, 0.0).unwrap();
        let mut t = 0.0;
        for (input, command, w, h) in &steps {
            let mut other = *input;
            other.torque_command[1] = *command;
            other.wheel_speed[1] = *w;
            let (oa, ob) = (a.output(t, input), b.output(t, &other));
            prop_assert_eq!(oa.wheel_torque[0].to_bits(), ob.wheel_torque[0].to_bits());
            prop_assert_eq!(oa.current[0].to_bits(), ob.current[0].to_bits());
            prop_assert_eq!(oa.voltage[0].to_bits(), ob.voltage[0].to_bits());
            a.advance(t, input, *h);
            b.advance(t, &other, *h);
            prop_assert_eq!(a.state().tau[0].to_bits(), b.state().tau[0].to_bits());
            t += h;
        }
    }

    /// output is pure and the state determines the rest: a copy restored from a saved
    /// state continues bit for bit.
    #[test]
    fn save_and_restore_continue_identically(
        left in motor(),
        right in motor(),
        before in prop::collection::vec((input(), 0.0..0.05f64), 0..10),
        after in prop::collection::vec((input(), 0.0..0.05f64), 1..10),
    ) {
        let params = DriveParams { left, right };
        let mut drive = Drive::new(params, 0.0).unwrap();
        let mut t = 0.0;
        for (input, h) in &before {
            drive.advance(t, input, *h);
            t += h;
        }
        let mut restored = Drive::new(params, 0.0).unwrap();
        restored.set_state(drive.state());
        for (input, h) in &after {
            let out = drive.output(t, input);
            prop_assert_eq!(out, drive.output(t, input));
            prop_assert_eq!(out, restored.output(t, input));
            drive.advance(t, input, *h);
            restored.advance(t, input, *h);
            t += h;
        }
    }
}
