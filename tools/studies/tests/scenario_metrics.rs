//! Scenario files, time signals and the metrics of a run.

use std::path::Path;
use twr_cosim::EndReason;
use twr_cosim::Trajectory;
use twr_cosim::cosim::Signal;
use twr_model::Params;
use twr_studies::metrics::{Verdict, metrics};
use twr_studies::scenario::ScenarioFile;

#[test]
fn every_shipped_scenario_parses_and_resolves() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let file = ScenarioFile::from_file(&path).unwrap();
            let runs = file.runs().unwrap();
            assert!(!runs.is_empty(), "{}", path.display());
            n += runs.len();
        }
    }
    assert!(n >= 30, "only {n} runs");
}

#[test]
fn slopes_without_equilibrium_are_infeasible_before_simulation() {
    let file = ScenarioFile::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ch5-baseline-slopes.toml"),
    )
    .unwrap();
    let runs = file.runs().unwrap();
    let verdicts: Vec<_> = runs.iter().map(|r| r.infeasible.clone()).collect();
    assert!(
        verdicts[0].as_ref().unwrap().contains("limit")
            || verdicts[0].as_ref().unwrap().contains("6.227 deg"),
        "{verdicts:?}"
    );
    assert!(verdicts[1].is_some());
    assert!(
        verdicts[2].is_none() && verdicts[3].is_none(),
        "chapter-4 stands on 10 and 20 deg"
    );
}

#[test]
fn degrees_defaults_and_overrides() {
    let file = ScenarioFile::parse(
        r#"
        title = "t"
        preset = "chapter-4"
        controller = "TwrLfbc"
        plant = { theta0_deg = 90.0, terrain = "flat" }
        v_ref = { ramp = [1.0, 3.0, 0.0, 2.0] }
        [[run]]
        name = "a"
        [[run]]
        name = "b"
        controller = "TwrPd"
        plant = { theta0 = 0.25 }
        "#,
    )
    .unwrap();
    let runs = file.runs().unwrap();
    let theta0 = |i: usize| {
        runs[i]
            .plant
            .iter()
            .find(|(n, _)| n == "theta0")
            .unwrap()
            .1
            .clone()
    };
    assert_eq!(
        theta0(0).parse::<f64>().unwrap(),
        std::f64::consts::FRAC_PI_2
    );
    assert_eq!(theta0(1), "0.25");
    assert_eq!(runs[1].controller, "TwrPd");
    assert!(
        runs[0].plant.iter().any(|(n, v)| n == "l" && v == "0.19"),
        "the preset sets the plant"
    );
    assert_eq!(runs[0].v_ref.at(2.0), 1.0);
    assert!(
        ScenarioFile::parse("title = \"t\"\nbogus = 1\n[[run]]\n").is_err(),
        "unknown keys are refused"
    );
}

#[test]
fn signals() {
    let steps = Signal::Steps(vec![(0.0, 1.0), (2.0, 3.0)]);
    assert_eq!(
        (steps.at(-1.0), steps.at(1.9), steps.at(2.0)),
        (1.0, 1.0, 3.0)
    );
    let ramp = Signal::Ramp {
        t0: 1.0,
        t1: 2.0,
        v0: 0.0,
        v1: 4.0,
    };
    assert_eq!((ramp.at(0.0), ramp.at(1.5), ramp.at(9.0)), (0.0, 2.0, 4.0));
}

fn synthetic(ended: EndReason) -> Trajectory {
    let names = [
        "time",
        "plant.x",
        "plant.theta",
        "plant.alpha",
        "plant.P_motor",
        "controller.T",
        "plant.fallen",
        "plant.lifted",
        "plant.slipping",
    ];
    let rows: Vec<Vec<f64>> = (0..=200)
        .map(|k| {
            let t = k as f64 * 0.01;
            vec![
                t,
                0.5 * t,
                if t < 1.0 { 0.1 } else { 0.0 },
                0.0,
                3.0,
                -4.0 + t,
                0.0,
                0.0,
                0.0,
            ]
        })
        .collect();
    Trajectory::from_rows(
        names.iter().map(|s| s.to_string()).collect(),
        &rows,
        ended,
        vec![],
    )
}

#[test]
fn metrics_of_a_known_trajectory() {
    let p = Params::table_2_1();
    let m = metrics(
        &synthetic(EndReason::StopTime),
        &p,
        Some(0.5),
        1f64.to_radians(),
    );
    // θ = 0.1 rad for 1 s (θ_e = 0 on flat ground): ISE = 0.01 (trapezoid: one half step more).
    assert!((m.ise - 0.01).abs() < 1e-3, "{}", m.ise);
    assert!((m.energy - 6.0).abs() < 1e-9 && (m.energy_abs - 6.0).abs() < 1e-9);
    assert_eq!(m.peak_torque, 4.0);
    assert!((m.travel_time.unwrap() - 1.0).abs() < 1e-9);
    assert!((m.settling_time.unwrap() - 1.0).abs() < 1e-9);
    assert_eq!(m.verdict, Verdict::Balanced);
    let fell = metrics(
        &synthetic(EndReason::Terminated { time: 1.5 }),
        &p,
        None,
        0.01,
    );
    assert!(
        matches!(fell.verdict, Verdict::Fell { t, .. } if t == 1.5),
        "{:?}",
        fell.verdict
    );
}
