//! Packing a `.fmu` archive from an FMU crate's artifacts (opening one is
//! `twr_import::open`).

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use twr_fmi2::FmuArtifacts;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

use twr_import::PLATFORM;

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
