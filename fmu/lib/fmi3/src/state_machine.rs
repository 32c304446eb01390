//! The FMI 3.0 calling sequences as tables: for every fmi3 function that takes an
//! instance, the states it may be called in, for Co-Simulation without event mode
//! (FMI 3.0 §4.3) and for Model Exchange (§3.3). The states are the shared instance's
//! ([`MachineState`]); FMI 3.0 calls some of them by other names ([`state_name`]).
//!
//! Functions the FMUs do not provide (clocks, configuration mode, adjoint and output
//! derivatives, intermediate update, event mode in Co-Simulation, variable dependencies)
//! are admitted in every live state so that the call is answered with the reason it is
//! not provided, not with a calling-sequence error.

use twr_fmi_core::state::{Interface, MachineState, mask};

/// The value types of FMI 3.0's get and set functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum ValueType {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Clock,
}

impl ValueType {
    /// Every type, for exhaustive tests.
    pub const ALL: [ValueType; 14] = [
        ValueType::Float32,
        ValueType::Float64,
        ValueType::Int8,
        ValueType::UInt8,
        ValueType::Int16,
        ValueType::UInt16,
        ValueType::Int32,
        ValueType::UInt32,
        ValueType::Int64,
        ValueType::UInt64,
        ValueType::Boolean,
        ValueType::String,
        ValueType::Binary,
        ValueType::Clock,
    ];

    /// The type's name in FMI 3.0 (`Float64`, ...).
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 14] = [
            "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
            "UInt64", "Boolean", "String", "Binary", "Clock",
        ];
        NAMES[self as usize]
    }
}

/// The fmi3 functions that take an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    Get(ValueType),
    Set(ValueType),
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeserializeFmuState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
}

use MachineState as S;

/// Every state but Fatal.
const LIVE: u16 = mask(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::Terminated,
    S::Error,
    S::EventMode,
    S::ContinuousTimeMode,
]);
const READABLE: u16 = mask(&[
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::EventMode,
    S::ContinuousTimeMode,
    S::Terminated,
    S::Error,
]);
/// Where the Model Exchange state-vector getters answer.
const STATE_VECTOR_READABLE: u16 = mask(&[
    S::InitializationMode,
    S::EventMode,
    S::ContinuousTimeMode,
    S::Terminated,
    S::Error,
]);

/// The states an instance of `interface` can be in under FMI 3.0.
pub const fn states(interface: Interface) -> &'static [MachineState] {
    match interface {
        Interface::CoSimulation => &[
            S::Instantiated,
            S::InitializationMode,
            S::StepComplete,
            S::StepFailed,
            S::Terminated,
            S::Error,
            S::Fatal,
        ],
        Interface::ModelExchange => &[
            S::Instantiated,
            S::InitializationMode,
            S::EventMode,
            S::ContinuousTimeMode,
            S::Terminated,
            S::Error,
            S::Fatal,
        ],
    }
}

/// A state's name in FMI 3.0 messages.
pub fn state_name(state: MachineState) -> &'static str {
    match state {
        S::Instantiated => "Instantiated",
        S::InitializationMode => "Initialization Mode",
        S::StepComplete => "Step Mode",
        S::StepFailed => "Step Mode after terminateSimulation",
        S::StepCanceled => "Step Mode (canceled)",
        S::Terminated => "Terminated",
        S::Error => "Error",
        S::Fatal => "Fatal",
        S::EventMode => "Event Mode",
        S::ContinuousTimeMode => "Continuous-Time Mode",
    }
}

impl Function {
    /// Every function, for exhaustive tests.
    pub fn all() -> Vec<Function> {
        use Function as F;
        let mut all = vec![
            F::SetDebugLogging,
            F::FreeInstance,
            F::EnterInitializationMode,
            F::ExitInitializationMode,
            F::EnterEventMode,
            F::Terminate,
            F::Reset,
            F::GetNumberOfVariableDependencies,
            F::GetVariableDependencies,
            F::GetFmuState,
            F::SetFmuState,
            F::FreeFmuState,
            F::SerializedFmuStateSize,
            F::SerializeFmuState,
            F::DeserializeFmuState,
            F::GetDirectionalDerivative,
            F::GetAdjointDerivative,
            F::EnterConfigurationMode,
            F::ExitConfigurationMode,
            F::GetIntervalDecimal,
            F::GetIntervalFraction,
            F::GetShiftDecimal,
            F::GetShiftFraction,
            F::SetIntervalDecimal,
            F::SetIntervalFraction,
            F::SetShiftDecimal,
            F::SetShiftFraction,
            F::EvaluateDiscreteStates,
            F::UpdateDiscreteStates,
            F::EnterContinuousTimeMode,
            F::CompletedIntegratorStep,
            F::SetTime,
            F::SetContinuousStates,
            F::GetContinuousStateDerivatives,
            F::GetEventIndicators,
            F::GetContinuousStates,
            F::GetNominalsOfContinuousStates,
            F::GetNumberOfEventIndicators,
            F::GetNumberOfContinuousStates,
            F::EnterStepMode,
            F::GetOutputDerivatives,
            F::DoStep,
            F::ActivateModelPartition,
        ];
        for t in ValueType::ALL {
            all.push(F::Get(t));
            all.push(F::Set(t));
        }
        all
    }

    /// The C name, for messages.
    pub fn name(self) -> &'static str {
        use Function as F;
        const GET: [&str; 14] = [
            "fmi3GetFloat32",
            "fmi3GetFloat64",
            "fmi3GetInt8",
            "fmi3GetUInt8",
            "fmi3GetInt16",
            "fmi3GetUInt16",
            "fmi3GetInt32",
            "fmi3GetUInt32",
            "fmi3GetInt64",
            "fmi3GetUInt64",
            "fmi3GetBoolean",
            "fmi3GetString",
            "fmi3GetBinary",
            "fmi3GetClock",
        ];
        const SET: [&str; 14] = [
            "fmi3SetFloat32",
            "fmi3SetFloat64",
            "fmi3SetInt8",
            "fmi3SetUInt8",
            "fmi3SetInt16",
            "fmi3SetUInt16",
            "fmi3SetInt32",
            "fmi3SetUInt32",
            "fmi3SetInt64",
            "fmi3SetUInt64",
            "fmi3SetBoolean",
            "fmi3SetString",
            "fmi3SetBinary",
            "fmi3SetClock",
        ];
        match self {
            F::SetDebugLogging => "fmi3SetDebugLogging",
            F::FreeInstance => "fmi3FreeInstance",
            F::EnterInitializationMode => "fmi3EnterInitializationMode",
            F::ExitInitializationMode => "fmi3ExitInitializationMode",
            F::EnterEventMode => "fmi3EnterEventMode",
            F::Terminate => "fmi3Terminate",
            F::Reset => "fmi3Reset",
            F::Get(t) => GET[t as usize],
            F::Set(t) => SET[t as usize],
            F::GetNumberOfVariableDependencies => "fmi3GetNumberOfVariableDependencies",
            F::GetVariableDependencies => "fmi3GetVariableDependencies",
            F::GetFmuState => "fmi3GetFMUState",
            F::SetFmuState => "fmi3SetFMUState",
            F::FreeFmuState => "fmi3FreeFMUState",
            F::SerializedFmuStateSize => "fmi3SerializedFMUStateSize",
            F::SerializeFmuState => "fmi3SerializeFMUState",
            F::DeserializeFmuState => "fmi3DeserializeFMUState",
            F::GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
            F::GetAdjointDerivative => "fmi3GetAdjointDerivative",
            F::EnterConfigurationMode => "fmi3EnterConfigurationMode",
            F::ExitConfigurationMode => "fmi3ExitConfigurationMode",
            F::GetIntervalDecimal => "fmi3GetIntervalDecimal",
            F::GetIntervalFraction => "fmi3GetIntervalFraction",
            F::GetShiftDecimal => "fmi3GetShiftDecimal",
            F::GetShiftFraction => "fmi3GetShiftFraction",
            F::SetIntervalDecimal => "fmi3SetIntervalDecimal",
            F::SetIntervalFraction => "fmi3SetIntervalFraction",
            F::SetShiftDecimal => "fmi3SetShiftDecimal",
            F::SetShiftFraction => "fmi3SetShiftFraction",
            F::EvaluateDiscreteStates => "fmi3EvaluateDiscreteStates",
            F::UpdateDiscreteStates => "fmi3UpdateDiscreteStates",
            F::EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
            F::CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
            F::SetTime => "fmi3SetTime",
            F::SetContinuousStates => "fmi3SetContinuousStates",
            F::GetContinuousStateDerivatives => "fmi3GetContinuousStateDerivatives",
            F::GetEventIndicators => "fmi3GetEventIndicators",
            F::GetContinuousStates => "fmi3GetContinuousStates",
            F::GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
            F::GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
            F::GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
            F::EnterStepMode => "fmi3EnterStepMode",
            F::GetOutputDerivatives => "fmi3GetOutputDerivatives",
            F::DoStep => "fmi3DoStep",
            F::ActivateModelPartition => "fmi3ActivateModelPartition",
        }
    }

    /// Whether the FMUs provide this function (the others answer fmi3Error with the
    /// reason, in every live state).
    pub fn provided(self) -> bool {
        use Function as F;
        !matches!(
            self,
            F::GetNumberOfVariableDependencies
                | F::GetVariableDependencies
                | F::GetAdjointDerivative
                | F::EnterConfigurationMode
                | F::ExitConfigurationMode
                | F::GetIntervalDecimal
                | F::GetIntervalFraction
                | F::GetShiftDecimal
                | F::GetShiftFraction
                | F::SetIntervalDecimal
                | F::SetIntervalFraction
                | F::SetShiftDecimal
                | F::SetShiftFraction
                | F::EvaluateDiscreteStates
                | F::EnterStepMode
                | F::GetOutputDerivatives
                | F::ActivateModelPartition
        )
    }

    /// The states this function may be called in, by `interface`, as a mask of
    /// [`MachineState::bit`]s.
    pub fn allowed_mask(self, interface: Interface) -> u16 {
        const CS: u16 = mask(states(Interface::CoSimulation));
        const ME: u16 = mask(states(Interface::ModelExchange));
        match interface {
            Interface::CoSimulation => self.co_simulation_mask() & CS,
            Interface::ModelExchange => self.model_exchange_mask() & ME,
        }
    }

    /// Whether the function may be called in `state` of an `interface` instance.
    pub fn allowed_in(self, interface: Interface, state: MachineState) -> bool {
        self.allowed_mask(interface) & state.bit() != 0
    }

    /// Masks both interfaces share.
    fn common_mask(self) -> Option<u16> {
        use Function as F;
        if !self.provided() {
            return Some(LIVE);
        }
        Some(match self {
            F::SetDebugLogging
            | F::Reset
            | F::GetFmuState
            | F::SetFmuState
            | F::FreeFmuState
            | F::SerializedFmuStateSize
            | F::SerializeFmuState
            | F::DeserializeFmuState => LIVE,
            F::FreeInstance => LIVE | S::Fatal.bit(),
            F::EnterInitializationMode => S::Instantiated.bit(),
            F::ExitInitializationMode => S::InitializationMode.bit(),
            F::Get(_) | F::GetDirectionalDerivative => READABLE,
            _ => return None,
        })
    }

    fn co_simulation_mask(self) -> u16 {
        use Function as F;
        if let Some(m) = self.common_mask() {
            return m;
        }
        match self {
            F::Terminate => mask(&[S::StepComplete, S::StepFailed]),
            F::Set(_) => mask(&[S::Instantiated, S::InitializationMode, S::StepComplete]),
            F::DoStep => S::StepComplete.bit(),
            // Event mode is not used in Co-Simulation (hasEventMode = false); the Model
            // Exchange functions do not apply.
            _ => 0,
        }
    }

    fn model_exchange_mask(self) -> u16 {
        use Function as F;
        if let Some(m) = self.common_mask() {
            return m;
        }
        let event_or_continuous = mask(&[S::EventMode, S::ContinuousTimeMode]);
        match self {
            F::Terminate | F::SetTime => event_or_continuous,
            // Continuous inputs also between events; discrete ones only at events.
            F::Set(ValueType::Float64 | ValueType::Float32) => mask(&[
                S::Instantiated,
                S::InitializationMode,
                S::EventMode,
                S::ContinuousTimeMode,
            ]),
            F::Set(_) => mask(&[S::Instantiated, S::InitializationMode, S::EventMode]),
            F::EnterEventMode | F::CompletedIntegratorStep | F::SetContinuousStates => {
                S::ContinuousTimeMode.bit()
            }
            F::UpdateDiscreteStates | F::EnterContinuousTimeMode => S::EventMode.bit(),
            // In Initialization Mode from the model built from the current parameters.
            F::GetEventIndicators | F::GetContinuousStates | F::GetContinuousStateDerivatives => {
                STATE_VECTOR_READABLE
            }
            // Constant ones (1 for every state): known from instantiation on (FMI 3.0
            // lists them from Initialization Mode on; FMI 2.0 also in Instantiated).
            F::GetNominalsOfContinuousStates => mask(&[
                S::Instantiated,
                S::InitializationMode,
                S::EventMode,
                S::ContinuousTimeMode,
                S::Terminated,
                S::Error,
            ]),
            F::GetNumberOfEventIndicators | F::GetNumberOfContinuousStates => LIVE,
            _ => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use twr_fmi2::state_machine::Function as F2;

    const INTERFACES: [Interface; 2] = [Interface::CoSimulation, Interface::ModelExchange];

    #[test]
    fn every_instance_can_be_freed_and_nothing_else_happens_in_fatal() {
        for interface in INTERFACES {
            for &s in states(interface) {
                assert!(Function::FreeInstance.allowed_in(interface, s), "{s:?}");
            }
            for f in Function::all() {
                if f != Function::FreeInstance {
                    assert!(!f.allowed_in(interface, S::Fatal), "{f:?}");
                }
            }
        }
    }

    #[test]
    fn names_are_unique_fmi3_names() {
        let all = Function::all();
        let names: std::collections::HashSet<_> = all.iter().map(|f| f.name()).collect();
        assert_eq!(names.len(), all.len());
        assert!(names.iter().all(|n| n.starts_with("fmi3")));
    }

    /// Where FMI 3.0 kept FMI 2.0's rule, the tables agree state for state.
    #[test]
    fn the_rules_fmi3_kept_from_fmi2_agree_with_the_fmi2_table() {
        let pairs = [
            (Function::Get(ValueType::Float64), F2::GetReal),
            (Function::Get(ValueType::Int32), F2::GetInteger),
            (Function::Get(ValueType::Boolean), F2::GetBoolean),
            (Function::Get(ValueType::String), F2::GetString),
            (Function::Set(ValueType::Float64), F2::SetReal),
            (Function::Set(ValueType::String), F2::SetString),
            (
                Function::EnterInitializationMode,
                F2::EnterInitializationMode,
            ),
            (Function::ExitInitializationMode, F2::ExitInitializationMode),
            (Function::Terminate, F2::Terminate),
            (Function::DoStep, F2::DoStep),
            (Function::GetFmuState, F2::GetFmuState),
            (Function::DeserializeFmuState, F2::DeSerializeFmuState),
            (
                Function::GetDirectionalDerivative,
                F2::GetDirectionalDerivative,
            ),
            // (fmi3EnterEventMode leaves Continuous-Time Mode only; FMI 2.0 also
            // accepted it in Event Mode.)
            (Function::UpdateDiscreteStates, F2::NewDiscreteStates),
            (
                Function::EnterContinuousTimeMode,
                F2::EnterContinuousTimeMode,
            ),
            (
                Function::CompletedIntegratorStep,
                F2::CompletedIntegratorStep,
            ),
            (Function::SetTime, F2::SetTime),
            (Function::SetContinuousStates, F2::SetContinuousStates),
            // (fmi3GetContinuousStateDerivatives also answers in Initialization Mode, as FMI
            // 3.0 allows; the FMI 2.0 table keeps fmi2GetDerivatives out of it.)
            (Function::GetEventIndicators, F2::GetEventIndicators),
            (Function::GetContinuousStates, F2::GetContinuousStates),
            // (fmi3GetNominalsOfContinuousStates is also allowed in Initialization Mode,
            // fmi2GetNominalsOfContinuousStates was not.)
            (Function::Set(ValueType::Boolean), F2::SetBoolean),
            (Function::Set(ValueType::Int32), F2::SetInteger),
        ];
        for interface in INTERFACES {
            for (f3, f2) in pairs {
                for &s in states(interface) {
                    // FMI 3.0 has no StepCanceled (asynchronous steps are gone).
                    assert_eq!(
                        f3.allowed_in(interface, s),
                        f2.allowed_in(interface, s),
                        "{f3:?} vs {f2:?} in {s:?} ({interface:?})"
                    );
                }
            }
        }
    }

    #[test]
    fn a_co_simulation_instance_steps_only_in_step_mode_and_never_uses_event_mode() {
        let cs = Interface::CoSimulation;
        for &s in states(cs) {
            assert_eq!(Function::DoStep.allowed_in(cs, s), s == S::StepComplete);
            for f in [
                Function::EnterEventMode,
                Function::UpdateDiscreteStates,
                Function::SetTime,
                Function::GetContinuousStates,
            ] {
                assert!(!f.allowed_in(cs, s), "{f:?} in {s:?}");
            }
        }
    }

    #[test]
    fn unprovided_functions_answer_in_every_live_state() {
        for interface in INTERFACES {
            for f in Function::all().into_iter().filter(|f| !f.provided()) {
                for &s in states(interface) {
                    assert_eq!(f.allowed_in(interface, s), s != S::Fatal, "{f:?} {s:?}");
                }
            }
        }
    }
}
