//! Before the first episode: the system loaded and bound to its opened FMUs, the start values,
//! the schedule, each component's interface and solver, and the checks that refuse a run.

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{
    auto_interval, Algorithm, Diagnostic, InterfaceChoice, JobBytes, JobSize, RunConfig, Schedule,
    SystemSource,
};
use crate::error::{Error, Result, SystemError};
use crate::import::{Fmu, Interface, Verbosity};
use crate::input::{BoundInputs, InputTable};
use crate::integrator::SolverConfig;
use crate::section::ComponentView;
use crate::system::{self, LoadedSystem, ParamOverride, Plan};

/// Opens each distinct FMU of the system once (components naming the same file share it).
fn open_fmus(
    loaded: &LoadedSystem,
    fmu_dirs: &[PathBuf],
    isolation: Isolation,
) -> Result<Vec<Arc<Fmu>>> {
    let mut by_path: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
    let mut out = Vec::new();
    for comp in &loaded.description.components {
        let path = loaded.resolve_source(comp, fmu_dirs)?;
        let key = fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        let fmu = match by_path.get(&key) {
            Some(f) => Arc::clone(f),
            None => {
                let f = Arc::new(if isolation.isolate {
                    // A timeout too long for a Duration is no timeout at all.
                    let timeout = isolation
                        .timeout
                        .and_then(|t| std::time::Duration::try_from_secs_f64(t).ok());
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
    let loaded = load(source)?;
    let fmus = open_fmus(&loaded, fmu_dirs, Isolation::default())?;
    for params in param_sets {
        system::bind(&loaded.description, &loaded.origin, fmus.clone(), params)?;
    }
    Ok(())
}

/// Refuses (unless `cfg.force`) a run that would write more than [`super::MAX_OUTPUT_BYTES`] of CSV
/// (about 16 bytes per value) or make more than [`super::MAX_FMU_STEPS`] FMU steps, naming the figures
/// and what to change ([`JobSize::check`], the guard of every study command too).
pub(super) fn check_size(
    cfg: &RunConfig,
    schedule: &Schedule,
    components: usize,
    columns: usize,
) -> Result<()> {
    let episodes = cfg.episodes.max(1) as f64;
    let steps = schedule.len() as f64;
    let bytes = cfg.output.is_some().then(|| {
        let rows = (steps / cfg.decimate.max(1) as f64).ceil() + 1.0;
        JobBytes {
            bytes: rows * (columns as f64 + 1.0) * 16.0 * episodes,
            verb: "write",
            of: "of CSV",
            factors: format!(
                "{rows:.0} rows x {} columns x {episodes} episodes",
                columns + 1
            ),
            smaller: "record fewer points (--decimate), fewer variables (--variables)",
        }
    });
    JobSize {
        what: "this run",
        steps,
        components,
        episodes,
        fewer_steps: "use a longer --step or a shorter --stop-time",
        bytes,
    }
    .check(cfg.force)
}

/// Removes what an earlier run wrote into `dir` (`episode_<k>.csv`, `fmi_calls_<k>.log`,
/// `summary.json`), so that a run with fewer episodes leaves no stale files beside its own.
/// Nothing else in the directory is touched. The files this run does not write again are
/// reported, in one line ([`Diagnostic::RemovedEarlier`]).
pub(super) fn remove_earlier_results(dir: &Path, cfg: &RunConfig) -> Result<()> {
    let rewritten = |name: &str| {
        let k = |prefix: &str, suffix: &str| {
            name.strip_prefix(prefix)
                .and_then(|r| r.strip_suffix(suffix))
                .and_then(|k| k.parse::<usize>().ok())
        };
        name == "summary.json"
            || k("episode_", ".csv").is_some_and(|k| (1..=cfg.episodes).contains(&k))
            || (cfg.log_fmi_calls
                && k("fmi_calls_", ".log").is_some_and(|k| (1..=cfg.episodes).contains(&k)))
    };
    let mut gone = Vec::new();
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
            let name = name.to_string_lossy();
            if !rewritten(&name) {
                gone.push(name.into_owned());
            }
        }
    }
    if !gone.is_empty() {
        // episode_10.csv after episode_9.csv
        gone.sort_by_key(|n| (n.len(), n.clone()));
        cfg.diagnostics.report(Diagnostic::RemovedEarlier {
            dir: dir.display().to_string(),
            files: gone,
        });
    }
    Ok(())
}

/// Whether FMUs are opened in worker processes (`--isolate`).
#[derive(Clone, Copy, Debug, Default)]
struct Isolation {
    isolate: bool,
    timeout: Option<f64>,
}

fn load(source: &SystemSource) -> Result<LoadedSystem> {
    match source {
        SystemSource::Builtin(system) => LoadedSystem::builtin(system),
        SystemSource::Path(p) => LoadedSystem::load(p),
    }
}

/// A run ready for its episodes: the bound system, its inputs, schedule and solvers.
pub(super) struct Setup {
    pub loaded: LoadedSystem,
    pub plan: Plan,
    pub file_inputs: Option<BoundInputs>,
    pub schedule: Schedule,
    /// Per component: `Some(solver)` when it runs as Model Exchange.
    pub solvers: Vec<Option<SolverConfig>>,
    /// The defaults chosen where nothing gave a stop time or step (also in `warnings`).
    pub notes: Vec<String>,
}

/// Loads the system, opens its FMUs, binds the start values (the hooks', then the run's own)
/// and resolves the experiment, the interfaces and the solvers; reports the warnings and notes
/// to `cfg.diagnostics`.
pub(super) fn prepare(cfg: &RunConfig) -> Result<Setup> {
    let loaded = load(&cfg.system)?;
    let isolation = Isolation {
        isolate: cfg.isolate,
        timeout: cfg.fmu_timeout,
    };
    let fmus = open_fmus(&loaded, &cfg.fmu_dirs, isolation)?;

    let mut overrides = Vec::new();
    let views: Vec<ComponentView<'_>> = loaded
        .description
        .components
        .iter()
        .zip(&fmus)
        .map(|(c, f)| ComponentView {
            name: &c.name,
            model: f.model_description(),
        })
        .collect();
    for hook in &cfg.start_values {
        overrides.extend(hook.start_values(&views).map_err(Error::Config)?);
    }
    overrides.extend_from_slice(&cfg.params);
    let mut plan = system::bind(&loaded.description, &loaded.origin, fmus, &overrides)?;
    if let Some(order) = &cfg.order {
        plan.set_order(order)?;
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
            cfg.diagnostics.report(Diagnostic::System(w.clone()));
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
            cfg.diagnostics.report(Diagnostic::Default(n.clone()));
        }
    }
    let schedule = Schedule::new(t0, h, stop)?;
    let interfaces = choose_interfaces(&plan, &cfg.interface)?;
    let solver = SolverConfig {
        method: cfg.solver.unwrap_or_default(),
        rtol: cfg.rtol.unwrap_or(1e-6),
        atol: cfg.atol,
        step: cfg.solver_step.unwrap_or(h.min((stop - t0) / 1000.0)),
    };
    solver.validate()?;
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
                cfg.diagnostics.report(Diagnostic::NotIsolated {
                    component: c.name.clone(),
                });
            }
        }
    }

    for c in &plan.components {
        let cs = c.fmu.model_description().co_simulation.as_ref();
        if cs.is_some_and(|cs| !cs.can_handle_variable_communication_step_size)
            && schedule.step(schedule.len() - 1).1 != h
        {
            cfg.diagnostics.report(Diagnostic::ShorterLastStep {
                component: c.name.clone(),
                last_step: schedule.step(schedule.len() - 1).1,
            });
        }
    }
    Ok(Setup {
        loaded,
        plan,
        file_inputs,
        schedule,
        solvers,
        notes,
    })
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
            (Some(i), _) => c.fmu.choose_interface(Some(i))?,
            // `me` for all: the components that have it
            (None, Some(Interface::ModelExchange)) => {
                match c.fmu.choose_interface(Some(Interface::ModelExchange)) {
                    Ok(i) => i,
                    Err(why) => {
                        first_refusal.get_or_insert(why);
                        c.fmu.choose_interface(None)?
                    }
                }
            }
            (None, all) => c.fmu.choose_interface(all)?,
        };
        out.push(i);
    }
    if choice.all == Some(Interface::ModelExchange) && !out.contains(&Interface::ModelExchange) {
        return Err(Error::Config(format!(
            "--interface me: no component can run as Model Exchange ({})",
            first_refusal.map(|e| e.to_string()).unwrap_or_default()
        )));
    }
    Ok(out)
}
