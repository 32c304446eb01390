//! Each FMU's documentation lists its error messages (issue: every message names the
//! function, the variable or argument, and the reason) and its parameter rules, and every
//! parameter a rule names is a variable of that FMU.

use twr_import::built_library;
use twr_import::model_description::ModelDescription;
use twr_pack::registry::{REGISTRY, artifacts_of};

/// The texts of `<code>…</code>` elements between `start` and `end` markers.
fn codes_between<'a>(html: &'a str, start: &str, end: &str) -> Vec<&'a str> {
    let Some(from) = html.find(start) else {
        return Vec::new();
    };
    let section = &html[from..];
    let section = &section[..section.find(end).unwrap_or(section.len())];
    section
        .split("<code>")
        .skip(1)
        .filter_map(|s| s.split_once("</code>").map(|(c, _)| c))
        .collect()
}

#[test]
fn every_fmu_documents_its_error_messages_and_parameter_rules() {
    for entry in REGISTRY {
        let lib = built_library(entry.lib_name)
            .unwrap_or_else(|| panic!("{} is not built", entry.library_file()));
        let artifacts = artifacts_of(entry, &lib).unwrap();
        let html = &artifacts.documentation_html;
        let md = ModelDescription::parse(&artifacts.model_description).unwrap();
        let id = entry.model_identifier;
        assert!(html.contains("<h2>Error messages</h2>"), "{id}");
        // The generic messages, with this FMU's own variables in the examples.
        for needle in [
            "not allowed in state",
            "value reference",
            "is not a finite number",
            "argument `communicationStepSize`",
            "argument `serializedState`",
        ] {
            assert!(html.contains(needle), "{id}: no message with {needle:?}");
        }
        // Model Exchange: its own messages where provided, the refusal elsewhere.
        let me_needles: &[&str] = if md.model_exchange_identifier.is_some() {
            &[
                "this FMU has 5 continuous states",
                "event indicator 0",
                "Model Exchange (5 continuous states, 3 event indicators)",
            ]
        } else {
            &["Model Exchange is not provided"]
        };
        for needle in me_needles {
            assert!(html.contains(needle), "{id}: no {needle:?}");
        }
        let examples = codes_between(html, "<h2>Error messages</h2>", "<h3>Parameter rules</h3>");
        let named_variables: Vec<&str> = examples
            .iter()
            .filter_map(|e| e.strip_prefix("variable `"))
            .filter_map(|e| e.split('`').next())
            .collect();
        assert!(
            !named_variables.is_empty(),
            "{id}: no example names a variable"
        );
        for name in named_variables.iter().chain(&codes_between(
            html,
            "<h3>Parameter rules</h3>",
            "</table>",
        )) {
            if name.contains('&') {
                continue; // the message format in the section's introduction
            }
            assert!(md.find(name).is_some(), "{id}: `{name}` is not a variable");
        }
        assert!(
            html.contains("<h3>Parameter rules</h3>"),
            "{id} lists no parameter rules"
        );
        // The rules' examples are breaches tried on the FMU with the message it gave.
        if id == "TwrPlant" {
            assert!(
                html.contains("theta0 = 1.6</code></td><td><code class=\"message\">parameter `theta0` = 1.6 rad: |theta0 + alpha(x0)| must be below pi/2"),
                "{id}: the theta0 rule's example"
            );
        }
    }
}
