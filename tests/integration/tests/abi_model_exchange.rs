//! Model Exchange and directional derivatives through the raw C ABI: the calling
//! sequence against the standard's table, every ME function refused where the table
//! forbids it (and in Co-Simulation instances), NULL and short arrays, non-finite states
//! and times, bad references for fmi2GetDirectionalDerivative; then the exact directional
//! derivatives against central differences of the FMU's own derivatives, and ME against
//! CS at the same state. Every refused call returns fmi2Error with a message naming the
//! function and leaves the instance as it was.

mod abi_support;

use abi_support::*;
use twr_fmi2::state_machine::{Function, Interface, MachineState};
use twr_fmi2::types::Fmi2Status;

fn plant() -> Fmu {
    fmus().into_iter().find(Fmu::is_plant).expect("TwrPlant")
}

/// The plant's states and derivatives, by name.
const STATES: [&str; 5] = ["x", "x_dot", "theta", "theta_dot", "phi"];
const DERIVATIVES: [&str; 5] = [
    "der_x",
    "der_x_dot",
    "der_theta",
    "der_theta_dot",
    "der_phi",
];

#[test]
fn the_state_table_is_the_fmi2_model_exchange_table() {
    assert_eq!(
        MODEL_EXCHANGE_SPEC.len(),
        41,
        "every function taking an instance"
    );
    assert_eq!(Interface::ModelExchange.states(), MODEL_EXCHANGE_STATES);
    for &(function, row) in MODEL_EXCHANGE_SPEC {
        for (state, &allowed) in MODEL_EXCHANGE_STATES.iter().zip(&row) {
            let deviation = function == Function::FreeInstance && *state == MachineState::Fatal;
            assert_eq!(
                function.allowed_in(Interface::ModelExchange, *state),
                (allowed == 1) != deviation,
                "{} in {}: twr_fmi2::state_machine disagrees with FMI 2.0 §3.2.3",
                function.name(),
                state.name()
            );
        }
        // No Model Exchange function exists for a Co-Simulation instance.
        if MODEL_EXCHANGE_SPEC.iter().position(|(f, _)| *f == function) >= Some(31) {
            for state in MachineState::ALL {
                assert!(!function.allowed_in(Interface::CoSimulation, state));
            }
        }
    }
}

#[test]
fn the_md_declares_what_the_library_exports() {
    for fmu in fmus() {
        let declares = fmu.md.model_exchange_identifier.is_some();
        assert_eq!(declares, fmu.lib.model_exchange.is_some(), "{}", fmu.id());
        assert_eq!(
            declares,
            fmu.is_plant(),
            "{}: only the plant is ME",
            fmu.id()
        );
        if declares {
            assert_eq!(fmu.md.number_of_event_indicators, 3);
            let states: Vec<&str> = fmu
                .md
                .continuous_states()
                .iter()
                .map(|&(s, _)| fmu.md.variables[s].name.as_str())
                .collect();
            assert_eq!(states, STATES);
        }
    }
}

/// Every function in every Model Exchange state where the table forbids it.
#[test]
fn every_function_is_refused_in_every_model_exchange_state_the_standard_forbids() {
    let fmu = plant();
    let mut calls = 0;
    for (k, &state) in MODEL_EXCHANGE_STATES.iter().enumerate() {
        let Some(raw) = fmu.in_model_exchange_state(state) else {
            assert_eq!(state, MachineState::Fatal, "cannot reach {state:?}");
            continue;
        };
        let before = raw.probe_model_exchange();
        for &(function, row) in MODEL_EXCHANGE_SPEC {
            if function == Function::FreeInstance || row[k] == 1 {
                continue;
            }
            let status = call_valid(&fmu, &raw, function);
            raw.refused(
                status,
                function.name(),
                &["not allowed", state.name(), "Model Exchange"],
            );
            assert_eq!(
                raw.probe_model_exchange(),
                before,
                "after {}",
                function.name()
            );
        }
        // What the state allows still works.
        match state {
            MachineState::Instantiated => {
                raw.start_continuous();
                raw.ok(raw.completed_integrator_step(), "a run after refusals");
            }
            MachineState::InitializationMode => raw.ok(raw.exit(), "exit after refusals"),
            MachineState::EventMode => raw.ok(raw.enter_continuous_time_mode(), "to CT"),
            MachineState::ContinuousTimeMode => raw.ok(raw.derivatives(5).0, "derivatives"),
            MachineState::Terminated | MachineState::Error => {
                raw.ok(raw.get_real(fmu.vr("x")).0, "values readable");
                raw.ok(raw.reset(), "reset");
                raw.start_continuous();
            }
            MachineState::Fatal => {}
            other => unreachable!("{other:?}"),
        }
        calls += raw.calls.get();
    }
    eprintln!("model exchange calling sequence: {calls} checked calls");
}

/// A Co-Simulation instance of the plant refuses every Model Exchange function, and
/// the controllers refuse to be instantiated for Model Exchange.
#[test]
fn model_exchange_is_refused_where_it_does_not_apply() {
    let fmu = plant();
    let raw = fmu.instance("cs");
    raw.start();
    for &(function, _) in &MODEL_EXCHANGE_SPEC[31..] {
        let status = call_valid(&fmu, &raw, function);
        raw.refused(status, function.name(), &["not allowed", "Co-Simulation"]);
    }
    raw.ok(raw.step(1e-3), "the CS run goes on");
    for fmu in fmus().into_iter().filter(|f| !f.is_plant()) {
        let messages = Raw::new_model_exchange(&fmu, "me").err().expect("refused");
        assert!(
            messages
                .iter()
                .any(|m| m.text.contains("fmi2Instantiate")
                    && m.text.contains("Co-Simulation FMU only")),
            "{}: {messages:?}",
            fmu.id()
        );
    }
    // An fmuType outside the enum, for the plant.
    let messages = Raw::new_as(&fmu, "odd", &fmu.md.guid, 7)
        .err()
        .expect("refused");
    assert!(
        messages
            .iter()
            .any(|m| m.text.contains("neither fmi2ModelExchange")),
        "{messages:?}"
    );
}

/// NULL and short arrays, non-finite states and time: refused, nothing changed.
#[test]
fn model_exchange_arguments_are_checked() {
    let fmu = plant();
    let raw = fmu
        .in_model_exchange_state(MachineState::ContinuousTimeMode)
        .unwrap();
    let (_, x0) = raw.states(5);
    let n = std::ptr::null_mut();
    type Case<'a> = (
        &'static str,
        Box<dyn Fn() -> Fmi2Status + 'a>,
        &'static [&'static str],
    );
    let cases: Vec<Case> = vec![
        (
            "fmi2SetContinuousStates",
            Box::new(|| raw.set_states(&x0[..4])),
            &["nx", "5 continuous states"],
        ),
        (
            "fmi2SetContinuousStates",
            Box::new(|| raw.set_states(&[0.0, f64::NAN, 0.0, 0.0, 0.0])),
            &["x_dot", "not a finite number"],
        ),
        (
            "fmi2SetContinuousStates",
            Box::new(|| {
                st(
                    raw.call_me(|f, c| unsafe {
                        (f.set_continuous_states)(c, std::ptr::null(), 5)
                    }),
                )
            }),
            &["NULL", "5 values"],
        ),
        (
            "fmi2GetContinuousStates",
            Box::new(|| raw.states(6).0),
            &["nx", "5 continuous states"],
        ),
        (
            "fmi2GetContinuousStates",
            Box::new(|| st(raw.call_me(|f, c| unsafe { (f.get_continuous_states)(c, n, 5) }))),
            &["NULL"],
        ),
        (
            "fmi2GetDerivatives",
            Box::new(|| raw.derivatives(0).0),
            &["nx", "0"],
        ),
        (
            "fmi2GetDerivatives",
            Box::new(|| st(raw.call_me(|f, c| unsafe { (f.get_derivatives)(c, n, 5) }))),
            &["NULL"],
        ),
        (
            "fmi2GetEventIndicators",
            Box::new(|| raw.event_indicators(2).0),
            &["ni", "3 event indicators"],
        ),
        (
            "fmi2GetEventIndicators",
            Box::new(|| st(raw.call_me(|f, c| unsafe { (f.get_event_indicators)(c, n, 3) }))),
            &["NULL"],
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            Box::new(|| raw.nominals(4).0),
            &["nx"],
        ),
        (
            "fmi2SetTime",
            Box::new(|| raw.set_time(f64::INFINITY)),
            &["time", "finite"],
        ),
        (
            "fmi2SetTime",
            Box::new(|| raw.set_time(f64::NAN)),
            &["time", "finite"],
        ),
        (
            "fmi2CompletedIntegratorStep",
            Box::new(|| {
                st(raw.call_me(|f, c| unsafe {
                    (f.completed_integrator_step)(c, 1, std::ptr::null_mut(), std::ptr::null_mut())
                }))
            }),
            &["enterEventMode", "NULL"],
        ),
    ];
    for (function, call, words) in &cases {
        raw.refused(call(), function, words);
        let (s, x) = raw.states(5);
        assert_eq!(
            (s, x.clone()),
            (Fmi2Status::Ok, x0.clone()),
            "{function} changed the states"
        );
    }
    raw.ok(raw.enter_event_mode(), "enter event mode");
    raw.refused(
        st(raw.call_me(|f, c| unsafe { (f.new_discrete_states)(c, std::ptr::null_mut()) })),
        "fmi2NewDiscreteStates",
        &["fmi2eventInfo", "NULL"],
    );
    raw.ok(raw.new_discrete_states().0, "an event after the refusal");
    // A state far from anything sensible gives finite numbers or a clear error, never a
    // crash: the body lies below the ground (allowed as a state; the indicator says so).
    raw.ok(raw.enter_continuous_time_mode(), "back to CT");
    raw.ok(
        raw.set_states(&[0.0, 0.0, 3.0, 0.0, 0.0]),
        "a state below the ground",
    );
    let (s, z) = raw.event_indicators(3);
    raw.ok(s, "indicators below the ground");
    assert!(
        z[0] < 0.0,
        "the fall indicator is negative below the ground: {z:?}"
    );
}

/// fmi2GetDirectionalDerivative refuses what is not a derivative of an unknown along
/// knowns, in both interfaces; the controllers do not provide it.
#[test]
fn directional_derivative_arguments_are_checked() {
    let fmu = plant();
    for raw in [
        fmu.in_model_exchange_state(MachineState::ContinuousTimeMode)
            .unwrap(),
        {
            let raw = fmu.instance("cs");
            raw.start();
            raw
        },
    ] {
        let (x, t, m) = (fmu.vr("x"), fmu.vr("T"), fmu.vr("M"));
        let unknown_vr = fmu.unknown_vr();
        let fallen = fmu.vr("fallen");
        type Case<'a> = (Box<dyn Fn() -> Fmi2Status + 'a>, &'static [&'static str]);
        let cases: Vec<Case> = vec![
            (
                Box::new(|| raw.directional(&[unknown_vr], &[t], &[1.0]).0),
                &["value reference", "unknown"],
            ),
            (
                Box::new(|| raw.directional(&[x], &[unknown_vr], &[1.0]).0),
                &["value reference", "unknown"],
            ),
            (
                Box::new(|| raw.directional(&[x], &[m], &[1.0]).0),
                &["`M`", "inputs and continuous states"],
            ),
            (
                Box::new(|| raw.directional(&[t], &[x], &[1.0]).0),
                &["`T`", "outputs and state derivatives"],
            ),
            (
                Box::new(|| raw.directional(&[fallen], &[t], &[1.0]).0),
                &["`fallen`", "Boolean"],
            ),
            (
                Box::new(|| raw.directional(&[x], &[t], &[f64::NAN]).0),
                &["`T`", "not a finite number"],
            ),
            (
                Box::new(|| {
                    st(raw.call(|f, c| unsafe {
                        (f.get_directional_derivative)(c, &x, 1, &t, 1, std::ptr::null(), &mut 0.0)
                    }))
                }),
                &["dvKnown", "NULL"],
            ),
            (
                Box::new(|| {
                    st(raw.call(|f, c| unsafe {
                        (f.get_directional_derivative)(c, &x, 1, &t, 1, &1.0, std::ptr::null_mut())
                    }))
                }),
                &["dvUnknown", "NULL"],
            ),
        ];
        for (call, words) in &cases {
            raw.refused(call(), "fmi2GetDirectionalDerivative", words);
        }
        raw.ok(
            raw.directional(&[x], &[t], &[1.0]).0,
            "a valid call after refusals",
        );
    }
    // Every controller provides them (the hardware's sample-and-hold parts do not).
    for fmu in fmus().into_iter().filter(|f| f.entry.kind.is_controller()) {
        let cs = fmu.md.co_simulation.as_ref().unwrap();
        assert!(cs.provides_directional_derivative, "{}", fmu.id());
    }
}

/// The controllers' directional derivatives: every Real output along every input equals
/// the Richardson-extrapolated central difference of fmi2GetReal after
/// fmi2SetReal, at random inputs (torque limit not binding, and binding), for the gain
/// schedule and the LFBC with the measured alpha and with the wheel odometry on the bump
/// (the LFBC off its design slope: the construction moving with alpha).
#[test]
fn controller_directional_derivatives_match_differences_of_the_outputs() {
    use twr_import::model_description::{BaseType, Causality};
    let mut rng = Lcg(11);
    let (mut worst, mut checked, mut kinks) = (0f64, 0, 0);
    for fmu in fmus() {
        let cs = fmu.md.co_simulation.as_ref().unwrap();
        if fmu.is_plant() || !cs.provides_directional_derivative {
            continue;
        }
        let pick =
            |pred: &dyn Fn(&twr_import::model_description::ScalarVariable) -> bool| -> Vec<u32> {
                fmu.vars()
                    .iter()
                    .filter(|v| pred(v))
                    .map(|v| v.value_reference)
                    .collect()
            };
        let inputs = pick(&|v| v.causality == Causality::Input);
        let outputs =
            pick(&|v| v.causality == Causality::Output && v.kind.base_type() == BaseType::Real);
        // The odometry starts on the bump's flank; phi stays within one RK4 substep of
        // the start (0.02 rad): beyond, the substep count changes with phi and the map
        // jumps by the RK4 error, which a difference quotient across it would measure.
        let setups: Vec<Vec<(&str, i32)>> = if matches!(fmu.id(), "TwrGainScheduled" | "TwrLfbc") {
            vec![
                vec![],
                vec![("alpha_source", 2), ("terrain", 3), ("preset", 3)],
            ]
        } else {
            vec![vec![]]
        };
        for setup in &setups {
            for t_max in [1e4, 2.0] {
                let raw = fmu.instance("dd");
                for (name, value) in setup {
                    raw.ok(raw.set_integer(fmu.vr(name), *value), name);
                }
                raw.ok(raw.set_real(fmu.vr("T_max"), t_max), "T_max");
                if !setup.is_empty() {
                    raw.ok(raw.set_real(fmu.vr("x0"), 1.5), "x0");
                }
                raw.start();
                for _ in 0..25 {
                    let u: Vec<f64> = inputs
                        .iter()
                        .map(|&vr| match fmu.vars()[vr as usize].name.as_str() {
                            "theta" => rng.range(-0.3, 0.3),
                            // Inside one cell of the gain schedule (knots every 5 deg)
                            // and below the Table 2-1 slope limit of the LFBC.
                            "alpha" => rng.range(0.01, 0.08),
                            "phi" => rng.range(-0.018, 0.018),
                            _ => rng.range(-1.0, 1.0),
                        })
                        .collect();
                    let read = |u: &[f64]| -> Vec<f64> {
                        for (&vr, &v) in inputs.iter().zip(u) {
                            raw.ok(raw.set_real(vr, v), "input");
                        }
                        outputs.iter().map(|&o| raw.get_real(o).1).collect()
                    };
                    for (j, &k) in inputs.iter().enumerate() {
                        let at = read(&u);
                        let (s, exact) = raw.directional(&outputs, &[k], &[1.0]);
                        raw.ok(s, "directional derivative");
                        let cd = |h: f64| -> Vec<f64> {
                            let (mut p, mut m) = (u.clone(), u.clone());
                            p[j] += h;
                            m[j] -= h;
                            let (a, b) = (read(&p), read(&m));
                            a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * h)).collect()
                        };
                        // Richardson to sixth order: the LFBC's construction bends
                        // quickly in alpha near the slope limit.
                        let (c1, c2, c3) = (cd(1e-3), cd(5e-4), cd(2.5e-4));
                        for (i, e) in exact.iter().enumerate() {
                            let r1 = (4.0 * c2[i] - c1[i]) / 3.0;
                            let r2 = (4.0 * c3[i] - c2[i]) / 3.0;
                            let numeric = (16.0 * r2 - r1) / 15.0;
                            // Below 1e-5 of the value, the quotient's rounding (about
                            // 1e-12 of the value at these steps) is what one would measure.
                            let scale = e.abs().max(1e-5 * at[i].abs().max(1.0));
                            // Two Richardson estimates that disagree: a kink (the torque
                            // limit, a knot of a table) inside the window of +-1e-3, where
                            // no difference quotient measures the derivative. Counted,
                            // and bounded below.
                            if (r1 - r2).abs() > 1e-4 * scale {
                                kinks += 1;
                                continue;
                            }
                            worst = worst.max((e - numeric).abs() / scale);
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert!(checked > 0);
    assert!(
        kinks * 50 <= checked,
        "{kinks} kinks in {checked} derivatives: more than 2 % not smooth"
    );
    assert!(worst < 1e-7, "worst relative difference {worst:e}");
    eprintln!(
        "controller directional derivatives vs differences: worst {worst:.2e} over {checked} entries ({kinks} with a kink in the window, skipped)"
    );
}

/// A small deterministic generator (no dependency for a test helper).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Through the ABI, on the bump: the Jacobian of the derivatives by
/// fmi2GetDirectionalDerivative (ME) equals central differences of fmi2GetDerivatives at
/// random states and torques, and the CS instance gives the same numbers at that state.
#[test]
fn directional_derivatives_match_differences_of_the_derivatives() {
    let fmu = plant();
    let (states, derivatives): (Vec<u32>, Vec<u32>) = (
        STATES.iter().map(|n| fmu.vr(n)).collect(),
        DERIVATIVES.iter().map(|n| fmu.vr(n)).collect(),
    );
    let t = fmu.vr("T");
    let me = Raw::new_model_exchange(&fmu, "jac").unwrap();
    me.set_integer(fmu.vr("terrain"), 3);
    me.set_integer(fmu.vr("preset"), 2);
    me.start_continuous();
    let mut rng = Lcg(7);
    let mut worst = 0f64;
    for _ in 0..40 {
        let x = [
            rng.range(0.5, 3.5),
            rng.range(-1.5, 1.5),
            rng.range(-0.8, 0.8),
            rng.range(-2.0, 2.0),
            rng.range(-3.0, 3.0),
        ];
        let torque = rng.range(-5.0, 5.0);
        me.ok(me.set_real(t, torque), "T");
        me.ok(me.set_states(&x), "states");
        let mut known = states.clone();
        known.push(t);
        for (j, &k) in known.iter().enumerate() {
            let (s, exact) = me.directional(&derivatives, &[k], &[1.0]);
            me.ok(s, "directional derivative");
            let h = 1e-6;
            let eval = |d: f64| {
                let mut y = x;
                let mut tq = torque;
                if j < 5 {
                    y[j] += d
                } else {
                    tq += d
                }
                me.ok(me.set_real(t, tq), "T");
                me.ok(me.set_states(&y), "states");
                me.derivatives(5).1
            };
            let (p, m) = (eval(h), eval(-h));
            me.ok(me.set_real(t, torque), "T");
            me.ok(me.set_states(&x), "states");
            let scale = exact.iter().fold(1e-3f64, |a, v| a.max(v.abs()));
            for i in 0..5 {
                let numeric = (p[i] - m[i]) / (2.0 * h);
                worst = worst.max((exact[i] - numeric).abs() / scale);
            }
        }
    }
    assert!(worst < 1e-6, "worst relative difference {worst:e}");
    eprintln!(
        "ABI directional derivatives vs central differences: worst {worst:.2e} over 40 states x 6 knowns"
    );

    // A Co-Simulation instance at the same start gives the same numbers, bit for bit.
    let cs = fmu.instance("cs-jac");
    let me = Raw::new_model_exchange(&fmu, "me-jac").unwrap();
    for raw in [&cs, &me] {
        raw.set_integer(fmu.vr("terrain"), 3);
        raw.set_integer(fmu.vr("preset"), 3);
        raw.set_real(fmu.vr("x0"), 1.3);
        raw.set_real(fmu.vr("x_dot0"), 0.4);
        raw.set_real(fmu.vr("theta0"), 0.1);
        raw.set_real(t, 2.0);
        raw.start();
    }
    let outputs: Vec<u32> = [
        "x",
        "phi_dot",
        "alpha",
        "alpha_dot",
        "z",
        "E",
        "P_motor",
        "N",
        "F_t",
    ]
    .iter()
    .map(|n| fmu.vr(n))
    .chain(derivatives.iter().copied())
    .collect();
    for &k in states.iter().chain([&t]) {
        let (a, b) = (
            cs.directional(&outputs, &[k], &[1.0]),
            me.directional(&outputs, &[k], &[1.0]),
        );
        assert_eq!(a, b, "CS and ME along vr {k}");
        assert_eq!(a.0, Fmi2Status::Ok, "{}", cs.log_text());
    }
}
