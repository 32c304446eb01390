//! A check of a shared library before dlopen: an ELF file of this platform whose header
//! tables and loadable segments lie inside the file. A truncated or foreign file is then a
//! clear error instead of a SIGBUS inside the dynamic loader (which maps segments past
//! the end of a short file).

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Why a file is not a loadable library of this platform.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotLoadable(pub String);

impl std::fmt::Display for NotLoadable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NotLoadable {}

const ET_DYN: u16 = 3;
const EM_X86_64: u16 = 62;
const PT_LOAD: u32 = 1;
/// Program headers read at most (real libraries have about 10).
const MAX_PROGRAM_HEADERS: u16 = 512;

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// Checks that `path` is an x86-64 ELF shared object whose program and section header
/// tables and `PT_LOAD` segments fit in the file.
pub fn check_loadable(path: &Path) -> Result<(), NotLoadable> {
    let bad = |why: String| NotLoadable(format!("{}: {why}", path.display()));
    let meta = std::fs::symlink_metadata(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    if !meta.file_type().is_file() {
        return Err(bad("not a regular file".into()));
    }
    let len = meta.len();
    let mut file = File::open(path).map_err(|e| bad(format!("cannot open it: {e}")))?;
    let mut header = [0u8; 64];
    file.read_exact(&mut header)
        .map_err(|_| bad(format!("{len} bytes: too short for an ELF header")))?;
    if &header[..4] != b"\x7fELF" {
        return Err(bad("not an ELF file (no \\x7fELF magic)".into()));
    }
    if header[4] != 2 || header[5] != 1 {
        return Err(bad("not a 64-bit little-endian ELF file".into()));
    }
    let (e_type, e_machine) = (u16_at(&header, 16), u16_at(&header, 18));
    if e_type != ET_DYN || e_machine != EM_X86_64 {
        return Err(bad(format!(
            "ELF type {e_type}, machine {e_machine}: not an x86-64 shared object (type 3, machine 62)"
        )));
    }
    let (phoff, shoff) = (u64_at(&header, 32), u64_at(&header, 40));
    let (phentsize, phnum) = (u16_at(&header, 54), u16_at(&header, 56));
    let (shentsize, shnum) = (u16_at(&header, 58), u16_at(&header, 60));
    let table_end = |off: u64, size: u16, n: u16| off.checked_add(u64::from(size) * u64::from(n));
    match table_end(phoff, phentsize, phnum) {
        Some(end) if end <= len && phentsize >= 56 && phnum <= MAX_PROGRAM_HEADERS => {}
        _ => {
            return Err(bad(format!(
                "{len} bytes: the program header table ({phnum} × {phentsize} bytes at {phoff}) \
                 does not fit: truncated or corrupt"
            )));
        }
    }
    if shnum > 0 && table_end(shoff, shentsize, shnum).is_none_or(|end| end > len) {
        return Err(bad(format!(
            "{len} bytes: the section header table ({shnum} × {shentsize} bytes at {shoff}) \
             does not fit: truncated"
        )));
    }
    let mut table = vec![0u8; usize::from(phentsize) * usize::from(phnum)];
    file.seek(SeekFrom::Start(phoff))
        .and_then(|_| file.read_exact(&mut table))
        .map_err(|e| bad(format!("cannot read the program headers: {e}")))?;
    for ph in table.chunks_exact(usize::from(phentsize)) {
        if u32_at(ph, 0) != PT_LOAD {
            continue;
        }
        let (offset, filesz) = (u64_at(ph, 8), u64_at(ph, 32));
        if offset.checked_add(filesz).is_none_or(|end| end > len) {
            return Err(bad(format!(
                "{len} bytes: a loadable segment ({filesz} bytes at {offset}) lies past the end: \
                 truncated"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn own_library() -> std::path::PathBuf {
        // The test executable is itself an ELF file; libc is a shared object.
        [
            "/lib/x86_64-linux-gnu/libc.so.6",
            "/usr/lib/x86_64-linux-gnu/libc.so.6",
        ]
        .iter()
        .map(std::path::PathBuf::from)
        .find(|p| p.is_file())
        .expect("libc.so.6")
    }

    #[test]
    fn a_shared_object_passes_and_its_truncations_do_not() {
        let lib = own_library();
        check_loadable(&lib).unwrap();
        let bytes = std::fs::read(&lib).unwrap();
        let dir = tempfile::tempdir().unwrap();
        for keep in [0, 10, 64, 1000, bytes.len() / 2, bytes.len() - 1] {
            let cut = dir.path().join(format!("cut{keep}.so"));
            std::fs::write(&cut, &bytes[..keep]).unwrap();
            let err = check_loadable(&cut).unwrap_err().to_string();
            assert!(
                err.contains("short") || err.contains("truncated") || err.contains("magic"),
                "{keep}: {err}"
            );
        }
        let text = dir.path().join("text.so");
        std::fs::write(&text, "not a library, just text. ".repeat(10)).unwrap();
        assert!(
            check_loadable(&text)
                .unwrap_err()
                .to_string()
                .contains("magic")
        );
    }

    #[test]
    fn an_executable_is_not_a_shared_object_of_another_machine() {
        let mut bytes = std::fs::read(own_library()).unwrap();
        bytes[18] = 40; // EM_ARM
        let dir = tempfile::tempdir().unwrap();
        let arm = dir.path().join("arm.so");
        std::fs::write(&arm, &bytes).unwrap();
        assert!(
            check_loadable(&arm)
                .unwrap_err()
                .to_string()
                .contains("machine 40")
        );
    }
}
