//! Turns the recorded episodes into the experiment's files: `table3.md`, `table3.json`, the
//! figures and the per-episode indexes of `summary.json`.

use std::fs;
use std::path::{Path, PathBuf};

use fmu_controller::learners::OA_H;
use fmu_controller::QTable;
use serde::Serialize;

use super::figures::{self, Curve, Grid, Panel, PlanScene, Track, BLUE, GREEN, ORANGE, RED};
use super::record::{
    episode_metrics, Coordinator, EpisodeMetrics, EpisodeRecord, MetricsConfig, LEARNERS,
};
use super::stats::{decimate, mean_curve, mean_sd};
use super::table::{table3, Table3};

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
    Missing(#[from] super::record::MissingColumn),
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

/// Figures 10–11: the average reward of the last 500 active iterations along the episode for two
/// learners (indexes into [`LEARNERS`]), one panel each, mean ± sd over the episodes of each
/// coordinator.
pub fn avg_reward_figure(
    path: &Path,
    title: &str,
    records: &[EpisodeRecord],
    learners: [usize; 2],
    stride: usize,
) -> Result<(), ReportError> {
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
            "average reward, last 500 active iterations",
        );
        for c in coordinators(records) {
            let eps: Vec<&EpisodeRecord> =
                records.iter().filter(|r| r.id.coordinator == c).collect();
            let mut curves = Vec::new();
            for r in &eps {
                curves.push(decimate(
                    r.column(&format!("{}_avg_reward", l.prefix))?,
                    stride,
                ));
            }
            let refs: Vec<&[f64]> = curves.iter().map(Vec::as_slice).collect();
            let (mean, sd) = mean_curve(&refs);
            let x: Vec<f64> = (0..mean.len())
                .map(|i| ((i + 1) * stride) as f64 / 1000.0)
                .collect();
            let label = format!("{} (mean ± sd of {} episodes)", c.name(), eps.len());
            p.curves
                .push(Curve::new(label, color(c), x, mean).with_band(sd));
        }
        panels.push(p);
    }
    figures::panels(path, title, &panels, 2, 1, (1100, 900))?;
    Ok(())
}

/// The OA-horizontal state grid of Figure 12, from the learned tables of several episodes:
/// V(x) = max_a Q(x, a) averaged over the episodes in which state x was ever updated, and the
/// share of the state's actions never updated (mean over the episodes), on the X (forward) ×
/// Y (starboard) grid of the learner's state coding.
#[must_use]
pub fn oa_h_grids(tables: &[QTable]) -> [Grid; 2] {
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
    let grid = |values, value_label: &str, title: &str| Grid {
        h_label: "Y, starboard (m) of the nearest echo".into(),
        v_label: "X, forward (m) of the nearest echo".into(),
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

/// Figure 12: the learned OA-horizontal table of `tables` (the hybrid episodes).
pub fn q_table_figure(path: &Path, tables: &[QTable]) -> Result<(), ReportError> {
    let title = format!(
        "Figure 12: learned obstacle-avoidance table (horizontal), mean of {} hybrid episodes",
        tables.len()
    );
    figures::heat_maps(path, &title, &oa_h_grids(tables), (1500, 720))?;
    Ok(())
}

fn window_of(rec: &EpisodeRecord, window: usize) -> std::ops::Range<usize> {
    rec.len().saturating_sub(window)..rec.len()
}

/// Plan view of the vehicle and the target over the last `window` iterations of `rec`.
pub fn plan_figure(
    path: &Path,
    rec: &EpisodeRecord,
    scene: &PlanScene,
    window: usize,
) -> Result<(), ReportError> {
    let w = window_of(rec, window);
    let col = |n: &str| -> Result<Vec<f64>, ReportError> { Ok(rec.column(n)?[w.clone()].to_vec()) };
    let tracks = [
        Track {
            label: "vehicle".into(),
            color: BLUE,
            x: col("x")?,
            y: col("y")?,
        },
        Track {
            label: "target".into(),
            color: RED,
            x: col("target_world_x")?,
            y: col("target_world_y")?,
        },
    ];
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

/// Mission indexes per block of iterations, mean ± sd over each coordinator's episodes.
pub fn mission_figure(
    path: &Path,
    metrics: &[EpisodeMetrics],
    block: usize,
) -> Result<(), ReportError> {
    let mut cs: Vec<Coordinator> = Vec::new();
    for m in metrics {
        if !cs.contains(&m.id.coordinator) {
            cs.push(m.id.coordinator);
        }
    }
    let mut panels = [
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
    panels[1].y_range = Some((0.0, 100.0));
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
            let refs: Vec<&[f64]> = curves.iter().map(Vec::as_slice).collect();
            mean_curve(&refs)
        };
        let label = format!("{} ({} episodes)", c.name(), eps.len());
        let (m, s) = series(&|b| b.collisions_per_1000);
        panels[0].curves.push(
            Curve::new(label.clone(), color(c), x.clone(), m)
                .with_band(s)
                .with_markers(),
        );
        let (m, s) = series(&|b| 100.0 * b.visible_share);
        panels[1].curves.push(
            Curve::new(label.clone(), color(c), x.clone(), m)
                .with_band(s)
                .with_markers(),
        );
        let (m, s) = series(&|b| b.mean_distance.unwrap_or(f64::NAN));
        panels[2].curves.push(
            Curve::new(label, color(c), x, m)
                .with_band(s)
                .with_markers(),
        );
    }
    let title =
        format!("Mission indexes per block of {block} iterations (mean ± sd over episodes)");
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
    let metrics = records
        .iter()
        .map(|r| episode_metrics(r, &cfg.metrics))
        .collect::<Result<Vec<_>, _>>()?;
    let step = records.first().map_or(1.0, |r| r.step);
    let mut table = table3(&metrics, cfg.metrics.window, step);
    table.settings = settings.to_vec();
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
        "Figure 10: obstacle avoidance, average reward of the last 500 iterations",
        records,
        [0, 1],
        cfg.curve_stride,
    )?;
    avg_reward_figure(
        &out("fig11_tf_avg_reward.png"),
        "Figure 11: target following, average reward of the last 500 iterations",
        records,
        [2, 3],
        cfg.curve_stride,
    )?;
    if !oa_tables.is_empty() {
        q_table_figure(&out("fig12_oa_h_table.png"), oa_tables)?;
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
    mission_figure(&out("mission.png"), &metrics, cfg.metrics.block)?;
    Ok(Report {
        table,
        metrics,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::figures::tests::png_size;
    use crate::experiment::record::tests::synthetic;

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
        let [v, null] = oa_h_grids(&[a, b]);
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
        assert_eq!(rep.metrics[0].blocks.len(), 3);
        assert_eq!(rep.table.coordinators.len(), 2);
    }
}
