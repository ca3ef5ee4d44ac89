//! Worlds of our own making: a scenario generated from a seed by documented rules, written in
//! the scenario format of [`crate::scenario`] (so it works wherever a scenario file does), and
//! recognised by the vehicle FMU's `scenario` parameter as `world:SEED`.
//!
//! The same seed and rules give the same JSON text on every platform (ChaCha8, uniform numbers
//! from its 64-bit words, no floating-point library function whose result may vary).
//!
//! # The rules ([`WorldRules`], defaults in brackets)
//!
//! 1. **Pool**: an axis-aligned box from the origin, length x ∈ [24, 36] m, width y ∈ [16, 24] m,
//!    depth ∈ [7, 9] m, each uniform and rounded to 0.1 m.
//! 2. **Target path**: a closed loop through `n` ∈ [6, 10] waypoints around the pool's centre,
//!    at angles 2πk/n plus a jitter of ±0.3 of the spacing, each at a fraction ∈ [0.55, 1] of the
//!    largest ellipse that keeps `path_wall_margin` (3 m) from the side walls, at a depth
//!    ∈ [2, min(6, depth − 2)] m. (`random_path` false: the default pool's nine waypoints scaled
//!    to the pool's interior less `path_wall_margin` + 1 m, depths kept.) The spline through the waypoints must keep
//!    `path_wall_margin` − 0.5 m from the side walls and stay within 0.2 m of the depth range,
//!    else the loop is drawn again.
//! 3. **Pillars**: `pillars` ∈ [1, 3] full-height cylinders of radius ∈ [0.3, 0.7] m. Each is
//!    placed beside a random point of the path, on a random side, so that its surface is
//!    between `clear_min` (1.5 m) and `clear_max` (3.0 m) from the nearest point of the path:
//!    it matters to the mission without the target passing through it.
//! 4. **Blocks**: `blocks` ∈ [0, 2] boxes standing on the bottom, footprint 2–4 m × 2–4 m,
//!    centred within 1.5 m of a random point of the path, with a top 1.5–2.5 m below the path's
//!    depth there and at least 1 m high; the path keeps between `clear_min` and `clear_max` of
//!    its surface too.
//! 5. **Clearances**: every obstacle ≥ 1 m from the side walls, ≥ `obstacle_gap` (2 m) from
//!    every other obstacle (horizontally), and ≥ 2 m from the vehicle's start.
//! 6. **Start**: the vehicle starts 3–12 m from the target's start, ≥ 2 m from the side walls,
//!    at a depth ∈ [2, 4] m, facing the target's start (`random_heading`: a uniform heading).
//! 7. **Target speed**: `max_speed` (0.2 m/s) with the default period of 240 s.
//!
//! An obstacle that cannot be placed after 200 tries is left out (the count in the JSON tells);
//! the result is validated as any scenario is.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

use crate::geometry::{Aabb, Cylinder, Obstacle, V3};
use crate::scenario::Scenario;

/// The rules of [`generate`]; every range is inclusive and drawn uniformly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldRules {
    /// Pool length (x), width (y) and depth (z) ranges, m.
    pub length: (f64, f64),
    pub width: (f64, f64),
    pub depth: (f64, f64),
    /// Number of pillars and of blocks.
    pub pillars: (u32, u32),
    pub blocks: (u32, u32),
    /// An obstacle's surface is this far from the target's path, at the least and (at its
    /// nearest point) at the most, m.
    pub clear_min: f64,
    pub clear_max: f64,
    /// Least horizontal gap between two obstacles, m.
    pub obstacle_gap: f64,
    /// Least distance of the target's waypoints from the side walls, m.
    pub path_wall_margin: f64,
    /// A random closed loop (true) or the default pool's path scaled to the pool.
    pub random_path: bool,
    /// A uniform start heading instead of facing the target's start.
    pub random_heading: bool,
    /// The target's peak speed, m/s.
    pub max_speed: f64,
}

impl Default for WorldRules {
    fn default() -> Self {
        Self {
            length: (24.0, 36.0),
            width: (16.0, 24.0),
            depth: (7.0, 9.0),
            pillars: (1, 3),
            blocks: (0, 2),
            clear_min: 1.5,
            clear_max: 3.0,
            obstacle_gap: 2.0,
            path_wall_margin: 3.0,
            random_path: true,
            random_heading: false,
            max_speed: 0.2,
        }
    }
}

/// The prefix of the FMU's `scenario` parameter that names a generated world.
pub const WORLD_PREFIX: &str = "world:";

/// The seed of a `world:SEED` scenario name, `None` for any other string; an error for a
/// `world:` whose seed is not a non-negative integer.
pub fn world_seed(name: &str) -> Option<Result<u64, String>> {
    let rest = name.strip_prefix(WORLD_PREFIX)?;
    Some(rest.trim().parse::<u64>().map_err(|_| {
        format!(
            "scenario {name:?}: a generated world is world:SEED with SEED a non-negative integer"
        )
    }))
}

/// The default pool's waypoints (the path `random_path` = false scales).
const DEFAULT_PATH: [[f64; 3]; 9] = [
    [4.0, 6.0, 3.0],
    [10.0, 8.2, 2.5],
    [15.5, 10.0, 4.5],
    [21.0, 11.8, 4.0],
    [26.0, 10.0, 3.5],
    [25.5, 16.0, 5.0],
    [18.0, 17.0, 4.0],
    [10.0, 15.0, 3.0],
    [5.0, 13.0, 2.5],
];

struct Draw(ChaCha8Rng);

impl Draw {
    fn new(seed: u64) -> Self {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        key[8..16].copy_from_slice(b"URISWRLD");
        Self(ChaCha8Rng::from_seed(key))
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, (lo, hi): (f64, f64)) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn count(&mut self, (lo, hi): (u32, u32)) -> u32 {
        lo + (self.0.next_u64() % u64::from(hi - lo + 1)) as u32
    }
}

/// `v` rounded to a multiple of `step` (0.1, 0.01, 1e-4: printed with that many decimals).
fn round(v: f64, step: f64) -> f64 {
    let per_unit = (1.0 / step).round();
    (v * per_unit).round() / per_unit
}

/// Why rules cannot make a world.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("world rules: {0}")]
pub struct RulesError(String);

impl WorldRules {
    /// Every range ordered, positive where it must be, the pool deep enough for the path.
    pub fn validate(&self) -> Result<(), RulesError> {
        let e = |m: &str| Err(RulesError(m.to_string()));
        for (name, (lo, hi)) in [
            ("length", self.length),
            ("width", self.width),
            ("depth", self.depth),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(RulesError(format!(
                    "{name} range must be finite and ordered"
                )));
            }
        }
        if self.depth.0 < 5.0 {
            return e("the pool must be at least 5 m deep (the path lies 2-6 m deep, 2 m above the bottom)");
        }
        if self.length.0 < 2.0 * self.path_wall_margin + 6.0
            || self.width.0 < 2.0 * self.path_wall_margin + 6.0
        {
            return e("the pool must be at least 6 m longer and wider than twice path_wall_margin");
        }
        if self.pillars.0 > self.pillars.1
            || self.blocks.0 > self.blocks.1
            || self.pillars.1 + self.blocks.1 > 20
        {
            return e("obstacle counts must be ordered and at most 20 in all");
        }
        if !(self.clear_min > 0.0 && self.clear_min < self.clear_max) {
            return e("need 0 < clear_min < clear_max");
        }
        if !(self.obstacle_gap >= 0.0 && self.path_wall_margin >= 1.0) {
            return e("need obstacle_gap >= 0 and path_wall_margin >= 1");
        }
        if !(self.max_speed.is_finite() && self.max_speed >= 0.0) {
            return e("max_speed must be >= 0");
        }
        Ok(())
    }
}

/// Path samples of a waypoint loop (the scenario's own spline), for the clearance checks.
fn path_samples(pool: [f64; 3], waypoints: &[[f64; 3]]) -> Result<Vec<V3>, String> {
    let text = json!({
        "pool": {"min": [0, 0, 0], "max": pool},
        "target": {"waypoints": waypoints, "max_speed": 0.2, "speed_period": 240},
        "vehicle": {"position": [pool[0] / 2.0, pool[1] / 2.0, 1.0]},
    })
    .to_string();
    let s = Scenario::from_json(&text, "generated path").map_err(|e| e.to_string())?;
    Ok(s.target.samples().collect())
}

fn horizontal_gap(a: &Obstacle, b: &Obstacle) -> f64 {
    // Distance between the horizontal footprints (a box's is its rectangle, a cylinder's its disc).
    let rect = |o: &Obstacle| match o {
        Obstacle::Box(b) => (b.min.x, b.min.y, b.max.x, b.max.y, 0.0),
        Obstacle::Cylinder(c) => (c.cx, c.cy, c.cx, c.cy, c.radius),
    };
    let (ax0, ay0, ax1, ay1, ar) = rect(a);
    let (bx0, by0, bx1, by1, br) = rect(b);
    let dx = (bx0 - ax1).max(ax0 - bx1).max(0.0);
    let dy = (by0 - ay1).max(ay0 - by1).max(0.0);
    (dx * dx + dy * dy).sqrt() - ar - br
}

fn nearest(o: &Obstacle, samples: &[V3]) -> f64 {
    samples
        .iter()
        .map(|p| o.surface_distance(p).distance)
        .fold(f64::INFINITY, f64::min)
}

/// The world of `seed` under `rules`, as scenario JSON text (pretty-printed).
pub fn generate(seed: u64, rules: &WorldRules) -> Result<String, RulesError> {
    rules.validate()?;
    let mut d = Draw::new(seed);
    let pool = [
        round(d.range(rules.length), 0.1),
        round(d.range(rules.width), 0.1),
        round(d.range(rules.depth), 0.1),
    ];
    let (cx, cy) = (pool[0] / 2.0, pool[1] / 2.0);
    let zmax = (pool[2] - 2.0).min(6.0);
    let m = rules.path_wall_margin;
    // 2. the path
    let mut waypoints = Vec::new();
    let mut samples = Vec::new();
    for _ in 0..100 {
        waypoints = if rules.random_path {
            let n = d.count((6, 10));
            let (rx, ry) = (cx - m, cy - m);
            (0..n)
                .map(|k| {
                    let spacing = std::f64::consts::TAU / f64::from(n);
                    let a = spacing * (f64::from(k) + 0.3 * (2.0 * d.unit() - 1.0));
                    let f = d.range((0.55, 1.0));
                    [
                        round(cx + f * rx * a.cos(), 0.01),
                        round(cy + f * ry * a.sin(), 0.01),
                        round(d.range((2.0, zmax)), 0.01),
                    ]
                })
                .collect()
        } else {
            // the default loop (x 4-26 of 30, y 6-17 of 20) stretched over the same share
            DEFAULT_PATH
                .iter()
                .map(|w| {
                    [
                        round(
                            m + 1.0 + (w[0] - 4.0) / 22.0 * (pool[0] - 2.0 * m - 2.0),
                            0.01,
                        ),
                        round(
                            m + 1.0 + (w[1] - 6.0) / 11.0 * (pool[1] - 2.0 * m - 2.0),
                            0.01,
                        ),
                        w[2].min(zmax),
                    ]
                })
                .collect()
        };
        let Ok(s) = path_samples(pool, &waypoints) else {
            continue;
        };
        let inner = m - 0.5;
        if s.iter().all(|p| {
            p.x >= inner
                && p.x <= pool[0] - inner
                && p.y >= inner
                && p.y <= pool[1] - inner
                && p.z >= 1.8
                && p.z <= zmax + 0.2
        }) {
            samples = s;
            break;
        }
    }
    if samples.is_empty() {
        return Err(RulesError(
            "no target path fits the pool after 100 tries".into(),
        ));
    }
    // 6. the start (drawn before the obstacles, which keep clear of it)
    let first = V3::new(waypoints[0][0], waypoints[0][1], waypoints[0][2]);
    let mut start = V3::new(cx, cy, 3.0);
    for _ in 0..1000 {
        let dist = d.range((3.0, 12.0));
        let a = std::f64::consts::TAU * d.unit();
        let p = V3::new(
            first.x + dist * a.cos(),
            first.y + dist * a.sin(),
            d.range((2.0, 4.0)),
        );
        if p.x >= 2.0 && p.x <= pool[0] - 2.0 && p.y >= 2.0 && p.y <= pool[1] - 2.0 {
            start = V3::new(round(p.x, 0.01), round(p.y, 0.01), round(p.z, 0.01));
            break;
        }
    }
    let heading = rules.random_heading.then(|| {
        round(
            std::f64::consts::TAU * d.unit() - std::f64::consts::PI,
            1e-4,
        )
    });
    // 3-5. the obstacles
    let mut obstacles: Vec<Obstacle> = Vec::new();
    let ok = |o: &Obstacle, obstacles: &[Obstacle]| {
        let near = nearest(o, &samples);
        let (x0, y0, x1, y1) = match o {
            Obstacle::Box(b) => (b.min.x, b.min.y, b.max.x, b.max.y),
            Obstacle::Cylinder(c) => (
                c.cx - c.radius,
                c.cy - c.radius,
                c.cx + c.radius,
                c.cy + c.radius,
            ),
        };
        near >= rules.clear_min
            && near <= rules.clear_max
            && x0 >= 1.0
            && y0 >= 1.0
            && x1 <= pool[0] - 1.0
            && y1 <= pool[1] - 1.0
            && o.surface_distance(&start).distance >= 2.0
            && obstacles
                .iter()
                .all(|b| horizontal_gap(o, b) >= rules.obstacle_gap)
    };
    let n_pillars = d.count(rules.pillars);
    let n_blocks = d.count(rules.blocks);
    for _ in 0..n_pillars {
        for _ in 0..200 {
            let k = (d.0.next_u64() % samples.len() as u64) as usize;
            let (p, q) = (samples[k], samples[(k + 1) % samples.len()]);
            let (tx, ty) = (q.x - p.x, q.y - p.y);
            let norm = (tx * tx + ty * ty).sqrt();
            if norm == 0.0 {
                continue;
            }
            let side = if d.unit() < 0.5 { -1.0 } else { 1.0 };
            let radius = round(d.range((0.3, 0.7)), 0.05);
            // at the drawn clearance from this point of the path (the nearest may be nearer)
            let off = radius + d.range((rules.clear_min, rules.clear_max)) + 0.25;
            let c = Obstacle::Cylinder(Cylinder {
                cx: round(p.x - side * ty / norm * off, 0.01),
                cy: round(p.y + side * tx / norm * off, 0.01),
                radius,
                z_min: 0.0,
                z_max: pool[2],
            });
            if ok(&c, &obstacles) {
                obstacles.push(c);
                break;
            }
        }
    }
    for _ in 0..n_blocks {
        for _ in 0..200 {
            let k = (d.0.next_u64() % samples.len() as u64) as usize;
            let p = samples[k];
            let (sx, sy) = (d.range((2.0, 4.0)), d.range((2.0, 4.0)));
            let (ox, oy) = (d.range((-1.5, 1.5)), d.range((-1.5, 1.5)));
            let top = round(p.z + d.range((1.5, 2.5)), 0.01);
            if pool[2] - top < 1.0 {
                continue;
            }
            let (x0, y0) = (
                round(p.x + ox - sx / 2.0, 0.01),
                round(p.y + oy - sy / 2.0, 0.01),
            );
            let b = Obstacle::Box(Aabb {
                min: V3::new(x0, y0, top),
                max: V3::new(round(x0 + sx, 0.01), round(y0 + sy, 0.01), pool[2]),
            });
            if ok(&b, &obstacles) {
                obstacles.push(b);
                break;
            }
        }
    }
    let obstacles_json: Vec<_> = obstacles
        .iter()
        .map(|o| match o {
            Obstacle::Box(b) => json!({"type": "box", "min": [b.min.x, b.min.y, b.min.z], "max": [b.max.x, b.max.y, b.max.z]}),
            Obstacle::Cylinder(c) => json!({"type": "cylinder", "center": [c.cx, c.cy], "radius": c.radius, "z_min": c.z_min, "z_max": c.z_max}),
        })
        .collect();
    let world = json!({
        "pool": {"min": [0, 0, 0], "max": pool},
        "obstacles": obstacles_json,
        "target": {"waypoints": waypoints, "max_speed": rules.max_speed, "speed_period": 240},
        "vehicle": {"position": [start.x, start.y, start.z], "heading": heading},
    });
    let text = serde_json::to_string_pretty(&world).map_err(|e| RulesError(e.to_string()))?;
    Scenario::from_json(&text, &format!("world:{seed}"))
        .map_err(|e| RulesError(format!("generated world {seed} is invalid: {e}")))?;
    Ok(text + "\n")
}

/// The world of `seed` under the default rules, parsed.
pub fn scenario(seed: u64) -> Result<Scenario, RulesError> {
    let text = generate(seed, &WorldRules::default())?;
    Scenario::from_json(&text, &format!("world:{seed}")).map_err(|e| RulesError(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_one_world_and_seeds_differ() {
        let r = WorldRules::default();
        assert_eq!(generate(7, &r).unwrap(), generate(7, &r).unwrap());
        assert_ne!(generate(7, &r).unwrap(), generate(8, &r).unwrap());
    }

    /// Every rule of the module documentation, checked on 300 worlds of each path kind.
    #[test]
    fn generated_worlds_keep_the_rules() {
        for random_path in [true, false] {
            let r = WorldRules {
                random_path,
                ..WorldRules::default()
            };
            let mut counts = [0usize; 2];
            for seed in 0..300 {
                let text =
                    generate(seed, &r).unwrap_or_else(|e| panic!("{seed} {random_path}: {e}"));
                let s = Scenario::from_json(&text, "w").unwrap();
                let size = s.pool.max - s.pool.min;
                assert!((24.0..=36.0).contains(&size.x) && (16.0..=24.0).contains(&size.y));
                assert!((7.0..=9.0).contains(&size.z), "{seed}: depth {}", size.z);
                let samples: Vec<V3> = s.target.samples().collect();
                for p in &samples {
                    assert!(
                        p.z >= 1.8 && p.z <= 6.2 && p.z <= size.z - 1.8,
                        "{seed}: path depth {}",
                        p.z
                    );
                    assert!(p.x >= 2.5 && p.y >= 2.5 && p.x <= size.x - 2.5 && p.y <= size.y - 2.5);
                }
                for (i, o) in s.obstacles.iter().enumerate() {
                    let near = nearest(o, &samples);
                    assert!(
                        (1.5..=3.0).contains(&near),
                        "{seed}: obstacle {i} at {near} m from the path"
                    );
                    assert!(o.surface_distance(&s.start_position).distance >= 2.0);
                    for b in &s.obstacles[i + 1..] {
                        assert!(horizontal_gap(o, b) >= 2.0 - 1e-9);
                    }
                    counts[usize::from(matches!(o, Obstacle::Box(_)))] += 1;
                }
                let to_target = s.target.position_at(0.0) - s.start_position;
                let horizontal = (to_target.x.powi(2) + to_target.y.powi(2)).sqrt();
                assert!(
                    (2.9..=12.1).contains(&horizontal),
                    "{seed}: start {horizontal} m away"
                );
                assert!((to_target.y.atan2(to_target.x) - s.start_heading).abs() < 1e-12);
            }
            // most draws place what they drew: about 2 pillars and 1 block a world
            assert!(
                counts[0] > 450 && counts[1] > 200,
                "{random_path}: placed {counts:?}"
            );
        }
    }

    #[test]
    fn world_names_and_bad_rules() {
        assert_eq!(world_seed("world:12"), Some(Ok(12)));
        assert!(world_seed("world:-1").unwrap().is_err());
        assert_eq!(world_seed("pool.json"), None);
        let bad = WorldRules {
            clear_min: 3.0,
            clear_max: 2.0,
            ..WorldRules::default()
        };
        assert!(generate(1, &bad)
            .unwrap_err()
            .to_string()
            .contains("clear_min"));
        let shallow = WorldRules {
            depth: (4.0, 5.0),
            ..WorldRules::default()
        };
        assert!(generate(1, &shallow).is_err());
    }
}
