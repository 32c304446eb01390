//! TwrPlant through its C ABI, loaded with libloading as an importer would: the full
//! calling sequence, physics through the outputs, FMU states, independence of instances
//! and the errors for impossible parameters.

use std::sync::Arc;
use twr_fmi2::types::{Fmi2Status, Fmi2StatusKind};
use twr_import::{Fmi2Instance, Fmi2Library, built_library};
use twr_model::NanMax;
use twr_plant::{Plant, vr};

const H: f64 = 1e-3;

fn library() -> Arc<Fmi2Library> {
    let path = built_library("twr_plant").expect("libtwr_plant.so is built with the tests");
    Arc::new(Fmi2Library::load(&path).unwrap())
}

fn guid() -> String {
    twr_fmi2::guid::<Plant>()
}

fn instance(lib: &Arc<Fmi2Library>, name: &str) -> Fmi2Instance {
    Fmi2Instance::instantiate(lib, name, &guid(), "file:///tmp/resources", false).unwrap()
}

/// Rolling onto the bump at 1 m/s, leaning 0.05 rad, no torque, no friction, no stop.
fn bump_run(inst: &Fmi2Instance, stop_time: f64) {
    inst.setup_experiment(None, 0.0, Some(stop_time)).unwrap();
    inst.set_integer(&[vr::terrain.vr()], &[3]).unwrap();
    inst.set_real(
        &[vr::x0.vr(), vr::x_dot0.vr(), vr::theta0.vr(), vr::b.vr()],
        &[0.5, 1.0, 0.05, 0.0],
    )
    .unwrap();
    inst.set_boolean(&[vr::stop_on_fall.vr()], &[false])
        .unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
}

const OUTPUTS: [u32; 13] = [
    vr::x.vr(),
    vr::x_dot.vr(),
    vr::theta.vr(),
    vr::theta_dot.vr(),
    vr::phi.vr(),
    vr::phi_dot.vr(),
    vr::alpha.vr(),
    vr::alpha_dot.vr(),
    vr::z.vr(),
    vr::E.vr(),
    vr::P_motor.vr(),
    vr::N.vr(),
    vr::F_t.vr(),
];

fn outputs(inst: &Fmi2Instance) -> [f64; 13] {
    let mut out = [0.0; 13];
    inst.get_real(&OUTPUTS, &mut out).unwrap();
    out
}

/// Steps n times from step k0 with torque `torque(t)`, returning the outputs after each.
fn steps(inst: &Fmi2Instance, k0: usize, n: usize, torque: impl Fn(f64) -> f64) -> Vec<[f64; 13]> {
    (k0..k0 + n)
        .map(|k| {
            let t = k as f64 * H;
            inst.set_real(&[vr::T.vr()], &[torque(t)]).unwrap();
            assert_eq!(inst.do_step(t, H, true).unwrap(), Fmi2Status::Ok);
            outputs(inst)
        })
        .collect()
}

fn torque(t: f64) -> f64 {
    3.0 * (4.0 * t).sin()
}

#[test]
fn energy_is_conserved_through_the_outputs() {
    let lib = library();
    let inst = instance(&lib, "energy");
    bump_run(&inst, 5.0);
    let e0 = outputs(&inst)[9];
    let rows = steps(&inst, 0, 5000, |_| 0.0);
    let drift = rows.iter().map(|r| (r[9] - e0).abs()).nan_max() / e0.abs();
    println!("FMU energy drift over 5 s on the bump (T = b = 0, rtol 1e-8): {drift:.3e}");
    assert!(drift <= 1e-7, "relative drift {drift:e}");
    // The robot crossed onto the bump: the terrain was really uneven.
    assert!(rows.iter().any(|r| r[6].abs() > 0.1));
    inst.terminate().unwrap();
}

#[test]
fn fmu_state_save_step_restore_step_is_identical() {
    let lib = library();
    let inst = instance(&lib, "state");
    bump_run(&inst, 5.0);
    steps(&inst, 0, 300, torque);
    let saved = inst.get_fmu_state().unwrap();
    let first = steps(&inst, 300, 400, torque);
    inst.set_fmu_state(&saved).unwrap();
    let second = steps(&inst, 300, 400, torque);
    assert_eq!(first, second);

    // Serialized, restored into a fresh instance: the same continuation.
    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    let other = instance(&lib, "restored");
    let restored = other.deserialize_fmu_state(&bytes).unwrap();
    other.set_fmu_state(&restored).unwrap();
    assert_eq!(steps(&other, 300, 400, torque), first);

    // Truncated, corrupted and foreign bytes are refused, and nothing changes.
    assert!(
        other
            .deserialize_fmu_state(&bytes[..bytes.len() - 1])
            .is_err()
    );
    let mut corrupt = bytes.clone();
    corrupt[bytes.len() / 2] ^= 0x40;
    assert!(other.deserialize_fmu_state(&corrupt).is_err());
    assert!(
        other
            .deserialize_fmu_state(b"not an FMU state at all")
            .is_err()
    );
    assert_eq!(
        steps(&other, 700, 10, torque),
        steps(&inst, 700, 10, torque)
    );
}

#[test]
fn instances_are_independent() {
    let lib = library();
    let alone = instance(&lib, "alone");
    bump_run(&alone, 5.0);
    let expected = steps(&alone, 0, 500, torque);

    let a = instance(&lib, "a");
    let b = instance(&lib, "b");
    bump_run(&a, 5.0);
    b.setup_experiment(None, 0.0, None).unwrap();
    b.set_real(&[vr::theta0.vr(), vr::M.vr()], &[-0.3, 60.0])
        .unwrap();
    b.enter_initialization_mode().unwrap();
    b.exit_initialization_mode().unwrap();
    let mut got = Vec::new();
    for k in 0..500 {
        got.extend(steps(&a, k, 1, torque));
        steps(&b, k, 1, |t| -torque(t));
    }
    assert_eq!(got, expected);
}

#[test]
fn reset_restores_start_values() {
    let lib = library();
    let inst = instance(&lib, "reset");
    bump_run(&inst, 5.0);
    let first = steps(&inst, 0, 200, torque);
    inst.reset().unwrap();
    let mut x0 = [0.0];
    // After reset the start values are back: x0 is 0 again, not 0.5.
    inst.enter_initialization_mode().unwrap();
    inst.get_real(&[vr::x0.vr()], &mut x0).unwrap();
    assert_eq!(x0, [0.0]);
    inst.reset().unwrap();
    bump_run(&inst, 5.0);
    assert_eq!(steps(&inst, 0, 200, torque), first);
}

#[test]
fn a_fall_ends_the_step_at_the_ground_contact() {
    let lib = library();
    let inst = instance(&lib, "fall");
    inst.setup_experiment(None, 0.0, Some(10.0)).unwrap();
    inst.set_real(&[vr::theta0.vr()], &[0.1]).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let h = 0.1;
    let mut k = 0;
    let status = loop {
        let status = inst.do_step(k as f64 * h, h, true).unwrap();
        if status != Fmi2Status::Ok {
            break status;
        }
        k += 1;
    };
    assert_eq!(status, Fmi2Status::Discard);
    assert!(inst.get_boolean_status(Fmi2StatusKind::Terminated).unwrap());
    let t_fall = inst
        .get_real_status(Fmi2StatusKind::LastSuccessfulTime)
        .unwrap();
    assert!(
        t_fall > k as f64 * h && t_fall < (k + 1) as f64 * h,
        "{t_fall}"
    );
    let mut theta_alpha = [0.0; 2];
    inst.get_real(&[vr::theta.vr(), vr::alpha.vr()], &mut theta_alpha)
        .unwrap();
    assert!((theta_alpha[0] + theta_alpha[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    let mut fallen = [false];
    inst.get_boolean(&[vr::fallen.vr()], &mut fallen).unwrap();
    assert_eq!(fallen, [true]);
    // No step after the end; terminate and free still work.
    assert!(inst.do_step(t_fall, h, true).is_err());
    inst.terminate().unwrap();
}

/// The start bound is on θ0 + α: on a 10° ramp a body leaning back by 91.7° is still
/// 8.3° above the ground and is simulated.
#[test]
fn the_start_pitch_is_bounded_relative_to_the_local_ground() {
    let lib = library();
    let inst = instance(&lib, "ramp");
    inst.set_integer(&[vr::terrain.vr()], &[2]).unwrap();
    inst.set_real(
        &[vr::slope.vr(), vr::theta0.vr()],
        &[10f64.to_radians(), -1.6],
    )
    .unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let mut theta = [0.0];
    inst.get_real(&[vr::theta.vr()], &mut theta).unwrap();
    assert_eq!(theta, [-1.6]);
    inst.terminate().unwrap();
}

#[test]
fn impossible_parameters_fail_initialization_with_the_reason() {
    let lib = library();
    type Setter = Box<dyn Fn(&Fmi2Instance)>;
    // Below a declared min: refused at once by fmi2SetReal, the value is not taken.
    let inst = instance(&lib, "mass");
    let err = inst
        .set_real(&[vr::M.vr()], &[-1.0])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("`M`") && err.contains("below its minimum"),
        "{err}"
    );
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    // Rules of several parameters: refused by fmi2ExitInitializationMode.
    let cases: [(&str, Setter, &str); 4] = [
        (
            "pitch",
            Box::new(|i| i.set_real(&[vr::theta0.vr()], &[1.6]).unwrap()),
            "theta0",
        ),
        (
            // 1.5 rad = 85.9° leans 95.9° from the normal of a 10° ramp: below the ground.
            "pitch on a ramp",
            Box::new(|i| {
                i.set_integer(&[vr::terrain.vr()], &[2]).unwrap();
                i.set_real(
                    &[vr::slope.vr(), vr::theta0.vr()],
                    &[10f64.to_radians(), 1.5],
                )
                .unwrap();
            }),
            "theta0 + alpha(x0)",
        ),
        (
            "hollow",
            Box::new(|i| {
                i.set_integer(&[vr::terrain.vr()], &[3]).unwrap();
                i.set_real(&[vr::bump_half_width.vr()], &[0.3]).unwrap();
            }),
            "curvature radius",
        ),
        (
            "table",
            Box::new(|i| {
                i.set_integer(&[vr::terrain.vr()], &[5]).unwrap();
                i.set_string(&[vr::table_points.vr()], &["0 0; 1"]).unwrap();
            }),
            "table_points",
        ),
    ];
    for (name, set, expected) in cases {
        let inst = instance(&lib, name);
        set(&inst);
        inst.enter_initialization_mode().unwrap();
        let err = inst.exit_initialization_mode().unwrap_err().to_string();
        assert!(err.contains(expected), "{name}: {err}");
        // Nothing is lost: fix the value and initialize.
        inst.reset().unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
    }
}

#[test]
fn bad_calls_are_refused_with_a_message() {
    let lib = library();
    assert!(Fmi2Instance::instantiate(&lib, "guid", "{wrong}", "", false).is_err());
    let inst = instance(&lib, "bad");
    let err = inst
        .set_real(&[vr::theta0.vr()], &[f64::NAN])
        .unwrap_err()
        .to_string();
    assert!(err.contains("theta0") && err.contains("finite"), "{err}");
    assert!(
        inst.do_step(0.0, H, true).is_err(),
        "doStep before initialization"
    );
    assert!(
        inst.set_real(&[vr::x.vr()], &[1.0]).is_err(),
        "outputs cannot be set"
    );
    assert!(
        inst.set_real(&[999], &[1.0]).is_err(),
        "unknown value reference"
    );
    assert!(
        inst.set_integer(&[vr::terrain.vr()], &[6]).is_err(),
        "not an enumeration item"
    );
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    assert!(
        inst.set_real(&[vr::M.vr()], &[50.0]).is_err(),
        "fixed parameter after init"
    );
    assert!(
        inst.do_step(0.5, H, true).is_err(),
        "time does not continue"
    );
    assert!(inst.do_step(0.0, -H, true).is_err(), "negative step");
    assert_eq!(inst.do_step(0.0, H, true).unwrap(), Fmi2Status::Ok);
}

/// canHandleVariableCommunicationStepSize: any sequence of step sizes reaches the same
/// state as uniform steps, to the integrator's tolerance.
#[test]
fn variable_communication_steps_reach_the_same_state() {
    let lib = library();
    let uniform = instance(&lib, "uniform");
    bump_run(&uniform, 5.0);
    steps(&uniform, 0, 1000, |_| 0.0);
    let expected = outputs(&uniform);

    let varying = instance(&lib, "varying");
    bump_run(&varying, 5.0);
    let (mut t, mut k) = (0.0, 0u32);
    while t < 1.0 - 1e-12 {
        // A deterministic, irregular sequence of steps between 0.1 ms and 37 ms.
        k += 1;
        let h = (1e-4 + 0.037 * ((k as f64 * 0.618_034).fract())).min(1.0 - t);
        assert_eq!(varying.do_step(t, h, true).unwrap(), Fmi2Status::Ok);
        t += h;
    }
    let got = outputs(&varying);
    for (i, (a, b)) in got.iter().zip(&expected).enumerate() {
        assert!(
            (a - b).abs() <= 1e-6 * (1.0 + b.abs()),
            "output {i}: {a} vs {b}"
        );
    }
}

/// After an input changes only the outputs with direct feedthrough are recomputed: the
/// values read are the same, bit for bit, as when everything is computed afresh.
#[test]
fn outputs_after_an_input_change_equal_a_full_recomputation() {
    let lib = library();
    // Each step: the outputs and the two contact flags after T is set, as bits.
    let run = |read_before_set: bool| -> Vec<Vec<u64>> {
        let inst = instance(&lib, "feedthrough");
        bump_run(&inst, 1.0);
        (0..50)
            .map(|k| {
                let t = k as f64 * H;
                if read_before_set {
                    // Brings every output up to date with the previous T.
                    outputs(&inst);
                }
                inst.set_real(&[vr::T.vr()], &[torque(t)]).unwrap();
                let mut flags = [false; 2];
                inst.get_boolean(&[vr::lifted.vr(), vr::slipping.vr()], &mut flags)
                    .unwrap();
                let out = outputs(&inst);
                // P_motor = T (φ̇ − θ̇) with the new T (indices as in OUTPUTS).
                let power = torque(t) * (out[5] - out[3]);
                assert!((out[10] - power).abs() <= 1e-12 * (1.0 + power.abs()));
                let mut row: Vec<u64> = out.map(f64::to_bits).to_vec();
                row.extend(flags.map(u64::from));
                assert_eq!(inst.do_step(t, H, true).unwrap(), Fmi2Status::Ok);
                row
            })
            .collect()
    };
    assert_eq!(run(false), run(true));
}
