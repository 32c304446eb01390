//! `twr pack`'s registry: what is packed, what is skipped, and the message when nothing
//! is built.

use twr_import::built_library;
use twr_tools::registry::{REGISTRY, RegistryEntry, pack_registered};

const PLANT: RegistryEntry = RegistryEntry {
    lib_name: "twr_plant",
    model_identifier: "TwrPlant",
};
const FAKE: RegistryEntry = RegistryEntry {
    lib_name: "twr_fake",
    model_identifier: "Fake",
};
const ABSENT: RegistryEntry = RegistryEntry {
    lib_name: "twr_absent",
    model_identifier: "Absent",
};

#[test]
fn the_registry_holds_the_plant() {
    let plant = REGISTRY
        .iter()
        .find(|e| e.lib_name == "twr_plant")
        .expect("TwrPlant is registered");
    assert_eq!(plant.model_identifier, "TwrPlant");
    assert_eq!(plant.package(), "twr-plant");
    assert_eq!(plant.library_file(), "libtwr_plant.so");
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
    let report = pack_registered(&[PLANT, ABSENT], &[release, debug], &out).unwrap();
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
    let err = pack_registered(&[FAKE], &[dir.path().to_path_buf()], dir.path()).unwrap_err();
    assert!(format!("{err:#}").contains("libtwr_fake.so"), "{err:#}");
}

#[test]
fn fails_with_the_build_command_when_nothing_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let err =
        pack_registered(&[FAKE, ABSENT], &[dir.path().join("release")], dir.path()).unwrap_err();
    let text = format!("{err:#}");
    assert!(text.contains("no FMU library is built"), "{text}");
    assert!(
        text.contains("cargo build --release -p twr-fake -p twr-absent"),
        "{text}"
    );
    let err = pack_registered(&[], &[], dir.path()).unwrap_err();
    assert!(format!("{err:#}").contains("no FMU is registered"));
}
