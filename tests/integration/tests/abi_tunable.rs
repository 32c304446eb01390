//! Tunable parameters through the raw C ABI, for every registered FMU: a parameter
//! declared `tunable` and set between steps takes effect at once, exactly as if the
//! instance had been started with the new value (same inputs, so the same dynamic state:
//! bit-identical outputs from then on); a value a rule refuses is refused with a message,
//! and the instance continues as if the call had not been made.

mod abi_support;

use abi_support::*;
use twr_fmi2::types::Fmi2Status;
use twr_import::model_description::{BaseType, Causality, Variability, VariableKind};

const H: f64 = 1e-3;
const STEPS_BEFORE: usize = 20;
const STEPS_AFTER: usize = 20;

/// The inputs at step `k`: small, smooth and different per input, so a controller's
/// integral and odometry move; before the tuning the plant's torque stays below every
/// limit tried (0.005 < 0.01 N m), after it the new limit binds.
fn drive(fmu: &Fmu, raw: &Raw, k: usize) {
    let amplitude = if k < STEPS_BEFORE { 0.005 } else { 0.02 };
    for (i, v) in fmu
        .vars()
        .iter()
        .filter(|v| v.causality == Causality::Input && v.kind.base_type() == BaseType::Real)
        .enumerate()
    {
        let x = amplitude * ((k as f64) * 0.3 + i as f64).sin();
        assert_eq!(raw.set_real(v.value_reference, x), Fmi2Status::Ok);
    }
}

/// Every Real output, as bits.
fn outputs(fmu: &Fmu, raw: &Raw) -> Vec<u64> {
    fmu.md
        .output_variables()
        .filter(|v| v.kind.base_type() == BaseType::Real)
        .map(|v| {
            let (s, x) = raw.get_real(v.value_reference);
            assert_eq!(s, Fmi2Status::Ok, "{}: {}", v.name, raw.log_text());
            x.to_bits()
        })
        .collect()
}

/// Steps `from..to` with the drive, collecting the outputs after each input.
fn run(fmu: &Fmu, raw: &Raw, from: usize, to: usize) -> Vec<Vec<u64>> {
    (from..to)
        .map(|k| {
            drive(fmu, raw, k);
            let out = outputs(fmu, raw);
            assert_eq!(
                raw.do_step(k as f64 * H, H),
                Fmi2Status::Ok,
                "{}",
                raw.log_text()
            );
            out
        })
        .collect()
}

/// A valid other value: a torque limit of 0.01 N m (binding after the tuning), else
/// larger by a quarter, or 0.01 from zero (a design slope).
fn retuned(name: &str, start: f64) -> f64 {
    if name == "T_max" || start == 0.0 {
        0.01
    } else {
        start * 1.25
    }
}

#[test]
fn a_tuned_parameter_acts_as_if_it_had_been_set_from_the_start() {
    let mut tuned = 0;
    for fmu in fmus() {
        let mut changes_something = false;
        let tunables: Vec<_> = fmu
            .vars()
            .iter()
            .filter(|v| {
                v.causality == Causality::Parameter && v.variability == Variability::Tunable
            })
            .collect();
        assert!(!tunables.is_empty(), "{}: no tunable parameter", fmu.id());
        for v in tunables {
            let VariableKind::Real {
                start: Some(start), ..
            } = v.kind
            else {
                panic!(
                    "{}: tunable {} is not a Real with a start",
                    fmu.id(),
                    v.name
                );
            };
            let new = retuned(&v.name, start);
            // A: started with the default, tuned after STEPS_BEFORE steps.
            let a = fmu.instance("tuned");
            a.start();
            run(&fmu, &a, 0, STEPS_BEFORE);
            let s = a.set_real(v.value_reference, new);
            assert_eq!(
                s,
                Fmi2Status::Ok,
                "{}.{} = {new}: {}",
                fmu.id(),
                v.name,
                a.log_text()
            );
            let after = run(&fmu, &a, STEPS_BEFORE, STEPS_BEFORE + STEPS_AFTER);
            // B: started with the new value.
            let b = fmu.instance("from the start");
            b.init_mode();
            assert_eq!(b.set_real(v.value_reference, new), Fmi2Status::Ok);
            assert_eq!(b.exit(), Fmi2Status::Ok, "{}", b.log_text());
            run(&fmu, &b, 0, STEPS_BEFORE);
            let expected = run(&fmu, &b, STEPS_BEFORE, STEPS_BEFORE + STEPS_AFTER);
            assert_eq!(
                after,
                expected,
                "{}.{}: tuned != set from the start",
                fmu.id(),
                v.name
            );
            // C: never tuned.
            let c = fmu.instance("untouched");
            c.start();
            run(&fmu, &c, 0, STEPS_BEFORE);
            changes_something |= run(&fmu, &c, STEPS_BEFORE, STEPS_BEFORE + STEPS_AFTER) != after;
            tuned += 1;
        }
        assert!(
            changes_something,
            "{}: no tuning changed an output",
            fmu.id()
        );
    }
    assert!(tuned >= 15, "{tuned} tunable parameters");
}

#[test]
fn a_refused_tuning_keeps_the_old_value_and_the_run() {
    for fmu in fmus() {
        // Beyond a declared min (the robot's FMUs have a tunable T_max > 0, the hardware
        // its first tunable with a minimum), and for the LFBC a value its own rule
        // refuses (guard < k1 - 1 = 0.5).
        let below_min = fmu
            .vars()
            .iter()
            .filter(|v| {
                v.causality == Causality::Parameter && v.variability == Variability::Tunable
            })
            .find_map(|v| match v.kind {
                VariableKind::Real { min: Some(min), .. }
                    if v.name == "T_max" || !fmu.md.variables.iter().any(|w| w.name == "T_max") =>
                {
                    Some((v.name.as_str(), min - 1.0))
                }
                _ => None,
            })
            .unwrap_or_else(|| panic!("{}: no tunable parameter with a minimum", fmu.id()));
        let mut refusals = vec![(below_min.0, below_min.1, "minimum")];
        if fmu.id() == "TwrLfbc" {
            refusals.push(("guard", 0.75, "guard"));
        }
        for (name, value, word) in refusals {
            let a = fmu.instance("refused");
            let c = fmu.instance("untouched");
            for raw in [&a, &c] {
                raw.start();
                run(&fmu, raw, 0, STEPS_BEFORE);
            }
            let s = a.set_real(fmu.vr(name), value);
            a.refused(s, "fmi2SetReal", &[name, word]);
            assert_eq!(a.get_real(fmu.vr(name)).1, c.get_real(fmu.vr(name)).1);
            let after = run(&fmu, &a, STEPS_BEFORE, STEPS_BEFORE + STEPS_AFTER);
            let expected = run(&fmu, &c, STEPS_BEFORE, STEPS_BEFORE + STEPS_AFTER);
            assert_eq!(
                after,
                expected,
                "{}.{name}: a refused tuning changed the run",
                fmu.id()
            );
        }
    }
}

#[test]
fn fixed_parameters_stay_fixed_after_initialization() {
    for fmu in fmus() {
        let raw = fmu.instance("fixed");
        raw.start();
        // The robot's mass, or the first fixed Real parameter.
        let fixed = fmu
            .vars()
            .iter()
            .filter(|v| {
                v.causality == Causality::Parameter
                    && v.variability == Variability::Fixed
                    && v.kind.base_type() == BaseType::Real
            })
            .map(|v| v.name.as_str())
            .find(|n| *n == "M" || fmu.md.find("M").is_none())
            .unwrap_or_else(|| panic!("{}: no fixed Real parameter", fmu.id()));
        let s = raw.set_real(fmu.vr(fixed), 0.5);
        raw.refused(s, "fmi2SetReal", &[fixed]);
    }
}
