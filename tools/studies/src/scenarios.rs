//! The thesis' scenario files (`tools/scenarios/`), embedded so that every command and
//! the Python package work from any directory: the demo suite, the transient figures of
//! chapters 4-6, the base runs of the region figures and the chapter-7 platform's runs.

/// The demo suite: every controller on flat ground, on a feasible slope and over the bump.
pub const DEMO: [(&str, &str); 3] = [
    ("demo-flat", include_str!("../scenarios/demo-flat.toml")),
    ("demo-slope", include_str!("../scenarios/demo-slope.toml")),
    ("demo-bump", include_str!("../scenarios/demo-bump.toml")),
];

/// The transient figures: the scenario files of chapters 4-6 (embedded, so the command
/// works from any directory).
pub const TRANSIENTS: [(&str, &str); 8] = [
    (
        "ch4-baseline",
        include_str!("../scenarios/ch4-baseline.toml"),
    ),
    ("ch4-lfbc", include_str!("../scenarios/ch4-lfbc.toml")),
    (
        "ch4-comparison",
        include_str!("../scenarios/ch4-comparison.toml"),
    ),
    (
        "ch5-baseline-slopes",
        include_str!("../scenarios/ch5-baseline-slopes.toml"),
    ),
    (
        "ch5-baseline-speeds",
        include_str!("../scenarios/ch5-baseline-speeds.toml"),
    ),
    (
        "ch5-gain-scheduled",
        include_str!("../scenarios/ch5-gain-scheduled.toml"),
    ),
    ("ch5-lfbc", include_str!("../scenarios/ch5-lfbc.toml")),
    ("ch6-bump", include_str!("../scenarios/ch6-bump.toml")),
];

/// The base runs of the region maps.
pub const REGION_RUNS: &str = include_str!("../scenarios/thesis-regions.toml");

/// The chapter-7 experiments on the fitted platform ([`crate::chapter7`]).
pub const CHAPTER_7: &str = include_str!("../scenarios/ch7-platform.toml");

/// Every embedded scenario file by name (its file stem): the demo's, the chapters',
/// `thesis-regions` and `ch7-platform`.
pub fn all() -> Vec<(&'static str, &'static str)> {
    DEMO.iter()
        .chain(TRANSIENTS.iter())
        .copied()
        .chain([("thesis-regions", REGION_RUNS), ("ch7-platform", CHAPTER_7)])
        .collect()
}

/// The embedded scenario file `name` (`thesis-regions`, `demo-bump`, ...), if there is one.
pub fn named(name: &str) -> Option<&'static str> {
    all().into_iter().find(|(n, _)| *n == name).map(|(_, t)| t)
}

/// The scenario files whose runs become the closed loops' parameter sets: the demo's
/// first (its flat-ground run is the set each system binds), then the chapters'.
pub fn closed_loop_suites() -> Vec<(&'static str, &'static str)> {
    DEMO.iter().chain(TRANSIENTS.iter()).copied().collect()
}
