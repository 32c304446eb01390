//! Hostile scenario files: every rule of `tools/scenarios/README.md` refused with the
//! file, the line and the choices; the feasibility check with the run's own parameters.

use std::path::Path;

use twr_import::model_description::ModelDescription;
use twr_studies::scenario::ScenarioFile;

fn md(id: &str) -> ModelDescription {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../modelDescription")
        .join(format!("{id}.xml"));
    ModelDescription::from_file(&path).unwrap()
}

/// The error of `text` (named `s.toml`), as one line per cause.
fn error(text: &str) -> String {
    match ScenarioFile::parse_named(text, "s.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => format!("{e:#}"),
    }
}

const HEAD: &str = "title = \"t\"\ncontroller = \"TwrBaseline\"\n";

#[test]
fn unknown_keys_are_refused_at_every_level_with_the_choices() {
    let top = error(&format!("{HEAD}bogus = 1\n[[run]]\n"));
    assert!(top.contains("s.toml") && top.contains("line 3"), "{top}");
    assert!(
        top.contains("unknown field `bogus`") && top.contains("stop_time"),
        "{top}"
    );

    let run = error(&format!("{HEAD}[[run]]\nname = \"a\"\nstop = 3\n"));
    assert!(
        run.contains("line 5") && run.contains("unknown field `stop`"),
        "{run}"
    );
    assert!(
        run.contains("stop_time"),
        "the valid keys are listed: {run}"
    );

    let v_ref = error(&format!(
        "{HEAD}[[run]]\nv_ref = {{ steps = [[0, 1]], hold = 2 }}\n"
    ));
    assert!(
        v_ref.contains("s.toml:4") && v_ref.contains("run[1].v_ref.hold"),
        "{v_ref}"
    );
    assert!(
        v_ref.contains("unknown key") && v_ref.contains("ramp = [t0, t1, v0, v1]"),
        "{v_ref}"
    );
}

#[test]
fn speed_reference_steps_must_be_sorted_non_empty_and_finite() {
    let unsorted = error(&format!(
        "{HEAD}[[run]]\nname = \"a\"\n[[run]]\nname = \"b\"\nv_ref = {{ steps = [[0, 1], [3, 2], [2, 0]] }}\n"
    ));
    assert!(
        unsorted.contains("s.toml:7: run[2].v_ref.steps"),
        "{unsorted}"
    );
    assert!(
        unsorted.contains("entry 3 at t = 2 s does not come after t = 3 s"),
        "{unsorted}"
    );

    let empty = error(&format!("{HEAD}v_ref = {{ steps = [] }}\n[[run]]\n"));
    assert!(
        empty.contains("s.toml:3: v_ref.steps: needs at least one"),
        "{empty}"
    );

    let nan = error(&format!(
        "{HEAD}[[run]]\nv_ref = {{ steps = [[0, nan]] }}\n"
    ));
    assert!(nan.contains("not [t, v] with finite numbers"), "{nan}");

    let both = error(&format!(
        "{HEAD}[[run]]\nv_ref = {{ steps = [[0, 1]], ramp = [0, 1, 0, 1] }}\n"
    ));
    assert!(both.contains("both `steps` and `ramp`"), "{both}");

    let backwards = error(&format!(
        "{HEAD}[[run]]\nv_ref = {{ ramp = [2, 1, 0, 1] }}\n"
    ));
    assert!(
        backwards.contains("ends at t1 = 1 s before it starts at t0 = 2 s"),
        "{backwards}"
    );

    let text = error(&format!("{HEAD}[[run]]\nv_ref = \"fast\"\n"));
    assert!(text.contains("\"fast\" is not a speed"), "{text}");
}

#[test]
fn times_and_steps_are_positive_finite_and_bounded() {
    for (line, expected) in [
        ("stop_time = inf", "inf s is not a positive number"),
        ("stop_time = -1.0", "-1 s is not a positive number"),
        ("step = 0.0", "0 s is not a positive number"),
        ("step = 1e-300", "too small to advance"),
        ("distance = nan", "NaN m is not a positive number"),
        ("settle_tolerance_deg = 0", "0 deg is not a positive number"),
    ] {
        let e = error(&format!("{HEAD}[[run]]\n{line}\n"));
        assert!(e.contains("s.toml:4: run[1]."), "{line}: {e}");
        assert!(e.contains(expected), "{line}: {e}");
    }
}

#[test]
fn run_names_are_plain_and_unique() {
    for name in ["../../x", "/abs/x", "a b", ".hidden", ""] {
        let e = error(&format!("{HEAD}[[run]]\nname = {name:?}\n"));
        assert!(
            e.contains("s.toml:4: run[1].name") && e.contains("cannot be a file name"),
            "{name}: {e}"
        );
    }
    let twice = error(&format!(
        "{HEAD}[[run]]\nname = \"a\"\n[[run]]\nname = \"a\"\n"
    ));
    assert!(
        twice.contains("two runs are named \"a\" (the first at s.toml:3)"),
        "{twice}"
    );
    // A default name may not collide either.
    let default = error(&format!("{HEAD}[[run]]\n[[run]]\nname = \"run-1\"\n"));
    assert!(
        default.contains("two runs are named \"run-1\""),
        "{default}"
    );
}

#[test]
fn one_variable_set_twice_in_one_table_is_a_conflict() {
    let e = error(&format!(
        "{HEAD}[[run]]\nplant = {{ theta0 = 0.1, theta0_deg = 5 }}\n"
    ));
    assert!(
        e.contains("s.toml:4: run[1].plant.theta0") && e.contains("sets theta0 again"),
        "{e}"
    );
    // Across levels the run's value replaces the default, however spelled.
    let file = ScenarioFile::parse(&format!(
        "{HEAD}plant = {{ theta0_deg = 5 }}\n[[run]]\nplant = {{ theta0 = 0.25 }}\n"
    ))
    .unwrap();
    let run = &file.runs().unwrap()[0];
    let theta0: Vec<_> = run.plant.iter().filter(|(n, _)| n == "theta0").collect();
    assert_eq!(theta0, [&("theta0".to_owned(), "0.25".to_owned())]);
}

#[test]
fn degrees_only_for_angles_and_names_checked_against_the_fmus() {
    let (plant, baseline) = (md("TwrPlant"), md("TwrBaseline"));
    let check = |table: &str| {
        let file =
            ScenarioFile::parse_named(&format!("{HEAD}[[run]]\n{table}\n"), "s.toml").unwrap();
        let run = &file.runs().unwrap()[0];
        run.check(&plant, &baseline).map_err(|e| format!("{e:#}"))
    };
    let mass = check("plant = { M_deg = 43 }").unwrap_err();
    assert!(
        mass.contains("s.toml:4: run \"run-1\", plant.M_deg"),
        "{mass}"
    );
    assert!(
        mass.contains("`_deg` is for angles") && mass.contains("M is in kg"),
        "{mass}"
    );
    check("plant = { theta0_deg = 5, theta_dot0_deg = 10 }").unwrap();
    check("controller_parameters = { design_slope_deg = 3 }").unwrap();

    let unknown = check("plant = { thet0 = 0.1 }").unwrap_err();
    assert!(
        unknown.contains("no variable \"thet0\"") && unknown.contains("theta0"),
        "{unknown}"
    );
    let output = check("plant = { x = 5 }").unwrap_err();
    assert!(
        output.contains("\"x\" cannot be set: it is an output"),
        "{output}"
    );
    let controller = check("controller_parameters = { T = 1 }").unwrap_err();
    assert!(
        controller.contains("controller_parameters.T") && controller.contains("an output"),
        "{controller}"
    );
}

#[test]
fn unknown_presets_list_the_choices() {
    let e = error(&format!("{HEAD}[[run]]\npreset = \"tall\"\n"));
    assert!(
        e.contains("s.toml:4") && e.contains("table-2-1, chapter-4"),
        "{e}"
    );
    let none = error("title = \"t\"\n[[run]]\nname = \"a\"\n");
    assert!(none.contains("run \"a\" has no controller"), "{none}");
    let no_runs = error("title = \"t\"\n");
    assert!(no_runs.contains("no [[run]] table"), "{no_runs}");
}

#[test]
fn feasibility_is_judged_with_the_runs_own_parameters() {
    // Table 2-1 stands on |alpha| < 6.227 deg; its body at l = 0.19 m stands on 10 deg.
    let runs = |extra: &str| {
        let text =
            format!("{HEAD}[[run]]\nplant = {{ terrain = \"incline\", slope_deg = 10{extra} }}\n");
        ScenarioFile::parse(&text).unwrap().runs().unwrap()
    };
    assert!(runs("")[0].infeasible.is_some());
    let tall = &runs(", l = 0.19, M = 45, I_p = 1.3")[0];
    assert_eq!(tall.infeasible, None, "the run's own l, M, I_p decide");
    assert_eq!(tall.params.l, 0.19);

    let design = |extra: &str| {
        let text =
            format!("{HEAD}[[run]]\ncontroller_parameters = {{ design_slope_deg = 10{extra} }}\n");
        ScenarioFile::parse(&text)
            .unwrap()
            .runs()
            .unwrap()
            .remove(0)
    };
    assert!(design("").infeasible.is_some());
    let tall = design(", l = 0.19, M = 45, I_p = 1.3");
    assert_eq!(tall.infeasible, None);
    // The overrides reach the controller: its preset becomes custom with the preset's body.
    let preset: Vec<_> = tall
        .controller_parameters
        .iter()
        .filter(|(n, _)| n == "preset")
        .collect();
    assert_eq!(preset, [&("preset".to_owned(), "custom".to_owned())]);
}

/// The robot's hardware: `hardware = true` or any part's table brings it; a run's
/// `hardware = false` drops the file's tables and contradicts its own; the parts' start
/// values are checked against their FMUs like the plant's.
#[test]
fn the_hardware_is_chosen_per_run_and_its_values_checked() {
    let text = format!(
        "{HEAD}[imu]\nlatency = 0.01\n[[run]]\nname = \"with\"\n[[run]]\nname = \"without\"\nhardware = false\n[[run]]\nname = \"drive\"\ndrive = {{ gear = 4 }}\n"
    );
    let file = ScenarioFile::parse_named(&text, "s.toml").unwrap();
    let runs = file.runs().unwrap();
    let with = runs[0]
        .hardware
        .as_ref()
        .expect("the file's imu table brings it");
    assert_eq!(
        with.start_values("imu"),
        vec![("latency".into(), "0.01".into())]
    );
    assert!(runs[1].hardware.is_none());
    let drive = runs[2].hardware.as_ref().unwrap();
    assert_eq!(
        drive.start_values("drive"),
        vec![("gear".into(), "4".into())]
    );
    assert_eq!(drive.start_values("imu").len(), 1, "the file's table stays");
    let plain = ScenarioFile::parse_named(&format!("{HEAD}[[run]]\n"), "s.toml").unwrap();
    assert!(plain.runs().unwrap()[0].hardware.is_none());
    let on = ScenarioFile::parse_named(&format!("{HEAD}hardware = true\n[[run]]\n"), "s.toml");
    assert!(on.unwrap().runs().unwrap()[0].hardware.is_some());

    let both = error(&format!(
        "{HEAD}[[run]]\nhardware = false\nimu = {{ latency = 0.01 }}\n"
    ));
    assert!(
        both.contains("s.toml") && both.contains("remove one of the two"),
        "{both}"
    );
    let bad = ScenarioFile::parse_named(
        &format!("{HEAD}[[run]]\nencoder = {{ counts = 10 }}\n"),
        "s.toml",
    )
    .unwrap();
    let run = &bad.runs().unwrap()[0];
    let e = run
        .check_hardware(&[("encoder", &md("TwrEncoder"))])
        .unwrap_err();
    let e = format!("{e:#}");
    assert!(
        e.contains("encoder.counts") && e.contains("counts_per_rev"),
        "{e}"
    );
}

/// The fitted platform's preset brings its drive values before the tables, which replace
/// them; without the hardware it brings none, and other presets bring nothing.
#[test]
fn the_segway_preset_brings_its_drive_and_tables_replace_it() {
    let file = ScenarioFile::parse(
        r#"
title = "t"
controller = "TwrBaseline"
preset = "segway-p133"
[[run]]
name = "fitted"
hardware = true
[[run]]
name = "geared"
drive = { gear = 2.0 }
[[run]]
name = "ideal"
[[run]]
name = "table"
preset = "table-2-1"
hardware = true
"#,
    )
    .unwrap();
    let runs = file.runs().unwrap();
    let drive = |i: usize| -> Vec<(String, String)> {
        runs[i].hardware.as_ref().unwrap().start_values("drive")
    };
    let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
        v.iter()
            .map(|(a, b)| ((*a).to_owned(), (*b).to_owned()))
            .collect()
    };
    assert_eq!(drive(0), pairs(&[("gear", "4.222"), ("i_max", "5.0")]));
    assert_eq!(drive(1), pairs(&[("i_max", "5.0"), ("gear", "2.0")]));
    assert!(runs[2].hardware.is_none());
    assert!(drive(3).is_empty());
    assert_eq!(runs[0].params.l, twr_model::Params::SEGWAY_P133.l);
}
