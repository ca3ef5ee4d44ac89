//! Importing FMI 2.0 FMUs: [`Fmu`] (archive + model description + loaded binary, shared by its
//! instances) and [`Instance`] (one component, freed on drop). A Model Exchange instance is
//! wrapped as Co-Simulation: its `do_step` integrates with the master's solver ([`me`]).

pub mod archive;
mod error;
mod library;
pub mod logger;
pub mod me;
pub mod model_description;
pub mod python;
pub mod remote;
pub mod uri;

use std::ffi::{CStr, CString};
use std::fmt;
use std::io::Write;
use std::os::raw::c_int;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2::types::*;
use tempfile::TempDir;

use crate::integrator::SolverConfig;
pub use error::{ImportError, InterfaceError};
use library::LoadError;
pub use library::{CsFunctions, Functions, Library, MeFunctions};
use logger::{uris_fmi2_logger, LogEnv};
pub use logger::{FmuLogSink, FmuMessage, Verbosity};
pub use model_description::{CoSimulation, ModelDescription, ScalarVariable};

/// A non-error status of an FMI call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Pending,
}

/// The failing statuses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorStatus {
    Discard,
    Error,
    Fatal,
}

impl fmt::Display for ErrorStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Discard => "fmi2Discard",
            Self::Error => "fmi2Error",
            Self::Fatal => "fmi2Fatal",
        })
    }
}

/// A failed FMI call: which instance, which function, at what simulation time, and the last
/// error message the FMU logged, if any.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{instance}: {call} returned {status} at t = {time}{}", detail(.message))]
pub struct FmiError {
    pub status: ErrorStatus,
    pub call: &'static str,
    pub instance: String,
    pub time: f64,
    pub message: Option<String>,
}

fn detail(m: &Option<String>) -> String {
    m.as_ref().map(|m| format!(" ({m})")).unwrap_or_default()
}

pub type FmiResult<T = Status> = Result<T, FmiError>;

/// An opened FMU: extracted files (deleted on drop), its model description, its loaded binary.
pub struct Fmu {
    path: PathBuf,
    dir: TempDir,
    md: ModelDescription,
    /// The Co-Simulation binary, or the Model Exchange one for an FMU without Co-Simulation.
    lib: Arc<Library>,
    /// The Model Exchange binary (often `lib` itself), when it can be used.
    me_lib: Option<Arc<Library>>,
    /// Why Model Exchange cannot be used, when it cannot.
    me_unavailable: Option<String>,
    /// `--isolate`: the binary each instance's worker process loads, and the answer timeout.
    worker: Option<(PathBuf, Option<std::time::Duration>)>,
}

/// The FMI 2.0 interface an instance is made with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl fmt::Display for Interface {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::CoSimulation => "Co-Simulation",
            Self::ModelExchange => "Model Exchange",
        })
    }
}

impl fmt::Debug for Fmu {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("model_name", &self.md.model_name)
            .finish_non_exhaustive()
    }
}

/// Options for [`Fmu::instantiate`].
#[derive(Default)]
pub struct InstanceOptions {
    pub verbosity: Verbosity,
    /// When set, every FMI call and its status is written here (one line per call).
    pub call_log: Option<Box<dyn Write + Send>>,
    /// `Some`: instantiate as Model Exchange, integrated by the master with this solver
    /// behind the same `do_step` (see [`me`]); `None`: Co-Simulation.
    pub model_exchange: Option<SolverConfig>,
    /// Where the FMU's log messages that `verbosity` shows go; `None`: stderr (see [`logger`]).
    pub log_sink: Option<FmuLogSink>,
}

impl Fmu {
    /// Extracts the archive, parses `modelDescription.xml` and loads the binary: Co-Simulation
    /// when the FMU has it (every CS function must be exported), and Model Exchange (every ME
    /// function exported) for an FMU with only that interface.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ImportError> {
        let path = path.as_ref().to_owned();
        let dir = archive::extract(&path)?;
        let md = Self::parse_description(&path, &dir)?;
        let cs_id = md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.clone());
        let me_id = md.model_exchange.clone();
        let Some(primary) = cs_id.clone().or_else(|| me_id.clone()) else {
            return Err(ImportError::NoInterface { path });
        };
        let lib = Arc::new(load(&path, dir.path(), &primary, &md.generation_tool)?);
        // A binary of another FMI version or types platform has other C types behind the same
        // names: calling it is undefined behaviour, so it is refused before any call.
        let (version, platform) = version_and_platform(&lib);
        if !binary_matches(&version, &platform) {
            return Err(ImportError::WrongBinary {
                path,
                binary: binary_name(&primary),
                version,
                platform,
            });
        }
        if cs_id.is_some() {
            if let Some(symbol) = lib.cs_missing {
                return Err(ImportError::MissingSymbol {
                    path,
                    binary: binary_name(&primary),
                    symbol,
                });
            }
        }
        // The Model Exchange binary: the same library when the identifiers agree. With its own
        // identifier next to Co-Simulation, a binary that cannot be used only disables ME.
        let (me_lib, me_unavailable) = match &me_id {
            None => (
                None,
                Some("the FMU has no <ModelExchange> interface".to_owned()),
            ),
            Some(id) if *id == primary => match lib.me_missing {
                None if lib.me_functions.is_some() => (Some(Arc::clone(&lib)), None),
                missing => {
                    let symbol = missing.unwrap_or("fmi2EnterEventMode");
                    if cs_id.is_none() {
                        return Err(ImportError::MissingSymbol {
                            path,
                            binary: binary_name(id),
                            symbol,
                        });
                    }
                    let why = format!("{} does not export {symbol}", binary_name(id));
                    (None, Some(why))
                }
            },
            Some(id) => match load(&path, dir.path(), id, &md.generation_tool) {
                Ok(l) if l.me_functions.is_some() => (Some(Arc::new(l)), None),
                Ok(l) => (
                    None,
                    Some(format!(
                        "{} does not export {}",
                        binary_name(id),
                        l.me_missing.unwrap_or("fmi2EnterEventMode")
                    )),
                ),
                Err(e) => (None, Some(e.to_string())),
            },
        };
        Ok(Self {
            path,
            dir,
            md,
            lib,
            me_lib,
            me_unavailable,
            worker: None,
        })
    }

    /// Extracts the archive and parses `modelDescription.xml`, without loading the binary (the
    /// files are removed when the returned directory drops).
    pub fn read_description(
        path: impl AsRef<Path>,
    ) -> Result<(TempDir, ModelDescription), ImportError> {
        let path = path.as_ref();
        let dir = archive::extract(path)?;
        let md = Self::parse_description(path, &dir)?;
        Ok((dir, md))
    }

    fn parse_description(path: &Path, dir: &TempDir) -> Result<ModelDescription, ImportError> {
        let md_path = dir.path().join("modelDescription.xml");
        if !md_path.is_file() {
            return Err(ImportError::NoModelDescription {
                path: path.to_owned(),
            });
        }
        let file = std::fs::File::open(&md_path).map_err(|e| ImportError::Io {
            path: md_path.clone(),
            source: e,
        })?;
        description_text(path, file, archive::MAX_DESCRIPTION_BYTES)
            .and_then(|text| parse_model_description(path, &text))
    }

    /// As [`Fmu::open`], but every Co-Simulation instance runs in a worker process of its own
    /// ([`remote`]): a crash, an `exit()` or a hang (no answer within `timeout`) of the FMU
    /// is an `fmi2Fatal` of that instance, not the end of the master. The binary is loaded
    /// here once as well, so that a broken one is refused with the usual error. (Model
    /// Exchange instances are not isolated.)
    pub fn open_isolated(
        path: impl AsRef<Path>,
        timeout: Option<std::time::Duration>,
    ) -> Result<Self, ImportError> {
        let mut fmu = Self::open(path)?;
        let Some(id) = fmu
            .md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.clone())
        else {
            return Ok(fmu);
        };
        let binary = fmu.dir.path().join(binary_name(&id));
        fmu.lib = Arc::new(remote::library());
        fmu.worker = Some((binary, timeout));
        Ok(fmu)
    }

    /// Whether the FMU can be instantiated as Co-Simulation and as Model Exchange.
    #[must_use]
    pub fn has_interface(&self, interface: Interface) -> bool {
        match interface {
            Interface::CoSimulation => self.md.co_simulation.is_some(),
            Interface::ModelExchange => self.me_lib.is_some(),
        }
    }

    /// The interface a component uses: `wanted`, or Co-Simulation when the FMU has it, else
    /// Model Exchange. An error says why the wanted one cannot be used.
    pub fn choose_interface(&self, wanted: Option<Interface>) -> Result<Interface, InterfaceError> {
        match wanted {
            Some(Interface::ModelExchange) => match &self.me_unavailable {
                None => Ok(Interface::ModelExchange),
                Some(why) => Err(InterfaceError::NoModelExchange {
                    path: self.path.clone(),
                    why: why.clone(),
                }),
            },
            Some(Interface::CoSimulation) if !self.has_interface(Interface::CoSimulation) => {
                Err(InterfaceError::NoCoSimulation {
                    path: self.path.clone(),
                })
            }
            Some(i) => Ok(i),
            None if self.has_interface(Interface::CoSimulation) => Ok(Interface::CoSimulation),
            None => Ok(Interface::ModelExchange),
        }
    }

    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    #[must_use]
    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// The loaded binary with its raw function tables, for tools that drive the C ABI
    /// directly (the call-sequence fuzzer).
    #[must_use]
    pub fn library(&self) -> &Library {
        &self.lib
    }

    /// The directory the archive was extracted to (lives as long as the `Fmu`).
    #[must_use]
    pub fn unpacked_dir(&self) -> &Path {
        self.dir.path()
    }

    /// `fmi2GetVersion` and `fmi2GetTypesPlatform` of the binary.
    #[must_use]
    pub fn version_and_platform(&self) -> (String, String) {
        version_and_platform(&self.lib)
    }

    /// `fmi2Instantiate` with our logger and the resource URI: as Co-Simulation, or as Model
    /// Exchange when `options.model_exchange` is set.
    pub fn instantiate(&self, name: &str, options: InstanceOptions) -> FmiResult<Instance> {
        let fail = |message: String| FmiError {
            status: ErrorStatus::Error,
            call: "fmi2Instantiate",
            instance: name.to_owned(),
            time: 0.0,
            message: Some(message),
        };
        let c_name = CString::new(name).map_err(|_| fail("instance name contains NUL".into()))?;
        let c_guid =
            CString::new(self.md.guid.as_str()).map_err(|_| fail("GUID contains NUL".into()))?;
        let uri = uri::file_uri(&self.dir.path().join("resources"));
        let c_uri = CString::new(uri).map_err(|_| fail("resource path contains NUL".into()))?;
        let mut log = LogEnv::new(name, options.verbosity);
        log.sink = options.log_sink;
        let env = std::ptr::from_ref::<LogEnv>(&log)
            .cast_mut()
            .cast::<std::os::raw::c_void>();
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(uris_fmi2_logger),
            allocateMemory: Some(alloc_memory),
            freeMemory: Some(free_memory),
            stepFinished: None,
            componentEnvironment: env,
        });
        let logging_on = options.verbosity == Verbosity::Info;
        let mut call_log = options.call_log;
        let (lib, kind) = match options.model_exchange {
            None => {
                if self.md.co_simulation.is_none() {
                    return Err(fail("the FMU has no Co-Simulation interface".into()));
                }
                (Arc::clone(&self.lib), fmi2Type::fmi2CoSimulation)
            }
            Some(_) => match &self.me_lib {
                Some(l) => (Arc::clone(l), fmi2Type::fmi2ModelExchange),
                None => {
                    return Err(fail(
                        self.me_unavailable
                            .clone()
                            .unwrap_or_else(|| "no Model Exchange interface".into()),
                    ))
                }
            },
        };
        let kind_name = match kind {
            fmi2Type::fmi2ModelExchange => "fmi2ModelExchange",
            fmi2Type::fmi2CoSimulation => "fmi2CoSimulation",
        };
        // SAFETY: all strings are NUL-terminated and live across the call; `callbacks` and `log`
        // are boxed and owned by the returned Instance, so they outlive the component.
        let call = || unsafe {
            (lib.functions.instantiate)(
                c_name.as_ptr(),
                kind as c_int,
                c_guid.as_ptr(),
                c_uri.as_ptr(),
                &*callbacks,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        let component = match (&self.worker, kind) {
            (Some((binary, timeout)), fmi2Type::fmi2CoSimulation) => {
                remote::with_binary(binary, *timeout, call)
            }
            _ => call(),
        };
        if let Some(w) = call_log.as_mut() {
            let _ = writeln!(w, "[{name}] fmi2Instantiate(instanceName={name:?}, fmuType={kind_name}, guid={:?}, loggingOn={logging_on}) -> {component:p}", self.md.guid);
        }
        if component.is_null() {
            let msg = log
                .take_last_error()
                .unwrap_or_else(|| "the FMU returned a null component".into());
            return Err(fail(msg));
        }
        let me = options
            .model_exchange
            .map(|config| Box::new(me::MeState::new(&self.md, config)));
        Ok(Instance {
            lib,
            component,
            name: name.to_owned(),
            _callbacks: callbacks,
            log,
            time: 0.0,
            fatal: false,
            call_log,
            scratch_int: Vec::new(),
            scratch_ptr: Vec::new(),
            me,
        })
    }
}

fn binary_name(id: &str) -> String {
    format!("binaries/linux64/{id}.so")
}

/// Checks a model identifier and loads `binaries/linux64/<id>.so` of the extracted archive.
/// `fmi2GetVersion` and `fmi2GetTypesPlatform` of a loaded binary.
fn version_and_platform(lib: &Library) -> (String, String) {
    let f = &lib.functions;
    // SAFETY: both functions take no argument and return a static string (or null).
    unsafe {
        let s = |p: *const std::os::raw::c_char| {
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        (s((f.get_version)()), s((f.get_types_platform)()))
    }
}

/// Whether a binary's `fmi2GetVersion` and `fmi2GetTypesPlatform` are FMI 2.0's ("2.0", a
/// patch version "2.0.x" accepted, and "default").
#[must_use]
pub fn binary_matches(version: &str, platform: &str) -> bool {
    (version == "2.0" || version.starts_with("2.0.")) && platform == "default"
}

fn load(path: &Path, dir: &Path, id: &str, generation_tool: &str) -> Result<Library, ImportError> {
    let plain = !id.is_empty() && id != "." && id != ".." && !id.contains(['/', '\\', '\0']);
    if !plain {
        return Err(ImportError::BadModelDescription {
            path: path.to_owned(),
            reason: format!("modelIdentifier {id:?} is not a plain file name"),
        });
    }
    let binary = binary_name(id);
    let so = dir.join(&binary);
    if !so.is_file() {
        return Err(ImportError::MissingBinary {
            path: path.to_owned(),
            binary,
        });
    }
    python::open_library(&so, python::made_by_pythonfmu(generation_tool)).map_err(|e| match e {
        LoadError::Open(reason) => ImportError::Load {
            path: path.to_owned(),
            binary: binary.clone(),
            reason,
        },
        LoadError::MissingSymbol(symbol) => ImportError::MissingSymbol {
            path: path.to_owned(),
            binary: binary.clone(),
            symbol,
        },
    })
}

unsafe extern "C" fn alloc_memory(nobj: usize, size: usize) -> *mut std::os::raw::c_void {
    libc::calloc(nobj, size)
}

unsafe extern "C" fn free_memory(obj: *mut std::os::raw::c_void) {
    libc::free(obj);
}

/// A saved FMU state (`fmi2GetFMUstate`); release it with [`Instance::free_state`].
#[derive(Debug)]
pub struct FmuState(fmi2FMUstate);

// SAFETY: an opaque handle, only used with the instance that made it.
unsafe impl Send for FmuState {}

/// One instantiated Co-Simulation component. Freed with `fmi2FreeInstance` on drop, unless a
/// call returned `fmi2Fatal` (then the standard forbids any further call, and the library is
/// never unloaded).
pub struct Instance {
    lib: Arc<Library>,
    component: fmi2Component,
    name: String,
    _callbacks: Box<fmi2CallbackFunctions>,
    log: Box<LogEnv>,
    time: f64,
    fatal: bool,
    call_log: Option<Box<dyn Write + Send>>,
    scratch_int: Vec<fmi2Integer>,
    scratch_ptr: Vec<fmi2String>,
    /// Model Exchange: the integrator and event state behind `do_step`.
    me: Option<Box<me::MeState>>,
}

// SAFETY: the component is used by one thread at a time (`&mut self` for every call); FMI 2.0
// lets different instances run in different threads.
unsafe impl Send for Instance {}

impl fmt::Debug for Instance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("time", &self.time)
            .finish()
    }
}

macro_rules! fmi_call {
    ($self:ident, $name:literal, $f:ident ( $($arg:expr),* ), $fmt:literal $(, $farg:expr)*) => {
        fmi_call!(@in $self, Some(&$self.lib.functions), $name, $f($($arg),*), $fmt $(, $farg)*)
    };
    (@cs $self:ident, $name:literal, $f:ident ( $($arg:expr),* ), $fmt:literal $(, $farg:expr)*) => {
        fmi_call!(@in $self, $self.lib.cs_functions.as_ref(), $name, $f($($arg),*), $fmt $(, $farg)*)
    };
    (@me $self:ident, $name:literal, $f:ident ( $($arg:expr),* ), $fmt:literal $(, $farg:expr)*) => {
        fmi_call!(@in $self, $self.lib.me_functions.as_ref(), $name, $f($($arg),*), $fmt $(, $farg)*)
    };
    (@in $self:ident, $table:expr, $name:literal, $f:ident ( $($arg:expr),* ), $fmt:literal $(, $farg:expr)*) => {{
        if $self.fatal {
            return Err($self.refuse($name));
        }
        let Some(table) = $table else {
            return Err($self.unsupported($name));
        };
        // SAFETY: the component is live (not freed, not fatal); pointer arguments are checked
        // by each wrapper.
        let raw = unsafe { (table.$f)($self.component $(, $arg)*) };
        if let Some(w) = $self.call_log.as_mut() {
            let _ = writeln!(w, concat!("[{}] ", $name, "(", $fmt, ") -> {}"), $self.name $(, $farg)*, fmi2Status::from_raw(raw).as_str());
        }
        $self.check($name, raw)
    }};
}
pub(crate) use fmi_call;

impl Instance {
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The simulation time of the last call (start time, then each step's start).
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    fn unsupported(&self, call: &'static str) -> FmiError {
        FmiError {
            status: ErrorStatus::Error,
            call,
            instance: self.name.clone(),
            time: self.time,
            message: Some("not called: the binary does not export it for this interface".into()),
        }
    }

    fn refuse(&self, call: &'static str) -> FmiError {
        FmiError {
            status: ErrorStatus::Fatal,
            call,
            instance: self.name.clone(),
            time: self.time,
            message: Some("not called: the instance returned fmi2Fatal before".into()),
        }
    }

    /// The result of a call that returned `raw`; `fmi2OK`, the status of nearly every call,
    /// is decided inline.
    #[inline]
    fn check(&mut self, call: &'static str, raw: c_int) -> FmiResult {
        if raw == fmi2Status::fmi2OK as c_int {
            return Ok(Status::Ok);
        }
        self.check_status(call, raw)
    }

    #[cold]
    #[inline(never)]
    fn check_status(&mut self, call: &'static str, raw: c_int) -> FmiResult {
        let status = match fmi2Status::from_raw(raw) {
            fmi2Status::fmi2OK => return Ok(Status::Ok),
            fmi2Status::fmi2Warning => return Ok(Status::Warning),
            fmi2Status::fmi2Pending => return Ok(Status::Pending),
            fmi2Status::fmi2Discard => ErrorStatus::Discard,
            fmi2Status::fmi2Error => ErrorStatus::Error,
            fmi2Status::fmi2Fatal => ErrorStatus::Fatal,
        };
        if status == ErrorStatus::Fatal {
            self.fatal = true;
        }
        let mut message = self.log.take_last_error();
        if message.is_none() && !(0..=5).contains(&raw) {
            message = Some(format!("invalid status value {raw}"));
        }
        Err(FmiError {
            status,
            call,
            instance: self.name.clone(),
            time: self.time,
            message,
        })
    }

    fn mismatch(&self, call: &'static str, a: usize, b: usize) -> FmiError {
        FmiError {
            status: ErrorStatus::Error,
            call,
            instance: self.name.clone(),
            time: self.time,
            message: Some(format!("{a} value references but {b} values (not called)")),
        }
    }

    /// Whether a call returned `fmi2Fatal` (no further call is made).
    #[must_use]
    pub fn is_fatal(&self) -> bool {
        self.fatal
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> FmiResult {
        let owned: Vec<CString> = categories
            .iter()
            .filter_map(|c| CString::new(*c).ok())
            .collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let p = if ptrs.is_empty() {
            std::ptr::null()
        } else {
            ptrs.as_ptr()
        };
        fmi_call!(
            self,
            "fmi2SetDebugLogging",
            set_debug_logging(fmi2Boolean::from(on), ptrs.len(), p),
            "loggingOn={}, categories={:?}",
            on,
            categories
        )
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> FmiResult {
        self.time = start;
        fmi_call!(
            self,
            "fmi2SetupExperiment",
            setup_experiment(
                fmi2Boolean::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                fmi2Boolean::from(stop.is_some()),
                stop.unwrap_or(0.0)
            ),
            "tolerance={:?}, startTime={}, stopTime={:?}",
            tolerance,
            start,
            stop
        )
    }

    pub fn enter_initialization_mode(&mut self) -> FmiResult {
        let r = fmi_call!(
            self,
            "fmi2EnterInitializationMode",
            enter_initialization_mode(),
            ""
        )?;
        self.me_entered_initialization();
        Ok(r)
    }

    /// `fmi2ExitInitializationMode`; for Model Exchange also the initial event iteration and
    /// Continuous-Time Mode.
    pub fn exit_initialization_mode(&mut self) -> FmiResult {
        let r = fmi_call!(
            self,
            "fmi2ExitInitializationMode",
            exit_initialization_mode(),
            ""
        )?;
        if self.me.is_some() {
            self.me_initialize()?;
        }
        Ok(r)
    }

    /// `fmi2DoStep`; for Model Exchange the master's integration from `t` to `t + h`.
    pub fn do_step(&mut self, t: f64, h: f64, no_set_state_prior: bool) -> FmiResult {
        if self.me.is_some() {
            return self.me_do_step(t, h);
        }
        self.time = t;
        fmi_call!(
            @cs self,
            "fmi2DoStep",
            do_step(t, h, fmi2Boolean::from(no_set_state_prior)),
            "currentCommunicationPoint={}, communicationStepSize={}",
            t,
            h
        )
    }

    pub fn terminate(&mut self) -> FmiResult {
        fmi_call!(self, "fmi2Terminate", terminate(), "")
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminate_requested(&mut self) -> FmiResult<bool> {
        if let Some(t) = self.me_terminate_requested() {
            return Ok(t);
        }
        let mut v = fmi2False;
        let kind = fmi2StatusKind::fmi2Terminated as c_int;
        fmi_call!(
            @cs self,
            "fmi2GetBooleanStatus",
            get_boolean_status(kind, &mut v),
            "fmi2Terminated"
        )?;
        Ok(v != fmi2False)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&mut self) -> FmiResult<f64> {
        if let Some(t) = self.me_last_successful_time() {
            return Ok(t);
        }
        let mut v = f64::NAN;
        let kind = fmi2StatusKind::fmi2LastSuccessfulTime as c_int;
        fmi_call!(
            @cs self,
            "fmi2GetRealStatus",
            get_real_status(kind, &mut v),
            "fmi2LastSuccessfulTime"
        )?;
        Ok(v)
    }

    /// After a step returned `fmi2Discard`: `Some(last successful time)` when the FMU asks to
    /// end the simulation (`fmi2Terminated` is true; the time is `fmi2LastSuccessfulTime`, or
    /// the step's start when the FMU gives none), `None` when it does not.
    pub fn terminated_by_fmu(&mut self) -> Option<f64> {
        if !self.terminate_requested().unwrap_or(false) {
            return None;
        }
        let start = self.time;
        Some(
            self.last_successful_time()
                .ok()
                .filter(|t| t.is_finite())
                .unwrap_or(start),
        )
    }

    pub fn reset(&mut self) -> FmiResult {
        let r = fmi_call!(self, "fmi2Reset", reset(), "")?;
        self.me_reset();
        Ok(r)
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> FmiResult {
        if vrs.len() != out.len() {
            return Err(self.mismatch("fmi2GetReal", vrs.len(), out.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        fmi_call!(
            self,
            "fmi2GetReal",
            get_real(vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
            "vr={:?} -> {:?}",
            vrs,
            &*out
        )
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> FmiResult {
        if vrs.len() != values.len() {
            return Err(self.mismatch("fmi2SetReal", vrs.len(), values.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        if self.me.is_some() {
            let bits: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
            if self.me_before_set(me::REAL, vrs, &bits)? {
                return Ok(Status::Ok);
            }
        }
        fmi_call!(
            self,
            "fmi2SetReal",
            set_real(vrs.as_ptr(), vrs.len(), values.as_ptr()),
            "vr={:?}, value={:?}",
            vrs,
            values
        )
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> FmiResult {
        if vrs.len() != out.len() {
            return Err(self.mismatch("fmi2GetInteger", vrs.len(), out.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        fmi_call!(
            self,
            "fmi2GetInteger",
            get_integer(vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
            "vr={:?} -> {:?}",
            vrs,
            &*out
        )
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> FmiResult {
        if vrs.len() != values.len() {
            return Err(self.mismatch("fmi2SetInteger", vrs.len(), values.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        if self.me.is_some() {
            let bits: Vec<u64> = values.iter().map(|&v| u64::from(v as u32)).collect();
            if self.me_before_set(me::INTEGER, vrs, &bits)? {
                return Ok(Status::Ok);
            }
        }
        fmi_call!(
            self,
            "fmi2SetInteger",
            set_integer(vrs.as_ptr(), vrs.len(), values.as_ptr()),
            "vr={:?}, value={:?}",
            vrs,
            values
        )
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> FmiResult {
        if vrs.len() != out.len() {
            return Err(self.mismatch("fmi2GetBoolean", vrs.len(), out.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        let mut buf = std::mem::take(&mut self.scratch_int);
        buf.clear();
        buf.resize(vrs.len(), 0);
        let r = (|| {
            fmi_call!(
                self,
                "fmi2GetBoolean",
                get_boolean(vrs.as_ptr(), vrs.len(), buf.as_mut_ptr()),
                "vr={:?} -> {:?}",
                vrs,
                &buf
            )
        })();
        for (o, b) in out.iter_mut().zip(&buf) {
            *o = *b != fmi2False;
        }
        self.scratch_int = buf;
        r
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> FmiResult {
        if vrs.len() != values.len() {
            return Err(self.mismatch("fmi2SetBoolean", vrs.len(), values.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        if self.me.is_some() {
            let bits: Vec<u64> = values.iter().map(|&v| u64::from(v)).collect();
            if self.me_before_set(me::BOOLEAN, vrs, &bits)? {
                return Ok(Status::Ok);
            }
        }
        let mut buf = std::mem::take(&mut self.scratch_int);
        buf.clear();
        buf.extend(values.iter().map(|&b| fmi2Boolean::from(b)));
        let r = (|| {
            fmi_call!(
                self,
                "fmi2SetBoolean",
                set_boolean(vrs.as_ptr(), vrs.len(), buf.as_ptr()),
                "vr={:?}, value={:?}",
                vrs,
                values
            )
        })();
        self.scratch_int = buf;
        r
    }

    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> FmiResult {
        if vrs.len() != out.len() {
            return Err(self.mismatch("fmi2GetString", vrs.len(), out.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        let mut buf = std::mem::take(&mut self.scratch_ptr);
        buf.clear();
        buf.resize(vrs.len(), std::ptr::null());
        let r = (|| {
            fmi_call!(
                self,
                "fmi2GetString",
                get_string(vrs.as_ptr(), vrs.len(), buf.as_mut_ptr()),
                "vr={:?}",
                vrs
            )
        })();
        if r.is_ok() {
            for (o, p) in out.iter_mut().zip(&buf) {
                // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                *o = if p.is_null() {
                    String::new()
                } else {
                    unsafe { CStr::from_ptr(*p) }.to_string_lossy().into_owned()
                };
            }
        }
        self.scratch_ptr = buf;
        r
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> FmiResult {
        if vrs.len() != values.len() {
            return Err(self.mismatch("fmi2SetString", vrs.len(), values.len()));
        }
        if vrs.is_empty() {
            return Ok(Status::Ok);
        }
        let mut owned = Vec::with_capacity(values.len());
        for v in values {
            match CString::new(*v) {
                Ok(c) => owned.push(c),
                Err(_) => {
                    return Err(FmiError {
                        status: ErrorStatus::Error,
                        call: "fmi2SetString",
                        instance: self.name.clone(),
                        time: self.time,
                        message: Some(format!("value {v:?} contains a NUL byte (not called)")),
                    })
                }
            }
        }
        if self.me.is_some() {
            let bits: Vec<u64> = values.iter().map(me::bits_of).collect();
            if self.me_before_set(me::STRING, vrs, &bits)? {
                return Ok(Status::Ok);
            }
        }
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        fmi_call!(
            self,
            "fmi2SetString",
            set_string(vrs.as_ptr(), vrs.len(), ptrs.as_ptr()),
            "vr={:?}, value={:?}",
            vrs,
            values
        )
    }

    pub fn get_state(&mut self) -> FmiResult<FmuState> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let p = &mut s as *mut fmi2FMUstate;
        fmi_call!(self, "fmi2GetFMUstate", get_fmu_state(p), "")?;
        Ok(FmuState(s))
    }

    pub fn set_state(&mut self, state: &FmuState) -> FmiResult {
        let r = fmi_call!(
            self,
            "fmi2SetFMUstate",
            set_fmu_state(state.0),
            "{:p}",
            state.0
        )?;
        self.me_state_restored()?;
        Ok(r)
    }

    pub fn free_state(&mut self, state: FmuState) -> FmiResult {
        let mut s = state.0;
        let p = &mut s as *mut fmi2FMUstate;
        fmi_call!(self, "fmi2FreeFMUstate", free_fmu_state(p), "")
    }

    pub fn serialize_state(&mut self, state: &FmuState) -> FmiResult<Vec<u8>> {
        let mut size = 0usize;
        let p = &mut size as *mut usize;
        fmi_call!(
            self,
            "fmi2SerializedFMUstateSize",
            serialized_fmu_state_size(state.0, p),
            ""
        )?;
        let mut buf = vec![0u8; size];
        let bp = buf.as_mut_ptr().cast::<fmi2Byte>();
        fmi_call!(
            self,
            "fmi2SerializeFMUstate",
            serialize_fmu_state(state.0, bp, size),
            "size={}",
            size
        )?;
        Ok(buf)
    }

    pub fn deserialize_state(&mut self, bytes: &[u8]) -> FmiResult<FmuState> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let p = &mut s as *mut fmi2FMUstate;
        let bp = bytes.as_ptr().cast::<fmi2Byte>();
        fmi_call!(
            self,
            "fmi2DeSerializeFMUstate",
            deserialize_fmu_state(bp, bytes.len(), p),
            "size={}",
            bytes.len()
        )?;
        Ok(FmuState(s))
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if let Some(w) = self.call_log.as_mut() {
            let _ = w.flush();
        }
        if self.fatal {
            // The standard forbids every call after fmi2Fatal, fmi2FreeInstance included; keep the
            // code mapped in case the FMU left anything running.
            std::mem::forget(Arc::clone(&self.lib));
            return;
        }
        // SAFETY: the component is live; the callbacks and log env outlive this call.
        unsafe { (self.lib.functions.free_instance)(self.component) };
        if let Some(w) = self.call_log.as_mut() {
            let _ = writeln!(w, "[{}] fmi2FreeInstance()", self.name);
            let _ = w.flush();
        }
    }
}

/// Reads only `modelDescription.xml` out of the archive at `path`, without extracting anything
/// else (a bare `.fmu` given as a system is named by it before it is opened), at most
/// [`archive::MAX_DESCRIPTION_BYTES`].
pub fn read_model_description(path: &Path) -> Result<ModelDescription, ImportError> {
    read_model_description_within(path, archive::MAX_DESCRIPTION_BYTES)
}

fn read_model_description_within(path: &Path, limit: u64) -> Result<ModelDescription, ImportError> {
    if path.is_dir() {
        return Err(ImportError::Directory {
            path: path.to_owned(),
        });
    }
    let file = std::fs::File::open(path).map_err(|e| ImportError::Io {
        path: path.to_owned(),
        source: e,
    })?;
    let mut zip =
        zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(|e| ImportError::NotZip {
            path: path.to_owned(),
            reason: e.to_string(),
        })?;
    let entry =
        zip.by_name("modelDescription.xml")
            .map_err(|_| ImportError::NoModelDescription {
                path: path.to_owned(),
            })?;
    let text = description_text(path, entry, limit)?;
    parse_model_description(path, &text)
}

/// The text of a modelDescription from `r`: at most `limit` bytes, UTF-8.
fn description_text(path: &Path, r: impl std::io::Read, limit: u64) -> Result<String, ImportError> {
    let bad = |reason: String| ImportError::BadModelDescription {
        path: path.to_owned(),
        reason,
    };
    let bytes = archive::read_limited(r, limit).map_err(bad)?;
    String::from_utf8(bytes).map_err(|_| bad("not UTF-8".into()))
}

/// Parses the text of the modelDescription of the archive at `path`.
fn parse_model_description(path: &Path, text: &str) -> Result<ModelDescription, ImportError> {
    ModelDescription::parse(text).map_err(|reason| ImportError::BadModelDescription {
        path: path.to_owned(),
        reason,
    })
}

#[cfg(test)]
mod tests {
    use std::io::Write as _;

    use super::{read_model_description_within, ImportError};

    #[test]
    fn the_description_read_from_the_archive_is_bounded() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.fmu");
        let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        z.start_file("modelDescription.xml", opts).unwrap();
        z.write_all(&vec![b' '; 5000]).unwrap();
        z.finish().unwrap();
        match read_model_description_within(&path, 4096) {
            Err(ImportError::BadModelDescription { reason, .. }) => {
                assert!(reason.contains("larger than"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        // Within the limit it is read (and then found not to be a modelDescription).
        match read_model_description_within(&path, 5000) {
            Err(ImportError::BadModelDescription { reason, .. }) => {
                assert!(!reason.contains("larger than"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }
}
