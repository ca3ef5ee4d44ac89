//! What a study adds to a run without the master knowing it: start values it derives from the
//! system's FMUs ([`StartValues`]) and a section of every episode's summary ([`SummarySection`]).
//!
//! A section is a small table: named rows (e.g. one per learner), typed figures in fixed
//! columns. The study finds its variables when the run is bound and accumulates them at every
//! step ([`SectionAccumulator`]); the master averages the rows over the episodes, writes them to
//! `summary.json` as `"key": {"row": {"column": value, …}, …}` in the summary's place of the
//! section, and prints them as a table in the text summary.

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};

use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::import::ModelDescription;
use crate::probe::Probe;
use crate::system::ParamOverride;

/// A component of the bound system, as a hook sees it.
#[derive(Clone, Copy)]
pub struct ComponentView<'a> {
    pub name: &'a str,
    pub model: &'a ModelDescription,
}

/// Start values derived from the system's components, set before the run's own `params`
/// (which win).
pub trait StartValues: Send + Sync + fmt::Debug {
    /// The start values for these components; an error is a configuration error of the run.
    fn start_values(&self, components: &[ComponentView<'_>]) -> Result<Vec<ParamOverride>, String>;
}

/// A section of every episode's summary.
pub trait SummarySection: Send + Sync + fmt::Debug {
    /// Its key in `summary.json`, its columns and how it is printed.
    fn layout(&self) -> &'static SectionLayout;
    /// Finds its variables: `output(component, name)` is the probe of an output of that
    /// component (every non-String output is sampled after every step), `None` when there is
    /// none. Returns the accumulator of one episode (cloned for each by
    /// [`SectionAccumulator::fresh`]).
    fn bind(
        &self,
        components: &[ComponentView<'_>],
        output: &dyn Fn(usize, &str) -> Option<Probe>,
    ) -> Box<dyn SectionAccumulator>;
}

/// One episode's accumulation of a section.
pub trait SectionAccumulator: Send + Sync {
    /// A new accumulator with the same probes, for the next episode.
    fn fresh(&self) -> Box<dyn SectionAccumulator>;
    /// After every step, with a reader of the current sample values.
    fn step(&mut self, value: &dyn Fn(Probe) -> f64);
    /// At the end of the episode, with the last sample values: the rows.
    fn finish(&self, value: &dyn Fn(Probe) -> f64) -> BTreeMap<String, Vec<Figure>>;
}

/// One value of a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Figure {
    /// A number (averaged over the episodes that have the row).
    Real(f64),
    /// A number that may be missing (averaged over the episodes that have it).
    Maybe(Option<f64>),
    /// A count (the mean over all episodes, rounded).
    Count(u64),
}

impl Serialize for Figure {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Figure::Real(v) => s.serialize_f64(*v),
            Figure::Maybe(Some(v)) => s.serialize_some(v),
            Figure::Maybe(None) => s.serialize_none(),
            Figure::Count(n) => s.serialize_u64(*n),
        }
    }
}

/// How a column of a section is printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// With this many decimals (a missing value is `-`).
    Decimals(usize),
    /// Times 100 with this many decimals, followed by `%`.
    Percent(usize),
}

/// A printed column: which figure, its header, its width (the `%` included).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextColumn {
    pub column: usize,
    pub header: &'static str,
    pub width: usize,
    pub style: Style,
}

/// The shape of a section.
#[derive(Debug, PartialEq, Eq)]
pub struct SectionLayout {
    /// Its key in `summary.json`.
    pub key: &'static str,
    /// The figures' keys in `summary.json`, in the order of each row's figures.
    pub columns: &'static [&'static str],
    /// The header of the row names in the text table, and their width.
    pub label: &'static str,
    pub label_width: usize,
    /// The columns of the text table, in their order.
    pub text: &'static [TextColumn],
}

/// The section of one episode (or the mean over episodes): rows by name.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    pub layout: &'static SectionLayout,
    pub rows: BTreeMap<String, Vec<Figure>>,
}

impl Section {
    /// The figure `column` of row `row`.
    #[must_use]
    pub fn figure(&self, row: &str, column: &str) -> Option<Figure> {
        let j = self.layout.columns.iter().position(|c| *c == column)?;
        self.rows.get(row).and_then(|r| r.get(j)).copied()
    }

    /// Averages the sections of the episodes (which share their rows): the first episode's rows.
    #[must_use]
    pub fn mean(episodes: &[&Section]) -> Option<Section> {
        let first = episodes.first()?;
        let n = episodes.len() as f64;
        let mut rows = BTreeMap::new();
        for (name, figures) in &first.rows {
            let values = |j: usize| {
                episodes
                    .iter()
                    .filter_map(move |e| e.rows.get(name)?.get(j))
            };
            let mean =
                |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
            let row = figures
                .iter()
                .enumerate()
                .map(|(j, f)| match f {
                    Figure::Real(_) => Figure::Real(
                        mean(
                            values(j)
                                .filter_map(|f| match f {
                                    Figure::Real(v) => Some(*v),
                                    _ => None,
                                })
                                .collect(),
                        )
                        .unwrap_or(f64::NAN),
                    ),
                    Figure::Maybe(_) => Figure::Maybe(mean(
                        values(j)
                            .filter_map(|f| match f {
                                Figure::Maybe(v) => *v,
                                _ => None,
                            })
                            .collect(),
                    )),
                    Figure::Count(_) => Figure::Count(
                        (values(j)
                            .filter_map(|f| match f {
                                Figure::Count(c) => Some(*c as f64),
                                _ => None,
                            })
                            .sum::<f64>()
                            / n)
                            .round() as u64,
                    ),
                })
                .collect();
            rows.insert(name.clone(), row);
        }
        Some(Section {
            layout: first.layout,
            rows,
        })
    }

    /// The section as a text table (nothing when it has no rows).
    pub fn write_text(&self, out: &mut String) {
        if self.rows.is_empty() {
            return;
        }
        let l = self.layout;
        let _ = write!(out, "  {:<w$}", l.label, w = l.label_width);
        for c in l.text {
            let _ = write!(out, " {:>w$}", c.header, w = c.width);
        }
        out.push('\n');
        for (name, figures) in &self.rows {
            let _ = write!(out, "  {:<w$}", name, w = l.label_width);
            for c in l.text {
                let v = match figures.get(c.column) {
                    Some(Figure::Real(v)) => Some(*v),
                    Some(Figure::Maybe(v)) => *v,
                    Some(Figure::Count(n)) => Some(*n as f64),
                    None => None,
                };
                let _ = match (v, c.style) {
                    (None, _) => write!(out, " {:>w$}", "-", w = c.width),
                    (Some(v), Style::Decimals(p)) => {
                        write!(out, " {:>w$}", format!("{v:.p$}"), w = c.width)
                    }
                    (Some(v), Style::Percent(p)) => {
                        write!(out, " {:>w$.p$}%", 100.0 * v, w = c.width.saturating_sub(1))
                    }
                };
            }
            out.push('\n');
        }
    }
}

/// A row's figures under their column keys.
struct Row<'a>(&'static SectionLayout, &'a [Figure]);

impl Serialize for Row<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.1.len()))?;
        for (k, v) in self.0.columns.iter().zip(self.1) {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

struct Rows<'a>(&'a Section);

impl Serialize for Rows<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.rows.len()))?;
        for (name, figures) in &self.0.rows {
            m.serialize_entry(name, &Row(self.0.layout, figures))?;
        }
        m.end()
    }
}

/// The sections of a summary, serialized as one entry per section (flattened into the summary).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sections(pub Vec<Section>);

impl Serialize for Sections {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for section in &self.0 {
            m.serialize_entry(section.layout.key, &Rows(section))?;
        }
        m.end()
    }
}

impl Sections {
    /// The section with this key.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<&Section> {
        self.0.iter().find(|s| s.layout.key == key)
    }

    /// Each section averaged over the episodes (sections by position: the episodes of a run share them).
    #[must_use]
    pub fn mean(episodes: &[&Sections]) -> Sections {
        let Some(first) = episodes.first() else {
            return Sections::default();
        };
        Sections(
            (0..first.0.len())
                .filter_map(|i| {
                    let list: Vec<&Section> = episodes.iter().filter_map(|e| e.0.get(i)).collect();
                    Section::mean(&list)
                })
                .collect(),
        )
    }

    pub fn write_text(&self, out: &mut String) {
        for s in &self.0 {
            s.write_text(out);
        }
    }
}
