//! Checks an FMU crate runs in its own tests: the declarations of its variable table and
//! the rules of its [`Model::initialize`] must agree, so the modelDescription an importer
//! reads cannot promise what the FMU refuses, nor refuse what it accepts.

use crate::model::{Experiment, Model};
use crate::values::{Value, Values};
use crate::variable::{Causality, VarType, Variable};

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
                    M::initialize(&values, &Experiment::default()).err()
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
