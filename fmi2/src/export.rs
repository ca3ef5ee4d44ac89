//! The generic FMI 2.0 glue behind [`export_fmu!`](crate::export_fmu): one function per `fmi2*`
//! entry point, generic over the [`Model`].
//!
//! Every entry point that takes an instance runs through one guard (`guard`): NULL instance, the
//! allowed-state mask of the function (as Reference-FMUs' `fmi2Functions.c`, with separate
//! Co-Simulation and Model Exchange states), and `catch_unwind`. A body returns
//! `Err(message)` for every bad argument; the guard logs `"<function>: <message>"` and moves the
//! instance to the Error state, from which only getters, FMU-state functions, `fmi2Reset` and
//! `fmi2FreeInstance` are allowed. A panic becomes `fmi2Fatal` and the instance then refuses
//! every call but `fmi2FreeInstance`.
//!
//! The success paths of `fmi2DoStep` and `fmi2Get/SetReal` neither allocate nor format.
#![allow(clippy::missing_safety_doc)]

use std::cell::{Cell, RefCell};
use std::collections::HashSet;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::logger::FmiLogger;
use crate::model::{Environment, Model, ValueReference, VarType};
use crate::schema::{settable, Settable};
use crate::state::{checksum, Reader, Writer};
use crate::types::*;
use crate::uri::resource_dir;
use crate::xml::{guid, log_categories};

// ---------------------------------------------------------------------------------------------
// Instance states and the allowed-state mask of each function
// ---------------------------------------------------------------------------------------------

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
    fn bit(self) -> u32 {
        self as u32
    }
    fn from_bits(b: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.bit() == b)
    }
}

mod mask {
    use super::Phase::*;
    const fn m(p: super::Phase) -> u32 {
        p as u32
    }
    pub const SET_DEBUG_LOGGING: u32 = m(Instantiated)
        | m(InitializationMode)
        | m(EventMode)
        | m(ContinuousTimeMode)
        | m(StepComplete)
        | m(StepInProgress)
        | m(StepFailed)
        | m(StepCanceled)
        | m(Terminated)
        | m(Error);
    pub const FREE_INSTANCE: u32 = m(Instantiated)
        | m(InitializationMode)
        | m(EventMode)
        | m(ContinuousTimeMode)
        | m(StepComplete)
        | m(StepFailed)
        | m(StepCanceled)
        | m(Terminated)
        | m(Error);
    pub const SETUP_EXPERIMENT: u32 = m(Instantiated);
    pub const ENTER_INITIALIZATION_MODE: u32 = m(Instantiated);
    pub const EXIT_INITIALIZATION_MODE: u32 = m(InitializationMode);
    pub const TERMINATE: u32 =
        m(EventMode) | m(ContinuousTimeMode) | m(StepComplete) | m(StepFailed);
    pub const RESET: u32 = FREE_INSTANCE;
    pub const GET: u32 = m(InitializationMode)
        | m(EventMode)
        | m(ContinuousTimeMode)
        | m(StepComplete)
        | m(StepFailed)
        | m(StepCanceled)
        | m(Terminated)
        | m(Error);
    pub const SET_REAL: u32 = m(Instantiated)
        | m(InitializationMode)
        | m(EventMode)
        | m(ContinuousTimeMode)
        | m(StepComplete);
    pub const SET_OTHER: u32 =
        m(Instantiated) | m(InitializationMode) | m(EventMode) | m(StepComplete);
    pub const FMU_STATE: u32 = FREE_INSTANCE;
    pub const GET_DIRECTIONAL_DERIVATIVE: u32 = GET;
    // Model Exchange
    pub const ENTER_EVENT_MODE: u32 = m(EventMode) | m(ContinuousTimeMode);
    pub const NEW_DISCRETE_STATES: u32 = m(EventMode);
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = m(EventMode);
    pub const COMPLETED_INTEGRATOR_STEP: u32 = m(ContinuousTimeMode);
    /// FMI 2.0 §3.2.3: the time of an event instant is fixed; the time advances in
    /// Continuous-Time Mode only.
    pub const SET_TIME: u32 = m(ContinuousTimeMode);
    pub const SET_CONTINUOUS_STATES: u32 = m(ContinuousTimeMode);
    pub const GET_EVENT_INDICATORS: u32 =
        m(InitializationMode) | m(EventMode) | m(ContinuousTimeMode) | m(Terminated) | m(Error);
    pub const GET_CONTINUOUS_STATES: u32 = GET_EVENT_INDICATORS;
    /// FMI 2.0.3 allows both in Initialization Mode as well.
    pub const GET_DERIVATIVES: u32 =
        m(InitializationMode) | m(EventMode) | m(ContinuousTimeMode) | m(Terminated) | m(Error);
    pub const GET_NOMINALS: u32 = m(Instantiated)
        | m(InitializationMode)
        | m(EventMode)
        | m(ContinuousTimeMode)
        | m(Terminated)
        | m(Error);
    // Co-Simulation
    pub const SET_REAL_INPUT_DERIVATIVES: u32 =
        m(Instantiated) | m(InitializationMode) | m(StepComplete);
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 =
        m(StepComplete) | m(StepFailed) | m(StepCanceled) | m(Terminated) | m(Error);
    pub const DO_STEP: u32 = m(StepComplete);
    pub const CANCEL_STEP: u32 = m(StepInProgress);
    pub const GET_STATUS: u32 = m(StepComplete) | m(StepInProgress) | m(StepFailed) | m(Terminated);
}

/// Which interface a function belongs to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Iface {
    Both,
    Cs,
    Me,
}

/// An entry point: its name (for messages), allowed states and interface.
#[derive(Clone, Copy)]
struct Func {
    name: &'static str,
    mask: u32,
    iface: Iface,
}

const fn f(name: &'static str, mask: u32) -> Func {
    Func {
        name,
        mask,
        iface: Iface::Both,
    }
}
const fn cs(name: &'static str, mask: u32) -> Func {
    Func {
        name,
        mask,
        iface: Iface::Cs,
    }
}
const fn me(name: &'static str, mask: u32) -> Func {
    Func {
        name,
        mask,
        iface: Iface::Me,
    }
}

// ---------------------------------------------------------------------------------------------
// The instance
// ---------------------------------------------------------------------------------------------

/// Value-reference lookup and per-variable set permissions, built once per instance.
struct Table {
    /// `(type, vr, index into variables)`, sorted by `(type, vr)`.
    by_ref: Vec<(u8, ValueReference, u32)>,
    /// Per type (`ty as usize`): `index + 1` of the variable with value reference `vr` at
    /// `[vr]`, 0 where there is none; the getters and setters look every reference up on every
    /// call, and a binary search was most of their cost. Empty for a type whose references are
    /// too sparse for a table (then `by_ref` is searched).
    dense: [Vec<u32>; 4],
    settable: Vec<Settable>,
}

impl Table {
    /// Largest value reference held in a dense table (a table of at most 256 KiB per type).
    const DENSE_LIMIT: ValueReference = 1 << 16;

    fn new<M: Model>() -> Self {
        let vars = M::info().variables;
        let mut by_ref: Vec<_> = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.ty as u8, v.vr, i as u32))
            .collect();
        by_ref.sort_unstable();
        let mut dense: [Vec<u32>; 4] = Default::default();
        for (ty, table) in dense.iter_mut().enumerate() {
            let refs = || by_ref.iter().filter(|&&(t, _, _)| usize::from(t) == ty);
            let Some(max) = refs().map(|&(_, r, _)| r).max() else {
                continue;
            };
            if max < Self::DENSE_LIMIT {
                *table = vec![0; max as usize + 1];
                // The first of equal references, as sorted (aliases share one).
                for &(_, r, i) in refs().rev() {
                    table[r as usize] = i + 1;
                }
            }
        }
        Self {
            by_ref,
            dense,
            settable: vars.iter().map(settable).collect(),
        }
    }

    /// Index of the variable of type `ty` with reference `vr`; the error names the problem.
    #[inline]
    fn find<M: Model>(&self, ty: VarType, vr: ValueReference) -> Result<usize, String> {
        match self.dense[ty as usize].get(vr as usize) {
            Some(&i) if i != 0 => Ok(i as usize - 1),
            _ => self.search::<M>(ty, vr),
        }
    }

    fn search<M: Model>(&self, ty: VarType, vr: ValueReference) -> Result<usize, String> {
        match self
            .by_ref
            .binary_search_by(|&(t, r, _)| (t, r).cmp(&(ty as u8, vr)))
        {
            Ok(k) => Ok(self.by_ref[k].2 as usize),
            Err(_) => Err(match M::info().variables.iter().find(|v| v.vr == vr) {
                Some(v) => format!(
                    "value reference {vr} ({}) is a {:?}, not a {ty:?}",
                    v.name, v.ty
                ),
                None => format!("unknown value reference {vr} for type {ty:?}"),
            }),
        }
    }
}

/// One FMU instance: the model plus everything the glue keeps about it.
pub struct Instance<M: Model> {
    model: M,
    log: FmiLogger,
    env: Environment,
    guid: String,
    table: Table,
    glue: GlueState,
    /// Keeps the strings handed out by `fmi2GetString` alive until the next call.
    strings: Vec<CString>,
    /// The FMU states this instance has handed out and not yet freed (their addresses). A
    /// pointer not in here is refused without being read, so a freed or foreign state is an
    /// error rather than a read of freed memory.
    live_states: HashSet<usize>,
}

/// The glue's part of an FMU state.
#[derive(Clone, Copy, Debug, PartialEq)]
struct GlueState {
    phase: Phase,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_step: fmi2Status,
    terminate_requested: bool,
    /// `fmi2SetupExperiment` was called (it must precede `fmi2EnterInitializationMode`).
    experiment_set_up: bool,
    /// Model Exchange: the time of the last completed integrator step or event; `fmi2SetTime`
    /// may not go back before it.
    committed_time: f64,
}

impl GlueState {
    const INITIAL: Self = Self {
        phase: Phase::Instantiated,
        time: 0.0,
        start_time: 0.0,
        stop_time: None,
        last_step: fmi2Status::fmi2OK,
        terminate_requested: false,
        experiment_set_up: false,
        committed_time: 0.0,
    };
}

/// What `fmi2GetFMUstate` hands out.
struct Snapshot<M> {
    model_exchange: bool,
    glue: GlueState,
    model: M,
}

/// First bytes of a serialized FMU state.
pub const SERIALIZED_MAGIC: [u8; 8] = *b"FMI2STAT";
/// Version of the serialized format; bump when the layout changes.
pub const SERIALIZED_VERSION: u32 = 2;

// ---------------------------------------------------------------------------------------------
// The guard
// ---------------------------------------------------------------------------------------------

type Body<'a, M> = &'a mut dyn FnMut(&mut Instance<M>) -> Result<fmi2Status, String>;

/// Runs `body` on the instance behind `c` if `func` may be called now; see the module docs.
unsafe fn guard<M: Model>(c: fmi2Component, func: Func, body: Body<'_, M>) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error;
    }
    let inst = c.cast::<Instance<M>>();
    // SAFETY: a non-null component is one returned by `instantiate::<M>` and not yet freed
    // (the importer's obligation); nothing else holds a reference into it during the call.
    let phase = unsafe { (*inst).glue.phase };
    let _inside = InsideFmu::enter();
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as above.
        let inst = unsafe { &mut *inst };
        if phase == Phase::Fatal {
            inst.log.error(&format!(
                "{}: the instance had a fatal error; only fmi2FreeInstance is allowed.",
                func.name
            ));
            return fmi2Status::fmi2Error;
        }
        if phase.bit() & func.mask == 0 {
            inst.log
                .error(&format!("{}: Illegal call sequence.", func.name));
            inst.glue.phase = Phase::Error;
            return fmi2Status::fmi2Error;
        }
        let iface_ok = match func.iface {
            Iface::Both => true,
            Iface::Cs => !inst.env.model_exchange,
            Iface::Me => inst.env.model_exchange,
        };
        if !iface_ok {
            let kind = if inst.env.model_exchange {
                "Model Exchange"
            } else {
                "Co-Simulation"
            };
            inst.log.error(&format!(
                "{}: not available in an instance for {kind}.",
                func.name
            ));
            inst.glue.phase = Phase::Error;
            return fmi2Status::fmi2Error;
        }
        match body(inst) {
            Ok(status) => status,
            Err(message) => {
                inst.log.error(&format!("{}: {message}", func.name));
                inst.glue.phase = Phase::Error;
                fmi2Status::fmi2Error
            }
        }
    }));
    match result {
        Ok(status) => status,
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            // SAFETY: the instance memory is still valid; the unwound closure's borrow has ended.
            let inst = unsafe { &mut *inst };
            inst.glue.phase = Phase::Fatal;
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.log.send(
                    fmi2Status::fmi2Fatal,
                    crate::logger::CATEGORY_ERROR,
                    &format!("{}: panic in the model: {message}", func.name),
                );
            }));
            fmi2Status::fmi2Fatal
        }
    }
}

/// The message of a caught panic, with the location the panic hook recorded for it.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let text = if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    };
    match LAST_PANIC_AT.with(RefCell::take) {
        Some(at) => format!("{text} (at {at})"),
        None => text,
    }
}

thread_local! {
    /// How many FMI calls of this library are running on this thread (calls can nest only
    /// through the importer's logger callback).
    static FMI_DEPTH: Cell<u32> = const { Cell::new(0) };
    /// Where the last panic inside an FMI call happened, for the log message.
    static LAST_PANIC_AT: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Marks the current thread as inside an FMI call for its lifetime. While inside, a panic is
/// not reported by the default panic hook (which would print it and a backtrace on the
/// importer's stderr): the hook records its location and the guard sends the message to the
/// FMI logger only. Panics outside FMI calls go to the hook that was installed before.
struct InsideFmu;

impl InsideFmu {
    fn enter() -> Self {
        static HOOK: std::sync::Once = std::sync::Once::new();
        HOOK.call_once(|| {
            let previous = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                if FMI_DEPTH.with(Cell::get) > 0 {
                    let at = info
                        .location()
                        .map_or_else(String::new, |l| format!("{}:{}", l.file(), l.line()));
                    LAST_PANIC_AT.with(|p| *p.borrow_mut() = Some(at));
                } else {
                    previous(info);
                }
            }));
        });
        FMI_DEPTH.with(|d| d.set(d.get() + 1));
        LAST_PANIC_AT.with(|p| p.borrow_mut().take());
        Self
    }
}

impl Drop for InsideFmu {
    fn drop(&mut self) {
        FMI_DEPTH.with(|d| d.set(d.get().saturating_sub(1)));
    }
}

/// `n` elements at `p`; `n == 0` is an empty slice whatever `p` is.
unsafe fn slice_in<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: the importer passes `n` valid elements at a non-null `p`.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_out<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: the importer passes room for `n` elements at a non-null `p`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

unsafe fn out_ref<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, String> {
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: non-null, and the importer passes a valid pointer.
    Ok(unsafe { &mut *p })
}

unsafe fn c_str<'a>(p: fmi2String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: non-null, and the importer passes a NUL-terminated string.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| format!("argument {what} is not valid UTF-8"))
}

/// How far two times near `t` may differ by rounding alone, for a step of `h`: 1e-12 of `t`,
/// a billionth of the step and 64 units in the last place of `t`, but never more than 1 % of
/// the step (it used to be 1e-9 of |t|: a whole second at t = 1e9).
fn time_tolerance(t: f64, h: f64) -> f64 {
    let a = t.abs();
    let ulp = f64::from_bits(a.to_bits() + 1) - a;
    (1e-12 * a + 1e-9 * h.abs() + 64.0 * ulp).min(0.01 * h.abs())
}

fn finite(name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{name} must be finite but was {v}"))
    }
}

// ---------------------------------------------------------------------------------------------
// Common functions
// ---------------------------------------------------------------------------------------------

#[must_use]
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

#[must_use]
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: c_int,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null; the importer passes a valid callback struct.
    let callbacks = unsafe { *functions };
    let _inside = InsideFmu::enter();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let info = M::info();
        let categories = log_categories(info).into_iter().map(|(n, _)| n).collect();
        // SAFETY: the importer passes NUL-terminated strings or NULL.
        let name = unsafe { c_str(instance_name, "instanceName") };
        let log = FmiLogger::new(
            callbacks.logger,
            callbacks.componentEnvironment,
            name.as_ref().map_or("?", |s| s),
            logging_on != fmi2False,
            categories,
        );
        let fail = |log: &FmiLogger, msg: String| {
            log.error(&format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        let name = match name {
            Ok(n) if n.trim().is_empty() => {
                return fail(
                    &log,
                    format!("instanceName {n:?} is blank; give each instance a name"),
                )
            }
            Ok(n) => n.to_string(),
            Err(e) => return fail(&log, e),
        };
        let model_exchange = match fmu_type {
            0 => true,
            1 => false,
            t => return fail(&log, format!("unknown fmuType {t}")),
        };
        if model_exchange && info.model_exchange.is_none() {
            return fail(
                &log,
                format!(
                    "{} does not implement Model Exchange",
                    info.model_identifier
                ),
            );
        }
        let expected = guid(info);
        // SAFETY: as above.
        match unsafe { c_str(fmu_guid, "fmuGUID") } {
            Ok(g) if g == expected => {}
            Ok(g) => {
                return fail(
                    &log,
                    format!(
                        "GUID {g:?} does not match {expected:?} of this FMU's modelDescription.xml"
                    ),
                )
            }
            Err(e) => return fail(&log, e),
        }
        let resource_dir = if resource_location.is_null() {
            log.warning("fmi2Instantiate: fmuResourceLocation is NULL; no resources available");
            None
        } else {
            // SAFETY: as above.
            match unsafe { c_str(resource_location, "fmuResourceLocation") }.and_then(resource_dir)
            {
                Ok(dir) => Some(dir),
                Err(e) => {
                    log.warning(&format!("fmi2Instantiate: {e}; no resources available"));
                    None
                }
            }
        };
        let env = Environment {
            instance_name: name,
            resource_dir,
            model_exchange,
        };
        let model = match M::new(&env, &log) {
            Ok(m) => m,
            Err(e) => return fail(&log, e),
        };
        let inst = Box::new(Instance {
            model,
            log,
            env,
            guid: expected,
            table: Table::new::<M>(),
            glue: GlueState::INITIAL,
            strings: Vec::new(),
            live_states: HashSet::new(),
        });
        Box::into_raw(inst).cast::<c_void>()
    }));
    match result {
        Ok(c) => c,
        Err(payload) => {
            let log = FmiLogger::new(
                callbacks.logger,
                callbacks.componentEnvironment,
                "?",
                false,
                Vec::new(),
            );
            let _ = catch_unwind(AssertUnwindSafe(|| {
                log.send(
                    fmi2Status::fmi2Fatal,
                    crate::logger::CATEGORY_ERROR,
                    &format!(
                        "fmi2Instantiate: panic in the model: {}",
                        panic_message(payload.as_ref())
                    ),
                );
            }));
            std::ptr::null_mut()
        }
    }
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from `instantiate::<M>` and is freed once (the importer's obligation).
    let inst = unsafe { Box::from_raw(c.cast::<Instance<M>>()) };
    let _inside = InsideFmu::enter();
    let _ = catch_unwind(AssertUnwindSafe(move || {
        // The FMU states still alive belong to this instance and die with it.
        for &p in &inst.live_states {
            // SAFETY: every address in `live_states` came from `Box::into_raw` of a
            // `Snapshot<M>` in `store_snapshot` and has not been freed (freeing removes it).
            drop(unsafe { Box::from_raw(p as *mut Snapshot<M>) });
        }
        drop(inst);
    }));
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f("fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING),
            &mut |inst| {
                let ptrs = slice_in(categories, n, "categories[]")?;
                let mut names = Vec::with_capacity(n);
                for (i, &p) in ptrs.iter().enumerate() {
                    names.push(c_str(p, &format!("categories[{i}]"))?);
                }
                inst.log
                    .set_debug_logging(logging_on != fmi2False, &names)?;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f("fmi2SetupExperiment", mask::SETUP_EXPERIMENT),
            &mut |inst| {
                let start = finite("startTime", start_time)?;
                // Some importers say "defined" with +inf to mean "no stop time".
                let stop = if stop_time_defined != fmi2False && stop_time != f64::INFINITY {
                    Some(finite("stopTime", stop_time)?)
                } else {
                    None
                };
                if stop.is_some_and(|s| s < start) {
                    return Err(format!(
                        "stopTime {stop_time} is before startTime {start_time}"
                    ));
                }
                inst.glue.start_time = start;
                inst.glue.time = start;
                inst.glue.committed_time = start;
                inst.glue.stop_time = stop;
                inst.glue.experiment_set_up = true;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f(
                "fmi2EnterInitializationMode",
                mask::ENTER_INITIALIZATION_MODE,
            ),
            &mut |inst| {
                if !inst.glue.experiment_set_up {
                    return Err(
                        "fmi2SetupExperiment must be called first (it gives the start time)".into(),
                    );
                }
                inst.model
                    .enter_initialization(inst.glue.start_time, &inst.log)?;
                inst.glue.phase = Phase::InitializationMode;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f("fmi2ExitInitializationMode", mask::EXIT_INITIALIZATION_MODE),
            &mut |inst| {
                inst.model.exit_initialization(&inst.log)?;
                inst.glue.phase = if inst.env.model_exchange {
                    Phase::EventMode
                } else {
                    Phase::StepComplete
                };
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2Terminate", mask::TERMINATE), &mut |inst| {
            inst.model.terminate(&inst.log)?;
            inst.glue.phase = Phase::Terminated;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2Reset", mask::RESET), &mut |inst| {
            inst.model = M::new(&inst.env, &inst.log)?;
            inst.glue = GlueState::INITIAL;
            inst.strings.clear();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Getters and setters
// ---------------------------------------------------------------------------------------------

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2GetReal", mask::GET), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let out = slice_out(value, nvr, "value[]")?;
            for (r, o) in refs.iter().zip(out.iter_mut()) {
                inst.table.find::<M>(VarType::Real, *r)?;
                *o = inst.model.get_real(*r);
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2GetInteger", mask::GET), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let out = slice_out(value, nvr, "value[]")?;
            for (r, o) in refs.iter().zip(out.iter_mut()) {
                inst.table.find::<M>(VarType::Integer, *r)?;
                *o = inst.model.get_integer(*r);
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2GetBoolean", mask::GET), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let out = slice_out(value, nvr, "value[]")?;
            for (r, o) in refs.iter().zip(out.iter_mut()) {
                inst.table.find::<M>(VarType::Boolean, *r)?;
                *o = if inst.model.get_boolean(*r) {
                    fmi2True
                } else {
                    fmi2False
                };
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2GetString", mask::GET), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let out = slice_out(value, nvr, "value[]")?;
            for r in refs {
                inst.table.find::<M>(VarType::String, *r)?;
            }
            inst.strings.clear();
            for (r, o) in refs.iter().zip(out.iter_mut()) {
                let s = inst.model.get_string(*r);
                let s = CString::new(s)
                    .map_err(|_| format!("string value of vr {r} contains a NUL byte"))?;
                // The heap buffer of a CString does not move when the Vec grows.
                *o = s.as_ptr();
                inst.strings.push(s);
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// Checks that variable `vr` of type `ty` exists and may be set in the current state.
fn check_set<M: Model>(inst: &Instance<M>, ty: VarType, vr: ValueReference) -> Result<(), String> {
    let idx = inst.table.find::<M>(ty, vr)?;
    let s = inst.table.settable[idx];
    let allowed = match inst.glue.phase {
        Phase::Instantiated => s.instantiated,
        Phase::InitializationMode => s.initialization,
        Phase::StepComplete | Phase::EventMode => s.initialized,
        Phase::ContinuousTimeMode => s.continuous_time,
        _ => false,
    };
    if allowed {
        Ok(())
    } else {
        let v = &M::info().variables[idx];
        Err(format!(
            "variable {} (vr {vr}, causality {}, variability {}) cannot be set in state {:?}",
            v.name,
            v.causality.name(),
            v.variability.name(),
            inst.glue.phase
        ))
    }
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2SetReal", mask::SET_REAL), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let vals = slice_in(value, nvr, "value[]")?;
            for (&r, &v) in refs.iter().zip(vals) {
                check_set(inst, VarType::Real, r)?;
                if !v.is_finite() {
                    return Err(format!("value {v} for vr {r} is not finite"));
                }
            }
            for (&r, &v) in refs.iter().zip(vals) {
                inst.model.set_real(r, v)?;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2SetInteger", mask::SET_OTHER), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let vals = slice_in(value, nvr, "value[]")?;
            for &r in refs {
                check_set(inst, VarType::Integer, r)?;
            }
            for (&r, &v) in refs.iter().zip(vals) {
                inst.model.set_integer(r, v)?;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2SetBoolean", mask::SET_OTHER), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let vals = slice_in(value, nvr, "value[]")?;
            for &r in refs {
                check_set(inst, VarType::Boolean, r)?;
            }
            for (&r, &v) in refs.iter().zip(vals) {
                inst.model.set_boolean(r, v != fmi2False)?;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2SetString", mask::SET_OTHER), &mut |inst| {
            let refs = slice_in(vr, nvr, "vr[]")?;
            let vals = slice_in(value, nvr, "value[]")?;
            for (i, (&r, &p)) in refs.iter().zip(vals).enumerate() {
                check_set(inst, VarType::String, r)?;
                c_str(p, &format!("value[{i}]"))?;
            }
            for (i, (&r, &p)) in refs.iter().zip(vals).enumerate() {
                inst.model
                    .set_string(r, c_str(p, &format!("value[{i}]"))?)?;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------------

/// The live FMU state `p` of this instance; anything else (NULL, freed, another instance's,
/// a stray pointer) is an error, found without reading the memory behind `p`.
fn snapshot_ref<M: Model>(
    live: &mut HashSet<usize>,
    p: fmi2FMUstate,
) -> Result<&mut Snapshot<M>, String> {
    if p.is_null() {
        return Err("argument FMUstate is NULL".into());
    }
    if !live.contains(&(p as usize)) {
        return Err(
            "FMUstate is not a live state of this instance (already freed, or from another \
             instance)"
                .into(),
        );
    }
    // SAFETY: `p` is in the registry, so it came from `Box::into_raw` of a `Snapshot<M>` in
    // `store_snapshot` and has not been freed; the borrow of the registry keeps any other
    // access to the snapshot out for its lifetime.
    Ok(unsafe { &mut *p.cast::<Snapshot<M>>() })
}

/// Stores `snap` in the state `*slot` (a new state if NULL, else overwrites that live state).
fn store_snapshot<M: Model>(
    live: &mut HashSet<usize>,
    slot: &mut fmi2FMUstate,
    snap: Snapshot<M>,
) -> Result<(), String> {
    if slot.is_null() {
        let p = Box::into_raw(Box::new(snap));
        live.insert(p as usize);
        *slot = p.cast::<c_void>();
    } else {
        *snapshot_ref::<M>(live, *slot)? = snap;
    }
    Ok(())
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2GetFMUstate", mask::FMU_STATE), &mut |inst| {
            let slot = out_ref(state, "FMUstate")?;
            let snap = Snapshot {
                model_exchange: inst.env.model_exchange,
                glue: inst.glue,
                model: inst.model.clone(),
            };
            store_snapshot(&mut inst.live_states, slot, snap)?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2SetFMUstate", mask::FMU_STATE), &mut |inst| {
            let snap = snapshot_ref::<M>(&mut inst.live_states, state)?;
            if snap.model_exchange != inst.env.model_exchange {
                return Err("FMUstate belongs to an instance of the other interface type".into());
            }
            inst.model = snap.model.clone();
            inst.glue = snap.glue;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, f("fmi2FreeFMUstate", mask::FMU_STATE), &mut |inst| {
            let slot = out_ref(state, "FMUstate")?;
            if slot.is_null() {
                return Ok(fmi2Status::fmi2OK);
            }
            snapshot_ref::<M>(&mut inst.live_states, *slot)?;
            inst.live_states.remove(&(*slot as usize));
            // SAFETY: `*slot` was live (checked above): a `Box<Snapshot<M>>` from
            // `store_snapshot`, now out of the registry, so it is freed exactly once.
            drop(Box::from_raw((*slot).cast::<Snapshot<M>>()));
            *slot = std::ptr::null_mut();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// Serialized FMU state: magic, format version, GUID, interface flag, glue fields, the model
/// payload (length-prefixed), the total length, and the checksum of everything before it
/// ([`checksum`]) as the last 8 bytes.
fn serialize<M: Model>(guid: &str, snap: &Snapshot<M>) -> Vec<u8> {
    let mut w = Writer::default();
    w.bytes.extend_from_slice(&SERIALIZED_MAGIC);
    w.u32(SERIALIZED_VERSION);
    w.str(guid);
    w.bool(snap.model_exchange);
    let g = &snap.glue;
    w.u32(g.phase.bit());
    w.f64(g.time);
    w.f64(g.start_time);
    w.bool(g.stop_time.is_some());
    w.f64(g.stop_time.unwrap_or(0.0));
    w.u32(g.last_step as u32);
    w.bool(g.terminate_requested);
    w.bool(g.experiment_set_up);
    w.f64(g.committed_time);
    let mut payload = Writer::default();
    snap.model.serialize(&mut payload);
    w.raw(&payload.bytes);
    let total = w.bytes.len() as u64 + 16;
    w.u64(total);
    let sum = checksum(&w.bytes);
    w.u64(sum);
    w.bytes
}

/// Recomputes the checksum at the end of a serialized FMU state after its bytes were edited on
/// purpose (by a test or a fuzzer that wants the field checks behind the checksum to run).
pub fn reseal_serialized_state(bytes: &mut [u8]) {
    if let Some(at) = bytes.len().checked_sub(8) {
        let sum = checksum(&bytes[..at]);
        bytes[at..].copy_from_slice(&sum.to_le_bytes());
    }
}

fn deserialize<M: Model>(inst: &Instance<M>, data: &[u8]) -> Result<Snapshot<M>, String> {
    let mut r = Reader::new(data);
    let magic = r
        .u64()
        .map_err(|_| format!("serialized state too short ({} bytes)", data.len()))?;
    if magic.to_le_bytes() != SERIALIZED_MAGIC {
        return Err("not a serialized FMU state of this FMU (wrong magic bytes)".into());
    }
    let version = r.u32()?;
    if version != SERIALIZED_VERSION {
        return Err(format!(
            "serialized state has format version {version}, this FMU reads {SERIALIZED_VERSION}"
        ));
    }
    let (body, sum) = data.split_at(data.len().saturating_sub(8).max(12));
    let stored = sum
        .try_into()
        .map(u64::from_le_bytes)
        .map_err(|_| "serialized state truncated: no checksum".to_string())?;
    if checksum(body) != stored {
        return Err("serialized state corrupt: checksum mismatch".into());
    }
    let g = r.str()?;
    if g != inst.guid {
        return Err(format!(
            "serialized state is for GUID {g}, this FMU is {}",
            inst.guid
        ));
    }
    let model_exchange = r.bool()?;
    if model_exchange != inst.env.model_exchange {
        return Err("serialized state belongs to an instance of the other interface type".into());
    }
    let phase_bits = r.u32()?;
    // A state is never taken in the Fatal state, so such bytes are corrupt too.
    let phase = Phase::from_bits(phase_bits)
        .filter(|&p| p != Phase::Fatal)
        .ok_or_else(|| format!("serialized state corrupt: state {phase_bits}"))?;
    let time = r.finite_f64("time")?;
    let start_time = r.finite_f64("start time")?;
    let has_stop = r.bool()?;
    let stop = r.finite_f64("stop time")?;
    if has_stop && stop < start_time {
        return Err(format!(
            "serialized state corrupt: stop time {stop} before start time {start_time}"
        ));
    }
    let last = r.u32()?;
    let last_step = match last {
        0..=5 => fmi2Status::from_raw(last as c_int),
        _ => return Err(format!("serialized state corrupt: status {last}")),
    };
    let terminate_requested = r.bool()?;
    let experiment_set_up = r.bool()?;
    let committed_time = r.finite_f64("committed time")?;
    let payload = r.raw()?;
    let total = r.u64()?;
    let _checksum = r.u64()?;
    if r.remaining() != 0 {
        return Err(format!(
            "serialized state has {} bytes after its end",
            r.remaining()
        ));
    }
    if total != data.len() as u64 {
        return Err(format!(
            "serialized state length field {total} does not match the buffer size {}",
            data.len()
        ));
    }
    let mut model = inst.model.clone();
    let mut pr = Reader::new(payload);
    model.deserialize(&mut pr)?;
    if pr.remaining() != 0 {
        return Err(format!("model payload has {} unread bytes", pr.remaining()));
    }
    Ok(Snapshot {
        model_exchange,
        glue: GlueState {
            phase,
            time,
            start_time,
            stop_time: has_stop.then_some(stop),
            last_step,
            terminate_requested,
            experiment_set_up,
            committed_time,
        },
        model,
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f("fmi2SerializedFMUstateSize", mask::FMU_STATE),
            &mut |inst| {
                let size = out_ref(size, "size")?;
                let snap = snapshot_ref::<M>(&mut inst.live_states, state)?;
                *size = serialize(&inst.guid, snap).len();
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buffer: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f("fmi2SerializeFMUstate", mask::FMU_STATE),
            &mut |inst| {
                let snap = snapshot_ref::<M>(&mut inst.live_states, state)?;
                let bytes = serialize(&inst.guid, snap);
                if size != bytes.len() {
                    return Err(format!(
                    "size is {size} but the serialized state has {} bytes (see fmi2SerializedFMUstateSize)",
                    bytes.len()
                ));
                }
                let out = slice_out(buffer.cast::<u8>(), size, "serializedState[]")?;
                out.copy_from_slice(&bytes);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f("fmi2DeSerializeFMUstate", mask::FMU_STATE),
            &mut |inst| {
                let slot = out_ref(state, "FMUstate")?;
                let data = slice_in(buffer.cast::<u8>(), size, "serializedState[]")?;
                let snap = deserialize(inst, data)?;
                store_snapshot(&mut inst.live_states, slot, snap)?;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            f(
                "fmi2GetDirectionalDerivative",
                mask::GET_DIRECTIONAL_DERIVATIVE,
            ),
            &mut |_| Err("not supported: providesDirectionalDerivative is false".into()),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation
// ---------------------------------------------------------------------------------------------

pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            cs(
                "fmi2SetRealInputDerivatives",
                mask::SET_REAL_INPUT_DERIVATIVES,
            ),
            &mut |_| Err("not supported: canInterpolateInputs is false".into()),
        )
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            cs(
                "fmi2GetRealOutputDerivatives",
                mask::GET_REAL_OUTPUT_DERIVATIVES,
            ),
            &mut |_| Err("not supported: maxOutputDerivativeOrder is 0".into()),
        )
    }
}

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, cs("fmi2DoStep", mask::DO_STEP), &mut |inst| {
            let t = current_communication_point;
            let h = communication_step_size;
            if !(h > 0.0 && h.is_finite()) {
                return Err(format!(
                    "communicationStepSize must be > 0 and finite but was {h}"
                ));
            }
            let now = inst.glue.time;
            // Masters compute t as t0 + n·h or as a sum of steps: they may differ from the
            // FMU's time by rounding, never by more (the tolerance does not grow with |t|
            // beyond its rounding).
            if !t.is_finite() || (t - now).abs() > time_tolerance(now, h) {
                return Err(format!(
                    "currentCommunicationPoint {t} is not the time of the FMU {now}"
                ));
            }
            if let Some(stop) = inst.glue.stop_time {
                if t + h > stop + time_tolerance(stop, h) {
                    return Err(format!(
                        "the step from {t} by {h} ends after stopTime {stop} (fmi2SetupExperiment)"
                    ));
                }
            }
            // A step size the time cannot resolve would advance the time by something else.
            let advance = (t + h) - t;
            if (advance - h).abs() > 1e-3 * h {
                return Err(format!(
                    "communicationStepSize {h} is below the resolution of the time {t} \
                     (t + h - t = {advance})"
                ));
            }
            inst.glue.last_step = fmi2Status::fmi2Error;
            inst.model.do_step(t, h, &inst.log)?;
            // The end point the master asked for, not an accumulated sum.
            inst.glue.time = t + h;
            inst.glue.last_step = fmi2Status::fmi2OK;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, cs("fmi2CancelStep", mask::CANCEL_STEP), &mut |_| {
            Err("canRunAsynchronuously is false: no step is in progress".into())
        })
    }
}

fn status_kind(kind: c_int) -> Result<fmi2StatusKind, String> {
    Ok(match kind {
        0 => fmi2StatusKind::fmi2DoStepStatus,
        1 => fmi2StatusKind::fmi2PendingStatus,
        2 => fmi2StatusKind::fmi2LastSuccessfulTime,
        3 => fmi2StatusKind::fmi2Terminated,
        k => return Err(format!("unknown fmi2StatusKind {k}")),
    })
}

/// The answer for a status kind that this getter does not provide.
fn not_available<M: Model>(
    inst: &Instance<M>,
    func: &str,
    kind: fmi2StatusKind,
) -> Result<fmi2Status, String> {
    if inst
        .log
        .wants(fmi2Status::fmi2Discard, crate::logger::CATEGORY_WARNING)
    {
        inst.log.send(
            fmi2Status::fmi2Discard,
            crate::logger::CATEGORY_WARNING,
            &format!("{func}: {kind:?} is not available here"),
        );
    }
    Ok(fmi2Status::fmi2Discard)
}

pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, cs("fmi2GetStatus", mask::GET_STATUS), &mut |inst| {
            let kind = status_kind(kind)?;
            let value = out_ref(value, "value")?;
            match kind {
                fmi2StatusKind::fmi2DoStepStatus => {
                    *value = inst.glue.last_step;
                    Ok(fmi2Status::fmi2OK)
                }
                k => not_available(inst, "fmi2GetStatus", k),
            }
        })
    }
}

pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, cs("fmi2GetRealStatus", mask::GET_STATUS), &mut |inst| {
            let kind = status_kind(kind)?;
            let value = out_ref(value, "value")?;
            match kind {
                fmi2StatusKind::fmi2LastSuccessfulTime => {
                    *value = inst.glue.time;
                    Ok(fmi2Status::fmi2OK)
                }
                k => not_available(inst, "fmi2GetRealStatus", k),
            }
        })
    }
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            cs("fmi2GetIntegerStatus", mask::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                out_ref(value, "value")?;
                not_available(inst, "fmi2GetIntegerStatus", kind)
            },
        )
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            cs("fmi2GetBooleanStatus", mask::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                let value = out_ref(value, "value")?;
                match kind {
                    fmi2StatusKind::fmi2Terminated => {
                        *value = if inst.glue.terminate_requested {
                            fmi2True
                        } else {
                            fmi2False
                        };
                        Ok(fmi2Status::fmi2OK)
                    }
                    k => not_available(inst, "fmi2GetBooleanStatus", k),
                }
            },
        )
    }
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            cs("fmi2GetStringStatus", mask::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                out_ref(value, "value")?;
                not_available(inst, "fmi2GetStringStatus", kind)
            },
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Model Exchange
// ---------------------------------------------------------------------------------------------

pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me("fmi2EnterEventMode", mask::ENTER_EVENT_MODE),
            &mut |inst| {
                inst.glue.committed_time = inst.glue.time;
                inst.glue.phase = Phase::EventMode;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me("fmi2NewDiscreteStates", mask::NEW_DISCRETE_STATES),
            &mut |inst| {
                let out = out_ref(event_info, "eventInfo")?;
                let update = inst.model.event_update(&inst.log)?;
                if let Some(t) = update.next_event_time {
                    finite("nextEventTime", t)?;
                }
                inst.glue.terminate_requested |= update.terminate;
                *out = fmi2EventInfo {
                    newDiscreteStatesNeeded: fmi2False,
                    terminateSimulation: if update.terminate {
                        fmi2True
                    } else {
                        fmi2False
                    },
                    nominalsOfContinuousStatesChanged: fmi2False,
                    valuesOfContinuousStatesChanged: if update.values_of_states_changed {
                        fmi2True
                    } else {
                        fmi2False
                    },
                    nextEventTimeDefined: if update.next_event_time.is_some() {
                        fmi2True
                    } else {
                        fmi2False
                    },
                    nextEventTime: update.next_event_time.unwrap_or(0.0),
                };
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me(
                "fmi2EnterContinuousTimeMode",
                mask::ENTER_CONTINUOUS_TIME_MODE,
            ),
            &mut |inst| {
                inst.glue.phase = Phase::ContinuousTimeMode;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me(
                "fmi2CompletedIntegratorStep",
                mask::COMPLETED_INTEGRATOR_STEP,
            ),
            &mut |inst| {
                let enter = out_ref(enter_event_mode, "enterEventMode")?;
                let term = out_ref(terminate_simulation, "terminateSimulation")?;
                inst.glue.committed_time = inst.glue.time;
                *enter = if inst.model.completed_integrator_step() {
                    fmi2True
                } else {
                    fmi2False
                };
                *term = if inst.glue.terminate_requested {
                    fmi2True
                } else {
                    fmi2False
                };
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, me("fmi2SetTime", mask::SET_TIME), &mut |inst| {
            let t = finite("time", time)?;
            if t < inst.glue.committed_time {
                return Err(format!(
                    "time {t} is before {}, the time of the last completed integrator step \
                     or event",
                    inst.glue.committed_time
                ));
            }
            inst.glue.time = t;
            inst.model.set_time(t);
            Ok(fmi2Status::fmi2OK)
        })
    }
}

fn check_len(what: &str, n: usize, expected: usize) -> Result<(), String> {
    if n == expected {
        Ok(())
    } else {
        Err(format!("{what} is {n} but the model has {expected}"))
    }
}

fn number_of_event_indicators<M: Model>() -> usize {
    M::info()
        .model_exchange
        .map_or(0, |m| m.number_of_event_indicators)
}

pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me("fmi2SetContinuousStates", mask::SET_CONTINUOUS_STATES),
            &mut |inst| {
                check_len("nx", nx, inst.model.number_of_states())?;
                let x = slice_in(x, nx, "x[]")?;
                if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                    return Err(format!("x[{i}] = {} is not finite", x[i]));
                }
                inst.model.set_states(x);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_derivatives<M: Model>(
    c: fmi2Component,
    dx: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me("fmi2GetDerivatives", mask::GET_DERIVATIVES),
            &mut |inst| {
                check_len("nx", nx, inst.model.number_of_states())?;
                let dx = slice_out(dx, nx, "derivatives[]")?;
                inst.model.get_derivatives(dx);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_event_indicators<M: Model>(
    c: fmi2Component,
    z: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me("fmi2GetEventIndicators", mask::GET_EVENT_INDICATORS),
            &mut |inst| {
                check_len("ni", ni, number_of_event_indicators::<M>())?;
                let z = slice_out(z, ni, "eventIndicators[]")?;
                inst.model.get_event_indicators(z);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me("fmi2GetContinuousStates", mask::GET_CONTINUOUS_STATES),
            &mut |inst| {
                check_len("nx", nx, inst.model.number_of_states())?;
                let x = slice_out(x, nx, "x[]")?;
                inst.model.get_states(x);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            me("fmi2GetNominalsOfContinuousStates", mask::GET_NOMINALS),
            &mut |inst| {
                check_len("nx", nx, inst.model.number_of_states())?;
                let x = slice_out(x, nx, "x_nominal[]")?;
                inst.model.get_nominals(x);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

// ---------------------------------------------------------------------------------------------
// The macro
// ---------------------------------------------------------------------------------------------

/// Exports every FMI 2.0 function (common, Co-Simulation and Model Exchange sets) with C ABI for
/// a type implementing [`Model`](crate::Model). Use once, in the cdylib face crate.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        #[allow(unsafe_code)]
        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::os::raw::c_char {
            $crate::export::get_types_platform()
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::os::raw::c_char {
            $crate::export::get_version()
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::types::fmi2Component,
            logging_on: $crate::types::fmi2Boolean,
            n: usize,
            categories: *const $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_debug_logging::<$model>(c, logging_on, n, categories) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::types::fmi2String,
            fmu_type: ::std::os::raw::c_int,
            guid: $crate::types::fmi2String,
            resource_location: $crate::types::fmi2String,
            functions: *const $crate::types::fmi2CallbackFunctions,
            visible: $crate::types::fmi2Boolean,
            logging_on: $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Component {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::instantiate::<$model>(
                    instance_name,
                    fmu_type,
                    guid,
                    resource_location,
                    functions,
                    visible,
                    logging_on,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::types::fmi2Component) {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::free_instance::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::types::fmi2Component,
            tolerance_defined: $crate::types::fmi2Boolean,
            tolerance: $crate::types::fmi2Real,
            start_time: $crate::types::fmi2Real,
            stop_time_defined: $crate::types::fmi2Boolean,
            stop_time: $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::setup_experiment::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::enter_initialization_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::exit_initialization_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::terminate::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::reset::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_real::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_integer::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_boolean::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_string::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_real::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_integer::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_boolean::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_string::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::types::fmi2Component,
            state: *mut $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_fmu_state::<$model>(c, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::types::fmi2Component,
            state: $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_fmu_state::<$model>(c, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::types::fmi2Component,
            state: *mut $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::free_fmu_state::<$model>(c, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::types::fmi2Component,
            state: $crate::types::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::serialized_fmu_state_size::<$model>(c, state, size) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::types::fmi2Component,
            state: $crate::types::fmi2FMUstate,
            buffer: *mut $crate::types::fmi2Byte,
            size: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::serialize_fmu_state::<$model>(c, state, buffer, size) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::types::fmi2Component,
            buffer: *const $crate::types::fmi2Byte,
            size: usize,
            state: *mut $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::deserialize_fmu_state::<$model>(c, buffer, size, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::types::fmi2Component,
            _v_unknown: *const $crate::types::fmi2ValueReference,
            _n_unknown: usize,
            _v_known: *const $crate::types::fmi2ValueReference,
            _n_known: usize,
            _dv_known: *const $crate::types::fmi2Real,
            _dv_unknown: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_directional_derivative::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::types::fmi2Component,
            _vr: *const $crate::types::fmi2ValueReference,
            _nvr: usize,
            _order: *const $crate::types::fmi2Integer,
            _value: *const $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_real_input_derivatives::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::types::fmi2Component,
            _vr: *const $crate::types::fmi2ValueReference,
            _nvr: usize,
            _order: *const $crate::types::fmi2Integer,
            _value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_real_output_derivatives::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::types::fmi2Component,
            current_communication_point: $crate::types::fmi2Real,
            communication_step_size: $crate::types::fmi2Real,
            no_set_prior: $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_prior,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::cancel_step::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Status,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_real_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_integer_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_boolean_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_string_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterEventMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::enter_event_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2NewDiscreteStates(
            c: $crate::types::fmi2Component,
            event_info: *mut $crate::types::fmi2EventInfo,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::new_discrete_states::<$model>(c, event_info) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::enter_continuous_time_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: $crate::types::fmi2Component,
            no_set_prior: $crate::types::fmi2Boolean,
            enter_event_mode: *mut $crate::types::fmi2Boolean,
            terminate_simulation: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::completed_integrator_step::<$model>(
                    c,
                    no_set_prior,
                    enter_event_mode,
                    terminate_simulation,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetTime(
            c: $crate::types::fmi2Component,
            time: $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_time::<$model>(c, time) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetContinuousStates(
            c: $crate::types::fmi2Component,
            x: *const $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_continuous_states::<$model>(c, x, nx) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDerivatives(
            c: $crate::types::fmi2Component,
            dx: *mut $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_derivatives::<$model>(c, dx, nx) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetEventIndicators(
            c: $crate::types::fmi2Component,
            z: *mut $crate::types::fmi2Real,
            ni: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_event_indicators::<$model>(c, z, ni) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetContinuousStates(
            c: $crate::types::fmi2Component,
            x: *mut $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_continuous_states::<$model>(c, x, nx) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
            c: $crate::types::fmi2Component,
            x: *mut $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_nominals_of_continuous_states::<$model>(c, x, nx) }
        }
    };
}
