//! Both wheel motors with their drivers and gearboxes, left and right apart: a torque
//! command limited by the current and the supply voltage, delivered through a first-order
//! current loop, less viscous friction; the electrical power and energy drawn.
//!
//! Computed in wheel-torque units throughout, so that with every effect off (friction 0,
//! limits not binding, time constant 0, gear 1, efficiency 1) the wheel torque is the
//! command bit for bit: no `x * c / c` round trip stands in that path.

use crate::error::{HardwareError, Range, check};

/// One motor with its driver and gearbox. The defaults are Table 2-1's motor with gear 1;
/// the electrical values that table does not give are marked as assumed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorParams {
    /// Torque constant at the motor shaft [N m/A], > 0 (default 0.1911).
    pub k_t: f64,
    /// Viscous friction at the wheel [N m s/rad] per motor, acting against the wheel's
    /// rate relative to the body, >= 0 (default 0.0292; off: 0).
    pub friction: f64,
    /// Current limit of the driver \[A\], > 0 (default 5; off: large, e.g. 1e4).
    pub i_max: f64,
    /// Gear ratio motor:wheel \[1\], > 0 (default 1): the motor turns `gear` times the
    /// wheel's rate.
    pub gear: f64,
    /// Gearbox efficiency \[1\] in (0, 1] (default 1), applied in both directions: wheel
    /// torque = efficiency * gear * k_t * i whether the motor drives or is driven (an
    /// efficiency that depended on the direction of power would make the torque jump
    /// where the power crosses zero).
    pub efficiency: f64,
    /// Time constant of the current loop \[s\], first order, >= 0 (default 0: the current
    /// follows the command at once). Its bandwidth is 1 / `current_time_constant`
    /// \[rad/s\].
    pub current_time_constant: f64,
    /// Back-EMF constant at the motor shaft [V s/rad], >= 0 (default 0.1911: in SI units
    /// it equals k_t).
    pub k_e: f64,
    /// Winding resistance \[Ohm\], > 0 (default 0.5, assumed: plausible for this motor,
    /// not from the thesis).
    pub resistance: f64,
    /// Supply voltage of the driver \[V\], > 0 (default 1e4: not binding; off: large).
    pub v_supply: f64,
}

impl MotorParams {
    /// Table 2-1's motor, gear 1, efficiency 1, instant current loop, supply not binding.
    pub const DEFAULT: MotorParams = MotorParams {
        k_t: 0.1911,
        friction: 0.0292,
        i_max: 5.0,
        gear: 1.0,
        efficiency: 1.0,
        current_time_constant: 0.0,
        k_e: 0.1911,
        resistance: 0.5,
        v_supply: 1e4,
    };

    /// Every field checked by its name, e.g. "parameter `gear` = -1 must be > 0";
    /// `side`, when given, is appended as " (left motor)".
    fn validate(&self, side: Option<&str>) -> Result<(), HardwareError> {
        let fields = [
            ("k_t", self.k_t, Range::Positive),
            ("friction", self.friction, Range::NonNegative),
            ("i_max", self.i_max, Range::Positive),
            ("gear", self.gear, Range::Positive),
            ("efficiency", self.efficiency, Range::UnitInterval),
            (
                "current_time_constant",
                self.current_time_constant,
                Range::NonNegative,
            ),
            ("k_e", self.k_e, Range::NonNegative),
            ("resistance", self.resistance, Range::Positive),
            ("v_supply", self.v_supply, Range::Positive),
        ];
        for (name, value, range) in fields {
            check(name, value, range).map_err(|e| match side {
                Some(side) => HardwareError::new(format!("{e} ({side} motor)")),
                None => e,
            })?;
        }
        Ok(())
    }
}

impl Default for MotorParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The two motors: index 0 is the left, 1 the right, in every array of this module.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// The left motor.
    pub left: MotorParams,
    /// The right motor.
    pub right: MotorParams,
}

impl DriveParams {
    /// Both sides [`MotorParams::DEFAULT`].
    pub const DEFAULT: DriveParams = DriveParams::symmetric(MotorParams::DEFAULT);

    /// The same motor on both sides.
    pub const fn symmetric(m: MotorParams) -> Self {
        DriveParams { left: m, right: m }
    }
}

impl Default for DriveParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What the drive is given at a communication time.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DriveInput {
    /// Wheel torque asked of each side [N m], > 0 drives the robot forward.
    pub torque_command: [f64; 2],
    /// Each wheel's rate relative to the body, phi_dot - theta_dot \[rad/s\] (the motor
    /// sits on the body), > 0 forward.
    pub wheel_speed: [f64; 2],
}

/// What the drive delivers.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DriveOutput {
    /// Torque on each wheel [N m], > 0 forward: the motor's torque less friction.
    pub wheel_torque: [f64; 2],
    /// Each motor's current \[A\], > 0 driving forward.
    pub current: [f64; 2],
    /// Each motor's terminal voltage R i + k_e gear omega \[V\].
    pub voltage: [f64; 2],
    /// Electrical power drawn by both motors, the sum of V i \[W\]; < 0 regenerating.
    pub power: f64,
    /// The integral of `power` since t0 \[J\] (rectangle rule, see [`Drive::advance`]).
    pub energy: f64,
}

impl DriveOutput {
    /// The two wheel torques summed [N m] (what a planar model of the robot takes).
    pub fn total_torque(&self) -> f64 {
        self.wheel_torque[0] + self.wheel_torque[1]
    }
}

/// The drive's state: with the parameters it determines every output.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DriveState {
    /// Each motor's delivered torque before friction, at the wheel [N m] (the current
    /// loop's state; 0 at t0).
    pub tau: [f64; 2],
    /// Electrical energy drawn since t0 \[J\].
    pub energy: f64,
}

/// One side's parameters and the constants derived from them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Side {
    p: MotorParams,
    /// Wheel torque per ampere, efficiency * gear * k_t [N m/A].
    c: f64,
    /// The current limit as a wheel torque, c * i_max [N m].
    torque_limit: f64,
    /// Back-EMF per wheel rate, k_e * gear [V s/rad].
    emf: f64,
}

/// `x` held in [lo, hi]; unlike `f64::clamp` it passes a NaN through and never panics
/// (a NaN wheel speed gives NaN bounds).
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

impl Side {
    fn new(p: MotorParams) -> Self {
        let c = p.efficiency * p.gear * p.k_t;
        Side {
            p,
            c,
            torque_limit: c * p.i_max,
            emf: p.k_e * p.gear,
        }
    }

    /// The torque the driver can deliver for `command` [N m] at the wheel rate `w`
    /// \[rad/s\]: the command held within the current limit, then within the torques
    /// whose voltage R i + k_e gear w stays within the supply. The second interval always
    /// has width 2 c v_supply / R; when the back-EMF exceeds the supply it lies on one side
    /// of zero (the driver can only brake). When it does not meet the current limit at
    /// all (back-EMF beyond v_supply + R i_max) the current limit wins: the nearest torque
    /// within it, full braking current.
    fn demanded(&self, command: f64, w: f64) -> f64 {
        let within_current = clamp(command, -self.torque_limit, self.torque_limit);
        let emf = self.emf * w;
        let v = self.p.v_supply;
        let r = self.p.resistance;
        let within_voltage = clamp(
            within_current,
            self.c * (-v - emf) / r,
            self.c * (v - emf) / r,
        );
        clamp(within_voltage, -self.torque_limit, self.torque_limit)
    }

    fn instant(&self) -> bool {
        self.p.current_time_constant == 0.0
    }
}

/// Both wheel drives. Per side, in wheel-torque units with c = efficiency * gear * k_t:
/// the command is limited to |tau_d| <= c i_max and to |R i + k_e gear w| <= v_supply
/// ([`MotorParams`]); the delivered torque tau follows tau_d at once (time constant 0:
/// the output uses the input of the call, direct feedthrough) or as a first-order lag
/// (the output shows the state; [`Drive::advance`] moves it exactly for the held input);
/// the wheel torque is tau - friction w, the current tau / c.
///
/// ```
/// use twr_hardware::{Drive, DriveInput, DriveParams, MotorParams};
/// let lagging = MotorParams { current_time_constant: 0.01, friction: 0.0, ..MotorParams::DEFAULT };
/// let mut drive = Drive::new(DriveParams::symmetric(lagging), 0.0)?;
/// let input = DriveInput { torque_command: [0.5, 0.5], wheel_speed: [0.0, 0.0] };
/// assert_eq!(drive.output(0.0, &input).total_torque(), 0.0); // the loop starts at rest
/// drive.advance(0.0, &input, 0.01); // one time constant
/// let torque = drive.output(0.01, &input).wheel_torque[0];
/// assert!((torque - 0.5 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
/// # Ok::<(), twr_hardware::HardwareError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    params: DriveParams,
    sides: [Side; 2],
    state: DriveState,
}

impl Drive {
    /// The drive at rest at `t0` \[s\] (tau = 0, energy 0); the error names the first
    /// parameter out of range, e.g. "parameter `gear` = -1 must be > 0", and the side
    /// when the two motors differ: "... must be > 0 (right motor)".
    pub fn new(params: DriveParams, t0: f64) -> Result<Drive, HardwareError> {
        // The same motor on both sides is one set of parameters: name no side.
        if params.left == params.right {
            params.left.validate(None)?;
        } else {
            params.left.validate(Some("left"))?;
            params.right.validate(Some("right"))?;
        }
        check("t0", t0, Range::Finite)?;
        Ok(Drive {
            params,
            sides: [Side::new(params.left), Side::new(params.right)],
            state: DriveState::default(),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &DriveParams {
        &self.params
    }

    /// The outputs at `t` \[s\] with `input` (pure: the same for the same state and
    /// input). `t` does not enter: the drive is time-invariant.
    pub fn output(&self, _t: f64, input: &DriveInput) -> DriveOutput {
        let mut out = DriveOutput {
            energy: self.state.energy,
            ..DriveOutput::default()
        };
        for (i, side) in self.sides.iter().enumerate() {
            let w = input.wheel_speed[i];
            let tau = if side.instant() {
                side.demanded(input.torque_command[i], w)
            } else {
                self.state.tau[i]
            };
            // Skipped rather than multiplied by 0 so that a -0.0 command stays -0.0.
            out.wheel_torque[i] = if side.p.friction == 0.0 {
                tau
            } else {
                tau - side.p.friction * w
            };
            out.current[i] = tau / side.c;
            out.voltage[i] = side.p.resistance * out.current[i] + side.emf * w;
        }
        out.power = out.voltage[0] * out.current[0] + out.voltage[1] * out.current[1];
        out
    }

    /// The communication step from `t` to `t + h` \[s\] with `input` held: the energy
    /// gains power(t) h (rectangle rule over the step: the power at its start, as the
    /// outputs showed it), and each lagging side moves to
    /// tau_d + (tau - tau_d) exp(-h / time constant), exact for the held command.
    pub fn advance(&mut self, t: f64, input: &DriveInput, h: f64) {
        let power = self.output(t, input).power;
        self.state.energy += power * h;
        for (i, side) in self.sides.iter().enumerate() {
            let target = side.demanded(input.torque_command[i], input.wheel_speed[i]);
            self.state.tau[i] = if side.instant() {
                target
            } else {
                let decay = (-h / side.p.current_time_constant).exp();
                target + (self.state.tau[i] - target) * decay
            };
        }
    }

    /// Whether the torque command reaches the outputs within the same call (the time
    /// constant is 0 on either side). The wheel speed always does, through the voltage
    /// (and the wheel torque when friction > 0).
    pub fn direct_feedthrough(&self) -> bool {
        self.sides.iter().any(Side::instant)
    }

    /// The state (with the parameters it determines everything that follows).
    pub fn state(&self) -> DriveState {
        self.state
    }

    /// Restores a state given by [`Drive::state`].
    pub fn set_state(&mut self, state: DriveState) {
        self.state = state;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_is_checked_by_name() {
        let bad = |f: fn(&mut MotorParams)| {
            let mut right = MotorParams::DEFAULT;
            f(&mut right);
            let params = DriveParams {
                left: MotorParams::DEFAULT,
                right,
            };
            Drive::new(params, 0.0).unwrap_err().to_string()
        };
        assert_eq!(
            bad(|m| m.gear = -1.0),
            "parameter `gear` = -1 must be > 0 (right motor)"
        );
        assert!(bad(|m| m.k_t = 0.0).contains("`k_t`"));
        assert!(bad(|m| m.friction = -0.1).contains("`friction`"));
        assert!(bad(|m| m.i_max = f64::NAN).contains("`i_max` = NaN must be finite"));
        assert!(bad(|m| m.efficiency = 1.01).contains("`efficiency`"));
        assert!(bad(|m| m.efficiency = 0.0).contains("`efficiency`"));
        assert!(bad(|m| m.current_time_constant = -1e-3).contains("`current_time_constant`"));
        assert!(bad(|m| m.k_e = -0.1).contains("`k_e`"));
        assert!(bad(|m| m.resistance = 0.0).contains("`resistance`"));
        assert!(bad(|m| m.v_supply = f64::INFINITY).contains("`v_supply`"));
        let both = DriveParams::symmetric(MotorParams {
            gear: -1.0,
            ..MotorParams::DEFAULT
        });
        assert_eq!(
            Drive::new(both, 0.0).unwrap_err().message(),
            "parameter `gear` = -1 must be > 0"
        );
        assert!(Drive::new(DriveParams::DEFAULT, f64::NAN).is_err());
        assert!(Drive::new(DriveParams::DEFAULT, 0.0).is_ok());
    }

    #[test]
    fn a_back_emf_beyond_the_supply_brakes_at_the_current_limit() {
        let m = MotorParams {
            v_supply: 12.0,
            ..MotorParams::DEFAULT
        };
        let drive = Drive::new(DriveParams::symmetric(m), 0.0).unwrap();
        // Back-EMF 0.1911 * 200 = 38 V > 12 V: even a forward command brakes.
        let braking = DriveInput {
            torque_command: [0.1, 0.1],
            wheel_speed: [70.0, 200.0],
        };
        let out = drive.output(0.0, &braking);
        // At 70 rad/s (13.4 V) the voltage limit binds: current (12 - 13.4) / 0.5 < 0.
        assert!((out.voltage[0] - 12.0).abs() < 1e-12);
        assert!(out.current[0] < 0.0);
        // At 200 rad/s the voltage interval lies beyond -i_max: full braking current.
        assert!((out.current[1] + m.i_max).abs() < 1e-12);
        assert!(out.power < 0.0, "braking regenerates");
    }
}
