//! Recording: the CSV of selected variables, the per-episode statistics behind the run summary.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write;

use serde::Serialize;

/// Where a recorded or summarised value lives: component and position in its sample buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Probe {
    pub component: usize,
    pub slot: usize,
}

/// Appends `v` to `line` as the shortest text that parses back to the same double.
pub fn push_f64(line: &mut String, v: f64) {
    let integral =
        v.is_finite() && v == v.trunc() && v.abs() < 1e15 && !(v == 0.0 && v.is_sign_negative());
    if integral {
        let _ = write!(line, "{}", v as i64);
    } else {
        let _ = write!(line, "{v:?}");
    }
}

/// Streaming CSV writer: a `time` column then one column per recorded variable.
pub struct CsvWriter<W: Write> {
    out: csv::Writer<W>,
    cell: String,
}

impl<W: Write> CsvWriter<W> {
    /// Writes the header `time,<columns…>`; a name that needs it (FMI structured names such as
    /// `a[1,2]` contain commas) is quoted.
    pub fn new(out: W, columns: &[String]) -> std::io::Result<Self> {
        let mut out = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .from_writer(out);
        out.write_record(std::iter::once("time").chain(columns.iter().map(String::as_str)))
            .map_err(std::io::Error::other)?;
        Ok(Self {
            out,
            cell: String::new(),
        })
    }

    /// One row: the time and the values, each written so that it parses back bit-exactly.
    pub fn row(&mut self, time: f64, values: &[f64]) -> std::io::Result<()> {
        for &v in std::iter::once(&time).chain(values) {
            self.cell.clear();
            push_f64(&mut self.cell, v);
            self.out
                .write_field(&self.cell)
                .map_err(std::io::Error::other)?;
        }
        self.out
            .write_record(None::<&[u8]>)
            .map_err(std::io::Error::other)
    }

    pub fn finish(self) -> std::io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// One learner found by its output names: `{p}_avg_reward`, `{p}_null_q`, `{p}_active_share`,
/// with `{p}_reward` and, when present, the control level `cl_{p}` (a step counts as active when
/// it is > 0).
#[derive(Clone, Debug)]
pub struct LearnerProbe {
    pub component: String,
    pub prefix: String,
    pub avg_reward: Probe,
    pub null_q: Probe,
    pub active_share: Probe,
    pub reward: Option<Probe>,
    pub control_level: Option<Probe>,
}

#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct LearnerSummary {
    /// `{p}_avg_reward` at the end of the run (average over its last active iterations).
    pub avg_reward: f64,
    /// `{p}_null_q` at the end: share of table entries never updated.
    pub null_q: f64,
    /// `{p}_active_share` at the end: share of iterations in which the learner was active.
    pub active_share: f64,
    /// Mean of `{p}_reward` over the steps in which the learner was active (`cl_{p}` > 0).
    pub mean_reward_active: Option<f64>,
    pub active_steps: u64,
}

/// Statistics of one episode, from variable names only.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct EpisodeSummary {
    pub steps: u64,
    /// `component.prefix` -> learner figures.
    pub learners: BTreeMap<String, LearnerSummary>,
    /// Final value of every Integer output (`vehicle.collisions`).
    pub integers_final: BTreeMap<String, i64>,
    /// Share of steps (after each step, t0 excluded) in which each Boolean output was true.
    pub booleans_true_share: BTreeMap<String, f64>,
    /// The last `steps` steps of the episode, when asked for (`RunConfig::summary_window`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window: Option<WindowSummary>,
}

/// The figures of the last steps of an episode.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct WindowSummary {
    pub steps: u64,
    /// Change of every Integer output over the window (`vehicle.collisions`: new collisions).
    pub integers_change: BTreeMap<String, i64>,
    /// Share of the window's steps in which each Boolean output was true.
    pub booleans_true_share: BTreeMap<String, f64>,
}

/// Accumulates an [`EpisodeSummary`] step by step.
pub struct SummaryAccumulator {
    pub learners: Vec<LearnerProbe>,
    pub integers: Vec<(String, Probe)>,
    pub booleans: Vec<(String, Probe)>,
    reward_sum: Vec<f64>,
    reward_n: Vec<u64>,
    true_n: Vec<u64>,
    steps: u64,
    /// Steps after which the window starts (its first step is `window_from + 1`), and its length.
    window: Option<(u64, u64)>,
    window_true_n: Vec<u64>,
    /// Integer values just before the window.
    window_start: Vec<f64>,
}

impl SummaryAccumulator {
    #[must_use]
    pub fn new(
        learners: Vec<LearnerProbe>,
        integers: Vec<(String, Probe)>,
        booleans: Vec<(String, Probe)>,
    ) -> Self {
        Self {
            reward_sum: vec![0.0; learners.len()],
            reward_n: vec![0; learners.len()],
            true_n: vec![0; booleans.len()],
            window_true_n: vec![0; booleans.len()],
            window_start: vec![0.0; integers.len()],
            learners,
            integers,
            booleans,
            steps: 0,
            window: None,
        }
    }

    /// Also summarize the last `window` of `total` steps (`None`: no window).
    #[must_use]
    pub fn with_window(mut self, window: Option<u64>, total: u64) -> Self {
        self.window = window.map(|w| {
            let w = w.min(total);
            (total - w, w)
        });
        self
    }

    /// Called once with the values at the start time.
    pub fn initial(&mut self, value: impl Fn(Probe) -> f64) {
        if self.window.is_some_and(|(from, _)| from == 0) {
            self.mark_window_start(&value);
        }
    }

    fn mark_window_start(&mut self, value: &impl Fn(Probe) -> f64) {
        for (v, (_, p)) in self.window_start.iter_mut().zip(&self.integers) {
            *v = value(*p);
        }
    }

    /// Called after every step with a reader of the current sample values.
    pub fn step(&mut self, value: impl Fn(Probe) -> f64) {
        self.steps += 1;
        for (i, l) in self.learners.iter().enumerate() {
            let active = l.control_level.is_none_or(|p| value(p) > 0.0);
            if let (true, Some(r)) = (active, l.reward) {
                self.reward_sum[i] += value(r);
                self.reward_n[i] += 1;
            }
        }
        let in_window = self.window.is_some_and(|(from, _)| self.steps > from);
        for (i, (_, p)) in self.booleans.iter().enumerate() {
            if value(*p) != 0.0 {
                self.true_n[i] += 1;
                if in_window {
                    self.window_true_n[i] += 1;
                }
            }
        }
        if self
            .window
            .is_some_and(|(from, _)| from > 0 && self.steps == from)
        {
            self.mark_window_start(&value);
        }
    }

    #[must_use]
    pub fn finish(&self, value: impl Fn(Probe) -> f64) -> EpisodeSummary {
        let mut s = EpisodeSummary {
            steps: self.steps,
            ..EpisodeSummary::default()
        };
        for (i, l) in self.learners.iter().enumerate() {
            s.learners.insert(
                format!("{}.{}", l.component, l.prefix),
                LearnerSummary {
                    avg_reward: value(l.avg_reward),
                    null_q: value(l.null_q),
                    active_share: value(l.active_share),
                    mean_reward_active: (self.reward_n[i] > 0)
                        .then(|| self.reward_sum[i] / self.reward_n[i] as f64),
                    active_steps: self.reward_n[i],
                },
            );
        }
        for (name, p) in &self.integers {
            s.integers_final.insert(name.clone(), value(*p) as i64);
        }
        for (i, (name, _)) in self.booleans.iter().enumerate() {
            let share = if self.steps == 0 {
                0.0
            } else {
                self.true_n[i] as f64 / self.steps as f64
            };
            s.booleans_true_share.insert(name.clone(), share);
        }
        if let Some((from, len)) = self.window {
            let done = self.steps.saturating_sub(from);
            let mut w = WindowSummary {
                steps: done.min(len),
                ..WindowSummary::default()
            };
            for ((name, p), start) in self.integers.iter().zip(&self.window_start) {
                let change = if done > 0 { value(*p) - start } else { 0.0 };
                w.integers_change.insert(name.clone(), change as i64);
            }
            for (i, (name, _)) in self.booleans.iter().enumerate() {
                let share = if w.steps == 0 {
                    0.0
                } else {
                    self.window_true_n[i] as f64 / w.steps as f64
                };
                w.booleans_true_share.insert(name.clone(), share);
            }
            s.window = Some(w);
        }
        s
    }
}

/// Means over the episodes of a run (every figure of [`EpisodeSummary`] averaged).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct MeanSummary {
    pub episodes: usize,
    pub learners: BTreeMap<String, LearnerSummary>,
    pub integers_final: BTreeMap<String, f64>,
    pub booleans_true_share: BTreeMap<String, f64>,
}

/// Averages `episodes` (which share their variable names); `None` for fewer than two.
#[must_use]
pub fn mean_summary(episodes: &[&EpisodeSummary]) -> Option<MeanSummary> {
    let first = episodes.first()?;
    if episodes.len() < 2 {
        return None;
    }
    let n = episodes.len() as f64;
    let mean = |f: &dyn Fn(&EpisodeSummary) -> Option<f64>| -> Option<f64> {
        let v: Vec<f64> = episodes.iter().filter_map(|e| f(e)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let mut m = MeanSummary {
        episodes: episodes.len(),
        ..MeanSummary::default()
    };
    for name in first.learners.keys() {
        let get = |f: fn(&LearnerSummary) -> f64| {
            mean(&|e: &EpisodeSummary| e.learners.get(name).map(f)).unwrap_or(f64::NAN)
        };
        m.learners.insert(
            name.clone(),
            LearnerSummary {
                avg_reward: get(|l| l.avg_reward),
                null_q: get(|l| l.null_q),
                active_share: get(|l| l.active_share),
                mean_reward_active: mean(&|e: &EpisodeSummary| {
                    e.learners.get(name).and_then(|l| l.mean_reward_active)
                }),
                active_steps: (episodes
                    .iter()
                    .filter_map(|e| e.learners.get(name).map(|l| l.active_steps as f64))
                    .sum::<f64>()
                    / n)
                    .round() as u64,
            },
        );
    }
    for name in first.integers_final.keys() {
        if let Some(v) = mean(&|e: &EpisodeSummary| e.integers_final.get(name).map(|&v| v as f64)) {
            m.integers_final.insert(name.clone(), v);
        }
    }
    for name in first.booleans_true_share.keys() {
        if let Some(v) = mean(&|e: &EpisodeSummary| e.booleans_true_share.get(name).copied()) {
            m.booleans_true_share.insert(name.clone(), v);
        }
    }
    Some(m)
}

fn learner_table(out: &mut String, learners: &BTreeMap<String, LearnerSummary>) {
    if learners.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "  {:<18} {:>11} {:>12} {:>8} {:>10}",
        "learner", "avg reward", "mean reward", "null Q", "active"
    );
    for (name, l) in learners {
        let mean = l
            .mean_reward_active
            .map_or_else(|| "-".to_owned(), |m| format!("{m:.3}"));
        let _ = writeln!(
            out,
            "  {:<18} {:>11.3} {:>12} {:>7.1}% {:>9.1}%",
            name,
            l.avg_reward,
            mean,
            100.0 * l.null_q,
            100.0 * l.active_share
        );
    }
}

/// The mean block of the text summary.
#[must_use]
pub fn format_mean(m: &MeanSummary) -> String {
    let mut out = format!("mean over {} episodes:\n", m.episodes);
    learner_table(&mut out, &m.learners);
    for (name, v) in &m.integers_final {
        let _ = writeln!(out, "  {name} = {v:.2}");
    }
    for (name, v) in &m.booleans_true_share {
        let _ = writeln!(out, "  {name}: true {:.1}% of steps", 100.0 * v);
    }
    out
}

/// The short text summary printed at the end of a run.
#[must_use]
pub fn format_summary(episodes: &[(usize, &EpisodeSummary)]) -> String {
    let mut out = String::new();
    for (k, s) in episodes {
        let _ = writeln!(out, "episode {k}: {} steps", s.steps);
        learner_table(&mut out, &s.learners);
        for (name, v) in &s.integers_final {
            let _ = writeln!(out, "  {name} = {v}");
        }
        for (name, v) in &s.booleans_true_share {
            let _ = writeln!(out, "  {name}: true {:.1}% of steps", 100.0 * v);
        }
        if let Some(w) = &s.window {
            let _ = writeln!(out, "  last {} steps:", w.steps);
            for (name, v) in &w.integers_change {
                let _ = writeln!(out, "    {name}: {v:+}");
            }
            for (name, v) in &w.booleans_true_share {
                let _ = writeln!(out, "    {name}: true {:.1}% of steps", 100.0 * v);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip() {
        for v in [
            0.0,
            1.0,
            -2.0,
            0.1,
            1e-300,
            123456.789,
            1e20,
            f64::MIN_POSITIVE,
            -0.0,
        ] {
            let mut s = String::new();
            push_f64(&mut s, v);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} -> {s}");
        }
    }

    #[test]
    fn the_final_window_counts_only_its_own_steps() {
        let p = |slot| Probe { component: 0, slot };
        let make = |window| {
            SummaryAccumulator::new(
                Vec::new(),
                vec![("v.collisions".into(), p(0))],
                vec![("v.seen".into(), p(1))],
            )
            .with_window(window, 6)
        };
        // (collisions after the step, seen): 2 collisions and 1 sighting in the last 3 steps.
        let rows = [
            (0.0, 1.0),
            (1.0, 1.0),
            (1.0, 0.0),
            (2.0, 0.0),
            (3.0, 1.0),
            (3.0, 0.0),
        ];
        let run = |mut acc: SummaryAccumulator| {
            acc.initial(|_| 0.0);
            for (c, seen) in rows {
                acc.step(|q| [c, seen][q.slot]);
            }
            acc.finish(|q| [3.0, 0.0][q.slot])
        };
        let s = run(make(Some(3)));
        let w = s.window.as_ref().unwrap();
        assert_eq!(w.steps, 3);
        assert_eq!(w.integers_change["v.collisions"], 2);
        assert!((w.booleans_true_share["v.seen"] - 1.0 / 3.0).abs() < 1e-12);
        assert!((s.booleans_true_share["v.seen"] - 0.5).abs() < 1e-12);
        assert!(format_summary(&[(0, &s)]).contains("last 3 steps:\n    v.collisions: +2"));
        // A window longer than the episode is the whole episode, from the initial value.
        let all = run(make(Some(100)));
        let w = all.window.unwrap();
        assert_eq!((w.steps, w.integers_change["v.collisions"]), (6, 3));
        // No window asked for: none reported.
        assert!(run(make(None)).window.is_none());
    }

    #[test]
    fn summary_counts_active_rewards_and_true_shares() {
        let p = |slot| Probe { component: 0, slot };
        let learner = LearnerProbe {
            component: "c".into(),
            prefix: "oa_h".into(),
            avg_reward: p(0),
            null_q: p(1),
            active_share: p(2),
            reward: Some(p(3)),
            control_level: Some(p(4)),
        };
        let mut acc = SummaryAccumulator::new(
            vec![learner],
            vec![("v.collisions".into(), p(5))],
            vec![("v.seen".into(), p(6))],
        );
        // (reward, control level, seen)
        for (r, cl, seen) in [
            (-1.0, 1.0, 1.0),
            (-3.0, 0.0, 0.0),
            (-2.0, 0.5, 1.0),
            (0.0, 0.0, 0.0),
        ] {
            let row = [0.0, 0.0, 0.0, r, cl, 0.0, seen];
            acc.step(|q| row[q.slot]);
        }
        let last = [-1.5, 0.25, 0.5, 0.0, 0.0, 3.0, 0.0];
        let s = acc.finish(|q| last[q.slot]);
        let l = &s.learners["c.oa_h"];
        assert_eq!(l.mean_reward_active, Some(-1.5));
        assert_eq!(l.active_steps, 2);
        assert_eq!((l.avg_reward, l.null_q, l.active_share), (-1.5, 0.25, 0.5));
        assert_eq!(s.integers_final["v.collisions"], 3);
        assert_eq!(s.booleans_true_share["v.seen"], 0.5);
        assert_eq!(s.steps, 4);
    }
}
