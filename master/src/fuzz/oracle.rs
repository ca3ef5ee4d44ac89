//! The oracle: the FMI 2.0 state machines as the standard's tables give them, apart from the
//! glue's own masks, and how a call's arguments relate to them.

/// The states of the standard's state machines that a sequence of calls can reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum St {
    Instantiated,
    Initialization,
    StepComplete,
    Event,
    Continuous,
    Terminated,
    Error,
}

/// What the oracle knows of an instance.
#[derive(Clone, Debug)]
pub(super) struct Oracle {
    pub(super) st: St,
    pub(super) me: bool,
    pub(super) setup: bool,
    pub(super) time: f64,
    pub(super) stop: Option<f64>,
    /// ME: time of the last completed integrator step or event.
    pub(super) committed: f64,
    /// A wild argument was accepted: failures of legal calls are no longer judged.
    pub(super) tainted: bool,
}

impl Oracle {
    pub(super) fn new(me: bool) -> Self {
        Self {
            st: St::Instantiated,
            me,
            setup: false,
            time: 0.0,
            stop: None,
            committed: 0.0,
            tainted: false,
        }
    }
}

/// Everything the fuzzer can call (FMI 2.0 common, CS and ME sets).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum F {
    SetDebugLogging,
    SetupExperiment,
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    FreeInstance,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetState,
    SetState,
    FreeState,
    SerializeState,
    DeserializeState,
    DirectionalDerivative,
    // Co-Simulation
    SetInputDerivatives,
    GetOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    // Model Exchange
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuous,
    CompletedStep,
    SetTime,
    SetStates,
    GetDerivatives,
    GetIndicators,
    GetStates,
    GetNominals,
}

pub(super) const COMMON: &[F] = &[
    F::SetDebugLogging,
    F::SetupExperiment,
    F::EnterInit,
    F::ExitInit,
    F::Terminate,
    F::Reset,
    F::FreeInstance,
    F::GetReal,
    F::GetInteger,
    F::GetBoolean,
    F::GetString,
    F::SetReal,
    F::SetInteger,
    F::SetBoolean,
    F::SetString,
    F::GetState,
    F::SetState,
    F::FreeState,
    F::SerializeState,
    F::DeserializeState,
    F::DirectionalDerivative,
];
pub(super) const CS_ONLY: &[F] = &[
    F::SetInputDerivatives,
    F::GetOutputDerivatives,
    F::DoStep,
    F::CancelStep,
    F::GetStatus,
    F::GetRealStatus,
    F::GetIntegerStatus,
    F::GetBooleanStatus,
    F::GetStringStatus,
];
pub(super) const ME_ONLY: &[F] = &[
    F::EnterEventMode,
    F::NewDiscreteStates,
    F::EnterContinuous,
    F::CompletedStep,
    F::SetTime,
    F::SetStates,
    F::GetDerivatives,
    F::GetIndicators,
    F::GetStates,
    F::GetNominals,
];

impl F {
    pub(super) fn name(self) -> &'static str {
        match self {
            F::SetDebugLogging => "fmi2SetDebugLogging",
            F::SetupExperiment => "fmi2SetupExperiment",
            F::EnterInit => "fmi2EnterInitializationMode",
            F::ExitInit => "fmi2ExitInitializationMode",
            F::Terminate => "fmi2Terminate",
            F::Reset => "fmi2Reset",
            F::FreeInstance => "fmi2FreeInstance",
            F::GetReal => "fmi2GetReal",
            F::GetInteger => "fmi2GetInteger",
            F::GetBoolean => "fmi2GetBoolean",
            F::GetString => "fmi2GetString",
            F::SetReal => "fmi2SetReal",
            F::SetInteger => "fmi2SetInteger",
            F::SetBoolean => "fmi2SetBoolean",
            F::SetString => "fmi2SetString",
            F::GetState => "fmi2GetFMUstate",
            F::SetState => "fmi2SetFMUstate",
            F::FreeState => "fmi2FreeFMUstate",
            F::SerializeState => "fmi2SerializeFMUstate",
            F::DeserializeState => "fmi2DeSerializeFMUstate",
            F::DirectionalDerivative => "fmi2GetDirectionalDerivative",
            F::SetInputDerivatives => "fmi2SetRealInputDerivatives",
            F::GetOutputDerivatives => "fmi2GetRealOutputDerivatives",
            F::DoStep => "fmi2DoStep",
            F::CancelStep => "fmi2CancelStep",
            F::GetStatus => "fmi2GetStatus",
            F::GetRealStatus => "fmi2GetRealStatus",
            F::GetIntegerStatus => "fmi2GetIntegerStatus",
            F::GetBooleanStatus => "fmi2GetBooleanStatus",
            F::GetStringStatus => "fmi2GetStringStatus",
            F::EnterEventMode => "fmi2EnterEventMode",
            F::NewDiscreteStates => "fmi2NewDiscreteStates",
            F::EnterContinuous => "fmi2EnterContinuousTimeMode",
            F::CompletedStep => "fmi2CompletedIntegratorStep",
            F::SetTime => "fmi2SetTime",
            F::SetStates => "fmi2SetContinuousStates",
            F::GetDerivatives => "fmi2GetDerivatives",
            F::GetIndicators => "fmi2GetEventIndicators",
            F::GetStates => "fmi2GetContinuousStates",
            F::GetNominals => "fmi2GetNominalsOfContinuousStates",
        }
    }

    /// May `self` be called in state `st` (the standard's tables; CS and ME instances)?
    pub(super) fn allowed(self, st: St, me: bool) -> bool {
        use St::*;
        let get = matches!(
            st,
            Initialization | StepComplete | Event | Continuous | Terminated | Error
        );
        match self {
            F::SetDebugLogging | F::Reset | F::FreeInstance => true,
            F::SetupExperiment | F::EnterInit => st == Instantiated,
            F::ExitInit => st == Initialization,
            F::Terminate => matches!(st, StepComplete | Event | Continuous),
            F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => get,
            F::DirectionalDerivative => get,
            F::SetReal => matches!(
                st,
                Instantiated | Initialization | StepComplete | Event | Continuous
            ),
            F::SetInteger | F::SetBoolean | F::SetString => {
                matches!(st, Instantiated | Initialization | StepComplete | Event)
            }
            F::GetState | F::SetState | F::FreeState | F::SerializeState | F::DeserializeState => {
                true
            }
            // Co-Simulation
            _ if CS_ONLY.contains(&self) && me => false,
            F::SetInputDerivatives => matches!(st, Instantiated | Initialization | StepComplete),
            F::GetOutputDerivatives => matches!(st, StepComplete | Terminated | Error),
            F::DoStep => st == StepComplete,
            F::CancelStep => false, // only while an asynchronous step is in progress
            F::GetStatus
            | F::GetRealStatus
            | F::GetIntegerStatus
            | F::GetBooleanStatus
            | F::GetStringStatus => matches!(st, StepComplete | Terminated),
            // Model Exchange
            _ if ME_ONLY.contains(&self) && !me => false,
            F::EnterEventMode => matches!(st, Event | Continuous),
            F::NewDiscreteStates | F::EnterContinuous => st == Event,
            F::CompletedStep | F::SetTime | F::SetStates => st == Continuous,
            F::GetDerivatives | F::GetIndicators | F::GetStates => {
                matches!(st, Initialization | Event | Continuous | Terminated | Error)
            }
            F::GetNominals => matches!(
                st,
                Instantiated | Initialization | Event | Continuous | Terminated | Error
            ),
        }
    }
}

/// One call as the oracle judges it.
#[derive(Clone, Copy)]
pub(super) struct Call {
    pub(super) f: F,
    /// The oracle's state before the call.
    pub(super) before: St,
    pub(super) args: Args,
    /// `fmi2Discard` is a success (status getters of kinds the FMU does not provide).
    pub(super) discard_ok: bool,
}

impl Call {
    pub(super) fn new(f: F, before: St, args: Args, discard_ok: bool) -> Self {
        Self {
            f,
            before,
            args,
            discard_ok,
        }
    }
}

/// How an argument set relates to the standard.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Args {
    /// Sane: a legal call must succeed.
    Sane,
    /// Forbidden by the standard or self-contradictory: the answer must be `fmi2Error`.
    Bad,
    /// Allowed but odd: either answer is fine; acceptance taints the instance.
    Wild,
}
