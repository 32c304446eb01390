//! Building and packing the FMUs of the registry (`twr_registry::REGISTRY`: one entry per
//! FMU crate, a cdylib with an `artifacts()`), their closed loops, and the fuzz crate's
//! generated files.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail, ensure};
use twr_fmi_core::FmuArtifacts;

use crate::fmu_archive;
pub use twr_registry::{ControlLaw, FmuKind, Part, REGISTRY, RegistryEntry, list};

/// The `cargo build` arguments that build every registered FMU (and `twr` with
/// `with_twr`): one command for the demo, the tests and the scripts alike, so that
/// alternating them rebuilds nothing.
pub fn build_args(release: bool, with_twr: bool) -> Vec<String> {
    let mut args = vec!["build".to_owned()];
    if release {
        args.push("--release".to_owned());
    }
    if with_twr {
        args.extend(["-p".to_owned(), "twr-tools".to_owned()]);
    }
    for e in REGISTRY {
        args.extend(["-p".to_owned(), e.package()]);
    }
    args
}

/// The modelDescription and documentation the built library carries: packed from the very
/// binary they describe, so an archive can never pair a stale XML with a new binary.
pub fn artifacts_of(entry: &RegistryEntry, library: &Path) -> Result<FmuArtifacts> {
    let lib = twr_import::Fmi2Library::load(library)?;
    match lib.artifacts(entry.model_identifier) {
        Some(a) => Ok(a),
        None => bail!(
            "{} does not export twrModelDescription: not an FMU built with twr-fmi2",
            library.display()
        ),
    }
}

/// What [`pack_registered`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PackReport {
    /// The archives written.
    pub packed: Vec<PathBuf>,
    /// Notes on the entries skipped because their library is not built.
    pub skipped: Vec<String>,
    /// The FMI 3.0 archives written (`<out_dir>/fmi3/<id>.fmu`).
    pub packed_fmi3: Vec<PathBuf>,
}

/// Which standards `twr pack` writes archives for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Standards {
    /// FMI 2.0: `<out>/<id>.fmu`.
    pub fmi2: bool,
    /// FMI 3.0: `<out>/fmi3/<id>.fmu`.
    pub fmi3: bool,
}

impl Standards {
    /// Both.
    pub const BOTH: Standards = Standards {
        fmi2: true,
        fmi3: true,
    };
}

/// Where the FMI 3.0 archives go: a folder of their own, so that a 3.0 `<id>.fmu` is never
/// taken for the 2.0 one of the same name.
pub fn fmi3_dir(out_dir: &Path) -> PathBuf {
    out_dir.join("fmi3")
}

/// The scenario files whose runs become the closed loops' parameter sets: the demo's
/// first (its flat-ground run is the set each system binds), then the thesis chapters'.
pub fn scenario_suites() -> Vec<(&'static str, &'static str)> {
    twr_studies::scenarios::closed_loop_suites()
}

/// Writes one `.ssp` per plant + controller pair among `packed` (the `.fmu` archives
/// [`pack_registered_with`] wrote) into `out_dir` (see `twr_cosim::ssp`); returns them.
pub fn pack_closed_loops(packed: &[PathBuf], out_dir: &Path) -> Result<Vec<PathBuf>> {
    let archive = |entry: &RegistryEntry| {
        packed
            .iter()
            .find(|p| p.file_stem().is_some_and(|s| s == entry.model_identifier))
    };
    let suites = scenario_suites();
    let part = |p: Part| archive(RegistryEntry::of_part(p));
    let parts = (part(Part::Drive), part(Part::Imu), part(Part::Encoder));
    let mut out = Vec::new();
    for plant in REGISTRY.iter().filter(|e| e.kind == FmuKind::Plant) {
        let Some(plant_fmu) = archive(plant) else {
            continue;
        };
        for controller in REGISTRY.iter().filter(|e| e.kind.is_controller()) {
            let Some(controller_fmu) = archive(controller) else {
                continue;
            };
            out.push(crate::closed_loops::pack_closed_loop(
                plant_fmu,
                controller_fmu,
                &suites,
                out_dir,
            )?);
            if let (Some(drive), Some(imu), Some(encoder)) = parts {
                let fmus = crate::closed_loops::PlatformFmus {
                    plant: plant_fmu,
                    controller: controller_fmu,
                    drive,
                    imu,
                    encoder,
                };
                out.push(crate::closed_loops::pack_platform_loop(
                    fmus, &suites, out_dir,
                )?);
            }
        }
    }
    Ok(out)
}

/// Packs every entry whose library is found in one of `profile_dirs` (first match wins)
/// into `out_dir`; fails when none is built, naming the cargo command that builds them.
pub fn pack_registered(
    entries: &[RegistryEntry],
    profile_dirs: &[PathBuf],
    out_dir: &Path,
) -> Result<PackReport> {
    pack_registered_with(entries, profile_dirs, out_dir, false, Standards::BOTH)
}

/// [`pack_registered`]; with `strip` the libraries of release builds are stripped and
/// their debug information is written beside the archives (`<out_dir>/<id>.so.debug`);
/// debug builds are packed as they are.
pub fn pack_registered_with(
    entries: &[RegistryEntry],
    profile_dirs: &[PathBuf],
    out_dir: &Path,
    strip: bool,
    standards: Standards,
) -> Result<PackReport> {
    if entries.is_empty() {
        bail!("no FMU is registered (tools/registry/src/lib.rs)");
    }
    let mut report = PackReport::default();
    // Every built FMU's artifacts first: each one's documentation wires it to the others.
    let mut built = Vec::new();
    for entry in entries {
        let file = entry.library_file();
        let found = profile_dirs
            .iter()
            .map(|d| d.join(&file))
            .find(|p| p.is_file());
        let artifacts = found
            .as_ref()
            .map(|library| artifacts_of(entry, library))
            .transpose()?;
        built.push((entry, found, artifacts));
    }
    let descriptions = built
        .iter()
        .filter_map(|(_, _, a)| a.as_ref())
        .map(|a| twr_import::ModelDescription::parse(&a.model_description))
        .collect::<Result<Vec<_>, _>>()?;
    let family: Vec<&twr_import::ModelDescription> = descriptions.iter().collect();
    for (entry, found, artifacts) in built {
        let file = entry.library_file();
        match found.zip(artifacts) {
            Some((library, artifacts)) => {
                pack_one(
                    &library,
                    &artifacts,
                    &family,
                    out_dir,
                    strip,
                    standards,
                    &mut report,
                )?;
            }
            None => {
                let searched: Vec<String> = profile_dirs
                    .iter()
                    .map(|d| d.join(&file).display().to_string())
                    .collect();
                report.skipped.push(format!(
                    "{}: not built (no {}); skipped",
                    entry.lib_name,
                    searched.join(" or ")
                ));
            }
        }
    }
    if report.packed.is_empty() && report.packed_fmi3.is_empty() {
        let packages: Vec<String> = entries
            .iter()
            .map(|e| format!("-p {}", e.package()))
            .collect();
        bail!(
            "no FMU library is built:\n  {}\nbuild them with: cargo build --release {} (or twr pack --build)",
            report.skipped.join("\n  "),
            packages.join(" ")
        );
    }
    Ok(report)
}

/// Packs one built library's FMU (FMI 2.0 and, if it exports one, FMI 3.0) into
/// `out_dir`, its documentation wired to the FMUs of `family`.
fn pack_one(
    library: &Path,
    artifacts: &FmuArtifacts,
    family: &[&twr_import::ModelDescription],
    out_dir: &Path,
    strip: bool,
    standards: Standards,
    report: &mut PackReport,
) -> Result<()> {
    let id = &artifacts.model_identifier;
    let md = twr_import::ModelDescription::parse(&artifacts.model_description)?;
    let docs = crate::fmu_docs::documentation(&artifacts.documentation_html, &md, family);
    let work = tempfile::tempdir().context("a temporary directory for packing")?;
    let release = library.components().any(|c| c.as_os_str() == "release");
    let packed = if strip && release {
        std::fs::create_dir_all(out_dir)
            .with_context(|| format!("cannot create {}", out_dir.display()))?;
        let debug = out_dir.join(format!("{id}.so.debug"));
        crate::portable::strip(library, work.path(), &debug)?
    } else {
        None
    };
    let stripped = packed.as_deref().unwrap_or(library);
    if standards.fmi2 {
        report.packed.push(fmu_archive::pack_documented(
            artifacts, stripped, &docs, out_dir,
        )?);
    }
    if standards.fmi3 {
        let fmi3 = twr_import::Fmi2Library::load(library)?
            .model_description_3()
            .with_context(|| {
                format!(
                    "{} does not export twrModelDescription3: not built with twr-fmi3",
                    library.display()
                )
            })?;
        let md3 = twr_import::ModelDescription::parse(&fmi3)?;
        report.packed_fmi3.push(fmu_archive::pack_as(
            fmu_archive::FmiVersion::V3,
            id,
            &fmi3,
            stripped,
            &crate::fmu_docs::for_fmi3(&docs, &md3),
            &fmi3_dir(out_dir),
        )?);
    }
    Ok(())
}

/// Packs the FMU of a library built with the export layers (`twr-fmi2`'s `export_fmi2!`,
/// and `twr-fmi3`'s for FMI 3.0), whatever its model: a model of one's own, such as the
/// repository's example `VanDerPol`, packed as the registered ones are. Its
/// modelIdentifier comes from the description the library exports.
pub fn pack_library(library: &Path, out_dir: &Path, standards: Standards) -> Result<PackReport> {
    let lib = twr_import::Fmi2Library::load(library)?;
    let read = |id: &str| {
        lib.artifacts(id).with_context(|| {
            format!(
                "{} does not export twrModelDescription: not an FMU built with twr-fmi2",
                library.display()
            )
        })
    };
    let md = twr_import::ModelDescription::parse(&read("")?.model_description)?;
    let id = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.clone())
        .context("the exported modelDescription has no <CoSimulation>")?;
    let artifacts = read(&id)?;
    let mut report = PackReport::default();
    pack_one(
        library,
        &artifacts,
        &[&md],
        out_dir,
        false,
        standards,
        &mut report,
    )?;
    Ok(report)
}

/// Builds every registered FMU (and `twr`) when run from a source tree (one line on
/// stderr says what it builds; cargo is quick when all is up to date) and returns the
/// directories that hold the libraries. A release build is portable (cargo-zigbuild,
/// glibc 2.17: [`crate::portable`]) where cargo-zigbuild is found, else plain cargo (with
/// a note: the FMUs then need this machine's glibc).
pub fn build_fmus(target: &Path, profile: &str) -> Result<Vec<PathBuf>> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let release = profile == "release";
    if !workspace.join("Cargo.toml").is_file() {
        return Ok(release_first(target, profile));
    }
    if release && let Some(zig) = crate::portable::zigbuild(&workspace) {
        // The FMUs alone for glibc 2.17 (`twr` runs here: a portable build of it would
        // be one more release compile of all its dependencies, used by nothing).
        crate::portable::build(&workspace, &zig, &build_args(true, false))?;
        // `twr` itself is needed as a native binary.
        run_cargo(&workspace, &["build", "--release", "-p", "twr-tools"])?;
        return Ok(library_dirs_in(&crate::portable::library_dir(target)));
    }
    if release {
        eprintln!(
            "twr: note: cargo-zigbuild not found (pip install ziglang cargo-zigbuild): a plain build, whose FMUs need glibc >= this machine's"
        );
    }
    let args = build_args(release, true);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run_cargo(&workspace, &args)?;
    Ok(twr_import::built::library_dirs(target, &[profile]))
}

/// For a release build from a source tree: makes sure the portable build's tools are there
/// ([`crate::portable::install_zigbuild`]); `Some(reason)` when they could not be had, in
/// one line for the user (the FMUs then need this machine's glibc).
pub fn prepare_portable_build() -> Option<String> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    if !workspace.join("Cargo.toml").is_file() {
        return None;
    }
    // For the messages: the tree's own path, not tools/pack/../..
    let workspace = workspace.canonicalize().unwrap_or(workspace);
    crate::portable::install_zigbuild(&workspace)
        .err()
        .map(|e| format!("{e:#}"))
}

fn run_cargo(workspace: &Path, args: &[&str]) -> Result<()> {
    twr_common::progress!("twr: cargo {} (if out of date)", args.join(" "));
    let status = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
        .current_dir(workspace)
        .args(args)
        .arg("--quiet")
        .status()
        .context("running cargo to build the FMUs")?;
    ensure!(status.success(), "building the FMUs failed");
    Ok(())
}

fn library_dirs_in(dir: &Path) -> Vec<PathBuf> {
    vec![dir.to_path_buf(), dir.join("deps")]
}

/// The library directories of `profile` in `target`; for release the portable build's
/// first when it has been made.
pub fn release_first(target: &Path, profile: &str) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    let portable = crate::portable::library_dir(target);
    if profile == "release" && portable.is_dir() {
        dirs.extend(library_dirs_in(&portable));
    }
    dirs.extend(twr_import::built::library_dirs(target, &[profile]));
    dirs
}

/// [`build_fmus`], then packs them into `<target>/fmu` (release libraries stripped, their
/// debug information beside the archives), which it returns.
pub fn build_and_pack(target: &Path, profile: &str) -> Result<PathBuf> {
    let dirs = build_fmus(target, profile)?;
    let fmu_dir = target.join("fmu");
    pack_registered_with(
        REGISTRY,
        &dirs,
        &fmu_dir,
        profile == "release",
        Standards::BOTH,
    )?;
    Ok(fmu_dir)
}

/// The fuzz crate's files generated from the registry (`tests/fuzz/Cargo.toml` and two
/// `fuzz_targets/<target>.rs` per FMU: its fmi2 and its fmi3 functions), as (path
/// relative to `tests/fuzz`, text). A test keeps the checked-in files equal to these;
/// `TWR_BLESS=1` rewrites them.
pub fn fuzz_crate_files() -> Vec<(String, String)> {
    let mut manifest = String::from(FUZZ_MANIFEST_HEAD);
    manifest.push_str(
        "\n[dependencies]\nlibfuzzer-sys = \"0.4\"\ntwr-fmi-core = { path = \"../../fmu/lib/fmi-core\" }\ntwr-fmi2 = { path = \"../../fmu/lib/fmi2\" }\n\
         twr-fmi3 = { path = \"../../fmu/lib/fmi3\" }\n\
         # The input targets: the importer, the SSP, scenario and law-file readers.\n\
         twr-import = { path = \"../../fmu/lib/import\" }\n\
         twr-common = { path = \"../../tools/common\" }\n\
         twr-cosim = { path = \"../../tools/cosim\" }\n\
         twr-studies = { path = \"../../tools/studies\" }\n\
         twr-verify = { path = \"../../verify\" }\n\
         tempfile = \"3\"\n",
    );
    for e in REGISTRY {
        manifest.push_str(&format!(
            "{} = {{ path = \"../../{}\" }}\n",
            e.package(),
            e.dir()
        ));
    }
    manifest.push_str(FUZZ_MANIFEST_PROFILE);
    let mut files = Vec::new();
    // The plants provide Model Exchange (a test checks the registry against the
    // modelDescriptions).
    let model_exchange = |e: &RegistryEntry| {
        if e.kind == FmuKind::Plant {
            ", model_exchange"
        } else {
            ""
        }
    };
    for e in REGISTRY {
        let target = e.fuzz_target();
        manifest.push_str(&format!(
            "\n[[bin]]\nname = \"{target}\"\npath = \"fuzz_targets/{target}.rs\"\ntest = false\ndoc = false\nbench = false\n"
        ));
        files.push((
            format!("fuzz_targets/{target}.rs"),
            format!(
                "//! Fuzzes the fmi2* functions of {} (generated from the registry: see twr_fuzz).\n#![no_main]\n\ntwr_fuzz::fuzz_fmu!({}{});\n",
                e.model_identifier,
                e.lib_name,
                model_exchange(e)
            ),
        ));
    }
    for e in REGISTRY {
        let target = e.fuzz_target3();
        manifest.push_str(&format!(
            "\n[[bin]]\nname = \"{target}\"\npath = \"fuzz_targets/{target}.rs\"\ntest = false\ndoc = false\nbench = false\n"
        ));
        files.push((
            format!("fuzz_targets/{target}.rs"),
            format!(
                "//! Fuzzes the fmi3* functions of {} (generated from the registry: see twr_fuzz::fmi3).\n#![no_main]\n\ntwr_fuzz::fuzz_fmu3!({}{});\n",
                e.model_identifier,
                e.lib_name,
                model_exchange(e)
            ),
        ));
    }
    for target in INPUT_FUZZ_TARGETS {
        manifest.push_str(&format!(
            "\n[[bin]]\nname = \"{target}\"\npath = \"input_targets/{target}.rs\"\ntest = false\ndoc = false\nbench = false\n"
        ));
    }
    files.insert(0, ("Cargo.toml".to_owned(), manifest));
    files
}

/// The fuzz targets for untrusted input other than the FMUs' C ABI, written by hand in
/// `tests/fuzz/input_targets/`: the modelDescription.xml parser, the archive reader, the
/// scenario-file reader, the SSP readers (.ssd, .ssv, .ssm) and the law-file reader.
pub const INPUT_FUZZ_TARGETS: [&str; 5] = [
    "import_model_description",
    "import_archive",
    "scenario_file",
    "ssp_files",
    "law_file",
];

const FUZZ_MANIFEST_HEAD: &str = r#"# GENERATED from the FMU registry (tools/registry/src/lib.rs) by
# `TWR_BLESS=1 cargo test -p twr-integration-tests --test registry`: do not edit by hand.
#
# cargo-fuzz targets, two per FMU: each links that FMU's rlib and calls its exported
# fmi2* (fmi_<fmu>) or fmi3* (fmi3_<fmu>) functions directly, so the FMU code is
# instrumented (ASan, coverage). Then the input targets of input_targets/ (the importer,
# the scenario, SSP and law-file readers). Not a
# workspace member: it needs the sanitizer flags `cargo fuzz` passes (nightly features:
# RUSTC_BOOTSTRAP=1 on stable).
# Run: RUSTC_BOOTSTRAP=1 cargo fuzz run --fuzz-dir tests/fuzz fmi_plant  (from the root)
[package]
name = "twr-fuzz"
version = "0.0.0"
publish = false
edition = "2024"
license = "MIT OR Apache-2.0"

[package.metadata]
cargo-fuzz = true

[lib]
# The shared drivers: decode an input into a sequence of fmi2 or fmi3 calls.
path = "src/lib.rs"
test = false
doc = false
"#;

const FUZZ_MANIFEST_PROFILE: &str = r#"
# A workspace of its own: the root workspace excludes tests/fuzz.
[workspace]
members = ["."]

[profile.release]
debug = 1
# The FMUs contain panics with catch_unwind at the C boundary: keep unwinding.
panic = "unwind"
"#;
