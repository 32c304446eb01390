//! The chapter-7 platform as fitted: the baseline's flat-ground observations on the
//! five-FMU loop (preset segway-p133, Table 2-1's ±5 A), against the ideal loop and
//! against the current Table 7-1's ramps need; the observations and their runs as data
//! (every observation on both loops: tests/integration/tests/reproduce.rs).

mod common;

use common::fmu_dir;
use twr_studies::chapter7::{
    OBSERVATIONS, ideal, runs, search_baseline, with_overrides, with_seed,
};
use twr_studies::metrics::Verdict;
use twr_studies::report::{FmuCache, simulate};

/// Every observation has its run and every run an observation; every platform run has the
/// hardware, with the preset's fitted gear and current first.
#[test]
fn the_observations_and_their_runs_match() {
    let runs = runs().unwrap();
    assert_eq!(runs.len(), OBSERVATIONS.len());
    for run in &runs {
        let hw = run.hardware.as_ref().expect("on the platform");
        assert_eq!(
            hw.drive.first().map(|s| (s.name.as_str(), s.text.as_str())),
            Some(("gear", "4.222")),
            "{}",
            run.name
        );
        assert!(ideal(run).hardware.is_none());
        let seeded = with_seed(run, 7);
        let seeds: Vec<&str> = seeded
            .hardware
            .as_ref()
            .unwrap()
            .imu
            .iter()
            .filter(|s| s.name == "seed")
            .map(|s| s.text.as_str())
            .collect();
        assert_eq!(seeds, ["7"]);
    }
}

fn verdict(fmus: &FmuCache, run: &twr_studies::scenario::Run) -> Verdict {
    simulate(run, fmus, false).unwrap().1.verdict
}

/// Fig. 7-10 on the fitted platform: up from 5°, down from 10° (the ±5 A limit), while the
/// ideal loop holds both; at the 10.5 A that Table 7-1's 10° ramp needs, the platform holds
/// 10° too: one current limit cannot explain both experiments.
#[test]
fn the_baseline_falls_from_10_deg_on_the_platform_only() {
    let mut fmus = FmuCache::new(fmu_dir());
    let all = runs().unwrap();
    let run = |name: &str| all.iter().find(|r| r.name == name).unwrap().clone();
    let (five, ten) = (run("ch7-baseline-5deg"), run("ch7-baseline-10deg"));
    fmus.load_run(&five).unwrap();
    assert_eq!(verdict(&fmus, &five), Verdict::Balanced);
    assert!(matches!(verdict(&fmus, &ten), Verdict::Fell { .. }));
    assert_eq!(verdict(&fmus, &ideal(&ten)), Verdict::Balanced);
    let strong = with_overrides(&ten, &[("drive.i_max", 10.5)]);
    assert_eq!(verdict(&fmus, &strong), Verdict::Balanced);
}

/// Stage two's point: a search point's overrides reach the FMUs (Q1 = 1 instead of the
/// file's 100 lets the robot hold 0.5 m/s, which the file's weight does not).
#[test]
fn a_search_point_changes_the_runs() {
    let mut fmus = FmuCache::new(fmu_dir());
    let points = vec![
        vec![("drive.i_max", 5.0), ("controller.Q1", 100.0)],
        vec![("drive.i_max", 5.0), ("controller.Q1", 1.0)],
    ];
    let found = search_baseline(&mut fmus, &points, Some(2)).unwrap();
    assert!(found[0].explains_all(), "{:?}", found[0].verdicts);
    assert!(!found[1].explains_all(), "{:?}", found[1].verdicts);
    assert_eq!(found[1].value("controller.Q1"), Some(1.0));
}
