//! Fuzzes the importer's modelDescription.xml parser (twr_import::ModelDescription::parse):
//! any text is parsed or refused with an error, never a panic, a hang or unbounded memory.
//! Accepted descriptions must keep the parser's promises.
#![no_main]

#[path = "counts.rs"]
mod counts;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        counts::outcome(false);
        return;
    };
    match twr_import::ModelDescription::parse(text) {
        Ok(md) => {
            counts::outcome(true);
            // Every variable can be found by its name, and the identifier check is total.
            for v in &md.variables {
                assert!(md.find(&v.name).is_some(), "{} not found by name", v.name);
            }
            // Every library name an accepted description holds is a plain identifier:
            // none can name a path.
            if let Ok(id) = md.model_identifier() {
                twr_import::archive::check_identifier(id).unwrap();
            }
            if let Some(id) = &md.model_exchange_identifier {
                twr_import::archive::check_identifier(id).unwrap();
            }
        }
        Err(_) => counts::outcome(false),
    }
});
