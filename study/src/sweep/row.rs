//! One episode's result: run through the packed FMUs as `uris experiment` runs its episodes
//! ([`crate::experiment::episode::run_episode`]), reduced to the table's values, and stored as
//! `episodes/<id>.json` in the sweep's directory.
//!
//! Values are text, each number written with Rust's shortest round-trip representation (`{:?}`),
//! so a row means the same bits whether it was computed by a local thread or by `uris
//! sweep-episode` on a Ray worker, and whatever carried it in between.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::file::Episode;
use crate::experiment::episode::{run_episode, EpisodeSpec};
use crate::experiment::episode_record::{episode_metrics, EpisodeId, LEARNERS};

/// The result columns of an episode, after its parameters, in table order.
#[must_use]
pub fn metric_columns() -> Vec<String> {
    let mut c = Vec::new();
    for l in LEARNERS {
        for s in ["avg_reward", "null_q_pct", "iterations_pct"] {
            c.push(format!("{}_{s}", l.prefix));
        }
    }
    for s in [
        "target_in_view_pct",
        "target_in_view_episode_pct",
        "collisions",
        "collisions_window",
        "distance_window_m",
    ] {
        c.push(s.to_string());
    }
    c
}

/// `ok` or `failed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ok,
    Failed,
}

/// The content of `episodes/<id>.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RowFile {
    pub id: String,
    /// The episode's key (checked on resume: a file with another key is not this episode's).
    pub key: String,
    pub status: Status,
    /// Column → value, for [`metric_columns`] (empty when failed; "" where an index is
    /// undefined, e.g. the average reward of a learner never active in the window).
    #[serde(default)]
    pub values: std::collections::BTreeMap<String, String>,
    /// Wall time of the episode in s ("" when failed); not part of the result.
    #[serde(default)]
    pub wall_time_s: String,
    /// Why it failed, with the number of attempts.
    #[serde(default)]
    pub error: String,
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        String::new()
    }
}

/// Runs `ep` through the FMUs in `fmu_dir` (the Q tables go to a temporary file and are
/// dropped) and returns its row. `progress` is advanced by its iterations.
pub fn run(
    ep: &Episode,
    fmu_dir: &Path,
    progress: Option<indicatif::ProgressBar>,
) -> Result<RowFile, String> {
    let tables = tempfile::tempdir().map_err(|e| format!("a temporary directory: {e}"))?;
    let spec = EpisodeSpec {
        id: EpisodeId {
            coordinator: ep.coordinator,
            index: ep.index,
            seed: ep.seed,
        },
        iterations: ep.iterations,
        step: ep.step,
        fmu_dir: fmu_dir.to_path_buf(),
        scenario: None,
        params: ep.overrides()?,
        q_save_file: tables.path().join("q.qtab"),
        progress,
    };
    let started = Instant::now();
    let rec = run_episode(&spec).map_err(|e| e.to_string())?;
    let wall = started.elapsed().as_secs_f64();
    let m = episode_metrics(&rec, &ep.metrics_config()).map_err(|e| e.to_string())?;
    let mut values = std::collections::BTreeMap::new();
    for (l, li) in LEARNERS.iter().zip(&m.learners) {
        let p = l.prefix;
        values.insert(
            format!("{p}_avg_reward"),
            li.avg_reward.map_or(String::new(), num),
        );
        values.insert(format!("{p}_null_q_pct"), num(li.null_q_pct));
        values.insert(format!("{p}_iterations_pct"), num(li.iterations_pct));
    }
    let visible = rec.column("target_visible").map_err(|e| e.to_string())?;
    let in_view = if visible.is_empty() {
        f64::NAN
    } else {
        100.0 * visible.iter().filter(|v| **v != 0.0).count() as f64 / visible.len() as f64
    };
    values.insert(
        "target_in_view_pct".into(),
        num(100.0 * m.last_window.visible_share),
    );
    values.insert("target_in_view_episode_pct".into(), num(in_view));
    values.insert("collisions".into(), m.total_collisions.to_string());
    values.insert(
        "collisions_window".into(),
        m.last_window.collisions.to_string(),
    );
    values.insert(
        "distance_window_m".into(),
        m.last_window.mean_distance.map_or(String::new(), num),
    );
    Ok(RowFile {
        id: ep.id.clone(),
        key: ep.key.clone(),
        status: Status::Ok,
        values,
        wall_time_s: format!("{wall:.3}"),
        error: String::new(),
    })
}

/// The row of an episode that failed `attempts` times, the last time with `error`.
#[must_use]
pub fn failed(ep: &Episode, attempts: usize, error: &str) -> RowFile {
    RowFile {
        id: ep.id.clone(),
        key: ep.key.clone(),
        status: Status::Failed,
        values: std::collections::BTreeMap::new(),
        wall_time_s: String::new(),
        error: format!(
            "failed after {attempts} attempt{}: {}",
            if attempts == 1 { "" } else { "s" },
            error.replace('\n', " ")
        ),
    }
}

/// The file of episode `id` in the results directory `dir`.
#[must_use]
pub fn path(dir: &Path, id: &str) -> std::path::PathBuf {
    dir.join("episodes").join(format!("{id}.json"))
}

/// Writes `row` to its file atomically (a temporary file renamed into place), so an interrupted
/// sweep leaves whole rows or none.
pub fn write(dir: &Path, row: &RowFile) -> Result<(), String> {
    let target = path(dir, &row.id);
    let text = serde_json::to_string(row).map_err(|e| e.to_string())?;
    let tmp = target.with_extension("json.part");
    std::fs::write(&tmp, text + "\n")
        .and_then(|()| std::fs::rename(&tmp, &target))
        .map_err(|e| format!("{}: {e}", target.display()))
}

/// The row of `ep` already in `dir`, if there is one for this very episode.
#[must_use]
pub fn read(dir: &Path, ep: &Episode) -> Option<RowFile> {
    let text = std::fs::read_to_string(path(dir, &ep.id)).ok()?;
    let row: RowFile = serde_json::from_str(&text).ok()?;
    (row.key == ep.key && row.id == ep.id).then_some(row)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_to_read_back_as_the_same_bits() {
        for v in [0.1, -3.983_123_456_789_012_3, 1e-300, 100.0, 2.0 / 3.0] {
            let t = num(v);
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{t}");
        }
        assert_eq!(num(f64::NAN), "");
        assert_eq!(num(100.0), "100.0");
        assert_eq!(metric_columns().len(), 17);
    }

    #[test]
    fn rows_round_trip_and_a_row_of_another_episode_is_not_taken() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("episodes")).unwrap();
        let s =
            super::super::file::Sweep::parse("iterations = 5\nseeds = [1, 2]\n", false).unwrap();
        let e = s.episodes();
        let mut row = failed(&e[0], 3, "boom\nbang");
        assert_eq!(row.error, "failed after 3 attempts: boom bang");
        write(dir.path(), &row).unwrap();
        assert_eq!(read(dir.path(), &e[0]), Some(row.clone()));
        assert_eq!(read(dir.path(), &e[1]), None);
        // the same id with another key (a hash collision, a hand-edited file) is not this one
        row.key.push('x');
        write(dir.path(), &row).unwrap();
        assert_eq!(read(dir.path(), &e[0]), None);
        assert!(!dir
            .path()
            .join("episodes")
            .join(format!("{}.json.part", row.id))
            .exists());
    }
}
