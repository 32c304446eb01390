//! The SSP documents as types: a system ([`SspSystem`]), a parameter set
//! ([`ParameterSet`]), a mapping entry ([`MappingEntry`]), and the namespaces.

use twr_import::model_description::{ModelDescription, Unit};

/// The namespace of `.ssd` documents.
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// The namespace of the types every SSP document shares (`ssc:`).
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// The namespace of `.ssv` parameter sets.
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// The annotation type of the Open Simulation Platform (libcosim) in SSP documents.
pub const OSP_ANNOTATION_TYPE: &str = "com.opensimulationplatform";
/// The namespace of the OSP annotations (`osp:Algorithm`, ...).
pub const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
/// The MIME type of an FMU component (SSP 1.0, 5.3.2).
pub const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// One typed parameter value of a set.
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterValue {
    /// `<ssv:Real value unit>`.
    Real(f64, Option<String>),
    /// `<ssv:Integer>`.
    Integer(i32),
    /// `<ssv:Boolean>`.
    Boolean(bool),
    /// `<ssv:String>`.
    String(String),
    /// `<ssv:Enumeration>`: the item name.
    Enumeration(String),
}

impl ParameterValue {
    /// The value as start-value text for [`crate::simulate::StartValue::parse`].
    pub fn text(&self) -> String {
        match self {
            ParameterValue::Real(x, _) => format!("{x:?}"),
            ParameterValue::Integer(i) => i.to_string(),
            ParameterValue::Boolean(b) => b.to_string(),
            ParameterValue::String(s) | ParameterValue::Enumeration(s) => s.clone(),
        }
    }
}

/// A parameter set (one `.ssv`): names are `component.variable`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParameterSet {
    /// The set's name (the file is `resources/<name>.ssv`).
    pub name: String,
    /// `(component.variable, value)` in file order.
    pub parameters: Vec<(String, ParameterValue)>,
    /// The units the set defines (`<ssv:Units>`), for converting its values.
    pub units: Vec<Unit>,
}

/// A parameter binding: a set and, optionally, the mapping (`.ssm`) that renames (and
/// linearly transforms) its parameters on the way. Bound to the system, its names are
/// hierarchical (`plant.theta0`); bound to a component, they are the FMU's own
/// (`theta0`), as SSP 1.0 defines for `ssd:ParameterBinding`.
#[derive(Clone, Debug, PartialEq)]
pub struct SspBinding {
    /// The `.ssv` inside the archive.
    pub source: String,
    /// The `.ssm` inside the archive, if any.
    pub mapping: Option<String>,
    /// The component it is bound to, or `None` for the system.
    pub component: Option<String>,
}

/// One entry of a parameter mapping (`.ssm`): the set's `source` name is bound to
/// `target`, a Real value as `factor * value + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct MappingEntry {
    /// The parameter's name in the set.
    pub source: String,
    /// The name it is bound to.
    pub target: String,
    /// `<ssc:LinearTransformation>` factor and offset, if any (Real values only).
    pub linear: Option<(f64, f64)>,
}

/// One component of a system.
#[derive(Clone, Debug, PartialEq)]
pub struct SspComponent {
    /// Element name (`plant`, `controller`).
    pub name: String,
    /// The FMU's path inside the archive (`resources/TwrPlant.fmu`).
    pub source: String,
}

/// A connection `from` (element, connector) → `to` (element, connector).
pub type SspConnection = ((String, String), (String, String));

/// A system read from (or written to) an `.ssp`.
#[derive(Clone, Debug, PartialEq)]
pub struct SspSystem {
    /// The components in document order (the plant first in ours).
    pub components: Vec<SspComponent>,
    /// The connections.
    pub connections: Vec<SspConnection>,
    /// The parameter bindings in the order they apply (later ones win): the components'
    /// in document order, then the system's (SSP 1.0: a binding at a higher level of the
    /// hierarchy takes precedence).
    pub bound: Vec<SspBinding>,
    /// `DefaultExperiment` start and stop time \[s\], if given.
    pub start_time: Option<f64>,
    /// See `start_time`.
    pub stop_time: Option<f64>,
}

/// The unit of variable `name` of `md` (through its declared type), if it has one.
pub fn unit_of(md: &ModelDescription, name: &str) -> Option<String> {
    md.find(name)
        .and_then(|v| md.unit_of(v))
        .filter(|u| !u.is_empty())
        .map(str::to_owned)
}
