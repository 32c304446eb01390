//! Fuzzes the SSP readers (twr_cosim::ssp): the first byte chooses the document, the
//! rest is its text: 0 a SystemStructure.ssd, 1 a parameter set (.ssv), 2 a parameter
//! mapping (.ssm). Any text is read or refused with an error, never a panic. What is
//! accepted keeps the promises the master relies on: unique component names, one source
//! per input, a stop time after the start, component bindings on components that exist
//! and before the system's; unique parameter names and units, finite unit
//! factors; a mapping's names unique and its transformations finite. A set's values,
//! converted to TwrPlant's units or refused, are finite.
#![no_main]

#[path = "counts.rs"]
mod counts;

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use twr_cosim::ssp::{
    ParameterValue, apply_mapping, convert_unit, read_parameter_mapping, read_parameter_values,
    read_system_structure,
};
use twr_import::ModelDescription;

fn plant() -> &'static ModelDescription {
    static MD: OnceLock<ModelDescription> = OnceLock::new();
    MD.get_or_init(|| {
        ModelDescription::parse(include_str!("../../../modelDescription/TwrPlant.xml")).unwrap()
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&kind, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        counts::outcome(false);
        return;
    };
    match kind % 3 {
        0 => match read_system_structure(text) {
            Ok(system) => {
                counts::outcome(true);
                assert!(!system.components.is_empty());
                for (i, c) in system.components.iter().enumerate() {
                    assert!(
                        system.components[..i].iter().all(|d| d.name != c.name),
                        "two components named {}",
                        c.name
                    );
                }
                for (i, (_, to)) in system.connections.iter().enumerate() {
                    assert!(
                        system.connections[..i].iter().all(|(_, t)| t != to),
                        "two sources for {to:?}"
                    );
                }
                if let (Some(a), Some(b)) = (system.start_time, system.stop_time) {
                    assert!(a.is_finite() && b.is_finite() && b > a);
                }
                // A component's binding names one of the system's components, and the
                // system's own bindings apply last (they take precedence).
                for b in &system.bound {
                    if let Some(c) = &b.component {
                        assert!(system.components.iter().any(|d| &d.name == c), "{c}");
                    }
                }
                assert!(
                    system
                        .bound
                        .windows(2)
                        .all(|w| w[0].component.is_some() || w[1].component.is_none()),
                    "a component's binding after the system's"
                );
            }
            Err(_) => counts::outcome(false),
        },
        1 => match read_parameter_values(text) {
            Ok(set) => {
                counts::outcome(true);
                for (i, (name, _)) in set.parameters.iter().enumerate() {
                    assert!(set.parameters[..i].iter().all(|(n, _)| n != name));
                }
                for u in &set.units {
                    if let Some(b) = u.base_unit {
                        assert!(b.factor.is_finite() && b.factor != 0.0 && b.offset.is_finite());
                    }
                }
                for (name, value) in &set.parameters {
                    let variable = name.rsplit('.').next().unwrap_or(name);
                    if let ParameterValue::Real(x, Some(unit)) = value
                        && plant().find(variable).is_some()
                        && let Ok(converted) = convert_unit(*x, unit, &set, plant(), variable)
                    {
                        assert!(converted.is_finite(), "{x} {unit} -> {converted}");
                    }
                }
            }
            Err(_) => counts::outcome(false),
        },
        _ => match read_parameter_mapping(text) {
            Ok(entries) => {
                counts::outcome(true);
                for (i, m) in entries.iter().enumerate() {
                    assert!(
                        entries[..i]
                            .iter()
                            .all(|e| e.source != m.source && e.target != m.target)
                    );
                    if let Some((f, o)) = m.linear {
                        assert!(f.is_finite() && o.is_finite());
                    }
                }
                // Applied to a set of every type, it renames or refuses, never panics.
                let set = twr_cosim::ssp::ParameterSet {
                    name: "fuzz".into(),
                    parameters: entries
                        .iter()
                        .enumerate()
                        .map(|(i, e)| {
                            let value = match i % 3 {
                                0 => ParameterValue::Real(1.5, None),
                                1 => ParameterValue::Integer(2),
                                _ => ParameterValue::Boolean(true),
                            };
                            (e.source.clone(), value)
                        })
                        .collect(),
                    units: Vec::new(),
                };
                let _ = apply_mapping(&set, &entries);
            }
            Err(_) => counts::outcome(false),
        },
    }
});
