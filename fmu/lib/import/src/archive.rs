//! Opening a `.fmu` archive for simulation: unpacked into a temporary directory, its
//! model description parsed and its Co-Simulation library located.

use std::fs::{self, File};
use std::io;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use zip::ZipArchive;

use crate::model_description::ModelDescription;

/// The platform directory of our binaries inside an FMU.
pub const PLATFORM: &str = "linux64";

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
