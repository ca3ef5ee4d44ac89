//! The parallel runner: episodes on worker threads (`crate::pool`), one progress bar, the first
//! failure cancelling the others (unless FMUs are isolated).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

use super::engine::{Engine, Progress};
use super::{Diagnostic, EpisodeResult, RunConfig};
use crate::error::Error;

/// The completed episodes (by number) and the failed ones (number, error); an episode cancelled
/// because another failed is in neither.
pub(super) type Outcome = (Vec<EpisodeResult>, Vec<(usize, Error)>);

/// Whether an FMU of the plan can be instantiated only once per process.
pub(super) fn once_per_process(plan: &crate::system::Plan) -> bool {
    plan.components.iter().any(|c| {
        c.fmu
            .model_description()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process)
    })
}

/// The worker threads asked for, at most one per episode.
pub(super) fn jobs(cfg: &RunConfig) -> usize {
    cfg.jobs
        .unwrap_or_else(crate::pool::cores)
        .min(cfg.episodes)
        .max(1)
}

/// Runs `cfg.episodes` episodes of `engine` on up to `cfg.jobs` threads (one at a time when an
/// FMU can be instantiated only once per process).
pub(super) fn run_episodes(engine: &Engine<'_>, cfg: &RunConfig) -> Outcome {
    let schedule = engine.schedule;
    let once_per_process = once_per_process(engine.plan);
    let mut jobs = jobs(cfg);
    if once_per_process && jobs > 1 {
        cfg.diagnostics.report(Diagnostic::OncePerProcess);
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

    let cancel = AtomicBool::new(false);
    let results = crate::pool::run_indexed(cfg.episodes, jobs, &cancel, &|e| {
        let r = engine.run_episode(
            e,
            &Progress {
                cancel: &cancel,
                bar: progress.as_ref(),
            },
        );
        // Isolated FMUs cannot take the master down: the other episodes go on.
        if r.is_err() && !cfg.isolate {
            cancel.store(true, Ordering::Relaxed);
        }
        // After an interrupt no further episode starts.
        if crate::interrupt::requested() {
            cancel.store(true, Ordering::Relaxed);
        }
        r
    });
    if let Some(p) = progress.as_ref().filter(|_| own_progress) {
        p.finish_and_clear();
    }
    let mut episodes = Vec::new();
    let mut failures: Vec<(usize, Error)> = Vec::new();
    for (e, r) in results {
        match r {
            Ok(ep) => episodes.push(ep),
            Err(Error::Cancelled) => {}
            Err(err) => failures.push((e + 1, err)),
        }
    }
    // Both in episode order already: the pool returns the results by index.
    (episodes, failures)
}
