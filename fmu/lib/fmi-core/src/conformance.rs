//! Checks an FMU crate runs in its own tests: the declarations of its variable table and
//! the rules of its [`Model::initialize`] must agree, so the modelDescription an importer
//! reads cannot promise what the FMU refuses, nor refuse what it accepts.

use crate::model::{Experiment, Model};
use crate::values::{Value, Values};
use crate::variable::{Causality, Start, Twin, VarType, Variable};

/// Every parameter's declared `min`/`max` against `initialize`: the bound itself is never
/// refused by that parameter's own rule, and the next value beyond it (the adjacent
/// double, or the integer beyond) is refused by it (a message "parameter `NAME` = ...").
/// Contexts: the start values under every combination of the Enumeration parameters'
/// items, since a rule may apply under some only (the slope only on an incline).
/// The value beyond must be refused in at least one context, the bound in none.
///
/// Returns the number of bounds checked, or what disagrees.
pub fn declared_bounds_agree<M: Model>() -> Result<usize, String> {
    let table = M::variables();
    // Every combination of the Enumeration parameters' items (a few dozen: the terrain
    // kind, the preset, a schedule source).
    let mut contexts = vec![Values::start(table)];
    for v in table {
        if let (Causality::Parameter, VarType::Enumeration(e)) = (v.causality, v.ty) {
            contexts = contexts
                .iter()
                .flat_map(|base| {
                    (1..=e.items.len() as i32).map(move |item| {
                        let mut values = base.clone();
                        *values.slot_mut(v.vr) = Value::Integer(item);
                        values
                    })
                })
                .collect();
        }
    }
    let mut checked = 0;
    for v in table.iter().filter(|v| v.causality == Causality::Parameter) {
        for (bound, beyond, side) in bounds_of(v) {
            // The rule of the parameter alone ("parameter `M` = 0 ..."), not one of a group.
            let named = format!("parameter `{}` =", v.name);
            let mut refused_beyond = false;
            for context in &contexts {
                let run = |value: &Value| {
                    let mut values = context.clone();
                    *values.slot_mut(v.vr) = value.clone();
                    crate::model::initialize::<M>(&values, &Experiment::default()).err()
                };
                if let Some(message) = run(&bound).filter(|m| m.contains(&named)) {
                    return Err(format!(
                        "{}: the declared {side} {bound:?} is refused by initialize: {message}",
                        v.name
                    ));
                }
                refused_beyond |= run(&beyond).is_some_and(|m| m.contains(&named));
            }
            if !refused_beyond {
                return Err(format!(
                    "{}: {beyond:?}, beyond the declared {side} {bound:?}, is accepted by initialize in every context: the declaration is stricter than the rule",
                    v.name
                ));
            }
            checked += 1;
        }
    }
    Ok(checked)
}

/// (bound, the value just beyond it, "min" or "max") of each declared bound of `v`.
fn bounds_of(v: &Variable) -> Vec<(Value, Value, &'static str)> {
    let mut out = Vec::new();
    match v.ty {
        VarType::Real { min, max, .. } => {
            if let Some(lo) = min {
                out.push((Value::Real(lo), Value::Real(lo.next_down()), "min"));
            }
            if let Some(hi) = max {
                out.push((Value::Real(hi), Value::Real(hi.next_up()), "max"));
            }
        }
        VarType::Integer { min, max } => {
            if let Some(lo) = min.filter(|&m| m > i32::MIN) {
                out.push((Value::Integer(lo), Value::Integer(lo - 1), "min"));
            }
            if let Some(hi) = max.filter(|&m| m < i32::MAX) {
                out.push((Value::Integer(hi), Value::Integer(hi + 1), "max"));
            }
        }
        _ => {}
    }
    out
}

/// Every Enumeration parameter has its Integer twin and they mean the same (so a tool
/// without Enumerations reaches every setting, and the two cannot drift apart):
/// - each Enumeration parameter `e` has exactly one twin (an Integer parameter of the
///   same variability, start 0, min 0, max the number of items) and each twin names an
///   Enumeration parameter of the table with its type;
/// - for every item k, the model built with `e = k` and the one built with the twin = k
///   (`e` at its start) compute the same outputs and calculated parameters, or are
///   refused with the same message;
/// - the twin and `e` set to two different items are refused, naming both.
///
/// Returns the number of (Enumeration, item) pairs compared, or what disagrees.
pub fn enumeration_twins_agree<M: Model>() -> Result<usize, String> {
    let table = M::variables();
    for twin in table {
        let Some(Twin { of, ty }) = twin.twin_of else {
            continue;
        };
        match table.iter().find(|v| v.name == of) {
            Some(e) if e.causality == Causality::Parameter && e.ty == VarType::Enumeration(ty) => {}
            _ => {
                return Err(format!(
                    "{}: twin of `{of}`, which is no Enumeration parameter of type {}",
                    twin.name, ty.name
                ));
            }
        }
    }
    let mut compared = 0;
    for e in table.iter().filter(|v| v.causality == Causality::Parameter) {
        let VarType::Enumeration(ty) = e.ty else {
            continue;
        };
        let twins: Vec<&Variable> = table
            .iter()
            .filter(|t| t.twin_of.is_some_and(|t| t.of == e.name))
            .collect();
        let [twin] = twins[..] else {
            return Err(format!(
                "`{}`: {} Integer twins, not one",
                e.name,
                twins.len()
            ));
        };
        let items = ty.items.len() as i32;
        let declared = (twin.ty, twin.causality, twin.variability, twin.start);
        let expected = (
            VarType::Integer {
                min: Some(0),
                max: Some(items),
            },
            Causality::Parameter,
            e.variability,
            Some(Start::Integer(0)),
        );
        if declared != expected {
            return Err(format!(
                "{}: declared {declared:?}, a twin of `{}` must be {expected:?}",
                twin.name, e.name
            ));
        }
        let start = Values::start(table);
        let built = |vr: u32, item: i32| {
            let mut values = start.clone();
            *values.slot_mut(vr) = Value::Integer(item);
            crate::model::initialize::<M>(&values, &Experiment::default()).map(|model| {
                model.update_outputs(&mut values);
                computed(table, &values)
            })
        };
        for item in 1..=items {
            let (by_enumeration, by_twin) = (built(e.vr, item), built(twin.vr, item));
            if by_enumeration != by_twin {
                return Err(format!(
                    "`{}` = {item} and `{}` = {item} differ: {by_enumeration:?} against {by_twin:?}",
                    e.name, twin.name
                ));
            }
            compared += 1;
        }
        if items >= 2 {
            let first = match e.start {
                Some(Start::Integer(s)) => s % items + 1,
                _ => 1,
            };
            let other = first % items + 1;
            let mut values = start.clone();
            *values.slot_mut(e.vr) = Value::Integer(first);
            *values.slot_mut(twin.vr) = Value::Integer(other);
            match crate::model::initialize::<M>(&values, &Experiment::default()) {
                Err(m)
                    if m.contains(&format!("`{}`", e.name))
                        && m.contains(&format!("`{}`", twin.name)) => {}
                Err(m) => {
                    return Err(format!(
                        "`{}` = {first} with `{}` = {other}: refused without naming both: {m}",
                        e.name, twin.name
                    ));
                }
                Ok(_) => {
                    return Err(format!(
                        "`{}` = {first} with `{}` = {other}: accepted",
                        e.name, twin.name
                    ));
                }
            }
        }
    }
    Ok(compared)
}

/// The outputs and calculated parameters of `values`, as text (so that NaN equals NaN).
fn computed(table: &[Variable], values: &Values) -> Vec<String> {
    table
        .iter()
        .filter(|v| {
            matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter | Causality::Local
            )
        })
        .map(|v| format!("{}={:?}", v.name, values.as_slice()[v.vr as usize]))
        .collect()
}
