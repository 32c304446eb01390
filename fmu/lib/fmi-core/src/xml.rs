//! What both standards' `modelDescription.xml` writers share: the writer and its
//! element helpers, the capability flags, the enumeration types and units of a table,
//! `<UnitDefinitions>`, `<LogCategories>` and `<DefaultExperiment>`, and the attributes
//! of the root element that do not depend on the standard.

use crate::categories::CATEGORIES;
use crate::model::Model;
use crate::units::unit_of;
use crate::variable::{Causality, Enumeration, Start, VarType, Variable};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

/// The Co-Simulation capability flags of `M` (FMI 2.0's attribute names; FMI 3.0 renames
/// a few), true exactly for what the core and the model implement and test.
pub fn co_simulation_capabilities<M: Model>() -> [(&'static str, &'static str); 10] {
    [
        ("needsExecutionTool", "false"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        (
            "providesDirectionalDerivative",
            flag(M::PROVIDES_DIRECTIONAL_DERIVATIVE),
        ),
    ]
}

/// The Model Exchange capability flags of `M` (when it provides Model Exchange).
pub fn model_exchange_capabilities<M: Model>() -> [(&'static str, &'static str); 7] {
    [
        ("needsExecutionTool", "false"),
        // fmi2CompletedIntegratorStep never asks for an event: it may be skipped.
        ("completedIntegratorStepNotNeeded", "true"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        (
            "providesDirectionalDerivative",
            flag(M::PROVIDES_DIRECTIONAL_DERIVATIVE),
        ),
    ]
}

const fn flag(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

/// `author` of every FMU.
pub const AUTHOR: &str = "the twr-fmi developers";
/// `copyright` of every FMU.
pub const COPYRIGHT: &str = "Copyright (c) 2026 the twr-fmi developers";

/// Shortest text that reads back to the same f64.
pub fn real(x: f64) -> String {
    format!("{x:?}")
}

/// The writer every model description is written with.
pub type Out = Writer<Vec<u8>>;

/// `<name attrs/>`.
pub fn empty(w: &mut Out, name: &str, attrs: &[(&str, &str)]) {
    let mut e = BytesStart::new(name);
    e.extend_attributes(attrs.iter().copied());
    w.write_event(Event::Empty(e))
        .expect("writing to a Vec cannot fail");
}

/// `<name attrs>`.
pub fn open(w: &mut Out, name: &str, attrs: &[(&str, &str)]) {
    let mut e = BytesStart::new(name);
    e.extend_attributes(attrs.iter().copied());
    w.write_event(Event::Start(e))
        .expect("writing to a Vec cannot fail");
}

/// `</name>`.
pub fn close(w: &mut Out, name: &str) {
    w.write_event(Event::End(BytesEnd::new(name)))
        .expect("writing to a Vec cannot fail");
}

/// The distinct enumeration types of a table, in order of first use.
pub fn enumerations(variables: &[Variable]) -> Vec<&'static Enumeration> {
    let mut out: Vec<&'static Enumeration> = Vec::new();
    for v in variables {
        if let VarType::Enumeration(e) = v.ty
            && !out.iter().any(|o| o.name == e.name)
        {
            out.push(e);
        }
    }
    out
}

/// The distinct units of a table, sorted.
pub fn units(variables: &[Variable]) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = variables
        .iter()
        .filter_map(|v| match v.ty {
            VarType::Real { unit, .. } if !unit.is_empty() => Some(unit),
            _ => None,
        })
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// `<UnitDefinitions>` of `names` (units of [`crate::units`]; FMI 2.0 and 3.0 write them
/// alike): base-unit exponents and the display unit.
pub fn unit_definitions<M: Model>(w: &mut Out, names: &[&str]) {
    open(w, "UnitDefinitions", &[]);
    for &unit in names {
        let known = unit_of::<M>(unit)
            .unwrap_or_else(|| panic!("unknown unit `{unit}`: add it to Model::UNITS"));
        open(w, "Unit", &[("name", unit)]);
        if let Some(base) = known.base {
            let texts: Vec<(&str, String)> = base
                .named_exponents()
                .iter()
                .filter(|(_, e)| *e != 0)
                .map(|(n, e)| (*n, e.to_string()))
                .collect();
            let attrs: Vec<(&str, &str)> = texts.iter().map(|(n, e)| (*n, e.as_str())).collect();
            empty(w, "BaseUnit", &attrs);
        }
        if let Some((name, factor)) = known.display {
            empty(
                w,
                "DisplayUnit",
                &[("name", name), ("factor", &real(factor))],
            );
        }
        close(w, "Unit");
    }
    close(w, "UnitDefinitions");
}

/// `<LogCategories>` and `<DefaultExperiment>` (the same in FMI 2.0 and 3.0).
pub fn log_categories_and_default_experiment(w: &mut Out, info: &crate::model::ModelInfo) {
    open(w, "LogCategories", &[]);
    for (name, description) in CATEGORIES {
        empty(
            w,
            "Category",
            &[("name", name), ("description", description)],
        );
    }
    close(w, "LogCategories");
    let de = info.default_experiment;
    empty(
        w,
        "DefaultExperiment",
        &[
            ("startTime", &real(de.start_time)),
            ("stopTime", &real(de.stop_time)),
            ("tolerance", &real(de.tolerance)),
            ("stepSize", &real(de.step_size)),
        ],
    );
}

/// A writer with the XML declaration written.
pub fn document() -> Out {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("writing to a Vec cannot fail");
    w
}

/// The attributes of `<fmiModelDescription>` after `fmiVersion`, `modelName` and the
/// identity (`guid`, `instantiationToken`), the same in both standards: description,
/// version, generation tool (`tool`, e.g. `twr-fmi2 0.2.0`), author, copyright,
/// licence, naming convention.
pub fn root_attributes<M: Model>(tool: &str) -> Vec<(&'static str, String)> {
    let info = M::INFO;
    vec![
        ("description", info.description.to_owned()),
        ("version", info.version.to_owned()),
        ("generationTool", tool.to_owned()),
        ("author", AUTHOR.to_owned()),
        ("copyright", COPYRIGHT.to_owned()),
        ("license", env!("CARGO_PKG_LICENSE").to_owned()),
        ("variableNamingConvention", "flat".to_owned()),
    ]
}

/// The attributes both standards give a variable's own element (`<ScalarVariable>` in
/// FMI 2.0, the typed element in FMI 3.0): name, value reference, description, causality,
/// variability and, whenever the standard allows it, `initial` (so readers need no
/// defaults).
pub fn variable_attributes(v: &Variable) -> Vec<(&'static str, String)> {
    let mut attrs = vec![
        ("name", v.name.to_owned()),
        ("valueReference", v.vr.to_string()),
        ("description", v.full_description().into_owned()),
        ("causality", v.causality.as_str().to_owned()),
        ("variability", v.variability.as_str().to_owned()),
    ];
    if !matches!(v.causality, Causality::Input) {
        attrs.push(("initial", v.initial.as_str().to_owned()));
    }
    attrs
}

/// The type attributes of a variable (quantity, unit, displayUnit, min, max, derivative,
/// declaredType), appended to `attrs`, and its type's element name under `names` (FMI
/// 2.0 Real/Integer, FMI 3.0 Float64/Int32). `derivative` names a state as the standard
/// refers to it (its index, its value reference).
pub fn type_attributes<M: Model>(
    v: &Variable,
    names: TypeNames,
    derivative: &dyn Fn(&str) -> String,
    attrs: &mut Vec<(&'static str, String)>,
) -> &'static str {
    match v.ty {
        VarType::Real { unit, min, max } => {
            if !unit.is_empty() {
                let known = unit_of::<M>(unit)
                    .unwrap_or_else(|| panic!("unknown unit `{unit}`: add it to Model::UNITS"));
                if let Some(q) = known.quantity {
                    attrs.push(("quantity", q.to_owned()));
                }
                attrs.push(("unit", unit.to_owned()));
                if let Some((display, _)) = known.display {
                    attrs.push(("displayUnit", display.to_owned()));
                }
            }
            if let Some(m) = min {
                attrs.push(("min", real(m)));
            }
            if let Some(m) = max {
                attrs.push(("max", real(m)));
            }
            if let Some(state) = v.derivative_of {
                attrs.push(("derivative", derivative(state)));
            }
            names.real
        }
        VarType::Integer { min, max } => {
            if let Some(m) = min {
                attrs.push(("min", m.to_string()));
            }
            if let Some(m) = max {
                attrs.push(("max", m.to_string()));
            }
            names.integer
        }
        VarType::Boolean => "Boolean",
        VarType::String => "String",
        VarType::Enumeration(e) => {
            attrs.push(("declaredType", e.name.to_owned()));
            "Enumeration"
        }
    }
}

/// A standard's element names of the Real and Integer types.
#[derive(Clone, Copy, Debug)]
pub struct TypeNames {
    /// "Real" (FMI 2.0), "Float64" (FMI 3.0).
    pub real: &'static str,
    /// "Integer" (FMI 2.0), "Int32" (FMI 3.0).
    pub integer: &'static str,
}

/// A variable's start value as the XML writes it.
pub fn start_text(v: &Variable) -> Option<String> {
    v.start.map(|s| match s {
        Start::Real(x) => real(x),
        Start::Integer(i) => i.to_string(),
        Start::Boolean(b) => b.to_string(),
        Start::String(s) => s.to_owned(),
    })
}

/// `attrs` as the writer takes them.
pub fn borrowed<'a>(attrs: &'a [(&'static str, String)]) -> Vec<(&'static str, &'a str)> {
    attrs.iter().map(|(k, v)| (*k, v.as_str())).collect()
}

/// The `<Item>`s of an enumeration type (values from 1, in order).
pub fn enumeration_items(w: &mut Out, e: &Enumeration) {
    for (i, (name, description)) in e.items.iter().enumerate() {
        let value = (i + 1).to_string();
        let attrs = [
            ("name", *name),
            ("value", value.as_str()),
            ("description", *description),
        ];
        empty(w, "Item", &attrs);
    }
}
