//! User laws from a TOML law file, in terms of the FMU's variable names: a conserved
//! quantity, a balance, a fixed point, a symmetry, a bound (see tools/README.md,
//! "Law files").

use anyhow::{Result, anyhow, bail, ensure};
use exmex::prelude::*;
use twr_import::model_description::{Causality, VariableKind};

use crate::case::{Case, Outcome, Signal};
use crate::generic::full_run;
use crate::law_file::LawSpec;
use crate::random::Setting;
use crate::run::Trace;
use crate::setup::{Scope, Setup};

/// An expression of the FMU's variables and the time `t`.
#[derive(Clone, Debug)]
pub struct Expr {
    /// As written.
    pub text: String,
    /// Boxed: exmex keeps its operator tables inline (tens of kB).
    flat: Box<FlatEx<f64>>,
    /// What each of exmex's variables (in its sorted order) reads.
    slots: Vec<Slot>,
}

#[derive(Clone, Copy, Debug)]
enum Slot {
    Recorded(usize),
    Time,
}

impl Expr {
    /// Compiles `text`: every identifier that names a recorded variable (or `t`) is a
    /// variable, whatever exmex would make of it (`E` is energy here, not Euler's
    /// number); names that are not identifiers go in backquotes (`` `der(x)` ``).
    pub fn compile(text: &str, setup: Scope<'_>, what: &str) -> Result<Expr> {
        let mut renamed = String::new();
        let mut slots: Vec<Slot> = Vec::new();
        let mut names: Vec<String> = Vec::new();
        let chars: Vec<char> = text.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            let (name, next) = if c == '`' {
                let end = chars[i + 1..]
                    .iter()
                    .position(|&c| c == '`')
                    .ok_or_else(|| anyhow!("{what}: an unclosed ` in \"{text}\""))?;
                (
                    chars[i + 1..i + 1 + end].iter().collect::<String>(),
                    i + end + 2,
                )
            } else if c.is_ascii_alphabetic() || c == '_' {
                let end = chars[i..]
                    .iter()
                    .position(|&c| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'))
                    .map_or(chars.len(), |n| i + n);
                let word: String = chars[i..end].iter().collect();
                let is_call = chars[end..].iter().find(|c| !c.is_whitespace()) == Some(&'(');
                if is_call || (setup.md.find(&word).is_none() && word != "t") {
                    renamed.push_str(&word); // a function or constant of exmex
                    i = end;
                    continue;
                }
                (word, end)
            } else {
                renamed.push(c);
                i += 1;
                continue;
            };
            let slot = if name == "t" && setup.md.find("t").is_none() {
                Slot::Time
            } else {
                let v = setup
                    .md
                    .variables
                    .iter()
                    .position(|v| v.name == name)
                    .ok_or_else(|| {
                        anyhow!("{what}: the FMU has no variable `{name}` (in \"{text}\")")
                    })?;
                Slot::Recorded(*setup.position.get(&v).ok_or_else(|| {
                    anyhow!("{what}: `{name}` is a String or independent variable, which laws cannot read")
                })?)
            };
            let id = match names.iter().position(|n| *n == name) {
                Some(id) => id,
                None => {
                    names.push(name);
                    slots.push(slot);
                    names.len() - 1
                }
            };
            renamed.push_str(&format!("vv{id:04}"));
            i = next;
        }
        let flat = exmex::parse::<f64>(&renamed)
            .map_err(|e| anyhow!("{what}: cannot parse \"{text}\": {e}"))?;
        let mut ordered = Vec::new();
        for var in flat.var_names() {
            let id: usize = var
                .strip_prefix("vv")
                .and_then(|n| n.parse().ok())
                .filter(|&n: &usize| n < slots.len())
                .ok_or_else(|| {
                    anyhow!("{what}: the FMU has no variable `{var}` (in \"{text}\"; names that are not identifiers go in backquotes)")
                })?;
            ordered.push(slots[id]);
        }
        Ok(Expr {
            text: text.to_owned(),
            flat: Box::new(flat),
            slots: ordered,
        })
    }

    /// The value on a recorded row at time `t` (s).
    pub fn eval(&self, row: &[f64], t: f64) -> f64 {
        let args: Vec<f64> = self
            .slots
            .iter()
            .map(|s| match *s {
                Slot::Recorded(p) => row[p],
                Slot::Time => t,
            })
            .collect();
        self.flat.eval(&args).unwrap_or(f64::NAN)
    }
}

/// What a `when` holds a variable at.
#[derive(Clone, Debug)]
enum Held {
    Value(Setting),
    Computed(Expr),
}

#[derive(Clone, Debug)]
enum Kind {
    Conserved(Expr),
    Balance(Expr, Expr),
    FixedPoint(Vec<usize>),
    Symmetry {
        negate: Vec<usize>,
        odd: Vec<usize>,
        even: Vec<usize>,
    },
    Bound(Expr, f64, f64),
}

/// A compiled user law.
#[derive(Clone, Debug)]
pub struct UserLaw {
    /// Name.
    pub name: String,
    /// What it states.
    pub description: String,
    /// Tolerance (absolute).
    pub tolerance: f64,
    kind: Kind,
    when: Vec<(usize, Held)>,
}

impl UserLaw {
    /// Compiles a `[[law]]` against the FMU's names.
    pub fn compile(spec: &LawSpec, setup: Scope<'_>) -> Result<UserLaw> {
        let what = format!("law `{}`", spec.name);
        ensure!(
            spec.tolerance.is_finite() && spec.tolerance >= 0.0,
            "{what}: tolerance = {} must be a number >= 0",
            spec.tolerance
        );
        let expr = |text: &str| Expr::compile(text, setup, &what);
        let position = |name: &String| -> Result<usize> {
            let v = variable(setup, name, &what)?;
            setup
                .position
                .get(&v)
                .copied()
                .ok_or_else(|| anyhow!("{what}: `{name}` cannot be read"))
        };
        let mut kinds = Vec::new();
        if let Some(q) = &spec.conserved {
            kinds.push(Kind::Conserved(expr(q)?));
        }
        if let Some(q) = &spec.balance {
            let rate = spec
                .rate
                .as_deref()
                .ok_or_else(|| anyhow!("{what}: `balance` needs a `rate`"))?;
            kinds.push(Kind::Balance(expr(q)?, expr(rate)?));
        } else if spec.rate.is_some() {
            bail!("{what}: `rate` belongs to a `balance`");
        }
        if let Some(names) = &spec.fixed_point {
            ensure!(!names.is_empty(), "{what}: `fixed_point` lists no variable");
            kinds.push(Kind::FixedPoint(
                names.iter().map(position).collect::<Result<_>>()?,
            ));
        }
        if let Some(s) = &spec.symmetry {
            ensure!(
                !s.odd.is_empty() || !s.even.is_empty(),
                "{what}: the symmetry names no `odd` or `even` variable"
            );
            let mut negate = Vec::new();
            for name in &s.negate {
                let v = variable(setup, name, &what)?;
                let c = setup.md.variables[v].causality;
                ensure!(
                    matches!(c, Causality::Input | Causality::Parameter),
                    "{what}: `negate` takes inputs and parameters; `{name}` is {}",
                    c.as_str()
                );
                negate.push(v);
            }
            kinds.push(Kind::Symmetry {
                negate,
                odd: s.odd.iter().map(position).collect::<Result<_>>()?,
                even: s.even.iter().map(position).collect::<Result<_>>()?,
            });
        }
        if let Some(b) = &spec.bound {
            let (min, max) = (
                spec.min.unwrap_or(f64::NEG_INFINITY),
                spec.max.unwrap_or(f64::INFINITY),
            );
            ensure!(
                spec.min.is_some() || spec.max.is_some(),
                "{what}: a `bound` needs `min` or `max`"
            );
            ensure!(min <= max, "{what}: min = {min} is above max = {max}");
            kinds.push(Kind::Bound(expr(b)?, min, max));
        } else if spec.min.is_some() || spec.max.is_some() {
            bail!("{what}: `min`/`max` belong to a `bound`");
        }
        ensure!(
            kinds.len() == 1,
            "{what}: give exactly one of `conserved`, `balance`, `fixed_point`, `symmetry`, `bound` (found {})",
            kinds.len()
        );
        let mut when = Vec::new();
        for (name, value) in &spec.when {
            let v = variable(setup, name, &what)?;
            let var = &setup.md.variables[v];
            ensure!(
                matches!(var.causality, Causality::Input | Causality::Parameter),
                "{what}: `when` holds inputs and parameters; `{name}` is {}",
                var.causality.as_str()
            );
            let default = setup.default_of(v);
            let held = match value {
                toml::Value::Float(x) => Held::Value(default.like(*x)),
                toml::Value::Integer(n) => Held::Value(default.like(*n as f64)),
                toml::Value::Boolean(b) => Held::Value(default.like(f64::from(u8::from(*b)))),
                toml::Value::String(s) => match enumeration_item(setup, v, s) {
                    Some(n) => Held::Value(Setting::Integer(n)),
                    None => Held::Computed(expr(s)?),
                },
                other => bail!(
                    "{what}: when.{name} = {other}: give a number, a Boolean or an expression string"
                ),
            };
            when.push((v, held));
        }
        Ok(UserLaw {
            name: spec.name.clone(),
            description: spec.description.clone().unwrap_or_else(|| match &kinds[0] {
                Kind::Conserved(e) => format!("{} is conserved", e.text),
                Kind::Balance(q, r) => {
                    format!("the change of {} equals the integral of {}", q.text, r.text)
                }
                Kind::FixedPoint(_) => "a fixed point".to_owned(),
                Kind::Symmetry { .. } => "mirror symmetry".to_owned(),
                Kind::Bound(e, ..) => format!("{} stays within bounds", e.text),
            }),
            tolerance: spec.tolerance,
            kind: kinds.remove(0),
            when,
        })
    }

    /// The expressions the law evaluates (its quantity, rate, bound, computed `when`s).
    pub fn expressions(&self) -> Vec<&Expr> {
        let mut out: Vec<&Expr> = match &self.kind {
            Kind::Conserved(e) | Kind::Bound(e, ..) => vec![e],
            Kind::Balance(q, r) => vec![q, r],
            Kind::FixedPoint(_) | Kind::Symmetry { .. } => Vec::new(),
        };
        out.extend(self.when.iter().filter_map(|(_, h)| match h {
            Held::Computed(e) => Some(e),
            Held::Value(_) => None,
        }));
        out
    }

    /// The case with the law's `when` applied: inputs constant, parameters set (the
    /// expressions see the case's parameters and the numeric `when` values).
    pub fn condition(&self, setup: &Setup, case: &Case) -> Case {
        let mut c = case.clone();
        let hold = |c: &mut Case, v: usize, value: Setting| match setup
            .inputs
            .iter()
            .position(|i| i.variable == v)
        {
            Some(j) => c.inputs[j] = Signal::constant(value),
            None => {
                c.params.retain(|(p, _)| *p != v);
                if value != setup.default_of(v) {
                    c.params.push((v, value));
                }
            }
        };
        for (v, held) in &self.when {
            if let Held::Value(value) = held {
                hold(&mut c, *v, *value);
            }
        }
        for (v, held) in &self.when {
            if let Held::Computed(e) = held {
                let row = parameter_row(setup, &c);
                let value = setup.default_of(*v).like(e.eval(&row, setup.start_time));
                hold(&mut c, *v, value);
            }
        }
        c
    }

    /// Steps a case needs at least.
    pub fn min_steps(&self) -> usize {
        1
    }

    /// Checks the law on a case (conditioned by `when` here).
    pub fn check(&self, setup: &Setup, case: &Case) -> Outcome {
        let case = self.condition(setup, case);
        self.check_conditioned(setup, &case)
            .unwrap_or_else(Outcome::Reject)
    }

    fn check_conditioned(&self, setup: &Setup, case: &Case) -> Result<Outcome, String> {
        let trace = full_run(setup, case, 1)?;
        let rows = samples(setup, &trace);
        let tol = self.tolerance;
        let verdict = |residual: f64, message: String| {
            if residual <= tol {
                Outcome::Pass(residual)
            } else {
                Outcome::Fail(residual, format!("{message} (tolerance {tol:e})"))
            }
        };
        Ok(match &self.kind {
            Kind::Conserved(q) => {
                let q0 = q.eval(rows[0].1, rows[0].0);
                let (r, t) = worst(
                    rows.iter()
                        .map(|&(t, row)| ((q.eval(row, t) - q0).abs(), t)),
                );
                verdict(
                    r,
                    format!(
                        "{} changed by {r:.3e} between t = {} s and t = {t} s",
                        q.text, rows[0].0
                    ),
                )
            }
            Kind::Balance(q, rate) => {
                let q0 = q.eval(&trace.at[0], rows[0].0);
                let mut integral = 0.0;
                let mut residual = (0.0, rows[0].0);
                for i in 0..trace.points.len() - 1 {
                    let (t0, t1) = (time(setup, &trace, i), time(setup, &trace, i + 1));
                    integral += 0.5
                        * (t1 - t0)
                        * (rate.eval(&trace.at[i], t0) + rate.eval(&trace.before[i + 1], t1));
                    let r = (q.eval(&trace.before[i + 1], t1) - q0 - integral).abs();
                    let r = if r.is_nan() { f64::INFINITY } else { r };
                    if r > residual.0 {
                        residual = (r, t1);
                    }
                }
                let (r, t) = residual;
                verdict(
                    r,
                    format!(
                        "the change of {} differs from the integral of {} by {r:.3e} at t = {t} s",
                        q.text, rate.text
                    ),
                )
            }
            Kind::FixedPoint(positions) => {
                let first = rows[0].1;
                let (d, t, p) = largest(rows.iter().flat_map(|&(t, row)| {
                    positions
                        .iter()
                        .map(move |&p| ((row[p] - first[p]).abs(), t, p))
                }));
                verdict(
                    d,
                    format!(
                        "{} moved by {d:.3e} from its start by t = {t} s",
                        setup.name_at(p)
                    ),
                )
            }
            Kind::Symmetry { negate, odd, even } => {
                let mirrored = mirror(setup, case, negate);
                let other = full_run(setup, &mirrored, 1)?;
                if other.points != trace.points {
                    return Ok(Outcome::Fail(
                        f64::INFINITY,
                        format!(
                            "the mirrored run ended differently ({} points vs {})",
                            other.points.len(),
                            trace.points.len()
                        ),
                    ));
                }
                let mirrored_rows = samples(setup, &other);
                let signs: Vec<(usize, f64)> = odd
                    .iter()
                    .map(|&p| (p, -1.0))
                    .chain(even.iter().map(|&p| (p, 1.0)))
                    .collect();
                let (d, t, p) = largest(rows.iter().zip(&mirrored_rows).flat_map(
                    |(&(t, a), &(_, b))| {
                        signs
                            .iter()
                            .map(move |&(p, sign)| ((b[p] - sign * a[p]).abs(), t, p))
                    },
                ));
                verdict(
                    d,
                    format!(
                        "{} of the mirrored run is off by {d:.3e} at t = {t} s",
                        setup.name_at(p)
                    ),
                )
            }
            Kind::Bound(e, min, max) => {
                let (r, t) = worst(rows.iter().map(|&(t, row)| {
                    let v = e.eval(row, t);
                    let excess = if v.is_nan() {
                        f64::INFINITY
                    } else {
                        (min - v).max(v - max).max(0.0)
                    };
                    (excess, t)
                }));
                verdict(
                    r,
                    format!("{} leaves [{min}, {max}] by {r:.3e} at t = {t} s", e.text),
                )
            }
        })
    }
}

/// The index of a variable by name, or an error naming the law.
fn variable(setup: Scope<'_>, name: &str, what: &str) -> Result<usize> {
    setup
        .md
        .variables
        .iter()
        .position(|v| v.name == name)
        .ok_or_else(|| anyhow!("{what}: the FMU has no variable `{name}`"))
}

fn enumeration_item(setup: Scope<'_>, v: usize, name: &str) -> Option<i32> {
    match &setup.md.variables[v].kind {
        VariableKind::Enumeration { declared_type, .. } => setup
            .md
            .enumeration_items(declared_type)?
            .iter()
            .find(|it| it.name == name)
            .map(|it| it.value),
        _ => None,
    }
}

/// A recorded row holding the case's parameter values (start values elsewhere).
fn parameter_row(setup: &Setup, case: &Case) -> Vec<f64> {
    setup
        .recorded
        .variables
        .iter()
        .map(|&v| {
            case.param(v)
                .unwrap_or_else(|| setup.default_of(v))
                .as_f64()
        })
        .collect()
}

/// The case mirrored: the listed parameters and inputs negated.
fn mirror(setup: &Setup, case: &Case, negate: &[usize]) -> Case {
    let mut c = case.clone();
    for &v in negate {
        match setup.inputs.iter().position(|i| i.variable == v) {
            Some(j) => {
                for piece in &mut c.inputs[j].pieces {
                    piece.1 = piece.1.like(-piece.1.as_f64());
                }
            }
            None => {
                let value = case.param(v).unwrap_or_else(|| setup.default_of(v));
                c.set_param(v, value.like(-value.as_f64()));
            }
        }
    }
    c
}

/// Time of trace point `i` (s): on the grid, or where the FMU ended the run.
fn time(setup: &Setup, trace: &Trace, i: usize) -> f64 {
    match trace.ended {
        Some(t) if i + 1 == trace.points.len() => t,
        _ => setup.time_of(trace.points[i]),
    }
}

/// Every recorded row with its time: before and after the inputs at each point.
fn samples<'t>(setup: &Setup, trace: &'t Trace) -> Vec<(f64, &'t [f64])> {
    (0..trace.points.len())
        .flat_map(|i| {
            let t = time(setup, trace, i);
            [(t, trace.before[i].as_slice()), (t, trace.at[i].as_slice())]
        })
        .collect()
}

/// The largest deviation (NaN counts as infinite), its time and record position.
fn largest(items: impl Iterator<Item = (f64, f64, usize)>) -> (f64, f64, usize) {
    items.fold((0.0, 0.0, 0), |w, (d, t, p)| {
        let d = if d.is_nan() { f64::INFINITY } else { d };
        if d > w.0 { (d, t, p) } else { w }
    })
}

/// The largest residual (NaN counts as infinite) and where.
fn worst(items: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    items.fold((0.0, 0.0), |w, (r, t)| {
        let r = if r.is_nan() { f64::INFINITY } else { r };
        if r > w.0 { (r, t) } else { w }
    })
}
