//! What one episode leaves behind (its recorded series, one row per iteration) and the indexes
//! computed from it.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::coordination::Coordinator;
use serde::Serialize;

use super::stats::{self, MissionBlock};

/// One learner of the controller and the names of its variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Learner {
    /// Variable prefix: `{prefix}_reward`, `{prefix}_avg_reward`, `{prefix}_null_q`, ...
    pub prefix: &'static str,
    /// Column heading, as in the paper's Table 3.
    pub label: &'static str,
    /// Its behavior's control level in its plane (the learner is active when it is > 0).
    pub control_level: &'static str,
    /// Its behavior's activation in its plane.
    pub activation: &'static str,
    /// The control levels of every behavior of its plane (obstacle avoidance, target following,
    /// target recovery, the safety reflex), its own among them.
    pub plane: [&'static str; 4],
}

const PLANE_H: [&str; 4] = ["cl_oa_h", "cl_tf_h", "cl_tr_h", "cl_guard_h"];
const PLANE_V: [&str; 4] = ["cl_oa_v", "cl_tf_v", "cl_tr_v", "cl_guard_v"];

/// The four learners, in the column order of the paper's Table 3.
pub const LEARNERS: [Learner; 4] = [
    Learner {
        prefix: "oa_h",
        label: "OA horiz.",
        control_level: "cl_oa_h",
        activation: "act_oa_h",
        plane: PLANE_H,
    },
    Learner {
        prefix: "oa_v",
        label: "OA vert.",
        control_level: "cl_oa_v",
        activation: "act_oa_v",
        plane: PLANE_V,
    },
    Learner {
        prefix: "tf_h",
        label: "TF horiz.",
        control_level: "cl_tf_h",
        activation: "act_tf_h",
        plane: PLANE_H,
    },
    Learner {
        prefix: "tf_v",
        label: "TF vert.",
        control_level: "cl_tf_v",
        activation: "act_tf_v",
        plane: PLANE_V,
    },
];

/// The desired position of the target in the body frame (paper Table 2), m.
pub const DESIRED_TARGET: [f64; 3] = [4.0, 0.0, 0.0];

/// Variables recorded at every iteration, as (component of the URIS system, variable). The
/// experiment's indexes and figures read nothing else.
#[must_use]
pub fn recorded_variables() -> Vec<(&'static str, String)> {
    let mut names: Vec<(&'static str, String)> = Vec::new();
    for l in LEARNERS {
        for suffix in ["reward", "avg_reward", "null_q", "active_share"] {
            names.push(("controller", format!("{}_{suffix}", l.prefix)));
        }
    }
    for b in [
        "oa_h", "oa_v", "tf_h", "tf_v", "tr_h", "tr_v", "guard_h", "guard_v",
    ] {
        names.push(("controller", format!("act_{b}")));
        names.push(("controller", format!("cl_{b}")));
    }
    for v in ["u_setpoint", "w_setpoint", "r_setpoint"] {
        names.push(("controller", v.to_string()));
    }
    for v in [
        "collisions",
        "target_visible",
        "target_x",
        "target_y",
        "target_z",
        "x",
        "y",
        "z",
        "psi",
        "u",
        "w",
        "r",
        "target_world_x",
        "target_world_y",
        "target_world_z",
        "sonar_down",
    ] {
        names.push(("vehicle", v.to_string()));
    }
    names
}

/// Identifies an episode of the experiment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeId {
    pub coordinator: Coordinator,
    /// 0-based episode number within its coordinator.
    pub index: usize,
    /// Seed given to both FMUs.
    pub seed: i32,
}

/// The recorded series of one episode: one row per iteration, row `i` holding the values after
/// iteration `i`, i.e. at time `start_time + (i + 1)·step`.
#[derive(Clone, Debug)]
pub struct EpisodeRecord {
    pub id: EpisodeId,
    pub start_time: f64,
    pub step: f64,
    /// The vehicle's collision counter before the first iteration.
    pub collisions_before: f64,
    /// Column name → values (Booleans as 0/1, Integers as their value).
    pub columns: BTreeMap<String, Vec<f64>>,
    /// The Q-table file the controller saved at termination, if any.
    pub q_table_file: Option<PathBuf>,
}

/// A recorded column the experiment needs is missing.
#[derive(Debug, thiserror::Error)]
#[error("episode {coordinator} #{index}: variable `{name}` was not recorded")]
pub struct MissingColumn {
    pub coordinator: &'static str,
    pub index: usize,
    pub name: String,
}

impl EpisodeRecord {
    /// Number of iterations (rows).
    #[must_use]
    pub fn len(&self) -> usize {
        self.columns.values().map(Vec::len).min().unwrap_or(0)
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column `name`.
    pub fn column(&self, name: &str) -> Result<&[f64], MissingColumn> {
        self.columns
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| MissingColumn {
                coordinator: self.id.coordinator.name(),
                index: self.id.index,
                name: name.to_string(),
            })
    }

    /// The column `name` read as a flag (non-zero is true).
    pub fn flags(&self, name: &str) -> Result<Vec<bool>, MissingColumn> {
        Ok(self.column(name)?.iter().map(|v| *v != 0.0).collect())
    }

    /// Time of row `i`.
    #[must_use]
    pub fn time(&self, i: usize) -> f64 {
        self.start_time + (i as f64 + 1.0) * self.step
    }

    /// Distance of the (measured) target from the desired position, per row; meaningful where the
    /// target is visible.
    pub fn target_distance(&self) -> Result<Vec<f64>, MissingColumn> {
        let (x, y, z) = (
            self.column("target_x")?,
            self.column("target_y")?,
            self.column("target_z")?,
        );
        Ok(x.iter()
            .zip(y)
            .zip(z)
            .map(|((x, y), z)| {
                let d = [
                    x - DESIRED_TARGET[0],
                    y - DESIRED_TARGET[1],
                    z - DESIRED_TARGET[2],
                ];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .collect())
    }
}

/// The learner-level indexes of one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LearnerIndexes {
    pub learner: &'static str,
    /// Mean reward over the learner's active iterations in the convergence window.
    pub avg_reward: Option<f64>,
    /// `{p}_null_q` at the end, in %.
    pub null_q_pct: f64,
    /// `{p}_active_share` at the end, in %.
    pub iterations_pct: f64,
    /// Active iterations in the convergence window.
    pub active_in_window: usize,
    /// Another reading of "Number of iter.": the share of the episode's iterations with the
    /// behavior's activation > 0 (whatever the coordinator gave it), in %.
    pub iterations_activation_pct: f64,
    /// Another reading of "Number of iter.": the share of the episode's iterations in which the
    /// behavior's control level was > 0 and no lower than any other behavior's of its plane
    /// (the reflex included; a tie counts for each), in %.
    pub iterations_highest_pct: f64,
    /// The mean over the episode of the behavior's control level, in % (the share of the
    /// plane's control it had: "proportional learning", each update weighted by it).
    pub mean_control_pct: f64,
    /// Another reading of "average reward at convergence": the end point of the Figure 10–11
    /// curve, `{p}_avg_reward` at the end (the mean of the learner's last 500 active rewards,
    /// wherever in the episode they were); `None` if the learner was never active.
    pub final_avg_reward: Option<f64>,
}

/// The "Number of iter." readings of one learner from its series: (activation > 0, highest
/// control level of the plane, mean control level), each in %. `plane` holds the control levels
/// of every behavior of the plane, `own` the index of the learner's among them.
#[must_use]
pub fn activity_readings(activation: &[f64], plane: &[&[f64]], own: usize) -> (f64, f64, f64) {
    let n = plane
        .iter()
        .map(|c| c.len())
        .chain([activation.len()])
        .min()
        .unwrap_or(0);
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    let mut active = 0usize;
    let mut highest = 0usize;
    let mut sum = 0.0;
    for i in 0..n {
        active += usize::from(activation[i] > 0.0);
        let mine = plane[own][i];
        let others = plane
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != own)
            .map(|(_, c)| c[i])
            .fold(f64::NEG_INFINITY, f64::max);
        highest += usize::from(mine > 0.0 && mine >= others);
        sum += mine;
    }
    let pct = |k: usize| 100.0 * k as f64 / n as f64;
    (pct(active), pct(highest), 100.0 * sum / n as f64)
}

/// All indexes of one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeMetrics {
    pub id: EpisodeId,
    pub iterations: usize,
    pub learners: Vec<LearnerIndexes>,
    /// Mission indexes per block of iterations.
    pub blocks: Vec<MissionBlock>,
    /// Mission indexes of the convergence window (the last `window` iterations).
    pub last_window: MissionBlock,
    pub total_collisions: i64,
    /// Mean control level of the safety reflex over the convergence window, (horizontal,
    /// vertical); `None` when the controller has no such outputs.
    pub reflex_control: Option<[f64; 2]>,
}

/// How the indexes are computed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MetricsConfig {
    /// Convergence window, iterations (the last ones of the episode).
    pub window: usize,
    /// Block length of the mission indexes, iterations.
    pub block: usize,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            window: 10_000,
            block: 10_000,
        }
    }
}

/// When the reward output of a row belongs to the previous row's action: row `i`'s reward is the
/// critic's verdict on the action chosen at row `i − 1`, so it counts as an active iteration when
/// the learner's control level at row `i − 1` was positive.
#[must_use]
pub fn reward_mask(control_level: &[f64]) -> Vec<bool> {
    let mut mask = Vec::with_capacity(control_level.len());
    if !control_level.is_empty() {
        mask.push(false);
        mask.extend(
            control_level[..control_level.len() - 1]
                .iter()
                .map(|c| *c > 0.0),
        );
    }
    mask
}

/// Computes every index of one episode.
pub fn episode_metrics(
    rec: &EpisodeRecord,
    cfg: &MetricsConfig,
) -> Result<EpisodeMetrics, MissingColumn> {
    let n = rec.len();
    let mut learners = Vec::new();
    for l in LEARNERS {
        let reward = &rec.column(&format!("{}_reward", l.prefix))?[..n];
        let mask = reward_mask(&rec.column(l.control_level)?[..n]);
        let window = stats::last_window(n, cfg.window);
        let last = |name: &str| -> Result<f64, MissingColumn> {
            Ok(rec
                .column(name)?
                .get(n.wrapping_sub(1))
                .copied()
                .unwrap_or(f64::NAN))
        };
        // A plane's column the controller does not output (no reflex) is a behavior never in
        // control.
        let zeros = vec![0.0; n];
        let plane: Vec<&[f64]> = l
            .plane
            .iter()
            .map(|c| rec.column(c).map_or(&zeros[..], |v| &v[..n]))
            .collect();
        let own = l
            .plane
            .iter()
            .position(|c| *c == l.control_level)
            .expect("a learner's control level is among its plane's");
        let (by_activation, highest, mean_control) =
            activity_readings(&rec.column(l.activation)?[..n], &plane, own);
        learners.push(LearnerIndexes {
            learner: l.prefix,
            avg_reward: stats::convergence_reward(reward, &mask, cfg.window),
            null_q_pct: 100.0 * last(&format!("{}_null_q", l.prefix))?,
            iterations_pct: 100.0 * last(&format!("{}_active_share", l.prefix))?,
            active_in_window: mask[window].iter().filter(|m| **m).count(),
            iterations_activation_pct: by_activation,
            iterations_highest_pct: highest,
            mean_control_pct: mean_control,
            final_avg_reward: mask
                .iter()
                .any(|m| *m)
                .then(|| last(&format!("{}_avg_reward", l.prefix)))
                .transpose()?,
        });
    }
    let collisions = &rec.column("collisions")?[..n];
    let visible = &rec.flags("target_visible")?[..n];
    let distance = rec.target_distance()?;
    let blocks = stats::mission_blocks(
        collisions,
        rec.collisions_before,
        visible,
        &distance,
        cfg.block,
    );
    let w = stats::last_window(n, cfg.window);
    let before_window = if w.start == 0 {
        rec.collisions_before
    } else {
        collisions[w.start - 1]
    };
    let mut last_window = stats::mission_blocks(
        &collisions[w.clone()],
        before_window,
        &visible[w.clone()],
        &distance[w.clone()],
        w.len().max(1),
    )
    .pop()
    .unwrap_or(MissionBlock {
        start: 0,
        iterations: 0,
        collisions: 0,
        collisions_per_1000: 0.0,
        visible_share: 0.0,
        mean_distance: None,
    });
    last_window.start = w.start;
    let total_collisions = collisions
        .last()
        .map_or(0, |c| (c - rec.collisions_before).round() as i64);
    let reflex_control = match (rec.column("cl_guard_h"), rec.column("cl_guard_v")) {
        (Ok(h), Ok(v)) => {
            let mean = |c: &[f64]| {
                let c = &c[..n][w.clone()];
                if c.is_empty() {
                    0.0
                } else {
                    c.iter().sum::<f64>() / c.len() as f64
                }
            };
            Some([mean(h), mean(v)])
        }
        _ => None,
    };
    Ok(EpisodeMetrics {
        id: rec.id.clone(),
        iterations: n,
        learners,
        blocks,
        last_window,
        reflex_control,
        total_collisions,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A synthetic episode of `n` iterations with every recorded variable.
    pub(crate) fn synthetic(coordinator: Coordinator, index: usize, n: usize) -> EpisodeRecord {
        let mut columns = BTreeMap::new();
        for (_, name) in recorded_variables() {
            columns.insert(name, vec![0.0; n]);
        }
        let k = index as f64;
        for i in 0..n {
            let t = i as f64 / n as f64;
            for (j, l) in LEARNERS.iter().enumerate() {
                let scale = [1.0, 0.3, 5.0, 2.0][j];
                let r = -scale * (1.0 - t) * (1.0 + 0.1 * k);
                columns.get_mut(&format!("{}_reward", l.prefix)).unwrap()[i] = r.round();
                columns
                    .get_mut(&format!("{}_avg_reward", l.prefix))
                    .unwrap()[i] = r;
                columns.get_mut(&format!("{}_null_q", l.prefix)).unwrap()[i] = 1.0 - 0.7 * t;
                columns
                    .get_mut(&format!("{}_active_share", l.prefix))
                    .unwrap()[i] = 0.3 + 0.01 * k;
                columns.get_mut(l.control_level).unwrap()[i] = if i % 3 == 0 { 0.0 } else { 0.5 };
            }
            let phase = i as f64 * 0.01;
            columns.get_mut("x").unwrap()[i] = 15.0 + 8.0 * phase.cos();
            columns.get_mut("y").unwrap()[i] = 10.0 + 6.0 * phase.sin();
            columns.get_mut("z").unwrap()[i] = 4.0 + phase.sin();
            columns.get_mut("target_world_x").unwrap()[i] = 15.0 + 8.0 * (phase + 0.3).cos();
            columns.get_mut("target_world_y").unwrap()[i] = 10.0 + 6.0 * (phase + 0.3).sin();
            columns.get_mut("target_world_z").unwrap()[i] = 4.0 + (phase + 0.3).sin();
            let visible = i % 4 != 0;
            columns.get_mut("target_visible").unwrap()[i] = f64::from(u8::from(visible));
            columns.get_mut("target_x").unwrap()[i] =
                if visible { 4.0 + 3.0 * (1.0 - t) } else { 0.0 };
            columns.get_mut("collisions").unwrap()[i] = ((i as f64).sqrt() / 4.0).floor();
        }
        EpisodeRecord {
            id: EpisodeId {
                coordinator,
                index,
                seed: index as i32 + 1,
            },
            start_time: 0.0,
            step: 1.0,
            collisions_before: 0.0,
            columns,
            q_table_file: None,
        }
    }

    #[test]
    fn reward_of_a_row_is_masked_by_the_previous_control_level() {
        assert_eq!(
            reward_mask(&[0.5, 0.0, 1.0, 0.2]),
            vec![false, true, false, true]
        );
        assert_eq!(reward_mask(&[]), Vec::<bool>::new());
    }

    #[test]
    fn episode_metrics_on_a_small_hand_checked_episode() {
        let mut rec = synthetic(Coordinator::Hybrid, 0, 6);
        let set = |rec: &mut EpisodeRecord, name: &str, v: &[f64]| {
            rec.columns.insert(name.to_string(), v.to_vec());
        };
        set(&mut rec, "oa_h_reward", &[-3.0, -3.0, -1.0, 0.0, -1.0, 0.0]);
        set(&mut rec, "cl_oa_h", &[1.0, 0.0, 0.6, 0.6, 0.0, 0.0]);
        set(&mut rec, "oa_h_null_q", &[1.0, 0.9, 0.8, 0.7, 0.6, 0.25]);
        set(
            &mut rec,
            "oa_h_active_share",
            &[1.0, 0.5, 0.66, 0.75, 0.6, 0.5],
        );
        set(&mut rec, "collisions", &[0.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
        set(&mut rec, "target_visible", &[0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
        set(&mut rec, "target_x", &[0.0, 0.0, 4.0, 7.0, 4.0, 4.0]);
        set(&mut rec, "target_y", &[0.0, 0.0, 0.0, 4.0, 0.0, 0.0]);
        set(&mut rec, "target_z", &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let m = episode_metrics(
            &rec,
            &MetricsConfig {
                window: 4,
                block: 3,
            },
        )
        .unwrap();
        let oa = &m.learners[0];
        // Window rows 2..6; rewards counted where cl of the previous row > 0: rows 3 and 4.
        assert_eq!(oa.active_in_window, 2);
        assert_eq!(oa.avg_reward, Some(-0.5));
        assert_eq!(oa.null_q_pct, 25.0);
        assert_eq!(oa.iterations_pct, 50.0);
        // The synthetic activations are 0: OA-h never active by its activation.
        assert_eq!(oa.iterations_activation_pct, 0.0);
        // cl_oa_h against cl_tf_h (0.5 but where i % 3 == 0), cl_tr_h and cl_guard_h (0): the
        // highest in rows 0 (1.0 > 0) and 2, 3 (0.6 > 0.5); the mean 2.2 / 6.
        assert!((oa.iterations_highest_pct - 50.0).abs() < 1e-12);
        assert!((oa.mean_control_pct - 100.0 * 2.2 / 6.0).abs() < 1e-12);
        // The synthetic avg_reward column's last row.
        assert_eq!(
            oa.final_avg_reward,
            Some(rec.column("oa_h_avg_reward").unwrap()[5])
        );
        assert_eq!(m.total_collisions, 1);
        assert_eq!(m.blocks.len(), 2);
        assert_eq!((m.blocks[0].collisions, m.blocks[1].collisions), (1, 0));
        assert_eq!(m.last_window.start, 2);
        assert_eq!(m.last_window.collisions, 0);
        assert_eq!(m.last_window.visible_share, 1.0);
        // Distances 0, 5, 0, 0.
        assert_eq!(m.last_window.mean_distance, Some(1.25));
    }

    /// The convention of [`reward_mask`] (a row's reward belongs to the previous row's action,
    /// active when that row's control level was > 0) reproduces the controller library's own
    /// average of the last 500 active rewards and its share of active iterations.
    #[test]
    fn reward_mask_agrees_with_the_controllers_own_statistics() {
        use fmu_controller::{Config, Controller, Sensors};
        let mut c = Controller::new(Config {
            seed: 3,
            ..Config::default()
        })
        .unwrap();
        let n = 3000;
        let names = ["reward", "avg_reward", "active_share", "cl"];
        let mut cols: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); names.len()]; 4];
        for k in 0..n {
            // A scene that changes: a wall coming and going, the target in and out of view.
            let t = k as f64;
            let wall = 3.5 + 2.5 * (t / 37.0).sin();
            let s = Sensors {
                horizontal: [
                    wall,
                    6.0,
                    5.0 + (t / 11.0).cos(),
                    6.0,
                    4.0 + (t / 23.0).sin(),
                    6.0,
                ],
                down: 3.0 + 2.5 * (t / 53.0).cos(),
                target_visible: (k / 40) % 3 != 0,
                target: [
                    4.0 + 3.0 * (t / 17.0).sin(),
                    1.5 * (t / 29.0).cos(),
                    0.8 * (t / 13.0).sin(),
                ],
            };
            let o = c.step(&s);
            let cl = [o.cl_h[0], o.cl_v[0], o.cl_h[1], o.cl_v[1]];
            for j in 0..4 {
                let l = o.learners[j];
                for (i, v) in [l.reward, l.avg_reward, l.active_share, cl[j]]
                    .into_iter()
                    .enumerate()
                {
                    cols[j][i].push(v);
                }
            }
        }
        for (j, col) in cols.iter().enumerate() {
            let (reward, avg, share, cl) = (&col[0], &col[1], &col[2], &col[3]);
            let mask = reward_mask(cl);
            let active: Vec<f64> = (0..n).filter(|i| mask[*i]).map(|i| reward[i]).collect();
            assert!(
                active.len() > 500,
                "learner {j} active only {} times",
                active.len()
            );
            let last = &active[active.len() - 500..];
            let mine = last.iter().sum::<f64>() / 500.0;
            assert!(
                (mine - avg[n - 1]).abs() < 1e-12,
                "learner {j}: {mine} vs {}",
                avg[n - 1]
            );
            let my_share = cl.iter().filter(|c| **c > 0.0).count() as f64 / n as f64;
            assert!(
                (my_share - share[n - 1]).abs() < 1e-12,
                "learner {j}: {my_share} vs {}",
                share[n - 1]
            );
        }
    }

    #[test]
    fn activity_readings_by_hand() {
        // Own (index 1) against two others over five rows.
        let act = [0.0, 0.3, 1.0, 1.0, 0.2];
        let own = [0.0, 0.3, 0.5, 0.0, 0.2];
        let a = [1.0, 0.7, 0.5, 1.0, 0.1];
        let b = [0.0, 0.0, 0.0, 0.0, 0.7];
        let (by_act, highest, mean) = activity_readings(&act, &[&a, &own, &b], 1);
        // Activation > 0 in rows 1-4; the highest in row 2 only (a tie, counted); a zero
        // control level is never the highest, even if every other is 0 too.
        assert!((by_act - 80.0).abs() < 1e-12);
        assert!((highest - 20.0).abs() < 1e-12);
        assert!((mean - 100.0 * 1.0 / 5.0).abs() < 1e-12);
        let (by_act, highest, mean) = activity_readings(&[0.0; 2], &[&[0.0; 2], &[0.0; 2]], 0);
        assert_eq!((by_act, highest, mean), (0.0, 0.0, 0.0));
        assert_eq!(activity_readings(&[], &[&[]], 0), (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_learner_never_active_has_no_final_average() {
        let mut rec = synthetic(Coordinator::Hybrid, 0, 6);
        rec.columns.insert("cl_tf_v".into(), vec![0.0; 6]);
        let m = episode_metrics(&rec, &MetricsConfig::default()).unwrap();
        assert_eq!(m.learners[3].final_avg_reward, None);
        assert!(m.learners[2].final_avg_reward.is_some());
    }

    #[test]
    fn a_missing_column_is_named() {
        let mut rec = synthetic(Coordinator::Competitive, 2, 10);
        rec.columns.remove("tf_v_null_q");
        let e = episode_metrics(&rec, &MetricsConfig::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "episode competitive #2: variable `tf_v_null_q` was not recorded"
        );
    }
}
