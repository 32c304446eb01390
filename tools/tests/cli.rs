//! The `twr` binary end to end: `pack` into a directory, then `simulate` the archive with
//! start values and an input file.

use std::process::Command;

fn twr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_twr"))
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
