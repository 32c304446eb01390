//! `twr verify`'s engine and command line: cases are pure functions of (seed, number),
//! law-file expressions read variables by name, bad law files are refused with the law
//! and the variable named, and a failing law is shrunk to its cause with reproduction
//! lines that reproduce it; the mutants of the plant are each caught by their law
//! ([`mutants`]). (Every packed FMU against its law file: tools/test; FMUs written in C:
//! tests/test_verify_c.py.)

#[path = "../../tests/integration/tests/common/mod.rs"]
mod common;
// One test binary for both (each test binary links the whole tools library).
#[path = "verify/mutants.rs"]
mod mutants;

use std::path::{Path, PathBuf};
use std::process::Command;

use twr_verify::case::Case;
use twr_verify::law_file::LawFile;
use twr_verify::laws::{Expr, UserLaw};
use twr_verify::random::Setting;
use twr_verify::setup::Setup;

fn plant() -> PathBuf {
    common::fmu_dir().join("TwrPlant.fmu")
}

fn law_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../modelDescription/laws")
        .join(name)
}

fn setup_with(laws: &str) -> Setup {
    let file: LawFile = toml::from_str(laws).unwrap();
    Setup::new(twr_import::open(&plant()).unwrap(), &file, 7).unwrap()
}

#[test]
fn cases_are_pure_functions_of_seed_and_number() {
    let setup = setup_with("[experiment]\nvary = \"all\"\n");
    let a: Vec<Case> = (0..6).map(|i| setup.case(7, i)).collect();
    let b: Vec<Case> = (0..6).rev().map(|i| setup.case(7, i)).collect();
    assert_eq!(a, b.into_iter().rev().collect::<Vec<_>>());
    // Case 0 is the FMU's defaults; the others change something.
    assert!(a[0].params.is_empty());
    assert!(a[0].inputs.iter().all(|s| s.pieces.len() == 1));
    assert!(a[1..].iter().any(|c| !c.params.is_empty()));
    let other = setup.case(8, 3);
    assert_ne!(other, a[3], "another seed, other cases");
    // Every changed parameter is one that varies, inside its range.
    for case in &a {
        for &(v, value) in &case.params {
            let (min, max) = setup.bounds(v);
            let x = value.as_f64();
            assert!(
                x >= min && x <= max,
                "{} = {x} outside [{min}, {max}]",
                setup.md.variables[v].name
            );
        }
    }
}

#[test]
fn expressions_read_variables_by_name_even_where_exmex_has_a_constant() {
    let setup = setup_with("");
    // `E` is the plant's energy here, not Euler's number; `t` is the time.
    let e = Expr::compile("E + 2*T - t + abs(-theta)", setup.scope(), "test").unwrap();
    let mut row = vec![0.0; setup.recorded.variables.len()];
    let pos = |name: &str| {
        setup.position[&setup
            .md
            .variables
            .iter()
            .position(|v| v.name == name)
            .unwrap()]
    };
    row[pos("E")] = 10.0;
    row[pos("T")] = 0.5;
    row[pos("theta")] = -0.25;
    assert_eq!(e.eval(&row, 3.0), 10.0 + 1.0 - 3.0 + 0.25);
    let err = Expr::compile("E + speed", setup.scope(), "law `x`")
        .unwrap_err()
        .to_string();
    assert!(err.contains("law `x`") && err.contains("speed"), "{err}");
}

#[test]
fn bad_law_files_are_refused_naming_the_law_and_the_variable() {
    let setup = setup_with("");
    let compile = |law: &str| {
        let file: LawFile = toml::from_str(&format!("[[law]]\n{law}")).unwrap();
        UserLaw::compile(&file.laws[0], setup.scope())
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    for (law, expected) in [
        (
            "name = \"a\"\nconserved = \"Energy\"\ntolerance = 1",
            "no variable `Energy`",
        ),
        (
            "name = \"b\"\nconserved = \"E\"\nbound = \"E\"\nmax = 1\ntolerance = 1",
            "exactly one of",
        ),
        (
            "name = \"c\"\nconserved = \"E\"\nrate = \"P_motor\"\ntolerance = 1",
            "`rate` belongs to a `balance`",
        ),
        (
            "name = \"d\"\nconserved = \"E\"\nwhen = { x = 0 }\ntolerance = 1",
            "`when` holds inputs and parameters; `x` is output",
        ),
        (
            "name = \"e\"\nconserved = \"E\"\ntolerance = -1",
            "tolerance",
        ),
        (
            "name = \"f\"\nbound = \"E\"\ntolerance = 0",
            "needs `min` or `max`",
        ),
    ] {
        let err = compile(law);
        assert!(err.contains(expected), "{law}: {err}");
    }
    let file: LawFile = toml::from_str("[parameters]\nM = [-1.0, 2.0]\n").unwrap();
    let err = Setup::new(twr_import::open(&plant()).unwrap(), &file, 1)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("M = [-1, 2] leaves the declared range"),
        "{err}"
    );
    assert!(
        toml::from_str::<LawFile>("[experiment]\nsteps = 3\n").is_err(),
        "unknown keys are refused"
    );
}

fn twr(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_twr"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A law file stating a wrong PD law (the sign of the damping term): the failure must
/// shrink to the one input that shows it, over one step, with every parameter at its
/// default.
#[test]
fn a_failing_law_is_shrunk_to_its_cause_and_its_reproduction_reproduces_it() {
    let dir = tempfile::tempdir().unwrap();
    let wrong = dir.path().join("wrong.toml");
    let text = std::fs::read_to_string(law_file("TwrPd.toml")).unwrap();
    let mutated = text.replace("+ kd*theta_dot", "- kd*theta_dot");
    assert_ne!(text, mutated);
    std::fs::write(&wrong, mutated).unwrap();
    let fmu = common::fmu_dir().join("TwrPd.fmu");
    let junit = dir.path().join("report.xml");
    let (fmu_s, wrong_s, junit_s) = (
        fmu.to_str().unwrap(),
        wrong.to_str().unwrap(),
        junit.to_str().unwrap(),
    );
    let (code, out, err) = twr(&[
        "verify", fmu_s, "--laws", wrong_s, "--cases", "6", "--junit", junit_s,
    ]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.is_empty(),
        "a failed law is a result, not an error: {err}"
    );
    let block: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.contains("FAIL pd-law"))
        .collect();
    assert!(!block.is_empty(), "{out}");
    let find = |prefix: &str| {
        block
            .iter()
            .map(|l| l.trim())
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` in\n{out}"))
            .to_owned()
    };
    assert_eq!(find("parameters:"), "parameters: all at their defaults");
    let inputs = find("inputs:");
    assert!(
        inputs.contains("theta = 0 (constant)") && !inputs.contains("theta_dot = 0 (constant)"),
        "{inputs}"
    );
    assert_eq!(find("horizon:"), "horizon: 0.01 s (1 step of 0.01 s)");
    // Every other law of the file holds.
    assert_eq!(out.matches("FAIL").count(), 2, "{out}"); // the law and the summary line
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("failures=\"1\"") && xml.contains("<failure message=\"T - (abs(T_e"),
        "{xml}"
    );

    // The printed `twr verify ... --only` line gives the same failure and shrunk case.
    let line = find("reproduce:");
    let args: Vec<&str> = line
        .trim_start_matches("reproduce: twr ")
        .split(' ')
        .collect();
    let (code2, again, _) = twr(&args);
    assert_eq!(code2, 1);
    let shrunk = |text: &str| {
        text.lines()
            .skip_while(|l| !l.contains("shrunk case"))
            .take(4)
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(shrunk(&again), shrunk(&out));
    // The `twr simulate` line runs the shrunk case.
    let sim = find("simulate:");
    let out_csv = dir.path().join("run.csv");
    let mut args: Vec<&str> = sim
        .trim_start_matches("simulate:  twr ")
        .split(' ')
        .collect();
    args.extend(["-o", out_csv.to_str().unwrap()]);
    let (code3, _, err3) = twr(&args);
    assert_eq!(code3, 0, "{sim}: {err3}");
    assert!(std::fs::read_to_string(&out_csv).unwrap().lines().count() >= 2);
}

#[test]
fn unknown_laws_and_files_are_errors() {
    let fmu = plant();
    let (code, _, err) = twr(&["verify", fmu.to_str().unwrap(), "--only", "determinsm"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--only determinsm: no such law") && err.contains("determinism"),
        "{err}"
    );
    let (code, _, err) = twr(&[
        "verify",
        fmu.to_str().unwrap(),
        "--laws",
        "/nonexistent.toml",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("cannot read the law file /nonexistent.toml"),
        "{err}"
    );
}

#[test]
fn value_types_follow_the_variable() {
    assert_eq!(Setting::Integer(3).like(-2.6), Setting::Integer(-3));
    assert_eq!(Setting::Boolean(false).like(1.0), Setting::Boolean(true));
    assert_eq!(Setting::Real(0.0).like(-0.5).as_f64(), -0.5);
}
