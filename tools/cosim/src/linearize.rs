//! `twr linearize`: the linear model ẋ = A x + B u, y = C x + D u of any FMI 2.0 or 3.0
//! FMU at an operating point, from GetDirectionalDerivative where the FMU provides it
//! (spot-checked against central differences: a disagreement is a warning) and by central
//! differences otherwise. Every value judged is finite, or the linearization is refused.
//!
//! With Model Exchange the states are the FMU's continuous states (ModelStructure/
//! Derivatives), u its Real inputs, y its continuous Real outputs; a Co-Simulation-only
//! FMU exposes no states, so only D = ∂y/∂u is computed (at the start, after
//! initialization).

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use twr_import::model_description::{BaseType, Causality, ModelDescription, Variability};
use twr_import::{InstantiateOptions, OpenedFmu, Slave, SlaveLibrary};

use crate::simulate::{StartValue, settable_variable};

/// Where the linearization is taken.
#[derive(Clone, Debug, PartialEq)]
pub enum OperatingPoint {
    /// The state after initialization (start values and parameters as set).
    Start,
    /// The start state with these continuous states replaced (name, value).
    State(Vec<(String, f64)>),
    /// A state and input where every derivative vanishes, found by Newton's method from
    /// the start (the least change of states and inputs that zeroes the derivatives).
    Equilibrium,
}

impl std::str::FromStr for OperatingPoint {
    type Err = anyhow::Error;
    /// `start`, `equilibrium`, or `NAME=VALUE[,NAME=VALUE…]` for states.
    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "start" => Ok(OperatingPoint::Start),
            "equilibrium" => Ok(OperatingPoint::Equilibrium),
            list => {
                list.split(',')
                    .map(|pair| {
                        let (n, v) = pair.split_once('=').ok_or_else(|| {
                            anyhow!("--at {list}: expected start, equilibrium or NAME=VALUE,…")
                        })?;
                        let v: f64 = v.trim().parse().map_err(|_| {
                            anyhow!("--at {pair}: \"{}\" is not a number", v.trim())
                        })?;
                        if !v.is_finite() {
                            bail!("--at {pair}: the value must be finite");
                        }
                        Ok((n.trim().to_owned(), v))
                    })
                    .collect::<Result<Vec<_>>>()
                    .map(OperatingPoint::State)
            }
        }
    }
}

/// How the derivatives were obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// fmi2GetDirectionalDerivative.
    DirectionalDerivatives,
    /// Central differences of the FMU's derivatives and outputs.
    FiniteDifferences,
}

/// What `linearize` is asked.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearizeOptions {
    /// Start values NAME=VALUE (parameters, start values, inputs).
    pub start_values: Vec<(String, String)>,
    /// The operating point.
    pub at: OperatingPoint,
    /// Use central differences even where directional derivatives are provided.
    pub finite_differences: bool,
}

/// The linear model at an operating point.
#[allow(non_snake_case)]
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Linearization {
    /// modelName.
    pub model: String,
    /// fmiVersion ("2.0" or "3.0").
    pub fmi_version: String,
    /// "ModelExchange" or "CoSimulation".
    pub interface: &'static str,
    /// How A, B, C, D were obtained.
    pub method: Method,
    /// The continuous states, in the FMU's order.
    pub states: Vec<String>,
    /// The Real inputs.
    pub inputs: Vec<String>,
    /// The continuous Real outputs.
    pub outputs: Vec<String>,
    /// The state at the operating point.
    pub x: Vec<f64>,
    /// The inputs at the operating point.
    pub u: Vec<f64>,
    /// The derivatives at the operating point (zero at an equilibrium).
    pub x_dot: Vec<f64>,
    /// ∂ẋ/∂x, rows and columns in the order of `states`.
    pub A: Vec<Vec<f64>>,
    /// ∂ẋ/∂u.
    pub B: Vec<Vec<f64>>,
    /// ∂y/∂x.
    pub C: Vec<Vec<f64>>,
    /// ∂y/∂u.
    pub D: Vec<Vec<f64>>,
    /// What a user should know (directional derivatives that disagree with differences).
    pub warnings: Vec<String>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// The variables a linearization is about, by value reference.
struct Signals {
    states: Vec<(String, u32)>,
    derivatives: Vec<u32>,
    inputs: Vec<(String, u32)>,
    outputs: Vec<(String, u32)>,
}

impl Signals {
    fn of(md: &ModelDescription, model_exchange: bool) -> Self {
        let named = |i: usize| {
            (
                md.variables[i].name.clone(),
                md.variables[i].value_reference,
            )
        };
        let (states, derivatives) = if model_exchange {
            md.continuous_states()
                .into_iter()
                .map(|(s, d)| (named(s), md.variables[d].value_reference))
                .unzip()
        } else {
            (Vec::new(), Vec::new())
        };
        let real = |v: &&twr_import::model_description::ScalarVariable| {
            v.kind.base_type() == BaseType::Real
        };
        Signals {
            states,
            derivatives,
            inputs: md
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Input)
                .filter(real)
                .map(|v| (v.name.clone(), v.value_reference))
                .collect(),
            outputs: md
                .output_variables()
                .filter(real)
                .filter(|v| v.variability == Variability::Continuous)
                .map(|v| (v.name.clone(), v.value_reference))
                .collect(),
        }
    }
}

/// An instance at its operating point, and how to differentiate it there.
struct Point<'a> {
    instance: &'a Slave,
    signals: &'a Signals,
    model_exchange: bool,
    x: Vec<f64>,
    u: Vec<f64>,
}

/// Refuses a non-finite value among `values` (named by `names`, with `what` saying
/// which of the FMU's results they are): a NaN must never pass as a number.
fn finite(values: &[f64], names: impl Fn(usize) -> String, what: &str) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => bail!(
            "{what} {} = {}: not a finite number, so nothing can be judged from it",
            names(i),
            values[i]
        ),
        None => Ok(()),
    }
}

impl Point<'_> {
    fn input_vrs(&self) -> Vec<u32> {
        self.signals.inputs.iter().map(|(_, vr)| *vr).collect()
    }

    fn output_vrs(&self) -> Vec<u32> {
        self.signals.outputs.iter().map(|(_, vr)| *vr).collect()
    }

    /// The name of state or input j (a column of [A B]).
    fn column_name(&self, j: usize) -> &str {
        let n = self.x.len();
        if j < n {
            &self.signals.states[j].0
        } else {
            &self.signals.inputs[j - n].0
        }
    }

    /// The name of derivative i (a row of [A B]).
    fn derivative_name(&self, i: usize) -> String {
        format!("der({})", self.signals.states[i].0)
    }

    /// Moves the instance to (x, u).
    fn go(&self, x: &[f64], u: &[f64]) -> Result<()> {
        if self.model_exchange && !x.is_empty() {
            self.instance.set_continuous_states(x)?;
        }
        self.instance.set_real(&self.input_vrs(), u)?;
        Ok(())
    }

    /// (derivatives, outputs) at (x, u), every value finite.
    fn evaluate(&self, x: &[f64], u: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        self.go(x, u)?;
        let mut d = vec![0.0; self.signals.derivatives.len()];
        if self.model_exchange && !d.is_empty() {
            self.instance.get_derivatives(&mut d)?;
        }
        let mut y = vec![0.0; self.signals.outputs.len()];
        self.instance.get_real(&self.output_vrs(), &mut y)?;
        finite(&d, |i| self.derivative_name(i), "the FMU's derivative")?;
        finite(
            &y,
            |i| self.signals.outputs[i].0.clone(),
            "the FMU's output",
        )?;
        Ok((d, y))
    }

    /// Column j of [A B; C D]: the derivative along the j-th state or input.
    fn column(&self, j: usize, method: Method) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = self.x.len();
        match method {
            Method::DirectionalDerivatives => {
                self.go(&self.x, &self.u)?;
                let known = if j < n {
                    self.signals.states[j].1
                } else {
                    self.signals.inputs[j - n].1
                };
                let directional = |unknown: &[u32]| -> Result<Vec<f64>> {
                    let mut out = vec![0.0; unknown.len()];
                    if !unknown.is_empty() {
                        self.instance.get_directional_derivative(
                            unknown,
                            &[known],
                            &[1.0],
                            &mut out,
                        )?;
                    }
                    Ok(out)
                };
                Ok((
                    directional(&self.signals.derivatives)?,
                    directional(&self.output_vrs())?,
                ))
            }
            Method::FiniteDifferences => {
                let value = if j < n { self.x[j] } else { self.u[j - n] };
                let h = 1e-6 * value.abs().max(1.0);
                let shifted = |d: f64| {
                    let (mut x, mut u) = (self.x.clone(), self.u.clone());
                    if j < n {
                        x[j] += d;
                    } else {
                        u[j - n] += d;
                    }
                    self.evaluate(&x, &u)
                };
                let (dp, yp) = shifted(h)?;
                let (dm, ym) = shifted(-h)?;
                self.go(&self.x, &self.u)?;
                let quotient = |p: &[f64], m: &[f64]| -> Vec<f64> {
                    p.iter().zip(m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
                };
                Ok((quotient(&dp, &dm), quotient(&yp, &ym)))
            }
        }
    }

    /// [A B; C D] (A: n×n, B: n×m, C: p×n, D: p×m), every entry finite.
    fn jacobian(&self, method: Method) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let (n, m, p) = (self.x.len(), self.u.len(), self.signals.outputs.len());
        let mut top = DMatrix::zeros(n, n + m);
        let mut bottom = DMatrix::zeros(p, n + m);
        for j in 0..n + m {
            let (d, y) = self.column(j, method)?;
            let of = |what: &str| format!("{what} along {}", self.column_name(j));
            finite(&d, |i| self.derivative_name(i), &of("the derivative of"))?;
            finite(
                &y,
                |i| self.signals.outputs[i].0.clone(),
                &of("the derivative of output"),
            )?;
            top.set_column(j, &DVector::from_vec(d));
            bottom.set_column(j, &DVector::from_vec(y));
        }
        Ok((top, bottom))
    }

    /// Whether the derivatives `d` vanish at the point, judged per derivative in its own
    /// units: |ẋ_i| is below 1e-12 of what a relative change of every state and input
    /// makes of it (Σ_j |∂ẋ_i/∂z_j| max(1, |z_j|), from the Jacobian `top` = [A B]). A
    /// derivative that no state or input changes is zero only if it is exactly 0: a
    /// constant 1e7 is never an equilibrium, however large the states are.
    fn vanishes(&self, d: &[f64], top: &DMatrix<f64>) -> bool {
        let scale: Vec<f64> = self
            .x
            .iter()
            .chain(&self.u)
            .map(|z| z.abs().max(1.0))
            .collect();
        d.iter().enumerate().all(|(i, di)| {
            let reach: f64 = (0..top.ncols()).map(|j| top[(i, j)].abs() * scale[j]).sum();
            di.is_finite() && di.abs() <= 1e-12 * reach
        })
    }

    /// The Newton step from (x, u) with derivatives `d` and Jacobian `top`: the
    /// least-norm one (pseudo-inverse of [A B]).
    fn newton_step(&self, d: &[f64], top: &DMatrix<f64>) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = self.x.len();
        let step = top
            .clone()
            .pseudo_inverse(1e-12)
            .map_err(|e| anyhow!("equilibrium: {e}"))?
            * DVector::from_column_slice(d);
        let (mut x, mut u) = (self.x.clone(), self.u.clone());
        for (k, s) in step.iter().enumerate() {
            if k < n {
                x[k] -= s;
            } else {
                u[k - n] -= s;
            }
        }
        Ok((x, u))
    }

    /// Newton's method on the derivatives over (states, inputs) until
    /// [`Point::vanishes`], then a few more steps while they still shrink the largest
    /// derivative (to rounding: Newton converges quadratically).
    fn seek_equilibrium(&mut self, method: Method) -> Result<()> {
        let n = self.x.len();
        if n == 0 {
            bail!("an equilibrium needs continuous states: this FMU has none (use --at start)");
        }
        let largest = |d: &[f64]| {
            d.iter()
                .enumerate()
                .map(|(i, v)| (i, v.abs()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0))
        };
        let mut worst = (0, f64::INFINITY);
        for _ in 0..50 {
            let (d, _) = self.evaluate(&self.x, &self.u)?;
            let (top, _) = self.jacobian(method)?;
            worst = largest(&d);
            if self.vanishes(&d, &top) && method == Method::DirectionalDerivatives {
                // Judged again with differences: an FMU's directional derivatives can be
                // wrong, and a wrong Jacobian makes any derivative look small.
                let (differences, _) = self.jacobian(Method::FiniteDifferences)?;
                if !self.vanishes(&d, &differences) {
                    bail!(
                        "no equilibrium near the start: {} = {}, which the FMU's directional derivatives call negligible but central differences do not (its directional derivatives may be wrong: try --finite-differences)",
                        self.derivative_name(worst.0),
                        worst.1
                    );
                }
            }
            if self.vanishes(&d, &top) {
                let (mut d, mut top) = (d, top);
                for _ in 0..3 {
                    let (x, u) = self.newton_step(&d, &top)?;
                    let Ok((next, _)) = self.evaluate(&x, &u) else {
                        break;
                    };
                    if largest(&next).1 >= largest(&d).1 {
                        break;
                    }
                    (self.x, self.u, d) = (x, u, next);
                    top = self.jacobian(method)?.0;
                }
                self.go(&self.x, &self.u)?;
                return Ok(());
            }
            let (x, u) = self.newton_step(&d, &top)?;
            if x == self.x && u == self.u {
                bail!(
                    "no equilibrium near the start: {} = {} and no state or input changes it there",
                    self.derivative_name(worst.0),
                    worst.1
                );
            }
            if x.iter().chain(&u).any(|v| !v.is_finite()) {
                break;
            }
            (self.x, self.u) = (x, u);
        }
        bail!(
            "no equilibrium found near the start: Newton's method did not converge (largest derivative |{}| = {:e}); set a start closer to one",
            self.derivative_name(worst.0),
            worst.1
        )
    }

    /// Directional derivatives against central differences in a few columns (all up to
    /// eight, else eight spread over [A B; C D]): a warning for each column where they
    /// disagree beyond what differences can resolve.
    fn spot_check(&self, top: &DMatrix<f64>, bottom: &DMatrix<f64>) -> Result<Vec<String>> {
        let columns = top.ncols();
        let picked: Vec<usize> = if columns <= 8 {
            (0..columns).collect()
        } else {
            (0..8).map(|k| k * (columns - 1) / 7).collect()
        };
        let mut warnings = Vec::new();
        for j in picked {
            let (d, y) = self.column(j, Method::FiniteDifferences)?;
            let exact: Vec<f64> = top
                .column(j)
                .iter()
                .chain(bottom.column(j).iter())
                .copied()
                .collect();
            let differences: Vec<f64> = d.into_iter().chain(y).collect();
            // Finite: every value `column` returns has been checked.
            let largest = differences.iter().fold(0f64, |m, v| m.max(v.abs()));
            let bad = exact
                .iter()
                .zip(&differences)
                .enumerate()
                .find(|(_, (a, b))| {
                    (*a - *b).abs() > 1e-4 * a.abs().max(b.abs()) + 1e-6 * largest + 1e-9
                });
            if let Some((i, (a, b))) = bad {
                let n = self.x.len();
                let row = if i < n {
                    self.derivative_name(i)
                } else {
                    self.signals.outputs[i - n].0.clone()
                };
                warnings.push(format!(
                    "the FMU's directional derivative of {row} along {} is {a:.6e}, central differences give {b:.6e}: its directional derivatives may be wrong (--finite-differences does not use them)",
                    self.column_name(j)
                ));
            }
        }
        Ok(warnings)
    }
}

/// Linearizes the FMU (FMI 2.0 or 3.0; Model Exchange where it has the interface, else
/// Co-Simulation) at `options.at`.
pub fn linearize(fmu: &OpenedFmu, options: &LinearizeOptions) -> Result<Linearization> {
    let md = &fmu.model_description;
    let model_exchange = md.model_exchange_identifier.is_some();
    // Every library is checked (a plain identifier, a regular ELF file) before it loads.
    let library = if model_exchange {
        SlaveLibrary::load_model_exchange(fmu)?
    } else {
        SlaveLibrary::load(fmu)?
    };
    let provides = if model_exchange {
        md.model_exchange_provides_directional_derivative
    } else {
        md.co_simulation
            .as_ref()
            .is_some_and(|cs| cs.provides_directional_derivative)
    };
    let method = if provides && !options.finite_differences {
        Method::DirectionalDerivatives
    } else {
        Method::FiniteDifferences
    };
    let signals = Signals::of(md, model_exchange);

    let mut pending = Vec::new();
    for (name, text) in &options.start_values {
        let v = settable_variable(md, name)?;
        pending.push((v.value_reference, StartValue::parse(md, v, text)?));
    }
    let instance = library.instantiate(
        fmu,
        &md.model_name,
        InstantiateOptions {
            model_exchange,
            ..InstantiateOptions::default()
        },
    )?;
    let set_all = || -> Result<()> {
        for (vr, value) in &pending {
            value.set(&instance, *vr)?;
        }
        Ok(())
    };
    set_all()?;
    instance.setup_experiment(None, 0.0, None)?;
    instance.enter_initialization_mode()?;
    set_all().context("start values in Initialization Mode")?;
    instance.exit_initialization_mode()?;
    let mut x = vec![0.0; signals.states.len()];
    if model_exchange {
        for _ in 0..100 {
            let info = instance.update_discrete_states()?;
            if info.terminate_simulation {
                bail!("{} ended the run at its first event", md.model_name);
            }
            if !info.new_discrete_states_needed {
                break;
            }
        }
        instance.enter_continuous_time_mode()?;
        if !x.is_empty() {
            instance.get_continuous_states(&mut x)?;
        }
    }
    let input_vrs: Vec<u32> = signals.inputs.iter().map(|(_, vr)| *vr).collect();
    let mut u = vec![0.0; input_vrs.len()];
    instance.get_real(&input_vrs, &mut u)?;
    finite(&x, |i| signals.states[i].0.clone(), "the FMU's state")?;
    finite(&u, |i| signals.inputs[i].0.clone(), "the FMU's input")?;

    match &options.at {
        OperatingPoint::Start | OperatingPoint::Equilibrium => {}
        OperatingPoint::State(values) => {
            if !model_exchange {
                bail!(
                    "{} has no continuous states (Co-Simulation only): use --at start",
                    md.model_name
                );
            }
            for (name, value) in values {
                let k = signals
                    .states
                    .iter()
                    .position(|(n, _)| n == name)
                    .ok_or_else(|| {
                        let names: Vec<&str> =
                            signals.states.iter().map(|(n, _)| n.as_str()).collect();
                        anyhow!(
                            "--at {name}=…: not a continuous state (the states are {})",
                            names.join(", ")
                        )
                    })?;
                x[k] = *value;
            }
        }
    }
    let mut point = Point {
        instance: &instance,
        signals: &signals,
        model_exchange,
        x,
        u,
    };
    point.go(&point.x, &point.u)?;
    if options.at == OperatingPoint::Equilibrium {
        point.seek_equilibrium(method)?;
    }
    let (x_dot, _) = point.evaluate(&point.x, &point.u)?;
    let (top, bottom) = point.jacobian(method)?;
    let warnings = if method == Method::DirectionalDerivatives {
        point.spot_check(&top, &bottom)?
    } else {
        Vec::new()
    };
    let n = point.x.len();
    let m = point.u.len();
    let names = |v: &[(String, u32)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    Ok(Linearization {
        model: md.model_name.clone(),
        fmi_version: md.fmi_version.clone(),
        interface: if model_exchange {
            "ModelExchange"
        } else {
            "CoSimulation"
        },
        method,
        states: names(&signals.states),
        inputs: names(&signals.inputs),
        outputs: names(&signals.outputs),
        x: point.x.clone(),
        u: point.u.clone(),
        x_dot,
        A: rows(&top.columns(0, n).into_owned()),
        B: rows(&top.columns(n, m).into_owned()),
        C: rows(&bottom.columns(0, n).into_owned()),
        D: rows(&bottom.columns(n, m).into_owned()),
        warnings,
    })
}

impl Linearization {
    /// The four matrices as text tables with row and column names.
    pub fn to_text(&self) -> String {
        let mut out = format!(
            "{} linearized ({}, {}) at\n",
            self.model,
            self.interface,
            match self.method {
                Method::DirectionalDerivatives if self.fmi_version == "3.0" =>
                    "fmi3GetDirectionalDerivative",
                Method::DirectionalDerivatives => "fmi2GetDirectionalDerivative",
                Method::FiniteDifferences => "central differences",
            }
        );
        for (name, v) in self
            .states
            .iter()
            .zip(&self.x)
            .chain(self.inputs.iter().zip(&self.u))
        {
            let _ = writeln!(out, "  {name} = {}", twr_fmi_core::errors::Short(*v));
        }
        let blocks = [
            ("A = d(der)/dx", &self.A, &self.states, &self.states),
            ("B = d(der)/du", &self.B, &self.states, &self.inputs),
            ("C = dy/dx", &self.C, &self.outputs, &self.states),
            ("D = dy/du", &self.D, &self.outputs, &self.inputs),
        ];
        for (title, matrix, rows, columns) in blocks {
            if rows.is_empty() || columns.is_empty() {
                continue;
            }
            let _ = writeln!(out, "\n{title}");
            let _ = write!(out, "{:>14}", "");
            for c in columns {
                let _ = write!(out, " {c:>14}");
            }
            out.push('\n');
            for (r, row) in rows.iter().zip(matrix.iter()) {
                let _ = write!(out, "{r:>14}");
                for v in row {
                    let _ = write!(out, " {v:>14.6e}");
                }
                out.push('\n');
            }
        }
        out
    }

    /// Writes `A.csv`, `B.csv`, `C.csv`, `D.csv` (header: the column names; first column:
    /// the row names) into `dir`.
    pub fn write_csv(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut written = Vec::new();
        for (name, matrix, rows, columns) in [
            ("A", &self.A, &self.states, &self.states),
            ("B", &self.B, &self.states, &self.inputs),
            ("C", &self.C, &self.outputs, &self.states),
            ("D", &self.D, &self.outputs, &self.inputs),
        ] {
            let path = dir.join(format!("{name}.csv"));
            let mut w = csv::Writer::from_path(&path)
                .with_context(|| format!("writing {}", path.display()))?;
            let mut header = vec![String::new()];
            header.extend(columns.iter().cloned());
            w.write_record(&header)?;
            for (r, row) in rows.iter().zip(matrix.iter()) {
                let mut record = vec![r.clone()];
                record.extend(row.iter().map(|v| format!("{v:?}")));
                w.write_record(&record)?;
            }
            w.flush()?;
            written.push(path);
        }
        Ok(written)
    }

    /// The linearization as JSON (names, operating point, matrices as row lists).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("plain numbers and strings")
    }
}
