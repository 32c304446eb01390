//! `twr demo`: the README's main job.

use std::path::Path;

use anyhow::Result;

use twr_pack::registry::build_and_pack;
use twr_studies::report::{FmuCache, run_scenario, summary_markdown};
use twr_studies::scenario::ScenarioFile;

use twr_studies::scenarios::DEMO as SUITE;

/// [`build_and_pack`] (release) unless `fmu_dir` holds the FMUs already, then runs the
/// suite into `out` and returns the summary.
pub fn run(target: &Path, fmu_dir: Option<&Path>, out: &Path) -> Result<String> {
    let fmu_dir = match fmu_dir {
        Some(dir) => dir.to_path_buf(),
        None => build_and_pack(target, "release")?,
    };
    let mut fmus = FmuCache::new(&fmu_dir);
    let mut summary = String::from("# twr demo\n\n");
    for (stem, text) in SUITE {
        let file = ScenarioFile::parse_named(text, &format!("tools/scenarios/{stem}.toml"))?;
        let results = run_scenario(&file, stem, &mut fmus, out, false)?;
        summary.push_str(&summary_markdown(&file.title, &results));
        summary.push('\n');
    }
    twr_common::output::write_text(&out.join("summary.md"), &summary)?;
    Ok(summary)
}
