//! The report of `twr verify`: one line per law, a block per failure (its shrunk case
//! and the commands that reproduce it), and the same as JUnit XML for CI systems.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use quick_xml::Writer;
use quick_xml::events::{BytesCData, BytesEnd, BytesStart, BytesText, Event};

use super::case::{Case, Described};
use super::setup::Setup;
use super::{Law, LawResult, Report, Verdict, VerifyOptions, shown};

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
    let mut line = format!("twr verify {}", shown(&o.fmu));
    if let Some(l) = &o.laws {
        let _ = write!(line, " --laws {}", shown(l));
    }
    let _ = write!(line, " --cases {cases} --seed {} --only {law}", o.seed);
    line
}

/// `twr simulate` of the shrunk case, where its inputs are constant (start values).
fn reproduce_simulate(setup: &Setup, law: &Law, case: &Case, fmu: &Path) -> Option<String> {
    if !law.is_co_simulation() || case.inputs.iter().any(|s| s.pieces.len() > 1) {
        return None;
    }
    let mut line = format!(
        "twr simulate {} --start {} --stop {} --step {}",
        shown(fmu),
        setup.start_time,
        setup.time_of(case.steps),
        setup.h
    );
    for &(v, value) in &case.params {
        let _ = write!(
            line,
            " --set {}={}",
            setup.md.variables[v].name,
            setup.show(v, value)
        );
    }
    for (input, signal) in setup.inputs.iter().zip(&case.inputs) {
        if signal.pieces[0].1 != input.start {
            let _ = write!(
                line,
                " --set {}={}",
                setup.md.variables[input.variable].name,
                setup.show(input.variable, signal.pieces[0].1)
            );
        }
    }
    Some(line)
}

/// Writes the JUnit XML report: one testsuite for the FMU, one testcase per law.
pub fn write_junit(report: &Report, path: &Path) -> Result<()> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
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
    let tests = report.results.len().to_string();
    let failures_text = failures.to_string();
    let skipped_text = skipped.to_string();
    let time = format!("{:.3}", report.seconds);
    let io = |e: std::io::Error| anyhow::anyhow!(e);
    w.write_event(Event::Start(BytesStart::new("testsuites")))
        .map_err(io)?;
    let mut suite = BytesStart::new("testsuite");
    suite.push_attribute(("name", suite_name.as_str()));
    suite.push_attribute(("tests", tests.as_str()));
    suite.push_attribute(("failures", failures_text.as_str()));
    suite.push_attribute(("errors", "0"));
    suite.push_attribute(("skipped", skipped_text.as_str()));
    suite.push_attribute(("time", time.as_str()));
    w.write_event(Event::Start(suite)).map_err(io)?;
    let classname = format!("twr.verify.{model}");
    for r in &report.results {
        let mut case = BytesStart::new("testcase");
        let seconds = format!("{:.3}", r.seconds);
        case.push_attribute(("classname", classname.as_str()));
        case.push_attribute(("name", r.law.name()));
        case.push_attribute(("time", seconds.as_str()));
        w.write_event(Event::Start(case)).map_err(io)?;
        let text = law_text(&report.setup, &report.options, report.cases, r);
        match &r.verdict {
            Verdict::Skip(reason) => {
                let mut e = BytesStart::new("skipped");
                e.push_attribute(("message", reason.as_str()));
                w.write_event(Event::Empty(e)).map_err(io)?;
            }
            Verdict::Fail { shrunk, .. } => {
                let mut e = BytesStart::new("failure");
                e.push_attribute(("message", shrunk.message.as_str()));
                e.push_attribute(("type", "law"));
                w.write_event(Event::Start(e)).map_err(io)?;
                w.write_event(Event::CData(BytesCData::new(text.as_str())))
                    .map_err(io)?;
                w.write_event(Event::End(BytesEnd::new("failure")))
                    .map_err(io)?;
            }
            Verdict::NoCase(reason) => {
                let mut e = BytesStart::new("failure");
                e.push_attribute(("message", reason.as_str()));
                e.push_attribute(("type", "no-case"));
                w.write_event(Event::Empty(e)).map_err(io)?;
            }
            Verdict::Pass { .. } => {
                w.write_event(Event::Start(BytesStart::new("system-out")))
                    .map_err(io)?;
                w.write_event(Event::Text(BytesText::new(text.trim())))
                    .map_err(io)?;
                w.write_event(Event::End(BytesEnd::new("system-out")))
                    .map_err(io)?;
            }
        }
        w.write_event(Event::End(BytesEnd::new("testcase")))
            .map_err(io)?;
    }
    w.write_event(Event::End(BytesEnd::new("testsuite")))
        .map_err(io)?;
    w.write_event(Event::End(BytesEnd::new("testsuites")))
        .map_err(io)?;
    let mut xml = br#"<?xml version="1.0" encoding="UTF-8"?>"#.to_vec();
    xml.push(b'\n');
    xml.extend(w.into_inner());
    xml.push(b'\n');
    std::fs::write(path, xml)
        .with_context(|| format!("cannot write the JUnit report {}", path.display()))
}
