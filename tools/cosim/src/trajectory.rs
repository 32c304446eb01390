//! A recorded simulation result and its CSV form (FMI cross-check style, readable by
//! `fmpy.util.read_csv`).

use std::fmt;
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

use twr_common::output::write_atomic;

/// Where a run's rows go as they are recorded: memory ([`Trajectory`]) or a CSV file
/// written as it goes ([`CsvStream`]), so a long run needs memory only for one row.
pub trait RowSink {
    /// The column names (time first), once, before any row.
    fn columns(&mut self, names: &[String]) -> Result<()>;
    /// One row, as long as the names.
    fn row(&mut self, row: &[f64]) -> Result<()>;
}

impl RowSink for Trajectory {
    fn columns(&mut self, names: &[String]) -> Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn row(&mut self, row: &[f64]) -> Result<()> {
        self.push_row(row);
        Ok(())
    }
}

impl Trajectory {
    /// An empty trajectory to record into.
    pub fn empty() -> Self {
        Trajectory {
            names: Vec::new(),
            values: Vec::new(),
            ended: EndReason::StopTime,
            warnings: Vec::new(),
        }
    }
}

/// A CSV file written while the run records it, in the format of
/// [`Trajectory::write_csv`]; it appears at its path only when [`CsvStream::finish`] is
/// called (a failed run leaves no file).
pub struct CsvStream {
    temp: tempfile::NamedTempFile,
    out: std::io::BufWriter<std::fs::File>,
    path: std::path::PathBuf,
    rows: u64,
    last_time: f64,
    line: String,
    /// Removed by the signal handler if the run is interrupted.
    _tracked: twr_import::cleanup::Tracked,
}

impl CsvStream {
    /// Starts the file (a temporary one beside `path`).
    pub fn create(path: &Path) -> Result<Self> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let temp = tempfile::Builder::new()
            .prefix(".twr-partial-")
            .tempfile_in(dir)
            .with_context(|| format!("cannot write in {}", dir.display()))?;
        let file = temp
            .reopen()
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(CsvStream {
            _tracked: twr_import::cleanup::track(temp.path()),
            temp,
            out: std::io::BufWriter::new(file),
            path: path.to_path_buf(),
            rows: 0,
            last_time: f64::NAN,
            line: String::new(),
        })
    }

    /// The time of the last row written (NaN before the first).
    pub fn last_time(&self) -> f64 {
        self.last_time
    }

    /// Flushes and moves the file into place; returns the number of data rows.
    pub fn finish(mut self) -> Result<u64> {
        self.out
            .flush()
            .with_context(|| format!("writing {}", self.path.display()))?;
        let path = self.path.clone();
        self.temp
            .persist(&path)
            .map_err(|e| e.error)
            .with_context(|| format!("cannot move the finished file to {}", path.display()))?;
        Ok(self.rows)
    }
}

impl RowSink for CsvStream {
    fn columns(&mut self, names: &[String]) -> Result<()> {
        write_header(&mut self.out, names)
            .with_context(|| format!("writing {}", self.path.display()))
    }
    fn row(&mut self, row: &[f64]) -> Result<()> {
        write_row(&mut self.out, &mut self.line, row)
            .with_context(|| format!("writing {}", self.path.display()))?;
        self.rows += 1;
        self.last_time = row.first().copied().unwrap_or(f64::NAN);
        Ok(())
    }
}

fn write_header(out: &mut impl Write, names: &[String]) -> std::io::Result<()> {
    let header: Vec<String> = names
        .iter()
        .map(|n| format!("\"{}\"", n.replace('"', "\"\"")))
        .collect();
    writeln!(out, "{}", header.join(","))
}

fn write_row(out: &mut impl Write, line: &mut String, row: &[f64]) -> std::io::Result<()> {
    line.clear();
    for (i, &value) in row.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        line.push_str(&format_number(value));
    }
    writeln!(out, "{line}")
}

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
/// order (Booleans as 0/1, Integers and Enumerations as their value). The rows are kept
/// in one buffer (row after row), so recording a row allocates nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Column names: `time`, then the variable names exactly as in the model description.
    pub names: Vec<String>,
    /// The rows one after the other, each as long as `names`.
    values: Vec<f64>,
    /// Why the run ended.
    pub ended: EndReason,
    /// Non-fatal remarks (e.g. an input without a column), as fmpy prints them.
    pub warnings: Vec<String>,
}

impl Trajectory {
    /// A trajectory of `rows` (each as long as `names`).
    pub fn from_rows(
        names: Vec<String>,
        rows: &[Vec<f64>],
        ended: EndReason,
        warnings: Vec<String>,
    ) -> Self {
        let mut t = Trajectory {
            names,
            values: Vec::new(),
            ended,
            warnings,
        };
        for row in rows {
            t.push_row(row);
        }
        t
    }

    /// Appends a row (as long as `names`).
    pub fn push_row(&mut self, row: &[f64]) {
        assert_eq!(
            row.len(),
            self.names.len(),
            "a row has one value per column"
        );
        self.values.extend_from_slice(row);
    }

    /// The rows, in order.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.values.chunks_exact(self.names.len().max(1))
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.values.len() / self.names.len().max(1)
    }

    /// No row was recorded.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Row `k` (panics beyond [`Trajectory::len`]).
    pub fn row(&self, k: usize) -> &[f64] {
        let w = self.names.len();
        &self.values[k * w..(k + 1) * w]
    }

    /// The last row, if any.
    pub fn last_row(&self) -> Option<&[f64]> {
        self.rows().next_back()
    }

    /// The values of column `name` over all rows.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.rows().map(|row| row[i]).collect())
    }

    /// Number of completed communication steps (rows after the initial one).
    pub fn steps(&self) -> usize {
        self.len().saturating_sub(1)
    }

    /// Writes the CSV: a header of quoted names, then one line per row, every number in
    /// its shortest form that reads back to the same `f64`.
    pub fn write_csv(&self, mut out: impl Write) -> std::io::Result<()> {
        write_header(&mut out, &self.names)?;
        let mut line = String::new();
        for row in self.rows() {
            write_row(&mut out, &mut line, row)?;
        }
        Ok(())
    }

    /// Writes the CSV to a file, atomically.
    pub fn write_csv_file(&self, path: &Path) -> Result<()> {
        write_atomic(path, |w| Ok(self.write_csv(w)?))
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
