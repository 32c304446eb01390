//! Scenario files (TOML): a titled set of runs of the plant with one controller each,
//! checked before anything is simulated. See `tools/scenarios/README.md`.
//!
//! A scenario file comes from a user, so everything in it is checked when it is read, and
//! each message names the file, the line and the valid choices: unknown keys at every
//! level, numbers that are not finite or out of range, speed-reference steps out of time
//! order, two keys for one variable (`theta0` and `theta0_deg`), `steps` with `ramp`, run
//! names that cannot be file names or repeat. What needs the FMUs (does the variable
//! exist, can it be set, is a `_deg` variable an angle) is checked by [`Run::check`] once
//! they are open.

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};
use twr_import::model_description::ModelDescription;
use twr_model::{Params, Preset, equilibrium};

use twr_common::limits::num;
use twr_cosim::signal::Signal;

/// Declares the keys a run and the file's top level share once: [`RunSpec`] (one
/// `[[run]]`) and [`FileSpec`] (the top level, whose values are every run's defaults).
/// serde's `flatten` would do this, but it silently accepts unknown keys.
macro_rules! run_keys {
    ($($(#[$doc:meta])* $key:ident: $ty:ty,)*) => {
        /// One `[[run]]` table as written.
        #[derive(Clone, Debug, Default, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct RunSpec {
            /// Run name (file names and legends).
            #[serde(default)]
            name: Option<String>,
            $($(#[$doc])* #[serde(default)] $key: $ty,)*
        }

        /// The file as written.
        #[derive(Clone, Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct FileSpec {
            /// Figure title (names the thesis chapter and figure it reproduces).
            title: String,
            /// Free text.
            #[serde(default)]
            description: String,
            /// The runs.
            #[serde(rename = "run", default)]
            runs: Vec<RunSpec>,
            $($(#[$doc])* #[serde(default)] $key: $ty,)*
        }

        impl FileSpec {
            /// The top-level values, as a run's defaults.
            fn defaults(&self) -> RunSpec {
                RunSpec { name: None, $($key: self.$key.clone(),)* }
            }
        }
    };
}

run_keys! {
    /// Robot parameter preset (plant and controller alike).
    preset: Option<String>,
    /// Controller FMU model identifier.
    controller: Option<String>,
    /// Stop time [s].
    stop_time: Option<f64>,
    /// Communication step [s].
    step: Option<f64>,
    /// Distance for the travel time [m].
    distance: Option<f64>,
    /// Pitch tolerance of the settling time [deg].
    settle_tolerance_deg: Option<f64>,
    /// Speed reference: a number [m/s], `{ steps = [[t, v], ...] }` or
    /// `{ ramp = [t0, t1, v0, v1] }` (read by [`signal`]).
    v_ref: Option<toml::Value>,
    /// Plant start values; a key ending in `_deg` is given in degrees.
    plant: BTreeMap<String, toml::Value>,
    /// Controller start values; a key ending in `_deg` is given in degrees.
    controller_parameters: BTreeMap<String, toml::Value>,
    /// Run the loop with the robot's hardware (drive, encoder, IMU); implied by a
    /// `drive`, `imu` or `encoder` table.
    hardware: Option<bool>,
    /// TwrDrive start values.
    drive: BTreeMap<String, toml::Value>,
    /// TwrImu start values.
    imu: BTreeMap<String, toml::Value>,
    /// TwrEncoder start values.
    encoder: BTreeMap<String, toml::Value>,
}

const DEFAULT_STOP_TIME: f64 = 10.0;
const DEFAULT_STEP: f64 = 1e-3;
const DEFAULT_SETTLE_TOLERANCE_DEG: f64 = 1.0;

/// The robot parameters a start value may override (the FMUs' robot group).
const ROBOT_PARAMETERS: [&str; 9] = ["M", "I_p", "l", "m", "I", "r", "n_w", "g", "b"];

/// Where a value was written: `file:line` (the file alone where the line is unknown).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Origin {
    /// The file (a path, or the name of an embedded scenario).
    pub file: String,
    /// 1-based line.
    pub line: Option<usize>,
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}", self.file),
            None => write!(f, "{}", self.file),
        }
    }
}

/// A start value as the user wrote it, converted for the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The key as written (`theta0_deg`).
    pub key: String,
    /// The FMU variable (`theta0`).
    pub name: String,
    /// The value as text for the FMU (degrees already converted to radians).
    pub text: String,
    /// Whether it was given in degrees (the variable must then be an angle).
    pub degrees: bool,
    /// Where it was written.
    pub origin: Origin,
}

/// A scenario file, checked: a title, and runs with every default applied.
#[derive(Clone, Debug)]
pub struct ScenarioFile {
    /// Figure title.
    pub title: String,
    /// Free text.
    pub description: String,
    /// The file it came from (for messages).
    pub source: String,
    runs: Vec<Run>,
}

/// A run with every default applied and values converted for the FMUs.
#[derive(Clone, Debug)]
pub struct Run {
    /// Run name (a plain file name, unique in its file).
    pub name: String,
    /// Preset name.
    pub preset: Preset,
    /// The plant's robot parameters: the preset with the run's overrides.
    pub params: Params,
    /// Controller model identifier.
    pub controller: String,
    /// Stop time \[s\].
    pub stop_time: f64,
    /// Communication step \[s\].
    pub step: f64,
    /// Travel-time distance \[m\].
    pub distance: Option<f64>,
    /// Settling tolerance \[rad\].
    pub settle_tolerance: f64,
    /// Speed reference.
    pub v_ref: Signal,
    /// Plant start values (NAME, text): the preset's, then the file's.
    pub plant: Vec<(String, String)>,
    /// Controller start values (NAME, text): the preset's, then the file's.
    pub controller_parameters: Vec<(String, String)>,
    /// The plant start values the file sets, with where.
    pub plant_settings: Vec<Setting>,
    /// The controller start values the file sets, with where.
    pub controller_settings: Vec<Setting>,
    /// Where the run was written.
    pub origin: Origin,
    /// `Some(reason)` if the run cannot succeed for this robot (decided before simulating).
    pub infeasible: Option<String>,
    /// The robot's hardware between plant and controller, if the run has it.
    pub hardware: Option<Hardware>,
}

/// The start values of the hardware of a run ([`crate::platform`]): each element's
/// settings, the FMUs' own start values for the rest.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Hardware {
    /// TwrDrive's.
    pub drive: Vec<Setting>,
    /// TwrImu's.
    pub imu: Vec<Setting>,
    /// TwrEncoder's.
    pub encoder: Vec<Setting>,
}

impl Hardware {
    /// The settings of the element `element` (`drive`, `imu`, `encoder`; none for the
    /// others).
    pub fn settings(&self, element: &str) -> &[Setting] {
        match element {
            "drive" => &self.drive,
            "imu" => &self.imu,
            "encoder" => &self.encoder,
            _ => &[],
        }
    }

    /// The start values (NAME, text) of `element`.
    pub fn start_values(&self, element: &str) -> Vec<(String, String)> {
        self.settings(element)
            .iter()
            .map(|s| (s.name.clone(), s.text.clone()))
            .collect()
    }
}

impl Run {
    /// The number a start value text of `values` gives for `name` (the last one set), if
    /// it is a number.
    pub fn real(values: &[(String, String)], name: &str) -> Option<f64> {
        values
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| v.trim().parse().ok())
    }

    /// The plant's incline \[rad\] (0 unless its terrain is an incline).
    pub fn slope(&self) -> f64 {
        let incline = self
            .plant
            .iter()
            .rev()
            .find(|(n, _)| n == "terrain")
            .is_some_and(|(_, v)| v.trim() == "incline");
        if incline {
            Self::real(&self.plant, "slope").unwrap_or(0.0)
        } else {
            0.0
        }
    }

    /// Checks the file's start values against the FMUs that will run: each names a
    /// variable that can be set (a parameter or an input), and one given in degrees an
    /// angle (unit rad or rad/s). Errors name the file, the line and the choices.
    pub fn check(&self, plant: &ModelDescription, controller: &ModelDescription) -> Result<()> {
        for (settings, md, table) in [
            (&self.plant_settings, plant, "plant"),
            (
                &self.controller_settings,
                controller,
                "controller_parameters",
            ),
        ] {
            for s in settings {
                check_setting(s, md).with_context(|| {
                    format!("{}: run {:?}, {table}.{}", s.origin, self.name, s.key)
                })?;
            }
        }
        Ok(())
    }

    /// [`Run::check`] for the hardware's settings, against each element's description
    /// (`(element, md)`).
    pub fn check_hardware(&self, elements: &[(&str, &ModelDescription)]) -> Result<()> {
        let Some(hardware) = &self.hardware else {
            return Ok(());
        };
        for (element, md) in elements {
            for s in hardware.settings(element) {
                check_setting(s, md).with_context(|| {
                    format!("{}: run {:?}, {element}.{}", s.origin, self.name, s.key)
                })?;
            }
        }
        Ok(())
    }
}

/// `s` names a settable variable of `md`, an angle if given in degrees.
fn check_setting(s: &Setting, md: &ModelDescription) -> Result<()> {
    let v = twr_cosim::simulate::settable_variable(md, &s.name)?;
    if s.degrees {
        let unit = md.unit_of(v).unwrap_or("");
        if !matches!(unit, "rad" | "rad/s") {
            let unit = if unit.is_empty() { "no unit" } else { unit };
            bail!(
                "`_deg` is for angles (unit rad or rad/s), and {} is in {unit}: write `{} = ...` in {unit}",
                s.name,
                s.name
            );
        }
    }
    Ok(())
}

/// One step of a key path in the document.
#[derive(Clone, Copy, Debug)]
enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

/// Finds the line a key path was written on, for messages about values serde accepted
/// but the scenario rules do not.
struct Lines<'a> {
    text: &'a str,
    root: Option<DeTable<'a>>,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        Lines {
            text,
            root: DeTable::parse(text).ok().map(Spanned::into_inner),
        }
    }

    fn line(&self, path: &[Seg]) -> Option<usize> {
        let mut table = self.root.as_ref()?;
        let mut current: Option<&Spanned<DeValue>> = None;
        let mut start = 0;
        for seg in path {
            if let Some(value) = current {
                match (seg, value.get_ref()) {
                    (Seg::Key(_), DeValue::Table(t)) => table = t,
                    (Seg::Index(i), DeValue::Array(items)) => {
                        let item = items.get(*i)?;
                        start = item.span().start;
                        current = Some(item);
                        continue;
                    }
                    _ => return None,
                }
            }
            let Seg::Key(key) = seg else { return None };
            let (k, v) = table.iter().find(|(k, _)| k.get_ref() == key)?;
            start = k.span().start;
            current = Some(v);
        }
        let before = self.text.get(..start)?;
        Some(before.bytes().filter(|&b| b == b'\n').count() + 1)
    }
}

/// Reads the file's values, with the lines they were written on.
struct Reader<'a> {
    source: &'a str,
    lines: Lines<'a>,
}

impl Reader<'_> {
    fn origin(&self, path: &[Seg]) -> Origin {
        Origin {
            file: self.source.to_owned(),
            line: self.lines.line(path),
        }
    }

    /// An error at `path`.
    fn error(&self, path: &[Seg], message: impl fmt::Display) -> anyhow::Error {
        anyhow!("{}: {}: {message}", self.origin(path), dotted(path))
    }
}

/// `run[2].v_ref.steps` for messages (runs counted from 1).
fn dotted(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{}]", i + 1)),
        }
    }
    s
}

impl ScenarioFile {
    /// Reads and checks a scenario file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Self::parse_named(&text, &path.display().to_string())
    }

    /// Parses and checks scenario TOML (messages name it "scenario").
    pub fn parse(text: &str) -> Result<Self> {
        Self::parse_named(text, "scenario")
    }

    /// Parses and checks scenario TOML read from `source` (named in messages).
    pub fn parse_named(text: &str, source: &str) -> Result<Self> {
        let spec: FileSpec = toml::from_str(text).map_err(|e| anyhow!("{source}: {e}"))?;
        let reader = Reader {
            source,
            lines: Lines::new(text),
        };
        if spec.runs.is_empty() {
            bail!("{source}: no [[run]] table: a scenario needs at least one run");
        }
        let defaults = spec.defaults();
        let mut runs = Vec::with_capacity(spec.runs.len());
        let mut names: HashMap<String, Origin> = HashMap::new();
        for (i, r) in spec.runs.iter().enumerate() {
            let run = resolve(&reader, &defaults, r, i)?;
            if let Some(first) = names.get(&run.name) {
                bail!(
                    "{}: two runs are named {:?} (the first at {first}): their files would overwrite each other",
                    run.origin,
                    run.name
                );
            }
            names.insert(run.name.clone(), run.origin.clone());
            runs.push(run);
        }
        Ok(ScenarioFile {
            title: spec.title,
            description: spec.description,
            source: source.to_owned(),
            runs,
        })
    }

    /// The runs with defaults applied and feasibility decided.
    pub fn runs(&self) -> Result<Vec<Run>> {
        Ok(self.runs.clone())
    }
}

/// A run's value, or the file's default: with the path it was written at.
fn pick<'v, T>(
    run: &'v Option<T>,
    default: &'v Option<T>,
    i: usize,
    key: &'static str,
) -> Option<(&'v T, Vec<Seg<'static>>)> {
    match (run, default) {
        (Some(v), _) => Some((v, vec![Seg::Key("run"), Seg::Index(i), Seg::Key(key)])),
        (None, Some(v)) => Some((v, vec![Seg::Key(key)])),
        (None, None) => None,
    }
}

/// A positive finite number at `path`, or an error naming it.
fn positive(reader: &Reader, value: f64, path: &[Seg], unit: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(reader.error(
            path,
            format!("{} {unit} is not a positive number", num(value)),
        ))
    }
}

fn resolve(reader: &Reader, d: &RunSpec, r: &RunSpec, i: usize) -> Result<Run> {
    let at = |key: &'static str| vec![Seg::Key("run"), Seg::Index(i), Seg::Key(key)];
    let run_path = [Seg::Key("run"), Seg::Index(i)];
    let origin = reader.origin(&run_path);
    let name = match &r.name {
        Some(name) => {
            twr_common::output::plain_name(name).map_err(|e| reader.error(&at("name"), e))?;
            name.clone()
        }
        None => format!("run-{}", i + 1),
    };

    let preset = match pick(&r.preset, &d.preset, i, "preset") {
        Some((text, path)) => text.parse::<Preset>().map_err(|_| {
            let choices: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            reader.error(
                &path,
                format!(
                    "unknown preset {text:?}: choose one of {}",
                    choices.join(", ")
                ),
            )
        })?,
        None => Preset::Table2_1,
    };
    let controller = match pick(&r.controller, &d.controller, i, "controller") {
        Some((c, path)) if c.trim().is_empty() => {
            return Err(reader.error(&path, "an empty controller name"));
        }
        Some((c, _)) => c.clone(),
        None => {
            return Err(anyhow!(
                "{origin}: run {name:?} has no controller: set `controller` in the run or at the top (e.g. \"TwrBaseline\")"
            ));
        }
    };
    let stop_time = match pick(&r.stop_time, &d.stop_time, i, "stop_time") {
        Some((v, path)) => positive(reader, *v, &path, "s")?,
        None => DEFAULT_STOP_TIME,
    };
    let step = match pick(&r.step, &d.step, i, "step") {
        Some((v, path)) => {
            let step = positive(reader, *v, &path, "s")?;
            twr_common::limits::steps(0.0, stop_time, step, "stop_time/step")
                .map_err(|e| reader.error(&path, format!("{e:#}")))?;
            step
        }
        None => DEFAULT_STEP,
    };
    let distance = match pick(&r.distance, &d.distance, i, "distance") {
        Some((v, path)) => Some(positive(reader, *v, &path, "m")?),
        None => None,
    };
    let settle_tolerance_deg = match pick(
        &r.settle_tolerance_deg,
        &d.settle_tolerance_deg,
        i,
        "settle_tolerance_deg",
    ) {
        Some((v, path)) => positive(reader, *v, &path, "deg")?,
        None => DEFAULT_SETTLE_TOLERANCE_DEG,
    };
    let v_ref = match pick(&r.v_ref, &d.v_ref, i, "v_ref") {
        Some((value, path)) => signal(reader, value, &path)?,
        None => Signal::Constant(0.0),
    };

    let plant_settings = settings(reader, "plant", &d.plant, &r.plant, i)?;
    let controller_settings = settings(
        reader,
        "controller_parameters",
        &d.controller_parameters,
        &r.controller_parameters,
        i,
    )?;

    // The preset sets the plant's body (its `preset` stays custom) and the controller's
    // `preset`; a controller whose robot parameters the file overrides gets the preset's
    // body as custom values instead, so the overrides take effect there too.
    let base = preset.params();
    let body = [
        ("M", format!("{:?}", base.M)),
        ("I_p", format!("{:?}", base.I_p)),
        ("l", format!("{:?}", base.l)),
    ];
    let mut plant: Vec<(String, String)> = body
        .iter()
        .map(|(n, v)| ((*n).to_owned(), v.clone()))
        .collect();
    plant.extend(
        plant_settings
            .iter()
            .map(|s| (s.name.clone(), s.text.clone())),
    );
    let overrides_robot = controller_settings
        .iter()
        .any(|s| ROBOT_PARAMETERS.contains(&s.name.as_str()));
    let mut controller_parameters = if overrides_robot {
        let mut v = vec![("preset".to_owned(), "custom".to_owned())];
        v.extend(body.iter().map(|(n, x)| ((*n).to_owned(), x.clone())));
        v
    } else {
        vec![("preset".to_owned(), preset.name().to_owned())]
    };
    controller_parameters.extend(
        controller_settings
            .iter()
            .map(|s| (s.name.clone(), s.text.clone())),
    );

    let hardware_tables = [
        ("drive", &d.drive, &r.drive),
        ("imu", &d.imu, &r.imu),
        ("encoder", &d.encoder, &r.encoder),
    ];
    let mut parts: Vec<Vec<Setting>> = Vec::new();
    for (table, defaults, own) in hardware_tables {
        parts.push(settings(reader, table, defaults, own, i)?);
    }
    let tables = parts.iter().any(|p| !p.is_empty());
    let own_tables = [&r.drive, &r.imu, &r.encoder].iter().any(|t| !t.is_empty());
    // A run's `hardware` wins; the file's `hardware = false` yields to a run's own
    // tables; without either, any table (the file's or the run's) brings the hardware.
    let hardware = match (r.hardware, d.hardware) {
        (Some(false), _) if own_tables => {
            return Err(reader.error(
                &[Seg::Key("run"), Seg::Index(i), Seg::Key("hardware")],
                "hardware = false with a drive, imu or encoder table of the run: remove one of the two",
            ));
        }
        (Some(on), _) => on,
        (None, Some(false)) => own_tables,
        (None, Some(true)) => true,
        (None, None) => tables,
    };
    let hardware = hardware.then(|| {
        let mut parts = parts.into_iter();
        let mut next = |element: &str| {
            // The preset's own hardware first (segway-p133's fitted values); the tables
            // replace any of them.
            let own = parts.next().unwrap_or_default();
            let mut merged: Vec<Setting> = crate::platform::preset_hardware(preset)
                .iter()
                .filter_map(|(target, value)| {
                    let (e, name) = target.split_once('.')?;
                    (e == element && own.iter().all(|s| s.name != name)).then(|| Setting {
                        key: name.to_owned(),
                        name: name.to_owned(),
                        text: (*value).to_owned(),
                        degrees: false,
                        origin: Origin {
                            file: format!("preset {}", preset.name()),
                            line: None,
                        },
                    })
                })
                .collect();
            merged.extend(own);
            merged
        };
        Hardware {
            drive: next("drive"),
            imu: next("imu"),
            encoder: next("encoder"),
        }
    });

    let params = robot_params(&plant);
    let infeasible = feasibility(&params, &plant, &controller_parameters);
    Ok(Run {
        name,
        preset,
        params,
        controller,
        stop_time,
        step,
        distance,
        settle_tolerance: settle_tolerance_deg.to_radians(),
        v_ref,
        plant,
        controller_parameters,
        plant_settings,
        controller_settings,
        origin,
        infeasible,
        hardware,
    })
}

/// Reads `v_ref` at `path`: a number, `{ steps = [[t, v], ...] }` (times increasing) or
/// `{ ramp = [t0, t1, v0, v1] }` (t0 ≤ t1).
fn signal(reader: &Reader, value: &toml::Value, path: &[Seg]) -> Result<Signal> {
    const FORMS: &str =
        "write a number [m/s], { steps = [[t, v], ...] } or { ramp = [t0, t1, v0, v1] }";
    let finite = |v: &toml::Value| -> Option<f64> {
        match v {
            toml::Value::Float(x) if x.is_finite() => Some(*x),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    };
    let table = match value {
        toml::Value::Table(t) => t,
        other => {
            let v = finite(other)
                .ok_or_else(|| reader.error(path, format!("{other} is not a speed: {FORMS}")))?;
            return Ok(Signal::Constant(v));
        }
    };
    let mut sub = path.to_vec();
    if let Some(unknown) = table
        .keys()
        .find(|k| !matches!(k.as_str(), "steps" | "ramp"))
    {
        sub.push(Seg::Key(unknown));
        return Err(reader.error(&sub, format!("unknown key: {FORMS}")));
    }
    match (table.get("steps"), table.get("ramp")) {
        (Some(_), Some(_)) => Err(reader.error(
            path,
            "both `steps` and `ramp`: give one of them (a ramp between steps is steps close together)",
        )),
        (None, None) => Err(reader.error(path, format!("an empty table: {FORMS}"))),
        (Some(steps), None) => {
            sub.push(Seg::Key("steps"));
            let rows = steps
                .as_array()
                .filter(|a| !a.is_empty())
                .ok_or_else(|| reader.error(&sub, "needs at least one [t, v] pair"))?;
            let mut out: Vec<(f64, f64)> = Vec::with_capacity(rows.len());
            for (k, row) in rows.iter().enumerate() {
                let pair = row
                    .as_array()
                    .filter(|p| p.len() == 2)
                    .and_then(|p| finite(&p[0]).zip(finite(&p[1])));
                let Some((t, v)) = pair else {
                    return Err(reader.error(
                        &sub,
                        format!("entry {} is {row}, not [t, v] with finite numbers", k + 1),
                    ));
                };
                if let Some(&(before, _)) = out.last()
                    && t <= before
                {
                    return Err(reader.error(
                        &sub,
                        format!(
                            "entry {} at t = {} s does not come after t = {} s: list the steps in increasing time",
                            k + 1,
                            num(t),
                            num(before)
                        ),
                    ));
                }
                out.push((t, v));
            }
            Ok(Signal::Steps(out))
        }
        (None, Some(ramp)) => {
            sub.push(Seg::Key("ramp"));
            let values: Option<Vec<f64>> = ramp
                .as_array()
                .filter(|a| a.len() == 4)
                .and_then(|a| a.iter().map(finite).collect());
            let Some(&[t0, t1, v0, v1]) = values.as_deref() else {
                return Err(reader.error(&sub, "needs [t0, t1, v0, v1]: four finite numbers"));
            };
            if t1 < t0 {
                return Err(reader.error(
                    &sub,
                    format!("ends at t1 = {} s before it starts at t0 = {} s", num(t1), num(t0)),
                ));
            }
            Ok(Signal::Ramp { t0, t1, v0, v1 })
        }
    }
}

/// The start values of one table: the file's defaults, then the run's (a run's value
/// replaces the default for the same variable, however spelled). Within one table, two
/// keys for one variable (`theta0` and `theta0_deg`) are an error.
fn settings(
    reader: &Reader,
    table: &'static str,
    defaults: &BTreeMap<String, toml::Value>,
    run: &BTreeMap<String, toml::Value>,
    i: usize,
) -> Result<Vec<Setting>> {
    let top = [Seg::Key(table)];
    let own = [Seg::Key("run"), Seg::Index(i), Seg::Key(table)];
    let mut merged: Vec<Setting> = Vec::new();
    for (map, prefix) in [(defaults, &top[..]), (run, &own[..])] {
        let mut here: Vec<Setting> = Vec::new();
        for (key, value) in map {
            let mut path = prefix.to_vec();
            path.push(Seg::Key(key));
            let setting = setting(reader, key, value, &path)?;
            if let Some(other) = here.iter().find(|s| s.name == setting.name) {
                return Err(reader.error(
                    &path,
                    format!(
                        "sets {} again (also as `{}`): keep one of the two",
                        setting.name, other.key
                    ),
                ));
            }
            here.push(setting);
        }
        merged.retain(|s| here.iter().all(|h| h.name != s.name));
        merged.extend(here);
    }
    Ok(merged)
}

fn setting(reader: &Reader, key: &str, value: &toml::Value, path: &[Seg]) -> Result<Setting> {
    let (name, degrees) = match key.strip_suffix("_deg") {
        Some(base) if !base.is_empty() => (base, true),
        _ => (key, false),
    };
    let number = |x: f64| -> Result<String> {
        let x = if degrees { x.to_radians() } else { x };
        if x.is_finite() {
            Ok(format!("{x:?}"))
        } else {
            Err(reader.error(path, format!("{} is not a finite number", num(x))))
        }
    };
    let text = match value {
        toml::Value::Float(x) => number(*x)?,
        toml::Value::Integer(i) if degrees => number(*i as f64)?,
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(_) | toml::Value::String(_) if degrees => {
            return Err(reader.error(path, "a value in degrees must be a number"));
        }
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::String(s) => s.clone(),
        other => {
            return Err(reader.error(path, format!("{other} is not a number, boolean or string")));
        }
    };
    Ok(Setting {
        key: key.to_owned(),
        name: name.to_owned(),
        text,
        degrees,
        origin: reader.origin(path),
    })
}

/// The robot parameters start values give an FMU, as its `preset` rule does: a named
/// preset replaces them; `custom` (or none) takes Table 2-1 with the values set.
pub(crate) fn robot_params(values: &[(String, String)]) -> Params {
    let preset = values
        .iter()
        .rev()
        .find(|(n, _)| n == "preset")
        .map(|(_, v)| v.trim());
    if let Some(p) = preset.and_then(|p| p.parse::<Preset>().ok()) {
        return p.params();
    }
    let mut p = Params::TABLE_2_1;
    let real = |name: &str| Run::real(values, name);
    p.M = real("M").unwrap_or(p.M);
    p.I_p = real("I_p").unwrap_or(p.I_p);
    p.l = real("l").unwrap_or(p.l);
    p.m = real("m").unwrap_or(p.m);
    p.I = real("I").unwrap_or(p.I);
    p.r = real("r").unwrap_or(p.r);
    p.g = real("g").unwrap_or(p.g);
    p.b = real("b").unwrap_or(p.b);
    if let Some(n) = real("n_w").filter(|n| *n >= 1.0 && n.fract() == 0.0) {
        p.n_w = n as u32;
    }
    p
}

/// A run on a slope (the plant's incline, or a controller's design slope) that its robot
/// has no equilibrium on cannot succeed: say so, with the limit, before simulating. Each
/// side is judged with its own robot parameters.
fn feasibility(
    plant_params: &Params,
    plant: &[(String, String)],
    controller: &[(String, String)],
) -> Option<String> {
    let incline = plant
        .iter()
        .rev()
        .find(|(n, _)| n == "terrain")
        .is_some_and(|(_, v)| v.trim() == "incline");
    let plant_slope = incline.then(|| Run::real(plant, "slope").unwrap_or(0.0));
    let controller_params = robot_params(controller);
    let checks = [
        (plant_slope, plant_params),
        (Run::real(controller, "design_slope"), &controller_params),
    ];
    checks
        .into_iter()
        .filter_map(|(slope, params)| Some((slope?, params)))
        // Parameters the FMU will refuse are its to report, with its rule.
        .filter(|(_, params)| params.validate().is_ok())
        .find_map(|(slope, params)| equilibrium(params, slope).err())
        .map(|e| format!("infeasible: {e}"))
}
