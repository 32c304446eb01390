//! The FMI 2.0 Co-Simulation calling sequence: the states of an instance and, for every
//! function, the states it may be called in (FMI 2.0 §4.2.4). One table, tested whole.

/// The state of a Co-Simulation instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MachineState {
    /// After fmi2Instantiate or fmi2Reset: parameters and start values may be set.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    InitializationMode,
    /// Ready for the next fmi2DoStep.
    StepComplete,
    /// A doStep ended early (fmi2Discard): results may be read, the run cannot go on.
    StepFailed,
    /// An asynchronous step was cancelled (never entered: doStep is synchronous).
    StepCanceled,
    /// After fmi2Terminate.
    Terminated,
    /// A call failed inside the model: only reading, reset, state restore and free remain.
    Error,
    /// The instance is corrupt: only free remains.
    Fatal,
}

impl MachineState {
    /// Every state, for exhaustive tests.
    pub const ALL: [MachineState; 8] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepFailed,
        MachineState::StepCanceled,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::Fatal,
    ];

    const fn bit(self) -> u16 {
        1 << self as u16
    }

    /// The state's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            MachineState::Instantiated => "Instantiated",
            MachineState::InitializationMode => "InitializationMode",
            MachineState::StepComplete => "StepComplete",
            MachineState::StepFailed => "StepFailed",
            MachineState::StepCanceled => "StepCanceled",
            MachineState::Terminated => "Terminated",
            MachineState::Error => "Error",
            MachineState::Fatal => "Fatal",
        }
    }

    /// The state from its number in the serialized FMU state.
    pub fn from_index(i: u8) -> Option<Self> {
        Self::ALL.get(usize::from(i)).copied()
    }
}

use MachineState as S;

const fn mask(states: &[MachineState]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

const ANY_LIVE: u16 = mask(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const READABLE: u16 = mask(&[
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const STATUS: u16 = mask(&[S::StepComplete, S::StepFailed, S::Terminated]);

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
        }
    }

    /// The states this function may be called in (FMI 2.0 Co-Simulation state machine).
    /// fmi2FreeInstance is accepted in every state so that no instance can leak.
    pub fn allowed_mask(self) -> u16 {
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
        }
    }

    /// Whether the function may be called in `state`.
    pub fn allowed_in(self, state: MachineState) -> bool {
        self.allowed_mask() & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_happy_path_is_allowed_and_fatal_only_frees() {
        assert!(Function::SetupExperiment.allowed_in(S::Instantiated));
        assert!(Function::EnterInitializationMode.allowed_in(S::Instantiated));
        assert!(Function::ExitInitializationMode.allowed_in(S::InitializationMode));
        assert!(Function::DoStep.allowed_in(S::StepComplete));
        assert!(Function::Terminate.allowed_in(S::StepFailed));
        for state in MachineState::ALL {
            assert!(Function::FreeInstance.allowed_in(state));
            assert!(!Function::CancelStep.allowed_in(state));
        }
        let in_fatal: Vec<_> = ALL_FUNCTIONS
            .iter()
            .filter(|f| f.allowed_in(S::Fatal))
            .collect();
        assert_eq!(in_fatal, [&Function::FreeInstance]);
    }

    #[test]
    fn do_step_only_after_initialization() {
        for state in MachineState::ALL {
            assert_eq!(Function::DoStep.allowed_in(state), state == S::StepComplete);
            assert_eq!(
                Function::GetReal.allowed_in(state),
                !matches!(state, S::Instantiated | S::Fatal)
            );
        }
    }

    const ALL_FUNCTIONS: [Function; 31] = [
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
    ];
}
