//! `twr verify` catches what it claims to (a module of tests/verify.rs): TwrPlantMutant (tests/mutants), TwrPlant with
//! one deliberate fault chosen by the environment variable TWR_MUTANT, must fail the law
//! that names the fault, and only laws of a small expected set; the un-mutated wrapper
//! passes everything. A fifth fault, a ModelStructure that hides a dependency, is the
//! mutant packed with an edited modelDescription.xml ([`hide_dependency`]).
//!
//! Nothing is built here: libtwr_mutants.so comes from `cargo build --workspace` (or
//! `cargo test --workspace`), like the FMU libraries of the other tests.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use twr_fmi_core::FmuArtifacts;
use twr_import::{Fmi2Library, built_library};

/// TwrPlant's law file: the mutant has the plant's variables.
const LAWS: &str = "modelDescription/laws/TwrPlant.toml";

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tools/ is in the workspace")
        .to_path_buf()
}

/// The mutant packed once into a temporary directory: as built, and with P_motor's
/// dependency on T hidden.
struct Packed {
    _dir: tempfile::TempDir,
    fmu: PathBuf,
    hidden_dependency: PathBuf,
}

fn packed() -> &'static Packed {
    static PACKED: OnceLock<Packed> = OnceLock::new();
    PACKED.get_or_init(|| {
        let library = built_library("twr_mutants").expect(
            "build the workspace first: cargo build --workspace (tests/mutants: libtwr_mutants.so)",
        );
        let artifacts = Fmi2Library::load(&library)
            .unwrap()
            .artifacts("TwrPlantMutant")
            .expect("libtwr_mutants.so exports twrModelDescription");
        let dir = tempfile::tempdir().unwrap();
        let fmu = twr_pack::pack(&artifacts, &library, dir.path()).unwrap();
        let edited = FmuArtifacts {
            model_description: hide_dependency(&artifacts.model_description, "P_motor", "T"),
            ..artifacts
        };
        let hidden_dependency =
            twr_pack::pack(&edited, &library, &dir.path().join("structure")).unwrap();
        Packed {
            _dir: dir,
            fmu,
            hidden_dependency,
        }
    })
}

/// `xml` with the input `input` removed from the `dependencies` (and the matching
/// `dependenciesKind` entry) of the output `output` in `<ModelStructure><Outputs>`: a
/// ModelStructure that claims no direct feedthrough where there is one.
fn hide_dependency(xml: &str, output: &str, input: &str) -> String {
    // A variable's index is its 1-based position in <ModelVariables>.
    let index_of = |name: &str| {
        xml.split("<ScalarVariable ")
            .skip(1)
            .position(|v| v.starts_with(&format!("name=\"{name}\"")))
            .map(|i| i + 1)
            .unwrap_or_else(|| panic!("no variable `{name}` in the model description"))
    };
    let (output, input) = (index_of(output), index_of(input).to_string());
    let outputs = xml
        .find("<Outputs>")
        .expect("a ModelStructure with <Outputs>");
    let start = outputs
        + xml[outputs..]
            .find(&format!("<Unknown index=\"{output}\""))
            .expect("the output is listed in <Outputs>");
    let end = start
        + xml[start..]
            .find("/>")
            .expect("an empty <Unknown/> element");
    let element = &xml[start..end];
    let attribute = |name: &str| -> Vec<&str> {
        let from = element
            .find(&format!(" {name}=\""))
            .unwrap_or_else(|| panic!("<Unknown index=\"{output}\"> has no {name}"))
            + name.len()
            + 3;
        let to = from + element[from..].find('"').unwrap();
        element[from..to].split_whitespace().collect()
    };
    let (mut dependencies, mut kinds) = (attribute("dependencies"), attribute("dependenciesKind"));
    let at = dependencies
        .iter()
        .position(|d| *d == input)
        .expect("the output depends on the input");
    dependencies.remove(at);
    kinds.remove(at);
    let edited = format!(
        "<Unknown index=\"{output}\" dependencies=\"{}\" dependenciesKind=\"{}\"",
        dependencies.join(" "),
        kinds.join(" ")
    );
    format!("{}{edited}{}", &xml[..start], &xml[end..])
}

#[test]
fn hide_dependency_drops_one_entry_of_both_lists() {
    let xml = r#"<ModelVariables>
<ScalarVariable name="T"/><ScalarVariable name="x"/><ScalarVariable name="P"/>
</ModelVariables><ModelStructure><Outputs>
<Unknown index="2" dependencies="2" dependenciesKind="dependent"/>
<Unknown index="3" dependencies="1 2" dependenciesKind="dependent fixed"/>
</Outputs><InitialUnknowns><Unknown index="3" dependencies="1 2"/></InitialUnknowns>"#;
    let edited = hide_dependency(xml, "P", "T");
    assert_eq!(
        edited,
        xml.replace(
            r#"<Unknown index="3" dependencies="1 2" dependenciesKind="dependent fixed"/>"#,
            r#"<Unknown index="3" dependencies="2" dependenciesKind="fixed"/>"#
        )
    );
}

/// One `twr verify` run: its exit code and what it printed.
struct Verdict {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

impl Verdict {
    /// The law a line `  <VERB> <law> ...` reports on, with its verb.
    fn law_line(line: &str) -> Option<(&str, &str)> {
        let mut words = line.split_whitespace();
        let verb = words
            .next()
            .filter(|v| ["PASS", "FAIL", "SKIP"].contains(v))?;
        Some((verb, words.next()?))
    }

    /// The laws reported with `verb`.
    fn laws(&self, verb: &str) -> BTreeSet<&str> {
        self.stdout
            .lines()
            .filter_map(Self::law_line)
            .filter(|(v, _)| *v == verb)
            .map(|(_, law)| law)
            .collect()
    }

    /// The indented block printed after `FAIL <law>`, up to the next law's line.
    fn failure_block(&self, law: &str) -> Option<String> {
        let mut lines = self.stdout.lines();
        lines.find(|l| Self::law_line(l) == Some(("FAIL", law)))?;
        let block: Vec<&str> = lines
            .take_while(|l| Self::law_line(l).is_none() && l.starts_with(char::is_whitespace))
            .collect();
        Some(block.join("\n"))
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "exit code {:?}\n--- stdout\n{}--- stderr\n{}---",
            self.code, self.stdout, self.stderr
        )
    }
}

/// `twr verify <fmu> --laws TwrPlant.toml --cases 8 --seed 1` with `TWR_MUTANT=mutant`.
fn verify(fmu: &Path, mutant: &str) -> Verdict {
    let laws = workspace().join(LAWS);
    let out = Command::new(env!("CARGO_BIN_EXE_twr"))
        .arg("verify")
        .arg(fmu)
        .arg("--laws")
        .arg(&laws)
        .args(["--cases", "8", "--seed", "1"])
        .env("TWR_MUTANT", mutant)
        .output()
        .expect("twr runs");
    let verdict = Verdict {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    // Shown with --nocapture (and by the harness on a failure).
    println!(
        "TWR_MUTANT={mutant} twr verify {}\n{verdict}",
        fmu.display()
    );
    verdict
}

/// A fault is caught: exit code 1, at least one law of `caught_by` fails, every failing
/// law is in `caught_by` or `also` (the laws the fault breaks as a side effect), and each
/// failure comes with its shrunk case.
fn caught(fmu: &Path, mutant: &str, caught_by: &[&str], also: &[&str]) -> Verdict {
    let verdict = verify(fmu, mutant);
    let failed = verdict.laws("FAIL");
    assert_eq!(verdict.code, Some(1), "TWR_MUTANT={mutant}: {verdict}");
    assert!(
        caught_by.iter().any(|law| failed.contains(law)),
        "TWR_MUTANT={mutant}: none of {caught_by:?} fails\n{verdict}"
    );
    let unexpected: Vec<&&str> = failed
        .iter()
        .filter(|law| !caught_by.contains(law) && !also.contains(law))
        .collect();
    assert!(
        unexpected.is_empty(),
        "TWR_MUTANT={mutant}: unexpected failures {unexpected:?}\n{verdict}"
    );
    for law in &failed {
        let block = verdict
            .failure_block(law)
            .unwrap_or_else(|| panic!("TWR_MUTANT={mutant}: no block after FAIL {law}\n{verdict}"));
        assert!(
            block.contains("shrunk case"),
            "TWR_MUTANT={mutant}: FAIL {law} without a shrunk case\n{verdict}"
        );
    }
    verdict
}

#[test]
fn the_unmutated_wrapper_passes_every_law() {
    let verdict = verify(&packed().fmu, "none");
    assert_eq!(verdict.code, Some(0), "{verdict}");
    assert!(verdict.laws("FAIL").is_empty(), "{verdict}");
    assert!(verdict.laws("PASS").contains("energy-balance"), "{verdict}");
}

/// The friction torque with the wrong sign: energy is gained where friction should take
/// it, so only the energy balance sees it, and only with b > 0 (the default is 0).
#[test]
fn a_sign_error_in_the_friction_fails_the_energy_balance() {
    let verdict = caught(&packed().fmu, "sign", &["energy-balance"], &[]);
    let block = verdict.failure_block("energy-balance").unwrap();
    let parameters = block
        .lines()
        .find(|l| l.trim_start().starts_with("parameters:"))
        .unwrap_or_else(|| panic!("no parameters line in the shrunk case\n{verdict}"));
    assert!(
        parameters
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .any(|word| word == "b"),
        "the shrunk case needs b: {parameters}\n{verdict}"
    );
}

/// P_motor = T (φ̇ − θ̇) declared independent of T: moving T alone moves it, under
/// Co-Simulation and Model Exchange alike.
#[test]
fn a_hidden_dependency_fails_the_dependencies_law() {
    caught(
        &packed().hidden_dependency,
        "none",
        &["dependencies"],
        &["me/dependencies"],
    );
}

/// Each initialization shifts θ0 by 1e-12 rad more: runs that should repeat bit for bit
/// do not (two instances; an instance reset and run again initializes anew, under
/// Co-Simulation and Model Exchange). The laws that compare one run with another one's
/// start see the shift too: the mirrored run starts at −θ0 + n·1e-12 (tolerance 1e-12),
/// and the slope's unstable equilibrium grows the shift past 1e-9 within 0.5 s.
#[test]
fn instances_that_share_state_fail_determinism() {
    caught(
        &packed().fmu,
        "counter",
        &["determinism"],
        &[
            "reset",
            "me/determinism",
            "me/reset",
            "mirror-symmetry",
            "equilibrium-on-slope",
        ],
    );
}

/// Only doStep's integrator has a warm start: Model Exchange (me/fmu-state) is unaffected.
#[test]
fn a_restore_that_forgets_the_warm_start_fails_the_fmu_state_laws() {
    caught(
        &packed().fmu,
        "restore",
        &["fmu-state", "serialized-state"],
        &[],
    );
}

/// ∂N times 1.5: seen along T (Co-Simulation) and along the states (Model Exchange).
#[test]
fn a_wrong_directional_derivative_fails_against_central_differences() {
    caught(
        &packed().fmu,
        "derivative",
        &["directional-derivatives"],
        &["me/directional-derivatives"],
    );
}
