//! Plant FMU + controller FMU in a plain co-simulation loop (outputs read at t, controller
//! inputs set, T read and given to the plant, both stepped) against the same closed loop
//! in process (twr-model integrated with the same integrator, twr-control sampled at the
//! same instants): the two must agree, and the controllers must balance the robot.

use std::sync::Arc;
use twr_control::{
    Baseline, BaselineParams, Controller, GainScheduled, GainScheduledParams, Lfbc, LfbcParams,
    Measurement, Pd, PdParams,
};
use twr_fmi2::types::Fmi2Status;
use twr_import::ModelDescription;
use twr_import::{Fmi2Instance, Fmi2Library, built_library};
use twr_model::NanMax;
use twr_model::dopri5::{Dopri5, Tolerance};
use twr_model::terrain::Flat;
use twr_model::{Params, Robot, STATE_DIM, State};

const H: f64 = 1e-3;
const STEPS: usize = 3000;

struct Fmu {
    inst: Fmi2Instance,
    md: ModelDescription,
}

impl Fmu {
    fn load(lib_name: &str, id: &str) -> Fmu {
        let path = built_library(lib_name)
            .unwrap_or_else(|| panic!("build the FMUs first: cargo build -p {lib_name}"));
        let lib = Arc::new(Fmi2Library::load(&path).unwrap());
        let artifacts = lib.artifacts(id).unwrap();
        let md = ModelDescription::parse(&artifacts.model_description).unwrap();
        let inst = Fmi2Instance::instantiate(&lib, id, &md.guid, "file:///tmp", false).unwrap();
        Fmu { inst, md }
    }
    fn vr(&self, name: &str) -> u32 {
        self.md
            .find(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    }
    fn get(&self, name: &str) -> f64 {
        let mut v = [0.0];
        self.inst.get_real(&[self.vr(name)], &mut v).unwrap();
        v[0]
    }
    fn set(&self, name: &str, value: f64) {
        self.inst.set_real(&[self.vr(name)], &[value]).unwrap();
    }
    fn init(&self) {
        self.inst.setup_experiment(None, 0.0, None).unwrap();
    }
    fn start(&self) {
        self.inst.enter_initialization_mode().unwrap();
        self.inst.exit_initialization_mode().unwrap();
    }
}

/// Runs plant + controller FMUs; returns [θ, ẋ, T] per step.
fn cosimulate(controller: &Fmu, theta0: f64) -> Vec<[f64; 3]> {
    let plant = Fmu::load("twr_plant", "TwrPlant");
    plant.init();
    plant.set("theta0", theta0);
    plant.start();
    controller.start();
    let wires = ["x_dot", "theta", "theta_dot", "alpha", "phi"];
    let mut rows = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * H;
        for name in wires {
            if controller.md.find(name).is_some() {
                controller.set(name, plant.get(name));
            }
        }
        let torque = controller.get("T");
        plant.set("T", torque);
        rows.push([plant.get("theta"), plant.get("x_dot"), torque]);
        assert_eq!(
            plant.inst.do_step(t, H, true).unwrap(),
            Fmi2Status::Ok,
            "the robot fell"
        );
        assert_eq!(controller.inst.do_step(t, H, true).unwrap(), Fmi2Status::Ok);
    }
    rows
}

/// The same loop in process: the library's controller sampled and advanced each step.
fn in_process(theta0: f64, mut controller: impl Controller) -> Vec<[f64; 3]> {
    let p = Params::table_2_1();
    let robot = Robot::new(p, Flat).unwrap();
    let mut solver = Dopri5::new(Tolerance {
        rtol: 1e-8,
        atol: 1e-11,
    })
    .unwrap();
    let mut y = State {
        theta: theta0,
        ..State::default()
    }
    .to_array();
    let mut rows = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * H;
        let m = Measurement {
            x_dot: y[1],
            theta: y[2],
            theta_dot: y[3],
            alpha: 0.0,
            phi: y[4],
            v_ref: 0.0,
        };
        let torque = controller.torque(&m);
        rows.push([y[2], y[1], torque]);
        let mut f = |_t: f64, y: &[f64; STATE_DIM]| robot.derivative(y, torque);
        y = solver.integrate(&mut f, t, &y, t + H).unwrap();
        controller.advance(&m, H);
    }
    rows
}

fn compare(name: &str, fmu: &[[f64; 3]], local: &[[f64; 3]]) {
    let worst = fmu
        .iter()
        .zip(local)
        .flat_map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs() / (1.0 + y.abs()))
        })
        .nan_max();
    let last = fmu.last().unwrap();
    let peak = fmu.iter().map(|r| r[2].abs()).nan_max();
    println!(
        "{name}: FMU loop vs in-process worst difference {worst:.2e}; final theta {:.2e} rad, x_dot {:.2e} m/s; peak |T| {peak:.3} N m",
        last[0], last[1]
    );
    assert!(
        worst <= 1e-9,
        "{name}: FMU loop and in-process differ by {worst:e}"
    );
    assert!(
        last[0].abs() < 1f64.to_radians(),
        "{name} did not balance: theta {}",
        last[0]
    );
}

#[test]
fn baseline_fmu_balances_the_plant_fmu_like_in_process() {
    let controller = Fmu::load("twr_baseline", "TwrBaseline");
    controller.init();
    let fmu = cosimulate(&controller, 5f64.to_radians());
    let local = in_process(
        5f64.to_radians(),
        Baseline::new(&BaselineParams::DEFAULT).unwrap(),
    );
    compare("baseline from 5 deg", &fmu, &local);
}

#[test]
fn lfbc_fmu_balances_the_plant_fmu_like_in_process() {
    let controller = Fmu::load("twr_lfbc", "TwrLfbc");
    controller.init();
    let fmu = cosimulate(&controller, 57f64.to_radians());
    let local = in_process(57f64.to_radians(), Lfbc::new(&LfbcParams::DEFAULT).unwrap());
    compare("LFBC from 57 deg", &fmu, &local);
}

#[test]
fn gain_scheduled_fmu_balances_the_plant_fmu_like_in_process() {
    let controller = Fmu::load("twr_gain_scheduled", "TwrGainScheduled");
    controller.init();
    let fmu = cosimulate(&controller, 5f64.to_radians());
    let local = in_process(
        5f64.to_radians(),
        GainScheduled::new(&GainScheduledParams::DEFAULT).unwrap(),
    );
    compare("gain-scheduled from 5 deg", &fmu, &local);
}

#[test]
fn pd_fmu_holds_the_pitch_like_in_process() {
    let controller = Fmu::load("twr_pd", "TwrPd");
    controller.init();
    let fmu = cosimulate(&controller, 5f64.to_radians());
    let local = in_process(5f64.to_radians(), Pd::new(&PdParams::DEFAULT).unwrap());
    compare("PD from 5 deg", &fmu, &local);
}

#[test]
fn infeasible_designs_fail_initialization_with_the_reason() {
    type Case<'a> = (&'a str, &'a str, &'a [(&'a str, f64)], &'a str);
    let cases: [Case; 4] = [
        (
            "twr_baseline",
            "TwrBaseline",
            &[("design_slope", 0.2)],
            "6.227 deg",
        ),
        ("twr_pd", "TwrPd", &[("design_slope", -0.2)], "6.227 deg"),
        ("twr_lfbc", "TwrLfbc", &[("guard", 0.75)], "`guard` = 0.75"),
        (
            "twr_gain_scheduled",
            "TwrGainScheduled",
            &[("alpha_min", 0.2), ("alpha_max", 0.4)],
            "no feasible design",
        ),
    ];
    for (lib, id, settings, expected) in cases {
        let fmu = Fmu::load(lib, id);
        fmu.init();
        for (name, value) in settings {
            fmu.set(name, *value);
        }
        fmu.inst.enter_initialization_mode().unwrap();
        let err = fmu.inst.exit_initialization_mode().unwrap_err().to_string();
        println!("{id}: {err}");
        assert!(err.contains(expected), "{id}: {err}");
    }
}

/// With alpha_source = wheel_angle the gain schedule finds α from φ and the terrain alone;
/// over the bump it matches the plant's own contact angle.
#[test]
fn gain_schedule_tracks_alpha_from_the_wheel_angle_over_the_bump() {
    let plant = Fmu::load("twr_plant", "TwrPlant");
    let controller = Fmu::load("twr_gain_scheduled", "TwrGainScheduled");
    plant.init();
    controller.init();
    // The chapter-4 body stands on the whole bump (max slope 21.8 deg).
    for (name, value) in [("M", 45.0), ("I_p", 1.3), ("l", 0.19)] {
        plant.set(name, value);
    }
    plant
        .inst
        .set_integer(&[plant.vr("terrain")], &[3])
        .unwrap();
    controller
        .inst
        .set_integer(&[controller.vr("preset")], &[3])
        .unwrap();
    controller
        .inst
        .set_integer(&[controller.vr("alpha_source")], &[2])
        .unwrap();
    controller
        .inst
        .set_integer(&[controller.vr("terrain")], &[3])
        .unwrap();
    controller.set("v_ref", 0.4);
    plant.start();
    controller.start();
    let mut worst = 0f64;
    let mut x = 0.0;
    for k in 0..12_000 {
        let t = k as f64 * H;
        for name in ["x_dot", "theta", "theta_dot", "phi"] {
            controller.set(name, plant.get(name));
        }
        plant.set("T", controller.get("T"));
        worst = worst.max((controller.get("alpha_used") - plant.get("alpha")).abs());
        assert_eq!(
            plant.inst.do_step(t, H, true).unwrap(),
            Fmi2Status::Ok,
            "fell at x = {x}"
        );
        controller.inst.do_step(t, H, true).unwrap();
        x = plant.get("x");
    }
    println!(
        "gain schedule over the bump at 0.4 m/s: reached x = {x:.3} m, |alpha from phi - plant alpha| <= {worst:.2e} rad"
    );
    assert!(x > 3.5, "the robot did not cross the bump (x = {x})");
    assert!(worst < 1e-6, "odometry alpha off by {worst}");
}

/// The LFBC built on the local tangent plane carries the chapter-4 robot over the bump.
#[test]
fn lfbc_crosses_the_bump_on_the_local_alpha() {
    let plant = Fmu::load("twr_plant", "TwrPlant");
    let controller = Fmu::load("twr_lfbc", "TwrLfbc");
    plant.init();
    controller.init();
    for (name, value) in [("M", 45.0), ("I_p", 1.3), ("l", 0.19)] {
        plant.set(name, value);
    }
    plant
        .inst
        .set_integer(&[plant.vr("terrain")], &[3])
        .unwrap();
    controller
        .inst
        .set_integer(&[controller.vr("preset")], &[3])
        .unwrap();
    controller.set("v_ref", 0.5);
    plant.start();
    controller.start();
    let (mut ise, mut peak, mut guarded) = (0.0, 0f64, 0);
    let mut x = 0.0;
    for k in 0..10_000 {
        let t = k as f64 * H;
        for name in ["x_dot", "theta", "theta_dot", "alpha"] {
            controller.set(name, plant.get(name));
        }
        let torque = controller.get("T");
        plant.set("T", torque);
        peak = peak.max(torque.abs());
        let mut g = [false];
        controller
            .inst
            .get_boolean(&[controller.vr("guarded")], &mut g)
            .unwrap();
        guarded += usize::from(g[0]);
        let alpha = plant.get("alpha");
        let theta_e = twr_model::equilibrium(&Params::chapter_4(), alpha)
            .unwrap()
            .theta_e;
        ise += (plant.get("theta") - theta_e).powi(2) * H;
        assert_eq!(
            plant.inst.do_step(t, H, true).unwrap(),
            Fmi2Status::Ok,
            "fell at x = {x}"
        );
        controller.inst.do_step(t, H, true).unwrap();
        x = plant.get("x");
    }
    println!(
        "LFBC over the bump at 0.5 m/s (chapter-4): x = {x:.3} m after 10 s, ISE {ise:.4e} rad2 s, peak |T| {peak:.2} N m, guarded samples {guarded}"
    );
    assert!(x > 3.5, "did not cross the bump: x = {x}");
}
