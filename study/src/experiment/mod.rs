//! `uris experiment`: the paper's experiment (SPEC §5, paper §7.2).
//!
//! Every coordinator compared (hybrid and competitive by default) runs `episodes` episodes of
//! `iterations` steps of `step` seconds through the packed FMUs, all episodes in parallel threads
//! with distinct seeds. Each episode records the controller's and vehicle's outputs listed in
//! [`episode_record::recorded_variables`] at every iteration, in memory, and the controller saves
//! its Q tables at termination. From these the report writes `table3.md`/`table3.json`, the
//! figures and `summary.json`.
//!
//! Map: [`stats`] (pure statistics), [`episode_record`] (an episode's series and its indexes),
//! [`table`] (Table 3), [`figures`] (plotters drawing), [`report`] (files from records),
//! [`episode`] (one episode through the FMUs).

pub mod ablation;
pub mod episode;
pub mod episode_record;
pub mod figures;
pub mod preset;
pub mod report;
pub mod stats;
pub mod table;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use fmu_vehicle::geometry::Obstacle;
use fmu_vehicle::Scenario;
use serde::Serialize;

pub use crate::coordination::Coordinator;
pub use episode::EpisodeError;
pub use episode_record::{EpisodeId, EpisodeRecord};
use episode_record::{EpisodeMetrics, LEARNERS};
pub use report::ReportConfig;

/// The goals of the experiment for the hybrid coordinator after learning, checked on the
/// convergence window of every hybrid episode.
pub const GOAL_MIN_VISIBLE_SHARE: f64 = 0.9;

/// Validated configuration of `uris experiment`.
#[derive(Clone, Debug, Serialize)]
pub struct ExperimentConfig {
    pub output: PathBuf,
    /// Episodes per coordinator.
    pub episodes: usize,
    /// Iterations (communication steps) per episode.
    pub iterations: usize,
    /// Communication step, s.
    pub step: f64,
    /// Directory holding `uris_vehicle.fmu` and `uris_controller.fmu` (written to `summary.json`
    /// relative to the current directory when it lies inside it, so reports name no machine's
    /// paths).
    #[serde(serialize_with = "path_in_current_dir")]
    pub fmu_dir: PathBuf,
    /// `fmu_dir` is a private directory the FMUs built into the program were unpacked into:
    /// `summary.json` says "built into uris" (its path differs from run to run).
    #[serde(skip)]
    pub fmus_built_in: bool,
    /// Seed of the first episode; episode k of the run (over all coordinators) gets `seed + k`.
    pub seed: i32,
    pub coordinators: Vec<Coordinator>,
    /// Scenario file for the vehicle (`None`: the FMU's own resources/scenario.json).
    pub scenario: Option<PathBuf>,
    /// The controller preset (`paper`, `mission`), applied before `params`.
    pub preset: String,
    /// Extra start values `component.variable=value` for every episode (e.g.
    /// `controller.epsilon=0.05`); the experiment's own (seed, coordination, q_save_file,
    /// scenario) are set after them and win.
    #[serde(serialize_with = "params_as_text")]
    pub params: Vec<uris::system::ParamOverride>,
    pub report: ReportConfig,
    /// Run even when [`ExperimentConfig::size`] is over the size guard's limits.
    #[serde(skip)]
    pub force: bool,
}

fn path_in_current_dir<S: serde::Serializer>(p: &Path, s: S) -> Result<S::Ok, S::Error> {
    let here = std::env::current_dir().unwrap_or_default();
    let shown = p.strip_prefix(&here).unwrap_or(p);
    s.serialize_str(&shown.to_string_lossy())
}

fn params_as_text<S: serde::Serializer>(
    p: &[uris::system::ParamOverride],
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_seq(
        p.iter()
            .map(|p| format!("{}.{}={}", p.component, p.variable, p.value)),
    )
}

impl ExperimentConfig {
    /// The defaults of SPEC §5: 4 episodes × 100,000 iterations of 1 s, hybrid and competitive.
    #[must_use]
    pub fn new(output: PathBuf) -> Self {
        ExperimentConfig {
            output,
            episodes: 4,
            iterations: 100_000,
            step: 1.0,
            fmu_dir: PathBuf::from("target/fmu"),
            fmus_built_in: false,
            seed: 1,
            coordinators: vec![Coordinator::Hybrid, Coordinator::Competitive],
            scenario: None,
            preset: "paper".into(),
            params: Vec::new(),
            report: ReportConfig::default(),
            force: false,
        }
    }

    /// What the experiment costs, for the size guard: every episode of every coordinator at
    /// once, each holding its recorded series in memory until the report is written.
    #[must_use]
    pub fn size(&self) -> uris::algorithm::JobSize<'static> {
        let episodes = (self.episodes * self.coordinators.len()) as f64;
        job_size(
            "this experiment",
            self.iterations,
            episodes,
            episodes,
            "use fewer --episodes or --iterations",
        )
    }

    /// Checks the values before anything runs.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        let bad = |m: String| Err(ExperimentError::Config(m));
        if self.episodes == 0 {
            return bad("--episodes must be at least 1".into());
        }
        if self.iterations == 0 {
            return bad("--iterations must be at least 1".into());
        }
        if !(self.step > 0.0 && self.step.is_finite()) {
            return bad(format!(
                "--step must be a positive number of seconds, got {}",
                self.step
            ));
        }
        if self.coordinators.is_empty() {
            return bad("at least one coordinator is needed".into());
        }
        if let Err(e) = preset::named(&self.preset) {
            return bad(e);
        }
        let n = self.episodes * self.coordinators.len();
        if i64::from(self.seed) + n as i64 > i64::from(i32::MAX) {
            return bad(format!(
                "--seed {} leaves no room for {n} distinct seeds",
                self.seed
            ));
        }
        // --window sets both the window and the block of the mission indexes.
        if self.report.metrics.window == 0 || self.report.metrics.block == 0 {
            return bad("--window must be at least 1 iteration".into());
        }
        if self.report.curve_stride == 0 {
            return bad("the reward curves' stride must be at least 1 iteration".into());
        }
        if let Err(e) = uris::algorithm::check_output_dir("--output", &self.output) {
            return bad(e);
        }
        self.size()
            .check(self.force)
            .map_err(|e| ExperimentError::TooBig(e.to_string()))
    }

    /// The episodes to run, coordinator by coordinator, each with its own seed and table file.
    #[must_use]
    pub fn episodes(&self) -> Vec<episode::EpisodeSpec> {
        let params = preset::with_preset(Some(&self.preset), &self.params).unwrap_or_default();
        let mut out = Vec::new();
        for (ci, c) in self.coordinators.iter().enumerate() {
            for index in 0..self.episodes {
                let k = ci * self.episodes + index;
                let seed = self.seed + k as i32;
                out.push(episode::EpisodeSpec {
                    id: EpisodeId {
                        coordinator: *c,
                        index,
                        seed,
                    },
                    iterations: self.iterations,
                    step: self.step,
                    fmu_dir: self.fmu_dir.clone(),
                    scenario: self.scenario.clone(),
                    params: params.clone(),
                    q_save_file: self.output.join("q_tables").join(format!(
                        "{}_{}.qtab",
                        c.name(),
                        index + 1
                    )),
                    progress: None,
                });
            }
        }
        out
    }
}

/// The size guard's figures of `episodes` episodes of the URIS system (two FMUs) of
/// `iterations` steps, `held` of them holding their recorded series
/// ([`episode_record::recorded_variables`], 8 bytes a value) in memory at once: the one guard
/// of `uris run` ([`uris::algorithm::JobSize`]) for the experiment, its ablation and the sweep.
#[must_use]
pub fn job_size(
    what: &'static str,
    iterations: usize,
    episodes: f64,
    held: f64,
    fewer: &'static str,
) -> uris::algorithm::JobSize<'static> {
    let columns = episode_record::recorded_variables().len();
    uris::algorithm::JobSize {
        what,
        steps: iterations as f64,
        components: 2,
        episodes,
        fewer_steps: fewer,
        bytes: Some(uris::algorithm::JobBytes {
            bytes: iterations as f64 * columns as f64 * 8.0 * held,
            verb: "hold",
            of: "of recorded series in memory",
            factors: format!(
                "{iterations} iterations x {columns} variables x 8 bytes x {held} episodes at once"
            ),
            smaller: fewer,
        }),
    }
}

/// Why the experiment stopped.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error("experiment: {0}")]
    Config(String),
    /// Refused by the size guard (the message names the job).
    #[error("{0}")]
    TooBig(String),
    #[error("experiment, {coordinator} episode {episode} (seed {seed}): {message}")]
    Episode {
        coordinator: &'static str,
        episode: usize,
        seed: i32,
        message: String,
    },
    #[error("experiment: {0}")]
    Report(#[from] report::ReportError),
    #[error("experiment: scenario: {0}")]
    Scenario(#[from] fmu_vehicle::ScenarioError),
    #[error("experiment: {path}: {message}")]
    Io { path: String, message: String },
    /// Ctrl-C or SIGTERM: the episodes stopped at their next step.
    #[error("interrupted: {done} of {total} episodes completed; the report was not written (nothing of an earlier report was changed but its Q tables)")]
    Interrupted { done: usize, total: usize },
}

/// The result of the goal check of one hybrid episode.
#[derive(Clone, Debug, Serialize)]
pub struct GoalCheck {
    pub episode: usize,
    pub seed: i32,
    pub collisions_in_window: i64,
    pub visible_share_in_window: f64,
    pub no_collisions: bool,
    pub target_in_view: bool,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub config: ExperimentConfig,
    /// Wall time of the episodes, s: printed, not written (`summary.json` holds only what the
    /// inputs determine, so a rerun of a committed experiment leaves its files unchanged).
    #[serde(skip)]
    pub wall_time_s: f64,
    pub episodes_run: usize,
    pub iterations_total: usize,
    /// The goal check on the convergence window of every hybrid episode.
    pub goals: Vec<GoalCheck>,
    pub goals_met: bool,
    pub episodes: Vec<EpisodeMetrics>,
    pub files: Vec<String>,
}

/// The pool and obstacles seen from above, for the plan view.
#[must_use]
pub fn plan_scene(s: &Scenario) -> figures::PlanScene {
    let mut scene = figures::PlanScene {
        pool: (s.pool.min.x, s.pool.max.x, s.pool.min.y, s.pool.max.y),
        boxes: Vec::new(),
        cylinders: Vec::new(),
        loop_path: s.target.samples().map(|p| (p.x, p.y)).collect(),
    };
    for o in &s.obstacles {
        match o {
            Obstacle::Box(b) => scene.boxes.push((
                b.min.x,
                b.max.x,
                b.min.y,
                b.max.y,
                format!("box, z {:.1} to {:.1} m", b.min.z, b.max.z),
            )),
            Obstacle::Cylinder(c) => {
                scene.cylinders.push((
                    c.cx,
                    c.cy,
                    c.radius,
                    format!("pillar, z {:.1} to {:.1} m", c.z_min, c.z_max),
                ));
            }
        }
    }
    scene
}

/// Runs the experiment with the episode runner `run_one` (the FMUs: [`episode::run_episode`]),
/// all episodes in parallel threads, then writes the report into `cfg.output`.
pub fn run_with(
    cfg: &ExperimentConfig,
    run_one: &(dyn Fn(&episode::EpisodeSpec) -> Result<EpisodeRecord, EpisodeError> + Sync),
) -> Result<Summary, ExperimentError> {
    cfg.validate()?;
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |e: std::io::Error| ExperimentError::Io {
            path: path.clone(),
            message: e.to_string(),
        }
    };
    let scenario = match &cfg.scenario {
        Some(p) => Scenario::from_file(p)?,
        None => (*Scenario::default_shared()).clone(),
    };
    let tables_dir = cfg.output.join("q_tables");
    let made_tables_dir = !tables_dir.exists();
    std::fs::create_dir_all(&tables_dir).map_err(io(&tables_dir))?;
    let mut specs = cfg.episodes();
    // On a terminal: one line per episode with its iterations.
    let bars = std::io::stderr()
        .is_terminal()
        .then(indicatif::MultiProgress::new);
    if let Some(multi) = &bars {
        let style = indicatif::ProgressStyle::with_template(
            "{prefix:<28} {bar:30} {pos:>7}/{len} iterations, eta {eta}",
        )
        .ok();
        for spec in &mut specs {
            let bar = multi.add(indicatif::ProgressBar::new(spec.iterations as u64));
            if let Some(s) = &style {
                bar.set_style(s.clone());
            }
            bar.set_prefix(format!(
                "{} episode {} (seed {})",
                spec.id.coordinator.name(),
                spec.id.index + 1,
                spec.id.seed
            ));
            spec.progress = Some(bar);
        }
    }
    let started = Instant::now();
    // Every episode at once, as the paper's experiment runs them.
    let results: Vec<Result<EpisodeRecord, EpisodeError>> =
        crate::pool::map(&specs, specs.len(), &|spec: &episode::EpisodeSpec| {
            let t0 = Instant::now();
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_one(spec)))
                .unwrap_or(Err(EpisodeError::Panicked));
            if let Some(bar) = &spec.progress {
                bar.finish();
            } else if r.is_ok() {
                eprintln!(
                    "  {} episode {} (seed {}) done in {:.1} s",
                    spec.id.coordinator.name(),
                    spec.id.index + 1,
                    spec.id.seed,
                    t0.elapsed().as_secs_f64()
                );
            }
            r
        });
    let run_time = started.elapsed().as_secs_f64();
    if uris::interrupt::requested() {
        if made_tables_dir {
            // Only if empty: what the interrupted controllers saved stays.
            let _ = std::fs::remove_dir(&tables_dir);
        }
        return Err(ExperimentError::Interrupted {
            done: results.iter().filter(|r| r.is_ok()).count(),
            total: results.len(),
        });
    }
    let mut records = Vec::with_capacity(results.len());
    for (spec, r) in specs.iter().zip(results) {
        records.push(r.map_err(|e| ExperimentError::Episode {
            coordinator: spec.id.coordinator.name(),
            episode: spec.id.index + 1,
            seed: spec.id.seed,
            message: e.to_string(),
        })?);
    }
    // Figure 12 from the tables the hybrid controllers saved at termination.
    let mut oa_tables = Vec::new();
    for r in records
        .iter()
        .filter(|r| r.id.coordinator == Coordinator::Hybrid)
    {
        if let Some(path) = &r.q_table_file {
            let tables =
                fmu_controller::tables::load(path).map_err(|e| ExperimentError::Episode {
                    coordinator: r.id.coordinator.name(),
                    episode: r.id.index + 1,
                    seed: r.id.seed,
                    message: format!("reading the saved Q tables: {e}"),
                })?;
            if let Some(t) = tables.into_iter().next() {
                oa_tables.push(t);
            }
        }
    }
    let rep = report::write_report(
        &cfg.output,
        &records,
        &oa_tables,
        &plan_scene(&scenario),
        &preset::with_preset(Some(&cfg.preset), &cfg.params)
            .unwrap_or_default()
            .iter()
            .map(|p| format!("{}.{}={}", p.component, p.variable, p.value))
            .collect::<Vec<_>>(),
        &cfg.report,
    )?;
    let goals: Vec<GoalCheck> = rep
        .metrics
        .iter()
        .filter(|m| m.id.coordinator == Coordinator::Hybrid)
        .map(|m| GoalCheck {
            episode: m.id.index + 1,
            seed: m.id.seed,
            collisions_in_window: m.last_window.collisions,
            visible_share_in_window: m.last_window.visible_share,
            no_collisions: m.last_window.collisions == 0,
            target_in_view: m.last_window.visible_share >= GOAL_MIN_VISIBLE_SHARE,
        })
        .collect();
    let goals_met = !goals.is_empty() && goals.iter().all(|g| g.no_collisions && g.target_in_view);
    let mut files: Vec<String> = rep.files.iter().map(|p| p.display().to_string()).collect();
    let summary_path = cfg.output.join("summary.json");
    files.push(summary_path.display().to_string());
    let mut config = cfg.clone();
    if config.fmus_built_in {
        config.fmu_dir = PathBuf::from("built into uris");
    }
    let summary = Summary {
        config,
        wall_time_s: run_time,
        episodes_run: records.len(),
        iterations_total: records.iter().map(EpisodeRecord::len).sum(),
        goals,
        goals_met,
        episodes: rep.metrics,
        files,
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| ExperimentError::Io {
        path: summary_path.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(&summary_path, text).map_err(io(&summary_path))?;
    Ok(summary)
}

/// Checks what needs the FMUs before anything is written: the scenario file reads, and every
/// start value (the preset's and `cfg.params`) names a variable of the URIS system's FMUs in
/// `cfg.fmu_dir` that can be set to it.
pub fn check_inputs(cfg: &ExperimentConfig) -> Result<(), ExperimentError> {
    if let Some(p) = &cfg.scenario {
        Scenario::from_file(p)?;
    }
    let params =
        preset::with_preset(Some(&cfg.preset), &cfg.params).map_err(ExperimentError::Config)?;
    uris::algorithm::check_params(
        &crate::system::uris_system(),
        std::slice::from_ref(&cfg.fmu_dir),
        &[params],
    )
    .map_err(|e| ExperimentError::Config(e.to_string()))
}

/// Runs the experiment through the packed FMUs, after [`ExperimentConfig::validate`] and
/// [`check_inputs`].
pub fn run(cfg: &ExperimentConfig) -> Result<Summary, ExperimentError> {
    cfg.validate()?;
    check_inputs(cfg)?;
    run_with(cfg, &episode::run_episode)
}

/// The short table printed at the end of `uris experiment`.
#[must_use]
pub fn summary_text(s: &Summary, total_wall_s: f64) -> String {
    let mut out = String::new();
    let w = s.config.report.metrics.window.min(s.config.iterations);
    out.push_str(&format!(
        "{} episodes × {} iterations ({} in all): simulation {:.1} s wall, whole experiment {:.1} s\n",
        s.episodes_run, s.config.iterations, s.iterations_total, s.wall_time_s, total_wall_s
    ));
    out.push_str(&format!(
        "{:<12} {:<10} {:>18} {:>14} {:>14}\n",
        "coordinator", "learner", "avg reward (conv.)", "null Q %", "iterations %"
    ));
    for c in &s.config.coordinators {
        let eps: Vec<&EpisodeMetrics> = s
            .episodes
            .iter()
            .filter(|m| m.id.coordinator == *c)
            .collect();
        for (j, l) in LEARNERS.iter().enumerate() {
            let ms = |f: &dyn Fn(&EpisodeMetrics) -> Option<f64>, d: usize| {
                let v: Vec<f64> = eps.iter().filter_map(|m| f(m)).collect();
                table::fmt_ms(&stats::mean_sd(&v), d, "")
            };
            out.push_str(&format!(
                "{:<12} {:<10} {:>18} {:>14} {:>14}\n",
                c.name(),
                l.prefix,
                ms(&|m| m.learners[j].avg_reward, 3),
                ms(&|m| Some(m.learners[j].null_q_pct), 1),
                ms(&|m| Some(m.learners[j].iterations_pct), 1),
            ));
        }
    }
    out.push_str(&format!("last {w} iterations of each episode:\n"));
    for m in &s.episodes {
        out.push_str(&format!(
            "  {:<12} episode {} (seed {}): {} collisions (total {}), target in view {:.1} %, mean distance {}\n",
            m.id.coordinator.name(),
            m.id.index + 1,
            m.id.seed,
            m.last_window.collisions,
            m.total_collisions,
            100.0 * m.last_window.visible_share,
            m.last_window.mean_distance.map_or("n/a".into(), |d| format!("{d:.2} m")),
        ));
    }
    out.push_str(&format!(
        "hybrid goals (no collisions and target in view ≥ {:.0} % in the last {w} iterations of every episode): {}\n",
        100.0 * GOAL_MIN_VISIBLE_SHARE,
        if s.goals_met { "met" } else { "NOT met" }
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(dir: &Path) -> ExperimentConfig {
        let mut cfg = ExperimentConfig::new(dir.to_path_buf());
        cfg.episodes = 2;
        cfg.iterations = 2000;
        cfg.seed = 7;
        cfg.report.metrics = episode_record::MetricsConfig {
            window: 500,
            block: 500,
        };
        cfg.report.curve_stride = 10;
        cfg
    }

    #[test]
    fn episodes_get_distinct_seeds_and_table_files() {
        let cfg = small(Path::new("out"));
        let specs = cfg.episodes();
        assert_eq!(specs.len(), 4);
        let seeds: Vec<i32> = specs.iter().map(|s| s.id.seed).collect();
        assert_eq!(seeds, vec![7, 8, 9, 10]);
        assert_eq!(specs[2].id.coordinator, Coordinator::Competitive);
        assert_eq!(specs[2].id.index, 0);
        assert_eq!(
            specs[3].q_save_file,
            Path::new("out/q_tables/competitive_2.qtab")
        );
    }

    #[test]
    fn bad_configurations_are_refused_before_running() {
        let mut cfg = small(Path::new("out"));
        cfg.episodes = 0;
        assert!(cfg
            .validate()
            .unwrap_err()
            .to_string()
            .contains("--episodes"));
        let mut cfg = small(Path::new("out"));
        cfg.step = f64::NAN;
        assert!(cfg.validate().unwrap_err().to_string().contains("--step"));
        let mut cfg = small(Path::new("out"));
        cfg.seed = i32::MAX - 1;
        assert!(cfg
            .validate()
            .unwrap_err()
            .to_string()
            .contains("distinct seeds"));
    }

    #[test]
    fn an_experiment_of_days_or_terabytes_is_refused_unless_forced() {
        let mut cfg = small(Path::new("out"));
        cfg.episodes = 1_000_000;
        cfg.iterations = 100_000;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(
            e.starts_with("this experiment makes 4.00e11 FMU steps (100000 steps x 2 components x 2000000 episodes)"),
            "{e}"
        );
        assert!(e.contains("--episodes or --iterations, or --force"), "{e}");
        // few steps, but every series held at once
        cfg.episodes = 20_000;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("would hold about"), "{e}");
        assert!(e.contains("GB of recorded series in memory"), "{e}");
        cfg.force = true;
        assert!(cfg.validate().is_ok());
        // the paper's experiment passes
        assert!(ExperimentConfig::new("out".into()).validate().is_ok());
    }

    #[test]
    fn run_with_a_fake_runner_writes_every_file_and_checks_the_goals() {
        let dir = tempfile::tempdir().unwrap();
        let mut cfg = small(dir.path());
        // An absolute directory inside the current one is reported relative to it.
        cfg.fmu_dir = std::env::current_dir().unwrap().join("target").join("fmu");
        let fake = |spec: &episode::EpisodeSpec| -> Result<EpisodeRecord, EpisodeError> {
            let mut r = episode_record::tests::synthetic(
                spec.id.coordinator,
                spec.id.index,
                spec.iterations,
            );
            r.id = spec.id.clone();
            Ok(r)
        };
        let s = run_with(&cfg, &fake).unwrap();
        assert_eq!(s.episodes_run, 4);
        assert_eq!(s.iterations_total, 8000);
        // The synthetic episodes keep colliding and see the target 3 iterations in 4.
        assert_eq!(s.goals.len(), 2);
        assert!(!s.goals_met);
        assert!(s
            .goals
            .iter()
            .all(|g| !g.target_in_view && (g.visible_share_in_window - 0.75).abs() < 1e-12));
        for f in [
            "table3.md",
            "table3.json",
            "summary.json",
            "fig10_oa_avg_reward.png",
            "mission.png",
            "plan_view.png",
        ] {
            assert!(dir.path().join(f).is_file(), "{f}");
        }
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(v["episodes"].as_array().unwrap().len(), 4);
        assert_eq!(v["goals_met"], false);
        assert_eq!(
            v["config"]["fmu_dir"], "target/fmu",
            "relative to the workspace"
        );
        let text = summary_text(&s, 1.0);
        assert!(text.contains("hybrid       oa_h"));
        assert!(text.contains("NOT met"));
    }

    /// A rerun writes the same bytes: nothing that varies from run to run (the wall time, a
    /// temporary FMU directory) is in the files.
    #[test]
    fn a_rerun_rewrites_every_file_byte_for_byte() {
        let fake = |spec: &episode::EpisodeSpec| -> Result<EpisodeRecord, EpisodeError> {
            std::thread::sleep(std::time::Duration::from_millis(u64::from(
                spec.id.seed.unsigned_abs() % 3,
            )));
            let mut r = episode_record::tests::synthetic(
                spec.id.coordinator,
                spec.id.index,
                spec.iterations,
            );
            r.id = spec.id.clone();
            Ok(r)
        };
        let files = |dir: &Path| -> Vec<(PathBuf, Vec<u8>)> {
            let mut out = Vec::new();
            for sub in [dir.to_path_buf(), dir.join("q_tables")] {
                for e in std::fs::read_dir(&sub).unwrap() {
                    let p = e.unwrap().path();
                    if p.is_file() {
                        out.push((p.clone(), std::fs::read(&p).unwrap()));
                    }
                }
            }
            out.sort();
            out
        };
        let dir = tempfile::tempdir().unwrap();
        let mut cfg = small(&dir.path().join("out"));
        cfg.fmus_built_in = true;
        cfg.fmu_dir = dir.path().join("uris-fmus-1");
        run_with(&cfg, &fake).unwrap();
        let first = files(&cfg.output);
        cfg.fmu_dir = dir.path().join("uris-fmus-2");
        run_with(&cfg, &fake).unwrap();
        assert!(first.len() > 5);
        assert!(first == files(&cfg.output), "a file changed");
        let summary = std::fs::read_to_string(cfg.output.join("summary.json")).unwrap();
        assert!(!summary.contains("wall"), "{summary}");
        assert!(
            summary.contains("\"fmu_dir\": \"built into uris\""),
            "{summary}"
        );
    }

    #[test]
    fn a_failing_episode_names_itself() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = small(dir.path());
        let fail = |spec: &episode::EpisodeSpec| -> Result<EpisodeRecord, EpisodeError> {
            if spec.id.seed == 9 {
                Err(uris::Error::Other(
                    "uris_vehicle: fmi2DoStep returned fmi2Error at t = 3".into(),
                )
                .into())
            } else {
                let mut r =
                    episode_record::tests::synthetic(spec.id.coordinator, spec.id.index, 10);
                r.id = spec.id.clone();
                Ok(r)
            }
        };
        let e = run_with(&cfg, &fail).unwrap_err().to_string();
        assert_eq!(e, "experiment, competitive episode 1 (seed 9): uris_vehicle: fmi2DoStep returned fmi2Error at t = 3");
    }

    /// An idle vehicle's decaying velocities and thrust lags must reach 0, not stay on
    /// subnormal numbers: these made the episodes in which the vehicle rests about 10 times
    /// slower (161 s instead of 18 s for the whole experiment).
    #[test]
    fn an_idle_vehicle_carries_no_subnormal_numbers() {
        use fmu_vehicle::{Setpoints, Vehicle, VehicleConfig};
        let mut v =
            Vehicle::new(VehicleConfig::default(), Scenario::default_shared(), 0.0).unwrap();
        v.set_setpoints(Setpoints {
            u: 1.0,
            w: 0.5,
            r: 0.5,
        });
        for k in 0..600 {
            if k == 100 {
                v.set_setpoints(Setpoints {
                    u: 0.0,
                    w: 0.0,
                    r: 0.0,
                });
            }
            v.step(k as f64, 1.0).unwrap();
        }
        let s = v.state().to_array();
        assert!(
            s.iter().all(|x| !x.is_subnormal()),
            "subnormal state: {s:?}"
        );
        assert!(s[7] == 0.0, "the yaw rate came to rest: {}", s[7]);
    }

    #[test]
    fn plan_scene_of_the_default_pool() {
        let s = plan_scene(&Scenario::default_shared());
        let (x0, x1, y0, y1) = s.pool;
        assert!(x1 > x0 && y1 > y0);
        assert!(!s.boxes.is_empty() || !s.cylinders.is_empty());
        assert!(s.loop_path.len() > 10);
    }
}
