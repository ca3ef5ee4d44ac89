//! The calls with arguments: getters and setters, FMU states, Model Exchange, and the bad
//! `fmi2Instantiate` calls.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use fmi2::types::*;
use fmi2::VarType;

use super::generator::*;
use super::oracle::*;
use super::subject::*;
use crate::import::logger::{uris_fmi2_logger, LogEnv};
use crate::import::Verbosity;
use crate::value::Value;

impl Fuzzer<'_> {
    /// Value references for a getter: sane ones of type `ty`, or a bad one.
    pub(super) fn refs(&mut self, ty: VarType) -> (Vec<u32>, Args) {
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
                return (vec![*self.rng.pick(&wrong_type)], Args::Open(OPEN_VR));
            }
            return (
                vec![self.facts.max_vr.saturating_add(1000)],
                Args::Open(OPEN_VR),
            );
        }
        let n = 1 + self.rng.below(of.len().min(40));
        ((0..n).map(|_| *self.rng.pick(&of)).collect(), Args::Sane)
    }

    pub(super) fn get(&mut self, s: &mut Subject<'_>, f: F, before: St) {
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
            args = Args::Open(OPEN_POINTER);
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

    pub(super) fn set(&mut self, s: &mut Subject<'_>, f: F, before: St) {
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
                Some(vr) => (vr, None, Args::Bad(SET_CLAUSE)),
                None => (
                    self.facts.max_vr.saturating_add(1000),
                    None,
                    Args::Open(OPEN_VR),
                ),
            },
            1 if ty == VarType::Real => match sane_set(&mut self.rng, &self.facts, ty, st) {
                Some((vr, _)) => (vr, Some(Value::Real(f64::NAN)), Args::Open(OPEN_NAN)),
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

    pub(super) fn states(&mut self, s: &mut Subject<'_>, f: F, before: St) {
        let (fns, c) = (s.f, s.c);
        let supported = if matches!(f, F::SerializeState | F::DeserializeState) {
            self.facts.serialize
        } else {
            self.facts.states
        };
        let unsupported = if supported {
            Args::Sane
        } else {
            Args::Open(OPEN_UNSUPPORTED)
        };
        match f {
            F::GetState => {
                let overwrite = !s.held.is_empty() && self.rng.chance(0.3);
                let mut slot: fmi2FMUstate = if overwrite {
                    s.held[self.rng.below(s.held.len())].ptr
                } else {
                    null_mut()
                };
                let null_slot = self.hostile(0.05);
                let args = if null_slot {
                    Args::Open(OPEN_POINTER)
                } else {
                    unsupported
                };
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
                let args = if short {
                    Args::Open(OPEN_SHORT)
                } else {
                    Args::Sane
                };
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
                        Args::Open(OPEN_SHORT)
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
    pub(super) fn some_state(&mut self, s: &Subject<'_>) -> (fmi2FMUstate, Args, &'static str) {
        let live: Vec<fmi2FMUstate> = s.held.iter().map(|h| h.ptr).collect();
        let stale: Vec<fmi2FMUstate> = s
            .stale
            .iter()
            .copied()
            .filter(|p| !live.contains(p))
            .collect();
        if !self.options.hostile_pointers {
            return match live.is_empty() {
                true => (null_mut(), Args::Open(OPEN_POINTER), "none"),
                false => (*self.rng.pick(&live), Args::Sane, "live"),
            };
        }
        match self.arm(10) {
            0 => (null_mut(), Args::Open(OPEN_POINTER), "NULL"),
            1 if !stale.is_empty() => (*self.rng.pick(&stale), Args::Open(OPEN_POINTER), "freed"),
            2 => (
                std::ptr::from_ref(&self.facts).cast_mut().cast(),
                Args::Open(OPEN_POINTER),
                "stray",
            ),
            _ if !live.is_empty() => (*self.rng.pick(&live), Args::Sane, "live"),
            _ => (null_mut(), Args::Open(OPEN_POINTER), "NULL"),
        }
    }

    pub(super) fn model_exchange(&mut self, s: &mut Subject<'_>, f: F, before: St) {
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
                let args = if bad {
                    Args::Open(OPEN_POINTER)
                } else {
                    Args::Sane
                };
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
                let args = if bad {
                    Args::Open(OPEN_POINTER)
                } else {
                    Args::Sane
                };
                if self.judge(s, Call::new(f, before, args, false), r, "") {
                    s.oracle.committed = s.oracle.time;
                }
            }
            F::SetTime => {
                let o = &s.oracle;
                let (t, args) = match self.arm(8) {
                    0 if o.committed != 0.0 => (
                        o.committed - o.committed.abs().max(1.0) * 0.5,
                        Args::Open("fmi2SetTime before the last completed step or event"),
                    ),
                    1 => (f64::NAN, Args::Open(OPEN_NAN)),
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
                    (_, 0) => (vec![0.0; nx + 1], Args::Open(OPEN_LENGTH)),
                    (Some(x), 1) if nx > 0 => {
                        let mut x = x.clone();
                        x[0] = f64::NAN;
                        (x, Args::Open(OPEN_NAN))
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
                    (n + 1, Args::Open(OPEN_LENGTH))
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

    /// Calls of `fmi2Instantiate` with the caller's errors: the standard does not say the FMU
    /// returns NULL for them, so an instance is noted as open, not a finding.
    pub(super) fn bad_instantiations(&mut self) {
        let lib = self.fmu.library();
        let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
        let mut cases = vec![
            ("", 1, None, "a blank instanceName", false),
            ("  ", 1, None, "a blank instanceName", false),
            ("\t\n", 1, None, "a blank instanceName", false),
            ("x", 7, None, "an fmuType outside fmi2Type", false),
            (
                "x",
                1,
                Some(wrong_guid),
                "a GUID not the modelDescription.xml's",
                false,
            ),
        ];
        if self.options.hostile_pointers {
            cases.push(("x", 1, None, "NULL callback functions", true));
        }
        for (name, kind, guid, what, null_functions) in cases {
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
            let functions: *const fmi2CallbackFunctions =
                if null_functions { null() } else { &callbacks };
            // SAFETY: NUL-terminated strings and a callback struct that outlive the call (or
            // NULL callbacks, with --hostile-pointers only).
            let c = self.timed("fmi2Instantiate", || unsafe {
                (lib.functions.instantiate)(
                    name.as_ptr(),
                    kind,
                    guid,
                    resources,
                    functions,
                    fmi2False,
                    fmi2False,
                )
            });
            self.count_status(if c.is_null() { 3 } else { 0 });
            if !c.is_null() {
                self.note_open("fmi2Instantiate", what);
                // SAFETY: a live instance, freed once.
                self.timed("fmi2FreeInstance", || unsafe {
                    (lib.functions.free_instance)(c);
                });
            }
        }
    }
}
