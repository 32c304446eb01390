//! Compiles the importer's C logger shim, only with the `import` feature.

fn main() {
    println!("cargo::rerun-if-changed=csrc/import_logger.c");
    #[cfg(feature = "import")]
    cc::Build::new()
        .file("csrc/import_logger.c")
        .warnings(true)
        .compile("twr_fmi2_import_logger");
}
