//! `twr bench` compares like with like: the in-process loop (a) and the FMUs through the
//! master (b) reach the same state, case by case. (Speed is measured by `twr bench`, never
//! asserted here.)

mod common;

use twr_studies::bench::{CASES, in_process, through_fmus};

#[test]
fn in_process_and_fmu_runs_end_in_the_same_state() {
    let dir = common::fmu_dir();
    let plant = twr_import::open(&dir.join("TwrPlant.fmu")).unwrap();
    for case in &CASES {
        let controller = twr_import::open(&dir.join(format!("{}.fmu", case.controller()))).unwrap();
        let a = in_process(case, 1500).unwrap();
        let b = through_fmus(case, &plant, &controller, 1.5).unwrap().end;
        for (i, (p, q)) in a.iter().zip(&b).enumerate() {
            assert!(
                (p - q).abs() <= 1e-12 * (1.0 + p.abs()),
                "{}: state {i}: in process {p}, FMUs {q}",
                case.name
            );
        }
        // The runs did something: the robot moved.
        assert!(a[2] != case.theta0 || a[0] != 0.0, "{}", case.name);
    }
}

#[test]
fn the_plant_at_its_default_tolerance_is_within_1e_6_of_a_tight_run() {
    let (dx, dtheta) = twr_studies::bench::tolerance_check(3.0).unwrap();
    assert!(dx <= 1e-6 && dtheta <= 1e-6, "dx {dx}, dtheta {dtheta}");
}
