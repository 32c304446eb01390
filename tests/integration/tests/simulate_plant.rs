//! `twr_cosim::simulate` on the real TwrPlant cdylib: end reasons, start values, inputs,
//! and agreement with a hand-written calling sequence.

use std::sync::Arc;

use twr_cosim::EndReason;
use twr_cosim::InputTable;
use twr_cosim::SimulationOptions;
use twr_cosim::Trajectory;
use twr_cosim::simulate::simulate_library;
use twr_fmi2::types::Fmi2Status;
use twr_import::ModelDescription;
use twr_import::{Fmi2Instance, Fmi2Library, built_library};

fn plant() -> (Arc<Fmi2Library>, ModelDescription) {
    let path = built_library("twr_plant").expect("libtwr_plant.so is built with the tests");
    let library = Arc::new(Fmi2Library::load(&path).unwrap());
    let md = ModelDescription::parse(&plant_artifacts(&library).model_description).unwrap();
    (library, md)
}

fn plant_artifacts(library: &Fmi2Library) -> twr_fmi_core::FmuArtifacts {
    library.artifacts("TwrPlant").expect("built with twr-fmi2")
}

fn run(options: &SimulationOptions) -> anyhow::Result<Trajectory> {
    let (library, md) = plant();
    simulate_library(&library, &md, "file:///tmp/resources", options)
}

fn bump_values(terrain: &str) -> Vec<(String, String)> {
    [
        ("terrain", terrain),
        ("x0", "0.5"),
        ("x_dot0", "1.0"),
        ("theta0", "0.05"),
        ("stop_on_fall", "false"),
    ]
    .map(|(n, v)| (n.to_owned(), v.to_owned()))
    .to_vec()
}

/// T = 2 sin(3 t) N.m on a 0.01 s grid over 3 s.
fn torque_table() -> InputTable {
    let time: Vec<f64> = (0..=300).map(|i| i as f64 * 0.01).collect();
    let torque = time.iter().map(|t| 2.0 * (3.0 * t).sin()).collect();
    InputTable::new(time, vec!["T".to_owned()], vec![torque]).unwrap()
}

#[test]
fn the_default_experiment_holds_the_upright_equilibrium() {
    // The columns as fmpy's recorder has them: the Reals, then the Booleans.
    let trajectory = run(&SimulationOptions::default()).unwrap();
    assert_eq!(trajectory.ended, EndReason::StopTime);
    // DefaultExperiment: 5 s at 1 ms, doubled (as fmpy) to at most 1000 steps: 8 ms.
    assert_eq!(trajectory.steps(), 625);
    assert_eq!(trajectory.last_row().unwrap()[0], 5.0);
    assert_eq!(trajectory.row(1)[0], 0.008);
    let names: Vec<&str> = trajectory.names.iter().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "time",
            "x",
            "x_dot",
            "theta",
            "theta_dot",
            "phi",
            "phi_dot",
            "alpha",
            "alpha_dot",
            "z",
            "x_w",
            "z_w",
            "v_w",
            "E",
            "P_motor",
            "N",
            "F_t",
            "omega_rel",
            "fallen",
            "lifted",
            "slipping"
        ]
    );
    assert!(
        trajectory
            .column("theta")
            .unwrap()
            .iter()
            .all(|&v| v == 0.0)
    );
    assert!(
        !trajectory
            .warnings
            .iter()
            .any(|w| w.contains("missing input"))
    );
}

#[test]
fn a_fall_ends_with_a_row_at_the_last_successful_time() {
    let options = SimulationOptions {
        start_values: vec![("theta0".into(), "0.05".into())],
        ..SimulationOptions::default()
    };
    let trajectory = run(&options).unwrap();
    let EndReason::Terminated { time } = trajectory.ended else {
        panic!("ended {:?}", trajectory.ended);
    };
    assert!(time > 0.5 && time < 5.0, "{time}");
    let last = trajectory.last_row().unwrap();
    assert_eq!(last[0], time);
    assert_eq!(trajectory.column("fallen").unwrap().last(), Some(&1.0));
    let before = &trajectory.row(trajectory.len() - 2);
    assert!(before[0] < time && time - before[0] <= 0.008);
}

#[test]
fn enumeration_start_values_take_names_or_numbers() {
    // The bump spans x = 1..3 m; the robot starts at 0.5 m rolling at 1 m/s.
    let by_name = SimulationOptions {
        stop_time: Some(1.5),
        step_size: Some(0.01),
        start_values: bump_values("bump"),
        ..SimulationOptions::default()
    };
    let by_number = SimulationOptions {
        start_values: bump_values("3"),
        ..by_name.clone()
    };
    let flat = SimulationOptions {
        start_values: bump_values("flat"),
        ..by_name.clone()
    };
    let a = run(&by_name).unwrap();
    assert_eq!(a, run(&by_number).unwrap());
    assert_ne!(a.column("z"), run(&flat).unwrap().column("z"));
}

#[test]
fn bad_start_values_are_refused_with_the_reason() {
    let cases = [
        (("nope", "1"), "the model has no variable \"nope\""),
        (("terrain", "hilly"), "flat, incline, bump, wavy, table"),
        (("stop_on_fall", "maybe"), "is not a Boolean"),
        (("n_w", "1.5"), "is not an Integer"),
        (
            ("x", "1.0"),
            "\"x\" cannot be set: it is an output, computed by the FMU (TwrPlant can set: T, M,",
        ),
    ];
    for ((name, value), expected) in cases {
        let options = SimulationOptions {
            start_values: vec![(name.into(), value.into())],
            ..SimulationOptions::default()
        };
        let err = run(&options).unwrap_err();
        let text = format!("{err:#}");
        assert!(text.contains(expected), "{name}={value}: {text}");
    }
}

/// The same run driven by hand through `Fmi2Instance`: start values, T held over each step
/// from its value at the step's start, outputs after each step.
fn hand_driven_bump(library: &Arc<Fmi2Library>, md: &ModelDescription) -> Vec<[f64; 4]> {
    let vr = |name: &str| md.find(name).unwrap().value_reference;
    let inst = Fmi2Instance::instantiate(library, "hand", &md.guid, "file:///tmp/resources", false)
        .unwrap();
    inst.setup_experiment(Some(1e-8), 0.0, Some(3.0)).unwrap();
    inst.set_integer(&[vr("terrain")], &[3]).unwrap();
    inst.set_real(&[vr("x0"), vr("x_dot0"), vr("theta0")], &[0.5, 1.0, 0.05])
        .unwrap();
    inst.set_boolean(&[vr("stop_on_fall")], &[false]).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&[vr("T")], &[0.0]).unwrap();
    inst.exit_initialization_mode().unwrap();
    let outputs = [vr("x"), vr("theta"), vr("E")];
    let mut rows = Vec::new();
    let mut record = |t: f64| {
        let mut v = [0.0; 3];
        inst.get_real(&outputs, &mut v).unwrap();
        rows.push([t, v[0], v[1], v[2]]);
    };
    record(0.0);
    let mut t = 0.0;
    for n in 0..300 {
        let next = (n + 1) as f64 * 0.01;
        let torque = 2.0 * (3.0 * (n as f64 * 0.01)).sin();
        inst.set_real(&[vr("T")], &[torque]).unwrap();
        assert_eq!(inst.do_step(t, next - t, true).unwrap(), Fmi2Status::Ok);
        t = next;
        record(t);
    }
    inst.terminate().unwrap();
    rows
}

#[test]
fn the_bump_run_with_an_input_table_matches_a_hand_driven_loop() {
    let (library, md) = plant();
    let options = SimulationOptions {
        stop_time: Some(3.0),
        step_size: Some(0.01),
        start_values: bump_values("bump"),
        input: Some(torque_table()),
        ..SimulationOptions::default()
    };
    let trajectory = simulate_library(&library, &md, "file:///tmp/resources", &options).unwrap();
    assert_eq!(trajectory.ended, EndReason::StopTime);
    assert!(trajectory.warnings.is_empty(), "{:?}", trajectory.warnings);
    let expected = hand_driven_bump(&library, &md);
    assert_eq!(trajectory.len(), expected.len());
    let columns = ["time", "x", "theta", "E"].map(|n| trajectory.column(n).unwrap());
    for (i, row) in expected.iter().enumerate() {
        for (c, column) in columns.iter().enumerate() {
            assert_eq!(column[i].to_bits(), row[c].to_bits(), "row {i}, column {c}");
        }
    }
    // The input moved the robot differently from T = 0.
    let unforced = SimulationOptions {
        input: None,
        ..options
    };
    let free = simulate_library(&library, &md, "file:///tmp/resources", &unforced).unwrap();
    assert_ne!(free.column("x"), trajectory.column("x"));
    assert!(free.warnings.is_empty());
}

#[test]
fn input_columns_that_match_nothing_are_reported() {
    let table = InputTable::new(
        vec![0.0, 1.0],
        vec!["torque".to_owned()],
        vec![vec![0.0, 1.0]],
    )
    .unwrap();
    let options = SimulationOptions {
        stop_time: Some(0.1),
        input: Some(table),
        ..SimulationOptions::default()
    };
    let trajectory = run(&options).unwrap();
    assert_eq!(
        trajectory.warnings,
        [
            "missing input for variable \"T\"",
            "input column \"torque\" is not an input or tunable variable; ignored"
        ]
    );
}

#[test]
fn a_packed_archive_simulates_like_the_library() {
    let (library, md) = plant();
    let dir = tempfile::tempdir().unwrap();
    let fmu = twr_pack::pack(&plant_artifacts(&library), library.path(), dir.path()).unwrap();
    let opened = twr_import::open(&fmu).unwrap();
    assert_eq!(opened.model_description, md);
    let options = SimulationOptions {
        stop_time: Some(1.0),
        start_values: vec![("theta0".into(), "0.01".into())],
        ..SimulationOptions::default()
    };
    let from_archive = twr_cosim::simulate(&opened, &options).unwrap();
    let direct = simulate_library(&library, &md, &opened.resource_uri, &options).unwrap();
    assert_eq!(from_archive, direct);
}
