//! The episode engine: one episode's instances, initialization, the step loop of Gauss-Seidel
//! or Jacobi, and the recording of every communication point.

use std::collections::HashMap;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use fmi2::VarType;

use super::{
    Algorithm, Diagnostic, DiagnosticSink, EndedBy, EpisodeResult, MeEpisodeStats, Schedule,
};
use crate::error::{Error, Result};
use crate::import::{
    ErrorStatus, FmiError, FmuLogSink, Instance, InstanceOptions, Status, Verbosity,
};
use crate::input::BoundInputs;
use crate::integrator::SolverConfig;
use crate::record::{CsvWriter, Probe, SummaryAccumulator};
use crate::section::{SectionAccumulator, SectionLayout};
use crate::system::Plan;
use crate::value::Value;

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
    /// Where non-finite Reals are reported; `None`: they are not.
    warn: Option<DiagnosticSink>,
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
            warn: None,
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
        // Without an early exit, so that the check is vectorized (one test per value).
        if self.warn.is_some() && self.real.iter().fold(false, |any, v| any | !v.is_finite()) {
            self.report_non_finite(inst.time());
        }
        Ok(())
    }

    #[cold]
    fn report_non_finite(&mut self, t: f64) {
        for (i, v) in self.real.iter().enumerate() {
            if !v.is_finite() && !self.reported[i] {
                self.reported[i] = true;
                if let Some(sink) = &self.warn {
                    sink.report(Diagnostic::NonFinite {
                        variable: self.real_names[i].clone(),
                        value: *v,
                        time: t,
                    });
                }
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

/// Which communication point a recorded row is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Point {
    /// t0, after initialization.
    Start,
    /// After step `k` (0-based).
    Step(u64),
    /// In step `k`, an FMU ended the simulation: the row at its `fmi2LastSuccessfulTime`, with
    /// the values it gives then, always recorded (as fmpy's `simulate_fmu` records it).
    Ended(u64),
}

/// Called at every [`Point`] with the current samples.
type RecordFn<'a> = dyn FnMut(f64, &[Sample], Point) -> Result<()> + 'a;

/// Everything shared (read-only) by the episode threads.
pub(super) struct Engine<'a> {
    pub plan: &'a Plan,
    /// Per component: `Some(solver)` when it runs as Model Exchange.
    pub solvers: Vec<Option<SolverConfig>>,
    pub schedule: Schedule,
    pub algorithm: Algorithm,
    /// Sample layout per component (cloned per episode).
    pub layout: Vec<Vec<(usize, u32, VarType)>>,
    /// Typed positions of each connection's source, per destination component.
    pub input_sources: Vec<Vec<(VarType, u32, usize, usize)>>,
    pub columns: Vec<Probe>,
    /// The study's summary sections, bound to this system (a fresh copy per episode).
    pub sections: Vec<(&'static SectionLayout, Box<dyn SectionAccumulator>)>,
    pub integers: Vec<(String, Probe)>,
    pub booleans: Vec<(String, Probe)>,
    /// Components with an Integer parameter `seed`: (component, variable index, base value).
    pub seeds: Vec<(usize, usize, i32)>,
    pub seed_base: Option<i32>,
    pub decimate: u64,
    pub summary_window: Option<u64>,
    pub output: Option<PathBuf>,
    pub column_names: Vec<String>,
    pub keep_series: bool,
    pub log_fmi_calls: bool,
    pub verbosity: Verbosity,
    /// Where the non-finite warnings go.
    pub diagnostics: DiagnosticSink,
    /// Where the FMUs' log messages go (`None`: stderr).
    pub fmu_log: Option<FmuLogSink>,
    /// Inputs fed from `--input`.
    pub file_inputs: Option<&'a BoundInputs>,
    /// Where finished episodes leave their terminated instances until they are freed.
    pub graveyard: &'a Graveyard,
}

/// Terminated instances of finished episodes, freed later: a finished episode's results are
/// on disk and the run's `summary.json` is written before its instances are freed, so an FMU
/// that crashes in `fmi2FreeInstance` loses nothing it computed.
///
/// At most `keep` episodes' instances wait (one per worker thread, so memory stays bounded);
/// when another arrives the oldest are freed. An FMU that can be instantiated only once per
/// process keeps none (its instance must be gone before the next episode instantiates).
pub(super) struct Graveyard {
    keep: usize,
    sets: Mutex<std::collections::VecDeque<Vec<Instance>>>,
}

impl Graveyard {
    pub fn new(keep: usize) -> Self {
        Self {
            keep,
            sets: Mutex::new(std::collections::VecDeque::new()),
        }
    }

    /// Keeps `insts` for later, freeing the oldest sets beyond `keep` (outside the lock).
    fn bury(&self, insts: Vec<Instance>) {
        let mut to_free = Vec::new();
        if let Ok(mut sets) = self.sets.lock() {
            sets.push_back(insts);
            while sets.len() > self.keep {
                to_free.extend(sets.pop_front());
            }
        } else {
            to_free.push(insts);
        }
        drop(to_free);
    }
}

/// How an episode reports its progress and learns that it is to stop.
#[derive(Clone, Copy)]
pub(super) struct Progress<'a> {
    /// Set when another episode failed: this one stops at its next check.
    pub cancel: &'a AtomicBool,
    /// Advanced by the steps done.
    pub bar: Option<&'a indicatif::ProgressBar>,
}

/// A `Write` shared by the instances of one episode (the `--log-fmi-calls` file). The
/// instances ignore what their log writes return, so the first error is kept here and the
/// episode fails with it.
#[derive(Clone)]
struct SharedWriter(Arc<Mutex<LogState>>);

/// The call log's writer and the first error it met.
type LogState = (Box<dyn Write + Send>, Option<std::io::Error>);

impl SharedWriter {
    fn new(w: Box<dyn Write + Send>) -> Self {
        Self(Arc::new(Mutex::new((w, None))))
    }

    /// Flushes, and returns the first error any write or flush met.
    fn finish(&self) -> std::io::Result<()> {
        let Ok(mut g) = self.0.lock() else {
            return Ok(());
        };
        let (w, err) = &mut *g;
        if let Some(e) = err.take() {
            return Err(e);
        }
        w.flush()
    }
}

impl Write for SharedWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let Ok(mut g) = self.0.lock() else {
            return Ok(buf.len());
        };
        let (w, err) = &mut *g;
        let r = w.write(buf);
        if let Err(e) = &r {
            err.get_or_insert_with(|| std::io::Error::new(e.kind(), e.to_string()));
        }
        r
    }
    fn flush(&mut self) -> std::io::Result<()> {
        let Ok(mut g) = self.0.lock() else {
            return Ok(());
        };
        let (w, err) = &mut *g;
        let r = w.flush();
        if let Err(e) = &r {
            err.get_or_insert_with(|| std::io::Error::new(e.kind(), e.to_string()));
        }
        r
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
                s.warn = (self.verbosity >= Verbosity::Warning).then(|| self.diagnostics.clone());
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

    pub fn run_episode(&self, episode: usize, progress: &Progress<'_>) -> Result<EpisodeResult> {
        let started = Instant::now();
        // Episodes are numbered from 1, as in `uris experiment`; seeds are base + index.
        let number = episode + 1;
        let call_log = if self.log_fmi_calls {
            let (w, path): (Box<dyn Write + Send>, PathBuf) = match &self.output {
                Some(dir) => {
                    let path = dir.join(format!("fmi_calls_{number}.log"));
                    (
                        Box::new(BufWriter::new(
                            fs::File::create(&path).map_err(|e| Error::io(&path, e))?,
                        )),
                        path,
                    )
                }
                None => (Box::new(std::io::stderr()), PathBuf::from("stderr")),
            };
            Some((SharedWriter::new(w), path))
        } else {
            None
        };
        // The call log's first write error fails the episode (checked at its end).
        let log_result = |call_log: &Option<(SharedWriter, PathBuf)>| -> Result<()> {
            match call_log {
                Some((w, path)) => w.finish().map_err(|e| Error::io(path, e)),
                None => Ok(()),
            }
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
                    .as_ref()
                    .map(|(w, _)| Box::new(w.clone()) as Box<dyn Write + Send>),
                model_exchange: self.solvers[ci],
                log_sink: self.fmu_log.clone(),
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
            self.sections
                .iter()
                .map(|(layout, s)| (*layout, s.fresh()))
                .collect(),
            self.integers.clone(),
            self.booleans.clone(),
        )
        .with_window(self.summary_window, self.schedule.len());

        let outcome = self.simulate(
            &mut insts,
            &mut initialized,
            seed,
            progress,
            &mut |t, samples: &[Sample], point: Point| -> Result<()> {
                let (index, always) = match point {
                    Point::Start => {
                        acc.initial(|p| samples[p.component].value(p.slot));
                        (0, false)
                    }
                    Point::Step(k) => {
                        acc.step(|p| samples[p.component].value(p.slot));
                        (k + 1, k + 1 == self.schedule.len())
                    }
                    Point::Ended(k) => (k + 1, true),
                };
                if index % self.decimate == 0 || always {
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

        let (summary_samples, ended_by, interrupted_after) = match outcome {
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
        if let Some(e) = first_err {
            drop(insts);
            return Err(e.into());
        }
        // The results are whole on disk before any instance is freed.
        if let Some((path, w)) = csv.take() {
            w.finish().map_err(|e| Error::io(path, e))?;
        }
        log_result(&call_log)?;
        self.graveyard.bury(insts);
        Ok(EpisodeResult {
            episode: number,
            seed,
            wall_seconds: started.elapsed().as_secs_f64(),
            ended_by,
            interrupted_after,
            model_exchange,
            summary,
            times,
            series,
        })
    }

    /// Instantiated instances → initialized → stepped to the stop time, or until an FMU ends
    /// the simulation. Returns the last samples and who ended it early, if anyone did.
    fn simulate(
        &self,
        insts: &mut [Instance],
        initialized: &mut [bool],
        seed: Option<i32>,
        progress: &Progress<'_>,
        record: &mut RecordFn<'_>,
    ) -> Result<(Vec<Sample>, Option<EndedBy>, Option<u64>)> {
        let Progress {
            cancel,
            bar: progress,
        } = *progress;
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
        record(sch.t0, &samples, Point::Start)?;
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
                            samples[ci].read(&mut insts[ci])?;
                            record(at, &samples, Point::Ended(k))?;
                            return Ok((samples, Some(ended(ci, at)), None));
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
                            samples[ci].read(&mut insts[ci])?;
                            record(at, &samples, Point::Ended(k))?;
                            return Ok((samples, Some(ended(ci, at)), None));
                        }
                    }
                    for (s, inst) in samples.iter_mut().zip(insts.iter_mut()) {
                        s.read(inst)?;
                    }
                }
            }
            record(sch.end(k), &samples, Point::Step(k))?;
            if k % 256 == 255 {
                if let Some(p) = progress {
                    p.inc(256);
                }
                if cancel.load(Ordering::Relaxed) {
                    return Err(Error::Cancelled);
                }
                if crate::interrupt::requested() {
                    return Ok((samples, None, Some(k + 1)));
                }
            }
        }
        if let Some(p) = progress {
            p.inc(n % 256);
        }
        Ok((samples, None, None))
    }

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
