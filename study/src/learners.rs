//! The learners' section of the master's run summary (`uris run`, `uris mission`): every
//! controller learner found by its output names — `{p}_avg_reward`, `{p}_null_q`,
//! `{p}_active_share`, with `{p}_reward` and, when present, the control level `cl_{p}` (a step
//! counts as active when it is > 0) — summarised as `learners` in `summary.json` and as the
//! learner table of the text summary.

use std::collections::BTreeMap;

use uris::record::Probe;
use uris::section::{
    ComponentView, Figure, SectionAccumulator, SectionLayout, Style, SummarySection, TextColumn,
};

/// The learners' section (a [`SummarySection`] for [`uris::RunConfig::sections`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Learners;

/// `learners` in `summary.json`: per `component.prefix`, the figures in this order.
pub static LAYOUT: SectionLayout = SectionLayout {
    key: "learners",
    columns: &[
        // `{p}_avg_reward` at the end of the run (average over its last active iterations)
        "avg_reward",
        // `{p}_null_q` at the end: share of table entries never updated
        "null_q",
        // `{p}_active_share` at the end: share of iterations in which the learner was active
        "active_share",
        // mean of `{p}_reward` over the steps in which the learner was active (`cl_{p}` > 0)
        "mean_reward_active",
        "active_steps",
    ],
    label: "learner",
    label_width: 18,
    text: &[
        TextColumn {
            column: 0,
            header: "avg reward",
            width: 11,
            style: Style::Decimals(3),
        },
        TextColumn {
            column: 3,
            header: "mean reward",
            width: 12,
            style: Style::Decimals(3),
        },
        TextColumn {
            column: 1,
            header: "null Q",
            width: 8,
            style: Style::Percent(1),
        },
        TextColumn {
            column: 2,
            header: "active",
            width: 10,
            style: Style::Percent(1),
        },
    ],
};

/// One learner found by its output names.
#[derive(Clone, Debug, PartialEq)]
pub struct LearnerProbe {
    /// `component.prefix`.
    pub name: String,
    pub avg_reward: Probe,
    pub null_q: Probe,
    pub active_share: Probe,
    pub reward: Option<Probe>,
    pub control_level: Option<Probe>,
}

/// The learners of one episode.
#[derive(Clone, Debug)]
pub struct LearnerAccumulator {
    pub learners: Vec<LearnerProbe>,
    reward_sum: Vec<f64>,
    reward_n: Vec<u64>,
}

impl LearnerAccumulator {
    #[must_use]
    pub fn new(learners: Vec<LearnerProbe>) -> Self {
        Self {
            reward_sum: vec![0.0; learners.len()],
            reward_n: vec![0; learners.len()],
            learners,
        }
    }
}

impl SummarySection for Learners {
    fn layout(&self) -> &'static SectionLayout {
        &LAYOUT
    }

    fn bind(
        &self,
        components: &[ComponentView<'_>],
        output: &dyn Fn(usize, &str) -> Option<Probe>,
    ) -> Box<dyn SectionAccumulator> {
        let mut learners = Vec::new();
        for (ci, c) in components.iter().enumerate() {
            for v in &c.model.variables {
                if v.causality != fmi2::Causality::Output {
                    continue;
                }
                let Some(p) = v.name.strip_suffix("_avg_reward") else {
                    continue;
                };
                let probe = |name: &str| output(ci, name);
                if let (Some(avg_reward), Some(null_q), Some(active_share)) = (
                    probe(&v.name),
                    probe(&format!("{p}_null_q")),
                    probe(&format!("{p}_active_share")),
                ) {
                    learners.push(LearnerProbe {
                        name: format!("{}.{p}", c.name),
                        avg_reward,
                        null_q,
                        active_share,
                        reward: probe(&format!("{p}_reward")),
                        control_level: probe(&format!("cl_{p}")),
                    });
                }
            }
        }
        Box::new(LearnerAccumulator::new(learners))
    }
}

impl SectionAccumulator for LearnerAccumulator {
    fn fresh(&self) -> Box<dyn SectionAccumulator> {
        Box::new(LearnerAccumulator::new(self.learners.clone()))
    }

    fn step(&mut self, value: &dyn Fn(Probe) -> f64) {
        for (i, l) in self.learners.iter().enumerate() {
            let active = l.control_level.is_none_or(|p| value(p) > 0.0);
            if let (true, Some(r)) = (active, l.reward) {
                self.reward_sum[i] += value(r);
                self.reward_n[i] += 1;
            }
        }
    }

    fn finish(&self, value: &dyn Fn(Probe) -> f64) -> BTreeMap<String, Vec<Figure>> {
        self.learners
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let n = self.reward_n[i];
                (
                    l.name.clone(),
                    vec![
                        Figure::Real(value(l.avg_reward)),
                        Figure::Real(value(l.null_q)),
                        Figure::Real(value(l.active_share)),
                        Figure::Maybe((n > 0).then(|| self.reward_sum[i] / n as f64)),
                        Figure::Count(n),
                    ],
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uris::record::{format_mean, format_summary, mean_summary, SummaryAccumulator};

    fn run(rows: &[(f64, f64, f64)], last: [f64; 7]) -> uris::record::EpisodeSummary {
        let p = |slot| Probe { component: 0, slot };
        let learner = LearnerProbe {
            name: "c.oa_h".into(),
            avg_reward: p(0),
            null_q: p(1),
            active_share: p(2),
            reward: Some(p(3)),
            control_level: Some(p(4)),
        };
        let mut acc = SummaryAccumulator::new(
            vec![(&LAYOUT, Box::new(LearnerAccumulator::new(vec![learner])))],
            vec![("v.collisions".into(), p(5))],
            vec![("v.seen".into(), p(6))],
        );
        // (reward, control level, seen)
        for &(r, cl, seen) in rows {
            let row = [0.0, 0.0, 0.0, r, cl, 0.0, seen];
            acc.step(|q| row[q.slot]);
        }
        acc.finish(|q| last[q.slot])
    }

    #[test]
    fn summary_counts_active_rewards_and_true_shares() {
        let rows = [
            (-1.0, 1.0, 1.0),
            (-3.0, 0.0, 0.0),
            (-2.0, 0.5, 1.0),
            (0.0, 0.0, 0.0),
        ];
        let s = run(&rows, [-1.5, 0.25, 0.5, 0.0, 0.0, 3.0, 0.0]);
        let l = s.sections.get("learners").unwrap();
        let f = |c| l.figure("c.oa_h", c).unwrap();
        assert_eq!(f("mean_reward_active"), Figure::Maybe(Some(-1.5)));
        assert_eq!(f("active_steps"), Figure::Count(2));
        assert_eq!(
            (f("avg_reward"), f("null_q"), f("active_share")),
            (Figure::Real(-1.5), Figure::Real(0.25), Figure::Real(0.5))
        );
        assert_eq!(s.integers_final["v.collisions"], 3);
        assert_eq!(s.booleans_true_share["v.seen"], 0.5);
        assert_eq!(s.steps, 4);
        // summary.json: the learners between the steps and the integers, figures in order
        let json = serde_json::to_string(&s).unwrap();
        assert!(
            json.starts_with(
                r#"{"steps":4,"learners":{"c.oa_h":{"avg_reward":-1.5,"null_q":0.25,"active_share":0.5,"mean_reward_active":-1.5,"active_steps":2}},"integers_final":"#
            ),
            "{json}"
        );
        assert_eq!(
            format_summary(&[(1, &s)]),
            "episode 1: 4 steps\n\
             \x20 learner             avg reward  mean reward   null Q     active\n\
             \x20 c.oa_h                  -1.500       -1.500    25.0%      50.0%\n\
             \x20 v.collisions = 3\n\
             \x20 v.seen: true 50.0% of steps\n"
        );
    }

    #[test]
    fn the_mean_of_a_learner_without_active_steps_has_no_mean_reward() {
        let idle = run(&[(-1.0, 0.0, 0.0)], [0.0; 7]);
        let busy = run(&[(-1.0, 1.0, 0.0), (-2.0, 1.0, 0.0)], [0.0; 7]);
        let m = mean_summary(&[&idle, &busy]).unwrap();
        let l = m.sections.get("learners").unwrap();
        assert_eq!(
            l.figure("c.oa_h", "mean_reward_active"),
            Some(Figure::Maybe(Some(-1.5)))
        );
        assert_eq!(l.figure("c.oa_h", "active_steps"), Some(Figure::Count(1)));
        assert!(format_mean(&m)
            .contains("  c.oa_h                   0.000       -1.500     0.0%       0.0%\n"));
        let m = mean_summary(&[&idle, &idle]).unwrap();
        assert!(
            format_mean(&m).contains("            -     0.0%"),
            "{}",
            format_mean(&m)
        );
    }
}
