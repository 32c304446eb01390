//! A recorded simulation result and its CSV form (FMI cross-check style, readable by
//! `fmpy.util.read_csv`).

use std::fmt;
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

/// Why a simulation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EndReason {
    /// The stop time was reached.
    StopTime,
    /// `fmi2DoStep` returned `fmi2Discard` and the FMU asked to terminate
    /// (`fmi2Terminated`); the last row is at the last successful time (s).
    Terminated {
        /// `fmi2LastSuccessfulTime` (s).
        time: f64,
    },
    /// `fmi2DoStep` returned `fmi2Discard` without asking to terminate; the run stops
    /// there (fmpy would retry the same step forever). Last row at the last successful time.
    Discarded {
        /// `fmi2LastSuccessfulTime` (s).
        time: f64,
    },
}

impl fmt::Display for EndReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EndReason::StopTime => write!(f, "reached the stop time"),
            EndReason::Terminated { time } => {
                write!(f, "the FMU terminated the simulation at t = {time} s")
            }
            EndReason::Discarded { time } => write!(
                f,
                "the FMU discarded a step after t = {time} s without asking to terminate"
            ),
        }
    }
}

/// Rows of recorded values: column 0 is time (s), then the outputs in model-description
/// order (Booleans as 0/1, Integers and Enumerations as their value).
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Column names: `time`, then the variable names exactly as in the model description.
    pub names: Vec<String>,
    /// One row per communication point, as long as `names`.
    pub rows: Vec<Vec<f64>>,
    /// Why the run ended.
    pub ended: EndReason,
    /// Non-fatal remarks (e.g. an input without a column), as fmpy prints them.
    pub warnings: Vec<String>,
}

impl Trajectory {
    /// The values of column `name` over all rows.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|row| row[i]).collect())
    }

    /// Number of completed communication steps (rows after the initial one).
    pub fn steps(&self) -> usize {
        self.rows.len().saturating_sub(1)
    }

    /// Writes the CSV: a header of quoted names, then one line per row, every number in
    /// its shortest form that reads back to the same `f64`.
    pub fn write_csv(&self, mut out: impl Write) -> std::io::Result<()> {
        let header: Vec<String> = self
            .names
            .iter()
            .map(|n| format!("\"{}\"", n.replace('"', "\"\"")))
            .collect();
        writeln!(out, "{}", header.join(","))?;
        let mut line = String::new();
        for row in &self.rows {
            line.clear();
            for (i, &value) in row.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                line.push_str(&format_number(value));
            }
            writeln!(out, "{line}")?;
        }
        Ok(())
    }

    /// Writes the CSV to a file.
    pub fn write_csv_file(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = std::io::BufWriter::new(file);
        self.write_csv(&mut out)
            .and_then(|()| out.flush())
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// The shortest decimal that parses back to exactly `value` (Rust's float formatting is
/// round-trip exact); exponent form outside 1e-5 ≤ |v| < 1e16 to stay short.
pub fn format_number(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-5..1e16).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_exactly() {
        for v in [
            0.1,
            -0.0,
            1.0 / 3.0,
            1e-300,
            5e-324,
            1.7976931348623157e308,
            123456789.125,
            2.5e-6,
            1e16,
        ] {
            let text = format_number(v);
            assert_eq!(
                text.parse::<f64>().unwrap().to_bits(),
                v.to_bits(),
                "{text}"
            );
        }
        assert_eq!(format_number(0.5), "0.5");
        assert_eq!(format_number(1e-7), "1e-7");
        assert_eq!(format_number(f64::NAN), "NaN");
    }
}
