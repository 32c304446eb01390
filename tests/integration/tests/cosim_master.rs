//! The co-simulation master's wiring: batched inputs, signals set only when they change,
//! type checks of explicit connections, and the recorded-output list.

mod common;

use twr_cosim::cosim::{ComponentSpec, CosimSpec, Signal, cosimulate};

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

#[test]
fn wiring_refuses_two_sources_and_two_names_and_reports_loops() {
    use twr_cosim::master::Master;
    let dir = common::fmu_dir();
    let plant = twr_import::open(&dir.join("TwrPlant.fmu")).unwrap();
    let controller = twr_import::open(&dir.join("TwrBaseline.fmu")).unwrap();
    let components = [
        ("plant".to_owned(), &plant),
        ("controller".to_owned(), &controller),
    ];
    let c = |a: &str, b: &str| (a.to_owned(), b.to_owned());
    let wired = |connections: &[(String, String)], signals: &[(String, Signal)]| {
        Master::wired(&components, connections, signals, true).map(|m| m.warnings().to_vec())
    };
    // The by-name wiring of our pair has no loop and no self-connection.
    assert_eq!(wired(&[], &[]).unwrap(), Vec::<String>::new());
    // One input, two drivers (two connections, or a connection and a signal): refused.
    let e = wired(
        &[
            c("plant.theta", "controller.theta"),
            c("plant.x", "controller.theta"),
        ],
        &[],
    )
    .err()
    .unwrap();
    assert!(
        e.to_string()
            .contains("input controller.theta is driven twice (by the connection from plant.theta and by the connection from plant.x)"),
        "{e}"
    );
    let e = wired(
        &[c("plant.x_dot", "controller.v_ref")],
        &[("controller.v_ref".into(), Signal::Constant(0.1))],
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("driven twice"), "{e}");
    // A controller unpacked and edited so that the units allow the connections below
    // (speed_error_integral in m/s, theta in N).
    let edited = tempfile::tempdir().unwrap();
    let archive = std::fs::File::open(dir.join("TwrBaseline.fmu")).unwrap();
    zip::ZipArchive::new(archive)
        .unwrap()
        .extract(edited.path())
        .unwrap();
    let md_path = edited.path().join("modelDescription.xml");
    let xml = std::fs::read_to_string(&md_path).unwrap();
    let at = xml.find(r#"name="speed_error_integral""#).unwrap();
    let unit = at + xml[at..].find(r#"unit="m""#).unwrap();
    let xml = format!(
        "{}unit=\"m/s\"{}",
        &xml[..unit],
        &xml[unit + r#"unit="m""#.len()..]
    );
    let at = xml.find(r#"name="theta""#).unwrap();
    let unit = at + xml[at..].find(r#"unit="rad""#).unwrap();
    let xml = format!(
        "{}unit=\"N\"{}",
        &xml[..unit],
        &xml[unit + r#"unit="rad""#.len()..]
    );
    std::fs::write(&md_path, xml).unwrap();
    let looped = twr_import::open(edited.path()).unwrap();
    // The normal force depends on the torque at once, and the controller's torque on its
    // pitch input: N -> theta closes an algebraic loop.
    let edited_pair = [
        ("plant".to_owned(), &plant),
        ("controller".to_owned(), &looped),
    ];
    let warnings = Master::wired(&edited_pair, &[c("plant.N", "controller.theta")], &[], true)
        .unwrap()
        .warnings()
        .to_vec();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].starts_with("an algebraic loop: ")
            && warnings[0].contains("controller.theta")
            && warnings[0].contains("plant.T"),
        "{warnings:?}"
    );
    // An output into its own component's input.
    // An output into its own component's input.
    let warnings = Master::wired(
        &[("controller".to_owned(), &looped)],
        &[c("controller.speed_error_integral", "controller.v_ref")],
        &[],
        false,
    )
    .unwrap()
    .warnings()
    .to_vec();
    assert_eq!(
        warnings,
        [
            "controller.speed_error_integral is connected to controller.v_ref, an input of its own component"
        ],
    );
    // Different units: refused (values pass unconverted).
    let e = wired(&[c("plant.x", "controller.theta")], &[])
        .err()
        .unwrap();
    assert!(
        e.to_string()
            .contains("joins an output in m to an input in rad"),
        "{e}"
    );
    // Two components of one name.
    let twice = [
        ("plant".to_owned(), &plant),
        ("plant".to_owned(), &controller),
    ];
    let e = Master::wired(&twice, &[], &[], true).err().unwrap();
    assert!(
        e.to_string().contains("two components are named \"plant\""),
        "{e}"
    );
}
