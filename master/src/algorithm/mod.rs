//! The fixed-step master algorithm: communication points, Gauss-Seidel and Jacobi, episodes in
//! parallel threads, recording, and error handling as FMI 2.0 prescribes.
//!
//! Data flow of one step `[t_n, t_n+1]` (inputs are never set during initialization: they keep
//! their start values until the first step):
//! - **Gauss-Seidel**, in [`crate::system::Plan::order`]: just before a component steps, its inputs are set from
//!   the current outputs of their sources, so a component later in the order sees what the
//!   earlier ones computed for `t_n+1`, an earlier one sees the outputs at `t_n`.
//! - **Jacobi**: every input is set from the outputs at `t_n`, then every component steps.
//!
//! An FMU that ends the simulation itself (`fmi2DoStep` returns `fmi2Discard` and
//! `fmi2GetBooleanStatus(fmi2Terminated)` is true) ends its episode normally: the results up to
//! the last complete communication point are kept, one more row is recorded at its
//! `fmi2LastSuccessfulTime` with the values the FMUs give then (as fmpy's `simulate_fmu` does,
//! even when that time is the last communication point's), and [`EpisodeResult::ended_by`] says
//! who ended it and when.
//!
//! Failures: the first `fmi2Discard` (without `fmi2Terminated`), `fmi2Error` or `fmi2Fatal` stops
//! the episode with an error naming instance, call and time. The other instances are terminated and freed; the failing one
//! is terminated and freed after Discard, only freed after Error (the standard allows nothing
//! else), and not called at all after Fatal.

mod config;
mod diagnostic;
mod engine;
mod layout;
mod result;
mod runner;
mod schedule;
mod setup;

use std::fs;
use std::time::Instant;

pub use config::{
    check_output_dir, Algorithm, InterfaceArgError, InterfaceChoice, JobBytes, JobSize, RunConfig,
    SystemSource, MAX_FMU_STEPS, MAX_OUTPUT_BYTES,
};
pub use diagnostic::{Diagnostic, DiagnosticSink, Severity};
pub use result::{
    ComponentInterface, EndedBy, EpisodeResult, FailedEpisode, MeEpisodeStats, RunResult,
};
pub use schedule::{auto_interval, Schedule, ScheduleError};
pub use setup::check_params;

use crate::error::{Error, Result};
use crate::import::Interface;
use crate::record::mean_summary;

/// Loads, binds and runs a system for every episode; writes results when `output` is set.
pub fn run_system(cfg: &RunConfig) -> Result<RunResult> {
    cfg.validate()?;
    let started = Instant::now();
    let setup::Setup {
        loaded,
        plan,
        file_inputs,
        schedule,
        solvers,
        notes,
    } = setup::prepare(cfg)?;
    let layout = layout::build(&plan, &loaded.origin, cfg)?;
    setup::check_size(
        cfg,
        &schedule,
        plan.components.len(),
        layout.column_names.len(),
    )?;
    if let Some(dir) = &cfg.output {
        fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        setup::remove_earlier_results(dir, cfg)?;
    }
    let column_names = layout.column_names.clone();
    // Finished episodes' instances are freed after summary.json is written (see Graveyard).
    let graveyard = engine::Graveyard::new(if runner::once_per_process(&plan) {
        0
    } else {
        runner::jobs(cfg)
    });
    let engine = engine::Engine {
        plan: &plan,
        solvers: solvers.clone(),
        schedule,
        algorithm: cfg.algorithm,
        layout: layout.samples,
        input_sources: layout.input_sources,
        columns: layout.columns,
        sections: layout.sections,
        integers: layout.integers,
        booleans: layout.booleans,
        seeds: layout.seeds,
        seed_base: cfg.seed,
        decimate: cfg.decimate,
        summary_window: cfg.summary_window,
        output: cfg.output.clone(),
        column_names: column_names.clone(),
        keep_series: cfg.keep_series,
        log_fmi_calls: cfg.log_fmi_calls,
        verbosity: cfg.verbosity,
        diagnostics: cfg.diagnostics.clone(),
        fmu_log: cfg.fmu_log.clone(),
        file_inputs: file_inputs.as_ref(),
        graveyard: &graveyard,
    };
    let (episodes, failures) = runner::run_episodes(&engine, cfg);

    let interrupted = crate::interrupt::requested();
    let result = RunResult {
        system: loaded.description.name.clone(),
        interrupted,
        algorithm: cfg.algorithm,
        start_time: schedule.t0,
        stop_time: schedule.stop,
        step: schedule.h,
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
    // Now that everything is written, the last instances are freed.
    drop(engine);
    drop(graveyard);
    if interrupted {
        return Err(Error::Interrupted(format!(
            "{} of {} episodes completed, {} stopped early{}",
            result
                .episodes
                .iter()
                .filter(|e| e.interrupted_after.is_none())
                .count(),
            cfg.episodes,
            result
                .episodes
                .iter()
                .filter(|e| e.interrupted_after.is_some())
                .count(),
            cfg.output.as_ref().map_or(String::new(), |d| format!(
                "; what was done is in {} (summary.json says interrupted)",
                d.display()
            ))
        )));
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
