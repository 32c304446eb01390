//! `twr demo`: the README's main job.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use crate::registry::{REGISTRY, pack_registered};
use crate::report::{FmuCache, run_scenario, summary_markdown};
use crate::scenario::ScenarioFile;

/// The demo suite: every controller on flat ground, on a feasible slope and over the bump.
pub const SUITE: [(&str, &str); 3] = [
    ("demo-flat", include_str!("../scenarios/demo-flat.toml")),
    ("demo-slope", include_str!("../scenarios/demo-slope.toml")),
    ("demo-bump", include_str!("../scenarios/demo-bump.toml")),
];

/// Builds the FMU crates (release; quick when up to date) when run from a source tree and
/// packs them into `<target>/fmu`, which it returns.
pub fn build_and_pack(target: &Path) -> Result<PathBuf> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    if workspace.join("Cargo.toml").is_file() {
        let mut cargo = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
        cargo
            .current_dir(&workspace)
            .args(["build", "--release", "--quiet"]);
        for entry in REGISTRY {
            cargo.args(["-p", &entry.package()]);
        }
        let status = cargo.status().context("running cargo to build the FMUs")?;
        anyhow::ensure!(status.success(), "building the FMUs failed");
    }
    let fmu_dir = target.join("fmu");
    let release = target.join("release");
    pack_registered(REGISTRY, &[release.clone(), release.join("deps")], &fmu_dir)?;
    Ok(fmu_dir)
}

/// [`build_and_pack`], then runs the suite into `out` and returns the summary.
pub fn run(target: &Path, out: &Path) -> Result<String> {
    let fmu_dir = build_and_pack(target)?;
    let mut fmus = FmuCache::new(&fmu_dir);
    let mut summary = String::from("# twr demo\n\n");
    for (stem, text) in SUITE {
        let file = ScenarioFile::parse(text).with_context(|| format!("scenario {stem}"))?;
        let results = run_scenario(&file, stem, &mut fmus, out)?;
        summary.push_str(&summary_markdown(&file.title, &results));
        summary.push('\n');
    }
    std::fs::write(out.join("summary.md"), &summary)?;
    Ok(summary)
}
