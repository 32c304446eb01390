//! TwrPlant.fmu through the `fmi` crate (an importer we did not write) against
//! `twr_cosim::simulate` (our libloading importer): the bump run, 2 s at h = 0.01 s,
//! T = 0, compared at every step to 1e-12 (scaled). The steps here are a constant h, as a
//! typical master takes them, while twr_cosim takes fmpy's `(n+1)·h − n·h`: the two step
//! sizes differ in the last bit, which moves the results by ~1e-14 (with the same step
//! sizes they agree bit for bit).
//!
//! Packs the built plant library itself (or takes `$TWR_FMU_DIR/TwrPlant.fmu`).
#![cfg(feature = "fmi")]

use std::path::PathBuf;

use fmi::fmi2::Fmi2Error;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use twr_cosim::{EndReason, SimulationOptions};
use twr_import::{Fmi2Library, built_library};

const H: f64 = 0.01;
const STEPS: usize = 200;
/// `TerrainKind.bump` in the model description.
const BUMP: i32 = 3;

/// `$TWR_FMU_DIR/TwrPlant.fmu` if set, else the built plant library packed here.
fn fmu_path() -> PathBuf {
    if let Some(dir) = std::env::var_os("TWR_FMU_DIR") {
        let path = PathBuf::from(dir).join("TwrPlant.fmu");
        assert!(path.is_file(), "{} not found", path.display());
        return path;
    }
    let library =
        built_library("twr_plant").expect("build the FMUs first: cargo build -p twr-plant");
    let artifacts = Fmi2Library::load(&library)
        .unwrap()
        .artifacts("TwrPlant")
        .expect("built with twr-fmi2");
    let dir = std::env::temp_dir().join(format!("twr-fmi-crate-check-{}", std::process::id()));
    twr_pack::pack(&artifacts, &library, &dir).unwrap()
}

/// `[t, x, theta, E]` after initialization and after every step, through the `fmi` crate.
fn run_with_the_fmi_crate() -> Vec<[f64; 4]> {
    let import: Fmi2Import = fmi::import::from_path(fmu_path()).expect("fmi crate opens the FMU");
    let md = import.model_description();
    let vr = |name: &str| md.model_variable_by_name(name).unwrap().value_reference;
    let tolerance = md.default_experiment.as_ref().and_then(|de| de.tolerance);
    let outputs = [vr("x"), vr("theta"), vr("E")];
    let (terrain, x0, x_dot0, theta0, stop_on_fall, torque) = (
        vr("terrain"),
        vr("x0"),
        vr("x_dot0"),
        vr("theta0"),
        vr("stop_on_fall"),
        vr("T"),
    );

    let mut inst = import.instantiate_cs("fmi-crate", false, false).unwrap();
    // The order of fmpy and twr_cosim::simulate: setup, start values, initialization.
    Common::setup_experiment(&mut inst, tolerance, 0.0, Some(STEPS as f64 * H)).unwrap();
    Common::set_integer(&mut inst, &[terrain], &[BUMP]).unwrap();
    Common::set_real(&mut inst, &[x0, x_dot0, theta0], &[0.5, 1.0, 0.05]).unwrap();
    Common::set_boolean(&mut inst, &[stop_on_fall], &[0]).unwrap();
    Common::enter_initialization_mode(&mut inst).unwrap();
    Common::set_real(&mut inst, &[torque], &[0.0]).unwrap();
    Common::exit_initialization_mode(&mut inst).unwrap();

    let mut rows = Vec::with_capacity(STEPS + 1);
    let mut record = |inst: &mut fmi::fmi2::instance::InstanceCS, t: f64| {
        let mut v = [0.0; 3];
        Common::get_real(inst, &outputs, &mut v).unwrap();
        rows.push([t, v[0], v[1], v[2]]);
    };
    record(&mut inst, 0.0);
    for n in 0..STEPS {
        let t = n as f64 * H;
        Common::set_real(&mut inst, &[torque], &[0.0]).unwrap();
        match CoSimulation::do_step(&inst, t, H, true) {
            Ok(_) => {}
            Err(Fmi2Error::Discard) => panic!(
                "discarded at t = {t} s (terminated: {:?})",
                CoSimulation::terminated(&mut inst)
            ),
            Err(e) => panic!("fmi2DoStep at t = {t} s: {e}"),
        }
        record(&mut inst, (n + 1) as f64 * H);
    }
    Common::terminate(&mut inst).unwrap();
    rows
}

#[test]
fn the_fmi_crate_and_our_loader_agree_on_the_bump_run() {
    let _ = env_logger::builder().is_test(true).try_init();
    let reference = run_with_the_fmi_crate();

    let opened = twr_import::open(&fmu_path()).unwrap();
    let terrain = opened.model_description.find("terrain").unwrap();
    let items = opened
        .model_description
        .enumeration_items(terrain.kind.declared_type().unwrap())
        .unwrap();
    assert_eq!(items.iter().find(|i| i.name == "bump").unwrap().value, BUMP);
    let options = SimulationOptions {
        stop_time: Some(STEPS as f64 * H),
        step_size: Some(H),
        start_values: [
            ("terrain", "bump"),
            ("x0", "0.5"),
            ("x_dot0", "1.0"),
            ("theta0", "0.05"),
            ("stop_on_fall", "false"),
        ]
        .map(|(n, v)| (n.to_owned(), v.to_owned()))
        .to_vec(),
        ..SimulationOptions::default()
    };
    let ours = twr_cosim::simulate(&opened, &options).unwrap();
    assert_eq!(ours.ended, EndReason::StopTime);
    assert_eq!(ours.len(), reference.len());

    let columns = ["time", "x", "theta", "E"].map(|name| ours.column(name).unwrap());
    let mut worst = 0.0f64;
    for (i, expected) in reference.iter().enumerate() {
        for (c, column) in columns.iter().enumerate() {
            let (a, b) = (column[i], expected[c]);
            let error = (a - b).abs() / (1.0 + b.abs());
            worst = worst.max(error);
            assert!(
                error <= 1e-12,
                "row {i}, {}: twr_cosim {a} vs fmi crate {b}",
                ["time", "x", "theta", "E"][c]
            );
        }
    }
    // The run is not trivial: the body falls through a quarter turn (no stop at a fall).
    let theta = &columns[2];
    assert!(theta.iter().any(|t| t.abs() > 1.0), "theta stays small");
    eprintln!(
        "worst scaled difference over {} rows: {worst:e}",
        reference.len()
    );
}
