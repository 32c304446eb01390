//! `twr reproduce` on a coarse grid: every figure of the set is produced, REPORT.md has a
//! row per claim, and the claims that follow from the corrected physics alone come out so.

mod common;

use twr_studies::reproduce::{
    Finding, REGION_FIGURES, ReproduceOptions, criterion_with_horizon, run, variants,
};

#[test]
fn reproduce_writes_every_figure_and_the_claims_table() {
    let out = tempfile::tempdir().unwrap();
    let result = run(&ReproduceOptions {
        out: out.path().to_path_buf(),
        fmu_dir: common::fmu_dir().to_path_buf(),
        grid: 4,
        criterion: criterion_with_horizon(6.0),
        headline: None,
        threads: Some(2),
        seeds: 2,
    })
    .unwrap();
    // Two odd resolutions (0 on the grid), two horizons, two criteria.
    let o = ReproduceOptions {
        out: out.path().to_path_buf(),
        fmu_dir: common::fmu_dir().to_path_buf(),
        grid: 4,
        criterion: criterion_with_horizon(6.0),
        headline: None,
        threads: None,
        seeds: 2,
    };
    let v = variants(&o);
    assert_eq!(v.len(), 8);
    assert!(v.iter().all(|v| v.grid % 2 == 1));
    for variant in &v[1..] {
        let dir = out.path().join("regions/variants").join(variant.slug());
        assert!(dir.join("fig-3-5a.csv").is_file(), "{}", dir.display());
    }
    let report = &result.report;
    assert_eq!(
        *report,
        std::fs::read_to_string(out.path().join("REPORT.md")).unwrap()
    );
    for fig in ["3-5", "5-4", "5-5", "5-6", "5-7", "5-10", "5-14"] {
        assert!(
            report.contains(&format!("Fig. {fig}")),
            "Fig. {fig} missing"
        );
    }
    for fig in REGION_FIGURES {
        for ext in ["csv", "png", "svg"] {
            let path = out.path().join("regions").join(format!("{}.{ext}", fig.id));
            assert!(path.is_file(), "{} missing", path.display());
        }
    }
    for stem in ["ch4-lfbc", "ch5-gain-scheduled", "ch6-bump"] {
        assert!(out.path().join(format!("transients/{stem}.png")).is_file());
    }
    let rows: Vec<&str> = report
        .lines()
        .filter(|l| {
            l.starts_with("| ")
                && (l.contains("**agrees**")
                    || l.contains("**refuted**")
                    || l.contains("**not provable as stated**"))
        })
        .collect();
    // Every table row has its columns: no unescaped `|` inside a cell.
    for line in report.lines().filter(|l| l.starts_with("| ")) {
        let header_cells = if line.starts_with("| [fig") { 10 } else { 9 };
        let cells = line.replace("\\|", "").matches('|').count();
        if line.starts_with("| [fig") || rows.contains(&line) {
            assert_eq!(cells, header_cells, "{line}");
        }
    }
    let claims = &result.claims;
    assert_eq!(rows.len(), claims.len());
    assert!(claims.len() >= 12, "{} claims", claims.len());
    let finding = |needle: &str| {
        claims
            .iter()
            .find(|c| c.claim.contains(needle))
            .unwrap_or_else(|| panic!("no claim containing {needle:?}"))
            .finding
    };
    // Facts of the corrected model, independent of the grid.
    assert_eq!(finding("10-30° ramps"), Finding::Refuted);
    assert_eq!(finding("(M + m)"), Finding::Refuted);
    assert_eq!(finding("A[3,2]"), Finding::Refuted);
    assert_eq!(finding("printed gains"), Finding::Agrees);
    assert_eq!(finding("recovers from 57°"), Finding::Agrees);
    // The guarantee on uneven terrain is false read strictly: marked so, with what holds.
    assert_eq!(
        finding("guarantees stability on uneven terrain"),
        Finding::NotProvable
    );
    // Region claims state their criterion and whether every variant agrees.
    let row = claims
        .iter()
        .find(|c| c.claim.contains("stability region is small"))
        .unwrap();
    assert!(
        row.criterion.starts_with("full: Definition 2"),
        "{}",
        row.criterion
    );
    assert!(
        row.robust.starts_with("**robust**") || row.robust.starts_with("no: depends on"),
        "{}",
        row.robust
    );
    assert!(report.contains("verdicts are robust"));

    // Chapter 7: a row per observation with its rate over the seeds, the figures of Figs
    // 7-8 to 7-20 and the chapter-4 maps on both loops.
    assert_eq!(
        result.chapter7.len(),
        twr_studies::chapter7::OBSERVATIONS.len()
    );
    for c in &result.chapter7 {
        assert_eq!(c.platform.len(), 2, "{}", c.observation.run);
        assert!(
            report.contains(c.observation.thesis),
            "{}",
            c.observation.thesis
        );
        for v in std::iter::once(&c.ideal).chain(&c.platform) {
            assert!(
                !matches!(
                    v,
                    twr_studies::metrics::Verdict::Failed(_)
                        | twr_studies::metrics::Verdict::Infeasible(_)
                ),
                "{}: {v}",
                c.observation.run
            );
        }
        let (rate, (lo, hi)) = c.rate();
        assert!(lo <= rate && rate <= hi, "{}", c.observation.run);
    }
    // The hardware decides Fig. 7-10's fall: the ideal loop holds 10°, the platform not.
    let ten = result
        .chapter7
        .iter()
        .find(|c| c.observation.run == "ch7-baseline-10deg")
        .unwrap();
    assert!(!ten.ideal_agrees() && ten.platform_agrees());
    assert!(report.contains("rate over 2 seeds"));
    for stem in [
        "fig-7-8-9",
        "fig-7-10",
        "fig-7-11-13",
        "table-7-1",
        "fig-7-20",
    ] {
        assert!(
            out.path().join(format!("transients/{stem}.png")).is_file(),
            "{stem}"
        );
    }
    for map in ["baseline", "lfbc"] {
        for loop_name in ["ideal", "platform"] {
            let stem = format!("regions/ch7-region-{map}-{loop_name}");
            assert!(out.path().join(format!("{stem}.png")).is_file(), "{stem}");
            assert!(report.contains(&format!("{stem}.csv")), "{stem}");
        }
    }
}
