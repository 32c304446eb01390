//! Shared by the integration tests that need packed FMUs.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use twr_tools::registry::{REGISTRY, pack_registered};

/// The FMUs packed once into a temporary directory, from the libraries cargo built.
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let exe = std::env::current_exe().unwrap();
        // target/<profile>/deps/<test>: this profile first, then release and debug.
        let profile = exe.parent().unwrap().parent().unwrap();
        let target = profile.parent().unwrap();
        let dirs: Vec<PathBuf> = [
            profile.to_path_buf(),
            target.join("release"),
            target.join("debug"),
        ]
        .into_iter()
        .flat_map(|d| [d.join("deps"), d])
        .collect();
        pack_registered(REGISTRY, &dirs, dir.path()).unwrap();
        dir
    })
    .path()
}
