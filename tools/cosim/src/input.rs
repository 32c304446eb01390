//! Input signals from a table, applied to an FMU the way fmpy's `Input` class does, so that
//! runs compare bit for bit: continuous Real inputs interpolate linearly in time, discrete
//! and tunable ones hold the last row; before the first row the first row holds, after the
//! last row the last. Two rows at the same time are an event (the step ends there).

use std::io::Read;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail, ensure};
use twr_import::Slave;

use twr_import::model_description::{BaseType, Causality, ModelDescription, Variability};

/// A table of input signals: a time column (s) and one column per signal.
#[derive(Clone, Debug, PartialEq)]
pub struct InputTable {
    /// Sample times (s), non-decreasing; a repeated time is an event.
    pub time: Vec<f64>,
    /// Signal names (the header after the time column).
    pub names: Vec<String>,
    /// One column per name, each as long as `time`.
    pub columns: Vec<Vec<f64>>,
}

impl InputTable {
    /// Reads a CSV file whose first column is time (named anything, e.g. `time`) and whose
    /// other columns are named after variables. Values are numbers; `true`/`false` are 1/0.
    pub fn from_csv_file(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path)
            .with_context(|| format!("cannot open the input file {}", path.display()))?;
        Self::from_csv(file).with_context(|| format!("in the input file {}", path.display()))
    }

    /// Reads the CSV text described in [`InputTable::from_csv_file`].
    pub fn from_csv(reader: impl Read) -> Result<Self> {
        let mut csv = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(reader);
        let header = csv.headers().context("cannot read the header")?.clone();
        ensure!(!header.is_empty(), "the header is empty");
        let names: Vec<String> = header.iter().skip(1).map(str::to_owned).collect();
        let mut time = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for (line, record) in csv.records().enumerate() {
            let record = record.with_context(|| format!("row {}", line + 1))?;
            ensure!(
                record.len() == header.len(),
                "row {} has {} fields, the header {}",
                line + 1,
                record.len(),
                header.len()
            );
            let mut fields = record.iter();
            let t = parse_number(fields.next().unwrap_or_default())
                .with_context(|| format!("row {}, time", line + 1))?;
            time.push(t);
            for ((column, name), field) in columns.iter_mut().zip(&names).zip(fields) {
                column.push(
                    parse_number(field).with_context(|| format!("row {}, {name}", line + 1))?,
                );
            }
        }
        Self::new(time, names, columns)
    }

    /// A table from columns; checks lengths and that time never decreases.
    pub fn new(time: Vec<f64>, names: Vec<String>, columns: Vec<Vec<f64>>) -> Result<Self> {
        ensure!(!time.is_empty(), "the input table has no rows");
        ensure!(
            names.len() == columns.len(),
            "names and columns differ in number"
        );
        for (name, column) in names.iter().zip(&columns) {
            ensure!(
                column.len() == time.len(),
                "column {name} has {} values for {} times",
                column.len(),
                time.len()
            );
        }
        if let Some(i) = time
            .windows(2)
            .position(|w| w[1] < w[0] || w[0].is_nan() || w[1].is_nan())
        {
            bail!("time decreases (or is NaN) at row {}", i + 2);
        }
        Ok(InputTable {
            time,
            names,
            columns,
        })
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.columns[i])
    }
}

fn parse_number(field: &str) -> Result<f64> {
    match field.to_ascii_lowercase().as_str() {
        "true" => Ok(1.0),
        "false" => Ok(0.0),
        _ => field
            .parse::<f64>()
            .map_err(|e| anyhow!("\"{field}\" is not a number: {e}")),
    }
}

/// `math.isclose(a, b)` with Python's defaults (relative 1e-9, absolute 0).
pub fn isclose(a: f64, b: f64) -> bool {
    if a == b {
        return true;
    }
    if a.is_infinite() || b.is_infinite() {
        return false;
    }
    let diff = (a - b).abs();
    diff <= 1e-9 * b.abs() || diff <= 1e-9 * a.abs()
}

/// Continuous interpolation of one column at `time`, as fmpy's `Input.interpolate`.
pub fn interpolate_continuous(time: f64, t: &[f64], values: &[f64], after_event: bool) -> f64 {
    let n = t.len();
    if n < 2 {
        return values[0];
    }
    let mut i0 = t.partition_point(|&x| x < time);
    if i0 == 0 {
        return values[0];
    }
    if i0 == n {
        return values[n - 1];
    }
    if isclose(time, t[i0]) && i0 < n - 1 && isclose(t[i0], t[i0 + 1]) {
        if after_event {
            while i0 < n - 1 && isclose(t[i0], t[i0 + 1]) {
                i0 += 1;
            }
        }
        return values[i0];
    }
    let (t0, t1) = (t[i0 - 1], t[i0]);
    let w0 = (t1 - time) / (t1 - t0);
    let w1 = 1.0 - w0;
    w0 * values[i0 - 1] + w1 * values[i0]
}

/// Sample-and-hold of one column at `time`, as fmpy's `Input.interpolate(discrete=True)`.
pub fn interpolate_discrete<T: Copy>(time: f64, t: &[f64], values: &[T], after_event: bool) -> T {
    let n = t.len();
    if n < 2 {
        return values[0];
    }
    let i0 = t.partition_point(|&x| x < time);
    if i0 == 0 {
        return values[0];
    }
    if i0 == n {
        return values[n - 1];
    }
    let mut i = i0 - 1;
    if after_event {
        while i + 1 < n && (t[i + 1] < time || isclose(time, t[i + 1])) {
            i += 1;
        }
    }
    values[i]
}

/// The inputs of one type group: value references and their columns.
#[derive(Debug, Default)]
struct Group<T> {
    vrs: Vec<u32>,
    columns: Vec<Vec<T>>,
    buffer: Vec<T>,
}

impl<T: Copy> Group<T> {
    fn push(&mut self, vr: u32, column: Vec<T>) {
        self.vrs.push(vr);
        self.buffer.push(column[0]);
        self.columns.push(column);
    }
}

/// An [`InputTable`] bound to a model: which column goes to which value reference.
#[derive(Debug)]
pub struct BoundInput {
    time: Vec<f64>,
    continuous: Group<f64>,
    discrete_real: Group<f64>,
    discrete_integer: Group<i32>,
    discrete_boolean: Group<bool>,
    events: Vec<f64>,
}

impl BoundInput {
    /// Binds the table's columns to the inputs and tunable variables of `md` of the same
    /// name. Returns the binding and warnings (inputs without a column, unused columns).
    pub fn bind(table: &InputTable, md: &ModelDescription) -> Result<(Self, Vec<String>)> {
        let mut warnings = Vec::new();
        let mut bound = BoundInput {
            time: table.time.clone(),
            continuous: Group::default(),
            discrete_real: Group::default(),
            discrete_integer: Group::default(),
            discrete_boolean: Group::default(),
            events: Vec::new(),
        };
        let mut used = vec![false; table.names.len()];
        for variable in &md.variables {
            if variable.causality != Causality::Input
                && variable.variability != Variability::Tunable
            {
                continue;
            }
            let Some(index) = table.names.iter().position(|n| *n == variable.name) else {
                if variable.causality == Causality::Input {
                    warnings.push(format!("missing input for variable \"{}\"", variable.name));
                }
                continue;
            };
            used[index] = true;
            let column = &table.columns[index];
            let vr = variable.value_reference;
            let discrete = matches!(
                variable.variability,
                Variability::Discrete | Variability::Tunable
            );
            match variable.kind.base_type() {
                BaseType::Real if !discrete => bound.continuous.push(vr, column.clone()),
                BaseType::Real => bound.discrete_real.push(vr, column.clone()),
                // fmpy stores the table as fmi2Integer: conversion truncates toward zero.
                BaseType::Integer => bound
                    .discrete_integer
                    .push(vr, column.iter().map(|&v| v as i32).collect()),
                BaseType::Boolean => bound
                    .discrete_boolean
                    .push(vr, column.iter().map(|&v| v as i32 != 0).collect()),
                BaseType::String => {
                    bail!(
                        "input \"{}\" is a String: not supported in tables",
                        variable.name
                    )
                }
            }
        }
        for (name, used) in table.names.iter().zip(used) {
            if !used {
                warnings.push(format!(
                    "input column \"{name}\" is not an input or tunable variable; ignored"
                ));
            }
        }
        bound.events = find_events(table, md);
        Ok((bound, warnings))
    }

    /// The first input event strictly after `time` (s), or +inf.
    pub fn next_event(&self, time: f64) -> f64 {
        self.events
            .iter()
            .copied()
            .find(|&t| t > time && !isclose(t, time))
            .unwrap_or(f64::INFINITY)
    }

    /// Sets every bound input at `time` (s): one set call per type group.
    pub fn apply(&mut self, instance: &Slave, time: f64, after_event: bool) -> Result<()> {
        let t = &self.time;
        if !self.continuous.vrs.is_empty() {
            let g = &mut self.continuous;
            for (value, column) in g.buffer.iter_mut().zip(&g.columns) {
                *value = interpolate_continuous(time, t, column, after_event);
            }
            instance.set_real(&g.vrs, &g.buffer)?;
        }
        if !self.discrete_real.vrs.is_empty() {
            let g = &mut self.discrete_real;
            for (value, column) in g.buffer.iter_mut().zip(&g.columns) {
                *value = interpolate_discrete(time, t, column, after_event);
            }
            instance.set_real(&g.vrs, &g.buffer)?;
        }
        if !self.discrete_integer.vrs.is_empty() {
            let g = &mut self.discrete_integer;
            for (value, column) in g.buffer.iter_mut().zip(&g.columns) {
                *value = interpolate_discrete(time, t, column, after_event);
            }
            instance.set_integer(&g.vrs, &g.buffer)?;
        }
        if !self.discrete_boolean.vrs.is_empty() {
            let g = &mut self.discrete_boolean;
            for (value, column) in g.buffer.iter_mut().zip(&g.columns) {
                *value = interpolate_discrete(time, t, column, after_event);
            }
            instance.set_boolean(&g.vrs, &g.buffer)?;
        }
        Ok(())
    }
}

/// Event times as fmpy's `Input.findEvents`: repeated times, and the rows where a
/// discrete or tunable signal changes; always ends with +inf.
fn find_events(table: &InputTable, md: &ModelDescription) -> Vec<f64> {
    let t = &table.time;
    let mut events = vec![f64::INFINITY];
    if t.len() >= 2 {
        for w in t.windows(2) {
            if w[1] - w[0] == 0.0 {
                events.push(w[0]);
            }
        }
        for variable in &md.variables {
            if !matches!(
                variable.variability,
                Variability::Discrete | Variability::Tunable
            ) {
                continue;
            }
            if let Some(column) = table.column(&variable.name) {
                for (i, w) in column.windows(2).enumerate() {
                    if w[1] - w[0] != 0.0 {
                        events.push(t[i + 1]);
                    }
                }
            }
        }
    }
    events.sort_by(f64::total_cmp);
    events.dedup();
    events
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isclose_is_pythons() {
        assert!(isclose(1.0, 1.0 + 1e-10));
        assert!(!isclose(1.0, 1.0 + 1e-8));
        assert!(!isclose(0.0, 1e-300));
        assert!(isclose(f64::INFINITY, f64::INFINITY));
        assert!(!isclose(1e308, f64::INFINITY));
        assert!(!isclose(f64::NAN, f64::NAN));
    }
}
