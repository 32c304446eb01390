//! The `.fmu` archive: pack one from an FMU crate's artifacts, open one for simulation.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use twr_fmi2::FmuArtifacts;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

use crate::modeldescription::ModelDescription;

/// The platform directory of our binaries inside an FMU.
pub const PLATFORM: &str = "linux64";

/// Writes `out_dir/<modelIdentifier>.fmu` (deflate): `modelDescription.xml`,
/// `binaries/linux64/<id>.so` (a copy of `library`) and `documentation/index.html`.
/// The archive is written beside its destination and renamed into place.
pub fn pack(artifacts: &FmuArtifacts, library: &Path, out_dir: &Path) -> Result<PathBuf> {
    let id = artifacts.model_identifier.as_str();
    let binary = fs::read(library)
        .with_context(|| format!("cannot read the shared library {}", library.display()))?;
    fs::create_dir_all(out_dir).with_context(|| format!("cannot create {}", out_dir.display()))?;
    let destination = out_dir.join(format!("{id}.fmu"));
    let partial = out_dir.join(format!(".{id}.fmu.partial"));

    let write = || -> Result<()> {
        let mut zip = ZipWriter::new(io::BufWriter::new(File::create(&partial)?));
        let text = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(0o644);
        let executable = text.unix_permissions(0o755);
        zip.start_file("modelDescription.xml", text)?;
        zip.write_all(artifacts.model_description.as_bytes())?;
        zip.start_file(format!("binaries/{PLATFORM}/{id}.so"), executable)?;
        zip.write_all(&binary)?;
        zip.start_file("documentation/index.html", text)?;
        zip.write_all(artifacts.documentation_html.as_bytes())?;
        zip.finish()?.flush()?;
        Ok(())
    };
    if let Err(e) = write() {
        let _ = fs::remove_file(&partial);
        return Err(e.context(format!("cannot write {}", partial.display())));
    }
    fs::rename(&partial, &destination)
        .with_context(|| format!("cannot move the archive to {}", destination.display()))?;
    Ok(destination)
}

/// An FMU unpacked for simulation (into a temporary directory, removed on drop).
#[derive(Debug)]
pub struct OpenedFmu {
    /// The unpacked root (holds `modelDescription.xml`).
    pub root: PathBuf,
    /// The parsed model description.
    pub model_description: ModelDescription,
    /// `binaries/linux64/<modelIdentifier>.so` of the Co-Simulation interface.
    pub library_path: PathBuf,
    /// The `file:///…/resources` URI for `fmi2Instantiate` (the directory exists).
    pub resource_uri: String,
    _tempdir: Option<tempfile::TempDir>,
}

/// Unpacks an `.fmu` (or takes an already unpacked directory), parses its model
/// description and locates its Co-Simulation library.
pub fn open(fmu_path: &Path) -> Result<OpenedFmu> {
    let (root, tempdir) = if fmu_path.is_dir() {
        (fmu_path.to_path_buf(), None)
    } else {
        let tempdir = tempfile::Builder::new()
            .prefix("twr-fmu-")
            .tempdir()
            .context("cannot create a temporary directory")?;
        let file =
            File::open(fmu_path).with_context(|| format!("cannot open {}", fmu_path.display()))?;
        let mut archive = ZipArchive::new(io::BufReader::new(file))
            .with_context(|| format!("{} is not a zip archive", fmu_path.display()))?;
        archive
            .extract(tempdir.path())
            .with_context(|| format!("cannot unpack {}", fmu_path.display()))?;
        (tempdir.path().to_path_buf(), Some(tempdir))
    };
    let model_description = ModelDescription::from_file(&root.join("modelDescription.xml"))
        .with_context(|| format!("in {}", fmu_path.display()))?;
    let id = model_description.model_identifier()?;
    let library_path = root
        .join("binaries")
        .join(PLATFORM)
        .join(format!("{id}.so"));
    if !library_path.is_file() {
        bail!(
            "{} has no binaries/{PLATFORM}/{id}.so (found: {})",
            fmu_path.display(),
            list_binaries(&root)
        );
    }
    let resources = root.join("resources");
    fs::create_dir_all(&resources)
        .with_context(|| format!("cannot create {}", resources.display()))?;
    let absolute = fs::canonicalize(&resources)?;
    let resource_uri = file_uri(&absolute);
    Ok(OpenedFmu {
        root,
        model_description,
        library_path,
        resource_uri,
        _tempdir: tempdir,
    })
}

fn list_binaries(root: &Path) -> String {
    let mut found = Vec::new();
    if let Ok(platforms) = fs::read_dir(root.join("binaries")) {
        for platform in platforms.flatten() {
            if let Ok(files) = fs::read_dir(platform.path()) {
                for file in files.flatten() {
                    found.push(format!(
                        "binaries/{}/{}",
                        platform.file_name().to_string_lossy(),
                        file.file_name().to_string_lossy()
                    ));
                }
            }
        }
    }
    if found.is_empty() {
        "no binaries".to_owned()
    } else {
        found.sort();
        found.join(", ")
    }
}

/// `file:///…` for an absolute path, percent-encoding all but unreserved characters and `/`.
pub fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for &byte in path.as_os_str().as_encoded_bytes() {
        if byte.is_ascii_alphanumeric() || b"/-._~".contains(&byte) {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}
