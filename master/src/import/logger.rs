//! The FMU logger: the C shim formats printf-style messages; the sink keeps the last error
//! message so that a failing call can be reported with the FMU's own explanation, and hands
//! the messages [`Verbosity`] lets through to the instance's [`FmuLogSink`]
//! ([`super::InstanceOptions::log_sink`], [`crate::RunConfig::fmu_log`]), or, when it has none,
//! shows them on stderr as `[instance] level category: message` (the default printer, what
//! `uris run` shows).

use std::ffi::CStr;
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Arc, Mutex};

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

/// One message an FMU logged, formatted by the C shim.
#[derive(Clone, Debug)]
pub struct FmuMessage {
    /// The instance name the FMU passed (the component's when it passed none).
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    /// The message, trailing whitespace removed.
    pub message: String,
}

/// Where the FMU log messages an instance's [`Verbosity`] shows go instead of stderr: a
/// function called on the thread of the FMI call that logged.
#[derive(Clone)]
pub struct FmuLogSink(Arc<LogFn>);

/// What an [`FmuLogSink`] calls.
type LogFn = dyn Fn(&FmuMessage) + Send + Sync;

impl FmuLogSink {
    pub fn new(f: impl Fn(&FmuMessage) + Send + Sync + 'static) -> Self {
        Self(Arc::new(f))
    }
}

impl std::fmt::Debug for FmuLogSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FmuLogSink(..)")
    }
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

/// The component environment handed to the FMU; its address is registered in [`LIVE`] while
/// it lives, and the sink uses an environment only if it is registered.
pub(crate) struct LogEnv {
    pub(crate) instance: String,
    pub(crate) verbosity: Verbosity,
    pub(crate) last_error: Mutex<Option<String>>,
    /// The shown messages go here; `None`: stderr.
    pub(crate) sink: Option<FmuLogSink>,
    /// When set, messages are kept here instead of shown (the isolation worker sends them to
    /// the master): `(status, category, message)`.
    pub(crate) collected: Option<Mutex<Vec<(i32, String, String)>>>,
}

/// Addresses of the live [`LogEnv`]s.
static LIVE: Mutex<Vec<usize>> = Mutex::new(Vec::new());

impl LogEnv {
    pub(crate) fn new(instance: &str, verbosity: Verbosity) -> Box<Self> {
        Self::register(Box::new(Self {
            instance: instance.to_owned(),
            verbosity,
            last_error: Mutex::new(None),
            sink: None,
            collected: None,
        }))
    }

    /// An environment that keeps every message (see [`LogEnv::collected`]).
    pub(crate) fn collecting(instance: &str) -> Box<Self> {
        Self::register(Box::new(Self {
            instance: instance.to_owned(),
            verbosity: Verbosity::Info,
            last_error: Mutex::new(None),
            sink: None,
            collected: Some(Mutex::new(Vec::new())),
        }))
    }

    fn register(env: Box<Self>) -> Box<Self> {
        if let Ok(mut live) = LIVE.lock() {
            live.push(std::ptr::from_ref::<Self>(&env) as usize);
        }
        env
    }

    pub(crate) fn take_last_error(&self) -> Option<String> {
        self.last_error.lock().ok().and_then(|mut g| g.take())
    }
}

impl Drop for LogEnv {
    fn drop(&mut self) {
        let me = std::ptr::from_ref::<Self>(self) as usize;
        if let Ok(mut live) = LIVE.lock() {
            live.retain(|&p| p != me);
        }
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

/// Called by the C shim with the finished message and the environment the FMU passed.
#[no_mangle]
pub(crate) unsafe extern "C" fn uris_log_sink(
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
        // An environment this master did not hand out (or has freed) is never dereferenced.
        // The lock is held while the message is handled, so the environment cannot be freed
        // meanwhile.
        let Ok(live) = LIVE.lock() else { return };
        if !live.contains(&(env as usize)) {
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
        if let Some(c) = &env.collected {
            if let Ok(mut g) = c.lock() {
                g.push((status as i32, category.into_owned(), message.into_owned()));
            }
            return;
        }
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
            match &env.sink {
                Some(sink) => (sink.0)(&FmuMessage {
                    instance: instance.into_owned(),
                    status,
                    category: category.into_owned(),
                    message: message.trim_end().to_owned(),
                }),
                None => eprintln!("[{instance}] {label} {category}: {}", message.trim_end()),
            }
        }
    });
}
