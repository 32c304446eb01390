//! Leak and memory check driver (issue 7): loads an FMU's shared library through
//! `twr_fmi2::import` like a real importer and runs N full life cycles on it:
//! instantiate, set every parameter and input to its start value, setup, enter and exit
//! initialization, ~20 doSteps with inputs set and outputs read, get the FMU state,
//! serialize, deserialize, restore and free both states, terminate, free the instance;
//! directional derivatives where provided; and for a Model Exchange FMU the same life
//! cycle through the ME functions (events, 20 explicit Euler steps, indicators).
//! With `--fmi 3` the same binary through its fmi3 functions instead: instantiate for
//! Co-Simulation, start values, enter initialization with the experiment, exit, 20
//! doSteps with inputs set and outputs read, get/serialize/deserialize/set/free the FMU
//! state, terminate, free (and an FMU state left to fmi3FreeInstance now and then).
//! Run it under valgrind or LeakSanitizer (`tools/leak-check`).
//!
//! `cargo run --release -p twr-tools --example fmu_cycles -- FMU N [--fmi 2|3]`, where
//! FMU is a path to `lib<name>.so` or a modelIdentifier (`TwrPlant`, ...) whose library is
//! built in the same profile.

use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};
use twr_import::model_description::{Causality, ModelDescription, VariableKind};
use twr_import::{
    Fmi2Instance, Fmi2Library, Fmi3Instance, Fmi3Library, InstantiateOptions, built_library,
};
use twr_pack::registry::REGISTRY;

/// Steps per cycle.
const STEPS: usize = 20;
/// Communication step (s).
const H: f64 = 0.01;

fn library_path(arg: &str) -> Result<PathBuf> {
    if let Some(entry) = REGISTRY.iter().find(|e| e.model_identifier == arg) {
        return built_library(entry.lib_name).with_context(|| {
            format!(
                "lib{}.so is not built next to this example: cargo build --release -p {}",
                entry.lib_name,
                entry.package()
            )
        });
    }
    let path = PathBuf::from(arg);
    if !path.is_file() {
        bail!("{arg} is neither a modelIdentifier nor a library file");
    }
    Ok(path)
}

/// Real parameters and inputs with their start values, by value reference.
struct StartValues {
    parameters: (Vec<u32>, Vec<f64>),
    inputs: (Vec<u32>, Vec<f64>),
    outputs: Vec<u32>,
}

fn start_values(md: &ModelDescription) -> StartValues {
    let mut s = StartValues {
        parameters: (Vec::new(), Vec::new()),
        inputs: (Vec::new(), Vec::new()),
        outputs: Vec::new(),
    };
    for v in &md.variables {
        let VariableKind::Real { start, .. } = &v.kind else {
            continue;
        };
        match (v.causality, start) {
            (Causality::Parameter, Some(x)) => {
                s.parameters.0.push(v.value_reference);
                s.parameters.1.push(*x);
            }
            (Causality::Input, Some(x)) => {
                s.inputs.0.push(v.value_reference);
                s.inputs.1.push(*x);
            }
            (Causality::Output, _) => s.outputs.push(v.value_reference),
            _ => {}
        }
    }
    s
}

fn cycle(lib: &Arc<Fmi2Library>, md: &ModelDescription, sv: &StartValues, i: usize) -> Result<()> {
    let inst =
        Fmi2Instance::instantiate(lib, &format!("cycle{i}"), &md.guid, "", i.is_multiple_of(2))?;
    inst.set_real(&sv.parameters.0, &sv.parameters.1)?;
    inst.set_real(&sv.inputs.0, &sv.inputs.1)?;
    inst.setup_experiment(Some(1e-6), 0.0, Some(10.0))?;
    inst.enter_initialization_mode()?;
    inst.set_real(&sv.inputs.0, &sv.inputs.1)?;
    inst.exit_initialization_mode()?;
    let mut t = 0.0;
    let mut saved = None;
    let mut outputs = vec![0.0; sv.outputs.len()];
    for k in 0..STEPS {
        inst.set_real(&sv.inputs.0, &sv.inputs.1)?;
        inst.do_step(t, H, true)?;
        t = (k + 1) as f64 * H;
        inst.get_real(&sv.outputs, &mut outputs)?;
        if k == STEPS / 2 {
            saved = Some(inst.get_fmu_state()?);
        }
    }
    let saved = saved.expect("a state was saved");
    let bytes = inst.serialize_fmu_state(&saved)?;
    let restored = inst.deserialize_fmu_state(&bytes)?;
    inst.set_fmu_state(&restored)?;
    inst.free_fmu_state(restored)?;
    inst.free_fmu_state(saved)?;
    // Leave one state to fmi2FreeInstance now and then.
    if i.is_multiple_of(7) {
        std::mem::forget(inst.get_fmu_state()?);
    }
    if provides_directional_derivative(md) {
        let mut d = vec![0.0; sv.outputs.len()];
        inst.get_directional_derivative(
            &sv.outputs,
            &sv.inputs.0,
            &vec![1.0; sv.inputs.0.len()],
            &mut d,
        )?;
    }
    inst.terminate()?;
    // Dropping frees the instance (fmi2FreeInstance).
    drop(inst);
    if md.model_exchange_identifier.is_some() {
        model_exchange_cycle(lib, md, sv, i)?;
    }
    Ok(())
}

fn provides_directional_derivative(md: &ModelDescription) -> bool {
    md.co_simulation
        .as_ref()
        .is_some_and(|cs| cs.provides_directional_derivative)
}

/// One Model Exchange life cycle: initialization, the first event, 20 explicit Euler
/// steps through fmi2SetTime/SetContinuousStates/GetDerivatives/GetEventIndicators/
/// CompletedIntegratorStep, an event, directional derivatives, an FMU state round trip.
fn model_exchange_cycle(
    lib: &Arc<Fmi2Library>,
    md: &ModelDescription,
    sv: &StartValues,
    i: usize,
) -> Result<()> {
    let inst = Fmi2Instance::instantiate_with(
        lib,
        &format!("me{i}"),
        &md.guid,
        "",
        InstantiateOptions {
            model_exchange: true,
            logging_on: i.is_multiple_of(2),
            ..InstantiateOptions::default()
        },
    )?;
    inst.set_real(&sv.parameters.0, &sv.parameters.1)?;
    inst.setup_experiment(None, 0.0, None)?;
    inst.enter_initialization_mode()?;
    inst.set_real(&sv.inputs.0, &sv.inputs.1)?;
    inst.exit_initialization_mode()?;
    inst.new_discrete_states()?;
    inst.enter_continuous_time_mode()?;
    let n = md.derivatives.len();
    let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
    let mut z = vec![0.0; md.number_of_event_indicators];
    inst.get_continuous_states(&mut x)?;
    let states: Vec<u32> = md
        .continuous_states()
        .iter()
        .map(|&(s, _)| md.variables[s].value_reference)
        .collect();
    for k in 0..STEPS {
        inst.get_derivatives(&mut dx)?;
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += 1e-3 * di;
        }
        inst.set_time((k + 1) as f64 * 1e-3)?;
        inst.set_continuous_states(&x)?;
        inst.get_event_indicators(&mut z)?;
        inst.completed_integrator_step(true)?;
        if k == STEPS / 2 {
            let saved = inst.get_fmu_state()?;
            let bytes = inst.serialize_fmu_state(&saved)?;
            let restored = inst.deserialize_fmu_state(&bytes)?;
            inst.set_fmu_state(&restored)?;
            inst.free_fmu_state(restored)?;
            inst.free_fmu_state(saved)?;
            let mut d = vec![0.0; n];
            let derivatives: Vec<u32> = md
                .derivatives
                .iter()
                .map(|u| md.variables[u.index - 1].value_reference)
                .collect();
            inst.get_directional_derivative(&derivatives, &states, &vec![1.0; n], &mut d)?;
        }
    }
    inst.enter_event_mode()?;
    inst.new_discrete_states()?;
    inst.terminate()?;
    Ok(())
}

/// One FMI 3.0 Co-Simulation life cycle through the fmi3 functions of the same binary.
fn cycle3(lib: &Arc<Fmi3Library>, md: &ModelDescription, sv: &StartValues, i: usize) -> Result<()> {
    let options = InstantiateOptions {
        logging_on: i.is_multiple_of(2),
        ..InstantiateOptions::default()
    };
    let inst = Fmi3Instance::instantiate(
        lib,
        &format!("cycle{i}"),
        &md.guid,
        "/tmp/resources/",
        options,
    )?;
    inst.set_float64(&sv.parameters.0, &sv.parameters.1)?;
    inst.set_float64(&sv.inputs.0, &sv.inputs.1)?;
    inst.enter_initialization_mode(Some(1e-6), 0.0, Some(10.0))?;
    inst.set_float64(&sv.inputs.0, &sv.inputs.1)?;
    inst.exit_initialization_mode()?;
    let mut outputs = vec![0.0; sv.outputs.len()];
    let mut saved = None;
    for k in 0..STEPS {
        inst.set_float64(&sv.inputs.0, &sv.inputs.1)?;
        let outcome = inst.do_step(k as f64 * H, H)?;
        anyhow::ensure!(!outcome.terminate, "the run ended at step {k}");
        inst.get_float64(&sv.outputs, &mut outputs)?;
        if k == STEPS / 2 {
            // fmi3GetFMUState + SerializedFMUStateSize + SerializeFMUState + FreeFMUState.
            saved = Some(inst.serialized_state()?);
        }
    }
    // fmi3DeserializeFMUState + SetFMUState + FreeFMUState.
    inst.restore_serialized_state(&saved.expect("a state was saved"))?;
    // Leave one state to fmi3FreeInstance now and then.
    if i.is_multiple_of(7) {
        let mut state = std::ptr::null_mut();
        // SAFETY: a live instance and a valid out-pointer.
        let s = unsafe { (lib.functions.get_fmu_state)(inst.raw(), &mut state) };
        anyhow::ensure!(s == 0 && !state.is_null(), "fmi3GetFMUState: status {s}");
    }
    inst.terminate()?;
    // Dropping frees the instance (fmi3FreeInstance).
    drop(inst);
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (fmu, n, fmi) = match args.as_slice() {
        [fmu, n] => (fmu, n, "2"),
        [fmu, n, flag, v] if flag == "--fmi" => (fmu, n, v.as_str()),
        _ => bail!("usage: fmu_cycles FMU_PATH_OR_ID N [--fmi 2|3]"),
    };
    let n: usize = n.parse().context("N")?;
    let path = library_path(fmu)?;
    match fmi {
        "2" => main2(fmu, n, &path),
        "3" => main3(n, &path),
        other => bail!("--fmi {other}: 2 or 3"),
    }
}

/// N FMI 3.0 cycles of the library at `path`.
fn main3(n: usize, path: &std::path::Path) -> Result<()> {
    // Loaded once and kept until exit, like the FMI 2.0 library below.
    static LIB: OnceLock<Arc<Fmi3Library>> = OnceLock::new();
    let lib = Arc::new(Fmi3Library::load(path)?);
    let lib = LIB.get_or_init(|| lib);
    type Text = unsafe extern "C" fn() -> *const std::ffi::c_char;
    // SAFETY: twr-fmi3's signature of twrModelDescription3.
    let text = unsafe { lib.symbol::<Text>("twrModelDescription3") }
        .context("the library exports no twrModelDescription3")?;
    // SAFETY: a static NUL-terminated string or NULL (checked).
    let xml = unsafe {
        let p = text();
        anyhow::ensure!(!p.is_null(), "twrModelDescription3 returned NULL");
        std::ffi::CStr::from_ptr(p)
    };
    let md = ModelDescription::parse(xml.to_str()?)?;
    let sv = start_values(&md);
    let start = std::time::Instant::now();
    for i in 0..n {
        cycle3(lib, &md, &sv, i).with_context(|| format!("FMI 3.0 cycle {i}"))?;
    }
    println!(
        "{} (FMI 3.0): {n} cycles ({} steps each) in {:.2} s",
        md.model_name,
        STEPS,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// N FMI 2.0 cycles (Co-Simulation, and Model Exchange where provided).
fn main2(fmu: &str, n: usize, path: &std::path::Path) -> Result<()> {
    // Loaded once and kept until exit: the library caches the text twrModelDescription
    // returns in a static, which dlclose would leave unreachable (20 kB per load).
    static LIB: OnceLock<Arc<Fmi2Library>> = OnceLock::new();
    let lib = Arc::new(Fmi2Library::load(path)?);
    let lib = LIB.get_or_init(|| lib);
    let artifacts = lib
        .artifacts(fmu)
        .context("the library exports no twrModelDescription")?;
    let md = ModelDescription::parse(&artifacts.model_description)?;
    let sv = start_values(&md);
    let start = std::time::Instant::now();
    for i in 0..n {
        cycle(lib, &md, &sv, i).with_context(|| format!("cycle {i}"))?;
    }
    println!(
        "{}: {n} cycles ({} steps each) in {:.2} s",
        md.model_name,
        STEPS,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
