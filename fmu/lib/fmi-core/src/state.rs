//! The states of an instance (the states of the FMI 2.0 and the FMI 3.0 calling
//! sequences together: each standard's table says which of them it uses and what may be
//! called in each) and the interface an instance was created for.

/// The interface an instance was created for (fmi2Instantiate's fmuType, FMI 3.0's
/// instantiate function).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interface {
    /// The importer integrates the model (fmi2ModelExchange).
    ModelExchange,
    /// The FMU advances itself between communication points (fmi2CoSimulation).
    CoSimulation,
}

impl Interface {
    /// The name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        }
    }

    /// The states an instance of this interface can be in.
    pub fn states(self) -> &'static [MachineState] {
        self.states_const()
    }

    const fn states_const(self) -> &'static [MachineState] {
        use MachineState as S;
        match self {
            Interface::CoSimulation => &[
                S::Instantiated,
                S::InitializationMode,
                S::StepComplete,
                S::StepFailed,
                S::StepCanceled,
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
}

/// The state of an instance (the Co-Simulation and the Model Exchange states; the first
/// eight are numbered as in FMU states serialized before Model Exchange existed).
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
    /// Model Exchange: at an event (after initialization or fmi2EnterEventMode).
    EventMode,
    /// Model Exchange: the importer integrates the continuous states.
    ContinuousTimeMode,
}

impl MachineState {
    /// Every state, for exhaustive tests.
    pub const ALL: [MachineState; 10] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepFailed,
        MachineState::StepCanceled,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::Fatal,
        MachineState::EventMode,
        MachineState::ContinuousTimeMode,
    ];

    /// The state's bit in a mask of states.
    pub const fn bit(self) -> u16 {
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
            MachineState::EventMode => "EventMode",
            MachineState::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    /// The state from its number in the serialized FMU state.
    pub fn from_index(i: u8) -> Option<Self> {
        Self::ALL.get(usize::from(i)).copied()
    }
}

/// The mask of [`MachineState::bit`]s of `states` (for tables of calling sequences).
pub const fn mask(states: &[MachineState]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

impl Interface {
    /// [`Interface::states`] as a bit mask (computed once, at compile time).
    pub fn state_mask(self) -> u16 {
        const CS: u16 = mask(Interface::CoSimulation.states_const());
        const ME: u16 = mask(Interface::ModelExchange.states_const());
        match self {
            Interface::CoSimulation => CS,
            Interface::ModelExchange => ME,
        }
    }

    /// Whether an instance of this interface can be in `state` and have its FMU state
    /// saved there (every state of the interface but Fatal): the states a serialized FMU
    /// state may hold.
    pub fn can_save_in(self, state: MachineState) -> bool {
        state != MachineState::Fatal && self.states().contains(&state)
    }
}
