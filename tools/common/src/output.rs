//! Where `twr` writes: a directory checked before the work starts, file names made from
//! user-given names (run names, scenario stems) that are plain and unique, and every file
//! written atomically (to a temporary file in the same directory, renamed into place when
//! complete), so a failed write never leaves a truncated file that looks complete.

use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};

/// An output directory: it exists (or was created) and is writable.
#[derive(Clone, Debug)]
pub struct OutputDir {
    dir: PathBuf,
}

impl OutputDir {
    /// Creates `dir` if needed and checks that a file can be written in it, before any
    /// work: a path that is an existing file, or unwritable, fails here.
    pub fn create(dir: &Path) -> Result<Self> {
        ensure!(
            !dir.is_file(),
            "--out {}: is a file, not a directory",
            dir.display()
        );
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        tempfile::Builder::new()
            .prefix(".twr-probe-")
            .tempfile_in(dir)
            .with_context(|| format!("cannot write in {}", dir.display()))?;
        Ok(OutputDir {
            dir: dir.to_path_buf(),
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// `<dir>/<name>.<extension>` for a plain `name` (see [`plain_name`]).
    pub fn file(&self, name: &str, extension: &str) -> Result<PathBuf> {
        Ok(self.dir.join(format!("{}.{extension}", plain_name(name)?)))
    }
}

/// A name that may become a file name: 1 to 100 of `A-Z a-z 0-9 . _ -`, not starting with
/// `.` or `-`. Anything else (a path, `..`, spaces) is an error naming the rule.
pub fn plain_name(name: &str) -> Result<&str> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
        && !name.starts_with(['.', '-']);
    ensure!(
        ok,
        "name {name:?} cannot be a file name: use 1 to 100 letters, digits, '.', '_' or '-', \
         not starting with '.' or '-'"
    );
    Ok(name)
}

/// Checks that the names are plain and unique; `what` says what they are (in errors).
pub fn unique_names<'a>(names: impl IntoIterator<Item = &'a str>, what: &str) -> Result<()> {
    let mut seen = HashSet::new();
    for name in names {
        plain_name(name).with_context(|| format!("{what} {name:?}"))?;
        if !seen.insert(name) {
            bail!("two {what}s are named {name:?}: their files would overwrite each other");
        }
    }
    Ok(())
}

/// Writes `path` atomically: `write` fills a temporary file beside it, which replaces
/// `path` only when complete and flushed.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut temp = tempfile::Builder::new()
        .prefix(".twr-partial-")
        .tempfile_in(dir)
        .with_context(|| format!("cannot write in {}", dir.display()))?;
    // Also gone if a signal ends the process mid-write.
    let _tracked = twr_import::cleanup::track(temp.path());
    {
        let mut out = std::io::BufWriter::new(temp.as_file_mut());
        write(&mut out).with_context(|| format!("writing {}", path.display()))?;
        out.flush()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    temp.as_file()
        .sync_all()
        .with_context(|| format!("writing {}", path.display()))?;
    temp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot move the finished file to {}", path.display()))?;
    Ok(())
}

/// Writes a text file atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, |w| Ok(w.write_all(text.as_bytes())?))
}

/// A file that other code writes by path (a plot library): it writes to the temporary
/// path, and [`AtomicPath::commit`] moves it into place.
pub struct AtomicPath {
    temp: PathBuf,
    path: PathBuf,
    _tracked: twr_import::cleanup::Tracked,
}

impl AtomicPath {
    /// A temporary path beside `path`, with the same extension (libraries pick the format
    /// by it).
    pub fn new(path: &Path) -> Self {
        let name = path
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let temp = path.with_file_name(format!(".twr-partial-{}-{name}", std::process::id()));
        AtomicPath {
            _tracked: twr_import::cleanup::track(&temp),
            temp,
            path: path.to_path_buf(),
        }
    }

    /// Where to write.
    pub fn temp(&self) -> &Path {
        &self.temp
    }

    /// Moves the finished file into place.
    pub fn commit(self) -> Result<()> {
        std::fs::rename(&self.temp, &self.path)
            .with_context(|| format!("cannot move the finished file to {}", self.path.display()))
    }
}

impl Drop for AtomicPath {
    fn drop(&mut self) {
        // Not committed: remove the partial file (after a commit there is none).
        let _ = std::fs::remove_file(&self.temp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_plain_and_unique() {
        for good in ["ch4-lfbc-57deg", "run_1", "a.b"] {
            plain_name(good).unwrap();
        }
        for bad in [
            "",
            "../../x",
            "/abs/x",
            ".hidden",
            "-x",
            "a b",
            "a/b",
            &"x".repeat(101),
        ] {
            assert!(plain_name(bad).is_err(), "{bad}");
        }
        assert!(unique_names(["a", "b"], "run").is_ok());
        let e = unique_names(["a", "a"], "run").unwrap_err().to_string();
        assert!(e.contains("two runs"), "{e}");
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_partial_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        write_text(&path, "old").unwrap();
        let err = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            anyhow::bail!("disk full")
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "{left:?}");
    }

    #[test]
    fn an_output_directory_that_is_a_file_fails_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("f");
        std::fs::write(&file, "x").unwrap();
        assert!(
            OutputDir::create(&file)
                .unwrap_err()
                .to_string()
                .contains("is a file")
        );
        OutputDir::create(&dir.path().join("new/sub")).unwrap();
    }
}
