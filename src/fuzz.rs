//! `uris fuzz`: a call-sequence fuzzer for FMI 2.0 FMUs.
//!
//! It drives an FMU's C functions directly with seeded random sequences of calls — legal ones
//! with sane arguments, legal ones with bad arguments, and calls the current state forbids —
//! and checks every answer against an oracle: its own reading of the FMI 2.0 state machines
//! (§2.1, §3.2.3 Model Exchange, §4.2.4 Co-Simulation), kept apart from the FMU's. It flags
//!
//! - an illegal call (or a call with bad arguments) that does not return `fmi2Error`,
//! - a legal call with sane arguments that fails on an instance in a known, sane state,
//! - a status outside the standard's values, and any `fmi2Fatal` (for a Rust FMU: a panic),
//! - a write past the length given to a getter or to `fmi2SerializeFMUstate`,
//! - a call that takes longer than the per-call bound (a watchdog ends the process when a call
//!   never returns, naming it).
//!
//! "Wild" arguments (huge or odd values the model may reject later, corrupted serialized states
//! an FMU without a checksum may take for real) may be accepted or refused; once one is
//! accepted the instance is *tainted* and failures of later legal calls are no longer judged,
//! until `fmi2Reset` or a restored FMU state. After `fmi2Error` the oracle puts the instance in
//! the Error state of the standard (only getters, FMU-state functions, `fmi2Reset`,
//! `fmi2FreeInstance` and `fmi2SetDebugLogging` allowed).
//!
//! The fuzzer passes freed FMU states, other instances' states and stray pointers: an FMU that
//! reads them instead of refusing them may crash the process, which is itself a finding.

use std::collections::BTreeMap;
use std::ffi::{CStr, CString};
use std::os::raw::{c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fmi2::types::*;
use fmi2::{Causality, VarType, Variability};

use crate::import::logger::{uris_fmi2_logger, LogEnv};
use crate::import::{uri, CsFunctions, Fmu, Functions, MeFunctions, Verbosity};
use crate::value::Value;

/// What to run.
#[derive(Clone, Debug)]
pub struct FuzzOptions {
    /// Number of FMI calls in all.
    pub calls: u64,
    /// Seed of the call generator: the same seed gives the same sequence of calls.
    pub seed: u64,
    /// A call taking longer is a finding; one that never returns ends the process.
    pub call_timeout: Duration,
    /// Also pass NULL, freed and stray pointers (an FMU that reads them may crash the process).
    pub hostile_pointers: bool,
}

impl Default for FuzzOptions {
    fn default() -> Self {
        Self {
            calls: 20_000,
            seed: 1,
            call_timeout: Duration::from_secs(10),
            hostile_pointers: true,
        }
    }
}

/// What kind of defect a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum FindingKind {
    /// A forbidden call, or bad arguments, answered with something other than `fmi2Error`.
    IllegalAccepted,
    /// A legal call with sane arguments failed on a sane instance.
    LegalRefused,
    /// A status that is not one of the standard's.
    BadStatus,
    /// `fmi2Fatal` (for a Rust FMU: a caught panic).
    Fatal,
    /// The FMU wrote past the length it was given.
    WritePastEnd,
    /// A call took longer than the per-call bound.
    Slow,
    /// `fmi2Instantiate` with bad arguments returned an instance, or with good ones none.
    Instantiate,
}

/// One defect, with the calls that led to it.
#[derive(Clone, Debug)]
pub struct Finding {
    pub kind: FindingKind,
    pub function: &'static str,
    /// The oracle's state of the instance before the call.
    pub state: String,
    pub detail: String,
    /// Index of the call in the whole run.
    pub call: u64,
    /// The last calls on this instance, oldest first.
    pub recent: Vec<String>,
}

/// Calls and answers of one function.
#[derive(Clone, Copy, Debug, Default)]
pub struct FunctionStats {
    pub calls: u64,
    pub ok: u64,
    pub error: u64,
    pub other: u64,
    pub slowest: Duration,
}

/// The outcome of a run.
#[derive(Clone, Debug, Default)]
pub struct FuzzReport {
    pub calls: u64,
    pub instances: u64,
    pub interfaces: Vec<&'static str>,
    pub per_function: BTreeMap<&'static str, FunctionStats>,
    pub findings: Vec<Finding>,
    pub wall: Duration,
}

impl FuzzReport {
    /// A short text: totals, the slowest call, and each finding with its recent calls.
    #[must_use]
    pub fn text(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let slowest = self
            .per_function
            .iter()
            .max_by_key(|(_, st)| st.slowest)
            .map(|(f, st)| format!("{f} {:.1} ms", st.slowest.as_secs_f64() * 1e3))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{} calls on {} instances ({}) in {:.1} s; {} functions called; slowest call: {slowest}",
            self.calls,
            self.instances,
            self.interfaces.join(", "),
            self.wall.as_secs_f64(),
            self.per_function.len(),
        );
        let _ = writeln!(
            s,
            "{:<36} {:>8} {:>8} {:>8} {:>8}",
            "function", "calls", "OK", "Error", "other"
        );
        for (name, f) in &self.per_function {
            let _ = writeln!(
                s,
                "{name:<36} {:>8} {:>8} {:>8} {:>8}",
                f.calls, f.ok, f.error, f.other
            );
        }
        if self.findings.is_empty() {
            let _ = writeln!(s, "no findings");
        } else {
            let _ = writeln!(s, "{} findings:", self.findings.len());
            for f in self.findings.iter().take(20) {
                let _ = writeln!(
                    s,
                    "  call {}: {:?} in {} (state {}): {}",
                    f.call, f.kind, f.function, f.state, f.detail
                );
                for r in &f.recent {
                    let _ = writeln!(s, "      {r}");
                }
            }
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// The oracle
// ---------------------------------------------------------------------------------------------

/// The states of the standard's state machines that a sequence of calls can reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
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
struct Oracle {
    st: St,
    me: bool,
    setup: bool,
    time: f64,
    stop: Option<f64>,
    /// ME: time of the last completed integrator step or event.
    committed: f64,
    /// A wild argument was accepted: failures of legal calls are no longer judged.
    tainted: bool,
}

impl Oracle {
    fn new(me: bool) -> Self {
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
enum F {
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

const COMMON: &[F] = &[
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
const CS_ONLY: &[F] = &[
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
const ME_ONLY: &[F] = &[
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
    fn name(self) -> &'static str {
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
    fn allowed(self, st: St, me: bool) -> bool {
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
struct Call {
    f: F,
    /// The oracle's state before the call.
    before: St,
    args: Args,
    /// `fmi2Discard` is a success (status getters of kinds the FMU does not provide).
    discard_ok: bool,
}

impl Call {
    fn new(f: F, before: St, args: Args, discard_ok: bool) -> Self {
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
enum Args {
    /// Sane: a legal call must succeed.
    Sane,
    /// Forbidden by the standard or self-contradictory: the answer must be `fmi2Error`.
    Bad,
    /// Allowed but odd: either answer is fine; acceptance taints the instance.
    Wild,
}

// ---------------------------------------------------------------------------------------------
// The generator
// ---------------------------------------------------------------------------------------------

/// SplitMix64: small, fast and good enough to pick calls.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// A variable as the fuzzer sees it.
#[derive(Clone, Debug)]
struct Var {
    vr: u32,
    ty: VarType,
    causality: Causality,
    variability: Variability,
    start: Option<Value>,
}

/// The FMU's facts the oracle needs.
struct Facts {
    guid: CString,
    resources: CString,
    vars: Vec<Var>,
    categories: Vec<CString>,
    nx: usize,
    nz: usize,
    states: bool,
    serialize: bool,
    directional: bool,
    interpolate: bool,
    output_derivatives: bool,
    max_vr: u32,
}

impl Facts {
    fn of(fmu: &Fmu) -> Result<Self, String> {
        let md = fmu.model_description();
        let cs = md.co_simulation.clone().unwrap_or_default();
        let c = |s: &str| CString::new(s).map_err(|_| format!("{s:?} contains NUL"));
        let vars: Vec<Var> = md
            .variables
            .iter()
            .map(|v| Var {
                vr: v.value_reference,
                ty: v.ty,
                causality: v.causality,
                variability: v.variability,
                start: v.start.clone(),
            })
            .collect();
        Ok(Self {
            guid: c(&md.guid)?,
            resources: c(&uri::file_uri(&fmu.unpacked_dir().join("resources")))?,
            max_vr: vars.iter().map(|v| v.vr).max().unwrap_or(0),
            vars,
            categories: md
                .log_categories
                .iter()
                .map(|l| c(&l.name))
                .collect::<Result<_, _>>()?,
            nx: md.derivatives.len(),
            nz: md.number_of_event_indicators,
            states: cs.can_get_and_set_fmu_state,
            serialize: cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state,
            directional: cs.provides_directional_derivative,
            interpolate: cs.can_interpolate_inputs,
            output_derivatives: cs.max_output_derivative_order > 0,
        })
    }
}

/// A settable variable for state `st` and a sane value for it, or `None`.
fn sane_set(rng: &mut Rng, facts: &Facts, ty: VarType, st: St) -> Option<(u32, Value)> {
    let ok: Vec<&Var> = facts
        .vars
        .iter()
        .filter(|v| v.ty == ty)
        .filter(|v| match st {
            St::Instantiated | St::Initialization => {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability != Variability::Constant)
            }
            St::StepComplete | St::Event => {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability == Variability::Tunable)
            }
            St::Continuous => {
                v.causality == Causality::Input && v.variability == Variability::Continuous
            }
            _ => false,
        })
        .filter(|v| v.causality == Causality::Input || v.start.is_some())
        .collect();
    if ok.is_empty() {
        return None;
    }
    let v = *rng.pick(&ok);
    let value = match (&v.start, v.causality, ty) {
        (_, Causality::Input, VarType::Real) => Value::Real(rng.unit()),
        (Some(s), _, _) => s.clone(),
        (None, _, VarType::Integer) => Value::Integer(0),
        (None, _, VarType::Boolean) => Value::Boolean(false),
        (None, _, VarType::String) => Value::String(String::new()),
        (None, _, VarType::Real) => Value::Real(0.0),
    };
    Some((v.vr, value))
}

/// A variable of type `ty` that may not be set in state `st` (an output or local after
/// initialization, a constant, a fixed parameter after initialization).
fn unsettable(rng: &mut Rng, facts: &Facts, ty: VarType, st: St) -> Option<u32> {
    let bad: Vec<u32> = facts
        .vars
        .iter()
        .filter(|v| v.ty == ty)
        .filter(|v| {
            v.variability == Variability::Constant
                || (matches!(st, St::StepComplete | St::Event | St::Continuous)
                    && (matches!(
                        v.causality,
                        Causality::Output | Causality::Local | Causality::CalculatedParameter
                    ) || (v.causality == Causality::Parameter
                        && v.variability == Variability::Fixed)))
        })
        .map(|v| v.vr)
        .collect();
    (!bad.is_empty()).then(|| *rng.pick(&bad))
}

// ---------------------------------------------------------------------------------------------
// One instance under test
// ---------------------------------------------------------------------------------------------

/// A saved FMU state the fuzzer holds, with the oracle as it was.
struct Held {
    ptr: fmi2FMUstate,
    oracle: Oracle,
}

struct Subject<'a> {
    f: &'a Functions,
    cs_f: &'a CsFunctions,
    me_f: Option<&'a MeFunctions>,
    c: fmi2Component,
    oracle: Oracle,
    held: Vec<Held>,
    stale: Vec<fmi2FMUstate>,
    blobs: Vec<(Vec<u8>, Oracle)>,
    last_states: Option<Vec<f64>>,
    recent: Vec<String>,
    _log: Box<LogEnv>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

/// Elements appended to every output buffer; they must come back unchanged.
const CANARY: usize = 4;
const CANARY_F64: f64 = -7.77e77;

fn canary_ok<T: PartialEq + Copy>(buf: &[T], n: usize, mark: T) -> bool {
    buf[n..].iter().all(|&x| x == mark)
}

/// Shared with the watchdog: the call in progress and when it must be over.
struct Watch {
    deadline_ms: AtomicU64,
    call: Mutex<String>,
    done: AtomicBool,
}

/// The fuzzer.
struct Fuzzer<'a> {
    fmu: &'a Fmu,
    facts: Facts,
    rng: Rng,
    options: FuzzOptions,
    report: FuzzReport,
    started: Instant,
    watch: Arc<Watch>,
    /// This call gets sane arguments only.
    clean: bool,
}

impl<'a> Fuzzer<'a> {
    fn instantiate(&mut self, me: bool, name: &str, guid: Option<&CStr>) -> Option<Subject<'a>> {
        let lib = self.fmu.library();
        let log = LogEnv::new(name, Verbosity::Quiet);
        let env = std::ptr::from_ref::<LogEnv>(&log)
            .cast_mut()
            .cast::<c_void>();
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(uris_fmi2_logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: env,
        });
        let c_name = CString::new(name).ok()?;
        let guid = guid.unwrap_or(&self.facts.guid).as_ptr();
        let resources = self.facts.resources.as_ptr();
        let kind = if me { 0 } else { 1 };
        let c = self.timed("fmi2Instantiate", || {
            // SAFETY: NUL-terminated strings and a callback struct that live as long as the
            // instance (owned by the `Subject`).
            unsafe {
                (lib.functions.instantiate)(
                    c_name.as_ptr(),
                    kind,
                    guid,
                    resources,
                    &*callbacks,
                    fmi2False,
                    fmi2False,
                )
            }
        });
        if c.is_null() {
            return None;
        }
        self.report.instances += 1;
        Some(Subject {
            f: &lib.functions,
            cs_f: lib.cs_functions.as_ref()?,
            me_f: lib.me_functions.as_ref(),
            c,
            oracle: Oracle::new(me),
            held: Vec::new(),
            stale: Vec::new(),
            blobs: Vec::new(),
            last_states: None,
            recent: Vec::new(),
            _log: log,
            _callbacks: callbacks,
        })
    }

    /// Runs `call` under the watchdog and records its duration (under `name`).
    fn timed<T>(&mut self, name: &'static str, call: impl FnOnce() -> T) -> T {
        let now = self.started.elapsed();
        let limit = now + self.options.call_timeout * 3;
        if let Ok(mut g) = self.watch.call.lock() {
            name.clone_into(&mut g);
        }
        self.watch
            .deadline_ms
            .store(limit.as_millis() as u64 + 1, Ordering::SeqCst);
        let t = Instant::now();
        let out = call();
        let took = t.elapsed();
        self.watch.deadline_ms.store(0, Ordering::SeqCst);
        let st = self.report.per_function.entry(name).or_default();
        st.slowest = st.slowest.max(took);
        if took > self.options.call_timeout {
            self.report.findings.push(Finding {
                kind: FindingKind::Slow,
                function: name,
                state: String::new(),
                detail: format!("took {:.1} s", took.as_secs_f64()),
                call: self.report.calls,
                recent: Vec::new(),
            });
        }
        out
    }

    fn finding(&mut self, s: &Subject<'_>, kind: FindingKind, f: F, before: St, detail: String) {
        if self.report.findings.len() < 1000 {
            self.report.findings.push(Finding {
                kind,
                function: f.name(),
                state: format!("{before:?}"),
                detail,
                call: self.report.calls,
                recent: s.recent.clone(),
            });
        }
    }

    /// Judges the status `raw` of call `f` made in state `before` with arguments `args`;
    /// returns whether the call succeeded (OK, Warning, or an allowed Discard).
    fn judge(&mut self, s: &mut Subject<'_>, call: Call, raw: c_int, what: &str) -> bool {
        let Call {
            f,
            before,
            args,
            discard_ok,
        } = call;
        self.report.calls += 1;
        let legal = f.allowed(before, s.oracle.me);
        let entry = self.report.per_function.entry(f.name()).or_default();
        entry.calls += 1;
        s.recent.push(format!("{} {what} -> {raw}", f.name()));
        if s.recent.len() > 12 {
            s.recent.remove(0);
        }
        let status = match raw {
            0 => fmi2Status::fmi2OK,
            1 => fmi2Status::fmi2Warning,
            2 => fmi2Status::fmi2Discard,
            3 => fmi2Status::fmi2Error,
            4 => fmi2Status::fmi2Fatal,
            5 => fmi2Status::fmi2Pending,
            other => {
                entry.other += 1;
                self.finding(
                    s,
                    FindingKind::BadStatus,
                    f,
                    before,
                    format!("status {other}"),
                );
                s.oracle.st = St::Error;
                return false;
            }
        };
        match status {
            fmi2Status::fmi2OK => entry.ok += 1,
            fmi2Status::fmi2Error => entry.error += 1,
            _ => entry.other += 1,
        }
        let expect_error = !legal || args == Args::Bad;
        let success = matches!(status, fmi2Status::fmi2OK | fmi2Status::fmi2Warning)
            || (status == fmi2Status::fmi2Discard && discard_ok);
        match status {
            fmi2Status::fmi2Fatal => {
                let msg = s._log.take_last_error().unwrap_or_default();
                self.finding(
                    s,
                    FindingKind::Fatal,
                    f,
                    before,
                    format!("fmi2Fatal: {msg}"),
                );
            }
            fmi2Status::fmi2Pending => {
                self.finding(s, FindingKind::BadStatus, f, before, "fmi2Pending".into());
            }
            _ if expect_error && status != fmi2Status::fmi2Error => {
                let why = if legal {
                    "bad arguments"
                } else {
                    "not allowed in this state"
                };
                self.finding(
                    s,
                    FindingKind::IllegalAccepted,
                    f,
                    before,
                    format!("{why} ({what}), answered {}", status.as_str()),
                );
            }
            _ if !expect_error && args == Args::Sane && !success && !s.oracle.tainted => {
                let msg = s._log.take_last_error().unwrap_or_default();
                self.finding(
                    s,
                    FindingKind::LegalRefused,
                    f,
                    before,
                    format!("{what}: {} ({msg})", status.as_str()),
                );
            }
            _ => {}
        }
        if status == fmi2Status::fmi2Error || status == fmi2Status::fmi2Fatal {
            s.oracle.st = St::Error;
        } else if args == Args::Wild && success {
            s.oracle.tainted = true;
        }
        legal && args != Args::Bad && success
    }

    /// Picks and makes one call on `s`; `false` when the instance was freed.
    #[allow(clippy::too_many_lines)]
    fn one_call(&mut self, s: &mut Subject<'_>) -> bool {
        let me = s.oracle.me;
        let pool: Vec<F> = COMMON
            .iter()
            .chain(if me { ME_ONLY } else { CS_ONLY })
            .copied()
            .collect();
        // Mostly calls the state allows and sane arguments, so that sequences get deep.
        let st = s.oracle.st;
        self.clean = st == St::Error || self.rng.chance(0.85);
        let f = if self.rng.chance(if st == St::Error { 0.5 } else { 0.3 }) {
            self.progress(st, s.oracle.setup)
        } else {
            loop {
                let f = *self.rng.pick(&pool);
                let rare = matches!(f, F::FreeInstance | F::Reset | F::Terminate);
                if rare && !self.rng.chance(0.05) {
                    continue;
                }
                if f.allowed(st, me) || self.rng.chance(0.15) {
                    break f;
                }
            }
        };
        let before = s.oracle.st;
        let fns = s.f;
        let cfns = s.cs_f;
        let c = s.c;
        match f {
            F::SetDebugLogging => {
                let (names, args): (Vec<*const std::os::raw::c_char>, Args) = if self.odd(0.2) {
                    (vec![c"noSuchCategory".as_ptr()], Args::Wild)
                } else {
                    let k = self.rng.below(self.facts.categories.len() + 1);
                    (
                        self.facts
                            .categories
                            .iter()
                            .take(k)
                            .map(|n| n.as_ptr())
                            .collect(),
                        Args::Sane,
                    )
                };
                let on = if self.rng.chance(0.5) {
                    fmi2True
                } else {
                    fmi2False
                };
                // SAFETY: `names` holds `names.len()` NUL-terminated strings.
                let r = self.timed(f.name(), || unsafe {
                    (fns.set_debug_logging)(c, on, names.len(), names.as_ptr())
                });
                self.judge(
                    s,
                    Call::new(f, before, args, false),
                    r,
                    &format!("{} categories", names.len()),
                );
            }
            F::SetupExperiment => {
                let start = *self.rng.pick(&[0.0, 0.0, 10.0, 1e6, 1e9]);
                let (stop_defined, stop, args) = match self.arm(6) {
                    0 => (fmi2True, start + 5.0, Args::Sane),
                    1 => (fmi2True, start - 1.0, Args::Bad),
                    2 => (fmi2False, 0.0, Args::Sane),
                    3 if self.rng.chance(0.3) => (fmi2True, f64::NAN, Args::Bad),
                    _ => (fmi2False, 0.0, Args::Sane),
                };
                // SAFETY: plain values.
                let r = self.timed(f.name(), || unsafe {
                    (fns.setup_experiment)(c, fmi2False, 0.0, start, stop_defined, stop)
                });
                if self.judge(
                    s,
                    Call::new(f, before, args, false),
                    r,
                    &format!("start {start} stop {stop}"),
                ) {
                    let o = &mut s.oracle;
                    o.setup = true;
                    o.time = start;
                    o.committed = start;
                    o.stop = (stop_defined == fmi2True).then_some(stop);
                }
            }
            F::EnterInit => {
                let args = if s.oracle.setup {
                    Args::Sane
                } else {
                    Args::Bad
                };
                // SAFETY: `c` is a live instance.
                let r = self.timed(f.name(), || unsafe { (fns.enter_initialization_mode)(c) });
                if self.judge(s, Call::new(f, before, args, false), r, "") {
                    s.oracle.st = St::Initialization;
                }
            }
            F::ExitInit => {
                // SAFETY: `c` is a live instance.
                let r = self.timed(f.name(), || unsafe { (fns.exit_initialization_mode)(c) });
                if self.judge(s, Call::new(f, before, Args::Sane, false), r, "") {
                    s.oracle.st = if me { St::Event } else { St::StepComplete };
                }
            }
            F::Terminate => {
                // SAFETY: `c` is a live instance.
                let r = self.timed(f.name(), || unsafe { (fns.terminate)(c) });
                if self.judge(s, Call::new(f, before, Args::Sane, false), r, "") {
                    s.oracle.st = St::Terminated;
                }
            }
            F::Reset => {
                // SAFETY: `c` is a live instance.
                let r = self.timed(f.name(), || unsafe { (fns.reset)(c) });
                if self.judge(s, Call::new(f, before, Args::Sane, false), r, "") {
                    s.oracle = Oracle::new(me);
                }
            }
            F::FreeInstance => {
                self.report.calls += 1;
                self.report.per_function.entry(f.name()).or_default().calls += 1;
                // SAFETY: `c` is live and freed once; the states it made die with it.
                self.timed(f.name(), || unsafe { (fns.free_instance)(c) });
                return false;
            }
            F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => self.get(s, f, before),
            F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => self.set(s, f, before),
            F::GetState | F::SetState | F::FreeState | F::SerializeState | F::DeserializeState => {
                self.states(s, f, before);
            }
            F::DirectionalDerivative => {
                let args = if self.facts.directional {
                    Args::Sane
                } else {
                    Args::Bad
                };
                let (unknown, known, seed) = (0u32, 0u32, 1.0f64);
                let mut out = [0.0; 1 + CANARY];
                out[1..].fill(CANARY_F64);
                // SAFETY: one element in and out, with room after it for the canary.
                let r = self.timed(f.name(), || unsafe {
                    (fns.get_directional_derivative)(
                        c,
                        &unknown,
                        1,
                        &known,
                        1,
                        &seed,
                        out.as_mut_ptr(),
                    )
                });
                self.check_canary(s, f, before, canary_ok(&out, 1, CANARY_F64));
                self.judge(s, Call::new(f, before, args, false), r, "1 unknown");
            }
            F::SetInputDerivatives => {
                let args = if self.facts.interpolate {
                    Args::Wild
                } else {
                    Args::Bad
                };
                let (vr, order, v) = (0u32, 1, 1.0);
                // SAFETY: one element each.
                let r = self.timed(f.name(), || unsafe {
                    (cfns.set_real_input_derivatives)(c, &vr, 1, &order, &v)
                });
                self.judge(s, Call::new(f, before, args, false), r, "");
            }
            F::GetOutputDerivatives => {
                let args = if self.facts.output_derivatives {
                    Args::Wild
                } else {
                    Args::Bad
                };
                let (vr, order) = (0u32, 1);
                let mut out = [0.0; 1 + CANARY];
                out[1..].fill(CANARY_F64);
                // SAFETY: one element in and out, with room for the canary.
                let r = self.timed(f.name(), || unsafe {
                    (cfns.get_real_output_derivatives)(c, &vr, 1, &order, out.as_mut_ptr())
                });
                self.check_canary(s, f, before, canary_ok(&out, 1, CANARY_F64));
                self.judge(s, Call::new(f, before, args, false), r, "");
            }
            F::DoStep => {
                let o = &s.oracle;
                let now = o.time;
                let h = *self.rng.pick(&[1.0, 1.0, 0.5, 0.25, 2.0, 0.1]);
                let (t, h, args) = match self.arm(12) {
                    0 => (now + 1.0, h, Args::Bad),
                    1 => (now, 0.0, Args::Bad),
                    2 => (now, -1.0, Args::Bad),
                    3 => (now, f64::NAN, Args::Bad),
                    4 => (now, 1e300, Args::Wild),
                    _ => (now, h, Args::Sane),
                };
                // Clearly past the stop time: an error; within rounding of it: either answer.
                let args = match o.stop {
                    Some(stop) if args == Args::Sane && t + h > stop + 1e-6 * h => Args::Bad,
                    Some(stop) if args == Args::Sane && t + h > stop => Args::Wild,
                    _ => args,
                };
                // SAFETY: plain values.
                let r = self.timed(f.name(), || unsafe { (cfns.do_step)(c, t, h, fmi2True) });
                if self.judge(
                    s,
                    Call::new(f, before, args, false),
                    r,
                    &format!("t {t} h {h}"),
                ) {
                    s.oracle.time = t + h;
                }
            }
            F::CancelStep => {
                // SAFETY: `c` is a live instance.
                let r = self.timed(f.name(), || unsafe { (cfns.cancel_step)(c) });
                self.judge(s, Call::new(f, before, Args::Sane, false), r, "");
            }
            F::GetStatus
            | F::GetRealStatus
            | F::GetIntegerStatus
            | F::GetBooleanStatus
            | F::GetStringStatus => {
                let (kind, args) = if self.odd(0.15) {
                    (7, Args::Bad)
                } else {
                    (self.rng.below(4) as c_int, Args::Sane)
                };
                let mut buf = [0u64; 1 + CANARY];
                buf[1..].fill(0xdead_beef_dead_beef);
                let p = buf.as_mut_ptr();
                // SAFETY: room for one value of any of the status types (8 bytes) and the canary.
                let r = self.timed(f.name(), || unsafe {
                    match f {
                        F::GetStatus => (cfns.get_status)(c, kind, p.cast()),
                        F::GetRealStatus => (cfns.get_real_status)(c, kind, p.cast()),
                        F::GetIntegerStatus => (cfns.get_integer_status)(c, kind, p.cast()),
                        F::GetBooleanStatus => (cfns.get_boolean_status)(c, kind, p.cast()),
                        _ => (cfns.get_string_status)(c, kind, p.cast()),
                    }
                });
                self.check_canary(s, f, before, canary_ok(&buf, 1, 0xdead_beef_dead_beef));
                self.judge(
                    s,
                    Call::new(f, before, args, true),
                    r,
                    &format!("kind {kind}"),
                );
            }
            _ => self.model_exchange(s, f, before),
        }
        true
    }

    /// `true` with probability `p` when hostile pointers are on.
    fn hostile(&mut self, p: f64) -> bool {
        self.options.hostile_pointers && self.odd(p)
    }

    /// `true` with probability `p`, unless this call is a clean one.
    fn odd(&mut self, p: f64) -> bool {
        !self.clean && self.rng.chance(p)
    }

    /// A variant among `n`: the last one (always a sane one) for a clean call.
    fn arm(&mut self, n: usize) -> usize {
        if self.clean {
            n - 1
        } else {
            self.rng.below(n)
        }
    }

    /// The next call along the standard's path from state `st` (so that sequences get deep).
    fn progress(&mut self, st: St, setup: bool) -> F {
        match st {
            St::Instantiated if !setup => F::SetupExperiment,
            St::Instantiated => F::EnterInit,
            St::Initialization => F::ExitInit,
            St::StepComplete => F::DoStep,
            St::Event => *self.rng.pick(&[F::NewDiscreteStates, F::EnterContinuous]),
            St::Continuous => *self.rng.pick(&[
                F::SetTime,
                F::CompletedStep,
                F::GetDerivatives,
                F::GetStates,
                F::SetStates,
                F::EnterEventMode,
            ]),
            St::Terminated => F::Reset,
            St::Error => *self.rng.pick(&[F::Reset, F::SetState]),
        }
    }

    fn check_canary(&mut self, s: &Subject<'_>, f: F, before: St, ok: bool) {
        if !ok {
            self.finding(
                s,
                FindingKind::WritePastEnd,
                f,
                before,
                "wrote past the given length".into(),
            );
        }
    }

    /// Value references for a getter: sane ones of type `ty`, or a bad one.
    fn refs(&mut self, ty: VarType) -> (Vec<u32>, Args) {
        let of: Vec<u32> = self
            .facts
            .vars
            .iter()
            .filter(|v| v.ty == ty)
            .map(|v| v.vr)
            .collect();
        if of.is_empty() || self.odd(0.1) {
            let wrong_type: Vec<u32> = self
                .facts
                .vars
                .iter()
                .filter(|v| v.ty != ty)
                .map(|v| v.vr)
                .collect();
            if !wrong_type.is_empty() && self.rng.chance(0.5) {
                return (vec![*self.rng.pick(&wrong_type)], Args::Bad);
            }
            return (vec![self.facts.max_vr.saturating_add(1000)], Args::Bad);
        }
        let n = 1 + self.rng.below(of.len().min(40));
        ((0..n).map(|_| *self.rng.pick(&of)).collect(), Args::Sane)
    }

    fn get(&mut self, s: &mut Subject<'_>, f: F, before: St) {
        let (fns, c) = (s.f, s.c);
        let ty = match f {
            F::GetReal => VarType::Real,
            F::GetInteger => VarType::Integer,
            F::GetBoolean => VarType::Boolean,
            _ => VarType::String,
        };
        let (vrs, mut args) = self.refs(ty);
        let n = vrs.len();
        let null_out = self.hostile(0.03);
        if null_out {
            args = Args::Bad;
        }
        let mut buf = vec![0x5a5a_5a5a_5a5a_5a5au64; n + CANARY];
        let p = if null_out {
            null_mut()
        } else {
            buf.as_mut_ptr()
        };
        // SAFETY: `vrs` has `n` elements; `buf` has room for `n` values of any type (8 bytes
        // each) and the canary, or the pointer is NULL (a bad argument the FMU must refuse).
        let r = self.timed(f.name(), || unsafe {
            match ty {
                VarType::Real => (fns.get_real)(c, vrs.as_ptr(), n, p.cast()),
                VarType::Integer => (fns.get_integer)(c, vrs.as_ptr(), n, p.cast()),
                VarType::Boolean => (fns.get_boolean)(c, vrs.as_ptr(), n, p.cast()),
                VarType::String => (fns.get_string)(c, vrs.as_ptr(), n, p.cast()),
            }
        });
        // The values are 4 (Integer, Boolean) or 8 bytes wide: check the bytes after n values.
        let width = match ty {
            VarType::Integer | VarType::Boolean => 4,
            _ => 8,
        };
        // SAFETY: viewing the u64 buffer as bytes.
        let bytes = unsafe { std::slice::from_raw_parts(buf.as_ptr().cast::<u8>(), buf.len() * 8) };
        let ok = bytes[n * width..].iter().all(|&b| b == 0x5a);
        self.check_canary(s, f, before, ok);
        self.judge(
            s,
            Call::new(f, before, args, false),
            r,
            &format!("{n} refs"),
        );
    }

    fn set(&mut self, s: &mut Subject<'_>, f: F, before: St) {
        let (fns, c) = (s.f, s.c);
        let ty = match f {
            F::SetReal => VarType::Real,
            F::SetInteger => VarType::Integer,
            F::SetBoolean => VarType::Boolean,
            _ => VarType::String,
        };
        let st = s.oracle.st;
        let choice = self.arm(10);
        let (vr, value, args) = match choice {
            0 => match unsettable(&mut self.rng, &self.facts, ty, st) {
                Some(vr) => (vr, None, Args::Bad),
                None => (self.facts.max_vr.saturating_add(1000), None, Args::Bad),
            },
            1 if ty == VarType::Real => match sane_set(&mut self.rng, &self.facts, ty, st) {
                Some((vr, _)) => (vr, Some(Value::Real(f64::NAN)), Args::Bad),
                None => return,
            },
            2 => match sane_set(&mut self.rng, &self.facts, ty, st) {
                // Odd values: huge, negative, a path that does not exist.
                Some((vr, _)) => {
                    let wild = match ty {
                        VarType::Real => {
                            Value::Real(*self.rng.pick(&[1e300, -1e300, 1e-300, -1.0]))
                        }
                        VarType::Integer => {
                            Value::Integer(*self.rng.pick(&[i32::MIN, -1, 7, i32::MAX]))
                        }
                        VarType::Boolean => Value::Boolean(true),
                        VarType::String => Value::String("/nonexistent/file".into()),
                    };
                    (vr, Some(wild), Args::Wild)
                }
                None => return,
            },
            _ => match sane_set(&mut self.rng, &self.facts, ty, st) {
                Some((vr, v)) => (vr, Some(v), Args::Sane),
                None => return,
            },
        };
        // Not settable in this state: the standard's rule, whatever the value.
        let value = value.unwrap_or(match ty {
            VarType::Real => Value::Real(0.0),
            VarType::Integer => Value::Integer(0),
            VarType::Boolean => Value::Boolean(false),
            VarType::String => Value::String(String::new()),
        });
        let text = CString::new(match &value {
            Value::String(s) => s.clone(),
            _ => String::new(),
        })
        .unwrap_or_default();
        let tp = text.as_ptr();
        // SAFETY: one value reference and one value of the matching type.
        let r = self.timed(f.name(), || unsafe {
            match &value {
                Value::Real(x) => (fns.set_real)(c, &vr, 1, x),
                Value::Integer(i) => (fns.set_integer)(c, &vr, 1, i),
                Value::Boolean(b) => {
                    let b = if *b { fmi2True } else { fmi2False };
                    (fns.set_boolean)(c, &vr, 1, &b)
                }
                Value::String(_) => (fns.set_string)(c, &vr, 1, &tp),
            }
        });
        self.judge(
            s,
            Call::new(f, before, args, false),
            r,
            &format!("vr {vr} = {value:?}"),
        );
    }

    fn states(&mut self, s: &mut Subject<'_>, f: F, before: St) {
        let (fns, c) = (s.f, s.c);
        let supported = if matches!(f, F::SerializeState | F::DeserializeState) {
            self.facts.serialize
        } else {
            self.facts.states
        };
        let unsupported = if supported { Args::Sane } else { Args::Bad };
        match f {
            F::GetState => {
                let overwrite = !s.held.is_empty() && self.rng.chance(0.3);
                let mut slot: fmi2FMUstate = if overwrite {
                    s.held[self.rng.below(s.held.len())].ptr
                } else {
                    null_mut()
                };
                let null_slot = self.hostile(0.05);
                let args = if null_slot { Args::Bad } else { unsupported };
                let p: *mut fmi2FMUstate = if null_slot { null_mut() } else { &mut slot };
                // SAFETY: a pointer to a slot holding NULL or a live state, or NULL (refused).
                let r = self.timed(f.name(), || unsafe { (fns.get_fmu_state)(c, p) });
                if self.judge(
                    s,
                    Call::new(f, before, args, false),
                    r,
                    if overwrite { "overwrite" } else { "new" },
                ) {
                    let oracle = s.oracle.clone();
                    match s.held.iter_mut().find(|h| h.ptr == slot) {
                        Some(h) => h.oracle = oracle,
                        None => s.held.push(Held { ptr: slot, oracle }),
                    }
                }
            }
            F::SetState => {
                let (ptr, args, which) = self.some_state(s);
                if which == "none" {
                    return;
                }
                let args = if args == Args::Sane {
                    unsupported
                } else {
                    args
                };
                // SAFETY: a live state of this instance, or a pointer the FMU must refuse.
                let r = self.timed(f.name(), || unsafe { (fns.set_fmu_state)(c, ptr) });
                if self.judge(s, Call::new(f, before, args, false), r, which) {
                    if let Some(h) = s.held.iter().find(|h| h.ptr == ptr) {
                        s.oracle = h.oracle.clone();
                    }
                }
            }
            F::FreeState => {
                let (ptr, args, which) = self.some_state(s);
                if which == "none" {
                    return;
                }
                // Freeing NULL is ignored (FMI 2.0 §2.1.8).
                let args = if ptr.is_null() { Args::Sane } else { args };
                let args = if args == Args::Sane {
                    unsupported
                } else {
                    args
                };
                let mut slot = ptr;
                // SAFETY: as for SetState.
                let r = self.timed(f.name(), || unsafe { (fns.free_fmu_state)(c, &mut slot) });
                if self.judge(s, Call::new(f, before, args, false), r, which) && !ptr.is_null() {
                    s.held.retain(|h| h.ptr != ptr);
                    s.stale.push(ptr);
                    if s.stale.len() > 8 {
                        s.stale.remove(0);
                    }
                }
            }
            F::SerializeState => {
                let (ptr, args, which) = self.some_state(s);
                if which == "none" {
                    return;
                }
                let args = if args == Args::Sane {
                    unsupported
                } else {
                    args
                };
                let mut size = 0usize;
                // SAFETY: as for SetState; `size` is a valid out pointer.
                let r = self.timed("fmi2SerializedFMUstateSize", || unsafe {
                    (fns.serialized_fmu_state_size)(c, ptr, &mut size)
                });
                if !self.judge(s, Call::new(f, before, args, false), r, which) || size > (1 << 28) {
                    return;
                }
                let short = self.odd(0.1);
                let n = if short { size.saturating_sub(1) } else { size };
                let mut buf = vec![0xa5u8; n + 8 * CANARY];
                let bp = buf.as_mut_ptr();
                let before2 = s.oracle.st;
                // SAFETY: room for `n` bytes plus the canary.
                let r = self.timed(f.name(), || unsafe {
                    (fns.serialize_fmu_state)(c, ptr, bp.cast(), n)
                });
                self.check_canary(s, f, before2, buf[n..].iter().all(|&b| b == 0xa5));
                let args = if short { Args::Bad } else { Args::Sane };
                if self.judge(
                    s,
                    Call::new(f, before2, args, false),
                    r,
                    &format!("{n} bytes"),
                ) {
                    buf.truncate(n);
                    let oracle = s
                        .held
                        .iter()
                        .find(|h| h.ptr == ptr)
                        .map(|h| h.oracle.clone());
                    if let Some(o) = oracle {
                        s.blobs.push((buf, o));
                        if s.blobs.len() > 4 {
                            s.blobs.remove(0);
                        }
                    }
                }
            }
            F::DeserializeState => {
                if s.blobs.is_empty() {
                    return;
                }
                let (mut bytes, oracle) = s.blobs[self.rng.below(s.blobs.len())].clone();
                let args = match self.arm(8) {
                    0 => {
                        bytes.truncate(self.rng.below(bytes.len()));
                        Args::Bad
                    }
                    1 => {
                        let i = self.rng.below(bytes.len());
                        bytes[i] ^= 1 << self.rng.below(8);
                        Args::Wild
                    }
                    _ => unsupported,
                };
                let mut slot: fmi2FMUstate = null_mut();
                // SAFETY: `bytes` has `bytes.len()` bytes; `slot` is a valid out pointer.
                let r = self.timed(f.name(), || unsafe {
                    (fns.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut slot)
                });
                if self.judge(
                    s,
                    Call::new(f, before, args, false),
                    r,
                    &format!("{} bytes", bytes.len()),
                ) && !slot.is_null()
                {
                    let mut oracle = oracle;
                    oracle.tainted |= args == Args::Wild;
                    s.held.push(Held { ptr: slot, oracle });
                }
            }
            _ => unreachable!("not an FMU-state function"),
        }
    }

    /// A state pointer for Set/Free/Serialize: a live one (sane), or NULL, a freed one, or a
    /// stray address (bad).
    fn some_state(&mut self, s: &Subject<'_>) -> (fmi2FMUstate, Args, &'static str) {
        let live: Vec<fmi2FMUstate> = s.held.iter().map(|h| h.ptr).collect();
        let stale: Vec<fmi2FMUstate> = s
            .stale
            .iter()
            .copied()
            .filter(|p| !live.contains(p))
            .collect();
        if !self.options.hostile_pointers {
            return match live.is_empty() {
                true => (null_mut(), Args::Bad, "none"),
                false => (*self.rng.pick(&live), Args::Sane, "live"),
            };
        }
        match self.arm(10) {
            0 => (null_mut(), Args::Bad, "NULL"),
            1 if !stale.is_empty() => (*self.rng.pick(&stale), Args::Bad, "freed"),
            2 => (
                std::ptr::from_ref(&self.facts).cast_mut().cast(),
                Args::Bad,
                "stray",
            ),
            _ if !live.is_empty() => (*self.rng.pick(&live), Args::Sane, "live"),
            _ => (null_mut(), Args::Bad, "NULL"),
        }
    }

    fn model_exchange(&mut self, s: &mut Subject<'_>, f: F, before: St) {
        let Some(me) = s.me_f else { return };
        let c = s.c;
        let (nx, nz) = (self.facts.nx, self.facts.nz);
        match f {
            F::EnterEventMode => {
                // SAFETY: `c` is a live instance.
                let r = self.timed(f.name(), || unsafe { (me.enter_event_mode)(c) });
                if self.judge(s, Call::new(f, before, Args::Sane, false), r, "") {
                    s.oracle.st = St::Event;
                    s.oracle.committed = s.oracle.time;
                }
            }
            F::EnterContinuous => {
                // SAFETY: `c` is a live instance.
                let r = self.timed(f.name(), || unsafe { (me.enter_continuous_time_mode)(c) });
                if self.judge(s, Call::new(f, before, Args::Sane, false), r, "") {
                    s.oracle.st = St::Continuous;
                }
            }
            F::NewDiscreteStates => {
                let mut info = fmi2EventInfo::default();
                let bad = self.hostile(0.05);
                let p: *mut fmi2EventInfo = if bad { null_mut() } else { &mut info };
                // SAFETY: a valid out pointer, or NULL (refused).
                let r = self.timed(f.name(), || unsafe { (me.new_discrete_states)(c, p) });
                let args = if bad { Args::Bad } else { Args::Sane };
                if self.judge(s, Call::new(f, before, args, false), r, "")
                    && info.valuesOfContinuousStatesChanged == fmi2True
                {
                    s.last_states = None;
                }
            }
            F::CompletedStep => {
                let (mut enter, mut term) = (0, 0);
                let bad = self.hostile(0.05);
                let p: *mut fmi2Boolean = if bad { null_mut() } else { &mut enter };
                // SAFETY: valid out pointers, or NULL (refused).
                let r = self.timed(f.name(), || unsafe {
                    (me.completed_integrator_step)(c, fmi2True, p, &mut term)
                });
                let args = if bad { Args::Bad } else { Args::Sane };
                if self.judge(s, Call::new(f, before, args, false), r, "") {
                    s.oracle.committed = s.oracle.time;
                }
            }
            F::SetTime => {
                let o = &s.oracle;
                let (t, args) = match self.arm(8) {
                    0 if o.committed != 0.0 => {
                        (o.committed - o.committed.abs().max(1.0) * 0.5, Args::Bad)
                    }
                    1 => (f64::NAN, Args::Bad),
                    _ => (o.committed + 0.5 * (self.rng.unit() + 1.0), Args::Sane),
                };
                // SAFETY: a plain value.
                let r = self.timed(f.name(), || unsafe { (me.set_time)(c, t) });
                if self.judge(s, Call::new(f, before, args, false), r, &format!("t {t}")) {
                    s.oracle.time = t;
                }
            }
            F::SetStates => {
                let (x, args) = match (&s.last_states, self.arm(6)) {
                    (_, 0) => (vec![0.0; nx + 1], Args::Bad),
                    (Some(x), 1) if nx > 0 => {
                        let mut x = x.clone();
                        x[0] = f64::NAN;
                        (x, Args::Bad)
                    }
                    (Some(x), _) => (x.clone(), Args::Sane),
                    (None, _) => return,
                };
                // SAFETY: `x` has `x.len()` elements.
                let r = self.timed(f.name(), || unsafe {
                    (me.set_continuous_states)(c, x.as_ptr(), x.len())
                });
                self.judge(
                    s,
                    Call::new(f, before, args, false),
                    r,
                    &format!("nx {}", x.len()),
                );
            }
            F::GetDerivatives | F::GetIndicators | F::GetStates | F::GetNominals => {
                let n = if f == F::GetIndicators { nz } else { nx };
                let (len, args) = if self.odd(0.1) {
                    (n + 1, Args::Bad)
                } else {
                    (n, Args::Sane)
                };
                let mut buf = vec![CANARY_F64; len + CANARY];
                let p = buf.as_mut_ptr();
                // SAFETY: room for `len` values and the canary.
                let r = self.timed(f.name(), || unsafe {
                    match f {
                        F::GetDerivatives => (me.get_derivatives)(c, p, len),
                        F::GetIndicators => (me.get_event_indicators)(c, p, len),
                        F::GetStates => (me.get_continuous_states)(c, p, len),
                        _ => (me.get_nominals_of_continuous_states)(c, p, len),
                    }
                });
                self.check_canary(s, f, before, canary_ok(&buf, len, CANARY_F64));
                if self.judge(s, Call::new(f, before, args, false), r, &format!("n {len}"))
                    && f == F::GetStates
                {
                    buf.truncate(len);
                    s.last_states = Some(buf);
                }
            }
            _ => unreachable!("not a Model Exchange function"),
        }
    }

    /// Bad calls of `fmi2Instantiate`: each must return NULL.
    fn bad_instantiations(&mut self) {
        let lib = self.fmu.library();
        let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
        for (name, kind, guid, what) in [
            ("", 1, None, "blank name"),
            ("  ", 1, None, "blank name"),
            ("\t\n", 1, None, "blank name"),
            ("x", 7, None, "fmuType 7"),
            ("x", 1, Some(wrong_guid), "wrong GUID"),
        ] {
            let name = CString::new(name).unwrap_or_default();
            let guid = guid.unwrap_or(self.facts.guid.as_c_str()).as_ptr();
            let resources = self.facts.resources.as_ptr();
            let log = LogEnv::new("bad", Verbosity::Quiet);
            let callbacks = fmi2CallbackFunctions {
                logger: Some(uris_fmi2_logger),
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: std::ptr::from_ref::<LogEnv>(&log).cast_mut().cast(),
            };
            self.report.calls += 1;
            // SAFETY: NUL-terminated strings and a callback struct that outlive the call.
            let c = self.timed("fmi2Instantiate", || unsafe {
                (lib.functions.instantiate)(
                    name.as_ptr(),
                    kind,
                    guid,
                    resources,
                    &callbacks,
                    fmi2False,
                    fmi2False,
                )
            });
            if !c.is_null() {
                self.report.findings.push(Finding {
                    kind: FindingKind::Instantiate,
                    function: "fmi2Instantiate",
                    state: String::new(),
                    detail: format!("{what} accepted"),
                    call: self.report.calls,
                    recent: Vec::new(),
                });
                // SAFETY: a live instance, freed once.
                unsafe { (lib.functions.free_instance)(c) };
            }
        }
        if !self.options.hostile_pointers {
            return;
        }
        // NULL callback functions.
        let name = c"x";
        self.report.calls += 1;
        // SAFETY: a NULL callback pointer, which the FMU must refuse.
        let c = unsafe {
            (lib.functions.instantiate)(
                name.as_ptr(),
                1,
                self.facts.guid.as_ptr(),
                null(),
                null(),
                fmi2False,
                fmi2False,
            )
        };
        if !c.is_null() {
            self.report.findings.push(Finding {
                kind: FindingKind::Instantiate,
                function: "fmi2Instantiate",
                state: String::new(),
                detail: "NULL functions accepted".into(),
                call: self.report.calls,
                recent: Vec::new(),
            });
        }
    }
}

/// Runs the fuzzer on `fmu` (Co-Simulation, and Model Exchange when the FMU has it).
pub fn fuzz(fmu: &Fmu, options: &FuzzOptions) -> Result<FuzzReport, String> {
    if fmu.model_description().co_simulation.is_none() || fmu.library().cs_functions.is_none() {
        return Err(format!(
            "{}: the fuzzer drives the Co-Simulation interface, which this FMU does not have",
            fmu.path().display()
        ));
    }
    let facts = Facts::of(fmu)?;
    let me_ok =
        fmu.model_description().model_exchange.is_some() && fmu.library().me_functions.is_some();
    let watch = Arc::new(Watch {
        deadline_ms: AtomicU64::new(0),
        call: Mutex::new(String::new()),
        done: AtomicBool::new(false),
    });
    let started = Instant::now();
    let dog = {
        let watch = Arc::clone(&watch);
        std::thread::spawn(move || {
            while !watch.done.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(50));
                let deadline = watch.deadline_ms.load(Ordering::SeqCst);
                if deadline != 0 && started.elapsed().as_millis() as u64 > deadline {
                    let call = watch.call.lock().map(|g| g.clone()).unwrap_or_default();
                    eprintln!("uris fuzz: {call} has not returned; the FMU hangs (finding: Hang)");
                    std::process::exit(3);
                }
            }
        })
    };
    let mut fz = Fuzzer {
        fmu,
        facts,
        rng: Rng(options.seed ^ 0x5eed_f00d),
        options: options.clone(),
        report: FuzzReport {
            interfaces: if me_ok {
                vec!["Co-Simulation", "Model Exchange"]
            } else {
                vec!["Co-Simulation"]
            },
            ..FuzzReport::default()
        },
        started,
        watch: Arc::clone(&watch),
        clean: true,
    };
    fz.bad_instantiations();
    let mut k = 0u64;
    while fz.report.calls < options.calls {
        let me = me_ok && k % 2 == 1;
        k += 1;
        let name = format!("fuzz{k}");
        let Some(mut s) = fz.instantiate(me, &name, None) else {
            return Err(format!("fmi2Instantiate of {name} returned NULL"));
        };
        let budget = 50 + fz.rng.below(400) as u64;
        let mut alive = true;
        for _ in 0..budget {
            if fz.report.calls >= options.calls {
                break;
            }
            if !fz.one_call(&mut s) {
                alive = false;
                break;
            }
            if fz
                .report
                .findings
                .last()
                .is_some_and(|f| f.kind == FindingKind::Fatal)
            {
                break;
            }
        }
        if alive {
            let (free, c) = (s.f.free_instance, s.c);
            // SAFETY: a live instance, freed once (its FMU states die with it).
            fz.timed("fmi2FreeInstance", || unsafe { free(c) });
        }
    }
    watch.done.store(true, Ordering::SeqCst);
    let _ = dog.join();
    fz.report.wall = started.elapsed();
    Ok(fz.report)
}
