//! The checked-in `modelDescription/TwrPlant.xml` is what the generator writes from the
//! variable table. Regenerate it with `TWR_BLESS=1 cargo test -p twr-plant`.

use std::path::Path;

#[test]
fn checked_in_model_description_is_current() {
    let generated = twr_plant::artifacts().model_description;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/TwrPlant.xml");
    if std::env::var_os("TWR_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "{} differs from the generator: run `TWR_BLESS=1 cargo test -p twr-plant` and commit it",
        path.display()
    );
}
