//! The FMUs `twr pack` knows: one entry per FMU crate (a cdylib with an `artifacts()`).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use twr_fmi2::FmuArtifacts;

use crate::fmu_archive;

/// One FMU crate.
#[derive(Clone, Copy, Debug)]
pub struct RegistryEntry {
    /// The crate's library name: cargo builds `lib<lib_name>.so`.
    pub lib_name: &'static str,
    /// The FMU's modelIdentifier.
    pub model_identifier: &'static str,
}

impl RegistryEntry {
    /// The cargo package name (`twr_plant` → `twr-plant`).
    pub fn package(&self) -> String {
        self.lib_name.replace('_', "-")
    }

    /// The file cargo builds.
    pub fn library_file(&self) -> String {
        format!("lib{}.so", self.lib_name)
    }
}

/// Every FMU of the workspace.
pub const REGISTRY: &[RegistryEntry] = &[
    RegistryEntry {
        lib_name: "twr_plant",
        model_identifier: "TwrPlant",
    },
    RegistryEntry {
        lib_name: "twr_baseline",
        model_identifier: "TwrBaseline",
    },
    RegistryEntry {
        lib_name: "twr_gain_scheduled",
        model_identifier: "TwrGainScheduled",
    },
    RegistryEntry {
        lib_name: "twr_lfbc",
        model_identifier: "TwrLfbc",
    },
    RegistryEntry {
        lib_name: "twr_pd",
        model_identifier: "TwrPd",
    },
];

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
}

/// Packs every entry whose library is found in one of `profile_dirs` (first match wins)
/// into `out_dir`; fails when none is built, naming the cargo command that builds them.
pub fn pack_registered(
    entries: &[RegistryEntry],
    profile_dirs: &[PathBuf],
    out_dir: &Path,
) -> Result<PackReport> {
    if entries.is_empty() {
        bail!("no FMU is registered (tools/src/registry.rs)");
    }
    let mut report = PackReport::default();
    for entry in entries {
        let file = entry.library_file();
        let found = profile_dirs
            .iter()
            .map(|d| d.join(&file))
            .find(|p| p.is_file());
        match found {
            Some(library) => {
                let artifacts = artifacts_of(entry, &library)?;
                report
                    .packed
                    .push(fmu_archive::pack(&artifacts, &library, out_dir)?);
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
    if report.packed.is_empty() {
        let packages: Vec<String> = entries
            .iter()
            .map(|e| format!("-p {}", e.package()))
            .collect();
        bail!(
            "no FMU library is built:\n  {}\nbuild them with: cargo build --release {}",
            report.skipped.join("\n  "),
            packages.join(" ")
        );
    }
    Ok(report)
}
