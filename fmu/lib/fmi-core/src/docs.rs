//! `documentation/index.html`, generated from the same table as the XML.

use crate::categories::CATEGORIES;
use crate::model::Model;
use crate::variable::{Start, VarType};
use crate::xml::{
    COPYRIGHT, co_simulation_capabilities, enumerations, model_exchange_capabilities,
};

/// A breach of `rule` and the message [`Model::initialize`] gives for it: values of the
/// rule's parameters (within their min/max) tried from the start values, under each item
/// of every Enumeration parameter in turn (a terrain rule needs its terrain), until one
/// is refused with a message naming the parameter (in backquotes, as every rule's message
/// does). `None` if no candidate breaks it: its bounds are the declared min/max, which
/// fmi2SetReal enforces before initialization is reached.
fn rule_example<M: Model>(rule: &crate::ParameterRule) -> Option<(String, String)> {
    use crate::values::{Value, Values};
    use crate::variable::Causality;
    let table = M::variables();
    let start = Values::start(table);
    let mut contexts = vec![(String::new(), start.clone())];
    for v in table {
        if let (Causality::Parameter, VarType::Enumeration(e)) = (v.causality, v.ty) {
            for (i, (item, _)) in e.items.iter().enumerate() {
                let mut values = start.clone();
                *values.slot_mut(v.vr) = Value::Integer(i as i32 + 1);
                contexts.push((format!("{} = {item}, ", v.name), values));
            }
        }
    }
    const REALS: [f64; 12] = [
        0.0, -1.0, 1.0, 0.2, -0.2, 1.6, -1.6, 1e3, -1e3, 1e9, -1e9, 1e-12,
    ];
    for name in rule.parameters {
        let Some(v) = table.iter().find(|v| v.name == *name) else {
            continue;
        };
        let candidates: Vec<(String, Value)> = match v.ty {
            VarType::Real { min, max, .. } => REALS
                .iter()
                .filter(|x| min.is_none_or(|m| **x >= m) && max.is_none_or(|m| **x <= m))
                .map(|x| (format!("{x}"), Value::Real(*x)))
                .collect(),
            VarType::Integer { min, max } => [0, -1, 100_000]
                .iter()
                .filter(|x| min.is_none_or(|m| **x >= m) && max.is_none_or(|m| **x <= m))
                .map(|x| (x.to_string(), Value::Integer(*x)))
                .collect(),
            VarType::String => ["0 0; 1", "0 0; 0 0", "x"]
                .iter()
                .map(|t| (format!("\"{t}\""), Value::String((*t).to_owned())))
                .collect(),
            _ => Vec::new(),
        };
        for (context, values) in &contexts {
            for (text, value) in &candidates {
                let mut values = values.clone();
                *values.slot_mut(v.vr) = value.clone();
                if let Err(message) =
                    crate::model::initialize::<M>(&values, &crate::Experiment::default())
                    && message.contains(&format!("`{name}`"))
                {
                    return Some((format!("{context}{name} = {text}"), message));
                }
            }
        }
    }
    None
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The FMU's documentation page: summary, variables, enumerations, default experiment,
/// capabilities and log categories; `guid` is the one its FMI 2.0 modelDescription
/// carries.
pub fn documentation_html<M: Model>(guid: &str) -> String {
    let info = M::INFO;
    let mut h = String::new();
    let id = escape(info.model_identifier);
    h.push_str(&format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{id}</title>\n\
         <style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left;vertical-align:top}}</style>\n</head>\n<body>\n\
         <h1>{id}</h1>\n<p><b>{}</b></p>\n<p>FMI 2.0 {}, version {}, guid <code>{}</code>; {}, licence {}.</p>\n",
        escape(info.description),
        if M::MODEL_EXCHANGE {
            "Model Exchange and Co-Simulation"
        } else {
            "Co-Simulation"
        },
        escape(info.version),
        escape(guid),
        escape(COPYRIGHT),
        escape(env!("CARGO_PKG_LICENSE"))
    ));
    for paragraph in info.documentation.split("\n\n") {
        h.push_str(&format!("<p>{}</p>\n", escape(paragraph.trim())));
    }
    h.push_str("<h2>Variables</h2>\n");
    if M::variables()
        .iter()
        .any(|v| v.variability == crate::variable::Variability::Tunable)
    {
        h.push_str(
            "<p>Parameters of variability <code>tunable</code> may also be set between steps \
             (and in event mode): the FMU derives again what depends on them (gains, equilibrium, \
             limits) and continues from its current state; a value its rules refuse is not taken.</p>\n",
        );
    }
    h.push_str("<table>\n<tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>initial</th><th>start</th><th>unit</th><th>min</th><th>max</th><th>description</th></tr>\n");
    for v in M::variables() {
        let (ty, unit, min, max) = match v.ty {
            VarType::Real { unit, min, max } => (
                "Real".to_owned(),
                unit.to_owned(),
                min.map(|m| m.to_string()),
                max.map(|m| m.to_string()),
            ),
            VarType::Integer { min, max } => (
                "Integer".to_owned(),
                String::new(),
                min.map(|m| m.to_string()),
                max.map(|m| m.to_string()),
            ),
            VarType::Boolean => ("Boolean".to_owned(), String::new(), None, None),
            VarType::String => ("String".to_owned(), String::new(), None, None),
            VarType::Enumeration(e) => (e.name.to_owned(), String::new(), None, None),
        };
        let start = match (v.start, v.ty) {
            (Some(Start::Integer(i)), VarType::Enumeration(e)) => {
                format!("{} ({i})", e.item(i).unwrap_or("?"))
            }
            (Some(Start::Real(x)), _) => x.to_string(),
            (Some(Start::Integer(i)), _) => i.to_string(),
            (Some(Start::Boolean(b)), _) => b.to_string(),
            (Some(Start::String(s)), _) => format!("\"{s}\""),
            (None, _) => String::new(),
        };
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(v.name),
            v.vr,
            escape(&ty),
            v.causality.as_str(),
            v.variability.as_str(),
            v.initial.as_str(),
            escape(&start),
            escape(&unit),
            min.unwrap_or_default(),
            max.unwrap_or_default(),
            escape(&v.full_description())
        ));
    }
    h.push_str("</table>\n");
    for e in enumerations(M::variables()) {
        h.push_str(&format!("<h3>Enumeration {}</h3>\n<table>\n<tr><th>value</th><th>item</th><th>description</th></tr>\n", escape(e.name)));
        for (i, (name, description)) in e.items.iter().enumerate() {
            h.push_str(&format!(
                "<tr><td>{}</td><td><code>{}</code></td><td>{}</td></tr>\n",
                i + 1,
                escape(name),
                escape(description)
            ));
        }
        h.push_str("</table>\n");
    }
    let de = info.default_experiment;
    h.push_str(&format!(
        "<h2>Default experiment</h2>\n<p>start {} s, stop {} s, step {} s, tolerance {}.</p>\n",
        de.start_time, de.stop_time, de.step_size, de.tolerance
    ));
    h.push_str("<h2>Capabilities</h2>\n<p>Co-Simulation:</p>\n<ul>\n");
    for (name, value) in co_simulation_capabilities::<M>() {
        h.push_str(&format!("<li><code>{name}</code> = {value}</li>\n"));
    }
    h.push_str("</ul>\n");
    if M::MODEL_EXCHANGE {
        h.push_str(&format!(
            "<p>Model Exchange ({} continuous states, {} event indicators):</p>\n<ul>\n",
            crate::instance::continuous_states::<M>().len(),
            M::EVENT_INDICATORS
        ));
        for (name, value) in model_exchange_capabilities::<M>() {
            h.push_str(&format!("<li><code>{name}</code> = {value}</li>\n"));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<h2>Log categories</h2>\n<ul>\n");
    for (name, description) in CATEGORIES {
        h.push_str(&format!(
            "<li><code>{name}</code>: {}</li>\n",
            escape(description)
        ));
    }
    h.push_str(
        "</ul>\n<h2>Error messages</h2>\n<p>Every call that fails returns fmi2Error and logs, in category \
         <code>logStatusError</code>, one line <code>&lt;function&gt;: &lt;variable or argument&gt;: &lt;reason&gt;</code>. \
         A rejected call changes nothing; only a failure inside fmi2DoStep puts the instance in state Error \
         (then fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance). The messages, with this FMU's variables:</p>\n\
         <table>\n<tr><th>functions</th><th>when</th><th>message (after <code>&lt;function&gt;: </code>)</th></tr>\n",
    );
    for e in crate::errors::catalog::<M>() {
        h.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td><code>{}</code></td></tr>\n",
            escape(e.functions),
            escape(e.when),
            escape(&e.example)
        ));
    }
    h.push_str("</table>\n");
    let rules: Vec<&crate::ParameterRule> = M::PARAMETER_RULES.iter().copied().flatten().collect();
    if !rules.is_empty() {
        h.push_str(
            "<h3>Parameter rules</h3>\n<p>Beyond each variable's min/max (which fmi2SetReal and \
             fmi2SetInteger enforce), fmi2ExitInitializationMode refuses parameters that break these \
             rules, names the parameter and the limit, and stays in initialization mode (set a valid \
             value and call it again). Each example is a breach tried on this FMU, from the start \
             values, and the message it really gives:</p>\n\
             <table>\n<tr><th>parameters</th><th>rule</th><th>example breach</th><th>message</th></tr>\n",
        );
        for r in rules {
            let names: Vec<String> = r
                .parameters
                .iter()
                .map(|p| format!("<code>{}</code>", escape(p)))
                .collect();
            let (setting, message) = rule_example::<M>(r).unwrap_or_else(|| {
                (
                    "(none from the start values: within min/max every value tried passes)"
                        .to_owned(),
                    String::new(),
                )
            });
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td><code class=\"breach\">{}</code></td><td><code class=\"message\">{}</code></td></tr>\n",
                names.join(", "),
                escape(r.rule),
                escape(&setting),
                escape(&message)
            ));
        }
        h.push_str("</table>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}
