//! `twr region`: grid sweeps on small grids (verdicts, shards and merge, the LFBC's
//! guaranteed set, instance reuse).

mod common;

use std::path::Path;

use common::fmu_dir;

use twr_studies::region::{
    Criterion, Kind, RegionCsv, SweepResult, SweepSpec, Verdict, merge, sweep,
};
use twr_studies::scenario::ScenarioFile;

/// The baseline on flat ground with a 3 N m torque limit (so that it can fall).
const BASELINE: &str = r#"
title = "baseline, flat, T_max = 3 N m"
preset = "table-2-1"
controller = "TwrBaseline"
controller_parameters = { T_max = 3.0 }
[[run]]
name = "flat"
"#;

fn run_sweep(
    scenario: &str,
    run: Option<&str>,
    x: &str,
    y: &str,
    shard: (usize, usize),
) -> SweepResult {
    try_sweep(scenario, run, x, y, shard, Criterion::default()).unwrap()
}

/// A sweep of `scenario` (TOML text, or a file under tools/ if it ends in `.toml`).
fn try_sweep(
    scenario: &str,
    run: Option<&str>,
    x: &str,
    y: &str,
    shard: (usize, usize),
    criterion: Criterion,
) -> anyhow::Result<SweepResult> {
    let file = if scenario.ends_with(".toml") {
        ScenarioFile::from_file(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../tools")
                .join(scenario),
        )
        .unwrap()
    } else {
        ScenarioFile::parse(scenario).unwrap()
    };
    let run = twr_studies::region::select_run(&file, run).unwrap();
    let plant = twr_import::open(&fmu_dir().join("TwrPlant.fmu")).unwrap();
    let controller = twr_import::open(&fmu_dir().join(format!("{}.fmu", run.controller))).unwrap();
    sweep(&SweepSpec {
        scenario: "test".into(),
        run,
        plant: &plant,
        controller: &controller,
        hardware: None,
        x: x.parse().unwrap(),
        y: y.parse().unwrap(),
        criterion,
        shard,
        threads: Some(2),
        progress: false,
        yes: false,
        cancel: None,
    })
}

const X: &str = "theta0_deg:-80:80:5";
const Y: &str = "theta_dot0:-0.5:0.5:6";

#[test]
fn baseline_converges_upright_and_falls_at_80_deg() {
    let r = run_sweep(BASELINE, None, X, Y, (0, 1));
    assert_eq!(r.csv.points.len(), 30);
    for p in &r.csv.points {
        if p.x == 0.0 {
            assert!(p.verdict.is_converged(), "{p:?}");
            assert!(p.t_end < 10.0, "{p:?}");
        }
        if p.x.abs() == 80.0 {
            assert_eq!(p.verdict, Verdict::Fell, "{p:?}");
            assert!(p.t_end < 1.0, "{p:?}");
        }
    }
}

#[test]
fn merged_shards_equal_the_unsharded_sweep() {
    let whole = run_sweep(BASELINE, None, X, Y, (0, 1)).csv;
    let a = run_sweep(BASELINE, None, X, Y, (0, 2)).csv;
    let b = run_sweep(BASELINE, None, X, Y, (1, 2)).csv;
    assert_eq!(a.points.len() + b.points.len(), 30);
    // Through the CSV text, as `twr region merge` reads them.
    let parse = |c: &RegionCsv| c.to_csv().parse::<RegionCsv>().unwrap();
    let merged = merge(&[parse(&b), parse(&a)]).unwrap();
    assert_eq!(merged, whole);
    assert_eq!(merged.to_csv(), whole.to_csv());
    // Incomplete and duplicated inputs are refused.
    assert!(merge(std::slice::from_ref(&a)).is_err());
    assert!(merge(&[a.clone(), a, b]).is_err());
}

#[test]
fn every_point_of_the_lfbc_guaranteed_set_converges() {
    let r = run_sweep(
        "scenarios/ch4-lfbc.toml",
        Some("ch4-lfbc-57deg-rest"),
        "theta0_deg:-75:75:6",
        "theta_dot0:-2:2:5",
        (0, 1),
    );
    let (lfbc, setup) = r
        .csv
        .header
        .guaranteed_set_controller()
        .expect("LFBC on (theta0, theta_dot0) has a guaranteed set");
    let set = lfbc
        .guaranteed_set_with_limits(setup.x_dot, setup.v_ref, setup.mu)
        .0;
    let mut inside = 0;
    for p in &r.csv.points {
        if set.contains(p.x.to_radians(), p.y) {
            inside += 1;
            assert!(p.verdict.is_converged(), "{p:?}");
        }
    }
    assert!(inside >= 10, "only {inside} points inside the set");
}

#[test]
fn each_worker_thread_reuses_one_instance_per_fmu() {
    let r = run_sweep(BASELINE, None, X, Y, (0, 1));
    let s = r.stats;
    assert_eq!(s.threads, 2);
    assert_eq!(s.plant_instances, 2);
    assert_eq!(s.controller_instances, 2);
    assert_eq!(s.simulated, 30);
}

#[test]
fn slopes_without_equilibrium_are_infeasible_and_not_simulated() {
    // Table 2-1 has equilibria only for |alpha| < 6.227 deg.
    let r = run_sweep(
        BASELINE,
        None,
        "slope_deg:-10:10:5",
        "theta0_deg:0:5:2",
        (0, 1),
    );
    for p in &r.csv.points {
        let expected_infeasible = p.x.abs() > 6.3;
        assert_eq!(
            p.verdict == Verdict::Infeasible,
            expected_infeasible,
            "{p:?}"
        );
    }
    assert_eq!(r.stats.simulated, 6);
}

#[test]
fn axes_parse_with_units() {
    let a: twr_studies::region::Axis = "theta0_deg:-90:90:100".parse().unwrap();
    assert_eq!(a.n, 100);
    assert!((a.si(99) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!(a.unit(), "deg");
    assert!(
        "v_ref_deg:0:1:2"
            .parse::<twr_studies::region::Axis>()
            .is_err()
    );
    assert!("speed:0:1:2".parse::<twr_studies::region::Axis>().is_err());
    let x0: twr_studies::region::Axis = "x0:0:4:5".parse().unwrap();
    assert_eq!((x0.unit(), x0.si(4)), ("m", 4.0));
    assert!("x0_deg:0:4:5".parse::<twr_studies::region::Axis>().is_err());
    assert!("theta0:1:0:2".parse::<twr_studies::region::Axis>().is_err());
}

/// The outline follows the run's LFBC gains, not the defaults: with k1 = 3 the law is
/// valid on a wider pitch band (k1 b_n² > 1 holds farther out). With the slip limit made
/// explicit (the far corners ask for more traction than μ N gives, so the level is lowered
/// below them), every point inside converges in simulation with those gains.
#[test]
fn the_guaranteed_set_uses_the_runs_gains() {
    const LFBC_K1_3: &str = r#"
title = "LFBC, k1 = 3"
preset = "chapter-4"
controller = "TwrLfbc"
controller_parameters = { k1 = 3.0, kz = 0.2 }
[[run]]
name = "k1-3"
"#;
    let r = run_sweep(
        LFBC_K1_3,
        None,
        "theta0_deg:-75:75:6",
        "theta_dot0:-2:2:5",
        (0, 1),
    );
    let setup = r.csv.header.lfbc.expect("an LFBC plane records its gains");
    assert_eq!(setup.gains.k1, 3.0);
    assert_eq!(setup.gains.kz, 0.2);
    assert_eq!(setup.gains.kd, 4.0);
    // Survives the CSV round trip.
    let back: RegionCsv = r.csv.to_csv().parse().unwrap();
    assert_eq!(back.header.lfbc, Some(setup));
    let (lfbc, _) = r.csv.header.guaranteed_set_controller().unwrap();
    let set = lfbc
        .guaranteed_set_with_limits(setup.x_dot, setup.v_ref, setup.mu)
        .0;
    let default_lfbc = twr_studies::region::LfbcSetup {
        gains: twr_control::LfbcGains::default(),
        ..setup
    }
    .controller(twr_model::Params::chapter_4())
    .unwrap();
    assert_ne!(set.region(), default_lfbc.region());
    let mut converged = 0;
    for p in &r.csv.points {
        if set.contains(p.x.to_radians(), p.y) {
            assert!(
                p.verdict.is_converged() || matches!(p.verdict, Verdict::Slipped | Verdict::Lifted),
                "{p:?}"
            );
            converged += usize::from(p.verdict.is_converged());
        }
    }
    assert!(
        converged >= 5,
        "only {converged} points inside the set converged"
    );
    let (_, limited) = lfbc.guaranteed_set_with_limits(setup.x_dot, setup.v_ref, setup.mu);
    assert_eq!(limited.binding, "|F_t| < mu N");
    assert!(limited.level < lfbc.region().level);
}

fn sweep_with(
    scenario: &str,
    x: &str,
    y: &str,
    criterion: Criterion,
) -> anyhow::Result<SweepResult> {
    try_sweep(scenario, None, x, y, (0, 1), criterion)
}

const FLAT: &str = r#"
title = "flat, Table 2-1"
preset = "table-2-1"
controller = "TwrBaseline"
[[run]]
name = "flat"
"#;

/// The certified stop is sound and changes nothing else: every point it certifies also
/// converges when run to its tolerance box, and every other point keeps its verdict.
#[test]
fn the_certified_stop_agrees_with_the_full_horizon_run() {
    for controller in ["TwrBaseline", "TwrGainScheduled", "TwrLfbc"] {
        let scenario = FLAT.replace("TwrBaseline", controller);
        let (x, y) = ("theta0_deg:-85:85:7", "theta_dot0:-4:4:3");
        let full = Criterion {
            certified_stop: false,
            ..Criterion::default()
        };
        let plain = sweep_with(&scenario, x, y, full).unwrap().csv;
        let fast = sweep_with(&scenario, x, y, Criterion::default()).unwrap();
        assert!(fast.csv.header.certificate.is_some());
        let mut certified = 0;
        for (a, b) in plain.points.iter().zip(&fast.csv.points) {
            if b.verdict == Verdict::Certified {
                certified += 1;
                assert!(a.verdict.is_converged(), "{controller}: {a:?} vs {b:?}");
                assert!(b.t_end <= a.t_end, "{controller}: {a:?} vs {b:?}");
            } else {
                assert_eq!(a.verdict, b.verdict, "{controller}: {a:?} vs {b:?}");
            }
        }
        assert!(certified >= 10, "{controller}: only {certified} certified");
        // The certificate survives the CSV round trip (the map draws it from there).
        let back: RegionCsv = fast.csv.to_csv().parse().unwrap();
        assert_eq!(back.header, fast.csv.header);
    }
}

/// The speed criterion is stricter: the baseline's slow speed mode (−0.22 ± 0.21j 1/s)
/// leaves points whose pitch has settled still drifting after a big start.
#[test]
fn the_full_criterion_also_asks_for_the_speed() {
    let (x, y) = ("theta0_deg:-60:60:5", "theta_dot0:0:0:1");
    let base = Criterion {
        certified_stop: false,
        ..Criterion::default()
    };
    let pitch = sweep_with(FLAT, x, y, base).unwrap().csv;
    let full = sweep_with(
        FLAT,
        x,
        y,
        Criterion {
            kind: Kind::Full,
            ..base
        },
    )
    .unwrap()
    .csv;
    let count = |c: &RegionCsv| {
        c.points
            .iter()
            .filter(|p| p.verdict == Verdict::Converged)
            .count()
    };
    assert_eq!(count(&pitch), 5);
    assert_eq!(count(&full), 3, "{:?}", full.points);
    assert!(
        full.header
            .criterion
            .to_string()
            .contains("|x_dot - v_ref| < 0.05 m/s")
    );
    // The start (0°, 0) converges under both; --hold 0 judges the last sample only.
    let once = sweep_with(
        FLAT,
        x,
        y,
        Criterion {
            kind: Kind::Full,
            hold: 0.0,
            ..base
        },
    )
    .unwrap()
    .csv;
    let middle = &once.points[2];
    assert_eq!(middle.verdict, Verdict::Converged);
    assert_eq!(middle.t_end, 10.0);
    assert!(
        once.header
            .criterion
            .to_string()
            .contains("at the end of the 10 s horizon")
    );
}

/// Criterion `certified`: only entering the set counts, the rest is undecided; it is
/// refused where no certified set exists.
#[test]
fn the_certified_criterion_decides_by_proof_only() {
    let c = Criterion {
        kind: Kind::Certified,
        horizon: 0.05,
        hold: 0.0,
        ..Criterion::default()
    };
    let r = sweep_with(FLAT, "theta0_deg:0:80:2", "theta_dot0:0:0:1", c)
        .unwrap()
        .csv;
    let verdicts: Vec<Verdict> = r.points.iter().map(|p| p.verdict).collect();
    assert_eq!(verdicts, [Verdict::Certified, Verdict::Undecided]);
    assert_eq!(r.points[0].t_end, 0.0);
    let pd = FLAT.replace("TwrBaseline", "TwrPd");
    let e = sweep_with(&pd, "theta0_deg:0:60:3", "theta_dot0:0:0:1", c).unwrap_err();
    assert!(e.to_string().contains("no certified set"), "{e}");
    let e = sweep_with(FLAT, "v_ref:0:1:2", "theta0:0:0:1", c).unwrap_err();
    assert!(e.to_string().contains("changes the loop"), "{e}");
    // A slope sweep has one set per slope (each slope's own design).
    let slopes = Criterion { horizon: 3.0, ..c };
    let r = sweep_with(FLAT, "slope_deg:-3:3:3", "theta0:0:0:1", slopes)
        .unwrap()
        .csv;
    let verdicts: Vec<Verdict> = r.points.iter().map(|p| p.verdict).collect();
    assert_eq!(verdicts, [Verdict::Certified; 3], "{verdicts:?}");
    assert!(
        r.points[1].t_end == 0.0 && r.points[0].t_end > 0.0,
        "{:?}",
        r.points
    );
}

/// `prove`: the early stop uses the level proven by interval arithmetic, and the map
/// says so (header, criterion text, CSV round trip); without it the header names the
/// sampled estimate. Table 2-1's motors: the torque binds first and the proof reaches
/// the sampled level in a fraction of a second.
#[test]
fn the_proven_stop_names_its_method_and_agrees_with_the_full_run() {
    let scenario = FLAT.replace(
        "controller = \"TwrBaseline\"",
        "controller = \"TwrBaseline\"\ncontroller_parameters = { T_max = 1.911 }",
    );
    let (x, y) = ("theta0_deg:-6:6:5", "theta_dot0:-0.2:0.2:3");
    let proven = Criterion {
        prove: true,
        ..Criterion::default()
    };
    let fast = sweep_with(&scenario, x, y, proven).unwrap().csv;
    let sampled = sweep_with(&scenario, x, y, Criterion::default())
        .unwrap()
        .csv;
    let full = Criterion {
        certified_stop: false,
        ..Criterion::default()
    };
    let plain = sweep_with(&scenario, x, y, full).unwrap().csv;
    let (p, s) = (
        &fast.header.certificate.as_ref().unwrap().certificate,
        &sampled.header.certificate.as_ref().unwrap().certificate,
    );
    assert!(
        matches!(p.method, twr_control::Method::Proven { sampled_level, .. } if sampled_level == s.level)
    );
    assert!(p.level > 0.0 && p.level <= s.level);
    let text = fast.to_csv();
    assert!(text.contains("certificate_method = proven "), "{text}");
    assert!(text.contains("proven by interval arithmetic"));
    assert!(
        fast.header
            .criterion
            .to_string()
            .contains("proven by interval arithmetic")
    );
    assert!(sampled.to_csv().contains("estimated by sampling"));
    let back: RegionCsv = text.parse().unwrap();
    assert_eq!(back.header, fast.header);
    let mut certified = 0;
    for (a, b) in plain.points.iter().zip(&fast.points) {
        if b.verdict == Verdict::Certified {
            certified += 1;
            assert!(a.verdict.is_converged(), "{a:?} vs {b:?}");
        } else {
            assert_eq!(a.verdict, b.verdict, "{a:?} vs {b:?}");
        }
    }
    assert!(certified >= 3, "only {certified} certified");
}
