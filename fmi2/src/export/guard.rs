//! The one guard every entry point with an instance runs through, the containment of panics
//! (`InsideFmu`, the panic hook), and the checked conversions of the importer's pointers and
//! numbers into Rust values.

use std::cell::{Cell, RefCell};
use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::instance::Instance;
use super::phase::{EntryPoint, Interface, Phase};
use crate::model::{ErrorKind, Model, ModelError};
use crate::types::{fmi2Component, fmi2Status, fmi2String};

pub(crate) type Body<'a, M> = &'a mut dyn FnMut(&mut Instance<M>) -> Result<fmi2Status, ModelError>;

/// Runs `body` on the instance behind `c` if `func` may be called now; see the module docs.
pub(crate) unsafe fn guard<M: Model>(
    c: fmi2Component,
    func: EntryPoint,
    body: Body<'_, M>,
) -> fmi2Status {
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
        let iface_ok = match func.interface {
            Interface::Both => true,
            Interface::CoSimulation => !inst.env.model_exchange,
            Interface::ModelExchange => inst.env.model_exchange,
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
            Err(e) => fail(inst, func, &e),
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

/// Logs a failed call's error as `"<function>: <message>"` and moves the instance to the state
/// its kind calls for: Error, Fatal, or unchanged for a Discard (`fmi2DoStep` sets its own).
fn fail<M: Model>(inst: &mut Instance<M>, func: EntryPoint, e: &ModelError) -> fmi2Status {
    let status = e.kind.status();
    let message = format!("{}: {}", func.name, e.message);
    match e.kind {
        ErrorKind::Error => {
            inst.log.error(&message);
            inst.glue.phase = Phase::Error;
        }
        ErrorKind::Fatal => {
            inst.log
                .send(status, crate::logger::CATEGORY_ERROR, &message);
            inst.glue.phase = Phase::Fatal;
        }
        ErrorKind::Discard => {
            if inst.log.wants(status, crate::logger::CATEGORY_WARNING) {
                inst.log
                    .send(status, crate::logger::CATEGORY_WARNING, &message);
            }
        }
    }
    status
}

/// The message of a caught panic, with the location the panic hook recorded for it.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let text = if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    };
    // A location recorded in an older call (a panic the model caught itself) is not this one's.
    let serial = CALLS.with(Cell::get).serial;
    match PANIC_AT.with(RefCell::take) {
        Some((at_serial, at)) if at_serial == serial => format!("{text} (at {at})"),
        _ => text,
    }
}

/// The FMI calls of this library on one thread.
#[derive(Clone, Copy)]
struct Calls {
    /// How many are running (calls can nest only through the importer's logger callback).
    depth: u32,
    /// Counts the calls entered: tells a panic of this call from an older one.
    serial: u32,
}

thread_local! {
    /// A `Cell` of plain data, without a destructor: in a shared library every thread-local
    /// look-up is a call into the dynamic linker, and one of this kind costs nothing more.
    static CALLS: Cell<Calls> = const { Cell::new(Calls { depth: 0, serial: 0 }) };
    /// Where the last panic inside an FMI call happened (with the call's serial), for the
    /// log message.
    static PANIC_AT: RefCell<Option<(u32, String)>> = const { RefCell::new(None) };
}

/// Marks the current thread as inside an FMI call for its lifetime. While inside, a panic is
/// not reported by the default panic hook (which would print it and a backtrace on the
/// importer's stderr): the hook records its location and the guard sends the message to the
/// FMI logger only. Panics outside FMI calls go to the hook that was installed before.
pub(crate) struct InsideFmu {
    /// This thread's `CALLS`, looked up once per call: the guard drops it on the thread that
    /// made it (a raw pointer keeps it `!Send`), and a thread-local without a destructor
    /// lives as long as its thread.
    calls: *const Cell<Calls>,
}

impl InsideFmu {
    pub fn enter() -> Self {
        static HOOK: std::sync::Once = std::sync::Once::new();
        HOOK.call_once(|| {
            let previous = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                let calls = CALLS.with(Cell::get);
                if calls.depth > 0 {
                    let at = info
                        .location()
                        .map_or_else(String::new, |l| format!("{}:{}", l.file(), l.line()));
                    PANIC_AT.with(|p| *p.borrow_mut() = Some((calls.serial, at)));
                } else {
                    previous(info);
                }
            }));
        });
        let calls = CALLS.with(|c| {
            let Calls { depth, serial } = c.get();
            c.set(Calls {
                depth: depth + 1,
                serial: serial.wrapping_add(1),
            });
            std::ptr::from_ref(c)
        });
        Self { calls }
    }
}

impl Drop for InsideFmu {
    fn drop(&mut self) {
        // SAFETY: `calls` points to this thread's `CALLS` (see the field), alive while the
        // thread is, and only read and written through `Cell` on this thread.
        let c = unsafe { &*self.calls };
        let calls = c.get();
        c.set(Calls {
            depth: calls.depth.saturating_sub(1),
            ..calls
        });
    }
}

/// `n` elements at `p`; `n == 0` is an empty slice whatever `p` is.
pub(crate) unsafe fn slice_in<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: the importer passes `n` valid elements at a non-null `p`.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

pub(crate) unsafe fn slice_out<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: the importer passes room for `n` elements at a non-null `p`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

pub(crate) unsafe fn out_ref<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, String> {
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: non-null, and the importer passes a valid pointer.
    Ok(unsafe { &mut *p })
}

pub(crate) unsafe fn c_str<'a>(p: fmi2String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("argument {what} is NULL"));
    }
    // SAFETY: non-null, and the importer passes a NUL-terminated string.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| format!("argument {what} is not valid UTF-8"))
}

pub(crate) fn finite(name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{name} must be finite but was {v}"))
    }
}
