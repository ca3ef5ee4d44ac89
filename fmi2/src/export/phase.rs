//! The states of the FMI 2.0 state machines, the states each function may be called in (its
//! allowed-state mask, as Reference-FMUs' `fmi2Functions.c`), and the interface it belongs to.

/// States of the FMI 2.0 state machines (CS: Instantiated → InitializationMode → StepComplete →
/// Terminated; ME: Instantiated → InitializationMode → EventMode ⇄ ContinuousTimeMode →
/// Terminated), plus Error and Fatal. Each is one bit so that a function's allowed states are a
/// mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Phase {
    Instantiated = 1 << 1,
    InitializationMode = 1 << 2,
    EventMode = 1 << 3,
    ContinuousTimeMode = 1 << 4,
    StepComplete = 1 << 5,
    StepInProgress = 1 << 6,
    StepFailed = 1 << 7,
    StepCanceled = 1 << 8,
    Terminated = 1 << 9,
    Error = 1 << 10,
    Fatal = 1 << 11,
}

impl Phase {
    const ALL: [Phase; 11] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
        Phase::StepComplete,
        Phase::StepInProgress,
        Phase::StepFailed,
        Phase::StepCanceled,
        Phase::Terminated,
        Phase::Error,
        Phase::Fatal,
    ];
    pub(crate) fn bit(self) -> u32 {
        self as u32
    }
    pub(crate) fn from_bits(b: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.bit() == b)
    }
}

/// The allowed-state mask of each function: the states it may be called in, one bit each.
pub(crate) mod allowed {
    use super::Phase::{self, *};
    const fn bit(p: Phase) -> u32 {
        p as u32
    }
    pub const SET_DEBUG_LOGGING: u32 = bit(Instantiated)
        | bit(InitializationMode)
        | bit(EventMode)
        | bit(ContinuousTimeMode)
        | bit(StepComplete)
        | bit(StepInProgress)
        | bit(StepFailed)
        | bit(StepCanceled)
        | bit(Terminated)
        | bit(Error);
    pub const FREE_INSTANCE: u32 = bit(Instantiated)
        | bit(InitializationMode)
        | bit(EventMode)
        | bit(ContinuousTimeMode)
        | bit(StepComplete)
        | bit(StepFailed)
        | bit(StepCanceled)
        | bit(Terminated)
        | bit(Error);
    pub const SETUP_EXPERIMENT: u32 = bit(Instantiated);
    pub const ENTER_INITIALIZATION_MODE: u32 = bit(Instantiated);
    pub const EXIT_INITIALIZATION_MODE: u32 = bit(InitializationMode);
    pub const TERMINATE: u32 =
        bit(EventMode) | bit(ContinuousTimeMode) | bit(StepComplete) | bit(StepFailed);
    pub const RESET: u32 = FREE_INSTANCE;
    pub const GET: u32 = bit(InitializationMode)
        | bit(EventMode)
        | bit(ContinuousTimeMode)
        | bit(StepComplete)
        | bit(StepFailed)
        | bit(StepCanceled)
        | bit(Terminated)
        | bit(Error);
    pub const SET_REAL: u32 = bit(Instantiated)
        | bit(InitializationMode)
        | bit(EventMode)
        | bit(ContinuousTimeMode)
        | bit(StepComplete);
    pub const SET_OTHER: u32 =
        bit(Instantiated) | bit(InitializationMode) | bit(EventMode) | bit(StepComplete);
    pub const FMU_STATE: u32 = FREE_INSTANCE;
    pub const GET_DIRECTIONAL_DERIVATIVE: u32 = GET;
    // Model Exchange
    pub const ENTER_EVENT_MODE: u32 = bit(EventMode) | bit(ContinuousTimeMode);
    pub const NEW_DISCRETE_STATES: u32 = bit(EventMode);
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = bit(EventMode);
    pub const COMPLETED_INTEGRATOR_STEP: u32 = bit(ContinuousTimeMode);
    /// FMI 2.0 §3.2.3: the time of an event instant is fixed; the time advances in
    /// Continuous-Time Mode only.
    pub const SET_TIME: u32 = bit(ContinuousTimeMode);
    pub const SET_CONTINUOUS_STATES: u32 = bit(ContinuousTimeMode);
    pub const GET_EVENT_INDICATORS: u32 = bit(InitializationMode)
        | bit(EventMode)
        | bit(ContinuousTimeMode)
        | bit(Terminated)
        | bit(Error);
    pub const GET_CONTINUOUS_STATES: u32 = GET_EVENT_INDICATORS;
    /// FMI 2.0.3 allows both in Initialization Mode as well.
    pub const GET_DERIVATIVES: u32 = bit(InitializationMode)
        | bit(EventMode)
        | bit(ContinuousTimeMode)
        | bit(Terminated)
        | bit(Error);
    pub const GET_NOMINALS: u32 = bit(Instantiated)
        | bit(InitializationMode)
        | bit(EventMode)
        | bit(ContinuousTimeMode)
        | bit(Terminated)
        | bit(Error);
    // Co-Simulation
    pub const SET_REAL_INPUT_DERIVATIVES: u32 =
        bit(Instantiated) | bit(InitializationMode) | bit(StepComplete);
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 =
        bit(StepComplete) | bit(StepFailed) | bit(StepCanceled) | bit(Terminated) | bit(Error);
    pub const DO_STEP: u32 = bit(StepComplete);
    pub const CANCEL_STEP: u32 = bit(StepInProgress);
    pub const GET_STATUS: u32 =
        bit(StepComplete) | bit(StepInProgress) | bit(StepFailed) | bit(Terminated);
}

/// Which interface a function belongs to.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Interface {
    Both,
    CoSimulation,
    ModelExchange,
}

/// An entry point: its name (for messages), allowed states and interface.
#[derive(Clone, Copy)]
pub(crate) struct EntryPoint {
    pub name: &'static str,
    pub mask: u32,
    pub interface: Interface,
}

impl EntryPoint {
    /// A function of both interfaces.
    pub const fn common(name: &'static str, mask: u32) -> Self {
        Self {
            name,
            mask,
            interface: Interface::Both,
        }
    }
    /// A function of the Co-Simulation interface only.
    pub const fn co_simulation(name: &'static str, mask: u32) -> Self {
        Self {
            name,
            mask,
            interface: Interface::CoSimulation,
        }
    }
    /// A function of the Model Exchange interface only.
    pub const fn model_exchange(name: &'static str, mask: u32) -> Self {
        Self {
            name,
            mask,
            interface: Interface::ModelExchange,
        }
    }
}
