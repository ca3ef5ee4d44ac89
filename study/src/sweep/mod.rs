//! `uris sweep`: a learning study (presets × coordinators × parameter grids × seeds) as one job.
//!
//! The sweep file ([`file`]) expands into episodes, each with its own seed and an id derived from
//! everything that determines its result. Every episode is one episode of `uris experiment`
//! (the built-in URIS system through the packed `.fmu` archives, [`row::run`]); its row is
//! written to `<output>/episodes/<id>.json` as soon as it is done, so an interrupted sweep
//! resumes where it stopped. Two backends run the episodes that have no row yet:
//! - `local` (the default): worker threads of this process;
//! - `ray`: `scripts/ray_sweep.py` (compiled into the binary, run with a Python that has `ray`),
//!   one Ray task per episode, each running `uris sweep-episode` with this binary and the FMUs,
//!   which the driver ships through Ray's object store ([`ray`]).
//!
//! Both retry a failed episode a bounded number of times, then record it as failed. The report
//! ([`report`]) is then written from the row files alone: `results.csv`, `summary.csv`,
//! `summary.md`, a figure per swept parameter and `sweep.json`.

pub mod file;
pub mod ray;
pub mod report;
pub mod row;

use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use serde::Serialize;

pub use file::{Episode, Sweep, SweepFileError};
pub use row::{RowFile, Status};

/// Where the episodes run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    Local,
    Ray,
}

/// Validated configuration of `uris sweep`.
#[derive(Clone, Debug)]
pub struct SweepConfig {
    pub file: PathBuf,
    pub output: PathBuf,
    pub backend: Backend,
    /// Local: worker threads (default: one per core). Ray without an address: the CPUs of the
    /// Ray instance the driver starts (default: every core).
    pub jobs: Option<usize>,
    /// Times a failed episode is run again before it is recorded as failed.
    pub retries: usize,
    /// Holds `uris_vehicle.fmu` and `uris_controller.fmu`.
    pub fmu_dir: PathBuf,
    pub ray: ray::RayOptions,
    /// One line per finished episode on stderr when there is no terminal for the progress bar.
    pub verbose: bool,
    /// Run even when [`size`] is over the size guard's limits.
    pub force: bool,
}

/// What the episodes of a sweep cost, for the size guard: all of them, `jobs` (default: every
/// core) at a time.
#[must_use]
pub fn size(
    sweep: &Sweep,
    episodes: usize,
    jobs: Option<usize>,
) -> uris::algorithm::JobSize<'static> {
    let n = episodes as f64;
    crate::experiment::job_size(
        "this sweep",
        sweep.iterations,
        n,
        (jobs.unwrap_or_else(crate::pool::cores) as f64).min(n),
        "use fewer seeds, grid values or iterations in the sweep file",
    )
}

/// Why a sweep stopped or is incomplete.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("sweep {0}")]
    File(#[from] SweepFileError),
    #[error("sweep {file}: {message}")]
    Check { file: String, message: String },
    #[error("sweep: {path}: {message}")]
    Io { path: String, message: String },
    #[error("sweep: {0}")]
    Backend(String),
    #[error("sweep: {0}")]
    Figure(#[from] crate::experiment::figures::FigureError),
}

fn io(p: &Path) -> impl Fn(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    }
}

/// What a sweep did, also written to `sweep.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    pub backend: Backend,
    pub episodes: usize,
    /// Episodes whose rows were already in the output directory.
    pub resumed: usize,
    /// Episodes run now.
    pub run: usize,
    pub ok: usize,
    pub failed: usize,
    pub missing: usize,
    /// Wall time of running the episodes (backend start-up included), s.
    pub wall_time_s: f64,
    pub files: Vec<String>,
}

/// Checks every distinct set of start values of the sweep against the FMUs before anything
/// runs: a misspelt variable or a value of the wrong type is an error now, not a failed row.
pub fn check(sweep_file: &Path, episodes: &[Episode], fmu_dir: &Path) -> Result<(), SweepError> {
    let mut seen = BTreeSet::new();
    let mut sets = Vec::new();
    for ep in episodes {
        if seen.insert((ep.preset.clone(), ep.params.clone())) {
            sets.push(ep.overrides().map_err(|message| SweepError::Check {
                file: sweep_file.display().to_string(),
                message,
            })?);
        }
    }
    uris::algorithm::check_params(
        &crate::system::uris_system(),
        &[fmu_dir.to_path_buf()],
        &sets,
    )
    .map_err(|e| SweepError::Check {
        file: sweep_file.display().to_string(),
        message: e.to_string(),
    })
}

/// Runs the sweep of `cfg.file` into `cfg.output` and writes its report.
pub fn run(cfg: &SweepConfig) -> Result<Outcome, SweepError> {
    let sweep = Sweep::from_file(&cfg.file)?;
    let episodes = sweep.episodes();
    size(&sweep, episodes.len(), cfg.jobs)
        .check(cfg.force)
        .map_err(|e| SweepError::Check {
            file: cfg.file.display().to_string(),
            message: e.to_string(),
        })?;
    check(&cfg.file, &episodes, &cfg.fmu_dir)?;
    uris::algorithm::check_output_dir("--output", &cfg.output).map_err(|message| {
        SweepError::Check {
            file: cfg.file.display().to_string(),
            message,
        }
    })?;
    let dir = &cfg.output;
    let rows_dir = dir.join("episodes");
    std::fs::create_dir_all(&rows_dir).map_err(io(&rows_dir))?;
    let copy = dir.join(match cfg.file.extension().and_then(|e| e.to_str()) {
        Some("json") => "sweep-file.json",
        _ => "sweep.toml",
    });
    std::fs::copy(&cfg.file, &copy).map_err(io(&copy))?;
    let pending: Vec<&Episode> = episodes
        .iter()
        .filter(|e| row::read(dir, e).is_none_or(|r| r.status != Status::Ok))
        .collect();
    let resumed = episodes.len() - pending.len();
    if cfg.backend == Backend::Ray && !pending.is_empty() {
        ray::check_python(&cfg.ray)?;
    }
    if cfg.verbose {
        eprintln!(
            "sweep: {} episodes, {resumed} already in {}, {} to run ({})",
            episodes.len(),
            dir.display(),
            pending.len(),
            match cfg.backend {
                Backend::Local => "local threads",
                Backend::Ray => "Ray",
            }
        );
    }
    let started = Instant::now();
    let ran = if pending.is_empty() {
        Ok(())
    } else {
        match cfg.backend {
            Backend::Local => {
                run_local(&pending, cfg, &|ep, bar| row::run(ep, &cfg.fmu_dir, bar));
                Ok(())
            }
            Backend::Ray => ray::run(&pending, cfg),
        }
    };
    let wall = started.elapsed().as_secs_f64();
    // The report is written whatever the backend did: rows already there are not lost.
    let mut outcome = write_report(dir, &sweep, &episodes)?;
    outcome.backend = cfg.backend;
    outcome.resumed = resumed;
    outcome.run = pending.len();
    outcome.wall_time_s = wall;
    let path = dir.join("sweep.json");
    outcome.files.push(path.display().to_string());
    let text = serde_json::to_string_pretty(&outcome).map_err(|e| SweepError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(&path, text + "\n").map_err(io(&path))?;
    ran?;
    Ok(outcome)
}

/// Writes `results.csv`, `summary.csv`, `summary.md` and the figures from the row files in
/// `dir`.
pub fn write_report(
    dir: &Path,
    sweep: &Sweep,
    episodes: &[Episode],
) -> Result<Outcome, SweepError> {
    let rows: Vec<Option<RowFile>> = episodes.iter().map(|e| row::read(dir, e)).collect();
    let points = report::points(episodes, &rows);
    let mut files = Vec::new();
    for (name, text) in [
        ("results.csv", report::results_csv(sweep, episodes, &rows)),
        ("summary.csv", report::summary_csv(sweep, &points)),
        ("summary.md", report::summary_md(sweep, &points)),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(io(&p))?;
        files.push(p);
    }
    files.extend(report::figures(dir, sweep, episodes, &rows)?);
    let count = |s: Option<Status>| {
        rows.iter()
            .filter(|r| r.as_ref().map(|r| r.status) == s)
            .count()
    };
    Ok(Outcome {
        backend: Backend::Local,
        episodes: episodes.len(),
        resumed: 0,
        run: 0,
        ok: count(Some(Status::Ok)),
        failed: count(Some(Status::Failed)),
        missing: count(None),
        wall_time_s: 0.0,
        files: files.iter().map(|p| p.display().to_string()).collect(),
    })
}

/// Runs one episode, advancing the progress bar by its iterations.
pub type RunOne<'a> =
    dyn Fn(&Episode, Option<indicatif::ProgressBar>) -> Result<RowFile, String> + Sync + 'a;

/// Runs `pending` on worker threads with `run_one`, each episode up to `retries + 1` times, and
/// writes every row as soon as it is known. A panic in an episode is a failed attempt.
pub fn run_local(pending: &[&Episode], cfg: &SweepConfig, run_one: &RunOne<'_>) {
    let total = pending.len();
    let bar = std::io::stderr().is_terminal().then(|| {
        let iterations: usize = pending.iter().map(|e| e.iterations).sum();
        let bar = indicatif::ProgressBar::new(iterations as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("sweep {bar:40} {percent:>3}% {msg}, eta {eta}")
        {
            bar.set_style(style);
        }
        bar.set_message(format!("0/{total} episodes"));
        bar
    });
    let done = Mutex::new((0usize, 0usize));
    let workers = cfg.jobs.unwrap_or_else(crate::pool::cores);
    crate::pool::map(pending, workers, &|ep: &&Episode| {
        let ep = *ep;
        let t0 = Instant::now();
        let mut last = String::new();
        let mut result = None;
        for _ in 0..=cfg.retries {
            let attempt =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_one(ep, bar.clone())))
                    .unwrap_or_else(|_| Err("the episode panicked".into()));
            match attempt {
                Ok(r) => {
                    result = Some(r);
                    break;
                }
                Err(e) => last = e,
            }
        }
        let ok = result.is_some();
        let r = result.unwrap_or_else(|| row::failed(ep, cfg.retries + 1, &last));
        let written = row::write(&cfg.output, &r);
        if let Ok(mut d) = done.lock() {
            d.0 += 1;
            d.1 += usize::from(!ok || written.is_err());
            let (n, failed) = *d;
            if let Some(b) = &bar {
                b.set_message(format!("{n}/{total} episodes, {failed} failed"));
            } else if cfg.verbose {
                let what = match (&written, ok) {
                    (Err(e), _) => format!("not written: {e}"),
                    (Ok(()), true) => {
                        format!("done in {:.1} s", t0.elapsed().as_secs_f64())
                    }
                    (Ok(()), false) => r.error.clone(),
                };
                eprintln!(
                    "  sweep {n}/{total}: episode {} (seed {}) {what}",
                    ep.index, ep.seed
                );
            }
        }
    });
    if let Some(b) = bar {
        b.finish();
    }
}

/// `uris sweep-episode`: runs one episode (its JSON, as `uris sweep --list-episodes` prints
/// them) through the FMUs in `fmu_dir` and returns its row as one line of JSON.
pub fn episode_row(episode_json: &str, fmu_dir: &Path) -> Result<String, String> {
    let ep: Episode =
        serde_json::from_str(episode_json).map_err(|e| format!("the episode's JSON: {e}"))?;
    if ep.key_of_fields() != ep.key || format!("{:016x}", file::fnv1a(&ep.key)) != ep.id {
        return Err(format!(
            "episode {}: its fields do not give its key and id (altered on the way?)",
            ep.index
        ));
    }
    let r = row::run(&ep, fmu_dir, None)?;
    serde_json::to_string(&r).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn config(dir: &Path, retries: usize) -> SweepConfig {
        SweepConfig {
            file: dir.join("sweep.toml"),
            output: dir.join("out"),
            backend: Backend::Local,
            jobs: Some(2),
            retries,
            fmu_dir: "fmus".into(),
            ray: ray::RayOptions::default(),
            verbose: false,
            force: false,
        }
    }

    fn fake_row(ep: &Episode) -> RowFile {
        let mut values = std::collections::BTreeMap::new();
        for m in row::metric_columns() {
            values.insert(m, format!("{:?}", f64::from(ep.seed) * 0.5));
        }
        RowFile {
            id: ep.id.clone(),
            key: ep.key.clone(),
            status: Status::Ok,
            values,
            wall_time_s: "0.001".into(),
            error: String::new(),
        }
    }

    #[test]
    fn local_threads_retry_a_bounded_number_of_times_and_keep_the_others() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = config(dir.path(), 2);
        std::fs::create_dir_all(cfg.output.join("episodes")).unwrap();
        let sweep = Sweep::parse("iterations = 10\nseeds = [1, 2, 3, 4, 5]\n", false).unwrap();
        let eps = sweep.episodes();
        let pending: Vec<&Episode> = eps.iter().collect();
        let calls = AtomicUsize::new(0);
        let flaky = AtomicUsize::new(0);
        let fake = |ep: &Episode, _: Option<indicatif::ProgressBar>| -> Result<RowFile, String> {
            calls.fetch_add(1, Ordering::SeqCst);
            match ep.seed {
                2 => Err("always fails".into()),
                3 if flaky.fetch_add(1, Ordering::SeqCst) == 0 => Err("fails once".into()),
                4 if flaky.load(Ordering::SeqCst) < 100 => panic!("a bug"),
                _ => Ok(fake_row(ep)),
            }
        };
        run_local(&pending, &cfg, &fake);
        // seed 2: 3 attempts; seed 3: 2; seed 4: 3 panics; seeds 1, 5: 1 each
        assert_eq!(calls.load(Ordering::SeqCst), 3 + 2 + 3 + 2);
        let rows: Vec<RowFile> = eps
            .iter()
            .map(|e| row::read(&cfg.output, e).unwrap())
            .collect();
        let st: Vec<Status> = rows.iter().map(|r| r.status).collect();
        let (ok, failed) = (Status::Ok, Status::Failed);
        assert_eq!(st, [ok, failed, ok, failed, ok]);
        assert_eq!(rows[1].error, "failed after 3 attempts: always fails");
        assert_eq!(
            rows[3].error,
            "failed after 3 attempts: the episode panicked"
        );
        assert_eq!(rows[2].values["collisions"], "1.5");
    }

    #[test]
    fn a_sweep_resumes_without_running_what_is_done() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = config(dir.path(), 0);
        std::fs::create_dir_all(cfg.output.join("episodes")).unwrap();
        let sweep = Sweep::parse(
            "iterations = 10\nseeds = [1, 2]\n[grid]\n\"controller.epsilon\" = [0.1, 0.2]\n",
            false,
        )
        .unwrap();
        let eps = sweep.episodes();
        // episodes 0 and 2 done earlier, 1 failed earlier
        row::write(&cfg.output, &fake_row(&eps[0])).unwrap();
        row::write(&cfg.output, &fake_row(&eps[2])).unwrap();
        row::write(&cfg.output, &row::failed(&eps[1], 1, "x")).unwrap();
        let pending: Vec<&Episode> = eps
            .iter()
            .filter(|e| row::read(&cfg.output, e).is_none_or(|r| r.status != Status::Ok))
            .collect();
        let ran = Mutex::new(Vec::new());
        let fake = |ep: &Episode, _: Option<indicatif::ProgressBar>| -> Result<RowFile, String> {
            ran.lock().unwrap().push(ep.index);
            Ok(fake_row(ep))
        };
        run_local(&pending, &cfg, &fake);
        let mut ran = ran.into_inner().unwrap();
        ran.sort_unstable();
        assert_eq!(ran, [1, 3], "the failed one again and the one never run");
        let out = write_report(&cfg.output, &sweep, &eps).unwrap();
        assert_eq!((out.ok, out.failed, out.missing), (4, 0, 0));
        let csv = std::fs::read_to_string(cfg.output.join("results.csv")).unwrap();
        assert_eq!(csv.lines().count(), 5);
        assert_eq!(csv.matches(",ok,").count(), 4);
        for f in ["summary.csv", "summary.md", "fig_controller_epsilon.png"] {
            assert!(cfg.output.join(f).is_file(), "{f}");
        }
    }

    #[test]
    fn episode_row_refuses_bad_json_in_one_line() {
        let e = episode_row("{\"index\": 1}", Path::new("fmus")).unwrap_err();
        assert!(e.starts_with("the episode's JSON: missing field"), "{e}");
    }
}
