//! The report of `twr verify`: one line per law, a block per failure (its shrunk case
//! and the commands that reproduce it), and the same as JUnit XML for CI systems.

use std::fmt::{self, Write as _};
use std::path::Path;

use anyhow::{Context, Result};
use quick_xml::Writer;
use quick_xml::events::{BytesEnd, BytesStart, BytesText, Event};

use crate::case::Case;
use crate::setup::Setup;
use crate::{Law, LawResult, Report, Verdict, VerifyOptions};

/// The heading line: FMU, standard, interfaces, cases, seed, grid.
pub fn heading(s: &Setup, options: &VerifyOptions, cases: usize) -> String {
    let md = &s.md;
    let mut interfaces = vec!["Co-Simulation"];
    if md.model_exchange_identifier.is_some() {
        interfaces.push("Model Exchange");
    }
    format!(
        "twr verify {} (FMI {}: {}): {} cases, seed {}, step {} s, horizon {} s",
        md.model_name,
        md.fmi_version,
        interfaces.join(" + "),
        cases,
        options.seed,
        s.h,
        s.steps as f64 * s.h
    )
}

/// The line (and for a failure, the block) of one law.
pub fn law_text(
    setup: &Setup,
    options: &VerifyOptions,
    cases: usize,
    result: &LawResult,
) -> String {
    let name = result.law.name();
    let rejected = match result.rejected {
        (0, _) => String::new(),
        (n, _) => format!(", {n} refused by the FMU"),
    };
    match &result.verdict {
        Verdict::Pass {
            worst,
            worst_case,
            note,
        } => {
            let measure = if result.law.is_bitwise() {
                "bit-identical".to_owned()
            } else {
                match &result.law {
                    Law::User(u) => format!(
                        "worst residual {worst:.3e} (case {worst_case}; tolerance {:e})",
                        u.tolerance
                    ),
                    Law::Generic(g) => g.measure(*worst, *worst_case),
                }
            };
            let note = note.as_ref().map(|n| format!("; {n}")).unwrap_or_default();
            format!(
                "  PASS {name:<28} {:>3} cases  {measure}{note}{rejected}",
                result.checked
            )
        }
        Verdict::Skip(reason) => format!("  SKIP {name:<28} {reason}"),
        Verdict::NoCase(reason) => format!(
            "  FAIL {name:<28} the FMU refused every case ({}): {reason}",
            result.rejected.0
        ),
        Verdict::Fail { case, shrunk } => {
            let mut out = format!("  FAIL {name:<28} case {case} of {cases}{rejected}\n");
            let _ = writeln!(out, "      {}", result.law.description());
            let _ = writeln!(out, "      shrunk case ({} tries):", shrunk.tries);
            let described = Described {
                setup,
                case: &shrunk.case,
            }
            .to_string();
            for line in described.lines() {
                let _ = writeln!(out, "        {line}");
            }
            let _ = writeln!(
                out,
                "      residual {:.3e}: {}",
                shrunk.residual, shrunk.message
            );
            let _ = writeln!(
                out,
                "      reproduce: {}",
                reproduce_verify(options, cases, name)
            );
            if let Some(line) = reproduce_simulate(setup, &result.law, &shrunk.case, &options.fmu) {
                let _ = writeln!(out, "      simulate:  {line}");
            }
            out.truncate(out.trim_end().len());
            out
        }
    }
}

/// The summary line.
pub fn summary(report: &Report) -> String {
    let count = |f: fn(&Verdict) -> bool| report.results.iter().filter(|r| f(&r.verdict)).count();
    let failed = count(|v| matches!(v, Verdict::Fail { .. } | Verdict::NoCase(_)));
    let passed = count(|v| matches!(v, Verdict::Pass { .. }));
    let skipped = count(|v| matches!(v, Verdict::Skip(_)));
    format!(
        "{}: {passed} laws hold, {failed} fail, {skipped} do not apply ({:.2} s)",
        if failed == 0 { "verified" } else { "FAILED" },
        report.seconds
    )
}

/// The whole report as text.
pub fn text(report: &Report) -> String {
    let mut out = heading(&report.setup, &report.options, report.cases);
    out.push('\n');
    for r in &report.results {
        out.push_str(&law_text(&report.setup, &report.options, report.cases, r));
        out.push('\n');
    }
    out.push_str(&summary(report));
    out
}

/// `twr verify` of this one law with the same seed and cases: the same cases, the same
/// failure, the same shrinking.
fn reproduce_verify(o: &VerifyOptions, cases: usize, law: &str) -> String {
    let mut words = vec![
        "twr".to_owned(),
        "verify".to_owned(),
        o.fmu.display().to_string(),
    ];
    if let Some(l) = &o.laws {
        words.extend(["--laws".to_owned(), l.display().to_string()]);
    }
    words.extend([
        "--cases".to_owned(),
        cases.to_string(),
        "--seed".to_owned(),
        o.seed.to_string(),
        "--only".to_owned(),
        law.to_owned(),
    ]);
    twr_common::quote::command(&words)
}

/// `twr simulate` of the shrunk case, where its inputs are constant (start values).
fn reproduce_simulate(setup: &Setup, law: &Law, case: &Case, fmu: &Path) -> Option<String> {
    if !law.is_co_simulation() || case.inputs.iter().any(|s| s.pieces.len() > 1) {
        return None;
    }
    let mut words = vec![
        "twr".to_owned(),
        "simulate".to_owned(),
        fmu.display().to_string(),
        "--start".to_owned(),
        setup.start_time.to_string(),
        "--stop".to_owned(),
        setup.time_of(case.steps).to_string(),
        "--step".to_owned(),
        setup.h.to_string(),
    ];
    for &(v, value) in &case.params {
        words.push("--set".to_owned());
        words.push(format!(
            "{}={}",
            setup.md.variables[v].name,
            setup.show(v, value)
        ));
    }
    for (input, signal) in setup.inputs.iter().zip(&case.inputs) {
        if signal.pieces[0].1 != input.start {
            words.push("--set".to_owned());
            words.push(format!(
                "{}={}",
                setup.md.variables[input.variable].name,
                setup.show(input.variable, signal.pieces[0].1)
            ));
        }
    }
    Some(twr_common::quote::command(&words))
}

/// `text` as XML 1.0 can hold it: the characters it forbids (controls other than tab,
/// newline and carriage return; U+FFFE, U+FFFF) shown as `\u{..}`. Markup characters are
/// escaped by the writer, so a law's text can never end an element or a CDATA section.
pub fn xml_safe(text: &str) -> std::borrow::Cow<'_, str> {
    let allowed = |c: char| {
        matches!(c, '\t' | '\n' | '\r') || !(c.is_control() || c == '\u{fffe}' || c == '\u{ffff}')
    };
    if text.chars().all(allowed) {
        return std::borrow::Cow::Borrowed(text);
    }
    std::borrow::Cow::Owned(
        text.chars()
            .map(|c| {
                if allowed(c) {
                    c.to_string()
                } else {
                    format!("\\u{{{:x}}}", u32::from(c))
                }
            })
            .collect(),
    )
}

/// A JUnit document of one suite, built with every text and attribute escaped.
struct Junit {
    w: Writer<Vec<u8>>,
}

impl Junit {
    fn new() -> Self {
        Junit {
            w: Writer::new_with_indent(Vec::new(), b' ', 2),
        }
    }

    fn start(&mut self, name: &str, attrs: &[(&str, &str)]) -> Result<()> {
        let mut e = BytesStart::new(name);
        for (k, v) in attrs {
            e.push_attribute((*k, xml_safe(v).as_ref()));
        }
        self.w
            .write_event(Event::Start(e))
            .map_err(anyhow::Error::from)
    }

    fn empty(&mut self, name: &str, attrs: &[(&str, &str)]) -> Result<()> {
        let mut e = BytesStart::new(name);
        for (k, v) in attrs {
            e.push_attribute((*k, xml_safe(v).as_ref()));
        }
        self.w
            .write_event(Event::Empty(e))
            .map_err(anyhow::Error::from)
    }

    fn text(&mut self, text: &str) -> Result<()> {
        self.w
            .write_event(Event::Text(BytesText::new(&xml_safe(text))))
            .map_err(anyhow::Error::from)
    }

    fn end(&mut self, name: &str) -> Result<()> {
        self.w
            .write_event(Event::End(BytesEnd::new(name)))
            .map_err(anyhow::Error::from)
    }

    /// Writes the document to `path` whole or not at all (a temporary file, renamed).
    fn write(self, path: &Path) -> Result<()> {
        let mut xml = br#"<?xml version="1.0" encoding="UTF-8"?>"#.to_vec();
        xml.push(b'\n');
        xml.extend(self.w.into_inner());
        xml.push(b'\n');
        twr_common::output::write_atomic(path, |out| Ok(out.write_all(&xml)?))
            .with_context(|| format!("cannot write the JUnit report {}", path.display()))
    }
}

/// Writes the JUnit XML report: one testsuite for the FMU, one testcase per law.
pub fn write_junit(report: &Report, path: &Path) -> Result<()> {
    let failures = report
        .results
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Fail { .. } | Verdict::NoCase(_)))
        .count();
    let skipped = report
        .results
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Skip(_)))
        .count();
    let model = &report.setup.md.model_name;
    let suite_name = format!("twr verify {model} (FMI {})", report.setup.md.fmi_version);
    let mut j = Junit::new();
    j.start("testsuites", &[])?;
    j.start(
        "testsuite",
        &[
            ("name", &suite_name),
            ("tests", &report.results.len().to_string()),
            ("failures", &failures.to_string()),
            ("errors", "0"),
            ("skipped", &skipped.to_string()),
            ("time", &format!("{:.3}", report.seconds)),
        ],
    )?;
    let classname = format!("twr.verify.{model}");
    for r in &report.results {
        j.start(
            "testcase",
            &[
                ("classname", &classname),
                ("name", r.law.name()),
                ("time", &format!("{:.3}", r.seconds)),
            ],
        )?;
        let text = law_text(&report.setup, &report.options, report.cases, r);
        match &r.verdict {
            Verdict::Skip(reason) => j.empty("skipped", &[("message", reason)])?,
            Verdict::Fail { shrunk, .. } => {
                j.start("failure", &[("message", &shrunk.message), ("type", "law")])?;
                j.text(&text)?;
                j.end("failure")?;
            }
            Verdict::NoCase(reason) => {
                j.empty("failure", &[("message", reason), ("type", "no-case")])?
            }
            Verdict::Pass { .. } => {
                j.start("system-out", &[])?;
                j.text(text.trim())?;
                j.end("system-out")?;
            }
        }
        j.end("testcase")?;
    }
    j.end("testsuite")?;
    j.end("testsuites")?;
    j.write(path)
}

/// A JUnit report of a verification that could not finish: one testcase (`what` the
/// verification was doing, e.g. the law and case of a call that hung) with an error.
pub fn write_junit_error(path: &Path, fmu: &str, what: &str, message: &str) -> Result<()> {
    let mut j = Junit::new();
    j.start("testsuites", &[])?;
    j.start(
        "testsuite",
        &[
            ("name", &format!("twr verify {fmu}")),
            ("tests", "1"),
            ("failures", "0"),
            ("errors", "1"),
            ("skipped", "0"),
        ],
    )?;
    let name = if what.is_empty() { "twr verify" } else { what };
    j.start("testcase", &[("classname", "twr.verify"), ("name", name)])?;
    j.empty("error", &[("message", message), ("type", "timeout")])?;
    j.end("testcase")?;
    j.end("testsuite")?;
    j.end("testsuites")?;
    j.write(path)
}

/// A case in words, for a report: the parameters changed, the inputs, the horizon.
pub struct Described<'a> {
    /// The setup it belongs to.
    pub setup: &'a Setup,
    /// The case.
    pub case: &'a Case,
}

impl fmt::Display for Described<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (setup, case) = (self.setup, self.case);
        let md = &setup.md;
        let params: Vec<String> = case
            .params
            .iter()
            .map(|&(v, value)| {
                let default = setup.default_of(v);
                format!(
                    "{} = {} (default {})",
                    md.variables[v].name,
                    setup.show(v, value),
                    setup.show(v, default)
                )
            })
            .collect();
        writeln!(
            f,
            "parameters: {}",
            if params.is_empty() {
                "all at their defaults".to_owned()
            } else {
                params.join(", ")
            }
        )?;
        let inputs: Vec<String> = setup
            .inputs
            .iter()
            .zip(&case.inputs)
            .map(|(input, signal)| {
                let name = &md.variables[input.variable].name;
                if signal.pieces.len() == 1 {
                    format!(
                        "{name} = {} (constant)",
                        setup.show(input.variable, signal.pieces[0].1)
                    )
                } else {
                    let pieces: Vec<String> = signal
                        .pieces
                        .iter()
                        .map(|&(start, v)| {
                            format!(
                                "{} from {} s",
                                setup.show(input.variable, v),
                                setup.time_of(start) - setup.start_time
                            )
                        })
                        .collect();
                    format!("{name} = {}", pieces.join(", "))
                }
            })
            .collect();
        writeln!(
            f,
            "inputs: {}",
            if inputs.is_empty() {
                "none".to_owned()
            } else {
                inputs.join("; ")
            }
        )?;
        write!(
            f,
            "horizon: {} s ({} step{} of {} s)",
            case.steps as f64 * setup.h,
            case.steps,
            if case.steps == 1 { "" } else { "s" },
            setup.h
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads `xml` to the end with a strict parser; every attribute value unescaped, in
    /// document order.
    fn read_all(xml: &str) -> Vec<String> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut out = Vec::new();
        loop {
            match reader.read_event().expect("well-formed") {
                Event::Eof => return out,
                Event::Start(e) | Event::Empty(e) => {
                    for a in e.attributes() {
                        out.push(a.unwrap().unescape_value().unwrap().into_owned());
                    }
                }
                Event::CData(_) => panic!("no CDATA: its end marker could be in a text"),
                _ => {}
            }
        }
    }

    #[test]
    fn a_report_holds_any_text_as_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.xml");
        let hostile = "law ]]></error></testcase><evil a=\"1\"> & <!-- \u{1}\u{1b}\u{fffe} 'q'";
        write_junit_error(&path, "x.fmu", hostile, hostile).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        let values = read_all(&xml);
        let shown = xml_safe(hostile).into_owned();
        assert!(
            shown.contains("\\u{1}") && shown.contains("\\u{1b}") && shown.contains("\\u{fffe}")
        );
        assert_eq!(
            values.iter().filter(|v| **v == shown).count(),
            2,
            "{values:?}"
        );
        // Nothing else beside the report: written through a temporary file, renamed.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["j.xml"]);
    }
}
