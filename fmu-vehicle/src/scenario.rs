//! The environment: pool, obstacles, the target's path and the vehicle's initial pose, read
//! from JSON. The default scenario is `resources/scenario.json`, compiled in.
//!
//! File format (all lengths in metres, world frame NED, z = 0 at the water surface):
//!
//! ```json
//! {
//!   "pool": { "min": [0, 0, 0], "max": [30, 20, 8] },
//!   "obstacles": [
//!     { "type": "cylinder", "center": [10, 7], "radius": 0.6, "z_min": 0, "z_max": 8 },
//!     { "type": "box", "min": [14, 9, 6], "max": [17, 12, 8] }
//!   ],
//!   "target": { "waypoints": [[6, 4, 3], [12, 4, 2.5], ...], "max_speed": 0.2, "speed_period": 240 },
//!   "vehicle": { "position": [4, 10, 3], "heading": null }
//! }
//! ```
//!
//! The target runs along a closed uniform Catmull-Rom spline through the waypoints, starting at
//! the first one, with speed `max_speed·(1 − cos(2πt/speed_period))/2`, varying smoothly between 0
//! and `max_speed`. A `null` (or absent) heading makes the vehicle face the target's start.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use serde::Deserialize;

use crate::geometry::{Aabb, Cylinder, Obstacle, V3};

/// The default scenario text (also shipped as the FMU's `resources/scenario.json`).
pub const DEFAULT_SCENARIO_JSON: &str = include_str!("../resources/scenario.json");

/// Samples per spline segment in the arc-length table.
const SAMPLES_PER_SEGMENT: usize = 64;
/// Largest scenario file read (bytes); a scenario is a few kilobytes.
pub const MAX_SCENARIO_BYTES: u64 = 4 << 20;
/// Largest number of obstacles (contacts are tracked in a 64-bit mask with the 6 pool faces).
pub const MAX_OBSTACLES: usize = 58;

/// Why a scenario could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("scenario {origin}: invalid JSON: {source}")]
    Json {
        origin: String,
        source: serde_json::Error,
    },
    #[error("scenario {origin}: {message}")]
    Invalid { origin: String, message: String },
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct PoolSpec {
    min: [f64; 3],
    max: [f64; 3],
}

#[derive(Deserialize, Debug, Clone)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum ObstacleSpec {
    Box {
        min: [f64; 3],
        max: [f64; 3],
    },
    Cylinder {
        center: [f64; 2],
        radius: f64,
        z_min: f64,
        z_max: f64,
    },
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct TargetSpec {
    waypoints: Vec<[f64; 3]>,
    max_speed: f64,
    speed_period: f64,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct VehicleSpec {
    position: [f64; 3],
    #[serde(default)]
    heading: Option<f64>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct ScenarioSpec {
    pool: PoolSpec,
    #[serde(default)]
    obstacles: Vec<ObstacleSpec>,
    target: TargetSpec,
    vehicle: VehicleSpec,
}

/// The target's closed path with its arc-length table and speed profile.
#[derive(Clone, Debug)]
pub struct TargetPath {
    waypoints: Vec<V3>,
    /// Cumulative arc length at spline parameter `k / SAMPLES_PER_SEGMENT`.
    cumulative: Vec<f64>,
    /// Length of the closed loop (m).
    pub length: f64,
    /// Peak speed (m/s).
    pub max_speed: f64,
    /// Period of the speed oscillation (s).
    pub speed_period: f64,
}

impl TargetPath {
    /// Point of the closed Catmull-Rom spline at parameter `s` ∈ [0, n) (segment `floor(s)`).
    #[must_use]
    pub fn spline(&self, s: f64) -> V3 {
        let n = self.waypoints.len();
        let seg = (s.floor() as usize).min(n - 1);
        let t = s - seg as f64;
        let p0 = self.waypoints[(seg + n - 1) % n];
        let p1 = self.waypoints[seg];
        let p2 = self.waypoints[(seg + 1) % n];
        let p3 = self.waypoints[(seg + 2) % n];
        let (t2, t3) = (t * t, t * t * t);
        (p1 * 2.0
            + (p2 - p0) * t
            + (p0 * 2.0 - p1 * 5.0 + p2 * 4.0 - p3) * t2
            + (p1 * 3.0 - p0 - p2 * 3.0 + p3) * t3)
            * 0.5
    }

    /// Distance travelled along the loop after `t` seconds (closed form of the speed profile).
    #[must_use]
    pub fn distance_at(&self, t: f64) -> f64 {
        let w = std::f64::consts::TAU / self.speed_period;
        0.5 * self.max_speed * (t - (w * t).sin() / w)
    }

    /// Speed along the path at time `t` (m/s).
    #[must_use]
    pub fn speed_at(&self, t: f64) -> f64 {
        let w = std::f64::consts::TAU / self.speed_period;
        0.5 * self.max_speed * (1.0 - (w * t).cos())
    }

    /// Point at arc length `d` from the start (wrapped around the loop).
    #[must_use]
    pub fn point_at_distance(&self, d: f64) -> V3 {
        if self.length <= 0.0 {
            return self.waypoints[0];
        }
        let d = d.rem_euclid(self.length);
        // Last table index whose cumulative length is ≤ d.
        let k = self
            .cumulative
            .partition_point(|&c| c <= d)
            .saturating_sub(1)
            .min(self.cumulative.len() - 2);
        let (c0, c1) = (self.cumulative[k], self.cumulative[k + 1]);
        let frac = if c1 > c0 {
            ((d - c0) / (c1 - c0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.spline((k as f64 + frac) / SAMPLES_PER_SEGMENT as f64)
    }

    /// The target's position `t` seconds after the start of the simulation.
    #[must_use]
    pub fn position_at(&self, t: f64) -> V3 {
        self.point_at_distance(self.distance_at(t))
    }

    /// Points of the loop at every table sample (for validation and plots).
    pub fn samples(&self) -> impl Iterator<Item = V3> + '_ {
        let n = self.waypoints.len() * SAMPLES_PER_SEGMENT;
        (0..n).map(move |k| self.spline(k as f64 / SAMPLES_PER_SEGMENT as f64))
    }
}

/// A validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Interior of the pool; its `min.z` face is the water surface.
    pub pool: Aabb,
    pub obstacles: Vec<Obstacle>,
    pub target: TargetPath,
    /// Initial position of the vehicle (m).
    pub start_position: V3,
    /// Initial heading of the vehicle (rad).
    pub start_heading: f64,
}

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

impl Scenario {
    /// Parses and validates a scenario; `origin` names it in error messages.
    pub fn from_json(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let spec: ScenarioSpec =
            serde_json::from_str(text).map_err(|source| ScenarioError::Json {
                origin: origin.to_string(),
                source,
            })?;
        Self::from_spec(spec).map_err(|message| ScenarioError::Invalid {
            origin: origin.to_string(),
            message,
        })
    }

    /// Reads, parses and validates a scenario file: a regular file of at most
    /// [`MAX_SCENARIO_BYTES`] (so `/dev/zero`, a FIFO or a huge file is an error, not a hang).
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        use std::io::Read;
        let io = |source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() {
            return Err(io(std::io::Error::other("not a regular file")));
        }
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_SCENARIO_BYTES + 1).read_to_end(&mut bytes))
            .map_err(io)?;
        if bytes.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(io(std::io::Error::other(format!(
                "larger than {MAX_SCENARIO_BYTES} bytes"
            ))));
        }
        let text =
            String::from_utf8(bytes).map_err(|_| io(std::io::Error::other("not UTF-8 text")))?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// The compiled-in default scenario, parsed once.
    #[must_use]
    pub fn default_shared() -> Arc<Scenario> {
        static DEFAULT: OnceLock<Arc<Scenario>> = OnceLock::new();
        DEFAULT
            .get_or_init(|| {
                // The default is checked by a unit test, so this cannot fail in a released build.
                Arc::new(
                    Scenario::from_json(DEFAULT_SCENARIO_JSON, "(built-in)")
                        .expect("built-in scenario is valid"),
                )
            })
            .clone()
    }

    fn from_spec(spec: ScenarioSpec) -> Result<Scenario, String> {
        let finite = |what: &str, v: &[f64]| -> Result<(), String> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(format!("{what} must be finite numbers"))
            }
        };
        finite("pool.min", &spec.pool.min)?;
        finite("pool.max", &spec.pool.max)?;
        let pool = Aabb {
            min: v3(spec.pool.min),
            max: v3(spec.pool.max),
        };
        if spec.pool.min[2] != 0.0 {
            return Err(format!(
                "pool.min z must be 0 (the water surface), got {}",
                spec.pool.min[2]
            ));
        }
        for i in 0..3 {
            if pool.max[i] - pool.min[i] < 1.0 {
                return Err("pool must be at least 1 m in every direction (max > min)".to_string());
            }
        }
        if spec.obstacles.len() > MAX_OBSTACLES {
            return Err(format!(
                "at most {MAX_OBSTACLES} obstacles are supported, got {}",
                spec.obstacles.len()
            ));
        }
        let inside_pool = |p: &V3| (0..3).all(|i| p[i] >= pool.min[i] && p[i] <= pool.max[i]);
        let mut obstacles = Vec::with_capacity(spec.obstacles.len());
        for (i, o) in spec.obstacles.iter().enumerate() {
            let ob = match *o {
                ObstacleSpec::Box { min, max } => {
                    finite(&format!("obstacles[{i}].min"), &min)?;
                    finite(&format!("obstacles[{i}].max"), &max)?;
                    if (0..3).any(|k| max[k] <= min[k]) {
                        return Err(format!(
                            "obstacles[{i}]: box max must exceed min in every coordinate"
                        ));
                    }
                    if !inside_pool(&v3(min)) || !inside_pool(&v3(max)) {
                        return Err(format!("obstacles[{i}]: box must lie inside the pool"));
                    }
                    Obstacle::Box(Aabb {
                        min: v3(min),
                        max: v3(max),
                    })
                }
                ObstacleSpec::Cylinder {
                    center,
                    radius,
                    z_min,
                    z_max,
                } => {
                    finite(
                        &format!("obstacles[{i}]"),
                        &[center[0], center[1], radius, z_min, z_max],
                    )?;
                    if radius <= 0.0 || z_max <= z_min {
                        return Err(format!(
                            "obstacles[{i}]: cylinder needs radius > 0 and z_max > z_min"
                        ));
                    }
                    let lo = V3::new(center[0] - radius, center[1] - radius, z_min);
                    let hi = V3::new(center[0] + radius, center[1] + radius, z_max);
                    if !inside_pool(&lo) || !inside_pool(&hi) {
                        return Err(format!("obstacles[{i}]: cylinder must lie inside the pool"));
                    }
                    Obstacle::Cylinder(Cylinder {
                        cx: center[0],
                        cy: center[1],
                        radius,
                        z_min,
                        z_max,
                    })
                }
            };
            obstacles.push(ob);
        }

        let t = &spec.target;
        if t.waypoints.len() < 3 {
            return Err(format!(
                "target.waypoints needs at least 3 points, got {}",
                t.waypoints.len()
            ));
        }
        for (i, w) in t.waypoints.iter().enumerate() {
            finite(&format!("target.waypoints[{i}]"), w)?;
        }
        if !(t.max_speed.is_finite() && t.max_speed >= 0.0) {
            return Err(format!("target.max_speed must be ≥ 0, got {}", t.max_speed));
        }
        if !(t.speed_period.is_finite() && t.speed_period > 0.0) {
            return Err(format!(
                "target.speed_period must be > 0, got {}",
                t.speed_period
            ));
        }
        let mut target = TargetPath {
            waypoints: t.waypoints.iter().map(|&w| v3(w)).collect(),
            cumulative: Vec::new(),
            length: 0.0,
            max_speed: t.max_speed,
            speed_period: t.speed_period,
        };
        let n = target.waypoints.len() * SAMPLES_PER_SEGMENT;
        let mut cumulative = Vec::with_capacity(n + 1);
        cumulative.push(0.0);
        let mut prev = target.spline(0.0);
        for k in 1..=n {
            let p = if k == n {
                target.waypoints[0]
            } else {
                target.spline(k as f64 / SAMPLES_PER_SEGMENT as f64)
            };
            let last = *cumulative.last().unwrap_or(&0.0);
            cumulative.push(last + (p - prev).norm());
            prev = p;
        }
        target.length = *cumulative.last().unwrap_or(&0.0);
        target.cumulative = cumulative;
        for (k, p) in target.samples().enumerate() {
            if !inside_pool(&p) {
                return Err(format!(
                    "target path leaves the pool near segment {} at ({:.2}, {:.2}, {:.2})",
                    k / SAMPLES_PER_SEGMENT,
                    p.x,
                    p.y,
                    p.z
                ));
            }
            if let Some(i) = obstacles
                .iter()
                .position(|o| o.surface_distance(&p).distance < 0.0)
            {
                return Err(format!(
                    "target path passes through obstacles[{i}] near segment {} at ({:.2}, {:.2}, {:.2})",
                    k / SAMPLES_PER_SEGMENT,
                    p.x,
                    p.y,
                    p.z
                ));
            }
        }

        let v = &spec.vehicle;
        finite("vehicle.position", &v.position)?;
        let start_position = v3(v.position);
        if !inside_pool(&start_position) {
            return Err("vehicle.position must lie inside the pool".to_string());
        }
        if let Some(i) = obstacles
            .iter()
            .position(|o| o.surface_distance(&start_position).distance < 0.0)
        {
            return Err(format!("vehicle.position lies inside obstacles[{i}]"));
        }
        let start_heading = match v.heading {
            Some(h) if h.is_finite() => h,
            Some(h) => return Err(format!("vehicle.heading must be finite, got {h}")),
            None => {
                let d = target.waypoints[0] - start_position;
                d.y.atan2(d.x)
            }
        };
        Ok(Scenario {
            pool,
            obstacles,
            target,
            start_position,
            start_heading,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scenario_has_the_specified_layout() {
        let s = Scenario::default_shared();
        assert_eq!((s.pool.max - s.pool.min), V3::new(30.0, 20.0, 8.0));
        let pillars = s
            .obstacles
            .iter()
            .filter(|o| matches!(o, Obstacle::Cylinder(_)))
            .count();
        let blocks: Vec<_> = s
            .obstacles
            .iter()
            .filter_map(|o| {
                if let Obstacle::Box(b) = o {
                    Some(*b)
                } else {
                    None
                }
            })
            .collect();
        assert_eq!(pillars, 2);
        assert_eq!(blocks.len(), 1);
        assert_eq!(
            blocks[0].max.z, s.pool.max.z,
            "the block stands on the bottom"
        );
        // The loop stays between 2 and 6 m deep and passes near every obstacle (within 3 m) without
        // touching one (at least 1 m clear).
        let mut nearest = vec![f64::INFINITY; s.obstacles.len()];
        for p in s.target.samples() {
            assert!(
                (2.0..=6.0).contains(&p.z),
                "target depth {} out of 2..6 m",
                p.z
            );
            for (i, o) in s.obstacles.iter().enumerate() {
                nearest[i] = nearest[i].min(o.surface_distance(&p).distance);
            }
        }
        for (i, d) in nearest.iter().enumerate() {
            assert!(
                (1.0..=3.0).contains(d),
                "obstacle {i}: nearest approach of the target {d:.2} m"
            );
        }
        // The vehicle starts facing the target's start.
        let to_target = s.target.position_at(0.0) - s.start_position;
        assert!((to_target.y.atan2(to_target.x) - s.start_heading).abs() < 1e-12);
    }

    #[test]
    fn target_speed_varies_smoothly_between_zero_and_max() {
        let s = Scenario::default_shared();
        let tp = &s.target;
        assert!((tp.max_speed - 0.2).abs() < 1e-12);
        let dt = 0.5;
        let mut top: f64 = 0.0;
        let mut low = f64::INFINITY;
        let mut prev = tp.position_at(0.0);
        for k in 1..4000 {
            let t = k as f64 * dt;
            let p = tp.position_at(t);
            let speed = (p - prev).norm() / dt;
            // Chord speed is at most the path speed (plus table interpolation error).
            assert!(
                speed <= tp.max_speed * 1.01 + 1e-9,
                "speed {speed} at t = {t}"
            );
            top = top.max(speed);
            low = low.min(speed);
            prev = p;
        }
        assert!(top > 0.19, "the target reaches about 0.2 m/s, got {top}");
        assert!(low < 0.01, "the target nearly stops, got {low}");
        // The loop closes.
        assert!((tp.point_at_distance(tp.length) - tp.point_at_distance(0.0)).norm() < 1e-9);
        assert!((tp.point_at_distance(tp.length - 1e-6) - tp.point_at_distance(0.0)).norm() < 1e-5);
    }

    fn check_invalid(json: &str, expect: &str) {
        match Scenario::from_json(json, "test.json") {
            Ok(_) => panic!("accepted an invalid scenario, expected error containing {expect:?}"),
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(expect),
                    "error {msg:?} does not contain {expect:?}"
                );
                assert!(
                    msg.contains("test.json"),
                    "error {msg:?} does not name the file"
                );
            }
        }
    }

    #[test]
    fn invalid_scenarios_give_clear_errors() {
        let ok_target = r#""target": {"waypoints": [[2,2,2],[8,2,2],[5,8,3]], "max_speed": 0.2, "speed_period": 100}"#;
        let ok_vehicle = r#""vehicle": {"position": [1,1,1]}"#;
        let pool = r#""pool": {"min": [0,0,0], "max": [10,10,5]}"#;
        assert!(
            Scenario::from_json(&format!("{{{pool}, {ok_target}, {ok_vehicle}}}"), "x").is_ok()
        );
        check_invalid("{", "invalid JSON");
        check_invalid(
            &format!("{{{pool}, {ok_target}}}"),
            "missing field `vehicle`",
        );
        check_invalid(
            &format!("{{{pool}, \"extra\": 1, {ok_target}, {ok_vehicle}}}"),
            "unknown field `extra`",
        );
        check_invalid(
            &format!(
                "{{\"pool\": {{\"min\": [0,0,1], \"max\": [10,10,5]}}, {ok_target}, {ok_vehicle}}}"
            ),
            "water surface",
        );
        check_invalid(
            &format!(
                "{{{pool}, \"obstacles\": [{{\"type\": \"cylinder\", \"center\": [5,5], \"radius\": -1, \"z_min\": 0, \"z_max\": 5}}], {ok_target}, {ok_vehicle}}}"
            ),
            "obstacles[0]: cylinder needs radius > 0",
        );
        check_invalid(
            &format!(
                "{{{pool}, \"obstacles\": [{{\"type\": \"sphere\"}}], {ok_target}, {ok_vehicle}}}"
            ),
            "unknown variant `sphere`",
        );
        check_invalid(
            &format!(
                "{{{pool}, \"obstacles\": [{{\"type\": \"box\", \"min\": [4,1,0], \"max\": [6,3,5]}}], {ok_target}, {ok_vehicle}}}"
            ),
            "target path passes through obstacles[0]",
        );
        check_invalid(
            &format!("{{{pool}, \"target\": {{\"waypoints\": [[2,2,2],[8,2,2]], \"max_speed\": 0.2, \"speed_period\": 100}}, {ok_vehicle}}}"),
            "at least 3 points",
        );
        check_invalid(
            &format!("{{{pool}, \"target\": {{\"waypoints\": [[2,2,2],[12,2,2],[5,8,3]], \"max_speed\": 0.2, \"speed_period\": 100}}, {ok_vehicle}}}"),
            "leaves the pool",
        );
        check_invalid(
            &format!("{{{pool}, {ok_target}, \"vehicle\": {{\"position\": [1,1,9]}}}}"),
            "inside the pool",
        );
    }

    #[test]
    fn missing_file_names_the_path() {
        let e = Scenario::from_file(Path::new("no/such/scenario.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no/such/scenario.json"), "{e}");
    }
}
