//! `--isolate`: each FMU instance in a worker process of its own.
//!
//! The master sees an isolated FMU as an ordinary [`Library`](super::Library) whose function
//! table holds the trampolines below instead of the FMU's functions, and whose components are
//! [`Remote`] handles. Each `fmi2Instantiate` starts a worker (`uris __worker <binary>`, the same
//! executable) that loads the FMU binary and answers one request at a time over a pipe: length-
//! prefixed frames in the little-endian format of `fmi2::state`, each answer carrying the
//! status, the values and the log messages of the call (replayed through the master's logger).
//! The models are libcosim's proxyfmu and FMPy's remoting.
//!
//! A worker that crashes (segfault, abort), exits (`exit()` inside the FMU) or does not answer
//! within the timeout (it is then killed) turns the call into `fmi2Fatal` with a log message
//! that says what happened; the master then ends that episode as for any `fmi2Fatal`, and the
//! other episodes go on. The FMU's own stdout goes to stderr in the worker (stdout is the pipe).

use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{CStr, CString};
use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::os::raw::{c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Duration;

use fmi2::state::{Reader, Writer};
use fmi2::types::*;

use super::library::{CsFunctions, Functions, Library};

mod worker;
pub use worker::serve;

/// The binary and timeout the next `fmi2Instantiate` trampoline on this thread uses (the C
/// signature has no room for them).
struct Next {
    binary: PathBuf,
    timeout: Option<Duration>,
}

thread_local! {
    static NEXT: RefCell<Option<Next>> = const { RefCell::new(None) };
}

/// Runs `f` (which calls the trampoline `fmi2Instantiate`) with `binary` as the FMU to start.
pub(crate) fn with_binary<T>(binary: &Path, timeout: Option<Duration>, f: impl FnOnce() -> T) -> T {
    NEXT.with(|n| {
        *n.borrow_mut() = Some(Next {
            binary: binary.to_owned(),
            timeout,
        });
    });
    let out = f();
    NEXT.with(|n| n.borrow_mut().take());
    out
}

/// The executable that serves as worker: `URIS_WORKER_EXE`, else this program if it is `uris`,
/// else `uris` beside or one directory above it (test binaries live in `target/*/deps`).
pub(crate) fn worker_exe() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("URIS_WORKER_EXE") {
        return Ok(PathBuf::from(p));
    }
    let me = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    if me.file_stem().is_some_and(|s| s == "uris") {
        return Ok(me);
    }
    let dir = me.parent().unwrap_or(Path::new("."));
    [dir.join("uris"), dir.join("../uris")]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or_else(|| "no `uris` executable to run as worker (set URIS_WORKER_EXE)".to_owned())
}

// ---------------------------------------------------------------------------------------------
// Requests
// ---------------------------------------------------------------------------------------------

mod op {
    pub const INSTANTIATE: u8 = 1;
    pub const FREE: u8 = 2;
    pub const DEBUG_LOGGING: u8 = 3;
    pub const SETUP: u8 = 4;
    pub const ENTER_INIT: u8 = 5;
    pub const EXIT_INIT: u8 = 6;
    pub const TERMINATE: u8 = 7;
    pub const RESET: u8 = 8;
    pub const GET_REAL: u8 = 9;
    pub const GET_INTEGER: u8 = 10;
    pub const GET_BOOLEAN: u8 = 11;
    pub const GET_STRING: u8 = 12;
    pub const SET_REAL: u8 = 13;
    pub const SET_INTEGER: u8 = 14;
    pub const SET_BOOLEAN: u8 = 15;
    pub const SET_STRING: u8 = 16;
    pub const DO_STEP: u8 = 17;
    pub const STATUS: u8 = 18;
    pub const GET_STATE: u8 = 19;
    pub const SET_STATE: u8 = 20;
    pub const FREE_STATE: u8 = 21;
    pub const SERIALIZE: u8 = 22;
    pub const DESERIALIZE: u8 = 23;
}

/// Why a frame is not what the other side of the pipe sends: the request is refused (the
/// worker answers `fmi2Error`), the answer is not used.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FrameError {
    #[error(transparent)]
    Decode(#[from] fmi2::state::DecodeError),
    #[error("frame corrupt: {0}")]
    Corrupt(&'static str),
    #[error("the binary has no Co-Simulation functions")]
    NoCoSimulation,
}

fn put_u32s(w: &mut Writer, v: &[u32]) {
    w.u64(v.len() as u64);
    for &x in v {
        w.u32(x);
    }
}
fn get_u32s(r: &mut Reader<'_>) -> Result<Vec<u32>, FrameError> {
    let n = r.u64()? as usize;
    if n > r.remaining() / 4 {
        return Err(FrameError::Corrupt("length"));
    }
    (0..n).map(|_| Ok(r.u32()?)).collect()
}
fn put_i32s(w: &mut Writer, v: &[i32]) {
    w.u64(v.len() as u64);
    for &x in v {
        w.i32(x);
    }
}
fn get_i32s(r: &mut Reader<'_>) -> Result<Vec<i32>, FrameError> {
    let n = r.u64()? as usize;
    if n > r.remaining() / 4 {
        return Err(FrameError::Corrupt("length"));
    }
    (0..n).map(|_| Ok(r.i32()?)).collect()
}
fn put_strs(w: &mut Writer, v: &[String]) {
    w.u64(v.len() as u64);
    for s in v {
        w.str(s);
    }
}
fn get_strs(r: &mut Reader<'_>) -> Result<Vec<String>, FrameError> {
    let n = r.u64()? as usize;
    if n > r.remaining() / 8 {
        return Err(FrameError::Corrupt("length"));
    }
    (0..n).map(|_| Ok(r.str()?)).collect()
}

fn write_frame(out: &mut impl Write, bytes: &[u8]) -> std::io::Result<()> {
    let n = u32::try_from(bytes.len()).map_err(std::io::Error::other)?;
    out.write_all(&n.to_le_bytes())?;
    out.write_all(bytes)?;
    out.flush()
}

fn read_frame(input: &mut impl Read) -> std::io::Result<Vec<u8>> {
    let mut n = [0u8; 4];
    input.read_exact(&mut n)?;
    let mut buf = vec![0u8; u32::from_le_bytes(n) as usize];
    input.read_exact(&mut buf)?;
    Ok(buf)
}

// ---------------------------------------------------------------------------------------------
// The master's side: the component handle and the trampolines
// ---------------------------------------------------------------------------------------------

/// What the master holds for one isolated instance.
pub(crate) struct Remote {
    child: Child,
    to: ChildStdin,
    from: ChildStdout,
    timeout: Option<Duration>,
    /// Why the worker is gone, once it is.
    dead: Option<String>,
    name: CString,
    callbacks: fmi2CallbackFunctions,
    /// Strings handed out by `fmi2GetString`, alive until the next call.
    strings: Vec<CString>,
    /// Bytes of `fmi2SerializedFMUstateSize`, for the `fmi2SerializeFMUstate` that follows.
    serialized: HashMap<u64, Vec<u8>>,
}

impl Remote {
    /// Sends a request and returns the status and the answer's payload; replays the log.
    fn call(&mut self, what: &str, req: Writer) -> (c_int, Vec<u8>) {
        match self.exchange(&req.bytes) {
            Ok(answer) => {
                let mut r = Reader::new(&answer);
                let status = r.i32().unwrap_or(3);
                let payload = r.raw().map(<[u8]>::to_vec).unwrap_or_default();
                let n = r.u64().unwrap_or(0);
                for _ in 0..n.min(10_000) {
                    let (Ok(st), Ok(cat), Ok(msg)) = (r.i32(), r.str(), r.str()) else {
                        break;
                    };
                    self.log(st, &cat, &msg);
                }
                (status, payload)
            }
            Err(why) => {
                let msg = format!("{what}: {why}");
                if self.dead.is_none() {
                    self.log(fmi2Status::fmi2Fatal as c_int, "logStatusFatal", &msg);
                }
                self.dead = Some(why);
                (fmi2Status::fmi2Fatal as c_int, Vec::new())
            }
        }
    }

    fn exchange(&mut self, req: &[u8]) -> Result<Vec<u8>, String> {
        if let Some(d) = &self.dead {
            return Err(d.clone());
        }
        if write_frame(&mut self.to, req).is_err() {
            return Err(self.gone("while sending the call"));
        }
        if let Some(t) = self.timeout {
            let mut fd = libc::pollfd {
                fd: self.from.as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            let ms = c_int::try_from(t.as_millis()).unwrap_or(c_int::MAX);
            // SAFETY: one valid pollfd for the duration of the call.
            let ready = unsafe { libc::poll(&mut fd, 1, ms) };
            if ready == 0 {
                let _ = self.child.kill();
                let _ = self.child.wait();
                return Err(format!(
                    "the worker process did not answer within {} s (--fmu-timeout) and was killed",
                    t.as_secs_f64()
                ));
            }
        }
        read_frame(&mut self.from).map_err(|_| self.gone("before answering"))
    }

    /// The worker is gone: how it ended.
    fn gone(&mut self, when: &str) -> String {
        let how = match self.child.wait() {
            Ok(status) => match (
                status.code(),
                std::os::unix::process::ExitStatusExt::signal(&status),
            ) {
                (Some(code), _) => format!("exited with status {code}"),
                (None, Some(sig)) => format!("was killed by signal {sig} ({})", signal_name(sig)),
                _ => "ended".to_owned(),
            },
            Err(e) => format!("cannot be waited for ({e})"),
        };
        format!("the worker process of the FMU {how} {when}")
    }

    fn log(&self, status: c_int, category: &str, message: &str) {
        let Some(logger) = self.callbacks.logger else {
            return;
        };
        let (Ok(cat), Ok(msg)) = (
            CString::new(category),
            CString::new(message.replace('\0', " ")),
        ) else {
            return;
        };
        // SAFETY: the master's own logger with its own environment, and NUL-terminated strings
        // formatted as "%s".
        unsafe {
            logger(
                self.callbacks.componentEnvironment,
                self.name.as_ptr(),
                fmi2Status::from_raw(status),
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            );
        }
    }
}

fn signal_name(sig: c_int) -> &'static str {
    match sig {
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        _ => "signal",
    }
}

/// # Safety
/// `c` is a component made by [`t_instantiate`] and not yet freed.
unsafe fn remote<'a>(c: fmi2Component) -> Option<&'a mut Remote> {
    // SAFETY: as above; NULL is refused.
    unsafe { c.cast::<Remote>().as_mut() }
}

/// Runs a trampoline body, never unwinding into the caller.
fn guarded(f: impl FnOnce() -> c_int) -> c_int {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or(fmi2Status::fmi2Fatal as c_int)
}

/// A call that sends `fill`'s arguments and returns the status only.
unsafe fn simple(c: fmi2Component, what: &str, code: u8, fill: impl FnOnce(&mut Writer)) -> c_int {
    guarded(|| {
        // SAFETY: the trampoline's contract.
        let Some(r) = (unsafe { remote(c) }) else {
            return fmi2Status::fmi2Error as c_int;
        };
        let mut w = Writer::default();
        w.bytes.push(code);
        fill(&mut w);
        r.call(what, w).0
    })
}

unsafe extern "C" fn t_types_platform() -> *const c_char {
    c"default".as_ptr()
}
unsafe extern "C" fn t_version() -> *const c_char {
    c"2.0".as_ptr()
}

unsafe extern "C" fn t_instantiate(
    name: fmi2String,
    kind: c_int,
    guid: fmi2String,
    resources: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let text = |p: fmi2String| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the master passes NUL-terminated strings.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let Some(next) = NEXT.with(|n| n.borrow_mut().take()) else {
        return std::ptr::null_mut();
    };
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null, from the master.
    let callbacks = unsafe { *functions };
    let name_c = CString::new(text(name)).unwrap_or_default();
    let spawned = worker_exe().and_then(|exe| {
        let mut cmd = Command::new(exe);
        cmd.arg("__worker")
            .arg(&next.binary)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        if let Some(python) = crate::import::python::interpreter() {
            cmd.env(crate::import::python::WORKER_PYTHON, python);
        }
        cmd.spawn()
            .map_err(|e| format!("cannot start the worker process: {e}"))
    });
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => {
            let r = Remote::log_only(&callbacks, &name_c);
            r(&format!("fmi2Instantiate: {e}"));
            return std::ptr::null_mut();
        }
    };
    let (Some(to), Some(from)) = (child.stdin.take(), child.stdout.take()) else {
        let _ = child.kill();
        return std::ptr::null_mut();
    };
    let mut remote = Box::new(Remote {
        child,
        to,
        from,
        timeout: next.timeout,
        dead: None,
        name: name_c,
        callbacks,
        strings: Vec::new(),
        serialized: HashMap::new(),
    });
    let mut w = Writer::default();
    w.bytes.push(op::INSTANTIATE);
    w.str(&text(name));
    w.i32(kind);
    w.str(&text(guid));
    w.str(&text(resources));
    w.bool(visible != fmi2False);
    w.bool(logging_on != fmi2False);
    let (status, _) = remote.call("fmi2Instantiate", w);
    if status != 0 {
        if remote.dead.is_none() {
            let _ = write_frame(&mut remote.to, &[op::FREE]);
        }
        let _ = remote.child.kill();
        let _ = remote.child.wait();
        return std::ptr::null_mut();
    }
    Box::into_raw(remote).cast::<c_void>()
}

impl Remote {
    /// A logger for errors before a worker exists.
    fn log_only<'a>(cb: &'a fmi2CallbackFunctions, name: &'a CStr) -> impl Fn(&str) + 'a {
        move |msg: &str| {
            let (Some(logger), Ok(m)) = (cb.logger, CString::new(msg)) else {
                return;
            };
            // SAFETY: the master's logger, NUL-terminated strings, "%s".
            unsafe {
                logger(
                    cb.componentEnvironment,
                    name.as_ptr(),
                    fmi2Status::fmi2Error,
                    c"logStatusError".as_ptr(),
                    c"%s".as_ptr(),
                    m.as_ptr(),
                );
            }
        }
    }
}

unsafe extern "C" fn t_free(c: fmi2Component) {
    let _ = std::panic::catch_unwind(|| {
        if c.is_null() {
            return;
        }
        // SAFETY: made by `t_instantiate` with `Box::into_raw`, freed once.
        let mut r = unsafe { Box::from_raw(c.cast::<Remote>()) };
        if r.dead.is_none() {
            // A worker that dies in the FMU's fmi2FreeInstance is reported: the master's
            // results are whole (they are written before instances are freed), but the FMU
            // crashed.
            if let Err(why) = r.exchange(&[op::FREE]) {
                r.log(
                    fmi2Status::fmi2Error as c_int,
                    "logStatusError",
                    &format!("fmi2FreeInstance: {why}"),
                );
                return;
            }
        }
        let _ = r.child.kill();
        let _ = r.child.wait();
    });
}

unsafe extern "C" fn t_debug_logging(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    cats: *const fmi2String,
) -> c_int {
    let names: Vec<String> = (0..n)
        .map(|i| {
            // SAFETY: the master passes `n` NUL-terminated strings.
            unsafe { CStr::from_ptr(*cats.add(i)) }
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    // SAFETY: the trampoline's contract.
    unsafe {
        simple(c, "fmi2SetDebugLogging", op::DEBUG_LOGGING, |w| {
            w.bool(on != fmi2False);
            put_strs(w, &names);
        })
    }
}

unsafe extern "C" fn t_setup(
    c: fmi2Component,
    td: fmi2Boolean,
    tol: f64,
    start: f64,
    sd: fmi2Boolean,
    stop: f64,
) -> c_int {
    // SAFETY: the trampoline's contract.
    unsafe {
        simple(c, "fmi2SetupExperiment", op::SETUP, |w| {
            w.bool(td != fmi2False);
            w.f64(tol);
            w.f64(start);
            w.bool(sd != fmi2False);
            w.f64(stop);
        })
    }
}

macro_rules! no_arg {
    ($name:ident, $what:literal, $code:expr) => {
        unsafe extern "C" fn $name(c: fmi2Component) -> c_int {
            // SAFETY: the trampoline's contract.
            unsafe { simple(c, $what, $code, |_| {}) }
        }
    };
}
no_arg!(t_enter_init, "fmi2EnterInitializationMode", op::ENTER_INIT);
no_arg!(t_exit_init, "fmi2ExitInitializationMode", op::EXIT_INIT);
no_arg!(t_terminate, "fmi2Terminate", op::TERMINATE);
no_arg!(t_reset, "fmi2Reset", op::RESET);

/// # Safety
/// `vr` holds `n` value references (or `n == 0`).
unsafe fn refs(vr: *const fmi2ValueReference, n: usize) -> Vec<u32> {
    if n == 0 || vr.is_null() {
        return Vec::new();
    }
    // SAFETY: as above.
    unsafe { std::slice::from_raw_parts(vr, n) }.to_vec()
}

/// A getter: sends the references, hands the payload to `store`.
unsafe fn get(
    c: fmi2Component,
    what: &str,
    code: u8,
    vr: *const fmi2ValueReference,
    n: usize,
    store: impl FnOnce(&mut Remote, &mut Reader<'_>) -> Result<(), FrameError>,
) -> c_int {
    guarded(|| {
        // SAFETY: the trampoline's contract.
        let Some(r) = (unsafe { remote(c) }) else {
            return fmi2Status::fmi2Error as c_int;
        };
        let mut w = Writer::default();
        w.bytes.push(code);
        // SAFETY: the master passes `n` references.
        put_u32s(&mut w, &unsafe { refs(vr, n) });
        let (status, payload) = r.call(what, w);
        if status <= 2 {
            let mut rd = Reader::new(&payload);
            if store(r, &mut rd).is_err() {
                return fmi2Status::fmi2Error as c_int;
            }
        }
        status
    })
}

/// A getter of numbers: the values come back in the payload, read by `$read`.
macro_rules! numeric_get {
    ($name:ident, $ty:ty, $what:literal, $code:expr, $read:expr) => {
        unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            out: *mut $ty,
        ) -> c_int {
            // SAFETY: the master passes room for `n` values.
            unsafe {
                get(c, $what, $code, vr, n, |_, rd| {
                    let v: Vec<$ty> = $read(rd)?;
                    if v.len() == n && n > 0 {
                        std::slice::from_raw_parts_mut(out, n).copy_from_slice(&v);
                    }
                    Ok(())
                })
            }
        }
    };
}
numeric_get!(t_get_real, f64, "fmi2GetReal", op::GET_REAL, Reader::f64s);
numeric_get!(
    t_get_integer,
    fmi2Integer,
    "fmi2GetInteger",
    op::GET_INTEGER,
    get_i32s
);
numeric_get!(
    t_get_boolean,
    fmi2Boolean,
    "fmi2GetBoolean",
    op::GET_BOOLEAN,
    get_i32s
);

unsafe extern "C" fn t_get_string(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    out: *mut fmi2String,
) -> c_int {
    // SAFETY: the master passes room for `n` values.
    unsafe {
        get(c, "fmi2GetString", op::GET_STRING, vr, n, |r, rd| {
            let v = get_strs(rd)?;
            if v.len() == n {
                r.strings = v
                    .into_iter()
                    .map(|s| CString::new(s).unwrap_or_default())
                    .collect();
                for (i, s) in r.strings.iter().enumerate() {
                    *out.add(i) = s.as_ptr();
                }
            }
            Ok(())
        })
    }
}

/// `n` values at `v` (none when `n` is 0).
///
/// # Safety
/// `v` points to `n` values when `n > 0`.
unsafe fn values<T: Copy>(v: *const T, n: usize) -> Vec<T> {
    if n == 0 || v.is_null() {
        Vec::new()
    } else {
        // SAFETY: as above.
        unsafe { std::slice::from_raw_parts(v, n) }.to_vec()
    }
}

/// A setter of numbers: references and values go in the request, written by `$put`.
macro_rules! numeric_set {
    ($name:ident, $ty:ty, $what:literal, $code:expr, $put:expr) => {
        unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *const $ty,
        ) -> c_int {
            // SAFETY: the master passes `n` references and values.
            unsafe {
                let (refs, vals) = (refs(vr, n), values(v, n));
                simple(c, $what, $code, |w| {
                    put_u32s(w, &refs);
                    $put(w, &vals);
                })
            }
        }
    };
}
numeric_set!(t_set_real, f64, "fmi2SetReal", op::SET_REAL, Writer::f64s);
numeric_set!(
    t_set_integer,
    fmi2Integer,
    "fmi2SetInteger",
    op::SET_INTEGER,
    put_i32s
);
numeric_set!(
    t_set_boolean,
    fmi2Boolean,
    "fmi2SetBoolean",
    op::SET_BOOLEAN,
    put_i32s
);

unsafe extern "C" fn t_set_string(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    v: *const fmi2String,
) -> c_int {
    // SAFETY: the master passes `n` references and NUL-terminated strings.
    unsafe {
        let refs = refs(vr, n);
        let vals: Vec<String> = (0..n)
            .map(|i| CStr::from_ptr(*v.add(i)).to_string_lossy().into_owned())
            .collect();
        simple(c, "fmi2SetString", op::SET_STRING, |w| {
            put_u32s(w, &refs);
            put_strs(w, &vals);
        })
    }
}

unsafe extern "C" fn t_do_step(c: fmi2Component, t: f64, h: f64, nsp: fmi2Boolean) -> c_int {
    // SAFETY: the trampoline's contract.
    unsafe {
        simple(c, "fmi2DoStep", op::DO_STEP, |w| {
            w.f64(t);
            w.f64(h);
            w.bool(nsp != fmi2False);
        })
    }
}

/// The status getters: `which` 0 status, 1 real, 2 integer, 3 boolean, 4 string.
unsafe fn status(c: fmi2Component, which: u8, kind: c_int, out: *mut c_void) -> c_int {
    guarded(|| {
        // SAFETY: the trampoline's contract.
        let Some(r) = (unsafe { remote(c) }) else {
            return fmi2Status::fmi2Error as c_int;
        };
        let mut w = Writer::default();
        w.bytes.push(op::STATUS);
        w.u32(u32::from(which));
        w.i32(kind);
        let (st, payload) = r.call("fmi2Get*Status", w);
        if st == 0 && !out.is_null() {
            let mut rd = Reader::new(&payload);
            // SAFETY: the master passes a pointer of the getter's type.
            unsafe {
                match which {
                    1 => *out.cast::<f64>() = rd.f64().unwrap_or(f64::NAN),
                    4 => {
                        r.strings =
                            vec![CString::new(rd.str().unwrap_or_default()).unwrap_or_default()];
                        *out.cast::<fmi2String>() = r.strings[0].as_ptr();
                    }
                    _ => *out.cast::<c_int>() = rd.i32().unwrap_or(0),
                }
            }
        }
        st
    })
}
unsafe extern "C" fn t_status(c: fmi2Component, k: c_int, v: *mut c_int) -> c_int {
    // SAFETY: forwarded.
    unsafe { status(c, 0, k, v.cast()) }
}
unsafe extern "C" fn t_real_status(c: fmi2Component, k: c_int, v: *mut f64) -> c_int {
    // SAFETY: forwarded.
    unsafe { status(c, 1, k, v.cast()) }
}
unsafe extern "C" fn t_integer_status(c: fmi2Component, k: c_int, v: *mut fmi2Integer) -> c_int {
    // SAFETY: forwarded.
    unsafe { status(c, 2, k, v.cast()) }
}
unsafe extern "C" fn t_boolean_status(c: fmi2Component, k: c_int, v: *mut fmi2Boolean) -> c_int {
    // SAFETY: forwarded.
    unsafe { status(c, 3, k, v.cast()) }
}
unsafe extern "C" fn t_string_status(c: fmi2Component, k: c_int, v: *mut fmi2String) -> c_int {
    // SAFETY: forwarded.
    unsafe { status(c, 4, k, v.cast()) }
}

/// States are numbered by the worker; the handle is the number (never 0).
unsafe extern "C" fn t_get_state(c: fmi2Component, s: *mut fmi2FMUstate) -> c_int {
    guarded(|| {
        // SAFETY: the trampoline's contract.
        let (Some(r), false) = ((unsafe { remote(c) }), s.is_null()) else {
            return fmi2Status::fmi2Error as c_int;
        };
        let mut w = Writer::default();
        w.bytes.push(op::GET_STATE);
        // SAFETY: a valid slot.
        w.u64(unsafe { *s } as u64);
        let (st, payload) = r.call("fmi2GetFMUstate", w);
        if st == 0 {
            let id = Reader::new(&payload).u64().unwrap_or(0);
            // SAFETY: a valid slot.
            unsafe { *s = id as usize as fmi2FMUstate };
        }
        st
    })
}
unsafe extern "C" fn t_set_state(c: fmi2Component, s: fmi2FMUstate) -> c_int {
    // SAFETY: the trampoline's contract.
    unsafe { simple(c, "fmi2SetFMUstate", op::SET_STATE, |w| w.u64(s as u64)) }
}
unsafe extern "C" fn t_free_state(c: fmi2Component, s: *mut fmi2FMUstate) -> c_int {
    if s.is_null() {
        return fmi2Status::fmi2Error as c_int;
    }
    // SAFETY: a valid slot.
    let id = unsafe { *s } as u64;
    // SAFETY: the trampoline's contract.
    let st = unsafe { simple(c, "fmi2FreeFMUstate", op::FREE_STATE, |w| w.u64(id)) };
    if st == 0 {
        // SAFETY: a valid slot.
        unsafe { *s = std::ptr::null_mut() };
    }
    st
}
unsafe extern "C" fn t_state_size(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> c_int {
    guarded(|| {
        // SAFETY: the trampoline's contract.
        let (Some(r), false) = ((unsafe { remote(c) }), size.is_null()) else {
            return fmi2Status::fmi2Error as c_int;
        };
        let mut w = Writer::default();
        w.bytes.push(op::SERIALIZE);
        w.u64(s as u64);
        let (st, payload) = r.call("fmi2SerializedFMUstateSize", w);
        if st == 0 {
            let bytes = Reader::new(&payload)
                .raw()
                .map(<[u8]>::to_vec)
                .unwrap_or_default();
            // SAFETY: a valid out pointer.
            unsafe { *size = bytes.len() };
            r.serialized.insert(s as u64, bytes);
        }
        st
    })
}
unsafe extern "C" fn t_serialize(
    c: fmi2Component,
    s: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> c_int {
    guarded(|| {
        // SAFETY: the trampoline's contract.
        let Some(r) = (unsafe { remote(c) }) else {
            return fmi2Status::fmi2Error as c_int;
        };
        match r.serialized.remove(&(s as u64)) {
            Some(bytes) if bytes.len() == size && !buf.is_null() => {
                // SAFETY: room for `size` bytes.
                unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), size) };
                0
            }
            _ => fmi2Status::fmi2Error as c_int,
        }
    })
}
unsafe extern "C" fn t_deserialize(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    s: *mut fmi2FMUstate,
) -> c_int {
    guarded(|| {
        // SAFETY: the trampoline's contract.
        let (Some(r), false) = ((unsafe { remote(c) }), s.is_null() || buf.is_null()) else {
            return fmi2Status::fmi2Error as c_int;
        };
        // SAFETY: `size` bytes at `buf`.
        let bytes = unsafe { std::slice::from_raw_parts(buf.cast::<u8>(), size) };
        let mut w = Writer::default();
        w.bytes.push(op::DESERIALIZE);
        w.raw(bytes);
        let (st, payload) = r.call("fmi2DeSerializeFMUstate", w);
        if st == 0 {
            let id = Reader::new(&payload).u64().unwrap_or(0);
            // SAFETY: a valid slot.
            unsafe { *s = id as usize as fmi2FMUstate };
        }
        st
    })
}

unsafe extern "C" fn t_unsupported7(
    _: fmi2Component,
    _: *const fmi2ValueReference,
    _: usize,
    _: *const fmi2ValueReference,
    _: usize,
    _: *const f64,
    _: *mut f64,
) -> c_int {
    fmi2Status::fmi2Error as c_int
}
unsafe extern "C" fn t_unsupported5(
    _: fmi2Component,
    _: *const fmi2ValueReference,
    _: usize,
    _: *const fmi2Integer,
    _: *const f64,
) -> c_int {
    fmi2Status::fmi2Error as c_int
}
unsafe extern "C" fn t_unsupported5m(
    _: fmi2Component,
    _: *const fmi2ValueReference,
    _: usize,
    _: *const fmi2Integer,
    _: *mut f64,
) -> c_int {
    fmi2Status::fmi2Error as c_int
}
unsafe extern "C" fn t_cancel(_: fmi2Component) -> c_int {
    fmi2Status::fmi2Error as c_int
}

/// The isolated stand-in for the FMU binary at `binary` (Co-Simulation functions only;
/// directional and input/output derivatives are not forwarded).
pub(crate) fn library() -> Library {
    Library::from_functions(
        Functions {
            get_types_platform: t_types_platform,
            get_version: t_version,
            set_debug_logging: t_debug_logging,
            instantiate: t_instantiate,
            free_instance: t_free,
            setup_experiment: t_setup,
            enter_initialization_mode: t_enter_init,
            exit_initialization_mode: t_exit_init,
            terminate: t_terminate,
            reset: t_reset,
            get_real: t_get_real,
            get_integer: t_get_integer,
            get_boolean: t_get_boolean,
            get_string: t_get_string,
            set_real: t_set_real,
            set_integer: t_set_integer,
            set_boolean: t_set_boolean,
            set_string: t_set_string,
            get_fmu_state: t_get_state,
            set_fmu_state: t_set_state,
            free_fmu_state: t_free_state,
            serialized_fmu_state_size: t_state_size,
            serialize_fmu_state: t_serialize,
            deserialize_fmu_state: t_deserialize,
            get_directional_derivative: t_unsupported7,
        },
        CsFunctions {
            set_real_input_derivatives: t_unsupported5,
            get_real_output_derivatives: t_unsupported5m,
            do_step: t_do_step,
            cancel_step: t_cancel,
            get_status: t_status,
            get_real_status: t_real_status,
            get_integer_status: t_integer_status,
            get_boolean_status: t_boolean_status,
            get_string_status: t_string_status,
        },
    )
}
