//! TwrPlant.fmu + TwrBaseline.fmu co-simulated through the `fmi` crate (an importer we did
//! not write) against the CSV of our master, `twr cosim`, on the same archives: theta0 =
//! 5°, 5 s at h = 1 ms, every column of every row within 1e-12 (scaled).
//!
//! The loop is the step order of `twr cosim`, at t_k = k·h (computed, not accumulated):
//! read the plant outputs, set the controller inputs (x_dot, theta, theta_dot; v_ref = 0),
//! read the controller's T (direct feedthrough), set the plant's T, record every output of
//! both (read after the inputs are set), doStep(t_k, h) on the plant, then the controller.
//!
//! Packs the built libraries itself (or takes `$TWR_FMU_DIR/{TwrPlant,TwrBaseline}.fmu`);
//! runs `target/<profile>/twr` of this test's profile (or `$TWR_BIN`).
#![cfg(feature = "fmi")]

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi::fmi2::Fmi2Error;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;
use twr_import::{Fmi2Library, built_library};

const H: f64 = 0.001;
const STOP: f64 = 5.0;
const STEPS: usize = 5000;
/// 5° in radians, as given to `twr cosim --set plant.theta0=...`.
const THETA0: f64 = 0.08726646259971647;
/// Controller inputs fed by no plant output.
const CONSTANT_INPUTS: &[(&str, f64)] = &[("v_ref", 0.0)];
/// Agreement required: |a − b| ≤ TOL (1 + |b|).
const TOL: f64 = 1e-12;

/// `(TwrPlant.fmu, TwrBaseline.fmu, the directory packed here)`: from `$TWR_FMU_DIR`, else
/// packed from the built libraries into a fresh temporary directory.
fn fmus() -> (PathBuf, PathBuf, Option<PathBuf>) {
    if let Some(dir) = std::env::var_os("TWR_FMU_DIR") {
        let dir = PathBuf::from(dir);
        let paths = (dir.join("TwrPlant.fmu"), dir.join("TwrBaseline.fmu"));
        for p in [&paths.0, &paths.1] {
            assert!(p.is_file(), "{} not found", p.display());
        }
        return (paths.0, paths.1, None);
    }
    let dir = std::env::temp_dir().join(format!("twr-fmi-crate-cosim-{}", std::process::id()));
    let pack = |lib: &str, id: &str| {
        let library = built_library(lib).unwrap_or_else(|| {
            panic!(
                "build the FMUs first: cargo build -p twr-plant -p twr-baseline (no lib{lib}.so)"
            )
        });
        let artifacts = Fmi2Library::load(&library)
            .unwrap()
            .artifacts(id)
            .expect("built with twr-fmi2");
        twr_pack::pack(&artifacts, &library, &dir).unwrap()
    };
    (
        pack("twr_plant", "TwrPlant"),
        pack("twr_baseline", "TwrBaseline"),
        Some(dir.clone()),
    )
}

/// `$TWR_BIN`, else `twr` in this test executable's profile directory
/// (`target/<profile>/deps/<test>` → `target/<profile>/twr`).
fn twr_binary() -> PathBuf {
    if let Some(path) = std::env::var_os("TWR_BIN") {
        let path = PathBuf::from(path);
        assert!(path.is_file(), "$TWR_BIN: {} not found", path.display());
        return path;
    }
    let exe = std::env::current_exe().unwrap();
    let dir = twr_import::built::profile_of(&exe).expect("tests run from a cargo target dir");
    let twr = dir.join("twr");
    let flag = match twr_import::built::current_profile() {
        "release" => " --release",
        _ => "",
    };
    assert!(
        twr.is_file(),
        "{} not found: build it with `cargo build{flag} -p twr-tools`",
        twr.display()
    );
    twr
}

/// One FMU through the `fmi` crate: its instance and its outputs by type.
struct Component {
    role: &'static str,
    instance: InstanceCS,
    /// `(name, value reference, kind)` of every output, in model-description order.
    outputs: Vec<(String, u32, Kind)>,
    /// Value references of the inputs by name.
    inputs: Vec<(String, u32)>,
    vrs_by_name: Vec<(String, u32)>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Real,
    Integer,
    Boolean,
}

impl Component {
    fn new(role: &'static str, import: &Fmi2Import) -> Component {
        let md = import.model_description();
        let mut outputs = Vec::new();
        let mut inputs = Vec::new();
        let mut vrs_by_name = Vec::new();
        for v in &md.model_variables.variables {
            vrs_by_name.push((v.name.clone(), v.value_reference));
            let kind = match v.elem {
                ScalarVariableElement::Real(_) => Kind::Real,
                ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => {
                    Kind::Integer
                }
                ScalarVariableElement::Boolean(_) => Kind::Boolean,
                ScalarVariableElement::String => continue,
            };
            match v.causality {
                Causality::Output => outputs.push((v.name.clone(), v.value_reference, kind)),
                Causality::Input => {
                    assert_eq!(kind, Kind::Real, "{role} input {} is not Real", v.name);
                    inputs.push((v.name.clone(), v.value_reference));
                }
                _ => {}
            }
        }
        // The columns as fmpy's recorder (and twr's) writes them: Reals, Integers, Booleans.
        outputs.sort_by_key(|(_, _, kind)| match kind {
            Kind::Real => 0,
            Kind::Integer => 1,
            Kind::Boolean => 2,
        });
        let instance = import.instantiate_cs(role, false, false).unwrap();
        Component {
            role,
            instance,
            outputs,
            inputs,
            vrs_by_name,
        }
    }

    fn vr(&self, name: &str) -> u32 {
        self.vrs_by_name
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.role))
            .1
    }

    fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|(n, _, _)| n == name)
    }

    /// Every output, in model-description order (Booleans 0/1).
    fn read_outputs(&mut self) -> Vec<f64> {
        let mut values = vec![0.0; self.outputs.len()];
        for kind in [Kind::Real, Kind::Integer, Kind::Boolean] {
            let (columns, vrs): (Vec<usize>, Vec<u32>) = self
                .outputs
                .iter()
                .enumerate()
                .filter(|(_, (_, _, k))| *k == kind)
                .map(|(i, (_, vr, _))| (i, *vr))
                .unzip();
            if vrs.is_empty() {
                continue;
            }
            match kind {
                Kind::Real => {
                    let mut v = vec![0.0; vrs.len()];
                    Common::get_real(&mut self.instance, &vrs, &mut v).unwrap();
                    for (&c, x) in columns.iter().zip(v) {
                        values[c] = x;
                    }
                }
                Kind::Integer => {
                    let mut v = vec![0; vrs.len()];
                    Common::get_integer(&mut self.instance, &vrs, &mut v).unwrap();
                    for (&c, x) in columns.iter().zip(v) {
                        values[c] = f64::from(x);
                    }
                }
                Kind::Boolean => {
                    let mut v = vec![0; vrs.len()];
                    Common::get_boolean(&mut self.instance, &vrs, &mut v).unwrap();
                    for (&c, x) in columns.iter().zip(v) {
                        values[c] = if x != 0 { 1.0 } else { 0.0 };
                    }
                }
            }
        }
        values
    }

    fn do_step(&mut self, t: f64) {
        match CoSimulation::do_step(&self.instance, t, H, true) {
            Ok(_) => {}
            Err(Fmi2Error::Discard) => panic!(
                "{}: discarded at t = {t} s (terminated: {:?})",
                self.role,
                CoSimulation::terminated(&mut self.instance)
            ),
            Err(e) => panic!("{}: fmi2DoStep at t = {t} s: {e}", self.role),
        }
    }
}

/// `(header, rows)` of the co-simulation through the `fmi` crate.
fn run_with_the_fmi_crate(plant_fmu: &Path, controller_fmu: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let plant_import: Fmi2Import = fmi::import::from_path(plant_fmu).unwrap();
    let controller_import: Fmi2Import = fmi::import::from_path(controller_fmu).unwrap();
    let mut plant = Component::new("plant", &plant_import);
    let mut controller = Component::new("controller", &controller_import);

    // Wiring by name: (controller input vr, plant output index) and constants.
    let mut wired_vrs = Vec::new();
    let mut wired_from = Vec::new();
    let mut constant_vrs = Vec::new();
    let mut constant_values = Vec::new();
    for (name, vr) in &controller.inputs {
        if let Some(i) = plant.output_index(name) {
            wired_vrs.push(*vr);
            wired_from.push(i);
        } else {
            let &(_, value) = CONSTANT_INPUTS
                .iter()
                .find(|(n, _)| n == name)
                .unwrap_or_else(|| panic!("controller input {name} has no source"));
            constant_vrs.push(*vr);
            constant_values.push(value);
        }
    }
    let (plant_input_vrs, plant_input_from): (Vec<u32>, Vec<usize>) = plant
        .inputs
        .iter()
        .map(|(name, vr)| {
            let i = controller
                .output_index(name)
                .unwrap_or_else(|| panic!("plant input {name} has no source"));
            (*vr, i)
        })
        .unzip();
    assert_eq!(wired_vrs.len(), 3, "x_dot, theta, theta_dot are wired");
    assert_eq!(plant_input_vrs.len(), 1, "T is wired");

    for c in [&mut plant, &mut controller] {
        Common::setup_experiment(&mut c.instance, None, 0.0, Some(STOP)).unwrap();
    }
    let theta0 = plant.vr("theta0");
    Common::set_real(&mut plant.instance, &[theta0], &[THETA0]).unwrap();
    for c in [&mut plant, &mut controller] {
        Common::enter_initialization_mode(&mut c.instance).unwrap();
    }
    for c in [&mut plant, &mut controller] {
        Common::exit_initialization_mode(&mut c.instance).unwrap();
    }

    let mut header = vec!["time".to_owned()];
    for c in [&plant, &controller] {
        header.extend(c.outputs.iter().map(|(n, _, _)| format!("{}.{n}", c.role)));
    }
    let mut rows = Vec::with_capacity(STEPS + 1);
    for k in 0..=STEPS {
        let t = k as f64 * H;
        let y_plant = plant.read_outputs();
        let u: Vec<f64> = wired_from.iter().map(|&i| y_plant[i]).collect();
        Common::set_real(&mut controller.instance, &wired_vrs, &u).unwrap();
        Common::set_real(&mut controller.instance, &constant_vrs, &constant_values).unwrap();
        let y_controller = controller.read_outputs();
        let u: Vec<f64> = plant_input_from.iter().map(|&i| y_controller[i]).collect();
        Common::set_real(&mut plant.instance, &plant_input_vrs, &u).unwrap();
        let mut row = vec![t];
        row.extend(plant.read_outputs());
        row.extend(controller.read_outputs());
        rows.push(row);
        if k == STEPS {
            break;
        }
        plant.do_step(t);
        controller.do_step(t);
    }
    for c in [&mut plant, &mut controller] {
        Common::terminate(&mut c.instance).unwrap();
    }
    (header, rows)
}

/// `(header, rows)` of a CSV with a quoted header and numeric rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header line")
        .split(',')
        .map(|field| {
            let unquoted = field.strip_prefix('"').and_then(|f| f.strip_suffix('"'));
            unquoted
                .unwrap_or_else(|| panic!("unquoted header field {field:?}"))
                .to_owned()
        })
        .collect();
    let rows = lines
        .filter(|line| !line.is_empty())
        .map(|line| {
            line.split(',')
                .map(|v| v.parse().unwrap_or_else(|_| panic!("{v:?} in {line:?}")))
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn the_fmi_crate_and_twr_cosim_agree_on_the_baseline_loop() {
    let _ = env_logger::builder().is_test(true).try_init();
    let (plant_fmu, controller_fmu, packed) = fmus();
    let twr = twr_binary();
    let out_dir =
        std::env::temp_dir().join(format!("twr-fmi-crate-cosim-out-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    let csv = out_dir.join("cosim.csv");
    let output = Command::new(&twr)
        .arg("cosim")
        .arg("--plant")
        .arg(&plant_fmu)
        .arg("--controller")
        .arg(&controller_fmu)
        .arg(format!("--set=plant.theta0={THETA0:?}"))
        .args(["--stop", "5", "--step", "0.001", "--out"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{} cosim failed:\n{}{}",
        twr.display(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    let (twr_header, twr_rows) = read_csv(&csv);
    let _ = std::fs::remove_dir_all(&out_dir);

    let (header, rows) = run_with_the_fmi_crate(&plant_fmu, &controller_fmu);
    if let Some(dir) = packed {
        let _ = std::fs::remove_dir_all(dir);
    }
    assert_eq!(twr_header, header, "the columns differ");
    assert_eq!(twr_rows.len(), rows.len(), "the row counts differ");
    let mut worst = (0.0f64, 0, 0);
    for (i, (ours, theirs)) in twr_rows.iter().zip(&rows).enumerate() {
        assert_eq!(ours.len(), header.len(), "row {i} of the twr CSV");
        for (c, (&a, &b)) in ours.iter().zip(theirs).enumerate() {
            let error = (a - b).abs() / (1.0 + b.abs());
            assert!(
                error <= TOL,
                "row {i} (t = {} s), {}: twr cosim {a} vs fmi crate {b}",
                theirs[0],
                header[c]
            );
            if error > worst.0 {
                worst = (error, i, c);
            }
        }
    }
    // The run is the intended one: the body starts at 5° and the LQR brings it up.
    let theta = header.iter().position(|h| h == "plant.theta").unwrap();
    assert_eq!(rows[0][theta], THETA0);
    assert!(
        rows[STEPS][theta].abs() < 0.1 * THETA0,
        "{}",
        rows[STEPS][theta]
    );
    assert_eq!(rows[STEPS][0], STOP);
    eprintln!(
        "worst scaled difference over {} rows x {} columns: {:e} ({} at row {})",
        rows.len(),
        header.len(),
        worst.0,
        header[worst.2],
        worst.1
    );
}
