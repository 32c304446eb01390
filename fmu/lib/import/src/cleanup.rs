//! Temporary directories and files that do not outlive the process: removed when dropped,
//! when the process gets SIGINT, SIGTERM or SIGHUP (after [`remove_on_signals`]), and, for
//! a directory of a process that was killed outright, by the next process that creates
//! one (a directory is named after its process: `twr-fmu-<pid>-<random>`). Other code
//! registers its own temporary files (an output file being written) with [`track`].

use std::io;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The prefix of every directory made here.
pub const PREFIX: &str = "twr-fmu-";

/// The directories and files alive now, for the signal handler.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// A temporary path the signal handler removes; it forgets the path on drop (whoever
/// made the file removes or keeps it).
#[derive(Debug)]
pub struct Tracked(PathBuf);

/// Registers `path` (a file or directory) to be removed if a signal ends the process.
pub fn track(path: &Path) -> Tracked {
    live().push(path.to_path_buf());
    Tracked(path.to_path_buf())
}

impl Drop for Tracked {
    fn drop(&mut self) {
        live().retain(|p| *p != self.0);
    }
}

/// A temporary directory under the system's temporary directory, removed on drop.
#[derive(Debug)]
pub struct TempDir {
    dir: Option<tempfile::TempDir>,
    path: PathBuf,
}

impl TempDir {
    /// Creates one (and first removes the directories of processes that no longer run).
    pub fn new() -> io::Result<Self> {
        remove_stale(&std::env::temp_dir());
        let dir = tempfile::Builder::new()
            .prefix(&format!("{PREFIX}{}-", std::process::id()))
            .tempdir()?;
        let path = dir.path().to_path_buf();
        live().push(path.clone());
        Ok(TempDir {
            dir: Some(dir),
            path,
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        live().retain(|p| *p != self.path);
        if let Some(dir) = self.dir.take() {
            let _ = dir.close();
        }
    }
}

/// Removes every live temporary directory and file (what the signal handler does before
/// exiting).
pub fn remove_live() {
    let paths = std::mem::take(&mut *live());
    for path in paths {
        if path.is_dir() {
            let _ = std::fs::remove_dir_all(path);
        } else {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// On SIGINT, SIGTERM and SIGHUP: remove the live temporary directories and files and exit
/// with status 130 (as after Ctrl-C; the handler cannot tell the signals apart). Call
/// once, early in `main`.
pub fn remove_on_signals() -> Result<(), String> {
    ctrlc::set_handler(|| {
        remove_live();
        eprintln!("twr: interrupted; temporary files removed");
        std::process::exit(130);
    })
    .map_err(|e| format!("cannot install the signal handler: {e}"))
}

/// Removes the `twr-fmu-<pid>-*` directories in `tmp` whose process is gone (killed
/// before it could clean up). Directories of running processes and foreign names stay.
pub fn remove_stale(tmp: &Path) {
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(PREFIX))
            .and_then(|rest| rest.split('-').next())
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if is_dir && pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dead_process_directory_is_removed_and_others_stay() {
        let tmp = tempfile::tempdir().unwrap();
        // pid 4194304 is above the kernel's maximum: no such process.
        let dead = tmp.path().join(format!("{PREFIX}4194304-abc"));
        let alive = tmp.path().join(format!("{PREFIX}1-abc"));
        let foreign = tmp.path().join("twr-fmu-notapid");
        for d in [&dead, &alive, &foreign] {
            std::fs::create_dir(d).unwrap();
            std::fs::write(d.join("f"), "x").unwrap();
        }
        remove_stale(tmp.path());
        assert!(!dead.exists());
        assert!(alive.exists() && foreign.exists());
    }

    #[test]
    fn a_dropped_directory_is_gone_and_no_longer_live() {
        let dir = TempDir::new().unwrap();
        let path = dir.path().to_path_buf();
        assert!(LIVE.lock().unwrap().contains(&path));
        drop(dir);
        assert!(!path.exists());
        assert!(!LIVE.lock().unwrap().contains(&path));
    }
}
