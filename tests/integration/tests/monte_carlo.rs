//! Monte Carlo studies over the IMU's noise seeds: a run with the robot's hardware, a
//! `seeds:N:SEED` dimension, the success rate over it with its Wilson interval. Each
//! point is a pure function of its index (a chunk computed alone equals the same points
//! of the whole), a seed decides its noise (two seeds give two runs), and a study
//! without the hardware refuses the dimension.

mod common;

use common::fmu_dir;
use twr_studies::platform::HardwareFmus;
use twr_studies::region::{Criterion, Grid, Study, Verdict, Z95, success_rates};
use twr_studies::scenario::ScenarioFile;

/// The baseline on flat ground through the hardware: Table 2-1's drive (5 A, gear 1:
/// 1.911 N m in all) and a noisy IMU, so that a large start falls and a small one holds.
const PLATFORM: &str = r#"
title = "baseline on the platform"
preset = "table-2-1"
controller = "TwrBaseline"
[imu]
pitch_noise_density = 2e-3
[[run]]
name = "platform"
[[run]]
name = "ideal"
hardware = false
"#;

fn study<'a>(
    run: &str,
    dims: &[&str],
    fmus: &'a (twr_import::OpenedFmu, twr_import::OpenedFmu, HardwareFmus),
) -> Study<'a> {
    let file = ScenarioFile::parse(PLATFORM).unwrap();
    let run = twr_studies::region::select_run(&file, Some(run)).unwrap();
    Study {
        run,
        plant: &fmus.0,
        controller: &fmus.1,
        hardware: Some(&fmus.2),
        grid: Grid::parse(dims).unwrap(),
        criterion: Criterion {
            horizon: 3.0,
            certified_stop: false,
            ..Criterion::default()
        },
    }
}

#[test]
fn a_study_over_noise_seeds_gives_rates_with_intervals_and_is_reproducible() {
    let open = |id: &str| twr_import::open(&fmu_dir().join(format!("{id}.fmu"))).unwrap();
    let fmus = (
        open("TwrPlant"),
        open("TwrBaseline"),
        HardwareFmus::open(fmu_dir()).unwrap(),
    );
    let s = study("platform", &["theta0_deg:1:40:3", "seeds:6:1"], &fmus);
    let setup = s.setup().unwrap();
    let all = s.evaluate(&setup, 0..18, Some(2), None).unwrap();
    // A chunk alone: the same verdicts and instants, bit for bit.
    let part = s.evaluate(&setup, 7..13, Some(1), None).unwrap();
    assert_eq!(part.verdicts, all.verdicts[7..13]);
    let bits = |t: &[f64]| t.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&part.t_end), bits(&all.t_end[7..13]));
    let rates = success_rates(&s.grid, &all.verdicts, Z95).unwrap();
    assert_eq!(rates.len(), 3);
    for r in &rates {
        assert_eq!(r.n, 6);
        assert!(r.low <= r.rate() && r.rate() <= r.high, "{r:?}");
    }
    // 1° holds on every seed; 40° is beyond the drive's 1.911 N m on every seed.
    assert_eq!(rates[0].successes, 6, "{rates:?}");
    assert_eq!(rates[2].successes, 0, "{rates:?}");
    assert!(rates[0].low > 0.5 && rates[2].high < 0.5, "{rates:?}");
    // The seeds decide the noise: at 1° every run converges, at other instants.
    let t: Vec<u64> = bits(
        &all.t_end[0..18]
            .iter()
            .step_by(3)
            .copied()
            .collect::<Vec<_>>(),
    );
    let mut distinct = t.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(distinct.len() > 1, "six seeds, one trajectory: {t:?}");
    assert!(all.verdicts.iter().all(|v| *v != Verdict::Infeasible));
    eprintln!(
        "baseline on the platform, 3 s: {}",
        rates
            .iter()
            .map(|r| format!("{}/{} [{:.2}, {:.2}]", r.successes, r.n, r.low, r.high))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // Without the hardware there is no noise to sample.
    let ideal = study("ideal", &["theta0_deg:1:40:3", "seeds:6:1"], &fmus);
    let e = ideal.setup().err().expect("refused").to_string();
    assert!(e.contains("seeds"), "{e}");
}
