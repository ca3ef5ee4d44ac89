//! What a run is asked to do: [`RunConfig`] (validated before anything runs), where the system
//! comes from ([`SystemSource`]), the algorithm and the interface choice.

use std::path::PathBuf;
use std::sync::Arc;

use serde::Serialize;

use super::DiagnosticSink;
pub use crate::error::InterfaceArgError;
use crate::error::{Error, Result};
use crate::import::{FmuLogSink, Interface, Verbosity};
use crate::integrator::{Method, SolverConfig};
use crate::section::{StartValues, SummarySection};
use crate::system::{BuiltinSystem, ParamOverride};

/// Fixed-step algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    #[default]
    GaussSeidel,
    Jacobi,
}

/// Where the system comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum SystemSource {
    /// A description compiled into the program (its sources are found in `fmu_dirs`).
    Builtin(&'static BuiltinSystem),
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
    /// Start values `component.variable=value`, after the [`RunConfig::start_values`] hooks'
    /// and the system's own (the last one given for a variable wins).
    pub params: Vec<ParamOverride>,
    /// Start values a study derives from the system's FMUs, set before `params`.
    pub start_values: Vec<Arc<dyn StartValues>>,
    /// Sections a study adds to every episode's summary (`summary.json`, the text summary).
    pub sections: Vec<Arc<dyn SummarySection>>,
    /// `component.variable` to record; `None`: every output.
    pub variables: Option<Vec<String>>,
    /// Record every N-th communication point (t0 and the last point are always recorded).
    pub decimate: u64,
    /// Directory for `episode_<k>.csv` and `summary.json`; `None`: nothing written.
    pub output: Option<PathBuf>,
    /// Keep the recorded series in memory in [`super::RunResult`].
    pub keep_series: bool,
    pub log_fmi_calls: bool,
    /// Which FMU log messages are shown, and whether the run's warnings and notes are reported:
    /// below [`Verbosity::Warning`] only [`super::Diagnostic::OncePerProcess`] and
    /// [`super::Diagnostic::ShorterLastStep`] are.
    pub verbosity: Verbosity,
    /// Where the run's warnings and notes go ([`super::Diagnostic`]); the default drops them.
    pub diagnostics: DiagnosticSink,
    /// Where the FMUs' log messages that `verbosity` shows go; `None`: stderr as
    /// `[instance] level category: message` (see [`crate::import::logger`]).
    pub fmu_log: Option<FmuLogSink>,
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
    pub fn add(&mut self, arg: &str) -> Result<(), InterfaceArgError> {
        let parse = |v: &str| match v {
            "cs" => Ok(Interface::CoSimulation),
            "me" => Ok(Interface::ModelExchange),
            _ => Err(InterfaceArgError::Expected(arg.to_owned())),
        };
        match arg.split_once('=') {
            Some((c, v)) if !c.is_empty() => self.components.push((c.to_owned(), parse(v)?)),
            Some(_) => return Err(InterfaceArgError::NoComponent(arg.to_owned())),
            None => self.all = Some(parse(arg)?),
        }
        Ok(())
    }
}

/// Above this estimate of the bytes a job writes (or holds in memory), it needs
/// [`RunConfig::force`] (a step of 1e-6 s over 100,000 s once wrote 40 GB unasked).
pub const MAX_OUTPUT_BYTES: f64 = 4e9;
/// Above this many FMU steps (steps × components × episodes: days at a few µs each), a job needs
/// [`RunConfig::force`].
pub const MAX_FMU_STEPS: f64 = 1e11;

/// What a job of episodes of fixed steps costs, for the one size guard ([`JobSize::check`]) of
/// `uris run`, `uris experiment` and `uris sweep`.
#[derive(Clone, Debug)]
pub struct JobSize<'a> {
    /// The job as the message names it: "this run", "this experiment", "this sweep".
    pub what: &'a str,
    /// Communication steps per episode.
    pub steps: f64,
    /// FMUs stepped at each communication step.
    pub components: usize,
    pub episodes: f64,
    /// What makes fewer steps, e.g. "use a longer --step or a shorter --stop-time".
    pub fewer_steps: &'a str,
    /// The bytes the job writes or holds, if it is bounded by them.
    pub bytes: Option<JobBytes<'a>>,
}

/// The bytes of a [`JobSize`] and how they come about.
#[derive(Clone, Debug)]
pub struct JobBytes<'a> {
    pub bytes: f64,
    /// "write about N GB of CSV" or "hold about N GB of recorded series in memory": the verb
    /// ("write", "hold") and what follows the figure ("of CSV").
    pub verb: &'a str,
    pub of: &'a str,
    /// The factors, e.g. "1001 rows x 63 columns x 4 episodes".
    pub factors: String,
    /// What makes it smaller, e.g. "record fewer points (--decimate), fewer variables
    /// (--variables)".
    pub smaller: &'a str,
}

impl JobSize<'_> {
    /// FMU steps in all: steps × components × episodes.
    #[must_use]
    pub fn fmu_steps(&self) -> f64 {
        self.steps * self.components as f64 * self.episodes
    }

    /// Refuses (unless `force`) a job of more than [`MAX_FMU_STEPS`] FMU steps or
    /// [`MAX_OUTPUT_BYTES`] bytes, with the figures and what to change, in one line.
    pub fn check(&self, force: bool) -> Result<()> {
        if force {
            return Ok(());
        }
        let fmu_steps = self.fmu_steps();
        if fmu_steps > MAX_FMU_STEPS {
            return Err(Error::Config(format!(
                "{} makes {fmu_steps:.2e} FMU steps ({:.0} steps x {} components x {} episodes), \
                 which takes days: {}, or --force",
                self.what, self.steps, self.components, self.episodes, self.fewer_steps
            )));
        }
        if let Some(b) = &self.bytes {
            if b.bytes > MAX_OUTPUT_BYTES {
                return Err(Error::Config(format!(
                    "{} would {} about {:.0} GB {} ({}): {}, or give --force",
                    self.what,
                    b.verb,
                    b.bytes / 1e9,
                    b.of,
                    b.factors,
                    b.smaller
                )));
            }
        }
        Ok(())
    }
}

impl RunConfig {
    /// One episode of `system` with every other setting at its default.
    #[must_use]
    pub fn new(system: SystemSource) -> Self {
        Self {
            system,
            fmu_dirs: Vec::new(),
            start_time: None,
            stop_time: None,
            step: None,
            seed: None,
            episodes: 1,
            jobs: None,
            algorithm: Algorithm::GaussSeidel,
            params: Vec::new(),
            start_values: Vec::new(),
            sections: Vec::new(),
            variables: None,
            decimate: 1,
            output: None,
            keep_series: false,
            log_fmi_calls: false,
            verbosity: Verbosity::Warning,
            diagnostics: DiagnosticSink::default(),
            fmu_log: None,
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

    /// Checks what can be checked without opening anything.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Config(m));
        if let Some(dir) = &self.output {
            check_output_dir("--output", dir).map_err(Error::Config)?;
        }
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
        .validate()?;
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

/// An output directory named by `flag`: one that exists must be a directory (a file there is
/// refused before anything runs, in the user's terms).
pub fn check_output_dir(flag: &str, dir: &std::path::Path) -> std::result::Result<(), String> {
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => Err(format!(
            "{flag} {}: exists and is not a directory",
            dir.display()
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(steps: f64, bytes: Option<f64>) -> JobSize<'static> {
        JobSize {
            what: "this job",
            steps,
            components: 2,
            episodes: 4.0,
            fewer_steps: "fewer --iterations",
            bytes: bytes.map(|bytes| JobBytes {
                bytes,
                verb: "hold",
                of: "in memory",
                factors: "a x b".into(),
                smaller: "fewer --episodes",
            }),
        }
    }

    #[test]
    fn the_size_guard_refuses_with_the_figures_unless_forced() {
        // 1e10 steps x 2 components x 4 episodes = 8e10: below the limit
        assert!(job(1e10, Some(MAX_OUTPUT_BYTES)).check(false).is_ok());
        let e = job(2e10, None).check(false).unwrap_err().to_string();
        assert_eq!(
            e,
            "this job makes 1.60e11 FMU steps (20000000000 steps x 2 components x 4 episodes), \
             which takes days: fewer --iterations, or --force"
        );
        let e = job(10.0, Some(2.0 * MAX_OUTPUT_BYTES))
            .check(false)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "this job would hold about 8 GB in memory (a x b): fewer --episodes, or give --force"
        );
        assert!(job(2e10, Some(1e12)).check(true).is_ok());
    }
}
