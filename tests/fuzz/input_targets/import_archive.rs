//! Fuzzes the importer's archive reader (twr_import::archive::unpack) on arbitrary bytes:
//! refused or unpacked, never a panic, and never anything outside the extraction
//! directory: after every input the parent holds only that directory, and it holds only
//! regular files and directories (no link, no device).
#![no_main]

#[path = "counts.rs"]
mod counts;

use libfuzzer_sys::fuzz_target;
use twr_import::archive::{ArchiveLimits, unpack};

/// Small limits: a fuzz input is small, and a bomb must be caught fast.
const LIMITS: ArchiveLimits = ArchiveLimits {
    max_entries: 64,
    max_entry_bytes: 1 << 20,
    max_total_bytes: 4 << 20,
    max_ratio: 200.0,
};

fn only_files_and_dirs(dir: &std::path::Path) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        let kind = entry.file_type().unwrap();
        assert!(
            kind.is_file() || kind.is_dir(),
            "{:?} is neither a file nor a directory",
            entry.path()
        );
        if kind.is_dir() {
            only_files_and_dirs(&entry.path());
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let parent = tempfile::tempdir().unwrap();
    let root = parent.path().join("root");
    std::fs::create_dir(&root).unwrap();
    let accepted = unpack(std::io::Cursor::new(data), &root, &LIMITS).is_ok();
    counts::outcome(accepted);
    let names: Vec<_> = std::fs::read_dir(parent.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["root"], "written beside the extraction directory");
    only_files_and_dirs(&root);
});
