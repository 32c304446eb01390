//! What `twr pack` adds to each FMU's `documentation/`: beside the page the FMU itself
//! generates from its variable table (variables, capabilities, error messages, parameter
//! rules), a drawing of the robot with its sign conventions (`robot.svg`), the wiring of
//! the closed loops with the other registered FMUs, a copy-paste fmpy example, and the
//! model equations (`model.html`, rendered from `fmu/lib/model/MODEL.md`).

use std::fmt::Write as _;

use twr_import::model_description::{Causality, ModelDescription};

use twr_cosim::ssp::closed_loop_connections;

/// The model's conventions, equations and the thesis' errata, as written for the code.
const MODEL_MD: &str = include_str!("../MODEL.md");

/// Where the extra sections go in the FMU's own page.
const INSERT_BEFORE: &str = "<h2>Variables</h2>";

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One FMU's documentation files: `index.html` (the FMU's page with the sections added)
/// and the files it links to.
pub struct Documentation {
    /// `documentation/index.html`.
    pub index: String,
    /// Other files, `(name under documentation/, content)`.
    pub files: Vec<(&'static str, String)>,
}

/// `docs` for the FMI 3.0 archive of the same FMU (`md3`: its 3.0 description): a note
/// after the title says what FMI 3.0 changes for a user (the token, `time` and the event
/// indicators as variables, enumerations through Int64, how a run ends) before the page,
/// which describes the variables both standards share.
pub fn for_fmi3(docs: &Documentation, md3: &twr_import::ModelDescription) -> Documentation {
    let n = md3
        .variables
        .iter()
        .position(|v| v.name == "time")
        .map_or(0, |i| md3.variables[i].value_reference);
    let indicators: Vec<String> = md3
        .variables
        .iter()
        .filter(|v| v.value_reference > n)
        .map(|v| format!("<code>{}</code> (vr {})", v.name, v.value_reference))
        .collect();
    let note = format!(
        "<div style=\"border:1px solid #88a;padding:4px 8px;margin:8px 0\"><p><b>FMI 3.0 archive.</b> \
         The binary and the variables are those of the FMI 2.0 FMU this page describes; under \
         FMI 3.0 the instantiationToken is <code>{}</code>, the independent variable \
         <code>time</code> has vr {n}{}, enumerations are read and written with \
         fmi3GetInt64/fmi3SetInt64, and a run that ends inside a step returns fmi3OK with \
         terminateSimulation (no event mode in Co-Simulation). The messages below name the \
         fmi2 functions; the fmi3 ones give the same.</p></div>\n",
        md3.guid,
        if indicators.is_empty() {
            String::new()
        } else {
            format!(", the event indicators are {}", indicators.join(", "))
        }
    );
    let index = match docs.index.find("</p>\n") {
        // After the title's first paragraph (the FMU's description).
        Some(at) => format!("{}{note}{}", &docs.index[..at + 5], &docs.index[at + 5..]),
        None => format!("{note}{}", docs.index),
    };
    Documentation {
        index,
        files: docs.files.clone(),
    }
}

/// The documentation of the FMU `md` (its page `index`), wired with the others of
/// `family` (every registered FMU's model description, this one included).
pub fn documentation(
    index: &str,
    md: &ModelDescription,
    family: &[&ModelDescription],
) -> Documentation {
    let id = md.model_identifier().unwrap_or_default();
    let is_plant = md.variables.iter().any(|v| v.name == "theta0");
    let mut extra = String::new();
    extra.push_str(
        "<h2>Sign conventions</h2>\n<figure>\n<img src=\"robot.svg\" width=\"560\" alt=\"The robot on a slope: contact point C, wheel centre W, body centre of mass P, pitch theta from the vertical, contact angle alpha, torque T\">\n\
         <figcaption>The robot in its plane: x forward, z up; the wheel touches the terrain z = f(x) at C = (x, f(x)); \
         alpha = atan f'(x) &gt; 0 uphill toward +x; the wheel centre W = C + r n (outputs x_w, z_w; its speed along its path v_w = sigma x_dot); \
         theta is the body's pitch from the vertical, &gt; 0 with the centre of mass P ahead of the axle; \
         phi &gt; 0 rolling forward; T &gt; 0 drives the wheels forward and the body gets -T.</figcaption>\n</figure>\n",
    );
    extra.push_str("<h2>Closed loop</h2>\n");
    extra.push_str(&wiring(md, family, is_plant));
    extra.push_str("<h2>Example (fmpy)</h2>\n<p>Copy into a file next to the .fmu archives (<code>pip install fmpy</code>) and run it:</p>\n");
    let _ = writeln!(
        extra,
        "<pre class=\"fmpy-example\">{}</pre>",
        escape(&fmpy_example(id, md, family, is_plant))
    );
    extra.push_str(
        "<h2>Model</h2>\n<p>The equations of motion, their conventions and the corrections to the source thesis: \
         <a href=\"model.html\">model.html</a> (MODEL.md). Licences: \
         <a href=\"licenses/LICENSE-MIT.txt\">MIT</a> or <a href=\"licenses/LICENSE-APACHE.txt\">Apache-2.0</a>.</p>\n",
    );
    let index = match index.find(INSERT_BEFORE) {
        Some(at) => format!("{}{extra}{}", &index[..at], &index[at..]),
        None => index.replace("</body>", &format!("{extra}</body>")),
    };
    Documentation {
        index,
        files: vec![("robot.svg", robot_svg()), ("model.html", model_html())],
    }
}

/// The wiring table: for a controller, where each input comes from and where its outputs
/// go; for the plant, which of its outputs each controller reads.
/// The loop element of a hardware FMU (`drive`, `imu`, `encoder`), None for the others.
fn hardware_element(md: &ModelDescription) -> Option<&'static str> {
    use twr_registry::{FmuKind, Part, RegistryEntry};
    match RegistryEntry::find(md.model_identifier().ok()?)?.kind {
        FmuKind::Hardware(Part::Drive) => Some("drive"),
        FmuKind::Hardware(Part::Imu) => Some("imu"),
        FmuKind::Hardware(Part::Encoder) => Some("encoder"),
        _ => None,
    }
}

/// Whether `md` is a registered controller's (else: no `theta0` and not hardware).
fn is_controller(md: &ModelDescription) -> bool {
    match md
        .model_identifier()
        .ok()
        .and_then(twr_registry::RegistryEntry::find)
    {
        Some(e) => e.kind.is_controller(),
        None => !md.variables.iter().any(|v| v.name == "theta0") && hardware_element(md).is_none(),
    }
}

/// The wiring of a hardware FMU in the loop with the robot's hardware: its connections.
fn hardware_wiring(md: &ModelDescription, element: &str, family: &[&ModelDescription]) -> String {
    let mut h = String::new();
    let Some(controller) = family.iter().find(|m| is_controller(m)) else {
        return "<p>No controller FMU was packed beside it.</p>
"
        .to_owned();
    };
    let id = md.model_identifier().unwrap_or_default();
    let _ = writeln!(
        h,
        "<p>{} sits between the plant and the controller in the loop with the robot's hardware (the <code>TwrPlant-&lt;controller&gt;-platform.ssp</code> files beside the FMUs: plant, drive, controller, encoder, IMU). Its connections there:</p>\n<table>\n<tr><th>from</th><th>to</th></tr>",
        escape(id)
    );
    let prefix = format!("{element}.");
    for (from, to) in twr_studies::platform::connections(controller) {
        if from.starts_with(&prefix) || to.starts_with(&prefix) {
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td><code>{}</code></td></tr>",
                escape(&from),
                escape(&to)
            );
        }
    }
    h.push_str("</table>\n");
    h
}

fn wiring(md: &ModelDescription, family: &[&ModelDescription], is_plant: bool) -> String {
    if let Some(element) = hardware_element(md) {
        return hardware_wiring(md, element, family);
    }
    let mut h = String::new();
    let id = md.model_identifier().unwrap_or_default();
    let plant = family
        .iter()
        .find(|m| m.variables.iter().any(|v| v.name == "theta0"));
    let controllers: Vec<&&ModelDescription> = family.iter().filter(|m| is_controller(m)).collect();
    let name = |m: &ModelDescription| m.model_identifier().unwrap_or_default().to_owned();
    if is_plant {
        h.push_str("<p>Each controller reads plant outputs of the same name and drives the plant's input <code>T</code> with its output <code>T</code> (the <code>.ssp</code> files beside the FMUs hold these loops, with their parameter sets):</p>\n<table>\n<tr><th>plant output</th>");
        for c in &controllers {
            let _ = write!(h, "<th>{}</th>", escape(&name(c)));
        }
        h.push_str("</tr>\n");
        let links: Vec<_> = controllers
            .iter()
            .map(|c| closed_loop_connections(md, c))
            .collect();
        for v in md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
        {
            if !links
                .iter()
                .flatten()
                .any(|((fe, fc), _)| fe == "plant" && fc == &v.name)
            {
                continue;
            }
            let _ = write!(h, "<tr><td><code>{}</code></td>", escape(&v.name));
            for l in &links {
                let used = l.iter().any(|((fe, fc), _)| fe == "plant" && fc == &v.name);
                h.push_str(if used { "<td>input</td>" } else { "<td></td>" });
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
        return h;
    }
    let Some(plant) = plant else {
        return "<p>No plant FMU was packed with this controller.</p>\n".to_owned();
    };
    let links = closed_loop_connections(plant, md);
    let _ = writeln!(
        h,
        "<p>With <code>{}</code> (the closed loop <code>{}-{id}.ssp</code> beside the FMUs):</p>",
        escape(&name(plant)),
        escape(&name(plant))
    );
    h.push_str(
        "<table>\n<tr><th>this FMU</th><th>direction</th><th>plant</th><th>note</th></tr>\n",
    );
    for v in md
        .variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
    {
        let input = v.causality == Causality::Input;
        let peer = links.iter().find_map(|((fe, fc), (te, tc))| {
            if input && te == "controller" && tc == &v.name && fe == "plant" {
                Some(fc.clone())
            } else if !input && fe == "controller" && fc == &v.name && te == "plant" {
                Some(tc.clone())
            } else {
                None
            }
        });
        let (direction, plant_side, note) = match (&peer, input) {
            (Some(p), true) => ("&larr;", format!("<code>{}</code>", escape(p)), ""),
            (Some(p), false) => ("&rarr;", format!("<code>{}</code>", escape(p)), ""),
            (None, true) => (
                "",
                String::new(),
                "no plant output: set it (a constant or your own signal)",
            ),
            (None, false) => ("", String::new(), "for monitoring"),
        };
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code> ({})</td><td>{direction}</td><td>{plant_side}</td><td>{note}</td></tr>",
            escape(&v.name),
            if input { "input" } else { "output" }
        );
    }
    h.push_str("</table>\n");
    h
}

/// A short script a user runs next to the archives: the plant alone, released at 5 deg;
/// a controller in closed loop with the plant from 5 deg, exchanging in the order of
/// `twr cosim`.
fn fmpy_example(
    id: &str,
    md: &ModelDescription,
    family: &[&ModelDescription],
    is_plant: bool,
) -> String {
    if hardware_element(md).is_some() {
        // Alone, every Real input held at a small constant: what the part makes of it.
        let inputs: Vec<String> = md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .enumerate()
            .map(|(k, v)| format!("'{}': {:?}", v.name, 0.05 * (k + 1) as f64))
            .collect();
        let outputs: Vec<&str> = md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.name.as_str())
            .take(2)
            .collect();
        let shown: Vec<String> = outputs
            .iter()
            .map(|n| format!("{n} = {{result[\"{n}\"][-1]:.6f}}"))
            .collect();
        return format!(
            "from fmpy import simulate_fmu\n\n\
             # {id} alone, its inputs held (in a loop they come from the plant and the\n\
             # controller: TwrPlant-<controller>-platform.ssp).\n\
             result = simulate_fmu('{id}.fmu', start_values={{{}}},\n\
             \x20                     stop_time=1.0, output_interval=1e-3, output={outputs:?})\n\
             print(f'{id} after 1 s: {}')\n",
            inputs.join(", "),
            shown.join(", ")
        );
    }
    if is_plant {
        return format!(
            "from fmpy import simulate_fmu\n\n\
             # No torque: released at 5 deg the robot falls, and the run ends when the body\n\
             # reaches the ground (stop_on_fall). Angles may be given in degrees.\n\
             result = simulate_fmu('{id}.fmu', start_values={{'theta0': (5, 'deg')}},\n\
             \x20                     stop_time=3.0, output=['theta', 'x_w'])\n\
             t, theta = result['time'][-1], result['theta'][-1]\n\
             print(f'{id}: the body reached the ground at t = {{t:.3f}} s, theta = {{theta:.4f}} rad')\n"
        );
    }
    let plant = family
        .iter()
        .find(|m| m.variables.iter().any(|v| v.name == "theta0"))
        .and_then(|m| m.model_identifier().ok())
        .unwrap_or(twr_registry::RegistryEntry::plant().model_identifier);
    let unfed: Vec<String> = md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .filter(|v| {
            family
                .iter()
                .filter(|m| m.model_identifier().ok() == Some(plant))
                .all(|p| {
                    p.find(&v.name)
                        .is_none_or(|o| o.causality != Causality::Output)
                })
        })
        .map(|v| format!("'{}': 0.0", v.name))
        .collect();
    format!(
        "from fmpy import extract, read_model_description\n\
         from fmpy.fmi2 import FMU2Slave\n\n\
         def open_fmu(path, name):\n\
         \x20   md = read_model_description(path)\n\
         \x20   fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=name,\n\
         \x20                   modelIdentifier=md.coSimulation.modelIdentifier)\n\
         \x20   fmu.instantiate()\n\
         \x20   fmu.setupExperiment(startTime=0.0)\n\
         \x20   return fmu, {{v.name: v for v in md.modelVariables}}\n\n\
         plant, pv = open_fmu('{plant}.fmu', 'plant')\n\
         controller, cv = open_fmu('{id}.fmu', 'controller')\n\
         constant = {{{}}}  # controller inputs no plant output feeds\n\
         plant.setReal([pv['theta0'].valueReference], [0.08726646259971647])  # 5 deg\n\
         for fmu in (plant, controller):\n\
         \x20   fmu.enterInitializationMode()\n\
         \x20   fmu.exitInitializationMode()\n\
         # Wiring by name: controller input <- plant output, plant input <- controller output.\n\
         measured = [n for n, v in cv.items() if v.causality == 'input' and n not in constant]\n\
         commanded = [n for n, v in pv.items() if v.causality == 'input']\n\
         controller.setReal([cv[n].valueReference for n in constant], list(constant.values()))\n\
         h = 1e-3\n\
         for k in range(5000):\n\
         \x20   t = k * h\n\
         \x20   values = plant.getReal([pv[n].valueReference for n in measured])\n\
         \x20   controller.setReal([cv[n].valueReference for n in measured], values)\n\
         \x20   torque = controller.getReal([cv[n].valueReference for n in commanded])\n\
         \x20   plant.setReal([pv[n].valueReference for n in commanded], torque)\n\
         \x20   plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)\n\
         \x20   controller.doStep(currentCommunicationPoint=t, communicationStepSize=h)\n\
         theta = plant.getReal([pv['theta'].valueReference])[0]\n\
         print(f'{id} with {plant}: from 5 deg, theta = {{theta:.6f}} rad after 5 s')\n\
         for fmu in (plant, controller):\n\
         \x20   fmu.terminate()\n\
         \x20   fmu.freeInstance()\n",
        unfed.join(", ")
    )
}

/// MODEL.md as a standalone page.
fn model_html() -> String {
    let parser = pulldown_cmark::Parser::new_ext(MODEL_MD, pulldown_cmark::Options::ENABLE_TABLES);
    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, parser);
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>The TWR model</title>\n\
         <style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}}code{{background:#f4f4f4}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px}}</style>\n</head>\n<body>\n\
         <p><a href=\"index.html\">&larr; the FMU</a></p>\n{body}</body>\n</html>\n"
    )
}

/// The robot on a 12-degree slope with its coordinates and sign conventions (SVG, every
/// point computed from the same geometry as the model: W = C + r n, P = W + l (sin θ, cos θ)).
pub fn robot_svg() -> String {
    let (alpha, theta) = (12f64.to_radians(), 20f64.to_radians());
    let (r, l) = (55.0, 165.0);
    // World (x right, z up) to SVG (y down).
    let c = (330.0, 300.0);
    let to_svg = |(x, z): (f64, f64)| (c.0 + x, c.1 - z);
    let w = (-r * alpha.sin(), r * alpha.cos());
    let p = (w.0 + l * theta.sin(), w.1 + l * theta.cos());
    let (ws, ps) = (to_svg(w), to_svg(p));
    let ground = |s: f64| to_svg((s * alpha.cos(), s * alpha.sin()));
    let (g0, g1) = (ground(-310.0), ground(280.0));
    let pt = |q: (f64, f64)| format!("{:.1},{:.1}", q.0, q.1);
    let mut s = String::new();
    let _ = write!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 620 380" width="620" height="380" font-family="sans-serif" font-size="14">
<title>TWR sign conventions</title>
<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" markerHeight="7" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#222"/></marker></defs>
<rect width="620" height="380" fill="white"/>
<polygon points="{g0} {g1} {g1x:.1},375 {g0x:.1},375" fill="#e8e2d4"/>
<line x1="{g0x:.1}" y1="{g0y:.1}" x2="{g1x:.1}" y2="{g1y:.1}" stroke="#6b5b3e" stroke-width="3"/>
<text x="{gtx:.1}" y="{gty:.1}" fill="#6b5b3e">terrain z = f(x)</text>
"##,
        g0 = pt(g0),
        g1 = pt(g1),
        g0x = g0.0,
        g0y = g0.1,
        g1x = g1.0,
        g1y = g1.1,
        gtx = g0.0 + 12.0,
        gty = g0.1 - 24.0,
    );
    // Axes.
    let _ = write!(
        s,
        r##"<line x1="30" y1="90" x2="90" y2="90" stroke="#222" stroke-width="1.5" marker-end="url(#arrow)"/><text x="94" y="94">x</text>
<line x1="30" y1="90" x2="30" y2="30" stroke="#222" stroke-width="1.5" marker-end="url(#arrow)"/><text x="24" y="24">z</text>
"##
    );
    // The contact angle: the horizontal through C and the arc to the ground.
    let arc_r = 75.0;
    let a_end = (c.0 + arc_r * alpha.cos(), c.1 - arc_r * alpha.sin());
    let _ = write!(
        s,
        r##"<line x1="{cx}" y1="{cy}" x2="{hx}" y2="{cy}" stroke="#888" stroke-dasharray="5,4"/>
<path d="M{ax0},{cy} A{arc_r},{arc_r} 0 0 0 {ax1:.1},{ay1:.1}" fill="none" stroke="#1f77b4" stroke-width="2" marker-end="url(#arrow)"/>
<text x="{tx}" y="{ty}" fill="#1f77b4">α &gt; 0 uphill</text>
"##,
        cx = c.0,
        cy = c.1,
        hx = c.0 + 110.0,
        ax0 = c.0 + arc_r,
        ax1 = a_end.0,
        ay1 = a_end.1,
        tx = c.0 + 116.0,
        ty = c.1 + 8.0,
    );
    // Wheel, spoke (φ), centre, contact point.
    let spoke = (
        ws.0 + r * 0.95 * 0.5f64.cos(),
        ws.1 - r * 0.95 * 0.5f64.sin(),
    );
    let _ = write!(
        s,
        r##"<circle cx="{wx:.1}" cy="{wy:.1}" r="{r}" fill="#dfe8f3" stroke="#222" stroke-width="2"/>
<line x1="{wx:.1}" y1="{wy:.1}" x2="{sx:.1}" y2="{sy:.1}" stroke="#222" stroke-width="1.5"/>
<text x="{phx:.1}" y="{phy:.1}">φ &gt; 0 rolling forward</text>
<line x1="{wx:.1}" y1="{wy:.1}" x2="{cx}" y2="{cy}" stroke="#555" stroke-dasharray="3,3"/>
<text x="{rx:.1}" y="{ry:.1}" fill="#555">r (normal n)</text>
<circle cx="{cx}" cy="{cy}" r="4" fill="#222"/><text x="{clx}" y="{cly}">C = (x, f(x))</text>
"##,
        wx = ws.0,
        wy = ws.1,
        sx = spoke.0,
        sy = spoke.1,
        phx = ws.0 + r + 10.0,
        phy = ws.1 + 4.0,
        cx = c.0,
        cy = c.1,
        rx = ws.0 - 112.0,
        ry = ws.1 + 40.0,
        clx = c.0 - 50.0,
        cly = c.1 + 28.0,
    );
    // The torque: a clockwise arrow around W (forward rolling).
    let tr = r + 14.0;
    let t0 = (ws.0 - tr * 0.9f64.cos(), ws.1 - tr * 0.9f64.sin());
    let t1 = (ws.0 + tr * 0.2f64.cos(), ws.1 - tr * 0.2f64.sin());
    let _ = write!(
        s,
        r##"<path d="M{t0x:.1},{t0y:.1} A{tr},{tr} 0 0 1 {t1x:.1},{t1y:.1}" fill="none" stroke="#d62728" stroke-width="2" marker-end="url(#arrow)"/>
<text x="{ttx:.1}" y="{tty:.1}" fill="#d62728">T &gt; 0 drives forward (body gets −T)</text>
"##,
        t0x = t0.0,
        t0y = t0.1,
        t1x = t1.0,
        t1y = t1.1,
        ttx = ws.0 - 240.0,
        tty = ws.1 - tr - 6.0,
    );
    // The body: the vertical through W, the rod to P, the pitch arc.
    let pr = 100.0;
    let p_end = (ws.0 + pr * theta.sin(), ws.1 - pr * theta.cos());
    let _ = write!(
        s,
        r##"<line x1="{wx:.1}" y1="{wy:.1}" x2="{wx:.1}" y2="{vy:.1}" stroke="#888" stroke-dasharray="5,4"/>
<line x1="{wx:.1}" y1="{wy:.1}" x2="{px:.1}" y2="{py:.1}" stroke="#2ca02c" stroke-width="6" stroke-linecap="round"/>
<circle cx="{px:.1}" cy="{py:.1}" r="13" fill="#2ca02c"/>
<text x="{plx:.1}" y="{ply:.1}">P: body centre of mass</text>
<text x="{llx:.1}" y="{lly:.1}" fill="#2ca02c">l</text>
<path d="M{wx:.1},{py0:.1} A{pr},{pr} 0 0 1 {pex:.1},{pey:.1}" fill="none" stroke="#9467bd" stroke-width="2" marker-end="url(#arrow)"/>
<text x="{thx:.1}" y="{thy:.1}" fill="#9467bd">θ &gt; 0: P ahead of the axle</text>
<circle cx="{wx:.1}" cy="{wy:.1}" r="4" fill="#222"/><text x="{wlx:.1}" y="{wly:.1}">W: wheel centre (x_w, z_w)</text>
</svg>
"##,
        wx = ws.0,
        wy = ws.1,
        vy = ps.1 - 10.0,
        px = ps.0,
        py = ps.1,
        plx = ps.0 + 18.0,
        ply = ps.1 + 5.0,
        llx = (ws.0 + ps.0) / 2.0 + 10.0,
        lly = (ws.1 + ps.1) / 2.0 + 10.0,
        py0 = ws.1 - pr,
        pex = p_end.0,
        pey = p_end.1,
        thx = ws.0 + 48.0,
        thy = ws.1 - pr - 8.0,
        wlx = ws.0 - 200.0,
        wly = ws.1 + 4.0,
    );
    s
}
