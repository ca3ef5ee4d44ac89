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
    pub(super) fn timed<T>(&mut self, name: &'static str, call: impl FnOnce() -> T) -> T {
        let now = self.started.elapsed();
        let limit = now.saturating_add(self.options.call_timeout.saturating_mul(3));
        if let Ok(mut g) = self.watch.call.lock() {
            name.clone_into(&mut g);
        }
        self.watch.deadline_ms.store(
            u64::try_from(limit.as_millis()).map_or(u64::MAX, |ms| ms.saturating_add(1)),
            Ordering::SeqCst,
        );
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

    pub(super) fn finding(
        &mut self,
        s: &Subject<'_>,
        kind: FindingKind,
        f: F,
        before: St,
        detail: String,
    ) {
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
            St::Error => *self.rng.pick(&[F::Reset, F::SetState]),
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
            );
        }
    }
}
