//! Writing SSP documents: the `.ssd` of a plant + controller loop and `.ssv` parameter
//! sets (see the [module](super) for what a closed loop holds).

use std::io;

use anyhow::{Result, anyhow};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use twr_import::model_description::{Causality, ModelDescription, VariableKind};

use super::types::{
    FMU_TYPE, NS_OSP, NS_SSC, NS_SSD, NS_SSV, OSP_ANNOTATION_TYPE, ParameterSet, ParameterValue,
    SspConnection, unit_of,
};

type Out = Writer<Vec<u8>>;

fn start(name: &str, attrs: &[(&str, &str)]) -> BytesStart<'static> {
    let mut e = BytesStart::new(name.to_owned());
    e.extend_attributes(attrs.iter().copied());
    e
}

fn open(w: &mut Out, name: &str, attrs: &[(&str, &str)]) -> io::Result<()> {
    w.write_event(Event::Start(start(name, attrs)))
}

fn close(w: &mut Out, name: &str) -> io::Result<()> {
    w.write_event(Event::End(BytesEnd::new(name)))
}

fn empty(w: &mut Out, name: &str, attrs: &[(&str, &str)]) -> io::Result<()> {
    w.write_event(Event::Empty(start(name, attrs)))
}

fn document(body: impl FnOnce(&mut Out) -> io::Result<()>) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let written = w
        .write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .and_then(|()| body(&mut w));
    written.expect("writing to a Vec cannot fail");
    let mut text = String::from_utf8(w.into_inner()).expect("the writer writes UTF-8");
    text.push('\n');
    text
}

/// The connections of the closed loop by name: every controller input that is a plant
/// output of the same type, and every plant input that is a controller output.
pub fn closed_loop_connections(
    plant: &ModelDescription,
    controller: &ModelDescription,
) -> Vec<SspConnection> {
    let mut out = Vec::new();
    let mut wire = |from: (&str, &ModelDescription), to: (&str, &ModelDescription)| {
        for input in
            to.1.variables
                .iter()
                .filter(|v| v.causality == Causality::Input)
        {
            if let Some(output) = from.1.find(&input.name).filter(|v| {
                v.causality == Causality::Output && v.kind.base_type() == input.kind.base_type()
            }) {
                out.push((
                    (from.0.to_owned(), output.name.clone()),
                    (to.0.to_owned(), input.name.clone()),
                ));
            }
        }
    };
    wire(("plant", plant), ("controller", controller));
    wire(("controller", controller), ("plant", plant));
    out
}

/// Where a component's part of the default parameter set `set` is written and bound:
/// `resources/<element>/<set>.ssv`, with the FMU's own names (a folder of its own, so
/// that `resources/*.ssv` stay the whole sets, hierarchical names, one per scenario).
pub fn component_set_source(set: &str, element: &str) -> String {
    format!("resources/{element}/{set}.ssv")
}

/// The part of `set` (hierarchical names, `plant.theta0`) that belongs to `element`,
/// under the FMU's own names (`theta0`), as a component-level binding wants it (SSP 1.0,
/// ParameterBinding: names relative to the element the binding is on).
pub fn component_part(set: &ParameterSet, element: &str) -> ParameterSet {
    let prefix = format!("{element}.");
    ParameterSet {
        name: set.name.clone(),
        parameters: set
            .parameters
            .iter()
            .filter_map(|(n, v)| Some((n.strip_prefix(&prefix)?.to_owned(), v.clone())))
            .collect(),
        units: Vec::new(),
    }
}

/// `(name, value)` as every SSP reader can apply it: an Enumeration value becomes the
/// item number of the FMU's Integer twin `<name>_item` when the FMU has one (libcosim
/// skips FMI 2.0 Enumerations and aborts on an `ssv:Enumeration` in a component binding;
/// fmpy's parameter sets int() the value); other values stay as they are.
pub fn portable(
    md: &ModelDescription,
    name: &str,
    value: ParameterValue,
) -> (String, ParameterValue) {
    let ParameterValue::Enumeration(item) = &value else {
        return (name.to_owned(), value);
    };
    let Some(VariableKind::Enumeration { declared_type, .. }) = md.find(name).map(|v| &v.kind)
    else {
        return (name.to_owned(), value);
    };
    let twin = format!("{name}_item");
    let number = md
        .enumeration_items(declared_type)
        .unwrap_or_default()
        .iter()
        .find(|i| &i.name == item)
        .map(|i| i.value);
    match (md.find(&twin).map(|v| &v.kind), number) {
        (Some(VariableKind::Integer { .. }), Some(number)) => {
            (twin, ParameterValue::Integer(number))
        }
        _ => (name.to_owned(), value),
    }
}

/// One component to write: its element name, its model description and its FMU's path
/// in the archive.
#[derive(Clone, Copy, Debug)]
pub struct Element<'a> {
    /// The element name (`plant`, `controller`, `imu`).
    pub name: &'a str,
    /// The FMU's model description.
    pub md: &'a ModelDescription,
    /// `resources/<id>.fmu`.
    pub source: &'a str,
}

/// `SystemStructure.ssd` of the closed loop of `plant` and `controller`, with the
/// default parameter set `default_set` (hierarchical names) bound on the components,
/// each its part ([`component_part`], at [`component_set_source`], possibly empty).
pub fn system_structure(
    plant: (&ModelDescription, &str),
    controller: (&ModelDescription, &str),
    default_set: Option<&ParameterSet>,
    experiment: (f64, f64),
) -> String {
    let connections = closed_loop_connections(plant.0, controller.0);
    let name = format!(
        "{}_{}",
        plant.0.model_name.replace(' ', "_"),
        controller.0.model_name.replace(' ', "_")
    );
    let elements = [
        Element {
            name: "plant",
            md: plant.0,
            source: plant.1,
        },
        Element {
            name: "controller",
            md: controller.0,
            source: controller.1,
        },
    ];
    system_structure_of(
        (
            &name,
            "The plant and the controller, each controller input fed by the plant output of the same name, the plant's torque T by the controller",
        ),
        &elements,
        &connections,
        default_set,
        experiment,
    )
}

/// `SystemStructure.ssd` named `name` (the system `closed_loop`, described by
/// `description`) of `elements` wired by `connections`, with the default parameter set
/// `default_set` (hierarchical names) bound on the components, each its part
/// ([`component_part`], at [`component_set_source`], possibly empty).
pub fn system_structure_of(
    (name, description): (&str, &str),
    elements: &[Element],
    connections: &[SspConnection],
    default_set: Option<&ParameterSet>,
    (stop_time, step): (f64, f64),
) -> String {
    let wired = |element: &str, variable: &str| {
        connections.iter().any(|(f, t)| {
            (f.0 == element && f.1 == variable) || (t.0 == element && t.1 == variable)
        })
    };
    document(|w| {
        open(
            w,
            "ssd:SystemStructureDescription",
            &[
                ("xmlns:ssc", NS_SSC),
                ("xmlns:ssd", NS_SSD),
                ("version", "1.0"),
                ("name", name),
                ("generationTool", concat!("twr ", env!("CARGO_PKG_VERSION"))),
            ],
        )?;
        open(
            w,
            "ssd:System",
            &[("name", "closed_loop"), ("description", description)],
        )?;
        open(w, "ssd:Elements", &[])?;
        for e in elements {
            let (element, md, source) = (e.name, e.md, e.source);
            open(
                w,
                "ssd:Component",
                &[("name", element), ("type", FMU_TYPE), ("source", source)],
            )?;
            open(w, "ssd:Connectors", &[])?;
            for v in md.variables.iter().filter(|v| wired(element, &v.name)) {
                let kind = if v.causality == Causality::Input {
                    "input"
                } else {
                    "output"
                };
                open(w, "ssd:Connector", &[("name", &v.name), ("kind", kind)])?;
                match (&v.kind, unit_of(md, &v.name)) {
                    (VariableKind::Real { .. }, Some(unit)) => {
                        empty(w, "ssc:Real", &[("unit", &unit)])?
                    }
                    (VariableKind::Real { .. }, None) => empty(w, "ssc:Real", &[])?,
                    (VariableKind::Integer { .. }, _) => empty(w, "ssc:Integer", &[])?,
                    (VariableKind::Boolean { .. }, _) => empty(w, "ssc:Boolean", &[])?,
                    _ => {}
                }
                close(w, "ssd:Connector")?;
            }
            close(w, "ssd:Connectors")?;
            // On the component, not the system: libcosim applies only these, and the
            // standard defines both (a system-level one would win where both apply).
            if let Some(set) =
                default_set.filter(|s| !component_part(s, element).parameters.is_empty())
            {
                open(w, "ssd:ParameterBindings", &[])?;
                empty(
                    w,
                    "ssd:ParameterBinding",
                    &[
                        ("type", "application/x-ssp-parameter-set"),
                        ("source", &component_set_source(&set.name, element)),
                    ],
                )?;
                close(w, "ssd:ParameterBindings")?;
            }
            close(w, "ssd:Component")?;
        }
        close(w, "ssd:Elements")?;
        open(w, "ssd:Connections", &[])?;
        for ((fe, fc), (te, tc)) in connections {
            empty(
                w,
                "ssd:Connection",
                &[
                    ("startElement", fe),
                    ("startConnector", fc),
                    ("endElement", te),
                    ("endConnector", tc),
                ],
            )?;
        }
        close(w, "ssd:Connections")?;
        close(w, "ssd:System")?;
        let units: Vec<String> = elements
            .iter()
            .flat_map(|e| {
                e.md.variables
                    .iter()
                    .filter(|v| wired(e.name, &v.name))
                    .filter_map(|v| unit_of(e.md, &v.name))
                    .collect::<Vec<_>>()
            })
            .collect();
        units_element(w, "ssd:Units", &units)?;
        open(
            w,
            "ssd:DefaultExperiment",
            &[
                ("startTime", "0.0"),
                ("stopTime", &format!("{stop_time:?}")),
            ],
        )?;
        // SSP 1.0 has no communication step; libcosim (and the OSP tools on it) read
        // theirs from this annotation, so that `cosim run` needs no step argument.
        open(w, "ssd:Annotations", &[])?;
        // The namespace on the annotation: libcosim takes every child of osp:Algorithm,
        // attributes included, for an algorithm ("Unknown algorithm: <xmlattr>").
        open(
            w,
            "ssc:Annotation",
            &[("xmlns:osp", NS_OSP), ("type", OSP_ANNOTATION_TYPE)],
        )?;
        open(w, "osp:Algorithm", &[])?;
        empty(
            w,
            "osp:FixedStepAlgorithm",
            &[("baseStepSize", &format!("{step:?}"))],
        )?;
        close(w, "osp:Algorithm")?;
        close(w, "ssc:Annotation")?;
        close(w, "ssd:Annotations")?;
        close(w, "ssd:DefaultExperiment")?;
        close(w, "ssd:SystemStructureDescription")
    })
}

/// `<ssd:Units>` or `<ssv:Units>` (`element`) defining `names` (SSP 1.0: a `unit` attribute names a unit of the
/// document's Units): the SI exponents of twr-fmi's unit table; nothing for no units.
fn units_element(w: &mut Out, element: &str, names: &[String]) -> io::Result<()> {
    let mut names: Vec<&String> = names.iter().collect();
    names.sort_unstable();
    names.dedup();
    let known: Vec<_> = names
        .iter()
        .filter_map(|n| twr_fmi_core::units::unit_named(n))
        .filter(|u| u.base.is_some())
        .collect();
    if known.is_empty() {
        return Ok(());
    }
    open(w, element, &[])?;
    for unit in known {
        // SSP's Unit requires a BaseUnit: a unit without whole exponents is left out
        // (its values are then taken as they are written).
        let Some(b) = unit.base else {
            continue;
        };
        let exponents: Vec<(&str, String)> = b
            .named_exponents()
            .into_iter()
            .filter(|(_, e)| *e != 0)
            .map(|(n, e)| (n, e.to_string()))
            .collect();
        let attrs: Vec<(&str, &str)> = exponents.iter().map(|(n, e)| (*n, e.as_str())).collect();
        open(w, "ssc:Unit", &[("name", unit.name)])?;
        empty(w, "ssc:BaseUnit", &attrs)?;
        close(w, "ssc:Unit")?;
    }
    close(w, element)
}

/// A parameter set as an `.ssv` document.
pub fn parameter_values(set: &ParameterSet) -> String {
    document(|w| {
        open(
            w,
            "ssv:ParameterSet",
            &[
                ("xmlns:ssc", NS_SSC),
                ("xmlns:ssv", NS_SSV),
                ("version", "1.0"),
                ("name", &set.name),
            ],
        )?;
        open(w, "ssv:Parameters", &[])?;
        for (name, value) in &set.parameters {
            open(w, "ssv:Parameter", &[("name", name)])?;
            match value {
                ParameterValue::Real(x, unit) => {
                    let x = format!("{x:?}");
                    let mut attrs = vec![("value", x.as_str())];
                    if let Some(u) = unit {
                        attrs.push(("unit", u));
                    }
                    empty(w, "ssv:Real", &attrs)?;
                }
                ParameterValue::Integer(i) => {
                    empty(w, "ssv:Integer", &[("value", &i.to_string())])?
                }
                ParameterValue::Boolean(b) => {
                    empty(w, "ssv:Boolean", &[("value", &b.to_string())])?
                }
                ParameterValue::String(s) => empty(w, "ssv:String", &[("value", s)])?,
                ParameterValue::Enumeration(s) => empty(w, "ssv:Enumeration", &[("value", s)])?,
            }
            close(w, "ssv:Parameter")?;
        }
        close(w, "ssv:Parameters")?;
        let units: Vec<String> = set
            .parameters
            .iter()
            .filter_map(|(_, v)| match v {
                ParameterValue::Real(_, Some(u)) => Some(u.clone()),
                _ => None,
            })
            .collect();
        units_element(w, "ssv:Units", &units)?;
        close(w, "ssv:ParameterSet")
    })
}

/// The value `text` of variable `name` of `md`, typed for a parameter set.
pub fn typed(md: &ModelDescription, name: &str, text: &str) -> Result<ParameterValue> {
    let v = md
        .find(name)
        .ok_or_else(|| anyhow!("{} has no variable \"{name}\"", md.model_name))?;
    let bad = || anyhow!("\"{text}\" is not a value of {name}");
    Ok(match &v.kind {
        VariableKind::Real { .. } => {
            ParameterValue::Real(text.trim().parse().map_err(|_| bad())?, unit_of(md, name))
        }
        VariableKind::Integer { .. } => {
            ParameterValue::Integer(text.trim().parse().map_err(|_| bad())?)
        }
        VariableKind::Boolean { .. } => ParameterValue::Boolean(
            twr_import::model_description::parse_xml_bool(&text.trim().to_ascii_lowercase())
                .ok_or_else(bad)?,
        ),
        VariableKind::String { .. } => ParameterValue::String(text.to_owned()),
        VariableKind::Enumeration { declared_type, .. } => {
            let items = md.enumeration_items(declared_type).unwrap_or_default();
            let item = items
                .iter()
                .find(|i| i.name == text.trim() || text.trim().parse() == Ok(i.value))
                .ok_or_else(bad)?;
            ParameterValue::Enumeration(item.name.clone())
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> ModelDescription {
        ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m"/>
  <TypeDefinitions><SimpleType name="Kind"><Enumeration><Item name="flat" value="1"/><Item name="bump" value="2"/></Enumeration></SimpleType></TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="terrain" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="Kind" start="1"/></ScalarVariable>
    <ScalarVariable name="terrain_item" valueReference="1" causality="parameter" variability="fixed" initial="exact"><Integer min="0" max="2" start="0"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="Kind" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#,
        )
        .unwrap()
    }

    /// What libcosim and fmpy cannot set becomes the Integer twin, item by number; an
    /// Enumeration without a twin and every other value stay as they are.
    #[test]
    fn an_enumeration_value_becomes_its_integer_twin_where_there_is_one() {
        let md = model();
        let bump = typed(&md, "terrain", "bump").unwrap();
        assert_eq!(
            portable(&md, "terrain", bump),
            ("terrain_item".to_owned(), ParameterValue::Integer(2))
        );
        let mode = typed(&md, "mode", "bump").unwrap();
        assert_eq!(
            portable(&md, "mode", mode.clone()),
            ("mode".to_owned(), mode)
        );
        let number = ParameterValue::Integer(1);
        assert_eq!(
            portable(&md, "terrain_item", number.clone()),
            ("terrain_item".to_owned(), number)
        );
    }

    /// A component's part of a set: its parameters only, without the element's name.
    #[test]
    fn a_component_part_keeps_that_component_s_parameters_under_their_own_names() {
        let set = ParameterSet {
            name: "s".into(),
            parameters: vec![
                ("plant.theta0".into(), ParameterValue::Real(0.1, None)),
                ("controller.v_ref".into(), ParameterValue::Real(0.5, None)),
                ("plantx.y".into(), ParameterValue::Integer(1)),
            ],
            units: Vec::new(),
        };
        let part = component_part(&set, "plant");
        assert_eq!(
            part.parameters,
            vec![("theta0".to_owned(), ParameterValue::Real(0.1, None))]
        );
        assert_eq!(part.name, "s");
        assert_eq!(component_set_source("s", "plant"), "resources/plant/s.ssv");
    }
}
