//! The FMI 3.0 `modelDescription.xml` of a model, from the same variable table as its
//! FMI 2.0 description (`twr_fmi2::model_description`; the parts both share are the core's
//! `twr_fmi_core::xml`). What differs is the standard's,
//! not the model's:
//!
//! - types are `Float64`, `Int32`, `Boolean`, `String` (its start a `<Start>` element) and
//!   `Enumeration` of an `EnumerationType`;
//! - the independent variable `time` is declared, and each event indicator is a
//!   variable; both get the value references after the table's (see [`time_vr`],
//!   [`event_indicator_vr`]), so every 2.0 value reference means the same in 3.0;
//! - ModelStructure names value references, not indices; `derivative` is the state's
//!   value reference;
//! - the `instantiationToken` is a hash of this description, as the 2.0 guid is of that one.

use twr_fmi_core::Model;
use twr_fmi_core::variable::{Causality, Initial, Variable};
use twr_fmi_core::xml::{
    Out, TypeNames, borrowed, close, document, empty, enumeration_items, enumerations,
    log_categories_and_default_experiment, open, root_attributes, start_text, type_attributes,
    unit_definitions, units, variable_attributes,
};

/// The value reference of the independent variable `time`: the first after the table.
pub fn time_vr<M: Model>() -> u32 {
    M::variables().len() as u32
}

/// The value reference of event indicator `i` (0-based): after `time`.
pub fn event_indicator_vr<M: Model>(i: usize) -> u32 {
    time_vr::<M>() + 1 + i as u32
}

/// The Co-Simulation capability flags (FMI 3.0 names) of `M`.
pub fn co_simulation_capabilities<M: Model>() -> [(&'static str, &'static str); 11] {
    [
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canGetAndSetFMUState", "true"),
        ("canSerializeFMUState", "true"),
        (
            "providesDirectionalDerivatives",
            flag(M::PROVIDES_DIRECTIONAL_DERIVATIVE),
        ),
        ("providesAdjointDerivatives", "false"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("maxOutputDerivativeOrder", "0"),
        ("providesIntermediateUpdate", "false"),
        ("mightReturnEarlyFromDoStep", "false"),
        // No event mode in Co-Simulation: the plant ends a step at a fall instead.
        ("hasEventMode", "false"),
    ]
}

/// The Model Exchange capability flags (FMI 3.0 names) of `M`.
pub fn model_exchange_capabilities<M: Model>() -> [(&'static str, &'static str); 7] {
    [
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canGetAndSetFMUState", "true"),
        ("canSerializeFMUState", "true"),
        (
            "providesDirectionalDerivatives",
            flag(M::PROVIDES_DIRECTIONAL_DERIVATIVE),
        ),
        ("providesAdjointDerivatives", "false"),
        // fmi3CompletedIntegratorStep never asks for an event: it may be skipped.
        ("needsCompletedIntegratorStep", "false"),
    ]
}

const fn flag(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

/// The instantiation token of `M` (FMI 3.0): a hash of its 3.0 interface (this
/// description with the token left out), formatted as a UUID in braces.
pub fn instantiation_token<M: Model>() -> String {
    twr_fmi_core::uuid_of(&write::<M>("{00000000-0000-0000-0000-000000000000}"))
}

/// The complete FMI 3.0 `modelDescription.xml` of `M`. Panics on a table that cannot be
/// described (as the 2.0 writer does): a bug in the FMU crate, found by its tests.
pub fn model_description<M: Model>() -> String {
    write::<M>(&instantiation_token::<M>())
}

fn write<M: Model>(token: &str) -> String {
    let info = M::INFO;
    let variables = M::variables();
    assert_eq!(
        M::EVENT_INDICATOR_VARIABLES.len(),
        if M::MODEL_EXCHANGE {
            M::EVENT_INDICATORS
        } else {
            0
        },
        "{}: one EVENT_INDICATOR_VARIABLES entry per event indicator",
        info.model_identifier
    );
    let vr_of = |name: &str| {
        variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("`{name}` is not a variable"))
            .vr
            .to_string()
    };
    let mut w = document();
    let tool = concat!("twr-fmi3 ", env!("CARGO_PKG_VERSION"));
    let common = root_attributes::<M>(tool);
    let mut root = vec![
        ("fmiVersion", "3.0"),
        ("modelName", info.model_identifier),
        ("instantiationToken", token),
    ];
    root.extend(common.iter().map(|(k, v)| (*k, v.as_str())));
    open(&mut w, "fmiModelDescription", &root);
    if M::MODEL_EXCHANGE {
        let mut me = vec![("modelIdentifier", info.model_identifier)];
        me.extend(model_exchange_capabilities::<M>());
        empty(&mut w, "ModelExchange", &me);
    }
    let mut cs = vec![("modelIdentifier", info.model_identifier)];
    cs.extend(co_simulation_capabilities::<M>());
    empty(&mut w, "CoSimulation", &cs);

    let mut unit_names = units(variables);
    if !unit_names.contains(&"s") {
        unit_names.push("s"); // time's
        unit_names.sort_unstable();
    }
    unit_definitions::<M>(&mut w, &unit_names);

    let enums = enumerations(variables);
    if !enums.is_empty() {
        open(&mut w, "TypeDefinitions", &[]);
        for e in enums {
            open(&mut w, "EnumerationType", &[("name", e.name)]);
            enumeration_items(&mut w, e);
            close(&mut w, "EnumerationType");
        }
        close(&mut w, "TypeDefinitions");
    }

    log_categories_and_default_experiment(&mut w, &info);

    open(&mut w, "ModelVariables", &[]);
    for v in variables {
        variable::<M>(&mut w, v, &vr_of);
    }
    let time = time_vr::<M>().to_string();
    empty(
        &mut w,
        "Float64",
        &[
            ("name", "time"),
            ("valueReference", &time),
            ("description", "Simulation time"),
            ("causality", "independent"),
            ("variability", "continuous"),
            ("quantity", "Time"),
            ("unit", "s"),
        ],
    );
    for (i, (name, description)) in M::EVENT_INDICATOR_VARIABLES.iter().enumerate() {
        let vr = event_indicator_vr::<M>(i).to_string();
        empty(
            &mut w,
            "Float64",
            &[
                ("name", name),
                ("valueReference", &vr),
                ("description", description),
                ("causality", "local"),
                ("variability", "continuous"),
                ("initial", "calculated"),
            ],
        );
    }
    close(&mut w, "ModelVariables");

    // An unknown's dependencies are the knowns it depends on directly: inputs, and under
    // Model Exchange the continuous states (an unknown without declared dependencies
    // depends on none).
    let unknown = |w: &mut Out, element: &str, v: &Variable| {
        let vr = v.vr.to_string();
        let deps: Vec<String> = v.depends_on.iter().map(|d| vr_of(d)).collect();
        let (deps, kinds) = (deps.join(" "), vec!["dependent"; deps.len()].join(" "));
        let mut attrs = vec![("valueReference", vr.as_str()), ("dependencies", &deps)];
        if !kinds.is_empty() {
            attrs.push(("dependenciesKind", &kinds));
        }
        empty(w, element, &attrs);
    };
    open(&mut w, "ModelStructure", &[]);
    for v in variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
    {
        unknown(&mut w, "Output", v);
    }
    for v in variables.iter().filter(|v| v.derivative_of.is_some()) {
        unknown(&mut w, "ContinuousStateDerivative", v);
    }
    // Calculated outputs, state derivatives and calculated parameters, without a
    // dependencies attribute: "may depend on every known", exact for values computed
    // from all parameters and start values.
    for v in variables.iter().filter(|v| {
        v.initial == Initial::Calculated
            && (matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            ) || v.derivative_of.is_some())
    }) {
        let vr = v.vr.to_string();
        empty(&mut w, "InitialUnknown", &[("valueReference", &vr)]);
    }
    // The indicators depend on the states and the input (no dependencies attribute).
    for i in 0..M::EVENT_INDICATOR_VARIABLES.len() {
        let vr = event_indicator_vr::<M>(i).to_string();
        empty(&mut w, "EventIndicator", &[("valueReference", &vr)]);
    }
    close(&mut w, "ModelStructure");
    close(&mut w, "fmiModelDescription");
    let mut xml = String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8");
    xml.push('\n');
    xml
}

/// One `<Float64>`, `<Int32>`, `<Boolean>`, `<String>` or `<Enumeration>` of the table.
fn variable<M: Model>(w: &mut Out, v: &Variable, vr_of: &dyn Fn(&str) -> String) {
    let mut attrs = variable_attributes(v);
    let start = start_text(v);
    let names = TypeNames {
        real: "Float64",
        integer: "Int32",
    };
    let element = type_attributes::<M>(v, names, vr_of, &mut attrs);
    if element == "String" {
        let attrs = borrowed(&attrs);
        match start {
            Some(s) => {
                open(w, element, &attrs);
                empty(w, "Start", &[("value", &s)]);
                close(w, element);
            }
            None => empty(w, element, &attrs),
        }
        return;
    }
    if let Some(s) = start {
        attrs.push(("start", s));
    }
    empty(w, element, &borrowed(&attrs));
}
