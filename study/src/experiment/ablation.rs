//! `uris experiment --ablation`: what each change of a preset does, measured.
//!
//! Starting from `paper`, the preset's steps (see `fmu_controller::presets`) are applied each on
//! its own and cumulatively (the last cumulative variant is the preset itself). Every variant runs
//! the same `episodes` hybrid episodes (seeds `seed`, `seed + 1`, …, the same for every variant,
//! so the variants are compared episode by episode) through the packed FMUs, on one worker thread
//! per core. Reported per variant, mean ± sd over the episodes: target in view and collisions in
//! the convergence window, collisions over the whole episode, Table 3's indexes, and the safety
//! reflex's mean control level in the window.

use std::collections::VecDeque;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use fmu_controller::presets::{Preset, PAPER};
use serde::Serialize;

use super::episode::{run_episode, EpisodeError, EpisodeSpec};
use super::episode_record::{episode_metrics, EpisodeId, EpisodeMetrics, MetricsConfig, LEARNERS};
use super::preset;
use super::stats::{self, MeanSd};
use super::table::fmt_ms;
use super::ExperimentError;
use crate::coordination::Coordinator;
use uris::system::ParamOverride;

/// One configuration of the ablation.
#[derive(Clone, Debug, Serialize)]
pub struct Variant {
    /// Row label, e.g. `paper`, `+ OA zone halved`, `paper + steps 1-2`.
    pub label: String,
    /// `paper`, `leave-one-out` or `cumulative`.
    pub kind: &'static str,
    /// The controller start values of the variant (on top of the paper's defaults).
    #[serde(serialize_with = "params_as_text")]
    pub params: Vec<ParamOverride>,
}

fn params_as_text<S: serde::Serializer>(p: &[ParamOverride], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(p.iter().map(|p| format!("{}={}", p.variable, p.value)))
}

/// The variants of `preset`: `paper`, the preset without each of its steps (leave-one-out),
/// then the steps cumulatively, ending at the preset.
#[must_use]
pub fn variants(preset: &Preset) -> Vec<Variant> {
    let params = |steps: &[&fmu_controller::presets::Step]| -> Vec<ParamOverride> {
        steps
            .iter()
            .flat_map(|s| s.changes.iter().map(preset::param))
            .collect()
    };
    let mut out = vec![Variant {
        label: PAPER.name.into(),
        kind: "paper",
        params: Vec::new(),
    }];
    for i in 0..preset.steps.len() {
        let others: Vec<_> = preset
            .steps
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, s)| s)
            .collect();
        out.push(Variant {
            label: format!(
                "{} without {}. {}",
                preset.name,
                i + 1,
                preset.steps[i].label
            ),
            kind: "leave-one-out",
            params: params(&others),
        });
    }
    for n in 2..=preset.steps.len() {
        let steps: Vec<_> = preset.steps[..n].iter().collect();
        let label = if n == preset.steps.len() {
            format!("{} (paper + 1-{n})", preset.name)
        } else {
            format!("paper + 1-{n}")
        };
        out.push(Variant {
            label,
            kind: "cumulative",
            params: params(&steps),
        });
    }
    out
}

/// What one variant measured.
#[derive(Clone, Debug, Serialize)]
pub struct VariantResult {
    pub variant: Variant,
    pub episodes: Vec<EpisodeMetrics>,
    pub visible_pct: Option<MeanSd>,
    pub visible_pct_min: Option<f64>,
    pub collisions_in_window: Option<MeanSd>,
    /// Episodes with at least one collision in the window.
    pub episodes_with_late_collisions: usize,
    pub collisions_total: Option<MeanSd>,
    /// Per learner (Table 3's order): average reward at convergence, null Q %, iterations %.
    pub avg_reward: Vec<Option<MeanSd>>,
    pub null_q_pct: Vec<Option<MeanSd>>,
    pub iterations_pct: Vec<Option<MeanSd>>,
    /// Mean control level of the safety reflex in the window, %, (horizontal, vertical).
    pub reflex_pct: [Option<MeanSd>; 2],
}

/// Validated configuration of the ablation.
#[derive(Clone, Debug)]
pub struct AblationConfig {
    pub preset: &'static Preset,
    pub episodes: usize,
    pub iterations: usize,
    pub step: f64,
    pub seed: i32,
    pub fmu_dir: PathBuf,
    pub scenario: Option<PathBuf>,
    /// The user's start values, applied after every variant's own.
    pub params: Vec<ParamOverride>,
    pub metrics: MetricsConfig,
    /// Show one line per finished episode on stderr.
    pub verbose: bool,
}

impl AblationConfig {
    /// What the ablation costs, for the size guard: every variant's episodes and the pilot's,
    /// one per core at a time.
    #[must_use]
    pub fn size(&self) -> uris::algorithm::JobSize<'static> {
        let episodes = ((variants(self.preset).len() + 1) * self.episodes) as f64;
        super::job_size(
            "this ablation",
            self.iterations,
            episodes,
            (crate::pool::cores() as f64).min(episodes),
            "use fewer --ablation-episodes or --ablation-iterations",
        )
    }
}

fn summarize(variant: Variant, episodes: Vec<EpisodeMetrics>) -> VariantResult {
    let col = |f: &dyn Fn(&EpisodeMetrics) -> Option<f64>| -> Option<MeanSd> {
        let v: Vec<f64> = episodes.iter().filter_map(f).collect();
        stats::mean_sd(&v)
    };
    let visible: Vec<f64> = episodes
        .iter()
        .map(|m| 100.0 * m.last_window.visible_share)
        .collect();
    VariantResult {
        visible_pct: stats::mean_sd(&visible),
        visible_pct_min: visible.iter().copied().reduce(f64::min),
        collisions_in_window: col(&|m| Some(m.last_window.collisions as f64)),
        episodes_with_late_collisions: episodes
            .iter()
            .filter(|m| m.last_window.collisions > 0)
            .count(),
        collisions_total: col(&|m| Some(m.total_collisions as f64)),
        avg_reward: (0..LEARNERS.len())
            .map(|j| col(&|m| m.learners[j].avg_reward))
            .collect(),
        null_q_pct: (0..LEARNERS.len())
            .map(|j| col(&|m| Some(m.learners[j].null_q_pct)))
            .collect(),
        iterations_pct: (0..LEARNERS.len())
            .map(|j| col(&|m| Some(m.learners[j].iterations_pct)))
            .collect(),
        reflex_pct: [0, 1].map(|p| col(&|m| m.reflex_control.map(|r| 100.0 * r[p]))),
        variant,
        episodes,
    }
}

/// Runs every variant's episodes with `run_one` (the FMUs: [`run_episode`]) on one worker per
/// core and summarizes them. Q tables go to a temporary directory.
pub fn run_with(
    cfg: &AblationConfig,
    run_one: &(dyn Fn(&EpisodeSpec) -> Result<super::EpisodeRecord, EpisodeError> + Sync),
) -> Result<Vec<VariantResult>, ExperimentError> {
    let tables = tempfile::tempdir().map_err(|e| ExperimentError::Io {
        path: "a temporary directory".into(),
        message: e.to_string(),
    })?;
    let variants = variants(cfg.preset);
    let mut queue = VecDeque::new();
    for (v, variant) in variants.iter().enumerate() {
        for index in 0..cfg.episodes {
            let mut params = variant.params.clone();
            params.extend_from_slice(&cfg.params);
            let seed = cfg.seed + index as i32;
            queue.push_back((
                v,
                EpisodeSpec {
                    id: EpisodeId {
                        coordinator: Coordinator::Hybrid,
                        index,
                        seed,
                    },
                    iterations: cfg.iterations,
                    step: cfg.step,
                    fmu_dir: cfg.fmu_dir.clone(),
                    scenario: cfg.scenario.clone(),
                    params,
                    q_save_file: tables.path().join(format!("v{v}_{index}.qtab")),
                    progress: None,
                },
            ));
        }
    }
    let total = queue.len();
    // On a terminal: one bar over all iterations of all episodes.
    if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new((total * cfg.iterations) as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "ablation {bar:40} {percent:>3}% {pos}/{len} iterations, eta {eta}",
        ) {
            bar.set_style(style);
        }
        for (_, spec) in &mut queue {
            spec.progress = Some(bar.clone());
        }
    }
    let queue = Vec::from(queue);
    let finished = AtomicUsize::new(0);
    let done = crate::pool::map(&queue, crate::pool::cores(), &|(v, spec): &(
        usize,
        EpisodeSpec,
    )| {
        let r = run_one(spec)
            .map_err(|e| e.to_string())
            .and_then(|rec| episode_metrics(&rec, &cfg.metrics).map_err(|e| e.to_string()));
        let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
        if cfg.verbose && spec.progress.is_none() {
            eprintln!(
                "  ablation {n}/{total}: {} episode {} (seed {})",
                variants[*v].label,
                spec.id.index + 1,
                spec.id.seed
            );
        }
        (*v, r)
    });
    let mut per: Vec<Vec<EpisodeMetrics>> = vec![Vec::new(); variants.len()];
    for (v, r) in done {
        let m = r.map_err(|message| {
            ExperimentError::Config(format!(
                "ablation, variant '{}': {message}",
                variants[v].label
            ))
        })?;
        per[v].push(m);
    }
    Ok(variants
        .into_iter()
        .zip(per)
        .map(|(variant, mut eps)| {
            eps.sort_by_key(|m| m.id.index);
            summarize(variant, eps)
        })
        .collect())
}

/// Runs the ablation through the packed FMUs.
pub fn run(cfg: &AblationConfig) -> Result<Vec<VariantResult>, ExperimentError> {
    run_with(cfg, &run_episode)
}

/// The fixed pilot's episodes on the ablation's scenario and seeds (in-process), the reference
/// row of the table.
pub fn pilot_reference(cfg: &AblationConfig) -> Result<Vec<crate::worlds::EpisodeFigures>, String> {
    let scenario = match &cfg.scenario {
        Some(p) => {
            std::sync::Arc::new(fmu_vehicle::Scenario::from_file(p).map_err(|e| e.to_string())?)
        }
        None => fmu_vehicle::Scenario::default_shared(),
    };
    let w = cfg.metrics.window.min(cfg.iterations) as u64;
    let ev = crate::worlds::EvaluationConfig {
        iterations: cfg.iterations as u64,
        window: w,
        block: w.max(1),
        jobs: crate::pool::cores(),
    };
    let seeds: Vec<i32> = (0..cfg.episodes as i32).map(|k| cfg.seed + k).collect();
    crate::pool::map(&seeds, ev.jobs, &|&seed| {
        crate::worlds::episode(&crate::worlds::Pilot::Fixed, scenario.clone(), seed, &ev)
    })
    .into_iter()
    .collect()
}

/// Episodes meeting both goals: ≥ 90 % of the window in view and no collision in it.
fn both_goals(r: &VariantResult) -> usize {
    r.episodes
        .iter()
        .filter(|m| m.last_window.visible_share >= 0.9 && m.last_window.collisions == 0)
        .count()
}

/// `ablation.md`: the table, the changes of every step and why.
#[must_use]
pub fn markdown(
    cfg: &AblationConfig,
    results: &[VariantResult],
    pilot: Option<&[crate::worlds::EpisodeFigures]>,
) -> String {
    let w = cfg.metrics.window.min(cfg.iterations);
    let n = cfg.episodes;
    let mut s = String::new();
    let _ = writeln!(s, "# Ablation: from `paper` to `{}`\n", cfg.preset.name);
    let seeds = if n == 1 {
        format!("seed {}", cfg.seed)
    } else {
        format!("seeds {}–{}", cfg.seed, cfg.seed + n as i32 - 1)
    };
    let spread = if n == 1 {
        "one episode, no standard deviation"
    } else {
        "mean ± sd over the episodes"
    };
    let _ = writeln!(
        s,
        "Hybrid coordinator, {n} episode{} per variant ({seeds}, the same for every variant) × {} iterations of {} s; \
         window = the last {w} iterations; {spread}. Produced by `uris experiment --ablation`.\n",
        if n == 1 { "" } else { "s" },
        cfg.iterations,
        cfg.step
    );
    let _ = writeln!(
        s,
        "| Variant | Both goals (95 % Wilson) | Target in view (window) | min | Collisions (window) | Episodes with one | Collisions (episode) | Reflex control h / v |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for r in results {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} of {} | {} | {} / {} |",
            r.variant.label,
            crate::worlds::rate(both_goals(r), r.episodes.len()),
            fmt_ms(&r.visible_pct, 1, " %"),
            r.visible_pct_min
                .map_or("n/a".into(), |v| format!("{v:.1} %")),
            fmt_ms(&r.collisions_in_window, 2, ""),
            r.episodes_with_late_collisions,
            r.episodes.len(),
            fmt_ms(&r.collisions_total, 1, ""),
            fmt_ms(&r.reflex_pct[0], 1, " %"),
            fmt_ms(&r.reflex_pct[1], 1, " %"),
        );
    }
    if let Some(p) = pilot {
        let a = crate::worlds::aggregate(p);
        let v: Vec<f64> = p.iter().map(|e| 100.0 * e.in_view()).collect();
        let c: Vec<f64> = p.iter().map(|e| f64::from(e.collisions_window)).collect();
        let t: Vec<f64> = p.iter().map(|e| f64::from(e.collisions)).collect();
        let _ = writeln!(
            s,
            "| fixed pilot (reference: 3 gains, no learning, no obstacle avoidance) | {} | {} | {:.1} % | {} | {} of {} | {} | n/a |",
            crate::worlds::rate(a.meet_goals, a.episodes),
            fmt_ms(&stats::mean_sd(&v), 1, " %"),
            100.0 * a.min_in_view,
            fmt_ms(&stats::mean_sd(&c), 2, ""),
            a.window_collision_episodes,
            a.episodes,
            fmt_ms(&stats::mean_sd(&t), 1, ""),
        );
    }
    let _ = writeln!(
        s,
        "\nTable 3's indexes of every variant (OA h / OA v / TF h / TF v):\n"
    );
    let _ = writeln!(
        s,
        "| Variant | Index | OA horiz. | OA vert. | TF horiz. | TF vert. |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for r in results {
        for (name, vals, d, unit) in [
            ("Average reward", &r.avg_reward, 3, ""),
            ("Null Q values", &r.null_q_pct, 1, " %"),
            ("Number of iter.", &r.iterations_pct, 1, " %"),
        ] {
            let cells: Vec<String> = vals.iter().map(|m| fmt_ms(m, d, unit)).collect();
            let label = if name == "Average reward" {
                r.variant.label.as_str()
            } else {
                ""
            };
            let _ = writeln!(s, "| {label} | {name} | {} |", cells.join(" | "));
        }
    }
    let _ = writeln!(s, "\nThe steps of `{}`:\n", cfg.preset.name);
    for (i, step) in cfg.preset.steps.iter().enumerate() {
        let changes: Vec<String> = step
            .changes
            .iter()
            .map(|c| format!("`{}` = {}", c.name, c.value))
            .collect();
        let _ = writeln!(
            s,
            "{}. **{}** ({}): {}.",
            i + 1,
            step.label,
            changes.join(", "),
            step.reason
        );
    }
    if !cfg.params.is_empty() {
        let p: Vec<String> = cfg
            .params
            .iter()
            .map(|p| format!("{}.{}={}", p.component, p.variable, p.value))
            .collect();
        let _ = writeln!(s, "\nEvery variant also had: {}.", p.join(", "));
    }
    s
}

/// The file stem of an ablation of `iterations` per episode: `ablation_100k`, `ablation_2500`.
#[must_use]
pub fn file_stem(iterations: usize) -> String {
    if iterations.is_multiple_of(1000) {
        format!("ablation_{}k", iterations / 1000)
    } else {
        format!("ablation_{iterations}")
    }
}

/// Writes `<stem>.md` and `<stem>.json` ([`file_stem`]) into `dir`; returns their paths.
pub fn write(
    dir: &Path,
    cfg: &AblationConfig,
    results: &[VariantResult],
    pilot: Option<&[crate::worlds::EpisodeFigures]>,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |e: std::io::Error| ExperimentError::Io {
            path: path.clone(),
            message: e.to_string(),
        }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let stem = file_stem(cfg.iterations);
    let md = dir.join(format!("{stem}.md"));
    std::fs::write(&md, markdown(cfg, results, pilot)).map_err(io(&md))?;
    let json = dir.join(format!("{stem}.json"));
    let text = serde_json::to_string_pretty(results).map_err(|e| ExperimentError::Io {
        path: json.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(&json, text).map_err(io(&json))?;
    Ok(vec![md, json])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::episode_record;
    use fmu_controller::presets::MISSION;
    use std::sync::Mutex;

    fn config(episodes: usize) -> AblationConfig {
        AblationConfig {
            preset: &MISSION,
            episodes,
            iterations: 2000,
            step: 1.0,
            seed: 3,
            fmu_dir: "fmus".into(),
            scenario: None,
            params: vec!["controller.trace_cutoff=0.001".parse().unwrap()],
            metrics: MetricsConfig {
                window: 1000,
                block: 1000,
            },
            verbose: false,
        }
    }

    /// A synthetic hybrid record for `spec`, as an episode of it would give.
    fn synthetic_record(spec: &EpisodeSpec) -> super::super::EpisodeRecord {
        let mut r =
            episode_record::tests::synthetic(Coordinator::Hybrid, spec.id.index, spec.iterations);
        r.id = spec.id.clone();
        r
    }

    #[test]
    fn every_variant_runs_the_same_seeds_and_the_report_names_each_step() {
        let seen = Mutex::new(Vec::new());
        let fake = |spec: &EpisodeSpec| -> Result<super::super::EpisodeRecord, EpisodeError> {
            let mut p: Vec<String> = spec
                .params
                .iter()
                .map(|p| format!("{}={}", p.variable, p.value))
                .collect();
            p.sort();
            seen.lock().unwrap().push((spec.id.seed, p));
            Ok(synthetic_record(spec))
        };
        let cfg = config(2);
        let results = run_with(&cfg, &fake).unwrap();
        let v = variants(&MISSION);
        assert_eq!(results.len(), v.len());
        let seen = seen.into_inner().unwrap();
        assert_eq!(seen.len(), v.len() * 2);
        // Seeds 3 and 4 for every variant; the user's parameter reaches every episode.
        for r in &results {
            let seeds: Vec<i32> = r.episodes.iter().map(|m| m.id.seed).collect();
            assert_eq!(seeds, [3, 4], "{}", r.variant.label);
            assert_eq!(r.episodes_with_late_collisions, 2);
            assert!((r.visible_pct.unwrap().mean - 75.0).abs() < 1e-9);
        }
        assert!(seen
            .iter()
            .all(|(_, p)| p.contains(&"trace_cutoff=0.001".to_string())));
        // The paper variant has no preset change; the last has all of them.
        assert_eq!(seen.iter().filter(|(_, p)| p.len() == 1).count(), 2);
        let n_mission = MISSION.changes().count() + 1;
        assert_eq!(seen.iter().filter(|(_, p)| p.len() == n_mission).count(), 2);
        let md = markdown(&cfg, &results, None);
        for s in MISSION.steps {
            assert!(md.contains(s.label), "{}", s.label);
        }
        assert!(
            md.contains("| paper | 0 of 2 (0.0 %, 0.0–65.8 %) | 75.0 ± 0.0 %"),
            "{md}"
        );
        assert!(md.contains("seeds 3–4"));
        let dir = tempfile::tempdir().unwrap();
        let files = write(dir.path(), &cfg, &results, None).unwrap();
        assert!(files.iter().all(|f| f.is_file()));
        assert!(dir.path().join("ablation_2k.json").is_file());
    }

    #[test]
    fn one_episode_per_variant_shows_no_spread() {
        let fake = |spec: &EpisodeSpec| -> Result<super::super::EpisodeRecord, EpisodeError> {
            Ok(synthetic_record(spec))
        };
        let cfg = config(1);
        let md = markdown(&cfg, &run_with(&cfg, &fake).unwrap(), None);
        assert!(!md.contains('±'), "{md}");
        assert!(md.contains("1 episode per variant"));
    }

    #[test]
    fn a_failing_episode_names_its_variant() {
        let fake = |spec: &EpisodeSpec| -> Result<super::super::EpisodeRecord, EpisodeError> {
            // only the variant without the reflex lacks guard_range but has recovery_search
            let has = |v: &str| spec.params.iter().any(|p| p.variable == v);
            if has("recovery_search") && !has("guard_range") {
                Err(uris::Error::Other("boom".into()).into())
            } else {
                Ok(synthetic_record(spec))
            }
        };
        let e = run_with(&config(1), &fake).unwrap_err().to_string();
        assert!(e.contains("boom") && e.contains("safety reflex"), "{e}");
    }

    #[test]
    fn variants_are_paper_leave_one_out_then_cumulative_ending_at_the_preset() {
        let v = variants(&MISSION);
        let k = MISSION.steps.len();
        assert_eq!(v.len(), 1 + k + (k - 1));
        assert_eq!(v[0].label, "paper");
        assert!(v[0].params.is_empty());
        let all = preset::params_of(&MISSION).len();
        for (i, s) in MISSION.steps.iter().enumerate() {
            assert_eq!(v[1 + i].params.len(), all - s.changes.len());
            assert_eq!(v[1 + i].kind, "leave-one-out");
            let left_out = preset::param(&s.changes[0]);
            assert!(!v[1 + i].params.contains(&left_out), "{}", v[1 + i].label);
        }
        let last = v.last().unwrap();
        assert_eq!(last.params, preset::params_of(&MISSION));
        assert!(last.label.starts_with("mission"));
        assert_eq!(file_stem(100_000), "ablation_100k");
        assert_eq!(file_stem(2500), "ablation_2500");
    }
}
