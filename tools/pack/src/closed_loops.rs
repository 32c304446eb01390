//! The closed loops as `.ssp` archives: one per plant + controller pair, and one per
//! controller with the robot's hardware (plant, drive, controller, encoder, IMU), each
//! with one parameter set per thesis scenario run of that controller (see
//! [`twr_cosim::ssp`] for what the documents hold).

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use twr_cosim::signal::Signal;
use twr_cosim::ssp::{
    Element, ParameterSet, ParameterValue, component_part, component_set_source, parameter_values,
    portable, system_structure, system_structure_of, typed,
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

fn read_md(fmu: &Path) -> Result<(ModelDescription, String)> {
    let file = File::open(fmu).with_context(|| format!("cannot open {}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(io::BufReader::new(file))
        .with_context(|| format!("{} is not a zip archive", fmu.display()))?;
    let mut text = String::new();
    io::Read::read_to_string(&mut zip.by_name("modelDescription.xml")?, &mut text)?;
    let md = ModelDescription::parse(&text)?;
    let id = md.model_identifier()?.to_owned();
    Ok((md, id))
}

/// Writes `out_dir/<plant>-<controller>.ssp` holding the two `.fmu` archives (as packed),
/// the system structure and the parameter sets of `suites`; returns its path.
pub fn pack_closed_loop(
    plant_fmu: &Path,
    controller_fmu: &Path,
    suites: &[(&str, &str)],
    out_dir: &Path,
) -> Result<PathBuf> {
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
    write_ssp(
        &format!("{plant_id}-{controller_id}.ssp"),
        &ssd,
        &[("plant", plant_fmu), ("controller", controller_fmu)],
        &sets,
        out_dir,
    )
}

/// The FMUs of a loop with the robot's hardware ([`twr_studies::platform`]).
#[derive(Clone, Copy, Debug)]
pub struct PlatformFmus<'a> {
    /// TwrPlant.
    pub plant: &'a Path,
    /// The controller.
    pub controller: &'a Path,
    /// TwrDrive.
    pub drive: &'a Path,
    /// TwrImu.
    pub imu: &'a Path,
    /// TwrEncoder.
    pub encoder: &'a Path,
}

/// The name of a set with every hardware effect off.
pub fn ideal_set_name(set: &str) -> String {
    format!("{set}-ideal")
}

/// Writes `out_dir/<plant>-<controller>-platform.ssp`: the five FMUs wired as
/// [`twr_studies::platform`] has them, with the parameter sets of the two-FMU loop (the
/// hardware at its FMUs' start values) and, for each, `<set>-ideal` with every hardware
/// effect off ([`twr_studies::platform::IDEAL`]: the two-FMU loop bit for bit under
/// Gauss-Seidel); returns its path.
pub fn pack_platform_loop(
    fmus: PlatformFmus,
    suites: &[(&str, &str)],
    out_dir: &Path,
) -> Result<PathBuf> {
    let paths = [
        fmus.plant,
        fmus.drive,
        fmus.controller,
        fmus.encoder,
        fmus.imu,
    ];
    let mut mds = Vec::new();
    for path in paths {
        mds.push(read_md(path)?);
    }
    let [(plant, plant_id), _, (controller, controller_id), ..] = &mds[..] else {
        unreachable!("five descriptions were read");
    };
    let mut sets = Vec::new();
    for set in parameter_sets(plant, controller, suites)? {
        let mut ideal = set.clone();
        ideal.name = ideal_set_name(&set.name);
        for (name, value) in twr_studies::platform::IDEAL {
            let (element, variable) = name.split_once('.').expect("element.variable");
            let index = twr_studies::platform::ELEMENTS
                .iter()
                .position(|e| *e == element)
                .expect("an element of the loop");
            let md = &mds[index].0;
            let (variable, value) = portable(md, variable, typed(md, variable, value)?);
            ideal
                .parameters
                .push((format!("{element}.{variable}"), value));
        }
        sets.push(set);
        sets.push(ideal);
    }
    let stop_time = controller.default_experiment.stop_time.unwrap_or(10.0);
    let step = controller.default_experiment.step_size.unwrap_or(1e-3);
    let sources: Vec<String> = mds
        .iter()
        .map(|(_, id)| format!("resources/{id}.fmu"))
        .collect();
    let elements: Vec<Element> = twr_studies::platform::ELEMENTS
        .iter()
        .zip(&mds)
        .zip(&sources)
        .map(|((name, (md, _)), source)| Element { name, md, source })
        .collect();
    let connections: Vec<_> = twr_studies::platform::connections(controller)
        .into_iter()
        .map(|(from, to)| {
            let split = |s: &str| {
                let (e, v) = s.split_once('.').expect("element.variable");
                (e.to_owned(), v.to_owned())
            };
            (split(&from), split(&to))
        })
        .collect();
    let name = format!("{plant_id}_{controller_id}_platform");
    let ssd = system_structure_of(
        (
            &name,
            "The robot with its hardware (thesis ch. 7.1): the plant, the drive (both wheel motors), the controller, the wheel encoder and the IMU; the controller reads the sensors, the drive turns its torque into the plant's",
        ),
        &elements,
        &connections,
        sets.first(),
        (stop_time, step),
    );
    let files: Vec<(&str, &Path)> = twr_studies::platform::ELEMENTS
        .iter()
        .copied()
        .zip(paths)
        .collect();
    write_ssp(
        &format!("{plant_id}-{controller_id}-platform.ssp"),
        &ssd,
        &files,
        &sets,
        out_dir,
    )
}

/// Writes the archive `out_dir/name`: the system structure, each element's FMU under
/// `resources/<id>.fmu`, every set whole and split by element.
fn write_ssp(
    name: &str,
    ssd: &str,
    elements: &[(&str, &Path)],
    sets: &[ParameterSet],
    out_dir: &Path,
) -> Result<PathBuf> {
    fs::create_dir_all(out_dir).with_context(|| format!("cannot create {}", out_dir.display()))?;
    let destination = out_dir.join(name);
    let partial = out_dir.join(format!(".{name}.partial"));
    let mut sources = Vec::new();
    for (_, fmu) in elements {
        sources.push(format!("resources/{}.fmu", read_md(fmu)?.1));
    }
    crate::fmu_archive::write_zip(&partial, &destination, |zip| {
        let deflated = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(0o644);
        // The FMUs are zip archives already: stored, not compressed again.
        let stored = deflated.compression_method(CompressionMethod::Stored);
        zip.start_file("SystemStructure.ssd", deflated)?;
        zip.write_all(ssd.as_bytes())?;
        for (source, (_, fmu)) in sources.iter().zip(elements) {
            zip.start_file(source.as_str(), stored)?;
            zip.write_all(&fs::read(fmu)?)?;
        }
        for set in sets {
            zip.start_file(format!("resources/{}.ssv", set.name), deflated)?;
            zip.write_all(parameter_values(set).as_bytes())?;
        }
        // Every set once more, split by component under the FMU's own names: the
        // first is bound on the components; the others are there for readers that take
        // only component bindings (libcosim: point the bindings at another set).
        for set in sets {
            for (element, _) in elements {
                // Written even when empty, so that each set has every part.
                zip.start_file(component_set_source(&set.name, element), deflated)?;
                zip.write_all(parameter_values(&component_part(set, element)).as_bytes())?;
            }
        }
        Ok(())
    })?;
    Ok(destination)
}
