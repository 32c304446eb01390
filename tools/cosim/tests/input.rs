//! Input tables: CSV reading and fmpy's interpolation rules (expected values printed by
//! `fmpy.simulation.Input.interpolate`, fmpy 0.3.32).

use twr_cosim::InputTable;
use twr_cosim::input::{interpolate_continuous, interpolate_discrete};

/// An event at t = 2 s (two rows): 20 before, -5 after.
const T: [f64; 5] = [0.0, 1.0, 2.0, 2.0, 3.0];
const V: [f64; 5] = [0.0, 10.0, 20.0, -5.0, 5.0];

#[test]
fn continuous_inputs_interpolate_and_hold_the_ends() {
    // (time, after_event, expected)
    let cases = [
        (-1.0, false, 0.0),
        (0.0, true, 0.0),
        (0.25, true, 2.5),
        (1.0, false, 10.0),
        (1.5, true, 15.0),
        (2.0, false, 20.0),
        (2.0, true, -5.0),
        (2.5, true, 0.0),
        (3.0, true, 5.0),
        (4.0, false, 5.0),
    ];
    for (time, after_event, expected) in cases {
        let v = interpolate_continuous(time, &T, &V, after_event);
        assert_eq!(v, expected, "t = {time}, after_event = {after_event}");
    }
    // Bit-exact with numpy's w0·v0 + (1 − w0)·v1.
    let v = interpolate_continuous(0.3, &[0.1, 0.7], &[0.3, 1.1], true);
    assert_eq!(v, 0.5666666666666668);
    assert_eq!(interpolate_continuous(5.0, &[1.0], &[7.0], true), 7.0);
}

#[test]
fn discrete_inputs_hold_the_last_row() {
    let cases = [
        (-1.0, false, 0.0),
        (0.25, true, 0.0),
        (1.0, false, 0.0),
        (1.0, true, 10.0),
        (1.5, true, 10.0),
        (2.0, false, 10.0),
        (2.0, true, -5.0),
        (3.0, false, -5.0),
        (3.0, true, 5.0),
        (4.0, true, 5.0),
    ];
    for (time, after_event, expected) in cases {
        let v = interpolate_discrete(time, &T, &V, after_event);
        assert_eq!(v, expected, "t = {time}, after_event = {after_event}");
    }
}

#[test]
fn reads_a_csv_table() {
    let text = "\"time\", T ,on\n0,1.5,true\n0.5,-2e-3,false\n0.5,3,1\n";
    let table = InputTable::from_csv(text.as_bytes()).unwrap();
    assert_eq!(table.time, [0.0, 0.5, 0.5]);
    assert_eq!(table.names, ["T", "on"]);
    assert_eq!(table.column("T").unwrap(), [1.5, -2e-3, 3.0]);
    assert_eq!(table.column("on").unwrap(), [1.0, 0.0, 1.0]);
    assert!(table.column("x").is_none());
}

#[test]
fn rejects_bad_tables_with_the_reason() {
    let cases = [
        ("time,T\n", "no rows"),
        ("time,T\n0,1\n1\n", "row 2"),
        ("time,T\n0,1\n1,abc\n", "row 2, T"),
        ("time,T\n1,1\n0,1\n", "time decreases (or is NaN) at row 2"),
        (
            "time,T\nNaN,1\n0,1\n",
            "time decreases (or is NaN) at row 2",
        ),
    ];
    for (text, expected) in cases {
        let err = InputTable::from_csv(text.as_bytes()).expect_err(text);
        let message = format!("{err:#}");
        assert!(message.contains(expected), "{text:?}: {message}");
    }
}
