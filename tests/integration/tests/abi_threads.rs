//! Distinct instances may run in parallel (FMI 2.0 §2.1.4): 16 instances (8 plant +
//! controller closed loops with different parameters) on 8 threads give bit-identical
//! results to the same loops run one after the other, and two threads hammering
//! set/get/doStep on two instances of one library match their serial runs.

mod abi_support;

use abi_support::*;
use std::sync::atomic::{AtomicBool, Ordering};
use twr_fmi2::types::{FMI2_TRUE, Fmi2Component, Fmi2Status};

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
    let controllers: Vec<&Fmu> = fmus
        .iter()
        .filter(|f| f.entry.kind.is_controller())
        .collect();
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

/// FMI forbids concurrent calls on one instance, but a buggy master makes them: one thread
/// steps the instance while a second reads it. Every call either succeeds or is refused
/// with fmi2Error naming the cause (the process survives: before the busy flag the heap
/// was corrupted), and the instance ends exactly where a serial run with the same number
/// of successful steps ends (nothing was half-done).
#[test]
fn concurrent_calls_on_one_instance_are_refused_not_raced() {
    const H: f64 = 1e-4;
    for fmu in fmus() {
        let shared = fmu.instance("shared");
        shared.start();
        let (input, output) = (fmu.real_input(), fmu.real_output());
        // Set before the race too: a refused set then leaves the same input in place.
        assert_eq!(shared.set_real(input, 0.01), Fmi2Status::Ok);
        let (f, c) = (shared.f(), shared.c as usize);
        let done = AtomicBool::new(false);
        let (steps, refused_reads) = std::thread::scope(|s| {
            let stepper = s.spawn(|| {
                let c = c as Fmi2Component;
                let (mut steps, mut t) = (0usize, 0.0);
                let begin = std::time::Instant::now();
                // Until the reader has met it often enough: 0.2 s of steps (the robot has
                // not fallen yet), then reads, which hold the instance as well.
                while !done.load(Ordering::Relaxed) && begin.elapsed().as_secs() < 20 {
                    let (u, mut y) = (0.01, 0.0);
                    // SAFETY: a live instance; valid pointers for one value.
                    let status = if steps < 2000 {
                        let set = st(unsafe { (f.set_real)(c, &input, 1, &u) });
                        assert!(matches!(set, Fmi2Status::Ok | Fmi2Status::Error));
                        st(unsafe { (f.do_step)(c, t, H, FMI2_TRUE) })
                    } else {
                        st(unsafe { (f.get_real)(c, &output, 1, &mut y) })
                    };
                    assert!(matches!(status, Fmi2Status::Ok | Fmi2Status::Error));
                    if status == Fmi2Status::Ok && steps < 2000 {
                        steps += 1;
                        t = steps as f64 * H;
                    }
                }
                steps
            });
            let reader = s.spawn(|| {
                let c = c as Fmi2Component;
                let mut refused = 0usize;
                let begin = std::time::Instant::now();
                while refused < 100 && begin.elapsed().as_secs() < 20 {
                    let mut y = 0.0;
                    // SAFETY: as above.
                    match st(unsafe { (f.get_real)(c, &output, 1, &mut y) }) {
                        Fmi2Status::Ok => assert!(y.is_finite()),
                        Fmi2Status::Error => refused += 1,
                        other => panic!("{other:?}"),
                    }
                }
                done.store(true, Ordering::Relaxed);
                refused
            });
            (stepper.join().unwrap(), reader.join().unwrap())
        });
        assert!(
            refused_reads >= 100,
            "{}: the reader never met the stepper",
            fmu.id()
        );
        let log = shared.take_log();
        assert!(!log.is_empty());
        for m in &log {
            assert!(
                m.text
                    .contains("another call on this instance is in progress"),
                "{}: {}",
                fmu.id(),
                m.text
            );
        }
        // The same steps, alone.
        let alone = fmu.instance("alone");
        alone.start();
        for k in 0..steps {
            assert_eq!(alone.set_real(input, 0.01), Fmi2Status::Ok);
            assert_eq!(alone.do_step(k as f64 * H, H), Fmi2Status::Ok);
        }
        for v in fmu.md.output_variables() {
            if v.kind.base_type() == twr_import::model_description::BaseType::Real {
                let vr = v.value_reference;
                let (a, b) = (shared.get_real(vr), alone.get_real(vr));
                assert_eq!(a.0, Fmi2Status::Ok, "{}", shared.log_text());
                assert_eq!(
                    a.1.to_bits(),
                    b.1.to_bits(),
                    "{}: {} after {steps} steps",
                    fmu.id(),
                    v.name
                );
            }
        }
    }
}
