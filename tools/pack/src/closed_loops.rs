//! The closed loops as `.ssp` archives: one per plant + controller pair, with one
//! parameter set per thesis scenario run of that controller (see [`twr_cosim::ssp`] for
//! what the documents hold).

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use twr_cosim::signal::Signal;
use twr_cosim::ssp::{
    ParameterSet, ParameterValue, component_part, component_set_source, parameter_values, portable,
    system_structure, typed,
};
use twr_import::model_description::ModelDescription;
use zip::CompressionMethod;
use zip::write::SimpleFileOptions;

use twr_studies::scenario::ScenarioFile;

/// The parameter sets of `controller`: one per feasible run of the scenario files
/// `suites` that uses it with a constant speed reference (a time signal is no parameter),
/// first come first kept by name.
pub fn parameter_sets(
    plant: &ModelDescription,
    controller: &ModelDescription,
    suites: &[(&str, &str)],
) -> Result<Vec<ParameterSet>> {
    let id = controller
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.as_str())
        .unwrap_or_default();
    let mut sets: BTreeMap<String, ParameterSet> = BTreeMap::new();
    let mut order = Vec::new();
    for (name, text) in suites {
        let file = ScenarioFile::parse_named(text, name)?;
        for run in file.runs()? {
            if run.controller != id || run.infeasible.is_some() || sets.contains_key(&run.name) {
                continue;
            }
            let Signal::Constant(v_ref) = run.v_ref else {
                continue;
            };
            let mut parameters = Vec::new();
            // Enumerations as their Integer twins: readable by every SSP reader.
            for (n, t) in &run.plant {
                let (n, value) = portable(plant, n, typed(plant, n, t)?);
                parameters.push((format!("plant.{n}"), value));
            }
            for (n, t) in &run.controller_parameters {
                let (n, value) = portable(controller, n, typed(controller, n, t)?);
                parameters.push((format!("controller.{n}"), value));
            }
            if controller.find("v_ref").is_some() {
                parameters.push((
                    "controller.v_ref".to_owned(),
                    ParameterValue::Real(v_ref, twr_cosim::ssp::unit_of(controller, "v_ref")),
                ));
            }
            order.push(run.name.clone());
            sets.insert(
                run.name.clone(),
                ParameterSet {
                    name: run.name.clone(),
                    parameters,
                    units: Vec::new(),
                },
            );
        }
    }
    Ok(order.into_iter().filter_map(|n| sets.remove(&n)).collect())
}

/// Writes `out_dir/<plant>-<controller>.ssp` holding the two `.fmu` archives (as packed),
/// the system structure and the parameter sets of `suites`; returns its path.
pub fn pack_closed_loop(
    plant_fmu: &Path,
    controller_fmu: &Path,
    suites: &[(&str, &str)],
    out_dir: &Path,
) -> Result<PathBuf> {
    let read_md = |fmu: &Path| -> Result<(ModelDescription, String)> {
        let file = File::open(fmu).with_context(|| format!("cannot open {}", fmu.display()))?;
        let mut zip = zip::ZipArchive::new(io::BufReader::new(file))
            .with_context(|| format!("{} is not a zip archive", fmu.display()))?;
        let mut text = String::new();
        io::Read::read_to_string(&mut zip.by_name("modelDescription.xml")?, &mut text)?;
        let md = ModelDescription::parse(&text)?;
        let id = md.model_identifier()?.to_owned();
        Ok((md, id))
    };
    let (plant, plant_id) = read_md(plant_fmu)?;
    let (controller, controller_id) = read_md(controller_fmu)?;
    let sets = parameter_sets(&plant, &controller, suites)?;
    let stop_time = controller.default_experiment.stop_time.unwrap_or(10.0);
    let step = controller.default_experiment.step_size.unwrap_or(1e-3);
    let plant_source = format!("resources/{plant_id}.fmu");
    let controller_source = format!("resources/{controller_id}.fmu");
    let ssd = system_structure(
        (&plant, &plant_source),
        (&controller, &controller_source),
        sets.first(),
        (stop_time, step),
    );
    fs::create_dir_all(out_dir).with_context(|| format!("cannot create {}", out_dir.display()))?;
    let name = format!("{plant_id}-{controller_id}.ssp");
    let destination = out_dir.join(&name);
    let partial = out_dir.join(format!(".{name}.partial"));
    crate::fmu_archive::write_zip(&partial, &destination, |zip| {
        let deflated = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(0o644);
        // The FMUs are zip archives already: stored, not compressed again.
        let stored = deflated.compression_method(CompressionMethod::Stored);
        zip.start_file("SystemStructure.ssd", deflated)?;
        zip.write_all(ssd.as_bytes())?;
        for (source, fmu) in [
            (&plant_source, plant_fmu),
            (&controller_source, controller_fmu),
        ] {
            zip.start_file(source.as_str(), stored)?;
            zip.write_all(&fs::read(fmu)?)?;
        }
        for set in &sets {
            zip.start_file(format!("resources/{}.ssv", set.name), deflated)?;
            zip.write_all(parameter_values(set).as_bytes())?;
        }
        // Every set once more, split by component under the FMU's own names: the
        // first is bound on the components; the others are there for readers that take
        // only component bindings (libcosim: point the two bindings at another set).
        for set in &sets {
            for element in ["plant", "controller"] {
                // Written even when empty, so that each set has both parts.
                zip.start_file(component_set_source(&set.name, element), deflated)?;
                zip.write_all(parameter_values(&component_part(set, element)).as_bytes())?;
            }
        }
        Ok(())
    })?;
    Ok(destination)
}
