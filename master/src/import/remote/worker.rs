//! The worker's side of `--isolate`: `uris __worker <binary>` loads the FMU binary and serves
//! one instance over the pipe to the master.

use std::collections::HashMap;
use std::ffi::{CStr, CString};
use std::os::raw::c_int;
use std::path::Path;

use fmi2::state::{Reader, Writer};
use fmi2::types::*;

use super::{
    get_i32s, get_strs, get_u32s, op, put_i32s, put_strs, read_frame, write_frame, FrameError,
};
use crate::import::library::{CsFunctions, Functions, LoadError};
use crate::import::logger::{uris_fmi2_logger, LogEnv};

/// `uris __worker <binary>`: loads the FMU binary and serves one instance until freed or until
/// the master goes away. Returns the process exit code.
pub fn serve(binary: &Path) -> i32 {
    // The pipe to the master is our stdout; the FMU's own prints go to stderr.
    // SAFETY: plain descriptor operations on this process's standard streams.
    let proto = unsafe {
        let fd = libc::dup(1);
        libc::dup2(2, 1);
        fd
    };
    if proto < 0 {
        return 2;
    }
    // SAFETY: `proto` is a fresh descriptor owned from here on.
    let mut out = unsafe { <std::fs::File as std::os::fd::FromRawFd>::from_raw_fd(proto) };
    let mut input = std::io::stdin().lock();
    // The interpreter the master was told to use (`--python`), for a pythonfmu FMU.
    if let Some(python) = std::env::var_os(crate::import::python::WORKER_PYTHON) {
        crate::import::python::set_interpreter(Path::new(&python));
    }
    let lib = match crate::import::python::open_library(binary, false) {
        Ok(l) => l,
        Err(e) => {
            let why = match e {
                LoadError::Open(m) => m,
                LoadError::MissingSymbol(s) => format!("missing symbol {s}"),
            };
            eprintln!("uris worker: cannot load {}: {why}", binary.display());
            return 2;
        }
    };
    let log = LogEnv::collecting("worker");
    let mut w = Worker {
        f: &lib.functions,
        cs: lib.cs_functions.as_ref(),
        c: std::ptr::null_mut(),
        callbacks: fmi2CallbackFunctions {
            logger: Some(uris_fmi2_logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::from_ref::<LogEnv>(&log).cast_mut().cast(),
        },
        states: HashMap::new(),
        next_state: 0,
    };
    while let Ok(frame) = read_frame(&mut input) {
        let Some((&code, rest)) = frame.split_first() else {
            break;
        };
        let mut r = Reader::new(rest);
        let mut payload = Writer::default();
        // SAFETY: the worker's FMU, called as the master asked.
        let status = unsafe { w.one(code, &mut r, &mut payload) }.unwrap_or(3);
        let mut answer = Writer::default();
        answer.i32(status);
        answer.raw(&payload.bytes);
        let logs: Vec<(i32, String, String)> = log
            .collected
            .as_ref()
            .and_then(|m| m.lock().ok().map(|mut g| std::mem::take(&mut *g)))
            .unwrap_or_default();
        answer.u64(logs.len() as u64);
        for (st, cat, msg) in logs {
            answer.i32(st);
            answer.str(&cat);
            answer.str(&msg);
        }
        if write_frame(&mut out, &answer.bytes).is_err() || code == op::FREE {
            break;
        }
    }
    0
}

/// The worker's FMU instance and its saved states.
struct Worker<'a> {
    f: &'a Functions,
    cs: Option<&'a CsFunctions>,
    c: fmi2Component,
    callbacks: fmi2CallbackFunctions,
    states: HashMap<u64, fmi2FMUstate>,
    next_state: u64,
}

fn c_string(s: &str) -> Result<CString, FrameError> {
    CString::new(s).map_err(|_| FrameError::Corrupt("NUL in a string"))
}

impl Worker<'_> {
    fn new_state(&mut self, s: fmi2FMUstate, out: &mut Writer) {
        self.next_state += 1;
        self.states.insert(self.next_state, s);
        out.u64(self.next_state);
    }

    /// Executes one request.
    ///
    /// # Safety
    /// The FMU's functions are called with its live component (after INSTANTIATE) and buffers
    /// of the sizes given, as the standard requires.
    #[allow(clippy::too_many_lines)]
    unsafe fn one(
        &mut self,
        code: u8,
        r: &mut Reader<'_>,
        out: &mut Writer,
    ) -> Result<c_int, FrameError> {
        let (f, c) = (self.f, self.c);
        let cs_table = self.cs;
        let cs = || cs_table.ok_or(FrameError::NoCoSimulation);
        // SAFETY (whole body): see the function's contract.
        Ok(unsafe {
            match code {
                op::INSTANTIATE => {
                    let (name, kind) = (c_string(&r.str()?)?, r.i32()?);
                    let (guid, res) = (c_string(&r.str()?)?, c_string(&r.str()?)?);
                    let (visible, logging) = (r.bool()?, r.bool()?);
                    self.c = (f.instantiate)(
                        name.as_ptr(),
                        kind,
                        guid.as_ptr(),
                        res.as_ptr(),
                        &self.callbacks,
                        c_int::from(visible),
                        c_int::from(logging),
                    );
                    if self.c.is_null() {
                        3
                    } else {
                        0
                    }
                }
                op::FREE => {
                    if !c.is_null() {
                        (f.free_instance)(c);
                    }
                    self.c = std::ptr::null_mut();
                    0
                }
                op::DEBUG_LOGGING => {
                    let on = r.bool()?;
                    let names: Vec<CString> = get_strs(r)?
                        .iter()
                        .map(|s| c_string(s))
                        .collect::<Result<_, _>>()?;
                    let ptrs: Vec<fmi2String> = names.iter().map(|n| n.as_ptr()).collect();
                    (f.set_debug_logging)(c, c_int::from(on), ptrs.len(), ptrs.as_ptr())
                }
                op::SETUP => {
                    let (td, tol, start) = (r.bool()?, r.f64()?, r.f64()?);
                    let (sd, stop) = (r.bool()?, r.f64()?);
                    (f.setup_experiment)(c, c_int::from(td), tol, start, c_int::from(sd), stop)
                }
                op::ENTER_INIT => (f.enter_initialization_mode)(c),
                op::EXIT_INIT => (f.exit_initialization_mode)(c),
                op::TERMINATE => (f.terminate)(c),
                op::RESET => (f.reset)(c),
                op::GET_REAL => {
                    let vrs = get_u32s(r)?;
                    let mut v = vec![0.0; vrs.len()];
                    let st = (f.get_real)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr());
                    out.f64s(&v);
                    st
                }
                op::GET_INTEGER | op::GET_BOOLEAN => {
                    let vrs = get_u32s(r)?;
                    let mut v = vec![0; vrs.len()];
                    let get = if code == op::GET_INTEGER {
                        f.get_integer
                    } else {
                        f.get_boolean
                    };
                    let st = get(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr());
                    put_i32s(out, &v);
                    st
                }
                op::GET_STRING => {
                    let vrs = get_u32s(r)?;
                    let mut v: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
                    let st = (f.get_string)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr());
                    let texts: Vec<String> = v
                        .iter()
                        .map(|&p| {
                            if p.is_null() {
                                String::new()
                            } else {
                                CStr::from_ptr(p).to_string_lossy().into_owned()
                            }
                        })
                        .collect();
                    put_strs(out, &texts);
                    st
                }
                op::SET_REAL => {
                    let (vrs, v) = (get_u32s(r)?, r.f64s()?);
                    (f.set_real)(c, vrs.as_ptr(), vrs.len().min(v.len()), v.as_ptr())
                }
                op::SET_INTEGER | op::SET_BOOLEAN => {
                    let (vrs, v) = (get_u32s(r)?, get_i32s(r)?);
                    let set = if code == op::SET_INTEGER {
                        f.set_integer
                    } else {
                        f.set_boolean
                    };
                    set(c, vrs.as_ptr(), vrs.len().min(v.len()), v.as_ptr())
                }
                op::SET_STRING => {
                    let vrs = get_u32s(r)?;
                    let texts: Vec<CString> = get_strs(r)?
                        .iter()
                        .map(|s| c_string(s))
                        .collect::<Result<_, _>>()?;
                    let ptrs: Vec<fmi2String> = texts.iter().map(|t| t.as_ptr()).collect();
                    (f.set_string)(c, vrs.as_ptr(), vrs.len().min(ptrs.len()), ptrs.as_ptr())
                }
                op::DO_STEP => {
                    let (t, h, nsp) = (r.f64()?, r.f64()?, r.bool()?);
                    (cs()?.do_step)(c, t, h, c_int::from(nsp))
                }
                op::STATUS => {
                    let (which, kind) = (r.u32()?, r.i32()?);
                    match which {
                        1 => {
                            let mut v = f64::NAN;
                            let st = (cs()?.get_real_status)(c, kind, &mut v);
                            out.f64(v);
                            st
                        }
                        4 => {
                            let mut v: fmi2String = std::ptr::null();
                            let st = (cs()?.get_string_status)(c, kind, &mut v);
                            out.str(&if v.is_null() {
                                String::new()
                            } else {
                                CStr::from_ptr(v).to_string_lossy().into_owned()
                            });
                            st
                        }
                        _ => {
                            let mut v: c_int = 0;
                            let st = match which {
                                0 => (cs()?.get_status)(c, kind, &mut v),
                                2 => (cs()?.get_integer_status)(c, kind, &mut v),
                                _ => (cs()?.get_boolean_status)(c, kind, &mut v),
                            };
                            out.i32(v);
                            st
                        }
                    }
                }
                op::GET_STATE => {
                    let id = r.u64()?;
                    let mut s = self
                        .states
                        .get(&id)
                        .copied()
                        .unwrap_or(std::ptr::null_mut());
                    let st = (f.get_fmu_state)(c, &mut s);
                    if st == 0 {
                        if self.states.contains_key(&id) {
                            out.u64(id);
                        } else {
                            self.new_state(s, out);
                        }
                    }
                    st
                }
                op::SET_STATE => match self.states.get(&r.u64()?) {
                    Some(&s) => (f.set_fmu_state)(c, s),
                    None => 3,
                },
                op::FREE_STATE => match self.states.remove(&r.u64()?) {
                    Some(mut s) => (f.free_fmu_state)(c, &mut s),
                    None => 3,
                },
                op::SERIALIZE => match self.states.get(&r.u64()?) {
                    Some(&s) => {
                        let mut size = 0usize;
                        let st = (f.serialized_fmu_state_size)(c, s, &mut size);
                        if st != 0 {
                            return Ok(st);
                        }
                        let mut buf = vec![0u8; size];
                        let st = (f.serialize_fmu_state)(c, s, buf.as_mut_ptr().cast(), size);
                        out.raw(&buf);
                        st
                    }
                    None => 3,
                },
                op::DESERIALIZE => {
                    let bytes = r.raw()?;
                    let mut s: fmi2FMUstate = std::ptr::null_mut();
                    let st =
                        (f.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut s);
                    if st == 0 {
                        self.new_state(s, out);
                    }
                    st
                }
                _ => 3,
            }
        })
    }
}
