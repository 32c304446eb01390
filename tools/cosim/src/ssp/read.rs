//! Reading SSP documents (`.ssd`, `.ssv`, `.ssm`) and opening an `.ssp` for a run:
//! everything that would change the experiment's meaning is checked or refused by name.

use std::fs::{self, File};
use std::io;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use quick_xml::events::{BytesStart, Event};
use twr_import::model_description::{BaseUnit, ModelDescription, Unit};

use super::types::{
    FMU_TYPE, MappingEntry, ParameterSet, ParameterValue, SspBinding, SspComponent, SspSystem,
    unit_of,
};

/// The attribute `name` of `e`, unescaped.
fn attr(e: &BytesStart, name: &str) -> Result<Option<String>> {
    match e.try_get_attribute(name)? {
        Some(a) => Ok(Some(a.unescape_value()?.into_owned())),
        None => Ok(None),
    }
}

fn required(e: &BytesStart, name: &str) -> Result<String> {
    attr(e, name)?.ok_or_else(|| {
        anyhow!(
            "<{}> has no `{name}` attribute",
            String::from_utf8_lossy(e.name().as_ref())
        )
    })
}

/// The local part of a (prefixed) element name.
fn local(e: &BytesStart) -> String {
    String::from_utf8_lossy(e.local_name().as_ref()).into_owned()
}

fn seconds(e: &BytesStart, name: &str) -> Result<Option<f64>> {
    attr(e, name)?
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| anyhow!("DefaultExperiment {name}=\"{t}\" is not a time"))
        })
        .transpose()
}

/// Reads `SystemStructure.ssd`: the top-level system's components (FMUs), connections,
/// parameter bindings of the system and of its components (sources inside the archive,
/// with an optional `.ssm` mapping) and default experiment. What would change the experiment's meaning is
/// refused by name: nested systems, signal dictionaries, inline mappings, two elements
/// of one name, an input driven by two connections, a stop time not after the start.
pub fn read_system_structure(xml: &str) -> Result<SspSystem> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut system = SspSystem {
        components: Vec::new(),
        connections: Vec::new(),
        bound: Vec::new(),
        start_time: None,
        stop_time: None,
    };
    // The open elements (local names), to know where a binding or a connector sits.
    let mut path: Vec<String> = Vec::new();
    let mut seen_root = false;
    let mut seen_experiment = false;
    loop {
        let event = reader
            .read_event()
            .context("SystemStructure.ssd is not well-formed XML")?;
        let (e, is_empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                path.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = local(e);
        let parent = path.last().map(String::as_str);
        match (parent, name.as_str()) {
            (None, "SystemStructureDescription") => {
                seen_root = true;
                let version = attr(e, "version")?.unwrap_or_default();
                if !version.starts_with("1.") {
                    bail!("SSP version \"{version}\": only 1.x is read");
                }
            }
            (None, other) => {
                bail!("the root element is <{other}>, not <ssd:SystemStructureDescription>")
            }
            (Some("Elements"), "System") => {
                bail!("nested systems are not supported (one system of FMU components)")
            }
            (Some("Elements"), "Component") => {
                let kind = attr(e, "type")?.unwrap_or_else(|| FMU_TYPE.to_owned());
                if kind != FMU_TYPE {
                    bail!("component type \"{kind}\" is not an FMU ({FMU_TYPE})");
                }
                system.components.push(SspComponent {
                    name: required(e, "name")?,
                    source: required(e, "source")?,
                });
            }
            (Some("Elements"), "SignalDictionaryReference") => {
                bail!("signal dictionaries are not supported")
            }
            (Some("Connections"), "Connection") => {
                if !is_empty {
                    // A connection with a transformation changes values: not supported.
                    bail!(
                        "connection {}.{} -> {}.{}: transformations are not supported",
                        required(e, "startElement")?,
                        required(e, "startConnector")?,
                        required(e, "endElement")?,
                        required(e, "endConnector")?
                    );
                }
                system.connections.push((
                    (required(e, "startElement")?, required(e, "startConnector")?),
                    (required(e, "endElement")?, required(e, "endConnector")?),
                ));
            }
            (Some("ParameterBindings"), "ParameterBinding") => {
                let mut owners = path.iter().rev().skip(1).map(String::as_str);
                let component = match (owners.next(), owners.next()) {
                    (Some("System"), _) => None,
                    // The component element open now (components are read under
                    // Elements only, so it is the last one read).
                    (Some("Component"), Some("Elements")) => Some(
                        system
                            .components
                            .last()
                            .map(|c| c.name.clone())
                            .ok_or_else(|| anyhow!("a parameter binding outside a component"))?,
                    ),
                    _ => bail!("a parameter binding outside the system and its components"),
                };
                if attr(e, "prefix")?.is_some_and(|p| !p.is_empty()) {
                    bail!("parameter bindings with a prefix are not supported");
                }
                match attr(e, "source")? {
                    Some(source) => system.bound.push(SspBinding {
                        source,
                        mapping: None,
                        component,
                    }),
                    None => bail!("inline parameter values are not supported (use a .ssv file)"),
                }
            }
            (Some("ParameterBinding"), "ParameterMapping") => {
                let Some(source) = attr(e, "source")? else {
                    bail!("inline parameter mappings are not supported (use a .ssm file)")
                };
                let binding = system
                    .bound
                    .last_mut()
                    .ok_or_else(|| anyhow!("a parameter mapping outside a parameter binding"))?;
                if binding.mapping.replace(source).is_some() {
                    bail!("a parameter binding with two mappings");
                }
            }
            (Some("SystemStructureDescription"), "DefaultExperiment") => {
                // Two would be two experiments (the XSD allows one).
                if std::mem::replace(&mut seen_experiment, true) {
                    bail!("two DefaultExperiment elements");
                }
                system.start_time = seconds(e, "startTime")?;
                system.stop_time = seconds(e, "stopTime")?;
            }
            _ => {}
        }
        if !is_empty {
            path.push(name);
        }
    }
    if !seen_root {
        bail!("SystemStructure.ssd is empty");
    }
    // The system's bindings take precedence over its components' (applied last); a
    // stable sort keeps each level's document order.
    system.bound.sort_by_key(|b| b.component.is_none());
    if system.components.is_empty() {
        bail!("the system has no FMU component");
    }
    for (i, c) in system.components.iter().enumerate() {
        if system.components[..i].iter().any(|d| d.name == c.name) {
            bail!(
                "two components are named \"{}\": element names must be unique (each connection and parameter names one)",
                c.name
            );
        }
    }
    for (i, (from, to)) in system.connections.iter().enumerate() {
        if let Some((other, _)) = system.connections[..i].iter().find(|(_, t)| t == to) {
            bail!(
                "input {}.{} is driven by two connections (from {}.{} and from {}.{}): an input has one source",
                to.0,
                to.1,
                other.0,
                other.1,
                from.0,
                from.1
            );
        }
    }
    if let (Some(start), Some(stop)) = (system.start_time, system.stop_time)
        && stop <= start
    {
        bail!("DefaultExperiment stopTime {stop} s is not after startTime {start} s");
    }
    for ((fe, _), (te, _)) in &system.connections {
        for element in [fe, te] {
            if !system.components.iter().any(|c| &c.name == element) {
                bail!(
                    "a connection names element \"{element}\", which the system does not have (connections to the system's own connectors are not supported)"
                );
            }
        }
    }
    Ok(system)
}

/// The `<ssc:BaseUnit>` attributes: SI exponents, factor and offset.
fn base_unit(e: &BytesStart) -> Result<BaseUnit> {
    let mut exponents = [0; 8];
    for (x, key) in exponents
        .iter_mut()
        .zip(["kg", "m", "s", "A", "K", "mol", "cd", "rad"])
    {
        if let Some(t) = attr(e, key)? {
            *x = t
                .trim()
                .parse()
                .map_err(|_| anyhow!("BaseUnit {key}=\"{t}\" is not an integer"))?;
        }
    }
    let number = |key: &str, default: f64| -> Result<f64> {
        attr(e, key)?.map_or(Ok(default), |t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| anyhow!("BaseUnit {key}=\"{t}\" is not a finite number"))
        })
    };
    let factor = number("factor", 1.0)?;
    if factor == 0.0 {
        bail!("BaseUnit factor=\"0\": a unit cannot be zero times its base");
    }
    Ok(BaseUnit {
        exponents,
        factor,
        offset: number("offset", 0.0)?,
    })
}

/// Reads a `.ssv` parameter set (its values and the units it defines).
pub fn read_parameter_values(xml: &str) -> Result<ParameterSet> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut set = ParameterSet::default();
    let mut current: Option<String> = None;
    loop {
        let event = reader
            .read_event()
            .context("the parameter set is not well-formed XML")?;
        let e = match &event {
            Event::Start(e) | Event::Empty(e) => e,
            Event::Eof => break,
            _ => continue,
        };
        let name = local(e);
        match name.as_str() {
            "ParameterSet" => set.name = attr(e, "name")?.unwrap_or_default(),
            "Parameter" => current = Some(required(e, "name")?),
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration" => {
                let Some(parameter) = current.take() else {
                    continue;
                };
                let text = required(e, "value")?;
                let bad = || anyhow!("parameter {parameter}: \"{text}\" is not a {name}");
                let value = match name.as_str() {
                    "Real" => {
                        let unit = attr(e, "unit")?.filter(|u| !u.is_empty());
                        ParameterValue::Real(text.trim().parse().map_err(|_| bad())?, unit)
                    }
                    "Integer" => ParameterValue::Integer(text.trim().parse().map_err(|_| bad())?),
                    "Boolean" => ParameterValue::Boolean(
                        twr_import::model_description::parse_xml_bool(text.trim())
                            .ok_or_else(bad)?,
                    ),
                    "String" => ParameterValue::String(text),
                    _ => ParameterValue::Enumeration(text),
                };
                if set.parameters.iter().any(|(n, _)| *n == parameter) {
                    bail!("parameter {parameter} is given twice");
                }
                set.parameters.push((parameter, value));
            }
            "Binary" => bail!("binary parameters are not supported"),
            "Unit" => {
                let unit = required(e, "name")?;
                if set.units.iter().any(|u| u.name == unit) {
                    bail!("unit \"{unit}\" is defined twice");
                }
                set.units.push(Unit {
                    name: unit,
                    base_unit: None,
                    display_units: Vec::new(),
                });
            }
            "BaseUnit" => {
                let unit = set
                    .units
                    .last_mut()
                    .ok_or_else(|| anyhow!("a BaseUnit outside a Unit"))?;
                unit.base_unit = Some(base_unit(e)?);
            }
            _ => {}
        }
    }
    Ok(set)
}

/// Reads a `.ssm` parameter mapping: its entries (renamings, with a linear transformation
/// of Real values); the other transformations are refused by name.
pub fn read_parameter_mapping(xml: &str) -> Result<Vec<MappingEntry>> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut entries: Vec<MappingEntry> = Vec::new();
    let mut seen_root = false;
    loop {
        let event = reader
            .read_event()
            .context("the parameter mapping is not well-formed XML")?;
        let e = match &event {
            Event::Start(e) | Event::Empty(e) => e,
            Event::Eof => break,
            _ => continue,
        };
        match local(e).as_str() {
            "ParameterMapping" => seen_root = true,
            "MappingEntry" => {
                let entry = MappingEntry {
                    source: required(e, "source")?,
                    target: required(e, "target")?,
                    linear: None,
                };
                if entries.iter().any(|m| m.source == entry.source) {
                    bail!("the mapping names source {} twice", entry.source);
                }
                if entries.iter().any(|m| m.target == entry.target) {
                    bail!("the mapping binds target {} twice", entry.target);
                }
                entries.push(entry);
            }
            "LinearTransformation" => {
                let entry = entries
                    .last_mut()
                    .ok_or_else(|| anyhow!("a transformation outside a mapping entry"))?;
                let number = |key: &str, default: f64| -> Result<f64> {
                    attr(e, key)?.map_or(Ok(default), |t| {
                        t.trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| {
                                anyhow!(
                                    "mapping of {}: {key}=\"{t}\" is not a finite number",
                                    entry.source
                                )
                            })
                    })
                };
                entry.linear = Some((number("factor", 1.0)?, number("offset", 0.0)?));
            }
            other @ ("BooleanMappingTransformation"
            | "IntegerMappingTransformation"
            | "EnumerationMappingTransformation") => {
                bail!("{other} is not supported (only renaming and LinearTransformation)")
            }
            _ => {}
        }
    }
    if !seen_root {
        bail!("no <ssm:ParameterMapping> element");
    }
    Ok(entries)
}

/// `set` seen through `mapping`: each mapped parameter renamed (its Real value
/// transformed); the others keep their names (SSP 1.0: unmapped names bind by name).
pub fn apply_mapping(set: &ParameterSet, mapping: &[MappingEntry]) -> Result<ParameterSet> {
    let mut out = set.clone();
    for (name, value) in &mut out.parameters {
        let Some(m) = mapping.iter().find(|m| m.source == *name) else {
            continue;
        };
        if let Some((factor, offset)) = m.linear {
            match value {
                ParameterValue::Real(x, _) => *x = factor * *x + offset,
                _ => bail!(
                    "mapping of {}: a LinearTransformation applies to Real values only",
                    m.source
                ),
            }
        }
        name.clone_from(&m.target);
    }
    for (i, (name, _)) in out.parameters.iter().enumerate() {
        if out.parameters[..i].iter().any(|(n, _)| n == name) {
            bail!("after the mapping, parameter {name} is given twice");
        }
    }
    Ok(out)
}

/// `value` in unit `from` (as written in `set`) as a value in the unit of variable
/// `variable` of `md`: the same unit; a DisplayUnit of the variable's unit; or the two
/// units' SI base units, from the set's and the FMU's definitions, when their exponents
/// agree. Anything else is refused (a value in degrees is never taken as radians).
pub fn convert_unit(
    value: f64,
    from: &str,
    set: &ParameterSet,
    md: &ModelDescription,
    variable: &str,
) -> Result<f64> {
    let to = unit_of(md, variable);
    let Some(to) = to else {
        bail!(
            "{variable} has no unit in {}, so a value in \"{from}\" cannot be converted: give it without a unit",
            md.model_name
        );
    };
    if to == from {
        return Ok(value);
    }
    let fmu_unit = |name: &str| md.units.iter().find(|u| u.name == name);
    let converted = if let Some(d) = fmu_unit(&to)
        .and_then(|u| u.display_units.iter().find(|d| d.name == from))
        .filter(|d| d.factor != 0.0)
    {
        // FMI: display value = factor * value + offset.
        (value - d.offset) / d.factor
    } else {
        let base = |name: &str| {
            set.units
                .iter()
                .find(|u| u.name == name)
                .or_else(|| fmu_unit(name))
                .and_then(|u| u.base_unit)
                .or_else(|| {
                    twr_fmi_core::units::base_unit(name).map(|b| BaseUnit {
                        exponents: b.exponents(),
                        factor: 1.0,
                        offset: 0.0,
                    })
                })
        };
        match (base(from), base(&to)) {
            (Some(f), Some(t)) if f.exponents == t.exponents => {
                (f.factor * value + f.offset - t.offset) / t.factor
            }
            (Some(_), Some(_)) => bail!(
                "{variable}: a value in \"{from}\" is not a quantity of the variable's unit \"{to}\" (other SI base units): refused"
            ),
            _ => bail!(
                "{variable}: unit \"{from}\" is not the variable's unit \"{to}\" and neither the parameter set nor the FMU defines it in SI base units: refused, not taken as \"{to}\""
            ),
        }
    };
    if !converted.is_finite() {
        bail!("{variable}: {value} {from} is not a finite value in {to}");
    }
    Ok(converted)
}

// ---- running ----

/// An `.ssp` unpacked (into a temporary directory, removed on drop), its system read and
/// its FMUs opened.
pub struct OpenedSsp {
    /// The system.
    pub system: SspSystem,
    /// The distinct FMUs the components name, each unpacked once.
    pub fmus: Vec<twr_import::OpenedFmu>,
    /// For each component (in the order of `system.components`), its FMU in `fmus`.
    pub component_fmu: Vec<usize>,
    /// The unpacked root.
    pub root: PathBuf,
    _dir: twr_import::cleanup::TempDir,
}

/// `source` as a plain relative path inside the archive (no URI scheme, no `..`, not
/// absolute).
fn inside(source: &str) -> Result<PathBuf> {
    let path = Path::new(source);
    let plain = !source.contains(':')
        && path.components().all(|c| {
            matches!(
                c,
                std::path::Component::Normal(_) | std::path::Component::CurDir
            )
        });
    if plain && !source.is_empty() {
        Ok(path.to_path_buf())
    } else {
        bail!(
            "source \"{source}\" is not a path inside the archive (relative, without `..` or a URI scheme): refused"
        )
    }
}

/// `path` without `.` components, so that two spellings of one source compare equal.
fn normalized(path: &Path) -> PathBuf {
    path.components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
}

/// An XML document of the archive: a regular file of at most 64 MiB.
fn read_text(path: &Path) -> Result<String> {
    let meta =
        fs::symlink_metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
    if !meta.is_file() {
        bail!("{} is not a regular file", path.display());
    }
    if meta.len() > 64 << 20 {
        bail!(
            "{} has {} bytes, more than the 64 MiB read",
            path.display(),
            meta.len()
        );
    }
    fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

impl OpenedSsp {
    /// Unpacks `ssp` with the importer's checks and limits, reads its system structure
    /// and opens every component's FMU. The limits hold for the archive as a whole, the
    /// FMUs inside it included, and each distinct source is unpacked once (however many
    /// components name it).
    pub fn open(ssp: &Path) -> Result<Self> {
        let dir =
            twr_import::cleanup::TempDir::new().context("cannot create a temporary directory")?;
        let file = File::open(ssp).with_context(|| format!("cannot open {}", ssp.display()))?;
        let limits = twr_import::archive::limits();
        let mut used = twr_import::Unpacked::default();
        twr_import::archive::unpack_counted(
            io::BufReader::new(file),
            dir.path(),
            &limits,
            &mut used,
        )
        .with_context(|| format!("cannot unpack {}", ssp.display()))?;
        let root = dir.path().to_path_buf();
        let ssd_path = root.join("SystemStructure.ssd");
        let ssd = read_text(&ssd_path)
            .with_context(|| format!("{} has no SystemStructure.ssd", ssp.display()))?;
        let system =
            read_system_structure(&ssd).with_context(|| format!("in {}", ssp.display()))?;
        let mut sources: Vec<PathBuf> = Vec::new();
        let mut fmus = Vec::new();
        let mut component_fmu = Vec::new();
        for c in &system.components {
            let relative =
                normalized(&inside(&c.source).with_context(|| format!("component {}", c.name))?);
            let k = match sources.iter().position(|s| *s == relative) {
                Some(k) => k,
                None => {
                    let fmu = twr_import::open_counted(&root.join(&relative), &limits, &mut used)
                        .with_context(|| {
                        format!("component {} ({}) of {}", c.name, c.source, ssp.display())
                    })?;
                    sources.push(relative);
                    fmus.push(fmu);
                    fmus.len() - 1
                }
            };
            component_fmu.push(k);
        }
        Ok(OpenedSsp {
            system,
            fmus,
            component_fmu,
            root,
            _dir: dir,
        })
    }

    /// The FMU of each component, in component order.
    pub fn component_fmus(&self) -> Vec<&twr_import::OpenedFmu> {
        self.component_fmu.iter().map(|&k| &self.fmus[k]).collect()
    }

    /// The parameter set `name_or_path`: a set of the archive by name
    /// (`resources/<name>.ssv`) or by its path inside it, else a `.ssv` file.
    pub fn parameter_set(&self, name_or_path: &str) -> Result<ParameterSet> {
        let candidates = [
            inside(&format!("resources/{name_or_path}.ssv")).ok(),
            inside(name_or_path).ok(),
        ];
        let path = candidates
            .into_iter()
            .flatten()
            .map(|p| self.root.join(p))
            .find(|p| p.is_file())
            .unwrap_or_else(|| PathBuf::from(name_or_path));
        let text = read_text(&path).with_context(|| {
            let names: Vec<String> = fs::read_dir(self.root.join("resources"))
                .into_iter()
                .flatten()
                .flatten()
                .filter_map(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    n.strip_suffix(".ssv").map(str::to_owned)
                })
                .collect();
            format!(
                "no parameter set \"{name_or_path}\" (in the archive: {})",
                if names.is_empty() {
                    "none".to_owned()
                } else {
                    names.join(", ")
                }
            )
        })?;
        read_parameter_values(&text).with_context(|| format!("in {}", path.display()))
    }

    /// The bound sets in the order they apply (the components', then the system's), each
    /// seen through its mapping, with hierarchical names: a component's set's names get
    /// the component's name in front (`theta0` bound to `plant` is `plant.theta0`).
    pub fn bound_sets(&self) -> Result<Vec<ParameterSet>> {
        self.system
            .bound
            .iter()
            .map(|binding| {
                let source = &binding.source;
                let path = self.root.join(inside(source)?);
                let text = read_text(&path).with_context(|| {
                    format!("the bound parameter set {source} is not in the archive")
                })?;
                let set = read_parameter_values(&text).with_context(|| format!("in {source}"))?;
                let mut set = match &binding.mapping {
                    None => set,
                    Some(mapping) => {
                        let path = self.root.join(inside(mapping)?);
                        let text = read_text(&path).with_context(|| {
                            format!("the parameter mapping {mapping} is not in the archive")
                        })?;
                        let entries = read_parameter_mapping(&text)
                            .with_context(|| format!("in {mapping}"))?;
                        apply_mapping(&set, &entries).with_context(|| format!("in {mapping}"))?
                    }
                };
                if let Some(component) = &binding.component {
                    for (name, _) in &mut set.parameters {
                        *name = format!("{component}.{name}");
                    }
                }
                Ok(set)
            })
            .collect()
    }

    /// The start values per component (`(name, text)`, in component order) of `sets`,
    /// applied in order: a parameter named `element.variable` goes to that component; a
    /// Real value with a unit is converted to the variable's unit ([`convert_unit`]).
    pub fn start_values(&self, sets: &[ParameterSet]) -> Result<Vec<Vec<(String, String)>>> {
        let mut out = vec![Vec::new(); self.system.components.len()];
        for set in sets {
            for (name, value) in &set.parameters {
                let (element, variable) = name.split_once('.').ok_or_else(|| {
                    anyhow!(
                        "parameter set {}: \"{name}\" is not ELEMENT.VARIABLE",
                        set.name
                    )
                })?;
                let i = self
                    .system
                    .components
                    .iter()
                    .position(|c| c.name == element)
                    .ok_or_else(|| {
                        anyhow!(
                            "parameter set {}: \"{name}\": the system has no element \"{element}\"",
                            set.name
                        )
                    })?;
                let text = match value {
                    ParameterValue::Real(x, Some(unit)) => {
                        let md = &self.fmus[self.component_fmu[i]].model_description;
                        let x = convert_unit(*x, unit, set, md, variable)
                            .with_context(|| format!("parameter set {}: {name}", set.name))?;
                        format!("{x:?}")
                    }
                    _ => value.text(),
                };
                out[i].push((variable.to_owned(), text));
            }
        }
        Ok(out)
    }

    /// The system as a co-simulation: every component recording all its outputs, started
    /// with the set `parameter_set` (a name or path, see [`OpenedSsp::parameter_set`]) or
    /// else the bound sets, wired by the system's connections alone, from its start time
    /// to its stop time (else 10 s later) at `step` \[s\], Gauss-Seidel. The caller may
    /// change any field (`twr cosim X.ssp` does for its options).
    pub fn cosim_spec(
        &self,
        parameter_set: Option<&str>,
        step: f64,
    ) -> Result<crate::cosim::CosimSpec<'_>> {
        let sets = match parameter_set {
            Some(name) => vec![self.parameter_set(name)?],
            None => self.bound_sets()?,
        };
        let names: Vec<String> = self
            .system
            .components
            .iter()
            .map(|c| c.name.clone())
            .collect();
        let start_time = self.system.start_time.unwrap_or(0.0);
        Ok(crate::cosim::CosimSpec {
            components: crate::cosim::ComponentSpec::recording_all(
                &names,
                &self.component_fmus(),
                self.start_values(&sets)?,
            ),
            connections: self.connections(),
            signals: Vec::new(),
            start_time,
            stop_time: self.system.stop_time.unwrap_or(start_time + 10.0),
            step,
            yes: false,
            scheme: crate::master::Scheme::GaussSeidel,
            wire_by_name: false,
        })
    }

    /// The connections as the master takes them (`"element.connector"` pairs).
    pub fn connections(&self) -> Vec<(String, String)> {
        self.system
            .connections
            .iter()
            .map(|((fe, fc), (te, tc))| (format!("{fe}.{fc}"), format!("{te}.{tc}")))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ssp::types::NS_SSD;
    use crate::ssp::write::parameter_values;

    #[test]
    fn a_parameter_set_reads_back_as_written() {
        let set = ParameterSet {
            name: "s".into(),
            parameters: vec![
                (
                    "plant.theta0".into(),
                    ParameterValue::Real(0.1, Some("rad".into())),
                ),
                ("plant.n_w".into(), ParameterValue::Integer(2)),
                ("plant.stop_on_fall".into(), ParameterValue::Boolean(false)),
                (
                    "plant.table_points".into(),
                    ParameterValue::String("0 0; 1 <2>".into()),
                ),
                (
                    "plant.terrain".into(),
                    ParameterValue::Enumeration("bump".into()),
                ),
            ],
            units: Vec::new(),
        };
        let back = read_parameter_values(&parameter_values(&set)).unwrap();
        assert_eq!((&back.name, &back.parameters), (&set.name, &set.parameters));
        // The writer defines the units it names, in SI base units.
        let rad = back.units.iter().find(|u| u.name == "rad").unwrap();
        assert_eq!(rad.base_unit.unwrap().exponents, [0, 0, 0, 0, 0, 0, 0, 1]);
    }

    #[test]
    fn sources_outside_the_archive_are_refused() {
        for bad in [
            "../x.fmu",
            "/etc/x.fmu",
            "resources/../../x.fmu",
            "file:///x.fmu",
            "",
        ] {
            assert!(inside(bad).is_err(), "{bad}");
        }
        assert!(inside("resources/TwrPlant.fmu").is_ok());
    }

    #[test]
    fn what_the_reader_does_not_support_is_refused_by_name() {
        let wrap = |body: &str| {
            format!(
                r#"<ssd:SystemStructureDescription xmlns:ssd="{NS_SSD}" version="1.0" name="n"><ssd:System name="s">{body}</ssd:System></ssd:SystemStructureDescription>"#
            )
        };
        let component =
            r#"<ssd:Elements><ssd:Component name="p" source="resources/P.fmu"/></ssd:Elements>"#;
        let cases = [
            (wrap(""), "no FMU component"),
            (
                wrap(r#"<ssd:Elements><ssd:System name="inner"/></ssd:Elements>"#),
                "nested systems",
            ),
            (
                wrap(&format!(
                    r#"{component}<ssd:Connections><ssd:Connection startElement="p" startConnector="a" endElement="q" endConnector="b"/></ssd:Connections>"#
                )),
                "element \"q\"",
            ),
            (
                wrap(&format!(
                    r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues/></ssd:ParameterBinding></ssd:ParameterBindings>{component}"#
                )),
                "inline parameter values",
            ),
            (
                r#"<ssd:SystemStructureDescription xmlns:ssd="x" version="2.0" name="n"/>"#
                    .to_owned(),
                "only 1.x",
            ),
        ];
        for (xml, expected) in cases {
            let err = format!("{:#}", read_system_structure(&xml).unwrap_err());
            assert!(err.contains(expected), "{expected}: {err}");
        }
        let ok = read_system_structure(&wrap(component)).unwrap();
        assert_eq!(ok.components[0].source, "resources/P.fmu");
    }

    fn system(body: &str, experiment: &str) -> String {
        format!(
            r#"<ssd:SystemStructureDescription xmlns:ssd="{NS_SSD}" version="1.0" name="n"><ssd:System name="s"><ssd:Elements><ssd:Component name="p" source="resources/P.fmu"/><ssd:Component name="c" source="resources/C.fmu"/></ssd:Elements>{body}</ssd:System>{experiment}</ssd:SystemStructureDescription>"#
        )
    }

    fn connection(from: (&str, &str), to: (&str, &str)) -> String {
        format!(
            r#"<ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
            from.0, from.1, to.0, to.1
        )
    }

    #[test]
    fn a_system_whose_meaning_is_ambiguous_is_refused() {
        // One input, two sources.
        let two = system(
            &format!(
                "<ssd:Connections>{}{}</ssd:Connections>",
                connection(("p", "theta"), ("c", "theta")),
                connection(("p", "x"), ("c", "theta"))
            ),
            "",
        );
        let e = format!("{:#}", read_system_structure(&two).unwrap_err());
        assert!(
            e.contains("input c.theta is driven by two connections (from p.theta and from p.x)"),
            "{e}"
        );
        // Two components of one name.
        let twice = system("", "").replace(r#"name="c""#, r#"name="p""#);
        let e = format!("{:#}", read_system_structure(&twice).unwrap_err());
        assert!(e.contains("two components are named \"p\""), "{e}");
        // A stop time that is not after the start.
        let backwards = system("", r#"<ssd:DefaultExperiment startTime="2" stopTime="1"/>"#);
        let e = format!("{:#}", read_system_structure(&backwards).unwrap_err());
        assert!(e.contains("stopTime 1 s is not after startTime 2 s"), "{e}");
        // Two experiments in one system: refused.
        let twice = system(
            "",
            r#"<ssd:DefaultExperiment startTime="0" stopTime="1"/><ssd:DefaultExperiment startTime="2" stopTime="3"/>"#,
        );
        let e = format!("{:#}", read_system_structure(&twice).unwrap_err());
        assert!(e.contains("two DefaultExperiment"), "{e}");
        // A start time is read (and honoured by the runner).
        let later = system("", r#"<ssd:DefaultExperiment startTime="2" stopTime="3"/>"#);
        let s = read_system_structure(&later).unwrap();
        assert_eq!((s.start_time, s.stop_time), (Some(2.0), Some(3.0)));
    }

    #[test]
    fn component_bindings_apply_first_and_the_system_s_take_precedence() {
        // SSP 1.0 (ssd:ParameterBinding): a component's set names the FMU's variables;
        // a binding at a higher level of the hierarchy wins over a lower one.
        let binding = |source: &str| {
            format!(
                r#"<ssd:ParameterBindings><ssd:ParameterBinding source="{source}"/></ssd:ParameterBindings>"#
            )
        };
        let ssd = format!(
            r#"<ssd:SystemStructureDescription xmlns:ssd="{NS_SSD}" version="1.0" name="n"><ssd:System name="s">{}<ssd:Elements><ssd:Component name="p" source="resources/P.fmu"><ssd:Connectors/>{}</ssd:Component><ssd:Component name="c" source="resources/C.fmu">{}</ssd:Component></ssd:Elements></ssd:System></ssd:SystemStructureDescription>"#,
            binding("resources/system.ssv"),
            binding("resources/p.ssv"),
            binding("resources/c.ssv"),
        );
        let s = read_system_structure(&ssd).unwrap();
        let order: Vec<_> = s
            .bound
            .iter()
            .map(|b| (b.source.as_str(), b.component.as_deref()))
            .collect();
        assert_eq!(
            order,
            [
                ("resources/p.ssv", Some("p")),
                ("resources/c.ssv", Some("c")),
                ("resources/system.ssv", None)
            ]
        );
        // A binding in a component element outside Elements (which is not read as a
        // component) is not given to the component read before it.
        let stray = ssd.replace(
            "</ssd:Elements>",
            &format!(
                r#"</ssd:Elements><ssd:Connectors><ssd:Component name="x">{}</ssd:Component></ssd:Connectors>"#,
                binding("resources/x.ssv")
            ),
        );
        let e = read_system_structure(&stray).unwrap_err().to_string();
        assert!(e.contains("outside the system and its components"), "{e}");
        // A binding with a prefix is still refused (its meaning differs between readers).
        let prefixed = ssd.replace(
            r#"source="resources/p.ssv""#,
            r#"source="resources/p.ssv" prefix="p.""#,
        );
        let e = read_system_structure(&prefixed).unwrap_err().to_string();
        assert!(e.contains("prefix"), "{e}");
    }

    #[test]
    fn a_parameter_mapping_renames_and_transforms() {
        let ssd = system(
            r#"<ssd:ParameterBindings><ssd:ParameterBinding source="resources/a.ssv"><ssd:ParameterMapping source="resources/a.ssm"/></ssd:ParameterBinding></ssd:ParameterBindings>"#,
            "",
        );
        let s = read_system_structure(&ssd).unwrap();
        assert_eq!(
            s.bound,
            vec![SspBinding {
                source: "resources/a.ssv".into(),
                mapping: Some("resources/a.ssm".into()),
                component: None,
            }]
        );
        let ssm = r#"<ssm:ParameterMapping xmlns:ssm="x" xmlns:ssc="y" version="1.0"><ssm:MappingEntry source="angle" target="p.theta0"><ssc:LinearTransformation factor="0.5" offset="1"/></ssm:MappingEntry><ssm:MappingEntry source="n" target="p.n_w"/></ssm:ParameterMapping>"#;
        let entries = read_parameter_mapping(ssm).unwrap();
        let set = ParameterSet {
            name: "a".into(),
            parameters: vec![
                ("angle".into(), ParameterValue::Real(4.0, None)),
                ("n".into(), ParameterValue::Integer(2)),
                ("p.b".into(), ParameterValue::Real(0.1, None)),
            ],
            units: Vec::new(),
        };
        let mapped = apply_mapping(&set, &entries).unwrap();
        assert_eq!(
            mapped.parameters,
            vec![
                ("p.theta0".into(), ParameterValue::Real(3.0, None)),
                ("p.n_w".into(), ParameterValue::Integer(2)),
                ("p.b".into(), ParameterValue::Real(0.1, None)),
            ]
        );
        // A linear transformation of an Integer, a twice-bound target: refused.
        let bad = ssm.replace(r#"source="n" target="p.n_w"/>"#, r#"source="n" target="p.n_w"><ssc:LinearTransformation factor="2"/></ssm:MappingEntry>"#);
        let e = apply_mapping(&set, &read_parameter_mapping(&bad).unwrap()).unwrap_err();
        assert!(e.to_string().contains("Real values only"), "{e}");
        let twice = ssm.replace("p.n_w", "p.theta0");
        assert!(
            read_parameter_mapping(&twice)
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
        let boolean = ssm.replace(
            "ssc:LinearTransformation factor=\"0.5\" offset=\"1\"/",
            "ssc:BooleanMappingTransformation/",
        );
        assert!(
            read_parameter_mapping(&boolean)
                .unwrap_err()
                .to_string()
                .contains("not supported")
        );
    }

    #[test]
    fn values_are_converted_to_the_variables_unit_or_refused() {
        // A parameter theta0 in rad, whose unit has the DisplayUnit deg.
        let md = ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m"/>
  <UnitDefinitions><Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="theta0" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Real unit="rad" start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#,
        )
        .unwrap();
        let set = |units: &str| {
            read_parameter_values(&format!(
                r#"<ssv:ParameterSet xmlns:ssv="v" xmlns:ssc="c" version="1.0" name="s"><ssv:Parameters><ssv:Parameter name="plant.theta0"><ssv:Real value="10"/></ssv:Parameter></ssv:Parameters>{units}</ssv:ParameterSet>"#
            ))
            .unwrap()
        };
        let plain = set("");
        // Degrees: the FMU's DisplayUnit of rad.
        let deg = convert_unit(10.0, "deg", &plain, &md, "theta0").unwrap();
        assert!((deg - 10f64.to_radians()).abs() < 1e-15, "{deg}");
        assert_eq!(
            convert_unit(0.5, "rad", &plain, &md, "theta0").unwrap(),
            0.5
        );
        // A unit the set defines in SI base units.
        let grad = set(
            r#"<ssv:Units><ssc:Unit name="grad"><ssc:BaseUnit rad="1" factor="0.015707963267948967"/></ssc:Unit></ssv:Units>"#,
        );
        let g = convert_unit(100.0, "grad", &grad, &md, "theta0").unwrap();
        assert!((g - std::f64::consts::FRAC_PI_2).abs() < 1e-15, "{g}");
        // Unknown, or another quantity: refused, never taken as radians.
        let e = convert_unit(10.0, "furlong", &plain, &md, "theta0")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("neither the parameter set nor the FMU defines it"),
            "{e}"
        );
        let e = convert_unit(10.0, "m", &plain, &md, "theta0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a quantity of the variable's unit"), "{e}");
        // A parameter given twice, a unit defined twice, a zero factor: refused.
        let twice = r#"<ssv:ParameterSet xmlns:ssv="v" version="1.0" name="s"><ssv:Parameters><ssv:Parameter name="a"><ssv:Real value="1"/></ssv:Parameter><ssv:Parameter name="a"><ssv:Real value="2"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>"#;
        assert!(
            read_parameter_values(twice)
                .unwrap_err()
                .to_string()
                .contains("given twice")
        );
        let zero = r#"<ssv:ParameterSet xmlns:ssv="v" xmlns:ssc="c" version="1.0" name="s"><ssv:Units><ssc:Unit name="z"><ssc:BaseUnit m="1" factor="0"/></ssc:Unit></ssv:Units></ssv:ParameterSet>"#;
        assert!(read_parameter_values(zero).is_err());
    }
}
