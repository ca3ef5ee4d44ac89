//! Model Exchange wrapped as Co-Simulation: the typed ME calls of an [`Instance`] and the
//! integration behind its `do_step(t, h)`, so the master drives both interfaces alike.
//!
//! Life of an ME instance (FMI 2.0 §3.2.2, the pseudo-code of §3.2.4):
//! - `fmi2ExitInitializationMode` leaves the FMU in Event Mode: the master iterates
//!   `fmi2NewDiscreteStates` until `newDiscreteStatesNeeded` is false, enters Continuous-Time
//!   Mode and reads the states, their nominals and the event indicators.
//! - `do_step(t, h)` integrates to `t + h` with the [`Solver`]: each accepted step is checked for
//!   a **time event** (the step ends on `nextEventTime`, which bounds it), a **state event** (an
//!   indicator changed sign: the first crossing is located on the step's interpolant by
//!   [`locate_crossing`] to about 100 ε·|t|, and the step is cut there), and a **step event**
//!   (`fmi2CompletedIntegratorStep` asks for Event Mode). At an event: `fmi2EnterEventMode`, the
//!   `fmi2NewDiscreteStates` iteration, `fmi2EnterContinuousTimeMode`, new states, nominals and
//!   indicators. Events at `t + h` are handled before `do_step` returns, so the outputs read then
//!   are those after the event.
//! - `terminateSimulation` (from `fmi2NewDiscreteStates` or `fmi2CompletedIntegratorStep`) ends
//!   the run as a CS FMU does: `do_step` returns `fmi2Discard`, `fmi2Terminated` reads true and
//!   the last successful time is the event's time.
//! - Inputs set between steps: Real continuous inputs are set in Continuous-Time Mode; any other
//!   variable that changes (discrete inputs, Integer, Boolean, String, tunable parameters) is set
//!   in Event Mode (entered first). A changed input is an input event: the next `do_step` starts
//!   with an event iteration, as fmpy does at an input discontinuity. Setting an unchanged
//!   discrete value in Continuous-Time Mode is skipped (the standard forbids the call there).

use std::collections::{HashMap, HashSet};
use std::hash::{Hash, Hasher};
use std::io::Write;

use fmi2::types::*;
use fmi2::{Causality, VarType, Variability};

use super::{fmi_call, ErrorStatus, FmiError, FmiResult, Instance, ModelDescription, Status};
use crate::integrator::{
    crossed, locate_crossing, side, Rhs, Solver, SolverConfig, Stats, StepError,
};

/// At most this many integrator steps in one communication step.
const MAX_STEPS: u64 = 10_000_000;
/// At most this many `fmi2NewDiscreteStates` calls in one event iteration.
const MAX_EVENT_ITERATIONS: u32 = 10_000;

/// `fmi2EventInfo` as Rust values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time: Option<f64>,
}

/// Counters of one ME instance, for the summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct MeStats {
    pub solver: Stats,
    pub state_events: u64,
    pub time_events: u64,
    pub step_events: u64,
    pub input_events: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Event,
    Continuous,
}

/// The integrator and event state of one ME instance.
pub(crate) struct MeState {
    config: SolverConfig,
    solver: Solver,
    phase: Phase,
    t: f64,
    x: Vec<f64>,
    f: Vec<f64>,
    f_valid: bool,
    z: Vec<f64>,
    z_new: Vec<f64>,
    sides: Vec<i8>,
    xs: Vec<f64>,
    nominals: Vec<f64>,
    next_event: Option<f64>,
    terminated: Option<f64>,
    input_event: bool,
    /// Real inputs with continuous variability: settable in Continuous-Time Mode.
    continuous_inputs: HashSet<u32>,
    /// Last value set per (type, value reference), to tell input events.
    last_set: HashMap<(u8, u32), u64>,
    stats: MeStats,
}

impl MeState {
    pub(crate) fn new(md: &ModelDescription, config: SolverConfig) -> Self {
        let nx = md.derivatives.len();
        let nz = md.number_of_event_indicators;
        let continuous_inputs = md
            .variables
            .iter()
            .filter(|v| {
                v.ty == VarType::Real
                    && v.causality == Causality::Input
                    && v.variability == Variability::Continuous
            })
            .map(|v| v.value_reference)
            .collect();
        Self {
            config,
            solver: Solver::new(config, nx, &vec![1.0; nx]),
            phase: Phase::Instantiated,
            t: 0.0,
            x: vec![0.0; nx],
            f: vec![0.0; nx],
            f_valid: false,
            z: vec![0.0; nz],
            z_new: vec![0.0; nz],
            sides: vec![0; nz],
            xs: vec![0.0; nx],
            nominals: vec![1.0; nx],
            next_event: None,
            terminated: None,
            input_event: false,
            continuous_inputs,
            last_set: HashMap::new(),
            stats: MeStats::default(),
        }
    }
}

/// The FMU's derivatives as the solver's right-hand side.
struct MeRhs<'a> {
    inst: &'a mut Instance,
}

impl Rhs for MeRhs<'_> {
    type Error = FmiError;
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), FmiError> {
        self.inst.set_time(t)?;
        self.inst.set_continuous_states(x)?;
        self.inst.get_derivatives(dx)?;
        Ok(())
    }
}

/// A value's identity for input-event detection.
pub(crate) fn bits_of<T: Hash>(v: &T) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    v.hash(&mut h);
    h.finish()
}

/// Type tags of [`Instance::me_before_set`].
pub(crate) const REAL: u8 = 0;
pub(crate) const INTEGER: u8 = 1;
pub(crate) const BOOLEAN: u8 = 2;
pub(crate) const STRING: u8 = 3;

impl Instance {
    /// Whether this instance is Model Exchange (integrated by the master).
    #[must_use]
    pub fn is_model_exchange(&self) -> bool {
        self.me.is_some()
    }

    /// The solver and its counters, for a Model Exchange instance.
    #[must_use]
    pub fn model_exchange_stats(&self) -> Option<(SolverConfig, MeStats)> {
        self.me.as_ref().map(|m| {
            let mut s = m.stats;
            s.solver = m.solver.stats;
            (m.config, s)
        })
    }

    pub fn set_time(&mut self, t: f64) -> FmiResult {
        self.time = t;
        fmi_call!(@me self, "fmi2SetTime", set_time(t), "time={}", t)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> FmiResult {
        fmi_call!(
            @me self,
            "fmi2SetContinuousStates",
            set_continuous_states(x.as_ptr(), x.len()),
            "x={:?}",
            x
        )
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> FmiResult {
        fmi_call!(
            @me self,
            "fmi2GetContinuousStates",
            get_continuous_states(x.as_mut_ptr(), x.len()),
            "-> {:?}",
            &*x
        )
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> FmiResult {
        fmi_call!(
            @me self,
            "fmi2GetDerivatives",
            get_derivatives(dx.as_mut_ptr(), dx.len()),
            "-> {:?}",
            &*dx
        )
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> FmiResult {
        fmi_call!(
            @me self,
            "fmi2GetEventIndicators",
            get_event_indicators(z.as_mut_ptr(), z.len()),
            "-> {:?}",
            &*z
        )
    }

    pub fn get_nominals_of_continuous_states(&mut self, out: &mut [f64]) -> FmiResult {
        fmi_call!(
            @me self,
            "fmi2GetNominalsOfContinuousStates",
            get_nominals_of_continuous_states(out.as_mut_ptr(), out.len()),
            "-> {:?}",
            &*out
        )
    }

    pub fn enter_event_mode(&mut self) -> FmiResult {
        fmi_call!(@me self, "fmi2EnterEventMode", enter_event_mode(), "")
    }

    pub fn enter_continuous_time_mode(&mut self) -> FmiResult {
        fmi_call!(@me self, "fmi2EnterContinuousTimeMode", enter_continuous_time_mode(), "")
    }

    pub fn new_discrete_states(&mut self) -> FmiResult<EventInfo> {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: fmi2False,
            nextEventTimeDefined: fmi2False,
            nextEventTime: 0.0,
        };
        let p = &mut info as *mut fmi2EventInfo;
        fmi_call!(@me self, "fmi2NewDiscreteStates", new_discrete_states(p), "")?;
        let b = |v: fmi2Boolean| v != fmi2False;
        Ok(EventInfo {
            new_discrete_states_needed: b(info.newDiscreteStatesNeeded),
            terminate_simulation: b(info.terminateSimulation),
            nominals_changed: b(info.nominalsOfContinuousStatesChanged),
            values_changed: b(info.valuesOfContinuousStatesChanged),
            next_event_time: b(info.nextEventTimeDefined).then_some(info.nextEventTime),
        })
    }

    /// `fmi2CompletedIntegratorStep`: (enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&mut self, no_set_prior: bool) -> FmiResult<(bool, bool)> {
        let (mut enter, mut terminate) = (fmi2False, fmi2False);
        let (pe, pt) = (
            &mut enter as *mut fmi2Boolean,
            &mut terminate as *mut fmi2Boolean,
        );
        fmi_call!(
            @me self,
            "fmi2CompletedIntegratorStep",
            completed_integrator_step(fmi2Boolean::from(no_set_prior), pe, pt),
            "noSetFMUStatePriorToCurrentPoint={}",
            no_set_prior
        )?;
        Ok((enter != fmi2False, terminate != fmi2False))
    }

    /// Runs `f` with the ME state taken out of `self` (so both can be borrowed).
    fn with_me<T>(
        &mut self,
        f: impl FnOnce(&mut Self, &mut MeState) -> FmiResult<T>,
    ) -> FmiResult<T> {
        let Some(mut me) = self.me.take() else {
            return Err(self.unsupported("Model Exchange"));
        };
        let r = f(self, &mut me);
        self.me = Some(me);
        r
    }

    pub(crate) fn me_entered_initialization(&mut self) {
        if let Some(me) = self.me.as_mut() {
            me.phase = Phase::Initialization;
        }
    }

    /// After `fmi2ExitInitializationMode` (the FMU is in Event Mode): the event iteration,
    /// Continuous-Time Mode, states, nominals, indicators.
    pub(crate) fn me_initialize(&mut self) -> FmiResult {
        self.with_me(|inst, me| {
            me.phase = Phase::Event;
            me.t = inst.time;
            me.terminated = None;
            let n = me.nominals.len();
            if n > 0 {
                inst.get_nominals_of_continuous_states(&mut me.nominals)?;
            }
            me.solver = Solver::new(me.config, n, &me.nominals);
            inst.me_event_iteration(me, true)?;
            Ok(Status::Ok)
        })
    }

    /// Event Mode (entered unless `in_event_mode`), `fmi2NewDiscreteStates` until no new
    /// discrete states are needed, Continuous-Time Mode, new states, nominals and indicators.
    /// Ends early (in Event Mode) when the FMU asks to terminate: `me.terminated` is set.
    fn me_event_iteration(&mut self, me: &mut MeState, in_event_mode: bool) -> FmiResult {
        if !in_event_mode {
            self.enter_event_mode()?;
        }
        me.phase = Phase::Event;
        let mut nominals_changed = false;
        let mut iterations = 0;
        let info = loop {
            let info = self.new_discrete_states()?;
            if info.terminate_simulation {
                me.terminated = Some(me.t);
                return Ok(Status::Ok);
            }
            nominals_changed |= info.nominals_changed;
            if !info.new_discrete_states_needed {
                break info;
            }
            iterations += 1;
            if iterations >= MAX_EVENT_ITERATIONS {
                return Err(FmiError {
                    status: ErrorStatus::Error,
                    call: "fmi2NewDiscreteStates",
                    instance: self.name.clone(),
                    time: me.t,
                    message: Some(format!(
                        "newDiscreteStatesNeeded is still true after {MAX_EVENT_ITERATIONS} iterations"
                    )),
                });
            }
        };
        me.next_event = info.next_event_time.filter(|t| t.is_finite());
        self.enter_continuous_time_mode()?;
        me.phase = Phase::Continuous;
        if !me.x.is_empty() {
            self.get_continuous_states(&mut me.x)?;
            if nominals_changed {
                self.get_nominals_of_continuous_states(&mut me.nominals)?;
                me.solver.set_nominals(&me.nominals);
            }
        }
        if !me.z.is_empty() {
            self.get_event_indicators(&mut me.z)?;
        }
        for (s, z) in me.sides.iter_mut().zip(&me.z) {
            *s = side(*z);
        }
        me.f_valid = false;
        Ok(Status::Ok)
    }

    fn me_terminated(&self, call: &'static str, at: f64) -> FmiError {
        FmiError {
            status: ErrorStatus::Discard,
            call,
            instance: self.name.clone(),
            time: at,
            message: Some(format!(
                "the FMU asked to terminate the simulation at t = {at}"
            )),
        }
    }

    fn integrator_error(&self, t: f64, e: StepError<FmiError>, method: &str) -> FmiError {
        match e {
            StepError::Rhs(e) => e,
            e => FmiError {
                status: ErrorStatus::Error,
                call: "the Model Exchange integrator",
                instance: self.name.clone(),
                time: t,
                message: Some(format!("{method}: {e}")),
            },
        }
    }

    /// `do_step` of a Model Exchange instance: integrates from `t` to `t + h`.
    pub(crate) fn me_do_step(&mut self, t: f64, h: f64) -> FmiResult {
        self.with_me(|inst, me| inst.me_advance(me, t, h))
    }

    fn me_advance(&mut self, me: &mut MeState, t: f64, h: f64) -> FmiResult {
        if let Some(at) = me.terminated {
            return Err(self.me_terminated("fmi2NewDiscreteStates", at));
        }
        let slack = 1e-9 * t.abs().max(h).max(1e-300);
        if h.is_nan() || h <= 0.0 || (me.t - t).abs() > slack || me.phase == Phase::Instantiated {
            return Err(FmiError {
                status: ErrorStatus::Error,
                call: "fmi2DoStep",
                instance: self.name.clone(),
                time: t,
                message: Some(format!(
                    "Model Exchange: a step [{t}, {t} + {h}] that does not start at the \
                     instance's time {} (or before initialization)",
                    me.t
                )),
            });
        }
        let t_end = t + h;
        if me.input_event || me.phase == Phase::Event {
            me.stats.input_events += 1;
            me.input_event = false;
            let in_event = me.phase == Phase::Event;
            self.me_event_iteration(me, in_event)?;
            if let Some(at) = me.terminated {
                return Err(self.me_terminated("fmi2NewDiscreteStates", at));
            }
        }
        let method = me.config.method.name();
        let mut steps = 0u64;
        // time events due at the current time, handled one after another without a step
        let mut due_now = 0u32;
        while me.t < t_end {
            if me.next_event.is_some_and(|te| te <= me.t) {
                due_now += 1;
                if due_now > MAX_EVENT_ITERATIONS {
                    return Err(FmiError {
                        status: ErrorStatus::Error,
                        call: "fmi2NewDiscreteStates",
                        instance: self.name.clone(),
                        time: me.t,
                        message: Some(format!(
                            "nextEventTime stays at or before the current time {} after {MAX_EVENT_ITERATIONS} time events",
                            me.t
                        )),
                    });
                }
                me.stats.time_events += 1;
                self.me_event_iteration(me, false)?;
                if let Some(at) = me.terminated {
                    return Err(self.me_terminated("fmi2NewDiscreteStates", at));
                }
                continue;
            }
            due_now = 0;
            let target = match me.next_event {
                Some(te) if te < t_end => te,
                _ => t_end,
            };
            if !me.f_valid {
                self.set_time(me.t)?;
                self.set_continuous_states(&me.x)?;
                self.get_derivatives(&mut me.f)?;
            }
            let t0 = me.t;
            let stepped = {
                let mut rhs = MeRhs { inst: self };
                me.solver.step(&mut rhs, t0, &me.x, &me.f, target)
            };
            let t1 = stepped.map_err(|e| self.integrator_error(t0, e, method))?;
            me.xs.copy_from_slice(me.solver.x_end());
            self.set_time(t1)?;
            self.set_continuous_states(&me.xs)?;
            if !me.z.is_empty() {
                self.get_event_indicators(&mut me.z_new)?;
            }
            let state_event = me.sides.iter().zip(&me.z_new).any(|(s, z)| crossed(*s, *z));
            let t_now = if state_event {
                let tol = 100.0 * f64::EPSILON * (t1.abs() + (t1 - t0));
                let (solver, xs) = (&me.solver, &mut me.xs);
                let (te, _) = locate_crossing(&me.sides, t0, &me.z, t1, &me.z_new, tol, |s, z| {
                    solver.interpolate(s, xs);
                    self.set_time(s)?;
                    self.set_continuous_states(xs)?;
                    self.get_event_indicators(z)?;
                    Ok::<(), FmiError>(())
                })?;
                me.solver.interpolate(te, &mut me.x);
                self.set_time(te)?;
                self.set_continuous_states(&me.x)?;
                te
            } else {
                me.x.copy_from_slice(&me.xs);
                t1
            };
            me.t = t_now;
            let (enter, terminate) = self.completed_integrator_step(true)?;
            if terminate {
                me.terminated = Some(t_now);
                return Err(self.me_terminated("fmi2CompletedIntegratorStep", t_now));
            }
            let time_event = me.next_event.is_some_and(|te| t_now >= te);
            if state_event || time_event || enter {
                me.stats.state_events += u64::from(state_event);
                me.stats.time_events += u64::from(time_event);
                me.stats.step_events += u64::from(enter);
                self.me_event_iteration(me, false)?;
                if let Some(at) = me.terminated {
                    return Err(self.me_terminated("fmi2NewDiscreteStates", at));
                }
            } else {
                me.z.copy_from_slice(&me.z_new);
                for (s, z) in me.sides.iter_mut().zip(&me.z) {
                    if *s == 0 {
                        *s = side(*z);
                    }
                }
                me.f.copy_from_slice(me.solver.f_end());
                me.f_valid = true;
            }
            steps += 1;
            if steps > MAX_STEPS {
                return Err(FmiError {
                    status: ErrorStatus::Error,
                    call: "the Model Exchange integrator",
                    instance: self.name.clone(),
                    time: me.t,
                    message: Some(format!(
                        "{method}: more than {MAX_STEPS} steps in one communication step"
                    )),
                });
            }
        }
        self.time = t;
        Ok(Status::Ok)
    }

    /// Before a `fmi2Set*` on an ME instance: notes input events and enters Event Mode for a
    /// changed value that Continuous-Time Mode does not accept. Returns whether the call is to
    /// be skipped (an unchanged discrete value in Continuous-Time Mode).
    pub(crate) fn me_before_set(&mut self, ty: u8, vrs: &[u32], bits: &[u64]) -> FmiResult<bool> {
        self.with_me(|inst, me| {
            let mut changed = false;
            for (vr, b) in vrs.iter().zip(bits) {
                if me.last_set.insert((ty, *vr), *b) != Some(*b) {
                    changed = true;
                }
            }
            if !matches!(me.phase, Phase::Event | Phase::Continuous) {
                return Ok(false);
            }
            let continuous = ty == REAL && vrs.iter().all(|v| me.continuous_inputs.contains(v));
            if !changed {
                return Ok(!continuous && me.phase == Phase::Continuous);
            }
            me.input_event = true;
            if !continuous && me.phase == Phase::Continuous {
                inst.enter_event_mode()?;
                me.phase = Phase::Event;
            }
            Ok(false)
        })
    }

    /// After `fmi2Reset`: back to Instantiated.
    pub(crate) fn me_reset(&mut self) {
        if let Some(me) = self.me.as_mut() {
            me.phase = Phase::Instantiated;
            me.terminated = None;
            me.input_event = false;
            me.next_event = None;
            me.last_set.clear();
            me.solver.restart();
        }
    }

    /// After `fmi2SetFMUstate`: the states and indicators are read again (the step-size
    /// estimate is kept). The restored mode is assumed to be the one the state was taken in.
    pub(crate) fn me_state_restored(&mut self) -> FmiResult {
        if self
            .me
            .as_ref()
            .is_none_or(|m| m.phase != Phase::Continuous)
        {
            return Ok(Status::Ok);
        }
        self.with_me(|inst, me| {
            if !me.x.is_empty() {
                inst.get_continuous_states(&mut me.x)?;
            }
            if !me.z.is_empty() {
                inst.get_event_indicators(&mut me.z)?;
            }
            for (s, z) in me.sides.iter_mut().zip(&me.z) {
                *s = side(*z);
            }
            me.f_valid = false;
            me.solver.restart();
            Ok(Status::Ok)
        })
    }

    pub(crate) fn me_terminate_requested(&self) -> Option<bool> {
        self.me.as_ref().map(|m| m.terminated.is_some())
    }

    pub(crate) fn me_last_successful_time(&self) -> Option<f64> {
        self.me.as_ref().map(|m| m.terminated.unwrap_or(m.t))
    }
}
