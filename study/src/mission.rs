//! `uris mission`: one learning episode of the built-in URIS system through the packed FMUs,
//! with a controller preset (`mission` by default), recording every 10th point, the learned Q
//! tables saved at termination, and the summary of the final window.

use std::path::PathBuf;
use std::sync::Arc;

use uris::system::ParamOverride;
use uris::RunConfig;

use crate::coordination::CoordinationParam;
use crate::coordination::Coordinator;
use crate::experiment::preset;
use crate::system::{uris_run_config, uris_system};

/// What `uris mission` runs.
#[derive(Clone, Debug)]
pub struct MissionConfig {
    /// Output directory: the CSV, `summary.json`, `q_tables.qtab`.
    pub output: PathBuf,
    pub seed: i32,
    /// Episode length in s (one iteration per second).
    pub stop_time: f64,
    /// Length of the summary's final window in s.
    pub window: u64,
    pub coordinator: Coordinator,
    /// The controller preset, applied before `params`.
    pub preset: String,
    pub params: Vec<ParamOverride>,
    /// Holds `uris_vehicle.fmu` and `uris_controller.fmu`.
    pub fmu_dir: PathBuf,
}

impl MissionConfig {
    /// Where the learned tables are saved.
    #[must_use]
    pub fn q_tables(&self) -> PathBuf {
        self.output.join("q_tables.qtab")
    }

    /// The master's configuration: the preset, the user's values, learning on, the tables saved
    /// at termination.
    pub fn run_config(&self) -> Result<RunConfig, String> {
        let mut params = preset::with_preset(Some(&self.preset), &self.params)?;
        params.extend([
            ParamOverride {
                component: "controller".into(),
                variable: "learning".into(),
                value: "true".into(),
            },
            // the learned tables are the mission's result too: saved at termination
            ParamOverride {
                component: "controller".into(),
                variable: "q_save_file".into(),
                value: self.q_tables().to_string_lossy().into_owned(),
            },
        ]);
        Ok(RunConfig {
            stop_time: Some(self.stop_time),
            step: Some(1.0),
            start_time: Some(0.0),
            seed: Some(self.seed),
            start_values: vec![Arc::new(CoordinationParam(self.coordinator.into()))],
            params,
            decimate: 10,
            output: Some(self.output.clone()),
            progress: true,
            summary_window: Some(self.window),
            ..uris_run_config(uris_system(), vec![self.fmu_dir.clone()])
        })
    }
}
