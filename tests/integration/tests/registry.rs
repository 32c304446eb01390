//! The FMU registry is the one list: every FMU crate of the workspace is in it, its
//! description is the FMU's own, the fuzz crate is generated from it; and `twr pack`'s
//! behaviour: what is packed, what is skipped, the message when nothing is built.

use std::path::Path;

use twr_import::built_library;
use twr_pack::registry::{FmuKind, REGISTRY, RegistryEntry, fuzz_crate_files, pack_registered};

fn entry(model_identifier: &'static str, lib_name: &'static str) -> RegistryEntry {
    RegistryEntry {
        model_identifier,
        lib_name,
        kind: FmuKind::Controller(twr_pack::registry::ControlLaw::Baseline),
        description: "",
        crosscheck_outputs: &[],
    }
}

fn workspace() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Every crate under `fmu/adapters/` (the FMU crates: cdylibs) is registered, and every
/// entry is such a crate.
#[test]
fn every_fmu_crate_of_the_workspace_is_registered() {
    let root = workspace();
    let manifest: toml::Table = std::fs::read_to_string(root.join("Cargo.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let members = manifest["workspace"]["members"].as_array().unwrap();
    assert!(
        members.iter().any(|m| m.as_str() == Some("fmu/adapters/*")),
        "the workspace takes every crate of fmu/adapters/: {members:?}"
    );
    let mut found = Vec::new();
    for dir in std::fs::read_dir(root.join("fmu/adapters")).unwrap() {
        let dir = dir.unwrap().path();
        let crate_manifest: toml::Table = std::fs::read_to_string(dir.join("Cargo.toml"))
            .unwrap()
            .parse()
            .unwrap();
        let name = crate_manifest["package"]["name"]
            .as_str()
            .unwrap()
            .to_owned();
        let cdylib = crate_manifest["lib"]["crate-type"]
            .as_array()
            .is_some_and(|t| t.iter().any(|t| t.as_str() == Some("cdylib")));
        assert!(cdylib, "{name} is not a cdylib");
        let registered = REGISTRY.iter().find(|e| e.package() == name);
        let e = registered.unwrap_or_else(|| {
            panic!(
                "{name} ({}) is missing from tools/registry/src/lib.rs",
                dir.display()
            )
        });
        assert_eq!(
            root.join(e.dir()).canonicalize().unwrap(),
            dir.canonicalize().unwrap()
        );
        found.push(name);
    }
    for e in REGISTRY {
        assert!(
            found.contains(&e.package()),
            "{} is registered but fmu/adapters has no such crate",
            e.model_identifier
        );
    }
}

/// `twr list` says what the FMU itself says of itself.
#[test]
fn descriptions_are_the_fmus_own() {
    for e in REGISTRY {
        let library = built_library(e.lib_name)
            .unwrap_or_else(|| panic!("build the FMUs first: cargo build -p {}", e.package()));
        let md = twr_import::Fmi2Library::load(&library)
            .unwrap()
            .artifacts(e.model_identifier)
            .expect("built with twr-fmi2")
            .model_description;
        let md = twr_import::ModelDescription::parse(&md).unwrap();
        assert_eq!(
            md.description.as_deref(),
            Some(e.description),
            "{}",
            e.model_identifier
        );
        assert_eq!(md.model_identifier().unwrap(), e.model_identifier);
    }
}

/// The fuzz crate's manifest and targets are what the registry generates.
#[test]
fn the_fuzz_crate_follows_the_registry() {
    let dir = workspace().join("tests/fuzz");
    let mut stale = Vec::new();
    for (path, text) in fuzz_crate_files() {
        let path = dir.join(path);
        if std::env::var_os("TWR_BLESS").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        if std::fs::read_to_string(&path).unwrap_or_default() != text {
            stale.push(path.display().to_string());
        }
    }
    let expected: Vec<String> = REGISTRY
        .iter()
        .flat_map(|e| [e.fuzz_target(), e.fuzz_target3()])
        .map(|t| format!("{t}.rs"))
        .collect();
    for file in std::fs::read_dir(dir.join("fuzz_targets")).unwrap() {
        let name = file.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            expected.contains(&name),
            "tests/fuzz/fuzz_targets/{name} is no registered FMU's"
        );
    }
    assert!(
        stale.is_empty(),
        "{stale:?} differ from the registry: run `TWR_BLESS=1 cargo test -p twr-integration-tests --test registry` and commit"
    );
}

#[test]
fn the_registry_holds_the_plant() {
    let plant = RegistryEntry::find("TwrPlant").expect("TwrPlant is registered");
    assert_eq!(plant.kind, FmuKind::Plant);
    assert_eq!(plant.package(), "twr-plant");
    assert_eq!(plant.library_file(), "libtwr_plant.so");
    assert_eq!(plant.dir(), "fmu/adapters/plant");
    assert_eq!(plant.fuzz_target(), "fmi_plant");
    assert_eq!(plant.fuzz_target3(), "fmi3_plant");
    let tsv = twr_pack::registry::list(true);
    assert_eq!(tsv.lines().count(), REGISTRY.len());
    assert!(
        tsv.starts_with("TwrPlant\ttwr-plant\ttwr_plant\tplant\t"),
        "{tsv}"
    );
}

#[test]
fn packs_what_is_built_and_notes_what_is_not() {
    let built = built_library("twr_plant").expect("build the FMUs first: cargo build -p twr-plant");
    let dir = tempfile::tempdir().unwrap();
    let release = dir.path().join("release");
    let debug = dir.path().join("debug");
    std::fs::create_dir_all(&release).unwrap();
    std::fs::create_dir_all(&debug).unwrap();
    std::fs::copy(&built, debug.join("libtwr_plant.so")).unwrap();
    let out = dir.path().join("fmu");
    let plant = *RegistryEntry::find("TwrPlant").unwrap();
    let absent = entry("Absent", "twr_absent");
    let report = pack_registered(&[plant, absent], &[release, debug], &out).unwrap();
    assert_eq!(report.packed, [out.join("TwrPlant.fmu")]);
    assert_eq!(report.skipped.len(), 1);
    assert!(
        report.skipped[0].starts_with("twr_absent: not built"),
        "{:?}",
        report.skipped
    );
    let opened = twr_import::open(&out.join("TwrPlant.fmu")).unwrap();
    assert_eq!(
        std::fs::read(&opened.library_path).unwrap(),
        std::fs::read(&built).unwrap()
    );
    // The archive's modelDescription is the one the binary carries.
    assert_eq!(
        opened.model_description.model_identifier().unwrap(),
        "TwrPlant"
    );
}

#[test]
fn a_library_not_built_with_twr_fmi2_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("libtwr_fake.so"), b"not a library").unwrap();
    let fake = entry("Fake", "twr_fake");
    let err = pack_registered(&[fake], &[dir.path().to_path_buf()], dir.path()).unwrap_err();
    assert!(format!("{err:#}").contains("libtwr_fake.so"), "{err:#}");
}

#[test]
fn fails_with_the_build_command_when_nothing_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let (fake, absent) = (entry("Fake", "twr_fake"), entry("Absent", "twr_absent"));
    let err =
        pack_registered(&[fake, absent], &[dir.path().join("release")], dir.path()).unwrap_err();
    let text = format!("{err:#}");
    assert!(text.contains("no FMU library is built"), "{text}");
    assert!(
        text.contains("cargo build --release -p twr-fake -p twr-absent"),
        "{text}"
    );
    let err = pack_registered(&[], &[], dir.path()).unwrap_err();
    assert!(format!("{err:#}").contains("no FMU is registered"));
}
