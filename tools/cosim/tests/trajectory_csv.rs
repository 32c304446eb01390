//! The result CSV: quoted header exactly as named, time first, Booleans 0/1, numbers that
//! read back to the same bits.

use twr_cosim::EndReason;
use twr_cosim::Trajectory;

fn sample() -> Trajectory {
    Trajectory::from_rows(
        ["time", "x", "der(x)", "fallen"].map(String::from).to_vec(),
        &[
            vec![0.0, 0.1, 1.0 / 3.0, 0.0],
            vec![0.01, -1e-300, 6.02214076e23, 1.0],
        ],
        EndReason::Terminated { time: 0.01 },
        Vec::new(),
    )
}

#[test]
fn writes_a_header_and_exact_numbers() {
    let mut out = Vec::new();
    sample().write_csv(&mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(r#""time","x","der(x)","fallen""#));
    assert_eq!(lines.next(), Some("0,0.1,0.3333333333333333,0"));
    assert_eq!(lines.next(), Some("0.01,-1e-300,6.02214076e23,1"));
    assert_eq!(lines.next(), None);
}

#[test]
fn csv_reads_back_bit_for_bit() {
    let trajectory = sample();
    let mut out = Vec::new();
    trajectory.write_csv(&mut out).unwrap();
    let mut reader = csv::Reader::from_reader(out.as_slice());
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, trajectory.names);
    for (record, row) in reader.records().zip(trajectory.rows()) {
        let values: Vec<f64> = record.unwrap().iter().map(|f| f.parse().unwrap()).collect();
        let bits: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
        let expected: Vec<u64> = row.iter().map(|v| v.to_bits()).collect();
        assert_eq!(bits, expected);
    }
}

#[test]
fn columns_and_steps() {
    let trajectory = sample();
    assert_eq!(trajectory.column("fallen").unwrap(), [0.0, 1.0]);
    assert!(trajectory.column("y").is_none());
    assert_eq!(trajectory.steps(), 1);
    assert_eq!(
        trajectory.ended.to_string(),
        "the FMU terminated the simulation at t = 0.01 s"
    );
}

#[test]
fn writes_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.csv");
    sample().write_csv_file(&path).unwrap();
    assert!(
        std::fs::read_to_string(&path)
            .unwrap()
            .starts_with("\"time\"")
    );
    // Missing folders are created; a file where a folder should be is an error.
    sample()
        .write_csv_file(&dir.path().join("new/dir.csv"))
        .unwrap();
    let err = sample()
        .write_csv_file(&dir.path().join("out.csv/below.csv"))
        .unwrap_err();
    assert!(format!("{err:#}").contains("cannot create"));
}
