//! A reader of any FMI 2.0 `modelDescription.xml` (Co-Simulation and Model Exchange
//! attributes alike), with the standard's defaults for omitted attributes.

use std::collections::HashMap;
use std::path::Path;
use std::str::FromStr;

use anyhow::{Context, Result, anyhow, bail};
use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

/// `causality` of a ScalarVariable (default `local`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Independent parameter, set before initialization.
    Parameter,
    /// Parameter computed by the FMU from other parameters.
    CalculatedParameter,
    /// Input from the environment.
    Input,
    /// Output to the environment.
    Output,
    /// Internal variable.
    Local,
    /// The independent variable (time).
    Independent,
}

/// `variability` of a ScalarVariable (default `continuous`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// Changes only at events, set by the environment.
    Tunable,
    /// Changes only at events.
    Discrete,
    /// Changes continuously.
    Continuous,
}

/// `initial` of a ScalarVariable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    /// The start value is the initial value.
    Exact,
    /// The start value is a guess the FMU may change.
    Approx,
    /// The FMU computes the initial value.
    Calculated,
}

macro_rules! xml_enum {
    ($ty:ident { $($text:literal => $variant:ident),* $(,)? }) => {
        impl FromStr for $ty {
            type Err = anyhow::Error;
            fn from_str(s: &str) -> Result<Self> {
                match s {
                    $($text => Ok($ty::$variant),)*
                    other => Err(anyhow!(concat!("unknown ", stringify!($ty), " \"{}\""), other)),
                }
            }
        }

        impl $ty {
            /// The attribute value as written in the XML.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($ty::$variant => $text,)*
                }
            }
        }
    };
}

xml_enum!(Causality {
    "parameter" => Parameter,
    "calculatedParameter" => CalculatedParameter,
    "input" => Input,
    "output" => Output,
    "local" => Local,
    "independent" => Independent,
});
xml_enum!(Variability {
    "constant" => Constant,
    "fixed" => Fixed,
    "tunable" => Tunable,
    "discrete" => Discrete,
    "continuous" => Continuous,
});
xml_enum!(Initial {
    "exact" => Exact,
    "approx" => Approx,
    "calculated" => Calculated,
});

/// The typed part of a ScalarVariable (its `Real`, `Integer`, ... child element).
#[derive(Clone, Debug, PartialEq)]
pub enum VariableKind {
    /// `<Real>`.
    Real {
        /// `declaredType` (a SimpleType name).
        declared_type: Option<String>,
        /// `start`.
        start: Option<f64>,
        /// `unit` (falls back to the declared type's unit in [`ModelDescription::unit_of`]).
        unit: Option<String>,
        /// `min`.
        min: Option<f64>,
        /// `max`.
        max: Option<f64>,
        /// `derivative`: 1-based index of the variable this is the derivative of.
        derivative: Option<usize>,
    },
    /// `<Integer>`.
    Integer {
        /// `declaredType`.
        declared_type: Option<String>,
        /// `start`.
        start: Option<i32>,
        /// `min`.
        min: Option<i32>,
        /// `max`.
        max: Option<i32>,
    },
    /// `<Boolean>`.
    Boolean {
        /// `declaredType`.
        declared_type: Option<String>,
        /// `start`.
        start: Option<bool>,
    },
    /// `<String>`.
    String {
        /// `declaredType`.
        declared_type: Option<String>,
        /// `start`.
        start: Option<String>,
    },
    /// `<Enumeration>` (values cross the ABI as `fmi2Integer`).
    Enumeration {
        /// `declaredType` (required).
        declared_type: String,
        /// `start`.
        start: Option<i32>,
        /// `min`.
        min: Option<i32>,
        /// `max`.
        max: Option<i32>,
    },
}

/// The four FMI 2.0 base types as they cross the ABI.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer` (Integer and Enumeration variables).
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

impl VariableKind {
    /// The type the value crosses the ABI as.
    pub fn base_type(&self) -> BaseType {
        match self {
            VariableKind::Real { .. } => BaseType::Real,
            VariableKind::Integer { .. } | VariableKind::Enumeration { .. } => BaseType::Integer,
            VariableKind::Boolean { .. } => BaseType::Boolean,
            VariableKind::String { .. } => BaseType::String,
        }
    }

    /// The element name (`Real`, `Integer`, `Boolean`, `String`, `Enumeration`).
    pub fn type_name(&self) -> &'static str {
        match self {
            VariableKind::Real { .. } => "Real",
            VariableKind::Integer { .. } => "Integer",
            VariableKind::Boolean { .. } => "Boolean",
            VariableKind::String { .. } => "String",
            VariableKind::Enumeration { .. } => "Enumeration",
        }
    }

    /// `derivative` of a Real: the 1-based index of the state this is the derivative of.
    pub fn derivative_of(&self) -> Option<usize> {
        match self {
            VariableKind::Real { derivative, .. } => *derivative,
            _ => None,
        }
    }

    /// `declaredType`, if any.
    pub fn declared_type(&self) -> Option<&str> {
        match self {
            VariableKind::Real { declared_type, .. }
            | VariableKind::Integer { declared_type, .. }
            | VariableKind::Boolean { declared_type, .. }
            | VariableKind::String { declared_type, .. } => declared_type.as_deref(),
            VariableKind::Enumeration { declared_type, .. } => Some(declared_type),
        }
    }

    /// Whether a `start` attribute is present.
    pub fn has_start(&self) -> bool {
        match self {
            VariableKind::Real { start, .. } => start.is_some(),
            VariableKind::Integer { start, .. } | VariableKind::Enumeration { start, .. } => {
                start.is_some()
            }
            VariableKind::Boolean { start, .. } => start.is_some(),
            VariableKind::String { start, .. } => start.is_some(),
        }
    }
}

/// One `<ScalarVariable>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub value_reference: u32,
    /// `description`.
    pub description: Option<String>,
    /// `causality` (default `local`).
    pub causality: Causality,
    /// `variability` (default `continuous`).
    pub variability: Variability,
    /// `initial` as written (see [`ScalarVariable::effective_initial`]).
    pub initial: Option<Initial>,
    /// The typed child element.
    pub kind: VariableKind,
}

impl ScalarVariable {
    /// `initial`, or its default from causality and variability (FMI 2.0 section 2.2.7;
    /// inputs count as `exact`, as fmpy does). `None` where no initial applies.
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        use Causality as C;
        use Variability as V;
        match (self.variability, self.causality) {
            (V::Constant, C::Output | C::Local) => Some(Initial::Exact),
            (V::Fixed | V::Tunable, C::Parameter) => Some(Initial::Exact),
            (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => Some(Initial::Calculated),
            (V::Discrete | V::Continuous, C::Input) => Some(Initial::Exact),
            (V::Discrete | V::Continuous, C::Output | C::Local) => Some(Initial::Calculated),
            _ => None,
        }
    }
}

/// `<BaseUnit>`: exponents of the SI base units, and `factor`/`offset`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaseUnit {
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i32; 8],
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
}

/// `<DisplayUnit>`.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    /// `name`.
    pub name: String,
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
}

/// `<Unit>` of `<UnitDefinitions>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// `name`, e.g. `N.m`.
    pub name: String,
    /// The optional `<BaseUnit>`.
    pub base_unit: Option<BaseUnit>,
    /// The `<DisplayUnit>`s.
    pub display_units: Vec<DisplayUnit>,
}

/// `<Item>` of an enumeration type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EnumerationItem {
    /// `name`.
    pub name: String,
    /// `value`.
    pub value: i32,
    /// `description`.
    pub description: Option<String>,
}

/// The typed part of a `<SimpleType>`.
#[derive(Clone, Debug, PartialEq)]
pub enum SimpleTypeKind {
    /// `<Real>`.
    Real {
        /// `quantity`.
        quantity: Option<String>,
        /// `unit`.
        unit: Option<String>,
        /// `min`.
        min: Option<f64>,
        /// `max`.
        max: Option<f64>,
    },
    /// `<Integer>`.
    Integer {
        /// `min`.
        min: Option<i32>,
        /// `max`.
        max: Option<i32>,
    },
    /// `<Boolean>`.
    Boolean,
    /// `<String>`.
    String,
    /// `<Enumeration>` with its items.
    Enumeration {
        /// `quantity`.
        quantity: Option<String>,
        /// The `<Item>`s in document order.
        items: Vec<EnumerationItem>,
    },
}

/// `<SimpleType>` of `<TypeDefinitions>`.
#[derive(Clone, Debug, PartialEq)]
pub struct TypeDefinition {
    /// `name`.
    pub name: String,
    /// `description`.
    pub description: Option<String>,
    /// The typed child.
    pub kind: SimpleTypeKind,
}

/// `<DefaultExperiment>` (times in s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DefaultExperiment {
    /// `startTime` (s).
    pub start_time: Option<f64>,
    /// `stopTime` (s).
    pub stop_time: Option<f64>,
    /// `tolerance` (relative).
    pub tolerance: Option<f64>,
    /// `stepSize` (s).
    pub step_size: Option<f64>,
}

/// `<CoSimulation>` attributes (flags default to false).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CoSimulation {
    /// `modelIdentifier`: the shared library is `binaries/<platform>/<id>.so`.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder` (default 0).
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, as spelled by the standard).
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
}

/// `<Unknown>` of `<ModelStructure>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unknown {
    /// 1-based index into `<ModelVariables>`.
    pub index: usize,
    /// `dependencies` (1-based indices); `None` when the attribute is absent.
    pub dependencies: Option<Vec<usize>>,
}

/// A parsed `modelDescription.xml`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion` (`2.0`).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid`, passed to `fmi2Instantiate`.
    pub guid: String,
    /// `description`.
    pub description: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `<CoSimulation>`, if the FMU supports it.
    pub co_simulation: Option<CoSimulation>,
    /// `modelIdentifier` of `<ModelExchange>`, if the FMU supports it.
    pub model_exchange_identifier: Option<String>,
    /// `providesDirectionalDerivative` of `<ModelExchange>`.
    pub model_exchange_provides_directional_derivative: bool,
    /// `numberOfEventIndicators`.
    pub number_of_event_indicators: usize,
    /// `<UnitDefinitions>`.
    pub units: Vec<Unit>,
    /// `<TypeDefinitions>`.
    pub type_definitions: Vec<TypeDefinition>,
    /// `<DefaultExperiment>` (all fields `None` when absent).
    pub default_experiment: DefaultExperiment,
    /// `<ModelVariables>` in document order (index i is the XML's index i + 1).
    pub variables: Vec<ScalarVariable>,
    /// `<ModelStructure><Outputs>`.
    pub outputs: Vec<Unknown>,
    /// `<ModelStructure><Derivatives>`.
    pub derivatives: Vec<Unknown>,
    /// `<ModelStructure><InitialUnknowns>`.
    pub initial_unknowns: Vec<Unknown>,
}

/// A modelIdentifier names a shared library file and prefixes its C functions, so it must
/// be a C identifier and can never be a path: checked when the description is read, for
/// every interface (Co-Simulation, Model Exchange; FMI 3.0's ScheduledExecution too), so
/// no library is ever looked up by a name that is not one.
pub fn check_identifier(id: &str) -> Result<()> {
    let ok = !id.is_empty()
        && id.len() <= 200
        && id.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
        && !id.as_bytes()[0].is_ascii_digit();
    if !ok {
        bail!(
            "modelIdentifier {id:?} is not a plain identifier (letters, digits and _, not \
             starting with a digit, at most 200): refusing to load a library by that name"
        );
    }
    Ok(())
}

fn plain_identifier(id: String) -> Result<String> {
    check_identifier(&id)?;
    Ok(id)
}

impl ModelDescription {
    /// The continuous states (ModelStructure/Derivatives order): for each, the index in
    /// [`ModelDescription::variables`] of the state and of its derivative.
    pub fn continuous_states(&self) -> Vec<(usize, usize)> {
        self.derivatives
            .iter()
            .filter_map(|d| {
                let derivative = d.index - 1;
                let state = self.variables.get(derivative)?.kind.derivative_of()? - 1;
                Some((state, derivative))
            })
            .collect()
    }

    /// Reads and parses a `modelDescription.xml` file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let xml = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        Self::parse(&xml).with_context(|| format!("invalid model description {}", path.display()))
    }

    /// Parses the text of a `modelDescription.xml`.
    pub fn parse(xml: &str) -> Result<Self> {
        Parser::default().run(xml)
    }

    /// The `<CoSimulation>` `modelIdentifier`, or an error for a Model-Exchange-only FMU.
    pub fn model_identifier(&self) -> Result<&str> {
        self.co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.as_str())
            .ok_or_else(|| anyhow!("{} does not support Co-Simulation", self.model_name))
    }

    /// The variable called `name`.
    pub fn find(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The variables with causality `output`, in document order.
    pub fn output_variables(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    /// The type definition called `name`.
    pub fn type_definition(&self, name: &str) -> Option<&TypeDefinition> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    /// The items of the enumeration type `declared_type`.
    pub fn enumeration_items(&self, declared_type: &str) -> Option<&[EnumerationItem]> {
        match &self.type_definition(declared_type)?.kind {
            SimpleTypeKind::Enumeration { items, .. } => Some(items),
            _ => None,
        }
    }

    /// The unit of a variable: its own `unit`, else its declared type's.
    pub fn unit_of<'a>(&'a self, variable: &'a ScalarVariable) -> Option<&'a str> {
        if let VariableKind::Real {
            unit: Some(unit), ..
        } = &variable.kind
        {
            return Some(unit);
        }
        match &self.type_definition(variable.kind.declared_type()?)?.kind {
            SimpleTypeKind::Real { unit, .. } => unit.as_deref(),
            _ => None,
        }
    }
}

/// Attributes of one element, unescaped.
struct Attributes {
    element: String,
    values: HashMap<String, String>,
}

impl Attributes {
    fn read(e: &BytesStart<'_>) -> Result<Self> {
        let element = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let mut values = HashMap::new();
        for attribute in e.attributes() {
            let attribute = attribute.with_context(|| format!("bad attribute in <{element}>"))?;
            let key = String::from_utf8_lossy(attribute.key.local_name().as_ref()).into_owned();
            let value = attribute
                .unescape_value()
                .with_context(|| format!("bad value of {key} in <{element}>"))?
                .into_owned();
            values.insert(key, value);
        }
        Ok(Attributes { element, values })
    }

    fn string(&self, key: &str) -> Option<String> {
        self.values.get(key).cloned()
    }

    fn required(&self, key: &str) -> Result<String> {
        self.string(key)
            .ok_or_else(|| anyhow!("<{}> lacks the attribute {key}", self.element))
    }

    fn parsed<T: FromStr>(&self, key: &str) -> Result<Option<T>>
    where
        T::Err: std::fmt::Display,
    {
        self.values
            .get(key)
            .map(|v| {
                v.trim()
                    .parse::<T>()
                    .map_err(|e| anyhow!("<{}> {key}=\"{v}\": {e}", self.element))
            })
            .transpose()
    }

    fn real(&self, key: &str) -> Result<Option<f64>> {
        self.parsed::<f64>(key)
    }

    fn boolean(&self, key: &str) -> Result<Option<bool>> {
        self.values
            .get(key)
            .map(|v| {
                parse_xml_bool(v)
                    .ok_or_else(|| anyhow!("<{}> {key}=\"{v}\" is not a boolean", self.element))
            })
            .transpose()
    }

    fn flag(&self, key: &str) -> Result<bool> {
        Ok(self.boolean(key)?.unwrap_or(false))
    }

    fn indices(&self, key: &str) -> Result<Option<Vec<usize>>> {
        self.values
            .get(key)
            .map(|v| {
                v.split_whitespace()
                    .map(|i| {
                        i.parse::<usize>()
                            .map_err(|e| anyhow!("<{}> {key}: \"{i}\": {e}", self.element))
                    })
                    .collect()
            })
            .transpose()
    }
}

/// `xs:boolean`: `true`, `false`, `1`, `0`.
pub fn parse_xml_bool(s: &str) -> Option<bool> {
    match s.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// The variable being read between `<ScalarVariable>` and `</ScalarVariable>`.
struct PendingVariable {
    attributes: Attributes,
    kind: Option<VariableKind>,
}

#[derive(Default)]
struct Parser {
    md: ModelDescription,
    /// An FMI 3.0 description: variables are typed elements (`<Float64>`, ...) named by
    /// value reference in ModelStructure and `derivative` (converted to indices at the end).
    v3: bool,
    stack: Vec<String>,
    root_seen: bool,
    variable: Option<PendingVariable>,
    simple_type: Option<(Attributes, Option<SimpleTypeKind>)>,
}

impl Parser {
    fn run(mut self, xml: &str) -> Result<ModelDescription> {
        let mut reader = Reader::from_str(xml);
        loop {
            let position = reader.buffer_position();
            let event = reader
                .read_event()
                .with_context(|| format!("XML error near byte {position}"))?;
            match event {
                Event::Start(e) => {
                    let attributes = Attributes::read(&e)?;
                    let name = attributes.element.clone();
                    self.open(attributes)
                        .with_context(|| format!("in <{name}> near byte {position}"))?;
                    self.stack.push(name);
                }
                Event::Empty(e) => {
                    let attributes = Attributes::read(&e)?;
                    let name = attributes.element.clone();
                    self.open(attributes)
                        .and_then(|()| {
                            self.stack.push(name.clone());
                            let closed = self.close();
                            self.stack.pop();
                            closed
                        })
                        .with_context(|| format!("in <{name}> near byte {position}"))?;
                }
                Event::End(_) => {
                    self.close()
                        .with_context(|| format!("near byte {position}"))?;
                    self.stack.pop();
                }
                Event::Eof => break,
                _ => {}
            }
        }
        if let Some(open) = self.stack.last() {
            bail!("the document ends inside <{open}>");
        }
        if !self.root_seen {
            bail!("no <fmiModelDescription> element");
        }
        if self.v3 {
            self.resolve_value_references()?;
        }
        self.check()?;
        Ok(self.md)
    }

    fn parent(&self) -> Option<&str> {
        self.stack.last().map(String::as_str)
    }

    /// Whether the open elements end with `path` (innermost last).
    fn inside(&self, path: &[&str]) -> bool {
        self.stack.len() >= path.len()
            && self.stack[self.stack.len() - path.len()..]
                .iter()
                .zip(path)
                .all(|(a, b)| a == b)
    }

    fn open(&mut self, a: Attributes) -> Result<()> {
        match a.element.as_str() {
            "fmiModelDescription" if self.stack.is_empty() => {
                self.root_seen = true;
                self.md.fmi_version = a.required("fmiVersion")?;
                self.v3 = match self.md.fmi_version.as_str() {
                    "2.0" => false,
                    "3.0" => true,
                    other => bail!("fmiVersion \"{other}\" is neither 2.0 nor 3.0"),
                };
                self.md.model_name = a.required("modelName")?;
                self.md.guid = a.required(if self.v3 {
                    "instantiationToken"
                } else {
                    "guid"
                })?;
                self.md.description = a.string("description");
                self.md.generation_tool = a.string("generationTool");
                self.md.number_of_event_indicators =
                    a.parsed("numberOfEventIndicators")?.unwrap_or(0);
            }
            "CoSimulation" if self.parent() == Some("fmiModelDescription") => {
                self.md.co_simulation = Some(CoSimulation {
                    model_identifier: plain_identifier(a.required("modelIdentifier")?)?,
                    needs_execution_tool: a.flag("needsExecutionTool")?,
                    can_handle_variable_communication_step_size: a
                        .flag("canHandleVariableCommunicationStepSize")?,
                    can_interpolate_inputs: a.flag("canInterpolateInputs")?,
                    max_output_derivative_order: a.parsed("maxOutputDerivativeOrder")?.unwrap_or(0),
                    can_run_asynchronuously: a.flag("canRunAsynchronuously")?,
                    can_be_instantiated_only_once_per_process: a
                        .flag("canBeInstantiatedOnlyOncePerProcess")?,
                    can_not_use_memory_management_functions: a
                        .flag("canNotUseMemoryManagementFunctions")?,
                    can_get_and_set_fmu_state: a.flag(if self.v3 {
                        "canGetAndSetFMUState"
                    } else {
                        "canGetAndSetFMUstate"
                    })?,
                    can_serialize_fmu_state: a.flag(if self.v3 {
                        "canSerializeFMUState"
                    } else {
                        "canSerializeFMUstate"
                    })?,
                    provides_directional_derivative: a.flag(self.directional_derivative_flag())?,
                });
            }
            "ModelExchange" if self.parent() == Some("fmiModelDescription") => {
                self.md.model_exchange_identifier =
                    Some(plain_identifier(a.required("modelIdentifier")?)?);
                self.md.model_exchange_provides_directional_derivative =
                    a.flag(self.directional_derivative_flag())?;
            }
            // Not supported as an interface, but its library name is checked like the others.
            "ScheduledExecution" if self.parent() == Some("fmiModelDescription") => {
                plain_identifier(a.required("modelIdentifier")?)?;
            }
            // FMI 3.0 type definitions: the type element is the definition.
            "Float64Type" | "Float32Type" | "Int32Type" | "BooleanType" | "StringType"
            | "EnumerationType"
                if self.v3 && self.parent() == Some("TypeDefinitions") =>
            {
                let kind = simple_type_kind(fmi2_name(&a.element), &a)?;
                self.simple_type = Some((a, Some(kind)));
            }

            "Float64" | "Int32" | "Boolean" | "String" | "Enumeration"
                if self.v3 && self.parent() == Some("ModelVariables") =>
            {
                let kind = variable_kind_3(&a)?;
                self.variable = Some(PendingVariable {
                    attributes: a,
                    kind: Some(kind),
                });
            }
            "Float32" | "Int8" | "UInt8" | "Int16" | "UInt16" | "UInt32" | "Int64" | "UInt64"
            | "Binary" | "Clock"
                if self.v3 && self.parent() == Some("ModelVariables") =>
            {
                bail!(
                    "variable \"{}\" is a {}: this importer reads Float64, Int32, Boolean, String and Enumeration variables",
                    a.string("name").unwrap_or_default(),
                    a.element
                );
            }
            "Dimension" if self.v3 && self.variable.is_some() => {
                bail!("array variables (<Dimension>) are not supported by this importer");
            }
            "Start" if self.v3 && self.variable.is_some() => {
                let value = a.required("value")?;
                if let Some(PendingVariable {
                    kind: Some(VariableKind::String { start, .. }),
                    ..
                }) = &mut self.variable
                {
                    *start = Some(value);
                }
            }
            "Output" | "ContinuousStateDerivative" | "InitialUnknown" | "EventIndicator"
                if self.v3 && self.parent() == Some("ModelStructure") =>
            {
                // Value references for now: `resolve_value_references` turns them into
                // the 1-based indices of FMI 2.0.
                let unknown = Unknown {
                    index: a.parsed::<usize>("valueReference")?.ok_or_else(|| {
                        anyhow!("<{}> lacks the attribute valueReference", a.element)
                    })?,
                    dependencies: a.indices("dependencies")?,
                };
                match a.element.as_str() {
                    "Output" => self.md.outputs.push(unknown),
                    "ContinuousStateDerivative" => self.md.derivatives.push(unknown),
                    "InitialUnknown" => self.md.initial_unknowns.push(unknown),
                    _ => self.md.number_of_event_indicators += 1,
                }
            }
            "Unit" if self.parent() == Some("UnitDefinitions") => {
                self.md.units.push(Unit {
                    name: a.required("name")?,
                    base_unit: None,
                    display_units: Vec::new(),
                });
            }
            "BaseUnit" if self.parent() == Some("Unit") => {
                let mut exponents = [0; 8];
                for (e, key) in exponents
                    .iter_mut()
                    .zip(["kg", "m", "s", "A", "K", "mol", "cd", "rad"])
                {
                    *e = a.parsed(key)?.unwrap_or(0);
                }
                let base = BaseUnit {
                    exponents,
                    factor: a.real("factor")?.unwrap_or(1.0),
                    offset: a.real("offset")?.unwrap_or(0.0),
                };
                self.last_unit()?.base_unit = Some(base);
            }
            "DisplayUnit" if self.parent() == Some("Unit") => {
                let display = DisplayUnit {
                    name: a.required("name")?,
                    factor: a.real("factor")?.unwrap_or(1.0),
                    offset: a.real("offset")?.unwrap_or(0.0),
                };
                self.last_unit()?.display_units.push(display);
            }
            "SimpleType" if self.parent() == Some("TypeDefinitions") => {
                self.simple_type = Some((a, None));
            }
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
                if self.parent() == Some("SimpleType") =>
            {
                let kind = simple_type_kind(a.element.as_str(), &a)?;
                if let Some((_, slot)) = &mut self.simple_type {
                    *slot = Some(kind);
                }
            }
            // FMI 2.0: SimpleType/Enumeration/Item; FMI 3.0: EnumerationType/Item.
            "Item"
                if self.inside(&["SimpleType", "Enumeration"])
                    || (self.v3 && self.parent() == Some("EnumerationType")) =>
            {
                let item = EnumerationItem {
                    name: a.required("name")?,
                    value: a
                        .parsed("value")?
                        .ok_or_else(|| anyhow!("<Item> lacks the attribute value"))?,
                    description: a.string("description"),
                };
                if let Some((_, Some(SimpleTypeKind::Enumeration { items, .. }))) =
                    &mut self.simple_type
                {
                    items.push(item);
                }
            }
            "DefaultExperiment" if self.parent() == Some("fmiModelDescription") => {
                self.md.default_experiment = DefaultExperiment {
                    start_time: a.real("startTime")?,
                    stop_time: a.real("stopTime")?,
                    tolerance: a.real("tolerance")?,
                    step_size: a.real("stepSize")?,
                };
            }
            "ScalarVariable" if self.parent() == Some("ModelVariables") => {
                self.variable = Some(PendingVariable {
                    attributes: a,
                    kind: None,
                });
            }
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
                if self.parent() == Some("ScalarVariable") =>
            {
                let kind = variable_kind(a.element.as_str(), &a)?;
                if let Some(variable) = &mut self.variable {
                    variable.kind = Some(kind);
                }
            }
            "Unknown"
                if self.inside(&["ModelStructure", "Outputs"])
                    || self.inside(&["ModelStructure", "Derivatives"])
                    || self.inside(&["ModelStructure", "InitialUnknowns"]) =>
            {
                let unknown = Unknown {
                    index: a
                        .parsed("index")?
                        .ok_or_else(|| anyhow!("<Unknown> lacks the attribute index"))?,
                    dependencies: a.indices("dependencies")?,
                };
                match self.parent() {
                    Some("Outputs") => self.md.outputs.push(unknown),
                    Some("Derivatives") => self.md.derivatives.push(unknown),
                    _ => self.md.initial_unknowns.push(unknown),
                }
            }
            // Annotations, log categories, source files, ...: not needed.
            _ => {}
        }
        Ok(())
    }

    /// Called at the end of the innermost open element.
    fn close(&mut self) -> Result<()> {
        match self.parent() {
            Some("Float64" | "Int32" | "Boolean" | "String" | "Enumeration")
                if self.v3
                    && self.stack.len() >= 2
                    && self.stack[self.stack.len() - 2] == "ModelVariables" =>
            {
                if let Some(pending) = self.variable.take() {
                    let variable = finish_variable(pending)?;
                    self.md.variables.push(variable);
                }
            }
            Some(
                "Float64Type" | "Float32Type" | "Int32Type" | "BooleanType" | "StringType"
                | "EnumerationType",
            ) if self.v3 => {
                if let Some((a, kind)) = self.simple_type.take() {
                    self.md.type_definitions.push(TypeDefinition {
                        name: a.required("name")?,
                        description: a.string("description"),
                        kind: kind.expect("set when opened"),
                    });
                }
            }
            Some("ScalarVariable") if self.stack.len() >= 2 => {
                if let Some(pending) = self.variable.take() {
                    let variable = finish_variable(pending)?;
                    self.md.variables.push(variable);
                }
            }
            Some("SimpleType") => {
                if let Some((a, kind)) = self.simple_type.take() {
                    let name = a.required("name")?;
                    let kind =
                        kind.ok_or_else(|| anyhow!("<SimpleType name=\"{name}\"> has no type"))?;
                    self.md.type_definitions.push(TypeDefinition {
                        name,
                        description: a.string("description"),
                        kind,
                    });
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// `providesDirectionalDerivative` (2.0) or `providesDirectionalDerivatives` (3.0).
    fn directional_derivative_flag(&self) -> &'static str {
        if self.v3 {
            "providesDirectionalDerivatives"
        } else {
            "providesDirectionalDerivative"
        }
    }

    /// FMI 3.0 names variables by value reference in ModelStructure and `derivative`;
    /// the rest of the importer (as FMI 2.0) by 1-based index in document order.
    fn resolve_value_references(&mut self) -> Result<()> {
        let mut index_of = HashMap::new();
        for (i, v) in self.md.variables.iter().enumerate() {
            if index_of.insert(v.value_reference as usize, i + 1).is_some() {
                bail!(
                    "valueReference {} is used twice (FMI 3.0 requires unique ones)",
                    v.value_reference
                );
            }
        }
        let index = |vr: usize, what: &str| {
            index_of
                .get(&vr)
                .copied()
                .ok_or_else(|| anyhow!("{what}: valueReference {vr} names no variable"))
        };
        for (list, what) in [
            (&mut self.md.outputs, "ModelStructure/Output"),
            (
                &mut self.md.derivatives,
                "ModelStructure/ContinuousStateDerivative",
            ),
            (
                &mut self.md.initial_unknowns,
                "ModelStructure/InitialUnknown",
            ),
        ] {
            for unknown in list.iter_mut() {
                unknown.index = index(unknown.index, what)?;
                if let Some(deps) = &mut unknown.dependencies {
                    for d in deps.iter_mut() {
                        *d = index(*d, what)?;
                    }
                }
            }
        }
        for v in &mut self.md.variables {
            if let VariableKind::Real {
                derivative: Some(d),
                ..
            } = &mut v.kind
            {
                *d = index(*d, &format!("variable \"{}\" derivative", v.name))?;
            }
        }
        Ok(())
    }

    fn last_unit(&mut self) -> Result<&mut Unit> {
        self.md
            .units
            .last_mut()
            .ok_or_else(|| anyhow!("unit element outside <Unit>"))
    }

    /// Cross-references that a later lookup relies on.
    fn check(&self) -> Result<()> {
        let n = self.md.variables.len();
        // An importer allocates this many values per evaluation: bound it by the model's
        // size, not by what a hostile file claims.
        let indicators = self.md.number_of_event_indicators;
        if indicators > n.max(1) * 16 {
            bail!(
                "numberOfEventIndicators=\"{indicators}\" is implausible for {n} variables (at most {})",
                n.max(1) * 16
            );
        }
        for unknown in &self.md.derivatives {
            let index = unknown.index;
            let state = self
                .md
                .variables
                .get(index.wrapping_sub(1))
                .and_then(|v| v.kind.derivative_of());
            if index >= 1 && index <= n && state.is_none_or(|s| s == 0 || s > n) {
                bail!(
                    "ModelStructure/Derivatives: variable {index} has no valid `derivative` attribute"
                );
            }
        }
        for (list, what) in [
            (&self.md.outputs, "Outputs"),
            (&self.md.derivatives, "Derivatives"),
            (&self.md.initial_unknowns, "InitialUnknowns"),
        ] {
            for unknown in list {
                if unknown.index == 0 || unknown.index > n {
                    bail!(
                        "ModelStructure/{what}: index {} is outside 1..={n}",
                        unknown.index
                    );
                }
            }
        }
        for variable in &self.md.variables {
            if let Some(declared) = variable.kind.declared_type()
                && self.md.type_definition(declared).is_none()
            {
                bail!(
                    "variable \"{}\" has declaredType \"{declared}\", which is not defined",
                    variable.name
                );
            }
        }
        Ok(())
    }
}

fn variable_kind(element: &str, a: &Attributes) -> Result<VariableKind> {
    let declared_type = a.string("declaredType");
    Ok(match element {
        "Real" => VariableKind::Real {
            declared_type,
            start: a.real("start")?,
            unit: a.string("unit"),
            min: a.real("min")?,
            max: a.real("max")?,
            derivative: a.parsed("derivative")?,
        },
        "Integer" => VariableKind::Integer {
            declared_type,
            start: a.parsed("start")?,
            min: a.parsed("min")?,
            max: a.parsed("max")?,
        },
        "Boolean" => VariableKind::Boolean {
            declared_type,
            start: a.boolean("start")?,
        },
        "String" => VariableKind::String {
            declared_type,
            start: a.string("start"),
        },
        _ => VariableKind::Enumeration {
            declared_type: declared_type
                .ok_or_else(|| anyhow!("<Enumeration> lacks the attribute declaredType"))?,
            start: a.parsed("start")?,
            min: a.parsed("min")?,
            max: a.parsed("max")?,
        },
    })
}

/// The FMI 2.0 name of an FMI 3.0 type element (`Float64` is read as `Real`, ...).
fn fmi2_name(element: &str) -> &str {
    match element {
        "Float64" | "Float64Type" | "Float32Type" => "Real",
        "Int32" | "Int32Type" => "Integer",
        "BooleanType" => "Boolean",
        "StringType" => "String",
        "EnumerationType" => "Enumeration",
        other => other,
    }
}

/// A type definition's kind from its `Real`, `Integer`, ... element (`element`: the FMI
/// 2.0 name).
fn simple_type_kind(element: &str, a: &Attributes) -> Result<SimpleTypeKind> {
    Ok(match element {
        "Real" => SimpleTypeKind::Real {
            quantity: a.string("quantity"),
            unit: a.string("unit"),
            min: a.real("min")?,
            max: a.real("max")?,
        },
        "Integer" => SimpleTypeKind::Integer {
            min: a.parsed("min")?,
            max: a.parsed("max")?,
        },
        "Boolean" => SimpleTypeKind::Boolean,
        "String" => SimpleTypeKind::String,
        _ => SimpleTypeKind::Enumeration {
            quantity: a.string("quantity"),
            items: Vec::new(),
        },
    })
}

/// An FMI 3.0 variable element's typed part: read as its FMI 2.0 twin, except that a
/// String's start comes from its `<Start>` child.
fn variable_kind_3(a: &Attributes) -> Result<VariableKind> {
    Ok(match variable_kind(fmi2_name(&a.element), a)? {
        VariableKind::String { declared_type, .. } => VariableKind::String {
            declared_type,
            start: None,
        },
        kind => kind,
    })
}

fn finish_variable(pending: PendingVariable) -> Result<ScalarVariable> {
    let a = pending.attributes;
    let name = a.required("name")?;
    let context = || format!("variable \"{name}\"");
    let value_reference = a
        .parsed::<u32>("valueReference")
        .with_context(context)?
        .ok_or_else(|| anyhow!("variable \"{name}\" lacks valueReference"))?;
    let kind = pending.kind.ok_or_else(|| {
        anyhow!("variable \"{name}\" has no Real/Integer/Boolean/String/Enumeration element")
    })?;
    Ok(ScalarVariable {
        value_reference,
        description: a.string("description"),
        causality: a
            .parsed("causality")
            .with_context(context)?
            .unwrap_or(Causality::Local),
        variability: a
            .parsed("variability")
            .with_context(context)?
            .unwrap_or(Variability::Continuous),
        initial: a.parsed("initial").with_context(context)?,
        kind,
        name,
    })
}
