//! Opening a `.fmu` archive for simulation, treating it as hostile: every entry is
//! checked before it is written (a plain relative path inside the extraction directory; a
//! regular file or a directory, never a link or a device; sizes and the compression ratio
//! within [`ArchiveLimits`], counted while streaming, not trusted from the headers), the
//! modelIdentifier must be a plain identifier, the library an ELF file that fits its own
//! headers (checked before dlopen), and the temporary directory is removed on every exit
//! path (see [`crate::cleanup`]).

use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Component, Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use zip::ZipArchive;

use crate::cleanup::TempDir;
use crate::model_description::ModelDescription;
pub use crate::model_description::check_identifier;

/// The platform directory of our binaries inside an FMI 2.0 FMU.
pub const PLATFORM: &str = "linux64";
/// The platform directory of our binaries inside an FMI 3.0 FMU (its platform tuple).
pub const PLATFORM_3: &str = "x86_64-linux";

/// Bounds on what unpacking an archive may write. The defaults are generous for real FMUs
/// (ours are a few MB; large tool-exported FMUs with resources reach hundreds of MB) and
/// stop zip bombs and entry floods early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArchiveLimits {
    /// Entries in the archive at most.
    pub max_entries: usize,
    /// Uncompressed bytes of one entry at most.
    pub max_entry_bytes: u64,
    /// Uncompressed bytes of all entries together at most.
    pub max_total_bytes: u64,
    /// Uncompressed / compressed bytes of an entry at most, once it exceeds 1 MiB (deflate
    /// reaches about 1000 on zeros; real binaries compress 2-5×, text resources 10-50×).
    pub max_ratio: f64,
}

impl ArchiveLimits {
    /// 20 000 entries, 2 GiB per entry, 4 GiB in all, ratio 200.
    pub const DEFAULT: ArchiveLimits = ArchiveLimits {
        max_entries: 20_000,
        max_entry_bytes: 2 << 30,
        max_total_bytes: 4 << 30,
        max_ratio: 200.0,
    };
}

impl Default for ArchiveLimits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `modelDescription.xml` is read up to this size.
const MAX_MODEL_DESCRIPTION_BYTES: u64 = 64 << 20;
/// The ratio limit applies once an entry has produced this much.
const RATIO_FREE_BYTES: u64 = 1 << 20;

/// What the unpacking of one whole has used of its [`ArchiveLimits`]: an archive and the
/// archives inside it (an SSP and its FMUs) share one set of limits, so a nested archive
/// cannot multiply them (200 components naming one FMU, each unpacked anew).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Unpacked {
    /// Entries unpacked so far.
    pub entries: usize,
    /// Bytes written so far.
    pub bytes: u64,
    /// The size of the outermost archive's file \[bytes\] (the whole's expansion ratio is
    /// `bytes` over it).
    pub outer_bytes: u64,
}

/// An FMU unpacked for simulation (into a temporary directory, removed on drop).
#[derive(Debug)]
pub struct OpenedFmu {
    /// The unpacked root (holds `modelDescription.xml`).
    pub root: PathBuf,
    /// The parsed model description.
    pub model_description: ModelDescription,
    /// `binaries/linux64/<modelIdentifier>.so` (FMI 3.0: `binaries/x86_64-linux/`) of the
    /// Co-Simulation interface.
    pub library_path: PathBuf,
    /// The `file:///…/resources` URI for `fmi2Instantiate` (the directory exists).
    pub resource_uri: String,
    /// The absolute `…/resources/` path (with the trailing separator) for FMI 3.0's
    /// instantiate functions.
    pub resource_path: String,
    /// The Co-Simulation library once loaded: every instance made through
    /// [`crate::Slave::instantiate`] shares it, so a master that runs the FMU again and
    /// again (a bench, a sweep) loads and relocates it once, as an importer that keeps
    /// one instance does.
    library: std::sync::OnceLock<crate::slave::SlaveLibrary>,
    _tempdir: Option<TempDir>,
}

impl OpenedFmu {
    /// The loaded Co-Simulation library, loaded on the first call and kept while this
    /// `OpenedFmu` lives (a failed load is not kept: the next call tries again).
    pub fn co_simulation_library(&self) -> Result<crate::slave::SlaveLibrary, crate::ImportError> {
        if let Some(library) = self.library.get() {
            return Ok(library.clone());
        }
        let library = crate::slave::SlaveLibrary::load(self)?;
        Ok(self.library.get_or_init(|| library).clone())
    }

    /// The shared library of the Model Exchange interface
    /// (`binaries/<platform>/<ME modelIdentifier>.so`), checked as the Co-Simulation one is
    /// (a regular file, an ELF file that fits its headers) before anyone loads it; an error
    /// if the FMU has no Model Exchange interface.
    pub fn model_exchange_library(&self) -> Result<PathBuf> {
        let md = &self.model_description;
        let id = md
            .model_exchange_identifier
            .as_deref()
            .ok_or_else(|| anyhow::anyhow!("{} does not support Model Exchange", md.model_name))?;
        checked_library(&self.root, md, id, "Model Exchange")
    }
}

/// `binaries/<platform>/<id>.so` under `root`: the identifier plain (again: a description
/// may be built by hand), the file a regular file and a loadable ELF file.
fn checked_library(
    root: &Path,
    md: &ModelDescription,
    id: &str,
    interface: &str,
) -> Result<PathBuf> {
    check_identifier(id)?;
    // The platform folder is named by the standard the description follows.
    let platform = if md.fmi_version == "3.0" {
        PLATFORM_3
    } else {
        PLATFORM
    };
    let path = root
        .join("binaries")
        .join(platform)
        .join(format!("{id}.so"));
    match fs::symlink_metadata(&path) {
        Ok(m) if m.file_type().is_file() => {}
        Ok(_) => bail!("binaries/{platform}/{id}.so ({interface}) is not a regular file"),
        Err(_) => bail!(
            "has no binaries/{platform}/{id}.so ({interface}; found: {})",
            list_binaries(root)
        ),
    }
    crate::elf::check_loadable(&path)?;
    Ok(path)
}

/// The limits [`open`] applies: [`ArchiveLimits::DEFAULT`] unless [`set_limits`] changed
/// them (the `twr` command line does, from its flags).
static LIMITS: std::sync::RwLock<ArchiveLimits> = std::sync::RwLock::new(ArchiveLimits::DEFAULT);

/// Sets the limits of every later [`open`] in this process.
pub fn set_limits(limits: ArchiveLimits) {
    *LIMITS.write().unwrap_or_else(|e| e.into_inner()) = limits;
}

/// The limits of [`set_limits`] (the defaults unless set), for other archives a tool
/// unpacks the same way (an SSP holding FMUs).
pub fn limits() -> ArchiveLimits {
    *LIMITS.read().unwrap_or_else(|e| e.into_inner())
}

/// [`open_with`] the limits of [`set_limits`] (the defaults unless set).
pub fn open(fmu_path: &Path) -> Result<OpenedFmu> {
    open_with(fmu_path, &limits())
}

/// Unpacks an `.fmu` (or takes an already unpacked directory), parses its model
/// description and locates its Co-Simulation library, all checked as described in the
/// module documentation.
pub fn open_with(fmu_path: &Path, limits: &ArchiveLimits) -> Result<OpenedFmu> {
    open_counted(fmu_path, limits, &mut Unpacked::default())
}

/// [`open_with`] as part of a whole that has already `used` some of the limits (an FMU
/// inside an SSP); adds what this FMU uses.
pub fn open_counted(
    fmu_path: &Path,
    limits: &ArchiveLimits,
    used: &mut Unpacked,
) -> Result<OpenedFmu> {
    let (root, tempdir) = if fmu_path.is_dir() {
        (fmu_path.to_path_buf(), None)
    } else {
        let tempdir = TempDir::new().context("cannot create a temporary directory")?;
        let file =
            File::open(fmu_path).with_context(|| format!("cannot open {}", fmu_path.display()))?;
        unpack_counted(io::BufReader::new(file), tempdir.path(), limits, used)
            .with_context(|| format!("cannot unpack {}", fmu_path.display()))?;
        (tempdir.path().to_path_buf(), Some(tempdir))
    };
    let in_fmu = || format!("in {}", fmu_path.display());
    let md_path = root.join("modelDescription.xml");
    let model_description = read_model_description(&md_path).with_context(in_fmu)?;
    let id = model_description.model_identifier().with_context(in_fmu)?;
    let library_path = checked_library(&root, &model_description, id, "Co-Simulation")
        .with_context(|| fmu_path.display().to_string())?;
    let resources = root.join("resources");
    fs::create_dir_all(&resources)
        .with_context(|| format!("cannot create {}", resources.display()))?;
    let absolute = fs::canonicalize(&resources)?;
    let resource_uri = file_uri(&absolute);
    let resource_path = format!("{}/", absolute.display());
    Ok(OpenedFmu {
        root,
        model_description,
        library_path,
        resource_uri,
        resource_path,
        library: std::sync::OnceLock::new(),
        _tempdir: tempdir,
    })
}

/// Reads `modelDescription.xml`: a regular file (not a link), at most 64 MiB.
fn read_model_description(path: &Path) -> Result<ModelDescription> {
    let meta =
        fs::symlink_metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
    ensure!(
        meta.file_type().is_file(),
        "{} is not a regular file",
        path.display()
    );
    ensure!(
        meta.len() <= MAX_MODEL_DESCRIPTION_BYTES,
        "{} has {} bytes, more than the {MAX_MODEL_DESCRIPTION_BYTES} read",
        path.display(),
        meta.len()
    );
    ModelDescription::from_file(path)
}

/// The relative path of an archive entry as components, or why it is refused.
fn entry_path(name: &str) -> Result<PathBuf> {
    ensure!(!name.contains('\0'), "entry {name:?}: a NUL in the name");
    let path = Path::new(name);
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::Normal(part) => out.push(part),
            Component::CurDir => {}
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                bail!("entry {name:?} leaves the archive (absolute or `..`): refused")
            }
        }
    }
    ensure!(!out.as_os_str().is_empty(), "entry {name:?}: an empty name");
    Ok(out)
}

/// Unix file types in the high bits of an entry's mode.
const S_IFMT: u32 = 0o170_000;
const S_IFREG: u32 = 0o100_000;
const S_IFDIR: u32 = 0o040_000;

/// The number of entries the archive's end-of-central-directory record announces (zip64
/// included), or `None` if it cannot be read. The zip crate keeps one entry per name (a
/// repeated name silently replaces the earlier one), so comparing with its count is how
/// a repeated name is caught.
fn announced_entries<R: Read + io::Seek>(reader: &mut R) -> Option<u64> {
    const EOCD: &[u8] = b"PK\x05\x06";
    let len = reader.seek(io::SeekFrom::End(0)).ok()?;
    let tail_len = len.min(22 + 65_535);
    reader.seek(io::SeekFrom::Start(len - tail_len)).ok()?;
    let mut tail = vec![0; tail_len as usize];
    reader.read_exact(&mut tail).ok()?;
    let at = tail.windows(4).rposition(|w| w == EOCD)?;
    let eocd = tail.get(at..at + 22)?;
    let count = u16::from_le_bytes([eocd[10], eocd[11]]);
    if count != u16::MAX {
        return Some(u64::from(count));
    }
    // zip64: the locator just before the record points to the zip64 record.
    let locator = tail.get(at.checked_sub(20)?..at)?;
    if &locator[..4] != b"PK\x06\x07" {
        return None;
    }
    let offset = u64::from_le_bytes(locator[8..16].try_into().ok()?);
    reader.seek(io::SeekFrom::Start(offset)).ok()?;
    let mut record = [0u8; 40];
    reader.read_exact(&mut record).ok()?;
    (&record[..4] == b"PK\x06\x06")
        .then(|| u64::from_le_bytes(record[32..40].try_into().unwrap_or([0; 8])))
}

/// Unpacks `archive` into `root` (an empty directory), checking every entry first.
pub fn unpack<R: Read + io::Seek>(reader: R, root: &Path, limits: &ArchiveLimits) -> Result<()> {
    unpack_counted(reader, root, limits, &mut Unpacked::default())
}

/// [`unpack`] as part of a whole that has already `used` some of the limits: the entries
/// and bytes of all its archives count together, and so does the expansion of the whole
/// over the outermost file (the first archive unpacked with this `used`).
pub fn unpack_counted<R: Read + io::Seek>(
    mut reader: R,
    root: &Path,
    limits: &ArchiveLimits,
    used: &mut Unpacked,
) -> Result<()> {
    let announced = announced_entries(&mut reader);
    if used.outer_bytes == 0 {
        used.outer_bytes = reader.seek(io::SeekFrom::End(0))?.max(1);
    }
    reader.seek(io::SeekFrom::Start(0))?;
    let mut archive = ZipArchive::new(reader).context("not a zip archive")?;
    if let Some(n) = announced
        && n != archive.len() as u64
    {
        bail!(
            "the archive announces {n} entries but has {} distinct names: a name is repeated \
             (a duplicate entry can hide a file from whoever checks the first): refused",
            archive.len()
        );
    }
    let nested = used.entries > 0;
    used.entries += archive.len();
    ensure!(
        used.entries <= limits.max_entries,
        "{} entries{}, more than the {} allowed (raise --max-entries)",
        used.entries,
        if nested {
            " with the archives it is part of"
        } else {
            ""
        },
        limits.max_entries
    );
    let mut total = used.bytes;
    for i in 0..archive.len() {
        let mut entry = archive
            .by_index(i)
            .with_context(|| format!("entry {i} is unreadable"))?;
        let name = entry.name().to_owned();
        let relative = entry_path(&name)?;
        let kind = entry.unix_mode().map_or(0, |m| m & S_IFMT);
        ensure!(
            !entry.is_symlink() && matches!(kind, 0 | S_IFREG | S_IFDIR),
            "entry {name:?} is a link or a device (mode {:o}): only files and directories are unpacked",
            entry.unix_mode().unwrap_or(0)
        );
        ensure!(
            entry.size() <= limits.max_entry_bytes,
            "entry {name:?} declares {} bytes, more than the {} allowed per entry (raise --max-entry-bytes)",
            entry.size(),
            limits.max_entry_bytes
        );
        let target = root.join(&relative);
        if entry.is_dir() || kind == S_IFDIR {
            fs::create_dir_all(&target)
                .with_context(|| format!("cannot create {}", target.display()))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        // create_new: a second entry of the same name is refused, and no existing file
        // (or link planted by an earlier entry) is written through. Only the execute
        // bit is kept from the archive (some hosts mount temp dirs such that dlopen
        // needs it); never setuid, setgid or world-writable.
        let executable = entry.unix_mode().is_some_and(|m| m & 0o111 != 0);
        let mut out = OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(if executable { 0o755 } else { 0o644 })
            .open(&target)
            .with_context(|| format!("entry {name:?}: cannot create it (a duplicate name?)"))?;
        let compressed = entry.compressed_size().max(1);
        let mut written = 0u64;
        let mut buffer = vec![0u8; 1 << 16];
        loop {
            let n = entry
                .read(&mut buffer)
                .with_context(|| format!("entry {name:?}: cannot decompress it"))?;
            if n == 0 {
                break;
            }
            written += n as u64;
            total += n as u64;
            ensure!(
                written <= limits.max_entry_bytes,
                "entry {name:?} unpacks to more than the {} bytes allowed per entry (raise --max-entry-bytes)",
                limits.max_entry_bytes
            );
            ensure!(
                total <= limits.max_total_bytes,
                "the archive unpacks to more than the {} bytes allowed{} (raise --max-total-bytes)",
                limits.max_total_bytes,
                if nested {
                    ", with the archives it is part of"
                } else {
                    ""
                }
            );
            ensure!(
                !nested
                    || total <= RATIO_FREE_BYTES
                    || total as f64 / used.outer_bytes as f64 <= limits.max_ratio,
                "the archives inside it unpack to more than {} times the size of the outer \
                 archive ({} bytes): a zip bomb? (raise --max-ratio)",
                limits.max_ratio,
                used.outer_bytes
            );
            ensure!(
                written <= RATIO_FREE_BYTES
                    || written as f64 / compressed as f64 <= limits.max_ratio,
                "entry {name:?} expands more than {}-fold ({compressed} compressed bytes): a zip bomb? (raise --max-ratio)",
                limits.max_ratio
            );
            out.write_all(&buffer[..n])
                .with_context(|| format!("cannot write {}", target.display()))?;
        }
    }
    used.bytes = total;
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;
    use zip::write::SimpleFileOptions;

    fn archive(entries: &[(&str, &[u8])], method: zip::CompressionMethod) -> Vec<u8> {
        let mut out = zip::ZipWriter::new(Cursor::new(Vec::new()));
        for (name, data) in entries {
            out.start_file(
                *name,
                SimpleFileOptions::default().compression_method(method),
            )
            .unwrap();
            out.write_all(data).unwrap();
        }
        out.finish().unwrap().into_inner()
    }

    #[test]
    fn nested_archives_share_one_set_of_limits() {
        let inner = archive(&[("a.bin", &[7u8; 4000])], zip::CompressionMethod::Stored);
        let outer = archive(&[("inner.zip", &inner)], zip::CompressionMethod::Stored);
        let limits = ArchiveLimits {
            max_total_bytes: 13_000,
            ..ArchiveLimits::DEFAULT
        };
        let dir = tempfile::tempdir().unwrap();
        let mut used = Unpacked::default();
        unpack_counted(
            Cursor::new(&outer),
            &dir.path().join("o"),
            &limits,
            &mut used,
        )
        .unwrap();
        assert_eq!(used.entries, 1);
        assert_eq!(used.outer_bytes, outer.len() as u64);
        // Alone each inner unpack fits; together (with the stored copy) the third exceeds 13 000 bytes.
        for k in 0..2 {
            unpack_counted(
                Cursor::new(&inner),
                &dir.path().join(format!("i{k}")),
                &limits,
                &mut used,
            )
            .unwrap();
        }
        let e = unpack_counted(
            Cursor::new(&inner),
            &dir.path().join("i2"),
            &limits,
            &mut used,
        )
        .unwrap_err();
        assert!(
            format!("{e:#}").contains("with the archives it is part of"),
            "{e:#}"
        );
        assert!(unpack(Cursor::new(&inner), &dir.path().join("alone"), &limits).is_ok());
        // Entries count together too.
        let few = ArchiveLimits {
            max_entries: 2,
            ..ArchiveLimits::DEFAULT
        };
        let mut used = Unpacked::default();
        unpack_counted(Cursor::new(&outer), &dir.path().join("p"), &few, &mut used).unwrap();
        unpack_counted(Cursor::new(&inner), &dir.path().join("q"), &few, &mut used).unwrap();
        let e = unpack_counted(Cursor::new(&inner), &dir.path().join("r"), &few, &mut used)
            .unwrap_err();
        assert!(
            format!("{e:#}").contains("3 entries with the archives it is part of"),
            "{e:#}"
        );
    }

    #[test]
    fn nested_archives_may_not_expand_the_whole_beyond_the_ratio() {
        // 2 MiB of 3-bit noise deflates about 2.6-fold: below a ratio limit of 3 for the
        // entry, above it for the whole (the stored inner archive plus what it unpacks).
        let mut z = 1u64;
        let noise: Vec<u8> = (0..2 << 20)
            .map(|_| {
                z = z
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (z >> 61) as u8
            })
            .collect();
        let inner = archive(&[("n.bin", &noise)], zip::CompressionMethod::Deflated);
        let outer = archive(&[("inner.zip", &inner)], zip::CompressionMethod::Stored);
        let ratio = noise.len() as f64 / inner.len() as f64;
        assert!((2.0..3.0).contains(&ratio), "{ratio}");
        let limits = ArchiveLimits {
            max_ratio: 3.0,
            ..ArchiveLimits::DEFAULT
        };
        let dir = tempfile::tempdir().unwrap();
        assert!(unpack(Cursor::new(&inner), &dir.path().join("alone"), &limits).is_ok());
        let mut used = Unpacked::default();
        unpack_counted(
            Cursor::new(&outer),
            &dir.path().join("o"),
            &limits,
            &mut used,
        )
        .unwrap();
        let e = unpack_counted(
            Cursor::new(&inner),
            &dir.path().join("i"),
            &limits,
            &mut used,
        )
        .unwrap_err();
        let text = format!("{e:#}");
        assert!(
            text.contains(
                "the archives inside it unpack to more than 3 times the size of the outer archive"
            ) && text.contains("--max-ratio"),
            "{text}"
        );
    }
}
