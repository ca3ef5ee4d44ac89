//! The Python runtime for FMUs built with `pythonfmu`.
//!
//! Their binaries embed CPython but do not link `libpython`: they expect the host process to
//! provide its symbols (fmpy runs inside Python; a C++ or Rust master does not). Before loading
//! such a binary the master loads the `libpython` of an interpreter — `python3` on `PATH`, or
//! the one [`set_interpreter`] names (`uris run --python`) — with global symbols, and puts that
//! interpreter's `sys.path` on `PYTHONPATH`, so that the embedded interpreter finds the same
//! packages (`pythonfmu` itself among them) as the interpreter does, a virtual environment's
//! included. It is done once per process; the library stays loaded (CPython cannot be unloaded).
//!
//! The master also *initializes* that interpreter itself, at once, and never finalizes it.
//! pythonfmu's binary initializes CPython at its first `fmi2Instantiate` only when
//! `Py_IsInitialized()` is false, and only then finalizes it (`Py_Finalize`, on its own thread)
//! when the library is unloaded — at the latest by its destructor at process exit. Extension
//! modules such as numpy's and scipy's do not survive the finalization of an embedded
//! interpreter (a known limitation of both), so a model that imports them wrote its results
//! and then died with SIGSEGV at exit. An interpreter that is already initialized when the FMU
//! is loaded is one pythonfmu leaves alone (`initialize` below says why this way).

use std::os::raw::{c_int, c_void};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

use libloading::os::unix::{Library as Dl, RTLD_GLOBAL, RTLD_NOW};

use super::library::{Library, LoadError};

static INTERPRETER: Mutex<Option<PathBuf>> = Mutex::new(None);
static LOADED: OnceLock<Result<String, String>> = OnceLock::new();

/// Use `python` instead of `python3` on `PATH` (before the first Python FMU is loaded).
pub fn set_interpreter(python: &Path) {
    if let Ok(mut g) = INTERPRETER.lock() {
        *g = Some(python.to_owned());
    }
}

/// The variable by which the master hands the interpreter [`set_interpreter`] named to its
/// `--isolate` workers, so that a worker loads the same runtime as the master (and not
/// `python3` on `PATH`, perhaps another version, with the master's `PYTHONPATH`).
pub(crate) const WORKER_PYTHON: &str = "URIS_WORKER_PYTHON";

/// The interpreter [`set_interpreter`] named, if any.
pub(crate) fn interpreter() -> Option<PathBuf> {
    INTERPRETER.lock().ok().and_then(|g| g.clone())
}

/// Whether a modelDescription's `generationTool` says pythonfmu made the FMU.
#[must_use]
pub fn made_by_pythonfmu(generation_tool: &str) -> bool {
    generation_tool.to_ascii_lowercase().contains("pythonfmu")
}

/// Whether a loader message says the binary wants the Python runtime.
#[must_use]
pub fn wants_python(load_error: &str) -> bool {
    load_error.contains("undefined symbol: Py") || load_error.contains("undefined symbol: _Py")
}

/// Loads the FMU binary `so`, with the Python runtime loaded first when `made_by_pythonfmu`,
/// or loaded and retried when the loader reports missing Python symbols. A load error that
/// still wants Python says why the runtime could not be loaded.
pub(crate) fn open_library(so: &Path, made_by_pythonfmu: bool) -> Result<Library, LoadError> {
    let mut python_error = None;
    if made_by_pythonfmu {
        python_error = ensure_loaded().err();
    }
    let mut loaded = Library::open(so);
    if let Err(LoadError::Open(reason)) = &loaded {
        if wants_python(reason) && python_error.is_none() {
            match ensure_loaded() {
                Ok(_) => loaded = Library::open(so),
                Err(e) => python_error = Some(e),
            }
        }
    }
    loaded.map_err(|e| match e {
        LoadError::Open(mut reason) if wants_python(&reason) => {
            reason.push_str(&format!(
                " (the binary needs the Python runtime, as pythonfmu's do; loading it failed: \
                 {})",
                python_error.as_deref().unwrap_or("no interpreter found")
            ));
            LoadError::Open(reason)
        }
        other => other,
    })
}

const QUERY: &str = "import json, sys, sysconfig; print(json.dumps({\
    'libdir': sysconfig.get_config_var('LIBDIR'), \
    'names': [sysconfig.get_config_var(k) for k in ('INSTSONAME', 'LDLIBRARY')], \
    'path': [p for p in sys.path if p], \
    'version': sys.version.split()[0]}))";

/// Loads the Python runtime once; `Ok(description)` or why it could not be loaded.
pub fn ensure_loaded() -> Result<String, String> {
    LOADED.get_or_init(load).clone()
}

fn load() -> Result<String, String> {
    let python = INTERPRETER
        .lock()
        .ok()
        .and_then(|g| g.clone())
        .unwrap_or_else(|| PathBuf::from("python3"));
    let out = Command::new(&python)
        .args(["-c", QUERY])
        .output()
        .map_err(|e| format!("cannot run {}: {e} (give --python)", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} failed: {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let info: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("{} printed no runtime description: {e}", python.display()))?;
    let libdir = PathBuf::from(info["libdir"].as_str().unwrap_or_default());
    let names: Vec<&str> = info["names"]
        .as_array()
        .map(|a| a.iter().filter_map(serde_json::Value::as_str).collect())
        .unwrap_or_default();
    let lib = names
        .iter()
        .map(|n| libdir.join(n))
        .find(|p| p.is_file() && p.extension().is_some_and(|e| e != "a"))
        .ok_or_else(|| {
            format!(
                "{} has no shared libpython in {} (a Python built without --enable-shared cannot \
                 host a pythonfmu FMU)",
                python.display(),
                libdir.display()
            )
        })?;
    let paths: Vec<String> = info["path"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(serde_json::Value::as_str)
                .filter(|p| Path::new(p).exists())
                .map(str::to_owned)
                .collect()
        })
        .unwrap_or_default();
    // SAFETY: loading the interpreter's own shared library runs its initializers only.
    let dl = unsafe { Dl::open(Some(&lib), RTLD_NOW | RTLD_GLOBAL) }
        .map_err(|e| format!("cannot load {}: {e}", lib.display()))?;
    let mut joined: Vec<String> = std::env::var("PYTHONPATH")
        .ok()
        .filter(|s| !s.is_empty())
        .into_iter()
        .collect();
    joined.extend(paths);
    // Read by `Py_InitializeEx` below. Set before any FMU of the run is loaded or stepped
    // (FMUs are opened before the episode threads start).
    std::env::set_var("PYTHONPATH", joined.join(":"));
    initialize(&dl).map_err(|e| format!("{}: {e}", lib.display()))?;
    // CPython cannot be unloaded: keep it for the life of the process.
    std::mem::forget(dl);
    Ok(format!(
        "Python {} ({})",
        info["version"].as_str().unwrap_or("?"),
        lib.display()
    ))
}

/// Initializes the interpreter of the loaded `libpython` unless it already is, then releases
/// the GIL.
///
/// Why the master owns the interpreter: pythonfmu (0.7.0, and the releases with a `PyState`
/// before it) initializes CPython at its first `fmi2Instantiate` when `Py_IsInitialized()` is
/// false, and then finalizes it from its library destructor (at `dlclose`, or at `exit()` for a
/// library still loaded). numpy's and scipy's extension modules crash in `Py_FinalizeEx`, so a
/// run whose results were whole ended with SIGSEGV, in the worker of `--isolate` as well.
/// With the interpreter initialized here, before the FMU's library is loaded, pythonfmu sees
/// `Py_IsInitialized()` true and neither initializes nor finalizes it; nothing here finalizes
/// it either: the process ends with the interpreter alive, and the OS reclaims it. The alternatives are weaker: keeping the FMU's
/// library loaded does not help (its destructor still runs at `exit()`), and leaving with
/// `_exit` would skip the master's own exit path (flushing, the exit guard) for every FMU.
///
/// `Py_InitializeEx(0)` installs no Python signal handlers (pythonfmu's `Py_Initialize()`
/// did), so Ctrl-C still stops the master. The GIL is released at once (`PyEval_SaveThread`):
/// pythonfmu takes it with `PyGILState_Ensure` in every call, from whichever thread the master
/// calls it on (episodes run on threads of their own). The main thread's saved state is never
/// restored: it lives as long as the interpreter, that is, the process.
fn initialize(dl: &Dl) -> Result<(), String> {
    type IsInitialized = unsafe extern "C" fn() -> c_int;
    type InitializeEx = unsafe extern "C" fn(c_int);
    type SaveThread = unsafe extern "C" fn() -> *mut c_void;
    // SAFETY: symbols of CPython's stable C API, with these signatures since Python 3.2; the
    // copies do not outlive the library, which is never unloaded.
    let (is_initialized, initialize_ex, save_thread) = unsafe {
        (
            symbol::<IsInitialized>(dl, "Py_IsInitialized")?,
            symbol::<InitializeEx>(dl, "Py_InitializeEx")?,
            symbol::<SaveThread>(dl, "PyEval_SaveThread")?,
        )
    };
    // SAFETY: called once per process (`LOADED`), before any FMU of this runtime is loaded, on
    // the thread that holds the GIL after `Py_InitializeEx` and releases it; an interpreter
    // that is already initialized (a host that embeds one) is left as it is.
    unsafe {
        if is_initialized() != 0 {
            return Ok(());
        }
        initialize_ex(0);
        if is_initialized() == 0 {
            return Err("Py_InitializeEx did not initialize the interpreter".into());
        }
        let _main_thread = save_thread();
    }
    Ok(())
}

/// The function `name` of `dl`, copied out of its `Symbol`.
///
/// # Safety
/// `T` must be the symbol's true type, and the copy must not be used after `dl` is unloaded.
unsafe fn symbol<T: Copy>(dl: &Dl, name: &str) -> Result<T, String> {
    let mut c = name.as_bytes().to_vec();
    c.push(0);
    // SAFETY: as the caller promises.
    unsafe { dl.get::<T>(&c) }
        .map(|s| *s)
        .map_err(|e| format!("no {name}: {e}"))
}
