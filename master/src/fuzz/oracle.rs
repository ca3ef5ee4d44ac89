//! The oracle: the FMI 2.0 state machines as the standard's tables give them, apart from the
//! glue's own masks, and how a call's arguments relate to them.

/// The states of the standard's state machines that a sequence of calls can reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum St {
    Instantiated,
    Initialization,
    StepComplete,
    /// Co-Simulation: `fmi2DoStep` returned `fmi2Discard`.
    StepFailed,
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
    /// A call the standard forbids changed the FMU's state as it liked: the oracle no longer
    /// knows the state, and nothing is judged until `fmi2Reset` or a restored FMU state.
    pub(super) lost: bool,
    /// The FMU has no continuous states (`fmi2SetTime` is then allowed in Event Mode too).
    pub(super) no_states: bool,
}

impl Oracle {
    pub(super) fn new(me: bool, no_states: bool) -> Self {
        Self {
            st: St::Instantiated,
            me,
            no_states,
            lost: false,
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

    /// Does a successful call of `self` move the instance to another state or time?
    pub(super) fn moves(self) -> bool {
        matches!(
            self,
            F::SetupExperiment
                | F::EnterInit
                | F::ExitInit
                | F::Terminate
                | F::DoStep
                | F::EnterEventMode
                | F::NewDiscreteStates
                | F::EnterContinuous
                | F::CompletedStep
                | F::SetTime
                | F::SetStates
                | F::SetState
                | F::DeserializeState
        )
    }

    /// The clause of FMI 2.0.5 that says in which states `self` may be called.
    pub(super) fn table(self, me: bool) -> &'static str {
        if me {
            "FMI 2.0.5 §3.2.3, the Model Exchange table of allowed calls per state"
        } else {
            "FMI 2.0.5 §4.2.4, the Co-Simulation table of allowed calls per state"
        }
    }

    /// May `self` be called in state `st` (the standard's tables; CS and ME instances)?
    /// `no_states`: the FMU has no continuous states (ME table, condition 8: `fmi2SetTime`
    /// in Event Mode).
    pub(super) fn allowed(self, st: St, me: bool, no_states: bool) -> bool {
        use St::*;
        let get = matches!(
            st,
            Initialization | StepComplete | StepFailed | Event | Continuous | Terminated | Error
        );
        match self {
            F::SetDebugLogging | F::Reset | F::FreeInstance => true,
            F::SetupExperiment | F::EnterInit => st == Instantiated,
            F::ExitInit => st == Initialization,
            F::Terminate => matches!(st, StepComplete | StepFailed | Event | Continuous),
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
            F::GetOutputDerivatives => {
                matches!(st, StepComplete | StepFailed | Terminated | Error)
            }
            F::DoStep => st == StepComplete,
            F::CancelStep => false, // only while an asynchronous step is in progress
            F::GetStatus
            | F::GetRealStatus
            | F::GetIntegerStatus
            | F::GetBooleanStatus
            | F::GetStringStatus => matches!(st, StepComplete | StepFailed | Terminated),
            // Model Exchange
            _ if ME_ONLY.contains(&self) && !me => false,
            F::EnterEventMode => matches!(st, Event | Continuous),
            F::NewDiscreteStates | F::EnterContinuous => st == Event,
            F::SetTime => st == Continuous || (st == Event && no_states),
            F::CompletedStep | F::SetStates => st == Continuous,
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
    /// Forbidden by the standard, which also says the FMU refuses it (the clause): the answer
    /// must be `fmi2Error`.
    Bad(&'static str),
    /// The caller's error, for which the standard does not require `fmi2Error` (what it is):
    /// either answer is fine; an acceptance is noted as "the standard leaves this open", the
    /// oracle follows the FMU and the instance is tainted.
    Open(&'static str),
    /// Allowed but odd: either answer is fine; acceptance taints the instance.
    Wild,
}

/// Setting a variable the state does not allow: the tables' conditions on `fmi2SetXXX`.
pub(super) const SET_CLAUSE: &str = "FMI 2.0.5 §3.2.3/§4.2.4, the fmi2SetXXX conditions of the \
     state tables, and §2.2.7 (which causality and variability may be set when)";
/// Computing past the stop time.
pub(super) const STOP_CLAUSE: &str =
    "FMI 2.0.5 §2.1.6, fmi2SetupExperiment: past stopTime the FMU has to return fmi2Error";
pub(super) const OPEN_VR: &str = "a value reference that is not one of the function's type";
pub(super) const OPEN_POINTER: &str = "a NULL, freed or stray pointer (--hostile-pointers)";
pub(super) const OPEN_NAN: &str = "a NaN argument";
pub(super) const OPEN_UNSUPPORTED: &str =
    "a function whose capability flag the modelDescription.xml leaves false";
pub(super) const OPEN_SHORT: &str = "a serialized FMU state of the wrong size";
pub(super) const OPEN_LENGTH: &str = "an nx or nz that is not the FMU's";
