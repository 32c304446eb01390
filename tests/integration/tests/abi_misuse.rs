//! Misuse of the C ABI of every registered FMU, through the raw function pointers of
//! `Fmi2Library`: calls in states the FMI 2.0 Co-Simulation calling sequence forbids,
//! NULL and unknown arguments, wrong types, non-finite values, bad communication steps,
//! bad fmi2Instantiate arguments. Every refused call must return fmi2Error (never crash),
//! log a message naming the function, the variable or value reference and the reason,
//! and leave the instance working.

mod abi_support;

use std::ffi::{CString, c_char, c_int};

use abi_support::*;
use twr_fmi2::state_machine::{Function, Interface, MachineState};
use twr_fmi2::types::{
    FMI2_FALSE, FMI2_TRUE, Fmi2CallbackFunctions, Fmi2Status, Fmi2Type, Fmi2TypeRaw,
};
use twr_import::model_description::{BaseType, Causality, Variability, VariableKind};

fn report(test: &str, fmu: &Fmu, calls: usize) {
    eprintln!("{test}: {} made {calls} checked calls", fmu.id());
}

// ---------------------------------------------------------------- calling sequence

#[test]
fn the_state_table_is_the_fmi2_cosimulation_table() {
    assert_eq!(SPEC.len(), 31, "every function taking an instance");
    for &(function, row) in SPEC {
        for (state, &allowed) in Interface::CoSimulation.states().iter().zip(&row) {
            let deviation = DEVIATIONS
                .iter()
                .any(|&(f, s, _)| f == function && s == *state);
            assert_eq!(
                function.allowed_in(Interface::CoSimulation, *state),
                (allowed == 1) != deviation,
                "{} in {}: twr_fmi2::state_machine disagrees with FMI 2.0 §4.2.4",
                function.name(),
                state.name()
            );
        }
    }
}

/// Every function in every reachable state where the calling sequence forbids it.
#[test]
fn every_function_is_refused_in_every_state_the_standard_forbids() {
    for fmu in fmus() {
        let mut calls = 0;
        for (k, &state) in Interface::CoSimulation.states().iter().enumerate() {
            let Some(raw) = fmu.in_state(state) else {
                assert_eq!(
                    state,
                    MachineState::Fatal,
                    "{} cannot reach {state:?}",
                    fmu.id()
                );
                continue;
            };
            let before = raw.probe();
            for &(function, row) in SPEC {
                if function == Function::FreeInstance || row[k] == 1 {
                    continue;
                }
                let status = call_valid(&fmu, &raw, function);
                raw.refused(status, function.name(), &["not allowed", state.name()]);
                // The refusal changed nothing.
                assert_eq!(
                    raw.probe(),
                    before,
                    "{} after {}",
                    fmu.id(),
                    function.name()
                );
            }
            // What the state still allows works.
            check_still_usable(&fmu, &raw, state);
            calls += raw.calls.get();
        }
        report("calling sequence", &fmu, calls);
    }
}

/// The calls each state still allows succeed after the refused ones; then the instance
/// is terminated where allowed (and freed on drop).
fn check_still_usable(fmu: &Fmu, raw: &Raw, state: MachineState) {
    let id = fmu.id();
    match state {
        MachineState::Instantiated => {
            raw.ok(raw.setup(), "setup after refusals");
            raw.start();
            raw.ok(raw.step(1e-3), "doStep");
            raw.ok(raw.terminate(), "terminate");
        }
        MachineState::InitializationMode => {
            raw.ok(raw.exit(), "exit after refusals");
            raw.ok(raw.step(1e-3), "doStep");
            raw.ok(raw.terminate(), "terminate");
        }
        MachineState::StepComplete => {
            raw.ok(raw.step(1e-3), "doStep after refusals");
            raw.ok(raw.terminate(), "terminate");
        }
        MachineState::StepFailed => {
            let (s, terminated) = raw.boolean_status(KIND_TERMINATED);
            raw.ok(s, "fmi2GetBooleanStatus in StepFailed");
            if fmu.is_plant() {
                assert_eq!(terminated, FMI2_TRUE, "{id}: the fall ended the run");
            }
            raw.ok(raw.get_real(fmu.real_output()).0, "results readable");
            raw.ok(raw.terminate(), "terminate after a discarded step");
        }
        MachineState::Terminated => {
            raw.ok(raw.get_real(fmu.real_output()).0, "results readable");
            raw.ok(raw.reset(), "reset");
            raw.start();
            raw.ok(raw.step(1e-3), "a new run after reset");
        }
        MachineState::Error | MachineState::StepCanceled => {
            raw.ok(
                raw.get_real(fmu.real_output()).0,
                "values readable in Error",
            );
            raw.ok(raw.reset(), "reset out of Error");
            raw.start();
            raw.ok(raw.step(1e-3), "a new run after reset");
            raw.ok(raw.terminate(), "terminate");
        }
        MachineState::Fatal => {}
        MachineState::EventMode | MachineState::ContinuousTimeMode => {
            unreachable!(
                "{id}: a Co-Simulation instance is never in {}",
                state.name()
            )
        }
    }
}

#[test]
fn every_function_refuses_a_null_instance() {
    for fmu in fmus() {
        let f = fmu.f();
        let n = std::ptr::null_mut();
        let mut v = 0.0;
        let mut i = 0;
        let mut p: *const c_char = std::ptr::null();
        let mut s = std::ptr::null_mut();
        let mut size = 0usize;
        let vr = 0u32;
        let bytes = [0u8; 8];
        let order = 1;
        // SAFETY: every pointer is valid; only the instance is NULL.
        let statuses = unsafe {
            [
                (f.set_debug_logging)(n, FMI2_TRUE, 0, std::ptr::null()),
                (f.setup_experiment)(n, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                (f.enter_initialization_mode)(n),
                (f.exit_initialization_mode)(n),
                (f.terminate)(n),
                (f.reset)(n),
                (f.get_real)(n, &vr, 1, &mut v),
                (f.get_integer)(n, &vr, 1, &mut i),
                (f.get_boolean)(n, &vr, 1, &mut i),
                (f.get_string)(n, &vr, 1, &mut p),
                (f.set_real)(n, &vr, 1, &v),
                (f.set_integer)(n, &vr, 1, &i),
                (f.set_boolean)(n, &vr, 1, &i),
                (f.set_string)(n, &vr, 1, &p),
                (f.get_fmu_state)(n, &mut s),
                (f.set_fmu_state)(n, s),
                (f.free_fmu_state)(n, &mut s),
                (f.serialized_fmu_state_size)(n, s, &mut size),
                (f.serialize_fmu_state)(n, s, bytes.as_ptr() as *mut _, 8),
                (f.deserialize_fmu_state)(n, bytes.as_ptr().cast(), 8, &mut s),
                (f.get_directional_derivative)(n, &vr, 1, &vr, 1, &v, &mut v),
                (f.set_real_input_derivatives)(n, &vr, 1, &order, &v),
                (f.get_real_output_derivatives)(n, &vr, 1, &order, &mut v),
                (f.do_step)(n, 0.0, 1e-3, FMI2_TRUE),
                (f.cancel_step)(n),
                (f.get_status)(n, KIND_DO_STEP_STATUS, &mut i),
                (f.get_real_status)(n, KIND_LAST_SUCCESSFUL_TIME, &mut v),
                (f.get_integer_status)(n, KIND_TERMINATED, &mut i),
                (f.get_boolean_status)(n, KIND_TERMINATED, &mut i),
                (f.get_string_status)(n, KIND_TERMINATED, &mut p),
            ]
        };
        for (k, status) in statuses.iter().enumerate() {
            assert_eq!(st(*status), Fmi2Status::Error, "{}: call {k}", fmu.id());
        }
        assert!(s.is_null(), "no state handed out for a NULL instance");
        // SAFETY: NULL is a no-op.
        unsafe { (f.free_instance)(n) };
        report("null instance", &fmu, statuses.len() + 1);
    }
}

// ---------------------------------------------------------------- value arguments

/// The four getters and four setters with (vr, nvr, values) raw.
fn get_any(raw: &Raw, base: BaseType, vr: *const u32, n: usize, null_values: bool) -> Fmi2Status {
    let mut r = [0.0f64; 4];
    let mut i = [0i32; 4];
    let mut p = [std::ptr::null::<c_char>(); 4];
    st(raw.call(|f, c| unsafe {
        match base {
            BaseType::Real => (f.get_real)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null_mut()
                } else {
                    r.as_mut_ptr()
                },
            ),
            BaseType::Integer => (f.get_integer)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null_mut()
                } else {
                    i.as_mut_ptr()
                },
            ),
            BaseType::Boolean => (f.get_boolean)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null_mut()
                } else {
                    i.as_mut_ptr()
                },
            ),
            BaseType::String => (f.get_string)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null_mut()
                } else {
                    p.as_mut_ptr()
                },
            ),
        }
    }))
}

fn set_any(raw: &Raw, base: BaseType, vr: *const u32, n: usize, null_values: bool) -> Fmi2Status {
    let r = [0.0f64; 4];
    let i = [1i32; 4];
    let s = [c"0 0; 1 0".as_ptr(); 4];
    st(raw.call(|f, c| unsafe {
        match base {
            BaseType::Real => (f.set_real)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null()
                } else {
                    r.as_ptr()
                },
            ),
            BaseType::Integer => (f.set_integer)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null()
                } else {
                    i.as_ptr()
                },
            ),
            BaseType::Boolean => (f.set_boolean)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null()
                } else {
                    i.as_ptr()
                },
            ),
            BaseType::String => (f.set_string)(
                c,
                vr,
                n,
                if null_values {
                    std::ptr::null()
                } else {
                    s.as_ptr()
                },
            ),
        }
    }))
}

const BASES: [(BaseType, &str, &str); 4] = [
    (BaseType::Real, "fmi2GetReal", "fmi2SetReal"),
    (BaseType::Integer, "fmi2GetInteger", "fmi2SetInteger"),
    (BaseType::Boolean, "fmi2GetBoolean", "fmi2SetBoolean"),
    (BaseType::String, "fmi2GetString", "fmi2SetString"),
];

/// A value reference of `base` settable in InitializationMode, if the FMU has one.
fn settable_vr(fmu: &Fmu, base: BaseType) -> Option<u32> {
    fmu.vars()
        .iter()
        .find(|v| {
            v.kind.base_type() == base
                && matches!(v.causality, Causality::Parameter | Causality::Input)
        })
        .map(|v| v.value_reference)
}

fn readable_vr(fmu: &Fmu, base: BaseType) -> Option<u32> {
    fmu.vars()
        .iter()
        .find(|v| v.kind.base_type() == base)
        .map(|v| v.value_reference)
}

#[test]
fn null_arrays_unknown_references_and_empty_calls() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::InitializationMode).unwrap();
        for (base, get, set) in BASES {
            // nvr = 0 with NULL arrays: nothing to do, fmi2OK.
            raw.ok(get_any(&raw, base, std::ptr::null(), 0, true), get);
            raw.ok(set_any(&raw, base, std::ptr::null(), 0, true), set);
            // NULL vr with nvr > 0.
            raw.refused(
                get_any(&raw, base, std::ptr::null(), 2, false),
                get,
                &["vr", "NULL"],
            );
            raw.refused(
                set_any(&raw, base, std::ptr::null(), 2, false),
                set,
                &["vr", "NULL"],
            );
            // NULL values with a valid vr.
            if let Some(vr) = readable_vr(&fmu, base) {
                raw.refused(get_any(&raw, base, &vr, 1, true), get, &["value", "NULL"]);
            }
            if let Some(vr) = settable_vr(&fmu, base) {
                raw.refused(set_any(&raw, base, &vr, 1, true), set, &["value", "NULL"]);
            }
            // Unknown value references, alone and after a valid one.
            for unknown in [fmu.unknown_vr(), fmu.unknown_vr() + 1000, u32::MAX] {
                let text = unknown.to_string();
                raw.refused(
                    get_any(&raw, base, &unknown, 1, false),
                    get,
                    &["unknown", &text],
                );
                raw.refused(
                    set_any(&raw, base, &unknown, 1, false),
                    set,
                    &["unknown", &text],
                );
                if let Some(vr) = settable_vr(&fmu, base) {
                    let pair = [vr, unknown];
                    raw.refused(
                        set_any(&raw, base, pair.as_ptr(), 2, false),
                        set,
                        &["unknown", &text],
                    );
                }
            }
        }
        // Nothing was written by the refused sets: the instance initializes as from
        // its start values and runs.
        raw.ok(raw.exit(), "exit after refused calls");
        raw.ok(raw.step(1e-3), "doStep after refused calls");
        report("null/unknown references", &fmu, raw.calls.get());
    }
}

/// Every variable read and written as each wrong type.
#[test]
fn every_variable_refuses_the_wrong_type() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::InitializationMode).unwrap();
        for v in fmu.vars() {
            let vr = v.value_reference;
            for (base, get, set) in BASES {
                if base == v.kind.base_type() {
                    continue;
                }
                let (name, text) = (v.name.as_str(), vr.to_string());
                raw.refused(get_any(&raw, base, &vr, 1, false), get, &[name, &text]);
                raw.refused(set_any(&raw, base, &vr, 1, false), set, &[name, &text]);
            }
        }
        raw.ok(raw.exit(), "exit after refused calls");
        raw.ok(raw.step(1e-3), "doStep after refused calls");
        report("wrong types", &fmu, raw.calls.get());
    }
}

/// Outputs and calculated parameters are never settable; fixed parameters not after
/// initialization; inputs always (until the run ends).
#[test]
fn variables_are_settable_only_as_their_causality_and_variability_allow() {
    for fmu in fmus() {
        let mut calls = 0;
        for state in [
            MachineState::Instantiated,
            MachineState::InitializationMode,
            MachineState::StepComplete,
        ] {
            let raw = fmu.in_state(state).unwrap();
            for v in fmu.vars() {
                let vr = v.value_reference;
                let base = v.kind.base_type();
                let settable = match v.causality {
                    Causality::Input => true,
                    Causality::Parameter => {
                        state != MachineState::StepComplete || v.variability == Variability::Tunable
                    }
                    _ => false,
                };
                if settable {
                    continue;
                }
                let (_, _, set) = BASES.iter().find(|b| b.0 == base).unwrap();
                // A value of the right type that is otherwise fine.
                let status = match &v.kind {
                    VariableKind::Real { .. } => raw.set_real(vr, 0.0),
                    VariableKind::Integer { .. } | VariableKind::Enumeration { .. } => {
                        raw.set_integer(vr, 1)
                    }
                    VariableKind::Boolean { .. } => raw.set_boolean(vr, FMI2_FALSE),
                    VariableKind::String { .. } => raw.set_string_ptr(vr, c"0 0; 1 0".as_ptr()),
                };
                raw.refused(
                    status,
                    set,
                    &[&v.name, &vr.to_string(), "cannot be set", state.name()],
                );
            }
            if state == MachineState::StepComplete {
                raw.ok(raw.step(1e-3), "doStep after refused sets");
            }
            calls += raw.calls.get();
        }
        report("causality", &fmu, calls);
    }
}

#[test]
fn non_finite_and_out_of_range_values_are_refused_and_change_nothing() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::InitializationMode).unwrap();
        for v in fmu.vars() {
            let vr = v.value_reference;
            let writable = matches!(v.causality, Causality::Parameter | Causality::Input);
            match &v.kind {
                VariableKind::Real { min, max, .. } if writable => {
                    let (_, before) = raw.get_real(vr);
                    let mut bad = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN];
                    bad.extend(min.map(|m| m - 1.0 - m.abs()));
                    bad.extend(max.map(|m| m + 1.0 + m.abs()));
                    for x in bad {
                        raw.refused(
                            raw.set_real(vr, x),
                            "fmi2SetReal",
                            &[&v.name, &vr.to_string()],
                        );
                        let (s, after) = raw.get_real(vr);
                        raw.ok(s, "read back");
                        assert_eq!(
                            after.to_bits(),
                            before.to_bits(),
                            "{}: {} changed",
                            fmu.id(),
                            v.name
                        );
                    }
                }
                VariableKind::Enumeration { .. } if writable => {
                    let (_, before) = raw.get_integer(vr);
                    for x in [0, -1, 99, i32::MIN, i32::MAX] {
                        raw.refused(
                            raw.set_integer(vr, x),
                            "fmi2SetInteger",
                            &[&v.name, &x.to_string()],
                        );
                        assert_eq!(raw.get_integer(vr).1, before);
                    }
                }
                VariableKind::Boolean { .. } if writable => {
                    // Any non-zero fmi2Boolean is true (C convention); read back as fmi2True.
                    for (x, read) in [(7, FMI2_TRUE), (-1, FMI2_TRUE), (0, FMI2_FALSE)] {
                        raw.ok(raw.set_boolean(vr, x), "fmi2SetBoolean");
                        assert_eq!(raw.get_boolean(vr).1, read);
                    }
                    raw.ok(raw.set_boolean(vr, FMI2_TRUE), "restore");
                }
                _ => {}
            }
        }
        raw.ok(raw.exit(), "exit after refused values");
        // Inputs during the run: the same refusals, the step still works.
        let input = fmu.real_input();
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            raw.refused(
                raw.set_real(input, x),
                "fmi2SetReal",
                &[&input.to_string(), "finite"],
            );
        }
        raw.ok(raw.step(1e-3), "doStep after refused inputs");
        report("non-finite values", &fmu, raw.calls.get());
    }
}

/// Huge, zero and negative parameter values: accepted or refused (at set or at
/// fmi2ExitInitializationMode, naming the parameter), never a crash; an accepted set
/// runs a step (any status but a crash; fmi2Error leaves a resettable instance).
#[test]
fn extreme_parameter_values_fail_cleanly_or_run() {
    for fmu in fmus() {
        let mut calls = 0;
        let mut refused_at_exit = 0;
        for v in fmu.vars() {
            let VariableKind::Real { .. } = v.kind else {
                continue;
            };
            if v.causality != Causality::Parameter {
                continue;
            }
            for x in [1e300, -1e300, 0.0, -1.0, 1e-300] {
                if std::env::var_os("ABI_TRACE").is_some() {
                    eprintln!("{} {} = {x}", fmu.id(), v.name);
                }
                let raw = fmu.instance("extreme");
                let vr = v.value_reference;
                let s = raw.set_real(vr, x);
                if s != Fmi2Status::Ok {
                    raw.refused(s, "fmi2SetReal", &[&v.name]);
                    calls += raw.calls.get();
                    continue;
                }
                raw.init_mode();
                let s = raw.exit();
                if s != Fmi2Status::Ok {
                    raw.refused(s, "fmi2ExitInitializationMode", &[]);
                    refused_at_exit += 1;
                    // Still in InitializationMode: a good value makes it start.
                    assert_eq!(raw.probe(), "InitializationMode");
                    calls += raw.calls.get();
                    continue;
                }
                // Never a NaN or an infinity with fmi2OK.
                read_reals_finite_or_refused(&fmu, &raw);
                let s = raw.step(1e-2);
                raw.take_log();
                if s != Fmi2Status::Error {
                    read_reals_finite_or_refused(&fmu, &raw);
                }
                if s == Fmi2Status::Error {
                    raw.ok(raw.reset(), "reset after a failed step");
                } else {
                    assert!(matches!(s, Fmi2Status::Ok | Fmi2Status::Discard), "{s:?}");
                }
                calls += raw.calls.get();
            }
        }
        eprintln!(
            "{}: {refused_at_exit} extreme values refused at exit",
            fmu.id()
        );
        report("extreme parameters", &fmu, calls);
    }
}

#[test]
fn strings_that_are_null_or_not_utf8_are_refused() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::InitializationMode).unwrap();
        let strings: Vec<_> = fmu
            .vars()
            .iter()
            .filter(|v| v.kind.base_type() == BaseType::String)
            .collect();
        for v in &strings {
            let vr = v.value_reference;
            let (_, before) = raw.get_string(vr);
            let invalid = [0xff_u8, 0xfe, b'a', 0xc3, 0x28, 0];
            raw.refused(
                raw.set_string_ptr(vr, invalid.as_ptr().cast()),
                "fmi2SetString",
                &[&v.name, "UTF-8"],
            );
            raw.refused(
                raw.set_string_ptr(vr, std::ptr::null()),
                "fmi2SetString",
                &[&v.name, "NULL"],
            );
            // A NULL in the middle of an array: nothing is written.
            let vrs = [vr, vr];
            let values = [c"0 0; 2 0".as_ptr(), std::ptr::null()];
            raw.refused(
                st(raw.call(|f, c| unsafe { (f.set_string)(c, vrs.as_ptr(), 2, values.as_ptr()) })),
                "fmi2SetString",
                &[&v.name, "NULL"],
            );
            assert_eq!(
                raw.get_string(vr).1,
                before,
                "{}: {} changed",
                fmu.id(),
                v.name
            );
            // A string with a '%' and a long one: stored verbatim.
            let long = CString::new(format!("%s%n%d {}", "9".repeat(100_000))).unwrap();
            raw.ok(raw.set_string_ptr(vr, long.as_ptr()), "a long string");
            assert_eq!(raw.get_string(vr).1.as_deref(), long.to_str().ok());
            let good = CString::new(before.clone().unwrap()).unwrap();
            raw.ok(raw.set_string_ptr(vr, good.as_ptr()), "restore");
        }
        raw.ok(raw.exit(), "exit");
        raw.ok(raw.step(1e-3), "doStep");
        report("strings", &fmu, raw.calls.get());
    }
}

// ---------------------------------------------------------------- doStep and friends

#[test]
fn bad_communication_steps_are_refused_and_the_run_goes_on() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::StepComplete).unwrap();
        raw.ok(raw.step(1e-3), "first step");
        let t = raw.time.get();
        for h in [0.0, -1e-3, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            raw.refused(raw.do_step(t, h), "fmi2DoStep", &["communicationStepSize"]);
        }
        for t_bad in [
            t + 1e-3,
            t - 1e-3,
            0.0,
            -1.0,
            1e300,
            f64::NAN,
            f64::INFINITY,
        ] {
            raw.refused(
                raw.do_step(t_bad, 1e-3),
                "fmi2DoStep",
                &["currentCommunicationPoint"],
            );
        }
        // The refusals left the time alone.
        let (s, last) = raw.real_status(KIND_LAST_SUCCESSFUL_TIME);
        raw.ok(s, "fmi2GetRealStatus");
        assert_eq!(last, t);
        raw.ok(raw.step(1e-3), "a good step after the refused ones");
        // Wrong status kinds.
        for kind in [KIND_TERMINATED, KIND_DO_STEP_STATUS, 1, -1, 99] {
            raw.refused(raw.real_status(kind).0, "fmi2GetRealStatus", &["kind"]);
        }
        for kind in [KIND_LAST_SUCCESSFUL_TIME, -1, 99] {
            raw.refused(
                raw.boolean_status(kind).0,
                "fmi2GetBooleanStatus",
                &["kind"],
            );
        }
        raw.refused(
            st(raw.call(|f, c| unsafe {
                (f.get_real_status)(c, KIND_LAST_SUCCESSFUL_TIME, std::ptr::null_mut())
            })),
            "fmi2GetRealStatus",
            &["value", "NULL"],
        );
        raw.refused(
            st(raw.call(|f, c| unsafe {
                (f.get_boolean_status)(c, KIND_TERMINATED, std::ptr::null_mut())
            })),
            "fmi2GetBooleanStatus",
            &["value", "NULL"],
        );
        raw.ok(raw.step(1e-3), "still stepping");
        report("communication steps", &fmu, raw.calls.get());
    }
}

/// A huge step: the controllers take it; the plant (upright, at rest) either takes it
/// or fails inside the model (then it is in Error and resettable), within the time.
#[test]
fn a_huge_step_finishes_or_fails_cleanly() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::StepComplete).unwrap();
        let started = std::time::Instant::now();
        let s = raw.step(1e300);
        let log = raw.take_log();
        assert!(
            started.elapsed().as_secs() < 10,
            "{}: the step took too long",
            fmu.id()
        );
        match s {
            Fmi2Status::Ok | Fmi2Status::Discard => {}
            Fmi2Status::Error => {
                assert!(log.iter().any(|m| m.text.contains("fmi2DoStep")), "{log:?}");
                raw.ok(raw.reset(), "reset");
                raw.start();
                raw.ok(raw.step(1e-3), "a new run");
            }
            other => panic!("{}: {other:?}", fmu.id()),
        }
        report("huge step", &fmu, raw.calls.get());
    }
}

#[test]
fn the_plant_refuses_a_step_after_a_discard_and_past_the_stop_time() {
    let fmus = fmus();
    let plant = fmus.iter().find(|f| f.is_plant()).unwrap();
    let raw = plant.in_state(MachineState::StepFailed).unwrap();
    let (s, t_fall) = raw.real_status(KIND_LAST_SUCCESSFUL_TIME);
    raw.ok(s, "last successful time");
    assert!(t_fall > 0.0 && t_fall < 2.0, "fell at {t_fall}");
    for t in [0.0, t_fall] {
        raw.refused(raw.do_step(t, 1e-3), "fmi2DoStep", &["StepFailed"]);
    }
    raw.ok(raw.terminate(), "terminate");
    raw.ok(raw.reset(), "reset");
    // Stop time 0.01: a step past it is refused, one up to it is fine.
    let st_ =
        st(raw.call(|f, c| unsafe {
            (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_TRUE, 0.01)
        }));
    raw.ok(st_, "setup with a stop time");
    raw.ok(raw.enter(), "enter");
    raw.ok(raw.exit(), "exit");
    raw.refused(raw.do_step(0.0, 0.02), "fmi2DoStep", &["stop time"]);
    raw.ok(raw.do_step(0.0, 0.01), "step to the stop time");
    report("discard and stop time", plant, raw.calls.get());
}

#[test]
fn bad_experiments_and_log_categories_are_refused() {
    for fmu in fmus() {
        let raw = fmu.instance("setup");
        let setup = |tol_def, tol, start, stop_def, stop| {
            st(raw.call(|f, c| unsafe {
                (f.setup_experiment)(c, tol_def, tol, start, stop_def, stop)
            }))
        };
        for tol in [f64::NAN, 0.0, -1e-6, f64::INFINITY] {
            raw.refused(
                setup(FMI2_TRUE, tol, 0.0, FMI2_FALSE, 0.0),
                "fmi2SetupExperiment",
                &["tolerance"],
            );
        }
        for start in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            raw.refused(
                setup(FMI2_FALSE, 0.0, start, FMI2_FALSE, 0.0),
                "fmi2SetupExperiment",
                &["startTime"],
            );
        }
        for stop in [-1.0, f64::NAN, f64::INFINITY] {
            raw.refused(
                setup(FMI2_FALSE, 0.0, 0.0, FMI2_TRUE, stop),
                "fmi2SetupExperiment",
                &["stopTime"],
            );
        }
        let logging = |n: usize, cats: *const *const c_char| {
            st(raw.call(|f, c| unsafe { (f.set_debug_logging)(c, FMI2_TRUE, n, cats) }))
        };
        raw.refused(
            logging(2, std::ptr::null()),
            "fmi2SetDebugLogging",
            &["categories", "NULL"],
        );
        let unknown = [c"logEvents".as_ptr(), c"logNoSuchThing".as_ptr()];
        raw.refused(
            logging(2, unknown.as_ptr()),
            "fmi2SetDebugLogging",
            &["logNoSuchThing"],
        );
        let null_name = [std::ptr::null()];
        raw.refused(
            logging(1, null_name.as_ptr()),
            "fmi2SetDebugLogging",
            &["NULL"],
        );
        let bad_utf8 = [[0xffu8, 0].as_ptr().cast::<c_char>()];
        raw.refused(
            logging(1, bad_utf8.as_ptr()),
            "fmi2SetDebugLogging",
            &["UTF-8"],
        );
        raw.ok(logging(0, std::ptr::null()), "all categories");
        raw.start();
        raw.ok(raw.step(1e-3), "doStep");
        report("experiment and logging", &fmu, raw.calls.get());
    }
}

// ---------------------------------------------------------------- fmi2Instantiate

/// fmi2Instantiate with raw arguments; frees what it returns. `Some(messages)` when it
/// returned an instance (after running a step on it), `None` when it returned NULL.
fn try_instantiate(
    fmu: &Fmu,
    name: *const c_char,
    fmu_type: Fmi2TypeRaw,
    guid: *const c_char,
    resources: *const c_char,
    callbacks: Option<&Fmi2CallbackFunctions>,
) -> (bool, Vec<Msg>) {
    let f = fmu.f();
    let cb = callbacks.map_or(std::ptr::null(), |c| c as *const _);
    // SAFETY: every pointer is NULL or valid.
    let c = unsafe { (f.instantiate)(name, fmu_type, guid, resources, cb, FMI2_FALSE, FMI2_FALSE) };
    if c.is_null() {
        return (false, Vec::new());
    }
    // SAFETY: a live instance, freed once at the end.
    unsafe {
        assert_eq!(
            st((f.setup_experiment)(
                c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0
            )),
            Fmi2Status::Ok
        );
        assert_eq!(st((f.enter_initialization_mode)(c)), Fmi2Status::Ok);
        assert_eq!(st((f.exit_initialization_mode)(c)), Fmi2Status::Ok);
        assert_eq!(st((f.do_step)(c, 0.0, 1e-3, FMI2_TRUE)), Fmi2Status::Ok);
        assert_eq!(st((f.terminate)(c)), Fmi2Status::Ok);
        (f.free_instance)(c);
    }
    (true, Vec::new())
}

#[test]
fn instantiate_refuses_bad_identity_and_callbacks_with_a_reason() {
    let all = fmus();
    for (k, fmu) in all.iter().enumerate() {
        let env = LogEnv::new();
        let cb = callbacks(&env);
        let guid = CString::new(fmu.md.guid.clone()).unwrap();
        let other_guid = CString::new(all[(k + 1) % all.len()].md.guid.clone()).unwrap();
        let cs = Fmi2Type::CoSimulation as Fmi2TypeRaw;
        let res = c"file:///tmp".as_ptr();
        let mut calls = 0;
        let mut expect_null = |name: *const c_char, ty, g: *const c_char, words: &[&str]| {
            let (made, _) = try_instantiate(fmu, name, ty, g, res, Some(&cb));
            calls += 1;
            assert!(!made, "{}: instantiated despite {words:?}", fmu.id());
            let log = env.take();
            assert!(
                log.iter().any(|m| m.status == Fmi2Status::Error as c_int
                    && m.text.contains("fmi2Instantiate")
                    && words
                        .iter()
                        .all(|w| m.text.to_lowercase().contains(&w.to_lowercase()))),
                "{}: {words:?} not in {log:?}",
                fmu.id()
            );
        };
        let name = c"x".as_ptr();
        // The plant provides Model Exchange (tested in abi_model_exchange.rs).
        if fmu.md.model_exchange_identifier.is_none() {
            expect_null(
                name,
                Fmi2Type::ModelExchange as Fmi2TypeRaw,
                guid.as_ptr(),
                &["fmuType", "Co-Simulation"],
            );
        }
        expect_null(name, 7, guid.as_ptr(), &["fmuType"]);
        expect_null(name, -1, guid.as_ptr(), &["fmuType"]);
        expect_null(name, cs, other_guid.as_ptr(), &["guid", "does not match"]);
        expect_null(name, cs, c"".as_ptr(), &["guid"]);
        expect_null(
            name,
            cs,
            c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
            &["guid"],
        );
        let bad = [0xffu8, 0xfe, 0];
        expect_null(name, cs, bad.as_ptr().cast(), &["guid"]);
        expect_null(name, cs, std::ptr::null(), &["guid", "NULL"]);
        expect_null(
            std::ptr::null(),
            cs,
            guid.as_ptr(),
            &["instanceName", "NULL"],
        );
        expect_null(c"".as_ptr(), cs, guid.as_ptr(), &["instanceName", "empty"]);
        // No callbacks or no logger: NULL (nothing to report the reason to).
        assert!(!try_instantiate(fmu, name, cs, guid.as_ptr(), res, None).0);
        let no_logger = Fmi2CallbackFunctions { logger: None, ..cb };
        assert!(!try_instantiate(fmu, name, cs, guid.as_ptr(), res, Some(&no_logger)).0);
        // canNotUseMemoryManagementFunctions = true: NULL allocateMemory / freeMemory
        // are fine (FMI 2.0 §4.3.1: the slave ignores them), as are a NULL
        // stepFinished (synchronous doStep) and a NULL environment.
        let no_memory = Fmi2CallbackFunctions {
            allocate_memory: None,
            free_memory: None,
            ..cb
        };
        assert!(try_instantiate(fmu, name, cs, guid.as_ptr(), res, Some(&no_memory)).0);
        assert!(
            fmu.md
                .co_simulation
                .as_ref()
                .unwrap()
                .can_not_use_memory_management_functions
        );
        // A non-UTF-8 instance name is fine (only used in messages).
        let odd_name = [0xffu8, b'n', 0];
        assert!(
            try_instantiate(
                fmu,
                odd_name.as_ptr().cast(),
                cs,
                guid.as_ptr(),
                res,
                Some(&cb)
            )
            .0
        );
        assert!(
            env.take()
                .iter()
                .all(|m| m.status != Fmi2Status::Error as c_int)
        );
        report("instantiate", fmu, calls + 5);
    }
}

/// The resource location is not needed by these FMUs: any value instantiates and runs.
#[test]
fn any_resource_location_instantiates_and_runs() {
    for fmu in fmus() {
        let env = LogEnv::new();
        let cb = callbacks(&env);
        let guid = CString::new(fmu.md.guid.clone()).unwrap();
        let long = CString::new(format!("file:///{}", "a/".repeat(50_000))).unwrap();
        let bad_utf8 = [b'f', b'i', 0xff, 0xfe, 0];
        let locations: Vec<*const c_char> = vec![
            std::ptr::null(),
            c"".as_ptr(),
            c"resources".as_ptr(),
            c"../x/resources/".as_ptr(),
            c"http://example.com/resources".as_ptr(),
            c"file://".as_ptr(),
            c"file:".as_ptr(),
            c"file:///nonexistent/dir/resources".as_ptr(),
            c"file://host/share/%20%ZZ%".as_ptr(),
            c"C:\\Windows\\resources".as_ptr(),
            bad_utf8.as_ptr().cast(),
            long.as_ptr(),
        ];
        for &loc in &locations {
            let (made, _) = try_instantiate(
                &fmu,
                c"res".as_ptr(),
                Fmi2Type::CoSimulation as Fmi2TypeRaw,
                guid.as_ptr(),
                loc,
                Some(&cb),
            );
            assert!(made, "{}: refused a resource location", fmu.id());
        }
        assert!(
            env.take()
                .iter()
                .all(|m| m.status != Fmi2Status::Error as c_int)
        );
        report("resource locations", &fmu, locations.len() * 6);
    }
}

/// Unsupported functions (directional derivatives where not provided, no input
/// interpolation, no asynchronous steps) refuse with the reason in every state that
/// allows them.
#[test]
fn unsupported_functions_say_so() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::StepComplete).unwrap();
        let provides = fmu
            .md
            .co_simulation
            .as_ref()
            .unwrap()
            .provides_directional_derivative;
        let directional = (!provides).then_some(Function::GetDirectionalDerivative);
        for function in directional.into_iter().chain([
            Function::SetRealInputDerivatives,
            Function::GetRealOutputDerivatives,
            Function::CancelStep,
            Function::GetStatus,
            Function::GetIntegerStatus,
            Function::GetStringStatus,
        ]) {
            let s = call_valid(&fmu, &raw, function);
            let log = raw.take_log();
            assert_eq!(s, Fmi2Status::Error, "{}", function.name());
            assert!(
                log.iter().any(|m| m.text.contains(function.name())),
                "{}: {log:?}",
                function.name()
            );
        }
        raw.ok(raw.step(1e-3), "doStep");
        report("unsupported", &fmu, raw.calls.get());
    }
}

/// Found by this suite: a subnormal LQR weight (Q1 = f64::MIN_POSITIVE / 4) made
/// TwrBaseline's fmi2ExitInitializationMode loop forever inside nalgebra's SVD (called
/// with no iteration limit from twr_control::care); the SVD is bounded now. A watchdog
/// thread turns a hang into a failure.
#[test]
fn a_subnormal_lqr_weight_does_not_hang_initialization() {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let fmus = fmus();
        let fmu = fmus.iter().find(|f| f.id() == "TwrBaseline").unwrap();
        let raw = fmu.instance("subnormal");
        assert_eq!(
            raw.set_real(fmu.vr("Q1"), f64::MIN_POSITIVE / 4.0),
            Fmi2Status::Ok
        );
        raw.init_mode();
        let _ = tx.send(raw.exit());
    });
    let status = rx.recv_timeout(std::time::Duration::from_secs(10));
    assert!(status.is_ok(), "fmi2ExitInitializationMode hangs");
}

// ---------------------------------------------------------------- numeric edges

/// Every Real output and calculated parameter, read one by one: fmi2OK with a finite
/// value, or fmi2Error naming the variable. Returns the names refused.
fn read_reals_finite_or_refused(fmu: &Fmu, raw: &Raw) -> Vec<String> {
    let mut refused = Vec::new();
    for v in fmu.vars() {
        let computed = matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        );
        if !computed || v.kind.base_type() != BaseType::Real {
            continue;
        }
        let (s, x) = raw.get_real(v.value_reference);
        match s {
            Fmi2Status::Ok => assert!(x.is_finite(), "{}: {} = {x} with fmi2OK", fmu.id(), v.name),
            _ => {
                raw.refused(s, "fmi2GetReal", &["the model computed"]);
                refused.push(v.name.clone());
            }
        }
    }
    // A Boolean output of the same pass is refused too, never read from a NaN.
    if !refused.is_empty()
        && let Some(b) = fmu.first(BaseType::Boolean, Causality::Output)
    {
        let s = raw.get_boolean(b.value_reference).0;
        raw.refused(s, "fmi2GetBoolean", &["the model computed"]);
    }
    refused
}

#[test]
fn accepted_parameters_never_give_non_finite_outputs_with_fmi2ok() {
    let fmus = fmus();
    let plant = fmus.iter().find(|f| f.is_plant()).unwrap();
    // The cases: x_dot0 = 1e300 made E = inf, M = 1e300 made N = F_t = NaN, both
    // with fmi2OK. Now fmi2ExitInitializationMode refuses them, naming the output (E) or,
    // for a parameter the model cannot compute with, the parameter (M).
    for (name, x, output) in [("x_dot0", 1e300, "`E`"), ("M", 1e300, "`M` = 1e300")] {
        let raw = plant.instance("huge");
        raw.ok(raw.set_real(plant.vr(name), x), name);
        raw.init_mode();
        let s = raw.exit();
        raw.refused(s, "fmi2ExitInitializationMode", &[output]);
        assert_eq!(
            raw.probe(),
            "InitializationMode",
            "{name}: can be corrected"
        );
        raw.ok(raw.set_real(plant.vr(name), 1.0), "a sane value");
        raw.ok(raw.exit(), "then it starts");
        assert!(read_reals_finite_or_refused(plant, &raw).is_empty());
    }
    // Every FMU, every Real input at 1e155 (LFBC's V1 overflowed with fmi2OK): each output
    // finite or refused by name; sane inputs make every read work again.
    for fmu in &fmus {
        let raw = fmu.in_state(MachineState::StepComplete).unwrap();
        let inputs: Vec<u32> = fmu
            .vars()
            .iter()
            .filter(|v| v.causality == Causality::Input && v.kind.base_type() == BaseType::Real)
            .map(|v| v.value_reference)
            .collect();
        for &vr in &inputs {
            raw.ok(raw.set_real(vr, 1e155), "a huge input is finite");
        }
        let refused = read_reals_finite_or_refused(fmu, &raw);
        eprintln!("{}: inputs at 1e155, refused {refused:?}", fmu.id());
        if fmu.id() == "TwrLfbc" {
            assert!(refused.contains(&"V1".to_owned()), "{refused:?}");
        }
        for &vr in &inputs {
            raw.ok(raw.set_real(vr, 0.0), "sane inputs");
        }
        assert!(
            read_reals_finite_or_refused(fmu, &raw).is_empty(),
            "{}",
            fmu.id()
        );
        raw.ok(raw.step(1e-3), "and the run goes on");
    }
}

#[test]
fn a_step_too_small_to_advance_the_time_is_refused() {
    for fmu in fmus() {
        let raw = fmu.instance("late");
        // Start at t = 1e17 s, where doubles are 16 s apart.
        let s = st(raw.call(|f, c| unsafe {
            (f.setup_experiment)(c, FMI2_FALSE, 0.0, 1e17, FMI2_FALSE, 0.0)
        }));
        raw.ok(s, "setup at 1e17");
        raw.ok(raw.enter(), "enter");
        raw.ok(raw.exit(), "exit");
        raw.refused(
            raw.do_step(1e17, 1.0),
            "fmi2DoStep",
            &["too small to advance", "1e17"],
        );
        let (s, t) = raw.real_status(KIND_LAST_SUCCESSFUL_TIME);
        raw.ok(s, "status");
        assert_eq!(t, 1e17, "{}: the time did not move", fmu.id());
        // A step the doubles can represent advances (or fails honestly in the model).
        let s = raw.do_step(1e17, 64.0);
        raw.take_log();
        if s == Fmi2Status::Ok {
            assert_eq!(raw.real_status(KIND_LAST_SUCCESSFUL_TIME).1, 1e17 + 64.0);
        }
        report("step too small", &fmu, raw.calls.get());
    }
}

/// FMIL and tools built on it (the FMU Compliance Checker) end a run whose
/// fmi2ExitInitializationMode was refused with fmi2Terminate: accepted there, and only
/// there (Initialization Mode otherwise refuses it, as FMI 2.0 says).
#[test]
fn terminate_is_accepted_after_a_refused_exit_initialization_mode() {
    for fmu in fmus() {
        let raw = fmu.in_state(MachineState::InitializationMode).unwrap();
        raw.refused(
            raw.terminate(),
            "fmi2Terminate",
            &["not allowed", "InitializationMode"],
        );
        // The first Real parameter whose extreme value makes the start fail.
        let mut failed = None;
        'search: for v in fmu.vars() {
            if v.causality != Causality::Parameter || v.kind.base_type() != BaseType::Real {
                continue;
            }
            for x in [1e300, -1e300, 0.0] {
                let raw = fmu.instance("bad-start");
                if raw.set_real(v.value_reference, x) != Fmi2Status::Ok {
                    continue;
                }
                raw.init_mode();
                if raw.exit() == Fmi2Status::Error {
                    failed = Some((raw, v.name.clone()));
                    break 'search;
                }
            }
        }
        // The hardware's rules are all declared bounds (fmi2SetReal refuses what would
        // fail): no single value fails its start, and the core it shares is tested here
        // through the others.
        let Some((raw, name)) = failed else {
            assert!(
                matches!(fmu.entry.kind, twr_pack::registry::FmuKind::Hardware(_)),
                "{}: no parameter fails the start",
                fmu.id()
            );
            continue;
        };
        raw.take_log();
        raw.ok(
            raw.terminate(),
            &format!("terminate after {name} failed the start"),
        );
        assert_eq!(raw.probe(), "StepFailed|Terminated");
        raw.ok(raw.reset(), "reset");
        raw.start();
        raw.ok(raw.step(1e-3), "a new run");
        report("terminate after a failed start", &fmu, raw.calls.get());
    }
}
