//! One episode of the experiment: the built-in URIS system run by the master
//! ([`uris::run_system`], Gauss-Seidel, controller before vehicle) through the packed FMUs,
//! with the experiment's variables kept in memory at every iteration.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::episode_record::{recorded_variables, EpisodeId, EpisodeRecord};
use std::sync::Arc;

use uris::algorithm::{Algorithm, RunConfig};
use uris::import::Verbosity;
use uris::system::ParamOverride;

use crate::coordination::CoordinationParam;
use crate::system::{stderr_diagnostics, uris_system};

/// Why an episode did not make a record.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    /// A path the controller or the vehicle is given is not UTF-8 (FMI strings are).
    #[error("the {what} path {} is not UTF-8", path.display())]
    NotUtf8 { what: &'static str, path: PathBuf },
    /// The master's run failed.
    #[error(transparent)]
    Master(#[from] uris::Error),
    #[error("the master returned no episode")]
    NoEpisode,
    /// The master recorded another number of points than the episode's iterations + 1.
    #[error("expected {expected} recorded points, the master returned {got}")]
    Points { expected: usize, got: usize },
    /// The thread running the episode panicked.
    #[error("the episode's thread panicked")]
    Panicked,
}

/// Everything one episode needs.
#[derive(Clone, Debug)]
pub struct EpisodeSpec {
    pub id: EpisodeId,
    pub iterations: usize,
    pub step: f64,
    pub fmu_dir: PathBuf,
    pub scenario: Option<PathBuf>,
    /// Extra start values, set before the episode's own.
    pub params: Vec<ParamOverride>,
    /// Where the controller saves its Q tables at termination (`q_save_file`).
    pub q_save_file: PathBuf,
    /// A progress bar the episode advances by its iterations (drawn by the caller).
    pub progress: Option<indicatif::ProgressBar>,
}

impl EpisodeSpec {
    /// The master's configuration of this episode: one episode of the default URIS system with
    /// this episode's seed, coordinator, table file and scenario.
    pub fn run_config(&self) -> Result<RunConfig, EpisodeError> {
        let path = |p: &PathBuf, what: &'static str| {
            p.to_str()
                .map(str::to_owned)
                .ok_or_else(|| EpisodeError::NotUtf8 {
                    what,
                    path: p.clone(),
                })
        };
        let mut params = self.params.clone();
        params.push(ParamOverride {
            component: "controller".into(),
            variable: "q_save_file".into(),
            value: path(&self.q_save_file, "Q-table")?,
        });
        if let Some(s) = &self.scenario {
            params.push(ParamOverride {
                component: "vehicle".into(),
                variable: "scenario".into(),
                value: path(s, "scenario")?,
            });
        }
        Ok(RunConfig {
            fmu_dirs: vec![self.fmu_dir.clone()],
            start_time: Some(0.0),
            stop_time: Some(self.iterations as f64 * self.step),
            step: Some(self.step),
            seed: Some(self.id.seed),
            episodes: 1,
            jobs: Some(1),
            algorithm: Algorithm::GaussSeidel,
            start_values: vec![Arc::new(CoordinationParam(self.id.coordinator.into()))],
            params,
            variables: Some(
                recorded_variables()
                    .iter()
                    .map(|(c, v)| format!("{c}.{v}"))
                    .collect(),
            ),
            decimate: 1,
            output: None,
            keep_series: true,
            log_fmi_calls: false,
            verbosity: Verbosity::Warning,
            diagnostics: stderr_diagnostics(),
            progress: false,
            progress_bar: self.progress.clone(),
            // Everything else (Gauss-Seidel order from the connections, no input file, ...) as
            // the master's defaults.
            ..RunConfig::new(uris_system())
        })
    }
}

/// Runs one episode and returns its record. The controller's `q_save_file` receives its tables.
pub fn run_episode(spec: &EpisodeSpec) -> Result<EpisodeRecord, EpisodeError> {
    let cfg = spec.run_config()?;
    let result = uris::run_system(&cfg)?;
    let episode = result
        .episodes
        .into_iter()
        .next()
        .ok_or(EpisodeError::NoEpisode)?;
    // The master records t0 and then every communication point: row 0 is the initial state.
    let rows = episode.times.len();
    if rows != spec.iterations + 1 {
        return Err(EpisodeError::Points {
            expected: spec.iterations + 1,
            got: rows,
        });
    }
    let mut columns = BTreeMap::new();
    let mut collisions_before = 0.0;
    for (name, series) in result.columns.iter().zip(episode.series) {
        let var = name.split_once('.').map_or(name.as_str(), |(_, v)| v);
        if var == "collisions" {
            collisions_before = series[0];
        }
        columns.insert(var.to_string(), series[1..].to_vec());
    }
    Ok(EpisodeRecord {
        id: spec.id.clone(),
        start_time: episode.times[0],
        step: spec.step,
        collisions_before,
        columns,
        q_table_file: Some(spec.q_save_file.clone()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::Coordinator;

    #[test]
    fn the_master_is_asked_for_one_episode_with_this_episodes_settings() {
        let spec = EpisodeSpec {
            id: EpisodeId {
                coordinator: Coordinator::Competitive,
                index: 2,
                seed: 11,
            },
            iterations: 500,
            step: 0.5,
            fmu_dir: "fmus".into(),
            scenario: Some("pool.json".into()),
            params: vec!["controller.epsilon=0.05".parse().unwrap()],
            q_save_file: "out/q.qtab".into(),
            progress: None,
        };
        let cfg = spec.run_config().unwrap();
        cfg.validate().unwrap();
        assert_eq!((cfg.episodes, cfg.seed), (1, Some(11)));
        assert_eq!(
            format!("{:?}", cfg.start_values),
            "[CoordinationParam(Competitive)]"
        );
        assert_eq!(
            (cfg.start_time, cfg.stop_time, cfg.step),
            (Some(0.0), Some(250.0), Some(0.5))
        );
        assert!(cfg.keep_series && cfg.decimate == 1 && cfg.output.is_none());
        let p: Vec<String> = cfg
            .params
            .iter()
            .map(|p| format!("{}.{}={}", p.component, p.variable, p.value))
            .collect();
        assert_eq!(
            p,
            [
                "controller.epsilon=0.05",
                "controller.q_save_file=out/q.qtab",
                "vehicle.scenario=pool.json"
            ]
        );
        let vars = cfg.variables.unwrap();
        assert!(vars.contains(&"controller.oa_h_avg_reward".to_string()));
        assert!(vars.contains(&"vehicle.target_world_z".to_string()));
        assert_eq!(vars.len(), recorded_variables().len());
    }
}
