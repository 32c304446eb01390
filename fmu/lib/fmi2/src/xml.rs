//! The FMI 2.0 `modelDescription.xml`, generated from the variable table (the helpers
//! both standards share are the core's [`twr_fmi_core::xml`]).

use twr_fmi_core::model::Model;
use twr_fmi_core::variable::{Causality, Initial, Variable};
use twr_fmi_core::xml::{
    Out, TypeNames, borrowed, close, co_simulation_capabilities, document, empty,
    enumeration_items, enumerations, log_categories_and_default_experiment,
    model_exchange_capabilities, open, root_attributes, start_text, type_attributes,
    unit_definitions, units, variable_attributes,
};

/// The complete `modelDescription.xml` of model `M`. Panics on a table that cannot be
/// described (an unknown unit, a value reference out of order): a bug in the FMU crate,
/// found by its tests.
pub fn model_description<M: Model>() -> String {
    write::<M>(&crate::guid::<M>())
}

fn write<M: Model>(guid: &str) -> String {
    let info = M::INFO;
    let variables = M::variables();
    for (i, v) in variables.iter().enumerate() {
        assert_eq!(
            v.vr as usize, i,
            "value reference of `{}` out of order",
            v.name
        );
    }
    let mut w = document();
    let tool = concat!("twr-fmi2 ", env!("CARGO_PKG_VERSION"));
    let indicators = M::EVENT_INDICATORS.to_string();
    let common = root_attributes::<M>(tool);
    let mut root = vec![
        ("fmiVersion", "2.0"),
        ("modelName", info.model_identifier),
        ("guid", guid),
    ];
    root.extend(common.iter().map(|(k, v)| (*k, v.as_str())));
    root.push(("numberOfEventIndicators", &indicators));
    open(&mut w, "fmiModelDescription", &root);

    if M::MODEL_EXCHANGE {
        let mut me = vec![("modelIdentifier", info.model_identifier)];
        me.extend(model_exchange_capabilities::<M>());
        empty(&mut w, "ModelExchange", &me);
    }
    let mut cs = vec![("modelIdentifier", info.model_identifier)];
    cs.extend(co_simulation_capabilities::<M>());
    empty(&mut w, "CoSimulation", &cs);

    let units = units(variables);
    if !units.is_empty() {
        unit_definitions::<M>(&mut w, &units);
    }

    let enums = enumerations(variables);
    if !enums.is_empty() {
        open(&mut w, "TypeDefinitions", &[]);
        for e in enums {
            open(&mut w, "SimpleType", &[("name", e.name)]);
            open(&mut w, "Enumeration", &[]);
            enumeration_items(&mut w, e);
            close(&mut w, "Enumeration");
            close(&mut w, "SimpleType");
        }
        close(&mut w, "TypeDefinitions");
    }

    log_categories_and_default_experiment(&mut w, &info);

    // Indices in ModelVariables and ModelStructure are 1-based positions in the table.
    let index_of = |name: &str| {
        variables
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("dependency `{name}` is not a variable"))
            + 1
    };
    open(&mut w, "ModelVariables", &[]);
    for v in variables {
        let attrs = variable_attributes(v);
        open(&mut w, "ScalarVariable", &borrowed(&attrs));
        let mut type_attrs = Vec::new();
        let names = TypeNames {
            real: "Real",
            integer: "Integer",
        };
        let index = |state: &str| index_of(state).to_string();
        let element = type_attributes::<M>(v, names, &index, &mut type_attrs);
        if let Some(s) = start_text(v) {
            debug_assert_eq!(v.initial, Initial::Exact);
            type_attrs.push(("start", s));
        }
        empty(&mut w, element, &borrowed(&type_attrs));
        close(&mut w, "ScalarVariable");
    }
    close(&mut w, "ModelVariables");

    // An unknown's dependencies are the knowns it depends on: inputs, and under Model
    // Exchange the continuous states (each output declares both; an output without
    // declared dependencies depends on none).
    let dependencies = |v: &Variable| {
        let deps: Vec<String> = v
            .depends_on
            .iter()
            .map(|d| index_of(d).to_string())
            .collect();
        (deps.join(" "), vec!["dependent"; deps.len()].join(" "))
    };
    // One <Unknown> per variable `pick` selects, with its dependencies.
    let unknowns = |w: &mut Out, section: &str, pick: &dyn Fn(&Variable) -> bool| {
        open(w, section, &[]);
        for (i, v) in variables.iter().enumerate().filter(|(_, v)| pick(v)) {
            let index = (i + 1).to_string();
            let (deps, kinds) = dependencies(v);
            let mut attrs = vec![("index", index.as_str()), ("dependencies", deps.as_str())];
            if !kinds.is_empty() {
                attrs.push(("dependenciesKind", kinds.as_str()));
            }
            empty(w, "Unknown", &attrs);
        }
        close(w, section);
    };
    open(&mut w, "ModelStructure", &[]);
    unknowns(&mut w, "Outputs", &|v| v.causality == Causality::Output);
    if variables.iter().any(|v| v.derivative_of.is_some()) {
        unknowns(&mut w, "Derivatives", &|v| v.derivative_of.is_some());
    }
    // Calculated outputs, state derivatives and calculated parameters; their
    // dependencies attribute is left out, which the standard reads as "may depend on
    // every known": exact for values computed from all parameters and start values.
    let initial: Vec<String> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            v.initial == Initial::Calculated
                && (matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter
                ) || v.derivative_of.is_some())
        })
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    if !initial.is_empty() {
        open(&mut w, "InitialUnknowns", &[]);
        for index in &initial {
            empty(&mut w, "Unknown", &[("index", index)]);
        }
        close(&mut w, "InitialUnknowns");
    }
    close(&mut w, "ModelStructure");
    close(&mut w, "fmiModelDescription");
    let mut xml = String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8");
    xml.push('\n');
    xml
}

/// The text the guid is a hash of: the description with a fixed guid placeholder.
pub(crate) fn interface_text<M: Model>() -> String {
    write::<M>("{00000000-0000-0000-0000-000000000000}")
}
