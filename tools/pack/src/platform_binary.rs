//! Binaries for other platforms, built elsewhere and added to a packed FMU
//! (`twr pack --add-binary PLATFORM=FILE`). Windows and macOS libraries cannot be built
//! on this machine (no Rust standard library for those targets), so a team that builds
//! them on such a machine adds them here; each is checked before it goes in: the
//! platform folder is one the FMI 2.0 standard names, the file is a shared library of
//! that platform (format, word size), it is named after the FMU's model identifier, and
//! it exports every function the FMU's modelDescription promises.

use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use object::read::macho::{FatArch, MachOFatFile32, MachOFatFile64};
use object::{Architecture, BinaryFormat, FileKind, Object, ObjectKind};
use twr_import::{Fmi2Functions, Fmi2MeFunctions};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive};

/// One platform folder of FMI 2.0 (section 2.1: `binaries/<platform>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The folder name, e.g. `win64`.
    pub name: &'static str,
    /// The shared library's file extension there.
    pub extension: &'static str,
    format: BinaryFormat,
    /// The architectures a library of this folder may be built for.
    architectures: &'static [Architecture],
}

/// The six platform folders FMI 2.0 defines. (`darwin64` holds x86_64 or arm64
/// libraries, or a universal library of both.)
pub const PLATFORMS: [Platform; 6] = [
    Platform {
        name: "win32",
        extension: "dll",
        format: BinaryFormat::Pe,
        architectures: &[Architecture::I386],
    },
    Platform {
        name: "win64",
        extension: "dll",
        format: BinaryFormat::Pe,
        architectures: &[Architecture::X86_64],
    },
    Platform {
        name: "linux32",
        extension: "so",
        format: BinaryFormat::Elf,
        architectures: &[Architecture::I386],
    },
    Platform {
        name: "linux64",
        extension: "so",
        format: BinaryFormat::Elf,
        architectures: &[Architecture::X86_64],
    },
    Platform {
        name: "darwin32",
        extension: "dylib",
        format: BinaryFormat::MachO,
        architectures: &[Architecture::I386],
    },
    Platform {
        name: "darwin64",
        extension: "dylib",
        format: BinaryFormat::MachO,
        architectures: &[Architecture::X86_64, Architecture::Aarch64],
    },
];

impl Platform {
    /// The platform of a folder name, or an error listing the valid ones.
    pub fn named(name: &str) -> Result<Platform> {
        PLATFORMS
            .iter()
            .find(|p| p.name == name)
            .copied()
            .with_context(|| {
                let names: Vec<&str> = PLATFORMS.iter().map(|p| p.name).collect();
                format!(
                    "`{name}` is not a platform folder of FMI 2.0 (one of: {})",
                    names.join(", ")
                )
            })
    }
}

/// A `--add-binary PLATFORM=FILE` argument.
#[derive(Clone, Debug)]
pub struct ForeignBinary {
    /// The platform folder it goes into.
    pub platform: Platform,
    /// The library, named `<modelIdentifier>.<extension>`.
    pub file: PathBuf,
}

impl ForeignBinary {
    /// Parses `PLATFORM=FILE`.
    pub fn parse(arg: &str) -> Result<ForeignBinary> {
        let (platform, file) = arg
            .split_once('=')
            .with_context(|| format!("`{arg}`: expected PLATFORM=FILE, e.g. win64=TwrPlant.dll"))?;
        Ok(ForeignBinary {
            platform: Platform::named(platform.trim())?,
            file: PathBuf::from(file),
        })
    }

    /// The model identifier the file is named after (`TwrPlant.dll` → `TwrPlant`).
    pub fn model_identifier(&self) -> Result<&str> {
        let name = self
            .file
            .file_name()
            .and_then(|n| n.to_str())
            .with_context(|| format!("{}: not a file name", self.file.display()))?;
        let extension = self.platform.extension;
        name.strip_suffix(&format!(".{extension}"))
            .filter(|id| !id.is_empty())
            .with_context(|| {
                format!(
                    "{}: a {} library is named <modelIdentifier>.{extension}",
                    self.file.display(),
                    self.platform.name
                )
            })
    }
}

/// The exported function names of a shared library of `platform`, after checking its
/// format and architecture (for a universal Mach-O library: of every architecture it
/// holds, each of which must export them).
fn exports_of(platform: Platform, data: &[u8]) -> Result<Vec<Vec<String>>> {
    let slices: Vec<&[u8]> = match FileKind::parse(data).context("not an object file")? {
        FileKind::MachOFat32 => MachOFatFile32::parse(data)?
            .arches()
            .iter()
            .map(|a| a.data(data))
            .collect::<Result<_, _>>()?,
        FileKind::MachOFat64 => MachOFatFile64::parse(data)?
            .arches()
            .iter()
            .map(|a| a.data(data))
            .collect::<Result<_, _>>()?,
        _ => vec![data],
    };
    slices
        .into_iter()
        .map(|slice| {
            let file = object::File::parse(slice).context("not a shared library")?;
            ensure!(
                file.format() == platform.format,
                "a {:?} file, but {} needs a {:?} shared library",
                file.format(),
                platform.name,
                platform.format
            );
            ensure!(
                platform.architectures.contains(&file.architecture()),
                "built for {:?}, but {} holds {:?}",
                file.architecture(),
                platform.name,
                platform.architectures
            );
            ensure!(
                file.kind() == ObjectKind::Dynamic,
                "a {:?} file, not a shared library",
                file.kind()
            );
            file.exports()?
                .map(|e| {
                    let export = e?;
                    let name = export.name();
                    let name =
                        String::from_utf8_lossy(name.name().unwrap_or_default()).into_owned();
                    // Mach-O prefixes C names with an underscore.
                    Ok(match platform.format {
                        BinaryFormat::MachO => name.strip_prefix('_').unwrap_or(&name).to_owned(),
                        _ => name,
                    })
                })
                .collect()
        })
        .collect()
}

/// Checks `binary` for an FMU with `model_description` (its XML): named after the model
/// identifier, a library of its platform, exporting every common and Co-Simulation
/// function (and the Model Exchange ones when the FMU declares Model Exchange).
pub fn validate(binary: &ForeignBinary, model_description: &str) -> Result<Vec<u8>> {
    let md = twr_import::ModelDescription::parse(model_description)?;
    let id = binary.model_identifier()?;
    // Every FMU of this toolkit is a Co-Simulation FMU (the plant also Model Exchange,
    // under the same identifier).
    let co_simulation = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.as_str())
        .context("the FMU declares no Co-Simulation interface")?;
    ensure!(
        id == co_simulation,
        "{}: named for `{id}`, but the FMU's model identifier is `{co_simulation}`",
        binary.file.display(),
    );
    let data =
        fs::read(&binary.file).with_context(|| format!("cannot read {}", binary.file.display()))?;
    let mut required: Vec<&str> = Fmi2Functions::SYMBOLS.to_vec();
    if md.model_exchange_identifier.as_deref() == Some(id) {
        required.extend(Fmi2MeFunctions::SYMBOLS);
    }
    let all_exports = exports_of(binary.platform, &data)
        .with_context(|| format!("{} as {}", binary.file.display(), binary.platform.name))?;
    for exports in all_exports {
        let missing: Vec<&str> = required
            .iter()
            .filter(|f| !exports.iter().any(|e| e == *f))
            .copied()
            .collect();
        if !missing.is_empty() {
            bail!(
                "{}: does not export {} of the FMI 2.0 functions {} needs: {}",
                binary.file.display(),
                missing.len(),
                id,
                missing.join(", ")
            );
        }
    }
    Ok(data)
}

/// Adds `binaries` (each validated against the archive's modelDescription) to the packed
/// FMU `fmu`, rewriting it in place (through a partial file renamed over it). A platform
/// the archive already has a binary for is refused.
pub fn add_to_archive(fmu: &Path, binaries: &[&ForeignBinary]) -> Result<()> {
    let mut archive = ZipArchive::new(fs::File::open(fmu)?)
        .with_context(|| format!("{}: not a zip archive", fmu.display()))?;
    let mut model_description = String::new();
    archive
        .by_name("modelDescription.xml")
        .with_context(|| format!("{}: no modelDescription.xml", fmu.display()))?
        .read_to_string(&mut model_description)?;
    let mut added = Vec::new();
    for binary in binaries {
        let data = validate(binary, &model_description)?;
        let entry = format!(
            "binaries/{}/{}",
            binary.platform.name,
            binary
                .file
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
        );
        let folder = format!("binaries/{}/", binary.platform.name);
        ensure!(
            !archive.file_names().any(|n| n.starts_with(&folder))
                && !added
                    .iter()
                    .any(|(e, _): &(String, _)| e.starts_with(&folder)),
            "{}: already has a {} binary",
            fmu.display(),
            binary.platform.name
        );
        added.push((entry, data));
    }
    let partial = fmu.with_extension("fmu.partial");
    crate::fmu_archive::write_zip(&partial, fmu, |zip| {
        for i in 0..archive.len() {
            zip.raw_copy_file(archive.by_index_raw(i)?)?;
        }
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(0o755);
        for (entry, data) in &added {
            zip.start_file(entry.as_str(), options)?;
            zip.write_all(data)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platform_folders_are_the_standards() {
        assert_eq!(Platform::named("win64").unwrap().extension, "dll");
        assert_eq!(Platform::named("darwin64").unwrap().extension, "dylib");
        let e = Platform::named("windows64").unwrap_err().to_string();
        assert!(
            e.contains("win32, win64, linux32, linux64, darwin32, darwin64"),
            "{e}"
        );
        let b = ForeignBinary::parse("win64=build/TwrPlant.dll").unwrap();
        assert_eq!(b.model_identifier().unwrap(), "TwrPlant");
        let b = ForeignBinary::parse("darwin64=TwrPlant.dll").unwrap();
        assert!(
            b.model_identifier()
                .unwrap_err()
                .to_string()
                .contains(".dylib")
        );
        assert!(ForeignBinary::parse("TwrPlant.dll").is_err());
    }
}
