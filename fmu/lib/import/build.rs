//! Compiles the importer's C logger shim.

fn main() {
    println!("cargo::rerun-if-changed=csrc/import_logger.c");
    cc::Build::new()
        .file("csrc/import_logger.c")
        .warnings(true)
        .compile("twr_import_logger_shim");
}
