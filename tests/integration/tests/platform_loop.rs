//! The loop with the robot's hardware (`<plant>-<controller>-platform.ssp`: plant, drive,
//! controller, encoder, IMU) against the two-FMU loop it extends: with every effect of
//! the hardware off (the `<set>-ideal` parameter sets) every plant and controller output
//! is the same bit for bit at every communication point (Gauss-Seidel); with the
//! hardware's own start values the run differs.

mod common;

use std::path::PathBuf;

use twr_cosim::cosim::cosimulate;
use twr_cosim::ssp::OpenedSsp;
use twr_pack::closed_loops::ideal_set_name;
use twr_pack::registry::{REGISTRY, pack_closed_loops};

fn loops() -> (tempfile::TempDir, Vec<PathBuf>) {
    let packed: Vec<PathBuf> = REGISTRY
        .iter()
        .map(|e| common::fmu_dir().join(format!("{}.fmu", e.model_identifier)))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let written = pack_closed_loops(&packed, dir.path()).unwrap();
    (dir, written)
}

const STOP: f64 = 2.0;

#[test]
fn with_every_effect_off_the_platform_loop_is_the_two_fmu_loop_bit_for_bit() {
    let (_dir, written) = loops();
    let platform: Vec<&PathBuf> = written
        .iter()
        .filter(|p| p.to_string_lossy().ends_with("-platform.ssp"))
        .collect();
    let controllers = REGISTRY.iter().filter(|e| e.kind.is_controller()).count();
    assert_eq!(platform.len(), controllers, "{written:?}");
    for five_path in platform {
        let two_path = PathBuf::from(five_path.to_string_lossy().replace("-platform", ""));
        let (two, five) = (
            OpenedSsp::open(&two_path).unwrap(),
            OpenedSsp::open(five_path).unwrap(),
        );
        let set = two.bound_sets().unwrap()[0].name.clone();
        let mut spec = two.cosim_spec(None, 1e-3).unwrap();
        spec.stop_time = STOP;
        let reference = cosimulate(&spec).unwrap();
        let mut spec = five.cosim_spec(Some(&ideal_set_name(&set)), 1e-3).unwrap();
        spec.stop_time = STOP;
        let ideal = cosimulate(&spec).unwrap();
        assert_eq!(ideal.len(), reference.len(), "{set}");
        let mut compared = 0;
        for name in reference.names.iter().filter(|n| *n != "time") {
            let (a, b) = (reference.column(name).unwrap(), ideal.column(name).unwrap());
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "{set}: {name} in row {k}: {x} (two FMUs) vs {y} (five, ideal)"
                );
            }
            compared += 1;
        }
        // The hardware passes the signals through unchanged.
        let same = |a: &str, b: &str| {
            let (a, b) = (ideal.column(a).unwrap(), ideal.column(b).unwrap());
            a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        assert!(same("drive.T", "controller.T"), "{set}");
        assert!(same("imu.theta_measured", "plant.theta"), "{set}");
        assert!(same("encoder.x_dot_measured", "plant.x_dot"), "{set}");
        assert!(compared > 20, "{set}: {compared} columns");
        // With the hardware's own values the robot moves otherwise.
        let mut spec = five.cosim_spec(Some(&set), 1e-3).unwrap();
        spec.stop_time = STOP;
        let hardware = cosimulate(&spec).unwrap();
        let theta = |t: &twr_cosim::Trajectory| t.column("plant.theta").unwrap();
        let differs = theta(&hardware)
            .iter()
            .zip(theta(&reference))
            .any(|(x, y)| x != &y);
        assert!(differs, "{set}: the hardware changed nothing");
        eprintln!(
            "{set}: {} rows, {compared} columns bit for bit with every effect off",
            ideal.len()
        );
    }
}
