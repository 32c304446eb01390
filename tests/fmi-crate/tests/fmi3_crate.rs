//! The FMI 3.0 archives (`<out>/fmi3/<id>.fmu`) through the `fmi` crate's FMI 3.0 importer
//! (a model-description parser and a binding we did not write), against the same
//! crate's FMI 2.0 importer on the 2.0 archives of the same libraries:
//!
//! * every registered FMU: the crate parses the 3.0 model description (see below), every 2.0
//!   variable is there with the same value reference and type (`time` is the next one),
//!   and a Co-Simulation run at the default step size (Real inputs set to constants)
//!   gives every variable (but Strings) bit for bit what the 2.0 run gives;
//! * the plant's bump run of `fmi_crate.rs` (2 s at h = 0.01 s, T = 0, no stop at a fall)
//!   bit for bit the same through both standards; with `stop_on_fall` the 2.0 step that
//!   returns fmi2Discard is the 3.0 step that returns fmi3OK with terminateSimulation;
//! * the plant under Model Exchange: states, derivatives, nominals, event indicators and
//!   every variable in Initialization Mode (derivatives from Event Mode on: both layers
//!   refuse them before) and along an explicit Euler run and at states set by the
//!   importer, bit for bit the same through both standards.
//!
//! The crate's 3.0 schema (fmi-schema 0.8) parses `<Float64>` strictly but without the
//! standard's `quantity`, `unit` and `displayUnit` (fmi3RealVariableAttributes), and
//! `<BaseUnit>` with `a` for the standard's `A` (the ampere): it rejects our descriptions. [`Import3`] removes them for it (only attributes of the standard it
//! lacks: [`ATTRIBUTES_THE_CRATE_LACKS`]); the first test prints the crate's error.
//!
//! The crate's 3.0 model-description schema (fmi-schema 0.8) has no `<Enumeration>`
//! variable: it skips them without an error. Their value references are taken from the
//! 2.0 description (they are the same), and they are accessed through Int64, as the
//! standard says.
//!
//! Packs the built libraries itself into a temporary directory (as `twr pack` does:
//! `<dir>/<id>.fmu` and `<dir>/fmi3/<id>.fmu`; see [`archives`]), or takes them from
//! `$TWR_FMU_DIR`.
//! The FMUs log through the crate's callback into `log`; the messages are printed (with
//! the test's output) at level info and above, or as `RUST_LOG` says.
#![cfg(feature = "fmi")]

use std::path::{Path, PathBuf};

use fmi::EventFlags;
use fmi::fmi2::Fmi2Error;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{
    CoSimulation as _, Common as _, InstanceCS as InstanceCS2, InstanceME as InstanceME2,
    ModelExchange as _,
};
use fmi::fmi2::schema::{Causality as Causality2, Fmi2ModelDescription, ScalarVariableElement};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::{InstanceCS as InstanceCS3, InstanceME as InstanceME3};
use fmi::fmi3::schema::{Causality as Causality3, Fmi3ModelDescription, VariableType};
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet, ModelExchange as _};
use fmi::schema::MajorVersion;
use fmi::schema::traits::{FmiInterfaceType, FmiModelDescription};
use fmi::traits::FmiImport;
use twr_import::{Fmi2Library, built_library};
use twr_pack::fmu_archive::{self, FmiVersion};
use twr_pack::fmu_docs::Documentation;
use twr_pack::registry::{REGISTRY, RegistryEntry};

/// `TerrainKind.bump` in the model description.
const BUMP: i64 = 3;
/// The bump run of `fmi_crate.rs`.
const BUMP_H: f64 = 0.01;
const BUMP_STEPS: usize = 200;
/// Steps of every FMU's run at its default step size.
const DEFAULT_STEPS: usize = 50;

fn init_logger() {
    let _ = env_logger::builder()
        .is_test(true)
        .parse_filters("info")
        .parse_default_env()
        .try_init();
}

/// A directory packed here, removed when dropped.
struct Packed(Option<PathBuf>);

impl Drop for Packed {
    fn drop(&mut self) {
        if let Some(dir) = &self.0 {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

/// `(2.0 archive, 3.0 archive)` of every entry: `$TWR_FMU_DIR/<id>.fmu` and
/// `$TWR_FMU_DIR/fmi3/<id>.fmu` if set, else the built libraries packed into a fresh
/// directory named after `test` with `fmu_archive::pack_as`, as `twr pack` writes them
/// (`<dir>/<id>.fmu`, `<dir>/fmi3/<id>.fmu`) but for two things the fmi crate does not
/// read and that would take seconds: the library is stripped of its debug information as
/// for a release build (`portable::strip`; a debug library is ~20 MB, deflating it takes
/// a second, stripped it is ~2 MB), and `documentation/` is a placeholder page (the
/// FMU's own page, `twrDocumentation`, takes 7 s to render in a debug TwrGainScheduled).
fn archives(entries: &[&RegistryEntry], test: &str) -> (Vec<(PathBuf, PathBuf)>, Packed) {
    if let Some(dir) = std::env::var_os("TWR_FMU_DIR") {
        let dir = PathBuf::from(dir);
        let paths = entries
            .iter()
            .map(|e| {
                let id = e.model_identifier;
                let paths = (
                    dir.join(format!("{id}.fmu")),
                    dir.join("fmi3").join(format!("{id}.fmu")),
                );
                for p in [&paths.0, &paths.1] {
                    assert!(p.is_file(), "{} not found", p.display());
                }
                paths
            })
            .collect();
        return (paths, Packed(None));
    }
    let dir = std::env::temp_dir().join(format!("twr-fmi3-crate-{test}-{}", std::process::id()));
    let packed = Packed(Some(dir.clone()));
    let work = dir.join("work");
    std::fs::create_dir_all(&work).unwrap();
    let paths = entries
        .iter()
        .map(|e| {
            let id = e.model_identifier;
            let library = built_library(e.lib_name).unwrap_or_else(|| {
                panic!(
                    "build the FMUs first: cargo build -p {} (no lib{}.so)",
                    e.package(),
                    e.lib_name
                )
            });
            let md2 = model_description_2(&library);
            let md3 = Fmi2Library::load(&library)
                .unwrap()
                .model_description_3()
                .expect("built with twr-fmi3 (exports twrModelDescription3)");
            let docs = Documentation {
                index: format!(
                    "<!DOCTYPE html>\n<title>{id}</title>\n<p>{id}, packed by tests/fmi-crate \
                     (the documentation of <code>twr pack</code> left out)</p>\n"
                ),
                files: Vec::new(),
            };
            let debug = work.join(format!("{id}.so.debug"));
            let stripped = twr_pack::portable::strip(&library, &work, &debug).unwrap();
            let binary = stripped.as_deref().unwrap_or(&library);
            let fmi2 = fmu_archive::pack_as(FmiVersion::V2, id, &md2, binary, &docs, &dir).unwrap();
            let fmi3 =
                fmu_archive::pack_as(FmiVersion::V3, id, &md3, binary, &docs, &dir.join("fmi3"))
                    .unwrap();
            (fmi2, fmi3)
        })
        .collect();
    (paths, packed)
}

/// The FMI 2.0 `modelDescription.xml` a library built with twr-fmi2 exports
/// (`twrModelDescription`), read alone (`Fmi2Library::artifacts` also renders the
/// documentation page).
fn model_description_2(library: &Path) -> String {
    type Text = unsafe extern "C" fn() -> *const std::ffi::c_char;
    // SAFETY: the library is an FMU built by this workspace (loading it runs its
    // initialisers, as `Fmi2Library::load` does); `twrModelDescription` has the signature
    // `Text` and returns a static NUL-terminated string or NULL (checked); the string is
    // copied before the library is released.
    unsafe {
        let lib = libloading::Library::new(library).unwrap();
        let text: libloading::Symbol<Text> = lib
            .get(b"twrModelDescription")
            .expect("built with twr-fmi2 (exports twrModelDescription)");
        let xml = text();
        assert!(!xml.is_null(), "twrModelDescription returned NULL");
        std::ffi::CStr::from_ptr(xml).to_str().unwrap().to_owned()
    }
}

fn entry(id: &str) -> &'static RegistryEntry {
    RegistryEntry::find(id).unwrap_or_else(|| panic!("{id} is not registered"))
}

/// Attributes of the FMI 3.0 schema (fmi3ModelDescription.xsd) that fmi-schema 0.8 does
/// not know, though it parses those elements strictly (an unknown attribute is an error):
/// `(the crate's element, the XML element, the attribute)`.
const ATTRIBUTES_THE_CRATE_LACKS: &[(&str, &str, &str)] = &[
    // fmi3RealVariableAttributes of <Float64>
    ("FmiFloat64", "Float64", "quantity"),
    ("FmiFloat64", "Float64", "unit"),
    ("FmiFloat64", "Float64", "displayUnit"),
    ("FmiFloat64", "Float64", "relativeQuantity"),
    ("FmiFloat64", "Float64", "unbounded"),
    ("FmiFloat64", "Float64", "nominal"),
    // The ampere exponent of <BaseUnit> (fmi3Unit.xsd: `A`; the crate spells it `a`):
    // the drive's units.
    ("BaseUnit", "BaseUnit", "A"),
];

/// The fmi crate's FMI 3.0 import, extracted by the crate (`fmi::import::from_path`), with
/// the model description parsed by the crate: if the crate rejects it for an attribute
/// of [`ATTRIBUTES_THE_CRATE_LACKS`], that attribute is removed and the crate parses it
/// again (any other parse error fails). Everything after the parse is the crate's.
struct Import3 {
    import: Fmi3Import,
    /// The crate's error on the archive's own description, if it rejected it.
    first_error: Option<String>,
    /// `(element, attribute)` removed for the crate.
    removed: Vec<(String, String)>,
}

impl FmiImport for Import3 {
    const MAJOR_VERSION: MajorVersion = MajorVersion::FMI3;
    type ModelDescription = Fmi3ModelDescription;
    type Binding = <Fmi3Import as FmiImport>::Binding;
    type ValueRef = <Fmi3Import as FmiImport>::ValueRef;

    fn new(dir: tempfile::TempDir, schema_xml: &str) -> Result<Self, fmi::Error> {
        let mut xml = schema_xml.to_owned();
        let mut first_error = None;
        let mut removed = Vec::new();
        loop {
            let error = match Fmi3ModelDescription::deserialize(&xml) {
                Ok(_) => break,
                Err(e) => e.to_string(),
            };
            // `unknown field "quantity" in element "FmiFloat64"`
            let quoted: Vec<&str> = error.split('"').collect();
            let gap = match quoted.as_slice() {
                [before, field, between, element, ..]
                    if before.starts_with("unknown field") && between.trim() == "in element" =>
                {
                    ATTRIBUTES_THE_CRATE_LACKS
                        .iter()
                        .find(|(e, _, a)| e == element && a == field)
                }
                _ => None,
            };
            let Some(&(_, tag, attribute)) = gap else {
                panic!("the fmi crate cannot parse the FMI 3.0 model description: {error}");
            };
            first_error.get_or_insert(error);
            assert!(!removed.contains(&(tag.to_owned(), attribute.to_owned())));
            xml = without_attribute(&xml, tag, attribute);
            removed.push((tag.to_owned(), attribute.to_owned()));
        }
        Ok(Import3 {
            import: Fmi3Import::new(dir, &xml)?,
            first_error,
            removed,
        })
    }

    fn archive_path(&self) -> &Path {
        self.import.archive_path()
    }

    fn shared_lib_path(&self, model_identifier: &str) -> Result<PathBuf, fmi::Error> {
        self.import.shared_lib_path(model_identifier)
    }

    fn canonical_resource_path_string(&self) -> String {
        self.import.canonical_resource_path_string()
    }

    fn model_description(&self) -> &Fmi3ModelDescription {
        self.import.model_description()
    }

    fn binding(&self, model_identifier: &str) -> Result<Self::Binding, fmi::Error> {
        self.import.binding(model_identifier)
    }
}

/// `xml` without the attribute `attribute` on any `<tag ...>` (attribute values hold no
/// `>` or `"`: they are escaped).
fn without_attribute(xml: &str, tag: &str, attribute: &str) -> String {
    let open = format!("<{tag} ");
    let key = format!(" {attribute}=\"");
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(at) = rest.find(&open) {
        out.push_str(&rest[..at]);
        let end = at + rest[at..].find('>').expect("a closed start tag");
        let element = &rest[at..end];
        match element.find(&key) {
            Some(i) => {
                let value = i + key.len();
                let close = value + element[value..].find('"').expect("a closed value");
                out.push_str(&element[..i]);
                out.push_str(&element[close + 1..]);
            }
            None => out.push_str(element),
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// Both imports of one FMU by the fmi crate.
fn open(fmi2: &Path, fmi3: &Path) -> (Fmi2Import, Import3) {
    let import2: Fmi2Import = fmi::import::from_path(fmi2)
        .unwrap_or_else(|e| panic!("fmi crate cannot open {}: {e}", fmi2.display()));
    let import3: Import3 = fmi::import::from_path(fmi3)
        .unwrap_or_else(|e| panic!("fmi crate cannot open {}: {e} ({e:?})", fmi3.display()));
    (import2, import3)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    Real,
    Integer,
    Enumeration,
    Boolean,
}

/// A 2.0 variable that both standards can read (Strings left out).
#[derive(Clone, Debug)]
struct Var {
    name: String,
    vr: u32,
    ty: Ty,
    causality: Causality2,
}

/// Every non-String 2.0 variable, checked against the crate's 3.0 description: same name,
/// value reference and type (Real = Float64, Integer = Int32); `time` is the 3.0 variable
/// after the 2.0 ones. Returns the variables and the names the crate's 3.0 description
/// lacks (Enumerations only: fmi-schema 0.8 skips `<Enumeration>`).
fn variables(md2: &Fmi2ModelDescription, md3: &Fmi3ModelDescription) -> (Vec<Var>, Vec<String>) {
    let id = &md2.model_name;
    let mut vars = Vec::new();
    let mut missing = Vec::new();
    for v in &md2.model_variables.variables {
        let ty = match v.elem {
            ScalarVariableElement::Real(_) => Some(Ty::Real),
            ScalarVariableElement::Integer(_) => Some(Ty::Integer),
            ScalarVariableElement::Enumeration => Some(Ty::Enumeration),
            ScalarVariableElement::Boolean(_) => Some(Ty::Boolean),
            ScalarVariableElement::String => None,
        };
        match md3.model_variables.find_by_name(&v.name) {
            Some(v3) => {
                assert_eq!(v3.value_reference(), v.value_reference, "{id}.{}", v.name);
                let expected = match ty {
                    Some(Ty::Real) => VariableType::FmiFloat64,
                    Some(Ty::Integer) => VariableType::FmiInt32,
                    Some(Ty::Boolean) => VariableType::FmiBoolean,
                    Some(Ty::Enumeration) => VariableType::FmiInt64,
                    None => VariableType::FmiString,
                };
                assert_eq!(v3.data_type(), expected, "{id}.{}", v.name);
            }
            None => {
                assert_eq!(
                    ty,
                    Some(Ty::Enumeration),
                    "{id}: the fmi crate's 3.0 description has no {} (vr {})",
                    v.name,
                    v.value_reference
                );
                missing.push(v.name.clone());
            }
        }
        if let Some(ty) = ty {
            vars.push(Var {
                name: v.name.clone(),
                vr: v.value_reference,
                ty,
                causality: v.causality.clone(),
            });
        }
    }
    let n2 = md2.model_variables.variables.len() as u32;
    let time = md3
        .model_variables
        .find_by_name("time")
        .unwrap_or_else(|| panic!("{id}: no 3.0 variable time"));
    assert_eq!(time.causality(), Causality3::Independent, "{id}.time");
    assert_eq!(time.data_type(), VariableType::FmiFloat64, "{id}.time");
    assert_eq!(
        time.value_reference(),
        n2,
        "{id}.time: vr = number of 2.0 variables"
    );
    // Nothing else of the 3.0 description is unknown to 2.0 but `time` and the
    // event indicators (locals after it).
    for v3 in md3.model_variables.iter_abstract() {
        if md2
            .model_variables
            .variables
            .iter()
            .all(|v| v.name != v3.name())
        {
            assert!(
                v3.value_reference() >= n2,
                "{id}: 3.0-only variable {} has a 2.0 value reference",
                v3.name()
            );
        }
    }
    (vars, missing)
}

/// The value references of `vars`, by type, with their positions in `vars`.
struct Layout {
    groups: Vec<(Ty, Vec<usize>, Vec<u32>)>,
    len: usize,
}

impl Layout {
    fn new(vars: &[Var]) -> Layout {
        let groups = [Ty::Real, Ty::Integer, Ty::Enumeration, Ty::Boolean]
            .into_iter()
            .map(|ty| {
                let (at, vrs) = vars
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.ty == ty)
                    .map(|(i, v)| (i, v.vr))
                    .unzip();
                (ty, at, vrs)
            })
            .collect();
        Layout {
            groups,
            len: vars.len(),
        }
    }

    /// Every variable through FMI 2.0 (Integer and Enumeration through fmi2GetInteger).
    fn read2(&self, inst: &mut impl fmi::fmi2::instance::Common) -> Vec<f64> {
        let mut out = vec![0.0; self.len];
        for (ty, at, vrs) in &self.groups {
            if vrs.is_empty() {
                continue;
            }
            let values: Vec<f64> = match ty {
                Ty::Real => {
                    let mut v = vec![0.0; vrs.len()];
                    inst.get_real(vrs, &mut v).unwrap();
                    v
                }
                Ty::Integer | Ty::Enumeration => {
                    let mut v = vec![0; vrs.len()];
                    inst.get_integer(vrs, &mut v).unwrap();
                    v.into_iter().map(f64::from).collect()
                }
                Ty::Boolean => {
                    let mut v = vec![0; vrs.len()];
                    inst.get_boolean(vrs, &mut v).unwrap();
                    v.into_iter().map(|b| f64::from(u8::from(b != 0))).collect()
                }
            };
            for (&i, x) in at.iter().zip(values) {
                out[i] = x;
            }
        }
        out
    }

    /// Every variable through FMI 3.0 (Real: Float64, Integer: Int32, Enumeration: Int64).
    fn read3(&self, inst: &mut impl GetSet) -> Vec<f64> {
        let mut out = vec![0.0; self.len];
        for (ty, at, vrs) in &self.groups {
            if vrs.is_empty() {
                continue;
            }
            let values: Vec<f64> = match ty {
                Ty::Real => {
                    let mut v = vec![0.0; vrs.len()];
                    inst.get_float64(vrs, &mut v).unwrap();
                    v
                }
                Ty::Integer => {
                    let mut v = vec![0; vrs.len()];
                    inst.get_int32(vrs, &mut v).unwrap();
                    v.into_iter().map(f64::from).collect()
                }
                Ty::Enumeration => {
                    let mut v = vec![0; vrs.len()];
                    inst.get_int64(vrs, &mut v).unwrap();
                    v.into_iter().map(|x| x as f64).collect()
                }
                Ty::Boolean => {
                    let mut v = vec![false; vrs.len()];
                    inst.get_boolean(vrs, &mut v).unwrap();
                    v.into_iter().map(|b| f64::from(u8::from(b))).collect()
                }
            };
            for (&i, x) in at.iter().zip(values) {
                out[i] = x;
            }
        }
        out
    }
}

/// Asserts `a` (2.0) and `b` (3.0) equal bit for bit; returns the largest |a − b|.
fn assert_same(what: &str, names: &[&str], a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}");
    let mut worst = 0.0f64;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        worst = worst.max((x - y).abs());
        assert!(
            x.to_bits() == y.to_bits(),
            "{what}, {}: FMI 2.0 {x:e} vs FMI 3.0 {y:e}",
            names.get(i).copied().unwrap_or("?")
        );
    }
    worst
}

/// `time` of the 3.0 instance.
fn time3(inst: &mut impl GetSet, vr_time: u32) -> f64 {
    let mut t = [f64::NAN];
    inst.get_float64(&[vr_time], &mut t).unwrap();
    t[0]
}

/// The flags a 3.0 doStep returned.
#[derive(Debug, Default)]
struct StepFlags {
    event_handling_needed: bool,
    terminate_simulation: bool,
    early_return: bool,
    last_successful_time: f64,
}

fn do_step3(
    inst: &mut InstanceCS3,
    t: f64,
    h: f64,
) -> (Result<fmi::fmi3::Fmi3Res, fmi::fmi3::Fmi3Error>, StepFlags) {
    let mut f = StepFlags {
        last_successful_time: f64::NAN,
        ..StepFlags::default()
    };
    let status = inst.do_step(
        t,
        h,
        true,
        &mut f.event_handling_needed,
        &mut f.terminate_simulation,
        &mut f.early_return,
        &mut f.last_successful_time,
    );
    (status, f)
}

#[test]
fn every_fmi3_archive_opens_and_runs_like_its_fmi2_twin() {
    init_logger();
    let entries: Vec<&RegistryEntry> = REGISTRY.iter().collect();
    // The robot, its four controllers and the three parts of its hardware.
    assert_eq!(entries.len(), 8);
    let (paths, _packed) = archives(&entries, "all");
    for (e, (fmi2, fmi3)) in entries.iter().zip(&paths) {
        let id = e.model_identifier;
        let (import2, import3) = open(fmi2, fmi3);
        let (md2, md3) = (import2.model_description(), import3.model_description());
        assert_eq!(md3.fmi_version, "3.0", "{id}");
        assert_eq!(md3.model_name, id);
        // Both `{8-4-4-4-12}` (one hash of each description, `twr_fmi_core::uuid_of`).
        for token in [&md3.instantiation_token, &md2.guid] {
            let groups: Vec<usize> = token
                .trim_start_matches('{')
                .trim_end_matches('}')
                .split('-')
                .map(str::len)
                .collect();
            assert_eq!(groups, [8, 4, 4, 4, 12], "{id}: {token}");
        }
        let cs = md3.co_simulation.as_ref().expect("Co-Simulation");
        assert_eq!(cs.model_identifier(), id);
        assert_eq!(
            md3.model_exchange.is_some(),
            md2.model_exchange.is_some(),
            "{id}: Model Exchange in one standard only"
        );
        assert!(md3.scheduled_execution.is_none(), "{id}");
        let (vars, missing) = variables(md2, md3);
        let names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
        let vr_time = md2.model_variables.variables.len() as u32;

        let de = md3
            .default_experiment
            .as_ref()
            .expect("a default experiment");
        let de2 = md2
            .default_experiment
            .as_ref()
            .expect("a default experiment");
        assert_eq!(
            (de.start_time, de.stop_time, de.tolerance, de.step_size),
            (de2.start_time, de2.stop_time, de2.tolerance, de2.step_size),
            "{id}: default experiment"
        );
        let h = de.step_size.expect("a default step size");
        let (tolerance, stop) = (de.tolerance, de.stop_time);
        // Every Real input gets a constant, distinct value (the controllers' outputs are
        // then not all zero).
        let (input_vrs, input_values): (Vec<u32>, Vec<f64>) = vars
            .iter()
            .filter(|v| v.causality == Causality2::Input && v.ty == Ty::Real)
            .enumerate()
            .map(|(k, v)| (v.vr, 0.01 * (k + 1) as f64))
            .unzip();
        let layout = Layout::new(&vars);

        let mut i2: InstanceCS2 = import2
            .instantiate_cs(&format!("{id}-2"), false, true)
            .unwrap();
        i2.setup_experiment(tolerance, 0.0, stop).unwrap();
        i2.enter_initialization_mode().unwrap();
        i2.set_real(&input_vrs, &input_values).unwrap();
        i2.exit_initialization_mode().unwrap();

        let mut i3: InstanceCS3 = import3
            .import
            .instantiate_cs(&format!("{id}-3"), false, true, false, false, &[])
            .unwrap_or_else(|e| panic!("{id}: fmi3InstantiateCoSimulation: {e}"));
        assert_eq!(fmi::fmi3::Common::get_version(&i3), "3.0");
        i3.enter_initialization_mode(tolerance, 0.0, stop)
            .unwrap_or_else(|e| panic!("{id}: fmi3EnterInitializationMode: {e}"));
        i3.set_float64(&input_vrs, &input_values).unwrap();
        i3.exit_initialization_mode()
            .unwrap_or_else(|e| panic!("{id}: fmi3ExitInitializationMode: {e}"));

        assert_same(
            &format!("{id} after initialization"),
            &names,
            &layout.read2(&mut i2),
            &layout.read3(&mut i3),
        );
        assert_eq!(time3(&mut i3, vr_time), 0.0, "{id}: time");
        for n in 0..DEFAULT_STEPS {
            let t = n as f64 * h;
            i2.set_real(&input_vrs, &input_values).unwrap();
            i3.set_float64(&input_vrs, &input_values).unwrap();
            i2.do_step(t, h, true)
                .unwrap_or_else(|e| panic!("{id}: fmi2DoStep({t}, {h}): {e}"));
            let (status, flags) = do_step3(&mut i3, t, h);
            status.unwrap_or_else(|e| panic!("{id}: fmi3DoStep({t}, {h}): {e} ({flags:?})"));
            assert!(
                !flags.event_handling_needed && !flags.terminate_simulation && !flags.early_return,
                "{id}: fmi3DoStep({t}, {h}): {flags:?}"
            );
            assert_eq!(
                flags.last_successful_time,
                t + h,
                "{id}: lastSuccessfulTime"
            );
            assert_eq!(time3(&mut i3, vr_time), t + h, "{id}: time after the step");
            assert_same(
                &format!("{id} after step {n} (t = {} s)", t + h),
                &names,
                &layout.read2(&mut i2),
                &layout.read3(&mut i3),
            );
        }
        i2.terminate().unwrap();
        i3.terminate()
            .unwrap_or_else(|e| panic!("{id}: fmi3Terminate: {e}"));
        eprintln!(
            "{id}: {} variables bit for bit over {DEFAULT_STEPS} steps of {h} s; \
             the crate's parse of the archive's description: {}; removed for it: {:?}; \
             skipped by it: {missing:?}",
            vars.len(),
            import3.first_error.as_deref().unwrap_or("ok"),
            import3.removed,
        );
    }
}

/// The bump run's start values, in 3.0 (before fmi3EnterInitializationMode) or 2.0 (after
/// fmi2SetupExperiment) terms, looked up in the 2.0 description.
struct BumpStart {
    terrain: u32,
    reals: [u32; 3],
    stop_on_fall: u32,
    torque: u32,
}

const BUMP_REALS: [f64; 3] = [0.5, 1.0, 0.05];

impl BumpStart {
    fn new(md2: &Fmi2ModelDescription) -> BumpStart {
        let vr = |name: &str| md2.model_variable_by_name(name).unwrap().value_reference;
        BumpStart {
            terrain: vr("terrain"),
            reals: [vr("x0"), vr("x_dot0"), vr("theta0")],
            stop_on_fall: vr("stop_on_fall"),
            torque: vr("T"),
        }
    }

    fn set2(&self, inst: &mut impl fmi::fmi2::instance::Common, stop_on_fall: bool) {
        inst.set_integer(&[self.terrain], &[BUMP as i32]).unwrap();
        inst.set_real(&self.reals, &BUMP_REALS).unwrap();
        inst.set_boolean(&[self.stop_on_fall], &[i32::from(stop_on_fall)])
            .unwrap();
    }

    fn set3(&self, inst: &mut impl GetSet, stop_on_fall: bool) {
        inst.set_int64(&[self.terrain], &[BUMP])
            .unwrap_or_else(|e| panic!("fmi3SetInt64(terrain = vr {}, {BUMP}): {e}", self.terrain));
        inst.set_float64(&self.reals, &BUMP_REALS).unwrap();
        inst.set_boolean(&[self.stop_on_fall], &[stop_on_fall])
            .unwrap();
    }
}

/// How a bump run ended.
#[derive(Debug, PartialEq)]
enum End {
    StopTime,
    /// The step from this communication point ended the run at this time.
    Fall {
        step: usize,
        at: f64,
    },
}

/// The bump run of `fmi_crate.rs` through both standards, compared at every step.
/// Returns how it ended and the largest difference.
fn bump_run(stop_on_fall: bool) -> (End, f64, usize) {
    let plant = entry("TwrPlant");
    let (paths, _packed) = archives(&[plant], if stop_on_fall { "bump-fall" } else { "bump" });
    let (import2, import3) = open(&paths[0].0, &paths[0].1);
    let (md2, md3) = (import2.model_description(), import3.model_description());
    let (vars, _) = variables(md2, md3);
    let names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    let layout = Layout::new(&vars);
    let start = BumpStart::new(md2);
    let vr_time = md2.model_variables.variables.len() as u32;
    let tolerance = md2.default_experiment.as_ref().and_then(|de| de.tolerance);
    let stop = BUMP_STEPS as f64 * BUMP_H;

    // 2.0: the order of fmi_crate.rs (setup, start values, initialization).
    let mut i2 = import2.instantiate_cs("bump-2", false, true).unwrap();
    i2.setup_experiment(tolerance, 0.0, Some(stop)).unwrap();
    start.set2(&mut i2, stop_on_fall);
    i2.enter_initialization_mode().unwrap();
    i2.set_real(&[start.torque], &[0.0]).unwrap();
    i2.exit_initialization_mode().unwrap();
    // 3.0: start values in Instantiated, then initialization with the same experiment.
    let mut i3 = import3
        .import
        .instantiate_cs("bump-3", false, true, false, false, &[])
        .unwrap();
    start.set3(&mut i3, stop_on_fall);
    i3.enter_initialization_mode(tolerance, 0.0, Some(stop))
        .unwrap();
    i3.set_float64(&[start.torque], &[0.0]).unwrap();
    i3.exit_initialization_mode().unwrap();

    let mut worst = assert_same(
        "bump run after initialization",
        &names,
        &layout.read2(&mut i2),
        &layout.read3(&mut i3),
    );
    let theta = names.iter().position(|&n| n == "theta").unwrap();
    let mut max_theta = 0.0f64;
    let mut end = End::StopTime;
    for n in 0..BUMP_STEPS {
        let t = n as f64 * BUMP_H;
        i2.set_real(&[start.torque], &[0.0]).unwrap();
        i3.set_float64(&[start.torque], &[0.0]).unwrap();
        let status2 = i2.do_step(t, BUMP_H, true);
        let (status3, flags) = do_step3(&mut i3, t, BUMP_H);
        let status3 =
            status3.unwrap_or_else(|e| panic!("fmi3DoStep({t}, {BUMP_H}): {e} ({flags:?})"));
        assert_eq!(status3, fmi::fmi3::Fmi3Res::OK, "t = {t} s");
        assert!(
            !flags.event_handling_needed && !flags.early_return,
            "{flags:?}"
        );
        match status2 {
            Ok(_) => {
                assert!(
                    !flags.terminate_simulation,
                    "t = {t} s: 3.0 ends, 2.0 goes on"
                );
                assert_eq!(flags.last_successful_time, t + BUMP_H);
            }
            Err(Fmi2Error::Discard) => {
                assert!(
                    i2.terminated().unwrap(),
                    "2.0 discarded at t = {t} s without fmi2Terminated"
                );
                let at2 = i2.last_successful_time().unwrap();
                assert!(
                    flags.terminate_simulation,
                    "t = {t} s: 2.0 ends (fmi2Discard), 3.0 goes on ({flags:?})"
                );
                assert_eq!(
                    flags.last_successful_time.to_bits(),
                    at2.to_bits(),
                    "lastSuccessfulTime: 2.0 {at2} vs 3.0 {}",
                    flags.last_successful_time
                );
                assert!(
                    t < at2 && at2 < t + BUMP_H,
                    "the fall at {at2} s is in the step"
                );
                assert_eq!(time3(&mut i3, vr_time), at2, "3.0 time at the end");
                end = End::Fall { step: n, at: at2 };
            }
            Err(e) => panic!("fmi2DoStep({t}, {BUMP_H}): {e}"),
        }
        let (a, b) = (layout.read2(&mut i2), layout.read3(&mut i3));
        worst = worst.max(assert_same(
            &format!("bump run after step {n} (t = {} s)", t + BUMP_H),
            &names,
            &a,
            &b,
        ));
        max_theta = max_theta.max(a[theta].abs());
        if matches!(end, End::Fall { .. }) {
            break;
        }
        assert_eq!(time3(&mut i3, vr_time), t + BUMP_H);
    }
    // The run is not trivial: the body falls through a quarter turn.
    assert!(max_theta > 1.0, "theta stays small: {max_theta}");
    i2.terminate().unwrap();
    i3.terminate().unwrap();
    (end, worst, vars.len())
}

#[test]
fn the_bump_run_is_the_same_through_fmi3_and_fmi2() {
    init_logger();
    let (end, worst, n) = bump_run(false);
    assert_eq!(end, End::StopTime);
    eprintln!(
        "bump run: {n} variables x {} rows bit for bit (max |2.0 - 3.0| = {worst:e})",
        BUMP_STEPS + 1
    );
}

#[test]
fn a_fall_ends_the_fmi3_step_with_terminate_simulation_where_fmi2_discards() {
    init_logger();
    let (end, worst, _) = bump_run(true);
    let End::Fall { step, at } = end else {
        panic!(
            "the body does not fall within {} s",
            BUMP_STEPS as f64 * BUMP_H
        )
    };
    eprintln!(
        "bump run with stop_on_fall: both end in step {step} at t = {at} s \
         (max |2.0 - 3.0| = {worst:e})"
    );
}

/// The 2.0 event iteration after initialization or an event; returns the flags.
fn event_iteration2(inst: &mut InstanceME2) -> EventFlags {
    let mut flags = EventFlags::default();
    loop {
        flags.reset();
        inst.new_discrete_states(&mut flags).unwrap();
        if !flags.discrete_states_need_update || flags.terminate_simulation {
            return flags;
        }
    }
}

fn event_iteration3(inst: &mut InstanceME3) -> EventFlags {
    let mut flags = EventFlags::default();
    loop {
        flags.reset();
        inst.update_discrete_states(&mut flags)
            .unwrap_or_else(|e| panic!("fmi3UpdateDiscreteStates: {e}"));
        if !flags.discrete_states_need_update || flags.terminate_simulation {
            return flags;
        }
    }
}

/// States, derivatives, nominals, event indicators and every variable of both.
fn me_snapshot(
    layout: &Layout,
    i2: &mut InstanceME2,
    i3: &mut InstanceME3,
    nx: usize,
    nz: usize,
) -> [(Vec<f64>, Vec<f64>); 5] {
    let mut x = (vec![0.0; nx], vec![0.0; nx]);
    i2.get_continuous_states(&mut x.0).unwrap();
    i3.get_continuous_states(&mut x.1)
        .unwrap_or_else(|e| panic!("fmi3GetContinuousStates(nx = {nx}): {e}"));
    let dx = derivatives(i2, i3, nx);
    let dx = (dx.0.unwrap(), dx.1.unwrap());
    let mut nominal = (vec![0.0; nx], vec![0.0; nx]);
    i2.get_nominals_of_continuous_states(&mut nominal.0)
        .unwrap();
    i3.get_nominals_of_continuous_states(&mut nominal.1)
        .unwrap_or_else(|e| panic!("fmi3GetNominalsOfContinuousStates(nx = {nx}): {e}"));
    let mut z = (vec![0.0; nz], vec![0.0; nz]);
    assert!(i2.get_event_indicators(&mut z.0).unwrap());
    assert!(
        i3.get_event_indicators(&mut z.1)
            .unwrap_or_else(|e| panic!("fmi3GetEventIndicators(nz = {nz}): {e}"))
    );
    let all = (layout.read2(i2), layout.read3(i3));
    [x, dx, nominal, z, all]
}

type Derivatives<E> = Result<Vec<f64>, E>;

/// fmi2GetDerivatives and fmi3GetContinuousStateDerivatives.
fn derivatives(
    i2: &mut InstanceME2,
    i3: &mut InstanceME3,
    nx: usize,
) -> (Derivatives<Fmi2Error>, Derivatives<fmi::fmi3::Fmi3Error>) {
    let (mut d2, mut d3) = (vec![0.0; nx], vec![0.0; nx]);
    (
        i2.get_derivatives(&mut d2).map(|_| d2),
        i3.get_continuous_state_derivatives(&mut d3).map(|_| d3),
    )
}

#[test]
fn the_plant_under_model_exchange_is_the_same_through_fmi3_and_fmi2() {
    init_logger();
    let plant = entry("TwrPlant");
    let (paths, _packed) = archives(&[plant], "me");
    let (import2, import3) = open(&paths[0].0, &paths[0].1);
    let (md2, md3) = (import2.model_description(), import3.model_description());
    let me3 = md3.model_exchange.as_ref().expect("3.0 Model Exchange");
    assert_eq!(me3.model_identifier(), "TwrPlant");
    let (vars, _) = variables(md2, md3);
    let names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    let layout = Layout::new(&vars);
    let start = BumpStart::new(md2);
    let tolerance = md2.default_experiment.as_ref().and_then(|de| de.tolerance);

    // The states in the order of the 2.0 <Derivatives> and the 3.0
    // <ContinuousStateDerivative>: the same derivative variables.
    let nx = md2.num_states();
    let nz = md2.num_event_indicators();
    let der2: Vec<u32> = md2
        .model_structure
        .derivatives
        .unknowns
        .iter()
        .map(|u| md2.model_variables.variables[u.index as usize - 1].value_reference)
        .collect();
    let der3: Vec<u32> = md3
        .model_structure
        .continuous_state_derivatives()
        .map(|u| u.value_reference)
        .collect();
    assert_eq!(der2, der3, "derivatives in the same order");
    assert_eq!(md3.model_structure.event_indicators().count(), nz);
    assert_eq!((nx, nz), (5, 3));

    let mut i2 = import2.instantiate_me("me-2", false, true).unwrap();
    let mut i3 = import3
        .import
        .instantiate_me("me-3", false, true)
        .unwrap_or_else(|e| panic!("fmi3InstantiateModelExchange: {e}"));
    assert_eq!(i3.get_number_of_continuous_states().unwrap(), nx);
    assert_eq!(i3.get_number_of_event_indicators().unwrap(), nz);

    i2.setup_experiment(tolerance, 0.0, None).unwrap();
    start.set2(&mut i2, true);
    i2.enter_initialization_mode().unwrap();
    i2.set_real(&[start.torque], &[0.0]).unwrap();
    start.set3(&mut i3, true);
    i3.enter_initialization_mode(tolerance, 0.0, None)
        .unwrap_or_else(|e| panic!("fmi3EnterInitializationMode (ME): {e}"));
    i3.set_float64(&[start.torque], &[0.0]).unwrap();

    let parts = [
        "states",
        "derivatives",
        "nominals",
        "event indicators",
        "variables",
    ];
    let mut worst = [0.0f64; 5];
    // In Initialization Mode FMI 3.0 gives the derivatives (checked below against those
    // at the same state after initialization); our FMI 2.0 table refuses
    // fmi2GetDerivatives there. The der_* variables are readable through both.
    let (d2, d3) = derivatives(&mut i2, &mut i3, nx);
    assert!(
        d2.is_err(),
        "fmi2GetDerivatives in Initialization Mode: {d2:?}"
    );
    let initial_derivatives = d3.unwrap_or_else(|e| {
        panic!("fmi3GetContinuousStateDerivatives in Initialization Mode: {e}")
    });
    let mut x = (vec![0.0; nx], vec![0.0; nx]);
    i2.get_continuous_states(&mut x.0).unwrap();
    i3.get_continuous_states(&mut x.1)
        .unwrap_or_else(|e| panic!("fmi3GetContinuousStates in Initialization Mode: {e}"));
    worst[0] = assert_same("Initialization Mode: states", &[], &x.0, &x.1);
    assert_eq!(x.0[0], BUMP_REALS[0], "x = x0");
    let mut z = (vec![0.0; nz], vec![0.0; nz]);
    assert!(i2.get_event_indicators(&mut z.0).unwrap());
    assert!(i3.get_event_indicators(&mut z.1).unwrap());
    worst[3] = assert_same("Initialization Mode: event indicators", &[], &z.0, &z.1);
    worst[4] = assert_same(
        "Initialization Mode: variables",
        &names,
        &layout.read2(&mut i2),
        &layout.read3(&mut i3),
    );

    let mut compare = |when: &str, i2: &mut InstanceME2, i3: &mut InstanceME3| {
        let snapshot = me_snapshot(&layout, i2, i3, nx, nz);
        for (k, (a, b)) in snapshot.iter().enumerate() {
            let labels: Vec<&str> = if k == 4 { names.clone() } else { Vec::new() };
            worst[k] = worst[k].max(assert_same(&format!("{when}: {}", parts[k]), &labels, a, b));
        }
        snapshot
    };
    i2.exit_initialization_mode().unwrap();
    i3.exit_initialization_mode().unwrap();
    let (f2, f3) = (event_iteration2(&mut i2), event_iteration3(&mut i3));
    assert_eq!(f2, f3, "event flags after initialization");
    i2.enter_continuous_time_mode().unwrap();
    i3.enter_continuous_time_mode().unwrap();
    let start_state = compare("Continuous-Time Mode at t = 0", &mut i2, &mut i3);
    assert_same(
        "3.0 derivatives in Initialization Mode vs at t = 0",
        &[],
        &initial_derivatives,
        &start_state[1].1,
    );

    // Explicit Euler from the initial state, 0.2 s, with a varying input: the derivatives
    // of the 2.0 instance advance both (the same doubles in, the same out).
    let h = 1e-3;
    let mut x = start_state[0].0.clone();
    let mut events = 0;
    let mut t = 0.0;
    for n in 0..200 {
        let torque = 2.0 * (n as f64 * h).sin();
        i2.set_time(t).unwrap();
        i3.set_time(t).unwrap();
        i2.set_continuous_states(&x).unwrap();
        i3.set_continuous_states(&x).unwrap();
        i2.set_real(&[start.torque], &[torque]).unwrap();
        i3.set_float64(&[start.torque], &[torque]).unwrap();
        let s = compare(&format!("Euler step {n}, t = {t}"), &mut i2, &mut i3);
        let (mut enter2, mut stop2, mut enter3, mut stop3) = (false, false, false, false);
        i2.completed_integrator_step(true, &mut enter2, &mut stop2)
            .unwrap();
        i3.completed_integrator_step(true, &mut enter3, &mut stop3)
            .unwrap();
        assert_eq!(
            (enter2, stop2),
            (enter3, stop3),
            "completedIntegratorStep at t = {t}"
        );
        if enter2 {
            events += 1;
            i2.enter_event_mode().unwrap();
            fmi::fmi3::Common::enter_event_mode(&mut i3).unwrap();
            let (f2, f3) = (event_iteration2(&mut i2), event_iteration3(&mut i3));
            assert_eq!(f2, f3, "event flags at t = {t}");
            i2.enter_continuous_time_mode().unwrap();
            i3.enter_continuous_time_mode().unwrap();
        }
        for (xi, dxi) in x.iter_mut().zip(&s[1].0) {
            *xi += h * dxi;
        }
        t = (n + 1) as f64 * h;
    }
    // A state set by the importer, after the run, far from its states: time, states and the input.
    let x_set = [1.75, -0.4, 0.3, 2.0, 7.5];
    for (t, torque) in [(0.37, 1.5), (0.5, -3.25)] {
        i2.set_time(t).unwrap();
        i3.set_time(t).unwrap();
        i2.set_continuous_states(&x_set).unwrap();
        i3.set_continuous_states(&x_set).unwrap();
        i2.set_real(&[start.torque], &[torque]).unwrap();
        i3.set_float64(&[start.torque], &[torque]).unwrap();
        let s = compare(
            &format!("set state, t = {t}, T = {torque}"),
            &mut i2,
            &mut i3,
        );
        assert_eq!(s[0].1, x_set);
    }

    i2.terminate().unwrap();
    i3.terminate().unwrap();
    eprintln!(
        "Model Exchange: {nx} states, {nz} event indicators, {} variables bit for bit \
         (Initialization Mode, 2 set states, 200 Euler points, {events} events); \
         max |2.0 - 3.0| per part: {}",
        vars.len(),
        parts
            .iter()
            .zip(worst)
            .map(|(p, w)| format!("{p} {w:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
