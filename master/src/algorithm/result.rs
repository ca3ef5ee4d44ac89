//! What a run produced: [`RunResult`] (written as `summary.json`, printed by
//! [`RunResult::summary_text`]) and its [`EpisodeResult`]s.

use serde::Serialize;

use super::Algorithm;
use crate::import::me::MeStats;
use crate::import::Interface;
use crate::integrator::SolverConfig;
use crate::record::{format_mean, format_summary, EpisodeSummary, MeanSummary};

/// The interface a component runs with (in [`RunResult::model_exchange`] for ME ones).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentInterface {
    pub component: String,
    pub interface: Interface,
    pub solver: SolverConfig,
}

/// Counters of one ME component in one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeEpisodeStats {
    pub component: String,
    #[serde(flatten)]
    pub stats: MeStats,
}

/// An FMU ended the simulation before the stop time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EndedBy {
    /// The component that asked to end.
    pub component: String,
    /// Its `fmi2LastSuccessfulTime`.
    pub time: f64,
    /// Communication steps completed by every component.
    pub steps: u64,
}

/// What one episode produced.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeResult {
    /// Number of the episode, from 1 (`episode_<n>.csv`).
    pub episode: usize,
    /// The `seed` set on the components (`None` when none has one, or it was left as is).
    pub seed: Option<i32>,
    pub wall_seconds: f64,
    /// Set when an FMU ended the simulation itself (`fmi2Terminated`) before the stop time.
    pub ended_by: Option<EndedBy>,
    /// Set when the run was interrupted (Ctrl-C, SIGTERM) during this episode: the steps it
    /// completed (its CSV has whole rows up to there).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted_after: Option<u64>,
    /// Steps and events of each Model Exchange component (absent in a Co-Simulation run).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub model_exchange: Vec<MeEpisodeStats>,
    pub summary: EpisodeSummary,
    /// Recorded times (only with `keep_series`).
    #[serde(skip)]
    pub times: Vec<f64>,
    /// One series per recorded column, same length as `times` (only with `keep_series`).
    #[serde(skip)]
    pub series: Vec<Vec<f64>>,
}

/// What a run produced.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    pub system: String,
    /// The run was interrupted (Ctrl-C, SIGTERM): the episodes listed are what was done.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub interrupted: bool,
    pub algorithm: Algorithm,
    pub start_time: f64,
    pub stop_time: f64,
    pub step: f64,
    pub steps: u64,
    /// Gauss-Seidel order (component names); empty under Jacobi.
    pub order: Vec<String>,
    /// Connections whose destination steps first, as `from -> to`.
    pub delayed_connections: Vec<String>,
    /// The components run as Model Exchange and their solver (absent when there are none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub model_exchange: Vec<ComponentInterface>,
    pub warnings: Vec<String>,
    /// Recorded columns, `component.variable`.
    pub columns: Vec<String>,
    pub wall_seconds: f64,
    pub episodes: Vec<EpisodeResult>,
    /// Means over the episodes (when there are at least two).
    pub mean: Option<MeanSummary>,
    /// Episodes that failed (the others' results are kept).
    pub failed: Vec<FailedEpisode>,
}

/// An episode that ended with an error.
#[derive(Clone, Debug, Serialize)]
pub struct FailedEpisode {
    pub episode: usize,
    pub error: String,
}

impl RunResult {
    /// The text summary printed by the CLI.
    #[must_use]
    pub fn summary_text(&self) -> String {
        let eps: Vec<(usize, &EpisodeSummary)> = self
            .episodes
            .iter()
            .map(|e| (e.episode, &e.summary))
            .collect();
        let mut s = format!(
            "{}: {} episode(s) x {} steps of {} s ({}), {:.2} s wall\n",
            self.system,
            self.episodes.len(),
            self.steps,
            self.step,
            match self.algorithm {
                Algorithm::GaussSeidel => format!("Gauss-Seidel: {}", self.order.join(", ")),
                Algorithm::Jacobi => "Jacobi".to_owned(),
            },
            self.wall_seconds
        );
        for c in &self.model_exchange {
            s.push_str(&format!(
                "component {}: Model Exchange, {}\n",
                c.component,
                c.solver.describe()
            ));
        }
        for e in &self.episodes {
            for m in &e.model_exchange {
                let st = &m.stats;
                s.push_str(&format!(
                    "episode {}: {}: {} steps ({} rejected), {} evaluations, events: {} state, {} time, {} step, {} input\n",
                    e.episode,
                    m.component,
                    st.solver.accepted,
                    st.solver.rejected,
                    st.solver.evaluations,
                    st.state_events,
                    st.time_events,
                    st.step_events,
                    st.input_events
                ));
            }
            if let Some(end) = &e.ended_by {
                s.push_str(&format!(
                    "episode {}: ended by {} at t = {} (fmi2Terminated) after {} of {} steps\n",
                    e.episode, end.component, end.time, end.steps, self.steps
                ));
            }
        }
        s.push_str(&format_summary(&eps));
        if let Some(m) = &self.mean {
            s.push_str(&format_mean(m));
        }
        s
    }
}
