//! Recording: the CSV of selected variables, the per-episode statistics behind the run summary.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write;

use serde::Serialize;

pub use crate::probe::Probe;
use crate::section::{SectionAccumulator, SectionLayout, Sections};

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

/// Statistics of one episode, from variable names only.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct EpisodeSummary {
    pub steps: u64,
    /// The sections the run's [`crate::section::SummarySection`]s add (each under its key).
    #[serde(flatten)]
    pub sections: Sections,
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
    pub sections: Vec<(&'static SectionLayout, Box<dyn SectionAccumulator>)>,
    pub integers: Vec<(String, Probe)>,
    pub booleans: Vec<(String, Probe)>,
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
        sections: Vec<(&'static SectionLayout, Box<dyn SectionAccumulator>)>,
        integers: Vec<(String, Probe)>,
        booleans: Vec<(String, Probe)>,
    ) -> Self {
        Self {
            true_n: vec![0; booleans.len()],
            window_true_n: vec![0; booleans.len()],
            window_start: vec![0.0; integers.len()],
            sections,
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
        for (_, s) in &mut self.sections {
            s.step(&value);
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
        s.sections = Sections(
            self.sections
                .iter()
                .map(|(layout, acc)| crate::section::Section {
                    layout,
                    rows: acc.finish(&value),
                })
                .collect(),
        );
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
    #[serde(flatten)]
    pub sections: Sections,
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
    let mean = |f: &dyn Fn(&EpisodeSummary) -> Option<f64>| -> Option<f64> {
        let v: Vec<f64> = episodes.iter().filter_map(|e| f(e)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let mut m = MeanSummary {
        episodes: episodes.len(),
        sections: Sections::mean(&episodes.iter().map(|e| &e.sections).collect::<Vec<_>>()),
        ..MeanSummary::default()
    };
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

/// The mean block of the text summary.
#[must_use]
pub fn format_mean(m: &MeanSummary) -> String {
    let mut out = format!("mean over {} episodes:\n", m.episodes);
    m.sections.write_text(&mut out);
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
        s.sections.write_text(&mut out);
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
}
