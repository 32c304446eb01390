//! An instance of either standard behind one interface, for masters that wire FMUs by
//! name across versions (a 3.0 plant with a 2.0 controller) and for checkers: [`Slave`]
//! (Co-Simulation, and the Model Exchange calls a checker needs).
//!
//! What differs between the standards is hidden here: FMI 2.0 sets up the experiment in
//! its own call, FMI 3.0 passes it to fmi3EnterInitializationMode (kept until then); FMI
//! 2.0 reads enumerations as Integer, FMI 3.0 as Int64; a run that ends inside a step is
//! fmi2Discard + fmi2Terminated in 2.0 and terminateSimulation in 3.0.

use std::cell::Cell;
use std::sync::Arc;

use twr_fmi2::types::{Fmi2Status, Fmi2StatusKind};

use crate::archive::OpenedFmu;
use crate::fmi3::{Fmi3Instance, Fmi3Library};
use crate::instance::{EventInfo, Fmi2Instance, InstantiateOptions, LogMessage};
use crate::library::{Fmi2Library, ImportError};
use crate::model_description::VariableKind;

/// How a communication step ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepEnd {
    /// At `t + h`.
    Complete,
    /// The FMU ended the run inside the step (fmi2Discard, or fmi3's terminateSimulation).
    Ended {
        /// Its last successful time \[s\].
        time: f64,
        /// It asked to end the simulation (fmi2Terminated; always true in FMI 3.0).
        terminated: bool,
    },
}

/// The experiment an FMI 3.0 instance gets at fmi3EnterInitializationMode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Experiment {
    tolerance: Option<f64>,
    start: f64,
    stop: Option<f64>,
}

/// An FMI 3.0 instance with what the FMI 2.0-shaped calls need.
#[derive(Debug)]
pub struct Fmi3Slave {
    /// The instance.
    pub instance: Fmi3Instance,
    /// The value references of enumeration variables (accessed as Int64).
    enumerations: Vec<u32>,
    experiment: Cell<Experiment>,
}

/// A Co-Simulation instance of an FMI 2.0 or FMI 3.0 FMU.
#[derive(Debug)]
pub enum Slave {
    /// FMI 2.0.
    V2(Fmi2Instance),
    /// FMI 3.0.
    V3(Fmi3Slave),
}

/// The loaded library of an FMU of either standard, for a master or a checker that
/// creates many instances of one FMU (loaded once, shared by them).
#[derive(Clone, Debug)]
pub enum SlaveLibrary {
    /// FMI 2.0.
    V2(Arc<Fmi2Library>),
    /// FMI 3.0.
    V3(Arc<Fmi3Library>),
}

impl SlaveLibrary {
    /// Loads the FMU's Co-Simulation library, by the standard its model description names.
    pub fn load(fmu: &OpenedFmu) -> Result<SlaveLibrary, ImportError> {
        Ok(if fmu.model_description.fmi_version == "3.0" {
            SlaveLibrary::V3(Arc::new(Fmi3Library::load(&fmu.library_path)?))
        } else {
            SlaveLibrary::V2(Arc::new(Fmi2Library::load(&fmu.library_path)?))
        })
    }

    /// Loads the FMU's Model Exchange library (its own modelIdentifier, which may differ
    /// from the Co-Simulation one), checked first by [`OpenedFmu::model_exchange_library`].
    pub fn load_model_exchange(fmu: &OpenedFmu) -> Result<SlaveLibrary, ImportError> {
        let path = fmu
            .model_exchange_library()
            .map_err(|e| ImportError::Load {
                path: fmu.root.clone(),
                reason: format!("{e:#}"),
            })?;
        Ok(if fmu.model_description.fmi_version == "3.0" {
            SlaveLibrary::V3(Arc::new(Fmi3Library::load(&path)?))
        } else {
            SlaveLibrary::V2(Arc::new(Fmi2Library::load(&path)?))
        })
    }

    /// A new Co-Simulation instance (or, with `options.model_exchange`, Model Exchange).
    pub fn instantiate(
        &self,
        fmu: &OpenedFmu,
        instance_name: &str,
        options: InstantiateOptions,
    ) -> Result<Slave, ImportError> {
        let md = &fmu.model_description;
        let _call = crate::watchdog::call(match self {
            SlaveLibrary::V2(_) => &"fmi2Instantiate",
            SlaveLibrary::V3(_) if options.model_exchange => &"fmi3InstantiateModelExchange",
            SlaveLibrary::V3(_) => &"fmi3InstantiateCoSimulation",
        });
        match self {
            SlaveLibrary::V3(library) => {
                let instance = Fmi3Instance::instantiate(
                    library,
                    instance_name,
                    &md.guid,
                    &fmu.resource_path,
                    options,
                )?;
                let enumerations = md
                    .variables
                    .iter()
                    .filter(|v| matches!(v.kind, VariableKind::Enumeration { .. }))
                    .map(|v| v.value_reference)
                    .collect();
                Ok(Slave::V3(Fmi3Slave {
                    instance,
                    enumerations,
                    experiment: Cell::default(),
                }))
            }
            SlaveLibrary::V2(library) => Ok(Slave::V2(Fmi2Instance::instantiate_with(
                library,
                instance_name,
                &md.guid,
                &fmu.resource_uri,
                options,
            )?)),
        }
    }
}

impl Slave {
    /// Marks a call for the watchdog, named as the standard of this instance names it.
    #[inline]
    fn watched(
        &self,
        fmi2: &'static &'static str,
        fmi3: &'static &'static str,
    ) -> crate::watchdog::Call {
        crate::watchdog::call(match self {
            Slave::V2(_) => fmi2,
            Slave::V3(_) => fmi3,
        })
    }

    /// Instantiates the FMU for Co-Simulation, by the standard its model description
    /// names, from its library (loaded on the first instantiation and kept while `fmu`
    /// lives: [`OpenedFmu::co_simulation_library`]).
    pub fn instantiate(
        fmu: &OpenedFmu,
        instance_name: &str,
        options: InstantiateOptions,
    ) -> Result<Slave, ImportError> {
        fmu.co_simulation_library()?
            .instantiate(fmu, instance_name, options)
    }

    /// "2.0" or "3.0".
    pub fn fmi_version(&self) -> &'static str {
        match self {
            Slave::V2(_) => "2.0",
            Slave::V3(_) => "3.0",
        }
    }

    /// The FMI 2.0 instance, if it is one.
    pub fn as_fmi2(&self) -> Option<&Fmi2Instance> {
        match self {
            Slave::V2(i) => Some(i),
            Slave::V3(_) => None,
        }
    }

    /// The experiment: fmi2SetupExperiment, or kept for fmi3EnterInitializationMode.
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2SetupExperiment", &"fmi3EnterInitializationMode");
        match self {
            Slave::V2(i) => i.setup_experiment(tolerance, start, stop),
            Slave::V3(s) => {
                s.experiment.set(Experiment {
                    tolerance,
                    start,
                    stop,
                });
                Ok(())
            }
        }
    }

    /// EnterInitializationMode (FMI 3.0: with the experiment of [`Self::setup_experiment`]).
    pub fn enter_initialization_mode(&self) -> Result<(), ImportError> {
        let _call = self.watched(
            &"fmi2EnterInitializationMode",
            &"fmi3EnterInitializationMode",
        );
        match self {
            Slave::V2(i) => i.enter_initialization_mode(),
            Slave::V3(s) => {
                let e = s.experiment.get();
                s.instance
                    .enter_initialization_mode(e.tolerance, e.start, e.stop)
            }
        }
    }

    /// ExitInitializationMode.
    pub fn exit_initialization_mode(&self) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2ExitInitializationMode", &"fmi3ExitInitializationMode");
        match self {
            Slave::V2(i) => i.exit_initialization_mode(),
            Slave::V3(s) => s.instance.exit_initialization_mode(),
        }
    }

    /// Terminate.
    pub fn terminate(&self) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2Terminate", &"fmi3Terminate");
        match self {
            Slave::V2(i) => i.terminate(),
            Slave::V3(s) => s.instance.terminate(),
        }
    }

    /// Reset.
    pub fn reset(&self) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2Reset", &"fmi3Reset");
        match self {
            Slave::V2(i) => i.reset(),
            Slave::V3(s) => s.instance.reset(),
        }
    }

    /// Real (Float64) values.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2GetReal", &"fmi3GetFloat64");
        match self {
            Slave::V2(i) => i.get_real(vrs, out),
            Slave::V3(s) => s.instance.get_float64(vrs, out),
        }
    }

    /// Sets Real (Float64) values.
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2SetReal", &"fmi3SetFloat64");
        match self {
            Slave::V2(i) => i.set_real(vrs, values),
            Slave::V3(s) => s.instance.set_float64(vrs, values),
        }
    }

    /// Integer and enumeration values (FMI 3.0: Int32, and Int64 for enumerations).
    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2GetInteger", &"fmi3GetInt32");
        match self {
            Slave::V2(i) => i.get_integer(vrs, out),
            Slave::V3(s) => {
                for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
                    if s.enumerations.contains(&vr) {
                        let mut v = [0i64];
                        s.instance.get_int64(&[vr], &mut v)?;
                        *o = i32::try_from(v[0]).map_err(|_| ImportError::Status {
                            function: "fmi3GetInt64",
                            status: Fmi2Status::Error,
                            log: format!("enumeration value {} does not fit in 32 bits", v[0]),
                        })?;
                    } else {
                        s.instance.get_int32(&[vr], std::slice::from_mut(o))?;
                    }
                }
                Ok(())
            }
        }
    }

    /// Sets Integer and enumeration values (FMI 3.0: Int32, and Int64 for enumerations).
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2SetInteger", &"fmi3SetInt32");
        match self {
            Slave::V2(i) => i.set_integer(vrs, values),
            Slave::V3(s) => {
                for (&vr, &v) in vrs.iter().zip(values) {
                    if s.enumerations.contains(&vr) {
                        s.instance.set_int64(&[vr], &[i64::from(v)])?;
                    } else {
                        s.instance.set_int32(&[vr], &[v])?;
                    }
                }
                Ok(())
            }
        }
    }

    /// Boolean values.
    pub fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2GetBoolean", &"fmi3GetBoolean");
        match self {
            Slave::V2(i) => i.get_boolean(vrs, out),
            Slave::V3(s) => s.instance.get_boolean(vrs, out),
        }
    }

    /// Sets Boolean values.
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2SetBoolean", &"fmi3SetBoolean");
        match self {
            Slave::V2(i) => i.set_boolean(vrs, values),
            Slave::V3(s) => s.instance.set_boolean(vrs, values),
        }
    }

    /// String values.
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>, ImportError> {
        let _call = self.watched(&"fmi2GetString", &"fmi3GetString");
        match self {
            Slave::V2(i) => i.get_string(vrs),
            Slave::V3(s) => s.instance.get_string(vrs),
        }
    }

    /// Sets String values.
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2SetString", &"fmi3SetString");
        match self {
            Slave::V2(i) => i.set_string(vrs, values),
            Slave::V3(s) => s.instance.set_string(vrs, values),
        }
    }

    /// DoStep from `t` over `h` (s).
    pub fn do_step(&self, t: f64, h: f64) -> Result<StepEnd, ImportError> {
        let _call = self.watched(&"fmi2DoStep", &"fmi3DoStep");
        match self {
            Slave::V2(i) => match i.do_step(t, h, true)? {
                Fmi2Status::Ok | Fmi2Status::Warning => Ok(StepEnd::Complete),
                Fmi2Status::Discard => Ok(StepEnd::Ended {
                    time: i.get_real_status(Fmi2StatusKind::LastSuccessfulTime)?,
                    terminated: i.get_boolean_status(Fmi2StatusKind::Terminated)?,
                }),
                status => Err(ImportError::Status {
                    function: "fmi2DoStep",
                    status,
                    log: "an asynchronous step (fmi2Pending) is not supported".to_owned(),
                }),
            },
            Slave::V3(s) => {
                let outcome = s.instance.do_step(t, h)?;
                if outcome.terminate {
                    Ok(StepEnd::Ended {
                        time: outcome.last_successful_time,
                        terminated: true,
                    })
                } else if outcome.early_return || outcome.event_handling_needed {
                    // Instantiated without early return and event mode: neither may happen.
                    Err(ImportError::Status {
                        function: "fmi3DoStep",
                        status: Fmi2Status::Error,
                        log: "returned early or asked for event handling, which this master did not allow".to_owned(),
                    })
                } else {
                    Ok(StepEnd::Complete)
                }
            }
        }
    }

    /// GetDirectionalDerivative of the `unknown` over the `known` variables along `seed`.
    pub fn get_directional_derivative(
        &self,
        unknown: &[u32],
        known: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), ImportError> {
        let _call = self.watched(
            &"fmi2GetDirectionalDerivative",
            &"fmi3GetDirectionalDerivative",
        );
        match self {
            Slave::V2(i) => i.get_directional_derivative(unknown, known, seed, out),
            Slave::V3(s) => s
                .instance
                .get_directional_derivative(unknown, known, seed, out),
        }
    }

    /// Model Exchange: EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&self) -> Result<(), ImportError> {
        let _call = self.watched(
            &"fmi2EnterContinuousTimeMode",
            &"fmi3EnterContinuousTimeMode",
        );
        match self {
            Slave::V2(i) => i.enter_continuous_time_mode(),
            Slave::V3(s) => s.instance.enter_continuous_time_mode(),
        }
    }

    /// Model Exchange: fmi2NewDiscreteStates / fmi3UpdateDiscreteStates.
    pub fn update_discrete_states(&self) -> Result<EventInfo, ImportError> {
        let _call = self.watched(&"fmi2NewDiscreteStates", &"fmi3UpdateDiscreteStates");
        match self {
            Slave::V2(i) => i.new_discrete_states(),
            Slave::V3(s) => s.instance.update_discrete_states(),
        }
    }

    /// Model Exchange: SetTime.
    pub fn set_time(&self, time: f64) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2SetTime", &"fmi3SetTime");
        match self {
            Slave::V2(i) => i.set_time(time),
            Slave::V3(s) => s.instance.set_time(time),
        }
    }

    /// Model Exchange: SetContinuousStates.
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2SetContinuousStates", &"fmi3SetContinuousStates");
        match self {
            Slave::V2(i) => i.set_continuous_states(x),
            Slave::V3(s) => s.instance.set_continuous_states(x),
        }
    }

    /// Model Exchange: GetContinuousStates.
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2GetContinuousStates", &"fmi3GetContinuousStates");
        match self {
            Slave::V2(i) => i.get_continuous_states(out),
            Slave::V3(s) => s.instance.get_continuous_states(out),
        }
    }

    /// Model Exchange: GetDerivatives / GetContinuousStateDerivatives.
    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2GetDerivatives", &"fmi3GetContinuousStateDerivatives");
        match self {
            Slave::V2(i) => i.get_derivatives(out),
            Slave::V3(s) => s.instance.get_derivatives(out),
        }
    }

    /// The instance's FMU state as bytes (FMI 2.0: fmi2GetFMUstate +
    /// fmi2SerializeFMUstate + fmi2FreeFMUstate; FMI 3.0: the same three of fmi3).
    pub fn serialized_state(&self) -> Result<Vec<u8>, ImportError> {
        let _call = self.watched(&"fmi2SerializeFMUstate", &"fmi3SerializeFMUState");
        match self {
            Slave::V2(i) => {
                let state = i.get_fmu_state()?;
                let bytes = i.serialize_fmu_state(&state);
                let freed = i.free_fmu_state(state);
                let bytes = bytes?;
                freed.map(|()| bytes)
            }
            Slave::V3(s) => s.instance.serialized_state(),
        }
    }

    /// Continues from bytes of [`Self::serialized_state`] (deserialize, set, free).
    pub fn restore_serialized_state(&self, bytes: &[u8]) -> Result<(), ImportError> {
        let _call = self.watched(&"fmi2DeSerializeFMUstate", &"fmi3DeserializeFMUState");
        match self {
            Slave::V2(i) => {
                let state = i.deserialize_fmu_state(bytes)?;
                let set = i.set_fmu_state(&state);
                let freed = i.free_fmu_state(state);
                set.and(freed)
            }
            Slave::V3(s) => s.instance.restore_serialized_state(bytes),
        }
    }

    /// A copy of every message logged so far.
    pub fn log_messages(&self) -> Vec<LogMessage> {
        match self {
            Slave::V2(i) => i.log_messages(),
            Slave::V3(s) => s.instance.log_messages(),
        }
    }

    /// Removes and returns every message logged so far.
    pub fn take_log_messages(&self) -> Vec<LogMessage> {
        match self {
            Slave::V2(i) => i.take_log_messages(),
            Slave::V3(s) => s.instance.take_log_messages(),
        }
    }
}
