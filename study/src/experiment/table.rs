//! The experiment's Table 3: per learner and coordinator, the average reward at convergence, the
//! share of never-updated Q entries and the share of active iterations, as mean ± sd over the
//! episodes, beside the paper's published row.

use serde::Serialize;

use super::episode_record::{EpisodeMetrics, LEARNERS};
use super::stats::{mean_sd, MeanSd};
use crate::coordination::Coordinator;
use fmu_controller::stats::REWARD_WINDOW;

/// One column of the paper's Table 3 (Carreras, Batlle, Ridao, Pagès). These published values are
/// the only numbers typed into the experiment; they are printed as the paper's, for comparison.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperColumn {
    pub avg_reward: f64,
    pub null_q_pct: f64,
    pub iterations_pct: f64,
}

/// The paper's Table 3, in the order of [`LEARNERS`] (OA h, OA v, TF h, TF v).
pub const PAPER_TABLE3: [PaperColumn; 4] = [
    PaperColumn {
        avg_reward: -0.35,
        null_q_pct: 32.0,
        iterations_pct: 42.0,
    },
    PaperColumn {
        avg_reward: -0.06,
        null_q_pct: 17.0,
        iterations_pct: 36.0,
    },
    PaperColumn {
        avg_reward: -3.43,
        null_q_pct: 27.0,
        iterations_pct: 31.0,
    },
    PaperColumn {
        avg_reward: -0.97,
        null_q_pct: 22.0,
        iterations_pct: 31.0,
    },
];

/// Our indexes of one learner under one coordinator, over the episodes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Indexes {
    pub coordinator: Coordinator,
    /// `None` when the learner was never active in any episode's convergence window.
    pub avg_reward: Option<MeanSd>,
    pub null_q_pct: Option<MeanSd>,
    pub iterations_pct: Option<MeanSd>,
    /// The other readings (see [`Definitions`]): the end of the Figure 10–11 curve, and
    /// "Number of iter." by activation > 0, by the highest control level and as the mean
    /// control level.
    pub final_avg_reward: Option<MeanSd>,
    pub iterations_activation_pct: Option<MeanSd>,
    pub iterations_highest_pct: Option<MeanSd>,
    pub mean_control_pct: Option<MeanSd>,
}

/// One learner's column: the paper's values and ours for each coordinator run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LearnerColumn {
    pub learner: &'static str,
    pub label: &'static str,
    pub paper: PaperColumn,
    /// Our indexes per coordinator, in the order of [`Table3::coordinators`].
    pub ours: Vec<Indexes>,
}

/// The whole table, serialized as `table3.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table3 {
    pub definitions: Definitions,
    pub iterations_per_episode: usize,
    pub step_s: f64,
    pub convergence_window: usize,
    pub coordinators: Vec<CoordinatorRun>,
    pub learners: Vec<LearnerColumn>,
    /// Mission indexes over the convergence window, per coordinator.
    pub mission: Vec<MissionRow>,
    /// Start values the run set besides seed, coordination and table file (`comp.var=value`);
    /// empty: the FMUs' defaults (Table 3's λ, γ, α; ε = 0).
    pub settings: Vec<String>,
}

/// Collisions and target tracking in the convergence window of one coordinator's episodes, each
/// as mean ± sd over the episodes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MissionRow {
    pub coordinator: Coordinator,
    /// New collisions in the window.
    pub collisions_in_window: Option<MeanSd>,
    /// Collisions over the whole episode.
    pub collisions_total: Option<MeanSd>,
    /// Share of the window's iterations with the target in view, %.
    pub target_in_view_pct: Option<MeanSd>,
    /// Mean distance (m) of the target from the desired position while in view.
    pub distance_m: Option<MeanSd>,
}

/// A coordinator and how many episodes were run with it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CoordinatorRun {
    pub coordinator: Coordinator,
    pub episodes: usize,
}

/// What each index means (copied into both the Markdown and the JSON file).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Definitions {
    pub avg_reward: String,
    pub null_q: String,
    pub iterations: String,
    /// The other readings of the paper's words, each a row of its own below the paper's.
    pub final_avg_reward: String,
    pub iterations_activation: String,
    pub iterations_highest: String,
    pub mean_control: String,
    pub spread: String,
    pub paper: String,
}

impl Definitions {
    fn new(window: usize) -> Self {
        Definitions {
            avg_reward: format!(
                "Average reward at convergence: the mean of the learner's reward `{{p}}_reward` over the \
                 iterations among the last {window} of the episode in which the learner was active \
                 (its behavior's control level in its plane was > 0 when the rewarded action was taken)."
            ),
            null_q: "Null Q values: `{p}_null_q` at the end of the episode, the share of the learner's \
                     Q-table entries never updated, in %. (The other reading, entries with Q = 0 at \
                     the end as Figure 12's caption puts it, also counts entries updated but still \
                     exactly 0; `study/examples/table3_readings` counts both.)"
                .to_string(),
            iterations: "Number of iter.: `{p}_active_share` at the end of the episode, the share of \
                         the episode's iterations in which the learner was active (its control level \
                         > 0: each such iteration is followed by an update of its table), in %."
                .to_string(),
            final_avg_reward: format!(
                "Average reward, end of Fig. 10–11: `{{p}}_avg_reward` at the end of the episode, the \
                 mean of the learner's last {REWARD_WINDOW} rewarded active iterations wherever they \
                 were (the last point of the Figure 10–11 curve); n/a for a learner never active."
            ),
            iterations_activation: "Number of iter., by activation: the share of the episode's \
                                    iterations with the behavior's activation > 0, whatever the \
                                    coordinator gave it, in %."
                .to_string(),
            iterations_highest: "Number of iter., by highest control level: the share of the \
                                 episode's iterations in which the behavior's control level was > 0 \
                                 and no lower than any other behavior's in its plane, in %."
                .to_string(),
            mean_control: "Mean control level: the mean over the episode of the behavior's \
                           control level in its plane, in % (its share of the plane's control; \
                           the update of its table is weighted by it)."
                .to_string(),
            spread: "Each of our values is the mean ± sample standard deviation over the episodes."
                .to_string(),
            paper: "Paper: Table 3 of Carreras, Batlle, Ridao, Pagès, \"Hybrid Coordination of \
                    Reinforcement Learning-based Behaviors for AUV Control\" (4 episodes of \
                    100,000 iterations, hybrid coordinator, their simulator)."
                .to_string(),
        }
    }
}

/// Builds the table from per-episode metrics (in any order; grouped by coordinator, in the order of
/// first appearance).
#[must_use]
pub fn table3(metrics: &[EpisodeMetrics], window: usize, step_s: f64) -> Table3 {
    let mut coordinators: Vec<CoordinatorRun> = Vec::new();
    for m in metrics {
        match coordinators
            .iter_mut()
            .find(|r| r.coordinator == m.id.coordinator)
        {
            Some(r) => r.episodes += 1,
            None => coordinators.push(CoordinatorRun {
                coordinator: m.id.coordinator,
                episodes: 1,
            }),
        }
    }
    let learners = LEARNERS
        .iter()
        .enumerate()
        .map(|(j, l)| {
            let ours = coordinators
                .iter()
                .map(|run| {
                    let c = run.coordinator;
                    let of_c: Vec<&EpisodeMetrics> =
                        metrics.iter().filter(|m| m.id.coordinator == c).collect();
                    let pick = |f: &dyn Fn(&EpisodeMetrics) -> Option<f64>| {
                        let v: Vec<f64> = of_c.iter().filter_map(|m| f(m)).collect();
                        mean_sd(&v)
                    };
                    Indexes {
                        coordinator: c,
                        avg_reward: pick(&|m| m.learners[j].avg_reward),
                        null_q_pct: pick(&|m| Some(m.learners[j].null_q_pct)),
                        iterations_pct: pick(&|m| Some(m.learners[j].iterations_pct)),
                        final_avg_reward: pick(&|m| m.learners[j].final_avg_reward),
                        iterations_activation_pct: pick(&|m| {
                            Some(m.learners[j].iterations_activation_pct)
                        }),
                        iterations_highest_pct: pick(&|m| {
                            Some(m.learners[j].iterations_highest_pct)
                        }),
                        mean_control_pct: pick(&|m| Some(m.learners[j].mean_control_pct)),
                    }
                })
                .collect();
            LearnerColumn {
                learner: l.prefix,
                label: l.label,
                paper: PAPER_TABLE3[j],
                ours,
            }
        })
        .collect();
    let mission = coordinators
        .iter()
        .map(|run| {
            let of_c: Vec<&EpisodeMetrics> = metrics
                .iter()
                .filter(|m| m.id.coordinator == run.coordinator)
                .collect();
            let pick = |f: &dyn Fn(&EpisodeMetrics) -> Option<f64>| {
                mean_sd(&of_c.iter().filter_map(|m| f(m)).collect::<Vec<f64>>())
            };
            MissionRow {
                coordinator: run.coordinator,
                collisions_in_window: pick(&|m| Some(m.last_window.collisions as f64)),
                collisions_total: pick(&|m| Some(m.total_collisions as f64)),
                target_in_view_pct: pick(&|m| Some(100.0 * m.last_window.visible_share)),
                distance_m: pick(&|m| m.last_window.mean_distance),
            }
        })
        .collect();
    Table3 {
        definitions: Definitions::new(window),
        iterations_per_episode: metrics.iter().map(|m| m.iterations).max().unwrap_or(0),
        step_s,
        convergence_window: window,
        coordinators,
        learners,
        mission,
        settings: Vec::new(),
    }
}

pub(crate) fn fmt_ms(v: &Option<MeanSd>, decimals: usize, unit: &str) -> String {
    match v {
        // One value has no spread: the value alone.
        Some(s) if s.n <= 1 => format!("{:.d$}{unit}", s.mean, d = decimals),
        Some(s) => format!("{:.d$} ± {:.d$}{unit}", s.mean, s.sd, d = decimals),
        None => "n/a".to_string(),
    }
}

/// [`fmt_ms`], naming the number of episodes when fewer than `episodes` contributed.
pub(crate) fn fmt_ms_of(
    v: &Option<MeanSd>,
    episodes: usize,
    decimals: usize,
    unit: &str,
) -> String {
    match v {
        Some(s) if s.n < episodes => format!("{} (n = {})", fmt_ms(v, decimals, unit), s.n),
        _ => fmt_ms(v, decimals, unit),
    }
}

fn fmt_paper(v: f64, decimals: usize, unit: &str) -> String {
    format!("{v:.decimals$}{unit}")
}

impl Table3 {
    /// The table as Markdown (`table3.md`).
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        s.push_str("# Table 3: Q(λ) performance indexes\n\n");
        let runs: Vec<String> = self
            .coordinators
            .iter()
            .map(|r| {
                format!(
                    "{} {} episode{}",
                    r.episodes,
                    r.coordinator.name(),
                    if r.episodes == 1 { "" } else { "s" }
                )
            })
            .collect();
        s.push_str(&format!(
            "This run: {} of {} iterations of {} s each.\n\n",
            runs.join(" and "),
            self.iterations_per_episode,
            self.step_s
        ));
        if self.settings.is_empty() {
            s.push_str("Parameters: the FMUs' defaults (Table 3's λ, γ, α; ε = 0).\n\n");
        } else {
            s.push_str(&format!(
                "Parameters: the FMUs' defaults except {}.\n\n",
                self.settings.join(", ")
            ));
        }
        let header: Vec<&str> = self.learners.iter().map(|l| l.label).collect();
        s.push_str(&format!("| Index | Source | {} |\n", header.join(" | ")));
        s.push_str(&format!("|---|---|{}\n", "---|".repeat(header.len())));
        // (row name, the paper's value (none for another reading of the row above), ours,
        // decimals, unit)
        type Row = (
            &'static str,
            Option<fn(&PaperColumn) -> f64>,
            fn(&Indexes) -> &Option<MeanSd>,
            usize,
            &'static str,
        );
        let rows: [Row; 7] = [
            (
                "Average reward",
                Some(|p| p.avg_reward),
                |i| &i.avg_reward,
                2,
                "",
            ),
            (
                "Average reward, end of Fig. 10–11",
                None,
                |i| &i.final_avg_reward,
                2,
                "",
            ),
            (
                "Null Q values",
                Some(|p| p.null_q_pct),
                |i| &i.null_q_pct,
                0,
                " %",
            ),
            (
                "Number of iter.",
                Some(|p| p.iterations_pct),
                |i| &i.iterations_pct,
                0,
                " %",
            ),
            (
                "Number of iter., by activation",
                None,
                |i| &i.iterations_activation_pct,
                0,
                " %",
            ),
            (
                "Number of iter., by highest control level",
                None,
                |i| &i.iterations_highest_pct,
                0,
                " %",
            ),
            ("Mean control level", None, |i| &i.mean_control_pct, 0, " %"),
        ];
        for (name, paper, ours, decimals, unit) in rows {
            if let Some(paper) = paper {
                let cells: Vec<String> = self
                    .learners
                    .iter()
                    .map(|l| fmt_paper(paper(&l.paper), decimals, unit))
                    .collect();
                s.push_str(&format!(
                    "| {name} | paper (hybrid) | {} |\n",
                    cells.join(" | ")
                ));
            }
            for (k, run) in self.coordinators.iter().enumerate() {
                let d = decimals + 1;
                let cells: Vec<String> = self
                    .learners
                    .iter()
                    .map(|l| fmt_ms_of(ours(&l.ours[k]), run.episodes, d, unit))
                    .collect();
                // Another reading's first line carries its name (it has no paper line).
                let first = if paper.is_none() && k == 0 {
                    format!("| {name} ")
                } else {
                    "| ".to_string()
                };
                s.push_str(&format!(
                    "{first}| ours, {} | {} |\n",
                    run.coordinator.name(),
                    cells.join(" | ")
                ));
            }
        }
        let spread = if self.coordinators.iter().all(|r| r.episodes <= 1) {
            "one episode per coordinator, no standard deviation"
        } else {
            "mean ± sd over the episodes"
        };
        s.push_str(&format!(
            "\nMission over the last {} iterations of each episode ({spread}; \
             collisions count new contacts with a wall, the bottom or an obstacle, not the surface; \
             distance of the target from the desired position (4, 0, 0) m while in view):\n\n",
            self.convergence_window
        ));
        s.push_str("| Coordinator | Collisions | Collisions, whole episode | Target in view | Distance |\n");
        s.push_str("|---|---|---|---|---|\n");
        for m in &self.mission {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                m.coordinator.name(),
                fmt_ms(&m.collisions_in_window, 1, ""),
                fmt_ms(&m.collisions_total, 1, ""),
                fmt_ms(&m.target_in_view_pct, 1, " %"),
                fmt_ms_of(
                    &m.distance_m,
                    self.coordinators
                        .iter()
                        .find(|r| r.coordinator == m.coordinator)
                        .map_or(0, |r| r.episodes),
                    2,
                    " m"
                ),
            ));
        }
        s.push_str("\nDefinitions:\n\n");
        for d in [
            &self.definitions.avg_reward,
            &self.definitions.null_q,
            &self.definitions.iterations,
            &self.definitions.final_avg_reward,
            &self.definitions.iterations_activation,
            &self.definitions.iterations_highest,
            &self.definitions.mean_control,
            &self.definitions.spread,
            &self.definitions.paper,
        ] {
            s.push_str(&format!("- {d}\n"));
        }
        s
    }

    /// The table as pretty-printed JSON (`table3.json`).
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the table serializes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::episode_record::{EpisodeId, LearnerIndexes};
    use crate::experiment::stats::MissionBlock;

    fn fake(c: Coordinator, index: usize, reward: f64, null_q: f64, iters: f64) -> EpisodeMetrics {
        let block = MissionBlock {
            start: 0,
            iterations: 10,
            collisions: 0,
            collisions_per_1000: 0.0,
            visible_share: 1.0,
            mean_distance: Some(1.0),
        };
        EpisodeMetrics {
            id: EpisodeId {
                coordinator: c,
                index,
                seed: index as i32,
            },
            iterations: 10,
            learners: LEARNERS
                .iter()
                .enumerate()
                .map(|(j, l)| LearnerIndexes {
                    learner: l.prefix,
                    // The TF vertical learner was never active in the window of competitive runs.
                    avg_reward: if j == 3 && c == Coordinator::Competitive {
                        None
                    } else {
                        Some(reward * (j + 1) as f64)
                    },
                    null_q_pct: null_q,
                    iterations_pct: iters,
                    active_in_window: 5,
                    iterations_activation_pct: iters + 10.0,
                    iterations_highest_pct: iters - 10.0,
                    mean_control_pct: iters - 15.0,
                    final_avg_reward: Some(2.0 * reward),
                })
                .collect(),
            blocks: vec![block.clone()],
            last_window: block,
            total_collisions: 0,
            reflex_control: None,
        }
    }

    fn fake_table() -> Table3 {
        let metrics = vec![
            fake(Coordinator::Hybrid, 0, -0.5, 30.0, 40.0),
            fake(Coordinator::Competitive, 0, -1.0, 50.0, 20.0),
            fake(Coordinator::Hybrid, 1, -0.3, 34.0, 44.0),
            fake(Coordinator::Competitive, 1, -1.0, 52.0, 22.0),
        ];
        table3(&metrics, 10_000, 1.0)
    }

    #[test]
    fn table_groups_by_coordinator_and_averages_over_episodes() {
        let t = fake_table();
        let runs: Vec<(Coordinator, usize)> = t
            .coordinators
            .iter()
            .map(|r| (r.coordinator, r.episodes))
            .collect();
        assert_eq!(
            runs,
            vec![(Coordinator::Hybrid, 2), (Coordinator::Competitive, 2)]
        );
        let oa_h = &t.learners[0];
        assert_eq!(oa_h.paper, PAPER_TABLE3[0]);
        let hyb = &oa_h.ours[0];
        assert_eq!(hyb.coordinator, Coordinator::Hybrid);
        let r = hyb.avg_reward.unwrap();
        assert!((r.mean + 0.4).abs() < 1e-12 && (r.sd - 0.02f64.sqrt()).abs() < 1e-12);
        assert_eq!(hyb.null_q_pct.unwrap().mean, 32.0);
        assert_eq!(t.learners[0].ours[1].iterations_pct.unwrap().mean, 21.0);
        assert_eq!(t.learners[3].ours[1].avg_reward, None);
    }

    #[test]
    fn markdown_has_the_paper_row_beside_ours() {
        let md = fake_table().to_markdown();
        let lines: Vec<&str> = md.lines().collect();
        let header = lines.iter().position(|l| l.starts_with("| Index")).unwrap();
        assert_eq!(
            lines[header],
            "| Index | Source | OA horiz. | OA vert. | TF horiz. | TF vert. |"
        );
        assert_eq!(lines[header + 1], "|---|---|---|---|---|---|");
        assert_eq!(
            lines[header + 2],
            "| Average reward | paper (hybrid) | -0.35 | -0.06 | -3.43 | -0.97 |"
        );
        assert_eq!(lines[header + 3], "| | ours, hybrid | -0.400 ± 0.141 | -0.800 ± 0.283 | -1.200 ± 0.424 | -1.600 ± 0.566 |");
        assert_eq!(
            lines[header + 4],
            "| | ours, competitive | -1.000 ± 0.000 | -2.000 ± 0.000 | -3.000 ± 0.000 | n/a |"
        );
        // Another reading: no paper line, its name on its first line of ours.
        assert_eq!(
            lines[header + 5],
            "| Average reward, end of Fig. 10–11 | ours, hybrid | -0.800 ± 0.283 | -0.800 ± 0.283 | -0.800 ± 0.283 | -0.800 ± 0.283 |"
        );
        assert_eq!(
            lines[header + 6],
            "| | ours, competitive | -2.000 ± 0.000 | -2.000 ± 0.000 | -2.000 ± 0.000 | -2.000 ± 0.000 |"
        );
        assert_eq!(
            lines[header + 7],
            "| Null Q values | paper (hybrid) | 32 % | 17 % | 27 % | 22 % |"
        );
        assert_eq!(
            lines[header + 8],
            "| | ours, hybrid | 32.0 ± 2.8 % | 32.0 ± 2.8 % | 32.0 ± 2.8 % | 32.0 ± 2.8 % |"
        );
        assert_eq!(
            lines[header + 10],
            "| Number of iter. | paper (hybrid) | 42 % | 36 % | 31 % | 31 % |"
        );
        assert_eq!(
            lines[header + 13],
            "| Number of iter., by activation | ours, hybrid | 52.0 ± 2.8 % | 52.0 ± 2.8 % | 52.0 ± 2.8 % | 52.0 ± 2.8 % |"
        );
        assert_eq!(
            lines[header + 15],
            "| Number of iter., by highest control level | ours, hybrid | 32.0 ± 2.8 % | 32.0 ± 2.8 % | 32.0 ± 2.8 % | 32.0 ± 2.8 % |"
        );
        assert_eq!(
            lines[header + 18],
            "| | ours, competitive | 6.0 ± 1.4 % | 6.0 ± 1.4 % | 6.0 ± 1.4 % | 6.0 ± 1.4 % |"
        );
        assert!(
            lines[header + 17].starts_with("| Mean control level | ours, hybrid | 27.0 ± 2.8 %")
        );
        assert_eq!(lines[header + 19], "");
        for d in [
            "end of Fig. 10–11",
            "by activation:",
            "by highest control level:",
            "Mean control level:",
        ] {
            assert!(
                md.contains(&format!("- Number of iter., {d}"))
                    || md.contains(&format!("- {d}"))
                    || md.contains(&format!("- Average reward, {d}")),
                "{d}"
            );
        }
        assert!(md.contains("last 10000 of the episode"));
        assert!(md.contains("Parameters: the FMUs' defaults (Table 3"));
        assert_eq!(fmt_ms_of(&mean_sd(&[-3.04]), 4, 3, ""), "-3.040 (n = 1)");
        assert_eq!(fmt_ms_of(&mean_sd(&[1.0, 3.0]), 2, 1, " %"), "2.0 ± 1.4 %");
        let mut t = fake_table();
        t.settings = vec!["controller.epsilon=0.01".into()];
        assert!(t
            .to_markdown()
            .contains("Parameters: the FMUs' defaults except controller.epsilon=0.01."));
        let mission = lines
            .iter()
            .position(|l| l.starts_with("| Coordinator"))
            .unwrap();
        assert_eq!(
            lines[mission + 2],
            "| hybrid | 0.0 ± 0.0 | 0.0 ± 0.0 | 100.0 ± 0.0 % | 1.00 ± 0.00 m |"
        );
        assert!(md.contains("2 hybrid episodes and 2 competitive episodes of 10 iterations of 1 s"));
    }

    #[test]
    fn json_round_trips_the_numbers() {
        let v: serde_json::Value = serde_json::from_str(&fake_table().to_json()).unwrap();
        assert_eq!(v["convergence_window"], 10_000);
        assert_eq!(v["coordinators"][0]["coordinator"], "hybrid");
        assert_eq!(v["coordinators"][1]["episodes"], 2);
        let oa_h = &v["learners"][0];
        assert_eq!(oa_h["learner"], "oa_h");
        assert_eq!(oa_h["paper"]["avg_reward"], -0.35);
        assert_eq!(oa_h["ours"][0]["coordinator"], "hybrid");
        assert!((oa_h["ours"][0]["avg_reward"]["mean"].as_f64().unwrap() + 0.4).abs() < 1e-12);
        assert_eq!(oa_h["ours"][0]["avg_reward"]["n"], 2);
        assert!(v["learners"][3]["ours"][1]["avg_reward"].is_null());
        assert!(v["definitions"]["avg_reward"]
            .as_str()
            .unwrap()
            .contains("last 10000"));
    }
}
