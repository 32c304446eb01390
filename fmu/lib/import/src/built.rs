//! Where cargo puts what it builds: the one place that knows the layout of a target
//! directory (`twr pack`, `twr demo`, the tests and the examples all ask here).

use std::path::{Path, PathBuf};

/// Cargo's target directory: `$CARGO_TARGET_DIR`, else the one holding the running
/// executable (`<target>/<profile>/[deps/|examples/]<exe>`), else `./target`.
pub fn target_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(dir);
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| profile_of(&exe).and_then(|p| p.parent().map(Path::to_path_buf)))
        .unwrap_or_else(|| PathBuf::from("target"))
}

/// The profile directory (`<target>/release`, `<target>/debug`) of an executable cargo
/// built, if it is one.
pub fn profile_of(exe: &Path) -> Option<PathBuf> {
    let dir = exe.parent()?;
    let name = dir.file_name()?.to_str()?;
    let profile = if matches!(name, "deps" | "examples") {
        dir.parent()?
    } else {
        dir
    };
    matches!(profile.file_name()?.to_str()?, "release" | "debug").then(|| profile.to_path_buf())
}

/// The profile of the running executable: `release` or `debug` (`debug` if unknown).
pub fn current_profile() -> &'static str {
    let exe = std::env::current_exe().ok();
    match exe.as_deref().and_then(profile_of) {
        Some(p) if p.file_name().is_some_and(|n| n == "release") => "release",
        _ => "debug",
    }
}

/// The directories that hold the libraries of `profiles` in `target`: each profile's
/// directory, then its `deps/` (where cargo leaves the cdylib of a crate built only as a
/// dependency).
pub fn library_dirs(target: &Path, profiles: &[&str]) -> Vec<PathBuf> {
    profiles
        .iter()
        .flat_map(|p| [target.join(p), target.join(p).join("deps")])
        .collect()
}

/// The directories searched for the libraries of the executable at `exe`: its own
/// profile first (`deps/` first for test executables, which live there), then `release`
/// and `debug` of the same target directory.
pub fn library_dirs_for(exe: &Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    let Some(profile) = profile_of(exe) else {
        return dirs;
    };
    let in_deps = exe.parent().is_some_and(|d| d.ends_with("deps"));
    if in_deps {
        dirs.extend([profile.join("deps"), profile.clone()]);
    } else {
        dirs.extend([profile.clone(), profile.join("deps")]);
    }
    if let Some(target) = profile.parent() {
        for dir in library_dirs(target, &["release", "debug"]) {
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
    }
    dirs
}

/// [`library_dirs_for`] the running executable.
pub fn default_library_dirs() -> Vec<PathBuf> {
    std::env::current_exe()
        .map(|exe| library_dirs_for(&exe))
        .unwrap_or_default()
}

/// Finds `lib<crate_lib_name>.so` in `$TWR_LIBRARY_DIR` (when set: the tests then run
/// against those libraries, e.g. the binaries taken out of the packed archives), else in
/// [`default_library_dirs`], in order.
pub fn built_library(crate_lib_name: &str) -> Option<PathBuf> {
    let file = format!("lib{crate_lib_name}.so");
    if let Some(dir) = std::env::var_os("TWR_LIBRARY_DIR") {
        let path = PathBuf::from(dir).join(&file);
        return path.is_file().then_some(path);
    }
    default_library_dirs()
        .into_iter()
        .map(|d| d.join(&file))
        .find(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn test_executables_look_in_deps_and_their_profile_then_release_then_debug() {
        let dirs = library_dirs_for(Path::new("/w/target/debug/deps/plant-1234"));
        let p = |s: &str| PathBuf::from(s);
        assert_eq!(
            dirs,
            [
                p("/w/target/debug/deps"),
                p("/w/target/debug"),
                p("/w/target/release"),
                p("/w/target/release/deps"),
            ]
        );
        let dirs = library_dirs_for(Path::new("/w/target/release/twr"));
        assert_eq!(
            dirs,
            [
                p("/w/target/release"),
                p("/w/target/release/deps"),
                p("/w/target/debug"),
                p("/w/target/debug/deps"),
            ]
        );
        assert_eq!(
            library_dirs_for(Path::new("/w/target/debug/examples/ex"))[0],
            p("/w/target/debug")
        );
        let cross = library_dirs_for(Path::new("/w/target/x86_64-unknown-linux-gnu/debug/deps/t"));
        assert_eq!(cross[1], p("/w/target/x86_64-unknown-linux-gnu/debug"));
        assert!(library_dirs_for(Path::new("/usr/bin/python3")).is_empty());
    }

    #[test]
    fn the_profile_of_an_executable_is_its_target_subdirectory() {
        assert_eq!(
            profile_of(Path::new("/w/target/release/deps/t")),
            Some(PathBuf::from("/w/target/release"))
        );
        assert_eq!(profile_of(Path::new("/usr/bin/python3")), None);
    }

    #[test]
    fn built_library_finds_nothing_for_an_unknown_crate() {
        assert_eq!(built_library("no_such_crate_xyz"), None);
    }
}
