//! The files of a sweep, from its episodes and their rows: `results.csv` (one row per episode),
//! `summary.csv` and `summary.md` (mean ± sd per parameter point) and one figure per swept
//! parameter (`fig_<parameter>.png`).

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::file::{Episode, Sweep};
use super::row::{metric_columns, RowFile, Status};
use crate::experiment::figures::{self, Curve, Panel};
use crate::experiment::stats::{self, MeanSd};
use crate::experiment::table::fmt_ms_of;

/// One CSV field, quoted when it has to be (RFC 4180).
#[must_use]
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn csv_line(fields: &[String]) -> String {
    let f: Vec<String> = fields.iter().map(|s| csv_field(s)).collect();
    f.join(",") + "\n"
}

/// `results.csv`: one row per episode of the expansion, in its order. An episode without a row
/// file has the status `missing`.
#[must_use]
pub fn results_csv(sweep: &Sweep, episodes: &[Episode], rows: &[Option<RowFile>]) -> String {
    let metrics = metric_columns();
    let mut head: Vec<String> = [
        "episode",
        "id",
        "preset",
        "coordinator",
        "seed",
        "iterations",
    ]
    .map(String::from)
    .to_vec();
    head.extend(sweep.swept_names());
    head.push("status".into());
    head.extend(metrics.iter().cloned());
    head.push("wall_time_s".into());
    head.push("error".into());
    let mut out = csv_line(&head);
    for (ep, row) in episodes.iter().zip(rows) {
        let mut f = vec![
            ep.index.to_string(),
            ep.id.clone(),
            ep.preset.clone(),
            ep.coordinator.name().to_string(),
            ep.seed.to_string(),
            ep.iterations.to_string(),
        ];
        f.extend(ep.point.iter().cloned());
        match row {
            Some(r) => {
                f.push(
                    match r.status {
                        Status::Ok => "ok",
                        Status::Failed => "failed",
                    }
                    .into(),
                );
                f.extend(
                    metrics
                        .iter()
                        .map(|m| r.values.get(m).cloned().unwrap_or_default()),
                );
                f.push(r.wall_time_s.clone());
                f.push(r.error.clone());
            }
            None => {
                f.push("missing".into());
                f.extend(metrics.iter().map(|_| String::new()));
                f.push(String::new());
                f.push(String::new());
            }
        }
        out.push_str(&csv_line(&f));
    }
    out
}

/// The episodes of one parameter point (preset, coordinator, swept values), all seeds.
#[derive(Clone, Debug)]
pub struct Point {
    pub preset: String,
    pub coordinator: &'static str,
    pub values: Vec<String>,
    /// Episodes with a result.
    pub ok: usize,
    /// Episodes failed or not run.
    pub failed: usize,
    /// Per [`metric_columns`], over the episodes with a result.
    pub stats: Vec<Option<MeanSd>>,
}

/// Groups the rows by parameter point, in the order of the expansion.
#[must_use]
pub fn points(episodes: &[Episode], rows: &[Option<RowFile>]) -> Vec<Point> {
    let metrics = metric_columns();
    let mut groups: Vec<(Point, Vec<&RowFile>)> = Vec::new();
    for (ep, row) in episodes.iter().zip(rows) {
        let same = |p: &Point| {
            p.preset == ep.preset && p.coordinator == ep.coordinator.name() && p.values == ep.point
        };
        let i = match groups.iter().position(|(p, _)| same(p)) {
            Some(i) => i,
            None => {
                groups.push((
                    Point {
                        preset: ep.preset.clone(),
                        coordinator: ep.coordinator.name(),
                        values: ep.point.clone(),
                        ok: 0,
                        failed: 0,
                        stats: Vec::new(),
                    },
                    Vec::new(),
                ));
                groups.len() - 1
            }
        };
        match row {
            Some(r) if r.status == Status::Ok => {
                groups[i].0.ok += 1;
                groups[i].1.push(r);
            }
            _ => groups[i].0.failed += 1,
        }
    }
    groups
        .into_iter()
        .map(|(mut p, rows)| {
            p.stats = metrics
                .iter()
                .map(|m| {
                    let v: Vec<f64> = rows
                        .iter()
                        .filter_map(|r| r.values.get(m).and_then(|t| t.parse::<f64>().ok()))
                        .collect();
                    stats::mean_sd(&v)
                })
                .collect();
            p
        })
        .collect()
}

/// `summary.csv`: one row per parameter point, the mean and sample sd of every index.
#[must_use]
pub fn summary_csv(sweep: &Sweep, points: &[Point]) -> String {
    let metrics = metric_columns();
    let mut head: Vec<String> = vec!["preset".into(), "coordinator".into()];
    head.extend(sweep.swept_names());
    head.push("episodes".into());
    head.push("failed".into());
    for m in &metrics {
        head.push(format!("{m}_mean"));
        head.push(format!("{m}_sd"));
    }
    let mut out = csv_line(&head);
    for p in points {
        let mut f = vec![p.preset.clone(), p.coordinator.to_string()];
        f.extend(p.values.iter().cloned());
        f.push(p.ok.to_string());
        f.push(p.failed.to_string());
        for s in &p.stats {
            match s {
                Some(s) => {
                    f.push(format!("{:?}", s.mean));
                    f.push(format!("{:?}", s.sd));
                }
                None => {
                    f.push(String::new());
                    f.push(String::new());
                }
            }
        }
        out.push_str(&csv_line(&f));
    }
    out
}

/// `summary.md`: the mission indexes and Table 3's per parameter point.
#[must_use]
pub fn summary_md(sweep: &Sweep, points: &[Point]) -> String {
    let metrics = metric_columns();
    let col = |name: &str| metrics.iter().position(|m| m == name).unwrap_or(0);
    let names = sweep.swept_names();
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep summary\n");
    let seeds = &sweep.seeds;
    let _ = writeln!(
        s,
        "{} episodes: {} parameter point{} × {} seed{} ({}), {} iterations of {} s each; \
         window = the last {} iterations; mean ± sd over the seeds of a point. Produced by `uris sweep`.\n",
        sweep.episode_count(),
        points.len(),
        if points.len() == 1 { "" } else { "s" },
        seeds.len(),
        if seeds.len() == 1 { "" } else { "s" },
        seed_text(seeds),
        sweep.iterations,
        sweep.step,
        sweep.window
    );
    if !sweep.params.is_empty() {
        let p: Vec<String> = sweep.params.iter().map(|p| format!("`{p}`")).collect();
        let _ = writeln!(s, "Every episode also had {}.\n", p.join(", "));
    }
    let key_head: String = names.iter().map(|n| format!(" {n} |")).collect();
    let key_rule: String = names.iter().map(|_| "---|").collect();
    let keys = |p: &Point| -> String { p.values.iter().map(|v| format!(" {v} |")).collect() };
    let _ = writeln!(
        s,
        "| preset | coordinator |{key_head} episodes | target in view (window) | in view (episode) | collisions (window) | collisions (episode) | distance (window) |"
    );
    let _ = writeln!(s, "|---|---|{key_rule}---|---|---|---|---|---|");
    for p in points {
        let n = p.ok;
        let failed = if p.failed > 0 {
            format!(" ({} failed)", p.failed)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| {} | {} |{} {n}{failed} | {} | {} | {} | {} | {} |",
            p.preset,
            p.coordinator,
            keys(p),
            fmt_ms_of(&p.stats[col("target_in_view_pct")], n, 1, " %"),
            fmt_ms_of(&p.stats[col("target_in_view_episode_pct")], n, 1, " %"),
            fmt_ms_of(&p.stats[col("collisions_window")], n, 2, ""),
            fmt_ms_of(&p.stats[col("collisions")], n, 1, ""),
            fmt_ms_of(&p.stats[col("distance_window_m")], n, 2, " m"),
        );
    }
    let _ = writeln!(s, "\nTable 3's indexes (OA h / OA v / TF h / TF v):\n");
    let _ = writeln!(
        s,
        "| preset | coordinator |{key_head} index | OA horiz. | OA vert. | TF horiz. | TF vert. |"
    );
    let _ = writeln!(s, "|---|---|{key_rule}---|---|---|---|---|");
    for p in points {
        for (label, suffix, d, unit) in [
            ("Average reward", "avg_reward", 3, ""),
            ("Null Q values", "null_q_pct", 1, " %"),
            ("Number of iter.", "iterations_pct", 1, " %"),
        ] {
            let cells: Vec<String> = ["oa_h", "oa_v", "tf_h", "tf_v"]
                .iter()
                .map(|l| fmt_ms_of(&p.stats[col(&format!("{l}_{suffix}"))], p.ok, d, unit))
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} |{} {label} | {} |",
                p.preset,
                p.coordinator,
                keys(p),
                cells.join(" | ")
            );
        }
    }
    s
}

fn seed_text(seeds: &[i32]) -> String {
    let contiguous = seeds.windows(2).all(|w| w[1] == w[0] + 1);
    match seeds {
        [one] => format!("seed {one}"),
        [first, .., last] if contiguous => format!("seeds {first}–{last}"),
        _ => {
            let t: Vec<String> = seeds.iter().map(i32::to_string).collect();
            format!("seeds {}", t.join(", "))
        }
    }
}

/// The file name of the figure of parameter `name`: `fig_controller_tf_h_gamma.png`.
#[must_use]
pub fn figure_name(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("fig_{safe}.png")
}

/// The unit of a swept start value `component.variable` as the URIS FMUs declare it
/// ("dimensionless" for a Real without one; `None`: not a Real of theirs).
#[must_use]
pub fn unit_of(name: &str) -> Option<String> {
    let (component, variable) = name.split_once('.')?;
    let xml = match component {
        "vehicle" => include_str!("../../../modelDescription/uris_vehicle.xml"),
        "controller" => include_str!("../../../modelDescription/uris_controller.xml"),
        _ => return None,
    };
    let md = fmi2::model_description::FmiModelDescription::from_xml(xml).ok()?;
    md.model_variables
        .variables
        .into_iter()
        .find(|v| v.name == variable)?
        .real?
        .unit
        .filter(|u| !u.is_empty() && u != "1")
        .or_else(|| Some("dimensionless".into()))
}

/// One figure per swept parameter: four indexes against its values, one curve per (preset,
/// coordinator), mean ± sd over every episode with that value (the other swept parameters and
/// the seeds pooled). Non-numeric values are drawn at positions 0, 1, 2, … in file order.
pub fn figures(
    dir: &Path,
    sweep: &Sweep,
    episodes: &[Episode],
    rows: &[Option<RowFile>],
) -> Result<Vec<PathBuf>, figures::FigureError> {
    let mut out = Vec::new();
    for (name, title, panels) in figure_panels(sweep, episodes, rows) {
        let path = dir.join(name);
        figures::panels(&path, &title, &panels, 2, 2, (1400, 1000))?;
        out.push(path);
    }
    Ok(out)
}

/// What [`figures`] draws: per swept parameter its file name, title and four panels.
#[must_use]
pub fn figure_panels(
    sweep: &Sweep,
    episodes: &[Episode],
    rows: &[Option<RowFile>],
) -> Vec<(String, String, Vec<Panel>)> {
    let shown = [
        ("target_in_view_pct", "target in view, window (%)"),
        ("collisions", "collisions, episode"),
        ("oa_h_avg_reward", "OA horiz. average reward"),
        ("tf_h_avg_reward", "TF horiz. average reward"),
    ];
    let colors = [
        figures::BLUE,
        figures::ORANGE,
        figures::GREEN,
        figures::RED,
        figures::GREY,
    ];
    let mut out = Vec::new();
    for (ai, axis) in sweep.axes.iter().flatten().enumerate() {
        let numeric: Option<Vec<f64>> = axis.values.iter().map(|v| v.parse().ok()).collect();
        let xs: Vec<f64> =
            numeric.unwrap_or_else(|| (0..axis.values.len()).map(|i| i as f64).collect());
        let mut x_label = match unit_of(&axis.name) {
            Some(u) => format!("{} ({u})", axis.name),
            None => axis.name.clone(),
        };
        if xs
            .iter()
            .zip(&axis.values)
            .any(|(x, v)| v.parse() != Ok(*x))
        {
            let m: Vec<String> = axis
                .values
                .iter()
                .enumerate()
                .map(|(i, v)| format!("{i} = {v}"))
                .collect();
            x_label = format!("{x_label} ({})", m.join(", "));
        }
        let mut series: Vec<(String, usize)> = Vec::new();
        for ep in episodes {
            let label = format!("{} {}", ep.preset, ep.coordinator.name());
            if !series.iter().any(|(l, _)| *l == label) {
                series.push((label, series.len()));
            }
        }
        // Episodes pooled in each point (every seed of every value of the other axes).
        let per_point: BTreeSet<usize> = series
            .iter()
            .flat_map(|(label, _)| {
                axis.values.iter().map(move |value| {
                    episodes
                        .iter()
                        .filter(|ep| {
                            format!("{} {}", ep.preset, ep.coordinator.name()) == *label
                                && ep.point[ai] == *value
                        })
                        .count()
                })
            })
            .collect();
        let pooled = match (per_point.first(), per_point.last()) {
            (Some(a), Some(b)) if a == b => format!("{a} episodes per point"),
            (Some(a), Some(b)) => format!("{a}-{b} episodes per point"),
            _ => "no episodes".to_string(),
        };
        let mut panels = Vec::new();
        for (metric, title) in shown {
            let mut panel = Panel::new(title, x_label.clone(), title);
            for (label, ci) in &series {
                let mut y = Vec::new();
                let mut band = Vec::new();
                for value in &axis.values {
                    let v: Vec<f64> = episodes
                        .iter()
                        .zip(rows)
                        .filter(|(ep, _)| {
                            format!("{} {}", ep.preset, ep.coordinator.name()) == *label
                                && ep.point[ai] == *value
                        })
                        .filter_map(|(_, r)| r.as_ref())
                        .filter(|r| r.status == Status::Ok)
                        .filter_map(|r| r.values.get(metric).and_then(|t| t.parse().ok()))
                        .collect();
                    let ms = stats::mean_sd(&v);
                    y.push(ms.map_or(f64::NAN, |m| m.mean));
                    band.push(ms.map_or(f64::NAN, |m| m.sd));
                }
                panel.curves.push(
                    Curve::new(label.clone(), colors[ci % colors.len()], xs.clone(), y)
                        .with_band(band)
                        .points_only(),
                );
            }
            if metric == "target_in_view_pct" {
                panel.y_range = Some((0.0, 100.0));
            } else if metric == "collisions" {
                panel.y_min = Some(0.0);
            }
            panels.push(panel);
        }
        out.push((
            figure_name(&axis.name),
            format!(
                "{} ({pooled}: {} seeds x the other parameters' values; mean, bars ± sd)",
                axis.name,
                sweep.seeds.len()
            ),
            panels,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::row;

    fn ok(ep: &Episode, visible: f64, collisions: i64) -> RowFile {
        let mut values = std::collections::BTreeMap::new();
        for m in metric_columns() {
            values.insert(m, "1.5".to_string());
        }
        values.insert("target_in_view_pct".into(), format!("{visible:?}"));
        values.insert("collisions".into(), collisions.to_string());
        values.insert("tf_h_avg_reward".into(), String::new());
        RowFile {
            id: ep.id.clone(),
            key: ep.key.clone(),
            status: Status::Ok,
            values,
            wall_time_s: "0.5".into(),
            error: String::new(),
        }
    }

    #[test]
    fn tables_have_one_row_per_episode_and_one_per_point() {
        let sweep = Sweep::parse(
            "iterations = 10\nseeds = [1, 2]\nparams = [\"controller.epsilon=0.05\"]\n[grid]\n\"controller.tf_h_gamma\" = [0.3, 0.7]\n",
            false,
        )
        .unwrap();
        let eps = sweep.episodes();
        let rows = vec![
            Some(ok(&eps[0], 50.0, 2)),
            Some(ok(&eps[1], 70.0, 4)),
            Some(row::failed(
                &eps[2],
                3,
                "vehicle: fmi2Instantiate failed, \"x\"",
            )),
            None,
        ];
        let csv = results_csv(&sweep, &eps, &rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 5);
        assert!(lines[0].starts_with(
            "episode,id,preset,coordinator,seed,iterations,controller.tf_h_gamma,status,oa_h_avg_reward,"
        ));
        assert!(lines[0].ends_with(",wall_time_s,error"));
        assert!(lines[1].starts_with(&format!("0,{},paper,hybrid,1,10,0.3,ok,1.5,", eps[0].id)));
        assert!(lines[3].contains(",0.7,failed,"));
        assert!(lines[3]
            .ends_with(",\"failed after 3 attempts: vehicle: fmi2Instantiate failed, \"\"x\"\"\""));
        assert!(lines[4].contains(",missing,"));
        assert_eq!(lines[1].split(',').count(), 8 + 17 + 2);

        let p = points(&eps, &rows);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].ok, p[0].failed, p[1].ok, p[1].failed), (2, 0, 0, 2));
        let vis = metric_columns()
            .iter()
            .position(|m| m == "target_in_view_pct")
            .unwrap();
        let s = p[0].stats[vis].unwrap();
        assert_eq!((s.mean, s.n), (60.0, 2));
        assert!((s.sd - 200f64.sqrt()).abs() < 1e-12);
        let tf = metric_columns()
            .iter()
            .position(|m| m == "tf_h_avg_reward")
            .unwrap();
        assert_eq!(p[0].stats[tf], None, "undefined everywhere");
        assert_eq!(p[1].stats[vis], None);

        let sc = summary_csv(&sweep, &p);
        let l: Vec<&str> = sc.lines().collect();
        assert!(l[0].starts_with("preset,coordinator,controller.tf_h_gamma,episodes,failed,oa_h_avg_reward_mean,oa_h_avg_reward_sd,"));
        assert!(l[1].starts_with("paper,hybrid,0.3,2,0,1.5,0.0,"));
        assert!(l[1].contains(",60.0,14.142135623730951,"));
        assert!(l[2].starts_with("paper,hybrid,0.7,0,2,,,"));

        let md = summary_md(&sweep, &p);
        assert!(
            md.contains("4 episodes: 2 parameter points × 2 seeds (seeds 1–2)"),
            "{md}"
        );
        assert!(
            md.contains("| paper | hybrid | 0.3 | 2 | 60.0 ± 14.1 % |"),
            "{md}"
        );
        assert!(
            md.contains("| paper | hybrid | 0.7 | 0 (2 failed) | n/a |"),
            "{md}"
        );
        assert!(md.contains("`controller.epsilon=0.05`"));

        let dir = tempfile::tempdir().unwrap();
        let figs = figures(dir.path(), &sweep, &eps, &rows).unwrap();
        assert_eq!(figs, [dir.path().join("fig_controller_tf_h_gamma.png")]);
        assert!(std::fs::metadata(&figs[0]).unwrap().len() > 10_000);
        // what the figure draws: 2 episodes pooled per point (2 seeds), the parameter's unit,
        // and points with whiskers, no line between the two values
        let drawn = figure_panels(&sweep, &eps, &rows);
        let (_, title, panels) = &drawn[0];
        assert!(
            title.starts_with("controller.tf_h_gamma (2 episodes per point: 2 seeds"),
            "{title}"
        );
        assert_eq!(panels[0].x_label, "controller.tf_h_gamma (dimensionless)");
        let c = &panels[0].curves[0];
        assert!(c.points_only && c.markers);
        assert_eq!(c.x, vec![0.3, 0.7]);
        assert_eq!(c.y[0], 60.0);
        assert!(c.y[1].is_nan(), "no ok episode at 0.7");
        assert!((c.band.as_ref().unwrap()[0] - 200f64.sqrt()).abs() < 1e-12);
        assert_eq!(unit_of("controller.guard_side_range").as_deref(), Some("m"));
        assert_eq!(unit_of("vehicle.mass").as_deref(), Some("kg"));
        assert_eq!(unit_of("controller.no_such"), None);
        assert_eq!(seed_text(&[1, 5]), "seeds 1, 5");
        assert_eq!(csv_field("a\"b"), "\"a\"\"b\"");
    }
}
