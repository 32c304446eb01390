//! Distinct instances may run in parallel (FMI 2.0 §2.1.4): 16 instances (8 plant +
//! controller closed loops with different parameters) on 8 threads give bit-identical
//! results to the same loops run one after the other, and two threads hammering
//! set/get/doStep on two instances of one library match their serial runs.

mod abi_support;

use abi_support::*;
use twr_fmi2::types::Fmi2Status;

const H: f64 = 1e-3;
const STEPS: usize = 400;

/// One closed loop: the plant started at `theta0`, the controller `controller`; returns
/// every output of both, every step, as bits.
fn closed_loop(plant: &Fmu, controller: &Fmu, theta0: f64) -> Vec<u64> {
    let p = plant.instance("plant");
    let c = controller.instance("controller");
    assert_eq!(p.set_real(plant.vr("theta0"), theta0), Fmi2Status::Ok);
    p.start();
    c.start();
    let wires: Vec<(u32, u32)> = controller
        .vars()
        .iter()
        .filter(|v| v.causality == twr_import::model_description::Causality::Input)
        .filter_map(|v| {
            plant
                .md
                .find(&v.name)
                .map(|pv| (pv.value_reference, v.value_reference))
        })
        .collect();
    let outputs = |fmu: &Fmu, raw: &Raw, out: &mut Vec<u64>| {
        for v in fmu.md.output_variables() {
            if v.kind.base_type() == twr_import::model_description::BaseType::Real {
                let (s, x) = raw.get_real(v.value_reference);
                assert_eq!(s, Fmi2Status::Ok);
                out.push(x.to_bits());
            }
        }
    };
    let mut out = Vec::with_capacity(STEPS * 24);
    for k in 0..STEPS {
        let t = k as f64 * H;
        for &(from, to) in &wires {
            assert_eq!(c.set_real(to, p.get_real(from).1), Fmi2Status::Ok);
        }
        let torque = c.get_real(controller.vr("T")).1;
        assert_eq!(p.set_real(plant.vr("T"), torque), Fmi2Status::Ok);
        outputs(plant, &p, &mut out);
        outputs(controller, &c, &mut out);
        // A controller may let the robot fall (the run ends there, alike in both).
        let s = p.do_step(t, H);
        if s == Fmi2Status::Discard {
            break;
        }
        assert_eq!(s, Fmi2Status::Ok, "{}", controller.id());
        assert_eq!(c.do_step(t, H), Fmi2Status::Ok);
    }
    out
}

#[test]
fn sixteen_instances_on_eight_threads_match_the_serial_runs() {
    let fmus = fmus();
    let plant = fmus.iter().find(|f| f.is_plant()).unwrap();
    let controllers: Vec<&Fmu> = fmus.iter().filter(|f| !f.is_plant()).collect();
    assert!(!controllers.is_empty());
    let runs: Vec<(&Fmu, f64)> = (0..8)
        .map(|i| {
            (
                controllers[i % controllers.len()],
                0.01 * (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 },
            )
        })
        .collect();
    let serial: Vec<Vec<u64>> = runs
        .iter()
        .map(|&(c, th)| closed_loop(plant, c, th))
        .collect();
    let parallel: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = runs
            .iter()
            .map(|&(c, th)| s.spawn(move || closed_loop(plant, c, th)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, (a, b)) in serial.iter().zip(&parallel).enumerate() {
        assert_eq!(a.len(), b.len());
        assert!(
            a == b,
            "run {k} ({}) differs between serial and parallel",
            runs[k].0.id()
        );
    }
    // The runs differ from each other (the parameters matter).
    assert_ne!(serial[0], serial[4]);
}

/// set T / get outputs / doStep in a tight loop; returns the outputs as bits.
fn hammer(fmu: &Fmu, seed: u64) -> Vec<u64> {
    let raw = fmu.instance("hammer");
    raw.start();
    let input = fmu.real_input();
    let output = fmu.real_output();
    let mut x = seed;
    let mut out = Vec::with_capacity(3000);
    for _ in 0..3000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let u = (x % 1000) as f64 * 1e-4 - 0.05;
        assert_eq!(raw.set_real(input, u), Fmi2Status::Ok);
        let (s, y) = raw.get_real(output);
        assert_eq!(s, Fmi2Status::Ok);
        out.push(y.to_bits());
        assert_eq!(raw.step(1e-4), Fmi2Status::Ok);
    }
    out
}

#[test]
fn two_threads_hammering_two_instances_of_one_library_are_independent() {
    for fmu in fmus() {
        let serial = [hammer(&fmu, 1), hammer(&fmu, 2)];
        let fmu = &fmu;
        let parallel = std::thread::scope(|s| {
            let a = s.spawn(move || hammer(fmu, 1));
            let b = s.spawn(move || hammer(fmu, 2));
            [a.join().unwrap(), b.join().unwrap()]
        });
        assert!(
            serial == parallel,
            "{}: concurrent instances interfere",
            fmu.id()
        );
        if fmu.is_plant() {
            assert_ne!(serial[0], serial[1], "the seeds drive different runs");
        }
    }
}
