//! Shared by the integration tests that need packed FMUs.

use std::path::Path;
use std::sync::OnceLock;

use twr_import::built::default_library_dirs;
use twr_pack::registry::{REGISTRY, pack_registered};

/// The FMUs packed once into a temporary directory, from the libraries cargo built.
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        // This test's profile first, then release and debug.
        pack_registered(REGISTRY, &default_library_dirs(), dir.path()).unwrap();
        dir
    })
    .path()
}
