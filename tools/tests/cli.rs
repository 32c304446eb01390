//! The `twr` binary end to end: `pack` into a directory, then `simulate` the archive with
//! start values and an input file.

use std::process::Command;

fn twr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_twr"))
}

/// The FMUs of this test's profile packed with `twr pack -o` into `<temp>/fmu`.
fn packed() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fmu");
    let profile = twr_import::built::current_profile();
    let pack = twr()
        .args(["pack", "--profile", profile, "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        pack.status.success(),
        "{}",
        String::from_utf8_lossy(&pack.stderr)
    );
    (dir, out)
}

#[test]
fn pack_then_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fmu");
    let pack = twr()
        // The libraries of this test's own profile (debug or release).
        .args([
            "pack",
            "--profile",
            twr_import::built::current_profile(),
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&pack.stdout);
    assert!(
        pack.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&pack.stderr)
    );
    let fmu = out.join("TwrPlant.fmu");
    assert!(
        stdout.contains(&format!("packed {}", fmu.display())),
        "{stdout}"
    );

    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,T\n0,0\n0.5,1\n1,1\n").unwrap();
    let csv = dir.path().join("out.csv");
    let run = twr()
        .arg("simulate")
        .arg(&fmu)
        .args([
            "--stop",
            "1",
            "--step",
            "0.01",
            "--set",
            "theta0=0.01",
            "--set",
        ])
        .arg("terrain=wavy")
        .arg("--input")
        .arg(&input)
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(
        stdout.trim(),
        format!(
            "TwrPlant: 100 steps to t = 1 s, reached the stop time; wrote {}",
            csv.display()
        )
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("\"time\",\"x\","), "{text}");
    assert_eq!(text.lines().count(), 102);

    let bad = twr()
        .arg("simulate")
        .arg(&fmu)
        .args(["--set", "terrain=hilly"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.starts_with("twr: error:") && stderr.contains("flat, incline, bump"),
        "{stderr}"
    );
}

/// `NAME_deg=VALUE` on the command line is VALUE degrees in radians (as in scenario
/// files), and `-o` is `--out`.
#[test]
fn degrees_and_short_out_on_the_command_line() {
    let (dir, out) = packed();
    let fmu = out.join("TwrPlant.fmu");
    let run = |set: &str, csv: &str| {
        let path = dir.path().join(csv);
        let r = twr()
            .arg("simulate")
            .arg(&fmu)
            .args(["--stop", "0.2", "--step", "0.01", "--set", set, "-o"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        std::fs::read_to_string(path).unwrap()
    };
    let radians = format!("theta0={:?}", 5f64.to_radians());
    assert_eq!(run("theta0_deg=5", "deg.csv"), run(&radians, "rad.csv"));
    let bad = twr()
        .arg("simulate")
        .arg(&fmu)
        .args(["--set", "theta0_deg=five"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("a value in degrees must be a number"));
}

/// A misspelt variable, axis, run or controller name gets the closest real one.
#[test]
fn misspelt_names_get_a_did_you_mean() {
    let (dir, out) = packed();
    let refused = |args: &[&str]| {
        let r = twr().args(args).output().unwrap();
        assert!(!r.status.success(), "{args:?} succeeded");
        // `twr run` reports a failed run in its summary (stdout).
        format!(
            "{}{}",
            String::from_utf8_lossy(&r.stdout),
            String::from_utf8_lossy(&r.stderr)
        )
    };
    let plant = out.join("TwrPlant.fmu");
    let plant = plant.to_str().unwrap();
    let e = refused(&["simulate", plant, "--set", "thetta0=0.1"]);
    assert!(
        e.contains("no variable \"thetta0\" (did you mean \"theta0\"?)"),
        "{e}"
    );

    let scenarios = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/ch4-baseline.toml");
    let fmu_dir = out.to_str().unwrap();
    let region = |x: &str, run: &str| {
        refused(&[
            "region",
            scenarios,
            "--fmu-dir",
            fmu_dir,
            "--x",
            x,
            "--y",
            "theta_dot0:-1:1:2",
            "--run",
            run,
        ])
    };
    let e = region("thetta0_deg:-5:5:2", "ch4-baseline-5deg");
    assert!(
        e.contains("unknown variable thetta0 (did you mean \"theta0\"?)"),
        "{e}"
    );
    let e = region("theta0_deg:-5:5:2", "ch4-baseline-5dg");
    assert!(
        e.contains("no run \"ch4-baseline-5dg\" (did you mean \"ch4-baseline-5deg\"?)"),
        "{e}"
    );

    let scenario = dir.path().join("typo.toml");
    std::fs::write(
        &scenario,
        "title = \"t\"\ndescription = \"d\"\ncontroller = \"TwrLfcb\"\nstop_time = 0.1\n[[run]]\nname = \"r\"\n",
    )
    .unwrap();
    let e = refused(&[
        "run",
        scenario.to_str().unwrap(),
        "--fmu-dir",
        fmu_dir,
        "-o",
        dir.path().join("runs").to_str().unwrap(),
    ]);
    assert!(
        e.contains("no FMU \"TwrLfcb\" (did you mean \"TwrLfbc\"?)"),
        "{e}"
    );
}

/// The rows of the Markdown table a successful `twr ARGS` prints, one per FMU.
fn table_rows(args: &[&str]) -> Vec<String> {
    let out = twr().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| l.starts_with("| Twr"))
        .map(str::to_owned)
        .collect()
}

/// `twr prove` at a tiny budget: one row per loop, each with a sampled and a proven
/// level or the reason there is none; a budget of nothing is refused.
#[test]
fn prove_lists_the_sampled_and_the_proven_level_of_every_loop() {
    let rows = table_rows(&["prove", "--boxes", "300", "--substeps", "32"]);
    assert_eq!(rows.len(), 8, "{rows:?}");
    for row in &rows {
        let cells: Vec<&str> = row.split(" | ").collect();
        assert_eq!(cells.len(), 11, "{row}");
        if row.contains("beyond T_max") {
            assert!(row.starts_with("| TwrGainScheduled | 5 | 1.911"), "{row}");
            continue;
        }
        let (sampled, proven): (f64, f64) = (
            cells[3].split(' ').next().unwrap().parse().unwrap(),
            cells[5].parse().unwrap(),
        );
        assert!(proven > 0.0 && proven <= sampled, "{row}");
    }
    let bad = twr().args(["prove", "--substeps", "0"]).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--substeps 1..4096"));
}

/// `twr crossing` on the coarse grid: a row per law with its crossed starts and
/// certified cells; a speed out of range is refused.
#[test]
fn crossing_lists_both_laws_certified_starts() {
    let rows = table_rows(&["crossing", "--v-ref", "0.5", "--coarse"]);
    assert_eq!(rows.len(), 2, "{rows:?}");
    for (row, id) in rows.iter().zip(["TwrGainScheduled", "TwrLfbc"]) {
        let cells: Vec<&str> = row.split(" | ").collect();
        assert_eq!(cells[0], format!("| {id}"));
        let crossed: usize = cells[2].split(' ').next().unwrap().parse().unwrap();
        assert!(crossed > 0 && cells[2].ends_with("of 153"), "{row}");
        assert!(cells[4].ends_with(" deg"), "{row}");
    }
    let bad = twr().args(["crossing", "--v-ref", "9"]).output().unwrap();
    assert!(!bad.status.success());
}

/// `twr fit` refuses a count of seeds that leaves no rate, and names a missing FMU
/// directory before it runs anything.
#[test]
fn fit_refuses_no_seeds_and_a_missing_fmu_dir() {
    let none = twr()
        .args(["fit", "--seeds", "0", "--fmu-dir", "."])
        .output()
        .unwrap();
    assert!(!none.status.success());
    assert!(String::from_utf8_lossy(&none.stderr).contains("--seeds 0: at least one"));
    let missing = twr()
        .args(["fit", "--seeds", "1", "--fmu-dir", "no/such/dir"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(err.contains("no/such/dir"), "{err}");
}
