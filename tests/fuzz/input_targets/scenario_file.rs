//! Fuzzes the scenario-file reader (twr_studies::scenario::ScenarioFile::parse): any text is
//! read or refused with an error, never a panic. An accepted file keeps the promises the
//! runs rely on: plain unique names, finite positive times, a step that advances time,
//! sorted speed-reference steps.
#![no_main]

#[path = "counts.rs"]
mod counts;

use libfuzzer_sys::fuzz_target;
use twr_cosim::cosim::Signal;
use twr_studies::scenario::ScenarioFile;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        counts::outcome(false);
        return;
    };
    let Ok(file) = ScenarioFile::parse(text) else {
        counts::outcome(false);
        return;
    };
    counts::outcome(true);
    let runs = file.runs().unwrap();
    let mut names = std::collections::HashSet::new();
    for run in &runs {
        twr_common::output::plain_name(&run.name).unwrap();
        assert!(
            names.insert(run.name.clone()),
            "two runs named {}",
            run.name
        );
        assert!(run.stop_time.is_finite() && run.stop_time > 0.0);
        twr_common::limits::steps(0.0, run.stop_time, run.step, "fuzz").unwrap();
        assert!(run.settle_tolerance.is_finite() && run.settle_tolerance > 0.0);
        if let Signal::Steps(steps) = &run.v_ref {
            assert!(!steps.is_empty());
            assert!(steps.windows(2).all(|w| w[0].0 < w[1].0), "unsorted steps");
        }
        for (_, v) in run.plant.iter().chain(&run.controller_parameters) {
            if let Ok(x) = v.parse::<f64>() {
                assert!(x.is_finite(), "non-finite start value {v}");
            }
        }
    }
});
