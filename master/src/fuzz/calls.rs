//! Making calls and judging their answers: instantiation, the per-call bound, the oracle's
//! verdict, and the choice of the next call.

use std::ffi::{CStr, CString};
use std::os::raw::{c_int, c_void};
use std::time::Instant;

use fmi2::types::*;

use super::oracle::*;
use super::subject::*;
use super::*;
use crate::import::logger::{uris_fmi2_logger, LogEnv};
use crate::import::Verbosity;

impl<'a> Fuzzer<'a> {
    pub(super) fn instantiate(
        &mut self,
        me: bool,
        name: &str,
        guid: Option<&CStr>,
    ) -> Option<Subject<'a>> {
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
        self.count_status(if c.is_null() { 3 } else { 0 });
        if c.is_null() {
            return None;
        }
        self.report.instances += 1;
        Some(Subject {
            f: &lib.functions,
            cs_f: lib.cs_functions.as_ref()?,
            me_f: lib.me_functions.as_ref(),
            c,
            oracle: Oracle::new(me, self.facts.nx == 0),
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
    pub(super) fn timed<T>(&mut self, name: &'static str, call: impl FnOnce() -> T) -> T {
        let now = self.started.elapsed();
        let limit = now.saturating_add(self.options.call_timeout.saturating_mul(3));
        if let Ok(mut g) = self.watch.call.lock() {
            name.clone_into(&mut g);
        }
        self.last_name = name;
        self.report.calls += 1;
        self.report
            .per_function
            .entry(name.to_owned())
            .or_default()
            .calls += 1;
        let i = self.index;
        self.emit(&format!("B {i} {name}"));
        self.watch.deadline_ms.store(
            u64::try_from(limit.as_millis()).map_or(u64::MAX, |ms| ms.saturating_add(1)),
            Ordering::SeqCst,
        );
        let t = Instant::now();
        let out = call();
        let took = t.elapsed();
        self.watch.deadline_ms.store(0, Ordering::SeqCst);
        let st = self.report.per_function.entry(name.to_owned()).or_default();
        st.slowest = st.slowest.max(took);
        if took > self.options.call_timeout && self.report.findings.len() < 1000 {
            self.report.findings.push(Finding {
                kind: FindingKind::Slow,
                function: name.to_owned(),
                state: String::new(),
                detail: format!("took {:.1} s, more than --call-timeout", took.as_secs_f64()),
                clause: String::new(),
                call: self.report.calls,
                sequence: self.sequence,
                recent: Vec::new(),
            });
        }
        out
    }

    pub(super) fn finding(
        &mut self,
        s: &Subject<'_>,
        kind: FindingKind,
        f: F,
        before: St,
        detail: String,
        clause: &str,
    ) {
        if self.report.findings.len() < 1000 {
            self.report.findings.push(Finding {
                kind,
                function: f.name().to_owned(),
                state: format!("{before:?}"),
                detail,
                clause: clause.to_owned(),
                call: self.report.calls,
                sequence: self.sequence,
                recent: s.recent.clone(),
            });
        }
    }

    /// Counts status `raw` of the last timed call in its function's row.
    pub(super) fn count_status(&mut self, raw: c_int) {
        let e = self
            .report
            .per_function
            .entry(self.last_name.to_owned())
            .or_default();
        match raw {
            0 => e.ok += 1,
            1 => e.warning += 1,
            2 => e.discard += 1,
            3 => e.error += 1,
            4 => e.fatal += 1,
            _ => e.invalid += 1,
        }
    }

    /// Notes a caller's error the FMU accepted, which the standard leaves open.
    pub(super) fn note_open(&mut self, function: &str, what: &str) {
        let calls = self.report.calls;
        match self
            .report
            .open
            .iter_mut()
            .find(|n| n.function == function && n.what == what)
        {
            Some(n) => n.count += 1,
            None => self.report.open.push(OpenNote {
                function: function.to_owned(),
                what: what.to_owned(),
                count: 1,
                first_call: calls,
            }),
        }
    }

    /// Judges the status `raw` of call `f` made in state `before` with arguments `args`;
    /// returns whether the call succeeded (OK, Warning, or an allowed Discard).
    pub(super) fn judge(
        &mut self,
        s: &mut Subject<'_>,
        call: Call,
        raw: c_int,
        what: &str,
    ) -> bool {
        let Call {
            f,
            before,
            args,
            discard_ok,
        } = call;
        let (me, no_states) = (s.oracle.me, s.oracle.no_states);
        let legal = f.allowed(before, me, no_states);
        let line = format!("{} {what} -> {}", f.name(), status_name(raw));
        self.emit(&format!("R {line}"));
        s.recent.push(line);
        if s.recent.len() > 12 {
            s.recent.remove(0);
        }
        self.count_status(raw);
        let status = match raw {
            0 => fmi2Status::fmi2OK,
            1 => fmi2Status::fmi2Warning,
            2 => fmi2Status::fmi2Discard,
            3 => fmi2Status::fmi2Error,
            4 => fmi2Status::fmi2Fatal,
            5 => fmi2Status::fmi2Pending,
            other => {
                self.finding(
                    s,
                    FindingKind::BadStatus,
                    f,
                    before,
                    format!("status {other}"),
                    "FMI 2.0.5 §2.1.3: the values of fmi2Status",
                );
                s.oracle.st = St::Error;
                return false;
            }
        };
        let success = matches!(status, fmi2Status::fmi2OK | fmi2Status::fmi2Warning)
            || (status == fmi2Status::fmi2Discard && discard_ok);
        // Refused: fmi2Error, or the Discard of a status getter that cannot give the status.
        let refused = status == fmi2Status::fmi2Error
            || (status == fmi2Status::fmi2Discard && discard_ok && !legal);
        let discard_allowed = status == fmi2Status::fmi2Discard && may_discard(f);
        if s.oracle.lost {
            // The oracle no longer knows the state: nothing is judged.
        } else {
            match (status, args) {
                (fmi2Status::fmi2Fatal, Args::Sane | Args::Wild) if legal => {
                    let msg = s._log.take_last_error().unwrap_or_default();
                    self.finding(
                        s,
                        FindingKind::Fatal,
                        f,
                        before,
                        format!("{what}: fmi2Fatal ({msg})"),
                        "FMI 2.0.5 §2.1.3: fmi2Fatal, the model computations are \
                         irreparably corrupted",
                    );
                }
                (fmi2Status::fmi2Pending, _) => {
                    self.finding(
                        s,
                        FindingKind::BadStatus,
                        f,
                        before,
                        "fmi2Pending".into(),
                        "FMI 2.0.5 §4.2.3: fmi2Pending only for an asynchronous fmi2DoStep",
                    );
                }
                // After fmi2Error the caller may not go on (§2.1.3); the FMU need not refuse.
                _ if !legal && !refused && before == St::Error => {
                    self.note_open(f.name(), "a call the Error state does not allow");
                    s.oracle.lost = true;
                }
                _ if !legal && !refused && status != fmi2Status::fmi2Fatal => {
                    self.finding(
                        s,
                        FindingKind::IllegalAccepted,
                        f,
                        before,
                        format!(
                            "not allowed in this state ({what}), answered {}",
                            status.as_str()
                        ),
                        f.table(me),
                    );
                    if f.moves() {
                        s.oracle.lost = true;
                    }
                }
                (_, Args::Bad(clause)) if legal && !refused && status != fmi2Status::fmi2Fatal => {
                    self.finding(
                        s,
                        FindingKind::IllegalAccepted,
                        f,
                        before,
                        format!("bad arguments ({what}), answered {}", status.as_str()),
                        clause,
                    );
                    s.oracle.tainted = true;
                }
                (_, Args::Open(what_open)) if legal && success => {
                    self.note_open(f.name(), what_open);
                }
                // fmi2Discard where §2.1.3 allows it is a failure the FMU may have.
                (_, Args::Sane) if legal && !success && !s.oracle.tainted && !discard_allowed => {
                    let msg = s._log.take_last_error().unwrap_or_default();
                    self.finding(
                        s,
                        FindingKind::LegalRefused,
                        f,
                        before,
                        format!("{what}: {} ({msg})", status.as_str()),
                        f.table(me),
                    );
                }
                _ => {}
            }
        }
        if status == fmi2Status::fmi2Error || status == fmi2Status::fmi2Fatal {
            s.oracle.st = St::Error;
        } else if success && matches!(args, Args::Wild | Args::Open(_)) {
            s.oracle.tainted = true;
        }
        if f == F::DoStep && status == fmi2Status::fmi2Discard && legal {
            s.oracle.st = St::StepFailed;
        }
        legal && !matches!(args, Args::Bad(_)) && success
    }

    /// Picks and makes one call on `s`; `false` when the instance was freed.
    #[allow(clippy::too_many_lines)]
    pub(super) fn one_call(&mut self, s: &mut Subject<'_>) -> bool {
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
                if f.allowed(st, me, s.oracle.no_states) || self.rng.chance(0.15) {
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
                    1 => (
                        fmi2True,
                        start - 1.0,
                        Args::Open("a stopTime before startTime"),
                    ),
                    2 => (fmi2False, 0.0, Args::Sane),
                    3 if self.rng.chance(0.3) => (fmi2True, f64::NAN, Args::Open(OPEN_NAN)),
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
                    // An odd stop time the FMU took: what it does with it is its own.
                    o.stop = (stop_defined == fmi2True && args == Args::Sane).then_some(stop);
                }
            }
            F::EnterInit => {
                let args = if s.oracle.setup {
                    Args::Sane
                } else {
                    Args::Open("fmi2EnterInitializationMode without fmi2SetupExperiment")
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
                    s.oracle = Oracle::new(me, self.facts.nx == 0);
                }
            }
            F::FreeInstance => {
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
                    Args::Open(OPEN_UNSUPPORTED)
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
                    Args::Open(OPEN_UNSUPPORTED)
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
                    Args::Open(OPEN_UNSUPPORTED)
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
                // The steps asked for are bounded by what the fuzzer can afford (at most
                // BIG_STEP): without a stop time the standard allows any step, and an FMU
                // that integrates in fixed internal steps would take for ever over 1e300.
                // Only past a stop time, which the FMU must refuse, is a huge step asked.
                let (t, h, args) = match self.arm(12) {
                    0 => (now + 1.0, h, Args::Open(OPEN_POINT)),
                    1 => (now, 0.0, Args::Open("a communicationStepSize of zero")),
                    2 => (now, -1.0, Args::Open("a negative communicationStepSize")),
                    3 => (now, f64::NAN, Args::Open(OPEN_NAN)),
                    4 if o.stop.is_some() => (now, 1e300, Args::Sane),
                    4 => (now, BIG_STEP, Args::Wild),
                    _ => (now, h, Args::Sane),
                };
                // Clearly past the stop time: an error; within rounding of it: either answer.
                let args = match o.stop {
                    Some(stop) if args == Args::Sane && t + h > stop + 1e-6 * h => {
                        Args::Bad(STOP_CLAUSE)
                    }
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
                    (7, Args::Open("an fmi2StatusKind outside the enumeration"))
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
    pub(super) fn hostile(&mut self, p: f64) -> bool {
        self.options.hostile_pointers && self.odd(p)
    }

    /// `true` with probability `p`, unless this call is a clean one.
    pub(super) fn odd(&mut self, p: f64) -> bool {
        !self.clean && self.rng.chance(p)
    }

    /// A variant among `n`: the last one (always a sane one) for a clean call.
    pub(super) fn arm(&mut self, n: usize) -> usize {
        if self.clean {
            n - 1
        } else {
            self.rng.below(n)
        }
    }

    /// The next call along the standard's path from state `st` (so that sequences get deep).
    pub(super) fn progress(&mut self, st: St, setup: bool) -> F {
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
            St::StepFailed | St::Error => *self.rng.pick(&[F::Reset, F::SetState]),
        }
    }

    pub(super) fn check_canary(&mut self, s: &Subject<'_>, f: F, before: St, ok: bool) {
        if !ok {
            self.finding(
                s,
                FindingKind::WritePastEnd,
                f,
                before,
                "wrote past the given length".into(),
                "FMI 2.0.5 §2.1.7: the caller provides the output arrays, of the given length",
            );
        }
    }
}

/// The largest communication step the fuzzer asks for without a stop time: ten seconds of
/// fixed internal steps of a microsecond are ten million, which an FMU does in a moment.
pub(super) const BIG_STEP: f64 = 10.0;

pub(super) const OPEN_POINT: &str =
    "a currentCommunicationPoint that is not the end of the last step";

/// The name of status `raw`.
pub(super) fn status_name(raw: c_int) -> String {
    match raw {
        0 => "fmi2OK".into(),
        1 => "fmi2Warning".into(),
        2 => "fmi2Discard".into(),
        3 => "fmi2Error".into(),
        4 => "fmi2Fatal".into(),
        5 => "fmi2Pending".into(),
        other => format!("status {other}"),
    }
}

/// May `f` return fmi2Discard (FMI 2.0.5 §2.1.3)?
pub(super) fn may_discard(f: F) -> bool {
    matches!(
        f,
        F::SetReal
            | F::SetInteger
            | F::SetBoolean
            | F::SetString
            | F::SetStates
            | F::GetReal
            | F::GetDerivatives
            | F::GetStates
            | F::GetIndicators
            | F::DoStep
            | F::GetStatus
            | F::GetRealStatus
            | F::GetIntegerStatus
            | F::GetBooleanStatus
            | F::GetStringStatus
    )
}
