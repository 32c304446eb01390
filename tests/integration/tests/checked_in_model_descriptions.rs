//! Every registered FMU's checked-in `modelDescription/<id>.xml` (FMI 2.0) and
//! `modelDescription/fmi3/<id>.xml` (FMI 3.0) are what its built binary generates from its
//! variable table. Regenerate with
//! `TWR_BLESS=1 cargo test -p twr-integration-tests --test checked_in_model_descriptions`.

use std::path::Path;
use twr_import::{Fmi2Library, built_library};
use twr_pack::registry::REGISTRY;

#[test]
fn checked_in_model_descriptions_are_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription");
    let mut stale = Vec::new();
    for entry in REGISTRY {
        let library = built_library(entry.lib_name)
            .unwrap_or_else(|| panic!("build the FMUs first: cargo build -p {}", entry.package()));
        let library = Fmi2Library::load(&library).unwrap();
        let fmi2 = library
            .artifacts(entry.model_identifier)
            .expect("built with twr-fmi2")
            .model_description;
        let fmi3 = library
            .model_description_3()
            .expect("built with twr-fmi3's export_fmi3!");
        let id = entry.model_identifier;
        for (path, generated) in [
            (dir.join(format!("{id}.xml")), fmi2),
            (dir.join("fmi3").join(format!("{id}.xml")), fmi3),
        ] {
            if std::env::var_os("TWR_BLESS").is_some() {
                std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                std::fs::write(&path, &generated).unwrap();
            }
            if std::fs::read_to_string(&path).unwrap_or_default() != generated {
                stale.push(path.display().to_string());
            }
        }
    }
    assert!(
        stale.is_empty(),
        "{stale:?} differ from the generator: run `TWR_BLESS=1 cargo test -p twr-integration-tests --test checked_in_model_descriptions` and commit"
    );
}
