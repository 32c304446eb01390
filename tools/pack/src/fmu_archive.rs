//! Packing a `.fmu` archive from an FMU crate's artifacts (opening one is
//! `twr_import::open`).

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use twr_fmi_core::FmuArtifacts;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

use twr_import::PLATFORM;

/// The licence texts packed with every FMU.
const LICENSES: [(&str, &str); 2] = [
    ("LICENSE-MIT", include_str!("../LICENSE-MIT")),
    ("LICENSE-APACHE", include_str!("../LICENSE-APACHE")),
];

/// When the FMU was generated, reproducibly: `SOURCE_DATE_EPOCH` if set, else the time of
/// the source tree's last commit; `None` if neither is known (then the attribute is left
/// out). Two packs of one commit are byte-identical.
pub fn generation_time() -> Option<String> {
    let epoch: i64 = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(v) => v.trim().parse().ok()?,
        Err(_) => {
            let tree = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
            let out = std::process::Command::new("git")
                .args(["log", "-1", "--format=%ct"])
                .current_dir(tree)
                .output()
                .ok()?;
            String::from_utf8(out.stdout).ok()?.trim().parse().ok()?
        }
    };
    Some(iso_8601(epoch))
}

/// Seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian, UTC).
fn iso_8601(epoch: i64) -> String {
    let (days, secs) = (epoch.div_euclid(86_400), epoch.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// The model description with `generationDateAndTime` (after `generationTool`).
fn with_generation_time(xml: &str, time: Option<&str>) -> String {
    match (time, xml.find("\" variableNamingConvention=")) {
        (Some(t), Some(at)) if !xml.contains("generationDateAndTime=") => {
            format!("{}\" generationDateAndTime=\"{t}{}", &xml[..at], &xml[at..])
        }
        _ => xml.to_owned(),
    }
}

/// [`pack_documented`] with the documentation of the FMU alone (wired to no other FMU).
pub fn pack(artifacts: &FmuArtifacts, library: &Path, out_dir: &Path) -> Result<PathBuf> {
    let md = twr_import::ModelDescription::parse(&artifacts.model_description)?;
    let docs = crate::fmu_docs::documentation(&artifacts.documentation_html, &md, &[&md]);
    pack_documented(artifacts, library, &docs, out_dir)
}

/// The FMI standard an archive is packed for: its model description and the name of
/// its platform folder differ, the binary is the same.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `binaries/linux64/`.
    V2,
    /// FMI 3.0: `binaries/x86_64-linux/`.
    V3,
}

impl FmiVersion {
    /// The platform folder of a Linux x86-64 binary.
    pub fn platform(self) -> &'static str {
        match self {
            FmiVersion::V2 => PLATFORM,
            FmiVersion::V3 => twr_import::PLATFORM_3,
        }
    }
}

/// Writes `out_dir/<modelIdentifier>.fmu` (deflate): `modelDescription.xml` (with a
/// reproducible `generationDateAndTime`), `binaries/linux64/<id>.so` (a copy of
/// `library`), `documentation/` (`docs`, see [`crate::fmu_docs`]) and the licence texts.
/// The archive is written beside its destination and renamed into place.
pub fn pack_documented(
    artifacts: &FmuArtifacts,
    library: &Path,
    docs: &crate::fmu_docs::Documentation,
    out_dir: &Path,
) -> Result<PathBuf> {
    pack_as(
        FmiVersion::V2,
        &artifacts.model_identifier,
        &artifacts.model_description,
        library,
        docs,
        out_dir,
    )
}

/// [`pack_documented`] for the standard `version` with its `model_description`
/// (`binaries/x86_64-linux/<id>.so` for FMI 3.0).
pub fn pack_as(
    version: FmiVersion,
    id: &str,
    model_description: &str,
    library: &Path,
    docs: &crate::fmu_docs::Documentation,
    out_dir: &Path,
) -> Result<PathBuf> {
    let model_description = with_generation_time(model_description, generation_time().as_deref());
    let platform = version.platform();
    let binary = fs::read(library)
        .with_context(|| format!("cannot read the shared library {}", library.display()))?;
    fs::create_dir_all(out_dir).with_context(|| format!("cannot create {}", out_dir.display()))?;
    let destination = out_dir.join(format!("{id}.fmu"));
    let partial = out_dir.join(format!(".{id}.fmu.partial"));

    write_zip(&partial, &destination, |zip| {
        let text = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(0o644);
        let executable = text.unix_permissions(0o755);
        zip.start_file("modelDescription.xml", text)?;
        zip.write_all(model_description.as_bytes())?;
        zip.start_file(format!("binaries/{platform}/{id}.so"), executable)?;
        zip.write_all(&binary)?;
        zip.start_file("documentation/index.html", text)?;
        zip.write_all(docs.index.as_bytes())?;
        for (name, body) in &docs.files {
            zip.start_file(format!("documentation/{name}"), text)?;
            zip.write_all(body.as_bytes())?;
        }
        // The licence the modelDescription declares (MIT OR Apache-2.0), with the binary.
        for (name, body) in LICENSES {
            zip.start_file(format!("documentation/licenses/{name}.txt"), text)?;
            zip.write_all(body.as_bytes())?;
        }
        Ok(())
    })?;
    Ok(destination)
}

/// Writes a zip archive to `partial` with `fill` and renames it to `destination`, so that
/// `destination` appears only complete; on an error `partial` is removed.
pub fn write_zip(
    partial: &Path,
    destination: &Path,
    fill: impl FnOnce(&mut ZipWriter<io::BufWriter<File>>) -> Result<()>,
) -> Result<()> {
    let write = || -> Result<()> {
        let mut zip = ZipWriter::new(io::BufWriter::new(File::create(partial)?));
        fill(&mut zip)?;
        zip.finish()?.flush()?;
        Ok(())
    };
    if let Err(e) = write() {
        let _ = fs::remove_file(partial);
        return Err(e.context(format!("cannot write {}", partial.display())));
    }
    fs::rename(partial, destination)
        .with_context(|| format!("cannot move the archive to {}", destination.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_iso_8601_utc() {
        assert_eq!(iso_8601(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso_8601(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(iso_8601(1_797_428_096), "2026-12-16T13:34:56Z");
        let xml = r#"<fmiModelDescription generationTool="t" variableNamingConvention="flat">"#;
        assert_eq!(
            with_generation_time(xml, Some("2026-12-16T12:54:56Z")),
            r#"<fmiModelDescription generationTool="t" generationDateAndTime="2026-12-16T12:54:56Z" variableNamingConvention="flat">"#
        );
        assert_eq!(with_generation_time(xml, None), xml);
    }
}
