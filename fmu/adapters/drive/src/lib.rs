//! TwrDrive: [`twr_hardware::Drive`], the robot's two wheel motors with their drivers and
//! gearbox (thesis Table 2-1 and ch. 7.1: Segway p133 motors driven by torque commands),
//! as an FMI 2.0 and 3.0 Co-Simulation FMU. Left and right are separate motors: the
//! planar loop asks each for half of the controller's torque; a yaw controller may ask
//! for a difference.

use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::{ModelInfo, ParameterRule, Values, Variable};
use twr_fmi2::export_fmi2;
use twr_hardware::drive::{Drive, DriveInput, DriveParams, DriveState, MotorParams};
use twr_interface::controller::CLOSED_LOOP_EXPERIMENT;
use twr_interface::hardware::{HardwareFmu, HardwareModel};
use twr_model::params::Requirement;

const FEED: &[&str] = &["T_command", "T_turn_command", "omega_left", "omega_right"];
const M: MotorParams = MotorParams::DEFAULT;

twr_interface::variables! {
    T_command: f64 => Variable::real_input(0.0, "N.m", "Total wheel torque asked of the drive (a controller's T), > 0 forward; each motor is asked for half"),
    T_turn_command: f64 => Variable::real_input(0.0, "N.m", "Right minus left wheel torque asked (0 for planar motion; a yaw controller's)"),
    omega_left: f64 => Variable::real_input(0.0, "rad/s", "Left wheel rate relative to the body, phi_dot - theta_dot (plant output omega_rel)"),
    omega_right: f64 => Variable::real_input(0.0, "rad/s", "Right wheel rate relative to the body, phi_dot - theta_dot (plant output omega_rel)"),
    T: f64 => Variable::real_output("N.m", "Total wheel torque T_left + T_right (to the plant's T)").feedthrough(FEED),
    T_left: f64 => Variable::real_output("N.m", "Torque of the left motor on its wheel, after the gearbox and friction").feedthrough(FEED),
    T_right: f64 => Variable::real_output("N.m", "Torque of the right motor on its wheel, after the gearbox and friction").feedthrough(FEED),
    i_left: f64 => Variable::real_output("A", "Current of the left motor").feedthrough(FEED),
    i_right: f64 => Variable::real_output("A", "Current of the right motor").feedthrough(FEED),
    V_left: f64 => Variable::real_output("V", "Terminal voltage of the left motor R i + k_e gear omega").feedthrough(FEED),
    V_right: f64 => Variable::real_output("V", "Terminal voltage of the right motor R i + k_e gear omega").feedthrough(FEED),
    P_electric: f64 => Variable::real_output("W", "Electrical power drawn by both motors, sum of V i (< 0 regenerating)").feedthrough(FEED),
    E_electric: f64 => Variable::real_output("J", "Electrical energy drawn since the start (the integral of P_electric, rectangle rule per step)"),
    k_t: f64 => Variable::real_parameter(M.k_t, "N.m/A", "Torque constant at the motor shaft (Table 2-1: 0.1911)").with_min(Requirement::Positive.min()),
    friction: f64 => Variable::real_parameter(M.friction, "N.m.s/rad", "Viscous friction of each motor at its wheel (Table 2-1: 0.0292; 0: none)").with_min(0.0).tunable(),
    i_max: f64 => Variable::real_parameter(M.i_max, "A", "Current limit of each driver (Table 2-1: 5)").with_min(Requirement::Positive.min()).tunable(),
    gear: f64 => Variable::real_parameter(M.gear, "1", "Gear ratio motor to wheel").with_min(Requirement::Positive.min()),
    efficiency: f64 => Variable::real_parameter(M.efficiency, "1", "Gearbox efficiency, both ways (wheel torque = efficiency gear k_t i)").with_min(Requirement::Positive.min()).with_max(1.0),
    current_time_constant: f64 => Variable::real_parameter(M.current_time_constant, "s", "Time constant of the current loop, first order (bandwidth 1/tau; 0: the current follows at once)").with_min(0.0),
    k_e: f64 => Variable::real_parameter(M.k_e, "V.s/rad", "Back-EMF constant at the motor shaft").with_min(0.0),
    resistance: f64 => Variable::real_parameter(M.resistance, "Ohm", "Winding resistance of each motor").with_min(Requirement::Positive.min()),
    V_supply: f64 => Variable::real_parameter(M.v_supply, "V", "Supply voltage of the drivers: |R i + k_e gear omega| <= V_supply").with_min(Requirement::Positive.min()).tunable(),
}

const RULES: &[ParameterRule] = &[
    ParameterRule {
        parameters: &["k_t", "i_max", "gear", "resistance", "V_supply"],
        rule: "finite and > 0",
    },
    ParameterRule {
        parameters: &["efficiency"],
        rule: "in (0, 1]",
    },
    ParameterRule {
        parameters: &["friction", "current_time_constant", "k_e"],
        rule: "finite and >= 0",
    },
];

/// The FMU.
pub struct TwrDrive;

impl TwrDrive {
    fn input(v: &Values) -> DriveInput {
        // Half each, the turn split off: exact halves, so that with every effect off the
        // two wheel torques add up to the command bit for bit.
        let (sum, turn) = (v.T_command(), v.T_turn_command());
        let (left, right) = if turn == 0.0 {
            (sum * 0.5, sum * 0.5)
        } else {
            ((sum - turn) * 0.5, (sum + turn) * 0.5)
        };
        DriveInput {
            torque_command: [left, right],
            wheel_speed: [v.omega_left(), v.omega_right()],
        }
    }
}

impl HardwareFmu for TwrDrive {
    type Part = Drive;
    const TABLE: &'static [Variable] = &TABLE;

    const INFO: ModelInfo = ModelInfo {
        model_identifier: "TwrDrive",
        description: "The two wheel motors of the two-wheeled robot with their drivers and gearbox (current loop, limits, back-EMF, supply, power)",
        documentation: "Each motor (left, right) delivers the wheel torque it is asked for, half of T_command each (T_turn_command splits them), within what its driver and supply allow: the torque is clamped to efficiency gear k_t i_max and to the current the supply can drive against the back-EMF, |R i + k_e gear omega| <= V_supply, follows with the current loop's time constant (first order, exact over a step with the command held; 0: at once, direct feedthrough), and loses friction omega at the wheel. Currents, voltages, the electrical power drawn and its integral are outputs.\n\nWith friction 0, the limits not binding, current_time_constant 0, gear 1 and efficiency 1 the wheel torque T is T_command bit for bit.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };

    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[RULES];

    fn build(v: &Values, t0: f64) -> Result<Drive, String> {
        let motor = MotorParams {
            k_t: v.k_t(),
            friction: v.friction(),
            i_max: v.i_max(),
            gear: v.gear(),
            efficiency: v.efficiency(),
            current_time_constant: v.current_time_constant(),
            k_e: v.k_e(),
            resistance: v.resistance(),
            v_supply: v.V_supply(),
        };
        // The library names its field v_supply; the FMU's parameter is V_supply.
        Drive::new(DriveParams::symmetric(motor), t0)
            .map_err(|e| e.to_string().replace("`v_supply`", "`V_supply`"))
    }

    fn write_outputs(drive: &Drive, t: f64, values: &mut Values) {
        let o = drive.output(t, &Self::input(values));
        let outputs = [
            (vr::T, o.total_torque()),
            (vr::T_left, o.wheel_torque[0]),
            (vr::T_right, o.wheel_torque[1]),
            (vr::i_left, o.current[0]),
            (vr::i_right, o.current[1]),
            (vr::V_left, o.voltage[0]),
            (vr::V_right, o.voltage[1]),
            (vr::P_electric, o.power),
            (vr::E_electric, o.energy),
        ];
        for (key, value) in outputs {
            values.set(key, value);
        }
    }

    fn advance(drive: &mut Drive, t: f64, values: &Values, h: f64) {
        drive.advance(t, &Self::input(values), h);
    }

    fn save(drive: &Drive, out: &mut ByteWriter) {
        let s = drive.state();
        for v in [s.tau[0], s.tau[1], s.energy] {
            out.f64(v);
        }
    }

    fn restore(drive: &mut Drive, input: &mut ByteReader) -> Result<(), String> {
        let mut next = || input.f64().map_err(|_| "truncated drive state".to_owned());
        let state = DriveState {
            tau: [next()?, next()?],
            energy: next()?,
        };
        drive.set_state(state);
        Ok(())
    }
}

export_fmi2!(HardwareModel<TwrDrive>);
twr_fmi3::export_fmi3!(HardwareModel<TwrDrive>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's min/max are the bounds initialize enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        let checked =
            twr_fmi_core::conformance::declared_bounds_agree::<HardwareModel<TwrDrive>>().unwrap();
        assert!(checked > 0);
    }
}
