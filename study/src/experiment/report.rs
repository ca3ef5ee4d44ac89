//! Turns the recorded episodes into the experiment's files: `table3.md`, `table3.json`, the
//! figures and the per-episode indexes of `summary.json`.

use std::fs;
use std::path::{Path, PathBuf};

use fmu_controller::learners::{OaCoding, OA_H};
use fmu_controller::stats::REWARD_WINDOW;
use fmu_controller::QTable;
use serde::Serialize;

use super::episode_record::{
    episode_metrics, reward_mask, EpisodeMetrics, EpisodeRecord, Learner, MetricsConfig, LEARNERS,
};
use super::figures::{self, Curve, Grid, Panel, PlanScene, Track, BLUE, GREEN, ORANGE, RED};
use super::stats::{mean_curve, mean_sd};
use super::table::{table3, Table3};
use crate::coordination::Coordinator;

/// How the report is computed and drawn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReportConfig {
    pub metrics: MetricsConfig,
    /// Points of the average-reward curves: one every `curve_stride` iterations.
    pub curve_stride: usize,
    /// Length (iterations) of the window at the end of the last hybrid episode drawn in the plan
    /// and depth views.
    pub track_window: usize,
}

impl Default for ReportConfig {
    fn default() -> Self {
        ReportConfig {
            metrics: MetricsConfig::default(),
            curve_stride: 100,
            track_window: 600,
        }
    }
}

/// Writing the report failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Missing(#[from] super::episode_record::MissingColumn),
    #[error(transparent)]
    Figure(#[from] figures::FigureError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// What was written.
#[derive(Debug)]
pub struct Report {
    pub table: Table3,
    pub metrics: Vec<EpisodeMetrics>,
    pub files: Vec<PathBuf>,
}

fn color(c: Coordinator) -> plotters::style::RGBColor {
    match c {
        Coordinator::Hybrid => BLUE,
        Coordinator::Competitive => ORANGE,
        Coordinator::Cooperative => GREEN,
    }
}

fn coordinators(records: &[EpisodeRecord]) -> Vec<Coordinator> {
    let mut out: Vec<Coordinator> = Vec::new();
    for r in records {
        if !out.contains(&r.id.coordinator) {
            out.push(r.id.coordinator);
        }
    }
    out
}

/// The mission figure draws at least this many blocks: the block length is at most this
/// share of the episode.
pub const MIN_BLOCKS: usize = 10;

/// The metrics configuration actually used for episodes of `iterations` iterations: the
/// convergence window clipped to the episode, and the block length clipped to a
/// [`MIN_BLOCKS`]-th of it (a quick run of 5000 iterations with the default window of 10,000 has
/// a window of 5000 and blocks of 500: ten points per panel of the mission figure, not one).
/// At least 1.
#[must_use]
pub fn effective_metrics(cfg: &MetricsConfig, iterations: usize) -> MetricsConfig {
    let n = iterations.max(1);
    MetricsConfig {
        window: cfg.window.clamp(1, n),
        block: cfg.block.clamp(1, n.div_ceil(MIN_BLOCKS)),
    }
}

/// "1 episode", "4 episodes".
fn episodes(n: usize) -> String {
    if n == 1 {
        "1 episode".to_string()
    } else {
        format!("{n} episodes")
    }
}

/// Legend label of a coordinator's curve over `n` episodes: "± sd" only when there is a spread.
fn spread_label(c: Coordinator, n: usize) -> String {
    if n >= 2 {
        format!("{} (mean ± sd of {n} episodes)", c.name())
    } else {
        format!("{} ({})", c.name(), episodes(n))
    }
}

/// Point-wise mean of `curves` and the half-width of the ± sd band: the sample standard deviation
/// where at least two curves have a value, NaN (no band) where fewer do.
fn mean_and_band(curves: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let refs: Vec<&[f64]> = curves.iter().map(Vec::as_slice).collect();
    let (mean, mut sd) = mean_curve(&refs);
    for (i, s) in sd.iter_mut().enumerate() {
        let n = curves.iter().filter(|c| c[i].is_finite()).count();
        if n < 2 {
            *s = f64::NAN;
        }
    }
    (mean, sd)
}

/// Title of Figure 10 or 11: `behavior`'s average reward, stating that it is the average over the
/// learner's last [`REWARD_WINDOW`] *active* iterations (as the controller computes it).
#[must_use]
pub fn avg_reward_title(figure: u32, behavior: &str) -> String {
    format!(
        "Figure {figure}: {behavior}, average reward of the last {REWARD_WINDOW} active iterations"
    )
}

/// The learner's `{p}_avg_reward` column with NaN in the rows before its first rewarded active
/// iteration: there the controller's window of active rewards is still empty and it outputs 0,
/// which is no reward. Row `i`'s reward belongs to the action of row `i − 1` (see
/// [`reward_mask`]), so the first defined row is the one after the first row with the learner's
/// control level > 0.
pub fn avg_reward_series(rec: &EpisodeRecord, l: &Learner) -> Result<Vec<f64>, ReportError> {
    let avg = rec.column(&format!("{}_avg_reward", l.prefix))?;
    let mask = reward_mask(rec.column(l.control_level)?);
    let first = mask.iter().position(|m| *m).unwrap_or(mask.len());
    Ok(avg
        .iter()
        .enumerate()
        .map(|(i, v)| if i < first { f64::NAN } else { *v })
        .collect())
}

/// The points of one episode's curve in Figures 10–11: point k is [`avg_reward_series`] at row
/// `(k + 1)·stride − 1`, defined only when the learner earned a reward in the `stride` rows
/// ending there. Without new rewards the controller's average keeps its last value, which is
/// no longer the learner's current performance (Table 3 says n/a for a learner with no active
/// iteration in the window); the curve is drawn only where it is defined.
pub fn avg_reward_points(
    rec: &EpisodeRecord,
    l: &Learner,
    stride: usize,
) -> Result<Vec<f64>, ReportError> {
    let stride = stride.max(1);
    let series = avg_reward_series(rec, l)?;
    let mask = reward_mask(rec.column(l.control_level)?);
    Ok((0..series.len() / stride)
        .map(|k| {
            let rows = k * stride..(k + 1) * stride;
            if mask[rows.clone()].iter().any(|m| *m) {
                series[rows.end - 1]
            } else {
                f64::NAN
            }
        })
        .collect())
}

/// The panels of Figures 10–11 for two learners (indexes into [`LEARNERS`]): per coordinator the
/// average reward of the learner's last 500 active iterations, one point every `stride`
/// iterations, mean ± sd over the episodes (the value alone for one episode). Points where the
/// learner earned no reward in the last `stride` iterations ([`avg_reward_points`]) are left
/// out; the reward axis ends at 0.
pub fn avg_reward_panels(
    records: &[EpisodeRecord],
    learners: [usize; 2],
    stride: usize,
) -> Result<Vec<Panel>, ReportError> {
    let stride = stride.max(1);
    let mut panels = Vec::new();
    for j in learners {
        let l = LEARNERS[j];
        let plane = if l.prefix.ends_with("_h") {
            "horizontal"
        } else {
            "vertical"
        };
        let behavior = if l.prefix.starts_with("oa") {
            "Obstacle avoidance"
        } else {
            "Target following"
        };
        let mut p = Panel::new(
            format!("{behavior}, {plane} ({})", l.prefix),
            "iteration (thousands)",
            format!("average reward, last {REWARD_WINDOW} active iterations"),
        );
        // Rewards are never positive: the axis ends at 0. Iterations from 0 to the episode's end.
        p.y_max = Some(0.0);
        let iterations = records.iter().map(EpisodeRecord::len).max().unwrap_or(0);
        p.x_range = Some((0.0, iterations as f64 / 1000.0));
        for c in coordinators(records) {
            let eps: Vec<&EpisodeRecord> =
                records.iter().filter(|r| r.id.coordinator == c).collect();
            let mut curves = Vec::new();
            for r in &eps {
                curves.push(avg_reward_points(r, &l, stride)?);
            }
            let (mean, sd) = mean_and_band(&curves);
            // Point k is the value after iteration (k + 1)·stride.
            let x: Vec<f64> = (0..mean.len())
                .map(|i| ((i + 1) * stride) as f64 / 1000.0)
                .collect();
            let mut label = spread_label(c, eps.len());
            if mean.iter().all(|v| !v.is_finite()) {
                label.push_str(": never active");
            }
            let mut curve = Curve::new(label, color(c), x, mean);
            if eps.len() >= 2 {
                curve = curve.with_band(sd);
            }
            p.curves.push(curve);
        }
        panels.push(p);
    }
    Ok(panels)
}

/// Figures 10–11: [`avg_reward_panels`] one above the other.
pub fn avg_reward_figure(
    path: &Path,
    title: &str,
    records: &[EpisodeRecord],
    learners: [usize; 2],
    stride: usize,
) -> Result<(), ReportError> {
    let panels = avg_reward_panels(records, learners, stride)?;
    figures::panels(path, title, &panels, 2, 1, (1100, 900))?;
    Ok(())
}

/// The OA-horizontal state grid of Figure 12, from the learned tables of several episodes:
/// V(x) = max_a Q(x, a) averaged over the episodes in which state x was ever updated, and the
/// share of the state's actions never updated (mean over the episodes), on the X (forward) ×
/// Y (starboard) grid of the learner's state coding.
#[must_use]
pub fn oa_h_grids(tables: &[QTable], coding: OaCoding) -> [Grid; 2] {
    let (xb, yb) = (OA_H.vars[0].bins, OA_H.vars[1].bins);
    let mut value = vec![None; xb.n * yb.n];
    let mut null = vec![None; xb.n * yb.n];
    for ix in 0..xb.n {
        for iy in 0..yb.n {
            let x = ix * yb.n + iy;
            let mut v = Vec::new();
            let mut n = Vec::new();
            for t in tables.iter().filter(|t| t.n_states == xb.n * yb.n) {
                let row = &t.q[x * t.n_actions..(x + 1) * t.n_actions];
                let upd = &t.updated[x * t.n_actions..(x + 1) * t.n_actions];
                if upd.iter().any(|u| *u) {
                    v.push(row.iter().copied().fold(f64::NEG_INFINITY, f64::max));
                }
                n.push(100.0 * upd.iter().filter(|u| !**u).count() as f64 / t.n_actions as f64);
            }
            // Grid rows are the vertical axis (X forward), columns the horizontal one (Y).
            value[ix * yb.n + iy] = mean_sd(&v).map(|s| s.mean);
            null[ix * yb.n + iy] = mean_sd(&n).map(|s| s.mean);
        }
    }
    let (h_label, v_label) = oa_h_axis_labels(coding);
    let grid = |values, value_label: &str, title: &str| Grid {
        h_label: h_label.into(),
        v_label: v_label.into(),
        h_range: (yb.lo, yb.hi),
        v_range: (xb.lo, xb.hi),
        h_bins: yb.n,
        v_bins: xb.n,
        values,
        value_label: value_label.into(),
        title: title.into(),
    };
    [
        grid(
            value,
            "V(x) = max over a of Q(x, a)",
            "Learned value of each state (hatched: never visited)",
        ),
        grid(
            null,
            "null Q entries of the state (%)",
            "Share of the 25 actions never updated",
        ),
    ]
}

/// The (horizontal, vertical) axis labels of Figure 12 for obstacle avoidance's state coding
/// (`fmu_controller::learners::OaCoding`).
#[must_use]
pub fn oa_h_axis_labels(coding: OaCoding) -> (&'static str, &'static str) {
    match coding {
        OaCoding::Split => (
            "Y, starboard (m): nearest echo of the lateral sonars (±40°, ±90°)",
            "X, forward (m): nearest echo of the fore/aft sonars (0°, ±40°, 180°)",
        ),
        OaCoding::Nearest => (
            "Y, starboard (m) of the nearest echo",
            "X, forward (m) of the nearest echo",
        ),
    }
}

/// Obstacle avoidance's state coding in force with the start values `settings`
/// (`component.variable=value`, the last one wins): `controller.oa_h_coding`, else the default.
#[must_use]
pub fn oa_h_coding_of(settings: &[String]) -> OaCoding {
    settings
        .iter()
        .rev()
        .find_map(|s| s.strip_prefix("controller.oa_h_coding="))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .and_then(|v| OaCoding::from_code(v as i32).ok())
        .unwrap_or_default()
}

/// Figure 12: the learned OA-horizontal table of `tables` (the hybrid episodes), on the axes of
/// obstacle avoidance's state coding `coding`.
pub fn q_table_figure(path: &Path, tables: &[QTable], coding: OaCoding) -> Result<(), ReportError> {
    let title = if tables.len() == 1 {
        "Figure 12: learned obstacle-avoidance table (horizontal), 1 hybrid episode".to_string()
    } else {
        format!(
            "Figure 12: learned obstacle-avoidance table (horizontal), mean of {} hybrid episodes",
            tables.len()
        )
    };
    figures::heat_maps(path, &title, &oa_h_grids(tables, coding), (1500, 720))?;
    Ok(())
}

fn window_of(rec: &EpisodeRecord, window: usize) -> std::ops::Range<usize> {
    rec.len().saturating_sub(window)..rec.len()
}

/// The tracks of the vehicle and the target over the last `window` iterations of `rec`, with
/// their depths (each legend names its z range).
pub fn plan_tracks(rec: &EpisodeRecord, window: usize) -> Result<Vec<Track>, ReportError> {
    let w = window_of(rec, window);
    let col = |n: &str| -> Result<Vec<f64>, ReportError> { Ok(rec.column(n)?[w.clone()].to_vec()) };
    // Each track's legend names its depth range, against which the obstacles are classed.
    let track = |label: &str, color, x: &str, y: &str, z: &str| -> Result<Track, ReportError> {
        let mut t = Track {
            label: label.to_string(),
            color,
            x: col(x)?,
            y: col(y)?,
            z: col(z)?,
        };
        if let Some((a, b)) = figures::track_depths(std::slice::from_ref(&t)) {
            t.label = format!("{label}, z {a:.1} to {b:.1} m");
        }
        Ok(t)
    };
    Ok(vec![
        track("vehicle's track", BLUE, "x", "y", "z")?,
        track(
            "target's track",
            RED,
            "target_world_x",
            "target_world_y",
            "target_world_z",
        )?,
    ])
}

/// Plan view of the vehicle and the target over the last `window` iterations of `rec`.
pub fn plan_figure(
    path: &Path,
    rec: &EpisodeRecord,
    scene: &PlanScene,
    window: usize,
) -> Result<(), ReportError> {
    let w = window_of(rec, window);
    let tracks = plan_tracks(rec, window)?;
    let title = format!(
        "Plan view, {} episode {}, t = {:.0} to {:.0} s (dot: start, triangle: end)",
        rec.id.coordinator.name(),
        rec.id.index + 1,
        rec.time(w.start),
        rec.time(w.end.saturating_sub(1))
    );
    figures::plan_view(path, &title, scene, &tracks, 900)?;
    Ok(())
}

/// Depth of the vehicle and the target against time over the last `window` iterations of `rec`,
/// with the iterations in which the target was in view.
pub fn depth_figure(path: &Path, rec: &EpisodeRecord, window: usize) -> Result<(), ReportError> {
    let w = window_of(rec, window);
    let t: Vec<f64> = w.clone().map(|i| rec.time(i)).collect();
    let mut p = Panel::new(
        format!(
            "Depth, {} episode {}",
            rec.id.coordinator.name(),
            rec.id.index + 1
        ),
        "time (s)",
        "depth z (m, down)",
    );
    p.y_down = true;
    p.curves.push(Curve::new(
        "vehicle",
        BLUE,
        t.clone(),
        rec.column("z")?[w.clone()].to_vec(),
    ));
    p.curves.push(Curve::new(
        "target",
        RED,
        t.clone(),
        rec.column("target_world_z")?[w.clone()].to_vec(),
    ));
    // Row i covers the step ending at time(i): shade [time(i) − step, time(i)] where visible.
    let visible = &rec.column("target_visible")?[w.clone()];
    let mut intervals: Vec<(f64, f64)> = Vec::new();
    for (k, v) in visible.iter().enumerate() {
        if *v != 0.0 {
            let (a, b) = (t[k] - rec.step, t[k]);
            match intervals.last_mut() {
                Some(last) if (last.1 - a).abs() < 1e-9 => last.1 = b,
                _ => intervals.push((a, b)),
            }
        }
    }
    p.shade = Some(("target in view".to_string(), intervals));
    figures::panels(path, "Vehicle and target depth", &[p], 1, 1, (1100, 600))?;
    Ok(())
}

/// The title and panels of the mission figure: indexes per block of `block` iterations (the
/// block length actually used), mean ± sd over each coordinator's episodes (the value alone for
/// one episode). Collisions and distances start at 0, the share in view spans exactly 0–100 %.
#[must_use]
pub fn mission_panels(metrics: &[EpisodeMetrics], block: usize) -> (String, Vec<Panel>) {
    let mut cs: Vec<Coordinator> = Vec::new();
    for m in metrics {
        if !cs.contains(&m.id.coordinator) {
            cs.push(m.id.coordinator);
        }
    }
    let mut panels = vec![
        Panel::new(
            "Collisions",
            "iteration (thousands, block centre)",
            "collisions per 1000 iterations",
        ),
        Panel::new(
            "Target in view",
            "iteration (thousands, block centre)",
            "share of iterations (%)",
        ),
        Panel::new(
            "Distance from the desired position (4, 0, 0) m",
            "iteration (thousands, block centre)",
            "mean distance when in view (m)",
        ),
    ];
    panels[0].y_min = Some(0.0);
    panels[1].y_range = Some((0.0, 100.0));
    panels[2].y_min = Some(0.0);
    // Iterations from 0 to the end of the longest episode.
    let iterations = metrics.iter().map(|m| m.iterations).max().unwrap_or(0);
    for p in &mut panels {
        p.x_range = Some((0.0, iterations as f64 / 1000.0));
    }
    for c in cs {
        let eps: Vec<&EpisodeMetrics> = metrics.iter().filter(|m| m.id.coordinator == c).collect();
        let nb = eps.iter().map(|m| m.blocks.len()).min().unwrap_or(0);
        let x: Vec<f64> = (0..nb)
            .map(|b| {
                let blk = &eps[0].blocks[b];
                (blk.start as f64 + blk.iterations as f64 / 2.0) / 1000.0
            })
            .collect();
        let series = |f: &dyn Fn(&super::stats::MissionBlock) -> f64| -> (Vec<f64>, Vec<f64>) {
            let curves: Vec<Vec<f64>> = eps
                .iter()
                .map(|m| m.blocks[..nb].iter().map(f).collect())
                .collect();
            mean_and_band(&curves)
        };
        let label = spread_label(c, eps.len());
        let curve = |(m, s): (Vec<f64>, Vec<f64>)| {
            let curve = Curve::new(label.clone(), color(c), x.clone(), m).with_markers();
            if eps.len() >= 2 {
                curve.with_band(s)
            } else {
                curve
            }
        };
        panels[0]
            .curves
            .push(curve(series(&|b| b.collisions_per_1000)));
        panels[1]
            .curves
            .push(curve(series(&|b| 100.0 * b.visible_share)));
        panels[2]
            .curves
            .push(curve(series(&|b| b.mean_distance.unwrap_or(f64::NAN))));
    }
    (
        format!("Mission indexes per block of {block} iterations"),
        panels,
    )
}

/// Mission indexes per block of iterations ([`mission_panels`]).
pub fn mission_figure(
    path: &Path,
    metrics: &[EpisodeMetrics],
    block: usize,
) -> Result<(), ReportError> {
    let (title, panels) = mission_panels(metrics, block);
    figures::panels(path, &title, &panels, 3, 1, (1000, 1200))?;
    Ok(())
}

/// Computes the indexes of every episode and writes the tables and figures into `dir`.
/// `oa_tables` are the learned OA-horizontal tables of the hybrid episodes (Figure 12 is skipped
/// when empty); `scene` the pool and obstacles of the plan view; `settings` the start values the
/// run changed from the FMUs' defaults, printed with the table.
pub fn write_report(
    dir: &Path,
    records: &[EpisodeRecord],
    oa_tables: &[QTable],
    scene: &PlanScene,
    settings: &[String],
    cfg: &ReportConfig,
) -> Result<Report, ReportError> {
    fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    // The window and block lengths used (and named in every label): clipped to the episodes.
    let iterations = records.iter().map(EpisodeRecord::len).max().unwrap_or(0);
    let mcfg = effective_metrics(&cfg.metrics, iterations);
    let metrics = records
        .iter()
        .map(|r| episode_metrics(r, &mcfg))
        .collect::<Result<Vec<_>, _>>()?;
    let step = records.first().map_or(1.0, |r| r.step);
    let mut table = table3(&metrics, mcfg.window, step);
    table.settings = settings.to_vec();
    let single_episode =
        !table.coordinators.is_empty() && table.coordinators.iter().all(|r| r.episodes == 1);
    if single_episode {
        table.definitions.spread = "One episode per coordinator (n = 1): each of our values is \
                                    that episode's own; there is no standard deviation."
            .to_string();
    }
    let mut files = Vec::new();
    let mut out = |name: &str| {
        let p = dir.join(name);
        files.push(p.clone());
        p
    };
    write(&out("table3.md"), &table.to_markdown())?;
    write(&out("table3.json"), &table.to_json())?;
    avg_reward_figure(
        &out("fig10_oa_avg_reward.png"),
        &avg_reward_title(10, "obstacle avoidance"),
        records,
        [0, 1],
        cfg.curve_stride,
    )?;
    avg_reward_figure(
        &out("fig11_tf_avg_reward.png"),
        &avg_reward_title(11, "target following"),
        records,
        [2, 3],
        cfg.curve_stride,
    )?;
    if !oa_tables.is_empty() {
        q_table_figure(
            &out("fig12_oa_h_table.png"),
            oa_tables,
            oa_h_coding_of(settings),
        )?;
    }
    let last = records
        .iter()
        .filter(|r| r.id.coordinator == Coordinator::Hybrid)
        .max_by_key(|r| r.id.index)
        .or_else(|| records.last());
    if let Some(rec) = last {
        plan_figure(&out("plan_view.png"), rec, scene, cfg.track_window)?;
        depth_figure(&out("depth_time.png"), rec, cfg.track_window)?;
    }
    mission_figure(&out("mission.png"), &metrics, mcfg.block)?;
    Ok(Report {
        table,
        metrics,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::episode_record::tests::synthetic;
    use crate::experiment::figures::tests::png_size;

    /// Every record's indexes with a window and block of 500 iterations.
    fn metrics_500(records: &[EpisodeRecord]) -> Vec<EpisodeMetrics> {
        let cfg = MetricsConfig {
            window: 500,
            block: 500,
        };
        records
            .iter()
            .map(|r| episode_metrics(r, &cfg).unwrap())
            .collect()
    }

    #[test]
    fn oa_h_grid_averages_visited_states_and_counts_null_entries() {
        let n = 143 * 25;
        // State (ix = 2, iy = 3) = 25: visited in both; state 26 only in a; the rest never.
        let s = 2 * 11 + 3;
        let mut qa = vec![0.0; n];
        let mut ua = vec![false; n];
        let mut qb = vec![0.0; n];
        let mut ub = vec![false; n];
        for k in 0..25 {
            (qa[s * 25 + k], ua[s * 25 + k]) = (-1.0 - k as f64, true);
        }
        (qb[s * 25 + 4], ub[s * 25 + 4]) = (-3.0, true);
        (qa[(s + 1) * 25], ua[(s + 1) * 25]) = (-2.0, true);
        let a = QTable::from_parts(143, 25, qa, ua).unwrap();
        let b = QTable::from_parts(143, 25, qb, ub).unwrap();
        let [v, null] = oa_h_grids(&[a, b], OaCoding::Split);
        // a: all 25 updated, max -1. b: one updated at -3 and 24 never updated (Q = 0): max 0.
        assert_eq!(v.values[s], Some((-1.0 + 0.0) / 2.0));
        assert_eq!(v.values[s + 1], Some(0.0));
        assert_eq!(v.values[0], None);
        assert_eq!(null.values[s], Some((0.0 + 96.0) / 2.0));
        assert_eq!(null.values[0], Some(100.0));
        assert_eq!(
            (v.h_bins, v.v_bins, v.h_range, v.v_range),
            (11, 13, (-5.0, 5.0), (-6.0, 6.0))
        );
        // the axes name the coding's sonars
        assert!(v.v_label.contains("fore/aft sonars") && v.h_label.contains("lateral sonars"));
    }

    #[test]
    fn figure_12_names_the_coding_in_force() {
        assert_eq!(oa_h_coding_of(&[]), OaCoding::Split);
        let s = |v: &[&str]| v.iter().map(|s| (*s).to_string()).collect::<Vec<_>>();
        assert_eq!(
            oa_h_coding_of(&s(&["controller.oa_h_coding=1"])),
            OaCoding::Nearest
        );
        assert_eq!(
            oa_h_coding_of(&s(&[
                "controller.oa_h_coding=1",
                "controller.oa_h_coding=0"
            ])),
            OaCoding::Split
        );
        let [g, _] = oa_h_grids(&[], OaCoding::Nearest);
        assert_eq!(g.v_label, "X, forward (m) of the nearest echo");
        let [g, _] = oa_h_grids(&[], OaCoding::Split);
        assert!(!g.v_label.contains("of the nearest echo"), "{}", g.v_label);
    }

    /// A synthetic episode in which the TF-horizontal learner is inactive (control level 0) in
    /// the first `quiet` rows and its avg_reward output is 0 there, as the controller's is while
    /// its window of active rewards is empty; the TF-vertical learner is never active.
    fn late_learner(c: Coordinator, index: usize, n: usize, quiet: usize) -> EpisodeRecord {
        let mut r = synthetic(c, index, n);
        for i in 0..n {
            if i < quiet {
                r.columns.get_mut("cl_tf_h").unwrap()[i] = 0.0;
            }
            if i <= quiet {
                r.columns.get_mut("tf_h_avg_reward").unwrap()[i] = 0.0;
            }
            r.columns.get_mut("cl_tf_v").unwrap()[i] = 0.0;
            r.columns.get_mut("tf_v_avg_reward").unwrap()[i] = 0.0;
        }
        r
    }

    #[test]
    fn reward_curves_start_after_the_learners_first_activity() {
        // Active from row 1500 on (the synthetic control level is 0 every third row: 1500 is
        // one of those, so the first active row is 1501 and its reward arrives at row 1502).
        let rec = late_learner(Coordinator::Hybrid, 0, 3000, 1500);
        let series = avg_reward_series(&rec, &LEARNERS[2]).unwrap();
        let first = series.iter().position(|v| v.is_finite()).unwrap();
        assert_eq!(first, 1502);
        assert_eq!(series[first], rec.column("tf_h_avg_reward").unwrap()[first]);
        let records = [
            rec.clone(),
            late_learner(Coordinator::Competitive, 0, 3000, 1500),
        ];
        let panels = avg_reward_panels(&records, [2, 3], 10).unwrap();
        for c in &panels[0].curves {
            // Points at iterations 10, 20, ...: none before the first activity, none drawn as a
            // reward of 0, all after it.
            for (x, y) in c.x.iter().zip(&c.y) {
                let iteration = (x * 1000.0).round() as usize;
                assert_eq!(
                    y.is_finite(),
                    iteration > first,
                    "{}: point at iteration {iteration} = {y}",
                    c.label
                );
                assert!(!y.is_finite() || *y < 0.0);
            }
        }
        // The learner never active has no point at all and says so.
        for c in &panels[1].curves {
            assert!(c.y.iter().all(|y| y.is_nan()));
            assert!(c.label.ends_with("never active"), "{}", c.label);
        }
        // A learner active from the start keeps (almost) every point.
        let panels = avg_reward_panels(&records, [0, 1], 10).unwrap();
        assert!(panels[0].curves[0].y.iter().all(|y| y.is_finite()));
    }

    /// A learner that stops being active (as competitive target following does early in an
    /// episode) keeps its last average in the controller's output; the curve ends where its
    /// rewards end instead of drawing that stale value on.
    #[test]
    fn reward_curves_end_where_the_learner_stops_earning_rewards() {
        let mut rec = synthetic(Coordinator::Competitive, 0, 3000);
        for i in 1000..3000 {
            rec.columns.get_mut("cl_tf_h").unwrap()[i] = 0.0;
        }
        let stale = rec.column("tf_h_avg_reward").unwrap()[999];
        for v in &mut rec.columns.get_mut("tf_h_avg_reward").unwrap()[1000..] {
            *v = stale;
        }
        let points = avg_reward_points(&rec, &LEARNERS[2], 100).unwrap();
        assert_eq!(points.len(), 30);
        // the synthetic control level is 0 every third row (999 among them): the last reward
        // is at row 999, for the action of row 998, in point 9's rows 900-999
        assert!(points[..10].iter().all(|v| v.is_finite()), "{points:?}");
        assert!(points[10..].iter().all(|v| v.is_nan()), "{points:?}");
        let panels = avg_reward_panels(std::slice::from_ref(&rec), [2, 3], 100).unwrap();
        let c = &panels[0].curves[0];
        let last_x =
            c.x.iter()
                .zip(&c.y)
                .filter(|(_, y)| y.is_finite())
                .map(|(x, _)| *x)
                .fold(f64::NAN, f64::max);
        assert_eq!(last_x, 1.0, "the curve ends at iteration 1000");
    }

    #[test]
    fn reward_figures_say_active_iterations_and_end_at_0() {
        let t = avg_reward_title(10, "obstacle avoidance");
        assert!(t.contains("last 500 active iterations"), "{t}");
        assert!(avg_reward_title(11, "target following").contains("last 500 active iterations"));
        let records: Vec<EpisodeRecord> = (0..2)
            .map(|i| synthetic(Coordinator::Hybrid, i, 2000))
            .collect();
        for p in avg_reward_panels(&records, [0, 1], 20).unwrap() {
            assert_eq!(p.y_max, Some(0.0));
            assert_eq!(figures::layout(&p).y.1, 0.0, "{}", p.title);
            assert!(p.y_label.contains("last 500 active iterations"));
        }
    }

    #[test]
    fn one_episode_shows_no_spread_and_two_do() {
        let one: Vec<EpisodeRecord> = [Coordinator::Hybrid, Coordinator::Competitive]
            .into_iter()
            .map(|c| synthetic(c, 0, 2000))
            .collect();
        for p in avg_reward_panels(&one, [0, 2], 10).unwrap() {
            for c in &p.curves {
                assert!(
                    !c.label.contains('±') && c.label.contains("1 episode"),
                    "{}",
                    c.label
                );
                assert!(c.band.is_none());
            }
        }
        let metrics = metrics_500(&one);
        let (title, panels) = mission_panels(&metrics, 500);
        assert!(!title.contains('±'), "{title}");
        for c in panels.iter().flat_map(|p| &p.curves) {
            assert!(!c.label.contains('±') && c.band.is_none(), "{}", c.label);
        }
        // The text files of a one-episode report.
        let dir = tempfile::tempdir().unwrap();
        let rep = write_report(
            dir.path(),
            &one,
            &[QTable::new(143, 25)],
            &PlanScene::default(),
            &[],
            &ReportConfig::default(),
        )
        .unwrap();
        let md = fs::read_to_string(dir.path().join("table3.md")).unwrap();
        assert!(!md.contains('±'), "{md}");
        assert!(md.contains("n = 1"), "{md}");
        // The values are still there, alone.
        let oa = rep.table.learners[0].ours[0].avg_reward.unwrap();
        assert!(md.contains(&format!("| {:.3} |", oa.mean)), "{md}");
        let json = fs::read_to_string(dir.path().join("table3.json")).unwrap();
        assert!(!json.contains('±'), "{json}");
        // Two episodes: mean ± sd in the legends, with a band.
        let two: Vec<EpisodeRecord> = (0..2)
            .map(|i| synthetic(Coordinator::Hybrid, i, 2000))
            .collect();
        let p = &avg_reward_panels(&two, [0, 1], 10).unwrap()[0];
        assert_eq!(p.curves[0].label, "hybrid (mean ± sd of 2 episodes)");
        assert!(p.curves[0].band.as_ref().unwrap().iter().any(|b| *b > 0.0));
    }

    #[test]
    fn a_quick_run_labels_the_window_and_block_it_used() {
        assert_eq!(
            effective_metrics(&MetricsConfig::default(), 5000),
            MetricsConfig {
                window: 5000,
                block: 500
            }
        );
        assert_eq!(
            effective_metrics(
                &MetricsConfig {
                    window: 2000,
                    block: 400
                },
                5000
            ),
            MetricsConfig {
                window: 2000,
                block: 400
            }
        );
        // the paper's episodes keep their blocks of 10,000
        assert_eq!(
            effective_metrics(&MetricsConfig::default(), 100_000).block,
            10_000
        );
        let dir = tempfile::tempdir().unwrap();
        let records: Vec<EpisodeRecord> = (0..2)
            .map(|i| synthetic(Coordinator::Hybrid, i, 3000))
            .collect();
        // The defaults (window and block of 10,000) on episodes of 3000 iterations.
        let rep = write_report(
            dir.path(),
            &records,
            &[],
            &PlanScene::default(),
            &[],
            &ReportConfig::default(),
        )
        .unwrap();
        assert_eq!(rep.table.convergence_window, 3000);
        let md = fs::read_to_string(dir.path().join("table3.md")).unwrap();
        assert!(md.contains("last 3000 iterations"), "{md}");
        assert!(!md.contains("10000") && !md.contains("10,000"), "{md}");
        // Ten blocks of 300 iterations, and the mission figure names them: ten points a panel.
        assert_eq!(rep.metrics[0].blocks.len(), 10);
        assert_eq!(rep.metrics[0].blocks[0].iterations, 300);
        let (title, panels) = mission_panels(&rep.metrics, 300);
        assert_eq!(title, "Mission indexes per block of 300 iterations");
        let x = &panels[0].curves[0].x;
        assert_eq!(x.len(), 10);
        assert_eq!((x[0], x[9]), (0.15, 2.85));
        for p in &panels {
            assert!(p.curves[0].y.iter().all(|y| y.is_finite()) || p.title.starts_with("Distance"));
        }
    }

    #[test]
    fn mission_axes_start_at_0_and_shares_end_at_100() {
        let records: Vec<EpisodeRecord> = (0..2)
            .map(|i| synthetic(Coordinator::Hybrid, i, 3000))
            .collect();
        let metrics = metrics_500(&records);
        let (_, panels) = mission_panels(&metrics, 500);
        assert_eq!(figures::layout(&panels[0]).y.0, 0.0, "collisions from 0");
        assert_eq!(
            figures::layout(&panels[1]).y,
            (0.0, 100.0),
            "share 0 to 100 %"
        );
        assert_eq!(figures::layout(&panels[2]).y.0, 0.0, "distance from 0");
    }

    #[test]
    fn the_plan_view_tells_which_obstacles_the_tracks_pass_over() {
        // The synthetic vehicle and target stay between z 3 and 5 m.
        let rec = synthetic(Coordinator::Hybrid, 0, 3000);
        let tracks = plan_tracks(&rec, 600).unwrap();
        assert!(
            tracks[0].label.starts_with("vehicle's track, z "),
            "{}",
            tracks[0].label
        );
        // every legend entry of the target is told apart: its track of the window and its loop
        assert!(tracks[1].label.starts_with("target's track, z "));
        assert_ne!(tracks[1].label, figures::LOOP_LABEL);
        assert!(!figures::LOOP_LABEL.contains("track"));
        let depths = figures::track_depths(&tracks).unwrap();
        assert!(depths.0 >= 3.0 && depths.1 <= 5.0, "{depths:?}");
        let (kind, legend) = figures::obstacle_depth("box, z 6.0 to 8.0 m", Some(depths));
        assert_eq!(kind, figures::ObstacleDepth::BelowTrack);
        assert!(legend.contains("below the track"));
        let (kind, _) = figures::obstacle_depth("pillar, z 0.0 to 8.0 m", Some(depths));
        assert_eq!(kind, figures::ObstacleDepth::AtTrackDepth);
    }

    #[test]
    fn the_whole_report_from_synthetic_episodes() {
        let dir = tempfile::tempdir().unwrap();
        let mut records = Vec::new();
        for c in [Coordinator::Hybrid, Coordinator::Competitive] {
            for i in 0..2 {
                records.push(synthetic(c, i, 3000));
            }
        }
        let scene = PlanScene {
            pool: (0.0, 30.0, 0.0, 20.0),
            boxes: vec![(14.0, 17.0, 9.0, 12.0, "block".into())],
            cylinders: vec![(10.0, 7.0, 0.6, "pillar".into())],
            loop_path: Vec::new(),
        };
        let cfg = ReportConfig {
            metrics: MetricsConfig {
                window: 1000,
                block: 1000,
            },
            curve_stride: 10,
            track_window: 600,
        };
        let rep = write_report(
            dir.path(),
            &records,
            &[QTable::new(143, 25)],
            &scene,
            &[],
            &cfg,
        )
        .unwrap();
        let names: Vec<String> = rep
            .files
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "table3.md",
                "table3.json",
                "fig10_oa_avg_reward.png",
                "fig11_tf_avg_reward.png",
                "fig12_oa_h_table.png",
                "plan_view.png",
                "depth_time.png",
                "mission.png"
            ]
        );
        for p in &rep.files {
            let bytes = fs::read(p).unwrap();
            if p.extension().unwrap() == "png" {
                let (w, h) = png_size(&bytes);
                assert!(w >= 900 && h >= 500, "{}: {w}×{h}", p.display());
            } else {
                assert!(bytes.len() > 500);
            }
        }
        assert_eq!(rep.metrics.len(), 4);
        // blocks of at most a tenth of the 3000 iterations, though 1000 were asked
        assert_eq!(rep.metrics[0].blocks.len(), MIN_BLOCKS);
        assert_eq!(rep.table.coordinators.len(), 2);
    }
}
