//! Each FMU's FMI 3.0 archive against its FMI 2.0 twin under our own master and
//! simulator (fmpy's view of the same is tests/test_fmpy_fmi3.py): the same binary
//! behind two standards must give the same numbers, bit for bit. Run alone, every FMU
//! (the plant until it falls, the controllers with a varying measurement); in closed
//! loops, every plant/controller pairing of versions (a 3.0 plant with a 2.0 controller
//! and the other way round), under Gauss-Seidel coupling (and Jacobi for the all-3.0 loop).

mod common;

use twr_cosim::EndReason;
use twr_cosim::SimulationOptions;
use twr_cosim::Trajectory;
use twr_cosim::cosim::{ComponentSpec, CosimSpec, Scheme, Signal, cosimulate};
use twr_cosim::simulate;
use twr_import::OpenedFmu;
use twr_pack::registry::{FmuKind, Part, REGISTRY, fmi3_dir};

fn open(id: &str, version: u8) -> OpenedFmu {
    let dir = common::fmu_dir();
    let dir = if version == 3 {
        fmi3_dir(dir)
    } else {
        dir.to_path_buf()
    };
    let fmu = twr_import::open(&dir.join(format!("{id}.fmu"))).unwrap();
    let expected = if version == 3 { "3.0" } else { "2.0" };
    assert_eq!(fmu.model_description.fmi_version, expected, "{id}");
    fmu
}

/// Same columns, same rows, same end, every value with the same bits.
fn assert_bit_identical(a: &Trajectory, b: &Trajectory, what: &str) {
    assert_eq!(a.names, b.names, "{what}");
    assert_eq!(a.ended, b.ended, "{what}");
    assert_eq!(a.len(), b.len(), "{what}");
    for (k, (ra, rb)) in a.rows().zip(b.rows()).enumerate() {
        for ((x, y), name) in ra.iter().zip(rb).zip(&a.names) {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{what}: {name} in row {k}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn every_fmu_alone_gives_the_same_trajectory_through_both_standards() {
    for entry in REGISTRY {
        let options = SimulationOptions {
            stop_time: Some(1.5),
            step_size: Some(1e-2),
            start_values: match entry.kind {
                // Falls inside the run: the end inside a step is reported the same way.
                FmuKind::Plant => vec![("theta0".into(), "0.1".into())],
                FmuKind::Controller(_) => vec![("theta".into(), "0.05".into())],
                // Inputs held; the drive's current loop and the sensors' sampling and noise
                // on, so that their states move.
                FmuKind::Hardware(Part::Drive) => vec![
                    ("T_command".into(), "1.5".into()),
                    ("omega_left".into(), "2.0".into()),
                    ("current_time_constant".into(), "0.05".into()),
                ],
                FmuKind::Hardware(Part::Imu) => vec![("theta".into(), "0.05".into())],
                FmuKind::Hardware(Part::Encoder) => vec![
                    ("phi".into(), "0.3".into()),
                    ("counts_per_rev".into(), "1024".into()),
                    ("sample_period".into(), "0.02".into()),
                ],
            },
            ..SimulationOptions::default()
        };
        let id = entry.model_identifier;
        let two = simulate(&open(id, 2), &options).unwrap();
        let three = simulate(&open(id, 3), &options).unwrap();
        if entry.kind == FmuKind::Plant {
            assert!(
                matches!(two.ended, EndReason::Terminated { .. }),
                "{:?}",
                two.ended
            );
        }
        assert_bit_identical(&two, &three, id);
        eprintln!("{id}: {} rows, {:?}: identical", two.len(), two.ended);
    }
}

fn closed_loop(plant: &OpenedFmu, controller: &OpenedFmu, scheme: Scheme) -> Trajectory {
    cosimulate(&CosimSpec {
        components: vec![
            ComponentSpec {
                name: "plant".into(),
                fmu: plant,
                start_values: vec![("theta0".into(), "0.087".into())],
                record: None,
            },
            ComponentSpec {
                name: "controller".into(),
                fmu: controller,
                start_values: Vec::new(),
                record: None,
            },
        ],
        connections: Vec::new(),
        signals: vec![(
            "controller.v_ref".into(),
            Signal::Steps(vec![(0.0, 0.0), (0.5, 0.2)]),
        )],
        start_time: 0.0,
        stop_time: 0.8,
        step: 2e-3,
        yes: false,
        scheme,
        wire_by_name: true,
    })
    .unwrap()
}

#[test]
fn closed_loops_are_the_same_for_every_pairing_of_versions() {
    let plants = [open("TwrPlant", 2), open("TwrPlant", 3)];
    for entry in REGISTRY.iter().filter(|e| e.kind.is_controller()) {
        let id = entry.model_identifier;
        let controllers = [open(id, 2), open(id, 3)];
        // Every pairing under Gauss-Seidel; Jacobi (other call order) for 3.0 alone.
        let runs = [
            (0, 1, Scheme::GaussSeidel),
            (1, 0, Scheme::GaussSeidel),
            (1, 1, Scheme::GaussSeidel),
            (1, 1, Scheme::Jacobi),
        ];
        for (p, c, scheme) in runs {
            let reference = closed_loop(&plants[0], &controllers[0], scheme);
            let run = closed_loop(&plants[p], &controllers[c], scheme);
            let what = format!("plant {}.0 + {id} {}.0 ({scheme:?})", p + 2, c + 2);
            assert_bit_identical(&reference, &run, &what);
        }
    }
}
