//! `.fmu` packing and opening: archive layout, compression, resources URI, errors.

use std::io::Read;
use std::os::unix::fs::PermissionsExt;

use twr_fmi_core::FmuArtifacts;
use twr_import::file_uri;
use zip::{CompressionMethod, ZipArchive};

fn artifacts() -> FmuArtifacts {
    FmuArtifacts {
        model_identifier: "Fake".to_owned(),
        model_description: r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Fake" guid="{0}">
  <CoSimulation modelIdentifier="Fake"/>
  <ModelVariables/>
  <ModelStructure/>
</fmiModelDescription>
"#
        .to_owned(),
        documentation_html: "<html><body>Fake</body></html>\n".to_owned(),
    }
}

/// A stand-in for the shared library: a real ELF (the importer checks one before
/// any dlopen) that is never loaded here; only the archive structure is tested.
fn fake_library(dir: &std::path::Path) -> std::path::PathBuf {
    let built =
        twr_import::built_library("twr_pd").expect("build the FMUs first: cargo build -p twr-pd");
    let path = dir.join("libfake.so");
    std::fs::copy(built, &path).unwrap();
    path
}

fn entry(archive: &mut ZipArchive<std::fs::File>, name: &str) -> (Vec<u8>, CompressionMethod, u32) {
    let mut file = archive.by_name(name).unwrap();
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes).unwrap();
    (bytes, file.compression(), file.unix_mode().unwrap())
}

#[test]
fn pack_writes_the_entries_deflated() {
    let work = tempfile::tempdir().unwrap();
    let library = fake_library(work.path());
    let out = work.path().join("out/fmu");
    let path = twr_pack::pack(&artifacts(), &library, &out).unwrap();
    assert_eq!(path, out.join("Fake.fmu"));

    let mut archive = ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let mut names: Vec<&str> = archive.file_names().collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "binaries/linux64/Fake.so",
            "documentation/index.html",
            "documentation/licenses/LICENSE-APACHE.txt",
            "documentation/licenses/LICENSE-MIT.txt",
            "documentation/model.html",
            "documentation/robot.svg",
            "modelDescription.xml"
        ]
    );
    let (mit, _, _) = entry(&mut archive, "documentation/licenses/LICENSE-MIT.txt");
    assert!(
        String::from_utf8(mit)
            .unwrap()
            .starts_with("Copyright (c) 2026 the twr-fmi developers")
    );
    let (xml, method, _) = entry(&mut archive, "modelDescription.xml");
    assert_eq!(xml, artifacts().model_description.as_bytes());
    assert_eq!(method, CompressionMethod::Deflated);
    let (so, _, mode) = entry(&mut archive, "binaries/linux64/Fake.so");
    assert_eq!(so, std::fs::read(&library).unwrap());
    assert_eq!(mode & 0o777, 0o755);
    let (html, _, mode) = entry(&mut archive, "documentation/index.html");
    // The FMU's own page, with the figure, wiring, example and model link inserted
    // before its end (tools/pack/src/fmu_docs.rs).
    let html = String::from_utf8(html).unwrap();
    assert!(html.starts_with("<html><body>Fake"), "{html}");
    assert!(html.ends_with("</body></html>\n"), "{html}");
    for part in [
        "<img src=\"robot.svg\"",
        "Closed loop",
        "fmpy-example",
        "model.html",
    ] {
        assert!(html.contains(part), "{part} missing: {html}");
    }
    assert_eq!(mode & 0o777, 0o644);
    // No partial file left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert_eq!(leftovers.len(), 1);
}

/// The generation time is the commit's (or SOURCE_DATE_EPOCH's), inserted as an
/// attribute of fmiModelDescription; a description without the anchor is kept as is.
#[test]
fn the_generation_time_is_reproducible() {
    let work = tempfile::tempdir().unwrap();
    let library = fake_library(work.path());
    let mut a = artifacts();
    a.model_description = a.model_description.replace(
        r#"guid="{0}">"#,
        r#"guid="{0}" variableNamingConvention="flat">"#,
    );
    let path = twr_pack::pack(&a, &library, work.path()).unwrap();
    let mut archive = ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let xml = String::from_utf8(entry(&mut archive, "modelDescription.xml").0).unwrap();
    match twr_pack::fmu_archive::generation_time() {
        Some(t) => {
            assert_eq!(t.len(), 20, "{t}");
            assert!(
                xml.contains(&format!(
                    r#"generationDateAndTime="{t}" variableNamingConvention"#
                )),
                "{xml}"
            );
        }
        None => assert!(!xml.contains("generationDateAndTime"), "{xml}"),
    }
}

#[test]
fn packing_twice_gives_identical_archives() {
    let work = tempfile::tempdir().unwrap();
    let library = fake_library(work.path());
    let first = twr_pack::pack(&artifacts(), &library, work.path()).unwrap();
    let bytes = std::fs::read(&first).unwrap();
    let second = twr_pack::pack(&artifacts(), &library, work.path()).unwrap();
    assert_eq!(first, second);
    assert_eq!(std::fs::read(&second).unwrap(), bytes);
}

#[test]
fn open_round_trips_and_cleans_up() {
    let work = tempfile::tempdir().unwrap();
    let library = fake_library(work.path());
    let path = twr_pack::pack(&artifacts(), &library, work.path()).unwrap();
    let opened = twr_import::open(&path).unwrap();
    assert_eq!(opened.model_description.model_name, "Fake");
    assert_eq!(opened.model_description.guid, "{0}");
    assert_eq!(
        opened.library_path,
        opened.root.join("binaries/linux64/Fake.so")
    );
    assert_eq!(
        std::fs::read(&opened.library_path).unwrap(),
        std::fs::read(&library).unwrap()
    );
    let mode = std::fs::metadata(&opened.library_path)
        .unwrap()
        .permissions()
        .mode();
    assert_eq!(
        mode & 0o111,
        0o111,
        "the library is executable once unpacked"
    );
    let resources = opened.root.join("resources");
    assert!(resources.is_dir());
    let canonical = std::fs::canonicalize(&resources).unwrap();
    assert_eq!(
        opened.resource_uri,
        format!("file://{}", canonical.display())
    );
    assert!(opened.resource_uri.starts_with("file:///"));
    let root = opened.root.clone();
    drop(opened);
    assert!(!root.exists(), "the temporary directory is removed");

    // An unpacked directory opens in place.
    let dir = work.path().join("unpacked");
    ZipArchive::new(std::fs::File::open(&path).unwrap())
        .unwrap()
        .extract(&dir)
        .unwrap();
    let opened = twr_import::open(&dir).unwrap();
    assert_eq!(opened.root, dir);
    drop(opened);
    assert!(dir.exists());
}

#[test]
fn errors_name_the_file_and_the_problem() {
    let work = tempfile::tempdir().unwrap();
    let err =
        twr_pack::pack(&artifacts(), &work.path().join("missing.so"), work.path()).unwrap_err();
    assert!(
        format!("{err:#}").contains("cannot read the shared library"),
        "{err:#}"
    );

    let not_zip = work.path().join("bad.fmu");
    std::fs::write(&not_zip, "hello").unwrap();
    let err = twr_import::open(&not_zip).unwrap_err();
    assert!(format!("{err:#}").contains("not a zip archive"), "{err:#}");

    // An archive whose binary is for another identifier.
    let mut other = artifacts();
    other.model_description = other.model_description.replace(
        r#"<CoSimulation modelIdentifier="Fake"/>"#,
        r#"<CoSimulation modelIdentifier="Other"/>"#,
    );
    let library = fake_library(work.path());
    let path = twr_pack::pack(&other, &library, work.path()).unwrap();
    let err = twr_import::open(&path).unwrap_err();
    let text = format!("{err:#}");
    assert!(text.contains("has no binaries/linux64/Other.so"), "{text}");
    assert!(text.contains("found: binaries/linux64/Fake.so"), "{text}");
}

#[test]
fn file_uris_percent_encode() {
    assert_eq!(
        file_uri(std::path::Path::new("/tmp/a b/r%s/ü")),
        "file:///tmp/a%20b/r%25s/%C3%BC"
    );
}
