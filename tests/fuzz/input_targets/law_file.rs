//! Fuzzes the law-file reader of `twr verify` (twr_verify::laws): any text is read
//! or refused with an error, never a panic; every law of an accepted file is compiled
//! against TwrPlant's variables (as `twr verify` does, without loading the FMU) or
//! refused, and a compiled law's expressions evaluate on any row (to a number or NaN).
#![no_main]

#[path = "counts.rs"]
mod counts;

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use twr_import::ModelDescription;
use twr_verify::law_file::LawFile;
use twr_verify::laws::UserLaw;
use twr_verify::setup::{Recorded, Scope, positions};

struct Plant {
    md: ModelDescription,
    position: std::collections::HashMap<usize, usize>,
    width: usize,
}

fn plant() -> &'static Plant {
    static PLANT: OnceLock<Plant> = OnceLock::new();
    PLANT.get_or_init(|| {
        let md = ModelDescription::parse(include_str!("../../../modelDescription/TwrPlant.xml"))
            .unwrap();
        let (recorded, _) = Recorded::of(&md);
        Plant {
            width: recorded.variables.len(),
            position: positions(&recorded),
            md,
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        counts::outcome(false);
        return;
    };
    let Ok(file) = LawFile::parse(text) else {
        counts::outcome(false);
        return;
    };
    let p = plant();
    let scope = Scope {
        md: &p.md,
        position: &p.position,
    };
    let mut compiled = 0;
    for spec in &file.laws {
        if let Ok(law) = UserLaw::compile(spec, scope) {
            compiled += 1;
            assert!(law.tolerance.is_finite() && law.tolerance >= 0.0);
            let row: Vec<f64> = (0..p.width).map(|i| (i as f64).sin() * 1e3).collect();
            for e in law.expressions() {
                let _ = e.eval(&row, 0.5);
            }
        }
    }
    counts::outcome(compiled > 0 || file.laws.is_empty());
});
