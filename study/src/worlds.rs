//! The mission on many worlds and seeds, with the preprogrammed pilot beside the learned system
//! (`uris evaluate`).
//!
//! Each episode runs in-process on the pure libraries with the master's data flow (controller on
//! the sensors at t, then the vehicle over [t, t + 1]; `tests/master_uris.rs` shows this loop is
//! bit-identical to the FMU path). A world is the default pool or a generated one
//! ([`fmu_vehicle::worldgen`]); an episode's seed is the vehicle's noise seed and the
//! controller's seed, as in `uris experiment`.
//!
//! Per episode: the share of the window's iterations with the target in view, the window's
//! collisions, the whole episode's, the share of the window's iterations that each behavior
//! *controls* in each plane (it has the largest control level there; the reflex counts when its
//! level is the largest), and the first block of `block` iterations from which every block has
//! the target in view ≥ 90 % of its iterations (the learning speed).

use std::sync::Arc;

use fmu_controller::coordination::{coordinate, Coordination, Response};
use fmu_controller::recovery::Recovery;
use fmu_controller::{params, Config, Controller, Sensors};
use fmu_vehicle::{Scenario, Setpoints, Vehicle, VehicleConfig};
use serde::Serialize;

use crate::wiring::{controller_sensors, vehicle_setpoints};

use fmu_controller::Preset;
pub use fmu_vehicle::worldgen;

/// Which controller drives the vehicle.
#[derive(Clone, Debug)]
pub enum Pilot {
    /// The URIS controller with a preset and parameter changes on top.
    Learned {
        preset: &'static Preset,
        changes: Vec<(String, f64)>,
    },
    /// The fixed 3-gain pilot with the paper's target recovery and no obstacle avoidance.
    Fixed,
}

impl Pilot {
    #[must_use]
    pub fn label(&self) -> String {
        match self {
            Pilot::Learned { preset, changes } if changes.is_empty() => preset.name.to_string(),
            Pilot::Learned { preset, changes } => {
                let c: Vec<String> = changes.iter().map(|(k, v)| format!("{k}={v}")).collect();
                format!("{} {}", preset.name, c.join(" "))
            }
            Pilot::Fixed => "pilot".to_string(),
        }
    }
}

impl Pilot {
    /// The learned system's controller for an episode of `seed` (the preset, the changes, the
    /// seed; every value checked); `None` for the fixed pilot.
    pub fn controller(&self, seed: i32) -> Result<Option<Controller>, String> {
        let Pilot::Learned { preset, changes } = self else {
            return Ok(None);
        };
        let mut config = preset.config().map_err(|e| e.to_string())?;
        config.seed = u64::try_from(seed).map_err(|_| format!("seed {seed} is negative"))?;
        for (k, v) in changes {
            params::set(&mut config, k, *v).map_err(|e| e.to_string())?;
        }
        Controller::new(config).map(Some).map_err(|e| e.to_string())
    }
}

/// The fixed pilot's gains: normalized yaw rate per radian of bearing, surge per metre of range
/// error (desired range 4 m), heave per metre of vertical offset.
pub const PILOT_GAINS: [f64; 3] = [2.0, 0.5, 0.5];

/// The fixed pilot's set-points `(u, r)` and `w` for a visible target at body-frame `t`.
#[must_use]
pub fn pilot_setpoints(t: [f64; 3]) -> ([f64; 2], f64) {
    let [x, y, z] = t;
    let [k_r, k_u, k_w] = PILOT_GAINS;
    let r = (k_r * y.atan2(x)).clamp(-1.0, 1.0);
    let u = (k_u * (x - 4.0)).clamp(-1.0, 1.0);
    let w = (k_w * z).clamp(-1.0, 1.0);
    ([u, r], w)
}

/// The fixed pilot with the paper's target recovery (count-based search), coordinated by the
/// hybrid node as the controller would: node(pilot, recovery) in each plane.
pub struct FixedPilot {
    recovery: Recovery,
    dominance_k: f64,
}

impl FixedPilot {
    #[must_use]
    pub fn new() -> Self {
        let c = Config::default();
        Self {
            recovery: Recovery::new(
                c.recovery_r,
                c.recovery_w,
                c.recovery_w_distance,
                Recovery::turn_iterations(c.recovery_r, c.recovery_r_angle),
                c.recovery_u,
            ),
            dominance_k: c.dominance_k,
        }
    }

    /// The set-points for the sensors at the start of an iteration.
    pub fn step(&mut self, s: &Sensors) -> Setpoints {
        let visible = f64::from(u8::from(s.target_visible));
        let (ph, pv) = pilot_setpoints(s.target);
        self.recovery.observe(s);
        let h = [
            Response {
                v: ph,
                activation: visible,
            },
            Response {
                v: self.recovery.horizontal(),
                activation: 1.0 - visible,
            },
        ];
        let v = [
            Response {
                v: [pv],
                activation: visible,
            },
            Response {
                v: [self.recovery.vertical()],
                activation: 1.0 - visible,
            },
        ];
        let (out_h, _) = coordinate(Coordination::Hybrid, &h, self.dominance_k);
        let (out_v, _) = coordinate(Coordination::Hybrid, &v, self.dominance_k);
        Setpoints {
            u: out_h.v[0].clamp(-1.0, 1.0),
            w: out_v.v[0].clamp(-1.0, 1.0),
            r: out_h.v[1].clamp(-1.0, 1.0),
        }
    }
}

impl Default for FixedPilot {
    fn default() -> Self {
        Self::new()
    }
}

/// A world: the default pool or a generated one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum World {
    Default,
    Generated(u64),
}

impl World {
    #[must_use]
    pub fn label(self) -> String {
        match self {
            World::Default => "default pool".into(),
            World::Generated(s) => format!("world:{s}"),
        }
    }

    pub fn scenario(self) -> Result<Arc<Scenario>, String> {
        match self {
            World::Default => Ok(Scenario::default_shared()),
            World::Generated(s) => fmu_vehicle::worldgen::scenario(s)
                .map(Arc::new)
                .map_err(|e| e.to_string()),
        }
    }
}

/// Behaviors in each plane, in the order of [`EpisodeFigures::control`].
pub const BEHAVIORS: [&str; 4] = ["reflex", "OA", "TF", "TR"];

/// One episode's figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EpisodeFigures {
    pub seed: i32,
    /// Iterations of the window with the target in view.
    pub visible_window: u64,
    pub window: u64,
    pub collisions_window: u32,
    pub collisions: u32,
    /// Iterations of the window each of [`BEHAVIORS`] controlled, horizontal then vertical.
    pub control: [[u64; 4]; 2],
    /// Index of the first block from which every block has the target in view ≥ 90 %; `None`
    /// when the last block does not.
    pub settled_block: Option<usize>,
}

impl EpisodeFigures {
    #[must_use]
    pub fn in_view(&self) -> f64 {
        self.visible_window as f64 / self.window.max(1) as f64
    }
    /// Both goals: ≥ 90 % of the window in view and no collision in it.
    #[must_use]
    pub fn meets_goals(&self) -> bool {
        10 * self.visible_window >= 9 * self.window && self.collisions_window == 0
    }
}

/// What an evaluation runs.
#[derive(Clone, Debug)]
pub struct EvaluationConfig {
    pub iterations: u64,
    pub window: u64,
    pub block: u64,
    /// Worker threads.
    pub jobs: usize,
}

/// Index of the largest of `levels` (the first on a tie), `None` when all are 0.
fn controlling(levels: [f64; 4]) -> Option<usize> {
    let mut best = None;
    let mut top = 0.0;
    for (i, &l) in levels.iter().enumerate() {
        if l > top {
            top = l;
            best = Some(i);
        }
    }
    best
}

/// One episode of `pilot` on `scenario` with `seed`.
pub fn episode(
    pilot: &Pilot,
    scenario: Arc<Scenario>,
    seed: i32,
    cfg: &EvaluationConfig,
) -> Result<EpisodeFigures, String> {
    enum Driver {
        Learned(Box<Controller>),
        Fixed(FixedPilot),
    }
    let mut driver = match pilot.controller(seed)? {
        Some(c) => Driver::Learned(Box::new(c)),
        None => Driver::Fixed(FixedPilot::new()),
    };
    let vc = VehicleConfig {
        seed,
        ..VehicleConfig::default()
    };
    let mut vehicle = Vehicle::new(vc, scenario, 0.0).map_err(|e| e.to_string())?;
    let start = cfg.iterations.saturating_sub(cfg.window);
    let block = cfg.block.max(1);
    let mut f = EpisodeFigures {
        seed,
        window: cfg.iterations - start,
        ..Default::default()
    };
    let mut in_block = 0u64;
    let mut last_bad_block: Option<usize> = None;
    let n_blocks = cfg.iterations.div_ceil(block) as usize;
    for k in 0..cfg.iterations {
        let sensors = controller_sensors(vehicle.sensors());
        let sp = match &mut driver {
            Driver::Learned(c) => {
                let out = c.step(&sensors);
                if k >= start {
                    let h = controlling([out.guard_cl[0], out.cl_h[0], out.cl_h[1], out.cl_h[2]]);
                    let v = controlling([out.guard_cl[1], out.cl_v[0], out.cl_v[1], out.cl_v[2]]);
                    for (plane, b) in [h, v].into_iter().enumerate() {
                        if let Some(b) = b {
                            f.control[plane][b] += 1;
                        }
                    }
                }
                vehicle_setpoints(&out)
            }
            Driver::Fixed(p) => {
                if k >= start {
                    let b = if sensors.target_visible { 2 } else { 3 };
                    f.control[0][b] += 1;
                    f.control[1][b] += 1;
                }
                p.step(&sensors)
            }
        };
        vehicle.set_setpoints(sp);
        let before = vehicle.collisions();
        vehicle.step(k as f64, 1.0).map_err(|e| e.to_string())?;
        let hit = vehicle.collisions() - before;
        f.collisions += hit;
        let visible = sensors.target_visible;
        in_block += u64::from(visible);
        if k >= start {
            f.visible_window += u64::from(visible);
            f.collisions_window += hit;
        }
        if (k + 1) % block == 0 || k + 1 == cfg.iterations {
            let len = (k % block) + 1;
            if 10 * in_block < 9 * len {
                last_bad_block = Some((k / block) as usize);
            }
            in_block = 0;
        }
    }
    f.settled_block = match last_bad_block {
        None => Some(0),
        Some(b) if b + 1 < n_blocks => Some(b + 1),
        Some(_) => None,
    };
    Ok(f)
}

/// Every (world, seed) episode of `pilot`, on `cfg.jobs` threads; the results in input order.
pub fn run(
    pilot: &Pilot,
    worlds: &[World],
    seeds: &[i32],
    cfg: &EvaluationConfig,
) -> Result<Vec<(World, Vec<EpisodeFigures>)>, String> {
    let scenarios: Vec<Arc<Scenario>> = worlds
        .iter()
        .map(|w| w.scenario())
        .collect::<Result<_, _>>()?;
    let jobs: Vec<(usize, usize)> = (0..worlds.len())
        .flat_map(|w| (0..seeds.len()).map(move |s| (w, s)))
        .collect();
    let results = crate::pool::map(&jobs, cfg.jobs.max(1), &|&(w, s)| {
        episode(pilot, scenarios[w].clone(), seeds[s], cfg)
    });
    let mut flat = results.into_iter();
    let mut out = Vec::new();
    for &w in worlds {
        let mut eps = Vec::with_capacity(seeds.len());
        for _ in seeds {
            let r = flat.next().ok_or("an episode did not run")?;
            eps.push(r.map_err(|e| format!("{}: {e}", w.label()))?);
        }
        out.push((w, eps));
    }
    Ok(out)
}

/// The Wilson score interval (95 %, z = 1.96) of `k` successes in `n`.
#[must_use]
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// "k of n (p %, 95 % CI lo–hi %)".
#[must_use]
pub fn rate(k: usize, n: usize) -> String {
    let (lo, hi) = wilson(k, n);
    format!(
        "{k} of {n} ({:.1} %, {:.1}–{:.1} %)",
        100.0 * k as f64 / n.max(1) as f64,
        100.0 * lo,
        100.0 * hi
    )
}

/// Aggregates of a set of episodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Aggregate {
    pub episodes: usize,
    pub meet_goals: usize,
    pub mean_in_view: f64,
    pub min_in_view: f64,
    pub window_collision_episodes: usize,
    pub collisions_per_episode: f64,
    /// Share of the window's iterations each of [`BEHAVIORS`] controlled, per plane.
    pub control_share: [[f64; 4]; 2],
    /// Median settled block (`None` counts as past the end) and how many never settled.
    pub median_settled_block: Option<usize>,
    pub never_settled: usize,
}

#[must_use]
pub fn aggregate<'a>(eps: impl IntoIterator<Item = &'a EpisodeFigures>) -> Aggregate {
    let eps: Vec<&EpisodeFigures> = eps.into_iter().collect();
    let n = eps.len();
    let mut a = Aggregate {
        episodes: n,
        min_in_view: f64::INFINITY,
        ..Default::default()
    };
    let mut window_total = 0u64;
    let mut settled: Vec<usize> = Vec::new();
    for e in &eps {
        a.meet_goals += usize::from(e.meets_goals());
        a.mean_in_view += e.in_view() / n as f64;
        a.min_in_view = a.min_in_view.min(e.in_view());
        a.window_collision_episodes += usize::from(e.collisions_window > 0);
        a.collisions_per_episode += f64::from(e.collisions) / n as f64;
        window_total += e.window;
        for p in 0..2 {
            for b in 0..4 {
                a.control_share[p][b] += e.control[p][b] as f64;
            }
        }
        settled.push(e.settled_block.unwrap_or(usize::MAX));
        a.never_settled += usize::from(e.settled_block.is_none());
    }
    for p in 0..2 {
        for b in 0..4 {
            a.control_share[p][b] /= window_total.max(1) as f64;
        }
    }
    settled.sort_unstable();
    a.median_settled_block = settled.get(n / 2).copied().filter(|&b| b != usize::MAX);
    if n == 0 {
        a.min_in_view = 0.0;
    }
    a
}

/// The numbers of a comma-separated list of `N` and `A-B` (at most `most` in one range);
/// `bad(part)` is the error for a part that is neither.
fn parse_ranges<T>(
    text: &str,
    most: i64,
    number: impl Fn(&str) -> Option<i64>,
    make: impl Fn(i64) -> T,
    bad: impl Fn(&str) -> String,
) -> Result<Vec<T>, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (lo, hi) = part.split_once('-').unwrap_or((part, part));
        let (Some(lo), Some(hi)) = (number(lo.trim()), number(hi.trim())) else {
            return Err(bad(part));
        };
        if hi < lo || hi - lo >= most {
            return Err(bad(part));
        }
        out.extend((lo..=hi).map(&make));
    }
    Ok(out)
}

/// Parses a list of worlds: comma-separated `default`, `N` or `A-B` (generated world seeds).
pub fn parse_worlds(text: &str) -> Result<Vec<World>, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        if part == "default" {
            out.push(World::Default);
            continue;
        }
        out.extend(parse_ranges(
            part,
            100_000,
            |t| t.parse::<u64>().ok().and_then(|v| i64::try_from(v).ok()),
            |s| World::Generated(s as u64),
            |p| format!("--worlds: '{p}' is not default, a world seed N or a range A-B"),
        )?);
    }
    if out.is_empty() {
        return Err("--worlds names no world".into());
    }
    Ok(out)
}

/// Parses seeds: comma-separated `N` or `A-B` (episode seeds, ≥ 0).
pub fn parse_seeds(text: &str) -> Result<Vec<i32>, String> {
    let out = parse_ranges(
        text,
        1_000_000,
        |t| t.parse::<i32>().ok().filter(|&v| v >= 0).map(i64::from),
        |s| s as i32,
        |p| format!("--seeds: '{p}' is not a seed N or a range A-B of seeds >= 0"),
    )?;
    if out.is_empty() {
        return Err("--seeds names no seed".into());
    }
    Ok(out)
}

/// One evaluated system: its label and its episodes per world.
pub type Evaluated = (String, Vec<(World, Vec<EpisodeFigures>)>);

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// The evaluation as JSON: the run's settings, then per system and world the aggregate and
/// every episode.
#[must_use]
pub fn report_json(
    systems: &[Evaluated],
    cfg: &EvaluationConfig,
    seeds: &[i32],
) -> serde_json::Value {
    serde_json::json!({
        "iterations": cfg.iterations, "window": cfg.window, "seeds": seeds,
        "systems": systems.iter().map(|(label, per_world)| serde_json::json!({
            "label": label,
            "worlds": per_world.iter().map(|(w, eps)| serde_json::json!({
                "world": w.label(), "aggregate": aggregate(eps), "episodes": eps,
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

/// The evaluation as Markdown: one row per world and system, then the totals per system.
#[must_use]
pub fn report_markdown(systems: &[Evaluated], cfg: &EvaluationConfig, seeds: &[i32]) -> String {
    let mut md = String::new();
    let seeds_text = match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if seeds.len() == (b - a + 1) as usize => format!("{a}-{b}"),
        _ => format!("{} seeds", seeds.len()),
    };
    md.push_str(&format!(
        "Episodes of {} iterations of 1 s, seeds {seeds_text}; window = the last {} iterations. \
         Both goals: target in view >= 90 % of the window and no collision in it (95 % Wilson \
         intervals). Control h / v: share of the window's iterations in which the behavior had \
         the largest control level in the horizontal / vertical plane (reflex, learned obstacle \
         avoidance, target following, target recovery; the pilot's own law counts as TF). \
         Settled: the median first block of {} iterations from which every block has the target \
         in view >= 90 % (0 = from the start; never = the last block does not).\n\n",
        cfg.iterations, cfg.window, cfg.block
    ));
    md.push_str("| World | System | Both goals | In view, mean (min) | Episodes with a window collision | Collisions per episode | Control h: reflex / OA / TF / TR | Control v: reflex / OA / TF / TR | Settled (never) |\n|---|---|---|---|---|---|---|---|---|\n");
    let row = |md: &mut String, world: &str, label: &str, a: &Aggregate| {
        let shares = |p: usize| {
            a.control_share[p]
                .iter()
                .map(|&x| pct(x))
                .collect::<Vec<_>>()
                .join(" / ")
        };
        md.push_str(&format!(
            "| {world} | {label} | {} | {} ({}) | {} | {:.1} | {} | {} | {} ({}) |\n",
            rate(a.meet_goals, a.episodes),
            pct(a.mean_in_view),
            pct(a.min_in_view),
            a.window_collision_episodes,
            a.collisions_per_episode,
            shares(0),
            shares(1),
            a.median_settled_block
                .map_or("never".into(), |b| b.to_string()),
            a.never_settled,
        ));
    };
    let n_worlds = systems.first().map_or(0, |s| s.1.len());
    for w in 0..n_worlds {
        for (label, per_world) in systems {
            let (world, eps) = &per_world[w];
            row(&mut md, &world.label(), label, &aggregate(eps));
        }
    }
    if n_worlds > 1 {
        for (label, per_world) in systems {
            let all = aggregate(per_world.iter().flat_map(|(_, e)| e));
            row(&mut md, "**all**", label, &all);
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_known_values() {
        // 105 of 120: 80.4-92.3 % (the interval the issue quotes as 80-92 %)
        let (lo, hi) = wilson(105, 120);
        assert!(
            (lo - 0.8042).abs() < 5e-4 && (hi - 0.9232).abs() < 5e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 5e-4);
        let (lo, hi) = wilson(40, 40);
        assert!((lo - 0.9124).abs() < 5e-4 && hi == 1.0, "{lo}");
    }

    #[test]
    fn world_and_seed_lists_parse_and_bad_ones_name_the_flag() {
        assert_eq!(
            parse_worlds("default, 3-5,9").unwrap(),
            vec![
                World::Default,
                World::Generated(3),
                World::Generated(4),
                World::Generated(5),
                World::Generated(9)
            ]
        );
        assert_eq!(parse_seeds("1-3,7").unwrap(), vec![1, 2, 3, 7]);
        for bad in ["x", "5-3", "-1", ""] {
            assert!(
                parse_worlds(bad).unwrap_err().starts_with("--worlds"),
                "{bad}"
            );
            assert!(
                parse_seeds(bad).unwrap_err().starts_with("--seeds"),
                "{bad}"
            );
        }
    }

    #[test]
    fn controlling_behavior_is_the_largest_level() {
        assert_eq!(controlling([0.0, 0.2, 0.7, 0.1]), Some(2));
        assert_eq!(controlling([0.5, 0.5, 0.0, 0.0]), Some(0));
        assert_eq!(controlling([0.0; 4]), None);
    }

    #[test]
    fn pilot_and_learned_episodes_count_what_they_should() {
        let cfg = EvaluationConfig {
            iterations: 3000,
            window: 1000,
            block: 1000,
            jobs: 2,
        };
        let worlds = [World::Default, World::Generated(3)];
        let pilot = run(&Pilot::Fixed, &worlds, &[1, 2], &cfg).unwrap();
        for (_, eps) in &pilot {
            for e in eps {
                assert_eq!(e.window, 1000);
                // the pilot follows whenever it sees the target: TF's share is the share in view
                assert_eq!(e.control[0][2], e.visible_window);
                assert_eq!(e.control[0][2] + e.control[0][3], 1000);
            }
        }
        let learned = Pilot::Learned {
            preset: Preset::named("mission").unwrap(),
            changes: vec![],
        };
        let a = run(&learned, &worlds[..1], &[1], &cfg).unwrap();
        let e = &a[0].1[0];
        let total: u64 = e.control[0].iter().sum();
        assert!(total <= 1000 && total > 900, "{:?}", e.control);
        // the same episode again gives the same figures
        assert_eq!(a, run(&learned, &worlds[..1], &[1], &cfg).unwrap());
        let agg = aggregate(pilot.iter().flat_map(|(_, e)| e));
        assert_eq!(agg.episodes, 4);
        assert!(agg.mean_in_view > 0.0 && agg.mean_in_view <= 1.0);
    }
}
