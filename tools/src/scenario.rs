//! Scenario files (TOML): a titled set of runs of the plant with one controller each,
//! checked for feasibility before anything is simulated. See `tools/scenarios/README.md`.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use serde::Deserialize;
use twr_model::{Params, Preset, equilibrium};

use crate::signal::Signal;

/// A scenario file: a title and its runs; top-level keys are defaults for every run.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Figure title (names the thesis chapter and figure it reproduces).
    pub title: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Defaults for every run.
    #[serde(flatten)]
    pub defaults: RunSpec,
    /// The runs.
    #[serde(rename = "run")]
    pub runs: Vec<RunSpec>,
}

/// One run; every field falls back to the file's top-level value.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Run name (file names and legends).
    pub name: Option<String>,
    /// Robot parameter preset: `table-2-1` or `chapter-4` (plant and controller alike).
    pub preset: Option<String>,
    /// Controller FMU model identifier: TwrBaseline, TwrGainScheduled, TwrLfbc, TwrPd.
    pub controller: Option<String>,
    /// Stop time [s].
    pub stop_time: Option<f64>,
    /// Communication step [s] (default 0.001).
    pub step: Option<f64>,
    /// Distance for the travel time [m].
    pub distance: Option<f64>,
    /// Pitch tolerance of the settling time [deg] (default 1).
    pub settle_tolerance_deg: Option<f64>,
    /// Speed reference: a number [m/s], `{ steps = [[t, v], ...] }` or
    /// `{ ramp = [t0, t1, v0, v1] }`.
    pub v_ref: Option<SignalSpec>,
    /// Plant start values; a key ending in `_deg` is given in degrees.
    #[serde(default)]
    pub plant: BTreeMap<String, toml::Value>,
    /// Controller start values; a key ending in `_deg` is given in degrees.
    #[serde(default)]
    pub controller_parameters: BTreeMap<String, toml::Value>,
}

/// A speed-reference signal as written in TOML.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum SignalSpec {
    /// A constant [m/s].
    Constant(f64),
    /// Held steps `[[t, v], ...]`.
    Steps {
        /// `[t, v]` pairs.
        steps: Vec<[f64; 2]>,
    },
    /// `[t0, t1, v0, v1]`.
    Ramp {
        /// `[t0, t1, v0, v1]`.
        ramp: [f64; 4],
    },
}

impl SignalSpec {
    /// The signal.
    pub fn signal(&self) -> Signal {
        match self {
            SignalSpec::Constant(v) => Signal::Constant(*v),
            SignalSpec::Steps { steps } => {
                Signal::Steps(steps.iter().map(|[t, v]| (*t, *v)).collect())
            }
            SignalSpec::Ramp {
                ramp: [t0, t1, v0, v1],
            } => Signal::Ramp {
                t0: *t0,
                t1: *t1,
                v0: *v0,
                v1: *v1,
            },
        }
    }
}

/// A run with every default applied and values converted for the FMUs.
#[derive(Clone, Debug)]
pub struct Run {
    /// Run name.
    pub name: String,
    /// Preset name.
    pub preset: Preset,
    /// Controller model identifier.
    pub controller: String,
    /// Stop time [s].
    pub stop_time: f64,
    /// Communication step [s].
    pub step: f64,
    /// Travel-time distance [m].
    pub distance: Option<f64>,
    /// Settling tolerance [rad].
    pub settle_tolerance: f64,
    /// Speed reference.
    pub v_ref: Signal,
    /// Plant start values (NAME, text).
    pub plant: Vec<(String, String)>,
    /// Controller start values (NAME, text).
    pub controller_parameters: Vec<(String, String)>,
    /// `Some(reason)` if the run cannot succeed for this robot (decided before simulating).
    pub infeasible: Option<String>,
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

    /// The plant's incline [rad] (0 unless its terrain is an incline).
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
}

fn values(map: &BTreeMap<String, toml::Value>) -> Result<Vec<(String, String)>> {
    map.iter()
        .map(|(k, v)| {
            let (name, scale) = match k.strip_suffix("_deg") {
                Some(base) => (base.to_owned(), std::f64::consts::PI / 180.0),
                None => (k.clone(), 1.0),
            };
            let text = match v {
                toml::Value::Float(x) => format!("{:?}", x * scale),
                toml::Value::Integer(i) if scale != 1.0 => format!("{:?}", *i as f64 * scale),
                toml::Value::Integer(i) => i.to_string(),
                toml::Value::Boolean(b) => b.to_string(),
                toml::Value::String(s) => s.clone(),
                other => bail!("value of `{k}` must be a number, boolean or string, not {other}"),
            };
            Ok((name, text))
        })
        .collect()
}

fn real(values: &[(String, String)], name: &str) -> Option<f64> {
    values
        .iter()
        .find(|(n, _)| n == name)
        .and_then(|(_, v)| v.parse().ok())
}

impl ScenarioFile {
    /// Reads a scenario file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("in {}", path.display()))
    }

    /// Parses scenario TOML.
    pub fn parse(text: &str) -> Result<Self> {
        Ok(toml::from_str(text)?)
    }

    /// The runs with defaults applied and feasibility decided.
    pub fn runs(&self) -> Result<Vec<Run>> {
        let d = &self.defaults;
        self.runs
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let preset_name = r
                    .preset
                    .as_ref()
                    .or(d.preset.as_ref())
                    .map_or("table-2-1", |s| s.as_str());
                let preset: Preset = preset_name.parse().map_err(|e| anyhow!("{e}"))?;
                let mut plant_map = d.plant.clone();
                plant_map.extend(r.plant.clone());
                let mut ctrl_map = d.controller_parameters.clone();
                ctrl_map.extend(r.controller_parameters.clone());
                let params = preset.params();
                let mut plant = vec![
                    ("M".to_owned(), format!("{:?}", params.M)),
                    ("I_p".to_owned(), format!("{:?}", params.I_p)),
                    ("l".to_owned(), format!("{:?}", params.l)),
                ];
                plant.extend(values(&plant_map)?);
                let mut controller_parameters =
                    vec![("preset".to_owned(), preset.name().to_owned())];
                controller_parameters.extend(values(&ctrl_map)?);
                let controller = r
                    .controller
                    .clone()
                    .or(d.controller.clone())
                    .ok_or_else(|| anyhow!("run {}: no controller", i + 1))?;
                let name = r.name.clone().unwrap_or_else(|| format!("run-{}", i + 1));
                let infeasible = feasibility(&params, &plant, &controller_parameters);
                Ok(Run {
                    name,
                    preset,
                    controller,
                    stop_time: r.stop_time.or(d.stop_time).unwrap_or(10.0),
                    step: r.step.or(d.step).unwrap_or(1e-3),
                    distance: r.distance.or(d.distance),
                    settle_tolerance: r
                        .settle_tolerance_deg
                        .or(d.settle_tolerance_deg)
                        .unwrap_or(1.0)
                        .to_radians(),
                    v_ref: r
                        .v_ref
                        .as_ref()
                        .or(d.v_ref.as_ref())
                        .map_or(Signal::Constant(0.0), SignalSpec::signal),
                    plant,
                    controller_parameters,
                    infeasible,
                })
            })
            .collect()
    }
}

/// A run on a slope (the plant's incline, or a controller's design slope) that the robot
/// has no equilibrium on cannot succeed: say so, with the limit, before simulating.
fn feasibility(
    params: &Params,
    plant: &[(String, String)],
    controller: &[(String, String)],
) -> Option<String> {
    let incline = plant.iter().any(|(n, v)| n == "terrain" && v == "incline");
    let slopes = [
        incline.then(|| real(plant, "slope").unwrap_or(0.0)),
        real(controller, "design_slope"),
    ];
    slopes
        .into_iter()
        .flatten()
        .find_map(|slope| equilibrium(params, slope).err())
        .map(|e| format!("infeasible: {e}"))
}
