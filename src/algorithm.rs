//! The fixed-step master algorithm: communication points, Gauss-Seidel and Jacobi, episodes in
//! parallel threads, recording, and error handling as FMI 2.0 prescribes.
//!
//! Data flow of one step `[t_n, t_n+1]` (inputs are never set during initialization: they keep
//! their start values until the first step):
//! - **Gauss-Seidel**, in [`Plan::order`]: just before a component steps, its inputs are set from
//!   the current outputs of their sources, so a component later in the order sees what the
//!   earlier ones computed for `t_n+1`, an earlier one sees the outputs at `t_n`.
//! - **Jacobi**: every input is set from the outputs at `t_n`, then every component steps.
//!
//! An FMU that ends the simulation itself (`fmi2DoStep` returns `fmi2Discard` and
//! `fmi2GetBooleanStatus(fmi2Terminated)` is true) ends its episode normally: the results up to
//! the last complete communication point are kept and [`EpisodeResult::ended_by`] says who ended
//! it and when (`fmi2LastSuccessfulTime`).
//!
//! Failures: the first `fmi2Discard` (without `fmi2Terminated`), `fmi2Error` or `fmi2Fatal` stops
//! the episode with an error naming instance, call and time. The other instances are terminated and freed; the failing one
//! is terminated and freed after Discard, only freed after Error (the standard allows nothing
//! else), and not called at all after Fatal.

use std::collections::HashMap;
use std::fs;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use fmi2::{Causality, VarType};
use serde::Serialize;

use crate::error::{Error, Result, SystemError};
use crate::import::me::MeStats;
use crate::import::{
    ErrorStatus, FmiError, Fmu, Instance, InstanceOptions, Interface, Status, Verbosity,
};
use crate::input::{BoundInputs, InputTable};
use crate::integrator::{Method, SolverConfig};
use crate::record::{
    format_mean, format_summary, mean_summary, CsvWriter, EpisodeSummary, LearnerProbe,
    MeanSummary, Probe, SummaryAccumulator,
};
use crate::system::{self, LoadedSystem, ParamOverride, Plan};
use crate::value::Value;

/// Fixed-step algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    #[default]
    GaussSeidel,
    Jacobi,
}

/// Communication points `t_n = t0 + n·h`; the last step ends exactly at `stop` (shorter when
/// `stop − t0` is not a multiple of `h`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    pub t0: f64,
    pub h: f64,
    pub stop: f64,
    steps: u64,
}

impl Schedule {
    /// Relative tolerance under which `t0 + n·h` counts as landing on `stop`.
    const EPS: f64 = 1e-9;

    pub fn new(t0: f64, h: f64, stop: f64) -> Result<Self, String> {
        if !(t0.is_finite() && h.is_finite() && stop.is_finite()) {
            return Err(format!(
                "start time {t0}, step {h} and stop time {stop} must be finite"
            ));
        }
        if h <= 0.0 {
            return Err(format!("step size {h} must be positive"));
        }
        if stop - t0 <= Self::EPS * h {
            return Err(format!(
                "stop time {stop} must be after the start time {t0}"
            ));
        }
        let r = (stop - t0) / h;
        let mut n = r.floor();
        if r - n > 1.0 - Self::EPS {
            n += 1.0;
        }
        if n > 1e15 {
            return Err(format!("{r} steps are too many"));
        }
        let tn = t0 + n * h;
        let steps = if n >= 1.0 && (stop - tn).abs() <= Self::EPS * h {
            n as u64
        } else {
            n as u64 + 1
        };
        Ok(Self { t0, h, stop, steps })
    }

    /// Number of steps.
    #[must_use]
    pub fn len(&self) -> u64 {
        self.steps
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.steps == 0
    }

    /// `(t_k, step size)` of step `k`: `t_k = t0 + k·h`; the size is `h`, except for the last
    /// step, which is `stop − t_k` when that differs from `h`.
    #[must_use]
    pub fn step(&self, k: u64) -> (f64, f64) {
        let t = self.t0 + k as f64 * self.h;
        if k + 1 == self.steps {
            let end = self.t0 + (k + 1) as f64 * self.h;
            if end == self.stop {
                (t, self.h)
            } else {
                (t, self.stop - t)
            }
        } else {
            (t, self.h)
        }
    }

    /// The time at the end of step `k` (`stop` exactly for the last step).
    #[must_use]
    pub fn end(&self, k: u64) -> f64 {
        if k + 1 == self.steps {
            self.stop
        } else {
            self.t0 + (k + 1) as f64 * self.h
        }
    }
}

/// Where the system comes from.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum SystemSource {
    /// The compiled-in URIS system.
    #[default]
    DefaultUris,
    /// A `.ssd`, a directory holding `SystemStructure.ssd`, or an `.ssp`.
    Path(PathBuf),
}

/// Everything a run needs, validated by [`RunConfig::validate`] before anything runs.
#[derive(Clone, Debug)]
pub struct RunConfig {
    pub system: SystemSource,
    /// Directories where component sources are looked up after the `.ssd`'s own directory.
    pub fmu_dirs: Vec<PathBuf>,
    /// `None`: the system's DefaultExperiment, else the first FMU's, else 0.
    pub start_time: Option<f64>,
    /// `None`: the system's DefaultExperiment, else the first FMU's.
    pub stop_time: Option<f64>,
    /// `None`: the system's `baseStepSize`, else the first FMU's default step size.
    pub step: Option<f64>,
    /// Base seed: episode `k` sets `seed = base + k` on every component with an Integer
    /// parameter `seed`. `None`: the system's value (or the FMU's start value) `+ k`.
    pub seed: Option<i32>,
    pub episodes: usize,
    /// Worker threads; `None`: min(episodes, available cores).
    pub jobs: Option<usize>,
    pub algorithm: Algorithm,
    /// Value of every Integer parameter `coordination` (0 hybrid, 1 competitive, 2 cooperative).
    pub coordination: Option<i32>,
    pub params: Vec<ParamOverride>,
    /// `component.variable` to record; `None`: every output.
    pub variables: Option<Vec<String>>,
    /// Record every N-th communication point (t0 and the last point are always recorded).
    pub decimate: u64,
    /// Directory for `episode_<k>.csv` and `summary.json`; `None`: nothing written.
    pub output: Option<PathBuf>,
    /// Keep the recorded series in memory in [`RunResult`].
    pub keep_series: bool,
    pub log_fmi_calls: bool,
    pub verbosity: Verbosity,
    /// Show a progress bar (only if stderr is a terminal).
    pub progress: bool,
    /// Also summarize the last this many steps of each episode (Boolean outputs: share true;
    /// Integer outputs: change), e.g. a learning run's converged behavior; `None`: the whole
    /// episode only.
    pub summary_window: Option<u64>,
    /// Advance this bar (e.g. one line of a caller's `MultiProgress`) by the steps done instead
    /// of drawing one; the caller draws and finishes it.
    pub progress_bar: Option<indicatif::ProgressBar>,
    /// Gauss-Seidel order (component names) instead of the one derived from the connections.
    pub order: Option<Vec<String>>,
    /// CSV of input signals, zero-order hold (see [`crate::input`]).
    pub input: Option<PathBuf>,
    /// Run every FMU instance in a worker process of its own (see [`crate::import::remote`]):
    /// a crash, `exit()` or hang of an FMU fails that episode only.
    pub isolate: bool,
    /// With `isolate`: a call not answered within this many seconds is a hang (the worker is
    /// killed); `None` waits forever.
    pub fmu_timeout: Option<f64>,
    /// Run even when the run would write more than [`MAX_OUTPUT_BYTES`] or make more than
    /// [`MAX_FMU_STEPS`] FMU steps (without it such a run is refused with the figures).
    pub force: bool,
    /// Which FMI interface each component uses (default: Co-Simulation when the FMU has it).
    pub interface: InterfaceChoice,
    /// The integrator of Model Exchange components; `None`: dopri5. Giving any of `solver`,
    /// `solver_step`, `rtol`, `atol` for a run without an ME component is an error.
    pub solver: Option<Method>,
    /// Step of the fixed-step methods; `None`: min(communication step, (stop − start)/1000).
    pub solver_step: Option<f64>,
    /// Relative tolerance of dopri5; `None`: 1e-6.
    pub rtol: Option<f64>,
    /// Absolute tolerance of dopri5; `None`: rtol × each state's nominal value.
    pub atol: Option<f64>,
}

/// `--interface`: a choice for every component (`cs`, `me`) and per-component choices
/// (`name=cs`, `name=me`), which win.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InterfaceChoice {
    /// `me`: every component whose FMU has Model Exchange uses it (at least one must);
    /// `cs`: every component uses Co-Simulation; `None`: CS when the FMU has it, else ME.
    pub all: Option<Interface>,
    pub components: Vec<(String, Interface)>,
}

impl InterfaceChoice {
    /// Parses one `--interface` value: `cs`, `me`, `component=cs` or `component=me`.
    pub fn add(&mut self, arg: &str) -> Result<(), String> {
        let parse = |v: &str| match v {
            "cs" => Ok(Interface::CoSimulation),
            "me" => Ok(Interface::ModelExchange),
            _ => Err(format!(
                "--interface {arg:?}: expected cs, me, COMPONENT=cs or COMPONENT=me"
            )),
        };
        match arg.split_once('=') {
            Some((c, v)) if !c.is_empty() => self.components.push((c.to_owned(), parse(v)?)),
            Some(_) => return Err(format!("--interface {arg:?}: no component name before =")),
            None => self.all = Some(parse(arg)?),
        }
        Ok(())
    }
}

/// The interface a component runs with (in [`RunResult::model_exchange`] for ME ones).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentInterface {
    pub component: String,
    pub interface: Interface,
    pub solver: SolverConfig,
}

/// Counters of one ME component in one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeEpisodeStats {
    pub component: String,
    #[serde(flatten)]
    pub stats: MeStats,
}

/// Above this estimate of the CSV bytes a run writes, it needs [`RunConfig::force`] (a step of
/// 1e-6 s over 100,000 s once wrote 40 GB unasked).
pub const MAX_OUTPUT_BYTES: f64 = 4e9;
/// Above this many FMU steps (steps × components × episodes: days at a few µs each), a run needs
/// [`RunConfig::force`].
pub const MAX_FMU_STEPS: f64 = 1e11;

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            system: SystemSource::DefaultUris,
            fmu_dirs: Vec::new(),
            start_time: None,
            stop_time: None,
            step: None,
            seed: None,
            episodes: 1,
            jobs: None,
            algorithm: Algorithm::GaussSeidel,
            coordination: None,
            params: Vec::new(),
            variables: None,
            decimate: 1,
            output: None,
            keep_series: false,
            log_fmi_calls: false,
            verbosity: Verbosity::Warning,
            progress: false,
            summary_window: None,
            progress_bar: None,
            order: None,
            input: None,
            isolate: false,
            fmu_timeout: None,
            force: false,
            interface: InterfaceChoice::default(),
            solver: None,
            solver_step: None,
            rtol: None,
            atol: None,
        }
    }
}

impl RunConfig {
    /// Checks what can be checked without opening anything.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Config(m));
        if self.episodes == 0 {
            return bad("--episodes must be at least 1".into());
        }
        if self.jobs == Some(0) {
            return bad("--jobs must be at least 1".into());
        }
        if self.decimate == 0 {
            return bad("--decimate must be at least 1".into());
        }
        for (name, v) in [
            ("--start-time", self.start_time),
            ("--stop-time", self.stop_time),
            ("--fmu-timeout", self.fmu_timeout),
            ("--step", self.step),
        ] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return bad(format!("{name} {v} is not a finite number"));
                }
            }
        }
        if let Some(h) = self.step {
            if h <= 0.0 {
                return bad(format!("--step {h} must be positive"));
            }
        }
        if let Some(t) = self.fmu_timeout {
            if t <= 0.0 {
                return bad(format!("--fmu-timeout {t} must be positive"));
            }
        }
        if let Some(c) = self.coordination {
            if !(0..=2).contains(&c) {
                return bad(format!("coordination {c} must be 0, 1 or 2"));
            }
        }
        if let Some(vars) = &self.variables {
            for v in vars {
                if v.split_once('.')
                    .is_none_or(|(a, b)| a.is_empty() || b.is_empty())
                {
                    return bad(format!("--variables: {v:?} is not component.variable"));
                }
            }
        }
        SolverConfig {
            method: self.solver.unwrap_or_default(),
            rtol: self.rtol.unwrap_or(1e-6),
            atol: self.atol,
            step: self.solver_step.unwrap_or(1.0),
        }
        .validate()
        .map_err(Error::Config)?;
        if let Some(seed) = self.seed {
            if i32::try_from(self.episodes - 1)
                .ok()
                .and_then(|e| seed.checked_add(e))
                .is_none()
            {
                return bad(format!(
                    "--seed {seed} + {} episodes overflows an Integer",
                    self.episodes
                ));
            }
        }
        Ok(())
    }
}

/// An FMU ended the simulation before the stop time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EndedBy {
    /// The component that asked to end.
    pub component: String,
    /// Its `fmi2LastSuccessfulTime`.
    pub time: f64,
    /// Communication steps completed by every component.
    pub steps: u64,
}

/// What one episode produced.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeResult {
    /// Number of the episode, from 1 (`episode_<n>.csv`).
    pub episode: usize,
    /// The `seed` set on the components (`None` when none has one, or it was left as is).
    pub seed: Option<i32>,
    pub wall_seconds: f64,
    /// Set when an FMU ended the simulation itself (`fmi2Terminated`) before the stop time.
    pub ended_by: Option<EndedBy>,
    /// Steps and events of each Model Exchange component (absent in a Co-Simulation run).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub model_exchange: Vec<MeEpisodeStats>,
    pub summary: EpisodeSummary,
    /// Recorded times (only with `keep_series`).
    #[serde(skip)]
    pub times: Vec<f64>,
    /// One series per recorded column, same length as `times` (only with `keep_series`).
    #[serde(skip)]
    pub series: Vec<Vec<f64>>,
}

/// What a run produced.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    pub system: String,
    pub algorithm: Algorithm,
    pub start_time: f64,
    pub stop_time: f64,
    pub step: f64,
    pub steps: u64,
    /// Gauss-Seidel order (component names); empty under Jacobi.
    pub order: Vec<String>,
    /// Connections whose destination steps first, as `from -> to`.
    pub delayed_connections: Vec<String>,
    /// The components run as Model Exchange and their solver (absent when there are none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub model_exchange: Vec<ComponentInterface>,
    pub warnings: Vec<String>,
    /// Recorded columns, `component.variable`.
    pub columns: Vec<String>,
    pub wall_seconds: f64,
    pub episodes: Vec<EpisodeResult>,
    /// Means over the episodes (when there are at least two).
    pub mean: Option<MeanSummary>,
    /// Episodes that failed (the others' results are kept).
    pub failed: Vec<FailedEpisode>,
}

/// An episode that ended with an error.
#[derive(Clone, Debug, Serialize)]
pub struct FailedEpisode {
    pub episode: usize,
    pub error: String,
}

impl RunResult {
    /// The text summary printed by the CLI.
    #[must_use]
    pub fn summary_text(&self) -> String {
        let eps: Vec<(usize, &EpisodeSummary)> = self
            .episodes
            .iter()
            .map(|e| (e.episode, &e.summary))
            .collect();
        let mut s = format!(
            "{}: {} episode(s) x {} steps of {} s ({}), {:.2} s wall\n",
            self.system,
            self.episodes.len(),
            self.steps,
            self.step,
            match self.algorithm {
                Algorithm::GaussSeidel => format!("Gauss-Seidel: {}", self.order.join(", ")),
                Algorithm::Jacobi => "Jacobi".to_owned(),
            },
            self.wall_seconds
        );
        for c in &self.model_exchange {
            s.push_str(&format!(
                "component {}: Model Exchange, {}\n",
                c.component,
                c.solver.describe()
            ));
        }
        for e in &self.episodes {
            for m in &e.model_exchange {
                let st = &m.stats;
                s.push_str(&format!(
                    "episode {}: {}: {} steps ({} rejected), {} evaluations, events: {} state, {} time, {} step, {} input\n",
                    e.episode,
                    m.component,
                    st.solver.accepted,
                    st.solver.rejected,
                    st.solver.evaluations,
                    st.state_events,
                    st.time_events,
                    st.step_events,
                    st.input_events
                ));
            }
            if let Some(end) = &e.ended_by {
                s.push_str(&format!(
                    "episode {}: ended by {} at t = {} (fmi2Terminated) after {} of {} steps\n",
                    e.episode, end.component, end.time, end.steps, self.steps
                ));
            }
        }
        s.push_str(&format_summary(&eps));
        if let Some(m) = &self.mean {
            s.push_str(&format_mean(m));
        }
        s
    }
}

/// Per-component sample buffers: the variables read after every step.
struct Sample {
    real_vrs: Vec<u32>,
    real: Vec<f64>,
    int_vrs: Vec<u32>,
    int: Vec<i32>,
    bool_vrs: Vec<u32>,
    bools: Vec<bool>,
    /// Slot -> (type, position in the typed buffer).
    slots: Vec<(VarType, usize)>,
    /// Variable index -> slot.
    slot_of: HashMap<usize, usize>,
    /// `component.variable` of each Real, for the non-finite warning.
    real_names: Vec<String>,
    /// Whether a non-finite value of each Real was reported (once per variable and episode).
    reported: Vec<bool>,
    /// Report non-finite Reals on stderr.
    warn: bool,
}

impl Sample {
    fn new() -> Self {
        Self {
            real_vrs: Vec::new(),
            real: Vec::new(),
            int_vrs: Vec::new(),
            int: Vec::new(),
            bool_vrs: Vec::new(),
            bools: Vec::new(),
            slots: Vec::new(),
            slot_of: HashMap::new(),
            real_names: Vec::new(),
            reported: Vec::new(),
            warn: false,
        }
    }

    /// Adds variable `vi` (value reference `vr`, type `ty`); returns its slot.
    fn watch(&mut self, vi: usize, vr: u32, ty: VarType) -> Option<usize> {
        if let Some(&s) = self.slot_of.get(&vi) {
            return Some(s);
        }
        let pos = match ty {
            VarType::Real => {
                self.real_vrs.push(vr);
                self.real.push(0.0);
                self.real.len() - 1
            }
            VarType::Integer => {
                self.int_vrs.push(vr);
                self.int.push(0);
                self.int.len() - 1
            }
            VarType::Boolean => {
                self.bool_vrs.push(vr);
                self.bools.push(false);
                self.bools.len() - 1
            }
            VarType::String => return None,
        };
        self.slots.push((ty, pos));
        self.slot_of.insert(vi, self.slots.len() - 1);
        Some(self.slots.len() - 1)
    }

    fn value(&self, slot: usize) -> f64 {
        let (ty, pos) = self.slots[slot];
        match ty {
            VarType::Real => self.real[pos],
            VarType::Integer => f64::from(self.int[pos]),
            VarType::Boolean => f64::from(u8::from(self.bools[pos])),
            VarType::String => f64::NAN,
        }
    }

    fn read(&mut self, inst: &mut Instance) -> Result<(), FmiError> {
        inst.get_real(&self.real_vrs, &mut self.real)?;
        inst.get_integer(&self.int_vrs, &mut self.int)?;
        inst.get_boolean(&self.bool_vrs, &mut self.bools)?;
        if self.warn && self.real.iter().any(|v| !v.is_finite()) {
            self.report_non_finite(inst.time());
        }
        Ok(())
    }

    #[cold]
    fn report_non_finite(&mut self, t: f64) {
        for (i, v) in self.real.iter().enumerate() {
            if !v.is_finite() && !self.reported[i] {
                self.reported[i] = true;
                eprintln!(
                    "warning: {} is {v} after the step from t = {t} (reported once per variable)",
                    self.real_names[i]
                );
            }
        }
    }
}

/// Per-component input bindings: destination value references and the source sample slots.
#[derive(Default)]
struct Inputs {
    real_vrs: Vec<u32>,
    real_src: Vec<(usize, usize)>,
    real: Vec<f64>,
    int_vrs: Vec<u32>,
    int_src: Vec<(usize, usize)>,
    int: Vec<i32>,
    bool_vrs: Vec<u32>,
    bool_src: Vec<(usize, usize)>,
    bools: Vec<bool>,
}

impl Inputs {
    fn gather(&mut self, samples: &[Sample]) {
        for (dst, &(c, p)) in self.real.iter_mut().zip(&self.real_src) {
            *dst = samples[c].real[p];
        }
        for (dst, &(c, p)) in self.int.iter_mut().zip(&self.int_src) {
            *dst = samples[c].int[p];
        }
        for (dst, &(c, p)) in self.bools.iter_mut().zip(&self.bool_src) {
            *dst = samples[c].bools[p];
        }
    }

    fn apply(&self, inst: &mut Instance) -> Result<(), FmiError> {
        // Only the types that have inputs: no call per step for the others.
        if !self.real_vrs.is_empty() {
            inst.set_real(&self.real_vrs, &self.real)?;
        }
        if !self.int_vrs.is_empty() {
            inst.set_integer(&self.int_vrs, &self.int)?;
        }
        if !self.bool_vrs.is_empty() {
            inst.set_boolean(&self.bool_vrs, &self.bools)?;
        }
        Ok(())
    }
}

/// Called at t0 (`after_step` false) and after every step `k` with the current samples.
type RecordFn<'a> = dyn FnMut(f64, &[Sample], bool, u64) -> Result<()> + 'a;

/// Everything shared (read-only) by the episode threads.
struct Engine<'a> {
    plan: &'a Plan,
    /// Per component: `Some(solver)` when it runs as Model Exchange.
    solvers: Vec<Option<SolverConfig>>,
    schedule: Schedule,
    algorithm: Algorithm,
    /// Sample layout per component (cloned per episode).
    layout: Vec<Vec<(usize, u32, VarType)>>,
    /// Typed positions of each connection's source, per destination component.
    input_sources: Vec<Vec<(VarType, u32, usize, usize)>>,
    columns: Vec<Probe>,
    learners: Vec<LearnerProbe>,
    integers: Vec<(String, Probe)>,
    booleans: Vec<(String, Probe)>,
    /// Components with an Integer parameter `seed`: (component, variable index, base value).
    seeds: Vec<(usize, usize, i32)>,
    seed_base: Option<i32>,
    decimate: u64,
    summary_window: Option<u64>,
    output: Option<PathBuf>,
    column_names: Vec<String>,
    keep_series: bool,
    log_fmi_calls: bool,
    verbosity: Verbosity,
    /// Inputs fed from `--input`.
    file_inputs: Option<&'a BoundInputs>,
}

/// A `Write` shared by the instances of one episode (the `--log-fmi-calls` file).
#[derive(Clone)]
struct SharedWriter(Arc<Mutex<Box<dyn Write + Send>>>);

impl Write for SharedWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().map_or(Ok(buf.len()), |mut w| w.write(buf))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.lock().map_or(Ok(()), |mut w| w.flush())
    }
}

impl Engine<'_> {
    fn samples(&self) -> Vec<Sample> {
        self.layout
            .iter()
            .enumerate()
            .map(|(c, vars)| {
                let mut s = Sample::new();
                let comp = &self.plan.components[c];
                for &(vi, vr, ty) in vars {
                    let before = s.real.len();
                    s.watch(vi, vr, ty);
                    if s.real.len() > before {
                        let var = &comp.fmu.model_description().variables[vi].name;
                        s.real_names.push(format!("{}.{var}", comp.name));
                    }
                }
                s.reported = vec![false; s.real.len()];
                s.warn = self.verbosity >= Verbosity::Warning;
                s
            })
            .collect()
    }

    fn inputs(&self, samples: &[Sample]) -> Vec<Inputs> {
        self.input_sources
            .iter()
            .map(|list| {
                let mut inp = Inputs::default();
                for &(ty, vr, c, slot) in list {
                    let (_, pos) = samples[c].slots[slot];
                    match ty {
                        VarType::Real => {
                            inp.real_vrs.push(vr);
                            inp.real_src.push((c, pos));
                            inp.real.push(0.0);
                        }
                        VarType::Integer => {
                            inp.int_vrs.push(vr);
                            inp.int_src.push((c, pos));
                            inp.int.push(0);
                        }
                        VarType::Boolean => {
                            inp.bool_vrs.push(vr);
                            inp.bool_src.push((c, pos));
                            inp.bools.push(false);
                        }
                        VarType::String => {}
                    }
                }
                inp
            })
            .collect()
    }

    fn episode_seed(&self, episode: usize) -> Option<i32> {
        let k = i32::try_from(episode).ok()?;
        match self.seed_base {
            Some(b) => b.checked_add(k),
            None => self
                .seeds
                .first()
                .and_then(|&(_, _, base)| base.checked_add(k)),
        }
    }

    fn run_episode(
        &self,
        episode: usize,
        cancel: &AtomicBool,
        progress: Option<&indicatif::ProgressBar>,
    ) -> Result<EpisodeResult> {
        let started = Instant::now();
        // Episodes are numbered from 1, as in `uris experiment`; seeds are base + index.
        let number = episode + 1;
        let call_log = if self.log_fmi_calls {
            let w: Box<dyn Write + Send> = match &self.output {
                Some(dir) => {
                    let path = dir.join(format!("fmi_calls_{number}.log"));
                    Box::new(BufWriter::new(
                        fs::File::create(&path).map_err(|e| Error::io(&path, e))?,
                    ))
                }
                None => Box::new(std::io::stderr()),
            };
            Some(SharedWriter(Arc::new(Mutex::new(w))))
        } else {
            None
        };
        let mut csv = match &self.output {
            Some(dir) => {
                let path = dir.join(format!("episode_{number}.csv"));
                let f = fs::File::create(&path).map_err(|e| Error::io(&path, e))?;
                Some((
                    path,
                    CsvWriter::new(BufWriter::with_capacity(1 << 20, f), &self.column_names)
                        .map_err(|e| Error::io(dir, e))?,
                ))
            }
            None => None,
        };

        let plan = self.plan;
        let mut insts: Vec<Instance> = Vec::with_capacity(plan.components.len());
        for (ci, c) in plan.components.iter().enumerate() {
            let options = InstanceOptions {
                verbosity: self.verbosity,
                call_log: call_log
                    .clone()
                    .map(|w| Box::new(w) as Box<dyn Write + Send>),
                model_exchange: self.solvers[ci],
            };
            match c.fmu.instantiate(&c.name, options) {
                Ok(i) => insts.push(i),
                Err(e) => {
                    drop(insts);
                    return Err(e.into());
                }
            }
        }
        let mut initialized = vec![false; insts.len()];
        let seed = if self.seed_base.is_some() || episode > 0 {
            self.episode_seed(episode)
        } else {
            None
        };
        let mut times = Vec::new();
        let mut series: Vec<Vec<f64>> = vec![Vec::new(); self.columns.len()];
        // The recorded row, one buffer for the episode (no allocation per step).
        let mut row: Vec<f64> = Vec::with_capacity(self.columns.len());
        let mut acc = SummaryAccumulator::new(
            self.learners.clone(),
            self.integers.clone(),
            self.booleans.clone(),
        )
        .with_window(self.summary_window, self.schedule.len());

        let outcome = self.simulate(
            &mut insts,
            &mut initialized,
            seed,
            cancel,
            progress,
            &mut |t, samples: &[Sample], after_step: bool, k: u64| -> Result<()> {
                if after_step {
                    acc.step(|p| samples[p.component].value(p.slot));
                } else {
                    acc.initial(|p| samples[p.component].value(p.slot));
                }
                let last = after_step && k + 1 == self.schedule.len();
                let index = if after_step { k + 1 } else { 0 };
                if index % self.decimate == 0 || last {
                    row.clear();
                    row.extend(
                        self.columns
                            .iter()
                            .map(|p| samples[p.component].value(p.slot)),
                    );
                    if let Some((path, w)) = csv.as_mut() {
                        w.row(t, &row).map_err(|e| Error::io(path.as_path(), e))?;
                    }
                    if self.keep_series {
                        times.push(t);
                        for (s, v) in series.iter_mut().zip(&row) {
                            s.push(*v);
                        }
                    }
                }
                Ok(())
            },
        );

        let (summary_samples, ended_by) = match outcome {
            Ok(done) => done,
            Err(e) => {
                let failing = match &e {
                    Error::Fmi(f) => Some((f.instance.clone(), f.status)),
                    _ => None,
                };
                for (i, inst) in insts.iter_mut().enumerate() {
                    let is_failing = failing.as_ref().is_some_and(|(n, _)| n == inst.name());
                    let may_terminate = initialized[i]
                        && !inst.is_fatal()
                        && (!is_failing
                            || failing
                                .as_ref()
                                .is_some_and(|(_, s)| *s == ErrorStatus::Discard));
                    if may_terminate {
                        let _ = inst.terminate();
                    }
                }
                drop(insts);
                return Err(e);
            }
        };
        let summary = acc.finish(|p| summary_samples[p.component].value(p.slot));
        let model_exchange = insts
            .iter()
            .filter_map(|i| {
                i.model_exchange_stats().map(|(_, stats)| MeEpisodeStats {
                    component: i.name().to_owned(),
                    stats,
                })
            })
            .collect();
        let mut first_err = None;
        for inst in &mut insts {
            if let Err(e) = inst.terminate() {
                first_err.get_or_insert(e);
            }
        }
        drop(insts);
        if let Some(e) = first_err {
            return Err(e.into());
        }
        if let Some((path, w)) = csv.take() {
            w.finish().map_err(|e| Error::io(path, e))?;
        }
        Ok(EpisodeResult {
            episode: number,
            seed,
            wall_seconds: started.elapsed().as_secs_f64(),
            ended_by,
            model_exchange,
            summary,
            times,
            series,
        })
    }

    /// Instantiated instances → initialized → stepped to the stop time, or until an FMU ends
    /// the simulation. Returns the last samples and who ended it early, if anyone did.
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        insts: &mut [Instance],
        initialized: &mut [bool],
        seed: Option<i32>,
        cancel: &AtomicBool,
        progress: Option<&indicatif::ProgressBar>,
        record: &mut RecordFn<'_>,
    ) -> Result<(Vec<Sample>, Option<EndedBy>)> {
        let sch = self.schedule;
        let plan = self.plan;
        for (ci, inst) in insts.iter_mut().enumerate() {
            inst.setup_experiment(None, sch.t0, Some(sch.stop))?;
            let md = plan.components[ci].fmu.model_description();
            for (vi, value) in &plan.components[ci].parameters {
                set_value(inst, md.variables[*vi].value_reference, value)?;
            }
            if let Some(s) = seed {
                for &(c, vi, _) in &self.seeds {
                    if c == ci {
                        inst.set_integer(&[md.variables[vi].value_reference], &[s])?;
                    }
                }
            }
        }
        for (ci, inst) in insts.iter_mut().enumerate() {
            inst.enter_initialization_mode()?;
            self.apply_file_inputs(ci, sch.t0, inst)?;
        }
        for (i, inst) in insts.iter_mut().enumerate() {
            inst.exit_initialization_mode()?;
            initialized[i] = true;
        }
        let mut samples = self.samples();
        let mut inputs = self.inputs(&samples);
        for (s, inst) in samples.iter_mut().zip(insts.iter_mut()) {
            s.read(inst)?;
        }
        record(sch.t0, &samples, false, 0)?;
        let n = sch.len();
        for k in 0..n {
            let (t, h) = sch.step(k);
            let ended = |ci: usize, time: f64| EndedBy {
                component: plan.components[ci].name.clone(),
                time,
                steps: k,
            };
            match self.algorithm {
                Algorithm::GaussSeidel => {
                    for &ci in &plan.order {
                        inputs[ci].gather(&samples);
                        inputs[ci].apply(&mut insts[ci])?;
                        self.apply_file_inputs(ci, t, &mut insts[ci])?;
                        if let Some(at) = step(&mut insts[ci], t, h)? {
                            return Ok((samples, Some(ended(ci, at))));
                        }
                        samples[ci].read(&mut insts[ci])?;
                    }
                }
                Algorithm::Jacobi => {
                    for inp in &mut inputs {
                        inp.gather(&samples);
                    }
                    for &ci in &plan.order {
                        inputs[ci].apply(&mut insts[ci])?;
                        self.apply_file_inputs(ci, t, &mut insts[ci])?;
                        if let Some(at) = step(&mut insts[ci], t, h)? {
                            return Ok((samples, Some(ended(ci, at))));
                        }
                    }
                    for (s, inst) in samples.iter_mut().zip(insts.iter_mut()) {
                        s.read(inst)?;
                    }
                }
            }
            record(sch.end(k), &samples, true, k)?;
            if k % 256 == 255 {
                if let Some(p) = progress {
                    p.inc(256);
                }
                if cancel.load(Ordering::Relaxed) {
                    return Err(Error::Other(
                        "cancelled because another episode failed".into(),
                    ));
                }
            }
        }
        if let Some(p) = progress {
            p.inc(n % 256);
        }
        Ok((samples, None))
    }
}

impl Engine<'_> {
    fn apply_file_inputs(&self, ci: usize, t: f64, inst: &mut Instance) -> Result<(), FmiError> {
        self.file_inputs.map_or(Ok(()), |f| f.apply(ci, t, inst))
    }
}

/// One `fmi2DoStep`; `Some(last successful time)` when the FMU ended the simulation.
fn step(inst: &mut Instance, t: f64, h: f64) -> Result<Option<f64>, FmiError> {
    let status =
        match inst.do_step(t, h, true) {
            Ok(status) => status,
            Err(e) if e.status == ErrorStatus::Discard => {
                return match inst.terminated_by_fmu() {
                    Some(at) => Ok(Some(at)),
                    None => Err(FmiError {
                        message: Some(format!(
                        "{}fmi2Terminated is false: the FMU rejected the step without ending the \
                         simulation, and a fixed-step master cannot retry it with a shorter step",
                        e.message.as_ref().map_or(String::new(), |m| format!("{m}; "))
                    )),
                        ..e
                    }),
                };
            }
            Err(e) => return Err(e),
        };
    match status {
        Status::Ok | Status::Warning => Ok(None),
        Status::Pending => Err(FmiError {
            status: ErrorStatus::Error,
            call: "fmi2DoStep",
            instance: inst.name().to_owned(),
            time: t,
            message: Some("returned fmi2Pending, but asynchronous steps are not supported".into()),
        }),
    }
}

fn set_value(inst: &mut Instance, vr: u32, value: &Value) -> Result<Status, FmiError> {
    match value {
        Value::Real(v) => inst.set_real(&[vr], &[*v]),
        Value::Integer(v) => inst.set_integer(&[vr], &[*v]),
        Value::Boolean(v) => inst.set_boolean(&[vr], &[*v]),
        Value::String(v) => inst.set_string(&[vr], &[v.as_str()]),
    }
}

/// Opens each distinct FMU of the system once (components naming the same file share it).
fn open_fmus(
    loaded: &LoadedSystem,
    fmu_dirs: &[PathBuf],
    cfg: &RunConfig,
) -> Result<Vec<Arc<Fmu>>> {
    let mut by_path: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
    let mut out = Vec::new();
    for comp in &loaded.description.components {
        let path = loaded.resolve_source(comp, fmu_dirs)?;
        let key = fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        let fmu = match by_path.get(&key) {
            Some(f) => Arc::clone(f),
            None => {
                let f = Arc::new(if cfg.isolate {
                    let timeout = cfg.fmu_timeout.map(std::time::Duration::from_secs_f64);
                    Fmu::open_isolated(&path, timeout)?
                } else {
                    Fmu::open(&path)?
                });
                by_path.insert(key, Arc::clone(&f));
                f
            }
        };
        out.push(fmu);
    }
    Ok(out)
}

/// Binds the system to its FMUs once per set of start values, without instantiating anything:
/// the checks `run_system` makes before its first episode (every variable exists, can be set,
/// and its value has the variable's type), for many configurations at the cost of one unpacking.
pub fn check_params(
    source: &SystemSource,
    fmu_dirs: &[PathBuf],
    param_sets: &[Vec<ParamOverride>],
) -> Result<()> {
    let loaded = match source {
        SystemSource::DefaultUris => LoadedSystem::default_uris()?,
        SystemSource::Path(p) => LoadedSystem::load(p)?,
    };
    let fmus = open_fmus(&loaded, fmu_dirs, &RunConfig::default())?;
    for params in param_sets {
        system::bind(&loaded.description, &loaded.origin, fmus.clone(), params)?;
    }
    Ok(())
}

/// Refuses (unless `cfg.force`) a run that would write more than [`MAX_OUTPUT_BYTES`] of CSV
/// (about 16 bytes per value) or make more than [`MAX_FMU_STEPS`] FMU steps, naming the figures
/// and what to change.
fn check_size(
    cfg: &RunConfig,
    schedule: &Schedule,
    components: usize,
    columns: usize,
) -> Result<()> {
    if cfg.force {
        return Ok(());
    }
    let episodes = cfg.episodes.max(1) as f64;
    let steps = schedule.len() as f64;
    let fmu_steps = steps * components as f64 * episodes;
    if fmu_steps > MAX_FMU_STEPS {
        return Err(Error::Config(format!(
            "this run makes {fmu_steps:.2e} FMU steps ({steps:.0} steps x {components} components x \
             {episodes} episodes), which takes days: use a longer --step or a shorter --stop-time, \
             or --force"
        )));
    }
    if cfg.output.is_some() {
        let rows = (steps / cfg.decimate.max(1) as f64).ceil() + 1.0;
        let bytes = rows * (columns as f64 + 1.0) * 16.0 * episodes;
        if bytes > MAX_OUTPUT_BYTES {
            return Err(Error::Config(format!(
                "this run would write about {:.0} GB of CSV ({rows:.0} rows x {} columns x \
                 {episodes} episodes): record fewer points (--decimate), fewer variables \
                 (--variables), or give --force",
                bytes / 1e9,
                columns + 1
            )));
        }
    }
    Ok(())
}

/// Removes what an earlier run wrote into `dir` (`episode_<k>.csv`, `fmi_calls_<k>.log`,
/// `summary.json`), so that a run with fewer episodes leaves no stale files beside its own.
/// Nothing else in the directory is touched.
fn remove_earlier_results(dir: &Path) -> Result<()> {
    let ours = |name: &str| {
        let numbered = |prefix: &str, suffix: &str| {
            name.strip_prefix(prefix)
                .and_then(|r| r.strip_suffix(suffix))
                .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
        };
        name == "summary.json" || numbered("episode_", ".csv") || numbered("fmi_calls_", ".log")
    };
    for entry in fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name();
        if name.to_str().is_some_and(ours) && entry.path().is_file() {
            fs::remove_file(entry.path()).map_err(|e| Error::io(entry.path(), e))?;
        }
    }
    Ok(())
}

/// fmpy's default output interval (`fmpy.util.auto_interval`): a power of ten near t/1000,
/// scaled by 1/5 … 5 so that t is divided into 500 to 1000 steps. `None` stays out: t > 0.
#[must_use]
pub fn auto_interval(t: f64) -> f64 {
    let mut h = 10f64.powf(t.log10().round_ties_even() - 3.0);
    let n = t / h;
    if n >= 2500.0 {
        h *= 5.0;
    } else if n >= 2000.0 {
        h *= 4.0;
    } else if n >= 1000.0 {
        h *= 2.0;
    } else if n <= 200.0 {
        h /= 5.0;
    } else if n <= 250.0 {
        h /= 4.0;
    } else if n <= 500.0 {
        h /= 2.0;
    }
    h
}

/// Default FMU directories: `target/fmu` under the current directory and under the workspace.
#[must_use]
pub fn default_fmu_dirs() -> Vec<PathBuf> {
    let mut v = vec![PathBuf::from("target/fmu")];
    let ws = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fmu");
    if !v.contains(&ws) {
        v.push(ws);
    }
    v
}

/// Loads, binds and runs a system for every episode; writes results when `output` is set.
pub fn run_system(cfg: &RunConfig) -> Result<RunResult> {
    cfg.validate()?;
    let started = Instant::now();
    let loaded = match &cfg.system {
        SystemSource::DefaultUris => LoadedSystem::default_uris()?,
        SystemSource::Path(p) => LoadedSystem::load(p)?,
    };
    let fmu_dirs = if cfg.fmu_dirs.is_empty() {
        default_fmu_dirs()
    } else {
        cfg.fmu_dirs.clone()
    };
    let fmus = open_fmus(&loaded, &fmu_dirs, cfg)?;

    let mut overrides = cfg.params.clone();
    if let Some(c) = cfg.coordination {
        let mut any = false;
        for (comp, fmu) in loaded.description.components.iter().zip(&fmus) {
            let v = fmu.model_description().variable("coordination");
            if v.is_some_and(|v| v.ty == VarType::Integer && v.causality == Causality::Parameter) {
                any = true;
                overrides.insert(
                    0,
                    ParamOverride {
                        component: comp.name.clone(),
                        variable: "coordination".into(),
                        value: c.to_string(),
                    },
                );
            }
        }
        if !any {
            return Err(Error::Config(
                "--coordination: no component has an Integer parameter `coordination`".into(),
            ));
        }
    }
    let mut plan = system::bind(&loaded.description, &loaded.origin, fmus, &overrides)?;
    if let Some(order) = &cfg.order {
        plan.set_order(order).map_err(Error::Config)?;
    }
    if cfg.algorithm == Algorithm::GaussSeidel {
        if let Some(cycle) = &plan.algebraic_loop {
            return Err(SystemError::AlgebraicLoop {
                cycle: cycle.clone(),
            }
            .into());
        }
    }
    let file_inputs = match &cfg.input {
        Some(path) => Some(InputTable::read(path)?.bind(&plan)?),
        None => None,
    };
    if let Some(f) = &file_inputs {
        let fed: Vec<String> = f
            .fed_inputs()
            .map(|n| format!("input {n} is not connected"))
            .collect();
        plan.warnings
            .retain(|w| !fed.iter().any(|p| w.starts_with(p.as_str())));
    }
    if cfg.verbosity >= Verbosity::Warning {
        for w in &plan.warnings {
            eprintln!("warning: {w}");
        }
    }

    // Experiment: command line, then the system, then the first FMU's DefaultExperiment.
    let fmu_de = plan
        .components
        .iter()
        .find_map(|c| c.fmu.model_description().default_experiment);
    let de = loaded.description.default_experiment;
    let t0 = cfg
        .start_time
        .or(de.start_time)
        .or(fmu_de.and_then(|d| d.start_time))
        .unwrap_or(0.0);
    // Where neither says, fmpy's defaults: stop = start + 1 s, and a round step giving 500 to
    // 1000 steps (`fmpy.util.auto_interval`); each choice is said in one line.
    let mut notes = Vec::new();
    let stop = match cfg
        .stop_time
        .or(de.stop_time)
        .or(fmu_de.and_then(|d| d.stop_time))
    {
        Some(stop) => stop,
        None => {
            notes.push(format!(
                "no stop time (--stop-time, or a DefaultExperiment of the system or an FMU): \
                 running to {} s, fmpy's default of start + 1 s",
                t0 + 1.0
            ));
            t0 + 1.0
        }
    };
    let h = match cfg
        .step
        .or(de.step_size)
        .or(fmu_de.and_then(|d| d.step_size))
    {
        Some(h) => h,
        None => {
            let h = auto_interval(stop - t0);
            notes.push(format!(
                "no step size (--step, or a DefaultExperiment of the system or an FMU): \
                 {h} s, fmpy's rule (a round step giving 500 to 1000 steps)"
            ));
            h
        }
    };
    if cfg.verbosity >= Verbosity::Warning {
        for n in &notes {
            eprintln!("note: {n}");
        }
    }
    let schedule = Schedule::new(t0, h, stop).map_err(Error::Config)?;
    let interfaces = choose_interfaces(&plan, &cfg.interface)?;
    let solver = SolverConfig {
        method: cfg.solver.unwrap_or_default(),
        rtol: cfg.rtol.unwrap_or(1e-6),
        atol: cfg.atol,
        step: cfg.solver_step.unwrap_or(h.min((stop - t0) / 1000.0)),
    };
    solver.validate().map_err(Error::Config)?;
    let any_me = interfaces.contains(&Interface::ModelExchange);
    if !any_me {
        for (flag, given) in [
            ("--solver", cfg.solver.is_some()),
            ("--solver-step", cfg.solver_step.is_some()),
            ("--rtol", cfg.rtol.is_some()),
            ("--atol", cfg.atol.is_some()),
        ] {
            if given {
                return Err(Error::Config(format!(
                    "{flag} applies to Model Exchange components, and every component of this run \
                     is Co-Simulation (choose Model Exchange with --interface me)"
                )));
            }
        }
    }
    if !solver.method.is_adaptive() && (cfg.rtol.is_some() || cfg.atol.is_some()) {
        return Err(Error::Config(format!(
            "--rtol and --atol apply to the adaptive solver dopri5, not to {}",
            solver.method
        )));
    }
    if solver.method.is_adaptive() && cfg.solver_step.is_some() {
        return Err(Error::Config(
            "--solver-step applies to the fixed-step solvers euler and rk4, not to dopri5".into(),
        ));
    }
    let solvers: Vec<Option<SolverConfig>> = interfaces
        .iter()
        .map(|i| (*i == Interface::ModelExchange).then_some(solver))
        .collect();
    if cfg.isolate && cfg.verbosity >= Verbosity::Warning {
        for (c, i) in plan.components.iter().zip(&interfaces) {
            if *i == Interface::ModelExchange {
                eprintln!(
                    "warning: {} runs as Model Exchange, which --isolate does not isolate (its \
                     instances run in the master's process)",
                    c.name
                );
            }
        }
    }

    for c in &plan.components {
        let cs = c.fmu.model_description().co_simulation.as_ref();
        if cs.is_some_and(|cs| !cs.can_handle_variable_communication_step_size)
            && schedule.step(schedule.len() - 1).1 != h
        {
            eprintln!(
                "warning: {} cannot handle variable communication step sizes, but the last step is shorter ({})",
                c.name,
                schedule.step(schedule.len() - 1).1
            );
        }
    }

    // Sample layout: every non-String output, connection sources, recorded variables.
    let n = plan.components.len();
    let mut layout: Vec<Vec<(usize, u32, VarType)>> = vec![Vec::new(); n];
    let mut slot_of: Vec<HashMap<usize, usize>> = vec![HashMap::new(); n];
    let mut watch =
        |c: usize, vi: usize, layout: &mut Vec<Vec<(usize, u32, VarType)>>| -> Option<usize> {
            if let Some(&s) = slot_of[c].get(&vi) {
                return Some(s);
            }
            let v = &plan.components[c].fmu.model_description().variables[vi];
            if v.ty == VarType::String {
                return None;
            }
            layout[c].push((vi, v.value_reference, v.ty));
            slot_of[c].insert(vi, layout[c].len() - 1);
            Some(layout[c].len() - 1)
        };
    let mut output_columns = Vec::new();
    for (ci, c) in plan.components.iter().enumerate() {
        for (vi, v) in c.fmu.model_description().variables.iter().enumerate() {
            if v.causality == Causality::Output {
                if let Some(slot) = watch(ci, vi, &mut layout) {
                    output_columns.push((
                        format!("{}.{}", c.name, v.name),
                        Probe {
                            component: ci,
                            slot,
                        },
                    ));
                }
            }
        }
    }
    let mut input_sources: Vec<Vec<(VarType, u32, usize, usize)>> = vec![Vec::new(); n];
    for conn in &plan.connections {
        let (sc, sv) = conn.from;
        let (dc, dv) = conn.to;
        let Some(slot) = watch(sc, sv, &mut layout) else {
            return Err(Error::Config(format!(
                "connection {} -> {}: String connections are not supported",
                plan.endpoint_name(conn.from),
                plan.endpoint_name(conn.to)
            )));
        };
        let vr = plan.components[dc].fmu.model_description().variables[dv].value_reference;
        input_sources[dc].push((conn.ty, vr, sc, slot));
    }
    let (column_names, columns): (Vec<String>, Vec<Probe>) = match &cfg.variables {
        None => output_columns.iter().cloned().unzip(),
        Some(list) => {
            let mut names = Vec::new();
            let mut probes = Vec::new();
            for item in list {
                let (comp, var) = item.split_once('.').unwrap_or((item.as_str(), ""));
                let ci =
                    plan.component_index(comp)
                        .ok_or_else(|| SystemError::UnknownComponent {
                            source_name: loaded.origin.clone(),
                            component: comp.to_owned(),
                            context: "--variables".into(),
                        })?;
                let md = plan.components[ci].fmu.model_description();
                let vi = md
                    .variables
                    .iter()
                    .position(|v| v.name == var)
                    .ok_or_else(|| SystemError::UnknownVariable {
                        component: comp.to_owned(),
                        fmu: plan.components[ci].fmu.path().display().to_string(),
                        variable: var.to_owned(),
                        context: "--variables".into(),
                    })?;
                let slot = watch(ci, vi, &mut layout).ok_or_else(|| {
                    Error::Config(format!(
                        "--variables {item}: String variables cannot be recorded"
                    ))
                })?;
                names.push(item.clone());
                probes.push(Probe {
                    component: ci,
                    slot,
                });
            }
            (names, probes)
        }
    };

    // Summary probes, found by output names.
    let mut learners = Vec::new();
    let mut integers = Vec::new();
    let mut booleans = Vec::new();
    for (ci, c) in plan.components.iter().enumerate() {
        let md = c.fmu.model_description();
        let output_slot = |name: &str| -> Option<usize> {
            let vi = md
                .variables
                .iter()
                .position(|v| v.name == name && v.causality == Causality::Output)?;
            slot_of_get(&layout[ci], vi)
        };
        for v in &md.variables {
            if v.causality != Causality::Output {
                continue;
            }
            if let Some(p) = v.name.strip_suffix("_avg_reward") {
                let probe = |slot| Probe {
                    component: ci,
                    slot,
                };
                if let (Some(a), Some(nq), Some(act)) = (
                    output_slot(&v.name),
                    output_slot(&format!("{p}_null_q")),
                    output_slot(&format!("{p}_active_share")),
                ) {
                    learners.push(LearnerProbe {
                        component: c.name.clone(),
                        prefix: p.to_owned(),
                        avg_reward: probe(a),
                        null_q: probe(nq),
                        active_share: probe(act),
                        reward: output_slot(&format!("{p}_reward")).map(probe),
                        control_level: output_slot(&format!("cl_{p}")).map(probe),
                    });
                }
            }
            match v.ty {
                VarType::Integer if !v.is_enumeration => {
                    if let Some(s) = output_slot(&v.name) {
                        integers.push((
                            format!("{}.{}", c.name, v.name),
                            Probe {
                                component: ci,
                                slot: s,
                            },
                        ));
                    }
                }
                VarType::Boolean => {
                    if let Some(s) = output_slot(&v.name) {
                        booleans.push((
                            format!("{}.{}", c.name, v.name),
                            Probe {
                                component: ci,
                                slot: s,
                            },
                        ));
                    }
                }
                _ => {}
            }
        }
    }

    // Seeds: every Integer parameter named `seed`.
    let mut seeds = Vec::new();
    for (ci, c) in plan.components.iter().enumerate() {
        let md = c.fmu.model_description();
        if let Some(vi) = md.variables.iter().position(|v| {
            v.name == "seed" && v.ty == VarType::Integer && v.causality == Causality::Parameter
        }) {
            let base = c
                .parameters
                .iter()
                .find(|(i, _)| *i == vi)
                .and_then(|(_, v)| match v {
                    Value::Integer(s) => Some(*s),
                    _ => None,
                })
                .or_else(|| match md.variables[vi].start {
                    Some(Value::Integer(s)) => Some(s),
                    _ => None,
                })
                .unwrap_or(0);
            seeds.push((ci, vi, base));
        }
    }

    check_size(cfg, &schedule, plan.components.len(), column_names.len())?;
    if let Some(dir) = &cfg.output {
        fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        remove_earlier_results(dir)?;
    }

    let engine = Engine {
        plan: &plan,
        solvers: solvers.clone(),
        schedule,
        algorithm: cfg.algorithm,
        layout,
        input_sources,
        columns,
        learners,
        integers,
        booleans,
        seeds,
        seed_base: cfg.seed,
        decimate: cfg.decimate,
        summary_window: cfg.summary_window,
        output: cfg.output.clone(),
        column_names: column_names.clone(),
        keep_series: cfg.keep_series,
        log_fmi_calls: cfg.log_fmi_calls,
        verbosity: cfg.verbosity,
        file_inputs: file_inputs.as_ref(),
    };

    let once_per_process = plan.components.iter().any(|c| {
        c.fmu
            .model_description()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process)
    });
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let mut jobs = cfg.jobs.unwrap_or(cores).min(cfg.episodes).max(1);
    if once_per_process && jobs > 1 {
        eprintln!("warning: an FMU can be instantiated only once per process: episodes run one after another");
        jobs = 1;
    }
    let own_progress = cfg.progress_bar.is_none();
    let progress = cfg.progress_bar.clone().or_else(|| {
        (cfg.progress && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new(schedule.len() * cfg.episodes as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% {pos}/{len} steps, eta {eta}",
            ) {
                bar.set_style(style);
            }
            bar
        })
    });

    let next = std::sync::atomic::AtomicUsize::new(0);
    let cancel = AtomicBool::new(false);
    let results: Mutex<Vec<(usize, Result<EpisodeResult>)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let e = next.fetch_add(1, Ordering::SeqCst);
                if e >= cfg.episodes || cancel.load(Ordering::Relaxed) {
                    break;
                }
                let r = engine.run_episode(e, &cancel, progress.as_ref());
                // Isolated FMUs cannot take the master down: the other episodes go on.
                if r.is_err() && !cfg.isolate {
                    cancel.store(true, Ordering::Relaxed);
                }
                if let Ok(mut g) = results.lock() {
                    g.push((e, r));
                }
            });
        }
    });
    if let Some(p) = progress.as_ref().filter(|_| own_progress) {
        p.finish_and_clear();
    }
    let mut episodes = Vec::new();
    let mut failures: Vec<(usize, Error)> = Vec::new();
    for (e, r) in results.into_inner().unwrap_or_default() {
        match r {
            Ok(ep) => episodes.push(ep),
            Err(Error::Other(m)) if m.starts_with("cancelled") => {}
            Err(err) => failures.push((e + 1, err)),
        }
    }
    episodes.sort_by_key(|e| e.episode);
    failures.sort_by_key(|f| f.0);

    let result = RunResult {
        system: loaded.description.name.clone(),
        algorithm: cfg.algorithm,
        start_time: t0,
        stop_time: stop,
        step: h,
        steps: schedule.len(),
        // Jacobi has no order: every component steps on the outputs at t_n, so every
        // connection is delayed by a step.
        order: match cfg.algorithm {
            Algorithm::GaussSeidel => plan
                .order
                .iter()
                .map(|&i| plan.components[i].name.clone())
                .collect(),
            Algorithm::Jacobi => Vec::new(),
        },
        delayed_connections: match cfg.algorithm {
            Algorithm::GaussSeidel => plan.delayed.clone(),
            Algorithm::Jacobi => (0..plan.connections.len()).collect(),
        }
        .into_iter()
        .map(|i| {
            let c = plan.connections[i];
            format!(
                "{} -> {}",
                plan.endpoint_name(c.from),
                plan.endpoint_name(c.to)
            )
        })
        .collect(),
        model_exchange: plan
            .components
            .iter()
            .zip(&solvers)
            .filter_map(|(c, s)| {
                s.map(|solver| ComponentInterface {
                    component: c.name.clone(),
                    interface: Interface::ModelExchange,
                    solver,
                })
            })
            .collect(),
        warnings: plan.warnings.iter().cloned().chain(notes).collect(),
        columns: column_names,
        wall_seconds: started.elapsed().as_secs_f64(),
        mean: mean_summary(&episodes.iter().map(|e| &e.summary).collect::<Vec<_>>()),
        failed: failures
            .iter()
            .map(|(episode, e)| FailedEpisode {
                episode: *episode,
                error: e.to_string(),
            })
            .collect(),
        episodes,
    };
    if let Some(dir) = &cfg.output {
        let path = dir.join("summary.json");
        let text = serde_json::to_string_pretty(&result)
            .map_err(|e| Error::Other(format!("summary.json: {e}")))?;
        fs::write(&path, text + "\n").map_err(|e| Error::io(&path, e))?;
    }
    // The first failure is the run's error; what the others computed is written above.
    if let Some((episode, err)) = failures.into_iter().next() {
        if cfg.episodes > 1 {
            return Err(Error::Other(format!(
                "episode {episode}: {err} ({} of {} episodes completed{})",
                result.episodes.len(),
                cfg.episodes,
                cfg.output
                    .as_ref()
                    .map_or(String::new(), |d| format!("; results in {}", d.display()))
            )));
        }
        return Err(err);
    }
    Ok(result)
}

/// The interface of each component under `choice` (see [`InterfaceChoice`]).
fn choose_interfaces(plan: &Plan, choice: &InterfaceChoice) -> Result<Vec<Interface>> {
    for (name, _) in &choice.components {
        if plan.component_index(name).is_none() {
            return Err(Error::Config(format!(
                "--interface: unknown component {name:?}"
            )));
        }
    }
    let mut out = Vec::with_capacity(plan.components.len());
    let mut first_refusal = None;
    for c in &plan.components {
        let own = choice
            .components
            .iter()
            .rev()
            .find(|(n, _)| *n == c.name)
            .map(|(_, i)| *i);
        let i = match (own, choice.all) {
            (Some(i), _) => c.fmu.choose_interface(Some(i)).map_err(Error::Config)?,
            // `me` for all: the components that have it
            (None, Some(Interface::ModelExchange)) => {
                match c.fmu.choose_interface(Some(Interface::ModelExchange)) {
                    Ok(i) => i,
                    Err(why) => {
                        first_refusal.get_or_insert(why);
                        c.fmu.choose_interface(None).map_err(Error::Config)?
                    }
                }
            }
            (None, all) => c.fmu.choose_interface(all).map_err(Error::Config)?,
        };
        out.push(i);
    }
    if choice.all == Some(Interface::ModelExchange) && !out.contains(&Interface::ModelExchange) {
        return Err(Error::Config(format!(
            "--interface me: no component can run as Model Exchange ({})",
            first_refusal.unwrap_or_default()
        )));
    }
    Ok(out)
}

fn slot_of_get(layout: &[(usize, u32, VarType)], vi: usize) -> Option<usize> {
    layout.iter().position(|&(v, _, _)| v == vi)
}

#[cfg(test)]
mod tests {
    use super::{auto_interval, Schedule};

    #[test]
    fn auto_interval_is_fmpys() {
        // fmpy.util.auto_interval(t) for these t (fmpy 0.3.32).
        let fmpy = [
            (1.0, 0.002),
            (2.0, 0.004),
            (3.0, 0.005),
            (7.0, 0.01),
            (10.0, 0.02),
            (30.0, 0.05),
            (100.0, 0.2),
            (250.0, 0.5),
            (1000.0, 2.0),
            (3162.2776601683795, 5.0),
            (5e4, 50.0),
            (0.01, 1e-05),
            (0.37, 0.0005),
        ];
        for (t, h) in fmpy {
            let ours = auto_interval(t);
            assert!(
                (ours - h).abs() <= 1e-12 * h,
                "t = {t}: {ours} vs fmpy's {h}"
            );
        }
    }

    fn check(t0: f64, h: f64, stop: f64, steps: u64, last: f64) {
        let s = Schedule::new(t0, h, stop).unwrap();
        assert_eq!(s.len(), steps, "({t0}, {h}, {stop})");
        let (t, size) = s.step(steps - 1);
        assert_eq!(
            s.end(steps - 1),
            stop,
            "the last step ends exactly at the stop time"
        );
        assert!((size - last).abs() < 1e-12, "last step {size}, want {last}");
        assert!((t + size - stop).abs() < 1e-12);
        for k in 0..steps.saturating_sub(1) {
            assert_eq!(s.step(k), (t0 + k as f64 * h, h), "t_k = t0 + k·h exactly");
        }
    }

    #[test]
    fn step_points() {
        check(0.0, 1.0, 10.0, 10, 1.0);
        check(0.0, 1.0, 100_000.0, 100_000, 1.0);
        check(0.0, 0.1, 1.0, 10, 0.1);
        check(0.0, 0.1, 0.3, 3, 0.1);
        check(0.0, 0.3, 1.0, 4, 0.1);
        check(2.0, 0.5, 3.2, 3, 0.2);
        check(0.0, 2.0, 1.0, 1, 1.0);
        check(5.0, 0.25, 6.0, 4, 0.25);
        assert!(Schedule::new(0.0, 0.0, 1.0).is_err());
        assert!(Schedule::new(0.0, -1.0, 1.0).is_err());
        assert!(Schedule::new(1.0, 0.1, 1.0).is_err());
        assert!(Schedule::new(0.0, f64::NAN, 1.0).is_err());
    }

    #[test]
    fn exact_multiples_pass_the_nominal_step() {
        // 100 steps of 0.01: every step, the last one included, gets h itself when t0 + n·h == stop.
        let s = Schedule::new(0.0, 0.5, 50.0).unwrap();
        assert_eq!(s.step(99), (49.5, 0.5));
    }
}
