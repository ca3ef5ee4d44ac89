//! The FMU logger: the C shim formats printf-style messages; the sink shows them on stderr as
//! `[instance] level category: message`, filtered by [`Verbosity`], and keeps the last error
//! message so that a failing call can be reported with the FMU's own explanation.

use std::ffi::CStr;
use std::os::raw::{c_char, c_int, c_void};
use std::sync::Mutex;

use fmi2::types::{fmi2ComponentEnvironment, fmi2Status, fmi2String};

/// Which FMU log messages are shown on stderr.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verbosity {
    /// Nothing.
    Quiet,
    /// Error and Fatal messages.
    Error,
    /// Warning and worse (the default).
    #[default]
    Warning,
    /// Everything, and debug logging is switched on in the FMU.
    Info,
}

extern "C" {
    /// Defined in `src/logger_shim.c`.
    pub(crate) fn uris_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

type Sink = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

/// The component environment handed to the FMU. `#[repr(C)]` with the sink first: the C shim
/// reads it as `struct { sink; }`.
#[repr(C)]
pub(crate) struct LogEnv {
    sink: Sink,
    pub(crate) instance: String,
    pub(crate) verbosity: Verbosity,
    pub(crate) last_error: Mutex<Option<String>>,
}

impl LogEnv {
    pub(crate) fn new(instance: &str, verbosity: Verbosity) -> Box<Self> {
        Box::new(Self {
            sink,
            instance: instance.to_owned(),
            verbosity,
            last_error: Mutex::new(None),
        })
    }

    pub(crate) fn take_last_error(&self) -> Option<String> {
        self.last_error.lock().ok().and_then(|mut g| g.take())
    }
}

/// # Safety
/// Called only by the shim with the `LogEnv` pointer we gave the FMU.
unsafe fn cstr<'a>(p: *const c_char) -> std::borrow::Cow<'a, str> {
    if p.is_null() {
        "".into()
    } else {
        CStr::from_ptr(p).to_string_lossy()
    }
}

unsafe extern "C" fn sink(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // Never unwind into the FMU's C code.
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        let env = &*(env as *const LogEnv);
        let status = fmi2Status::from_raw(status);
        let instance = cstr(instance);
        let instance = if instance.is_empty() {
            env.instance.as_str().into()
        } else {
            instance
        };
        let category = cstr(category);
        let message = cstr(message);
        let level = match status {
            fmi2Status::fmi2OK | fmi2Status::fmi2Pending => Verbosity::Info,
            fmi2Status::fmi2Warning | fmi2Status::fmi2Discard => Verbosity::Warning,
            fmi2Status::fmi2Error | fmi2Status::fmi2Fatal => Verbosity::Error,
        };
        if level == Verbosity::Error || status == fmi2Status::fmi2Discard {
            if let Ok(mut g) = env.last_error.lock() {
                *g = Some(message.trim_end().to_owned());
            }
        }
        if level <= env.verbosity && env.verbosity != Verbosity::Quiet {
            let label = match status {
                fmi2Status::fmi2OK => "info",
                fmi2Status::fmi2Pending => "pending",
                fmi2Status::fmi2Warning => "warning",
                fmi2Status::fmi2Discard => "discard",
                fmi2Status::fmi2Error => "error",
                fmi2Status::fmi2Fatal => "fatal",
            };
            eprintln!("[{instance}] {label} {category}: {}", message.trim_end());
        }
    });
}
