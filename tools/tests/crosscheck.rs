//! `twr crosscheck`: the FMI cross-check files (rules v4.1) of the built FMUs, packed here
//! into a temporary directory: layout, limits, header quoting, input signals, and a
//! reference that a second run from the written `_in.csv` and `_ref.opt` reproduces.

use std::path::{Path, PathBuf};
use std::process::Command;

use twr_cosim::EndReason;
use twr_cosim::InputTable;
use twr_cosim::SimulationOptions;
use twr_import::ModelDescription;
use twr_import::built::default_library_dirs;
use twr_pack::crosscheck::{
    Exported, MAX_COLUMNS, MAX_CSV_BYTES, export_dir, input_signal, model_dir, model_version,
};
use twr_pack::registry::{REGISTRY, pack_registered};

/// Packs every built FMU into `dir/fmu`; fails naming the build command when none is.
fn pack_built(dir: &Path) -> PathBuf {
    let out = dir.join("fmu");
    let report = pack_registered(REGISTRY, &default_library_dirs(), &out).expect(
        "build the FMUs first: cargo build -p twr-plant -p twr-baseline -p twr-gain-scheduled \
         -p twr-lfbc -p twr-pd",
    );
    assert!(!report.packed.is_empty());
    out
}

/// The packed FMUs exported into `dir/xc`.
fn exported(dir: &Path) -> (PathBuf, Vec<Exported>) {
    let fmus = pack_built(dir);
    let out = dir.join("xc");
    let exported = export_dir(&fmus, &out).unwrap();
    assert_eq!(
        exported.len(),
        std::fs::read_dir(&fmus)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "fmu")
            })
            .count(),
        "one export per .fmu (the FMI 3.0 ones in fmi3/ are not exported)"
    );
    (out, exported)
}

fn file(e: &Exported, suffix: &str) -> PathBuf {
    e.dir.join(format!("{}{suffix}", e.model_name))
}

/// The quoted names of a CSV header line, unquoted; panics on an unquoted name.
fn header_names(line: &str) -> Vec<String> {
    line.split(',')
        .map(|field| {
            assert!(
                field.len() >= 2 && field.starts_with('"') && field.ends_with('"'),
                "unquoted header field {field:?} in {line:?}"
            );
            field[1..field.len() - 1].to_owned()
        })
        .collect()
}

/// `(header, rows)` of a cross-check CSV.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = header_names(lines.next().expect("a header"));
    let rows: Vec<Vec<f64>> = lines
        .map(|line| {
            let row: Vec<f64> = line
                .split(',')
                .map(|v| v.parse().unwrap_or_else(|_| panic!("{v:?} in {line:?}")))
                .collect();
            assert_eq!(row.len(), header.len(), "{line:?}");
            row
        })
        .collect();
    (header, rows)
}

fn model_description(fmu: &Path) -> ModelDescription {
    twr_import::open(fmu).unwrap().model_description
}

#[test]
fn every_fmu_gets_the_files_the_rules_ask_for() {
    let dir = tempfile::tempdir().unwrap();
    let (out, exported) = exported(dir.path());
    for e in &exported {
        let fmu = file(e, ".fmu");
        let md = model_description(&fmu);
        let opened = twr_import::open(&fmu).unwrap();
        let xml = std::fs::read_to_string(opened.root.join("modelDescription.xml")).unwrap();
        let version = model_version(&xml).unwrap().expect("a version attribute");
        assert_eq!(e.version, version);
        assert_eq!(e.dir, model_dir(&out, &version, &md.model_name));
        assert!(
            e.dir.ends_with(format!(
                "fmus/2.0/cs/linux64/twr-fmi/{version}/{}",
                e.model_name
            )),
            "{}",
            e.dir.display()
        );
        let packed = dir.path().join("fmu").join(format!("{}.fmu", e.model_name));
        assert_eq!(
            std::fs::read(&fmu).unwrap(),
            std::fs::read(&packed).unwrap()
        );

        // _ref.csv: size, columns, quoted names of the model description, time first.
        let ref_csv = file(e, "_ref.csv");
        assert!(std::fs::metadata(&ref_csv).unwrap().len() <= MAX_CSV_BYTES);
        let (header, rows) = read_csv(&ref_csv);
        assert_eq!(header, e.columns);
        assert!(
            header.len() <= MAX_COLUMNS && header.len() >= 2,
            "{header:?}"
        );
        assert_eq!(header[0], "time");
        for name in &header[1..] {
            assert!(md.find(name).is_some(), "{name} is not in the model");
        }
        assert_eq!(rows.len(), e.rows);
        assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]), "time increases");

        // _ref.opt: the four required lines; the reference spans exactly that experiment.
        let opt = std::fs::read_to_string(file(e, "_ref.opt")).unwrap();
        let values: Vec<(String, f64)> = opt
            .lines()
            .map(|line| {
                let (key, value) = line.split_once(", ").expect("KEY, VALUE");
                (key.to_owned(), value.parse().unwrap())
            })
            .collect();
        let keys: Vec<&str> = values.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["StartTime", "StopTime", "StepSize", "RelTol"]);
        let o = e.options;
        assert_eq!(
            values.iter().map(|(_, v)| *v).collect::<Vec<_>>(),
            [o.start_time, o.stop_time, o.step_size, o.rel_tol]
        );
        assert_eq!(rows[0][0], o.start_time);
        let last = rows.last().unwrap()[0];
        assert!((last - o.stop_time).abs() <= 1e-9 * o.step_size, "{last}");
        assert_eq!(
            rows.len() as f64,
            ((o.stop_time - o.start_time) / o.step_size).round() + 1.0
        );

        // _in.csv: exactly the FMU's inputs, in model-description order.
        let inputs: Vec<String> = md
            .variables
            .iter()
            .filter(|v| v.causality == twr_import::model_description::Causality::Input)
            .map(|v| v.name.clone())
            .collect();
        assert_eq!(e.inputs, inputs);
        let in_csv = file(e, "_in.csv");
        if inputs.is_empty() {
            assert!(!in_csv.exists());
        } else {
            assert!(std::fs::metadata(&in_csv).unwrap().len() <= MAX_CSV_BYTES);
            let (header, rows) = read_csv(&in_csv);
            assert_eq!(header[0], "time");
            assert_eq!(header[1..], inputs[..]);
            assert_eq!(rows.len(), e.rows, "one input row per communication point");
            for row in &rows {
                for (name, &value) in header[1..].iter().zip(&row[1..]) {
                    assert_eq!(value, input_signal(name, row[0]), "{name} at {}", row[0]);
                }
            }
        }

        let readme = std::fs::read_to_string(e.dir.join("ReadMe.md")).unwrap();
        assert!(readme.contains("twr crosscheck"), "{readme}");
        assert!(readme.contains(&format!("{}_ref.csv", e.model_name)));
    }
}

#[test]
fn the_reference_is_reproduced_from_the_written_files() {
    let dir = tempfile::tempdir().unwrap();
    let (_, exported) = exported(dir.path());
    for e in &exported {
        let opened = twr_import::open(&file(e, ".fmu")).unwrap();
        let in_csv = file(e, "_in.csv");
        let options = SimulationOptions {
            start_time: Some(e.options.start_time),
            stop_time: Some(e.options.stop_time),
            step_size: Some(e.options.step_size),
            tolerance: Some(e.options.rel_tol),
            input: in_csv
                .exists()
                .then(|| InputTable::from_csv_file(&in_csv).unwrap()),
            ..SimulationOptions::default()
        };
        let run = twr_cosim::simulate(&opened, &options).unwrap();
        assert_eq!(run.ended, EndReason::StopTime, "{}", e.model_name);
        let (header, rows) = read_csv(&file(e, "_ref.csv"));
        assert_eq!(run.len(), rows.len());
        for (c, name) in header.iter().enumerate() {
            let column = run.column(name).unwrap();
            for (i, row) in rows.iter().enumerate() {
                assert_eq!(
                    column[i].to_bits(),
                    row[c].to_bits(),
                    "{} {name} row {i}",
                    e.model_name
                );
            }
        }
    }
}

#[test]
fn the_plant_reference_has_the_chosen_outputs_and_stops_before_the_fall() {
    let dir = tempfile::tempdir().unwrap();
    let (_, exported) = exported(dir.path());
    let plant = exported
        .iter()
        .find(|e| e.model_name == "TwrPlant")
        .expect("TwrPlant is built");
    assert_eq!(
        plant.columns,
        [
            "time",
            "x",
            "x_dot",
            "theta",
            "theta_dot",
            "phi",
            "alpha",
            "E",
            "P_motor",
            "N"
        ]
    );
    assert_eq!(plant.inputs, ["T"]);
    // The open-loop plant falls under T = 2 sin 3t: the 5 s experiment is cut before that.
    let shortened = plant.shortened.expect("the open-loop plant falls");
    assert_eq!(shortened.nominal_stop, 5.0);
    let EndReason::Terminated { time } = shortened.ended else {
        panic!("{:?}", shortened.ended)
    };
    assert!(
        plant.options.stop_time < time && time < 1.0,
        "fell at {time} s"
    );
    assert_eq!(plant.options.stop_time, 0.8);
    assert_eq!(plant.options.step_size, 0.001);
    assert_eq!(plant.options.rel_tol, 1e-8);
    let (_, rows) = read_csv(&file(plant, "_ref.csv"));
    let theta = rows.last().unwrap()[3];
    assert!(
        theta.abs() > 0.5 && theta.abs() < std::f64::consts::FRAC_PI_2,
        "{theta}"
    );
}

#[test]
fn controllers_get_the_measurement_signals() {
    let dir = tempfile::tempdir().unwrap();
    let (_, exported) = exported(dir.path());
    let baseline = exported
        .iter()
        .find(|e| e.model_name == "TwrBaseline")
        .expect("TwrBaseline is built");
    assert_eq!(baseline.inputs, ["x_dot", "theta", "theta_dot", "v_ref"]);
    assert_eq!(baseline.columns, ["time", "T", "speed_error_integral"]);
    assert!(baseline.shortened.is_none());
    // DefaultExperiment: 10 s at 0.001 s, coarsened to 1000 steps.
    assert_eq!(
        (baseline.options.stop_time, baseline.options.step_size),
        (10.0, 0.01)
    );
    assert_eq!(baseline.rows, 1001);
    let (header, rows) = read_csv(&file(baseline, "_in.csv"));
    let row = &rows[50];
    let t = row[0];
    assert_eq!(t, 50.0 * 0.01);
    let value = |name: &str| row[header.iter().position(|h| h == name).unwrap()];
    assert_eq!(value("theta"), 0.1 * (2.0 * t).cos());
    assert_eq!(value("theta_dot"), -0.2 * (2.0 * t).sin());
    assert_eq!(value("x_dot"), 0.2 * t.sin());
    assert_eq!(value("v_ref"), 0.0);

    // A Boolean output is written as 0/1.
    if let Some(lfbc) = exported.iter().find(|e| e.model_name == "TwrLfbc") {
        let (header, rows) = read_csv(&file(lfbc, "_ref.csv"));
        let guarded = header.iter().position(|h| h == "guarded").unwrap();
        assert!(rows.iter().all(|r| r[guarded] == 0.0 || r[guarded] == 1.0));
    }
}

#[test]
fn the_command_writes_the_tree_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let fmus = pack_built(dir.path());
    let run = |out: &Path| {
        let output = Command::new(env!("CARGO_BIN_EXE_twr"))
            .arg("crosscheck")
            .arg("--fmu-dir")
            .arg(&fmus)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
        assert!(
            output.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&output.stderr)
        );
        stdout
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let stdout = run(&a);
    assert!(stdout.contains("TwrPlant: 801 rows to 0.8 s"), "{stdout}");
    run(&b);
    run(&b); // over an existing tree
    let files = |root: &Path| {
        let mut found = Vec::new();
        let mut stack = vec![root.to_path_buf()];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                } else {
                    found.push(path.strip_prefix(root).unwrap().to_path_buf());
                }
            }
        }
        found.sort();
        found
    };
    let names = files(&a);
    assert_eq!(names, files(&b));
    for name in &names {
        assert_eq!(
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
            "{}",
            name.display()
        );
    }
}

#[test]
fn an_empty_directory_is_an_error_naming_the_build() {
    let dir = tempfile::tempdir().unwrap();
    let err = export_dir(dir.path(), &dir.path().join("xc")).unwrap_err();
    let text = format!("{err:#}");
    assert!(text.contains("no .fmu in"), "{text}");
    assert!(text.contains("twr pack"), "{text}");
    let err = export_dir(&dir.path().join("absent"), &dir.path().join("xc")).unwrap_err();
    assert!(format!("{err:#}").contains("cannot read the FMU directory"));
}
