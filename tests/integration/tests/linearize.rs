//! `twr linearize` against the analytic linearization of twr-model: TwrPlant at slope
//! equilibria (Model Exchange, directional derivatives and central differences), the
//! corrected (2.21) on flat ground, a controller (Co-Simulation only: D), and the errors.

mod common;

use twr_cosim::linearize::{LinearizeOptions, Method, OperatingPoint, linearize};
use twr_model::{Params, horizontal_closed_form, linearize as analytic};

fn plant() -> twr_import::OpenedFmu {
    twr_import::open(&common::fmu_dir().join("TwrPlant.fmu")).unwrap()
}

fn options(
    sets: &[(&str, String)],
    at: OperatingPoint,
    finite_differences: bool,
) -> LinearizeOptions {
    LinearizeOptions {
        start_values: sets
            .iter()
            .map(|(n, v)| (n.to_string(), v.clone()))
            .collect(),
        at,
        finite_differences,
    }
}

/// The FMU's A, B in (x_dot, theta, theta_dot) against twr-model's analytic ones (its
/// state is [∫(ẋ − v), ẋ − v, θ − θ_e, θ̇]: rows and columns 1..4), relative to each row.
fn assert_matches_analytic(p: &Params, preset: &str, slope: f64, finite_differences: bool) -> f64 {
    let sets = [
        ("preset", preset.to_owned()),
        ("terrain", "incline".to_owned()),
        ("slope", format!("{slope:?}")),
    ];
    let lin = linearize(
        &plant(),
        &options(&sets, OperatingPoint::Equilibrium, finite_differences),
    )
    .unwrap();
    let expected = analytic(p, slope, 0.0).unwrap();
    let at = |name: &str| lin.states.iter().position(|s| s == name).unwrap();
    let names = ["x_dot", "theta", "theta_dot"];
    assert!((lin.x[at("theta")] - expected.point.theta_e).abs() < 1e-12);
    assert!(
        (lin.u[0] - expected.point.torque_e).abs() < 1e-9 * expected.point.torque_e.abs().max(1.0)
    );
    let mut worst = 0f64;
    for (r, row) in names.iter().enumerate() {
        let scale = (1..4).fold(expected.B[r + 1].abs(), |m, c| {
            m.max(expected.A[(r + 1, c)].abs())
        });
        for (c, col) in names.iter().enumerate() {
            let e = (lin.A[at(row)][at(col)] - expected.A[(r + 1, c + 1)]).abs() / scale;
            worst = worst.max(e);
        }
        worst = worst.max((lin.B[at(row)][0] - expected.B[r + 1]).abs() / scale);
    }
    // x does not enter the dynamics on a plane; phi never does.
    for row in 0..5 {
        assert_eq!(lin.A[row][at("x")], 0.0);
        assert_eq!(lin.A[row][at("phi")], 0.0);
    }
    worst
}

#[test]
fn the_plant_at_slope_equilibria_is_the_analytic_linearization() {
    let mut worst_exact = 0f64;
    let mut worst_differences = 0f64;
    for (preset, p, slopes) in [
        ("table-2-1", Params::table_2_1(), &[0.0, 0.05, -0.1][..]),
        ("chapter-4", Params::chapter_4(), &[0.1745, -0.3, 0.5][..]),
    ] {
        for &slope in slopes {
            worst_exact = worst_exact.max(assert_matches_analytic(&p, preset, slope, false));
            worst_differences =
                worst_differences.max(assert_matches_analytic(&p, preset, slope, true));
        }
    }
    eprintln!(
        "twr linearize vs analytic: directional derivatives {worst_exact:.1e}, central differences {worst_differences:.1e}"
    );
    assert!(worst_exact < 1e-12, "{worst_exact:e}");
    assert!(worst_differences < 1e-6, "{worst_differences:e}");
}

#[test]
fn on_flat_ground_it_is_the_corrected_2_21() {
    let lin = linearize(
        &plant(),
        &options(
            &[("preset", "table-2-1".into())],
            OperatingPoint::Start,
            false,
        ),
    )
    .unwrap();
    assert_eq!(lin.method, Method::DirectionalDerivatives);
    let (a, b) = horizontal_closed_form(&Params::table_2_1());
    // (x_dot, theta, theta_dot) are rows/columns 1, 2, 3 of both.
    for r in 1..4 {
        for c in 1..4 {
            assert!(
                (lin.A[r][c] - a[(r, c)]).abs() < 1e-12,
                "A[{r}][{c}] {} vs {}",
                lin.A[r][c],
                a[(r, c)]
            );
        }
        assert!((lin.B[r][0] - b[r]).abs() < 1e-12);
    }
    // MODEL.md's numbers.
    assert!((lin.A[3][2] - 17.926669).abs() < 5e-7);
    assert!((lin.B[3][0] + 1.946046).abs() < 5e-7);
    let text = lin.to_text();
    assert!(
        text.contains("A = d(der)/dx") && text.contains("theta_dot"),
        "{text}"
    );
}

#[test]
fn a_state_away_from_equilibrium_and_the_outputs() {
    let sets = [
        ("preset", "chapter-4".to_owned()),
        ("terrain", "bump".to_owned()),
    ];
    let at = OperatingPoint::State(vec![
        ("x".into(), 1.6),
        ("x_dot".into(), 0.8),
        ("theta".into(), 0.2),
    ]);
    let exact = linearize(&plant(), &options(&sets, at.clone(), false)).unwrap();
    let numeric = linearize(&plant(), &options(&sets, at, true)).unwrap();
    assert_eq!(exact.x, numeric.x);
    let pairs = [
        (&exact.A, &numeric.A),
        (&exact.B, &numeric.B),
        (&exact.C, &numeric.C),
        (&exact.D, &numeric.D),
    ];
    for (e, n) in pairs {
        for (re, rn) in e.iter().zip(n) {
            let scale = re.iter().fold(1e-3f64, |m, v| m.max(v.abs()));
            for (a, b) in re.iter().zip(rn) {
                assert!((a - b).abs() < 1e-6 * scale, "{a} vs {b}");
            }
        }
    }
    // On the bump x enters the dynamics.
    assert!(exact.A[1][0] != 0.0);
    let dir = tempfile::tempdir().unwrap();
    let files = exact.write_csv(dir.path()).unwrap();
    assert_eq!(files.len(), 4);
    let a = std::fs::read_to_string(&files[0]).unwrap();
    assert!(a.starts_with(",x,x_dot,theta,theta_dot,phi\nx,"), "{a}");
    let json: serde_json::Value = serde_json::from_str(&exact.to_json()).unwrap();
    assert_eq!(json["states"][2], "theta");
}

#[test]
fn a_controller_gives_d_and_errors_are_clear() {
    let baseline = twr_import::open(&common::fmu_dir().join("TwrBaseline.fmu")).unwrap();
    let lin = linearize(&baseline, &options(&[], OperatingPoint::Start, false)).unwrap();
    assert_eq!(
        (lin.interface, lin.method),
        ("CoSimulation", Method::DirectionalDerivatives)
    );
    assert!(lin.states.is_empty() && lin.A.is_empty());
    let t = lin.outputs.iter().position(|o| o == "T").unwrap();
    let theta = lin.inputs.iter().position(|i| i == "theta").unwrap();
    assert!(
        lin.D[t][theta] > 0.0,
        "leaning forward, the LQR drives forward"
    );
    // D = -K (with +K2 on v_ref) by differences too.
    let numeric = linearize(&baseline, &options(&[], OperatingPoint::Start, true)).unwrap();
    for (a, b) in lin.D[t].iter().zip(&numeric.D[t]) {
        assert!((a - b).abs() < 1e-6 * a.abs().max(1.0), "{a} vs {b}");
    }
    // The LFBC on a slope (its construction moves with alpha): exact = differences.
    let lfbc = twr_import::open(&common::fmu_dir().join("TwrLfbc.fmu")).unwrap();
    let sets = [("alpha", "0.05".to_owned()), ("theta", "0.1".to_owned())];
    let exact = linearize(&lfbc, &options(&sets, OperatingPoint::Start, false)).unwrap();
    let numeric = linearize(&lfbc, &options(&sets, OperatingPoint::Start, true)).unwrap();
    assert_eq!(exact.method, Method::DirectionalDerivatives);
    for (re, rn) in exact.D.iter().zip(&numeric.D) {
        for (a, b) in re.iter().zip(rn) {
            assert!((a - b).abs() < 1e-6 * a.abs().max(1.0), "{a} vs {b}");
        }
    }
    let err = linearize(&baseline, &options(&[], OperatingPoint::Equilibrium, false)).unwrap_err();
    assert!(
        format!("{err:#}").contains("no continuous states")
            || format!("{err:#}").contains("has none"),
        "{err:#}"
    );
    let err = linearize(
        &plant(),
        &options(&[], OperatingPoint::State(vec![("M".into(), 1.0)]), false),
    )
    .unwrap_err();
    assert!(
        format!("{err:#}").contains("not a continuous state"),
        "{err:#}"
    );
    assert!("x=nan".parse::<OperatingPoint>().is_err());
    assert!("theta".parse::<OperatingPoint>().is_err());
}

#[test]
fn the_fmi3_twin_linearizes_to_the_same_bits_and_its_derivatives_pass_the_spot_check() {
    let fmi3 =
        twr_import::open(&twr_pack::registry::fmi3_dir(common::fmu_dir()).join("TwrPlant.fmu"))
            .unwrap();
    let sets = [
        ("preset", "chapter-4".to_owned()),
        ("terrain", "incline".to_owned()),
        ("slope", "0.1".to_owned()),
    ];
    let two = linearize(
        &plant(),
        &options(&sets, OperatingPoint::Equilibrium, false),
    )
    .unwrap();
    let three = linearize(&fmi3, &options(&sets, OperatingPoint::Equilibrium, false)).unwrap();
    assert_eq!(
        (two.fmi_version.as_str(), three.fmi_version.as_str()),
        ("2.0", "3.0")
    );
    assert_eq!(
        (&two.x, &two.u, &two.A, &two.B),
        (&three.x, &three.u, &three.A, &three.B)
    );
    assert!(three.to_text().contains("fmi3GetDirectionalDerivative"));
    // Exact derivatives agree with differences: no warning.
    assert!(
        two.warnings.is_empty() && three.warnings.is_empty(),
        "{:?}",
        three.warnings
    );
    // At the equilibrium every derivative vanishes in its own units.
    assert!(
        three.x_dot.iter().all(|d| d.abs() < 1e-9),
        "{:?}",
        three.x_dot
    );
}
