//! What a verification shares between its cases: the FMU and its loaded library, the
//! variables recorded at each communication point, the inputs and the parameters that
//! vary with their ranges, the base step and horizon.

use std::collections::HashMap;
use std::sync::Mutex;

use anyhow::{Result, bail, ensure};
use twr_import::model_description::{
    BaseType, Causality, ModelDescription, SimpleTypeKind, Variability, VariableKind,
};
use twr_import::{OpenedFmu, SlaveLibrary};

use crate::case::{Case, Signal};
use crate::law_file::LawFile;
use crate::random::{Range, Rng, Setting};

/// A parameter that varies from case to case.
#[derive(Clone, Debug)]
pub struct Varied {
    /// Index in the model description's variables.
    pub variable: usize,
    /// Its random values.
    pub range: Range,
}

/// An input the cases drive.
#[derive(Clone, Debug)]
pub struct Input {
    /// Index in the model description's variables.
    pub variable: usize,
    /// Its start value (the value when a case leaves it alone).
    pub start: Setting,
    /// Its random values.
    pub range: Range,
}

/// The variables read at a communication point, grouped by the type they cross as.
#[derive(Clone, Debug, Default)]
pub struct Recorded {
    /// Variable indices, in record order.
    pub variables: Vec<usize>,
    /// Real value references and their record positions.
    pub reals: (Vec<u32>, Vec<usize>),
    /// Integer/enumeration value references and positions.
    pub integers: (Vec<u32>, Vec<usize>),
    /// Boolean value references and positions.
    pub booleans: (Vec<u32>, Vec<usize>),
}

impl Recorded {
    /// What a verification records of `md`: every Real, Integer, enumeration and Boolean
    /// output, local, input and (calculated) parameter, in document order; and the record
    /// positions of the outputs.
    pub fn of(md: &ModelDescription) -> (Recorded, Vec<usize>) {
        let mut recorded = Recorded::default();
        let mut outputs = Vec::new();
        for (i, v) in md.variables.iter().enumerate() {
            let kept = matches!(
                v.causality,
                Causality::Output
                    | Causality::Local
                    | Causality::Input
                    | Causality::Parameter
                    | Causality::CalculatedParameter
            );
            let group = match v.kind.base_type() {
                BaseType::Real => &mut recorded.reals,
                BaseType::Integer => &mut recorded.integers,
                BaseType::Boolean => &mut recorded.booleans,
                BaseType::String => continue,
            };
            if !kept {
                continue;
            }
            let pos = recorded.variables.len();
            group.0.push(v.value_reference);
            group.1.push(pos);
            recorded.variables.push(i);
            if v.causality == Causality::Output {
                outputs.push(pos);
            }
        }
        (recorded, outputs)
    }
}

/// The names a law file may use: the FMU's variables and where each recorded one sits in
/// a row. A [`Setup`] has one ([`Setup::scope`]); a law file can also be compiled against
/// a model description alone (its [`Recorded::of`] and [`positions`]), without loading
/// the FMU, as the fuzz target of the law-file reader does.
#[derive(Clone, Copy)]
pub struct Scope<'a> {
    /// The model description.
    pub md: &'a ModelDescription,
    /// Record position of each recorded variable index.
    pub position: &'a HashMap<usize, usize>,
}

impl Scope<'_> {
    /// The start value of variable `i` as a setting (0 / false where none is declared).
    pub fn default_of(&self, i: usize) -> Setting {
        match &self.md.variables[i].kind {
            VariableKind::Real { start, .. } => Setting::Real(start.unwrap_or(0.0)),
            VariableKind::Integer { start, .. } | VariableKind::Enumeration { start, .. } => {
                Setting::Integer(start.unwrap_or(0))
            }
            VariableKind::Boolean { start, .. } => Setting::Boolean(start.unwrap_or(false)),
            VariableKind::String { .. } => Setting::Real(0.0),
        }
    }
}

/// The record positions of [`Recorded::of`], by variable index.
pub fn positions(recorded: &Recorded) -> HashMap<usize, usize> {
    recorded
        .variables
        .iter()
        .enumerate()
        .map(|(pos, &v)| (v, pos))
        .collect()
}

/// Everything the laws of one verification share.
pub struct Setup {
    /// The FMU (unpacked for as long as the setup lives).
    pub fmu: OpenedFmu,
    /// Its model description.
    pub md: ModelDescription,
    /// Its Co-Simulation library, loaded once.
    pub library: SlaveLibrary,
    /// Its Model Exchange library (the same one when both interfaces name one
    /// modelIdentifier), if it has that interface.
    pub model_exchange_library: Option<SlaveLibrary>,
    /// The variables recorded.
    pub recorded: Recorded,
    /// Record position of each recorded variable index.
    pub position: HashMap<usize, usize>,
    /// Record positions of the outputs (the values the generic laws compare).
    pub outputs: Vec<usize>,
    /// The inputs driven.
    pub inputs: Vec<Input>,
    /// The parameters varied.
    pub varied: Vec<Varied>,
    /// Base communication step (s).
    pub h: f64,
    /// Steps of a case.
    pub steps: usize,
    /// Pieces of a random input, at most.
    pub segments: usize,
    /// Start time (s).
    pub start_time: f64,
    /// The tolerance passed to the experiment, if the FMU declares one.
    pub tolerance: Option<f64>,
    /// Differences below this (relative to the output's scale, at least 1) count as
    /// converged in the step-size laws.
    pub floor: f64,
    /// The seed (variable step plans and Model Exchange points derive from it).
    pub seed: u64,
    /// Step-convergence results by case ((h vs h/2 difference, order)), kept for the
    /// variable-steps law and the report.
    pub convergence: Mutex<Vec<(Case, f64, Option<f64>)>>,
}

/// How many communication steps a case has when nothing says.
pub const DEFAULT_STEPS: usize = 50;

impl Setup {
    /// Case `index` of `seed`: case 0 is the FMU's defaults; the others change each
    /// varied parameter with probability 1/2 and draw each input's pieces.
    pub fn case(&self, seed: u64, index: usize) -> Case {
        let setup = self;
        let mut case = Case {
            index,
            params: Vec::new(),
            inputs: setup
                .inputs
                .iter()
                .map(|i| Signal::constant(i.start))
                .collect(),
            steps: setup.steps,
        };
        if index == 0 {
            return case;
        }
        let mut rng = Rng::for_case(seed, index);
        for p in &setup.varied {
            if rng.chance(0.5) {
                case.params.push((p.variable, p.range.draw(&mut rng)));
            }
        }
        let steps = setup.steps;
        for (signal, input) in case.inputs.iter_mut().zip(&setup.inputs) {
            if rng.chance(0.25) {
                continue; // held at its start value
            }
            let pieces = 1 + rng.below(setup.segments.min(steps).max(1));
            let mut starts: Vec<usize> = (1..pieces)
                .map(|_| 1 + rng.below(steps.max(2) - 1))
                .collect();
            starts.sort_unstable();
            starts.dedup();
            signal.pieces = std::iter::once(0)
                .chain(starts)
                .map(|start| (start, input.range.draw(&mut rng)))
                .collect();
        }
        case
    }

    /// The setup of an opened FMU under a law file's `[experiment]`, `[parameters]` and
    /// `[inputs]` (all optional).
    pub fn new(fmu: OpenedFmu, laws: &LawFile, seed: u64) -> Result<Setup> {
        let md = fmu.model_description.clone();
        ensure!(
            md.co_simulation.is_some(),
            "the FMU has no Co-Simulation interface: twr verify runs Co-Simulation (and checks Model Exchange where the FMU also has it)"
        );
        let library = SlaveLibrary::load(&fmu)?;
        let model_exchange_library = match md.model_exchange_identifier.as_deref() {
            None => None,
            Some(id)
                if Some(id)
                    == md
                        .co_simulation
                        .as_ref()
                        .map(|cs| cs.model_identifier.as_str()) =>
            {
                Some(library.clone())
            }
            Some(_) => Some(SlaveLibrary::load_model_exchange(&fmu)?),
        };
        let de = md.default_experiment;
        let start_time = de.start_time.unwrap_or(0.0);
        let h = laws.experiment.step.or(de.step_size).unwrap_or_else(|| {
            (de.stop_time.unwrap_or(start_time + 1.0) - start_time) / DEFAULT_STEPS as f64
        });
        ensure!(
            h.is_finite() && h > 0.0,
            "the communication step {h} s is not a positive number"
        );
        let steps = match laws.experiment.horizon {
            Some(t) => {
                ensure!(
                    t.is_finite() && t > 0.0,
                    "[experiment] horizon = {t}: must be a positive number of seconds"
                );
                ((t / h).round() as usize).max(1)
            }
            None => DEFAULT_STEPS,
        };
        ensure!(
            steps <= 1_000_000,
            "a case of {steps} steps is too long (at most 10^6): shorten the horizon or widen the step"
        );
        let tolerance = de.tolerance;
        let floor = laws
            .experiment
            .convergence_floor
            .unwrap_or_else(|| tolerance.map_or(1e-9, |t| (10.0 * t).max(1e-12)));

        let (recorded, outputs) = Recorded::of(&md);
        let position = positions(&recorded);

        let mut setup = Setup {
            fmu,
            md,
            library,
            model_exchange_library,
            recorded,
            position,
            outputs,
            inputs: Vec::new(),
            varied: Vec::new(),
            h,
            steps,
            segments: twr_common::limits::count(
                laws.experiment.segments.unwrap_or(4),
                1_000_000,
                "[experiment] segments =",
            )?
            .max(1),
            start_time,
            tolerance,
            floor,
            seed,
            convergence: Mutex::new(Vec::new()),
        };
        setup.inputs = setup.input_ranges(laws)?;
        setup.varied = setup.parameter_ranges(laws)?;
        Ok(setup)
    }

    fn input_ranges(&self, laws: &LawFile) -> Result<Vec<Input>> {
        for name in laws.inputs.keys() {
            match self.md.find(name) {
                Some(v) if v.causality == Causality::Input => {}
                _ => bail!("[inputs] {name}: the FMU has no input of that name"),
            }
        }
        let mut inputs = Vec::new();
        for (i, v) in self.md.variables.iter().enumerate() {
            if v.causality != Causality::Input || v.kind.base_type() == BaseType::String {
                continue;
            }
            let start = self.default_of(i);
            let range = match laws.inputs.get(&v.name) {
                Some(&[lo, hi]) => self.checked_range(i, lo, hi, "[inputs]")?,
                None => self.declared_range(i, start, 1.0),
            };
            inputs.push(Input {
                variable: i,
                start,
                range,
            });
        }
        Ok(inputs)
    }

    fn parameter_ranges(&self, laws: &LawFile) -> Result<Vec<Varied>> {
        for name in laws.parameters.keys() {
            match self.md.find(name) {
                Some(v) if is_settable_parameter(v) => {}
                Some(_) => bail!(
                    "[parameters] {name}: not a parameter the FMU lets a user set (causality=\"parameter\", Real, Integer, Enumeration or Boolean)"
                ),
                None => bail!("[parameters] {name}: the FMU has no variable of that name"),
            }
        }
        let listed_only = laws.experiment.vary.as_deref() == Some("listed");
        let mut varied = Vec::new();
        for (i, v) in self.md.variables.iter().enumerate() {
            if !is_settable_parameter(v) {
                continue;
            }
            let range = match laws.parameters.get(&v.name) {
                Some(&[lo, hi]) => self.checked_range(i, lo, hi, "[parameters]")?,
                None if listed_only => continue,
                None => {
                    let start = self.default_of(i);
                    self.declared_range(i, start, 0.5)
                }
            };
            varied.push(Varied { variable: i, range });
        }
        Ok(varied)
    }

    fn checked_range(&self, i: usize, lo: f64, hi: f64, table: &str) -> Result<Range> {
        let v = &self.md.variables[i];
        ensure!(
            lo.is_finite() && hi.is_finite() && lo <= hi,
            "{table} {} = [{lo}, {hi}]: give finite bounds, low first",
            v.name
        );
        let (min, max) = self.bounds(i);
        ensure!(
            lo >= min && hi <= max,
            "{table} {} = [{lo}, {hi}] leaves the declared range [{min}, {max}]",
            v.name
        );
        Ok(match v.kind {
            VariableKind::Real { .. } => Range::Real(lo, hi),
            VariableKind::Boolean { .. } => Range::Boolean,
            _ => Range::Integer(lo.ceil() as i32, hi.floor() as i32),
        })
    }

    /// The declared min/max where both are finite and not far wider than the start
    /// value; otherwise the start value scaled by 1 ± `spread` (± `spread` around 0),
    /// clipped to min/max. Integers: start ± 1; enumerations: any item.
    fn declared_range(&self, i: usize, start: Setting, spread: f64) -> Range {
        let v = &self.md.variables[i];
        let (min, max) = self.bounds(i);
        match (&v.kind, start) {
            (VariableKind::Enumeration { declared_type, .. }, _) => {
                match self.md.enumeration_items(declared_type) {
                    Some(items) if !items.is_empty() => {
                        Range::Items(items.iter().map(|it| it.value).collect())
                    }
                    _ => Range::Integer(min as i32, max as i32),
                }
            }
            (VariableKind::Boolean { .. }, _) => Range::Boolean,
            (VariableKind::Integer { .. }, Setting::Integer(s)) => Range::Integer(
                (s.saturating_sub(1)).max(min.max(i32::MIN as f64) as i32),
                (s.saturating_add(1)).min(max.min(i32::MAX as f64) as i32),
            ),
            (_, s) => {
                let s = s.as_f64();
                let (lo, hi) = if s == 0.0 {
                    (-spread, spread)
                } else {
                    let d = spread * s.abs();
                    (s - d, s + d)
                };
                if min.is_finite() && max.is_finite() && max - min <= 4.0 * (hi - lo) {
                    Range::Real(min, max)
                } else {
                    Range::Real(lo.max(min), hi.min(max))
                }
            }
        }
    }

    /// Declared min and max of a variable (its own, else its type's; ±inf where none).
    pub fn bounds(&self, i: usize) -> (f64, f64) {
        let v = &self.md.variables[i];
        let from_type = v
            .kind
            .declared_type()
            .and_then(|t| self.md.type_definition(t))
            .map(|t| match &t.kind {
                SimpleTypeKind::Real { min, max, .. } => (*min, *max),
                SimpleTypeKind::Integer { min, max } => (min.map(f64::from), max.map(f64::from)),
                _ => (None, None),
            })
            .unwrap_or((None, None));
        let own = match &v.kind {
            VariableKind::Real { min, max, .. } => (*min, *max),
            VariableKind::Integer { min, max, .. } | VariableKind::Enumeration { min, max, .. } => {
                (min.map(f64::from), max.map(f64::from))
            }
            _ => (None, None),
        };
        (
            own.0.or(from_type.0).unwrap_or(f64::NEG_INFINITY),
            own.1.or(from_type.1).unwrap_or(f64::INFINITY),
        )
    }

    /// A variable's start value (0 / false where it declares none).
    pub fn default_of(&self, i: usize) -> Setting {
        self.scope().default_of(i)
    }

    /// The names its law file may use.
    pub fn scope(&self) -> Scope<'_> {
        Scope {
            md: &self.md,
            position: &self.position,
        }
    }

    /// A value as a user writes it (`--set NAME=VALUE`): numbers in shortest round-trip
    /// form, booleans as true/false, enumeration items by name.
    pub fn show(&self, i: usize, value: Setting) -> String {
        match (value, &self.md.variables[i].kind) {
            (Setting::Integer(n), VariableKind::Enumeration { declared_type, .. }) => self
                .md
                .enumeration_items(declared_type)
                .and_then(|items| items.iter().find(|it| it.value == n))
                .map_or_else(|| n.to_string(), |it| it.name.clone()),
            (Setting::Integer(n), _) => n.to_string(),
            (Setting::Boolean(b), _) => b.to_string(),
            (Setting::Real(v), _) => format!("{v}"),
        }
    }

    /// The time of communication point `k` (s), computed, not accumulated.
    pub fn time_of(&self, k: usize) -> f64 {
        self.start_time + k as f64 * self.h
    }

    /// The name of the variable at record position `pos`.
    pub fn name_at(&self, pos: usize) -> &str {
        &self.md.variables[self.recorded.variables[pos]].name
    }

    /// Whether the variable at record position `pos` is a continuous Real.
    pub fn is_continuous_real(&self, pos: usize) -> bool {
        let v = &self.md.variables[self.recorded.variables[pos]];
        v.kind.base_type() == BaseType::Real && v.variability == Variability::Continuous
    }
}

/// A parameter a user sets before initialization.
fn is_settable_parameter(v: &twr_import::model_description::ScalarVariable) -> bool {
    v.causality == Causality::Parameter
        && matches!(v.variability, Variability::Fixed | Variability::Tunable)
        && v.kind.base_type() != BaseType::String
}
