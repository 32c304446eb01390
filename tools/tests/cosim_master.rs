//! The co-simulation master's wiring: batched inputs, signals set only when they change,
//! type checks of explicit connections, and the recorded-output list.

mod common;

use twr_tools::cosim::{ComponentSpec, CosimSpec, Signal, cosimulate};

fn spec<'a>(
    plant: &'a twr_import::OpenedFmu,
    controller: &'a twr_import::OpenedFmu,
    v_ref: Signal,
) -> CosimSpec<'a> {
    CosimSpec {
        components: vec![
            ComponentSpec {
                name: "plant".into(),
                fmu: plant,
                start_values: vec![("theta0".into(), "0.05".into())],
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
        signals: vec![("controller.v_ref".into(), v_ref)],
        start_time: 0.0,
        stop_time: 1.0,
        step: 1e-3,
        yes: false,
        scheme: Default::default(),
        wire_by_name: true,
    }
}

#[test]
fn a_signal_step_reaches_the_controller_at_its_time_and_not_before() {
    let dir = common::fmu_dir();
    let plant = twr_import::open(&dir.join("TwrPlant.fmu")).unwrap();
    let controller = twr_import::open(&dir.join("TwrBaseline.fmu")).unwrap();
    let constant = cosimulate(&spec(&plant, &controller, Signal::Constant(0.0))).unwrap();
    let stepped = cosimulate(&spec(
        &plant,
        &controller,
        Signal::Steps(vec![(0.0, 0.0), (0.5, 1.0), (0.8, 0.0)]),
    ))
    .unwrap();
    let (t, a, b) = (
        constant.column("time").unwrap(),
        constant.column("controller.T").unwrap(),
        stepped.column("controller.T").unwrap(),
    );
    for i in 0..t.len() {
        if t[i] < 0.5 - 1e-12 {
            assert_eq!(a[i].to_bits(), b[i].to_bits(), "t = {}", t[i]);
        }
    }
    let at = t.iter().position(|&x| (x - 0.5).abs() < 1e-9).unwrap();
    assert_ne!(
        a[at], b[at],
        "the step did not reach the controller at 0.5 s"
    );
    // Back to 0 at 0.8 s: the input is set again although 0 was set before.
    let (i8, i9) = (
        t.iter().position(|&x| (x - 0.8).abs() < 1e-9).unwrap(),
        t.len() - 1,
    );
    let other = cosimulate(&spec(
        &plant,
        &controller,
        Signal::Steps(vec![(0.0, 0.0), (0.5, 1.0)]),
    ))
    .unwrap();
    let c = other.column("controller.T").unwrap();
    assert_ne!(c[i8], b[i8]);
    assert_ne!(c[i9], b[i9]);
}

#[test]
fn connections_of_different_types_and_unknown_recorded_outputs_are_refused() {
    let dir = common::fmu_dir();
    let plant = twr_import::open(&dir.join("TwrPlant.fmu")).unwrap();
    let controller = twr_import::open(&dir.join("TwrBaseline.fmu")).unwrap();
    let mut s = spec(&plant, &controller, Signal::Constant(0.0));
    s.connections = vec![("plant.fallen".into(), "controller.theta".into())];
    let err = cosimulate(&s).unwrap_err().to_string();
    assert!(err.contains("Boolean") && err.contains("Real"), "{err}");
    let mut s = spec(&plant, &controller, Signal::Constant(0.0));
    s.components[0].record = Some(vec!["no_such_output".into()]);
    let err = format!("{:#}", cosimulate(&s).unwrap_err());
    assert!(err.contains("no_such_output"), "{err}");
    let mut s = spec(&plant, &controller, Signal::Constant(0.0));
    s.components[0].record = Some(vec!["theta".into()]);
    let t = cosimulate(&s).unwrap();
    let plant_columns: Vec<&String> = t.names.iter().filter(|n| n.starts_with("plant.")).collect();
    assert_eq!(plant_columns, ["plant.theta"]);
    assert_eq!(t.names[..2], ["time", "plant.theta"]);
    assert!(t.names.iter().any(|n| n == "controller.T"));
}
