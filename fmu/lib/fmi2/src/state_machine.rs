//! The FMI 2.0 calling sequences: for every function, the states (the core's
//! [`MachineState`]) it may be called in, for Co-Simulation (FMI 2.0 §4.2.4) and Model
//! Exchange (§3.2.3). One table per interface, tested whole.

pub use twr_fmi_core::state::{Interface, MachineState, mask};

use MachineState as S;

const ANY_LIVE: u16 = mask(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
    S::EventMode,
    S::ContinuousTimeMode,
]);
const READABLE: u16 = mask(&[
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
    S::EventMode,
    S::ContinuousTimeMode,
]);
const STATUS: u16 = mask(&[S::StepComplete, S::StepFailed, S::Terminated]);
/// Where the Model Exchange state-vector getters answer.
const ME_STATE_READABLE: u16 = mask(&[
    S::InitializationMode,
    S::EventMode,
    S::ContinuousTimeMode,
    S::Terminated,
    S::Error,
]);

/// The fmi2 functions that take an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetEventIndicators,
    GetContinuousStates,
    GetDerivatives,
    GetNominalsOfContinuousStates,
}

impl Function {
    /// The C name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Function::SetDebugLogging => "fmi2SetDebugLogging",
            Function::FreeInstance => "fmi2FreeInstance",
            Function::SetupExperiment => "fmi2SetupExperiment",
            Function::EnterInitializationMode => "fmi2EnterInitializationMode",
            Function::ExitInitializationMode => "fmi2ExitInitializationMode",
            Function::Terminate => "fmi2Terminate",
            Function::Reset => "fmi2Reset",
            Function::GetReal => "fmi2GetReal",
            Function::GetInteger => "fmi2GetInteger",
            Function::GetBoolean => "fmi2GetBoolean",
            Function::GetString => "fmi2GetString",
            Function::SetReal => "fmi2SetReal",
            Function::SetInteger => "fmi2SetInteger",
            Function::SetBoolean => "fmi2SetBoolean",
            Function::SetString => "fmi2SetString",
            Function::GetFmuState => "fmi2GetFMUstate",
            Function::SetFmuState => "fmi2SetFMUstate",
            Function::FreeFmuState => "fmi2FreeFMUstate",
            Function::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Function::SerializeFmuState => "fmi2SerializeFMUstate",
            Function::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Function::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Function::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Function::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Function::DoStep => "fmi2DoStep",
            Function::CancelStep => "fmi2CancelStep",
            Function::GetStatus => "fmi2GetStatus",
            Function::GetRealStatus => "fmi2GetRealStatus",
            Function::GetIntegerStatus => "fmi2GetIntegerStatus",
            Function::GetBooleanStatus => "fmi2GetBooleanStatus",
            Function::GetStringStatus => "fmi2GetStringStatus",
            Function::EnterEventMode => "fmi2EnterEventMode",
            Function::NewDiscreteStates => "fmi2NewDiscreteStates",
            Function::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            Function::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            Function::SetTime => "fmi2SetTime",
            Function::SetContinuousStates => "fmi2SetContinuousStates",
            Function::GetEventIndicators => "fmi2GetEventIndicators",
            Function::GetContinuousStates => "fmi2GetContinuousStates",
            Function::GetDerivatives => "fmi2GetDerivatives",
            Function::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
        }
    }

    /// The states this function may be called in, by `interface` (FMI 2.0 §4.2.4 for
    /// Co-Simulation, §3.2.3 for Model Exchange). fmi2FreeInstance is accepted in every
    /// state so that no instance can leak.
    pub fn allowed_mask(self, interface: Interface) -> u16 {
        // The shared masks (ANY_LIVE, READABLE) name both interfaces' states.
        match interface {
            Interface::CoSimulation => self.co_simulation_mask() & interface.state_mask(),
            Interface::ModelExchange => self.model_exchange_mask() & interface.state_mask(),
        }
    }

    fn co_simulation_mask(self) -> u16 {
        match self {
            Function::SetDebugLogging => ANY_LIVE,
            Function::FreeInstance => ANY_LIVE | S::Fatal.bit(),
            Function::SetupExperiment | Function::EnterInitializationMode => S::Instantiated.bit(),
            Function::ExitInitializationMode => S::InitializationMode.bit(),
            Function::Terminate => mask(&[S::StepComplete, S::StepFailed]),
            Function::Reset
            | Function::GetFmuState
            | Function::SetFmuState
            | Function::FreeFmuState
            | Function::SerializedFmuStateSize
            | Function::SerializeFmuState
            | Function::DeSerializeFmuState => ANY_LIVE,
            Function::GetReal
            | Function::GetInteger
            | Function::GetBoolean
            | Function::GetString
            | Function::GetDirectionalDerivative => READABLE,
            Function::SetReal
            | Function::SetInteger
            | Function::SetBoolean
            | Function::SetString
            | Function::SetRealInputDerivatives => {
                mask(&[S::Instantiated, S::InitializationMode, S::StepComplete])
            }
            Function::GetRealOutputDerivatives => mask(&[
                S::StepComplete,
                S::StepFailed,
                S::StepCanceled,
                S::Terminated,
                S::Error,
            ]),
            Function::DoStep => S::StepComplete.bit(),
            // Only an asynchronous step can be cancelled; ours never are.
            Function::CancelStep => 0,
            Function::GetStatus
            | Function::GetRealStatus
            | Function::GetIntegerStatus
            | Function::GetBooleanStatus
            | Function::GetStringStatus => STATUS,
            // Model Exchange only.
            Function::EnterEventMode
            | Function::NewDiscreteStates
            | Function::EnterContinuousTimeMode
            | Function::CompletedIntegratorStep
            | Function::SetTime
            | Function::SetContinuousStates
            | Function::GetEventIndicators
            | Function::GetContinuousStates
            | Function::GetDerivatives
            | Function::GetNominalsOfContinuousStates => 0,
        }
    }

    fn model_exchange_mask(self) -> u16 {
        let event_or_continuous = mask(&[S::EventMode, S::ContinuousTimeMode]);
        match self {
            Function::SetDebugLogging
            | Function::Reset
            | Function::GetFmuState
            | Function::SetFmuState
            | Function::FreeFmuState
            | Function::SerializedFmuStateSize
            | Function::SerializeFmuState
            | Function::DeSerializeFmuState => ANY_LIVE,
            Function::FreeInstance => ANY_LIVE | S::Fatal.bit(),
            Function::SetupExperiment | Function::EnterInitializationMode => S::Instantiated.bit(),
            Function::ExitInitializationMode => S::InitializationMode.bit(),
            Function::Terminate => event_or_continuous,
            Function::GetReal
            | Function::GetInteger
            | Function::GetBoolean
            | Function::GetString
            | Function::GetDirectionalDerivative
            | Function::GetEventIndicators
            | Function::GetContinuousStates => ME_STATE_READABLE,
            // Continuous inputs also between events; discrete ones only at events.
            Function::SetReal => mask(&[
                S::Instantiated,
                S::InitializationMode,
                S::EventMode,
                S::ContinuousTimeMode,
            ]),
            Function::SetInteger | Function::SetBoolean | Function::SetString => {
                mask(&[S::Instantiated, S::InitializationMode, S::EventMode])
            }
            Function::EnterEventMode | Function::SetTime => event_or_continuous,
            Function::NewDiscreteStates | Function::EnterContinuousTimeMode => S::EventMode.bit(),
            Function::CompletedIntegratorStep | Function::SetContinuousStates => {
                S::ContinuousTimeMode.bit()
            }
            Function::GetDerivatives => {
                mask(&[S::EventMode, S::ContinuousTimeMode, S::Terminated, S::Error])
            }
            Function::GetNominalsOfContinuousStates => mask(&[
                S::Instantiated,
                S::EventMode,
                S::ContinuousTimeMode,
                S::Terminated,
                S::Error,
            ]),
            // Co-Simulation only.
            Function::SetRealInputDerivatives
            | Function::GetRealOutputDerivatives
            | Function::DoStep
            | Function::CancelStep
            | Function::GetStatus
            | Function::GetRealStatus
            | Function::GetIntegerStatus
            | Function::GetBooleanStatus
            | Function::GetStringStatus => 0,
        }
    }

    /// Whether the function may be called in `state` by an instance of `interface`.
    pub fn allowed_in(self, interface: Interface, state: MachineState) -> bool {
        self.allowed_mask(interface) & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CS: Interface = Interface::CoSimulation;
    const ME: Interface = Interface::ModelExchange;

    #[test]
    fn the_happy_paths_are_allowed_and_fatal_only_frees() {
        assert!(Function::SetupExperiment.allowed_in(CS, S::Instantiated));
        assert!(Function::EnterInitializationMode.allowed_in(CS, S::Instantiated));
        assert!(Function::ExitInitializationMode.allowed_in(CS, S::InitializationMode));
        assert!(Function::DoStep.allowed_in(CS, S::StepComplete));
        assert!(Function::Terminate.allowed_in(CS, S::StepFailed));
        for f in [
            Function::NewDiscreteStates,
            Function::EnterContinuousTimeMode,
            Function::SetTime,
        ] {
            assert!(f.allowed_in(ME, S::EventMode));
        }
        for f in [
            Function::SetContinuousStates,
            Function::GetDerivatives,
            Function::CompletedIntegratorStep,
            Function::EnterEventMode,
        ] {
            assert!(f.allowed_in(ME, S::ContinuousTimeMode));
        }
        for interface in [CS, ME] {
            for &state in interface.states() {
                assert!(Function::FreeInstance.allowed_in(interface, state));
                assert!(!Function::CancelStep.allowed_in(interface, state));
            }
            let in_fatal: Vec<_> = ALL_FUNCTIONS
                .iter()
                .filter(|f| f.allowed_in(interface, S::Fatal))
                .collect();
            assert_eq!(in_fatal, [&Function::FreeInstance]);
        }
    }

    #[test]
    fn each_interface_uses_only_its_own_states_and_functions() {
        for interface in [CS, ME] {
            for f in ALL_FUNCTIONS {
                for state in MachineState::ALL {
                    if f.allowed_in(interface, state) {
                        assert!(
                            interface.states().contains(&state),
                            "{} allowed in {} for {}",
                            f.name(),
                            state.name(),
                            interface.name()
                        );
                    }
                }
            }
        }
        for state in MachineState::ALL {
            assert!(!Function::DoStep.allowed_in(ME, state));
            assert!(!Function::GetDerivatives.allowed_in(CS, state));
        }
    }

    #[test]
    fn do_step_only_after_initialization() {
        for &state in CS.states() {
            assert_eq!(
                Function::DoStep.allowed_in(CS, state),
                state == S::StepComplete
            );
            assert_eq!(
                Function::GetReal.allowed_in(CS, state),
                !matches!(state, S::Instantiated | S::Fatal)
            );
        }
    }

    const ALL_FUNCTIONS: [Function; 41] = [
        Function::SetDebugLogging,
        Function::FreeInstance,
        Function::SetupExperiment,
        Function::EnterInitializationMode,
        Function::ExitInitializationMode,
        Function::Terminate,
        Function::Reset,
        Function::GetReal,
        Function::GetInteger,
        Function::GetBoolean,
        Function::GetString,
        Function::SetReal,
        Function::SetInteger,
        Function::SetBoolean,
        Function::SetString,
        Function::GetFmuState,
        Function::SetFmuState,
        Function::FreeFmuState,
        Function::SerializedFmuStateSize,
        Function::SerializeFmuState,
        Function::DeSerializeFmuState,
        Function::GetDirectionalDerivative,
        Function::SetRealInputDerivatives,
        Function::GetRealOutputDerivatives,
        Function::DoStep,
        Function::CancelStep,
        Function::GetStatus,
        Function::GetRealStatus,
        Function::GetIntegerStatus,
        Function::GetBooleanStatus,
        Function::GetStringStatus,
        Function::EnterEventMode,
        Function::NewDiscreteStates,
        Function::EnterContinuousTimeMode,
        Function::CompletedIntegratorStep,
        Function::SetTime,
        Function::SetContinuousStates,
        Function::GetEventIndicators,
        Function::GetContinuousStates,
        Function::GetDerivatives,
        Function::GetNominalsOfContinuousStates,
    ];
}
